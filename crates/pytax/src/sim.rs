//! Bindings of taxsim: the task list, the Gymnasium-style `Env`, experts and demo generation.

use std::path::PathBuf;

use numpy::{AllowTypeChange, PyArrayLike2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use taxpose_core::episode_log::WriteOptions;
use taxsim::demos::{generate_demos as gen_demos, DemoRequest};
use taxsim::task::Waypoint;
use taxsim::{SimError, StepInfo};

use crate::arrays::{pose_from_array, pose_to_array};
use crate::dicts::{label_dicts, label_kinds, obs_dict};
use crate::episode::PyEpisode;
use crate::errors::{guard, planning_error_type, planning_kind, sim_err};
use crate::phases::phase_dicts;

fn config(
    image_size: u32,
    cameras: Option<Vec<String>>,
    action_repeats: Option<usize>,
) -> PyResult<taxsim::EnvConfig> {
    planner_config(image_size, cameras, action_repeats, None, None)
}

/// `perturbation_tries` and `z_offset` override the planner's goal-perturbation retries and its
/// post-grasp z-offset waypoint (0 disables either).
fn planner_config(
    image_size: u32,
    cameras: Option<Vec<String>>,
    action_repeats: Option<usize>,
    perturbation_tries: Option<usize>,
    z_offset: Option<f64>,
) -> PyResult<taxsim::EnvConfig> {
    if !(16..=1024).contains(&image_size) {
        return Err(PyValueError::new_err(format!(
            "image_size must be in 16..=1024, got {image_size}"
        )));
    }
    let mut c = taxsim::EnvConfig {
        image_size,
        ..Default::default()
    };
    if let Some(cams) = cameras {
        c.cameras = cams;
    }
    if let Some(r) = action_repeats {
        c.action_repeats = r;
    }
    if let Some(n) = perturbation_tries {
        c.plan.max_perturbation_tries = n;
    }
    if let Some(z) = z_offset {
        if !z.is_finite() || z < 0.0 {
            return Err(PyValueError::new_err(format!(
                "planner_z_offset must be >= 0, got {z}"
            )));
        }
        c.plan.post_grasp_z_offset = (z > 0.0).then_some(z);
    }
    Ok(c)
}

fn info_dict<'py>(py: Python<'py>, i: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("success", i.success)?;
    d.set_item("failure", i.failure.map(|f| f.to_string()))?;
    d.set_item("failure_kind", i.failure.map(planning_kind))?;
    // The failure's exception class, for `issubclass` checks (nothing is raised).
    d.set_item("error", i.failure.map(|f| planning_error_type(py, f)))?;
    d.set_item("executions", i.executions)?;
    d.set_item("perturbation_tries", i.perturbation_tries)?;
    d.set_item("z_offset_waypoint", i.z_offset_waypoint)?;
    d.set_item("final_error_m", i.final_error.0)?;
    d.set_item("final_error_rad", i.final_error.1)?;
    d.set_item("stall_rad", i.stall)?;
    d.set_item("stalled", i.stalled)?;
    d.set_item("grasped", i.grasped.clone())?;
    d.set_item("released", i.released.clone())?;
    d.set_item("frames", (i.frames.start, i.frames.end))?;
    Ok(d)
}

/// The cameras an `Env` renders when not told otherwise, in fusion order.
pub fn default_cameras() -> Vec<String> {
    taxsim::EnvConfig::default().cameras
}

/// Names of the tasks.
#[pyfunction]
pub fn tasks() -> Vec<&'static str> {
    taxsim::tasks::names()
}

/// A task environment with the Gymnasium calling convention.
///
/// `reset(seed=None) -> (obs, info)`; `step(action) -> (obs, reward, terminated, truncated,
/// info)` where `action = {"pose": (4, 4), "gripper_open": bool, "ignore_collisions": bool}`.
/// A step plans a collision-free motion (or a straight line when collisions are ignored),
/// tracks it with the joint motors, then sets the gripper. reward is 1.0 on success, which also
/// terminates the episode.
#[pyclass(module = "pytax._native", name = "Env")]
pub struct PyEnv {
    env: taxsim::Env,
    images: bool,
    next_seed: u64,
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (
        task,
        image_size=128,
        cameras=None,
        images=false,
        action_repeats=None,
        planner_perturbation_tries=None,
        planner_z_offset=None
    ))]
    fn new(
        task: &str,
        image_size: u32,
        cameras: Option<Vec<String>>,
        images: bool,
        action_repeats: Option<usize>,
        planner_perturbation_tries: Option<usize>,
        planner_z_offset: Option<f64>,
    ) -> PyResult<Self> {
        guard(|| {
            let cfg = planner_config(
                image_size,
                cameras,
                action_repeats,
                planner_perturbation_tries,
                planner_z_offset,
            )?;
            let env = taxsim::Env::new(task, cfg).map_err(sim_err)?;
            Ok(Self {
                env,
                images,
                next_seed: 0,
            })
        })
    }

    /// Builds the scene of `seed` (default: the previous seed + 1, starting at 0).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let seed = seed.unwrap_or(self.next_seed);
        self.next_seed = seed.wrapping_add(1);
        let images = self.images;
        let env = &mut self.env;
        let (frame, obs) = py
            .detach(|| {
                env.reset(seed)?;
                env.observe(images)
            })
            .map_err(sim_err)?;
        let info = PyDict::new(py);
        info.set_item("seed", seed)?;
        info.set_item("success", false)?;
        Ok((obs_dict(py, &frame, &obs)?, info))
    }

    /// Executes one action. Planning failures do not raise: the arm stays put and
    /// `info["failure"]` says why.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyDict>,
    ) -> PyResult<(Bound<'py, PyDict>, f64, bool, bool, Bound<'py, PyDict>)> {
        let pose = action
            .get_item("pose")?
            .ok_or_else(|| PyValueError::new_err("action needs a 'pose' (4, 4)"))?;
        let pose: PyArrayLike2<'py, f64, AllowTypeChange> = pose.extract()?;
        let pose = pose_from_array(&pose.as_array(), "action['pose']")?;
        let flag = |k: &str, default: bool| -> PyResult<bool> {
            Ok(match action.get_item(k)? {
                Some(v) => v.is_truthy()?,
                None => default,
            })
        };
        let w = Waypoint {
            pose,
            gripper_open: flag("gripper_open", true)?,
            ignore_collisions: flag("ignore_collisions", false)?,
        };
        let images = self.images;
        let env = &mut self.env;
        let (info, frame, obs) = py
            .detach(|| {
                let info = env.step(&w)?;
                let (f, o) = env.observe(images)?;
                Ok::<_, SimError>((info, f, o))
            })
            .map_err(sim_err)?;
        let reward = if info.success { 1.0 } else { 0.0 };
        Ok((
            obs_dict(py, &frame, &obs)?,
            reward,
            info.success,
            false,
            info_dict(py, &info)?,
        ))
    }

    /// The episode recorded since the last reset, with observations at frame 0, the keyframes
    /// and the last frame (and camera images when `images`).
    #[pyo3(signature = (images=true))]
    fn episode(&self, py: Python<'_>, images: bool) -> PyResult<PyEpisode> {
        let env = &self.env;
        let inner = py.detach(|| env.episode(images, &[])).map_err(sim_err)?;
        Ok(PyEpisode { inner })
    }

    /// {label: body name} of the current scene.
    #[getter]
    fn label_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let sim = self.env.sim().map_err(sim_err)?;
        for l in &sim.labels.infos {
            d.set_item(l.id, &l.name)?;
        }
        Ok(d)
    }

    /// {label: kind} of the current scene ("background", "robot_arm", "gripper", "object").
    #[getter]
    fn label_kinds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        label_kinds(py, &self.env.sim().map_err(sim_err)?.labels.infos)
    }

    /// The label map of the current scene: dicts {id, name, kind, graspable}, as
    /// `Episode.labels` (what `split_action_anchor` takes).
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        label_dicts(py, &self.env.sim().map_err(sim_err)?.labels.infos)
    }

    /// The task's phases: name, action_objects, gripper_open (after), ignore_collisions,
    /// symmetry (the goal's about the TCP z axis: 1 none, n >= 2 n-fold, -1 continuous).
    #[getter]
    fn phases<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        phase_dicts(py, self.env.task().name(), &self.env.phases())
    }

    #[getter]
    fn task(&self) -> &'static str {
        self.env.task().name()
    }

    #[getter]
    fn camera_names(&self) -> Vec<String> {
        self.env.cameras().iter().map(|c| c.name.clone()).collect()
    }

    #[getter]
    fn image_size(&self) -> u32 {
        self.env.config().image_size
    }

    /// The expert's waypoints for the current scene, as action dicts.
    fn expert_actions<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let sim = self.env.sim().map_err(sim_err)?;
        let ws = self.env.task().expert(sim).map_err(sim_err)?;
        ws.iter()
            .map(|w| {
                let d = PyDict::new(py);
                d.set_item("pose", pose_to_array(py, &w.pose))?;
                d.set_item("gripper_open", w.gripper_open)?;
                d.set_item("ignore_collisions", w.ignore_collisions)?;
                Ok(d)
            })
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Env(task={:?}, image_size={})",
            self.env.task().name(),
            self.env.config().image_size
        )
    }
}

/// One expert demonstration in memory (check `.success`); `cameras` as in `Env`.
#[pyfunction]
#[pyo3(signature = (task, seed, image_size=128, cameras=None))]
pub fn run_expert(
    py: Python<'_>,
    task: &str,
    seed: u64,
    image_size: u32,
    cameras: Option<Vec<String>>,
) -> PyResult<PyEpisode> {
    let cfg = config(image_size, cameras, None)?;
    let inner = py
        .detach(|| {
            let mut env = taxsim::Env::new(task, cfg)?;
            taxsim::run_expert(&mut env, seed)
        })
        .map_err(sim_err)?;
    Ok(PyEpisode { inner })
}

/// Writes `episodes` successful expert demos of `task` to `out_dir` (seeds from `seed` on; a
/// failed seed is skipped and the next one used) and returns their paths. `progress`, when given,
/// is called with the number of demos written so far after each one (from a worker thread).
/// `cameras` as in `Env`.
#[pyfunction]
#[pyo3(signature = (task, episodes, seed, out_dir, image_size=128, jobs=0, images=true, progress=None, cameras=None))]
#[allow(clippy::too_many_arguments)]
pub fn generate_demos(
    py: Python<'_>,
    task: &str,
    episodes: usize,
    seed: u64,
    out_dir: PathBuf,
    image_size: u32,
    jobs: usize,
    images: bool,
    progress: Option<Py<PyAny>>,
    cameras: Option<Vec<String>>,
) -> PyResult<Vec<String>> {
    let req = DemoRequest {
        task: task.to_owned(),
        episodes,
        seed,
        out_dir,
        config: config(image_size, cameras, None)?,
        write: WriteOptions {
            images,
            ..WriteOptions::default()
        },
        shard: (0, 1),
        jobs,
    };
    let report_progress = |n: usize| {
        if let Some(cb) = &progress {
            // A failing callback must not stop the demos: its error is printed, like Python does
            // for exceptions raised in callbacks it cannot propagate.
            Python::attach(|py| {
                if let Err(e) = cb.call1(py, (n,)) {
                    e.print(py);
                }
            });
        }
    };
    let report = py
        .detach(|| gen_demos(&req, &report_progress))
        .map_err(sim_err)?;
    Ok(report
        .written
        .iter()
        .map(|p| p.display().to_string())
        .collect())
}
