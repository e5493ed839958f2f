//! The planner interface (OMPL's `Planner::solve`): a path search in joint space that
//! sees the world only through a validity checker, so that the request pipeline does
//! not depend on which search runs. [`crate::rrt_connect::RrtConnect`] is the one in use.

use crate::error::PlanFailure;
use crate::robot::JointVector;
use crate::state_space::JointSpace;
use crate::validity::Validity;

/// Search statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Iterations used.
    pub iterations: usize,
    /// Nodes in the search graph at the end.
    pub nodes: usize,
}

/// A joint-space path search.
pub trait MotionPlanner {
    /// A path from `start` to any of `goals` inside `space`, valid under `validity`.
    /// Start and goals must already be valid. Returns the raw (unsmoothed) path
    /// start..goal, or why none was found, with the statistics either way.
    fn solve<V: Validity + ?Sized>(
        &self,
        validity: &V,
        space: &JointSpace,
        start: &JointVector,
        goals: &[JointVector],
    ) -> (Result<Vec<JointVector>, PlanFailure>, SolveStats);
}
