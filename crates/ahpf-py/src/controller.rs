//! `Controller`: the control law for a plant the user brings.

use std::time::Instant;

use ahpf_core::{
    Command, Controller as CoreController, Diagnostics, Measurement, Reference, Scheme, State,
};
use nalgebra::{Vector3, Vector6};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::args;
use crate::convert;
use crate::errors;
use crate::packed::{PACKED_LEN, packed_input, unpack};
use crate::settings::{
    self,
    controller::{ControllerSettings, gains_items, limits_items},
};
use crate::surface::parse_surface;

/// The AHPF or CHPF control law with its state.
#[pyclass(module = "ahpf._ahpf")]
pub struct Controller {
    ctrl: CoreController<f64>,
    state: State<f64>,
    gains_name: String,
    last: Option<Command<f64>>,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

fn pair(a: [f64; 6]) -> [Vector3<f64>; 2] {
    [
        Vector3::new(a[0], a[1], a[2]),
        Vector3::new(a[3], a[4], a[5]),
    ]
}

impl Controller {
    /// The last accepted step's diagnostics (the controller's initial ones before any).
    fn diagnostics(&self) -> Diagnostics<f64> {
        self.last
            .map_or_else(|| self.ctrl.initial_diagnostics(), |c| c.diagnostics)
    }

    #[allow(clippy::too_many_arguments)]
    fn inputs(
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        x_e: &Bound<'_, PyAny>,
        xd_e: &Bound<'_, PyAny>,
        x_t: &Bound<'_, PyAny>,
        xd_t: &Bound<'_, PyAny>,
        f_e: &Bound<'_, PyAny>,
        x_td: &Bound<'_, PyAny>,
        xd_td: &Bound<'_, PyAny>,
        xdd_td: &Bound<'_, PyAny>,
        lambda_id: f64,
        lambda_td: f64,
        surface: Option<&Bound<'_, PyAny>>,
        dt: f64,
    ) -> PyResult<(Measurement<f64>, Reference<f64>, f64)> {
        let m = Measurement {
            q: Vector6::from(args::floats::<6>(q, "q", &[6])?),
            qd: Vector6::from(args::floats::<6>(qd, "qd", &[6])?),
            x_e: pair(args::floats::<6>(x_e, "x_e", &[2, 3])?),
            xd_e: pair(args::floats::<6>(xd_e, "xd_e", &[2, 3])?),
            x_t: v3(args::floats::<3>(x_t, "x_t", &[3])?),
            xd_t: v3(args::floats::<3>(xd_t, "xd_t", &[3])?),
            f_e: pair(args::floats::<6>(f_e, "f_e", &[2, 3])?),
            vision_fresh: true,
        };
        let r = Reference {
            x_td: v3(args::floats::<3>(x_td, "x_td", &[3])?),
            xd_td: v3(args::floats::<3>(xd_td, "xd_td", &[3])?),
            xdd_td: v3(args::floats::<3>(xdd_td, "xdd_td", &[3])?),
            lambda_id: args::check_finite(lambda_id, "lambda_id")?,
            lambda_td: args::check_finite(lambda_td, "lambda_td")?,
            surface: parse_surface(surface)?,
        };
        let dt = args::check_finite(dt, "dt")?;
        Ok((m, r, dt))
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (scheme="ahpf", **options))]
    fn new(py: Python<'_>, scheme: &str, options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let kw = settings::kwargs_dict(
            py,
            &[("scheme", PyString::new(py, scheme).into_any())],
            options,
            "Controller",
        )?;
        let spec = settings::from_py::<ControllerSettings>(kw.as_any(), "")?.build()?;
        let ctrl = CoreController::new(spec.config);
        let state = ctrl.initial_state();
        Ok(Self {
            ctrl,
            state,
            gains_name: spec.gains_name(),
            last: None,
        })
    }

    /// One control period. Poses `(x m, y m, θ rad)`, twists `(m/s, m/s, rad/s)`, wrenches
    /// `(N, N, N·m)` that each end-effector exerts on the object (world axes, at the grasp
    /// point); arm 1 first. Returns the saturated joint torques `τ` (6,), N·m.
    ///
    /// Raises `StepError` (a `ValueError`) on rejected input, leaving the state unchanged.
    #[pyo3(signature = (q, qd, x_e, xd_e, x_t, xd_t, f_e, x_td, xd_td, xdd_td, lambda_id, lambda_td, surface=None, dt=0.001, vision_fresh=true))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_e: &Bound<'py, PyAny>,
        xd_e: &Bound<'py, PyAny>,
        x_t: &Bound<'py, PyAny>,
        xd_t: &Bound<'py, PyAny>,
        f_e: &Bound<'py, PyAny>,
        x_td: &Bound<'py, PyAny>,
        xd_td: &Bound<'py, PyAny>,
        xdd_td: &Bound<'py, PyAny>,
        lambda_id: f64,
        lambda_td: f64,
        surface: Option<&Bound<'py, PyAny>>,
        dt: f64,
        vision_fresh: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (mut m, r, dt) = Self::inputs(
            q, qd, x_e, xd_e, x_t, xd_t, f_e, x_td, xd_td, xdd_td, lambda_id, lambda_td, surface,
            dt,
        )?;
        m.vision_fresh = vision_fresh;
        let ctrl = &self.ctrl;
        let state = &mut self.state;
        let res = errors::guard("Controller.step", || Ok(ctrl.step(state, &m, &r, dt)))?;
        match res {
            Ok(cmd) => {
                self.last = Some(cmd);
                Ok(PyArray1::from_slice(py, cmd.tau.as_slice()))
            }
            Err(e) => Err(errors::step_error(py, &e)),
        }
    }

    /// One control period from one contiguous float64 array `inputs` (47,) holding the
    /// arguments of `step` from `q` to `lambda_td` in order (`PACKED_INPUTS`; build it once
    /// with `Controller.pack` and update it in place). Writes the torques into `out` ((6,)
    /// float64) if given and returns it, else returns a new array. The fast form of `step`:
    /// no per-argument conversion; non-finite inputs are rejected by the core (`StepError`
    /// naming the input).
    #[pyo3(signature = (inputs, out=None, *, surface=None, dt=0.001, vision_fresh=true))]
    fn step_packed<'py>(
        &mut self,
        py: Python<'py>,
        inputs: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
        surface: Option<&Bound<'py, PyAny>>,
        dt: f64,
        vision_fresh: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let z = packed_input(inputs)?;
        let (mut m, r) = unpack(&z, parse_surface(surface)?);
        m.vision_fresh = vision_fresh;
        let ctrl = &self.ctrl;
        let state = &mut self.state;
        let res = errors::guard(
            "Controller.step_packed",
            || Ok(ctrl.step(state, &m, &r, dt)),
        )?;
        let cmd = res.map_err(|e| errors::step_error(py, &e))?;
        self.last = Some(cmd);
        match out {
            None => Ok(PyArray1::from_slice(py, cmd.tau.as_slice())),
            Some(o) => {
                let a = o.cast::<PyArray1<f64>>().map_err(|_| {
                    PyTypeError::new_err("argument `out` must be a (6,) float64 numpy array")
                })?;
                {
                    let mut rw = a.try_readwrite().map_err(|e| {
                        PyValueError::new_err(format!("argument `out` cannot be written: {e}"))
                    })?;
                    let s = rw
                        .as_slice_mut()
                        .map_err(|_| PyValueError::new_err("argument `out` must be contiguous"))?;
                    if s.len() != 6 {
                        return Err(PyValueError::new_err(format!(
                            "argument `out` must have shape (6,), got ({},)",
                            s.len()
                        )));
                    }
                    s.copy_from_slice(cmd.tau.as_slice());
                }
                Ok(a.clone())
            }
        }
    }

    /// The `inputs` array of `step_packed` from the arguments of `step` (checked as `step`
    /// checks them), (47,) float64.
    #[staticmethod]
    #[pyo3(signature = (q, qd, x_e, xd_e, x_t, xd_t, f_e, x_td, xd_td, xdd_td, lambda_id, lambda_td))]
    #[allow(clippy::too_many_arguments)]
    fn pack<'py>(
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_e: &Bound<'py, PyAny>,
        xd_e: &Bound<'py, PyAny>,
        x_t: &Bound<'py, PyAny>,
        xd_t: &Bound<'py, PyAny>,
        f_e: &Bound<'py, PyAny>,
        x_td: &Bound<'py, PyAny>,
        xd_td: &Bound<'py, PyAny>,
        xdd_td: &Bound<'py, PyAny>,
        lambda_id: f64,
        lambda_td: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (m, r, _) = Self::inputs(
            q, qd, x_e, xd_e, x_t, xd_t, f_e, x_td, xd_td, xdd_td, lambda_id, lambda_td, None,
            0.001,
        )?;
        let mut z = Vec::with_capacity(PACKED_LEN);
        z.extend_from_slice(m.q.as_slice());
        z.extend_from_slice(m.qd.as_slice());
        for v in m.x_e.iter().chain(&m.xd_e) {
            z.extend_from_slice(v.as_slice());
        }
        z.extend_from_slice(m.x_t.as_slice());
        z.extend_from_slice(m.xd_t.as_slice());
        for v in &m.f_e {
            z.extend_from_slice(v.as_slice());
        }
        for v in [r.x_td, r.xd_td, r.xdd_td] {
            z.extend_from_slice(v.as_slice());
        }
        z.push(r.lambda_id);
        z.push(r.lambda_td);
        debug_assert_eq!(z.len(), PACKED_LEN);
        Ok(PyArray1::from_vec(py, z))
    }

    /// Times `n` calls of the Rust step alone with these inputs (the state advances); returns
    /// the mean nanoseconds per call. For measuring the Python call overhead.
    #[pyo3(signature = (n, q, qd, x_e, xd_e, x_t, xd_t, f_e, x_td, xd_td, xdd_td, lambda_id, lambda_td, surface=None, dt=0.001))]
    #[allow(clippy::too_many_arguments)]
    fn _time_core_step(
        &mut self,
        n: usize,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        x_e: &Bound<'_, PyAny>,
        xd_e: &Bound<'_, PyAny>,
        x_t: &Bound<'_, PyAny>,
        xd_t: &Bound<'_, PyAny>,
        f_e: &Bound<'_, PyAny>,
        x_td: &Bound<'_, PyAny>,
        xd_td: &Bound<'_, PyAny>,
        xdd_td: &Bound<'_, PyAny>,
        lambda_id: f64,
        lambda_td: f64,
        surface: Option<&Bound<'_, PyAny>>,
        dt: f64,
    ) -> PyResult<f64> {
        let (m, r, dt) = Self::inputs(
            q, qd, x_e, xd_e, x_t, xd_t, f_e, x_td, xd_td, xdd_td, lambda_id, lambda_td, surface,
            dt,
        )?;
        let n = n.max(1);
        let start = Instant::now();
        for _ in 0..n {
            let r = self.ctrl.step(&mut self.state, &m, &r, dt);
            if let Ok(c) = std::hint::black_box(r) {
                self.last = Some(c);
            }
        }
        Ok(start.elapsed().as_nanos() as f64 / n as f64)
    }

    /// Runs the tare maneuver before the task (the default law's payload identification
    /// needs it to tell the F/T biases from the payload): the next ``step`` calls track the
    /// maneuver about ``start`` (``(x, y, θ)``, m, m, rad; ``None``: the first tare step's
    /// ``x_td``) with the task's force set points and surface, whatever pose they are given,
    /// for ``tare_duration_s``; then the task's reference acts again. ``tare_active`` tells
    /// when it is over. Raises ``ValueError`` if the controller has no tare (``paper``, CHPF).
    #[pyo3(signature = (start=None))]
    fn begin_tare(&mut self, start: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let start = start
            .map(|s| args::floats::<3>(s, "start", &[3]).map(v3))
            .transpose()?;
        self.ctrl
            .begin_tare(&mut self.state, start.as_ref())
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Leaves the tare at once (the task's reference acts from the next step).
    fn end_tare(&mut self) {
        self.ctrl.end_tare(&mut self.state);
    }

    /// Whether the next ``step`` runs the tare maneuver.
    #[getter]
    fn tare_active(&self) -> bool {
        self.state.tare().is_some()
    }

    /// Time left of the tare maneuver, s (0 when none is running).
    #[getter]
    fn tare_remaining_s(&self) -> f64 {
        match (self.state.tare(), self.ctrl.tare_plan()) {
            (Some(p), Some(plan)) => plan.duration_s - p.elapsed_s,
            _ => 0.0,
        }
    }

    /// Length of the controller's tare maneuver, s (``None``: it has none).
    #[getter]
    fn tare_duration_s(&self) -> Option<f64> {
        self.ctrl.tare_plan().map(|p| p.duration_s)
    }

    /// Back to the initial state (every estimate at its initial value).
    fn reset(&mut self) {
        self.state = self.ctrl.initial_state();
        self.last = None;
    }

    /// `"ahpf"` or `"chpf"`.
    #[getter]
    fn scheme(&self) -> &'static str {
        match self.ctrl.config().scheme() {
            Scheme::Ahpf => "ahpf",
            Scheme::Chpf => "chpf",
        }
    }

    /// The gains as a dict (names as accepted by `gains=`), plus `"preset"`.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("preset", &self.gains_name)?;
        for (k, v) in gains_items(self.ctrl.config().gains()) {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// Time constant of the controller's vision low-pass filter, s, or None.
    #[getter]
    fn vision_filter(&self) -> Option<f64> {
        self.ctrl.config().vision_filter_tau_s()
    }

    /// The input limits as a dict (names as accepted by `limits=`).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in limits_items(self.ctrl.config().limits()) {
            match (k, v.len()) {
                ("grasp_distance_m" | "tip_distance_m", 0) => d.set_item(k, py.None())?,
                ("grasp_distance_m" | "tip_distance_m", _) => d.set_item(k, (v[0], v[1]))?,
                (_, 1) => d.set_item(k, v[0])?,
                _ => d.set_item(k, PyArray1::from_vec(py, v))?,
            }
        }
        Ok(d)
    }

    /// The torques of the last successful step (6,), N·m, or None.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.last
            .map(|c| PyArray1::from_slice(py, c.tau.as_slice()))
    }

    /// Per joint, whether the last step's torque was clipped by the limit (6,) bool, or None.
    #[getter]
    fn saturated<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<bool>>> {
        self.last.map(|c| PyArray1::from_slice(py, &c.saturated))
    }

    /// Every estimate and diagnostic signal as a dict (the same names as the attributes).
    fn estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::state_dict(py, &self.state, &self.diagnostics())
    }

    /// θ̂_k: the six estimated link lengths (l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃), m, (6,).
    #[getter]
    fn theta_k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "theta_k")
    }

    /// θ̂_d: arm dynamics parameters per arm (lumped, docs/regressors.md#dynamics), (2, 9).
    #[getter]
    fn theta_d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "theta_d")
    }

    /// θ̂_Jod = (m̂_o ϑ; Î_o ϑ): object dynamics parameters, (14,).
    #[getter]
    fn theta_jod<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "theta_jod")
    }

    /// θ̂_ft: contact-force regressor parameters (first entry fixed at 1), (7,).
    #[getter]
    fn theta_ft<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "theta_ft")
    }

    /// θ̂_fI: internal-force regressor parameters (first entry fixed at 1), (7,).
    #[getter]
    fn theta_fi<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "theta_fi")
    }

    /// COM estimate of eq. 19, world frame, m, (2,).
    #[getter]
    fn com_eq19<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "com_eq19")
    }

    /// COM identified by the wrist-wrench RLS, world frame, m, (2,).
    #[getter]
    fn com_rls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "com_rls")
    }

    /// Object mass identified by the RLS, kg.
    #[getter]
    fn mass_rls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "mass_rls")
    }

    /// Object inertia about its COM identified by the RLS, kg·m².
    #[getter]
    fn inertia_rls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "inertia_rls")
    }

    /// Object mass used by the contact-force estimator, kg.
    #[getter]
    fn mass_contact<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "mass_contact")
    }

    /// Estimated contact force λ̂_t (eq. 15, signed; 0 in free space), N.
    #[getter]
    fn lambda_t_hat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "lambda_t_hat")
    }

    /// Measured internal (squeeze) force λ_I (eq. 13), N.
    #[getter]
    fn lambda_i<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "lambda_i")
    }

    /// Whether the contact-force loop considered the tip in contact.
    #[getter]
    fn in_contact<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "in_contact")
    }

    /// Contact-force error integral Δλ_Ft (eq. 23), N·s.
    #[getter]
    fn dl_ft<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "dl_ft")
    }

    /// Internal-force error integral Δλ_FI (eq. 24), N·s.
    #[getter]
    fn dl_fi<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "dl_fi")
    }

    /// Sliding variable s = q̇_r − q̇ (eq. 29) as used, rad/s, (6,).
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "s")
    }

    /// Reference joint rates q̇_r (eq. 26), rad/s, (6,).
    #[getter]
    fn qd_r<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "qd_r")
    }

    /// Tip velocity estimate (eq. 17), (m/s, m/s, rad/s), (3,).
    #[getter]
    fn xd_t_hat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "xd_t_hat")
    }

    /// R_t J_tᵀ as used (zero in free space), (3,).
    #[getter]
    fn rt_jt<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "rt_jt")
    }

    /// f̂ of eq. 19: COM → grasp 1, grasp 2, tip in the object frame, m, (3, 2).
    #[getter]
    fn com_f_hat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "com_f_hat")
    }

    /// Successful steps since construction or reset().
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::state_item(py, &self.state, &self.diagnostics(), "steps")
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(scheme={:?}, gains={:?}, steps={})",
            self.scheme(),
            self.gains_name,
            self.state.steps()
        )
    }
}
