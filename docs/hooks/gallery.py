"""MkDocs hook: the example gallery.

Every ``docs/examples/NN_name.py`` is run when the site is built (all in one fresh process,
matplotlib's Agg backend, each in its own temporary folder as working directory, one BLAS
thread).  The page
``examples/NN_name.md`` shows the script's docstring, its code, what it printed and every
figure it saved (``*.png`` in its working directory); ``examples/index.md`` is the gallery,
one thumbnail per example.  A script that fails (an exception, or more than ``TIMEOUT``
seconds for all) fails the build, with its traceback.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

TIMEOUT = 300
HERE = Path(__file__).resolve().parent.parent / "examples"
ROOT = HERE.parent.parent
FIGURES = {"assets/fig6_tips.png": "studies/results/report/fig6_tips.png",
           "assets/bifurcation.png": "studies/results/bifurcation/bifurcation.png",
           "assets/flutter_490.png": "studies/results/flutter/r3_psi0_0_cy490.png",
           "assets/cycles_bifurcation.png": "studies/results/flutter/r3_psi0_0_cycles/bifurcation.png",
           "assets/cycles_drag.png": "studies/results/flutter/r3_psi0_0_cycles/drag.png",
           "assets/flutter_drag.png": "studies/results/flutter/flutter_drag.png"}
"""Committed study figures shown on the home page (taken from studies/results, not copied)."""


DRIVER = r"""
import contextlib, io, json, os, runpy, sys, time, traceback
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
out = {}
for script, folder in json.loads(sys.argv[1]):
    os.chdir(folder)
    buf, t0 = io.StringIO(), time.process_time()
    try:
        with contextlib.redirect_stdout(buf):
            runpy.run_path(script, run_name="__main__")
        err = None
    except BaseException:
        err = traceback.format_exc()
    plt.close("all")
    out[script] = dict(stdout=buf.getvalue(), error=err, cpu=time.process_time() - t0)
print(json.dumps(out))
"""
"""Runs every example in one process (one import of rodnlp and CasADi for all), each in its
own working folder with its own output captured and its figures closed after it."""


def _run_all(scripts: list[Path]) -> dict:
    """{script: (printed text, [(figure name, PNG bytes)], CPU seconds)}; a failing example fails the build."""
    import json
    with tempfile.TemporaryDirectory(prefix="rodnlp-examples-") as tmp:
        jobs = []
        for s in scripts:
            d = Path(tmp) / s.stem
            d.mkdir()
            jobs.append((str(s), str(d)))
        env = dict(os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1", PYTHONHASHSEED="0")
        try:
            p = subprocess.run([sys.executable, "-c", DRIVER, json.dumps(jobs)], env=env, capture_output=True,
                               text=True, timeout=TIMEOUT)
        except subprocess.TimeoutExpired as e:
            raise PluginError(f"the examples ran longer than {TIMEOUT} s") from e
        if p.returncode != 0:
            raise PluginError(f"the examples' driver failed (exit {p.returncode}):\n{p.stderr[-3000:]}")
        res = json.loads(p.stdout.strip().splitlines()[-1])
        out = {}
        for s, d in jobs:
            r = res[s]
            if r["error"]:
                raise PluginError(f"example {Path(s).name} failed:\n{r['error'][-3000:]}")
            figs = sorted(Path(d).glob("*.png"))
            out[s] = (r["stdout"], [(f.name, f.read_bytes()) for f in figs], r["cpu"])
        return out


def _page(script: Path, out: str, figs: list[str], cpu: float) -> tuple[str, str]:
    src = script.read_text()
    mod = ast.parse(src)
    doc = ast.get_docstring(mod) or script.stem
    title, _, rest = doc.partition("\n")
    body = ast.get_source_segment(src, mod.body[0]) if mod.body and isinstance(mod.body[0], ast.Expr) else ""
    code = src.replace(body, "", 1).lstrip("\n") if body else src
    md = [f"# {title.strip()}\n", rest.strip() + "\n" if rest.strip() else "",
          f"Run when this site was built ({cpu:.1f} s of CPU); the script is `docs/examples/{script.name}`.\n",
          "```python", code.rstrip(), "```\n"]
    if out.strip():
        md += ["What it printed:\n", "```text", out.rstrip(), "```\n"]
    md += [f"![{title.strip()}: {f}]({f})\n" for f in figs]
    return title.strip(), "\n".join(md)


def on_files(files, config):
    scripts = sorted(HERE.glob("[0-9]*.py"))
    if not scripts:
        raise PluginError(f"no examples found in {HERE}")
    for uri, src in FIGURES.items():
        files.append(File.generated(config, uri, abs_src_path=str(ROOT / src)))
    cards = ["# Examples\n", "Each example is a script that runs when the documentation is built; its page shows "
             "the code, what it printed and its figures.\n", '<div class="grid" markdown>\n']
    t0 = time.perf_counter()
    runs = _run_all(scripts)
    for script in scripts:
        out, figs, cpu = runs[str(script)]
        stem = script.stem
        names = []
        for name, data in figs:
            uri = f"examples/{stem}_{name}"
            files.append(File.generated(config, uri, content=data))
            names.append(f"{stem}_{name}")
        title, md = _page(script, out, names, cpu)
        files.append(File.generated(config, f"examples/{stem}.md", content=md))
        thumb = f"![{title}]({names[0]}){{ width=\"320\" }}" if names else ""
        cards.append(f"[**{title}**]({stem}.md)\n\n{thumb}\n")
    cards.append("</div>\n")
    cards.append(f"\n*{len(scripts)} examples, run in {time.perf_counter() - t0:.0f} s when this site was built.*\n")
    files.append(File.generated(config, "examples/index.md", content="\n".join(cards)))
    return files
