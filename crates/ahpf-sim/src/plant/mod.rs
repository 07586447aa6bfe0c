//! The physics plant: two 3R planar arms in the vertical plane holding one rigid tool whose tip
//! touches a known environment through a penalty contact (`ahpf-planar.md` §1), simulated with
//! rapier2d-f64.
//!
//! # Layout (why "C")
//! Arm 1 and the object form one reduced-coordinate multibody (fixed root at the base, three
//! revolute links, the object welded to link 3 by a multibody *fixed* joint); arm 2 is a second
//! multibody; a single impulse fixed joint between the object and arm 2's link 3 closes the
//! loop. This is layout C of `simulator-rapier.md`: layout B (free object, two impulse grasps
//! on multibody links) silently ignores the object's angular inertia in rapier 0.36.1, and
//! layout A (all impulse joints) reports Gram–Schmidt-orthogonalised multipliers that are not
//! the wrench. Here the only loop multiplier is a generic (multibody) joint, whose impulses are
//! the true constraint impulses.
//!
//! # Wrist wrenches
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

mod params;
mod state;
pub use params::{DEFAULT_SUBSTEPS, PlantConfig, SystemParams};
pub use state::{PlantState, SimError};

struct ArmHandles {
    links: [RigidBodyHandle; 3],
    joints: [MultibodyJointHandle; 3],
}

/// The simulated plant. Deterministic: the same config and torque sequence give bit-identical
/// states.
pub struct Plant {
    cfg: PlantConfig,
    world: PhysicsWorld,
    arms: [ArmHandles; 2],
    object: RigidBodyHandle,
    loop_joint: ImpulseJointHandle,
    /// Object-frame offset of the weld on arm 1's link 3 (grasp 1 in the object frame) and the
    /// weld angle; grasp 2 anchor as built.
    grasp_local: [[f64; 2]; 2],
    /// φ₁₃(0): object angle = φ₁₃ − this.
    weld_angle1: f64,
    steps: u64,
    f_e: [[f64; 3]; 2],
    contact_force: [f64; 2],
}

fn v2(a: [f64; 2]) -> Vector {
    Vector::new(a[0], a[1])
}

fn cross(a: Vector, b: Vector) -> f64 {
    a.x * b.y - a.y * b.x
}

impl Plant {
    /// Builds the plant at the initial pose `params.q0_rad`, at rest.
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] for a non-finite or out-of-range parameter, a non-unit flat
    /// normal, `dt_s ∉ (0, 0.1]`, `substeps ∉ [1, 1000]`, `solver_iterations ∉ [1, 100]`,
    /// `stabilization_iterations > 100`, or a grasp 2 inconsistent with the initial kinematics.
    pub fn new(cfg: PlantConfig) -> Result<Plant, SimError> {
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
        let p = &cfg.params;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -p.gravity_mps2);
        let ip = &mut world.integration_parameters;
        ip.dt = cfg.dt_s / cfg.substeps as f64;
        ip.num_solver_iterations = 1;
        ip.num_internal_pgs_iterations = cfg.solver_iterations;
        ip.num_internal_stabilization_iterations = cfg.stabilization_iterations;
        ip.warmstart_joints = cfg.warmstart_joints;
        ip.max_ccd_substeps = 0;
        ip.normalized_max_linear_velocity = f64::MAX;

        let l = p.link_lengths_m;
        let mut arm_handles = Vec::with_capacity(2);
        for arm in 0..2 {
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
            let mut joints = Vec::with_capacity(3);
            for j in 0..3 {
                let body = world.bodies.insert(
                    RigidBodyBuilder::dynamic()
                        .pose(Pose::new(joint_pos, phi[j]))
                        .additional_mass_properties(MassProperties::new(
                            Vector::new(p.link_com_m[j], 0.0),
                            p.link_masses_kg[j],
                            p.link_inertias_kgm2[j],
                        ))
                        .can_sleep(false)
                        .ccd_enabled(false),
                );
                let anchor1 = if j == 0 {
                    Vector::ZERO
                } else {
                    Vector::new(l[j - 1], 0.0)
                };
                let joint = RevoluteJointBuilder::new()
                    .local_anchor1(anchor1)
                    .local_anchor2(Vector::ZERO)
                    .contacts_enabled(false);
                let h = world
                    .multibody_joints
                    .insert(parent, body, joint, true)
                    .ok_or_else(|| SimError::Internal("multibody revolute insert".into()))?;
                joints.push(h);
                links[j] = body;
                parent = body;
                joint_pos += Vector::new(l[j] * phi[j].cos(), l[j] * phi[j].sin());
            }
            arm_handles.push(ArmHandles {
                links,
                joints: [joints[0], joints[1], joints[2]],
            });
        }
        let arms: [ArmHandles; 2] = match <[ArmHandles; 2]>::try_from(arm_handles) {
            Ok(a) => a,
            Err(_) => return Err(SimError::Internal("arm handles".into())),
        };

        // The object: body frame at its COM, angle 0 at t = 0.
        let com0 = p.initial_object_com();
        let object = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(Pose::new(v2(com0), 0.0))
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    p.object_mass_kg,
                    p.object_inertia_kgm2,
                ))
                .can_sleep(false)
                .ccd_enabled(false),
        );
        let q1 = [p.q0_rad[0], p.q0_rad[1], p.q0_rad[2]];
        let q2 = [p.q0_rad[3], p.q0_rad[4], p.q0_rad[5]];
        let e1 = p.arm_fk(0, &q1);
        let e2 = p.arm_fk(1, &q2);
        let weld1 = FixedJointBuilder::new()
            .local_frame1(Pose::new(Vector::new(l[2], 0.0), 0.0))
            .local_frame2(Pose::new(v2(p.grasp_m[0]), e1[2]))
            .contacts_enabled(false);
        world
            .multibody_joints
            .insert(arms[0].links[2], object, weld1, true)
            .ok_or_else(|| SimError::Internal("multibody weld insert".into()))?;
        // Grasp 2 where arm 2's end-effector actually is at q0 (object angle is 0 there).
        let r2 = [e2[0] - com0[0], e2[1] - com0[1]];
        let weld2 = FixedJointBuilder::new()
            .local_frame1(Pose::new(v2(r2), e2[2]))
            .local_frame2(Pose::new(Vector::new(l[2], 0.0), 0.0))
            .contacts_enabled(false);
        let loop_joint = world
            .impulse_joints
            .insert(object, arms[1].links[2], weld2, true);

        // Joint coordinates, zero damping.
        for arm in &arms {
            let (mb, _) = world
                .multibody_joints
                .get_mut(arm.joints[0])
                .ok_or_else(|| SimError::Internal("multibody lookup".into()))?;
            mb.forward_kinematics(&world.bodies, true);
            mb.damping_mut().fill(0.0);
        }
        for (a, arm) in arms.iter().enumerate() {
            let mut ids = [0usize; 3];
            for (j, h) in arm.joints.iter().enumerate() {
                let (mb, link_id) = world
                    .multibody_joints
                    .get(*h)
                    .ok_or_else(|| SimError::Internal("multibody lookup".into()))?;
                ids[j] = mb
                    .link(link_id)
                    .ok_or_else(|| SimError::Internal("multibody link".into()))?
                    .assembly_id();
            }
            let (mb, _) = world
                .multibody_joints
                .get_mut(arm.joints[0])
                .ok_or_else(|| SimError::Internal("multibody lookup".into()))?;
            if mb.ndofs() != 3 {
                return Err(SimError::Internal(format!(
                    "arm {a} multibody has {} dofs, expected 3",
                    mb.ndofs()
                )));
            }
            let mut disp = vec![0.0; mb.ndofs()];
            for j in 0..3 {
                disp[ids[j]] = p.q0_rad[3 * a + j];
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&world.bodies, true);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }

        let plant = Plant {
            grasp_local: [p.grasp_m[0], r2],
            weld_angle1: e1[2],
            cfg,
            world,
            arms,
            object,
            loop_joint,
            steps: 0,
            f_e: [[0.0; 3]; 2],
            contact_force: [0.0; 2],
        };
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
        let h = self.world.integration_parameters.dt;
        let p = &self.cfg.params;
        let (m_o, i_o) = (p.object_mass_kg, p.object_inertia_kgm2);
        let g = Vector::new(0.0, -p.gravity_mps2);
        let k_t = p.contact_stiffness_n_per_m;
        let tip_local = v2(p.tip_m);
        for _ in 0..self.cfg.substeps {
            // Forces for this substep.
            for arm in 0..2 {
                for j in 0..3 {
                    let rb = &mut self.world.bodies[self.arms[arm].links[j]];
                    rb.reset_forces(false);
                    rb.reset_torques(false);
                }
                for j in 0..3 {
                    let t = tau[3 * arm + j];
                    self.world.bodies[self.arms[arm].links[j]].add_torque(t, false);
                    if j > 0 {
                        self.world.bodies[self.arms[arm].links[j - 1]].add_torque(-t, false);
                    }
                }
            }
            let obj = &mut self.world.bodies[self.object];
            obj.reset_forces(false);
            obj.reset_torques(false);
            let tip = obj.position().transform_point(tip_local);
            let (d, n) = environment::penetration(&self.cfg.environment, [tip.x, tip.y]);
            let lam = if d > 0.0 { k_t * d } else { 0.0 };
            let f_t = Vector::new(lam * n[0], lam * n[1]);
            if lam > 0.0 {
                obj.add_force_at_point(f_t, tip, false);
            }
            let v0 = obj.linvel();
            let w0 = obj.angvel();

            self.world.step();

            // Wrist wrenches over this substep.
            let obj = &self.world.bodies[self.object];
            let com = obj.center_of_mass();
            let a = (obj.linvel() - v0) / h;
            let alpha = (obj.angvel() - w0) / h;
            let joint = self
                .world
                .impulse_joints
                .get(self.loop_joint)
                .ok_or_else(|| SimError::Internal("loop joint lookup".into()))?;
            let frame1 = *obj.position() * joint.data.local_frame1;
            let imp = joint.impulses;
            let f2 = (frame1.rotation * Vector::new(imp.x, imp.y)) / h;
            let t2 = imp.z / h;
            let p2 = frame1.translation;
            let p1 = obj.position().transform_point(v2(self.grasp_local[0]));
            let pt = obj.position().transform_point(tip_local);
            let f1 = m_o * (a - g) - f2 - f_t;
            let t1 =
                i_o * alpha - t2 - cross(p1 - com, f1) - cross(p2 - com, f2) - cross(pt - com, f_t);
            self.f_e = [[f1.x, f1.y, t1], [f2.x, f2.y, t2]];
            self.contact_force = [f_t.x, f_t.y];
        }
        self.steps += 1;
        let s = self.state();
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

    /// Exact (noise-free) state after the last step.
    pub fn state(&self) -> PlantState {
        let p = &self.cfg.params;
        let b = &self.world.bodies;
        let mut q = [0.0; 6];
        let mut qd = [0.0; 6];
        for arm in 0..2 {
            for j in 0..3 {
                if let Some((mb, link_id)) =
                    self.world.multibody_joints.get(self.arms[arm].joints[j])
                    && let Some(link) = mb.link(link_id)
                {
                    q[3 * arm + j] = link.joint().coords()[2];
                    qd[3 * arm + j] = mb
                        .generalized_velocity()
                        .get(link.assembly_id())
                        .copied()
                        .unwrap_or(f64::NAN);
                } else {
                    q[3 * arm + j] = f64::NAN;
                    qd[3 * arm + j] = f64::NAN;
                }
            }
        }
        let lee = Vector::new(p.link_lengths_m[2], 0.0);
        let mut x_e = [[0.0; 3]; 2];
        let mut xd_e = [[0.0; 3]; 2];
        for arm in 0..2 {
            let rb = &b[self.arms[arm].links[2]];
            let pe = rb.position().transform_point(lee);
            let ve = rb.velocity_at_point(pe);
            let th = p.base_angle_rad[arm] + q[3 * arm] + q[3 * arm + 1] + q[3 * arm + 2];
            x_e[arm] = [pe.x, pe.y, th];
            xd_e[arm] = [ve.x, ve.y, rb.angvel()];
        }
        let obj = &b[self.object];
        let theta_o = x_e[0][2] - self.weld_angle1;
        let tip = obj.position().transform_point(v2(p.tip_m));
        let vt = obj.velocity_at_point(tip);
        let com = obj.center_of_mass();
        let (d, _) = environment::penetration(&self.cfg.environment, [tip.x, tip.y]);
        let (viol_m, viol_rad) = match self.world.impulse_joints.get(self.loop_joint) {
            Some(j) => {
                let f1 = *obj.position() * j.data.local_frame1;
                let f2 = *b[self.arms[1].links[2]].position() * j.data.local_frame2;
                let dp = f2.translation - f1.translation;
                let da = (f1.rotation.inverse() * f2.rotation).angle();
                (dp.length(), da.abs())
            }
            None => (f64::NAN, f64::NAN),
        };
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
