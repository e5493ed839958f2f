//! Planning options: what a request may ask for, with the simulator expert's defaults.

use std::time::Duration;

use nalgebra::Vector3;

use crate::collision::AllowedContacts;
use crate::error::PlannerError;
use crate::ik::IkOptions;
use crate::robot::FINGER_OPEN;
use crate::rrt_connect::RrtOptions;

/// Default inflation of the robot's shapes while planning (m). Paths are validated at
/// `edge_resolution` against the padded robot so that the unpadded robot is also free
/// between samples (checked at 10x finer resolution in the tests).
pub const DEFAULT_PADDING: f64 = 0.01;

/// Axis-aligned box the goal position must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Minimum corner (world frame).
    pub min: Vector3<f64>,
    /// Maximum corner (world frame).
    pub max: Vector3<f64>,
}

impl Workspace {
    /// RLBench's `EndEffectorPoseViaPlanning` check: x, y within the (estimated)
    /// workspace plane ±0.2 m, z in (0.752, 1.752).
    pub fn rlbench() -> Self {
        Self {
            min: Vector3::new(-0.275, -0.7, 0.752),
            max: Vector3::new(0.775, 0.7, 1.752),
        }
    }

    /// True when `p` lies inside (z strictly above the table).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i]) && p.z > self.min.z
    }
}

/// Planning options. `Default` gives the settings used by the simulator's expert.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Plan a straight Cartesian line with no collision checks (RLBench's
    /// `ignore_collisions`).
    pub ignore_collisions: bool,
    /// Contacts that do not count (e.g. the object about to be grasped vs the gripper).
    pub allowed: AllowedContacts,
    /// Ignore every obstacle already touching the robot at the start, as RLBench does.
    pub ignore_start_contacts: bool,
    /// Finger opening used for collision geometry (per finger, m).
    pub finger_opening: f64,
    /// Goal perturbation retries after a failure; 0 disables the heuristic.
    pub max_perturbation_tries: usize,
    /// Standard deviation of the goal perturbation per axis (m).
    pub perturbation_sigma: f64,
    /// When an object is attached, first go to the goal raised by this much (world z),
    /// then down to the goal. `None` disables the heuristic.
    pub post_grasp_z_offset: Option<f64>,
    /// Try a Cartesian line and a joint-space line before RRT-Connect.
    pub try_straight_line: bool,
    /// IK steps along a Cartesian line.
    pub cartesian_steps: usize,
    /// Largest joint move between collision checks along an edge (rad).
    pub edge_resolution: f64,
    /// RRT-Connect extension step (rad, joint-space Euclidean).
    pub rrt_step: f64,
    /// RRT-Connect iteration budget.
    pub max_iterations: usize,
    /// Wall-clock cap per RRT-Connect call (a safety net; do not rely on it for
    /// reproducibility).
    pub time_budget: Duration,
    /// Number of IK solutions in the goal set.
    pub goal_configs: usize,
    /// Shortcutting iterations.
    pub shortcut_iterations: usize,
    /// Seed for IK restarts, RRT sampling, shortcutting and perturbations.
    pub seed: u64,
    /// Fraction of the URDF velocity limits to use.
    pub velocity_scale: f64,
    /// Fraction of the datasheet acceleration limits to use.
    pub acceleration_scale: f64,
    /// Trajectory sampling period (s).
    pub control_period: f64,
    /// The arm comes to rest where the path turns by more than this (rad); `PI` never stops.
    pub stop_angle: f64,
    /// Goal positions outside this box fail with `OutsideWorkspace`.
    pub workspace: Option<Workspace>,
    /// IK settings.
    pub ik: IkOptions,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            ignore_collisions: false,
            allowed: AllowedContacts::none(),
            ignore_start_contacts: false,
            finger_opening: FINGER_OPEN,
            max_perturbation_tries: 10,
            perturbation_sigma: 0.01,
            post_grasp_z_offset: Some(0.1),
            try_straight_line: true,
            cartesian_steps: 50,
            edge_resolution: 0.02,
            rrt_step: 0.8,
            max_iterations: 3000,
            time_budget: Duration::from_secs(5),
            goal_configs: 6,
            shortcut_iterations: 4,
            seed: 0,
            velocity_scale: 0.5,
            acceleration_scale: 0.5,
            control_period: 0.05,
            stop_angle: crate::smooth::CORNER_ANGLE,
            workspace: None,
            ik: IkOptions::default(),
        }
    }
}

impl PlanOptions {
    /// RRT-Connect's share of these options, with its own `seed`.
    pub fn rrt_options(&self, seed: u64) -> RrtOptions {
        RrtOptions {
            step: self.rrt_step,
            resolution: self.edge_resolution,
            max_iterations: self.max_iterations,
            time_budget: self.time_budget,
            seed,
        }
    }
}

/// Rejects options that would make the pipeline loop, divide by zero or compare NaN.
pub(super) fn finite_opts(o: &PlanOptions) -> Result<(), PlannerError> {
    let pos = |x: f64| x.is_finite() && x > 0.0;
    let ok = pos(o.edge_resolution)
        && pos(o.rrt_step)
        && pos(o.control_period)
        && pos(o.velocity_scale)
        && pos(o.acceleration_scale)
        && o.perturbation_sigma.is_finite()
        && o.perturbation_sigma >= 0.0
        && o.post_grasp_z_offset.is_none_or(f64::is_finite)
        && o.finger_opening.is_finite()
        && !o.stop_angle.is_nan();
    if ok {
        Ok(())
    } else {
        Err(PlannerError::InvalidInput(
            "plan options contain invalid numbers".into(),
        ))
    }
}
