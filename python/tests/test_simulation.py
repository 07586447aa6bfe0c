"""The Simulation API: runs, step-by-step use, options, errors, and equality with the CLI."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

import ahpf
from conftest import assert_same_run, metrics_without_wall


def test_run_returns_a_trace_with_numpy_columns_and_metrics():
    tr = ahpf.Simulation("S2", "ahpf", duration_s=0.5).run()
    assert isinstance(tr, ahpf.Trace)
    assert len(tr) == 500
    assert tr.t_s.shape == (500,) and tr.t_s[0] == 0.0
    for name, shape in ahpf.COLUMNS.items():
        col = getattr(tr, name)
        assert col.shape == (500,) + shape, name
        assert col.dtype == (bool if name == "in_contact" else np.float64), name
    assert list(tr.metrics) == ahpf.metrics_keys()
    assert tr.metrics["scenario"] == "S2" and tr.metrics["controller"] == "ahpf"
    assert tr.extra["all_finite"] is True
    assert tr.fault is None and tr.complete
    assert tr.scenario == "S2" and tr.controller == "ahpf"
    assert tr.info["options"]["gains"] == ahpf.DEFAULTS["gains"] == "full-wrench"
    assert tr.tip_error.shape == (500, 3)


def test_trace_columns_match_the_rust_trace():
    assert set(ahpf.COLUMNS) == set(ahpf._ahpf.trace_fields())


#: Measured (S1, AHPF, 10 s, metric window [5, 10] s, the plant's default 2
#: substeps): the tip RMS error and the internal-force RMS error of the default law and of the
#: paper's (at 1 substep the paper's read 0.0457 mm / 0.142 N, at 4 substeps 0.0215 mm /
#: 0.155 N). The bounds below are these figures with a 50 % margin, so a regression of the
#: law or the plant fails the test.
S1_AHPF_MEASURED = {
    "full-wrench": (0.0306, 0.0147),
    "paper": (0.0280, 0.150),
}


@pytest.mark.parametrize("gains", sorted(S1_AHPF_MEASURED))
def test_full_run_meets_the_measured_figures(gains):
    tip_mm, internal_n = S1_AHPF_MEASURED[gains]
    tr = ahpf.Simulation("S1", "ahpf", gains=gains).run()
    m = tr.metrics
    assert len(tr) == 10_000
    assert m["tip_rms_mm"] < 1.5 * tip_mm, m["tip_rms_mm"]
    assert m["internal_force_rms_n"] < 1.5 * internal_n, m["internal_force_rms_n"]
    assert m["tip_tan_rms_mm"] is None  # no contact in S1


def _run_cli(binary, scenario, controller, gains, extra=(), fault_ok=False):
    out = subprocess.run(
        [binary, "run", "--scenario", scenario, "--controller", controller, "--gains", gains,
         "--json", *extra],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == (1 if fault_ok else 0), out.stderr
    lines = [l for l in out.stdout.splitlines() if l.strip()]
    assert len(lines) == 1, out.stdout
    return json.loads(lines[0]), out.stderr


@pytest.mark.parametrize(
    "scenario, controller, gains",
    [("S2", "ahpf", "paper"), ("S3", "chpf", "tuned"), ("S1", "ahpf", "tuned")]
    + [("S3", "ahpf", g) for g in ahpf.GAIN_PRESETS if g not in ("paper", "tuned")],
)
def test_python_run_has_exactly_the_metrics_of_the_cli(ahpf_sim_bin, scenario, controller, gains):
    py = ahpf.Simulation(scenario, controller, gains=gains).run().metrics
    if ahpf_sim_bin is None:
        # No ahpf-sim built from these sources: compare with a second, independent run
        # (the CLI path is the same Rust `Simulation::run`).
        other = ahpf.sweep([dict(scenario=scenario, controller=controller, gains=gains)], 1)[0].metrics
    else:
        other, _ = _run_cli(ahpf_sim_bin, scenario, controller, gains)
    assert list(py) == list(other)
    assert metrics_without_wall(py) == metrics_without_wall(other)
    assert py["tip_rms_mm"] is not None


def test_cli_options_map_to_the_same_run(ahpf_sim_bin):
    if ahpf_sim_bin is None:
        pytest.skip("no ahpf-sim binary built from the current sources (set AHPF_SIM_BIN)")
    cli, _ = _run_cli(ahpf_sim_bin, "S1", "chpf", "paper", ["--substeps", "2", "--duration", "6"])
    py = ahpf.Simulation("S1", "chpf", gains="paper", substeps=2, duration_s=6).run()
    assert metrics_without_wall(py.metrics) == metrics_without_wall(cli)


def test_a_faulting_run_matches_the_cli(ahpf_sim_bin):
    """The raw start step: the run faults out; same metrics and fault as the CLI's."""
    py = ahpf.Simulation("S1", "ahpf", gains="paper", blend=False, duration_s=2).run()
    if ahpf_sim_bin is None:
        other = ahpf.Simulation("S1", "ahpf", gains="paper", blend=False, duration_s=2).run()
        assert metrics_without_wall(py.metrics) == metrics_without_wall(other.metrics)
        assert py.fault == other.fault
        return
    if py.fault is None:
        cli, _ = _run_cli(ahpf_sim_bin, "S1", "ahpf", "paper", ["--raw-step", "--duration", "2"])
    else:
        cli, err = _run_cli(ahpf_sim_bin, "S1", "ahpf", "paper", ["--raw-step", "--duration", "2"],
                            fault_ok=True)
        t, msg = py.fault
        assert f"controller fault at t = {t:.4f} s: {msg.split(' (argument')[0]}" in err
    assert metrics_without_wall(py.metrics) == metrics_without_wall(cli)


def test_step_by_step_then_run_equals_one_run():
    a = ahpf.Simulation("S3", "ahpf", duration_s=0.4)
    samples = [a.step() for _ in range(150)]
    assert a.steps == 150 and a.time_s == pytest.approx(0.15)
    part = a.trace()
    assert len(part) == 150 and part.metrics is None
    ta = a.run()
    tb = ahpf.Simulation("S3", "ahpf", duration_s=0.4).run()
    assert_same_run(ta, tb)
    for k in (0, 149):
        s = samples[k]
        for name in ahpf.COLUMNS:
            assert np.array_equal(np.asarray(s[name]), getattr(tb, name)[k]), name
    assert isinstance(samples[0]["in_contact"], bool) and isinstance(samples[0]["t_s"], float)


def test_a_finished_simulation_cannot_be_reused():
    s = ahpf.Simulation("S1", duration_s=0.01)
    s.run()
    with pytest.raises(RuntimeError, match="finished"):
        s.run()
    with pytest.raises(RuntimeError, match="finished"):
        s.step()


def test_noise_is_seeded_and_deterministic():
    noise = dict(vision_pos_noise_m=1e-4, ft_force_noise_n=0.2, encoder_noise_rad=1e-5, seed=7)
    a = ahpf.Simulation("S2", noise=noise, duration_s=0.3).run()
    b = ahpf.Simulation("S2", noise=noise, duration_s=0.3).run()
    c = ahpf.Simulation("S2", noise=dict(noise, seed=8), duration_s=0.3).run()
    exact = ahpf.Simulation("S2", duration_s=0.3).run()
    assert_same_run(a, b)
    assert not np.array_equal(a.tau, c.tau)
    assert not np.array_equal(a.tau, exact.tau)


def test_plant_overrides_change_the_truth():
    heavy = ahpf.Simulation("S1", plant=dict(object_mass_kg=2.0), duration_s=0.2).run()
    assert heavy.info["options"]["object_mass_kg"] == 2.0
    light = ahpf.Simulation("S1", duration_s=0.2).run()
    assert not np.array_equal(heavy.tau, light.tau)


_BASE = dict(scenario="S2", duration_s=0.2)


@pytest.fixture(scope="module")
def base_run():
    return ahpf.Simulation(**_BASE).run()


def _changed(a, b, column):
    return not np.array_equal(getattr(a, column), getattr(b, column))


@pytest.mark.parametrize(
    "kw, column",
    [
        (dict(substeps=ahpf.DEFAULTS["substeps"] + 1), "q"),
        (dict(solver_iterations=4), "q"),
        (dict(layout="multibody"), "q"),
        (dict(sliding="paper"), "tau"),  # the default law projects s
        (dict(gains={"k_p": 25.0}), "tau"),
        (dict(noise=dict(vision_latency_steps=2)), "tau"),
        (dict(noise=dict(vision_dropouts=[(0.05, 0.08)], vision_pos_noise_m=1e-4)), "tau"),
        (dict(noise=dict(ft_bias=[[0.1, 0, 0], [0, 0, 0]])), "lambda_i_meas"),
    ],
)
def test_every_option_changes_the_run(base_run, kw, column):
    tr = ahpf.Simulation(**dict(_BASE, **kw)).run()
    assert len(tr) == len(base_run) and tr.extra["all_finite"], kw
    assert _changed(tr, base_run, column), kw


def test_blend_options_shape_the_desired_start(base_run):
    short = ahpf.Simulation(**_BASE, blend=0.05).run()
    raw = ahpf.Simulation(**dict(_BASE, duration_s=0.01), blend=False).run()
    # The blend ends at its length: from there on the desired motion is the scenario's own.
    k = 60
    assert not np.allclose(base_run.x_td[k], short.x_td[k])
    assert np.allclose(short.x_td[k], raw.x_td[min(k, len(raw) - 1)]) or len(raw) <= k
    # The raw step starts at the offset trajectory; the blended one at the initial tip pose.
    assert not np.allclose(raw.x_td[0], base_run.x_td[0])
    # At the tip's start pose: exactly under the paper's law; the default law's tare maneuver
    # (before t = 0) ends at rest within a fraction of a millimetre of it.
    paper = ahpf.Simulation(**_BASE, gains="paper").run()
    assert np.allclose(paper.x_td[0], paper.x_t[0], atol=1e-9)
    assert np.allclose(base_run.x_td[0], base_run.x_t[0], atol=5e-4)
    assert short.info["scenario"]["offset_start"] != base_run.info["scenario"]["offset_start"]


def test_set_points_and_heading_hold_reach_the_trace():
    tr = ahpf.Simulation("S2", duration_s=0.2, lambda_id=10.0, lambda_td=4.0,
                         hold_heading_after_s=0.1).run()
    assert np.all(tr.lambda_id == 10.0) and np.all(tr.lambda_td == 4.0)
    late = tr.t_s >= 0.1
    assert np.ptp(tr.x_td[late, 2]) == 0.0
    assert np.ptp(tr.x_td[~late, 2]) > 0.0


def test_retraction_and_stiffness_change_the_contact():
    base = ahpf.Simulation("S2", gains="paper", duration_s=3.0).run()
    tr = ahpf.Simulation("S2", gains="paper", duration_s=3.0, retraction=(2.0, 2.5, 0.01)).run()
    before = tr.t_s < 2.0
    assert np.array_equal(tr.q[before], base.q[before])
    during = (tr.t_s > 2.1) & (tr.t_s < 2.5)
    # The surface moves away 10 mm: under the paper's law the contact is lost while it is
    # away; not without it.
    assert np.all(tr.lambda_t_true[during] == 0.0)
    assert np.all(base.lambda_t_true[during] > 10.0)
    # The default law's guarded approach (the normal target advances while out of contact)
    # finds the retracted surface again before it comes back.
    d = ahpf.Simulation("S2", duration_s=3.0, retraction=(2.0, 2.5, 0.01)).run()
    assert np.any(d.lambda_t_true[(d.t_s > 2.0) & (d.t_s < 2.1)] == 0.0)
    assert np.all(d.lambda_t_true[(d.t_s > 2.45) & (d.t_s < 2.5)] > 10.0)
    soft = ahpf.Simulation("S2", gains="paper", duration_s=3.0,
                           plant=dict(contact_stiffness_n_per_m=10_000.0)).run()
    # Penalty contact: the same force needs (30 kN/m)/(10 kN/m) = 3× the penetration.
    ratio = soft.penetration_m[-500:].mean() / base.penetration_m[-500:].mean()
    assert 2.5 < ratio < 3.5, ratio


def test_a_controller_fault_ends_the_run_cleanly():
    # The controller accepts at most dt = 0.5 ms but the plant runs at 1 ms: every step faults.
    s = ahpf.Simulation("S1", limits={"dt_max_s": 5e-4}, duration_s=0.1)
    with pytest.raises(ahpf.StepError, match="dt") as ei:
        s.step()
    assert ei.value.argument == "dt"
    tr = ahpf.Simulation("S1", gains="paper", limits={"dt_max_s": 5e-4}, duration_s=0.1).run()
    assert len(tr) == 0 and tr.fault is not None
    t, msg = tr.fault
    assert t == 0.0 and "dt" in msg
    # The default law faults in the first period of its tare maneuver, before t = 0.
    d = ahpf.Simulation("S1", limits={"dt_max_s": 5e-4}, duration_s=0.1)
    tare_s = d.info["options"]["controller_config"]["rls"]["tare"]["duration_s"]
    tr = d.run()
    assert len(tr) == 0 and tr.fault is not None and tr.fault[0] == pytest.approx(-tare_s)


@pytest.mark.parametrize(
    "kw, exc, word",
    [
        (dict(scenario="S4"), ValueError, "S4"),
        (dict(controller="pid"), ValueError, "controller"),
        (dict(gains="fast"), ValueError, "gains"),
        (dict(substeps=0), ValueError, "substeps"),
        (dict(substeps=2.5), TypeError, "substeps"),
        (dict(duration_s=-1.0), ValueError, "duration_s"),
        (dict(duration_s=math.inf), ValueError, "duration_s"),
        (dict(duration_s="long"), TypeError, "duration_s"),
        (dict(dt_s=0.0), ValueError, "dt_s"),
        (dict(blend="yes"), TypeError, "blend"),
        (dict(noise=dict(vision_noise=1.0)), ValueError, "vision_noise"),
        (dict(noise=dict(ft_force_noise_n=-1.0)), ValueError, "ft_force_noise_n"),
        (dict(noise=dict(ft_bias=[1.0, 2.0])), ValueError, "ft_bias"),
        (dict(noise=dict(seed=-1)), TypeError, "seed"),
        (dict(noise=[1, 2]), TypeError, "noise"),
        (dict(plant=dict(mass=1.0)), ValueError, "mass"),
        (dict(plant=dict(object_mass_kg=-1.0)), ValueError, "object_mass_kg"),
        (dict(plant=dict(link_masses_kg=[1.0, 0.0, 1.0])), ValueError, "link_masses_kg"),
        (dict(dt_s=0.5), ValueError, "dt_s"),
        (dict(plant=dict(object_mass_kg=math.nan)), ValueError, "object_mass_kg"),
        (dict(retraction=(0.1, 0.2)), ValueError, "retraction"),
        (dict(lambda_id=math.nan), ValueError, "lambda_id"),
        (dict(solver_iterations=0), ValueError, "solver_iterations"),
        (dict(layout="hybrid"), ValueError, "layout"),
    ],
)
def test_bad_options_raise_naming_them(kw, exc, word):
    scenario = kw.pop("scenario", "S1")
    controller = kw.pop("controller", "ahpf")
    with pytest.raises(exc, match=word):
        ahpf.Simulation(scenario, controller, **kw)


def test_bad_mcap_path_type():
    with pytest.raises(TypeError, match="mcap"):
        ahpf.Simulation("S1", duration_s=0.01).run(mcap=3)


def test_unwritable_mcap_path_raises(tmp_path):
    with pytest.raises((OSError, RuntimeError, ValueError)):
        ahpf.Simulation("S1", duration_s=0.01).run(mcap=tmp_path / "no" / "such" / "dir" / "x.mcap")


def test_plant_state_and_estimates():
    s = ahpf.Simulation("S2")
    ps = s.plant_state()
    assert ps["x_e"].shape == (2, 3) and ps["f_e"].shape == (2, 3) and ps["q"].shape == (6,)
    assert s.total_steps == 10_000 and s.steps == 0 and s.dt_s == 1e-3
    assert s.scenario.id == "S2" and s.controller == "ahpf"
    assert set(s.estimates()) == set(ahpf.ESTIMATE_KEYS)
    assert "Simulation" in repr(s)


def test_run_shorthand(tmp_path):
    tr = ahpf.run("S1", "chpf", duration_s=0.05, mcap=tmp_path / "x.mcap")
    assert len(tr) == 50 and (tmp_path / "x.mcap").exists()


def test_trace_helpers(tmp_path):
    tr = ahpf.Simulation("S2", duration_s=0.2).run()
    w = tr.window(0.05, 0.1)
    assert len(w) == 51 and w.t_s[0] == pytest.approx(0.05)
    assert tr.sample(3)["t_s"] == pytest.approx(0.003)
    assert "Trace(" in repr(tr) and "lambda_t_hat" in tr.describe()
    tr.to_npz(tmp_path / "t.npz")
    back = ahpf.Trace.from_npz(tmp_path / "t.npz")
    assert back.equals(tr) and back.metrics == tr.metrics
    with pytest.raises(ValueError, match="columns"):
        ahpf.Trace({"t_s": [0.0]})


@pytest.mark.skipif(ahpf.HAS_LIVE, reason="this build has the live server")
def test_live_without_the_feature_is_a_clear_error():
    with pytest.raises(RuntimeError, match="live"):
        ahpf.Simulation("S1", live="127.0.0.1:0")
