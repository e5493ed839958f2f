//! Feed-forward torques for the arm's joint motors.
//!
//! rapier solves the seven motors by Gauss-Seidel, one motor at a time, while the arm's mass
//! matrix couples them: one sweep leaves each joint pushed off by the corrections of the joints
//! solved after it (joint 1, which carries the whole arm, lagged the reference by 2 mrad). Given
//! the reference acceleration, torques `tau = M(q) qdd_ref + c(q, qd)` applied before the step let
//! the multibody's own exact solve (an LU of `M`) produce that acceleration on every joint at
//! once, so the motors only correct what the feed-forward missed. It is a computed-torque
//! controller's model term; the motors keep the feedback and their effort limits, and the
//! feed-forward is clamped to the same limits.
//!
//! The reference acceleration is clamped to the Panda's datasheet limits first (the planner plans
//! at half of them). A path passed at speed through a bend jumps in joint velocity, 1 rad/s in one
//! step at most seen (240 rad/s^2): no arm follows that, and fed forward it kicked the arm at full
//! effort and made put_knife's places stall.
//!
//! `c`, the velocity-dependent forces (Coriolis, gyroscopic), is read back from the last step:
//! the multibody turned the torques it was given into the free acceleration `a`, so it took
//! `c = tau - M a` from them. Feeding that forward converges to the exact torque within a step
//! or two (its residual is `dt` times the implicit Coriolis term, relative).

use nalgebra::DVector;
use rapier3d::prelude::*;

use planner::robot::{JointVector, ACCELERATION_LIMITS, DOF};

use crate::error::{SimError, SimResult};

/// One arm joint as the feed-forward sees it.
#[derive(Debug, Clone, Copy)]
struct ArmJoint {
    /// The joint's link in the multibody. Its coordinate's index is read at each step: it moves
    /// when rapier settles the root (a fixed base starts as a free 6-DOF root).
    link: usize,
    child: RigidBodyHandle,
    parent: RigidBodyHandle,
    /// The revolute axis in the child body's frame.
    axis: Vector,
    effort: f32,
    /// The largest acceleration fed forward (rad/s^2).
    acceleration: f32,
}

/// The arm's feed-forward state: its joints and the torques it applied at the last step.
#[derive(Debug, Clone)]
pub(super) struct Feedforward {
    joints: [ArmJoint; DOF],
    /// Torques applied at the last step, one per multibody DOF; empty when there was none.
    last: DVector<f32>,
}

impl Feedforward {
    /// For the arm joints `arm` (chain order) with effort limits `effort` (N m).
    pub(super) fn new(
        multibodies: &MultibodyJointSet,
        arm: &[MultibodyJointHandle; DOF],
        effort: &[f64; DOF],
    ) -> SimResult<Self> {
        let mut joints = Vec::with_capacity(DOF);
        for ((h, &effort), acceleration) in arm.iter().zip(effort).zip(ACCELERATION_LIMITS) {
            let joint = multibodies.get(*h).and_then(|(mb, id)| {
                let link = mb.link(id)?;
                let parent = mb.link(link.parent_id()?)?;
                Some(ArmJoint {
                    link: id,
                    child: link.rigid_body_handle(),
                    parent: parent.rigid_body_handle(),
                    // rapier's revolute free axis is the joint frame's x.
                    axis: link.joint().data.local_frame2.rotation * Vector::X,
                    effort: effort as f32,
                    acceleration: acceleration as f32,
                })
            });
            joints.push(joint.ok_or_else(|| SimError::Robot("arm joint missing".into()))?);
        }
        let joints = joints
            .try_into()
            .map_err(|_| SimError::Robot("the arm needs seven joints".into()))?;
        Ok(Self {
            joints,
            last: DVector::zeros(0),
        })
    }

    /// Forgets the last step (after a teleport its forces are not the new pose's).
    pub(super) fn reset(&mut self) {
        self.last = DVector::zeros(0);
    }

    /// Replaces the arm's torques by the feed-forward of the reference acceleration `qdd` over
    /// the coming step; with `enabled` false, only clears them.
    pub(super) fn apply(
        &mut self,
        bodies: &mut RigidBodySet,
        mb: &Multibody,
        qdd: &JointVector,
        enabled: bool,
    ) {
        // Every torqued body is some joint's child (joint 1's parent is the fixed base).
        for j in &self.joints {
            if let Some(b) = bodies.get_mut(j.child) {
                b.reset_torques(false);
            }
        }
        let n = mb.ndofs();
        let dofs = self
            .joints
            .map(|j| mb.link(j.link).map(|l| l.assembly_id()).filter(|&d| d < n));
        if !enabled || dofs.contains(&None) {
            self.last = DVector::zeros(0);
            return;
        }
        let dofs = dofs.map(|d| d.unwrap_or_default());
        // tau = M qdd + (last - M a): one product with M.
        let mut x = DVector::zeros(n);
        for ((&d, &a), j) in dofs.iter().zip(qdd).zip(&self.joints) {
            x[d] = (a as f32).clamp(-j.acceleration, j.acceleration);
        }
        let had_last = self.last.len() == n;
        if had_last {
            x -= mb.generalized_acceleration();
        }
        let mut tau = mass_times(mb, bodies, &x);
        if had_last {
            tau += &self.last;
        }
        let mut applied = DVector::zeros(n);
        for (j, &d) in self.joints.iter().zip(&dofs) {
            let t = tau[d].clamp(-j.effort, j.effort);
            applied[d] = t;
            apply_joint_torque(bodies, j, t);
        }
        self.last = applied;
    }
}

/// `M x`, with the mass matrix `M` of the configuration of the last step, as rapier assembles
/// it: `sum_i J_i^T diag(m_i, I_i) J_i` over the links' body Jacobians `J_i` (each link's centre
/// of mass velocity and angular velocity). Applied to `x` link by link, never formed.
fn mass_times(mb: &Multibody, bodies: &RigidBodySet, x: &DVector<f32>) -> DVector<f32> {
    let mut y = DVector::zeros(x.len());
    for (i, link) in mb.links().enumerate() {
        let Some(rb) = bodies.get(link.rigid_body_handle()) else {
            continue;
        };
        let j = mb.body_jacobian(i);
        if j.ncols() != x.len() {
            continue;
        }
        let v = j * x;
        let props = rb.mass_properties();
        let m = props.effective_mass();
        let w = props.effective_angular_inertia() * Vector::new(v[3], v[4], v[5]);
        let f = nalgebra::Vector6::new(m.x * v[0], m.y * v[1], m.z * v[2], w.x, w.y, w.z);
        y.gemv_tr(1.0, j, &f, 1.0);
    }
    y
}

/// `+tau` about the joint's world axis on its child body and `-tau` on its parent: the multibody
/// turns the pair into exactly `tau` on that joint's coordinate and nothing on any other.
fn apply_joint_torque(bodies: &mut RigidBodySet, j: &ArmJoint, tau: f32) {
    let Some(rotation) = bodies.get(j.child).map(|b| b.position().rotation) else {
        return;
    };
    let torque = rotation * j.axis * tau;
    if let Some(b) = bodies.get_mut(j.child) {
        b.add_torque(torque, false);
    }
    if let Some(b) = bodies.get_mut(j.parent) {
        b.add_torque(-torque, false);
    }
}
