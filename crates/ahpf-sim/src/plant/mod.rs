//! The physics plant: two 3R planar arms in the vertical plane holding one rigid tool whose tip
//! touches a known environment through a penalty contact (`docs/system.md#parameters`), simulated with
//! rapier2d-f64.
//!
//! # Layouts
//! [`PlantConfig::layout`] selects how the chain is built (`docs/simulator.md#joint-layouts`
//! ). Layout B (free object, two impulse grasps on multibody links) silently ignores
//! the object's angular inertia in rapier 0.36.1 and is not offered.
//!
//! [`PlantLayout::ImpulseJoints`] (`impulse.rs`), the default, is layout A: every body a plain
//! rigid body, six revolute and two fixed (grasp) impulse joints. Its joint multipliers are
//! Gram–Schmidt-orthogonalised by rapier; `impulse.rs` redoes that orthogonalisation to turn
//! them into the grasp wrenches (both arms), and reads joint angles and rates from relative
//! body angles and angular velocities. It is the default because it is the cheaper of the two
//! at equal accuracy: at 1 substep × 24 iterations it keeps every plant bar for 0.69× the
//! instructions of layout C at 2 × 8 (`docs/performance.md`).
//!
//! [`PlantLayout::MultibodyLoop`] (`multibody.rs`) is layout C: arm 1 and the object form one
//! reduced-coordinate multibody (fixed root at the base, three revolute links, the object
//! welded to link 3 by a multibody *fixed* joint); arm 2 is a second multibody; a single
//! impulse fixed joint between the object and arm 2's link 3 closes the loop. Its only loop
//! multiplier is a generic (multibody) joint, whose impulses are the true constraint impulses.
//! The stepping section below applies to both.
//!
//! # Wrist wrenches (layout C)
//! * Arm 2: the loop joint's last-substep impulse divided by the substep length and rotated
//!   from the joint's frame 1 (on the object, body 1) to world; with body 1 = the object this
//!   is the wrench on the object (sign checked by the static tests). It acts at the grasp-2
//!   anchor.
//! * Arm 1: the weld is internal to the multibody, so it has no multiplier. It is recovered
//!   from the object's Newton–Euler balance over the same (last) substep:
//!   `f₁ = m_o (Δv/h − g⃗) − f₂ − F_t`, `τ₁ = I_o Δω/h − τ₂ − r₁×f₁ − r₂×f₂ − r_t×F_t`, with
//!   `Δv, Δω` the object's COM velocity change over the substep and `r` the world vectors from
//!   the COM to the grasp points and the tip. The integrator's discrete momentum balance of the
//!   object body over one substep is exactly this sum, so the recovered `f₁` is consistent with
//!   what the solver did; its error is `O(h)` in the object's jerk (zero at rest).
//!   `tests/plant_static.rs` checks both wrenches against an independent closed-chain statics
//!   computation (errors ~2e-5 N), `tests/plant_dynamic.rs` against each arm's inverse
//!   dynamics during motion, in free space and in contact (~5e-3 N·m, the finite-difference
//!   error of that check).
//!
//! # Stepping
//! A control period `dt_s` is split into `substeps` pipeline steps of `h = dt_s/substeps`
//! (one rapier solver iteration of `solver_iterations` PGS sweeps each), so the penalty contact force is re-evaluated every
//! substep (explicitly, from the pose at the start of the substep), while the joint torques
//! are held over the whole period. Joint torques are applied as equal and opposite body
//! torques on the two bodies of each joint. Sleeping, CCD and rapier's own contacts are off
//! (no colliders exist; mass properties are given directly); multibody joint damping is zeroed.

use ahpf_core::surface::Surface;
use rapier2d_f64::prelude::*;

use crate::environment;
pub use crate::environment::y0;

mod impulse;
mod multibody;
mod params;
mod state;
use impulse::ImpulseJoints;
use multibody::MultibodyJoints;
pub use params::{
    DEFAULT_SOLVER_ITERATIONS, DEFAULT_SUBSTEPS, PlantConfig, PlantLayout, SystemParams,
};
pub use state::{PlantState, SimError};

/// The joints of the chosen layout.
enum Joints {
    /// Layout C.
    Multibody(MultibodyJoints),
    /// Layout A (boxed: it carries the grasp rows of the current substep).
    Impulse(Box<ImpulseJoints>),
}

/// The revolute joints of one arm as first inserted, before the grasps are added.
enum ArmJoints {
    Multibody([MultibodyJointHandle; 3]),
    Impulse([ImpulseJointHandle; 3]),
}

/// What acted on the object during a substep besides the grasps: its velocity before the
/// step and the penalty contact force.
struct SubstepLoads {
    v0: Vector,
    w0: f64,
    f_t: Vector,
}

/// The simulated plant. Deterministic: the same config and torque sequence give bit-identical
/// states.
pub struct Plant {
    cfg: PlantConfig,
    world: PhysicsWorld,
    /// Arm `a`'s links, link 1 first.
    links: [[RigidBodyHandle; 3]; 2],
    object: RigidBodyHandle,
    joints: Joints,
    /// Grasp 1 and grasp 2 in the object frame as built.
    grasp_local: [[f64; 2]; 2],
    steps: u64,
    f_e: [[f64; 3]; 2],
    contact_force: [f64; 2],
    /// [`Self::state`]: measured once per change of the world or the environment, not at
    /// every read (the runner reads it after the step's own divergence check).
    state: PlantState,
}

fn v2(a: [f64; 2]) -> Vector {
    Vector::new(a[0], a[1])
}

fn cross(a: Vector, b: Vector) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Rejects out-of-range solver settings and parameters (see [`Plant::new`]).
fn validate(cfg: &PlantConfig) -> Result<(), SimError> {
    cfg.params.validate()?;
    environment::validate(&cfg.environment)?;
    if !(cfg.dt_s.is_finite() && cfg.dt_s > 0.0 && cfg.dt_s <= 0.1) {
        return Err(SimError::InvalidConfig(format!(
            "dt_s must be in (0, 0.1] s, got {}",
            cfg.dt_s
        )));
    }
    if cfg.substeps == 0 || cfg.substeps > 1000 {
        return Err(SimError::InvalidConfig(format!(
            "substeps must be in [1, 1000], got {}",
            cfg.substeps
        )));
    }
    if cfg.solver_iterations == 0 || cfg.solver_iterations > 100 {
        return Err(SimError::InvalidConfig(format!(
            "solver_iterations must be in [1, 100], got {}",
            cfg.solver_iterations
        )));
    }
    if cfg.stabilization_iterations > 100 {
        return Err(SimError::InvalidConfig(format!(
            "stabilization_iterations must be in [0, 100], got {}",
            cfg.stabilization_iterations
        )));
    }
    Ok(())
}

/// An empty world with gravity and the solver settings of `cfg`.
fn new_world(cfg: &PlantConfig) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, -cfg.params.gravity_mps2);
    let ip = &mut world.integration_parameters;
    ip.dt = cfg.dt_s / cfg.substeps as f64;
    ip.num_solver_iterations = 1;
    ip.num_internal_pgs_iterations = cfg.solver_iterations;
    ip.num_internal_stabilization_iterations = cfg.stabilization_iterations;
    ip.warmstart_joints = cfg.warmstart_joints;
    ip.max_ccd_substeps = 0;
    ip.normalized_max_linear_velocity = f64::MAX;
    world
}

/// A dynamic body at `pose` with mass properties given directly (no collider), never
/// sleeping, no CCD.
fn dynamic_body(pose: Pose, local_com: Vector, mass: f64, inertia: f64) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .pose(pose)
        .additional_mass_properties(MassProperties::new(local_com, mass, inertia))
        .can_sleep(false)
        .ccd_enabled(false)
}

/// Arm `arm`'s fixed base and three links at `q0`, each link joined to its parent by a
/// revolute joint of the chosen layout.
fn build_arm(
    world: &mut PhysicsWorld,
    p: &SystemParams,
    arm: usize,
    layout: PlantLayout,
) -> Result<([RigidBodyHandle; 3], ArmJoints), SimError> {
    let l = p.link_lengths_m;
    let q = [
        p.q0_rad[3 * arm],
        p.q0_rad[3 * arm + 1],
        p.q0_rad[3 * arm + 2],
    ];
    let phi = p.link_angles(arm, &q);
    let base = v2(p.base_pos_m[arm]);
    let ground = world.bodies.insert(
        RigidBodyBuilder::fixed()
            .pose(Pose::new(base, p.base_angle_rad[arm]))
            .can_sleep(false),
    );
    let mut parent = ground;
    let mut joint_pos = base;
    let mut links = [ground; 3];
    let mut mb = [MultibodyJointHandle::invalid(); 3];
    let mut imp = [ImpulseJointHandle::invalid(); 3];
    for j in 0..3 {
        let body = world.bodies.insert(dynamic_body(
            Pose::new(joint_pos, phi[j]),
            Vector::new(p.link_com_m[j], 0.0),
            p.link_masses_kg[j],
            p.link_inertias_kgm2[j],
        ));
        let anchor1 = if j == 0 {
            Vector::ZERO
        } else {
            Vector::new(l[j - 1], 0.0)
        };
        match layout {
            PlantLayout::MultibodyLoop => {
                mb[j] = multibody::insert_revolute(world, parent, body, anchor1)?;
            }
            PlantLayout::ImpulseJoints => {
                imp[j] = impulse::insert_revolute(world, parent, body, anchor1);
            }
        }
        links[j] = body;
        parent = body;
        joint_pos += Vector::new(l[j] * phi[j].cos(), l[j] * phi[j].sin());
    }
    let joints = match layout {
        PlantLayout::MultibodyLoop => ArmJoints::Multibody(mb),
        PlantLayout::ImpulseJoints => ArmJoints::Impulse(imp),
    };
    Ok((links, joints))
}

impl Plant {
    /// Builds the plant at the initial pose `params.q0_rad`, at rest, in the layout
    /// `cfg.layout`.
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] for a non-finite or out-of-range parameter, a non-unit flat
    /// normal, `dt_s ∉ (0, 0.1]`, `substeps ∉ [1, 1000]`, `solver_iterations ∉ [1, 100]`,
    /// `stabilization_iterations > 100`, or a grasp 2 inconsistent with the initial kinematics.
    pub fn new(cfg: PlantConfig) -> Result<Plant, SimError> {
        validate(&cfg)?;
        let p = &cfg.params;
        let mut world = new_world(&cfg);
        let (links1, joints1) = build_arm(&mut world, p, 0, cfg.layout)?;
        let (links2, joints2) = build_arm(&mut world, p, 1, cfg.layout)?;
        let links = [links1, links2];

        // The object: body frame at its COM, angle 0 at t = 0.
        let com0 = p.initial_object_com();
        let object = world.bodies.insert(dynamic_body(
            Pose::new(v2(com0), 0.0),
            Vector::ZERO,
            p.object_mass_kg,
            p.object_inertia_kgm2,
        ));
        // Grasp 2 where arm 2's end-effector actually is at q0 (object angle is 0 there).
        let q2 = [p.q0_rad[3], p.q0_rad[4], p.q0_rad[5]];
        let e2 = p.arm_fk(1, &q2);
        let r2 = [e2[0] - com0[0], e2[1] - com0[1]];
        let grasp_local = [p.grasp_m[0], r2];
        let joints = match (joints1, joints2) {
            (ArmJoints::Multibody(a), ArmJoints::Multibody(b)) => Joints::Multibody(
                MultibodyJoints::build(&mut world, p, &links, [a, b], object, r2)?,
            ),
            (ArmJoints::Impulse(a), ArmJoints::Impulse(b)) => Joints::Impulse(Box::new(
                ImpulseJoints::build(&mut world, p, &links, [a, b], object, grasp_local),
            )),
            _ => return Err(SimError::Internal("mixed joint layouts".into())),
        };
        let mut plant = Plant {
            grasp_local,
            cfg,
            world,
            links,
            object,
            joints,
            steps: 0,
            f_e: [[0.0; 3]; 2],
            contact_force: [0.0; 2],
            state: PlantState::UNMEASURED,
        };
        plant.state = plant.measure();
        Ok(plant)
    }

    /// The configuration the plant was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// Simulated time, s (`steps · dt_s`).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.cfg.dt_s
    }

    /// Replaces the environment (e.g. a surface that retracts, for contact-loss tests); takes
    /// effect from the next substep. An invalid one is rejected and the old one kept.
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] for a non-finite value, a non-unit flat normal or a
    /// non-positive disc radius ([`environment::validate`]).
    pub fn set_environment(&mut self, env: Surface<f64>) -> Result<(), SimError> {
        environment::validate(&env)?;
        self.cfg.environment = env;
        // The penetration depends on the surface.
        self.state = self.measure();
        Ok(())
    }

    /// Advances one control period `dt_s` with the joint torques `tau` (N·m, arm 1 then arm 2,
    /// joint 1 first) held constant.
    ///
    /// # Errors
    /// [`SimError::NonFiniteInput`] if any torque is NaN or infinite (the plant is left
    /// untouched); [`SimError::Diverged`] if the state becomes non-finite.
    pub fn step(&mut self, tau: &[f64; 6]) -> Result<(), SimError> {
        if let Some(i) = tau.iter().position(|t| !t.is_finite()) {
            return Err(SimError::NonFiniteInput(format!("tau[{i}] = {}", tau[i])));
        }
        let advanced = self.substeps(tau);
        if advanced.is_ok() {
            self.steps += 1;
        }
        // Whatever happened to the world, the state reads it as it is now.
        self.state = self.measure();
        advanced?;
        Self::check(&self.state)
    }

    /// The period's `substeps` pipeline steps with `tau` held constant.
    fn substeps(&mut self, tau: &[f64; 6]) -> Result<(), SimError> {
        for _ in 0..self.cfg.substeps {
            self.apply_joint_torques(tau);
            let loads = self.apply_contact_force();
            if let Joints::Impulse(j) = &mut self.joints {
                j.before_substep(&self.world)?;
            }

            self.world.step();

            let p = &self.cfg.params;
            self.f_e = match &mut self.joints {
                Joints::Multibody(j) => {
                    j.wrenches(&self.world, p, self.object, &loads, self.grasp_local[0])?
                }
                Joints::Impulse(j) => {
                    j.after_substep(&self.world, p.base_angle_rad, &self.links, self.object);
                    j.wrenches(&self.world)?
                }
            };
            self.contact_force = [loads.f_t.x, loads.f_t.y];
        }
        Ok(())
    }

    /// The divergence checks of [`Self::step`] on the state it measured.
    fn check(s: &PlantState) -> Result<(), SimError> {
        let finite =
            s.q.iter()
                .chain(&s.qd)
                .chain(s.f_e.iter().flatten())
                .all(|v| v.is_finite());
        if !finite {
            return Err(SimError::Diverged(format!(
                "non-finite state at t = {} s",
                s.t_s
            )));
        }
        if s.chain_violation_m > 0.05 {
            return Err(SimError::Diverged(format!(
                "closed chain torn: {} m at t = {} s",
                s.chain_violation_m, s.t_s
            )));
        }
        Ok(())
    }

    /// Replaces the links' user torques by the joint torques `tau`: `+τ` on each joint's
    /// child link, `−τ` on its parent link (the fixed base takes no force).
    fn apply_joint_torques(&mut self, tau: &[f64; 6]) {
        for (arm, links) in self.links.iter().enumerate() {
            for h in links {
                let rb = &mut self.world.bodies[*h];
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
            for j in 0..3 {
                let t = tau[3 * arm + j];
                self.world.bodies[links[j]].add_torque(t, false);
                if j > 0 {
                    self.world.bodies[links[j - 1]].add_torque(-t, false);
                }
            }
        }
    }

    /// Replaces the object's user force by the penalty contact force at the tip, evaluated
    /// from the current pose; returns it with the object's velocity before the step.
    fn apply_contact_force(&mut self) -> SubstepLoads {
        let p = &self.cfg.params;
        let obj = &mut self.world.bodies[self.object];
        obj.reset_forces(false);
        obj.reset_torques(false);
        let tip = obj.position().transform_point(v2(p.tip_m));
        let (d, n) = environment::penetration(&self.cfg.environment, [tip.x, tip.y]);
        let lam = if d > 0.0 {
            p.contact_stiffness_n_per_m * d
        } else {
            0.0
        };
        let f_t = Vector::new(lam * n[0], lam * n[1]);
        if lam > 0.0 {
            obj.add_force_at_point(f_t, tip, false);
        }
        SubstepLoads {
            v0: obj.linvel(),
            w0: obj.angvel(),
            f_t,
        }
    }

    /// Exact (noise-free) state after the last step (or at the start, before any).
    pub fn state(&self) -> PlantState {
        self.state
    }

    /// Measures [`Self::state`] from the world.
    fn measure(&self) -> PlantState {
        let p = &self.cfg.params;
        let b = &self.world.bodies;
        let (q, qd) = match &self.joints {
            Joints::Multibody(j) => j.joints(&self.world),
            Joints::Impulse(j) => j.joints(&self.world, &self.links),
        };
        let lee = Vector::new(p.link_lengths_m[2], 0.0);
        let mut x_e = [[0.0; 3]; 2];
        let mut xd_e = [[0.0; 3]; 2];
        for arm in 0..2 {
            let rb = &b[self.links[arm][2]];
            let pe = rb.position().transform_point(lee);
            let ve = rb.velocity_at_point(pe);
            let th = p.base_angle_rad[arm] + q[3 * arm] + q[3 * arm + 1] + q[3 * arm + 2];
            x_e[arm] = [pe.x, pe.y, th];
            xd_e[arm] = [ve.x, ve.y, rb.angvel()];
        }
        let obj = &b[self.object];
        let (theta_o, (viol_m, viol_rad)) = match &self.joints {
            Joints::Multibody(j) => (j.object_angle(x_e[0][2]), j.violation(&self.world)),
            Joints::Impulse(j) => (j.object_angle(), j.violation(&self.world)),
        };
        let tip = obj.position().transform_point(v2(p.tip_m));
        let vt = obj.velocity_at_point(tip);
        let com = obj.center_of_mass();
        let (d, _) = environment::penetration(&self.cfg.environment, [tip.x, tip.y]);
        PlantState {
            t_s: self.time_s(),
            q,
            qd,
            x_e,
            xd_e,
            x_t: [tip.x, tip.y, theta_o],
            xd_t: [vt.x, vt.y, obj.angvel()],
            f_e: self.f_e,
            com: [com.x, com.y],
            object_angle: theta_o,
            contact_force: self.contact_force,
            penetration_m: d,
            chain_violation_m: viol_m,
            chain_violation_rad: viol_rad,
        }
    }
}

#[cfg(test)]
mod tests;
