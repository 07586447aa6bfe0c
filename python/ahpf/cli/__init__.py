"""The ``ahpf`` command.

``ahpf reproduce [--out DIR] [--gains PRESET ...]`` runs the paper's three scenarios with
both controllers (six runs per preset, in parallel Rust threads). By default it runs two
presets side by side, ``paper`` (the paper's law as published) and the simulator's default
law (``full-wrench``); with one preset it writes into DIR, with several into DIR/<preset>:

* ``S1_ahpf.mcap`` … ``S3_chpf.mcap`` — one MCAP trace per run (the simulator's writer;
  open them in Foxglove, or read them back with ``ahpf.read_mcap``);
* ``fig4_S1_free_space.png``, ``fig6_S2_flat_contact.png``, ``fig7_S2_estimates.png``,
  ``fig9_S3_curved_contact.png`` — the paper's figures, AHPF against CHPF;
* ``metrics.json`` — a list of six objects with exactly the keys of ``ahpf-sim run --json``;
* ``metrics.md`` — the same as a Markdown table, with the run settings.

With several presets DIR also gets ``compare_S1.png`` … ``compare_S3.png`` (every preset's
AHPF and CHPF in one figure per scenario) and ``metrics.md`` with the presets side by side.

``ahpf run`` runs one scenario; ``ahpf figures DIR`` redraws the figures from the MCAP files
in DIR. ``ahpf sweep --n N --seed S [--out DIR]`` is the Monte-Carlo sweep
(:mod:`ahpf.montecarlo`): N drawn plants and sensor conditions, every scenario with AHPF and
CHPF, locally or on a Dask cluster (``--scheduler tcp://host:port``); ``ahpf sweep --replay
SEED`` runs one draw again from the seed the sweep printed. Exit status: 0 on success, 1 if a run faulted or failed, 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

from .. import (
    CONTROLLERS,
    GAIN_PRESETS,
    SCENARIOS,
    Simulation,
    __version__,
    markdown_table,
    read_mcap,
    sweep,
)
from ..trace import Trace
from ._args import (
    DEFAULTS,
    REPRODUCED,
    RUNS,
    _positive_float,
    _positive_int,
    _progress,
    _spec,
    _window,
)
from ._report import SIDE_BY_SIDE, _cell, _compare_md, _metrics_md, _write
from ._sweep import _sweep_parser, run_sweep

__all__ = ["DEFAULTS", "REPRODUCED", "RUNS", "SIDE_BY_SIDE", "main", "reproduce", "run_one",
           "run_sweep", "figures_from_dir"]

def _common(p: argparse.ArgumentParser, several: bool = False) -> None:
    if several:
        p.add_argument("--gains", choices=tuple(GAIN_PRESETS), nargs="+",
                       default=list(REPRODUCED), metavar="PRESET",
                       help="controller presets to run side by side, as `ahpf-sim --gains` "
                            f"(one of {', '.join(GAIN_PRESETS)}; default: "
                            f"{' '.join(REPRODUCED)})")
    else:
        p.add_argument("--gains", choices=tuple(GAIN_PRESETS), default=DEFAULTS["gains"],
                       help="controller preset, as `ahpf-sim --gains` (default: "
                            f"{DEFAULTS['gains']}; `paper` is the paper's law)")
    p.add_argument("--duration", type=_positive_float, default=None, metavar="S",
                   help=f"run length in seconds (default: the scenario's, "
                        f"{DEFAULTS['duration_s']:g} s; the metric window is {_window()}, so "
                        "shorter runs leave most metrics empty)")
    p.add_argument("--substeps", type=_positive_int, default=None, metavar="N",
                   help=f"physics substeps per {DEFAULTS['dt_s'] * 1e3:g} ms control period "
                        f"(default: the layout's, {DEFAULTS['substeps']} in "
                        f"{DEFAULTS['layout']})")
    p.add_argument("--layout", choices=("multibody", "impulse"), default=None,
                   help=f"the plant's joint layout, at its own default resolution (default: "
                        f"{DEFAULTS['layout']}: every joint an impulse joint; multibody: layout C, "
                        "see docs/performance.md)")
    p.add_argument("--raw-step", action="store_true",
                   help="apply the trajectories' start offsets as a raw step at t = 0 "
                        f"(default: blended in over {DEFAULTS['blend_s']:g} s)")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="ahpf",
        description="Adaptive hybrid position/force control of two planar arms: the paper's "
                    "simulations, figures and metrics.",
    )
    p.add_argument("--version", action="version", version=f"ahpf {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser("reproduce", help="all six runs (S1-S3 x AHPF/CHPF): MCAPs, figures, metrics",
                       description="Runs S1, S2, S3 with AHPF and CHPF and writes one MCAP per "
                                   "run, the paper's figures as PNG, metrics.md and metrics.json.")
    r.add_argument("--out", default="out", metavar="DIR",
                   help="output directory (default: ./out)")
    _common(r, several=True)
    r.add_argument("--threads", type=_positive_int, default=None, metavar="N",
                   help="parallel runs (default: every core)")
    r.add_argument("--dpi", type=_positive_int, default=120, help="PNG resolution (default 120)")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no table")

    one = sub.add_parser("run", help="one scenario with one controller")
    one.add_argument("--scenario", required=True, type=str.upper, choices=SCENARIOS)
    one.add_argument("--controller", required=True, type=str.lower, choices=CONTROLLERS)
    _common(one)
    one.add_argument("--mcap", default=None, metavar="PATH", help="write the MCAP trace here")
    one.add_argument("--json", action="store_true",
                     help="print the metrics as one JSON line (as ahpf-sim run --json)")

    _sweep_parser(sub)

    f = sub.add_parser("figures", help="redraw the figures from the MCAP files in a directory")
    f.add_argument("dir", metavar="DIR", help="directory with S1_ahpf.mcap … S3_chpf.mcap")
    f.add_argument("--out", default=None, metavar="DIR", help="where to write (default: DIR)")
    f.add_argument("--dpi", type=_positive_int, default=120)
    return p


def _figures(runs: Dict[Any, Trace], out: str, dpi: int, quiet: bool) -> List[str]:
    from .. import figures as figs

    written: List[str] = []
    fbar = None if quiet else _progress(len(figs.FIGURES), "figures", False, unit="figure")
    for name in figs.FIGURES:
        written += figs.save_all(runs, out, dpi=dpi, names=[name])
        if fbar is not None:
            fbar.update(1)
    if fbar is not None:
        fbar.close()
    return written


def reproduce(args: argparse.Namespace) -> int:
    out = args.out
    presets = list(dict.fromkeys(args.gains))
    several = len(presets) > 1
    dirs = {p: os.path.join(out, p) if several else out for p in presets}
    specs = []
    for p in presets:
        os.makedirs(dirs[p], exist_ok=True)
        for s, c in RUNS:
            spec = _spec(args, s, c, gains=p)
            spec["mcap"] = os.path.join(dirs[p], f"{s}_{c}.mcap")
            specs.append(spec)
    start = time.perf_counter()
    bar = _progress(len(specs), "simulating", args.quiet)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.update(done - bar.n)

    try:
        flat = sweep(specs, args.threads, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    by_preset = {p: flat[k * len(RUNS):(k + 1) * len(RUNS)] for k, p in enumerate(presets)}
    figures: Dict[str, List[str]] = {p: [] for p in presets}
    compare: List[str] = []
    if not args.no_figures:
        for p in presets:
            figures[p] = _figures(dict(zip(RUNS, by_preset[p])), dirs[p], args.dpi, args.quiet)
        if several:
            from .. import figures as figs

            for sc in SCENARIOS:
                runs = {(p, c): by_preset[p][RUNS.index((sc, c))]
                        for p in presets for c in CONTROLLERS}
                path = os.path.join(out, f"compare_{sc}.png")
                figs.comparison(sc, runs).savefig(path, dpi=args.dpi)
                compare.append(path)
    elapsed = time.perf_counter() - start
    for p in presets:
        with open(os.path.join(dirs[p], "metrics.json"), "w", encoding="utf-8") as f:
            json.dump([r.metrics for r in by_preset[p]], f, indent=2)
            f.write("\n")
        _write(os.path.join(dirs[p], "metrics.md"),
               _metrics_md(args, p, by_preset[p], figures[p], elapsed))
    if several:
        _write(os.path.join(out, "metrics.md"), _compare_md(args, by_preset, compare, elapsed))
    failed = False
    for p in presets:
        for (s, c), r in zip(RUNS, by_preset[p]):
            if r.fault:
                print(f"ahpf: {p} {s}/{c}: controller fault at t = {r.fault[0]:.4f} s: "
                      f"{r.fault[1]}", file=sys.stderr)
                failed = True
    if not args.quiet:
        for p in presets:
            if several:
                print(f"\n## {p}\n")
            print(markdown_table([r.metrics for r in by_preset[p]]), end="")
        n_fig = sum(len(v) for v in figures.values()) + len(compare)
        print(f"\nwrote {len(specs)} MCAP traces, {n_fig} figures, metrics.md and "
              f"metrics.json to {out} in {elapsed:.1f} s")
    return 1 if failed else 0


def run_one(args: argparse.Namespace) -> int:
    spec = _spec(args, args.scenario, args.controller)
    spec.pop("scenario")
    spec.pop("controller")
    trace = Simulation(args.scenario, args.controller, **spec).run(mcap=args.mcap)
    if args.json:
        print(json.dumps(trace.metrics, separators=(",", ":")))
    else:
        print(markdown_table([trace.metrics]), end="")
    if trace.fault:
        print(f"ahpf: controller fault at t = {trace.fault[0]:.4f} s: {trace.fault[1]}",
              file=sys.stderr)
        return 1
    return 0


def figures_from_dir(args: argparse.Namespace) -> int:
    from .. import figures as figs

    runs = {}
    for s, c in RUNS:
        path = os.path.join(args.dir, f"{s}_{c}.mcap")
        if os.path.exists(path):
            runs[(s, c)] = read_mcap(path)
    if not runs:
        print(f"ahpf: no S?_ahpf.mcap / S?_chpf.mcap files in {args.dir}", file=sys.stderr)
        return 1
    written = figs.save_all(runs, args.out or args.dir, dpi=args.dpi)
    for p in written:
        print(p)
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``ahpf`` console script."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        if args.command == "reproduce":
            return reproduce(args)
        if args.command == "run":
            return run_one(args)
        if args.command == "sweep":
            return run_sweep(args)
        return figures_from_dir(args)
    except KeyboardInterrupt:
        print("ahpf: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError, RuntimeError) as e:
        print(f"ahpf: {e}", file=sys.stderr)
        return 1


