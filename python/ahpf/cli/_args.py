"""Argument types and run defaults shared by the ``ahpf`` subcommands."""

from __future__ import annotations

import argparse
import sys
from typing import Any, Dict, Optional

from .. import CONTROLLERS, SCENARIOS, _ahpf

RUNS = [(s, c) for s in SCENARIOS for c in CONTROLLERS]

#: The run defaults of the simulator (``ahpf._ahpf.DEFAULTS``).
DEFAULTS = _ahpf.DEFAULTS

#: The presets ``ahpf reproduce`` runs by default: the paper's law and the default law.
REPRODUCED = tuple(dict.fromkeys(("paper", DEFAULTS["gains"])))


def _window() -> str:
    t0, t1 = DEFAULTS["metric_window_s"]
    return f"[{t0:g}, {t1:g}] s"


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"`{text}` is not a number") from None
    top = DEFAULTS["max_duration_s"]
    if not (v > 0 and v <= top):
        raise argparse.ArgumentTypeError(f"{v} is out of range (0 to {top:g} s)")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"`{text}` is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v} must be >= 1")
    return v


def _spec(args: argparse.Namespace, scenario: str, controller: str,
          gains: Optional[str] = None) -> Dict[str, Any]:
    spec: Dict[str, Any] = {"scenario": scenario, "controller": controller,
                            "gains": gains if gains is not None else args.gains}
    if args.duration is not None:
        spec["duration_s"] = args.duration
    if args.substeps is not None:
        spec["substeps"] = args.substeps
    if args.layout is not None:
        spec["layout"] = args.layout
    if args.raw_step:
        spec["blend"] = False
    return spec


def _progress(total: int, desc: str, quiet: bool, unit: str = "run") -> Any:
    if quiet:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=True)




def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"`{text}` is not an integer") from None
    if v < 0 or v >= 2**64:
        raise argparse.ArgumentTypeError(f"{v} must be in [0, 2^64)")
    return v
