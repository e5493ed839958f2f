//! Success volumes (RLBench's proximity sensors): a body "is detected" when one of its colliders
//! intersects the volume; a point is detected when it lies inside.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::parry::query::intersection_test;
use rapier3d::parry::shape::{Ball, Cone, Cuboid, Cylinder, Shape};

use crate::convert::to_pose;
use crate::error::SimResult;
use crate::world::Sim;

/// A sensing volume in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Volume {
    /// Box with half extents, posed.
    Box {
        pose: Isometry3<f64>,
        half: Vector3<f64>,
    },
    /// Cylinder along the pose's z.
    Cylinder {
        pose: Isometry3<f64>,
        radius: f64,
        half_height: f64,
    },
    /// Cone with its apex at the pose origin, opening along the pose's -z, `range` long.
    ConeDown {
        pose: Isometry3<f64>,
        range: f64,
        half_angle: f64,
    },
    Sphere {
        center: Vector3<f64>,
        radius: f64,
    },
}

impl Volume {
    fn shape_and_pose(&self) -> (Box<dyn Shape>, Isometry3<f64>) {
        let y_to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
        match *self {
            Volume::Box { pose, half } => (
                Box::new(Cuboid::new(rapier3d::math::Vector::new(
                    half.x as f32,
                    half.y as f32,
                    half.z as f32,
                ))),
                pose,
            ),
            Volume::Cylinder {
                pose,
                radius,
                half_height,
            } => (
                Box::new(Cylinder::new(half_height as f32, radius as f32)),
                pose * y_to_z,
            ),
            Volume::ConeDown {
                pose,
                range,
                half_angle,
            } => {
                // parry's cone has its apex at +y; turn +y to +z and centre it half a range down.
                let r = range * half_angle.tan();
                (
                    Box::new(Cone::new((range / 2.0) as f32, r as f32)),
                    pose * Isometry3::translation(0.0, 0.0, -range / 2.0) * y_to_z,
                )
            }
            Volume::Sphere { center, radius } => (
                Box::new(Ball::new(radius as f32)),
                Isometry3::translation(center.x, center.y, center.z),
            ),
        }
    }

    /// True when `p` lies inside the volume.
    pub fn contains_point(&self, p: &Vector3<f64>) -> bool {
        let (shape, pose) = self.shape_and_pose();
        let local = pose.inverse() * Point3::from(*p);
        shape.contains_local_point(crate::convert::to_vec(&local.coords))
    }

    /// True when any collider of the named body intersects the volume.
    pub fn detects(&self, sim: &Sim, body: &str) -> SimResult<bool> {
        let (shape, pose) = self.shape_and_pose();
        let pose = to_pose(&pose);
        let obj = sim.object(body)?;
        Ok(obj.colliders.iter().any(|&c| {
            let col = &sim.physics.colliders[c];
            intersection_test(&pose, shape.as_ref(), col.position(), col.shape())
                .map(|r| r.intersecting)
                .unwrap_or(false)
        }))
    }
}
