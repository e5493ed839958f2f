//! Re-simulation of a recorded episode from its seed and actions, compared frame by frame.

use crate::env::{Env, EnvConfig};
use crate::error::SimResult;
use crate::task::Waypoint;
use taxpose_core::Episode;

/// How closely a replay reproduced a log.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    pub frames_logged: usize,
    pub frames_replayed: usize,
    /// Largest joint-position difference over all frames (rad).
    pub max_joint_divergence: f64,
    /// Largest object-position difference over all frames (m).
    pub max_object_divergence: f64,
    /// First frame whose state differs by more than the tolerance.
    pub first_mismatch: Option<usize>,
    pub success_logged: bool,
    pub success_replayed: bool,
}

impl ReplayReport {
    /// True when the replay matched within the tolerance and reached the same outcome.
    pub fn matches(&self) -> bool {
        self.first_mismatch.is_none()
            && self.frames_logged == self.frames_replayed
            && self.success_logged == self.success_replayed
    }
}

/// Re-simulates `episode` (its task, seed and logged actions, each executed once: the log holds
/// every planning attempt) and compares joint positions and object positions per frame.
pub fn replay(episode: &Episode, config: EnvConfig, tolerance: f64) -> SimResult<ReplayReport> {
    let mut env = Env::new(&episode.task, config)?;
    env.reset(episode.seed)?;
    for a in &episode.actions {
        env.step_with_repeats(
            &Waypoint {
                pose: a.pose,
                gripper_open: a.gripper_open,
                ignore_collisions: a.ignore_collisions,
            },
            0,
        )?;
    }
    // Idle frames the recorder added after the last action (RLBench's settling steps).
    let missing = episode.frames.len().saturating_sub(env.frames().len());
    if missing > 0 {
        env.idle_frames(missing)?;
    }
    let replayed = env.frames();
    let mut report = ReplayReport {
        frames_logged: episode.frames.len(),
        frames_replayed: replayed.len(),
        max_joint_divergence: 0.0,
        max_object_divergence: 0.0,
        first_mismatch: None,
        success_logged: episode.success,
        success_replayed: env.success(),
    };
    for (i, (a, b)) in episode.frames.iter().zip(replayed).enumerate() {
        let dq = a
            .joint_positions
            .iter()
            .zip(&b.joint_positions)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let mut dobj = 0.0f64;
        for oa in &a.object_poses {
            if let Some(ob) = b.object_poses.iter().find(|o| o.name == oa.name) {
                dobj = dobj.max((oa.pose.translation.vector - ob.pose.translation.vector).norm());
            } else {
                dobj = f64::INFINITY;
            }
        }
        report.max_joint_divergence = report.max_joint_divergence.max(dq);
        report.max_object_divergence = report.max_object_divergence.max(dobj);
        if report.first_mismatch.is_none() && (dq > tolerance || dobj > tolerance) {
            report.first_mismatch = Some(i);
        }
    }
    Ok(report)
}
