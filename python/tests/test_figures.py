"""The paper's figures render from runs (and from empty or single-controller runs)."""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure

import ahpf
from ahpf import figures


@pytest.fixture(scope="module")
def runs():
    specs = [dict(scenario=s, controller=c, duration_s=0.3) for s in ahpf.SCENARIOS for c in ahpf.CONTROLLERS]
    res = ahpf.sweep(specs)
    return {(s["scenario"], s["controller"]): r for s, r in zip(specs, res)}


@pytest.mark.parametrize("fn, sc, panels", [(figures.fig4, "S1", 8), (figures.fig6, "S2", 8),
                                            (figures.fig7, "S2", 6), (figures.fig9, "S3", 8)])
def test_each_figure_has_its_panels_and_both_controllers(runs, fn, sc, panels):
    fig = fn(runs[(sc, "ahpf")], runs[(sc, "chpf")])
    assert isinstance(fig, Figure)
    axes = fig.get_axes()
    assert len(axes) == panels
    labels = {l for ax in axes for l in ax.get_legend_handles_labels()[1]}
    assert any("AHPF" in l for l in labels)
    if fn is not figures.fig7:
        assert "CHPF" in labels
    assert all(ax.get_title(loc="left") for ax in axes)


def test_save_all_writes_pngs(runs, tmp_path):
    written = figures.save_all(runs, tmp_path, dpi=60)
    assert len(written) == 4
    for p in written:
        assert open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n"


def test_figures_with_one_controller_or_empty_traces(runs, tmp_path):
    empty = ahpf.Simulation("S1", duration_s=0.001).run().window(5, 6)
    assert len(empty) == 0
    for fn in (figures.fig4, figures.fig6, figures.fig7, figures.fig9):
        fn(runs[("S2", "ahpf")], None).savefig(tmp_path / "a.png", dpi=40)
        fn(None, empty).savefig(tmp_path / "b.png", dpi=40)


def test_runs_by_key(runs):
    assert set(figures.runs_by_key(runs.values())) == set(runs)
