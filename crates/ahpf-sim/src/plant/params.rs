//! The plant's physical parameters (`docs/system.md#parameters`, the values Appendix D left open) and
//! its configuration: environment, control period, rapier's substeps and solver iterations
//! with the accuracy and cost of each setting.

use ahpf_core::surface::Surface;

use super::SimError;

/// Every physical quantity of `docs/system.md#parameters` (SI units, world frame, gravity along −y).
/// Both arms are identical.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SystemParams {
    /// Link lengths `l₁, l₂, l₃`, m.
    pub link_lengths_m: [f64; 3],
    /// Link masses, kg.
    pub link_masses_kg: [f64; 3],
    /// Distance from each link's proximal joint to its COM along the link, m.
    pub link_com_m: [f64; 3],
    /// Link inertias about their COM, kg·m².
    pub link_inertias_kgm2: [f64; 3],
    /// Base positions of arm 1 and arm 2, world, m.
    pub base_pos_m: [[f64; 2]; 2],
    /// Base angles `β₁, β₂`, rad.
    pub base_angle_rad: [f64; 2],
    /// Initial joint angles, arm 1 then arm 2, rad. The plant starts at rest there.
    pub q0_rad: [f64; 6],
    /// Object mass `m_o`, kg.
    pub object_mass_kg: f64,
    /// Object inertia about its COM `I_o`, kg·m².
    pub object_inertia_kgm2: f64,
    /// COM → grasp 1 and COM → grasp 2 in the object frame (object angle 0 at t = 0), m.
    /// Grasp 1 fixes the object on arm 1; grasp 2 must agree with the forward kinematics of
    /// arm 2 at `q0` to within 1 mm (the weld is made where arm 2's end-effector actually is).
    pub grasp_m: [[f64; 2]; 2],
    /// COM → tool tip in the object frame, m.
    pub tip_m: [f64; 2],
    /// Penalty contact stiffness `K_t`, N/m.
    pub contact_stiffness_n_per_m: f64,
    /// Gravity magnitude `g` (acting along −y), m/s².
    pub gravity_mps2: f64,
}

impl Default for SystemParams {
    /// The values of `docs/system.md`. Arm 1's base x is `0.15 − 0.2 + 0.505·√3/2 = 0.3873427` m
    /// (the note's 0.38734 rounded): with the rounded value the two end-effectors at `q0` would
    /// be 0.2999946 m apart instead of the grasp spacing 0.30 m, a 5.4 µm loop mismatch.
    /// With the exact value EE1 = (0.150, 0.598910, 150°), EE2 its mirror, COM (0.030, 0.680000),
    /// tip (0, 0.897960) (the note's y₀ = 0.897961: the tip vector is rounded to 10 µm).
    fn default() -> Self {
        let bx = 0.15 - 0.2 + 0.505 * 3f64.sqrt() / 2.0;
        let l = [0.400, 0.285, 0.220];
        let m = [2.0, 1.5, 1.0];
        let third = core::f64::consts::FRAC_PI_3;
        let half = core::f64::consts::FRAC_PI_2;
        SystemParams {
            link_lengths_m: l,
            link_masses_kg: m,
            link_com_m: [l[0] / 2.0, l[1] / 2.0, l[2] / 2.0],
            link_inertias_kgm2: [
                m[0] * l[0] * l[0] / 12.0,
                m[1] * l[1] * l[1] / 12.0,
                m[2] * l[2] * l[2] / 12.0,
            ],
            base_pos_m: [[bx, 0.0], [-bx, 0.0]],
            base_angle_rad: [0.0, core::f64::consts::PI],
            q0_rad: [third, half, 0.0, -third, -half, 0.0],
            object_mass_kg: 1.0,
            object_inertia_kgm2: 0.02,
            grasp_m: [[0.120, -0.08109], [-0.180, -0.08109]],
            tip_m: [-0.030, 0.21796],
            contact_stiffness_n_per_m: 30000.0,
            gravity_mps2: 9.81,
        }
    }
}

impl SystemParams {
    /// Absolute link angles `φ_ij = β_i + Σ_{k≤j} q_ik` of arm `arm` (0 or 1), rad.
    pub fn link_angles(&self, arm: usize, q: &[f64; 3]) -> [f64; 3] {
        let b = self.base_angle_rad[arm];
        [b + q[0], b + q[0] + q[1], b + q[0] + q[1] + q[2]]
    }

    /// Forward kinematics of arm `arm` (0 or 1): end-effector (grasp) pose `(x m, y m, θ rad)`.
    pub fn arm_fk(&self, arm: usize, q: &[f64; 3]) -> [f64; 3] {
        let phi = self.link_angles(arm, q);
        let l = self.link_lengths_m;
        let mut p = self.base_pos_m[arm];
        for j in 0..3 {
            p[0] += l[j] * phi[j].cos();
            p[1] += l[j] * phi[j].sin();
        }
        [p[0], p[1], phi[2]]
    }

    /// Arm Jacobian `J_i` (3×3, row-major), `ẋ_e = J_i q̇_i`, `docs/system.md#geometry`.
    pub fn arm_jacobian(&self, arm: usize, q: &[f64; 3]) -> [[f64; 3]; 3] {
        let phi = self.link_angles(arm, q);
        let l = self.link_lengths_m;
        let mut rx = [0.0; 3];
        let mut ry = [0.0; 3];
        for j in 0..3 {
            // Link j moves the end-effector for every joint k <= j.
            let (s, c) = (l[j] * phi[j].sin(), l[j] * phi[j].cos());
            for (a, b) in rx.iter_mut().zip(ry.iter_mut()).take(j + 1) {
                *a -= s;
                *b += c;
            }
        }
        [rx, ry, [1.0, 1.0, 1.0]]
    }

    /// Pose of the object at `q0`: (COM x m, COM y m, angle rad = 0), from arm 1's forward
    /// kinematics and grasp 1.
    pub fn initial_object_com(&self) -> [f64; 2] {
        let q: [f64; 3] = [self.q0_rad[0], self.q0_rad[1], self.q0_rad[2]];
        let e = self.arm_fk(0, &q);
        [e[0] - self.grasp_m[0][0], e[1] - self.grasp_m[0][1]]
    }

    pub(super) fn validate(&self) -> Result<(), SimError> {
        let mut all: Vec<f64> = Vec::new();
        all.extend_from_slice(&self.link_lengths_m);
        all.extend_from_slice(&self.link_masses_kg);
        all.extend_from_slice(&self.link_com_m);
        all.extend_from_slice(&self.link_inertias_kgm2);
        all.extend(self.base_pos_m.iter().flatten());
        all.extend_from_slice(&self.base_angle_rad);
        all.extend_from_slice(&self.q0_rad);
        all.extend(self.grasp_m.iter().flatten());
        all.extend_from_slice(&self.tip_m);
        all.extend_from_slice(&[
            self.object_mass_kg,
            self.object_inertia_kgm2,
            self.contact_stiffness_n_per_m,
            self.gravity_mps2,
        ]);
        if all.iter().any(|v| !v.is_finite()) {
            return Err(SimError::InvalidConfig(
                "a system parameter is not finite".into(),
            ));
        }
        let extra = [self.object_mass_kg, self.object_inertia_kgm2];
        let mut pos = self
            .link_lengths_m
            .iter()
            .chain(&self.link_masses_kg)
            .chain(&self.link_inertias_kgm2)
            .chain(&extra);
        if pos.any(|v| *v <= 0.0) {
            return Err(SimError::InvalidConfig(
                "link lengths, masses, inertias and the object's mass and inertia must be > 0"
                    .into(),
            ));
        }
        if self.contact_stiffness_n_per_m < 0.0 || self.gravity_mps2 < 0.0 {
            return Err(SimError::InvalidConfig(
                "contact stiffness and gravity must be >= 0".into(),
            ));
        }
        let q2 = [self.q0_rad[3], self.q0_rad[4], self.q0_rad[5]];
        let e2 = self.arm_fk(1, &q2);
        let c = self.initial_object_com();
        let r2 = [e2[0] - c[0], e2[1] - c[1]];
        let err =
            ((r2[0] - self.grasp_m[1][0]).powi(2) + (r2[1] - self.grasp_m[1][1]).powi(2)).sqrt();
        if err > 1e-3 {
            return Err(SimError::InvalidConfig(format!(
                "grasp 2 is {err:.3e} m away from arm 2's end-effector at q0 (limit 1 mm)"
            )));
        }
        Ok(())
    }
}

/// rapier pipeline steps per 1 ms control period by default, in the default layout
/// ([`PlantLayout::ImpulseJoints`]; see [`PlantConfig::substeps`] for the accuracy and cost of
/// each setting).
pub const DEFAULT_SUBSTEPS: usize = 1;

/// PGS iterations per substep by default, in the default layout (see
/// [`PlantConfig::solver_iterations`]).
pub const DEFAULT_SOLVER_ITERATIONS: usize = 24;

/// How the closed chain is built from rapier joints (`docs/simulator.md#joint-layouts`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum PlantLayout {
    /// Layout C: arm 1 and the object one reduced-coordinate multibody, arm 2 a second one, a
    /// single impulse fixed joint closing the loop. Its default resolution is 2 × 8.
    #[cfg_attr(feature = "cli", value(name = "multibody", alias = "c"))]
    MultibodyLoop,
    /// Layout A: every body a plain rigid body, every joint an impulse joint (six revolute
    /// joints, two fixed grasps on the object). The grasp wrenches are read from the grasp
    /// joints' Gram–Schmidt-orthogonalised multipliers by redoing rapier's orthogonalisation
    /// (`plant/impulse.rs`). The default: at its default resolution, 1 × 24, it keeps every
    /// plant bar with 0.69× the instructions of layout C at 2 × 8, and its closed-loop
    /// figures converge faster in the substep length (`docs/performance.md`).
    #[default]
    #[cfg_attr(feature = "cli", value(name = "impulse", alias = "a"))]
    ImpulseJoints,
}

impl PlantLayout {
    /// The command-line name: `multibody` (C) or `impulse` (A).
    pub fn name(self) -> &'static str {
        match self {
            PlantLayout::MultibodyLoop => "multibody",
            PlantLayout::ImpulseJoints => "impulse",
        }
    }

    /// The layout's default resolution, `(substeps, solver_iterations)`: the cheapest setting
    /// that keeps every plant bar in this layout with margin (`docs/performance.md`): layout C 2 × 8
    /// (the default law's S1 tip bar needs the second substep), layout A 1 × 24 (a static
    /// hold's wrenches need the iterations: 1.4e-2 / 1.4e-3 / 6.1e-4 N off at 8 / 16 / 24,
    /// against `tests/plant_static.rs`'s 1e-3 N).
    pub fn default_resolution(self) -> (usize, usize) {
        match self {
            PlantLayout::MultibodyLoop => (2, 8),
            PlantLayout::ImpulseJoints => (DEFAULT_SUBSTEPS, DEFAULT_SOLVER_ITERATIONS),
        }
    }

    /// The layout named `s` (see [`PlantLayout::name`]; `c` and `a` are accepted too).
    pub fn from_name(s: &str) -> Option<PlantLayout> {
        match s.to_ascii_lowercase().as_str() {
            "multibody" | "c" => Some(PlantLayout::MultibodyLoop),
            "impulse" | "a" => Some(PlantLayout::ImpulseJoints),
            _ => None,
        }
    }
}

/// Plant configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    /// The physical system.
    pub params: SystemParams,
    /// The environment the tip may touch.
    pub environment: Surface<f64>,
    /// Control period: one [`Plant::step`](super::Plant::step) advances this much, s (default 1e-3).
    pub dt_s: f64,
    /// rapier pipeline steps per control period (default [`DEFAULT_SUBSTEPS`] = 1; layout C's
    /// default is 2). The integrator is first order in the substep length
    /// `h = dt_s/substeps`. Measured against the independent closed-chain reference plant
    /// (`tests/reference_plant.rs`, 2 s of joint-PD motion in contact with the flat and the
    /// disc surface and fast in free space, worst of the three; tables in `docs/performance.md`), against
    /// the bars 1e-3 rad and 0.1 RMS:
    /// * layout A at 24 iterations: joints within 5.3e-4 rad, wrist wrenches within 0.060 RMS
    ///   at 1 substep (at 8 iterations: 5.3e-4 / 2.7e-4 / 1.3e-4 rad and 0.062 / 0.030 /
    ///   0.015 RMS at 1 / 2 / 4 substeps), 113k instructions per control period, controller
    ///   included (callgrind, S2, paper gains);
    /// * layout C at 8 iterations: 5.0e-4 / 2.5e-4 / 1.3e-4 / 6.3e-5 rad and 0.061 / 0.030 /
    ///   0.015 / 0.0076 RMS at 1 / 2 / 4 / 8 substeps, for 93k / 164k / 303k / 586k.
    ///
    /// Every setting keeps those bars, but a closed-loop figure at the 10 µm level converges
    /// more slowly: the default law's S1 tip RMS reads 0.0216 / 0.0107 / 0.0053 mm at 1 / 2 / 4
    /// substeps in layout A and 0.052 / 0.026 mm at 1 / 2 in layout C. Use 2–4 where wrench
    /// accuracy or a converged tip figure matters more than speed.
    pub substeps: usize,
    /// rapier PGS iterations per substep (`num_internal_pgs_iterations`, default
    /// [`DEFAULT_SOLVER_ITERATIONS`] = 24; layout C's default is 8). Layout A's impulse joints
    /// converge with the iterations, about 2k instructions each: a static hold's wrenches
    /// are off by 4.9e-3 / 1.4e-3 / 6.1e-4 / 1.5e-4 / 6.1e-7 N at 8 / 16 / 24 / 32 / 64
    /// (`tests/plant_static.rs` bar: 1e-3 N), while the joint and dynamic wrench errors do not
    /// change from 8 on. In layout C only the loop joint's three rows iterate: at 1 substep
    /// the wrench error was 0.16 / 0.081 / 0.062 / 0.061 RMS at 1 / 2 / 4 / 8 iterations
    /// (loop violation 1.2e-5 / 3.6e-6 / 1.6e-6 / 1.3e-6 m) for 83k / 84k / 86k / 90k
    /// instructions per period, and a static hold's wrenches are off by 2.4e-3 N at 4.
    pub solver_iterations: usize,
    /// rapier position-stabilization iterations per substep
    /// (`num_internal_stabilization_iterations`, 0 to 100, default 1 as in rapier). Measured at
    /// 1 substep × 8 iterations against the reference plant: 0 / 1 / 2 give joint errors
    /// 5.2e-4 / 5.0e-4 / 5.1e-4 rad and the same wrench error (0.061) and loop violation
    /// (1.3e-6 m).
    pub stabilization_iterations: usize,
    /// Warm-start the impulse joints from the previous substep's impulses
    /// (`warmstart_joints`, default `false` as in rapier; multibody joints are never
    /// warm-started). Measured at 1 substep: no change at 2 or 8 iterations in layout C, and
    /// in layout A the same static-hold errors at 8 and 16 iterations.
    pub warmstart_joints: bool,
    /// The joint layout (default [`PlantLayout::ImpulseJoints`], layout A).
    pub layout: PlantLayout,
}

impl PlantConfig {
    /// The default configuration in `layout`, at that layout's default resolution
    /// ([`PlantLayout::default_resolution`]).
    pub fn for_layout(layout: PlantLayout) -> Self {
        let mut cfg = PlantConfig::default();
        cfg.set_layout(layout);
        cfg
    }

    /// Switches to `layout` at that layout's default resolution (`substeps` and
    /// `solver_iterations`), keeping every other setting. What `--layout` and `layout=` do
    /// before an explicit substep or iteration count overrides the resolution.
    pub fn set_layout(&mut self, layout: PlantLayout) {
        let (substeps, solver_iterations) = layout.default_resolution();
        self.layout = layout;
        self.substeps = substeps;
        self.solver_iterations = solver_iterations;
    }
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            params: SystemParams::default(),
            environment: Surface::None,
            dt_s: 1e-3,
            substeps: DEFAULT_SUBSTEPS,
            solver_iterations: DEFAULT_SOLVER_ITERATIONS,
            stabilization_iterations: 1,
            warmstart_joints: false,
            layout: PlantLayout::ImpulseJoints,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_default_layout_at_its_own_resolution() {
        assert_eq!(
            PlantConfig::default(),
            PlantConfig::for_layout(PlantLayout::default())
        );
        assert_eq!(
            PlantLayout::default().default_resolution(),
            (DEFAULT_SUBSTEPS, DEFAULT_SOLVER_ITERATIONS)
        );
    }

    #[test]
    fn set_layout_changes_the_resolution_and_nothing_else() {
        let mut cfg = PlantConfig {
            dt_s: 2e-3,
            environment: Surface::flat_from_line(0.0, 1.0, -0.1).expect("a line"),
            stabilization_iterations: 3,
            warmstart_joints: true,
            ..PlantConfig::default()
        };
        let before = cfg.clone();
        cfg.set_layout(PlantLayout::MultibodyLoop);
        assert_eq!(
            (cfg.layout, cfg.substeps, cfg.solver_iterations),
            (PlantLayout::MultibodyLoop, 2, 8)
        );
        cfg.set_layout(PlantLayout::ImpulseJoints);
        assert_eq!(cfg, before);
    }
}
