"""MCAP round trip: the file written while a run goes reads back into the same Trace."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import ahpf
from ahpf.trace import read_mcap_python
from conftest import metrics_without_wall


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    path = tmp_path_factory.mktemp("mcap") / "S2_ahpf.mcap"
    tr = ahpf.Simulation("S2", "ahpf", duration_s=0.5,
                         noise=dict(vision_pos_noise_m=1e-4, seed=1)).run(mcap=path)
    return path, tr


def test_rust_reader_round_trip_is_exact(written):
    path, tr = written
    back = ahpf.read_mcap(path)
    assert isinstance(back, ahpf.Trace) and back.complete
    assert back.equals(tr)
    assert back.metrics == tr.metrics
    assert back.info["controller"] == "ahpf" and back.info["scenario"]["id"] == "S2"


def test_python_reader_agrees(written):
    path, tr = written
    back = read_mcap_python(path)
    assert back.equals(tr)
    assert back.metrics == tr.metrics
    assert ahpf.read_mcap(path, backend="python").equals(tr)


def test_truncated_file_keeps_the_complete_prefix(written, tmp_path):
    path, tr = written
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    back = ahpf.read_mcap(cut)
    assert not back.complete
    assert 0 < len(back) < len(tr)
    n = len(back)
    for name, col in back.columns.items():
        assert np.array_equal(col, getattr(tr, name)[:n], equal_nan=col.dtype != bool), name


def test_step_then_run_writes_the_whole_run(tmp_path):
    s = ahpf.Simulation("S1", "chpf", duration_s=0.2)
    for _ in range(50):
        s.step()
    tr = s.run(mcap=tmp_path / "x.mcap")
    back = ahpf.read_mcap(tmp_path / "x.mcap")
    assert len(back) == 200 and back.equals(tr)


def test_reading_a_cli_trace(ahpf_sim_bin, tmp_path):
    if ahpf_sim_bin is None:
        pytest.skip("no ahpf-sim binary built from the current sources (set AHPF_SIM_BIN)")
    subprocess.run([ahpf_sim_bin, "run", "--scenario", "S3", "--controller", "chpf", "--duration", "0.3",
                    "--gains", "tuned", "--out", str(tmp_path)], check=True, capture_output=True, timeout=300)
    cli = ahpf.read_mcap(tmp_path / "S3_chpf.mcap")
    py = ahpf.Simulation("S3", "chpf", gains="tuned", duration_s=0.3).run()
    assert cli.equals(py)
    assert metrics_without_wall(cli.metrics) == metrics_without_wall(py.metrics)


def test_bad_files(tmp_path):
    with pytest.raises(OSError):
        ahpf.read_mcap(tmp_path / "none.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(ValueError, match="MCAP"):
        ahpf.read_mcap(junk)
    with pytest.raises(ValueError, match="backend"):
        ahpf.read_mcap(junk, backend="c")
