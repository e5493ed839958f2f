//! The task's expert run through the environment: one demonstration.

use taxpose_core::Episode;

use super::Env;
use crate::error::{SimError, SimResult};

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
