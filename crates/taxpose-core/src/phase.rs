//! Task phases: what moves in each phase and how the gripper and planner behave after it.

use serde::{Deserialize, Serialize};

/// One phase of a task, as in the authors' `task_info.py` (`reference/taxpose-facts.md` 3.3).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PhaseSpec {
    /// e.g. `"pregrasp"`, `"lift"`.
    pub name: String,
    /// Object names that move rigidly with the gripper in this phase; empty for gripper-only
    /// phases. The action cloud is always the gripper plus these objects.
    pub action_objects: Vec<String>,
    /// Gripper state once the phase's motion is done.
    pub gripper_open: bool,
    /// Plan the phase's motion as a straight line without collision checks.
    pub ignore_collisions: bool,
}

impl PhaseSpec {
    /// A phase spec from its parts.
    pub fn new(
        name: &str,
        action_objects: &[&str],
        gripper_open: bool,
        ignore_collisions: bool,
    ) -> Self {
        Self {
            name: name.to_owned(),
            action_objects: action_objects.iter().map(|s| (*s).to_owned()).collect(),
            gripper_open,
            ignore_collisions,
        }
    }
}
