"""The paper's figures render from runs (and from empty or single-controller runs)."""

from __future__ import annotations

import numpy as np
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


def _line(ax, label):
    (line,) = [l for l in ax.get_lines() if l.get_label() == label]
    return line


def test_fig4_plots_the_runs_own_signals(runs):
    a, c = runs[("S1", "ahpf")], runs[("S1", "chpf")]
    axes = figures.fig4(a, c).get_axes()
    for i in range(3):
        for label, t in (("AHPF", a), ("CHPF", c)):
            line = _line(axes[i], label)
            assert np.array_equal(line.get_xdata(), t.t_s)
            assert np.allclose(line.get_ydata(), t.tip_error[:, i] * 1e3)
    norm = _line(axes[3], "AHPF").get_ydata()
    assert np.allclose(norm, np.hypot(a.tip_error[:, 0], a.tip_error[:, 1]) * 1e3)
    assert np.array_equal(_line(axes[4], "AHPF").get_ydata(), a.lambda_i_true)
    assert np.array_equal(_line(axes[4], "desired").get_ydata(), a.lambda_id)
    assert np.allclose(_line(axes[5], "CHPF").get_ydata(), c.lambda_id - c.lambda_i_true)
    assert np.array_equal(_line(axes[6], "AHPF").get_ydata(), a.com_eq19[:, 0])
    assert np.array_equal(_line(axes[7], "true").get_ydata(), a.com_true[:, 1])
    assert axes[0].get_title(loc="left").startswith("(a) tip x error")
    assert [ax.get_ylabel() for ax in axes[:3]] == ["mm", "mm", "mrad"]


def test_contact_figures_plot_normal_tangential_force_and_penetration(runs):
    a = runs[("S2", "ahpf")]
    axes = figures.fig6(a, runs[("S2", "chpf")]).get_axes()
    nt = a.tip_error_normal_tangential * 1e3
    assert np.allclose(_line(axes[3], "AHPF").get_ydata(), nt[:, 1])
    assert np.allclose(_line(axes[3], "AHPF normal").get_ydata(), nt[:, 0])
    assert np.array_equal(_line(axes[6], "AHPF").get_ydata(), a.lambda_t_true)
    assert np.array_equal(_line(axes[6], "AHPF estimate").get_ydata(), a.lambda_t_hat)
    assert np.array_equal(_line(axes[6], "desired").get_ydata(), a.lambda_td)
    assert np.allclose(_line(axes[7], "AHPF").get_ydata(), a.penetration_m * 1e3)


def test_fig7_plots_the_estimates_against_the_truth(runs):
    a = runs[("S2", "ahpf")]
    axes = figures.fig7(a).get_axes()
    lines = axes[0].get_lines()
    # Six estimated lengths, then the three true lengths as horizontal lines.
    assert len(lines) == 9
    for j in range(6):
        assert np.array_equal(lines[j].get_ydata(), a.theta_k[:, j])
    truth = [float(l.get_ydata()[0]) for l in lines[6:]]
    assert truth == a.info["options"]["link_lengths_m"]
    assert np.array_equal(_line(axes[3], "AHPF").get_ydata(), a.mass_rls_kg)
    assert float(_line(axes[3], "true").get_ydata()[0]) == a.info["options"]["object_mass_kg"]
    assert len(axes[4].get_lines()) == a.theta_ft.shape[1] - 1
    assert len(axes[5].get_lines()) == a.theta_fi.shape[1] - 1


def test_a_figure_without_plant_info_uses_the_paper_system(runs):
    a = runs[("S2", "ahpf")]
    bare = ahpf.Trace(a.columns)
    lines = figures.fig7(bare).get_axes()[0].get_lines()
    assert [float(l.get_ydata()[0]) for l in lines[6:]] == ahpf.PAPER_SYSTEM["link_lengths_m"]


def test_comparison_plots_every_preset_and_controller_with_its_own_signals(runs):
    # Two "presets" (the same traces twice is enough to check the wiring: labels, colours,
    # panels, the plotted data).
    two = {(p, c): runs[("S2", c)] for p in ("paper", "full-wrench") for c in ahpf.CONTROLLERS}
    axes = figures.comparison("S2", two).get_axes()
    assert len(axes) == 3
    labels = [l.get_label() for l in axes[0].get_lines()]
    assert labels == ["AHPF paper", "CHPF paper", "AHPF full-wrench", "CHPF full-wrench"]
    a = runs[("S2", "ahpf")]
    tan = _line(axes[0], "AHPF full-wrench")
    assert np.allclose(tan.get_ydata(), np.abs(a.tip_error_normal_tangential[:, 1]) * 1e3)
    assert np.allclose(_line(axes[1], "CHPF paper").get_ydata(),
                       runs[("S2", "chpf")].lambda_id - runs[("S2", "chpf")].lambda_i_true)
    assert np.allclose(_line(axes[2], "AHPF paper").get_ydata(), a.lambda_td - a.lambda_t_true)
    # One colour per preset, AHPF solid and CHPF dashed.
    assert _line(axes[0], "AHPF paper").get_color() == _line(axes[0], "CHPF paper").get_color()
    assert _line(axes[0], "AHPF paper").get_color() != _line(axes[0], "AHPF full-wrench").get_color()
    assert _line(axes[0], "CHPF paper").get_linestyle() == "--"
    assert axes[0].get_yscale() == "log"
    # Free space: no contact panel, and the tip panel is the error norm.
    s1 = {(p, c): runs[("S1", c)] for p in ("paper",) for c in ahpf.CONTROLLERS}
    axes = figures.comparison("S1", s1).get_axes()
    assert len(axes) == 2
    t = runs[("S1", "ahpf")]
    assert np.allclose(_line(axes[0], "AHPF paper").get_ydata(),
                       np.hypot(t.tip_error[:, 0], t.tip_error[:, 1]) * 1e3)
