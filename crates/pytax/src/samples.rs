//! Bindings of the training samples cut from episodes and observations (taxpose-core
//! `dataset`): the per-phase keyframe samples and the action/anchor split of labelled points.

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use taxpose_core::{self as core, ActionPlacement, KeyframeVariant, SampleOptions};

use crate::arrays::{indices, pose_to_array, vec1};
use crate::dicts::{cloud_into, labels_from_dicts};
use crate::episode::{params, stored_or_default_keyframes, PyEpisode};
use crate::errors::{core_err, guard};
use crate::phases::resolved_symmetries;

/// One training sample per phase (taxpose-core `dataset::keyframe_samples_with`) at the
/// episode's recorded keyframes; `recompute=True` recomputes them under `variant` ("rlbench" or
/// "pregrasp", default parameters), as does a variant other than "rlbench". teleport: move the
/// action cloud by T* to the keyframe pose (the authors' `teleport_initial_to_final`);
/// gripper_only: the action cloud is the gripper alone.
#[pyfunction]
#[pyo3(signature = (episode, variant="rlbench", teleport=false, gripper_only=false, recompute=false))]
pub fn keyframe_samples<'py>(
    py: Python<'py>,
    episode: PyRef<'py, PyEpisode>,
    variant: &str,
    teleport: bool,
    gripper_only: bool,
    recompute: bool,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    guard(|| {
        let ep = &episode.inner;
        let p = params(variant, 0.1, 4)?;
        let recompute = recompute || p.variant != KeyframeVariant::Rlbench;
        let options = SampleOptions {
            placement: if teleport {
                ActionPlacement::Teleport
            } else {
                ActionPlacement::Observed
            },
            gripper_only,
        };
        let samples = py
            .detach(|| {
                let kf = if recompute {
                    ep.keyframes(&p)?
                } else {
                    stored_or_default_keyframes(ep)?
                };
                core::keyframe_samples_with(ep, &kf, &options)
            })
            .map_err(core_err)?;
        let symmetries = resolved_symmetries(&ep.task, &ep.phases);
        samples
            .iter()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("phase", &s.phase)?;
                d.set_item("phase_index", s.phase_index)?;
                let symmetry = symmetries.get(s.phase_index).copied().unwrap_or_default();
                d.set_item("symmetry", symmetry.code())?;
                d.set_item("start_frame", s.start_frame)?;
                d.set_item("key_frame", s.key_frame)?;
                cloud_into(&d, "action_", &s.action)?;
                cloud_into(&d, "anchor_", &s.anchor)?;
                d.set_item("T_action", pose_to_array(py, &s.t_action))?;
                d.set_item("T_next", pose_to_array(py, &s.t_next))?;
                d.set_item("T_star", pose_to_array(py, &s.t_star))?;
                Ok(d)
            })
            .collect()
    })
}

/// Indices of the action and the anchor points of phase `phase_index` among the per-point
/// `labels` (taxpose-core `SplitLabels`, the rule `keyframe_samples` cuts with). `label_map` is
/// `Episode.labels` or `Env.labels`; `action_objects` the phase's (`phases[k]["action_objects"]`).
/// ValueError when a side is empty or an action object is not in the label map.
#[pyfunction]
#[pyo3(signature = (labels, label_map, phase_index, action_objects, gripper_only=false))]
pub fn split_action_anchor<'py>(
    py: Python<'py>,
    labels: PyArrayLike1<'py, i32, AllowTypeChange>,
    label_map: Vec<Bound<'py, PyDict>>,
    phase_index: usize,
    action_objects: Vec<String>,
    gripper_only: bool,
) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>)> {
    guard(|| {
        let map = labels_from_dicts(&label_map)?;
        let split = core::SplitLabels::of_phase(&map, phase_index, &action_objects, gripper_only)
            .map_err(core_err)?;
        let l = labels.as_array();
        let (action, anchor) = split
            .indices(&vec1(&l), &phase_index.to_string())
            .map_err(core_err)?;
        Ok((indices(py, action), indices(py, anchor)))
    })
}
