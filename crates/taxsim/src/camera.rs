//! Pinhole cameras and what they see: camera specs and mounts, the [`SceneSnapshot`] that
//! [`crate::render`] turns into depth, labels and RGB, and back-projection to a fused
//! world-frame point cloud.
//!
//! A snapshot holds shapes, poses and labels copied out of the physics world, so any recorded
//! frame can be rendered after the fact.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::{Pose, SharedShape};
use rayon::prelude::*;
use taxpose_core::{CameraImage, PointCloud};

use crate::convert::to_pose;
use crate::scene::WORKSPACE_CENTER;

/// Where a camera is mounted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mount {
    /// Camera-to-world pose (x right, y down, z forward).
    World(Isometry3<f64>),
    /// Camera pose in the `panda_hand` frame.
    Hand(Isometry3<f64>),
}

/// A pinhole camera.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSpec {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Vertical field of view (rad).
    pub fov_y: f64,
    pub mount: Mount,
    /// Rays stop here (m); beyond is "nothing".
    pub far: f64,
}

impl CameraSpec {
    /// fx, fy, cx, cy in pixels.
    pub fn intrinsics(&self) -> [f64; 4] {
        let f = self.height as f64 / 2.0 / (self.fov_y / 2.0).tan();
        [f, f, self.width as f64 / 2.0, self.height as f64 / 2.0]
    }

    /// Camera-to-world pose given the current hand pose.
    pub fn pose(&self, hand: &Isometry3<f64>) -> Isometry3<f64> {
        match self.mount {
            Mount::World(p) => p,
            Mount::Hand(p) => hand * p,
        }
    }
}

/// Camera-to-world pose looking from `eye` at `target`, image "up" towards `up`.
pub fn look_at(eye: [f64; 3], target: [f64; 3], up: [f64; 3]) -> Isometry3<f64> {
    let eye = Vector3::from(eye);
    let f = (Vector3::from(target) - eye).normalize();
    let r = f.cross(&Vector3::from(up)).normalize();
    let d = f.cross(&r);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[r, d, f]));
    Isometry3::from_parts(
        Translation3::from(eye),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

/// Names of the cameras of [`default_cameras`], in its order.
pub const CAMERA_NAMES: [&str; 5] = [
    "front",
    "left_shoulder",
    "right_shoulder",
    "overhead",
    "wrist",
];

/// The five RLBench cameras ([`CAMERA_NAMES`]): front, two over-the-shoulder, overhead (40 degree
/// FOV) and wrist (60 degrees). RLBench's scene camera poses are not published; these frame the workspace
/// (centre (0.25, 0, 0.752)) from the same sides.
pub fn default_cameras(size: u32) -> Vec<CameraSpec> {
    let [front, left_shoulder, right_shoulder, overhead, wrist_name] = CAMERA_NAMES;
    let c = WORKSPACE_CENTER;
    let look = [c[0], c[1], c[2] + 0.1];
    let stat = |name: &str, pose: Isometry3<f64>| CameraSpec {
        name: name.into(),
        width: size,
        height: size,
        fov_y: 40f64.to_radians(),
        mount: Mount::World(pose),
        far: 4.0,
    };
    // Wrist: 5 cm off the hand axis along +x, 1.8 cm past the flange, tilted ~5 degrees towards
    // the fingers (RLBench's decoded mount).
    let fwd = Vector3::new(-0.087, 0.0, 0.996).normalize();
    let right = (Vector3::y() - fwd * fwd.dot(&Vector3::y())).normalize();
    let down = fwd.cross(&right);
    let wrist_rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, fwd]));
    let wrist = Isometry3::from_parts(
        Translation3::new(0.05, 0.0, 0.018),
        UnitQuaternion::from_rotation_matrix(&wrist_rot),
    );
    vec![
        stat(front, look_at([1.45, 0.0, 1.55], look, [0.0, 0.0, 1.0])),
        stat(
            left_shoulder,
            look_at([-0.25, 0.75, 1.65], look, [0.0, 0.0, 1.0]),
        ),
        stat(
            right_shoulder,
            look_at([-0.25, -0.75, 1.65], look, [0.0, 0.0, 1.0]),
        ),
        stat(
            overhead,
            look_at([0.3, 0.0, 2.2], [c[0], c[1], c[2]], [1.0, 0.0, 0.0]),
        ),
        CameraSpec {
            name: wrist_name.into(),
            width: size,
            height: size,
            fov_y: 60f64.to_radians(),
            mount: Mount::Hand(wrist),
            far: 4.0,
        },
    ]
}

/// One renderable shape.
#[derive(Clone)]
pub struct RenderItem {
    pub shape: SharedShape,
    pub pose: Pose,
    pub label: i32,
}

/// Everything a camera can see at one instant.
#[derive(Clone, Default)]
pub struct SceneSnapshot {
    pub items: Vec<RenderItem>,
    /// Pose of `panda_hand`, for hand-mounted cameras.
    pub hand: Isometry3<f64>,
}

/// World-frame points of every pixel that hit something, with colour and label.
pub fn backproject(image: &CameraImage) -> PointCloud {
    let [fx, fy, cx, cy] = image.intrinsics;
    let w = image.width as usize;
    let hit = |i: usize| image.labels[i] >= 0 && image.depth[i] > 0.0;
    let n = (0..image.labels.len()).filter(|&i| hit(i)).count();
    let mut cloud = PointCloud {
        xyz: Vec::with_capacity(n),
        rgb: Vec::with_capacity(n),
        labels: Vec::with_capacity(n),
    };
    if w == 0 {
        return cloud;
    }
    // A pixel's point is t + depth * R (x, y, 1): R's columns scaled once per column and row.
    let rot = image.extrinsics.rotation.to_rotation_matrix().into_inner();
    let t = image.extrinsics.translation.vector;
    let xs: Vec<Vector3<f64>> = (0..w)
        .map(|u| rot.column(0) * ((u as f64 + 0.5 - cx) / fx))
        .collect();
    for (v, row) in image.labels.chunks(w).enumerate() {
        let r = rot.column(1) * ((v as f64 + 0.5 - cy) / fy) + rot.column(2);
        for (u, &l) in row.iter().enumerate() {
            let i = v * w + u;
            if !hit(i) {
                continue;
            }
            let p = t + (xs[u] + r) * image.depth[i] as f64;
            cloud.xyz.push([p.x as f32, p.y as f32, p.z as f32]);
            cloud
                .rgb
                .push([image.rgb[i * 3], image.rgb[i * 3 + 1], image.rgb[i * 3 + 2]]);
            cloud.labels.push(l);
        }
    }
    cloud
}

/// The fused cloud of several images.
pub fn fuse(images: &[CameraImage]) -> PointCloud {
    let clouds: Vec<PointCloud> = images.par_iter().map(backproject).collect();
    PointCloud::concat(&clouds.iter().collect::<Vec<_>>())
}

/// Pose helper for tests and tasks: a renderable item from a nalgebra pose.
pub fn item(shape: SharedShape, pose: &Isometry3<f64>, label: i32) -> RenderItem {
    RenderItem {
        shape,
        pose: to_pose(pose),
        label,
    }
}
