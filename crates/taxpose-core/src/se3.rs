//! SE(3) helpers on `nalgebra::Isometry3<f64>`: conversions to the 4x4 matrices and
//! (translation, quaternion xyzw) pairs that cross the Python and file boundaries, and the
//! errors between poses used by training metrics and the action-repeat executor.

use nalgebra::{Isometry3, Matrix3, Matrix4, Quaternion, Rotation3, Translation3, UnitQuaternion};

use crate::error::{CoreError, Result};

/// A rigid transform, world frame unless a name says otherwise.
pub type Pose = Isometry3<f64>;

/// Homogeneous 4x4 matrix of a pose.
pub fn to_matrix(pose: &Pose) -> Matrix4<f64> {
    pose.to_homogeneous()
}

/// Pose from a homogeneous 4x4 matrix. The rotation block is projected onto SO(3) (nearest
/// rotation by SVD) so that matrices that went through float32 or text stay valid, but a block
/// that is far from orthonormal, a bad last row or a non-finite entry is an error.
pub fn from_matrix(m: &Matrix4<f64>) -> Result<Pose> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(CoreError::NonFinite("pose matrix"));
    }
    let last = m.row(3);
    if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-6 {
        return Err(CoreError::InvalidParameter {
            name: "pose",
            reason: "last row of a homogeneous matrix must be [0, 0, 0, 1]".into(),
        });
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let orthogonality = (r.transpose() * r - Matrix3::identity()).norm();
    if orthogonality > 1e-3 || r.determinant() <= 0.0 {
        return Err(CoreError::InvalidParameter {
            name: "pose",
            reason: format!(
                "rotation block is not a proper rotation (|R^T R - I| = {orthogonality:.2e}, det = {:.3})",
                r.determinant()
            ),
        });
    }
    let rot = Rotation3::from_matrix_eps(&r, 1e-12, 100, Rotation3::identity());
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&rot),
    ))
}

/// Pose from a translation and a quaternion in (x, y, z, w) order. The quaternion is normalized;
/// a zero or non-finite quaternion is an error.
pub fn from_translation_quat(t: [f64; 3], q_xyzw: [f64; 4]) -> Result<Pose> {
    if t.iter().chain(q_xyzw.iter()).any(|v| !v.is_finite()) {
        return Err(CoreError::NonFinite("translation/quaternion"));
    }
    let q = Quaternion::new(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]);
    if q.norm() < 1e-12 {
        return Err(CoreError::InvalidParameter {
            name: "quaternion",
            reason: "zero-norm quaternion".into(),
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// Translation and quaternion (x, y, z, w) of a pose, with w >= 0 so the representation is unique.
pub fn to_translation_quat(pose: &Pose) -> ([f64; 3], [f64; 4]) {
    let t = pose.translation.vector;
    let q = pose.rotation.into_inner();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    ([t.x, t.y, t.z], [s * q.i, s * q.j, s * q.k, s * q.w])
}

/// `a * b`: apply `b` first, then `a`.
pub fn compose(a: &Pose, b: &Pose) -> Pose {
    a * b
}

/// Inverse of a rigid transform.
pub fn inverse(a: &Pose) -> Pose {
    a.inverse()
}

/// Geodesic angle (radians, in [0, pi]) of the rotation taking `a` to `b`.
pub fn rotation_error(a: &Pose, b: &Pose) -> f64 {
    a.rotation.angle_to(&b.rotation)
}

/// Euclidean distance (metres) between the translations of two poses.
pub fn translation_error(a: &Pose, b: &Pose) -> f64 {
    (a.translation.vector - b.translation.vector).norm()
}

/// The cross-pose of TAX-Pose: the world-frame rigid motion `T* = T_{h+1} T_h^-1` that takes
/// the action at its pose `T_h` to its pose `T_{h+1}`.
pub fn cross_pose(t_h: &Pose, t_next: &Pose) -> Pose {
    t_next * t_h.inverse()
}

/// True when two poses agree within a translation (m) and rotation (rad) tolerance; this is the
/// "arrived" test of the action-repeat executor.
pub fn within_tolerance(a: &Pose, b: &Pose, trans_tol: f64, rot_tol: f64) -> bool {
    translation_error(a, b) <= trans_tol && rotation_error(a, b) <= rot_tol
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn sample_pose() -> Pose {
        Isometry3::new(Vector3::new(0.1, -0.2, 0.9), Vector3::new(0.3, -1.1, 0.4))
    }

    #[test]
    fn matrix_round_trip() {
        let p = sample_pose();
        let back = from_matrix(&to_matrix(&p)).unwrap();
        assert!(translation_error(&p, &back) < 1e-12);
        assert!(rotation_error(&p, &back) < 1e-9);
    }

    #[test]
    fn quaternion_round_trip_and_sign() {
        let p = sample_pose();
        let (t, q) = to_translation_quat(&p);
        assert!(q[3] >= 0.0);
        let back = from_translation_quat(t, q).unwrap();
        assert!(rotation_error(&p, &back) < 1e-12);
        let neg = from_translation_quat(t, [-q[0], -q[1], -q[2], -q[3]]).unwrap();
        assert!(rotation_error(&p, &neg) < 1e-12);
    }

    #[test]
    fn rejects_bad_matrices() {
        let mut m = to_matrix(&sample_pose());
        m[(0, 0)] = f64::NAN;
        assert!(matches!(from_matrix(&m), Err(CoreError::NonFinite(_))));
        let mut scaled = to_matrix(&sample_pose());
        scaled.fixed_view_mut::<3, 3>(0, 0).scale_mut(2.0);
        assert!(from_matrix(&scaled).is_err());
        let mut reflect = Matrix4::identity();
        reflect[(2, 2)] = -1.0;
        assert!(from_matrix(&reflect).is_err());
        let mut last = Matrix4::identity();
        last[(3, 0)] = 1.0;
        assert!(from_matrix(&last).is_err());
        assert!(from_translation_quat([0.0; 3], [0.0; 4]).is_err());
    }

    #[test]
    fn cross_pose_moves_h_to_next() {
        let a = sample_pose();
        let b = Isometry3::new(Vector3::new(0.5, 0.1, 0.8), Vector3::new(-0.2, 0.7, 0.1));
        let t = cross_pose(&a, &b);
        let moved = t * a;
        assert!(translation_error(&moved, &b) < 1e-12);
        assert!(rotation_error(&moved, &b) < 1e-9);
        assert!(within_tolerance(&moved, &b, 1e-9, 1e-9));
        assert!(!within_tolerance(&a, &b, 5e-3, 1e-2));
    }

    #[test]
    fn geodesic_error_of_known_rotation() {
        let a = Pose::identity();
        let b = Isometry3::rotation(Vector3::z() * std::f64::consts::FRAC_PI_2);
        assert!((rotation_error(&a, &b) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let c = compose(&b, &inverse(&b));
        assert!(rotation_error(&a, &c) < 1e-12);
    }
}
