//! The named obstacle world: static scene and movable objects behind a parry BVH, and
//! objects attached to the hand while grasped.

use nalgebra::Isometry3;
use parry3d::bounding_volume::Aabb;
use parry3d::math::Pose;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::shape::SharedShape;

use crate::convert::pose_to_parry;
use crate::error::PlannerError;
use crate::robot::FRAME_NAMES;
use crate::shape::Shape;

#[derive(Clone)]
pub(crate) struct Obstacle {
    pub(crate) name: String,
    pub(crate) shape: SharedShape,
    pub(crate) local: Pose,
    pub(crate) pose: Isometry3<f64>,
    pub(crate) world: Pose,
    pub(crate) aabb: Aabb,
    pub(crate) attached: Option<Isometry3<f64>>,
}

/// Named obstacles (static scene and movable objects) with a BVH over the free ones,
/// and objects attached to the hand.
#[derive(Clone)]
pub struct CollisionWorld {
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) bvh: Bvh,
    /// BVH leaf index -> obstacle index. parry 0.31's `Bvh::from_iter` mishandles
    /// non-contiguous ids for one or two leaves, so leaves are always `0..n`.
    pub(crate) bvh_ids: Vec<usize>,
}

impl std::fmt::Debug for CollisionWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionWorld")
            .field(
                "obstacles",
                &self.obstacles.iter().map(|o| &o.name).collect::<Vec<_>>(),
            )
            .field("attached", &self.attached_names())
            .finish()
    }
}

impl Default for CollisionWorld {
    fn default() -> Self {
        Self::new()
    }
}

fn finite_pose(p: &Isometry3<f64>) -> Result<(), PlannerError> {
    crate::ik::validate_pose(p)
}

impl CollisionWorld {
    /// An empty world.
    pub fn new() -> Self {
        Self {
            obstacles: Vec::new(),
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &[]),
            bvh_ids: Vec::new(),
        }
    }

    fn rebuild(&mut self) {
        self.bvh_ids = (0..self.obstacles.len())
            .filter(|&i| self.obstacles[i].attached.is_none())
            .collect();
        let leaves: Vec<Aabb> = self
            .bvh_ids
            .iter()
            .map(|&i| self.obstacles[i].aabb)
            .collect();
        self.bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
    }

    pub(crate) fn index(&self, name: &str) -> Result<usize, PlannerError> {
        self.obstacles
            .iter()
            .position(|o| o.name == name)
            .ok_or_else(|| PlannerError::UnknownName(name.to_string()))
    }

    fn place(o: &mut Obstacle, pose: Isometry3<f64>) {
        o.pose = pose;
        o.world = pose_to_parry(&pose) * o.local;
        o.aabb = o.shape.compute_aabb(&o.world);
    }

    /// Adds a named obstacle at a world pose.
    pub fn add_obstacle(
        &mut self,
        name: &str,
        shape: &Shape,
        pose: Isometry3<f64>,
    ) -> Result<(), PlannerError> {
        if self.obstacles.iter().any(|o| o.name == name) {
            return Err(PlannerError::DuplicateName(name.to_string()));
        }
        if FRAME_NAMES.contains(&name) {
            return Err(PlannerError::DuplicateName(format!(
                "{name} is a robot link name"
            )));
        }
        finite_pose(&pose)?;
        let (shape, local) = shape.to_parry()?;
        let mut o = Obstacle {
            name: name.to_string(),
            aabb: shape.compute_aabb(&local),
            shape,
            local,
            pose,
            world: Pose::IDENTITY,
            attached: None,
        };
        Self::place(&mut o, pose);
        self.obstacles.push(o);
        self.rebuild();
        Ok(())
    }

    /// Moves an obstacle (ignored while it is attached; use [`CollisionWorld::detach`]).
    pub fn set_pose(&mut self, name: &str, pose: Isometry3<f64>) -> Result<(), PlannerError> {
        finite_pose(&pose)?;
        let i = self.index(name)?;
        Self::place(&mut self.obstacles[i], pose);
        self.rebuild();
        Ok(())
    }

    /// Removes an obstacle.
    pub fn remove(&mut self, name: &str) -> Result<(), PlannerError> {
        let i = self.index(name)?;
        self.obstacles.remove(i);
        self.rebuild();
        Ok(())
    }

    /// Attaches an obstacle to the hand: from now on it moves with `panda_hand` at
    /// `hand_to_object` and is checked against the world and the arm.
    pub fn attach(
        &mut self,
        name: &str,
        hand_to_object: Isometry3<f64>,
    ) -> Result<(), PlannerError> {
        finite_pose(&hand_to_object)?;
        let i = self.index(name)?;
        self.obstacles[i].attached = Some(hand_to_object);
        self.rebuild();
        Ok(())
    }

    /// Detaches an object and leaves it at `world_pose`.
    pub fn detach(&mut self, name: &str, world_pose: Isometry3<f64>) -> Result<(), PlannerError> {
        finite_pose(&world_pose)?;
        let i = self.index(name)?;
        self.obstacles[i].attached = None;
        Self::place(&mut self.obstacles[i], world_pose);
        self.rebuild();
        Ok(())
    }

    /// Names of attached objects.
    pub fn attached_names(&self) -> Vec<&str> {
        self.obstacles
            .iter()
            .filter(|o| o.attached.is_some())
            .map(|o| o.name.as_str())
            .collect()
    }

    /// True when at least one object is attached to the hand.
    pub fn has_attached(&self) -> bool {
        self.obstacles.iter().any(|o| o.attached.is_some())
    }

    /// All obstacle names (attached ones included).
    pub fn names(&self) -> Vec<&str> {
        self.obstacles.iter().map(|o| o.name.as_str()).collect()
    }

    /// The world pose of a free obstacle (last set pose for attached ones).
    pub fn pose(&self, name: &str) -> Option<Isometry3<f64>> {
        self.obstacles
            .iter()
            .find(|o| o.name == name)
            .map(|o| o.pose)
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// True when there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }
}
