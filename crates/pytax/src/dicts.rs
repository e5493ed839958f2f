//! Rust values as the Python dicts of API.md: observations, clouds, images and label maps.
//! Episode and Env bindings both build them here.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use taxpose_core::{CameraImage, Frame, LabelInfo, LabelKind, Observation, PointCloud};

use crate::arrays::pose_to_array;
use crate::errors::value_err;

pub(crate) fn rows<'py, T: numpy::Element + Copy, const N: usize>(
    py: Python<'py>,
    v: &[[T; N]],
) -> PyResult<Bound<'py, PyArray2<T>>> {
    Array2::from_shape_vec((v.len(), N), v.as_flattened().to_vec())
        .map(|a| a.into_pyarray(py))
        .map_err(|e| value_err(e.to_string()))
}

pub(crate) fn cloud_into<'py>(
    d: &Bound<'py, PyDict>,
    prefix: &str,
    c: &PointCloud,
) -> PyResult<()> {
    let py = d.py();
    d.set_item(format!("{prefix}points"), rows(py, &c.xyz)?)?;
    d.set_item(format!("{prefix}rgb"), rows(py, &c.rgb)?)?;
    d.set_item(format!("{prefix}labels"), c.labels.clone().into_pyarray(py))?;
    Ok(())
}

pub(crate) fn image_dict<'py>(py: Python<'py>, img: &CameraImage) -> PyResult<Bound<'py, PyDict>> {
    let (h, w) = (img.height as usize, img.width as usize);
    let d = PyDict::new(py);
    let shape_err = |e: numpy::ndarray::ShapeError| value_err(e.to_string());
    if !img.rgb.is_empty() {
        let a = Array3::from_shape_vec((h, w, 3), img.rgb.clone()).map_err(shape_err)?;
        d.set_item("rgb", a.into_pyarray(py))?;
    }
    if !img.depth.is_empty() {
        let a = Array2::from_shape_vec((h, w), img.depth.clone()).map_err(shape_err)?;
        d.set_item("depth", a.into_pyarray(py))?;
    }
    if !img.labels.is_empty() {
        let a = Array2::from_shape_vec((h, w), img.labels.clone()).map_err(shape_err)?;
        d.set_item("labels", a.into_pyarray(py))?;
    }
    d.set_item("intrinsics", img.intrinsics.to_vec().into_pyarray(py))?;
    d.set_item("extrinsics", pose_to_array(py, &img.extrinsics))?;
    Ok(d)
}

/// The observation dict of API.md from a frame and its rendering (`images` is empty when the
/// images were not rendered or recorded).
pub(crate) fn obs_dict<'py>(
    py: Python<'py>,
    f: &Frame,
    obs: &Observation,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    cloud_into(&d, "", &obs.cloud)?;
    d.set_item("gripper_pose", pose_to_array(py, &f.gripper_pose))?;
    d.set_item(
        "joint_positions",
        f.joint_positions.to_vec().into_pyarray(py),
    )?;
    d.set_item(
        "joint_velocities",
        f.joint_velocities.to_vec().into_pyarray(py),
    )?;
    // What the fingers closed on: about 0 when a grasp closed on nothing.
    d.set_item(
        "finger_positions",
        f.finger_positions.to_vec().into_pyarray(py),
    )?;
    d.set_item("gripper_open", f.gripper_open)?;
    let images = PyDict::new(py);
    for img in &obs.images {
        images.set_item(&img.camera, image_dict(py, img)?)?;
    }
    d.set_item("images", images)?;
    Ok(d)
}

const KINDS: [LabelKind; 4] = [
    LabelKind::Background,
    LabelKind::RobotArm,
    LabelKind::Gripper,
    LabelKind::Object,
];

/// A kind's name as Python sees it.
pub(crate) fn kind_name(kind: LabelKind) -> &'static str {
    match kind {
        LabelKind::Background => "background",
        LabelKind::RobotArm => "robot_arm",
        LabelKind::Gripper => "gripper",
        LabelKind::Object => "object",
    }
}

fn parse_kind(name: &str) -> PyResult<LabelKind> {
    KINDS
        .into_iter()
        .find(|&k| kind_name(k) == name)
        .ok_or_else(|| {
            let known: Vec<&str> = KINDS.into_iter().map(kind_name).collect();
            value_err(format!("unknown label kind {name:?}; kinds are {known:?}"))
        })
}

/// Dicts {id, name, kind, graspable}, one per label.
pub(crate) fn label_dicts<'py>(
    py: Python<'py>,
    labels: &[LabelInfo],
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    labels
        .iter()
        .map(|l| {
            let d = PyDict::new(py);
            d.set_item("id", l.id)?;
            d.set_item("name", &l.name)?;
            d.set_item("kind", kind_name(l.kind))?;
            d.set_item("graspable", l.graspable)?;
            Ok(d)
        })
        .collect()
}

/// {id: kind name}.
pub(crate) fn label_kinds<'py>(
    py: Python<'py>,
    labels: &[LabelInfo],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for l in labels {
        d.set_item(l.id, kind_name(l.kind))?;
    }
    Ok(d)
}

/// A label map back from `label_dicts`' format (`graspable` may be left out).
pub(crate) fn labels_from_dicts(dicts: &[Bound<'_, PyDict>]) -> PyResult<Vec<LabelInfo>> {
    dicts
        .iter()
        .map(|d| {
            let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
                d.get_item(k)?.ok_or_else(|| {
                    PyValueError::new_err(format!("a label map entry needs {k:?}, got {d}"))
                })
            };
            let graspable = match d.get_item("graspable")? {
                Some(v) => v.is_truthy()?,
                None => false,
            };
            Ok(LabelInfo {
                id: get("id")?.extract()?,
                name: get("name")?.extract()?,
                kind: parse_kind(&get("kind")?.extract::<String>()?)?,
                graspable,
            })
        })
        .collect()
}
