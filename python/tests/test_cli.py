"""The `ahpf` command: `reproduce` writes every file; `run --json` prints the metrics."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import ahpf
from ahpf import cli
from conftest import metrics_without_wall

RUNS = [f"{s}_{c}" for s in ahpf.SCENARIOS for c in ahpf.CONTROLLERS]
FIGS = ["fig4_S1_free_space", "fig6_S2_flat_contact", "fig7_S2_estimates", "fig9_S3_curved_contact"]


def _console_script():
    exe = Path(sys.executable).parent / ("ahpf.exe" if os.name == "nt" else "ahpf")
    return str(exe) if exe.exists() else None


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    script = _console_script()
    cmd = [script] if script else [sys.executable, "-m", "ahpf"]
    proc = subprocess.run(cmd + ["reproduce", "--out", str(out), "--duration", "0.4"],
                          capture_output=True, text=True, timeout=600)
    return out, proc


def test_reproduce_writes_every_file_for_the_paper_law_and_the_default_side_by_side(reproduced):
    out, proc = reproduced
    assert proc.returncode == 0, proc.stderr
    assert cli.REPRODUCED == ("paper", ahpf.DEFAULTS["gains"]) and len(cli.REPRODUCED) == 2
    for p in cli.REPRODUCED:
        d = out / p
        for r in RUNS:
            assert (d / f"{r}.mcap").stat().st_size > 1000, (p, r)
        for f in FIGS:
            data = (d / f"{f}.png").read_bytes()
            assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, (p, f)
        md = (d / "metrics.md").read_text()
        assert md.count("| S") == 6 and f"- gains: `{p}`" in md
        metrics = json.loads((d / "metrics.json").read_text())
        assert [(m["scenario"], m["controller"]) for m in metrics] == [
            (s, c) for s in ahpf.SCENARIOS for c in ahpf.CONTROLLERS
        ]
        for m in metrics:
            assert list(m) == ahpf.metrics_keys()
    for s in ahpf.SCENARIOS:
        data = (out / f"compare_{s}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, s
    # The side-by-side table: one row per scenario, controller and preset, with the
    # metrics of that preset's own run.
    md = (out / "metrics.md").read_text()
    rows = [l for l in md.splitlines() if l.startswith("| S")]
    assert len(rows) == 12
    for p in cli.REPRODUCED:
        s2c = json.loads((out / p / "metrics.json").read_text())[3]
        row = next(l for l in rows if l.startswith(f"| S2 | CHPF | {p} |"))
        cells = [c.strip() for c in row.strip("|").split("|")][3:]
        assert cells == [cli._cell(s2c[k]) for k, _ in cli.SIDE_BY_SIDE], row
    assert "simulating" in proc.stderr  # the progress bar


def test_reproduce_with_one_preset_writes_into_the_directory_itself(tmp_path):
    assert cli.main(["reproduce", "--out", str(tmp_path), "--gains", "paper", "--duration", "0.05",
                     "--no-figures", "--quiet"]) == 0
    assert (tmp_path / "S1_ahpf.mcap").exists() and not (tmp_path / "paper").exists()
    assert not list(tmp_path.glob("compare_*.png"))
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert len(metrics) == 6
    md = (tmp_path / "metrics.md").read_text()
    assert (f"- plant layout {ahpf.DEFAULTS['layout']}: 1 substep × "
            f"{ahpf.DEFAULTS['solver_iterations']} solver iterations") in md


def test_reproduce_reports_the_plant_resolution_a_layout_brings(tmp_path):
    assert cli.main(["reproduce", "--out", str(tmp_path), "--gains", "paper", "--duration", "0.05",
                     "--no-figures", "--quiet", "--layout", "multibody"]) == 0
    md = (tmp_path / "metrics.md").read_text()
    assert "- plant layout multibody: 2 substeps × 8 solver iterations" in md
    info = ahpf.read_mcap(tmp_path / "S1_ahpf.mcap").info["options"]
    assert (info["plant_layout"], info["substeps"], info["solver_iterations"]) == (
        "multibody", 2, 8)


def test_reproduced_traces_read_back_and_match_the_metrics(reproduced):
    out, _ = reproduced
    for p in cli.REPRODUCED:
        metrics = json.loads((out / p / "metrics.json").read_text())
        for r, m in zip(RUNS, metrics):
            tr = ahpf.read_mcap(out / p / f"{r}.mcap")
            assert len(tr) == 400 and tr.complete
            assert tr.metrics == m


def test_reproduce_equals_independent_runs(reproduced):
    out, _ = reproduced
    for p in cli.REPRODUCED:
        metrics = json.loads((out / p / "metrics.json").read_text())
        m0 = ahpf.Simulation("S2", "chpf", gains=p, duration_s=0.4).run().metrics
        assert metrics_without_wall(metrics[3]) == metrics_without_wall(m0)
    # The default is the default law.
    m0 = ahpf.Simulation("S2", "chpf", duration_s=0.4).run().metrics
    m1 = json.loads((out / ahpf.DEFAULTS["gains"] / "metrics.json").read_text())[3]
    assert metrics_without_wall(m1) == metrics_without_wall(m0)


def test_figures_command_redraws_from_the_mcaps(reproduced, tmp_path):
    out, _ = reproduced
    assert cli.main(["figures", str(out / "paper"), "--out", str(tmp_path)]) == 0
    for f in FIGS:
        assert (tmp_path / f"{f}.png").exists()


def test_run_json_prints_the_metrics(capsys, tmp_path):
    assert cli.main(["run", "--scenario", "s1", "--controller", "CHPF", "--duration", "0.2", "--json",
                     "--mcap", str(tmp_path / "r.mcap")]) == 0
    line = capsys.readouterr().out.strip()
    m = json.loads(line)
    assert list(m) == ahpf.metrics_keys()
    py = ahpf.Simulation("S1", "chpf", duration_s=0.2).run().metrics
    assert metrics_without_wall(m) == metrics_without_wall(py)
    assert (tmp_path / "r.mcap").exists()


def test_run_layout_reaches_the_simulation(capsys):
    assert cli.main(["run", "--scenario", "s1", "--controller", "chpf", "--duration", "0.2",
                     "--json", "--layout", "multibody"]) == 0
    m = json.loads(capsys.readouterr().out.strip())
    py = ahpf.Simulation("S1", "chpf", duration_s=0.2, layout="multibody").run().metrics
    assert metrics_without_wall(m) == metrics_without_wall(py)
    c = ahpf.Simulation("S1", "chpf", duration_s=0.2).run().metrics
    assert metrics_without_wall(m) != metrics_without_wall(c)


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["reproduce", "--gains", "fast"],
        ["reproduce", "--duration", "-1"],
        ["reproduce", "--duration", "x"],
        ["reproduce", "--threads", "0"],
        ["run", "--scenario", "S4", "--controller", "ahpf"],
        ["run", "--scenario", "S1", "--controller", "ahpf", "--layout", "hybrid"],
        ["sweep", "--layout", "hybrid"],
        ["frobnicate"],
    ],
)
def test_bad_arguments_exit_2(argv, capsys):
    try:
        rc = cli.main(argv)
    except SystemExit as e:
        rc = e.code
    assert rc == 2


def test_help_mentions_every_command(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = capsys.readouterr().out
    for word in ("reproduce", "run", "figures"):
        assert word in text


def test_figures_command_without_traces(tmp_path, capsys):
    assert cli.main(["figures", str(tmp_path)]) == 1
