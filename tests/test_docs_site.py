"""The documentation site: built in strict mode (broken links, bad references and failing
examples fail it), then opened in headless Chromium: the home page, a guide page and the API
page of ``solve`` render without console errors and show what they should.  The build and the
browser, and the README's Quickstart run, are the slow tier (pytest -m slow, CI's second step)."""

from __future__ import annotations

import functools
import http.server
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from rodnlp.testing.browser import Browser, chromium_paths

ROOT = Path(__file__).resolve().parent.parent


def _need_chromium():
    if chromium_paths() is None:
        if os.environ.get("CI"):
            pytest.fail("headless Chromium is missing in CI (.ci/run installs Debian's chromium and chromium-driver)")
        pytest.skip("headless Chromium is not installed (apt-get install chromium chromium-driver)")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    pytest.importorskip("mkdocs", reason="the docs extra is not installed (pip install -e '.[docs]')")
    out = tmp_path_factory.mktemp("site")
    p = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)], cwd=ROOT,
                       capture_output=True, text=True, env=dict(os.environ, NO_MKDOCS_2_WARNING="1"))
    assert p.returncode == 0, f"mkdocs build --strict failed:\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
    return out


@pytest.fixture(scope="module")
def served(site):
    handler = functools.partial(_Quiet, directory=str(site))
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{srv.server_address[1]}/"
    srv.shutdown()
    srv.server_close()


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.mark.slow
def test_site_builds_with_every_page_and_example(site):
    for page in ("index.html", "getting-started/index.html", "guide/stability/index.html", "api/solve/index.html",
                 "model/index.html", "changelog/index.html", "examples/index.html"):
        assert (site / page).is_file(), page
    scripts = sorted((ROOT / "docs" / "examples").glob("[0-9]*.py"))
    assert len(scripts) >= 6
    for s in scripts:                    # every example ran and drew its figure
        assert (site / "examples" / s.stem / "index.html").is_file(), s.name
        assert list((site / "examples").glob(f"{s.stem}_*.png")), f"{s.name} drew no figure"
    api = (site / "api/solve/index.html").read_text()
    assert "Static equilibrium of the rod for one scene" in api and "bifurcation_diagram" in api
    assert "Unreleased" in (site / "changelog/index.html").read_text()       # the changelog is included


@pytest.mark.slow
def test_pages_render_in_chromium_without_console_errors(served, tmp_path):
    _need_chromium()
    with Browser() as b:
        for page, expect in (("", "Large, coupled bending and twisting"), ("guide/stability/", "small-damping limit"),
                             ("api/solve/", "Static equilibrium of the rod for one scene")):
            errors = b.open(served + page)
            assert errors == [], f"{page or 'home'}: {errors}"
            assert expect in b.text(), page
            # the theme's stylesheet applied (not a bare page) and the images loaded
            assert b.run("return getComputedStyle(document.querySelector('.md-header')).position") in ("sticky", "fixed")
            broken = b.run("return [...document.images].filter(i => !(i.complete && i.naturalWidth > 0))"
                           ".map(i => i.src)")
            assert broken == [], broken
            shot = b.screenshot(tmp_path / f"{page.strip('/').replace('/', '_') or 'home'}.png")
            assert os.path.getsize(shot) > 20_000            # a rendered page, not a blank one


def test_readme_is_short_and_cites_the_article():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    assert "M. Hassani, N. W. Mureithi and F. P. Gosselin" in text and "62 (2016) 367-383" in text
    assert text.count("```bash") >= 3                       # the two commands and the docs build
    assert "mkdocs build --strict" in text and "(LICENSE)" in text and "CITATION.cff" in text


@pytest.mark.slow
def test_readme_quickstart_runs():
    """The README's Quickstart as a reader runs it, in a fresh interpreter (end to end: the slow
    tier, with the site's examples)."""
    text = (ROOT / "README.md").read_text()
    code = text[text.index("## Quickstart"):]
    code = code[code.index("```python") + 9:]
    code = code[:code.index("```")]
    p = subprocess.run([sys.executable, "-c", "import matplotlib; matplotlib.use('Agg')\n" + code],
                       capture_output=True, text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    assert p.returncode == 0, p.stderr[-2000:]
    assert "specimen R3 at U = 20 m/s: drag 0.52519" in p.stdout and "d, rho, C_D act only through C_Y" in p.stdout


def test_nothing_in_the_docs_links_outside_the_repository():
    import re
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    for page in pages:
        for link in re.findall(r"\]\(([^)]+)\)", page.read_text()):
            assert not re.match(r"[a-z]+://", link), f"{page.name}: {link}"
            assert "../shared" not in link, f"{page.name}: {link}"
