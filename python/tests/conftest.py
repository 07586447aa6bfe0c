"""Shared fixtures: a consistent controller input (the paper system at t = 0) and the
location of the ``ahpf-sim`` binary, if one was built from the current sources."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Dict, Optional

import numpy as np
import pytest

import ahpf

REPO = Path(__file__).resolve().parents[2]


def step_inputs(scenario: str = "S2", t: float = 0.0) -> Dict[str, object]:
    """The keyword arguments of ``Controller.step`` for the paper system at rest at t = 0,
    following ``scenario``'s reference (exact sensors)."""
    sim = ahpf.Simulation(scenario, "ahpf")
    ps = sim.plant_state()
    sc = ahpf.Scenario(scenario)
    x, xd, xdd = sc.desired(t)
    return dict(
        q=ps["q"], qd=ps["qd"], x_e=ps["x_e"], xd_e=ps["xd_e"], x_t=ps["x_t"], xd_t=ps["xd_t"],
        f_e=ps["f_e"], x_td=x, xd_td=xd, xdd_td=xdd, lambda_id=sc.lambda_id,
        lambda_td=sc.lambda_td, surface=sc.surface, dt=1e-3,
    )


@pytest.fixture(scope="session")
def inputs() -> Dict[str, object]:
    return step_inputs()


def _newest_source_mtime() -> float:
    newest = 0.0
    for crate in ("ahpf-core", "ahpf-sim"):
        for root in (REPO / "crates" / crate / "src", REPO / "crates" / crate):
            if not root.exists():
                continue
            pattern = "**/*.rs" if root.name == "src" else "Cargo.toml"
            for p in root.glob(pattern):
                newest = max(newest, p.stat().st_mtime)
    return newest


def find_ahpf_sim() -> Optional[str]:
    """``$AHPF_SIM_BIN``, else ``target/release/ahpf-sim`` of this checkout if it is newer
    than every source file of ahpf-core and ahpf-sim (a stale binary would compare an old
    simulator with the new one), else ``ahpf-sim`` on PATH under the same condition."""
    env = os.environ.get("AHPF_SIM_BIN")
    if env:
        return env
    newest = _newest_source_mtime()
    candidates = [REPO / "target" / "release" / "ahpf-sim"]
    for var in ("CARGO_TARGET_DIR",):
        if os.environ.get(var):
            candidates.insert(0, Path(os.environ[var]) / "release" / "ahpf-sim")
    on_path = shutil.which("ahpf-sim")
    if on_path:
        candidates.append(Path(on_path))
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK) and c.stat().st_mtime >= newest:
            return str(c)
    return None


@pytest.fixture(scope="session")
def ahpf_sim_bin() -> Optional[str]:
    return find_ahpf_sim()


def metrics_without_wall(m):
    return {k: v for k, v in m.items() if k != "wall_s"}


def assert_same_run(a: "ahpf.Trace", b: "ahpf.Trace") -> None:
    """Equal metrics (except the wall-clock time) and equal traces, element for element."""
    assert metrics_without_wall(a.metrics) == metrics_without_wall(b.metrics)
    assert a.fault == b.fault
    assert len(a) == len(b)
    for name, col in a.columns.items():
        other = getattr(b, name)
        assert col.dtype == other.dtype, name
        assert np.array_equal(col, other, equal_nan=col.dtype != bool), name
