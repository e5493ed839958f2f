//! Ray-cast rendering of a [`SceneSnapshot`]: depth in metres, per-pixel segmentation labels and
//! Lambert-shaded RGB from each body's colour.
//!
//! Each solid is projected into each camera once, and only the pixels inside its screen
//! rectangle are cast against it, into a depth buffer that keeps the nearest hit's shade. A scene
//! of a few dozen primitives then costs one or two analytic ray tests per pixel and no tree walk.
//! Cameras are cut into bands of rows, rendered in parallel by rayon.

mod solid;

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use rayon::prelude::*;
use taxpose_core::CameraImage;

use crate::camera::{CameraSpec, SceneSnapshot};
use crate::convert::to_iso;
use crate::labels::LabelMap;
use solid::{Solid, V3};

/// Rows per parallel work item.
const BAND_ROWS: usize = 8;

/// Direction of the light for Lambert shading (from above, slightly in front).
fn light_dir() -> Vector3<f64> {
    Vector3::new(0.3, -0.2, 1.0).normalize()
}

/// One solid of a snapshot, ready for every camera.
struct Placed {
    solid: Solid,
    label: i32,
    /// World to the frame its ray test runs in (the world itself for the generic fallback).
    to_local: Isometry3<f64>,
    /// World-frame corners of a box around it.
    corners: [Point3<f64>; 8],
}

fn place(snapshot: &SceneSnapshot) -> Vec<Placed> {
    snapshot
        .items
        .iter()
        .map(|it| {
            let solid = Solid::new(&it.shape, &it.pose);
            let world = to_iso(&it.pose);
            let to_local = if matches!(solid, Solid::Other(..)) {
                Isometry3::identity()
            } else {
                world.inverse()
            };
            Placed {
                corners: solid.world_corners(&world),
                solid,
                label: it.label,
                to_local,
            }
        })
        .collect()
}

/// One solid as one camera sees it: pixel rays map into the solid's frame as `o + t (m d)`.
struct View<'a> {
    solid: &'a Solid,
    label: i32,
    m: Matrix3<f32>,
    o: V3,
    /// The light in the solid's frame.
    light: V3,
    /// Pixel columns and rows that may hit it, half open.
    cols: (usize, usize),
    rows: (usize, usize),
}

/// A camera ready to cast: pixel ray directions and the views of every visible solid.
struct Frame<'a> {
    camera: &'a CameraSpec,
    pose: Isometry3<f64>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    views: Vec<View<'a>>,
}

impl<'a> Frame<'a> {
    fn new(placed: &'a [Placed], camera: &'a CameraSpec, hand: &Isometry3<f64>) -> Self {
        let pose = camera.pose(hand);
        let [fx, fy, cx, cy] = camera.intrinsics();
        let (w, h) = (camera.width as usize, camera.height as usize);
        let xs = (0..w)
            .map(|u| ((u as f64 + 0.5 - cx) / fx) as f32)
            .collect();
        let ys = (0..h)
            .map(|v| ((v as f64 + 0.5 - cy) / fy) as f32)
            .collect();
        let inv = pose.inverse();
        let light = light_dir();
        // Pixels whose ray passes through [lo, hi] in image coordinates; pixel k casts through
        // k + 0.5, and one pixel of margin covers rounding.
        let span = |coords: [f64; 8], n: usize| {
            let lo = coords.iter().copied().fold(f64::MAX, f64::min);
            let hi = coords.iter().copied().fold(f64::MIN, f64::max);
            let lo = ((lo - 0.5).floor() - 1.0).clamp(0.0, n as f64) as usize;
            let hi = ((hi - 0.5).ceil() + 2.0).clamp(0.0, n as f64) as usize;
            (lo, hi)
        };
        let mut views = Vec::new();
        for p in placed {
            let cam = p.corners.map(|c| inv * c);
            // Rays only reach z >= 0 in the camera frame.
            if cam.iter().all(|c| c.z < 0.0) {
                continue;
            }
            let (cols, rows) = if cam.iter().all(|c| c.z > 1e-6) {
                (
                    span(cam.map(|c| fx * c.x / c.z + cx), w),
                    span(cam.map(|c| fy * c.y / c.z + cy), h),
                )
            } else {
                ((0, w), (0, h))
            };
            if cols.0 >= cols.1 || rows.0 >= rows.1 {
                continue;
            }
            let local = p.to_local * pose;
            views.push(View {
                solid: &p.solid,
                label: p.label,
                m: local.rotation.to_rotation_matrix().matrix().cast::<f32>(),
                o: local.translation.vector.cast::<f32>(),
                light: (p.to_local.rotation * light).cast::<f32>(),
                cols,
                rows,
            });
        }
        Self {
            camera,
            pose,
            xs,
            ys,
            views,
        }
    }

    /// Rows `rows` of the image into `out`, that band's RGB, depth and labels.
    fn band(&self, rows: (usize, usize), labels: &LabelMap, out: Band) {
        let w = self.camera.width as usize;
        let n = (rows.1 - rows.0) * w;
        // Parry's cast keeps hits at exactly the far distance.
        let mut best = vec![(self.camera.far as f32).next_up(); n];
        let mut shade = vec![0f32; n];
        let mut winner = vec![u32::MAX; n];
        for (k, view) in self.views.iter().enumerate() {
            let (v0, v1) = (view.rows.0.max(rows.0), view.rows.1.min(rows.1));
            let step = view.m.column(0).into_owned();
            for v in v0..v1 {
                let row = (v - rows.0) * w;
                let base = view.m * V3::new(0.0, self.ys[v], 1.0);
                for u in view.cols.0..view.cols.1 {
                    let d = base + step * self.xs[u];
                    let i = row + u;
                    if let Some((t, nrm)) = view.solid.hit(&view.o, &d, best[i]) {
                        best[i] = t;
                        winner[i] = k as u32;
                        // Lambert on the side the ray sees.
                        let lit = nrm.dot(&view.light);
                        let lit = if nrm.dot(&d) > 0.0 { -lit } else { lit };
                        shade[i] = 0.3 + 0.7 * lit.max(0.0);
                    }
                }
            }
        }
        for i in 0..n {
            let Some(view) = self.views.get(winner[i] as usize) else {
                continue;
            };
            let c = labels.color(view.label);
            for (px, c) in out.rgb[i * 3..i * 3 + 3].iter_mut().zip(c) {
                // Non-negative, so adding a half and truncating rounds.
                *px = (c * shade[i] * 255.0 + 0.5).min(255.0) as u8;
            }
            out.depth[i] = best[i];
            out.labels[i] = view.label;
        }
    }

    /// The image, blank: no hit anywhere.
    fn blank(&self) -> CameraImage {
        let c = self.camera;
        let n = (c.width * c.height) as usize;
        CameraImage {
            camera: c.name.clone(),
            width: c.width,
            height: c.height,
            rgb: vec![0; n * 3],
            depth: vec![0.0; n],
            labels: vec![-1; n],
            intrinsics: c.intrinsics(),
            extrinsics: self.pose,
        }
    }
}

/// One band of rows of one image, to be written.
struct Band<'a> {
    rgb: &'a mut [u8],
    depth: &'a mut [f32],
    labels: &'a mut [i32],
}

/// Renders one camera.
pub fn render(snapshot: &SceneSnapshot, camera: &CameraSpec, labels: &LabelMap) -> CameraImage {
    render_all(snapshot, std::slice::from_ref(camera), labels)
        .pop()
        .expect("one camera gives one image")
}

/// Renders every camera of `cameras`, all their bands in parallel.
pub fn render_all(
    snapshot: &SceneSnapshot,
    cameras: &[CameraSpec],
    labels: &LabelMap,
) -> Vec<CameraImage> {
    let placed = place(snapshot);
    let frames: Vec<Frame> = cameras
        .iter()
        .map(|c| Frame::new(&placed, c, &snapshot.hand))
        .collect();
    let mut images: Vec<CameraImage> = frames.iter().map(Frame::blank).collect();
    let mut work = Vec::new();
    for (frame, img) in frames.iter().zip(&mut images) {
        let w = img.width as usize;
        if img.depth.is_empty() {
            continue;
        }
        let chunk = BAND_ROWS * w;
        let bands = img
            .rgb
            .chunks_mut(chunk * 3)
            .zip(img.depth.chunks_mut(chunk))
            .zip(img.labels.chunks_mut(chunk));
        for (b, ((rgb, depth), lab)) in bands.enumerate() {
            let v0 = b * BAND_ROWS;
            let rows = (v0, v0 + depth.len() / w);
            let band = Band {
                rgb,
                depth,
                labels: lab,
            };
            work.push((frame, rows, band));
        }
    }
    work.into_par_iter()
        .for_each(|(frame, rows, band)| frame.band(rows, labels, band));
    images
}
