//! Episode -> one training sample per phase: the action and anchor clouds and the cross-pose
//! `T* = T_{h+1} T_h^-1` of the gripper between the phase's start frame `h` and its keyframe.
//!
//! Phase `k` starts at frame 0 (`k = 0`) or at the previous phase's keyframe, and ends at
//! keyframe `k`. Following the authors (`reference/taxpose-facts.md` 3.2):
//! * action = gripper labels plus the phase's action objects, cut from the start frame;
//! * anchor = the start frame's cloud minus background and robot-arm labels; in the first phase
//!   the gripper is removed too, in later phases the gripper and any held object stay in;
//! * poses are the TCP pose (`Frame::gripper_pose`); a held object moves rigidly with it, so the
//!   same `T*` moves the object.

use crate::episode::{label_ids, labels_of_kind, Episode, LabelInfo, LabelKind};
use crate::error::{CoreError, Result};
use crate::pointcloud::PointCloud;
use crate::se3::{cross_pose, Pose};

/// Where the action cloud of a sample sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ActionPlacement {
    /// As observed at the start frame; the model learns to predict `T*` from it.
    #[default]
    Observed,
    /// The authors' `teleport_initial_to_final`: cut at the start frame and moved by `T*` to the
    /// keyframe pose (no keyframe occlusions); training then augments it away from the goal.
    Teleport,
}

/// One phase's training sample.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseSample {
    pub phase: String,
    pub phase_index: usize,
    /// Frame the clouds were cut from (`h`).
    pub start_frame: usize,
    /// Keyframe the phase ends at (`h + 1` in the paper's notation).
    pub key_frame: usize,
    pub action: PointCloud,
    pub anchor: PointCloud,
    /// TCP pose at the start frame.
    pub t_action: Pose,
    /// TCP pose at the keyframe.
    pub t_next: Pose,
    /// `t_next * t_action^-1`.
    pub t_star: Pose,
}

/// The label ids that make up one phase's two clouds, from a label map alone (no episode), so
/// that recorded samples and live observations share one rule.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SplitLabels {
    /// Labels of the action cloud: the gripper's, plus the phase's action objects unless the
    /// split is gripper-only (the paper's Table 2 ablation).
    pub action: Vec<i32>,
    /// Labels removed from the anchor cloud: background and robot arm, and the gripper in
    /// phase 0. Every other label, unlabelled points (< 0) included, stays in the anchor.
    pub removed: Vec<i32>,
}

impl SplitLabels {
    /// The split of phase `phase_index` whose action objects are `action_objects` (body names
    /// of `labels`).
    pub fn of_phase(
        labels: &[LabelInfo],
        phase_index: usize,
        action_objects: &[String],
        gripper_only: bool,
    ) -> Result<Self> {
        let of_kind = |kind: LabelKind| labels_of_kind(labels, kind);
        let gripper = of_kind(LabelKind::Gripper);
        if gripper.is_empty() {
            return Err(CoreError::InvalidEpisode(
                "the label map has no gripper labels".into(),
            ));
        }
        let mut action = gripper.clone();
        if !gripper_only {
            action.extend(label_ids(labels, action_objects)?);
        }
        let mut removed = of_kind(LabelKind::Background);
        removed.extend(of_kind(LabelKind::RobotArm));
        if phase_index == 0 {
            removed.extend(&gripper);
        }
        Ok(Self { action, removed })
    }

    /// Indices of the action and the anchor points among `point_labels`, in order. Either side
    /// empty is an error naming `phase` (how the caller knows the phase).
    pub fn indices(&self, point_labels: &[i32], phase: &str) -> Result<(Vec<usize>, Vec<usize>)> {
        let pick = |keep: &dyn Fn(i32) -> bool| -> Vec<usize> {
            (0..point_labels.len())
                .filter(|&i| keep(point_labels[i]))
                .collect()
        };
        let action = pick(&|l| self.action.contains(&l));
        let anchor = pick(&|l| !self.removed.contains(&l));
        if action.is_empty() {
            return Err(CoreError::InvalidEpisode(format!(
                "phase {phase}: the action cloud is empty (gripper/objects not visible)"
            )));
        }
        if anchor.is_empty() {
            return Err(CoreError::InvalidEpisode(format!(
                "phase {phase}: the anchor cloud is empty"
            )));
        }
        Ok((action, anchor))
    }
}

/// Action and anchor clouds of one observation for phase `phase_index` of `episode`; the same
/// rule ([`SplitLabels`]) serves training samples and live policy observations.
pub fn split_action_anchor(
    episode: &Episode,
    cloud: &PointCloud,
    phase_index: usize,
    gripper_only: bool,
) -> Result<(PointCloud, PointCloud)> {
    let phase = episode.phases.get(phase_index).ok_or_else(|| {
        CoreError::InvalidEpisode(format!(
            "phase index {phase_index} out of range for {} phases",
            episode.phases.len()
        ))
    })?;
    let split = SplitLabels::of_phase(
        &episode.labels,
        phase_index,
        &phase.action_objects,
        gripper_only,
    )?;
    let (action, anchor) = split.indices(&cloud.labels, &format!("{:?}", phase.name))?;
    Ok((cloud.take(&action)?, cloud.take(&anchor)?))
}

/// How [`keyframe_samples_with`] cuts the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SampleOptions {
    pub placement: ActionPlacement,
    /// The action cloud is the gripper alone (the paper's gripper-only ablation; `T*` unchanged).
    pub gripper_only: bool,
}

/// One sample per phase. `keyframes` must hold at least one keyframe per phase; extra trailing
/// keyframes (e.g. a final settling stop) are ignored. The start frame of every phase must carry
/// an observation.
pub fn keyframe_samples(
    episode: &Episode,
    keyframes: &[usize],
    placement: ActionPlacement,
) -> Result<Vec<PhaseSample>> {
    let options = SampleOptions {
        placement,
        ..SampleOptions::default()
    };
    keyframe_samples_with(episode, keyframes, &options)
}

/// [`keyframe_samples`] with every option.
pub fn keyframe_samples_with(
    episode: &Episode,
    keyframes: &[usize],
    options: &SampleOptions,
) -> Result<Vec<PhaseSample>> {
    let n = episode.phases.len();
    if keyframes.len() < n {
        return Err(CoreError::InvalidEpisode(format!(
            "task {:?} has {n} phases but the episode has {} keyframes {keyframes:?}",
            episode.task,
            keyframes.len()
        )));
    }
    if let Some(&bad) = keyframes.iter().find(|&&k| k >= episode.frames.len()) {
        return Err(CoreError::InvalidEpisode(format!(
            "keyframe {bad} beyond the episode's {} frames",
            episode.frames.len()
        )));
    }
    (0..n)
        .map(|k| {
            let start = if k == 0 { 0 } else { keyframes[k - 1] };
            let key = keyframes[k];
            let frame = &episode.frames[start];
            let obs = frame.observation.as_ref().ok_or_else(|| {
                let observed: Vec<usize> = (0..episode.frames.len())
                    .filter(|&i| episode.frames[i].observation.is_some())
                    .collect();
                // Recorders render only their own keyframes: another rule's start frames (e.g.
                // the pregrasp variant's frame before a gripper change) were never rendered.
                CoreError::InvalidEpisode(format!(
                    "frame {start} (start of phase {k}) has no observation; the episode has \
                     observations at frames {observed:?} only (keyframes {keyframes:?} need \
                     their start frames rendered)"
                ))
            })?;
            let (action, anchor) =
                split_action_anchor(episode, &obs.cloud, k, options.gripper_only)?;
            let t_action = frame.gripper_pose;
            let t_next = episode.frames[key].gripper_pose;
            let t_star = cross_pose(&t_action, &t_next);
            let action = match options.placement {
                ActionPlacement::Observed => action,
                ActionPlacement::Teleport => action.transformed(&t_star),
            };
            Ok(PhaseSample {
                phase: episode.phases[k].name.clone(),
                phase_index: k,
                start_frame: start,
                key_frame: key,
                action,
                anchor,
                t_action,
                t_next,
                t_star,
            })
        })
        .collect()
}
