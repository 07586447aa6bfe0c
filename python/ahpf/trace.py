"""The record of a closed-loop run: one numpy array per signal, plus its metrics.

Every column has the run's samples along axis 0 (one per 1 ms control period by default).
Ground truth from the simulated plant and what the controller measured or estimated are kept
in separate, clearly named columns. Units: m, rad, s, N, N·m, kg.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, Iterator, Mapping, Optional, Tuple, Union

import numpy as np

from . import _ahpf

#: Column name → shape of one sample, in the order of the Rust ``Trace``.
COLUMNS: Dict[str, Tuple[int, ...]] = {name: tuple(shape) for name, shape in _ahpf.TRACE_COLUMNS}

#: Column units and meaning, for plots and ``Trace.describe()`` (from the native module).
DESCRIPTIONS: Dict[str, str] = dict(_ahpf.TRACE_DESCRIPTIONS)


class Trace:
    """A whole run, column-wise: ``trace.q[k]`` is the joint vector of sample ``k``.

    Attributes besides the columns (see :data:`COLUMNS` and :data:`DESCRIPTIONS`):

    * ``metrics``: dict with exactly the keys of ``ahpf-sim run --json`` (None where a
      metric does not apply), or None (a trace of ``Simulation.step`` calls).
    * ``extra``: ``{"com_to_centroid_mm", "all_finite"}`` or None.
    * ``fault``: ``(t_s, message)`` if the controller faulted out, else None.
    * ``info``: the run description (scenario, controller, options) as stored in MCAP files.
    * ``complete``: False when read from a truncated MCAP file.
    """

    # The columns, for type checkers only: the names, shapes and descriptions are the native
    # module's (the Rust sample schema), and `tests/test_columns.py` checks this list against it.
    t_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    x_t: np.ndarray
    x_td: np.ndarray
    xd_t: np.ndarray
    xd_td: np.ndarray
    lambda_id: np.ndarray
    lambda_td: np.ndarray
    lambda_i_true: np.ndarray
    lambda_i_meas: np.ndarray
    internal_other: np.ndarray
    lambda_t_true: np.ndarray
    lambda_t_hat: np.ndarray
    penetration_m: np.ndarray
    normal: np.ndarray
    in_contact: np.ndarray
    dl_ft: np.ndarray
    dl_fi: np.ndarray
    com_true: np.ndarray
    centroid_true: np.ndarray
    com_eq19: np.ndarray
    com_rls: np.ndarray
    mass_rls_kg: np.ndarray
    theta_k: np.ndarray
    theta_d: np.ndarray
    theta_jod: np.ndarray
    theta_ft: np.ndarray
    theta_fi: np.ndarray
    chain_violation_m: np.ndarray
    joints_xy: np.ndarray

    def __init__(
        self,
        columns: Mapping[str, Any],
        *,
        metrics: Optional[Dict[str, Any]] = None,
        extra: Optional[Dict[str, Any]] = None,
        fault: Optional[Tuple[float, str]] = None,
        info: Optional[Dict[str, Any]] = None,
        complete: bool = True,
    ) -> None:
        missing = [c for c in COLUMNS if c not in columns]
        unknown = [c for c in columns if c not in COLUMNS]
        if missing or unknown:
            raise ValueError(
                f"argument `columns`: missing {missing or 'none'}, unknown {unknown or 'none'}"
            )
        n = None
        for name, shape in COLUMNS.items():
            dtype = bool if name == "in_contact" else np.float64
            arr = np.asarray(columns[name], dtype=dtype)
            if n is None:
                n = arr.shape[0] if arr.ndim else 0
            if arr.size == 0:
                arr = arr.reshape((0,) + shape)
            if arr.shape != (n,) + shape:
                raise ValueError(
                    f"argument `columns['{name}']` must have shape {(n,) + shape}, got {arr.shape}"
                )
            object.__setattr__(self, name, arr)
        self.metrics = metrics
        self.extra = extra
        self.fault = tuple(fault) if fault is not None else None
        self.info = info
        self.complete = bool(complete)

    # -- container protocol -------------------------------------------------------------

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def __repr__(self) -> str:
        run = ""
        if self.info:
            run = f"{self.info.get('scenario', {}).get('id', '?')}/{self.info.get('controller', '?')}, "
        span = f"{self.t_s[0]:.3f}–{self.t_s[-1]:.3f} s" if len(self) else "empty"
        fault = f", fault at {self.fault[0]:.4f} s" if self.fault else ""
        return f"Trace({run}{len(self)} samples, {span}{fault})"

    @property
    def columns(self) -> Dict[str, np.ndarray]:
        """Every column by name (the arrays themselves, not copies)."""
        return {name: getattr(self, name) for name in COLUMNS}

    def sample(self, k: int) -> Dict[str, Any]:
        """Sample ``k`` as a dict (floats, a bool and arrays), like ``Simulation.step()``."""
        out: Dict[str, Any] = {}
        for name, shape in COLUMNS.items():
            v = getattr(self, name)[k]
            out[name] = (bool(v) if name == "in_contact" else float(v)) if not shape else v.copy()
        return out

    def samples(self) -> Iterator[Dict[str, Any]]:
        """Every sample in order (see :meth:`sample`)."""
        for k in range(len(self)):
            yield self.sample(k)

    def window(self, t0: float, t1: float) -> "Trace":
        """The samples with ``t0 <= t_s <= t1``, both ends to 1 ns as the metrics' window
        (metrics and info kept)."""
        m = _ahpf.in_window(self.t_s, float(t0), float(t1))
        return Trace(
            {k: v[m] for k, v in self.columns.items()},
            metrics=self.metrics,
            extra=self.extra,
            fault=self.fault,
            info=self.info,
            complete=self.complete,
        )

    def equals(self, other: "Trace") -> bool:
        """Whether every column is equal element for element (NaN equal to NaN)."""
        return len(self) == len(other) and all(
            np.array_equal(a, b, equal_nan=a.dtype != bool)
            for a, b in zip(self.columns.values(), other.columns.values())
        )

    # -- derived signals ----------------------------------------------------------------

    @property
    def scenario(self) -> Optional[str]:
        """``"S1"``, ``"S2"``, ``"S3"`` when known."""
        if self.metrics and self.metrics.get("scenario"):
            return self.metrics["scenario"]
        if self.info:
            return self.info.get("scenario", {}).get("id")
        return None

    @property
    def controller(self) -> Optional[str]:
        """``"ahpf"`` or ``"chpf"`` when known."""
        if self.metrics and self.metrics.get("controller"):
            return self.metrics["controller"]
        if self.info:
            return self.info.get("controller")
        return None

    @property
    def tip_error(self) -> np.ndarray:
        """Desired minus true tip pose (N, 3): x, y in m, heading wrapped to (−π, π] rad."""
        return _ahpf.tip_error(self.x_td, self.x_t)

    @property
    def tip_error_normal_tangential(self) -> np.ndarray:
        """Tip position error along the surface normal and tangent (N, 2), m (zero in S1)."""
        return _ahpf.tip_error_normal_tangential(self.x_td, self.x_t, self.normal)

    @property
    def com_eq19_error_mm(self) -> np.ndarray:
        """Distance of the eq. 19 COM estimate from the true COM (N,), mm."""
        return np.hypot(*(self.com_eq19 - self.com_true).T) * 1e3

    def describe(self) -> str:
        """A table of the columns: name, shape, meaning."""
        rows = [f"{name:<18} {str(getattr(self, name).shape):<14} {DESCRIPTIONS.get(name, '')}"
                for name in COLUMNS]
        return "\n".join(rows)

    def to_npz(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Saves the columns (and metrics/info as JSON) to a ``.npz`` file."""
        np.savez_compressed(
            path,
            **self.columns,
            _meta=np.array(json.dumps({"metrics": self.metrics, "extra": self.extra,
                                       "fault": self.fault, "info": self.info})),
        )

    @classmethod
    def from_npz(cls, path: Union[str, "os.PathLike[str]"]) -> "Trace":
        """Loads a file written by :meth:`to_npz`."""
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["_meta"]))
            cols = {k: z[k] for k in COLUMNS}
        return cls(cols, metrics=meta["metrics"], extra=meta["extra"], fault=meta["fault"],
                   info=meta["info"])


def _num(v: Any) -> float:
    if isinstance(v, str):
        return {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}[v]
    return float(v)


def _nums(v: Any) -> list:
    if isinstance(v, list):
        return [_nums(x) for x in v]
    return _num(v)


def read_mcap_python(path: Union[str, "os.PathLike[str]"]) -> Trace:
    """Reads an ``ahpf-sim`` MCAP trace with the ``mcap`` Python package (no Rust).

    Complete files only (the Rust reader, :func:`read_mcap`, also recovers truncated ones).
    """
    from mcap.reader import make_reader

    per_seq: Dict[int, Dict[str, Any]] = {}
    info = None
    metrics = None
    with open(path, "rb") as f:
        reader = make_reader(f)
        for md in reader.iter_metadata():
            if md.name == "ahpf-sim.run":
                info = {
                    "scenario": json.loads(md.metadata.get("scenario", "null")),
                    "controller": md.metadata.get("controller"),
                    "options": json.loads(md.metadata.get("options", "{}")),
                }
            elif md.name == "ahpf-sim.metrics" and "json" in md.metadata:
                metrics = json.loads(md.metadata["json"])
        # Every message of a sample carries some of the columns (by name) and the sample's
        # sequence number; the scene messages carry none.
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding != "json":
                continue
            obj = json.loads(message.data)
            if not isinstance(obj, dict):
                continue
            row = per_seq.setdefault(message.sequence, {})
            for name in COLUMNS.keys() & obj.keys():
                v = obj[name]
                row[name] = bool(v) if name == "in_contact" else _nums(v)
    seqs = sorted(s for s, row in per_seq.items() if len(row) == len(COLUMNS))
    n = len(seqs)
    cols: Dict[str, Any] = {}
    for name, shape in COLUMNS.items():
        if n:
            cols[name] = np.array([per_seq[s][name] for s in seqs],
                                  dtype=bool if name == "in_contact" else np.float64)
        else:
            cols[name] = np.zeros((0,) + shape, dtype=bool if name == "in_contact" else np.float64)
    return Trace(cols, metrics=metrics, info=info)


def read_mcap(path: Union[str, "os.PathLike[str]"], *, backend: str = "rust") -> Trace:
    """Reads an MCAP trace written by ``ahpf-sim`` or ``Simulation.run(mcap=...)``.

    ``backend="rust"`` (default) uses the simulator's own reader, which also recovers every
    complete sample of a truncated file (``trace.complete`` is then False);
    ``backend="python"`` uses the ``mcap`` package.
    """
    if backend == "rust":
        return _ahpf.read_mcap(os.fspath(path))
    if backend == "python":
        return read_mcap_python(path)
    raise ValueError(f"argument `backend`: unknown value {backend!r} (expected 'rust' or 'python')")
