//! The execution stage of a step: the action-repeat loop, tracking a planned trajectory with the
//! joint motors at the physics rate while frames are recorded at the control rate, the settle
//! at the motion's end, and the gripper actuation.

use planner::robot::JointVector;
use taxpose_core::se3::{rotation_error, translation_error};
use taxpose_core::{Action, Event};

use super::{Env, StepInfo};
use crate::error::{SimError, SimResult};
use crate::task::Waypoint;
use crate::world::FINGER_OPEN;

impl Env {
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
            stall: 0.0,
            stalled: false,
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
    /// within the tolerance. An execution whose arm ended short of the trajectory's last
    /// configuration by more than `stall_tolerance` was held back by contact (`info.stalled`);
    /// the arm is then unloaded (see [`Env::unload_arm`]).
    fn move_arm(&mut self, action: &Waypoint, info: &mut StepInfo) -> SimResult<bool> {
        let plan = self.plan_motion(action)?;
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
        let reached = self.sim()?.joint_positions();
        info.stall = q.last().map_or(0.0, |target| {
            target
                .iter()
                .zip(reached.iter())
                .map(|(t, r)| (t - r).abs())
                .fold(0.0, f64::max)
        });
        info.stalled = info.stall > self.config.stall_tolerance;
        if info.stalled {
            self.unload_arm(&reached)?;
        }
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
        let dt = self.sim()?.settings.dt;
        for k in 0..steps {
            // A trajectory starts at rest: its first sample asks for no velocity change.
            let qdd: JointVector = match k.checked_sub(1) {
                Some(prev) => std::array::from_fn(|j| (qd[k][j] - qd[prev][j]) / dt),
                None => [0.0; 7],
            };
            self.sim_mut()?.set_arm_reference(&q[k], &qd[k], &qdd);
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

    /// Makes the arm hold the configuration where contact stopped it. Left at the trajectory's
    /// end, the joint motors keep pressing the hand, or the object it holds, into whatever
    /// stopped it, and an open then lets that load go: put_knife_on_chopping_board's policy
    /// threw the knife off the board at release. Unloaded first, the knife's success over the
    /// same 100 evaluation scenes went from 85 to 90 (issue 14).
    fn unload_arm(&mut self, reached: &JointVector) -> SimResult<()> {
        self.sim_mut()?.set_arm_targets(reached, &[0.0; 7]);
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
