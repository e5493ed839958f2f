//! numpy <-> Rust conversions shared by the bindings.

use std::borrow::Cow;

use nalgebra::Matrix4;
use numpy::ndarray::{Array2, ArrayView1, ArrayView2};
use numpy::{Element, IntoPyArray, PyArray2};
use pyo3::prelude::*;
use taxpose_core::se3::{self, Pose};

use crate::errors::{core_err, value_err};

/// `(N, 3)` rows as `[T; 3]`, borrowed when the array is C-contiguous.
pub fn rows3<'a, T: Element + Copy>(
    a: &'a ArrayView2<'_, T>,
    what: &str,
) -> PyResult<Cow<'a, [[T; 3]]>> {
    if a.ncols() != 3 {
        return Err(value_err(format!(
            "{what} must have shape (N, 3), got {:?}",
            a.shape()
        )));
    }
    if let Some(s) = a.as_slice() {
        let (rows, rest) = s.as_chunks::<3>();
        debug_assert!(rest.is_empty());
        return Ok(Cow::Borrowed(rows));
    }
    Ok(Cow::Owned(
        a.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect(),
    ))
}

/// A 1-D array as a slice, borrowed when contiguous.
pub fn vec1<'a, T: Element + Copy>(a: &'a ArrayView1<'_, T>) -> Cow<'a, [T]> {
    match a.as_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(a.iter().copied().collect()),
    }
}

/// A `(4, 4)` array as a validated pose.
pub fn pose_from_array(a: &ArrayView2<'_, f64>, what: &str) -> PyResult<Pose> {
    if a.shape() != [4, 4] {
        return Err(value_err(format!(
            "{what} must have shape (4, 4), got {:?}",
            a.shape()
        )));
    }
    let m = Matrix4::from_fn(|r, c| a[(r, c)]);
    se3::from_matrix(&m).map_err(core_err)
}

/// A pose as a new `(4, 4)` float64 array.
pub fn pose_to_array<'py>(py: Python<'py>, pose: &Pose) -> Bound<'py, PyArray2<f64>> {
    let m = pose.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(r, c)| m[(r, c)]).into_pyarray(py)
}

/// Indices as an int64 array (moved, not copied).
pub fn indices<'py>(py: Python<'py>, idx: Vec<usize>) -> Bound<'py, numpy::PyArray1<i64>> {
    idx.into_iter()
        .map(|i| i as i64)
        .collect::<Vec<_>>()
        .into_pyarray(py)
}
