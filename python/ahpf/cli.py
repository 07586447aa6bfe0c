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
import datetime
import json
import os
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

from . import (
    CONTROLLERS,
    _ahpf,
    GAIN_PRESETS,
    SCENARIOS,
    Simulation,
    __version__,
    markdown_table,
    read_mcap,
    sweep,
)
from .trace import Trace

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
                        f"(default: {DEFAULTS['substeps']})")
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


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"`{text}` is not an integer") from None
    if v < 0 or v >= 2**64:
        raise argparse.ArgumentTypeError(f"{v} must be in [0, 2^64)")
    return v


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
    from .montecarlo import BAR_NAMES

    w = sub.add_parser(
        "sweep", help="Monte-Carlo sweep: drawn plants and sensors, AHPF and CHPF, against the bars",
        description="Draws N plants and sensor conditions from the ranges of issue 12 (object "
                    "mass 0.5-3 kg, inertia x0.5-3, COM up to 40 mm off, link masses x0.6-1.5, "
                    "K_t 10-100 kN/m, noise 0-2x the README's, F/T bias up to 2 N / 0.2 N m per "
                    "wrist, vision latency 0-3 periods), runs each in every scenario with AHPF "
                    "and CHPF, and writes sweep.md (success rates, percentiles, failing seeds), "
                    "runs.csv, draws.json, failures.txt and sweep.png into DIR.")
    w.add_argument("--n", type=_nonneg_int, default=200, help="number of draws (default 200)")
    w.add_argument("--seed", type=_nonneg_int, default=1, help="master seed (default 1)")
    w.add_argument("--out", default="out-sweep", metavar="DIR",
                   help="output directory (default ./out-sweep)")
    w.add_argument("--gains", choices=tuple(GAIN_PRESETS), default="full-wrench",
                   help="the law's preset (default: full-wrench, the default law)")
    w.add_argument("--bars", choices=BAR_NAMES, default="issue3",
                   help="bars each run is judged against (default: issue3)")
    w.add_argument("--scenarios", type=_names(SCENARIOS, str.upper), default=list(SCENARIOS),
                   metavar="S1,S2,S3", help="scenarios (default all three)")
    w.add_argument("--controllers", type=_names(CONTROLLERS, str.lower),
                   default=list(CONTROLLERS), metavar="ahpf,chpf",
                   help="controllers (default both)")
    w.add_argument("--duration", type=_sweep_duration, default=10.0, metavar="S",
                   help=f"run length, > {DEFAULTS['metric_window_s'][0]:g} s (default 10; the "
                        f"metric window is {_window()})")
    w.add_argument("--substeps", type=_positive_int, default=None, metavar="N",
                   help=f"physics substeps per period (default {DEFAULTS['substeps']})")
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
    from . import montecarlo

    ranges = None
    if args.ranges is not None:
        with open(args.ranges, encoding="utf-8") as f:
            ranges = json.load(f)
    common = dict(ranges=ranges, gains=args.gains, controllers=args.controllers,
                  scenarios=args.scenarios, duration_s=args.duration, substeps=args.substeps,
                  bars=args.bars)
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


def _spec(args: argparse.Namespace, scenario: str, controller: str,
          gains: Optional[str] = None) -> Dict[str, Any]:
    spec: Dict[str, Any] = {"scenario": scenario, "controller": controller,
                            "gains": gains if gains is not None else args.gains}
    if args.duration is not None:
        spec["duration_s"] = args.duration
    if args.substeps is not None:
        spec["substeps"] = args.substeps
    if args.raw_step:
        spec["blend"] = False
    return spec


def _progress(total: int, desc: str, quiet: bool, unit: str = "run"):
    if quiet:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=True)


def _settings_md(args: argparse.Namespace) -> List[str]:
    start = "raw step" if args.raw_step else f"blended in over {DEFAULTS['blend_s']:g} s"
    return [
        f"- duration: {args.duration if args.duration is not None else DEFAULTS['duration_s']:g}"
        f" s per run; metric window {_window()} (estimates at the last sample)",
        f"- substeps: {args.substeps if args.substeps is not None else DEFAULTS['substeps']} per "
        f"{DEFAULTS['dt_s'] * 1e3:g} ms period",
        f"- start offsets: {start}",
        "- sensors: exact (no noise); plant: rapier2d-f64, penalty contact K_t = "
        f"{DEFAULTS['contact_stiffness_n_per_m'] / 1e3:g} kN/m",
    ]


def _generated(elapsed_s: float) -> str:
    return (f"Generated by `ahpf reproduce` (ahpf {__version__}) on "
            f"{datetime.datetime.now().isoformat(timespec='seconds')} in {elapsed_s:.1f} s.")


#: The columns of the side-by-side table: (metrics key, header).
SIDE_BY_SIDE = (
    ("tip_rms_mm", "tip RMS mm"),
    ("tip_tan_rms_mm", "tangential RMS mm"),
    ("internal_force_rms_n", "squeeze RMS N"),
    ("internal_other_rms", "other internal RMS"),
    ("contact_force_rms_n", "contact RMS N"),
    ("time_out_of_contact_s", "out of contact s"),
    ("estimates_at_bound_s", "at a bound after 1 s, s"),
)


def _cell(v: Any) -> str:
    return "—" if v is None else f"{v:.4g}"


def _compare_md(args: argparse.Namespace, by_preset: Dict[str, List[Trace]],
                figures: List[str], elapsed_s: float) -> str:
    presets = list(by_preset)
    lines = [
        "# The paper's three scenarios: " + ", ".join(f"`{p}`" for p in presets)
        + ", AHPF and CHPF side by side",
        "",
        _generated(elapsed_s),
        "",
        *_settings_md(args),
        "",
        "| scenario | controller | preset | " + " | ".join(h for _, h in SIDE_BY_SIDE) + " |",
        "|---|---|---|" + "---:|" * len(SIDE_BY_SIDE),
    ]
    for i, (s, c) in enumerate(RUNS):
        for p in presets:
            m = by_preset[p][i].metrics
            lines.append(f"| {s} | {c.upper()} | {p} | "
                         + " | ".join(_cell(m.get(k)) for k, _ in SIDE_BY_SIDE) + " |")
    lines += ["", "Every metric of every run, unrounded, is in `<preset>/metrics.json`; each "
              "preset's own table and the paper's figures are in `<preset>/`.", "",
              "## Files", ""]
    lines += [f"- `{os.path.basename(p)}`" for p in figures]
    lines += [f"- `{p}/`: MCAP traces, figures and metrics of `{p}`" for p in presets]
    lines.append("")
    return "\n".join(lines)


def _metrics_md(args: argparse.Namespace, gains: str, results: List[Trace],
                figures: List[str], elapsed_s: float) -> str:
    lines = [
        "# AHPF vs CHPF: the paper's three scenarios",
        "",
        _generated(elapsed_s),
        "",
        f"- gains: `{gains}`",
        *_settings_md(args),
        "",
        markdown_table([r.metrics for r in results]).rstrip("\n"),
        "",
        "Units: mm, mrad, N, N·m, s; COM/mass errors at the end of the run; `—`: not applicable "
        "or empty window. The same numbers, unrounded, are in `metrics.json` "
        "(keys as `ahpf-sim run --json`).",
        "",
    ]
    faults = [(s, c, r.fault) for (s, c), r in zip(RUNS, results) if r.fault]
    if faults:
        lines += ["## Faults", ""]
        lines += [f"- {s} {c.upper()}: at t = {f[0]:.4f} s: {f[1]}" for s, c, f in faults]
        lines.append("")
    lines += ["## Files", ""]
    lines += [f"- `{s}_{c}.mcap`: trace of {s} with {c.upper()} ({len(r)} samples)"
              for (s, c), r in zip(RUNS, results)]
    lines += [f"- `{os.path.basename(p)}`" for p in figures]
    lines.append("")
    return "\n".join(lines)


def _figures(runs: Dict[Any, Trace], out: str, dpi: int, quiet: bool) -> List[str]:
    from . import figures as figs

    written: List[str] = []
    fbar = None if quiet else _progress(len(figs.FIGURES), "figures", False, unit="figure")
    for name in figs.FIGURES:
        written += figs.save_all(runs, out, dpi=dpi, names=[name])
        if fbar is not None:
            fbar.update(1)
    if fbar is not None:
        fbar.close()
    return written


def _write(path: str, text: str) -> None:
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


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
            from . import figures as figs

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
    from . import figures as figs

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


if __name__ == "__main__":
    sys.exit(main())
