"""The paper's result figures from simulated runs, AHPF against CHPF.

* :func:`fig4` — free-space tracking (S1): tip errors x/y/θ and their norm, internal force
  against its set point, and the COM estimate against the truth.
* :func:`fig6` — flat contact (S2): tip errors, normal/tangential error, internal force,
  contact force (true and estimated) against the set point, penetration.
* :func:`fig7` — the estimates under AHPF in S2: θ̂_k, the COM (eq. 19 and RLS), the mass.
* :func:`fig9` — curved contact (S3): as Fig. 6.
* :func:`comparison` — one scenario under several presets side by side (e.g. the paper's law,
  the new default and their CHPFs): tip, internal-force and contact-force errors.

The functions build :class:`matplotlib.figure.Figure` objects directly (no pyplot, no global
state, no display needed; ``savefig`` renders with Agg). :func:`save_all` writes the PNGs.
"""

from __future__ import annotations

import os
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
from matplotlib.figure import Figure

from . import _ahpf
from .trace import Trace

#: The paper system's link lengths (m) and object mass (kg) (``ahpf_core``'s
#: ``paper_system``), used when a trace's info does not carry the plant's values.
PAPER_LINK_LENGTHS_M = tuple(_ahpf.PAPER_SYSTEM["link_lengths_m"])
PAPER_OBJECT_MASS_KG = float(_ahpf.PAPER_SYSTEM["object_mass_kg"])

STYLE = {
    "ahpf": {"color": "C0", "linestyle": "-", "linewidth": 1.3, "label": "AHPF"},
    "chpf": {"color": "C3", "linestyle": "--", "linewidth": 1.1, "label": "CHPF"},
}
DESIRED = {"color": "k", "linestyle": ":", "linewidth": 1.0, "label": "desired"}
TRUE = {"color": "k", "linestyle": "-", "linewidth": 0.9, "alpha": 0.6, "label": "true"}

Runs = Mapping[str, Optional[Trace]]


def _runs(ahpf: Optional[Trace], chpf: Optional[Trace]) -> List[Tuple[str, Trace]]:
    return [(k, t) for k, t in (("ahpf", ahpf), ("chpf", chpf)) if t is not None and len(t)]


def _panel(ax, letter: str, title: str, ylabel: str) -> None:
    ax.set_title(f"({letter}) {title}", fontsize=9, loc="left")
    ax.set_ylabel(ylabel, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, linewidth=0.4, alpha=0.5)


def _finish(fig: Figure, axes: np.ndarray, title: str) -> Figure:
    for ax in axes[-1]:
        ax.set_xlabel("t (s)", fontsize=8)
    for ax in axes.flat:
        handles, labels = ax.get_legend_handles_labels()
        if handles:
            ax.legend(fontsize=6.5, loc="best", framealpha=0.7)
    fig.suptitle(title, fontsize=11)
    return fig


def _grid(rows: int, cols: int, size: Tuple[float, float]) -> Tuple[Figure, np.ndarray]:
    fig = Figure(figsize=size, layout="constrained")
    axes = np.array(fig.subplots(rows, cols, sharex=True, squeeze=False))
    return fig, axes


def _tracking(axes: Sequence, runs: List[Tuple[str, Trace]], letters: str) -> None:
    """x, y (mm) and θ (mrad) tip errors: three panels."""
    names = [("x error", "mm", 0, 1e3), ("y error", "mm", 1, 1e3), ("θ error", "mrad", 2, 1e3)]
    for ax, letter, (title, unit, i, scale) in zip(axes, letters, names):
        _panel(ax, letter, f"tip {title} $x_{{td}}-x_t$", unit)
        for key, t in runs:
            ax.plot(t.t_s, t.tip_error[:, i] * scale, **STYLE[key])


def _error_norm(ax, runs: List[Tuple[str, Trace]], letter: str) -> None:
    _panel(ax, letter, "tip position error |e|", "mm")
    for key, t in runs:
        ax.plot(t.t_s, np.hypot(t.tip_error[:, 0], t.tip_error[:, 1]) * 1e3, **STYLE[key])
    ax.set_yscale("symlog", linthresh=0.1)


def _normal_tangential(ax, runs: List[Tuple[str, Trace]], letter: str) -> None:
    _panel(ax, letter, "tip error: normal (thin) / tangential", "mm")
    for key, t in runs:
        nt = t.tip_error_normal_tangential * 1e3
        st = dict(STYLE[key])
        ax.plot(t.t_s, nt[:, 1], **st)
        st.update(linewidth=0.7, alpha=0.8, label=f"{st['label']} normal")
        ax.plot(t.t_s, nt[:, 0], **st)


def _internal(ax, runs: List[Tuple[str, Trace]], letter: str) -> None:
    _panel(ax, letter, "internal force $\\lambda_I$ (true) vs $\\lambda_{Id}$", "N")
    for key, t in runs:
        ax.plot(t.t_s, t.lambda_i_true, **STYLE[key])
    if runs:
        t = runs[0][1]
        ax.plot(t.t_s, t.lambda_id, **DESIRED)


def _internal_error(ax, runs: List[Tuple[str, Trace]], letter: str) -> None:
    _panel(ax, letter, "internal force error $\\lambda_{Id}-\\lambda_I$", "N")
    for key, t in runs:
        ax.plot(t.t_s, t.lambda_id - t.lambda_i_true, **STYLE[key])


def _contact(ax, runs: List[Tuple[str, Trace]], letter: str) -> None:
    _panel(ax, letter, "contact force $\\lambda_t$ true, $\\hat\\lambda_t$ (thin)", "N")
    for key, t in runs:
        ax.plot(t.t_s, t.lambda_t_true, **STYLE[key])
        st = dict(STYLE[key])
        st.update(linewidth=0.7, alpha=0.7, label=f"{st['label']} estimate")
        ax.plot(t.t_s, t.lambda_t_hat, **st)
    if runs:
        t = runs[0][1]
        ax.plot(t.t_s, t.lambda_td, **DESIRED)


def _contact_error(ax, runs: List[Tuple[str, Trace]], letter: str) -> None:
    _panel(ax, letter, "contact force error $\\lambda_{td}-\\lambda_t$", "N")
    for key, t in runs:
        ax.plot(t.t_s, t.lambda_td - t.lambda_t_true, **STYLE[key])


def _penetration(ax, runs: List[Tuple[str, Trace]], letter: str) -> None:
    _panel(ax, letter, "tip penetration into the surface", "mm")
    for key, t in runs:
        ax.plot(t.t_s, t.penetration_m * 1e3, **STYLE[key])


def _com(axes: Sequence, runs: List[Tuple[str, Trace]], letters: str, rls: bool = True) -> None:
    for ax, letter, i, name in zip(axes, letters, (0, 1), ("x", "y")):
        _panel(ax, letter, f"object COM {name}: eq. 19 (and RLS, thin)", "m")
        for key, t in runs:
            ax.plot(t.t_s, t.com_eq19[:, i], **STYLE[key])
            if rls and key == "ahpf":
                st = dict(STYLE[key])
                st.update(linewidth=0.7, alpha=0.8, label="AHPF RLS")
                ax.plot(t.t_s, t.com_rls[:, i], **st)
        if runs:
            t = runs[0][1]
            ax.plot(t.t_s, t.com_true[:, i], **TRUE)


def _true_lengths(t: Trace) -> Tuple[float, ...]:
    opts = (t.info or {}).get("options") or {}
    ll = opts.get("link_lengths_m")
    if isinstance(ll, list) and len(ll) == 3:
        return tuple(float(v) for v in ll)
    return PAPER_LINK_LENGTHS_M


def _true_mass(t: Trace) -> float:
    opts = (t.info or {}).get("options") or {}
    m = opts.get("object_mass_kg")
    return float(m) if isinstance(m, (int, float)) else PAPER_OBJECT_MASS_KG


def fig4(ahpf: Optional[Trace], chpf: Optional[Trace]) -> Figure:
    """Fig. 4: free-space motion (S1), AHPF against CHPF.

    (a)–(c) tip errors x, y (mm), θ (mrad); (d) position error norm; (e) internal force
    against λ_Id; (f) its error; (g)–(h) COM estimate x, y against the truth.
    """
    runs = _runs(ahpf, chpf)
    fig, axes = _grid(4, 2, (10, 10))
    a = axes.flat
    _tracking([a[0], a[1], a[2]], runs, "abc")
    _error_norm(a[3], runs, "d")
    _internal(a[4], runs, "e")
    _internal_error(a[5], runs, "f")
    _com([a[6], a[7]], runs, "gh")
    return _finish(fig, axes, "Fig. 4 — free-space motion tracking (S1)")


def _contact_figure(ahpf: Optional[Trace], chpf: Optional[Trace], title: str) -> Figure:
    runs = _runs(ahpf, chpf)
    fig, axes = _grid(4, 2, (10, 10))
    a = axes.flat
    _tracking([a[0], a[1], a[2]], runs, "abc")
    _normal_tangential(a[3], runs, "d")
    _internal(a[4], runs, "e")
    _internal_error(a[5], runs, "f")
    _contact(a[6], runs, "g")
    _penetration(a[7], runs, "h")
    return _finish(fig, axes, title)


def fig6(ahpf: Optional[Trace], chpf: Optional[Trace]) -> Figure:
    """Fig. 6: flat contact (S2), AHPF against CHPF.

    (a)–(c) tip errors; (d) normal/tangential error; (e)–(f) internal force and its error;
    (g) contact force true and estimated against λ_td; (h) penetration.
    """
    return _contact_figure(ahpf, chpf, "Fig. 6 — position/force tracking, flat surface (S2)")


def fig9(ahpf: Optional[Trace], chpf: Optional[Trace]) -> Figure:
    """Fig. 9: curved contact (S3), AHPF against CHPF (layout of :func:`fig6`)."""
    return _contact_figure(ahpf, chpf, "Fig. 9 — position/force tracking, curved surface (S3)")


def fig7(ahpf: Optional[Trace], chpf: Optional[Trace] = None) -> Figure:
    """Fig. 7: parameter estimation in flat contact (S2) under AHPF (CHPF's frozen values
    dashed, where given).

    (a) θ̂_k, the six link lengths, against the true lengths; (b)–(c) the COM estimates;
    (d) the RLS mass against the true mass; (e) θ̂_ft; (f) θ̂_fI.
    """
    runs = _runs(ahpf, chpf)
    fig, axes = _grid(3, 2, (10, 8))
    a = axes.flat
    _panel(a[0], "a", "link lengths $\\hat\\theta_k$ (arm 1 solid, arm 2 thin)", "m")
    for key, t in runs:
        for j in range(6):
            st = dict(STYLE[key], color=f"C{j % 3}")
            st["label"] = f"{STYLE[key]['label']} $l_{{{j // 3 + 1}{j % 3 + 1}}}$" if j < 3 else None
            if j >= 3:
                st["linewidth"] = 0.7
            a[0].plot(t.t_s, t.theta_k[:, j], **st)
    if runs:
        t = runs[0][1]
        for j, l in enumerate(_true_lengths(t)):
            a[0].axhline(l, color=f"C{j}", linestyle=":", linewidth=0.9)
    _com([a[1], a[2]], runs, "bc")
    _panel(a[3], "d", "object mass (RLS)", "kg")
    for key, t in runs:
        if key == "ahpf":
            a[3].plot(t.t_s, t.mass_rls_kg, **STYLE[key])
    if runs:
        a[3].axhline(_true_mass(runs[0][1]), **TRUE)
    for ax, letter, col, name in ((a[4], "e", "theta_ft", "$\\hat\\theta_{ft}$"),
                                  (a[5], "f", "theta_fi", "$\\hat\\theta_{fI}$")):
        _panel(ax, letter, f"{name} (entries 2–7)", "")
        for key, t in runs:
            v = getattr(t, col)
            for j in range(1, v.shape[1]):
                st = dict(STYLE[key], color=f"C{j - 1}", label=STYLE[key]["label"] if j == 1 else None)
                ax.plot(t.t_s, v[:, j], **st)
    return _finish(fig, axes, "Fig. 7 — parameter estimation, flat contact (S2)")


#: Figure name → (function, scenario) for :func:`save_all`.
FIGURES = {
    "fig4_S1_free_space": (fig4, "S1"),
    "fig6_S2_flat_contact": (fig6, "S2"),
    "fig7_S2_estimates": (fig7, "S2"),
    "fig9_S3_curved_contact": (fig9, "S3"),
}


#: Colours of the presets in :func:`comparison`, in order of appearance.
PRESET_COLORS = ("C1", "C0", "C2", "C4", "C5")


def comparison(scenario: str, runs: Mapping[Tuple[str, str], Trace]) -> Figure:
    """One scenario under several presets: ``runs`` maps ``(preset, controller)`` to a trace.

    Panels: the tip position error (its norm in free space, the tangential component in
    contact, log scale), the squeeze error ``λ_Id − λ_I`` and, in contact, the contact-force
    error ``λ_td − λ_t`` (true values, the simulator's). AHPF solid, CHPF dashed, one colour
    per preset.
    """
    contact = scenario != "S1"
    presets = list(dict.fromkeys(p for p, _ in runs))
    fig, axes = _grid(3 if contact else 2, 1, (7.5, 7.5 if contact else 5.2))
    col = axes[:, 0]
    tip_title = "tangential tip error" if contact else "tip position error |e|"
    _panel(col[0], "a", tip_title, "mm")
    _panel(col[1], "b", "internal force error $\\lambda_{Id}-\\lambda_I$", "N")
    if contact:
        _panel(col[2], "c", "contact force error $\\lambda_{td}-\\lambda_t$", "N")
    for (preset, controller), t in runs.items():
        if t is None or not len(t):
            continue
        st = dict(STYLE[controller])
        st.update(color=PRESET_COLORS[presets.index(preset) % len(PRESET_COLORS)],
                  label=f"{st['label']} {preset}")
        if contact:
            tip = np.abs(t.tip_error_normal_tangential[:, 1]) * 1e3
        else:
            tip = np.hypot(t.tip_error[:, 0], t.tip_error[:, 1]) * 1e3
        col[0].plot(t.t_s, tip, **st)
        col[1].plot(t.t_s, t.lambda_id - t.lambda_i_true, **st)
        if contact:
            col[2].plot(t.t_s, t.lambda_td - t.lambda_t_true, **st)
    col[0].set_yscale("log")
    return _finish(fig, axes, f"{scenario}: " + " vs ".join(presets))


def save_all(
    runs: Mapping[Tuple[str, str], Trace],
    out_dir: Union[str, "os.PathLike[str]"],
    *,
    dpi: int = 120,
    names: Optional[Iterable[str]] = None,
) -> List[str]:
    """Writes the PNG of every figure whose scenario is in ``runs``.

    ``runs`` maps ``(scenario, controller)`` (e.g. ``("S2", "ahpf")``) to its trace.
    Returns the paths written.
    """
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for name in names if names is not None else FIGURES:
        fn, sc = FIGURES[name]
        a, c = runs.get((sc, "ahpf")), runs.get((sc, "chpf"))
        if a is None and c is None:
            continue
        fig = fn(a, c)
        path = os.path.join(os.fspath(out_dir), f"{name}.png")
        fig.savefig(path, dpi=dpi)
        written.append(path)
    return written


def runs_by_key(traces: Iterable[Trace]) -> Dict[Tuple[str, str], Trace]:
    """``{(scenario, controller): trace}`` from traces that know their run."""
    out: Dict[Tuple[str, str], Trace] = {}
    for t in traces:
        if t.scenario and t.controller:
            out[(t.scenario, t.controller)] = t
    return out


# ---------------------------------------------------------------- Monte-Carlo sweep

#: The sweep figure's panels: (metric key, label); bars without a spread (out of contact,
#: chain) are in the table only.
SWEEP_PANELS = (
    ("tip_rms_mm", "tip RMS (mm)"),
    ("tip_tan_rms_mm", "tangential tip RMS (mm)"),
    ("internal_force_rms_n", "squeeze error RMS (N)"),
    ("internal_other_rms", "other internal RMS"),
    ("contact_force_rms_n", "contact force error RMS (N)"),
    ("com_rls_error_mm", "COM RLS error (mm)"),
    ("mass_rls_error_pct", "mass RLS error (%)"),
)


def sweep_figure_obj(result) -> Figure:
    """Per scenario (rows) and barred metric (columns): the empirical CDF over the draws,
    AHPF against CHPF, with the bar as a vertical line and each controller's pass rate of
    that bar in the legend (``result``: an :class:`ahpf.montecarlo.SweepResult`)."""
    limits = result.limits()
    scenarios = list(result.options["scenarios"])
    panels = {s: [(k, lab) for k, lab in SWEEP_PANELS if (k, s) in limits] for s in scenarios}
    ncol = max([len(v) for v in panels.values()] + [1])
    fig = Figure(figsize=(3.2 * ncol, 2.6 * len(scenarios)), constrained_layout=True)
    axes = np.atleast_2d(fig.subplots(len(scenarios), ncol, squeeze=False))
    rows = result.rows()
    for i, s in enumerate(scenarios):
        for j in range(ncol):
            ax = axes[i, j]
            if j >= len(panels[s]):
                ax.set_visible(False)
                continue
            key, label = panels[s][j]
            bar = limits[(key, s)]
            for c in result.options["controllers"]:
                v = np.sort([r[key] for r in rows
                             if r["scenario"] == s and r["controller"] == c and r[key] is not None])
                if v.size == 0:
                    continue
                ok = 100.0 * np.mean(v <= bar)
                st = dict(STYLE.get(c, {}))
                st["label"] = f"{st.get('label', c.upper())} ({ok:.0f} % ≤ bar)"
                ax.step(np.maximum(v, 1e-6), np.arange(1, v.size + 1) / v.size, where="post", **st)
            ax.axvline(max(bar, 1e-6), color="k", linestyle=":", linewidth=1.0, label=f"bar {bar:g}")
            ax.set_xscale("log")
            ax.set_ylim(0, 1.02)
            _panel(ax, f"{s}", label, "fraction of draws")
            ax.legend(fontsize=6, loc="lower right", framealpha=0.7)
    o = result.options
    fig.suptitle(f"Monte-Carlo sweep: {len(result.draws)} draws, law {o['gains']}, "
                 f"bars {o['bars'] if isinstance(o['bars'], str) else 'custom'}", fontsize=11)
    return fig


def sweep_figure(result, path: Union[str, "os.PathLike[str]"], dpi: int = 120) -> str:
    """Saves :func:`sweep_figure_obj` as a PNG; returns the path."""
    sweep_figure_obj(result).savefig(path, dpi=dpi)
    return os.fspath(path)
