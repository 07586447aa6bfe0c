//! Layout C ([`PlantLayout::MultibodyLoop`](super::PlantLayout::MultibodyLoop)): each arm a
//! reduced-coordinate multibody, the object welded into arm 1's, one impulse fixed joint
//! closing the loop at grasp 2 (see the module doc of [`super`]).

use rapier2d_f64::prelude::*;

use super::{SimError, SubstepLoads, SystemParams, cross, v2};

/// The joints of layout C.
pub(super) struct MultibodyJoints {
    /// Arm `a`'s three revolute multibody joints, joint 1 first.
    arms: [[MultibodyJointHandle; 3]; 2],
    /// The impulse fixed joint object (body 1) → arm 2's link 3 (body 2).
    loop_joint: ImpulseJointHandle,
    /// φ₁₃(0): object angle = φ₁₃ − this.
    weld_angle1: f64,
}

/// Inserts link `j` of an arm as a revolute multibody joint on `parent` (anchor at the parent's
/// distal end, or at the ground body's origin for `j = 0`).
pub(super) fn insert_revolute(
    world: &mut PhysicsWorld,
    parent: RigidBodyHandle,
    body: RigidBodyHandle,
    anchor1: Vector,
) -> Result<MultibodyJointHandle, SimError> {
    let joint = RevoluteJointBuilder::new()
        .local_anchor1(anchor1)
        .local_anchor2(Vector::ZERO)
        .contacts_enabled(false);
    world
        .multibody_joints
        .insert(parent, body, joint, true)
        .ok_or_else(|| SimError::Internal("multibody revolute insert".into()))
}

impl MultibodyJoints {
    /// Welds the object to arm 1's link 3, closes the loop at arm 2's link 3 with grasp 2 at
    /// `r2` (object frame), zeroes the multibody damping and sets the joint coordinates to
    /// `q0`.
    pub(super) fn build(
        world: &mut PhysicsWorld,
        p: &SystemParams,
        links: &[[RigidBodyHandle; 3]; 2],
        arms: [[MultibodyJointHandle; 3]; 2],
        object: RigidBodyHandle,
        r2: [f64; 2],
    ) -> Result<MultibodyJoints, SimError> {
        let l = p.link_lengths_m;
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
            .insert(links[0][2], object, weld1, true)
            .ok_or_else(|| SimError::Internal("multibody weld insert".into()))?;
        let weld2 = FixedJointBuilder::new()
            .local_frame1(Pose::new(v2(r2), e2[2]))
            .local_frame2(Pose::new(Vector::new(l[2], 0.0), 0.0))
            .contacts_enabled(false);
        let loop_joint = world
            .impulse_joints
            .insert(object, links[1][2], weld2, true);
        let joints = MultibodyJoints {
            arms,
            loop_joint,
            weld_angle1: e1[2],
        };
        joints.set_initial_coordinates(world, p)?;
        Ok(joints)
    }

    /// Zero damping and the joint coordinates `q0`, by displacements + forward kinematics.
    fn set_initial_coordinates(
        &self,
        world: &mut PhysicsWorld,
        p: &SystemParams,
    ) -> Result<(), SimError> {
        for arm in &self.arms {
            let (mb, _) = world
                .multibody_joints
                .get_mut(arm[0])
                .ok_or_else(|| SimError::Internal("multibody lookup".into()))?;
            mb.forward_kinematics(&world.bodies, true);
            mb.damping_mut().fill(0.0);
        }
        for (a, arm) in self.arms.iter().enumerate() {
            let mut ids = [0usize; 3];
            for (j, h) in arm.iter().enumerate() {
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
                .get_mut(arm[0])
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
        Ok(())
    }

    /// Both wrist wrenches over the substep just taken: arm 2's from the loop joint's
    /// impulse, arm 1's from the object's Newton–Euler balance (module doc of [`super`]).
    pub(super) fn wrenches(
        &self,
        world: &PhysicsWorld,
        p: &SystemParams,
        object: RigidBodyHandle,
        loads: &SubstepLoads,
        grasp1_local: [f64; 2],
    ) -> Result<[[f64; 3]; 2], SimError> {
        let h = world.integration_parameters.dt;
        let (m_o, i_o) = (p.object_mass_kg, p.object_inertia_kgm2);
        let g = Vector::new(0.0, -p.gravity_mps2);
        let obj = &world.bodies[object];
        let com = obj.center_of_mass();
        let a = (obj.linvel() - loads.v0) / h;
        let alpha = (obj.angvel() - loads.w0) / h;
        let joint = world
            .impulse_joints
            .get(self.loop_joint)
            .ok_or_else(|| SimError::Internal("loop joint lookup".into()))?;
        let frame1 = *obj.position() * joint.data.local_frame1;
        let imp = joint.impulses;
        let f2 = (frame1.rotation * Vector::new(imp.x, imp.y)) / h;
        let t2 = imp.z / h;
        let p2 = frame1.translation;
        let p1 = obj.position().transform_point(v2(grasp1_local));
        let pt = obj.position().transform_point(v2(p.tip_m));
        let f_t = loads.f_t;
        let f1 = m_o * (a - g) - f2 - f_t;
        let t1 =
            i_o * alpha - t2 - cross(p1 - com, f1) - cross(p2 - com, f2) - cross(pt - com, f_t);
        Ok([[f1.x, f1.y, t1], [f2.x, f2.y, t2]])
    }

    /// Joint angles and rates from the multibody coordinates (NaN if a joint is missing).
    pub(super) fn joints(&self, world: &PhysicsWorld) -> ([f64; 6], [f64; 6]) {
        let mut q = [f64::NAN; 6];
        let mut qd = [f64::NAN; 6];
        for arm in 0..2 {
            for j in 0..3 {
                if let Some((mb, link_id)) = world.multibody_joints.get(self.arms[arm][j])
                    && let Some(link) = mb.link(link_id)
                {
                    q[3 * arm + j] = link.joint().coords()[2];
                    qd[3 * arm + j] = mb
                        .generalized_velocity()
                        .get(link.assembly_id())
                        .copied()
                        .unwrap_or(f64::NAN);
                }
            }
        }
        (q, qd)
    }

    /// The object angle (0 at t = 0) from arm 1's end-effector angle `theta_e1` (the weld is
    /// exact in reduced coordinates).
    pub(super) fn object_angle(&self, theta_e1: f64) -> f64 {
        theta_e1 - self.weld_angle1
    }

    /// Position and angle mismatch of the loop-closing joint, m and rad.
    pub(super) fn violation(&self, world: &PhysicsWorld) -> (f64, f64) {
        match world.impulse_joints.get(self.loop_joint) {
            Some(j) => frame_mismatch(world, j),
            None => (f64::NAN, f64::NAN),
        }
    }
}

/// Position and angle mismatch between an impulse joint's two frames, m and rad.
pub(super) fn frame_mismatch(world: &PhysicsWorld, j: &ImpulseJoint) -> (f64, f64) {
    let f1 = *world.bodies[j.body1()].position() * j.data.local_frame1;
    let f2 = *world.bodies[j.body2()].position() * j.data.local_frame2;
    let dp = f2.translation - f1.translation;
    let da = (f1.rotation.inverse() * f2.rotation).angle();
    (dp.length(), da.abs())
}
