"""Keyword options go through serde: misspelt keys name themselves, types and values are
checked where they sit, numpy values are accepted, and the names come from the Rust side."""

from __future__ import annotations

import numpy as np
import pytest

import ahpf


@pytest.mark.parametrize(
    "kw, place",
    [
        (dict(noise=dict(vision_noise=1.0)), "noise"),
        (dict(plant=dict(mass=1.0)), "plant"),
        (dict(gains={"kp": 1.0}), "gains"),
        (dict(limits={"tau": 1.0}), "limits"),
    ],
)
def test_a_misspelt_key_is_a_value_error_naming_it_and_its_place(kw, place):
    (key,) = next(iter(kw.values())).keys()
    with pytest.raises(ValueError, match=rf"argument `{place}\.{key}`: unknown field `{key}`"):
        ahpf.Simulation("S1", **kw)


def test_a_misspelt_key_in_a_sweep_spec_is_a_value_error_naming_the_spec():
    with pytest.raises(ValueError, match=r"specs\[1\]\.duration`: unknown field `duration`"):
        ahpf.sweep([dict(scenario="S1", duration_s=0.01), dict(scenario="S1", duration=0.01)])
    with pytest.raises(ValueError, match=r"specs\[0\]\.noise\.sed`: unknown field `sed`"):
        ahpf.sweep([dict(noise=dict(sed=1))])


def test_a_misspelt_keyword_argument_is_a_type_error_as_in_python():
    with pytest.raises(TypeError, match="scenaro"):
        ahpf.Simulation(scenaro="S2")
    with pytest.raises(TypeError, match="gain"):
        ahpf.Controller("ahpf", gain="paper")
    with pytest.raises(TypeError, match="multiple values"):
        ahpf.Simulation("S1", **{"scenario": "S2"})


@pytest.mark.parametrize(
    "kw, exc, place",
    [
        (dict(noise=dict(seed=1.5)), TypeError, "noise.seed"),
        (dict(noise=dict(vision_latency_steps=True)), TypeError, "noise.vision_latency_steps"),
        (dict(plant=dict(link_masses_kg=[1.0, 2.0])), ValueError, "plant.link_masses_kg"),
        (dict(plant=dict(object_mass_kg=True)), TypeError, "plant.object_mass_kg"),
        (dict(gains={"k_p": True}), TypeError, "gains.k_p"),
        (dict(limits={"tau_max": "big"}), TypeError, "limits.tau_max"),
        (dict(retraction=[0.1, 0.2, float("nan")]), ValueError, "retraction"),
        (dict(substeps=-1), ValueError, "substeps"),
        (dict(substeps=True), TypeError, "substeps"),
    ],
)
def test_a_bad_value_names_its_place(kw, exc, place):
    with pytest.raises(exc, match=f"`{place}`"):
        ahpf.Simulation("S1", **kw)


def test_numpy_values_are_accepted_like_lists():
    a = ahpf.Simulation("S2", duration_s=np.float64(0.05), substeps=np.int64(2),
                        plant=dict(link_masses_kg=np.array([2.0, 1.5, 1.0]),
                                   object_mass_kg=np.float32(1.25)),
                        noise=dict(ft_bias=np.zeros((2, 3)), seed=np.uint64(3)),
                        limits=dict(tau_max=np.full(6, 90.0))).run()
    b = ahpf.Simulation("S2", duration_s=0.05, substeps=2,
                        plant=dict(link_masses_kg=[2.0, 1.5, 1.0], object_mass_kg=1.25),
                        noise=dict(ft_bias=[[0.0] * 3] * 2, seed=3),
                        limits=dict(tau_max=[90.0] * 6)).run()
    assert len(a) == 50 and a.info["options"]["object_mass_kg"] == 1.25
    assert np.array_equal(a.tau, b.tau)


def test_names_are_case_insensitive():
    a = ahpf.Simulation("s2", "AHPF", gains="Paper", sliding="CHAIN_PROJECTED", duration_s=0.02)
    assert a.scenario.id == "S2" and a.controller == "ahpf"
    assert a.info["options"]["controller_config"]["sliding"] == "ChainProjected"
    assert a.info["options"]["controller_config"]["scheme"] == "Ahpf"


def test_spec_keys_are_the_simulation_options():
    assert ahpf.SPEC_KEYS[:2] == ["scenario", "controller"] and "mcap" in ahpf.SPEC_KEYS
    for key in ahpf.SPEC_KEYS:
        if key in ("scenario", "controller", "mcap"):
            continue
        # Every key is accepted (None = default) by Simulation and by sweep.
        ahpf.Simulation("S1", **{key: None, "duration_s": 0.01})
    ahpf.sweep([{k: None for k in ahpf.SPEC_KEYS}])


def test_a_layout_brings_its_own_resolution_unless_one_is_given():
    c = ahpf.Simulation("S1", layout="multibody").info["options"]
    assert (c["plant_layout"], c["substeps"], c["solver_iterations"]) == ("multibody", 2, 8)
    c3 = ahpf.Simulation("S1", layout="multibody", substeps=3).info["options"]
    assert (c3["substeps"], c3["solver_iterations"]) == (3, 8)
    a = ahpf.Simulation("S1", layout="impulse", solver_iterations=30).info["options"]
    assert (a["substeps"], a["solver_iterations"]) == (ahpf.DEFAULTS["substeps"], 30)


def test_the_exported_defaults_are_what_a_run_uses():
    d = ahpf.DEFAULTS
    s = ahpf.Simulation("S2")
    assert s.total_steps == round(d["duration_s"] / d["dt_s"]) and s.dt_s == d["dt_s"]
    opts = s.info["options"]
    assert opts["gains"] == d["gains"]
    assert opts["substeps"] == d["substeps"] and opts["solver_iterations"] == d["solver_iterations"]
    assert opts["plant_layout"] == d["layout"] == "impulse"
    assert opts["dt_s"] == d["dt_s"]
    assert opts["plant_params"]["contact_stiffness_n_per_m"] == d["contact_stiffness_n_per_m"]
    assert s.scenario.blend_s == d["blend_s"]
    assert ahpf.PAPER_SYSTEM["link_lengths_m"] == d["link_lengths_m"]
    assert ahpf.PAPER_SYSTEM["object_mass_kg"] == d["object_mass_kg"]


def test_every_column_has_a_description():
    assert list(ahpf.DESCRIPTIONS) == list(ahpf.COLUMNS)
    assert all(len(v) > 5 for v in ahpf.DESCRIPTIONS.values())
