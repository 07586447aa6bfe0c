"""Parallel sweeps in Rust threads equal the sequential runs."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import ahpf
from conftest import assert_same_run, metrics_without_wall

SPECS = [
    dict(scenario="S1", controller="ahpf", duration_s=0.6),
    dict(scenario="S2", controller="chpf", duration_s=0.6, gains="paper"),
    dict(scenario="S3", controller="ahpf", duration_s=0.6, noise=dict(ft_force_noise_n=0.3, seed=3)),
    dict(scenario="S2", controller="ahpf", duration_s=0.6, plant=dict(object_mass_kg=1.3)),
    dict(scenario="S1", controller="chpf", duration_s=0.6, substeps=2, blend=0.5),
]


def test_parallel_sweep_equals_the_sequential_loop():
    sequential = [ahpf.Simulation(**s).run() for s in SPECS]
    parallel = ahpf.sweep(SPECS, threads=3)
    assert len(parallel) == len(SPECS)
    for a, b in zip(sequential, parallel):
        assert_same_run(a, b)
    one_thread = ahpf.sweep(SPECS, threads=1)
    for a, b in zip(sequential, one_thread):
        assert_same_run(a, b)


def test_monte_carlo_over_the_object_mass():
    masses = [0.6, 0.8, 1.0, 1.2, 1.4, 1.6]
    specs = [dict(scenario="S1", duration_s=0.3, plant=dict(object_mass_kg=m)) for m in masses]
    res = ahpf.sweep(specs, keep_traces=False)
    assert [r.info["options"]["object_mass_kg"] for r in res] == masses
    assert all(len(r) == 0 and r.metrics["peak_torque_nm"] > 0 for r in res)
    full = ahpf.sweep(specs[:2])
    for a, b in zip(res[:2], full):
        assert metrics_without_wall(a.metrics) == metrics_without_wall(b.metrics)


def test_progress_is_called_for_every_run():
    calls = []
    ahpf.sweep(SPECS[:3], threads=2, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 3), (2, 3), (3, 3)]


def test_a_progress_exception_stops_the_sweep():
    def boom(done, total):
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        ahpf.sweep(SPECS[:3], threads=1, progress=boom)


def test_the_gil_is_released_while_the_sweep_runs():
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.002)

    t = threading.Thread(target=ticker)
    t.start()
    try:
        start = time.perf_counter()
        ahpf.sweep([dict(scenario="S2", duration_s=2.0)], threads=1)
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if start < x < end]
    # A held GIL would starve the ticker for the whole run.
    assert len(during) >= 0.25 * (end - start) / 0.002 * 0.2


def test_failed_runs_raise_or_are_returned(tmp_path):
    bad = dict(scenario="S1", duration_s=0.05, mcap=str(tmp_path / "missing" / "dir" / "x.mcap"))
    good = dict(scenario="S1", duration_s=0.05)
    with pytest.raises(ahpf.SimulationError, match="sweep run 1"):
        ahpf.sweep([good, bad])
    res = ahpf.sweep([good, bad], on_error="return")
    assert isinstance(res[0], ahpf.Trace) and isinstance(res[1], ahpf.SimulationError)


@pytest.mark.parametrize(
    "specs, threads, exc, word",
    [
        ([dict(scenario="S9")], None, ValueError, "S9"),
        ([dict(scenaro="S1")], None, ValueError, r"specs\[0\].*scenaro"),
        ([dict(scenario="S1"), 3], None, TypeError, r"specs\[1\]"),
        (3, None, TypeError, "specs"),
        ([dict(scenario="S1")], 0, ValueError, "threads"),
        ([dict(scenario="S1")], 1.5, TypeError, "threads"),
    ],
)
def test_bad_sweeps_raise_naming_the_argument(specs, threads, exc, word):
    with pytest.raises(exc, match=word):
        ahpf._ahpf.sweep(specs, threads)


def test_bad_on_error():
    with pytest.raises(ValueError, match="on_error"):
        ahpf.sweep([], on_error="ignore")


def test_empty_sweep():
    assert ahpf.sweep([]) == []
