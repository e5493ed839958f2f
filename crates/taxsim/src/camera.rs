//! Pinhole cameras rendered by ray casting: depth in metres, per-pixel segmentation labels and
//! Lambert-shaded RGB from each body's colour, plus back-projection to a fused world-frame
//! point cloud.
//!
//! Rendering works on a [`SceneSnapshot`] (shapes, poses and labels copied out of the physics
//! world), so any recorded frame can be rendered after the fact; a parry BVH over the snapshot's
//! AABBs answers the rays, rows in parallel with rayon.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier3d::parry::query::Ray;
use rapier3d::prelude::{Pose, SharedShape};
use rayon::prelude::*;
use taxpose_core::{CameraImage, PointCloud};

use crate::convert::{to_na, to_pose, to_vec};
use crate::labels::LabelMap;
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

/// Direction of the light for Lambert shading (from above, slightly in front).
fn light_dir() -> Vector3<f64> {
    Vector3::new(0.3, -0.2, 1.0).normalize()
}

/// Renders one camera.
pub fn render(
    snapshot: &SceneSnapshot,
    bvh: &Bvh,
    camera: &CameraSpec,
    labels: &LabelMap,
) -> CameraImage {
    let pose = camera.pose(&snapshot.hand);
    let [fx, fy, cx, cy] = camera.intrinsics();
    let (w, h) = (camera.width as usize, camera.height as usize);
    let origin = to_vec(&pose.translation.vector);
    let rot = pose.rotation;
    let light = light_dir();
    let far = camera.far as f32;
    let rows: Vec<(Vec<u8>, Vec<f32>, Vec<i32>)> = (0..h)
        .into_par_iter()
        .map(|v| {
            let mut rgb = vec![0u8; w * 3];
            let mut depth = vec![0f32; w];
            let mut lab = vec![-1i32; w];
            for u in 0..w {
                // Unit forward component: the time of impact is the planar depth.
                let d_cam =
                    Vector3::new((u as f64 + 0.5 - cx) / fx, (v as f64 + 0.5 - cy) / fy, 1.0);
                let dir = rot * d_cam;
                let ray = Ray::new(origin, to_vec(&dir));
                // The callback keeps the normal of the nearest hit so far: one shape test per
                // candidate leaf instead of a second cast for the winner.
                let normal = std::cell::Cell::new(rapier3d::math::Vector::Z);
                let hit = bvh.cast_ray(&ray, far, |leaf, best| {
                    let it = &snapshot.items[leaf as usize];
                    let i = it
                        .shape
                        .cast_ray_and_get_normal(&it.pose, &ray, best, true)?;
                    normal.set(i.normal);
                    Some(i.time_of_impact)
                });
                if let Some((leaf, toi)) = hit {
                    let it = &snapshot.items[leaf as usize];
                    let n = to_na(normal.get());
                    let n = if n.dot(&dir) > 0.0 { -n } else { n };
                    let shade = 0.3 + 0.7 * n.dot(&light).max(0.0);
                    let c = labels.color(it.label);
                    for k in 0..3 {
                        rgb[u * 3 + k] =
                            (c[k] as f64 * shade * 255.0).round().clamp(0.0, 255.0) as u8;
                    }
                    depth[u] = toi;
                    lab[u] = it.label;
                }
            }
            (rgb, depth, lab)
        })
        .collect();
    let mut img = CameraImage {
        camera: camera.name.clone(),
        width: camera.width,
        height: camera.height,
        rgb: Vec::with_capacity(w * h * 3),
        depth: Vec::with_capacity(w * h),
        labels: Vec::with_capacity(w * h),
        intrinsics: [fx, fy, cx, cy],
        extrinsics: pose,
    };
    for (r, d, l) in rows {
        img.rgb.extend(r);
        img.depth.extend(d);
        img.labels.extend(l);
    }
    img
}

/// The BVH over a snapshot's shapes.
pub fn build_bvh(snapshot: &SceneSnapshot) -> Bvh {
    let aabbs: Vec<_> = snapshot
        .items
        .iter()
        .map(|i| i.shape.compute_aabb(&i.pose))
        .collect();
    Bvh::from_leaves(BvhBuildStrategy::Binned, &aabbs)
}

/// Renders every camera of `cameras` over one shared BVH.
pub fn render_all(
    snapshot: &SceneSnapshot,
    cameras: &[CameraSpec],
    labels: &LabelMap,
) -> Vec<CameraImage> {
    let bvh = build_bvh(snapshot);
    cameras
        .iter()
        .map(|c| render(snapshot, &bvh, c, labels))
        .collect()
}

/// World-frame points of every pixel that hit something, with colour and label.
pub fn backproject(image: &CameraImage) -> PointCloud {
    let [fx, fy, cx, cy] = image.intrinsics;
    let w = image.width as usize;
    let mut cloud = PointCloud::default();
    for (i, (&d, &l)) in image.depth.iter().zip(&image.labels).enumerate() {
        if l < 0 || d <= 0.0 {
            continue;
        }
        let (u, v) = ((i % w) as f64, (i / w) as f64);
        let d = d as f64;
        let p = image.extrinsics * Point3::new(d * (u + 0.5 - cx) / fx, d * (v + 0.5 - cy) / fy, d);
        cloud.xyz.push([p.x as f32, p.y as f32, p.z as f32]);
        cloud
            .rgb
            .push([image.rgb[i * 3], image.rgb[i * 3 + 1], image.rgb[i * 3 + 2]]);
        cloud.labels.push(l);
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
