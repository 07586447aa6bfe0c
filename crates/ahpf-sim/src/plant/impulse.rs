//! Layout A ([`PlantLayout::ImpulseJoints`](super::PlantLayout::ImpulseJoints)): every body a
//! plain rigid body, every joint an impulse joint (three revolute joints per arm, the object
//! held by two fixed grasp joints, object = body 1 of both).
//!
//! # Wrist wrenches: undoing rapier's Gram–Schmidt step
//! Between two rigid bodies rapier 0.36.1 builds a fixed joint's three rows in the order
//! angular, linear x, linear y of joint frame 1 (`JointConstraint::<Real, 1>::update`,
//! `joint_velocity_constraint.rs`: `lock_angular` rows before `lock_linear` rows; the SIMD
//! builder, which orders them linear first, only takes colours of 64 joints or more) and then
//! orthogonalises them with modified Gram–Schmidt in the metric `J M⁻¹ Jᵀ`
//! (`JointConstraintHelper::finalize_constraints`, `joint_constraint_helper.rs`). The
//! multipliers written back to `ImpulseJoint::impulses` (`x, y` linear, `z` angular) belong
//! to those orthogonalised rows `J'ᵢ`, so they are not the wrench in the joint frame. The
//! impulse the joint put on body 1 is `Σᵢ λ'ᵢ J'ᵢ`, whatever the basis: [`GraspRows`] rebuilds
//! the rows exactly as rapier did from the poses at the start of the substep (rapier rebuilds
//! them there and keeps them for the stabilisation pass), redoes the orthogonalisation and
//! forms that sum. Divided by the substep length it is the wrench the arm exerts on the
//! object, at the grasp point.

use rapier2d_f64::prelude::*;

use super::multibody::frame_mismatch;
use super::{SimError, SystemParams, cross, v2};

/// The joints of layout A and the state read from relative body poses.
pub(super) struct ImpulseJoints {
    /// Arm `a`'s revolute joints (parent = body 1), joint 1 first.
    revolute: [[ImpulseJointHandle; 3]; 2],
    /// Fixed joint object (body 1) → arm `i`'s link 3 (body 2).
    grasps: [ImpulseJointHandle; 2],
    /// Both grasps' rows as rapier built them for the current substep.
    rows: [GraspRows; 2],
    /// Joint angles, unwrapped across ±π (updated after every substep).
    q: [f64; 6],
    /// Object angle, unwrapped (0 at t = 0).
    object_angle: f64,
}

/// Inserts link `j` of an arm as a revolute impulse joint on `parent` (anchor at the parent's
/// distal end, or at the ground body's origin for `j = 0`).
pub(super) fn insert_revolute(
    world: &mut PhysicsWorld,
    parent: RigidBodyHandle,
    body: RigidBodyHandle,
    anchor1: Vector,
) -> ImpulseJointHandle {
    let joint = RevoluteJointBuilder::new()
        .local_anchor1(anchor1)
        .local_anchor2(Vector::ZERO)
        .contacts_enabled(false);
    world.impulse_joints.insert(parent, body, joint, true)
}

/// `a − b` wrapped to (−π, π].
fn wrap_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(core::f64::consts::TAU);
    if d > core::f64::consts::PI {
        d - core::f64::consts::TAU
    } else {
        d
    }
}

impl ImpulseJoints {
    /// Adds the two grasps (grasp `i` at `grasp_local[i]` in the object frame, at arm `i`'s
    /// end-effector at `q0`) and makes the bodies' mass properties current.
    pub(super) fn build(
        world: &mut PhysicsWorld,
        p: &SystemParams,
        links: &[[RigidBodyHandle; 3]; 2],
        revolute: [[ImpulseJointHandle; 3]; 2],
        object: RigidBodyHandle,
        grasp_local: [[f64; 2]; 2],
    ) -> ImpulseJoints {
        let l3 = p.link_lengths_m[2];
        let grasps: [ImpulseJointHandle; 2] = std::array::from_fn(|arm| {
            let q = [
                p.q0_rad[3 * arm],
                p.q0_rad[3 * arm + 1],
                p.q0_rad[3 * arm + 2],
            ];
            let e = p.arm_fk(arm, &q);
            let grasp = FixedJointBuilder::new()
                .local_frame1(Pose::new(v2(grasp_local[arm]), e[2]))
                .local_frame2(Pose::new(Vector::new(l3, 0.0), 0.0))
                .contacts_enabled(false);
            world
                .impulse_joints
                .insert(object, links[arm][2], grasp, true)
        });
        // rapier fills in the mass properties at the first step; the rows of the first
        // substep need them before.
        for h in links.iter().flatten().chain([&object]) {
            world.bodies[*h].recompute_mass_properties_from_colliders(&world.colliders);
        }
        ImpulseJoints {
            revolute,
            grasps,
            rows: [GraspRows::default(); 2],
            q: p.q0_rad,
            object_angle: 0.0,
        }
    }

    /// Records both grasps' rows from the current poses; call right before each pipeline step.
    pub(super) fn before_substep(&mut self, world: &PhysicsWorld) -> Result<(), SimError> {
        for (rows, h) in self.rows.iter_mut().zip(&self.grasps) {
            let joint = world
                .impulse_joints
                .get(*h)
                .ok_or_else(|| SimError::Internal("grasp joint lookup".into()))?;
            *rows = GraspRows::new(&world.bodies, joint);
        }
        Ok(())
    }

    /// Updates the unwrapped joint and object angles; call right after each pipeline step.
    pub(super) fn after_substep(
        &mut self,
        world: &PhysicsWorld,
        base_angle: [f64; 2],
        links: &[[RigidBodyHandle; 3]; 2],
        object: RigidBodyHandle,
    ) {
        let angle = |h: RigidBodyHandle| world.bodies[h].rotation().angle();
        for (arm, arm_links) in links.iter().enumerate() {
            let mut parent = base_angle[arm];
            for (q, h) in self.q[3 * arm..3 * arm + 3].iter_mut().zip(arm_links) {
                let child = angle(*h);
                *q += wrap_diff(child - parent, *q);
                parent = child;
            }
        }
        self.object_angle += wrap_diff(angle(object), self.object_angle);
    }

    /// Both wrist wrenches `(f_x, f_y, τ_z)` on the object at the grasp points over the
    /// substep just taken.
    pub(super) fn wrenches(&self, world: &PhysicsWorld) -> Result<[[f64; 3]; 2], SimError> {
        let h = world.integration_parameters.dt
            / world.integration_parameters.num_solver_iterations as f64;
        let mut out = [[0.0; 3]; 2];
        for ((o, rows), jh) in out.iter_mut().zip(&self.rows).zip(&self.grasps) {
            let joint = world
                .impulse_joints
                .get(*jh)
                .ok_or_else(|| SimError::Internal("grasp joint lookup".into()))?;
            *o = rows.wrench_on_body1(joint.impulses, h);
        }
        Ok(out)
    }

    /// Joint angles (unwrapped relative body angles) and rates (relative angular velocities).
    pub(super) fn joints(
        &self,
        world: &PhysicsWorld,
        links: &[[RigidBodyHandle; 3]; 2],
    ) -> ([f64; 6], [f64; 6]) {
        let mut qd = [0.0; 6];
        for arm in 0..2 {
            let mut parent = 0.0;
            for j in 0..3 {
                let w = world.bodies[links[arm][j]].angvel();
                qd[3 * arm + j] = w - parent;
                parent = w;
            }
        }
        (self.q, qd)
    }

    /// The object's own angle, unwrapped (0 at t = 0).
    pub(super) fn object_angle(&self) -> f64 {
        self.object_angle
    }

    /// The largest position mismatch over all eight joints and the larger angle mismatch of
    /// the two grasps (the revolute joints' angles are free), m and rad.
    pub(super) fn violation(&self, world: &PhysicsWorld) -> (f64, f64) {
        let (mut m, mut rad) = (0.0f64, 0.0f64);
        for h in self.revolute.iter().flatten() {
            let Some(j) = world.impulse_joints.get(*h) else {
                return (f64::NAN, f64::NAN);
            };
            let a1 = world.bodies[j.body1()]
                .position()
                .transform_point(j.data.local_frame1.translation);
            let a2 = world.bodies[j.body2()]
                .position()
                .transform_point(j.data.local_frame2.translation);
            m = m.max((a2 - a1).length());
        }
        for h in &self.grasps {
            let Some(j) = world.impulse_joints.get(*h) else {
                return (f64::NAN, f64::NAN);
            };
            let (dm, da) = frame_mismatch(world, j);
            m = m.max(dm);
            rad = rad.max(da);
        }
        (m, rad)
    }
}

/// One joint row in rapier's 2D solver form: linear part (applied `+` to body 1, `−` to body
/// 2), angular parts on body 1 and body 2 (`ang_jac1`, `ang_jac2`).
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    lin: Vector,
    ang1: f64,
    ang2: f64,
}

impl Row {
    fn scaled(self, s: f64) -> Row {
        Row {
            lin: self.lin * s,
            ang1: self.ang1 * s,
            ang2: self.ang2 * s,
        }
    }

    fn minus(self, o: Row) -> Row {
        Row {
            lin: self.lin - o.lin,
            ang1: self.ang1 - o.ang1,
            ang2: self.ang2 - o.ang2,
        }
    }
}

/// A fixed joint's three rows between two rigid bodies after rapier's orthogonalisation, and
/// the lever from body 1's centre of mass to the anchor they act at.
#[derive(Clone, Copy, Debug, Default)]
struct GraspRows {
    /// Orthogonalised rows, in rapier's order: angular, linear x, linear y.
    rows: [Row; 3],
    /// World anchor of frame 1 minus body 1's world centre of mass, m.
    r1: Vector,
}

impl GraspRows {
    /// Rebuilds `joint`'s rows from the bodies' current poses and mass properties as
    /// `JointConstraintHelper::new` + `lock_angular` + `lock_linear` do, then orthogonalises
    /// them as `finalize_constraints` does.
    fn new(bodies: &RigidBodySet, joint: &ImpulseJoint) -> GraspRows {
        let (b1, b2) = (&bodies[joint.body1()], &bodies[joint.body2()]);
        let frame1 = *b1.position() * joint.data.local_frame1;
        let frame2 = *b2.position() * joint.data.local_frame2;
        let com1 = b1.position().transform_point(b1.local_center_of_mass());
        let com2 = b2.position().transform_point(b2.local_center_of_mass());
        // All linear axes locked: rapier's snapped anchor of body 1 is frame 1's origin.
        let r1 = frame1.translation - com1;
        let r2 = frame2.translation - com2;
        let axes = [frame1.rotation * Vector::X, frame1.rotation * Vector::Y];
        let lock_linear = |a: Vector| Row {
            lin: a,
            ang1: cross(r1, a),
            ang2: cross(r2, a),
        };
        let raw = [
            Row {
                lin: Vector::ZERO,
                ang1: 1.0,
                ang2: 1.0,
            },
            lock_linear(axes[0]),
            lock_linear(axes[1]),
        ];
        let (m1, m2) = (b1.mass_properties(), b2.mass_properties());
        let metric = Metric {
            imsum: m1.effective_inv_mass + m2.effective_inv_mass,
            ii1: m1.effective_world_inv_inertia,
            ii2: m2.effective_world_inv_inertia,
        };
        GraspRows {
            rows: metric.modified_gram_schmidt(raw),
            r1,
        }
    }

    /// The wrench `(f_x, f_y, τ_z)` the joint exerted on body 1 over a substep of length `h`,
    /// at the anchor, from the written-back multipliers `imp` (`x, y` belong to the rows of
    /// linear x, y, `z` to the angular row).
    fn wrench_on_body1(&self, imp: SpatialVector, h: f64) -> [f64; 3] {
        let lambda = [imp.z, imp.x, imp.y];
        let mut lin = Vector::ZERO;
        let mut ang = 0.0;
        for (row, l) in self.rows.iter().zip(lambda) {
            lin += row.lin * l;
            ang += row.ang1 * l;
        }
        let torque_at_anchor = ang - cross(self.r1, lin);
        [lin.x / h, lin.y / h, torque_at_anchor / h]
    }
}

/// rapier's row inner product `⟨a, b⟩ = a.lin·(im₁ + im₂)∘b.lin + ii₁ a.ang1 b.ang1 +
/// ii₂ a.ang2 b.ang2`.
struct Metric {
    imsum: Vector,
    ii1: f64,
    ii2: f64,
}

impl Metric {
    fn dot(&self, a: &Row, b: &Row) -> f64 {
        a.lin.x * self.imsum.x * b.lin.x
            + a.lin.y * self.imsum.y * b.lin.y
            + self.ii1 * a.ang1 * b.ang1
            + self.ii2 * a.ang2 * b.ang2
    }

    /// `finalize_constraints`' modified Gram–Schmidt (all rows unbounded, so every row is
    /// projected out of the later ones).
    fn modified_gram_schmidt(&self, mut rows: [Row; 3]) -> [Row; 3] {
        for j in 0..rows.len() {
            let cj = rows[j];
            let inv_jj = 1.0 / self.dot(&cj, &cj);
            for row in rows.iter_mut().skip(j + 1) {
                let coeff = self.dot(row, &cj) * inv_jj;
                *row = row.minus(cj.scaled(coeff));
            }
        }
        rows
    }
}
