//! Bindings of taxpose-core's geometry: Procrustes, sampling, neighbourhoods, keyframes.

use numpy::ndarray::{Array2, Array3, ArrayView2, ArrayView3};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2,
    PyArrayLike3, PyReadonlyArray2, PyReadonlyArray3,
};
use pyo3::prelude::*;
use taxpose_core::{self as core, KeyframeParams, KeyframeVariant};

use crate::arrays::{indices, pose_to_array, rows3, vec1};
use crate::errors::{core_err, guard, value_err};

/// Rigid T (4x4) minimizing sum w_i |T src_i - dst_i|^2; always a proper rotation.
///
/// src, dst: (N, 3); weights: (N,) >= 0 or None (uniform). Raises ValueError on shape mismatch,
/// fewer than 3 usable points, NaN/inf, negative or all-zero weights, or collinear points.
#[pyfunction]
#[pyo3(signature = (src, dst, weights=None))]
pub fn procrustes<'py>(
    py: Python<'py>,
    src: PyArrayLike2<'py, f64, AllowTypeChange>,
    dst: PyArrayLike2<'py, f64, AllowTypeChange>,
    weights: Option<PyArrayLike1<'py, f64, AllowTypeChange>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(|| {
        let (s, d) = (src.as_array(), dst.as_array());
        let s = rows3(&s, "src")?;
        let d = rows3(&d, "dst")?;
        let w_view = weights.as_ref().map(|w| w.as_array());
        let w = w_view.as_ref().map(vec1);
        let pose = core::procrustes(&s, &d, w.as_deref()).map_err(core_err)?;
        Ok(pose_to_array(py, &pose))
    })
}

/// Batched procrustes over (B, N, 3) inputs and optional (B, N) weights -> (B, 4, 4).
///
/// Runs in parallel without the GIL. float32 inputs (all of them float32) are read as they are,
/// anything else as float64; the poses are the same either way (float32 values are exact in
/// float64). Raises ValueError naming the first problem that failed.
#[pyfunction]
#[pyo3(signature = (src, dst, weights=None))]
pub fn procrustes_batch<'py>(
    py: Python<'py>,
    src: Bound<'py, PyAny>,
    dst: Bound<'py, PyAny>,
    weights: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    guard(|| {
        let f32_inputs = (
            src.extract::<PyReadonlyArray3<f32>>(),
            dst.extract::<PyReadonlyArray3<f32>>(),
            weights
                .as_ref()
                .map(|w| w.extract::<PyReadonlyArray2<f32>>())
                .transpose(),
        );
        if let (Ok(s), Ok(d), Ok(w)) = f32_inputs {
            let w = w.as_ref().map(|w| w.as_array());
            return batch_poses(py, s.as_array(), d.as_array(), w);
        }
        // The error pyo3 raises for a bad argument, with the argument named as it would be.
        let arg = |name: &str, e: PyErr| {
            PyErr::from_type(
                e.get_type(py),
                format!("argument '{name}': {}", e.value(py)),
            )
        };
        let s: PyArrayLike3<f64, AllowTypeChange> = src.extract().map_err(|e| arg("src", e))?;
        let d: PyArrayLike3<f64, AllowTypeChange> = dst.extract().map_err(|e| arg("dst", e))?;
        let w: Option<PyArrayLike2<f64, AllowTypeChange>> = weights
            .map(|w| w.extract().map_err(|e| arg("weights", e)))
            .transpose()?;
        batch_poses(
            py,
            s.as_array(),
            d.as_array(),
            w.as_ref().map(|w| w.as_array()),
        )
    })
}

/// [`procrustes_batch`] on arrays of one coordinate type.
fn batch_poses<'py, T: core::Coordinate + numpy::Element>(
    py: Python<'py>,
    s: ArrayView3<'_, T>,
    d: ArrayView3<'_, T>,
    w: Option<ArrayView2<'_, T>>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    if s.shape() != d.shape() || s.shape()[2] != 3 {
        return Err(value_err(format!(
            "src and dst must both have shape (B, N, 3), got {:?} and {:?}",
            s.shape(),
            d.shape()
        )));
    }
    let (b, n) = (s.shape()[0], s.shape()[1]);
    if b == 0 {
        return Ok(Array3::<f64>::zeros((0, 4, 4)).into_pyarray(py));
    }
    if let Some(w) = &w {
        if w.shape() != [b, n] {
            return Err(value_err(format!(
                "weights must have shape ({b}, {n}), got {:?}",
                w.shape()
            )));
        }
    }
    // C-contiguous input (the usual case) is read in place; anything else is copied once.
    let (s, d) = (s.as_standard_layout(), d.as_standard_layout());
    let w = w.as_ref().map(|w| w.as_standard_layout());
    let (fs, fd) = (
        s.as_slice().map(as_points).unwrap_or_default(),
        d.as_slice().map(as_points).unwrap_or_default(),
    );
    let fw = w.as_ref().and_then(|w| w.as_slice());
    let results = py
        .detach(|| core::procrustes_batch_flat(fs, fd, fw, n))
        .map_err(core_err)?;
    let mut out = Array3::<f64>::zeros((b, 4, 4));
    for (i, r) in results.into_iter().enumerate() {
        let m = r
            .map_err(|e| value_err(format!("problem {i}: {e}")))?
            .to_homogeneous();
        for r in 0..4 {
            for c in 0..4 {
                out[(i, r, c)] = m[(r, c)];
            }
        }
    }
    Ok(out.into_pyarray(py))
}

fn as_points<T>(a: &[T]) -> &[[T; 3]] {
    a.as_chunks::<3>().0
}

/// TAX-Pose's two-way weighted SVD (`dualflow2pose`) -> (4, 4).
///
/// action (Na, 3) with flow (Na, 3) and weights (Na,); anchor (Nb, 3) with flow (Nb, 3) and
/// weights (Nb,). Each weight block is normalized to sum to one.
#[pyfunction]
pub fn two_way_procrustes<'py>(
    py: Python<'py>,
    action: PyArrayLike2<'py, f64, AllowTypeChange>,
    action_flow: PyArrayLike2<'py, f64, AllowTypeChange>,
    action_weights: PyArrayLike1<'py, f64, AllowTypeChange>,
    anchor: PyArrayLike2<'py, f64, AllowTypeChange>,
    anchor_flow: PyArrayLike2<'py, f64, AllowTypeChange>,
    anchor_weights: PyArrayLike1<'py, f64, AllowTypeChange>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(|| {
        let (x, f, y, g) = (
            action.as_array(),
            action_flow.as_array(),
            anchor.as_array(),
            anchor_flow.as_array(),
        );
        let (wa, wb) = (action_weights.as_array(), anchor_weights.as_array());
        let pose = core::two_way_procrustes(
            &rows3(&x, "action")?,
            &rows3(&f, "action_flow")?,
            &vec1(&wa),
            &rows3(&y, "anchor")?,
            &rows3(&g, "anchor_flow")?,
            &vec1(&wb),
        )
        .map_err(core_err)?;
        Ok(pose_to_array(py, &pose))
    })
}

/// Farthest point sampling: (n,) int64 indices, random start drawn from `seed`.
///
/// Raises ValueError when n > N (padding belongs to the data pipeline) or on NaN input.
#[pyfunction]
#[pyo3(signature = (points, n, seed=0))]
pub fn farthest_point_sample<'py>(
    py: Python<'py>,
    points: PyArrayLike2<'py, f32, AllowTypeChange>,
    n: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    point_indices(py, &points, |p| core::farthest_point_sample(p, n, seed))
}

/// Voxel-grid down-sampling: int64 indices, one per occupied voxel (the point nearest the
/// voxel's mean), in order of first appearance.
#[pyfunction]
pub fn voxel_downsample<'py>(
    py: Python<'py>,
    points: PyArrayLike2<'py, f32, AllowTypeChange>,
    voxel_size: f32,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    point_indices(py, &points, |p| core::voxel_downsample(p, voxel_size))
}

/// Radius outlier removal: int64 indices of the points with at least `min_neighbors` other
/// points within `radius`.
#[pyfunction]
#[pyo3(signature = (points, radius, min_neighbors=1))]
pub fn remove_outliers<'py>(
    py: Python<'py>,
    points: PyArrayLike2<'py, f32, AllowTypeChange>,
    radius: f32,
    min_neighbors: usize,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    point_indices(py, &points, |p| {
        core::remove_outliers(p, radius, min_neighbors)
    })
}

/// The authors' two-stage down-sampling to exactly `n` int64 indices: FPS to 2n, radius outlier
/// removal (`radius` 0 skips it), FPS to n, and seeded padding (indices of the survivors drawn
/// with replacement) when fewer than n points are left. ValueError on an empty cloud or NaN.
#[pyfunction]
#[pyo3(signature = (points, n, seed=0, radius=0.1, min_neighbors=1))]
pub fn downsample<'py>(
    py: Python<'py>,
    points: PyArrayLike2<'py, f32, AllowTypeChange>,
    n: usize,
    seed: u64,
    radius: f32,
    min_neighbors: usize,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let params = core::DownsampleParams {
        n,
        seed,
        radius,
        min_neighbors,
    };
    point_indices(py, &points, |p| core::downsample(p, &params))
}

/// The sampling bindings' common path: an `(N, 3)` cloud in, `sample` run without the GIL,
/// its indices out as int64.
fn point_indices<'py>(
    py: Python<'py>,
    points: &PyArrayLike2<'py, f32, AllowTypeChange>,
    sample: impl FnOnce(&[[f32; 3]]) -> Result<Vec<usize>, core::CoreError> + Send,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    guard(|| {
        let v = points.as_array();
        let p = rows3(&v, "points")?;
        let idx = py.detach(|| sample(&p)).map_err(core_err)?;
        Ok(indices(py, idx))
    })
}

/// k nearest neighbours of every point (itself first): (N, k) int64.
#[pyfunction]
pub fn knn<'py>(
    py: Python<'py>,
    points: PyArrayLike2<'py, f32, AllowTypeChange>,
    k: usize,
) -> PyResult<Bound<'py, PyArray2<i64>>> {
    guard(|| {
        let v = points.as_array();
        let p = rows3(&v, "points")?;
        let n = p.len();
        let nn = py.detach(|| core::knn(&p, k)).map_err(core_err)?;
        let arr = Array2::from_shape_vec((n, k), nn.into_iter().map(i64::from).collect())
            .map_err(|e| value_err(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    })
}

/// Keyframe indices of a demo: joint_velocities (T, dof), gripper_open (T,).
///
/// variant "rlbench": RLBench keypoint discovery with look-backs clamped at frame 0;
/// "pregrasp": the TAX-Pose authors' variant (the frame before a gripper change).
#[pyfunction]
#[pyo3(signature = (joint_velocities, gripper_open, velocity_threshold=0.1, stopped_buffer=4, variant="rlbench"))]
pub fn detect_keyframes<'py>(
    joint_velocities: PyArrayLike2<'py, f64, AllowTypeChange>,
    gripper_open: PyArrayLike1<'py, bool, AllowTypeChange>,
    velocity_threshold: f64,
    stopped_buffer: i64,
    variant: &str,
) -> PyResult<Vec<usize>> {
    guard(|| {
        let v = joint_velocities.as_array();
        let g = gripper_open.as_array();
        if v.nrows() != g.len() {
            return Err(value_err(format!(
                "joint_velocities has {} rows but gripper_open has {} entries",
                v.nrows(),
                g.len()
            )));
        }
        let params = KeyframeParams {
            velocity_threshold,
            stopped_buffer,
            variant: variant.parse::<KeyframeVariant>().map_err(core_err)?,
        };
        let flat: Vec<f64> = v.iter().copied().collect();
        core::detect_keyframes(&flat, v.ncols().max(1), &vec1(&g), &params).map_err(core_err)
    })
}
