//! Obstacle shapes in the planner's own nalgebra terms, converted to parry shapes.

use std::f32::consts::FRAC_PI_2;

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::math::{Pose, Vector};
use parry3d::shape::SharedShape;

use crate::convert::{point_to_parry, pose_to_parry};
use crate::error::PlannerError;

/// Obstacle geometry in the obstacle's own frame. Cylinders and capsules are along z.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Box with half extents.
    Box {
        /// Half extents along x, y, z.
        half_extents: Vector3<f64>,
    },
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Cylinder along z.
    Cylinder {
        /// Half of the length along z.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
    /// Capsule along z.
    Capsule {
        /// Half distance between the cap centres.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
    /// Several shapes with poses in this shape's frame.
    Compound(Vec<(Isometry3<f64>, Shape)>),
    /// Convex hull of points.
    ConvexHull(Vec<Point3<f64>>),
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

impl Shape {
    /// Box from full side lengths.
    pub fn cuboid(sx: f64, sy: f64, sz: f64) -> Self {
        Shape::Box {
            half_extents: Vector3::new(sx, sy, sz) * 0.5,
        }
    }

    /// Parry shape plus the local pose that puts z-axis shapes into parry's y-axis
    /// convention.
    pub(crate) fn to_parry(&self) -> Result<(SharedShape, Pose), PlannerError> {
        let bad = |w: &str| Err(PlannerError::InvalidShape(w.to_string()));
        Ok(match self {
            Shape::Box { half_extents: h } => {
                if !h.iter().all(|&x| positive(x)) {
                    return bad("box half extents must be positive");
                }
                (
                    SharedShape::cuboid(h.x as f32, h.y as f32, h.z as f32),
                    Pose::IDENTITY,
                )
            }
            Shape::Sphere { radius } => {
                if !positive(*radius) {
                    return bad("sphere radius must be positive");
                }
                (SharedShape::ball(*radius as f32), Pose::IDENTITY)
            }
            Shape::Cylinder {
                half_height,
                radius,
            } => {
                if !positive(*half_height) || !positive(*radius) {
                    return bad("cylinder dimensions must be positive");
                }
                (
                    SharedShape::cylinder(*half_height as f32, *radius as f32),
                    Pose::rotation(Vector::X * FRAC_PI_2),
                )
            }
            Shape::Capsule {
                half_height,
                radius,
            } => {
                if !(half_height.is_finite() && *half_height >= 0.0 && positive(*radius)) {
                    return bad("capsule dimensions must be positive");
                }
                (
                    SharedShape::capsule_z(*half_height as f32, *radius as f32),
                    Pose::IDENTITY,
                )
            }
            Shape::Compound(parts) => {
                if parts.is_empty() {
                    return bad("empty compound");
                }
                let mut out = Vec::with_capacity(parts.len());
                for (p, s) in parts {
                    if matches!(s, Shape::Compound(_)) {
                        return bad("nested compounds are not supported");
                    }
                    if !p.translation.vector.iter().all(|x| x.is_finite()) {
                        return bad("non-finite compound part pose");
                    }
                    let (shape, local) = s.to_parry()?;
                    out.push((pose_to_parry(p) * local, shape));
                }
                (SharedShape::compound(out), Pose::IDENTITY)
            }
            Shape::ConvexHull(points) => {
                if points
                    .iter()
                    .any(|p| !p.coords.iter().all(|x| x.is_finite()))
                {
                    return bad("non-finite hull point");
                }
                let pts: Vec<Vector> = points.iter().map(point_to_parry).collect();
                match SharedShape::convex_hull(&pts) {
                    Some(s) => (s, Pose::IDENTITY),
                    None => return bad("degenerate convex hull"),
                }
            }
        })
    }
}
