//! Bindings of the recorded episode and its MCAP log (taxpose-core `episode`, `episode_log`);
//! the training samples cut from it are in `samples.rs`.

use std::path::PathBuf;

use numpy::ndarray::{Array1, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyFileNotFoundError, PyIndexError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use taxpose_core::episode_log::{self as log, ObservationFrames, WriteOptions};
use taxpose_core::{self as core, CoreError, Episode, Event, KeyframeParams, KeyframeVariant};

use crate::arrays::pose_to_array;
use crate::dicts::{label_dicts, label_kinds, obs_dict, rows};
use crate::errors::{core_err, guard, value_err};
use crate::phases::phase_dicts;

/// File errors keep their Python type: a missing path is `FileNotFoundError`, other I/O
/// failures `OSError`; everything else (corrupted or foreign files) is `ValueError`.
fn file_err(e: CoreError) -> PyErr {
    match e {
        CoreError::NotFound(p) => PyFileNotFoundError::new_err(format!("no such file: {p}")),
        CoreError::Io(m) => PyOSError::new_err(m),
        other => core_err(other),
    }
}

pub(crate) fn params(
    variant: &str,
    velocity_threshold: f64,
    stopped_buffer: i64,
) -> PyResult<KeyframeParams> {
    Ok(KeyframeParams {
        velocity_threshold,
        stopped_buffer,
        variant: variant.parse::<KeyframeVariant>().map_err(core_err)?,
    })
}

/// A recorded demonstration or rollout (read with `pytax.read_episode`).
#[pyclass(module = "pytax._native", name = "Episode", frozen)]
pub struct PyEpisode {
    pub inner: Episode,
}

#[pymethods]
impl PyEpisode {
    #[getter]
    fn task(&self) -> &str {
        &self.inner.task
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    #[getter]
    fn variation(&self) -> u32 {
        self.inner.variation
    }
    #[getter]
    fn success(&self) -> bool {
        self.inner.success
    }
    #[getter]
    fn sim_version(&self) -> &str {
        &self.inner.sim_version
    }

    /// (T,) float64 simulation times in seconds.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.inner.frames.iter().map(|f| f.time).collect();
        v.into_pyarray(py)
    }
    /// (T, 7) float64.
    #[getter]
    fn joint_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<[f64; 7]> = self
            .inner
            .frames
            .iter()
            .map(|f| f.joint_positions)
            .collect();
        rows(py, &v)
    }
    /// (T, 7) float64.
    #[getter]
    fn joint_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<[f64; 7]> = self
            .inner
            .frames
            .iter()
            .map(|f| f.joint_velocities)
            .collect();
        rows(py, &v)
    }
    /// (T, 2) float64 finger joint positions (m).
    #[getter]
    fn finger_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<[f64; 2]> = self
            .inner
            .frames
            .iter()
            .map(|f| f.finger_positions)
            .collect();
        rows(py, &v)
    }
    /// (T,) bool.
    #[getter]
    fn gripper_open<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self.inner.frames.iter().map(|f| f.gripper_open).collect();
        Array1::from(v).into_pyarray(py)
    }
    /// (T, 4, 4) float64 TCP poses.
    #[getter]
    fn gripper_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let frames = &self.inner.frames;
        let mut out = Array3::<f64>::zeros((frames.len(), 4, 4));
        for (i, f) in frames.iter().enumerate() {
            let m = f.gripper_pose.to_homogeneous();
            for r in 0..4 {
                for c in 0..4 {
                    out[(i, r, c)] = m[(r, c)];
                }
            }
        }
        out.into_pyarray(py)
    }
    /// Poses of the movable bodies at frame i: {name: (4, 4)}.
    fn object_poses<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let f = self.frame(i)?;
        let d = PyDict::new(py);
        for b in &f.object_poses {
            d.set_item(&b.name, pose_to_array(py, &b.pose))?;
        }
        Ok(d)
    }
    /// Commanded actions: dicts {frame, pose (4, 4), gripper_open, ignore_collisions}.
    #[getter]
    fn actions<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .actions
            .iter()
            .map(|a| {
                let d = PyDict::new(py);
                d.set_item("frame", a.frame)?;
                d.set_item("pose", pose_to_array(py, &a.pose))?;
                d.set_item("gripper_open", a.gripper_open)?;
                d.set_item("ignore_collisions", a.ignore_collisions)?;
                Ok(d)
            })
            .collect()
    }
    /// Recorded events: dicts {kind: "keyframe"|"grasp"|"release"|"success", frame[, object]}.
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .events
            .iter()
            .map(|e| {
                let d = PyDict::new(py);
                d.set_item("frame", e.frame())?;
                match e {
                    Event::Keyframe { .. } => d.set_item("kind", "keyframe")?,
                    Event::Success { .. } => d.set_item("kind", "success")?,
                    Event::Grasp { object, .. } => {
                        d.set_item("kind", "grasp")?;
                        d.set_item("object", object)?;
                    }
                    Event::Release { object, .. } => {
                        d.set_item("kind", "release")?;
                        d.set_item("object", object)?;
                    }
                }
                Ok(d)
            })
            .collect()
    }
    /// The keyframes the recorder chose (its keyframe events; the frames it rendered
    /// observations at), else the RLBench rule with default parameters.
    #[getter]
    fn keyframes(&self) -> PyResult<Vec<usize>> {
        guard(|| stored_or_default_keyframes(&self.inner).map_err(core_err))
    }
    /// Keyframes recomputed under a rule and parameters, whatever was recorded.
    #[pyo3(signature = (variant="rlbench", velocity_threshold=0.1, stopped_buffer=4))]
    fn keyframes_with(
        &self,
        variant: &str,
        velocity_threshold: f64,
        stopped_buffer: i64,
    ) -> PyResult<Vec<usize>> {
        guard(|| {
            let p = params(variant, velocity_threshold, stopped_buffer)?;
            self.inner.keyframes(&p).map_err(core_err)
        })
    }
    /// Frames that carry an observation.
    #[getter]
    fn observed_frames(&self) -> Vec<usize> {
        self.inner
            .frames
            .iter()
            .enumerate()
            .filter(|(_, f)| f.observation.is_some())
            .map(|(i, _)| i)
            .collect()
    }
    /// The observation of frame i: `points` (N, 3) float32, `rgb` (N, 3) uint8, `labels` (N,)
    /// int32 and `images` {camera: {"rgb" (H, W, 3), "depth" (H, W), "labels" (H, W),
    /// "intrinsics" (fx, fy, cx, cy), "extrinsics" (4, 4)}}. IndexError when i is out of range,
    /// ValueError when frame i has no observation.
    fn observation<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let f = self.frame(i)?;
            let obs = f.observation.as_ref().ok_or_else(|| {
                value_err(format!(
                    "frame {i} has no observation; observed frames are {:?}",
                    self.observed_frames()
                ))
            })?;
            obs_dict(py, f, obs)
        })
    }
    /// {label id: body name}.
    #[getter]
    fn label_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for l in &self.inner.labels {
            d.set_item(l.id, &l.name)?;
        }
        Ok(d)
    }
    /// The label map: dicts {id, name, kind, graspable}.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        label_dicts(py, &self.inner.labels)
    }
    /// {label id: kind} ("background", "robot_arm", "gripper" or "object").
    #[getter]
    fn label_kinds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        label_kinds(py, &self.inner.labels)
    }
    /// Task phases: dicts {name, action_objects, gripper_open, ignore_collisions, symmetry}.
    #[getter]
    fn phases<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        phase_dicts(py, &self.inner.task, &self.inner.phases)
    }

    /// Writes the episode as MCAP. observations: "all" | "keyframes" | "none"; images: write
    /// camera images too; compression_level: zstd level (1 unless given, 0 for zstd's own
    /// default) or None (uncompressed).
    #[pyo3(signature = (path, observations="all", images=true, compression_level=Some(log::DEFAULT_COMPRESSION_LEVEL)))]
    fn write(
        &self,
        py: Python<'_>,
        path: PathBuf,
        observations: &str,
        images: bool,
        compression_level: Option<u32>,
    ) -> PyResult<()> {
        guard(|| {
            let observations = match observations {
                "all" => ObservationFrames::All,
                "keyframes" => ObservationFrames::Keyframes,
                "none" => ObservationFrames::None,
                other => {
                    return Err(value_err(format!(
                        "observations must be \"all\", \"keyframes\" or \"none\", got {other:?}"
                    )))
                }
            };
            let opts = WriteOptions {
                compression_level,
                observations,
                images,
                ..Default::default()
            };
            let ep = &self.inner;
            py.detach(|| log::write_episode(ep, &path, &opts))
                .map_err(file_err)
        })
    }

    fn __len__(&self) -> usize {
        self.inner.frames.len()
    }

    fn __repr__(&self) -> String {
        let e = &self.inner;
        format!(
            "Episode(task={:?}, seed={}, variation={}, success={}, frames={}, observed={}, actions={}, phases={})",
            e.task,
            e.seed,
            e.variation,
            if e.success { "True" } else { "False" },
            e.frames.len(),
            e.frames.iter().filter(|f| f.observation.is_some()).count(),
            e.actions.len(),
            e.phases.len()
        )
    }
}

/// The recorded keyframes, else the default rule's.
pub(crate) fn stored_or_default_keyframes(ep: &Episode) -> Result<Vec<usize>, CoreError> {
    match ep.recorded_keyframes() {
        Some(kf) => Ok(kf),
        None => ep.keyframes(&KeyframeParams::default()),
    }
}

impl PyEpisode {
    fn frame(&self, i: usize) -> PyResult<&core::Frame> {
        self.inner.frames.get(i).ok_or_else(|| {
            PyIndexError::new_err(format!(
                "frame {i} out of range for an episode of {} frames",
                self.inner.frames.len()
            ))
        })
    }
}

/// Reads an episode MCAP file. FileNotFoundError if missing, ValueError if truncated,
/// corrupted or not a taxsim episode.
#[pyfunction]
pub fn read_episode(py: Python<'_>, path: PathBuf) -> PyResult<PyEpisode> {
    guard(|| {
        let inner = py.detach(|| log::read_episode(&path)).map_err(file_err)?;
        Ok(PyEpisode { inner })
    })
}

/// Summary of an episode file without decoding images: dict with task, seed, variation,
/// success, sim_version, frames, keyframes, channels [(topic, schema, count)], bytes,
/// start_time, end_time (s).
#[pyfunction]
pub fn episode_summary<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let s = py.detach(|| log::summarize(&path)).map_err(file_err)?;
        let d = PyDict::new(py);
        d.set_item("task", s.task)?;
        d.set_item("seed", s.seed)?;
        d.set_item("variation", s.variation)?;
        d.set_item("success", s.success)?;
        d.set_item("sim_version", s.sim_version)?;
        d.set_item("frames", s.frames)?;
        d.set_item("keyframes", s.keyframes)?;
        d.set_item("channels", s.channels)?;
        d.set_item("bytes", s.bytes)?;
        d.set_item("start_time", s.start_time_ns as f64 * 1e-9)?;
        d.set_item("end_time", s.end_time_ns as f64 * 1e-9)?;
        Ok(d)
    })
}

/// Test fixture: a small deterministic synthetic episode (12 frames, 2 phases, labelled clouds
/// and a 4x3 image at frame 0 and the keyframes). Not a simulation.
#[pyfunction]
#[pyo3(name = "_synthetic_episode", signature = (seed=0))]
pub fn synthetic_episode(seed: u64) -> PyEpisode {
    PyEpisode {
        inner: log::synthetic_episode(seed),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_keyframes_win_over_the_rule() {
        let mut ep = log::synthetic_episode(0);
        let rule = ep.keyframes(&KeyframeParams::default()).unwrap();
        ep.events.retain(|e| !matches!(e, Event::Keyframe { .. }));
        assert_eq!(stored_or_default_keyframes(&ep).unwrap(), rule);
        ep.events.push(Event::Keyframe { frame: 5 });
        ep.events.push(Event::Keyframe { frame: 2 });
        assert_eq!(stored_or_default_keyframes(&ep).unwrap(), vec![2, 5]);
    }
}
