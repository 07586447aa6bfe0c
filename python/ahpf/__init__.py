"""Adaptive hybrid position/force control (AHPF) of two cooperating planar 3R arms.

The controller and the simulator are Rust (crates ``ahpf-core`` and ``ahpf-sim``); this
package drives them from Python with numpy arrays:

* :class:`Controller` — the AHPF or CHPF law for a plant you bring: ``step(...)`` takes the
  measurement and reference as numpy arrays and returns the joint torques; every estimate is
  an attribute.
* :class:`Simulation` — one of the paper's scenarios (``"S1"`` free space, ``"S2"`` flat
  ceiling, ``"S3"`` disc) closed-loop in the rapier2d plant; ``run()`` returns a
  :class:`Trace` (numpy columns + ``metrics``), ``step()`` goes one period at a time.
* :func:`sweep` — many simulations in parallel Rust threads (the GIL released); results
  equal the sequential ones.
* :func:`read_mcap` — an MCAP trace written by ``ahpf-sim`` back into a :class:`Trace`.
* :mod:`ahpf.figures` — the paper's Figs. 4, 6, 7 and 9, AHPF against CHPF.
* :mod:`ahpf.montecarlo` — the Monte-Carlo sweep over drawn plants and sensor conditions
  (locally or on a Dask cluster), judged against the bars; ``ahpf sweep`` on the command line.
* ``ahpf reproduce`` — the command line: all six runs, MCAPs, figures, metrics.

Units everywhere: m, rad, s, N, N·m, kg. Poses are ``(x, y, θ)`` in the world frame
(gravity along −y); arm 1 comes first in every 6-vector.
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Optional

from . import _ahpf
from ._ahpf import (
    CHANNELS,
    DEFAULTS,
    ESTIMATE_KEYS,
    GAIN_KEYS,
    GAIN_PRESETS,
    HAS_LIVE,
    PACKED_INPUTS,
    PAPER_SYSTEM,
    SPEC_KEYS,
    Controller,
    InternalError,
    Scenario,
    Simulation,
    SimulationError,
    StepError,
    Surface,
    markdown_table,
    metrics_keys,
)
from .trace import COLUMNS, DESCRIPTIONS, Trace, read_mcap

__version__: str = _ahpf.__version__

#: The paper's scenarios.
SCENARIOS = ("S1", "S2", "S3")
#: The two controllers.
CONTROLLERS = ("ahpf", "chpf")


def sweep(
    specs: Iterable[Dict[str, Any]],
    threads: Optional[int] = None,
    *,
    keep_traces: bool = True,
    progress: Any = None,
    on_error: str = "raise",
) -> List[Trace]:
    """Runs many simulations in parallel inside Rust, with the GIL released.

    Each spec is a dict of :class:`Simulation` keyword arguments (``scenario``,
    ``controller``, ``gains``, ``noise``, ``plant``, ``duration_s``, …; see
    :data:`SPEC_KEYS`), plus optionally ``mcap`` (a path to write the run's MCAP trace to).
    Runs are independent and deterministic, so the results equal those of
    ``[Simulation(**s).run() for s in specs]`` (except the wall-clock metric ``wall_s``).

    Args:
        specs: the runs.
        threads: worker threads (default: every core; never more than there are runs).
        keep_traces: False to return only the metrics (empty columns), to save memory in a
            large Monte-Carlo.
        progress: called as ``progress(done, total)`` after each run (in the calling
            thread, with the GIL); an exception it raises stops the sweep.
        on_error: ``"raise"`` (default) raises the first failed run's error;
            ``"return"`` puts the exception object in that run's place.

    Returns:
        One :class:`Trace` per spec, in order.
    """
    return _ahpf.sweep(
        list(specs), threads, keep_traces=keep_traces, progress=progress, on_error=on_error
    )


def run(scenario: str = "S1", controller: str = "ahpf", **options: Any) -> Trace:
    """Shorthand for ``Simulation(scenario, controller, **options).run(mcap=...)``.

    ``options`` may include ``mcap`` (a path) besides the :class:`Simulation` options.
    """
    mcap = options.pop("mcap", None)
    return Simulation(scenario, controller, **options).run(mcap=mcap)


__all__ = [
    "CHANNELS",
    "COLUMNS",
    "CONTROLLERS",
    "Controller",
    "DEFAULTS",
    "DESCRIPTIONS",
    "ESTIMATE_KEYS",
    "GAIN_KEYS",
    "GAIN_PRESETS",
    "HAS_LIVE",
    "InternalError",
    "PACKED_INPUTS",
    "PAPER_SYSTEM",
    "SCENARIOS",
    "SPEC_KEYS",
    "Scenario",
    "Simulation",
    "SimulationError",
    "StepError",
    "Surface",
    "Trace",
    "markdown_table",
    "metrics_keys",
    "read_mcap",
    "run",
    "sweep",
    "__version__",
]
