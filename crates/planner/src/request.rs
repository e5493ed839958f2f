//! `plan_to_pose`: the full pipeline from a commanded TCP pose to a time-parameterized,
//! collision-free joint trajectory, with the paper's heuristics.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::collision::{AllowedContacts, CollisionWorld, RobotCollider};
use crate::error::{PlanFailure, PlannerError};
use crate::ik::{validate_pose, validate_q, IkOptions};
use crate::robot::{JointVector, Panda, DOF, FINGER_OPEN};
use crate::rrt_connect::{rrt_connect, RrtOptions};
use crate::smooth::{shortcut, time_parameterize_with_corners, Trajectory};
use crate::validity::{MotionValidity, PaddedValidity, StateValidity};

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

/// The planner: robot model plus nominal and padded collision geometry.
#[derive(Debug, Clone)]
pub struct Planner {
    panda: Panda,
    nominal: RobotCollider,
    padded: RobotCollider,
}

struct Leg {
    path: Vec<JointVector>,
    straight: bool,
    goal: Isometry3<f64>,
}

struct Ctx<'a> {
    v: PaddedValidity<'a>,
    opts: &'a PlanOptions,
    rrt_iterations: usize,
    perturbation_tries: usize,
}

/// Failure of one attempt; `retry` says whether a perturbed goal could help.
struct Fail {
    reason: PlanFailure,
    retry: bool,
}

impl Default for Planner {
    fn default() -> Self {
        // The embedded model is validated by tests.
        Self::new(Panda::new(), DEFAULT_PADDING).expect("embedded Panda builds a planner")
    }
}

fn finite_opts(o: &PlanOptions) -> Result<(), PlannerError> {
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
        let mut ctx = Ctx {
            v,
            opts,
            rrt_iterations: 0,
            perturbation_tries: 0,
        };
        let use_z =
            !opts.ignore_collisions && world.has_attached() && opts.post_grasp_z_offset.is_some();
        let mut outcome: Option<Result<Vec<Leg>, PlanFailure>> = None;
        if use_z {
            let dz = opts.post_grasp_z_offset.unwrap_or(0.0);
            let above = Isometry3::from_parts(
                Translation3::from(goal.translation.vector + Vector3::z() * dz),
                goal.rotation,
            );
            if let Ok(l1) = self.plan_leg(&mut ctx, &start, &above, 0) {
                let q_above = *l1.path.last().unwrap_or(&start);
                match self.plan_leg(&mut ctx, &q_above, goal, 1) {
                    Ok(l2) => {
                        report.z_offset_waypoint = true;
                        outcome = Some(Ok(vec![l1, l2]));
                    }
                    Err(_) => outcome = None,
                }
            }
        }
        let outcome = match outcome {
            Some(o) => o,
            None => self.plan_leg(&mut ctx, &start, goal, 0).map(|l| vec![l]),
        };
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

    /// One leg with the perturbation heuristic around it.
    fn plan_leg(
        &self,
        ctx: &mut Ctx<'_>,
        start: &JointVector,
        goal: &Isometry3<f64>,
        leg: u64,
    ) -> Result<Leg, PlanFailure> {
        let o = ctx.opts;
        let base_seed = o
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(leg * 1000);
        let first = match self.attempt(ctx, start, goal, base_seed) {
            Ok((path, straight)) => {
                return Ok(Leg {
                    path,
                    straight,
                    goal: *goal,
                })
            }
            Err(f) => f,
        };
        if !first.retry || o.max_perturbation_tries == 0 || o.perturbation_sigma == 0.0 {
            return Err(first.reason);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(base_seed ^ 0x005e_ed0f_9e27);
        let normal = Normal::new(0.0, o.perturbation_sigma).map_err(|_| first.reason)?;
        for k in 1..=o.max_perturbation_tries {
            ctx.perturbation_tries += 1;
            let d = Vector3::new(
                normal.sample(&mut rng),
                normal.sample(&mut rng),
                normal.sample(&mut rng),
            );
            let g = Isometry3::from_parts(
                Translation3::from(goal.translation.vector + d),
                goal.rotation,
            );
            if let Some(ws) = &o.workspace {
                if !ws.contains(&g.translation.vector) {
                    continue;
                }
            }
            match self.attempt(ctx, start, &g, base_seed.wrapping_add(k as u64)) {
                Ok((path, straight)) => {
                    return Ok(Leg {
                        path,
                        straight,
                        goal: g,
                    })
                }
                Err(f) => {
                    if !f.retry {
                        break;
                    }
                }
            }
        }
        // The requested goal's own failure is what the caller can act on.
        Err(first.reason)
    }

    /// RRT-Connect to any of `goals`, then shortcutting; returns the RRT iterations.
    fn search(
        &self,
        v: &PaddedValidity<'_>,
        start: &JointVector,
        goals: &[JointVector],
        o: &PlanOptions,
        seed: u64,
    ) -> (Result<Vec<JointVector>, PlanFailure>, usize) {
        let ro = RrtOptions {
            step: o.rrt_step,
            resolution: o.edge_resolution,
            max_iterations: o.max_iterations,
            time_budget: o.time_budget,
            seed,
        };
        let (lo, hi) = (self.panda.lower_limits(), self.panda.upper_limits());
        let (r, st) = rrt_connect(v, start, goals, lo, hi, &ro);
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

    /// IK along the Cartesian segment from the current TCP pose to `goal`.
    fn cartesian_line(
        &self,
        start: &JointVector,
        goal: &Isometry3<f64>,
        steps: usize,
        ik: &IkOptions,
    ) -> Option<Vec<JointVector>> {
        let from = self.panda.fk_tcp(start);
        let steps = steps.max(1);
        let mut q = *start;
        let mut path = vec![q];
        for k in 1..=steps {
            let t = k as f64 / steps as f64;
            let pose = from.lerp_slerp(goal, t);
            let next = self.panda.ik_from(&pose, &q, ik)?;
            // A jump means IK switched branches: the line is not followable.
            if (0..DOF).any(|i| (next[i] - q[i]).abs() > 0.25) {
                return None;
            }
            q = next;
            path.push(q);
        }
        Some(path)
    }

    fn attempt(
        &self,
        ctx: &mut Ctx<'_>,
        start: &JointVector,
        goal: &Isometry3<f64>,
        seed: u64,
    ) -> Result<(Vec<JointVector>, bool), Fail> {
        let o = ctx.opts;
        if o.ignore_collisions {
            return match self.cartesian_line(start, goal, o.cartesian_steps, &o.ik) {
                Some(p) => Ok((p, true)),
                None => {
                    let reach = self.panda.ik(goal, Some(start), seed, &o.ik);
                    let reason = if reach.is_ok() {
                        PlanFailure::LineInfeasible
                    } else {
                        PlanFailure::Unreachable
                    };
                    Err(Fail {
                        reason,
                        retry: true,
                    })
                }
            };
        }
        let res = o.edge_resolution;
        let cq = &ctx.v;
        let goals = match self
            .panda
            .ik_many(goal, Some(start), seed, o.goal_configs.max(1), &o.ik)
        {
            Ok(g) => g,
            Err(PlannerError::IkFailed(_)) => {
                // Far beyond reach: a 1 cm nudge cannot help.
                let far = (goal.translation.vector
                    - self.panda.fk_all(&[0.0; DOF], 0.0)[2].translation.vector)
                    .norm()
                    > self.panda.reach_bound() + 5.0 * o.perturbation_sigma;
                return Err(Fail {
                    reason: PlanFailure::Unreachable,
                    retry: !far,
                });
            }
            Err(_) => {
                return Err(Fail {
                    reason: PlanFailure::Unreachable,
                    retry: false,
                })
            }
        };
        let free: Vec<JointVector> = goals.into_iter().filter(|g| cq.config_free(g)).collect();
        if free.is_empty() {
            return Err(Fail {
                reason: PlanFailure::GoalInCollision,
                retry: true,
            });
        }
        if o.try_straight_line {
            if let Some(line) = self.cartesian_line(start, goal, o.cartesian_steps, &o.ik) {
                if line.windows(2).all(|w| cq.edge_free(&w[0], &w[1], res)) {
                    return Ok((line, true));
                }
            }
            for g in free.iter().take(2) {
                if cq.edge_free(start, g, res) {
                    return Ok((vec![*start, *g], true));
                }
            }
        }
        let (r, iterations) = self.search(cq, start, &free, o, seed);
        ctx.rrt_iterations += iterations;
        r.map(|p| (p, false)).map_err(|reason| Fail {
            reason,
            retry: true,
        })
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
