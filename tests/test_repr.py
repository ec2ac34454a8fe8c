"""Results display well in Jupyter: an HTML card with the key numbers and the verdict
(``_repr_html_``, valid HTML), a short ``repr`` (a Sensitivity's used to print its whole
Jacobian), a specimen's sensitivities in SI without passing the specimen again, and progress
bars shown in a notebook kernel."""

import html.parser
import sys

import numpy as np
import pytest

import rodnlp
from rodnlp.output import progress_bar


class _Check(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.stack, self.text = [], []

    def handle_starttag(self, tag, attrs):
        if tag not in ("br", "hr", "meta"):
            self.stack.append(tag)

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, (self.stack, tag)
        self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)


def _parsed(h: str) -> str:
    p = _Check()
    p.feed(h)
    p.close()
    assert not p.stack, p.stack                  # every tag closed
    return " ".join(p.text)


@pytest.fixture(scope="module")
def eq():
    return rodnlp.solve(rodnlp.specimen("R3").scene(U=20.0, psi0=45.0))


def test_an_equilibrium_shows_its_numbers_and_verdict(eq):
    text = _parsed(eq._repr_html_())
    assert f"{eq.R:.6g}" in text and f"{eq.y_tip:.6g}" in text and "drag_N" in text
    assert eq.stability.verdict in text and "R3" in text


def test_a_sensitivity_has_a_short_repr_and_its_si_report(eq):
    s = rodnlp.sensitivities(eq)                      # the scene's own specimen: SI without passing it
    assert s.specimen is not None and s.specimen.name == "R3"
    assert len(repr(s)) < 200 and "outputs x" in repr(s)
    text = _parsed(s._repr_html_())
    assert "elasticity" in text and f"{s.vogel:.6g}" in text


def test_other_results_render(eq):
    for obj in (rodnlp.modes(eq), rodnlp.continue_in(eq.scene, "psi0", [45.0, 50.0]),
                rodnlp.vogel(rodnlp.sweep(rodnlp.Scene(psi0=30.0), cauchy=np.geomspace(10, 100, 5),
                                          stability=False))):
        assert "rodnlp" in _parsed(obj._repr_html_()) or "Vogel" in _parsed(obj._repr_html_())


def test_progress_is_shown_in_a_notebook_kernel(monkeypatch, capsys):
    assert progress_bar(50, None, "x") is None                # no terminal, no kernel: quiet
    monkeypatch.setitem(sys.modules, "ipykernel", sys)        # as inside Jupyter
    bar = progress_bar(50, None, "rodnlp sweep")
    assert bar is not None
    bar.update(10)
    bar.close()
