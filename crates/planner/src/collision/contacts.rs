//! Which contacts count: per-query allowed-contact rules, and the bodies a detected
//! contact names.

use super::CollisionWorld;
use crate::robot::FRAME_NAMES;

/// One allowed-contact rule; names are obstacle names or robot link names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ContactRule {
    /// Two named bodies (obstacle/obstacle, obstacle/link or link/link).
    Pair(String, String),
    /// An obstacle against every robot link.
    ObstacleVsRobot(String),
    /// An obstacle against the two fingers and the hand (e.g. the object to grasp).
    ObstacleVsGripper(String),
}

/// Per-query list of contacts that do not count as collisions.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AllowedContacts {
    /// The rules.
    pub rules: Vec<ContactRule>,
}

impl AllowedContacts {
    /// No exceptions.
    pub fn none() -> Self {
        Self::default()
    }

    /// Allows contact between two named bodies.
    pub fn pair(mut self, a: &str, b: &str) -> Self {
        self.rules.push(ContactRule::Pair(a.into(), b.into()));
        self
    }

    /// Allows an obstacle to touch any robot link.
    pub fn robot(mut self, obstacle: &str) -> Self {
        self.rules
            .push(ContactRule::ObstacleVsRobot(obstacle.into()));
        self
    }

    /// Allows an obstacle to touch the hand and fingers.
    pub fn gripper(mut self, obstacle: &str) -> Self {
        self.rules
            .push(ContactRule::ObstacleVsGripper(obstacle.into()));
        self
    }
}

/// Which two bodies touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    /// A robot link (index into [`FRAME_NAMES`]).
    Link(usize),
    /// An obstacle (index in the world).
    Obstacle(usize),
}

/// A detected collision between two bodies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// First body.
    pub a: Body,
    /// Second body.
    pub b: Body,
}

impl Contact {
    /// Human-readable names of both bodies.
    pub fn names(&self, world: &CollisionWorld) -> (String, String) {
        let n = |b: Body| match b {
            Body::Link(i) => FRAME_NAMES[i].to_string(),
            Body::Obstacle(i) => world
                .obstacles
                .get(i)
                .map(|o| o.name.clone())
                .unwrap_or_default(),
        };
        (n(self.a), n(self.b))
    }
}
