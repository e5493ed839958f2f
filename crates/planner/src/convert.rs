//! The one boundary between the planner's nalgebra f64 math and parry's glam f32 math.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::math::{Pose, Rotation, Vector};

/// nalgebra f64 isometry to a parry pose.
#[inline]
pub fn pose_to_parry(p: &Isometry3<f64>) -> Pose {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        // f64 unit quaternions stay unit to f32 precision after the cast.
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

/// nalgebra f64 vector to a parry vector.
#[inline]
pub fn vec_to_parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// nalgebra f64 point to a parry vector (parry has no separate point type).
#[inline]
pub fn point_to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_transforms_points_alike() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let pose = pose_to_parry(&iso);
        let p = Point3::new(0.7, 0.1, -0.3);
        let a = iso * p;
        let b = pose.transform_point(point_to_parry(&p));
        assert!((a.x as f32 - b.x).abs() < 1e-6);
        assert!((a.y as f32 - b.y).abs() < 1e-6);
        assert!((a.z as f32 - b.z).abs() < 1e-6);
    }
}
