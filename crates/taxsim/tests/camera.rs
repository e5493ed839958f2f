use nalgebra::{Isometry3, Vector3};
use planner::robot::HOME;
use rapier3d::prelude::SharedShape;
use taxpose_core::LabelKind;
use taxsim::camera::{
    backproject, default_cameras, item, look_at, CameraSpec, Mount, SceneSnapshot,
};
use taxsim::labels::LabelMap;
use taxsim::render::{render, render_all};
use taxsim::scene::{cuboid, table, BodyKind, ObjectSpec, Part, TABLE_TOP_Z};
use taxsim::{PhysicsSettings, Sim};

#[test]
fn depth_of_a_box_face_matches_the_analytic_plane() {
    // A camera 1 m above a 0.4 m box top looking straight down: every pixel on the top face is
    // at depth 1 - 0.2 = 0.8 m; off the box nothing is hit.
    let mut labels = LabelMap::default();
    let id = labels.add("box", LabelKind::Object, false, [1.0, 0.0, 0.0]);
    let snapshot = SceneSnapshot {
        items: vec![item(
            SharedShape::cuboid(0.2, 0.2, 0.2),
            &Isometry3::identity(),
            id,
        )],
        hand: Isometry3::identity(),
    };
    let cam = CameraSpec {
        name: "down".into(),
        width: 64,
        height: 48,
        fov_y: 60f64.to_radians(),
        mount: Mount::World(look_at([0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])),
        far: 5.0,
    };
    let img = render(&snapshot, &cam, &labels);
    let [fx, fy, cx, cy] = img.intrinsics;
    let mut on_box = 0;
    for v in 0..48usize {
        for u in 0..64usize {
            let i = v * 64 + u;
            // Pixel ray hits the plane z = 0.2 at lateral offsets d * (u - cx) / fx.
            let (x, y) = (
                0.8 * (u as f64 + 0.5 - cx) / fx,
                0.8 * (v as f64 + 0.5 - cy) / fy,
            );
            let inside = x.abs() < 0.199 && y.abs() < 0.199;
            let outside = x.abs() > 0.201 || y.abs() > 0.201;
            if inside {
                on_box += 1;
                assert!(
                    (img.depth[i] - 0.8).abs() < 1e-5,
                    "pixel {u},{v}: {}",
                    img.depth[i]
                );
                assert_eq!(img.labels[i], id);
                assert!(img.rgb[i * 3] > 100 && img.rgb[i * 3 + 1] == 0);
            } else if outside {
                // The box's sides are not visible from straight above beyond its footprint.
                assert_eq!(img.labels[i], -1, "pixel {u},{v}");
                assert_eq!(img.depth[i], 0.0);
            }
        }
    }
    assert!(on_box > 300, "{on_box} pixels on the box");
    // Back-projected points lie on the top face.
    let cloud = backproject(&img);
    assert_eq!(cloud.len(), img.labels.iter().filter(|&&l| l >= 0).count());
    for p in &cloud.xyz {
        assert!(
            (p[2] - 0.2).abs() < 1e-4 && p[0].abs() < 0.2001 && p[1].abs() < 0.2001,
            "{p:?}"
        );
    }
}

#[test]
fn cloud_labels_match_the_objects_they_came_from() {
    let cube = ObjectSpec::new(
        "cube",
        BodyKind::Dynamic { mass: 0.1 },
        vec![Part::at_origin(cuboid(0.05, 0.05, 0.05))],
        Isometry3::translation(0.3, 0.1, TABLE_TOP_Z + 0.025),
        [0.0, 0.0, 1.0],
    );
    let sim = Sim::new(&[table(), cube], &HOME, PhysicsSettings::default()).unwrap();
    let images = render_all(&sim.snapshot(), &default_cameras(64), &sim.labels);
    assert_eq!(images.len(), 5);
    let cube_label = sim.labels.id("cube").unwrap();
    let table_label = sim.labels.id("table").unwrap();
    let mut seen_cube = 0;
    for img in &images {
        let cloud = backproject(img);
        for (p, &l) in cloud.xyz.iter().zip(&cloud.labels) {
            if l == cube_label {
                seen_cube += 1;
                let d = Vector3::new(
                    p[0] as f64 - 0.3,
                    p[1] as f64 - 0.1,
                    p[2] as f64 - (TABLE_TOP_Z + 0.025),
                );
                assert!(d.amax() < 0.0251, "cube point {p:?} off the cube");
            } else if l == table_label {
                assert!(
                    (p[2] as f64 - TABLE_TOP_Z).abs() < 1e-3 || p[2] < TABLE_TOP_Z as f32,
                    "table point {p:?}"
                );
            }
        }
    }
    assert!(
        seen_cube > 20,
        "the cube is visible from the static cameras"
    );
    // The wrist camera sees the gripper's fingers or the table below.
    let wrist = images.iter().find(|i| i.camera == "wrist").unwrap();
    assert!(wrist.labels.iter().any(|&l| l >= 0));
}

/// The nearest hit over every item, by parry, with no culling, on the ray of `img`'s pixel
/// `(u, v)`: what that pixel must show, as the hit time, the label and whether parry casts that
/// shape exactly (cuboids and balls; cylinders and capsules go through GJK, a few millimetres
/// off at rims).
fn brute_force(
    snapshot: &SceneSnapshot,
    img: &taxpose_core::CameraImage,
    (u, v): (usize, usize),
    far: f32,
) -> Option<(f32, i32, bool)> {
    let [fx, fy, cx, cy] = img.intrinsics;
    let d = Vector3::new((u as f64 + 0.5 - cx) / fx, (v as f64 + 0.5 - cy) / fy, 1.0);
    let (origin, dir) = (
        img.extrinsics.translation.vector,
        img.extrinsics.rotation * d,
    );
    let f32v = |x: Vector3<f64>| rapier3d::math::Vector::new(x.x as f32, x.y as f32, x.z as f32);
    let ray = rapier3d::parry::query::Ray::new(f32v(origin), f32v(dir));
    snapshot
        .items
        .iter()
        .filter_map(|it| {
            let t = it.shape.cast_ray(&it.pose, &ray, far, true)?;
            let exact = it.shape.as_cuboid().is_some() || it.shape.as_ball().is_some();
            Some((t, it.label, exact))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

#[test]
fn every_task_scene_renders_as_a_brute_force_cast_sees_it() {
    // All five cameras on one scene of each task with the arm at home. Every pixel shows the
    // nearest item's label at its hit time (to 0.01 mm where parry is exact, 5 mm where it is
    // not), except where two items meet within a millimetre or a ray grazes an edge: at most 6
    // of 11,520 pixels in any task when measured, and 0.5% allowed.
    let size = 48usize;
    let config = taxsim::EnvConfig {
        image_size: size as u32,
        ..taxsim::EnvConfig::default()
    };
    for task in taxsim::tasks::names() {
        let mut env = taxsim::Env::new(task, config.clone()).unwrap();
        env.reset(3).unwrap();
        let sim = env.sim().unwrap();
        let snapshot = sim.snapshot();
        let cameras = default_cameras(size as u32);
        let images = render_all(&snapshot, &cameras, &sim.labels);
        let (mut pixels, mut differ) = (0, 0);
        for (cam, img) in cameras.iter().zip(&images) {
            for v in 0..size {
                for u in 0..size {
                    let i = v * size + u;
                    let got = (img.depth[i], img.labels[i]);
                    pixels += 1;
                    let same = match brute_force(&snapshot, img, (u, v), cam.far as f32) {
                        None => got.1 == -1,
                        Some((t, l, exact)) => {
                            got.1 == l && (got.0 - t).abs() < if exact { 1e-5 } else { 5e-3 }
                        }
                    };
                    if !same {
                        differ += 1;
                    }
                }
            }
        }
        assert!(
            differ * 200 <= pixels,
            "{task}: {differ} of {pixels} pixels differ"
        );
    }
}

#[test]
fn shapes_without_an_analytic_test_render_through_parry() {
    // A convex hull (a pyramid) beside a ball: the hull goes through parry's generic cast in
    // the world frame, and both show where a brute-force cast sees them. Measured: 0 of the
    // 4,096 pixels differ and depths agree within 3.8e-6 (166 hull and 95 ball pixels). No
    // physics runs, so every run on a machine gives these; the 1e-4 depth bound leaves 26x for
    // other CPUs' rounding and the 0.5% pixel bound (20) allows rims where two casts round apart.
    let mut labels = LabelMap::default();
    let hull_id = labels.add("pyramid", LabelKind::Object, false, [0.0, 1.0, 0.0]);
    let ball_id = labels.add("ball", LabelKind::Object, false, [0.0, 0.0, 1.0]);
    let pts = [
        [-0.1, -0.1, 0.0],
        [0.1, -0.1, 0.0],
        [0.1, 0.1, 0.0],
        [-0.1, 0.1, 0.0],
        [0.0, 0.0, 0.15],
    ]
    .map(|p: [f32; 3]| rapier3d::math::Vector::new(p[0], p[1], p[2]));
    let hull = SharedShape::convex_hull(&pts).unwrap();
    let snapshot = SceneSnapshot {
        items: vec![
            item(hull, &Isometry3::translation(-0.1, 0.05, 0.0), hull_id),
            item(
                SharedShape::ball(0.06),
                &Isometry3::translation(0.15, 0.0, 0.05),
                ball_id,
            ),
        ],
        hand: Isometry3::identity(),
    };
    let cam = CameraSpec {
        name: "oblique".into(),
        width: 64,
        height: 64,
        fov_y: 50f64.to_radians(),
        mount: Mount::World(look_at([0.5, -0.4, 0.6], [0.0, 0.0, 0.05], [0.0, 0.0, 1.0])),
        far: 5.0,
    };
    let img = render(&snapshot, &cam, &labels);
    let (mut seen, mut differ) = ([0; 2], 0);
    for v in 0..64usize {
        for u in 0..64usize {
            let i = v * 64 + u;
            let same = match brute_force(&snapshot, &img, (u, v), cam.far as f32) {
                None => img.labels[i] == -1,
                Some((t, l, _)) => img.labels[i] == l && (img.depth[i] - t).abs() < 1e-4,
            };
            differ += usize::from(!same);
            for (k, id) in [hull_id, ball_id].into_iter().enumerate() {
                seen[k] += usize::from(img.labels[i] == id);
            }
        }
    }
    assert!(seen[0] > 50 && seen[1] > 50, "pixels on each: {seen:?}");
    assert!(differ * 200 <= 64 * 64, "{differ} pixels differ");
}
