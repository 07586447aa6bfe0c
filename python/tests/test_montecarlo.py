"""The Monte-Carlo sweep: the command writes its table, CSV and figure; every
failing seed replays its metrics bit for bit; a Dask cluster gives the local results. Short
runs (6 s: metric window [5, 6] s) keep these fast."""

from __future__ import annotations

import csv
import json
import os
import threading
import time

import pytest

from ahpf import _ahpf, montecarlo
from ahpf.cli import main

SHORT = dict(scenarios=["S1", "S2"], duration_s=6.0)
#: A bar no run meets (S1/S2 tip RMS below 1 nm): every run fails it, so failures exist.
IMPOSSIBLE = {"name": "impossible",
              "bars": [{"metric": "tip_rms_mm", "max": 1e-6, "applies": "all"}]}


def test_the_sweep_command_writes_the_table_the_runs_with_their_seeds_and_the_figure(tmp_path):
    out = tmp_path / "mc"
    rc = main(["sweep", "--n", "2", "--seed", "3", "--scenarios", "S1,S2", "--duration", "6",
               "--out", str(out), "--quiet", "--dpi", "40"])
    assert rc == 0
    md = (out / "sweep.md").read_text(encoding="utf-8")
    assert "# Monte-Carlo sweep: 2 draws, master seed 3" in md
    assert "## Success rate against the bars" in md
    assert "## Percentiles (50 / 90 / 99 / max) of each metric" in md
    assert "**S2 AHPF**" in md and "**S1 CHPF**" in md
    assert "| tip RMS mm | 0.2000 |" in md  # the baseline S1 bar beside the S1 percentiles
    with open(out / "runs.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 2 * 2
    seeds = {int(r["seed"]) for r in rows}
    assert seeds == {_ahpf.mc_draw(3, i)["seed"] for i in range(2)}
    assert {(r["scenario"], r["controller"]) for r in rows} == {
        (s, c) for s in ("S1", "S2") for c in ("ahpf", "chpf")}
    failed = [r for r in rows if r["passed"] == "False"]
    lines = (out / "failures.txt").read_text(encoding="utf-8").splitlines()
    assert len(lines) == len(failed)
    assert all("ahpf sweep --replay" in x for x in lines)
    assert (out / "sweep.png").stat().st_size > 10_000
    doc = json.loads((out / "draws.json").read_text(encoding="utf-8"))
    assert doc["seed"] == 3 and len(doc["draws"]) == 2
    again = montecarlo.load(out / "draws.json")
    assert again.markdown() == md
    # The file holds the sweep exactly: the API's run of it equals its JSON round trip.
    api = montecarlo.sweep(2, seed=3, scenarios=["S1", "S2"], duration_s=6.0)
    assert montecarlo.strip_wall(again.draws) == montecarlo.strip_wall(api.draws)


def test_a_failing_seed_replays_its_metrics_bit_for_bit_from_the_api_and_the_command(capsys):
    res = montecarlo.sweep(3, seed=9, bars=IMPOSSIBLE, threads=2, **SHORT)
    fails = res.failures()
    assert len(fails) == 3 * 2 * 2, "every run misses the impossible bar"
    assert all("tip_rms_mm" in f["failures"] for f in fails)
    tip = {k: v for k, v in res.causes().items() if k[2] == "tip_rms_mm"}
    assert tip == {(s, c, "tip_rms_mm"): 3 for s in ("S1", "S2") for c in ("ahpf", "chpf")}
    assert "| S2 CHPF | tip_rms_mm | 3 |" in res.markdown()
    seed = fails[-1]["seed"]
    again = montecarlo.replay(seed, bars=IMPOSSIBLE, threads=1, **SHORT)
    original = [d for d in res.draws if d["draw"]["seed"] == seed]
    assert len(original) == 1
    expect = montecarlo.strip_wall(original)[0]
    got = montecarlo.strip_wall(again.draws)[0]
    assert got["index"] is None and expect["index"] == 2
    assert got["draw"] == expect["draw"]
    assert got["runs"] == expect["runs"]
    # The command replays the same draw and prints the same tip error.
    assert main(["sweep", "--replay", str(seed), "--scenarios", "S1,S2", "--duration", "6"]) == 0
    text = capsys.readouterr().out
    assert f"draw seed {seed}:" in text
    tip = expect["runs"][0]["metrics"]["tip_rms_mm"]
    assert f"{tip:.4f}"[:5] in text


def test_success_rates_and_coverage_count_the_runs():
    res = montecarlo.sweep(2, seed=4, controllers=["ahpf"], scenarios=["S2"], duration_s=6.0)
    rows = res.rows()
    succ = res.success()
    assert succ[("S2", "ahpf")] == (sum(r["passed"] for r in rows), 2)
    cov = res.coverage()[("S2", "ahpf")]
    assert cov["mass"][1] == 2 and cov["com"][1] == 2
    assert cov["mass"][0] == sum(bool(r["mass_in_2sigma"]) for r in rows)
    pct = res.percentiles("S2", "ahpf")["contact_force_rms_n"]
    assert pct[0] <= pct[1] <= pct[2] <= pct[3]
    # Over the runs that have the metric (a run that faulted out has none).
    assert pct[3] == max(r["contact_force_rms_n"] for r in rows
                         if r["contact_force_rms_n"] is not None)


def test_the_layout_option_reaches_the_plant():
    one = dict(seed=4, controllers=["ahpf"], scenarios=["S2"], duration_s=6.0, threads=1)
    a = montecarlo.sweep(1, **one).rows()[0]
    c = montecarlo.sweep(1, layout="multibody", **one).rows()[0]
    assert c["tip_rms_mm"] != a["tip_rms_mm"]
    # The same draw: only the plant's numerical layout differs, not the physics.
    assert abs(a["tip_rms_mm"] - c["tip_rms_mm"]) < 0.1 * c["tip_rms_mm"]


def test_bad_options_are_value_errors_naming_the_option():
    with pytest.raises(ValueError, match="layout"):
        montecarlo.sweep(1, layout="hybrid")
    with pytest.raises(ValueError, match="object_mass_kg"):
        montecarlo.sweep(1, ranges={"object_mass_kg": {"min": 3.0, "max": 1.0}})
    with pytest.raises(ValueError, match="mass"):
        montecarlo.sweep(1, ranges={"mass": 1.0})
    with pytest.raises(ValueError, match="gains"):
        montecarlo.sweep(1, gains="nope")
    with pytest.raises(ValueError, match="duration_s"):
        montecarlo.sweep(1, duration_s=4.0)
    with pytest.raises(ValueError, match="bars"):
        montecarlo.sweep(1, bars="nope")
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--n", "1", "--duration", "4", "--quiet"])
    assert e.value.code == 2


def test_a_dask_cluster_gives_the_local_results():
    distributed = pytest.importorskip("distributed")
    opts = dict(scenarios=["S2"], duration_s=6.0)
    local = montecarlo.sweep(4, seed=5, threads=2, **opts)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        remote = montecarlo.sweep(4, seed=5, scheduler=cluster.scheduler_address, chunk=1, **opts)
    assert [d["index"] for d in remote.draws] == [0, 1, 2, 3]
    assert montecarlo.strip_wall(remote.draws) == montecarlo.strip_wall(local.draws)
    assert remote.markdown().split("wall time")[1].count("|") == \
        local.markdown().split("wall time")[1].count("|")


def test_progress_counts_every_run_and_its_exception_stops_the_sweep():
    calls = []
    montecarlo.sweep(2, seed=2, scenarios=["S1"], duration_s=5.5, threads=2,
                     progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]

    def boom(done, total):
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        montecarlo.sweep(3, seed=2, scenarios=["S1"], duration_s=5.5, threads=1, progress=boom)


def test_the_gil_is_released_while_the_draws_run():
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
        montecarlo.sweep(1, seed=2, scenarios=["S2"], controllers=["ahpf"], duration_s=5.5,
                         threads=1)
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if start < x < end]
    # A held GIL would starve the ticker for the whole run.
    assert len(during) >= 0.25 * (end - start) / 0.002 * 0.2
