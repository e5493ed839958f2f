//! Keyframe discovery: which recorded frames are the targets of the task's phases.
//!
//! The default rule is RLBench's `keypoint_discovery` (used by ARM, PerAct and HiveFormer), with
//! one deliberate change: look-backs at frames `i - 1` and `i - 2` are clamped at frame 0 instead
//! of wrapping around to the end of the demo as Python's negative indexing does. For every frame
//! `i` of a demo of `T` frames:
//!
//! * `stopped(i)` holds when all of: the refractory counter is `<= 0`; every joint speed satisfies
//!   `|qdot_j| <= velocity_threshold` (NaN counts as moving); `i != T - 2`; and `i < T - 2` with the
//!   gripper state equal at frames `max(i-2,0)`, `max(i-1,0)`, `i` and `i+1`.
//! * the refractory counter becomes `stopped_buffer` after a stop and is decremented otherwise.
//! * [`KeyframeVariant::Rlbench`]: frame `i != 0` is a keyframe if the gripper state changed at `i`
//!   (differs from frame `i-1`), or `i` is the last frame, or `stopped(i)`.
//! * [`KeyframeVariant::Pregrasp`] (the TAX-Pose authors' `keypoint_discovery_pregrasp`): frame
//!   `i != 0` is a keyframe if it is the last frame or `stopped(i)`; otherwise, when the gripper
//!   state changed at `i`, frame `i - 1` is — the pose just before the fingers move.
//! * finally, if the last two keyframes are consecutive frames, the second-to-last is dropped.

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};

/// Which keyframe rule to apply; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum KeyframeVariant {
    #[default]
    Rlbench,
    Pregrasp,
}

impl std::str::FromStr for KeyframeVariant {
    type Err = CoreError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "rlbench" => Ok(Self::Rlbench),
            "pregrasp" => Ok(Self::Pregrasp),
            other => Err(CoreError::InvalidParameter {
                name: "variant",
                reason: format!(
                    "unknown keyframe variant {other:?} (expected \"rlbench\" or \"pregrasp\")"
                ),
            }),
        }
    }
}

/// Parameters of keyframe discovery; the defaults are RLBench's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KeyframeParams {
    /// rad/s; a frame is "stopped" when every joint is at most this fast.
    pub velocity_threshold: f64,
    /// Frames after a stop during which no new stop is detected.
    pub stopped_buffer: i64,
    pub variant: KeyframeVariant,
}

impl Default for KeyframeParams {
    fn default() -> Self {
        Self {
            velocity_threshold: 0.1,
            stopped_buffer: 4,
            variant: KeyframeVariant::Rlbench,
        }
    }
}

/// Keyframe indices of a demo, ascending.
///
/// `joint_velocities` is row-major `(T, dof)`; `gripper_open` has `T` entries.
pub fn detect_keyframes(
    joint_velocities: &[f64],
    dof: usize,
    gripper_open: &[bool],
    params: &KeyframeParams,
) -> Result<Vec<usize>> {
    if dof == 0 {
        return Err(CoreError::InvalidParameter {
            name: "dof",
            reason: "joint velocities need at least one column".into(),
        });
    }
    let t = gripper_open.len();
    if joint_velocities.len() != t * dof {
        return Err(CoreError::LengthMismatch {
            what: "joint velocity rows vs gripper states",
            left: joint_velocities.len() / dof,
            right: t,
        });
    }
    if !(params.velocity_threshold.is_finite() && params.velocity_threshold >= 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "velocity_threshold",
            reason: format!(
                "must be non-negative and finite, got {}",
                params.velocity_threshold
            ),
        });
    }
    let open = gripper_open;
    let small = |i: usize| {
        joint_velocities[i * dof..(i + 1) * dof]
            .iter()
            .all(|v| v.abs() <= params.velocity_threshold)
    };
    let stopped = |i: usize, buffer: i64| {
        let (im1, im2) = (i.saturating_sub(1), i.saturating_sub(2));
        let second_to_last = t >= 2 && i == t - 2;
        let gripper_steady =
            i + 2 < t && open[i] == open[i + 1] && open[i] == open[im1] && open[im2] == open[im1];
        buffer <= 0 && small(i) && !second_to_last && gripper_steady
    };

    let mut keyframes: Vec<usize> = Vec::new();
    let mut buffer: i64 = 0;
    for i in 0..t {
        let is_stop = stopped(i, buffer);
        buffer = if is_stop {
            params.stopped_buffer
        } else {
            buffer - 1
        };
        if i == 0 {
            continue;
        }
        let last = i == t - 1;
        let changed = open[i] != open[i - 1];
        match params.variant {
            KeyframeVariant::Rlbench => {
                if changed || last || is_stop {
                    keyframes.push(i);
                }
            }
            KeyframeVariant::Pregrasp => {
                if last || is_stop {
                    keyframes.push(i);
                } else if changed {
                    keyframes.push(i - 1);
                }
            }
        }
    }
    let n = keyframes.len();
    if n > 1 && keyframes[n - 1] - 1 == keyframes[n - 2] {
        keyframes.remove(n - 2);
    }
    Ok(keyframes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Builds a (T, 1) velocity profile from segments of (frames, speed).
    fn profile(segments: &[(usize, f64)]) -> Vec<f64> {
        segments
            .iter()
            .flat_map(|&(n, v)| std::iter::repeat_n(v, n))
            .collect()
    }

    fn run(vel: &[f64], open: &[bool], variant: KeyframeVariant) -> Vec<usize> {
        let p = KeyframeParams {
            variant,
            ..Default::default()
        };
        detect_keyframes(vel, 1, open, &p).unwrap()
    }

    // Expected indices were computed independently with a line-by-line Python port of RLBench's
    // keypoint_discovery (with max(0, i-k) look-backs), not with this implementation.

    #[test]
    fn single_reach_gives_stop_and_last_frame() {
        let vel = profile(&[(10, 1.0), (3, 0.0)]);
        assert_eq!(
            run(&vel, &[true; 13], KeyframeVariant::Rlbench),
            vec![10, 12]
        );
    }

    #[test]
    fn stopped_buffer_suppresses_repeated_stops() {
        // A long still stretch gives one stop every stopped_buffer + 1 frames.
        let vel = profile(&[(5, 1.0), (12, 0.0), (5, 1.0), (3, 0.0)]);
        assert_eq!(
            run(&vel, &[true; 25], KeyframeVariant::Rlbench),
            vec![5, 10, 15, 22, 24]
        );
    }

    #[test]
    fn gripper_toggle_rlbench_and_pregrasp() {
        // Arrive and stop at frame 8, the gripper closes at frame 10, move away, end at 20.
        let vel = profile(&[(8, 1.0), (4, 0.0), (8, 1.0), (1, 0.0)]);
        let mut open = vec![true; 21];
        open[10..].iter_mut().for_each(|o| *o = false);
        assert_eq!(run(&vel, &open, KeyframeVariant::Rlbench), vec![8, 10, 20]);
        // The authors' variant takes the frame before the change.
        assert_eq!(run(&vel, &open, KeyframeVariant::Pregrasp), vec![8, 9, 20]);
    }

    #[test]
    fn back_to_back_stops_and_final_drop() {
        // A brief stop, one moving frame, then still until the end: the refractory period hides
        // the second stop.
        let vel = profile(&[(6, 1.0), (1, 0.0), (1, 1.0), (3, 0.0)]);
        assert_eq!(
            run(&vel, &[true; 11], KeyframeVariant::Rlbench),
            vec![6, 10]
        );
        let vel = profile(&[(8, 1.0), (3, 0.0)]);
        assert_eq!(
            run(&vel, &[true; 11], KeyframeVariant::Rlbench),
            vec![8, 10]
        );
        // A gripper change at the second-to-last frame is consecutive with the last frame and
        // is dropped.
        let mut open = vec![true; 11];
        open[9..].iter_mut().for_each(|o| *o = false);
        assert_eq!(
            run(&profile(&[(11, 1.0)]), &open, KeyframeVariant::Rlbench),
            vec![10]
        );
    }

    #[test]
    fn no_wraparound_at_the_start() {
        // The gripper closes on the last frame. With Python's wrap-around, frames 0 and 1 would
        // compare against it; clamped, frame 0 is an ordinary (unrecorded) stop.
        let vel = profile(&[(3, 0.0), (6, 1.0), (3, 0.0)]);
        let mut open = vec![true; 12];
        open[11] = false;
        assert_eq!(run(&vel, &open, KeyframeVariant::Rlbench), vec![9, 11]);
    }

    #[test]
    fn multi_joint_threshold_and_errors() {
        // Joint 2 keeps moving: no stops at all.
        let mut vel = Vec::new();
        for _ in 0..10 {
            vel.extend_from_slice(&[0.0, 0.5]);
        }
        let open = vec![true; 10];
        let p = KeyframeParams::default();
        assert_eq!(detect_keyframes(&vel, 2, &open, &p).unwrap(), vec![9]);
        assert!(detect_keyframes(&vel, 3, &open, &p).is_err());
        assert!(detect_keyframes(&vel, 0, &open, &p).is_err());
        let nan = vec![f64::NAN; 10];
        // NaN is "moving".
        assert_eq!(detect_keyframes(&nan, 1, &open, &p).unwrap(), vec![9]);
        assert!(detect_keyframes(&[], 1, &[], &p).unwrap().is_empty());
        assert!("nope".parse::<KeyframeVariant>().is_err());
        assert_eq!(
            "pregrasp".parse::<KeyframeVariant>().unwrap(),
            KeyframeVariant::Pregrasp
        );
    }
}
