//! The robot's collision geometry: URDF primitives, optionally inflated, and the
//! self-collision pairs worth checking.

use parry3d::bounding_volume::Aabb;
use parry3d::math::{Pose, Vector};
use parry3d::query;
use parry3d::shape::SharedShape;

use super::Shape;
use crate::convert::pose_to_parry;
use crate::error::PlannerError;
use crate::robot::{JointVector, Panda, DOF, FRAME_NAMES, HOME};
use crate::urdf::Geometry;

#[derive(Clone)]
pub(super) struct LinkShape {
    pub(super) frame: usize,
    pub(super) shape: SharedShape,
    pub(super) local: Pose,
    /// `(half_height, radius)` for capsules, whose AABB is computed in closed form
    /// (parry's generic path goes through support points and showed up in profiles).
    pub(super) capsule: Option<(f32, f32)>,
}

impl LinkShape {
    #[inline]
    pub(super) fn aabb(&self, pose: &Pose) -> Aabb {
        match self.capsule {
            Some((h, r)) => {
                let axis = pose.rotation * Vector::Z * h;
                let c = pose.translation;
                let ext = axis.abs() + Vector::splat(r);
                Aabb::new(c - ext, c + ext)
            }
            None => self.shape.compute_aabb(pose),
        }
    }
}

/// Robot collision geometry (optionally inflated by `padding`) and its self-collision
/// pairs. Immutable, `Send + Sync`.
#[derive(Clone)]
pub struct RobotCollider {
    pub(super) panda: Panda,
    pub(super) links: Vec<LinkShape>,
    pub(super) self_pairs: Vec<(u16, u16)>,
    pub(super) padding: f64,
}

impl std::fmt::Debug for RobotCollider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotCollider")
            .field("shapes", &self.links.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("padding", &self.padding)
            .finish()
    }
}

fn inflate(g: &Geometry, pad: f64) -> Shape {
    match *g {
        Geometry::Box { half_extents } => Shape::Box {
            half_extents: half_extents.add_scalar(pad),
        },
        Geometry::Cylinder { radius, length } => Shape::Cylinder {
            half_height: length * 0.5 + pad,
            radius: radius + pad,
        },
        Geometry::Capsule { radius, length } => Shape::Capsule {
            half_height: length * 0.5,
            radius: radius + pad,
        },
        Geometry::Sphere { radius } => Shape::Sphere {
            radius: radius + pad,
        },
    }
}

/// Pairs of frames that are kinematically adjacent once geometry-less frames are
/// collapsed; their shapes overlap at the joints by construction.
const ADJACENT: [(usize, usize); 10] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 4),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 9),
    (9, 10),
    (9, 11),
];

impl RobotCollider {
    /// Builds the collider from the robot's URDF collision primitives, each inflated by
    /// `padding` metres. Self-collision pairs exclude adjacent links and pairs that
    /// overlap at the home or zero configuration.
    pub fn new(panda: &Panda, padding: f64) -> Result<Self, PlannerError> {
        let mut me = Self::shapes_only(panda, padding)?;
        let mut pairs = Vec::new();
        let n = me.links.len();
        for a in 0..n {
            for b in (a + 1)..n {
                let (fa, fb) = (me.links[a].frame, me.links[b].frame);
                if fa == fb || ADJACENT.contains(&(fa.min(fb), fa.max(fb))) {
                    continue;
                }
                pairs.push((a as u16, b as u16));
            }
        }
        let mut keep = vec![true; pairs.len()];
        for q in [HOME, [0.0; DOF]] {
            for finger in [0.0, 0.04] {
                let poses = me.shape_poses(&q, finger);
                for (k, &(a, b)) in pairs.iter().enumerate() {
                    if me.pair_hits(&poses, a as usize, b as usize) {
                        keep[k] = false;
                    }
                }
            }
        }
        me.self_pairs = pairs
            .into_iter()
            .zip(keep)
            .filter(|(_, k)| *k)
            .map(|(p, _)| p)
            .collect();
        Ok(me)
    }

    fn shapes_only(panda: &Panda, padding: f64) -> Result<Self, PlannerError> {
        if !(padding.is_finite() && padding >= 0.0) {
            return Err(PlannerError::InvalidInput("padding must be >= 0".into()));
        }
        let mut links: Vec<LinkShape> = Vec::new();
        for (frame, name) in FRAME_NAMES.iter().enumerate() {
            let Some(link) = panda.model().link(name) else {
                continue;
            };
            for c in &link.collisions {
                let inflated = inflate(&c.geometry, padding);
                let capsule = match inflated {
                    Shape::Capsule {
                        half_height,
                        radius,
                    } => Some((half_height as f32, radius as f32)),
                    _ => None,
                };
                let (shape, local) = inflated.to_parry()?;
                let local = pose_to_parry(&c.origin) * local;
                links.push(LinkShape {
                    frame,
                    shape,
                    local,
                    capsule,
                });
            }
        }
        Ok(Self {
            panda: panda.clone(),
            links,
            self_pairs: Vec::new(),
            padding,
        })
    }

    /// The same robot and self-collision pairs with another padding. Planning uses a
    /// padded collider and validates with its unpadded twin; both must agree on which
    /// pairs are checked, or the twin would flag contacts the planner never saw.
    pub fn with_padding(&self, padding: f64) -> Result<Self, PlannerError> {
        let mut other = Self::shapes_only(&self.panda, padding)?;
        other.self_pairs = self.self_pairs.clone();
        Ok(other)
    }

    /// The robot this collider poses.
    pub fn panda(&self) -> &Panda {
        &self.panda
    }

    /// Padding the shapes were inflated by.
    pub fn padding(&self) -> f64 {
        self.padding
    }

    /// Self-collision pairs as link-name pairs (for inspection).
    pub fn self_collision_pairs(&self) -> Vec<(&'static str, &'static str)> {
        self.self_pairs
            .iter()
            .map(|&(a, b)| {
                (
                    FRAME_NAMES[self.links[a as usize].frame],
                    FRAME_NAMES[self.links[b as usize].frame],
                )
            })
            .collect()
    }

    fn shape_poses(&self, q: &JointVector, finger: f64) -> Vec<Pose> {
        let frames = self.panda.fk_all(q, finger);
        self.links
            .iter()
            .map(|l| pose_to_parry(&frames[l.frame]) * l.local)
            .collect()
    }

    fn pair_hits(&self, poses: &[Pose], a: usize, b: usize) -> bool {
        query::intersection_test(
            &poses[a],
            self.links[a].shape.as_ref(),
            &poses[b],
            self.links[b].shape.as_ref(),
        )
        .map(|r| r.intersecting)
        .unwrap_or(false)
    }
}
