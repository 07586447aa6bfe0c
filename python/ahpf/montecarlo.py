"""Monte-Carlo sweep (docs/validation.md): plants and sensor conditions drawn from stated ranges, every
scenario with AHPF and CHPF, judged against the bars and the simulator's ground truth.

The draws, runs and judgement are Rust (``ahpf_sim::montecarlo``, ``ahpf_sim::bars``); this
module runs them locally (Rust threads, the GIL released) or on a Dask cluster, and
summarises them: success rates, percentiles, failing seeds, the estimator's 2σ coverage.

>>> from ahpf import montecarlo
>>> res = montecarlo.sweep(n=4, seed=1, scenarios=["S1"], duration_s=6.0)  # doctest: +SKIP
>>> res.write("out-mc")                                                     # doctest: +SKIP

Every draw is a pure function of its seed (printed for every failure): ``replay(seed)`` or
``ahpf sweep --replay SEED`` runs it again alone, bit for bit.

Distributed: ``sweep(..., scheduler="tcp://host:8786")`` sends chunks of draws to a Dask
``distributed`` cluster (``pip install 'ahpf[cluster]'``; every worker needs ``ahpf``
installed). The results are identical to the local run's (only the wall times differ).
"""

from __future__ import annotations

import csv
import json
import os
import time
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _ahpf

#: The default ranges, as the Rust side defines them.
RANGES: Dict[str, Any] = _ahpf.MC_RANGES
#: The bar sets the sweep knows.
BAR_NAMES: Tuple[str, ...] = tuple(_ahpf.MC_BAR_NAMES)
#: Percentiles of the table.
PERCENTILES = (50, 90, 99)
#: Metrics not summarised: the tip maximum, the normal tip error (the penetration, by
#: construction, in contact) and eq. 19's COM error (it sits on the centroid by design).
_NOT_SUMMARISED = ("tip_max_mm", "tip_norm_rms_mm", "com_error_mm")
#: Metrics summarised (JSON keys of the run metrics), with their column headers: the Rust
#: ``Metrics``'s, in its order, from the native module.
METRICS: Tuple[Tuple[str, str], ...] = tuple(
    (key, header) for key, header in _ahpf.METRIC_HEADERS if key not in _NOT_SUMMARISED
)


def _options(
    ranges: Optional[Mapping[str, Any]],
    gains: str,
    controllers: Sequence[str],
    scenarios: Sequence[str],
    duration_s: float,
    substeps: Optional[int],
    bars: Any,
    layout: Optional[str] = None,
) -> Dict[str, Any]:
    o: Dict[str, Any] = {
        "gains": gains,
        "controllers": [c.lower() for c in controllers],
        "scenarios": [s.upper() for s in scenarios],
        "duration_s": float(duration_s),
        "bars": bars,
    }
    if ranges is not None:
        o["ranges"] = dict(ranges)
    if substeps is not None:
        o["substeps"] = int(substeps)
    if layout is not None:
        o["layout"] = str(layout)
    return o


def _lists(x: Any) -> Any:
    """Tuples (how fixed-size Rust arrays arrive) as lists, recursively: the draws then equal
    their own JSON round trip (:func:`load`)."""
    if isinstance(x, dict):
        return {k: _lists(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_lists(v) for v in x]
    return x


def _run_chunk(seed: int, first: int, count: int, options: Dict[str, Any]) -> List[Dict[str, Any]]:
    """One chunk of a sweep on one worker (module level: Dask pickles it by reference)."""
    from . import _ahpf as native

    return _lists(native.mc_sweep(seed, first, count, options, threads=1))


def _distributed(
    scheduler: str, seed: int, n: int, options: Dict[str, Any], chunk: int,
    progress: Optional[Callable[[int, int], Any]],
) -> List[Dict[str, Any]]:
    try:
        from distributed import Client, as_completed
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "scheduler= needs Dask distributed: pip install 'ahpf[cluster]'"
        ) from e
    firsts = list(range(0, n, chunk))
    counts = [min(chunk, n - f) for f in firsts]
    with Client(scheduler) as client:
        futures = client.map(
            _run_chunk, [seed] * len(firsts), firsts, counts, [options] * len(firsts),
            pure=False,
        )
        done = 0
        runs_per_draw = len(options["controllers"]) * len(options["scenarios"])
        for fut in as_completed(futures):
            done += counts[futures.index(fut)]
            if progress is not None:
                progress(done * runs_per_draw, n * runs_per_draw)
        chunks = client.gather(futures)
    return [d for c in chunks for d in c]


def sweep(
    n: int,
    seed: int = 1,
    *,
    ranges: Optional[Mapping[str, Any]] = None,
    gains: str = "full-wrench",
    controllers: Sequence[str] = ("ahpf", "chpf"),
    scenarios: Sequence[str] = ("S1", "S2", "S3"),
    duration_s: float = 10.0,
    substeps: Optional[int] = None,
    bars: Any = "baseline",
    layout: Optional[str] = None,
    threads: Optional[int] = None,
    scheduler: Optional[str] = None,
    chunk: int = 4,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> "SweepResult":
    """Draws ``n`` plants and sensor conditions (master seed ``seed``) and runs each in every
    scenario with every controller.

    Args:
        n: number of draws.
        seed: master seed; draw ``i`` has its own seed (``SweepResult.draws[i]["draw"]["seed"]``).
        ranges: overrides of :data:`RANGES` (e.g. ``{"ft_bias_force_max_n": 0}``).
        gains: the law's preset (default the default law, ``full-wrench``).
        controllers, scenarios: what each draw runs.
        duration_s: run length (> 5 s: the metric window is [5, 10] s).
        substeps: physics substeps per period (default the layout's: 1 in layout A, 2 in C).
        layout: the plant's joint layout, ``"impulse"`` (default, layout A: every joint an
            impulse joint) or ``"multibody"`` (layout C), at its own default resolution
            (``docs/performance.md``).
        bars: a name of :data:`BAR_NAMES` or ``{"name": ..., "bars": [{"metric", "max",
            "applies": "all"|"free"|"contact"}]}``.
        threads: local Rust threads (default every core).
        scheduler: a Dask ``distributed`` scheduler address (``tcp://host:port``) or a
            ``distributed.Client``'s address; the draws go to its workers in chunks of
            ``chunk`` draws. Default: local, no cluster.
        progress: ``progress(done, total)`` in runs.
    """
    if n < 0:
        raise ValueError(f"argument `n`: {n} must be >= 0")
    if chunk < 1:
        raise ValueError(f"argument `chunk`: {chunk} must be >= 1")
    options = _options(ranges, gains, controllers, scenarios, duration_s, substeps, bars, layout)
    start = time.perf_counter()
    if scheduler is None:
        draws = _lists(_ahpf.mc_sweep(seed, 0, n, options, threads=threads, progress=progress))
    else:
        # Validate the options here first: a bad option is a ValueError, not a remote one.
        _ahpf.mc_sweep(seed, 0, 0, options)
        draws = _distributed(scheduler, seed, n, options, chunk, progress)
    wall = time.perf_counter() - start
    return SweepResult(draws, options=options, seed=seed, wall_s=wall,
                       where=scheduler or f"local, {threads or os.cpu_count()} threads")


def replay(draw_seed: int, **kwargs: Any) -> "SweepResult":
    """Runs the draw with seed ``draw_seed`` (as a sweep prints it) alone, with the same
    keyword options as :func:`sweep` (``ranges``, ``gains``, ``controllers``, ``scenarios``,
    ``duration_s``, ``substeps``, ``bars``, ``threads``)."""
    threads = kwargs.pop("threads", None)
    progress = kwargs.pop("progress", None)
    defaults = dict(ranges=None, gains="full-wrench", controllers=("ahpf", "chpf"),
                    scenarios=("S1", "S2", "S3"), duration_s=10.0, substeps=None, bars="baseline",
                    layout=None)
    unknown = set(kwargs) - set(defaults)
    if unknown:
        raise TypeError(f"replay() got unexpected keyword arguments {sorted(unknown)}")
    defaults.update(kwargs)
    options = _options(**defaults)  # type: ignore[arg-type]
    start = time.perf_counter()
    draws = _lists(_ahpf.mc_replay([draw_seed], options, threads=threads, progress=progress))
    return SweepResult(draws, options=options, seed=None, wall_s=time.perf_counter() - start,
                       where="local replay")


def load(path: "os.PathLike[str] | str") -> "SweepResult":
    """A sweep back from the ``draws.json`` that :meth:`SweepResult.write` wrote."""
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    return SweepResult(doc["draws"], options=doc["options"], seed=doc["seed"],
                       wall_s=doc["wall_s"], where=doc.get("where", ""))


def strip_wall(draws: Iterable[Mapping[str, Any]]) -> List[Dict[str, Any]]:
    """The draws without their wall times (what must match between two runs of a sweep)."""
    out = []
    for d in draws:
        d = dict(d)
        d["runs"] = [{k: v for k, v in r.items() if k != "wall_s"} for r in d["runs"]]
        out.append(d)
    return out


def _fmt(x: Optional[float]) -> str:
    if x is None or not np.isfinite(x):
        return "—"
    if x == 0:
        return "0"
    a = abs(x)
    if a < 1e-3:
        return f"{x:.1e}"
    if a >= 100:
        return f"{x:.1f}"
    if a >= 1:
        return f"{x:.3f}"
    return f"{x:.4f}"


class SweepResult:
    """The draws of a sweep and what they say.

    Attributes:
        draws: one dict per draw: ``index`` (None for a replay), ``draw`` (its seed and
            every drawn value), ``runs`` (one per scenario × controller: ``metrics``,
            ``failures``, ``coverage``, ``wall_s``).
        options: what every draw ran with.
        seed: the master seed (None for a replay).
        wall_s: wall time of the whole sweep, s.
    """

    def __init__(self, draws: List[Dict[str, Any]], *, options: Dict[str, Any],
                 seed: Optional[int], wall_s: float, where: str = "") -> None:
        self.draws = draws
        self.options = options
        self.seed = seed
        self.wall_s = wall_s
        self.where = where

    # ---------------------------------------------------------------- rows
    def rows(self) -> List[Dict[str, Any]]:
        """One flat dict per run: index, seed, scenario, controller, passed, failures, the
        drawn values and every metric."""
        out = []
        for d in self.draws:
            dr = d["draw"]
            for r in d["runs"]:
                m = r["metrics"] or {}
                cov = r["coverage"] or {}
                row: Dict[str, Any] = {
                    "index": d["index"],
                    "seed": dr["seed"],
                    "scenario": r["scenario"],
                    "controller": r["controller"].lower(),
                    "passed": not r["failures"],
                    "failures": "; ".join(f["text"] for f in r["failures"]),
                    "object_mass_kg": dr["object_mass_kg"],
                    "inertia_scale": dr["inertia_scale"],
                    "com_offset_x_mm": dr["com_offset_m"][0] * 1e3,
                    "com_offset_y_mm": dr["com_offset_m"][1] * 1e3,
                    "link_mass_scale": dr["link_mass_scale"],
                    "contact_stiffness_kn_per_m": dr["contact_stiffness_n_per_m"] / 1e3,
                    "vision_noise_scale": dr["vision_noise_scale"],
                    "ft_noise_scale": dr["ft_noise_scale"],
                    "ft_bias_1": dr["ft_bias"][0],
                    "ft_bias_2": dr["ft_bias"][1],
                    "ft_bias_max_n": max(float(np.hypot(b[0], b[1])) for b in dr["ft_bias"]),
                    "vision_latency_steps": dr["vision_latency_steps"],
                    "sensor_seed": dr["sensor_seed"],
                }
                for k, _ in METRICS:
                    row[k] = m.get(k)
                row["mass_in_2sigma"] = cov.get("mass_within_2sigma")
                row["com_in_2sigma"] = cov.get("com_within_2sigma")
                row["mass_z"] = (cov["mass_error_kg"] / cov["mass_sigma_kg"]
                                 if cov and cov["mass_sigma_kg"] > 0 else None)
                row["wall_s"] = r["wall_s"]
                out.append(row)
        return out

    def _groups(self) -> List[Tuple[str, str]]:
        return [(s, c) for s in self.options["scenarios"] for c in self.options["controllers"]]

    def _select(self, scenario: str, controller: str) -> List[Dict[str, Any]]:
        return [r for r in self.rows() if r["scenario"] == scenario and r["controller"] == controller]

    # ---------------------------------------------------------------- summaries
    def success(self) -> Dict[Tuple[str, str], Tuple[int, int]]:
        """(passed, total) per (scenario, controller), and per ("all", controller): draws
        whose every scenario passed."""
        out: Dict[Tuple[str, str], Tuple[int, int]] = {}
        for s, c in self._groups():
            rows = self._select(s, c)
            out[(s, c)] = (sum(r["passed"] for r in rows), len(rows))
        for c in self.options["controllers"]:
            ok = 0
            for d in self.draws:
                runs = [r for r in d["runs"] if r["controller"].lower() == c]
                ok += all(not r["failures"] for r in runs)
            out[("all", c)] = (ok, len(self.draws))
        return out

    def percentiles(self, scenario: str, controller: str) -> Dict[str, List[Optional[float]]]:
        """Per metric: [p50, p90, p99, max] over the draws (metrics that apply only)."""
        rows = self._select(scenario, controller)
        out: Dict[str, List[Optional[float]]] = {}
        for k, _ in METRICS:
            v = np.array([r[k] for r in rows if r[k] is not None], dtype=float)
            if v.size == 0:
                continue
            out[k] = [float(np.percentile(v, p)) for p in PERCENTILES] + [float(v.max())]
        return out

    def coverage(self) -> Dict[Tuple[str, str], Dict[str, Tuple[int, int]]]:
        """Per (scenario, controller) with an identifying run: (inside 2σ, total) of the mass
        and of the COM (both object-frame components within their 2σ)."""
        out = {}
        for s, c in self._groups():
            rows = [r for r in self._select(s, c) if r["mass_in_2sigma"] is not None]
            if rows:
                out[(s, c)] = {
                    "mass": (sum(bool(r["mass_in_2sigma"]) for r in rows), len(rows)),
                    "com": (sum(bool(r["com_in_2sigma"]) for r in rows), len(rows)),
                }
        return out

    def failures(self) -> List[Dict[str, Any]]:
        """Every failed run: seed, index, scenario, controller, causes, the draw."""
        return [r for r in self.rows() if not r["passed"]]

    def causes(self) -> Dict[Tuple[str, str, str], int]:
        """(scenario, controller, missed bar's metric, or ``fault``/``error``) → number of
        runs that missed it."""
        out: Dict[Tuple[str, str, str], int] = {}
        for d in self.draws:
            for r in d["runs"]:
                for f in r["failures"]:
                    key = (r["scenario"], r["controller"].lower(), f["metric"])
                    out[key] = out.get(key, 0) + 1
        return out

    def replay_command(self, draw_seed: int) -> str:
        o = self.options
        cmd = f"ahpf sweep --replay {draw_seed} --gains {o['gains']}"
        if isinstance(o["bars"], str) and o["bars"] != "baseline":
            cmd += f" --bars {o['bars']}"
        if o["duration_s"] != 10.0:
            cmd += f" --duration {o['duration_s']:g}"
        if "substeps" in o:
            cmd += f" --substeps {o['substeps']}"
        if "ranges" in o:
            cmd += " --ranges ranges.json"
        return cmd

    def markdown(self) -> str:
        """The report: settings, success rates, coverage, percentiles, failing seeds."""
        o = self.options
        bars = o["bars"] if isinstance(o["bars"], str) else o["bars"].get("name", "custom")
        lines = [
            f"# Monte-Carlo sweep: {len(self.draws)} draws, master seed {self.seed}",
            "",
            f"Law `{o['gains']}`, bars `{bars}`, {o['duration_s']:g} s runs, "
            f"substeps {o.get('substeps', 'default')}, ranges "
            f"{'default' if 'ranges' not in o else json.dumps(o['ranges'])}; "
            f"wall time {self.wall_s:.1f} s ({self.where}).",
            "",
            "## Success rate against the bars",
            "",
            "| scenario | " + " | ".join(c.upper() for c in o["controllers"]) + " |",
            "|---|" + "---:|" * len(o["controllers"]),
        ]
        succ = self.success()
        for s in list(o["scenarios"]) + ["all"]:
            cells = []
            for c in o["controllers"]:
                ok, tot = succ[(s, c)]
                cells.append(f"{ok}/{tot} ({100.0 * ok / max(tot, 1):.1f} %)")
            label = "every scenario of a draw" if s == "all" else s
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        cov = self.coverage()
        if cov:
            lines += ["", "## The estimator's reported 2σ against its true error", "",
                      "| run | mass inside 2σ | COM inside 2σ (both components) |",
                      "|---|---:|---:|"]
            for (s, c), v in cov.items():
                cells = [f"{a}/{b} ({100.0 * a / b:.1f} %)" for a, b in (v["mass"], v["com"])]
                lines.append(f"| {s} {c.upper()} | " + " | ".join(cells) + " |")
        lines += ["", "## Percentiles (50 / 90 / 99 / max) of each metric", ""]
        labels = dict(METRICS)
        limits = self.limits()
        for s, c in self._groups():
            pct = self.percentiles(s, c)
            lines += [f"**{s} {c.upper()}**", "",
                      "| metric | bar | p50 | p90 | p99 | max |", "|---|---:|---:|---:|---:|---:|"]
            for k, v in pct.items():
                bar = limits.get((k, s))
                lines.append(f"| {labels[k]} | {_fmt(bar) if bar is not None else ''} | "
                             + " | ".join(_fmt(x) for x in v) + " |")
            lines.append("")
        fails = self.failures()
        causes = self.causes()
        if causes:
            lines += ["## Which bars were missed (runs)", "",
                      "| run | bar | runs missing it |", "|---|---|---:|"]
            for (s, c, k), v in sorted(causes.items()):
                lines.append(f"| {s} {c.upper()} | {k} | {v} |")
            lines.append("")
        lines += ["## Failures", ""]
        if not fails:
            lines.append("None.")
        else:
            lines += ["| index | draw seed | run | missed | replay |", "|---:|---:|---|---|---|"]
            for r in fails:
                lines.append(f"| {r['index']} | {r['seed']} | {r['scenario']} "
                             f"{r['controller'].upper()} | {r['failures']} | "
                             f"`{self.replay_command(r['seed'])}` |")
        lines.append("")
        return "\n".join(lines)

    def limits(self) -> Dict[Tuple[str, str], float]:
        """(metric, scenario) → the bar's limit."""
        b = self.options["bars"]
        bars = _ahpf.mc_bars(b) if isinstance(b, str) else b
        out = {}
        for bar in bars["bars"]:
            for s in ("S1", "S2", "S3"):
                ap = bar["applies"]
                if ap == "all" or (ap == "free") == (s == "S1"):
                    out[(bar["metric"], s)] = bar["max"]
        return out

    # ---------------------------------------------------------------- files
    def write(self, out_dir: "os.PathLike[str] | str", *, figure: bool = True,
              dpi: int = 120) -> Dict[str, str]:
        """Writes ``sweep.md`` (the report), ``runs.csv`` (one row per run, with the seeds),
        ``draws.json`` (everything), ``failures.txt`` (failing seeds with their replay
        commands) and ``sweep.png`` (the figure). Returns the paths."""
        os.makedirs(out_dir, exist_ok=True)
        p = {k: os.path.join(out_dir, f) for k, f in
             [("md", "sweep.md"), ("csv", "runs.csv"), ("json", "draws.json"),
              ("failures", "failures.txt"), ("png", "sweep.png")]}
        with open(p["md"], "w", encoding="utf-8") as f:
            f.write(self.markdown())
        rows = self.rows()
        with open(p["csv"], "w", newline="", encoding="utf-8") as f:
            if rows:
                w = csv.DictWriter(f, fieldnames=list(rows[0]))
                w.writeheader()
                w.writerows(rows)
        with open(p["json"], "w", encoding="utf-8") as f:
            json.dump({"seed": self.seed, "options": self.options, "wall_s": self.wall_s,
                       "where": self.where, "draws": self.draws}, f)
        with open(p["failures"], "w", encoding="utf-8") as f:
            for r in self.failures():
                f.write(f"{r['seed']}\t{r['scenario']} {r['controller']}\t{r['failures']}\t"
                        f"{self.replay_command(r['seed'])}\n")
        if figure:
            from .figures import sweep_figure

            sweep_figure(self, p["png"], dpi=dpi)
        else:
            del p["png"]
        return p
