//! `plan_to_pose`: the full pipeline from a commanded TCP pose to a time-parameterized,
//! collision-free joint trajectory, with the paper's heuristics.
//!
//! Split by stage: [`options`] (what may be asked), `heuristics` (straight lines,
//! goal perturbation, post-grasp z-offset), the [`MotionPlanner`] search with
//! shortcutting and time parameterization here, and [`result`] (what comes back).

mod heuristics;
pub mod options;
pub mod result;

use std::time::Instant;

use nalgebra::Isometry3;

use crate::collision::{AllowedContacts, CollisionWorld, RobotCollider};
use crate::error::{PlanFailure, PlannerError};
use crate::ik::{validate_pose, validate_q};
use crate::motion_planner::MotionPlanner;
use crate::robot::{JointVector, Panda};
use crate::rrt_connect::RrtConnect;
use crate::smooth::{shortcut, time_parameterize_with_corners, Trajectory};
use crate::state_space::JointSpace;
use crate::validity::{MotionValidity, PaddedValidity, StateValidity};
use heuristics::Ctx;
use options::finite_opts;
pub use options::{PlanOptions, Workspace, DEFAULT_PADDING};
pub use result::{HeuristicsReport, PlanResult, PlanStats};

/// The planner: robot model plus nominal and padded collision geometry.
#[derive(Debug, Clone)]
pub struct Planner {
    panda: Panda,
    nominal: RobotCollider,
    padded: RobotCollider,
}

impl Default for Planner {
    fn default() -> Self {
        // The embedded model is validated by tests.
        Self::new(Panda::new(), DEFAULT_PADDING).expect("embedded Panda builds a planner")
    }
}

impl Planner {
    /// Builds a planner; the robot is inflated by `padding` metres while planning.
    pub fn new(panda: Panda, padding: f64) -> Result<Self, PlannerError> {
        let padded = RobotCollider::new(&panda, padding)?;
        Ok(Self {
            nominal: padded.with_padding(0.0)?,
            padded,
            panda,
        })
    }

    /// The robot.
    pub fn panda(&self) -> &Panda {
        &self.panda
    }

    /// Collision geometry without padding (for validation and the simulator).
    pub fn nominal_collider(&self) -> &RobotCollider {
        &self.nominal
    }

    /// Collision geometry used while planning.
    pub fn padded_collider(&self) -> &RobotCollider {
        &self.padded
    }

    fn validity<'a>(
        &'a self,
        world: &'a CollisionWorld,
        opts: &PlanOptions,
    ) -> Result<PaddedValidity<'a>, PlannerError> {
        Ok(PaddedValidity {
            padded: self
                .padded
                .query(world, &opts.allowed, opts.finger_opening)?,
            nominal: self
                .nominal
                .query(world, &opts.allowed, opts.finger_opening)?,
        })
    }

    /// Names of the first colliding pair at `q` for the unpadded robot, if any
    /// (diagnostics for the simulator and for failed plans).
    pub fn first_collision(
        &self,
        q: &JointVector,
        world: &CollisionWorld,
        allowed: &AllowedContacts,
        finger: f64,
    ) -> Result<Option<(String, String)>, PlannerError> {
        validate_q(q)?;
        let cq = self.nominal.query(world, allowed, finger)?;
        Ok(cq.first_collision(q).map(|c| c.names(world)))
    }

    /// True when every sample of `path`, interpolated at `resolution`, is free for the
    /// unpadded robot.
    pub fn path_is_collision_free(
        &self,
        path: &[JointVector],
        world: &CollisionWorld,
        allowed: &AllowedContacts,
        finger: f64,
        resolution: f64,
    ) -> Result<bool, PlannerError> {
        let cq = self.nominal.query(world, allowed, finger)?;
        let Some(first) = path.first() else {
            return Ok(true);
        };
        if cq.in_collision(first) {
            return Ok(false);
        }
        Ok(path
            .windows(2)
            .all(|w| cq.edge_free(&w[0], &w[1], resolution)))
    }

    /// Plans from `start_q` to the TCP pose `goal` (world frame). Bad input (NaN, bad
    /// options, unknown names in `allowed`) is an `Err`; planning failures are reported
    /// in [`PlanResult::failure`].
    pub fn plan_to_pose(
        &self,
        start_q: &JointVector,
        goal: &Isometry3<f64>,
        world: &CollisionWorld,
        opts: &PlanOptions,
    ) -> Result<PlanResult, PlannerError> {
        let t0 = Instant::now();
        validate_q(start_q)?;
        validate_pose(goal)?;
        finite_opts(opts)?;
        let mut report = HeuristicsReport {
            straight_line: false,
            perturbation_tries: 0,
            z_offset_waypoint: false,
            goal_used: *goal,
            start_contacts_relaxed: 0,
        };
        let fail = |reason, report, stats| PlanResult {
            failure: Some(reason),
            path: Vec::new(),
            trajectory: Trajectory::default(),
            heuristics: report,
            stats,
        };
        let mut stats = PlanStats::default();
        if !self.panda.within_limits(start_q, 1e-6) {
            return Ok(fail(PlanFailure::StartOutOfLimits, report, stats));
        }
        let mut start = *start_q;
        self.panda.clamp(&mut start);
        if let Some(ws) = &opts.workspace {
            if !ws.contains(&goal.translation.vector) {
                return Ok(fail(PlanFailure::OutsideWorkspace, report, stats));
            }
        }
        let mut v = self.validity(world, opts)?;
        if !opts.ignore_collisions {
            if opts.ignore_start_contacts {
                report.start_contacts_relaxed += v.nominal.allow_contacts_at(&start);
                v.padded.allow_contacts_at(&start);
            }
            if v.nominal.in_collision(&start) {
                return Ok(fail(PlanFailure::StartInCollision, report, stats));
            }
        }
        let mut ctx = Ctx::new(v, opts);
        let (outcome, z_offset_waypoint) = self.plan_legs(&mut ctx, &start, goal, world);
        report.z_offset_waypoint = z_offset_waypoint;
        stats.rrt_iterations = ctx.rrt_iterations;
        stats.collision_checks = ctx.v.checks();
        report.perturbation_tries = ctx.perturbation_tries;
        let legs = match outcome {
            Ok(l) => l,
            Err(reason) => {
                stats.planning_time = t0.elapsed();
                return Ok(fail(reason, report, stats));
            }
        };
        let mut path: Vec<JointVector> = Vec::new();
        for leg in &legs {
            let skip = usize::from(!path.is_empty());
            path.extend(leg.path.iter().skip(skip));
        }
        report.straight_line = legs.iter().all(|l| l.straight);
        report.goal_used = legs.last().map(|l| l.goal).unwrap_or(*goal);
        let trajectory = self.trajectory(&path, opts)?;
        stats.planning_time = t0.elapsed();
        Ok(PlanResult {
            failure: None,
            path,
            trajectory,
            heuristics: report,
            stats,
        })
    }

    /// The motion planner to any of `goals`, then shortcutting; returns the search
    /// iterations.
    fn search(
        &self,
        v: &PaddedValidity<'_>,
        start: &JointVector,
        goals: &[JointVector],
        o: &PlanOptions,
        seed: u64,
    ) -> (Result<Vec<JointVector>, PlanFailure>, usize) {
        let rrt = RrtConnect {
            options: o.rrt_options(seed),
        };
        let (r, st) = rrt.solve(v, &JointSpace::of(&self.panda), start, goals);
        let r = r.map(|raw| {
            shortcut(
                v,
                &raw,
                o.edge_resolution,
                o.shortcut_iterations,
                seed ^ 0xabcd,
            )
        });
        (r, st.iterations)
    }

    fn trajectory(
        &self,
        path: &[JointVector],
        o: &PlanOptions,
    ) -> Result<Trajectory, PlannerError> {
        let vmax: JointVector =
            std::array::from_fn(|i| self.panda.velocity_limits()[i] * o.velocity_scale);
        let amax: JointVector =
            std::array::from_fn(|i| self.panda.acceleration_limits()[i] * o.acceleration_scale);
        time_parameterize_with_corners(path, &vmax, &amax, o.control_period, o.stop_angle)
    }

    /// Plans to a joint configuration (no IK, no heuristics besides the straight line).
    pub fn plan_to_joints(
        &self,
        start_q: &JointVector,
        goal_q: &JointVector,
        world: &CollisionWorld,
        opts: &PlanOptions,
    ) -> Result<PlanResult, PlannerError> {
        let t0 = Instant::now();
        validate_q(start_q)?;
        validate_q(goal_q)?;
        finite_opts(opts)?;
        let goal_pose = self.panda.fk_tcp(goal_q);
        let report = HeuristicsReport {
            straight_line: false,
            perturbation_tries: 0,
            z_offset_waypoint: false,
            goal_used: goal_pose,
            start_contacts_relaxed: 0,
        };
        let mut result = PlanResult {
            failure: None,
            path: Vec::new(),
            trajectory: Trajectory::default(),
            heuristics: report,
            stats: PlanStats::default(),
        };
        if !self.panda.within_limits(start_q, 1e-6) {
            result.failure = Some(PlanFailure::StartOutOfLimits);
            return Ok(result);
        }
        if !self.panda.within_limits(goal_q, 1e-6) {
            result.failure = Some(PlanFailure::Unreachable);
            return Ok(result);
        }
        let mut cq = self.validity(world, opts)?;
        let path = if opts.ignore_collisions {
            vec![*start_q, *goal_q]
        } else {
            if opts.ignore_start_contacts {
                result.heuristics.start_contacts_relaxed = cq.nominal.allow_contacts_at(start_q);
                cq.padded.allow_contacts_at(start_q);
            }
            if cq.nominal.in_collision(start_q) {
                result.failure = Some(PlanFailure::StartInCollision);
                return Ok(result);
            }
            if !cq.config_free(goal_q) {
                result.failure = Some(PlanFailure::GoalInCollision);
                return Ok(result);
            }
            if opts.try_straight_line && cq.edge_free(start_q, goal_q, opts.edge_resolution) {
                result.heuristics.straight_line = true;
                vec![*start_q, *goal_q]
            } else {
                let (r, iterations) = self.search(&cq, start_q, &[*goal_q], opts, opts.seed);
                result.stats.rrt_iterations = iterations;
                match r {
                    Ok(p) => p,
                    Err(reason) => {
                        result.failure = Some(reason);
                        result.stats.collision_checks = cq.checks();
                        result.stats.planning_time = t0.elapsed();
                        return Ok(result);
                    }
                }
            }
        };
        result.trajectory = self.trajectory(&path, opts)?;
        result.path = path;
        result.stats.collision_checks = cq.checks();
        result.stats.planning_time = t0.elapsed();
        Ok(result)
    }
}

/// Free-function form of [`Planner::plan_to_pose`].
pub fn plan_to_pose(
    planner: &Planner,
    start_q: &JointVector,
    goal_tcp_pose: &Isometry3<f64>,
    world: &CollisionWorld,
    options: &PlanOptions,
) -> Result<PlanResult, PlannerError> {
    planner.plan_to_pose(start_q, goal_tcp_pose, world, options)
}
