"""Plots from Python: what each function draws (stable solid / unstable dashed on every
panel, symbols and units in the labels, every mode numbered from 1, the tornado's grouped
inputs), and the interactive 3-D view rendered in headless Chromium."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

import rodnlp
import rodnlp.plot as P
from rodnlp.testing.browser import Browser, chromium_paths

R3 = rodnlp.specimen("R3")


@pytest.fixture(scope="module")
def flutter_sweep():
    """R3 at psi0 = 85 across its flutter onset (C_Y 134.35, U = 56.13 m/s)."""
    with pytest.warns(rodnlp.StabilityWarning):
        return rodnlp.sweep(R3, speed=np.linspace(50, 62, 7), psi0=85.0)


def _styles(ax):
    return {ln.get_linestyle() for ln in ax.get_lines() if len(ln.get_xdata()) > 1}


def test_sweep_figure_has_both_panels_against_U_with_the_unstable_part_dashed(flutter_sweep):
    a, b = P.sweep(flutter_sweep)
    assert a.get_xlabel() == b.get_xlabel() == "$U$ (m/s)"
    assert a.get_ylabel() == "drag $F$ (N)" and b.get_ylabel() == "tip position (mm)"
    for ax in (a, b):                      # solid and dashed on both panels, the located onset marked
        assert {"-", "--"} <= _styles(ax)
        onset = [ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "-." and len(ln.get_xdata())]
        assert onset and abs(onset[0] - 56.13) < 0.01
    labels = [t.get_text() for t in a.get_legend().get_texts() + b.get_legend().get_texts()]
    assert "rodnlp" not in labels and "$Y_{tip}$" in labels and "flutter" in labels
    ticks = [t.get_text() for t in a.get_yticklabels()]
    assert not any("times" in t or "^" in t for t in ticks)     # plain numbers, not 6x10^-1
    plt.close("all")


def test_branch_figure_marks_the_pitchfork_and_the_side_branches(r3_90_diagram):
    """R3's psi0 = 90 diagram (conftest.py, once per session; it drew its own over C_Y 10-60)."""
    a, b = r3_90_diagram.plot()
    names = [t.get_text() for t in a.get_legend().get_texts()]
    assert {"primary", "side +1", "side -1", "branch point"} <= set(names)
    # the branch point is drawn where it was located (32.557)
    marks = [ln for ln in a.get_lines() if ln.get_marker() == "o" and len(ln.get_xdata()) == 1]
    assert marks and abs(marks[0].get_xdata()[0] - 32.557) < 1e-3
    assert a.get_xlabel() == "$C_Y$"
    plt.close("all")


def test_modes_figure_numbers_modes_from_one_and_says_the_branch():
    eq = rodnlp.solve(R3.scene(U=35.0, psi0=90.0))
    m = rodnlp.modes(eq, n=4)
    assert list(m.table["mode"]) == [1, 2, 3, 4] and "frequency_hz" in m.table   # the scene knows R3
    axes = m.plot()
    assert len(axes) == 4
    assert [ax.get_title().split(":")[0] for ax in axes] == ["mode 1", "mode 2", "mode 3", "mode 4"]
    assert all("Hz" in ax.get_title() and "twist" in ax.get_title() for ax in axes)
    fig = axes[0].figure
    assert "side +1 branch" in fig._suptitle.get_text()
    assert fig.legends and "equilibrium" in [t.get_text() for t in fig.legends[0].get_texts()]
    assert "Modes(4 modes" in repr(m)
    with pytest.warns(FutureWarning, match="mode_shape"):
        old = m.shape(0)
    assert np.array_equal(old.to_numpy(), m.mode_shape(1).to_numpy())
    plt.close("all")


def test_tornado_ranks_inputs_and_groups_those_acting_only_through_cauchy():
    s = rodnlp.sensitivities(rodnlp.solve(R3.scene(U=20.0, psi0=45.0)), R3)
    r = s.ranked("drag_N")
    e = np.abs(r["elasticity"].to_numpy())
    assert np.all(np.diff(e) <= 0)                       # ranked
    assert r.attrs["through_cauchy"] == ["d", "rho", "C_D"]
    grp = r[r["label"] == "d, rho, C_D"].iloc[0]
    # drag = R rho C_D d L U^2 / 2 and C_Y ~ rho C_D d: elasticity 1 + d ln R / d ln C_Y = 1 + vogel / 2
    assert abs(grp.elasticity - (1 + s.vogel / 2)) < 1e-9
    top = r.iloc[0]
    assert top.label == "U" and top.unit == "N/(m/s)" and abs(top.elasticity - (2 + s.vogel)) < 1e-9
    ax = s.plot("drag_N")
    assert len(ax.patches) == len(r) == 8                # 10 inputs, three of them one bar
    assert "only through $C_Y$" in ax.get_title()
    text = s.report()
    assert "d, rho, C_D act only through C_Y" in text and "drag_N" in text
    plt.close("all")


@pytest.mark.slow
def test_interactive_shapes_render_in_chromium(tmp_path):
    if chromium_paths() is None:
        pytest.skip("headless Chromium is not installed")
    eqs = [rodnlp.solve(R3.scene(U=u, psi0=45.0), check_stability=False) for u in (10.0, 40.0)]
    m = rodnlp.modes(eqs[1], n=3)
    pages = [P.shapes_html(eqs, tmp_path / "shapes.html"), P.shapes_html(m, tmp_path / "modes.html")]
    with Browser() as b:
        for page, traces in zip(pages, (2, 1 + 2 * 3)):
            assert b.open(f"file://{page}") == []
            n = b.run("const g = document.querySelector('.js-plotly-plot');"
                      "return g && g._fullLayout && g._fullLayout.scene ? g.data.length : -1")
            assert n == traces
            assert b.run("return document.querySelectorAll('.gl-container canvas, canvas').length") >= 1
            shot = b.screenshot(tmp_path / (page.rsplit("/", 1)[1] + ".png"))
    assert shot
    with pytest.raises(rodnlp.InputError, match="path"):
        P.shapes_html(eqs, tmp_path / "shapes.png")
