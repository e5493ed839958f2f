//! `Env`: reset a task from a seed, step it with TCP-pose actions, record every control frame.
//!
//! A step is RLBench's `MoveArmThenGripper(EndEffectorPoseViaPlanning, Discrete)`: plan with the
//! planner against the current scene (the held object attached), track the trajectory with the
//! joint motors at 240 Hz while recording one frame per 20 Hz control step, hold the final
//! target until the arm has settled (its end frame waits for that), repeat when the TCP ended
//! more than 5 mm / 1 degree from the target, then actuate the gripper (close, then attach; or
//! release, then open).

use nalgebra::Isometry3;
use planner::collision::{AllowedContacts, Shape};
use planner::request::{PlanOptions, Planner};
use planner::robot::{JointVector, HOME};
use planner::{CollisionWorld, PlanFailure};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use taxpose_core::se3::{rotation_error, translation_error};
use taxpose_core::{
    Action, CameraConfig, Episode, Event, Frame, KeyframeParams, Observation, PhaseSpec,
};

use crate::camera::{default_cameras, fuse, render_all, CameraSpec, SceneSnapshot};
use crate::error::{SimError, SimResult};
use crate::physics::PhysicsSettings;
use crate::scene::{table, BodyKind, Part, Primitive, SceneSpec};
use crate::task::{SuccessProgress, Task, Waypoint};
use crate::tasks;
use crate::world::{Sim, FINGER_OPEN};

/// The taxsim version written into episode logs.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Environment settings.
#[derive(Debug, Clone)]
pub struct EnvConfig {
    pub physics: PhysicsSettings,
    /// Camera resolution (square).
    pub image_size: u32,
    /// Camera names to render (a subset of front, left_shoulder, right_shoulder, overhead, wrist).
    pub cameras: Vec<String>,
    /// Planner settings for every step (`ignore_collisions` and `seed` are set per step).
    pub plan: PlanOptions,
    /// Re-plan and execute again while the TCP misses the target by more than the tolerance,
    /// at most this many extra times (0 disables action repeat).
    pub action_repeats: usize,
    /// Arrival tolerance (m, rad) of the action repeat.
    pub tolerance: (f64, f64),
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
            cameras: [
                "front",
                "left_shoulder",
                "right_shoulder",
                "overhead",
                "wrist",
            ]
            .map(String::from)
            .to_vec(),
            // RLBench executes a planned path as one motion, without stopping at its corners;
            // stops inside a motion would also read as extra keyframes.
            plan: PlanOptions {
                stop_angle: std::f64::consts::PI,
                ..PlanOptions::default()
            },
            action_repeats: 10,
            tolerance: (0.005, 1f64.to_radians()),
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
}

fn planner_shape(parts: &[Part]) -> Shape {
    let prim = |p: &Primitive| match *p {
        Primitive::Box { half_extents } => Shape::Box { half_extents },
        Primitive::Sphere { radius } => Shape::Sphere { radius },
        Primitive::Cylinder {
            radius,
            half_height,
        } => Shape::Cylinder {
            half_height,
            radius,
        },
        Primitive::Capsule {
            radius,
            half_height,
        } => Shape::Capsule {
            half_height,
            radius,
        },
    };
    if parts.len() == 1 && parts[0].local == Isometry3::identity() {
        prim(&parts[0].primitive)
    } else {
        Shape::Compound(
            parts
                .iter()
                .map(|p| (p.local, prim(&p.primitive)))
                .collect(),
        )
    }
}

impl Env {
    /// An environment for the task called `task`.
    pub fn new(task: &str, config: EnvConfig) -> SimResult<Self> {
        let task = tasks::by_name(task)?;
        let all = default_cameras(config.image_size);
        let mut cameras = Vec::new();
        for name in &config.cameras {
            let c = all.iter().find(|c| &c.name == name).ok_or_else(|| {
                SimError::Scene(format!(
                    "unknown camera {name:?}; cameras are {:?}",
                    all.iter().map(|c| c.name.as_str()).collect::<Vec<_>>()
                ))
            })?;
            cameras.push(c.clone());
        }
        let mut panda = planner::robot::Panda::new();
        panda.set_base_pose(Isometry3::translation(
            crate::scene::ROBOT_BASE[0],
            crate::scene::ROBOT_BASE[1],
            crate::scene::ROBOT_BASE[2],
        ));
        let planner = Planner::new(panda, planner::request::DEFAULT_PADDING)?;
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

    fn record_frame(&mut self) -> SimResult<()> {
        let sim = self.sim()?;
        let frame = Frame {
            time: sim.time,
            joint_positions: sim.joint_positions(),
            // Not the multibody's velocity state: see `Sim::joint_position_rates`.
            joint_velocities: sim.joint_position_rates(),
            finger_positions: sim.finger_positions(),
            gripper_open: sim.gripper_open(),
            gripper_pose: sim.tcp_pose(),
            object_poses: sim.dynamic_poses(),
            link_poses: sim.link_poses(),
            observation: None,
        };
        let snap = sim.snapshot();
        self.frames.push(frame);
        self.snapshots.push(snap);
        Ok(())
    }

    /// One physics step; while `record`, a frame is recorded every control period.
    fn physics_step(&mut self, record: bool) -> SimResult<()> {
        let sim = self
            .sim
            .as_mut()
            .ok_or_else(|| SimError::Episode("call reset before using the environment".into()))?;
        sim.step();
        self.task.after_step(sim);
        self.since_frame += 1;
        if record && self.since_frame >= self.config.physics.substeps {
            self.record_frame()?;
            self.since_frame = 0;
        }
        Ok(())
    }

    /// Holds the current motor targets up to the next control-period boundary and records that
    /// frame, so that every motion's end state and every gripper actuation is one frame.
    fn close_frame(&mut self) -> SimResult<()> {
        if self.since_frame == 0 {
            return Ok(());
        }
        let period = self.config.physics.substeps;
        while !self.since_frame.is_multiple_of(period) {
            self.physics_step(false)?;
        }
        self.record_frame()?;
        self.since_frame = 0;
        Ok(())
    }

    fn collision_world(&self, sim: &Sim) -> SimResult<CollisionWorld> {
        let mut world = CollisionWorld::new();
        for o in &sim.objects {
            if matches!(o.spec.kind, BodyKind::Visual) {
                continue;
            }
            world.add_obstacle(
                &o.spec.name,
                &planner_shape(&o.spec.parts),
                sim.object_pose(&o.spec.name)?,
            )?;
        }
        if let Some(held) = sim.held_object() {
            let rel =
                sim.panda.fk_hand(&sim.joint_positions()).inverse() * sim.object_pose(held)?;
            world.attach(held, rel)?;
        }
        Ok(world)
    }

    /// Moves the arm to `action.pose`, then sets the gripper. Planning failures are reported
    /// in the returned info (the arm does not move); bad actions are errors.
    pub fn step(&mut self, action: &Waypoint) -> SimResult<StepInfo> {
        self.step_with_repeats(action, self.config.action_repeats)
    }

    /// [`Env::step`] with an explicit action-repeat budget (the expert uses none, as RLBench's
    /// demos do). Every planning attempt is logged as its own action, so that replaying the log
    /// with no repeats reproduces the episode exactly.
    pub fn step_with_repeats(&mut self, action: &Waypoint, repeats: usize) -> SimResult<StepInfo> {
        if action
            .pose
            .translation
            .vector
            .iter()
            .any(|v| !v.is_finite())
            || action.pose.rotation.coords.iter().any(|v| !v.is_finite())
        {
            return Err(SimError::InvalidAction(
                "pose has non-finite entries".into(),
            ));
        }
        let first_frame = self.frames.len().saturating_sub(1);
        let mut info = StepInfo {
            success: false,
            failure: None,
            executions: 0,
            perturbation_tries: 0,
            z_offset_waypoint: false,
            final_error: (0.0, 0.0),
            grasped: None,
            released: None,
            frames: first_frame..first_frame,
        };
        for attempt in 0..=repeats {
            let last_chance = attempt == repeats;
            let gripper_now = self.sim()?.gripper_open();
            self.actions.push(Action {
                frame: self.frames.len() - 1,
                pose: action.pose,
                // Only the final attempt changes the gripper; replay needs to know which one.
                gripper_open: if last_chance {
                    action.gripper_open
                } else {
                    gripper_now
                },
                ignore_collisions: action.ignore_collisions,
            });
            let arrived = self.move_arm(action, &mut info)?;
            if arrived || info.failure.is_some() || last_chance {
                if let Some(a) = self.actions.last_mut() {
                    a.gripper_open = action.gripper_open;
                }
                break;
            }
        }
        if info.failure.is_none() {
            self.actuate_gripper(action.gripper_open, &mut info)?;
        }
        let frame = self.frames.len() - 1;
        if let Some(o) = &info.grasped {
            self.events.push(Event::Grasp {
                frame,
                object: o.clone(),
            });
        }
        if let Some(o) = &info.released {
            self.events.push(Event::Release {
                frame,
                object: o.clone(),
            });
        }
        info.success = self.update_success()?;
        info.frames = first_frame..self.frames.len();
        Ok(info)
    }

    /// One planning call and, when it succeeds, its execution. Returns whether the TCP ended
    /// within the tolerance.
    fn move_arm(&mut self, action: &Waypoint, info: &mut StepInfo) -> SimResult<bool> {
        self.plan_calls += 1;
        let sim = self.sim()?;
        // Motors can overshoot a goal at a joint limit by a hair; plan from the limit instead of
        // refusing the start.
        let mut start = sim.joint_positions();
        self.planner.panda().clamp(&mut start);
        let world = self.collision_world(sim)?;
        let opts = PlanOptions {
            ignore_collisions: action.ignore_collisions,
            allowed: AllowedContacts::none().pair("table", "panda_link0"),
            ignore_start_contacts: true,
            finger_opening: (sim.finger_positions()[0]).clamp(0.0, FINGER_OPEN),
            seed: self
                .seed
                .wrapping_mul(1_000_003)
                .wrapping_add(self.plan_calls),
            control_period: self.config.physics.dt,
            ..self.config.plan.clone()
        };
        let plan = self
            .planner
            .plan_to_pose(&start, &action.pose, &world, &opts)?;
        info.perturbation_tries += plan.heuristics.perturbation_tries;
        info.z_offset_waypoint |= plan.heuristics.z_offset_waypoint;
        if let Some(f) = plan.failure {
            // A failed re-plan after a partial execution keeps the motion already done.
            if info.executions == 0 {
                info.failure = Some(f);
            }
            return Ok(false);
        }
        let (q, qd) = stretch_to_period(
            &plan.trajectory.positions,
            &plan.trajectory.velocities,
            self.config.physics.substeps,
        );
        self.execute(&q, &qd)?;
        info.executions += 1;
        let tcp = self.sim()?.tcp_pose();
        info.final_error = (
            translation_error(&tcp, &action.pose),
            rotation_error(&tcp, &action.pose),
        );
        Ok(info.final_error.0 <= self.config.tolerance.0
            && info.final_error.1 <= self.config.tolerance.1)
    }

    /// Tracks a trajectory sampled at the physics rate. With one solver iteration the motor gets
    /// the reference at the start of the step plus its velocity (zero-lag setting of the spike).
    fn execute(&mut self, q: &[JointVector], qd: &[JointVector]) -> SimResult<()> {
        // Stepping from sample k to k + 1 sends sample k; n samples are n - 1 steps.
        let steps = q.len().saturating_sub(1);
        for k in 0..steps {
            self.sim_mut()?.set_arm_targets(&q[k], &qd[k]);
            // The frame that ends the motion waits for the settle.
            self.physics_step(k + 1 < steps)?;
        }
        if let Some(last) = q.last() {
            let last = *last;
            self.sim_mut()?.set_arm_targets(&last, &[0.0; 7]);
        }
        self.settle_arm()?;
        self.close_frame()
    }

    /// Holds the motion's final target, a control period at a time, while the arm still moves
    /// faster than `arm_settle_speed` by the measure frames record, at most `arm_settle_frames`
    /// periods: a controller's convergence check. Contacts of a held object can leave the arm
    /// shaking when the trajectory ends; the next action would start from that motion, and
    /// keyframe discovery would miss the stop. A motion that ends settled is unchanged.
    ///
    /// The settle records no frames of its own: the motion's last frame is taken when the arm
    /// has settled (or the periods ran out), as a gripper actuation is one frame. With a frame
    /// per settle period, the demo's end moved, and the keyframe rule ignores a stop only at
    /// the second-to-last frame: push_button seed 7 stalls mid-press against the bottomed
    /// plate (0.097 rad/s, two frames before the motion's end), an extra keyframe once settle
    /// frames followed.
    fn settle_arm(&mut self) -> SimResult<()> {
        let period = self.config.physics.substeps.max(1);
        // Judged where the frame will be taken: on the control period boundary.
        while !self.since_frame.is_multiple_of(period) {
            self.physics_step(false)?;
        }
        let limit = self.config.arm_settle_speed;
        for _ in 0..self.config.arm_settle_frames {
            let rates = self.sim()?.joint_position_rates();
            if rates.iter().all(|v| v.abs() <= limit) {
                break;
            }
            for _ in 0..period {
                self.physics_step(false)?;
            }
        }
        Ok(())
    }

    fn actuate_gripper(&mut self, open: bool, info: &mut StepInfo) -> SimResult<()> {
        if self.sim()?.gripper_open() == open {
            return Ok(());
        }
        if open {
            info.released = self.sim_mut()?.release();
            self.sim_mut()?.command_fingers(FINGER_OPEN);
        } else {
            self.sim_mut()?.command_fingers(0.0);
        }
        // Until the finger command has arrived and the fingers stopped (closed on an object or
        // fully travelled), at most half a second, recorded as one frame: RLBench's gripper
        // action is one observation, and frames of an idle arm with a moving gripper would
        // read as extra "stopped" keyframes.
        for _ in 0..(0.5 / self.config.physics.dt) as usize {
            self.physics_step(false)?;
            let sim = self.sim()?;
            let v = sim.finger_velocities();
            if !sim.fingers_moving() && v[0].abs() < 0.01 && v[1].abs() < 0.01 {
                break;
            }
        }
        if !open {
            info.grasped = self.sim_mut()?.grasp();
        }
        self.close_frame()
    }

    /// Steps without moving (RLBench's extra steps after the last waypoint).
    pub fn idle_frames(&mut self, frames: usize) -> SimResult<bool> {
        for _ in 0..frames * self.config.physics.substeps {
            self.physics_step(true)?;
        }
        self.update_success()
    }

    fn update_success(&mut self) -> SimResult<bool> {
        let sim = self
            .sim
            .as_ref()
            .ok_or_else(|| SimError::Episode("no simulation".into()))?;
        let now = self.task.success(sim, &mut self.progress);
        if now && !self.success {
            self.events.push(Event::Success {
                frame: self.frames.len() - 1,
            });
        }
        self.success = now;
        Ok(now)
    }

    /// Camera set-ups as recorded in episode logs.
    pub fn camera_configs(&self) -> Vec<CameraConfig> {
        self.cameras
            .iter()
            .map(|c| {
                let (mount, mount_pose) = match c.mount {
                    crate::camera::Mount::World(p) => ("world".to_owned(), p),
                    crate::camera::Mount::Hand(p) => ("panda_hand".to_owned(), p),
                };
                CameraConfig {
                    name: c.name.clone(),
                    width: c.width,
                    height: c.height,
                    intrinsics: c.intrinsics(),
                    mount,
                    mount_pose,
                }
            })
            .collect()
    }

    /// Success as of the last step.
    pub fn success(&self) -> bool {
        self.success
    }

    /// Frames recorded since reset.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Renders the configured cameras at recorded frame `i`.
    pub fn render_frame(&self, i: usize, with_images: bool) -> SimResult<Observation> {
        let snap = self
            .snapshots
            .get(i)
            .ok_or_else(|| SimError::Episode(format!("frame {i} was not recorded")))?;
        let sim = self.sim()?;
        let images = render_all(snap, &self.cameras, &sim.labels);
        Ok(Observation {
            cloud: fuse(&images),
            images: if with_images { images } else { Vec::new() },
        })
    }

    /// The live observation: the latest frame with its rendering.
    pub fn observe(&self, with_images: bool) -> SimResult<(Frame, Observation)> {
        let i = self
            .frames
            .len()
            .checked_sub(1)
            .ok_or_else(|| SimError::Episode("call reset first".into()))?;
        Ok((self.frames[i].clone(), self.render_frame(i, with_images)?))
    }

    /// The episode so far, with observations rendered at frame 0, at every keyframe, at the
    /// last frame and at `extra` frames.
    pub fn episode(&self, with_images: bool, extra: &[usize]) -> SimResult<Episode> {
        let sim = self.sim()?;
        let mut ep = Episode {
            task: self.task.name().to_owned(),
            seed: self.seed,
            variation: 0,
            success: self.success,
            labels: sim.labels.infos.clone(),
            phases: self.task.phases(),
            frames: self.frames.clone(),
            actions: self.actions.clone(),
            events: self.events.clone(),
            scene: sim.scene_shapes(),
            cameras: self.camera_configs(),
            sim_version: VERSION.to_owned(),
        };
        let keyframes = ep.keyframes(&KeyframeParams::default())?;
        ep.events
            .extend(keyframes.iter().map(|&frame| Event::Keyframe { frame }));
        ep.events.sort_by_key(|e| e.frame());
        let mut wanted = keyframes;
        wanted.push(0);
        wanted.push(self.frames.len() - 1);
        wanted.extend(extra.iter().copied().filter(|&i| i < self.frames.len()));
        wanted.sort_unstable();
        wanted.dedup();
        for i in wanted {
            ep.frames[i].observation = Some(self.render_frame(i, with_images)?);
        }
        Ok(ep)
    }
}

/// Slows a trajectory sampled every physics step so that it lasts a whole number of control
/// periods. The motion then ends exactly on a recorded frame, and the frame before it still
/// shows the arm moving: otherwise a frame caught in the last few milliseconds of deceleration
/// reads as an extra "stopped" keyframe.
pub fn stretch_to_period(
    q: &[JointVector],
    qd: &[JointVector],
    period: usize,
) -> (Vec<JointVector>, Vec<JointVector>) {
    let n = q.len();
    if n < 2 || period == 0 {
        return (q.to_vec(), qd.to_vec());
    }
    let steps = n - 1;
    let target = steps.div_ceil(period) * period;
    if target == steps {
        return (q.to_vec(), qd.to_vec());
    }
    let ratio = steps as f64 / target as f64;
    let mut out_q = Vec::with_capacity(target + 1);
    let mut out_qd = Vec::with_capacity(target + 1);
    for k in 0..=target {
        let t = k as f64 * ratio;
        let i = (t.floor() as usize).min(steps - 1);
        let f = t - i as f64;
        out_q.push(std::array::from_fn(|j| {
            q[i][j] + f * (q[i + 1][j] - q[i][j])
        }));
        out_qd.push(std::array::from_fn(|j| {
            ratio * (qd[i][j] + f * (qd[i + 1][j] - qd[i][j]))
        }));
    }
    (out_q, out_qd)
}

/// Runs the task's expert on `seed`: every waypoint through [`Env::step`], then up to 10 idle
/// frames if the task is not yet solved (as RLBench does).
pub fn run_expert(env: &mut Env, seed: u64) -> SimResult<Episode> {
    env.reset(seed)?;
    let waypoints = env.task().expert(env.sim()?)?;
    for (i, w) in waypoints.iter().enumerate() {
        let info = env.step_with_repeats(w, 0)?;
        if let Some(f) = info.failure {
            return Err(SimError::Episode(format!(
                "expert waypoint {i} failed: {f}"
            )));
        }
    }
    if !env.success() {
        for _ in 0..10 {
            if env.idle_frames(1)? {
                break;
            }
        }
    }
    env.episode(true, &[])
}
