"""``ahpf sweep``: the Monte-Carlo sweep's subcommand (:mod:`ahpf.montecarlo`)."""

from __future__ import annotations

import argparse
import json
import os
from typing import Any, List, Sequence

from .. import CONTROLLERS, GAIN_PRESETS, SCENARIOS, _ahpf, markdown_table
from ._args import DEFAULTS, _nonneg_int, _positive_float, _positive_int, _progress, _window


def _sweep_duration(text: str) -> float:
    v = _positive_float(text)
    t0 = DEFAULTS["metric_window_s"][0]
    if v <= t0:
        raise argparse.ArgumentTypeError(f"{v} must exceed {t0:g} s (the metric window's start)")
    return v


def _names(allowed: Sequence[str], case: Any) -> Any:
    def parse(text: str) -> List[str]:
        out = [case(x.strip()) for x in text.split(",") if x.strip()]
        bad = [x for x in out if x not in allowed]
        if bad or not out:
            raise argparse.ArgumentTypeError(
                f"`{text}`: expected a comma-separated list of {', '.join(allowed)}")
        return out
    return parse


def _sweep_parser(sub: Any) -> None:
    from ..montecarlo import BAR_NAMES

    w = sub.add_parser(
        "sweep", help="Monte-Carlo sweep: drawn plants and sensors, AHPF and CHPF, against the bars",
        description="Draws N plants and sensor conditions from the default ranges (object "
                    "mass 0.5-3 kg, inertia x0.5-3, COM up to 40 mm off, link masses x0.6-1.5, "
                    "K_t 10-100 kN/m, noise 0-2x the standard levels, F/T bias up to 2 N / 0.2 N m per "
                    "wrist, vision latency 0-3 periods), runs each in every scenario with AHPF "
                    "and CHPF, and writes sweep.md (success rates, percentiles, failing seeds), "
                    "runs.csv, draws.json, failures.txt and sweep.png into DIR.")
    w.add_argument("--n", type=_nonneg_int, default=200, help="number of draws (default 200)")
    w.add_argument("--seed", type=_nonneg_int, default=1, help="master seed (default 1)")
    w.add_argument("--out", default="out-sweep", metavar="DIR",
                   help="output directory (default ./out-sweep)")
    w.add_argument("--gains", choices=tuple(GAIN_PRESETS), default="full-wrench",
                   help="the law's preset (default: full-wrench, the default law)")
    w.add_argument("--bars", choices=BAR_NAMES, default="baseline",
                   help="bars each run is judged against (default: baseline)")
    w.add_argument("--scenarios", type=_names(SCENARIOS, str.upper), default=list(SCENARIOS),
                   metavar="S1,S2,S3", help="scenarios (default all three)")
    w.add_argument("--controllers", type=_names(CONTROLLERS, str.lower),
                   default=list(CONTROLLERS), metavar="ahpf,chpf",
                   help="controllers (default both)")
    w.add_argument("--duration", type=_sweep_duration, default=10.0, metavar="S",
                   help=f"run length, > {DEFAULTS['metric_window_s'][0]:g} s (default 10; the "
                        f"metric window is {_window()})")
    w.add_argument("--substeps", type=_positive_int, default=None, metavar="N",
                   help=f"physics substeps per period (default: the layout's, "
                        f"{DEFAULTS['substeps']} in {DEFAULTS['layout']})")
    w.add_argument("--layout", choices=("multibody", "impulse"), default=None,
                   help=f"the plant's joint layout (default {DEFAULTS['layout']})")
    w.add_argument("--ranges", default=None, metavar="FILE",
                   help="JSON file overriding some ranges, e.g. {\"ft_bias_force_max_n\": 0} "
                        "(keys: ahpf.montecarlo.RANGES)")
    w.add_argument("--threads", type=_positive_int, default=None, metavar="K",
                   help="local worker threads (default: every core)")
    w.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask distributed cluster (e.g. tcp://10.0.0.5:8786) instead "
                        "of locally; results are identical")
    w.add_argument("--chunk", type=_positive_int, default=4, metavar="N",
                   help="draws per cluster task (default 4)")
    w.add_argument("--replay", type=_nonneg_int, default=None, metavar="SEED",
                   help="run the single draw with this draw seed (as the sweep printed it) and "
                        "print its metrics and failures; writes nothing")
    w.add_argument("--dpi", type=_positive_int, default=120, help="PNG resolution (default 120)")
    w.add_argument("--no-figure", action="store_true", help="skip sweep.png")
    w.add_argument("--quiet", action="store_true", help="no progress bar, no table")


def run_sweep(args: argparse.Namespace) -> int:
    from .. import montecarlo

    ranges = None
    if args.ranges is not None:
        with open(args.ranges, encoding="utf-8") as f:
            ranges = json.load(f)
    common = dict(ranges=ranges, gains=args.gains, controllers=args.controllers,
                  scenarios=args.scenarios, duration_s=args.duration, substeps=args.substeps,
                  bars=args.bars, layout=args.layout)
    if args.replay is not None:
        res = montecarlo.replay(args.replay, threads=args.threads, **common)
        d = res.draws[0]
        print(f"draw seed {args.replay}: {_ahpf.mc_draw(args.replay, None, {'ranges': ranges} if ranges else None)['describe']}")
        print(markdown_table([r["metrics"] for r in d["runs"] if r["metrics"]]), end="")
        for r in d["runs"]:
            status = "pass" if not r["failures"] else "FAIL: " + "; ".join(f["text"] for f in r["failures"])
            cov = r["coverage"]
            extra = ""
            if cov:
                extra = (f" (mass error {cov['mass_error_kg'] * 1e3:+.2f} g, 2σ "
                         f"{2e3 * cov['mass_sigma_kg']:.2f} g; COM error ("
                         f"{cov['com_error_obj_m'][0] * 1e3:+.3f}, {cov['com_error_obj_m'][1] * 1e3:+.3f}) mm, "
                         f"2σ ({2e3 * cov['com_sigma_obj_m'][0]:.3f}, {2e3 * cov['com_sigma_obj_m'][1]:.3f}) mm)")
            print(f"{r['scenario']} {r['controller'].upper()}: {status}{extra}")
        return 0
    total = args.n * len(args.scenarios) * len(args.controllers)
    bar = _progress(total, "sweep", args.quiet)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.update(done - bar.n)

    try:
        res = montecarlo.sweep(args.n, args.seed, threads=args.threads, scheduler=args.scheduler,
                               chunk=args.chunk, progress=progress, **common)
    finally:
        if bar is not None:
            bar.close()
    if ranges is not None:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "ranges.json"), "w", encoding="utf-8") as f:
            json.dump(ranges, f)
    paths = res.write(args.out, figure=not args.no_figure, dpi=args.dpi)
    if not args.quiet:
        print(res.markdown())
        print(f"wrote {', '.join(os.path.basename(p) for p in paths.values())} to {args.out} "
              f"in {res.wall_s:.1f} s")
    return 0
