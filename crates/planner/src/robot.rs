//! The Panda kinematic chain: forward kinematics of every frame, TCP pose and the
//! geometric Jacobian. Built from a [`RobotModel`] so a different Panda URDF works too.

use nalgebra::{Isometry3, Quaternion, SMatrix, Translation3, Unit, UnitQuaternion, Vector3};

/// 6×7 geometric Jacobian.
pub type Matrix6x7<T> = SMatrix<T, 6, 7>;

use crate::error::PlannerError;
use crate::urdf::{JointKind, JointModel, RobotModel};

/// Number of arm joints.
pub const DOF: usize = 7;
/// A configuration of the seven arm joints (radians).
pub type JointVector = [f64; DOF];
/// Number of frames reported by [`Panda::fk_all`].
pub const NUM_FRAMES: usize = 13;
/// Default finger opening per finger (fully open), metres.
pub const FINGER_OPEN: f64 = 0.04;

/// Frame indices into the array returned by [`Panda::fk_all`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(usize)]
pub enum PandaFrame {
    /// `panda_link0` (base).
    Link0 = 0,
    /// `panda_link1`.
    Link1,
    /// `panda_link2`.
    Link2,
    /// `panda_link3`.
    Link3,
    /// `panda_link4`.
    Link4,
    /// `panda_link5`.
    Link5,
    /// `panda_link6`.
    Link6,
    /// `panda_link7`.
    Link7,
    /// `panda_link8` (flange).
    Link8,
    /// `panda_hand`.
    Hand,
    /// `panda_leftfinger`.
    LeftFinger,
    /// `panda_rightfinger`.
    RightFinger,
    /// `panda_hand_tcp`.
    Tcp,
}

/// Link names in [`PandaFrame`] order.
pub const FRAME_NAMES: [&str; NUM_FRAMES] = [
    "panda_link0",
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_link8",
    "panda_hand",
    "panda_leftfinger",
    "panda_rightfinger",
    "panda_hand_tcp",
];

/// RLBench's stored home configuration `[0°, 10°, 0°, -50°, 0°, 70°, 45°]`.
/// (RLBench stores 0.78540 for the last joint; pi/4 differs by 2e-6 rad.)
pub const HOME: JointVector = [
    0.0,
    0.17453,
    0.0,
    -0.87266,
    0.0,
    1.22173,
    std::f64::consts::FRAC_PI_4,
];

/// Franka datasheet joint acceleration limits (rad/s²); URDFs do not carry them.
pub const ACCELERATION_LIMITS: JointVector = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];

/// Kinematic Panda: seven revolute joints, a fixed flange/hand/TCP chain and two fingers.
#[derive(Debug, Clone)]
pub struct Panda {
    model: RobotModel,
    base: Isometry3<f64>,
    arm_origin: [Isometry3<f64>; DOF],
    arm_axis: [Unit<Vector3<f64>>; DOF],
    axis_is_z: [bool; DOF],
    lower: JointVector,
    upper: JointVector,
    velocity: JointVector,
    link7_to_link8: Isometry3<f64>,
    link8_to_hand: Isometry3<f64>,
    hand_to_tcp: Isometry3<f64>,
    finger_origin: [Isometry3<f64>; 2],
    finger_axis: [Unit<Vector3<f64>>; 2],
    finger_range: (f64, f64),
}

fn joint_to_child<'a>(
    model: &'a RobotModel,
    parent: &str,
    child: &str,
) -> Result<&'a JointModel, PlannerError> {
    model
        .joints
        .iter()
        .find(|j| j.parent == parent && j.child == child)
        .ok_or_else(|| PlannerError::InvalidModel(format!("no joint from {parent} to {child}")))
}

fn fixed(model: &RobotModel, parent: &str, child: &str) -> Result<Isometry3<f64>, PlannerError> {
    let j = joint_to_child(model, parent, child)?;
    if j.kind != JointKind::Fixed {
        return Err(PlannerError::InvalidModel(format!(
            "{} must be fixed",
            j.name
        )));
    }
    Ok(j.origin)
}

impl Default for Panda {
    fn default() -> Self {
        Self::new()
    }
}

impl Panda {
    /// The embedded Panda with its base at the world origin.
    pub fn new() -> Self {
        // The embedded model is validated by tests; failure is a build defect.
        Self::from_model(RobotModel::panda()).expect("embedded Panda model is a valid chain")
    }

    /// Builds the chain from a model with the standard Panda link/joint names.
    /// The model's `base_pose` becomes the robot base pose.
    pub fn from_model(model: RobotModel) -> Result<Self, PlannerError> {
        let mut arm_origin = [Isometry3::identity(); DOF];
        let mut arm_axis = [Vector3::z_axis(); DOF];
        let mut lower = [0.0; DOF];
        let mut upper = [0.0; DOF];
        let mut velocity = [0.0; DOF];
        for i in 0..DOF {
            let j = joint_to_child(&model, FRAME_NAMES[i], FRAME_NAMES[i + 1])?;
            if j.kind != JointKind::Revolute {
                return Err(PlannerError::InvalidModel(format!(
                    "{} must be revolute",
                    j.name
                )));
            }
            let lim = j
                .limits
                .ok_or_else(|| PlannerError::InvalidModel(format!("{} has no limits", j.name)))?;
            if !lim.lower.is_finite() || !lim.upper.is_finite() || lim.velocity <= 0.0 {
                return Err(PlannerError::InvalidModel(format!(
                    "{} needs finite limits and a positive velocity",
                    j.name
                )));
            }
            arm_origin[i] = j.origin;
            arm_axis[i] = j.axis;
            lower[i] = lim.lower;
            upper[i] = lim.upper;
            velocity[i] = lim.velocity;
        }
        let link7_to_link8 = fixed(&model, "panda_link7", "panda_link8")?;
        let link8_to_hand = fixed(&model, "panda_link8", "panda_hand")?;
        let hand_to_tcp = fixed(&model, "panda_hand", "panda_hand_tcp")?;
        let mut finger_origin = [Isometry3::identity(); 2];
        let mut finger_axis = [Vector3::y_axis(); 2];
        let mut finger_range = (0.0, FINGER_OPEN);
        for (k, name) in ["panda_leftfinger", "panda_rightfinger"].iter().enumerate() {
            let j = joint_to_child(&model, "panda_hand", name)?;
            if j.kind != JointKind::Prismatic {
                return Err(PlannerError::InvalidModel(format!(
                    "{} must be prismatic",
                    j.name
                )));
            }
            finger_origin[k] = j.origin;
            finger_axis[k] = j.axis;
            if let Some(l) = j.limits {
                finger_range = (l.lower, l.upper);
            }
        }
        Ok(Self {
            base: model.base_pose,
            model,
            arm_origin,
            axis_is_z: std::array::from_fn(|i| arm_axis[i].into_inner() == Vector3::z()),
            arm_axis,
            lower,
            upper,
            velocity,
            link7_to_link8,
            link8_to_hand,
            hand_to_tcp,
            finger_origin,
            finger_axis,
            finger_range,
        })
    }

    /// The underlying model (for the simulator's multibody builder).
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Pose of `panda_link0` in the world.
    pub fn base_pose(&self) -> Isometry3<f64> {
        self.base
    }

    /// Moves the robot base (e.g. the simulator's table mount at (-0.268, 0, 0.752)).
    pub fn set_base_pose(&mut self, base: Isometry3<f64>) {
        self.base = base;
        self.model.base_pose = base;
    }

    /// `(lower, upper)` per arm joint.
    pub fn joint_limits(&self) -> [(f64, f64); DOF] {
        std::array::from_fn(|i| (self.lower[i], self.upper[i]))
    }

    /// Lower joint limits.
    pub fn lower_limits(&self) -> &JointVector {
        &self.lower
    }

    /// Upper joint limits.
    pub fn upper_limits(&self) -> &JointVector {
        &self.upper
    }

    /// Joint velocity limits from the URDF (rad/s).
    pub fn velocity_limits(&self) -> &JointVector {
        &self.velocity
    }

    /// Joint acceleration limits (rad/s²), from the Franka datasheet.
    pub fn acceleration_limits(&self) -> &JointVector {
        &ACCELERATION_LIMITS
    }

    /// Finger travel `(min, max)` per finger.
    pub fn finger_range(&self) -> (f64, f64) {
        self.finger_range
    }

    /// The home configuration.
    pub fn home(&self) -> JointVector {
        HOME
    }

    /// True when every joint is finite and within its limits (with `tol` slack).
    pub fn within_limits(&self, q: &JointVector, tol: f64) -> bool {
        (0..DOF)
            .all(|i| q[i].is_finite() && q[i] >= self.lower[i] - tol && q[i] <= self.upper[i] + tol)
    }

    /// Clamps into the joint limits.
    pub fn clamp(&self, q: &mut JointVector) {
        for i in 0..DOF {
            q[i] = q[i].clamp(self.lower[i], self.upper[i]);
        }
    }

    #[inline]
    fn joint_transform(&self, i: usize, qi: f64) -> Isometry3<f64> {
        let o = &self.arm_origin[i];
        if self.axis_is_z[i] {
            // origin.rotation * (cos(q/2) + k sin(q/2)), expanded: FK is the inner loop
            // of every collision check.
            let (s, c) = (0.5 * qi).sin_cos();
            let r = o.rotation.quaternion();
            let (w, x, y, z) = (r.w, r.i, r.j, r.k);
            let q = Quaternion::new(w * c - z * s, x * c + y * s, y * c - x * s, z * c + w * s);
            Isometry3::from_parts(o.translation, UnitQuaternion::new_unchecked(q))
        } else {
            o * UnitQuaternion::from_axis_angle(&self.arm_axis[i], qi)
        }
    }

    /// World poses of all 13 frames in [`PandaFrame`] order. `finger` is the opening of
    /// each finger (clamped to its range).
    pub fn fk_all(&self, q: &JointVector, finger: f64) -> [Isometry3<f64>; NUM_FRAMES] {
        let mut f = [self.base; NUM_FRAMES];
        self.fk_all_into(q, finger, &mut f);
        f
    }

    /// [`Panda::fk_all`] into a caller-provided array (avoids copying 13 poses out of
    /// the collision checker's hot loop).
    #[inline]
    pub fn fk_all_into(&self, q: &JointVector, finger: f64, f: &mut [Isometry3<f64>; NUM_FRAMES]) {
        f[0] = self.base;
        for i in 0..DOF {
            f[i + 1] = f[i] * self.joint_transform(i, q[i]);
        }
        f[8] = f[7] * self.link7_to_link8;
        f[9] = f[8] * self.link8_to_hand;
        let d = if finger.is_finite() {
            finger.clamp(self.finger_range.0, self.finger_range.1)
        } else {
            FINGER_OPEN
        };
        for k in 0..2 {
            let slide = Translation3::from(self.finger_axis[k].into_inner() * d);
            f[10 + k] = f[9] * self.finger_origin[k] * slide;
        }
        f[12] = f[9] * self.hand_to_tcp;
    }

    /// World pose of the tool centre point (`panda_hand_tcp`).
    pub fn fk_tcp(&self, q: &JointVector) -> Isometry3<f64> {
        let mut t = self.base;
        for i in 0..DOF {
            t *= self.joint_transform(i, q[i]);
        }
        t * self.link7_to_link8 * self.link8_to_hand * self.hand_to_tcp
    }

    /// World pose of `panda_hand` (the frame attached objects are expressed in).
    pub fn fk_hand(&self, q: &JointVector) -> Isometry3<f64> {
        let mut t = self.base;
        for i in 0..DOF {
            t *= self.joint_transform(i, q[i]);
        }
        t * self.link7_to_link8 * self.link8_to_hand
    }

    /// TCP pose and the geometric Jacobian at the TCP in the world frame
    /// (rows 0..3 linear velocity, 3..6 angular velocity).
    pub fn tcp_and_jacobian(&self, q: &JointVector) -> (Isometry3<f64>, Matrix6x7<f64>) {
        let mut t = self.base;
        let mut axes = [Vector3::zeros(); DOF];
        let mut points = [Vector3::zeros(); DOF];
        for i in 0..DOF {
            t *= self.arm_origin[i];
            axes[i] = t.rotation * self.arm_axis[i].into_inner();
            points[i] = t.translation.vector;
            t *= if self.axis_is_z[i] {
                let (sn, c) = (0.5 * q[i]).sin_cos();
                UnitQuaternion::new_unchecked(Quaternion::new(c, 0.0, 0.0, sn))
            } else {
                UnitQuaternion::from_axis_angle(&self.arm_axis[i], q[i])
            };
        }
        let tcp = t * self.link7_to_link8 * self.link8_to_hand * self.hand_to_tcp;
        let p = tcp.translation.vector;
        let mut j = Matrix6x7::zeros();
        for i in 0..DOF {
            let lin = axes[i].cross(&(p - points[i]));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&axes[i]);
        }
        (tcp, j)
    }

    /// The geometric Jacobian at the TCP (see [`Panda::tcp_and_jacobian`]).
    pub fn jacobian(&self, q: &JointVector) -> Matrix6x7<f64> {
        self.tcp_and_jacobian(q).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_config_tcp() {
        let p = Panda::new();
        let t = p.fk_tcp(&[0.0; 7]);
        let v = t.translation.vector;
        assert!((v - Vector3::new(0.088, 0.0, 0.8226)).norm() < 1e-9, "{v}");
        let f = p.fk_all(&[0.0; 7], 0.04);
        assert!((f[PandaFrame::Tcp as usize].translation.vector - v).norm() < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let p = Panda::new();
        let q = [0.3, -0.4, 0.2, -1.9, 0.5, 1.7, -0.6];
        let (t0, j) = p.tcp_and_jacobian(&q);
        let h = 1e-6;
        for i in 0..DOF {
            let mut qp = q;
            qp[i] += h;
            let t1 = p.fk_tcp(&qp);
            let dp = (t1.translation.vector - t0.translation.vector) / h;
            let dr = (t1.rotation * t0.rotation.inverse()).scaled_axis() / h;
            for r in 0..3 {
                assert!((j[(r, i)] - dp[r]).abs() < 1e-5);
                assert!((j[(r + 3, i)] - dr[r]).abs() < 1e-5);
            }
        }
    }
}
