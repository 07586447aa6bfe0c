"""The Controller API: construction, stepping, estimates, and every error path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ahpf
from conftest import step_inputs

ARRAY_ARGS = {
    "q": (6,),
    "qd": (6,),
    "x_e": (2, 3),
    "xd_e": (2, 3),
    "x_t": (3,),
    "xd_t": (3,),
    "f_e": (2, 3),
    "x_td": (3,),
    "xd_td": (3,),
    "xdd_td": (3,),
}
SCALAR_ARGS = ("lambda_id", "lambda_td", "dt")
HYP = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def fresh(**kw) -> ahpf.Controller:
    return ahpf.Controller("ahpf", **kw)


def test_step_returns_six_finite_torques(inputs):
    c = fresh()
    tau = c.step(**inputs)
    assert isinstance(tau, np.ndarray) and tau.shape == (6,) and tau.dtype == np.float64
    assert np.all(np.isfinite(tau))
    assert np.array_equal(c.tau, tau)
    assert c.saturated.shape == (6,) and c.saturated.dtype == bool
    assert c.steps == 1


def test_positional_call_matches_keywords(inputs):
    a, b = fresh(), fresh()
    order = list(ARRAY_ARGS) + ["lambda_id", "lambda_td", "surface", "dt"]
    ta = a.step(*[inputs[k] for k in order])
    tb = b.step(**inputs)
    assert np.array_equal(ta, tb)


def test_estimates_are_attributes_with_shapes(inputs):
    c = fresh()
    c.step(**inputs)
    shapes = {
        "theta_k": (6,), "theta_d": (2, 9), "theta_jod": (14,), "theta_ft": (7,),
        "theta_fi": (7,), "com_eq19": (2,), "com_rls": (2,), "s": (6,), "qd_r": (6,),
        "xd_t_hat": (3,), "rt_jt": (3,), "com_f_hat": (3, 2),
    }
    for name, shape in shapes.items():
        v = getattr(c, name)
        assert v.shape == shape, name
        assert np.all(np.isfinite(v)), name
    for name in ("mass_rls", "inertia_rls", "mass_contact", "lambda_t_hat", "lambda_i", "dl_ft", "dl_fi"):
        assert isinstance(getattr(c, name), float), name
    assert isinstance(c.in_contact, bool)
    est = c.estimates()
    assert list(est) == list(ahpf.ESTIMATE_KEYS)
    for k, v in est.items():
        a = getattr(c, k)
        assert np.array_equal(np.asarray(a), np.asarray(v)), k


def test_initial_estimates_are_the_papers_uncertainty():
    c = fresh()
    assert np.allclose(c.theta_k, 0.8 * np.array([0.4, 0.285, 0.22] * 2))
    assert c.mass_rls == pytest.approx(0.8)
    assert c.steps == 0 and c.tau is None and c.saturated is None


def test_reset_restores_the_initial_state(inputs):
    c = fresh()
    before = c.estimates()
    for _ in range(5):
        c.step(**inputs)
    assert c.steps == 5
    c.reset()
    after = c.estimates()
    for k in before:
        assert np.array_equal(np.asarray(before[k]), np.asarray(after[k])), k


def test_chpf_freezes_the_estimates(inputs):
    c = ahpf.Controller("chpf")
    k0 = c.theta_k.copy()
    for _ in range(20):
        c.step(**inputs)
    assert np.array_equal(c.theta_k, k0)
    assert c.scheme == "chpf"


def test_gains_presets_and_overrides():
    assert fresh().gains["preset"] == ahpf.DEFAULTS["gains"] == "full-wrench"
    t = fresh(gains="tuned").gains
    assert t["preset"] == "tuned" and t["gamma"] == pytest.approx(150.0)
    g = fresh(gains={"k_p": 30.0, "preset": "tuned"}).gains
    assert g["preset"] == "custom" and g["k_p"] == 30.0 and g["gamma"] == pytest.approx(150.0)
    assert set(fresh().gains) == set(ahpf.GAIN_KEYS) | {"preset"}
    assert {"paper", "tuned"} <= set(ahpf.GAIN_PRESETS)
    for p in ahpf.GAIN_PRESETS:
        assert fresh(gains=p).gains["preset"] == p
        assert fresh(gains={"preset": p}).gains["preset"] == p


def test_config_options_are_accepted():
    for kw in (
        dict(sliding="chain_projected"), dict(contact_mass="fixed"),
        dict(limits={"tau_max": 50.0, "dt_max_s": 0.02, "grasp_distance_m": None}),
        dict(limits={"joint_lo": [-3.0] * 6, "tip_distance_m": (0.3, 0.05)}),
        dict(vision_filter=False), dict(vision_filter=0.05),
    ):
        ahpf.Controller("ahpf", **kw)
    c = fresh(limits={"tau_max": 50.0, "grasp_distance_m": None})
    assert np.all(c.limits["tau_max"] == 50.0) and c.limits["grasp_distance_m"] is None
    assert fresh(vision_filter=False).vision_filter is None


@pytest.mark.parametrize("option", ["rt", "feedforward"])
def test_removed_options_are_unknown_keywords(option):
    """R_t = I and the measured-force feedforward are the law: no option selects another."""
    with pytest.raises(TypeError, match=f"unknown field `{option}`"):
        ahpf.Controller("ahpf", **{option: "identity"})


@pytest.mark.parametrize(
    "kw, word",
    [
        (dict(scheme="pid"), "scheme"),
        (dict(gains="fast"), "gains"),
        (dict(gains={"kp": 1.0}), "kp"),
        (dict(gains={"preset": "fast"}), "preset"),
        (dict(gains={"k_p": -1.0}), "k_p"),
        (dict(gains={"k_p": float("nan")}), "k_p"),
        (dict(sliding="projected"), "sliding"),
        (dict(contact_mass="known"), "contact_mass"),
        (dict(limits={"tau": 1.0}), "tau"),
        (dict(limits={"tau_max": [1.0, 2.0]}), "tau_max"),
        (dict(limits={"dt_max_s": 0.0}), "dt_max_s"),
        (dict(vision_filter=-1.0), "vision_filter"),
        (dict(vision_filter=True), "vision_filter"),
    ],
)
def test_bad_config_raises_value_error_naming_it(kw, word):
    scheme = kw.pop("scheme", "ahpf")
    with pytest.raises(ValueError, match=word):
        ahpf.Controller(scheme, **kw)


@pytest.mark.parametrize(
    "kw, word",
    [
        (dict(gains=3), "gains"),
        (dict(gains={"k_p": "big"}), "k_p"),
        (dict(gains={"k_p": True}), "k_p"),
        (dict(limits=[1, 2]), "limits"),
        (dict(limits={"dt_max_s": "x"}), "dt_max_s"),
        (dict(sliding=1), "sliding"),
    ],
)
def test_bad_config_types_raise_type_error_naming_it(kw, word):
    with pytest.raises(TypeError, match=word):
        ahpf.Controller("ahpf", **kw)


def test_scheme_must_be_a_string():
    with pytest.raises(TypeError, match="scheme"):
        ahpf.Controller(1)


def test_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError):
        ahpf.Controller("ahpf", gain="paper")


# --------------------------------------------------------------------------- inputs


def test_lists_ints_strided_and_big_endian_inputs_equal_float64(inputs):
    ref = fresh().step(**inputs)
    as_lists = {k: (np.asarray(v).tolist() if k in ARRAY_ARGS else v) for k, v in inputs.items()}
    assert np.array_equal(fresh().step(**as_lists), ref)
    strided = {}
    for k, v in inputs.items():
        if k in ARRAY_ARGS:
            wide = np.zeros((np.size(v), 2))  # every other element of a C array: stride 16 B
            wide[:, 0] = np.ravel(v)
            view = wide[:, 0].reshape(np.shape(v)) if np.ndim(v) == 1 else np.asfortranarray(v)
            assert not view.flags.c_contiguous or view.ndim == 1
            strided[k] = view
        else:
            strided[k] = v
    assert np.array_equal(fresh().step(**strided), ref)
    negative = {k: (np.ascontiguousarray(np.asarray(v)[::-1])[::-1] if k in ARRAY_ARGS else v)
                for k, v in inputs.items()}
    assert negative["q"].strides[0] < 0
    assert np.array_equal(fresh().step(**negative), ref)
    readonly = {}
    for k, v in inputs.items():
        if k in ARRAY_ARGS:
            v = np.array(v, copy=True)
            v.flags.writeable = False
        readonly[k] = v
    assert np.array_equal(fresh().step(**readonly), ref)
    be = {k: (np.asarray(v).astype(">f8") if k in ARRAY_ARGS else v) for k, v in inputs.items()}
    assert np.array_equal(fresh().step(**be), ref)
    f32 = {k: (np.asarray(v).astype(np.float32) if k in ARRAY_ARGS else v) for k, v in inputs.items()}
    assert np.all(np.isfinite(fresh().step(**f32)))
    ints = dict(inputs, qd=np.zeros(6, dtype=np.int64), xd_td=[0, 0, 0])
    floats = dict(inputs, qd=np.zeros(6), xd_td=np.zeros(3))
    assert np.array_equal(fresh().step(**ints), fresh().step(**floats))


@pytest.mark.parametrize("name", list(ARRAY_ARGS))
def test_wrong_shape_raises_value_error_naming_the_argument(inputs, name):
    bad = np.zeros(7)
    with pytest.raises(ValueError, match=f"`{name}`"):
        fresh().step(**dict(inputs, **{name: bad}))
    with pytest.raises(ValueError, match=f"`{name}`"):
        fresh().step(**dict(inputs, **{name: np.zeros(ARRAY_ARGS[name] + (1,))}))


@pytest.mark.parametrize("name", list(ARRAY_ARGS))
@pytest.mark.parametrize(
    "make",
    [
        lambda s: np.zeros(s, dtype=complex),
        lambda s: np.zeros(s, dtype=bool),
        lambda s: np.full(s, "a"),
        lambda s: np.full(s, None, dtype=object),
        lambda s: "not an array",
        lambda s: {"a": 1},
    ],
    ids=["complex", "bool", "str", "object", "string", "dict"],
)
def test_wrong_dtype_raises_type_error_naming_the_argument(inputs, name, make):
    with pytest.raises(TypeError, match=f"`{name}`"):
        fresh().step(**dict(inputs, **{name: make(ARRAY_ARGS[name])}))


@pytest.mark.parametrize("name", list(ARRAY_ARGS))
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_array_raises_value_error_naming_the_argument(inputs, name, value):
    v = np.array(inputs[name], dtype=float, copy=True)
    v.flat[-1] = value
    c = fresh()
    with pytest.raises(ValueError, match=f"`{name}`"):
        c.step(**dict(inputs, **{name: v}))
    assert c.steps == 0


@pytest.mark.parametrize("name", SCALAR_ARGS)
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_scalar_raises_value_error(inputs, name, value):
    with pytest.raises(ValueError, match=name):
        fresh().step(**dict(inputs, **{name: value}))


@pytest.mark.parametrize("name", SCALAR_ARGS)
def test_non_number_scalar_raises_type_error(inputs, name):
    with pytest.raises(TypeError, match=name):
        fresh().step(**dict(inputs, **{name: "1.0"}))


def test_ragged_list_raises_naming_the_argument(inputs):
    with pytest.raises((ValueError, TypeError), match="`x_e`"):
        fresh().step(**dict(inputs, x_e=[[1, 2, 3], [1, 2]]))


# --------------------------------------------------------------------------- surfaces


def test_surface_forms_are_equivalent(inputs):
    sc = ahpf.Scenario("S2").surface
    p = sc.params
    ref = fresh().step(**inputs)
    for s in (("flat", p["point"], p["normal"]), ["flat", list(p["point"]), tuple(p["normal"])],
              ahpf.Surface.flat(p["point"], p["normal"])):
        assert np.array_equal(fresh().step(**dict(inputs, surface=s)), ref)
    assert sc == ahpf.Surface.flat(p["point"], p["normal"])
    assert sc.kind == "flat"
    d = ahpf.Scenario("S3").surface
    assert d.kind == "disc" and d.params["radius"] == pytest.approx(0.4)
    free = fresh().step(**dict(inputs, surface=None))
    assert np.array_equal(free, fresh().step(**dict(inputs, surface=("none",))))
    assert np.array_equal(free, fresh().step(**dict(inputs, surface=ahpf.Surface.none())))


def test_surface_from_line_and_at():
    s = ahpf.Surface.from_line(0.0, 1.0, 1.0)  # environment y > 1
    pen, n = s.at([0.0, 1.25])
    assert pen == pytest.approx(0.25) and np.allclose(n, [0.0, -1.0])
    assert ahpf.Surface.none().at([0, 0]) is None
    with pytest.raises(ValueError, match="line"):
        ahpf.Surface.from_line(0.0, 0.0, 1.0)


@pytest.mark.parametrize(
    "surface, exc, word",
    [
        (("flat", [0, 0], [0, 2]), ValueError, "surface"),
        (("disc", [0, 0], -1.0), ValueError, "surface"),
        (("disc", [0, 0], math.nan), ValueError, "radius"),
        (("flat", [0, 0]), ValueError, "surface"),
        (("cone", [0, 0], 1.0), ValueError, "surface"),
        (("flat", [0, 0, 0], [0, 1]), ValueError, "point"),
        ("flat", TypeError, "surface"),
        (3.0, TypeError, "surface"),
        ((), TypeError, "surface"),
    ],
)
def test_bad_surface_raises_naming_it(inputs, surface, exc, word):
    with pytest.raises(exc, match=word):
        fresh().step(**dict(inputs, surface=surface))


# --------------------------------------------------------------------------- core step errors


@pytest.mark.parametrize(
    "change, argument, kind",
    [
        (dict(dt=0.0), "dt", "InvalidTimeStep"),
        (dict(dt=1.0), "dt", "InvalidTimeStep"),
        (dict(dt=-1e-3), "dt", "InvalidTimeStep"),
        (dict(q=np.array([7.0, 0, 0, 0, 0, 0])), "q[0]", "JointOutOfRange"),
        (dict(f_e=np.array([[1e4, 0, 0], [0, 0, 0]])), "f_e[0]", "WrenchTooLarge"),
    ],
)
def test_core_rejections_raise_step_error_and_leave_the_state(inputs, change, argument, kind):
    c = fresh()
    c.step(**inputs)
    before = c.estimates()
    with pytest.raises(ahpf.StepError) as ei:
        c.step(**dict(inputs, **change))
    assert isinstance(ei.value, ValueError)
    assert ei.value.argument == argument and ei.value.kind == kind
    assert f"`{argument}`" in str(ei.value)
    after = c.estimates()
    for k in before:
        assert np.array_equal(np.asarray(before[k]), np.asarray(after[k])), k
    c.step(**inputs)  # still usable
    assert c.steps == 2


def test_inconsistent_grasp_is_rejected(inputs):
    x_e = np.array(inputs["x_e"], dtype=float, copy=True)
    x_e[1, 0] += 0.1
    with pytest.raises(ahpf.StepError, match="grasp") as ei:
        fresh().step(**dict(inputs, x_e=x_e))
    assert ei.value.argument == "x_e"


# --------------------------------------------------------------------------- property tests


@HYP
@given(shape=st.lists(st.integers(0, 7), min_size=0, max_size=3), name=st.sampled_from(list(ARRAY_ARGS)))
def test_any_wrong_shape_is_a_value_error(inputs, shape, name):
    shape = tuple(shape)
    if shape == ARRAY_ARGS[name]:
        return
    with pytest.raises(ValueError, match=f"`{name}`"):
        fresh().step(**dict(inputs, **{name: np.zeros(shape)}))


@HYP
@given(
    name=st.sampled_from(list(ARRAY_ARGS)),
    dtype=st.sampled_from(["complex64", "complex128", "bool", "U3", "S3", "O", "datetime64[s]", "timedelta64[s]"]),
)
def test_any_non_real_dtype_is_a_type_error(inputs, name, dtype):
    v = np.zeros(ARRAY_ARGS[name]).astype(dtype) if dtype != "O" else np.full(ARRAY_ARGS[name], object())
    with pytest.raises(TypeError, match=f"`{name}`"):
        fresh().step(**dict(inputs, **{name: v}))


@HYP
@given(
    name=st.sampled_from(list(ARRAY_ARGS)),
    index=st.integers(0, 5),
    value=st.sampled_from([math.nan, math.inf, -math.inf]),
)
def test_any_non_finite_entry_is_a_value_error(inputs, name, index, value):
    v = np.array(inputs[name], dtype=float, copy=True)
    v.flat[index % v.size] = value
    with pytest.raises(ValueError, match=f"`{name}`"):
        fresh().step(**dict(inputs, **{name: v}))


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@HYP
@given(
    name=st.sampled_from(list(ARRAY_ARGS)),
    values=st.lists(finite, min_size=6, max_size=6),
    dt=st.floats(-1.0, 1.0, allow_nan=False),
)
def test_arbitrary_finite_inputs_give_torques_or_a_step_error(inputs, name, values, dt):
    """Garbage but finite input never crashes: finite torques or a clean StepError."""
    v = np.array(values[: int(np.prod(ARRAY_ARGS[name]))]).reshape(ARRAY_ARGS[name])
    c = fresh()
    try:
        tau = c.step(**dict(inputs, **{name: v, "dt": dt}))
    except ahpf.StepError as e:
        assert e.kind in {
            "NonFinite", "InvalidTimeStep", "JointOutOfRange", "GraspInconsistent",
            "TipInconsistent", "WrenchTooLarge", "RateTooLarge", "SurfaceUndefined",
            "PseudoinverseFailed",
            "NonFiniteOutput",
        }
        assert c.steps == 0
    else:
        assert tau.shape == (6,) and np.all(np.isfinite(tau))
        assert np.all(np.abs(tau) <= 100.0 + 1e-9)


# --------------------------------------------------------------------------- closed loop


def test_the_controller_runs_its_tare_then_the_task(inputs):
    """``begin_tare`` makes the next steps track the controller's own tare maneuver (one
    implementation, the core's) for its duration; a rejected step does not advance it; the
    paper law, which identifies nothing, has none."""
    c = fresh()
    duration = c.tare_duration_s
    assert duration is not None and duration > 1.0
    assert not c.tare_active and c.tare_remaining_s == 0.0
    c.begin_tare(start=inputs["x_td"])
    assert c.tare_active
    dt = 0.001
    c.step(**dict(inputs, dt=dt))
    left = c.tare_remaining_s
    assert abs(left - (duration - dt)) < 1e-12
    with pytest.raises(ahpf.StepError):
        c.step(**dict(inputs, dt=-dt))  # the core rejects the period
    assert c.tare_remaining_s == left, "a rejected step leaves the tare where it was"
    steps = 1
    while c.tare_active:
        c.step(**dict(inputs, dt=dt))
        steps += 1
        assert steps <= 2 * round(duration / dt)
    assert steps == round(duration / dt)
    c.end_tare()
    assert not c.tare_active
    with pytest.raises(ValueError, match="tare"):
        ahpf.Controller("ahpf", gains="paper").begin_tare()
    with pytest.raises(ValueError, match="start"):
        c.begin_tare(start=[0.0, np.nan, 0.0])


def test_tare_runs_before_the_scenario_clock():
    """The default law's simulator runs the tare maneuver first: the first sample is still at
    t = 0 on the scenario's clock, with the plant back at rest at its start pose."""
    sim = ahpf.Simulation("S1", duration_s=0.01)
    tare = sim.info["options"]["controller_config"]["rls"]["tare"]
    assert tare is not None and tare["duration_s"] > 0
    start = sim.plant_state()["x_t"]
    s = sim.step()
    assert s["t_s"] == 0.0
    assert np.allclose(s["x_t"], start, atol=2e-4)  # back at the start pose after the tare
    paper = ahpf.Simulation("S1", gains="paper", duration_s=0.01)
    assert paper.info["options"]["controller_config"]["rls"]["tare"] is None


@pytest.mark.parametrize("preset", ahpf.GAIN_PRESETS)
@pytest.mark.parametrize("scheme", ["ahpf", "chpf"])
def test_controller_driven_from_python_equals_the_simulators_controller(preset, scheme):
    """The Controller, fed the plant's exact state and the scenario's reference, computes
    bit for bit the torques the simulator's own controller applied. Where the law tares, the
    simulator runs the controller's tare before t = 0; so does this loop, with the same
    tare (``begin_tare``), on a plant of its own (the same plant, driven by ``apply_torque``)."""
    sim = ahpf.Simulation("S2", scheme, gains=preset, duration_s=0.3)
    sc = sim.scenario
    ctrl = ahpf.Controller(scheme, gains=preset)
    plant = ahpf.Simulation("S2", scheme, gains=preset, duration_s=0.3)
    t0 = 0.0
    if ctrl.tare_duration_s is not None:
        ctrl.begin_tare(start=plant.plant_state()["x_t"])
        t0 = round(ctrl.tare_duration_s / sim.dt_s) * sim.dt_s
        x, xd, xdd = sc.desired(0.0)
        while ctrl.tare_active:
            ps = plant.plant_state()
            tau = ctrl.step(ps["q"], ps["qd"], ps["x_e"], ps["xd_e"], ps["x_t"], ps["xd_t"],
                            ps["f_e"], x, xd, xdd, sc.lambda_id, sc.lambda_td, sc.surface,
                            sim.dt_s)
            plant.apply_torque(tau)
    for k in range(300):
        ps = plant.plant_state()
        x, xd, xdd = sc.desired(ps["t_s"] - t0)
        tau = ctrl.step(ps["q"], ps["qd"], ps["x_e"], ps["xd_e"], ps["x_t"], ps["xd_t"], ps["f_e"],
                        x, xd, xdd, sc.lambda_id, sc.lambda_td, sc.surface, sim.dt_s)
        sample = sim.step()
        assert np.array_equal(tau, sample["tau"]), k
        plant.apply_torque(tau)
    est_sim = sim.estimates()
    for key, v in ctrl.estimates().items():
        assert np.array_equal(np.asarray(v), np.asarray(est_sim[key])), key
    assert ctrl.steps == 300 + round(t0 / sim.dt_s)


def test_scenario_reference():
    sc = ahpf.Scenario("S1")
    x, xd, xdd = sc.desired(0.0)
    assert x.shape == xd.shape == xdd.shape == (3,)
    assert sc.id == "S1" and not sc.has_contact and sc.lambda_td == 0.0 and sc.blend_s == 1.0
    assert ahpf.Scenario("S2", blend=False).blend_s is None
    assert ahpf.Scenario("S3", duration_s=3.0).duration_s == 3.0
    with pytest.raises(ValueError, match="S4"):
        ahpf.Scenario("S4")
    with pytest.raises(ValueError, match="t"):
        sc.desired(math.nan)
    with pytest.raises(ValueError, match="blend"):
        ahpf.Scenario("S1", blend=-1.0)


@pytest.mark.parametrize("where", ["guard", "thread"])
def test_a_rust_panic_becomes_an_internal_error(where):
    with pytest.raises(ahpf.InternalError, match="test panic"):
        ahpf._ahpf._test_panic(where)
    assert issubclass(ahpf.InternalError, RuntimeError)


def test_the_bindings_cover_every_gain_and_limit_of_the_core():
    """Drift check: a gain or limit added to ahpf-core must be settable from Python."""
    cfg = ahpf.Simulation("S1").info["options"]["controller_config"]  # the core's serde form
    expected = set()
    for g, v in cfg["gains"].items():
        if isinstance(v, dict):  # the nested damping and COM gains
            expected |= {f"{g}_{f}" for f in v}
        else:
            expected.add(g)
    assert expected == set(ahpf.GAIN_KEYS)
    assert set(cfg["limits"]) == set(ahpf.Controller().limits)


def test_a_frame_flagged_stale_is_not_a_measurement(inputs):
    """`vision_fresh=False`: the vision filter only predicts, so a wrong repeated pose moves
    nothing; the same pose as a fresh frame does."""
    a, b, c = fresh(), fresh(), fresh()
    for x in (a, b, c):
        x.step(**inputs)
    moved = dict(inputs)
    moved["x_t"] = np.asarray(inputs["x_t"]) + np.array([1e-3, 0.0, 0.0])
    ta = a.step(**moved, vision_fresh=False)
    tb = b.step(**inputs, vision_fresh=False)
    tc = c.step(**moved)
    assert np.array_equal(ta, tb)  # a stale frame's pose is ignored
    assert not np.array_equal(ta, tc)  # the same pose, fresh, is used
