//! Task phases: what moves in each phase and how the gripper and planner behave after it.

use serde::{Deserialize, Serialize};

/// Rotations about the goal TCP's own z (approach) axis that turn a phase's goal pose `G` into
/// an equally good goal `G * Rz(theta)`.
///
/// Two kinds of turn qualify: those under which the action cloud (gripper plus held objects)
/// lands on the same points, so that no sample can tell the goals apart (the hand's half turn,
/// with a held object only when it is centred on the TCP axis and half-turn symmetric too);
/// and those between equally good goals the expert chooses among by its home yaw (the faces of
/// a cube, a fixed world yaw where only the TCP position matters), which an augmented sample no
/// longer shows. Training re-picks the equivalent nearest the augmented start pose and
/// validation folds errors over them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalSymmetry {
    /// Only `G` itself.
    #[default]
    None,
    /// `G * Rz(2 pi k / n)` for k = 0..n (n >= 2; 1 means the same as `None`).
    Order(u32),
    /// `G * Rz(theta)` for any theta.
    Continuous,
}

impl GoalSymmetry {
    /// The Python encoding (`pytax` phase and sample dicts, key `"symmetry"`): the number of
    /// equivalent goals, 1 for none, and -1 for continuous.
    pub fn code(self) -> i32 {
        match self {
            GoalSymmetry::None => 1,
            GoalSymmetry::Order(n) => i32::try_from(n.max(1)).unwrap_or(i32::MAX),
            GoalSymmetry::Continuous => -1,
        }
    }
}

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
    /// The goal's symmetry about the TCP z axis; `None` where the spec does not say (episodes
    /// recorded before phases declared it; readers may look the task's current table up).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<GoalSymmetry>,
}

impl PhaseSpec {
    /// A phase spec from its parts, its symmetry undeclared.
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
            symmetry: None,
        }
    }

    /// The same spec with its goal symmetry declared.
    pub fn with_symmetry(mut self, symmetry: GoalSymmetry) -> Self {
        self.symmetry = Some(symmetry);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_codes() {
        assert_eq!(GoalSymmetry::None.code(), 1);
        assert_eq!(GoalSymmetry::Order(1).code(), 1);
        assert_eq!(GoalSymmetry::Order(0).code(), 1);
        assert_eq!(GoalSymmetry::Order(4).code(), 4);
        assert_eq!(GoalSymmetry::Continuous.code(), -1);
    }

    #[test]
    fn json_keeps_undeclared_specs_as_they_were() {
        let old = PhaseSpec::new("grasp", &["cube"], false, true);
        let json = serde_json::to_string(&old).unwrap();
        assert!(!json.contains("symmetry"), "{json}");
        let back: PhaseSpec = serde_json::from_str(&json).unwrap();
        assert_eq!(back, old);
        // The encoding docs/episode-format.md describes.
        let json =
            serde_json::to_string(&old.clone().with_symmetry(GoalSymmetry::Order(4))).unwrap();
        assert!(json.ends_with(r#","symmetry":{"order":4}}"#), "{json}");
        let json = serde_json::to_string(&GoalSymmetry::Continuous).unwrap();
        assert_eq!(json, r#""continuous""#);
        for s in [
            GoalSymmetry::None,
            GoalSymmetry::Order(4),
            GoalSymmetry::Continuous,
        ] {
            let spec = old.clone().with_symmetry(s);
            let back: PhaseSpec =
                serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
            assert_eq!(back.symmetry, Some(s));
        }
    }
}
