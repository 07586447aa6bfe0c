"""Type stubs of the native module ``ahpf._ahpf`` (Rust, pyo3).

Units: m, rad, s, N, N·m, kg. Poses ``(x m, y m, θ rad)``, twists ``(m/s, m/s, rad/s)``,
wrenches ``(f_x N, f_y N, τ_z N·m)`` in world axes; arm 1 first in every pair.
"""

import os
from typing import Any, Callable, Dict, Iterable, List, Literal, Mapping, Optional, Tuple, Union

from typing_extensions import Self, TypedDict, Unpack, final

import numpy as np
import numpy.typing as npt

from .trace import Trace

_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]
_PathLike = Union[str, "os.PathLike[str]"]
_SurfaceLike = Union[
    None,
    "Surface",
    Tuple[Literal["none"]],
    Tuple[Literal["flat"], _ArrayLike, _ArrayLike],
    Tuple[Literal["disc"], _ArrayLike, float],
]
_GainsLike = Union[Literal["paper", "tuned", "consistent", "full-wrench"], Mapping[str, Union[float, str]], None]

class _ControllerOptions(TypedDict, total=False):
    """The keyword options of :class:`Controller` (and of :class:`Simulation`)."""

    gains: _GainsLike
    sliding: Optional[Literal["paper", "chain_projected"]]
    contact_mass: Optional[Literal["identified", "adaptive", "fixed"]]
    limits: Optional[Mapping[str, Any]]
    vision_filter: Union[float, bool, None]

class _ScenarioOptions(TypedDict, total=False):
    """The keyword options of :class:`Scenario` (and of :class:`Simulation`)."""

    blend: Union[bool, float, None]
    duration_s: Optional[float]
    hold_heading_after_s: Optional[float]
    lambda_id: Optional[float]
    lambda_td: Optional[float]

class _SimulationOptions(_ControllerOptions, _ScenarioOptions, total=False):
    """The keyword options of :class:`Simulation` (``SPEC_KEYS`` less ``scenario``,
    ``controller`` and ``mcap``)."""

    substeps: Optional[int]
    solver_iterations: Optional[int]
    layout: Optional[str]
    dt_s: Optional[float]
    noise: Optional[Mapping[str, Any]]
    plant: Optional[Mapping[str, Any]]
    retraction: Optional[_ArrayLike]

__all__ = [
    "CHANNELS",
    "HAS_LIVE",
    "Controller",
    "DEFAULTS",
    "ESTIMATE_KEYS",
    "GAIN_KEYS",
    "GAIN_PRESETS",
    "InternalError",
    "MC_BAR_NAMES",
    "MC_RANGES",
    "METRIC_HEADERS",
    "PACKED_INPUTS",
    "PAPER_SYSTEM",
    "SPEC_KEYS",
    "Scenario",
    "Simulation",
    "SimulationError",
    "StepError",
    "Surface",
    "TRACE_COLUMNS",
    "TRACE_DESCRIPTIONS",
    "__version__",
    "_test_panic",
    "in_window",
    "markdown_table",
    "mc_bars",
    "mc_draw",
    "mc_replay",
    "mc_sweep",
    "metrics_keys",
    "read_mcap",
    "sweep",
    "tip_error",
    "tip_error_normal_tangential",
    "trace_fields",
]

__version__: str
#: Whether this build serves ``Simulation(..., live=ADDR)`` (the wheel's ``live`` feature).
HAS_LIVE: bool
#: ``(topic, schema name)`` of every channel of a trace (MCAP file and live server).
CHANNELS: List[Tuple[str, str]]
GAIN_KEYS: List[str]
GAIN_PRESETS: List[str]
SPEC_KEYS: List[str]
ESTIMATE_KEYS: List[str]
#: ``(metric key, column header)`` of every numeric metric, in order (the Rust ``Metrics``'s
#: one field list; the six-run table's headers).
METRIC_HEADERS: List[Tuple[str, str]]
#: ``(name, shape of one sample)`` of every trace column, in the Rust ``Trace``'s order.
TRACE_COLUMNS: List[Tuple[str, List[int]]]
#: ``(name, meaning and units)`` of every trace column.
TRACE_DESCRIPTIONS: List[Tuple[str, str]]
#: ``(name, shape)`` of the segments of ``Controller.step_packed``'s input array (47,).
PACKED_INPUTS: List[Tuple[str, List[int]]]
#: The paper system (``ahpf_core::config::paper_system``): link lengths/masses, object
#: mass/inertia, grasp and tip distances, gravity.
PAPER_SYSTEM: Dict[str, Any]
#: The defaults of a run: ``duration_s``, ``dt_s``, ``substeps``, ``solver_iterations``, ``layout``,
#: ``contact_stiffness_n_per_m``, ``blend_s``, ``gains``, ``metric_window_s``, …
DEFAULTS: Dict[str, Any]

class StepError(ValueError):
    """A control step rejected its input (or broke down numerically); the controller state
    is unchanged. ``argument`` names the offending argument (or None), ``kind`` the core
    error (``NonFinite``, ``InvalidTimeStep``, ``JointOutOfRange``, ``GraspInconsistent``,
    ``TipInconsistent``, ``WrenchTooLarge``, ``RateTooLarge``, ``SurfaceUndefined``, ``PseudoinverseFailed``,
    ``NonFiniteOutput``)."""

    argument: Optional[str]
    kind: str

class SimulationError(RuntimeError):
    """The simulated plant failed (diverged, or an internal error)."""

class InternalError(RuntimeError):
    """A Rust panic, caught: a bug. The object that raised it is no longer usable."""

@final
class Surface:
    """A constraint surface known to the controller."""

    @staticmethod
    def none() -> "Surface":
        """Free space: no contact-force loop."""
    @staticmethod
    def flat(point: _ArrayLike, normal: _ArrayLike) -> "Surface":
        """Half-plane environment ``{p : normal·(p − point) < 0}``; ``point`` (2,) m on the
        boundary, ``normal`` (2,) the unit outward normal."""
    @staticmethod
    def disc(centre: _ArrayLike, radius: float) -> "Surface":
        """Disc environment of ``radius`` m about ``centre`` (2,) m."""
    @staticmethod
    def from_line(a: float, b: float, c: float) -> "Surface":
        """The line ``a·x + b·y = c``, environment on the side ``a·x + b·y > c``."""
    @property
    def kind(self) -> Literal["none", "flat", "disc"]: ...
    @property
    def params(self) -> Dict[str, Any]:
        """``{}``, ``{"point", "normal"}`` or ``{"centre", "radius"}``."""
    def at(self, p: _ArrayLike) -> Optional[Tuple[float, _FloatArray]]:
        """Penetration (m, > 0 inside) and unit outward normal at tip position ``p`` (2,)."""

@final
class Controller:
    """The AHPF (adaptive) or CHPF (every adaptation frozen) law with its state.

    ``scheme``: ``"ahpf"`` or ``"chpf"``. ``gains``: a preset of ``GAIN_PRESETS``
    (``"full-wrench"``, the default: every internal direction controlled, a consistent
    contact equilibrium, gated force terms, the identified payload; ``"paper"``: §5 of the
    paper, its law as published; ``"tuned"``: force integrals ×10; ``"consistent"``:
    γ_t = 0, β ×10 and the chain-projected sliding variable) — the same
    configurations as ``ahpf-sim --gains`` — or a dict of overrides of ``GAIN_KEYS`` with an
    optional ``"preset"``. ``sliding``: ``"paper"`` or ``"chain_projected"``.
    ``contact_mass``: ``"identified"``, ``"adaptive"`` or ``"fixed"``. ``limits``: a dict
    of input-limit overrides (see :attr:`limits`). ``vision_filter``: vision low-pass time
    constant (s) or False.
    """

    def __new__(
        cls, scheme: Literal["ahpf", "chpf"] = "ahpf", **options: Unpack[_ControllerOptions]
    ) -> Self: ...
    def step(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        x_e: _ArrayLike,
        xd_e: _ArrayLike,
        x_t: _ArrayLike,
        xd_t: _ArrayLike,
        f_e: _ArrayLike,
        x_td: _ArrayLike,
        xd_td: _ArrayLike,
        xdd_td: _ArrayLike,
        lambda_id: float,
        lambda_td: float,
        surface: _SurfaceLike = None,
        dt: float = 0.001,
        vision_fresh: bool = True,
    ) -> _FloatArray:
        """One control period; returns the saturated joint torques τ (6,), N·m.

        ``q`` (6,) rad, ``qd`` (6,) rad/s: encoders. ``x_e``, ``xd_e`` (2, 3): vision poses and
        twists of the two end-effectors. ``x_t``, ``xd_t`` (3,): of the tool tip. ``f_e``
        (2, 3): wrist wrenches each end-effector exerts on the object. ``x_td``, ``xd_td``,
        ``xdd_td`` (3,): desired tip pose, twist, acceleration. ``lambda_id``: desired
        squeeze force, N; ``lambda_td``: desired contact force, N. ``surface``: the known
        constraint surface. ``dt``: time since the previous call, s. ``vision_fresh``:
        ``False`` when the camera repeated its last frame (a dropped frame: the vision filter
        only predicts over it).

        Raises ``StepError`` on rejected input (state unchanged), ``ValueError`` for wrong
        shapes or non-finite values, ``TypeError`` for non-real dtypes.
        """
    def step_packed(
        self,
        inputs: _FloatArray,
        out: Optional[_FloatArray] = None,
        *,
        surface: _SurfaceLike = None,
        dt: float = 0.001,
        vision_fresh: bool = True,
    ) -> _FloatArray:
        """``step`` with the measurement and reference in one contiguous float64 array (47,)
        (``PACKED_INPUTS``; see :meth:`pack`); writes τ into ``out`` (6,) if given and
        returns it."""
    @staticmethod
    def pack(
        q: _ArrayLike,
        qd: _ArrayLike,
        x_e: _ArrayLike,
        xd_e: _ArrayLike,
        x_t: _ArrayLike,
        xd_t: _ArrayLike,
        f_e: _ArrayLike,
        x_td: _ArrayLike,
        xd_td: _ArrayLike,
        xdd_td: _ArrayLike,
        lambda_id: float,
        lambda_td: float,
    ) -> _FloatArray:
        """The input array of :meth:`step_packed` from the arguments of :meth:`step`."""
    def _time_core_step(
        self,
        n: int,
        q: _ArrayLike,
        qd: _ArrayLike,
        x_e: _ArrayLike,
        xd_e: _ArrayLike,
        x_t: _ArrayLike,
        xd_t: _ArrayLike,
        f_e: _ArrayLike,
        x_td: _ArrayLike,
        xd_td: _ArrayLike,
        xdd_td: _ArrayLike,
        lambda_id: float,
        lambda_td: float,
        surface: _SurfaceLike = None,
        dt: float = 0.001,
    ) -> float:
        """Mean ns per Rust step over ``n`` calls with these inputs (benchmarking only)."""
    def begin_tare(self, start: Optional[_ArrayLike] = None) -> None:
        """Run the tare maneuver before the task, about ``start`` (``None``: the first tare
        step's ``x_td``); raises ``ValueError`` if the controller has no tare."""
    def end_tare(self) -> None:
        """Leave the tare at once."""
    @property
    def tare_active(self) -> bool:
        """Whether the next ``step`` runs the tare maneuver."""
    @property
    def tare_remaining_s(self) -> float:
        """Time left of the tare maneuver, s."""
    @property
    def tare_duration_s(self) -> Optional[float]:
        """Length of the controller's tare maneuver, s (``None``: none)."""
    def reset(self) -> None:
        """Back to the initial state."""
    def estimates(self) -> Dict[str, Any]:
        """Every estimate and diagnostic signal (the attributes below) as a dict."""
    @property
    def scheme(self) -> Literal["ahpf", "chpf"]: ...
    @property
    def gains(self) -> Dict[str, Any]:
        """The gains (``GAIN_KEYS``) and ``"preset"``."""
    @property
    def limits(self) -> Dict[str, Any]:
        """The input limits (the keys ``limits=`` accepts)."""
    @property
    def vision_filter(self) -> Optional[float]:
        """Vision low-pass time constant, s, or None."""
    @property
    def tau(self) -> Optional[_FloatArray]:
        """Torques of the last successful step (6,), N·m."""
    @property
    def saturated(self) -> Optional[npt.NDArray[np.bool_]]:
        """Per joint, whether the last step's torque was clipped (6,)."""
    @property
    def theta_k(self) -> _FloatArray:
        """θ̂_k: the six estimated link lengths, m (6,)."""
    @property
    def theta_d(self) -> _FloatArray:
        """θ̂_d: arm dynamics parameters per arm (2, 9)."""
    @property
    def theta_jod(self) -> _FloatArray:
        """θ̂_Jod = (m̂_o ϑ; Î_o ϑ) (14,)."""
    @property
    def theta_ft(self) -> _FloatArray:
        """θ̂_ft (7,)."""
    @property
    def theta_fi(self) -> _FloatArray:
        """θ̂_fI (7,)."""
    @property
    def com_eq19(self) -> _FloatArray:
        """COM estimate of eq. 19, world, m (2,)."""
    @property
    def com_rls(self) -> _FloatArray:
        """COM identified by the RLS, world, m (2,)."""
    @property
    def mass_rls(self) -> float:
        """Object mass identified by the RLS, kg."""
    @property
    def inertia_rls(self) -> float:
        """Object inertia identified by the RLS, kg·m²."""
    @property
    def mass_contact(self) -> float:
        """Mass used by the contact-force estimator, kg."""
    @property
    def lambda_t_hat(self) -> float:
        """Estimated contact force λ̂_t (eq. 15), N."""
    @property
    def lambda_i(self) -> float:
        """Measured internal force λ_I (eq. 13), N."""
    @property
    def in_contact(self) -> bool:
        """Whether the contact loop considered the tip in contact."""
    @property
    def dl_ft(self) -> float:
        """Contact-force error integral, N·s."""
    @property
    def dl_fi(self) -> float:
        """Internal-force error integral, N·s."""
    @property
    def s(self) -> _FloatArray:
        """Sliding variable (eq. 29), rad/s (6,)."""
    @property
    def qd_r(self) -> _FloatArray:
        """Reference joint rates (eq. 26), rad/s (6,)."""
    @property
    def xd_t_hat(self) -> _FloatArray:
        """Tip velocity estimate (eq. 17) (3,)."""
    @property
    def rt_jt(self) -> _FloatArray:
        """R_t J_tᵀ as used (3,)."""
    @property
    def com_f_hat(self) -> _FloatArray:
        """f̂ of eq. 19: COM → grasp 1, grasp 2, tip, object frame, m (3, 2)."""
    @property
    def steps(self) -> int:
        """Successful steps since construction or reset()."""

@final
class Scenario:
    """One of the paper's scenarios: ``"S1"`` free space, ``"S2"`` flat ceiling, ``"S3"``
    disc. ``blend``: True (default, offsets blended in over 1 s), False (raw step) or a blend
    length in s."""

    def __new__(
        cls, id: Literal["S1", "S2", "S3"] = "S1", **options: Unpack[_ScenarioOptions]
    ) -> Self: ...
    @property
    def id(self) -> str: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def lambda_id(self) -> float:
        """Desired squeeze force, N."""
    @property
    def lambda_td(self) -> float:
        """Desired contact force, N."""
    @property
    def has_contact(self) -> bool: ...
    @property
    def blend_s(self) -> Optional[float]: ...
    @property
    def surface(self) -> Surface: ...
    def desired(self, t: float) -> Tuple[_FloatArray, _FloatArray, _FloatArray]:
        """Desired tip pose, twist, acceleration at ``t`` s, each (3,)."""

@final
class Simulation:
    """A closed-loop simulation: plant (rapier2d), sensors and controller.

    ``gains``: as :class:`Controller` (default ``"full-wrench"``, as ``ahpf-sim``). ``layout``: the
    plant's joint layout, ``"impulse"`` (default, layout A: every joint an impulse joint) or
    ``"multibody"`` (layout C: two multibodies and one loop joint), each at its own default
    resolution. ``substeps``: physics substeps per control period (default the layout's: 1 in
    A, 2 in C). ``solver_iterations`` (default the layout's: 24 in A, 8 in C). ``dt_s``: control period
    (default 0.001 s). ``blend``: as :class:`Scenario`. ``noise``: a dict of sensor settings
    (``vision_pos_noise_m``, ``vision_angle_noise_rad``, ``vision_vel_noise``,
    ``ft_force_noise_n``, ``ft_torque_noise_nm``, ``ft_bias`` (2, 3), ``vision_latency_steps``,
    ``vision_dropouts`` [(t0, t1)], ``encoder_noise_rad``, ``encoder_rate_noise_rad_s``,
    ``seed``). ``plant``: overrides of the true plant (``object_mass_kg``,
    ``object_inertia_kgm2``, ``link_masses_kg``, ``link_inertias_kgm2``, ``link_com_m``,
    ``contact_stiffness_n_per_m``, ``gravity_mps2``). ``retraction``: (t0 s, t1 s, distance
    m) the surface moves away unannounced.

    ``live``: ``"host:port"`` (port 0: any free one; see :attr:`live_url`) serves the run's
    channels (:data:`CHANNELS`) over the Foxglove WebSocket protocol while :meth:`run` goes
    (open it in Foxglove: Open connection → Foxglove WebSocket); ``run`` starts once a client
    subscribes, or after ``live_wait_s`` seconds (``None``: waits for one), paced to the wall
    clock with ``live_realtime``. Needs a build with the ``live`` feature (:data:`HAS_LIVE`).
    """

    def __new__(
        cls,
        scenario: Literal["S1", "S2", "S3"] = "S1",
        controller: Literal["ahpf", "chpf"] = "ahpf",
        *,
        live: Optional[str] = None,
        live_realtime: bool = False,
        live_wait_s: Optional[float] = None,
        **options: Unpack[_SimulationOptions],
    ) -> Self: ...
    @property
    def live_url(self) -> Optional[str]:
        """``ws://host:port`` of the live server (``None`` without ``live`` or after ``run``)."""
    def apply_torque(self, tau: _ArrayLike) -> None:
        """Advance the plant one period under ``tau`` (6, N·m) without the simulation's own
        controller (close your own ``Controller`` around ``plant_state()``)."""
    def step(self) -> Dict[str, Any]:
        """One control period; the sample (``Trace`` column names). Raises ``StepError`` if
        the controller rejects its input (plant not advanced), ``SimulationError`` if the
        plant fails."""
    def run(self, mcap: Optional[_PathLike] = None) -> Trace:
        """Runs to the end (after any ``step()`` calls) with the GIL released; writes an
        MCAP trace to ``mcap`` if given."""
    def trace(self) -> Trace:
        """The samples of the ``step()`` calls so far."""
    def estimates(self) -> Dict[str, Any]:
        """The controller's estimates now (as ``Controller.estimates()``)."""
    def plant_state(self) -> Dict[str, Any]:
        """The plant's exact state now (``q``, ``qd``, ``x_e`` (2, 3), ``xd_e``, ``x_t``,
        ``xd_t``, ``f_e`` (2, 3), ``com``, ``object_angle``, ``contact_force``, …)."""
    @property
    def time_s(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def total_steps(self) -> int: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def controller(self) -> str: ...
    @property
    def info(self) -> Dict[str, Any]: ...

def sweep(
    specs: Iterable[Mapping[str, Any]],
    threads: Optional[int] = None,
    *,
    keep_traces: bool = True,
    progress: Optional[Callable[[int, int], Any]] = None,
    on_error: Literal["raise", "return"] = "raise",
) -> List[Any]:
    """Runs ``Simulation(**spec).run(mcap=spec.get("mcap"))`` for every spec in parallel
    Rust threads with the GIL released; one ``Trace`` per spec, in order."""

MC_RANGES: Dict[str, Any]
MC_BAR_NAMES: List[str]

def mc_sweep(
    seed: int,
    first: int,
    count: int,
    options: Optional[Mapping[str, Any]] = None,
    *,
    threads: Optional[int] = None,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> List[Dict[str, Any]]:
    """Draws ``first .. first + count`` of the Monte-Carlo sweep with master seed ``seed``,
    every scenario × controller of ``options``, on Rust threads with the GIL released."""

def mc_replay(
    seeds: Iterable[int],
    options: Optional[Mapping[str, Any]] = None,
    *,
    threads: Optional[int] = None,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> List[Dict[str, Any]]:
    """The draws of the given draw seeds alone (``"index": None``)."""

def mc_draw(seed: int, index: Optional[int] = None, options: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """The draw of draw seed ``seed`` (or of draw ``index`` of the sweep with master seed ``seed``)."""

def mc_bars(name: str) -> Dict[str, Any]:
    """The bar set ``name`` (one of ``MC_BAR_NAMES``)."""

def read_mcap(path: _PathLike) -> Trace:
    """Reads an ``ahpf-sim`` MCAP trace (tolerates truncation: ``complete`` False)."""

def markdown_table(metrics: Iterable[Mapping[str, Any]]) -> str:
    """The Markdown table of several runs, as ``ahpf-sim run --all`` prints it."""

def metrics_keys() -> List[str]:
    """The metrics' keys in ``ahpf-sim run --json`` order."""

def trace_fields() -> List[str]:
    """The Rust ``Trace``'s field names (to check the bindings)."""

def in_window(t_s: _FloatArray, t0: float, t1: float) -> npt.NDArray[np.bool_]:
    """Whether each time lies in ``[t0, t1]`` as the metrics take a window (both ends to 1 ns)."""

def tip_error(x_td: _FloatArray, x_t: _FloatArray) -> _FloatArray:
    """``x_td − x_t`` per sample (N, 3), the heading wrapped to (−π, π] (the core's wrap)."""

def tip_error_normal_tangential(x_td: _FloatArray, x_t: _FloatArray, normal: _FloatArray) -> _FloatArray:
    """The tip position error along the surface normal and tangent per sample (N, 2), m."""

def _test_panic(where_: str) -> None:
    """Panics in Rust (``"guard"`` or ``"thread"``), to test ``InternalError``."""
