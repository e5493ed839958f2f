//! `Env`: reset a task from a seed, step it with TCP-pose actions, record every control frame.
//!
//! A step is RLBench's `MoveArmThenGripper(EndEffectorPoseViaPlanning, Discrete)`: plan with the
//! planner against the current scene (the held object attached), track the trajectory with the
//! joint motors at 240 Hz while recording one frame per 20 Hz control step, hold the final
//! target until the arm has settled (its end frame waits for that), repeat when the TCP ended
//! more than 5 mm / 1 degree from the target, then actuate the gripper (close, then attach; or
//! release, then open). When contact held the arm short of its planned end, the arm holds where
//! it stopped instead of pressing on.
//!
//! One file per stage: `planning` (the planner and its collision world built from the scene),
//! `execution` (the action-repeat loop, trajectory tracking, settle and gripper), `recording`
//! (frames and the episode), `rendering` (cameras and observations) and `expert` (a whole
//! demonstration).

mod execution;
mod expert;
mod planning;
mod recording;
mod rendering;

use planner::request::{PlanOptions, Planner};
use planner::robot::HOME;
use planner::PlanFailure;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use taxpose_core::{Action, Event, Frame, KeyframeParams, Observation, PhaseSpec};

pub use self::execution::stretch_to_period;
pub use self::expert::run_expert;
pub use self::recording::scene_shapes;
use crate::camera::{CameraSpec, SceneSnapshot, CAMERA_NAMES};
use crate::error::{SimError, SimResult};
use crate::physics::PhysicsSettings;
use crate::scene::{table, SceneSpec};
use crate::task::{SuccessProgress, Task};
use crate::tasks;
use crate::world::Sim;

/// The taxsim version written into episode logs.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Environment settings.
#[derive(Debug, Clone)]
pub struct EnvConfig {
    pub physics: PhysicsSettings,
    /// Camera resolution (square).
    pub image_size: u32,
    /// Camera names to render (a subset of [`CAMERA_NAMES`]).
    pub cameras: Vec<String>,
    /// Planner settings for every step (`ignore_collisions` and `seed` are set per step).
    pub plan: PlanOptions,
    /// Re-plan and execute again while the TCP misses the target by more than the tolerance,
    /// at most this many extra times (0 disables action repeat).
    pub action_repeats: usize,
    /// Arrival tolerance (m, rad) of the action repeat.
    pub tolerance: (f64, f64),
    /// rad; an execution that ends with a joint farther than this from the trajectory's last
    /// configuration was stopped by contact (a held object against the board, a finger on
    /// the table). Free motions end within about 1 mrad.
    pub stall_tolerance: f64,
    /// Physics steps after the scene is built, before frame 0 (objects settle).
    pub settle_steps: usize,
    /// After a motion, at most this many control periods holding its final target while the
    /// arm still moves faster than `arm_settle_speed` (0 disables the settle).
    pub arm_settle_frames: usize,
    /// rad/s; the arm counts as settled when every recorded joint speed is at most this.
    pub arm_settle_speed: f64,
    /// Scene resamples when an expert waypoint is out of reach (RLBench tries 5 times).
    pub placement_attempts: usize,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            physics: PhysicsSettings::default(),
            image_size: 128,
            cameras: CAMERA_NAMES.map(String::from).to_vec(),
            // RLBench executes a planned path as one motion, without stopping at its corners;
            // stops inside a motion would also read as extra keyframes.
            plan: PlanOptions {
                stop_angle: std::f64::consts::PI,
                ..PlanOptions::default()
            },
            action_repeats: 10,
            tolerance: (0.005, 1f64.to_radians()),
            stall_tolerance: 0.01,
            settle_steps: 60,
            // One second. The speed is keyframe discovery's threshold, without a margin: the
            // settle reads the numbers the frame records, so exactly the motions whose end would
            // not read as stopped are held. At 0.05 rad/s, 15 more of the experts' seeds 0-99
            // changed, and two push_button presses on the bottomed plate (seeds 62, 64: 0.07
            // rad/s at the end) never got below it; after the full second the fingertip had
            // skidded 2.3 cm and read 0.17 and 0.65 rad/s.
            arm_settle_frames: 20,
            arm_settle_speed: KeyframeParams::default().velocity_threshold,
            placement_attempts: 5,
        }
    }
}

/// What happened in one `step`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    pub success: bool,
    /// Why the motion was not executed, if it was not.
    pub failure: Option<PlanFailure>,
    /// Executions of the motion (1 + action repeats used); 0 when planning failed.
    pub executions: usize,
    /// Goal perturbations the planner used.
    pub perturbation_tries: usize,
    pub z_offset_waypoint: bool,
    /// TCP error after the motion (m, rad).
    pub final_error: (f64, f64),
    /// Largest joint distance (rad) between the last execution's end and its trajectory's
    /// last configuration.
    pub stall: f64,
    /// That distance exceeded `EnvConfig::stall_tolerance`: contact held the arm back, and the
    /// arm now holds where it stopped.
    pub stalled: bool,
    /// Object attached by a close, or released by an open.
    pub grasped: Option<String>,
    pub released: Option<String>,
    /// Frames recorded by this step.
    pub frames: std::ops::Range<usize>,
}

/// A task environment.
pub struct Env {
    task: Box<dyn Task>,
    config: EnvConfig,
    cameras: Vec<CameraSpec>,
    planner: Planner,
    sim: Option<Sim>,
    seed: u64,
    frames: Vec<Frame>,
    snapshots: Vec<SceneSnapshot>,
    actions: Vec<Action>,
    progress: SuccessProgress,
    success: bool,
    events: Vec<Event>,
    /// Physics steps since the last recorded frame.
    since_frame: usize,
    /// Planning calls since reset; seeds each call so replays plan identically.
    plan_calls: u64,
    /// The latest frame's observation with its images, once rendered: a step whose planning
    /// failed records no frame, and the policy's next attempt observes the same scene again.
    observed: Option<(usize, Observation)>,
}

impl Env {
    /// An environment for the task called `task`.
    pub fn new(task: &str, config: EnvConfig) -> SimResult<Self> {
        let task = tasks::by_name(task)?;
        let cameras = rendering::select_cameras(&config.cameras, config.image_size)?;
        let planner = planning::new_planner()?;
        Ok(Self {
            task,
            config,
            cameras,
            planner,
            sim: None,
            seed: 0,
            frames: Vec::new(),
            snapshots: Vec::new(),
            actions: Vec::new(),
            progress: SuccessProgress::default(),
            success: false,
            events: Vec::new(),
            since_frame: 0,
            plan_calls: 0,
            observed: None,
        })
    }

    pub fn task(&self) -> &dyn Task {
        self.task.as_ref()
    }

    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    pub fn cameras(&self) -> &[CameraSpec] {
        &self.cameras
    }

    pub fn phases(&self) -> Vec<PhaseSpec> {
        self.task.phases()
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The simulation (after `reset`).
    pub fn sim(&self) -> SimResult<&Sim> {
        self.sim
            .as_ref()
            .ok_or_else(|| SimError::Episode("call reset before using the environment".into()))
    }

    fn sim_mut(&mut self) -> SimResult<&mut Sim> {
        self.sim
            .as_mut()
            .ok_or_else(|| SimError::Episode("call reset before using the environment".into()))
    }

    /// Builds and settles the task scene for `seed` and records frame 0.
    pub fn reset(&mut self, seed: u64) -> SimResult<()> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut last_err = None;
        for _ in 0..self.config.placement_attempts.max(1) {
            let mut scene: SceneSpec = self.task.build_scene(&mut rng)?;
            scene.objects.insert(0, table());
            let mut sim = Sim::with_scene(&scene, &HOME, self.config.physics)?;
            for _ in 0..self.config.settle_steps {
                sim.step();
                self.task.after_step(&mut sim);
            }
            match self.check_feasible(&sim) {
                Ok(()) => {
                    self.sim = Some(sim);
                    self.seed = seed;
                    self.frames.clear();
                    self.snapshots.clear();
                    self.observed = None;
                    self.actions.clear();
                    self.progress = SuccessProgress::default();
                    self.success = false;
                    self.events.clear();
                    self.since_frame = 0;
                    self.plan_calls = 0;
                    self.record_frame()?;
                    return Ok(());
                }
                Err(e) => last_err = Some(e),
            }
        }
        Err(last_err.unwrap_or_else(|| SimError::Scene("no feasible scene".into())))
    }

    /// RLBench rejects scenes whose waypoints are out of reach; so do we.
    fn check_feasible(&self, sim: &Sim) -> SimResult<()> {
        let mut seed_q = HOME;
        for (i, w) in self.task.expert(sim)?.iter().enumerate() {
            seed_q = self
                .planner
                .panda()
                .ik(&w.pose, Some(&seed_q), i as u64, &self.config.plan.ik)
                .map_err(|e| SimError::Scene(format!("expert waypoint {i} unreachable: {e}")))?;
        }
        Ok(())
    }

    /// Success as of the last step.
    pub fn success(&self) -> bool {
        self.success
    }

    /// Frames recorded since reset.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
}
