//! What a planning request returns: the path and trajectory, which heuristics fired
//! and the search statistics.

use std::time::Duration;

use nalgebra::Isometry3;

use crate::error::PlanFailure;
use crate::robot::JointVector;
use crate::smooth::Trajectory;

/// Which heuristics fired.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeuristicsReport {
    /// A straight line (Cartesian or joint-space) was collision-free, no RRT needed
    /// (for every leg when a z-offset waypoint was used).
    pub straight_line: bool,
    /// Perturbed goals tried in total, on success and on failure (0 when the requested
    /// goal worked).
    pub perturbation_tries: usize,
    /// The post-grasp z-offset waypoint was inserted.
    pub z_offset_waypoint: bool,
    /// The TCP goal actually reached (differs from the request after a perturbation).
    pub goal_used: Isometry3<f64>,
    /// Obstacles whose start contacts were relaxed.
    pub start_contacts_relaxed: usize,
}

/// Planning statistics (for benchmarks; `planning_time` is not deterministic).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlanStats {
    /// RRT-Connect iterations over all attempts.
    pub rrt_iterations: usize,
    /// Configuration collision checks.
    pub collision_checks: u64,
    /// Wall-clock planning time.
    pub planning_time: Duration,
}

/// Result of a planning request.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult {
    /// `None` on success, else why planning failed.
    pub failure: Option<PlanFailure>,
    /// Geometric waypoints start..goal (empty on failure).
    pub path: Vec<JointVector>,
    /// Time-parameterized trajectory sampled at the control period (empty on failure).
    pub trajectory: Trajectory,
    /// Heuristics that fired.
    pub heuristics: HeuristicsReport,
    /// Statistics.
    pub stats: PlanStats,
}

impl PlanResult {
    /// True when a trajectory was produced.
    pub fn success(&self) -> bool {
        self.failure.is_none()
    }

    /// Final joint configuration of the path.
    pub fn final_q(&self) -> Option<JointVector> {
        self.path.last().copied()
    }
}
