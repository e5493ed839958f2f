//! Bindings of the planner's Panda model: limits, forward and inverse kinematics.

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use planner::ik::IkOptions;
use planner::robot::{JointVector, Panda, FRAME_NAMES};
use pyo3::prelude::*;

use crate::arrays::{pose_from_array, pose_to_array};
use crate::errors::{guard, value_err};

fn joints(q: &PyArrayLike1<'_, f64, AllowTypeChange>, what: &str) -> PyResult<JointVector> {
    let v = q.as_array();
    if v.len() != 7 {
        return Err(value_err(format!(
            "{what} must have 7 joint values, got {}",
            v.len()
        )));
    }
    let out: JointVector = std::array::from_fn(|i| v[i]);
    if out.iter().any(|x| !x.is_finite()) {
        return Err(value_err(format!("{what} has non-finite values")));
    }
    Ok(out)
}

/// The Franka Panda of the planner's URDF (base at the origin): joint limits, FK of the TCP and
/// of every link, and damped-least-squares IK with seeded restarts.
#[pyclass(module = "pytax._native", name = "Panda", frozen)]
pub struct PyPanda {
    inner: Panda,
}

#[pymethods]
impl PyPanda {
    #[new]
    fn new() -> Self {
        Self {
            inner: Panda::new(),
        }
    }

    /// (7, 2) lower and upper joint limits in radians.
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let l = self.inner.joint_limits();
        Array2::from_shape_fn((7, 2), |(i, j)| if j == 0 { l[i].0 } else { l[i].1 })
            .into_pyarray(py)
    }

    /// The home configuration (RLBench's).
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.home().to_vec().into_pyarray(py)
    }

    /// Link names accepted by `fk_link`.
    #[getter]
    fn link_names(&self) -> Vec<&'static str> {
        FRAME_NAMES.to_vec()
    }

    /// (4, 4) TCP pose for 7 joint values.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| Ok(pose_to_array(py, &self.inner.fk_tcp(&joints(&q, "q")?))))
    }

    /// (4, 4) pose of a URDF link (`panda_link0`..`panda_link8`, `panda_hand`, fingers,
    /// `panda_hand_tcp`) with the fingers open.
    fn fk_link<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let i = FRAME_NAMES.iter().position(|n| *n == name).ok_or_else(|| {
                value_err(format!("unknown link {name:?}; links are {FRAME_NAMES:?}"))
            })?;
            let all = self
                .inner
                .fk_all(&joints(&q, "q")?, planner::robot::FINGER_OPEN);
            Ok(pose_to_array(py, &all[i]))
        })
    }

    /// Joint values reaching the (4, 4) TCP `target` within 0.1 mm / 1 mrad, nearest to
    /// `q_seed` (default: home), or None when unreachable. Restarts are seeded by `seed`.
    #[pyo3(signature = (target, q_seed=None, seed=0))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target: PyArrayLike2<'py, f64, AllowTypeChange>,
        q_seed: Option<PyArrayLike1<'py, f64, AllowTypeChange>>,
        seed: u64,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        guard(|| {
            let t = pose_from_array(&target.as_array(), "target")?;
            let s = q_seed.as_ref().map(|q| joints(q, "q_seed")).transpose()?;
            let r = py.detach(|| self.inner.ik(&t, s.as_ref(), seed, &IkOptions::default()));
            match r {
                Ok(q) => Ok(Some(q.to_vec().into_pyarray(py))),
                Err(planner::PlannerError::InvalidInput(m)) => Err(value_err(m)),
                Err(_) => Ok(None),
            }
        })
    }

    fn __repr__(&self) -> String {
        "Panda(7 joints, TCP 0.1034 m past the hand)".into()
    }
}
