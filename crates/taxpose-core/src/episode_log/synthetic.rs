//! A small deterministic episode for tests of the log and of the bindings (a fixture, not a
//! simulation: no physics is involved).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::episode::{
    Action, BodyPose, CameraConfig, CameraImage, Episode, Event, Frame, Geometry, LabelInfo,
    LabelKind, Observation, SceneShape,
};
use crate::keyframe::KeyframeParams;
use crate::phase::PhaseSpec;
use crate::pointcloud::PointCloud;
use crate::se3::Pose;

/// Labels of the fixture.
pub const TABLE: i32 = 1;
pub const LINK: i32 = 2;
pub const FINGER: i32 = 3;
pub const CUBE: i32 = 4;
pub const TARGET: i32 = 5;

const FRAMES: usize = 12;
const GRASP_FRAME: usize = 7;

fn blob(rng: &mut ChaCha8Rng, centre: Vector3<f64>, n: usize, label: i32, cloud: &mut PointCloud) {
    for _ in 0..n {
        let p = centre
            + Vector3::new(
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.02..0.02),
            );
        cloud.xyz.push([p.x as f32, p.y as f32, p.z as f32]);
        cloud.rgb.push([rng.random(), rng.random(), rng.random()]);
        cloud.labels.push(label);
    }
}

/// Twelve frames of a pick-and-place-like motion of a cube, two phases (`grasp`, `place` with the
/// cube), RLBench keyframes recorded as events, a grasp and a success event, and an observation
/// (a labelled cloud and a 4x3 image of camera `front`) at frame 0 and at every keyframe.
/// The same `seed` gives the same episode.
pub fn synthetic_episode(seed: u64) -> Episode {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cube0 = Vector3::new(
        0.5 + rng.random_range(-0.05..0.05),
        rng.random_range(-0.1..0.1),
        0.77,
    );
    let target = Vector3::new(0.4, 0.2 + rng.random_range(-0.05..0.05), 0.77);
    let down =
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, rng.random_range(-0.5..0.5));
    let start = Vector3::new(0.3, 0.0, 1.1);
    let tcp_at = |i: usize| -> Vector3<f64> {
        if i <= GRASP_FRAME {
            start.lerp(&cube0, i as f64 / GRASP_FRAME as f64)
        } else {
            let s = (i - GRASP_FRAME) as f64 / (FRAMES - 1 - GRASP_FRAME) as f64;
            cube0.lerp(&(target + Vector3::new(0.0, 0.0, 0.05)), s)
        }
    };
    let mut frames: Vec<Frame> = (0..FRAMES)
        .map(|i| {
            let tcp = tcp_at(i);
            let moving = ![4, GRASP_FRAME, FRAMES - 1].contains(&i);
            let open = i < GRASP_FRAME;
            let cube = if i <= GRASP_FRAME { cube0 } else { tcp };
            let gripper_pose = Isometry3::from_parts(Translation3::from(tcp), down);
            Frame {
                time: i as f64 * 0.05,
                joint_positions: std::array::from_fn(|j| {
                    0.1 * j as f64 + 0.01 * i as f64 + rng.random_range(-1e-3..1e-3)
                }),
                joint_velocities: std::array::from_fn(|_| {
                    if moving {
                        0.5 + rng.random_range(0.0..0.1)
                    } else {
                        0.0
                    }
                }),
                finger_positions: if open { [0.04, 0.04] } else { [0.025, 0.025] },
                gripper_open: open,
                gripper_pose,
                object_poses: vec![
                    BodyPose {
                        name: "cube".into(),
                        pose: Isometry3::from_parts(
                            Translation3::from(cube),
                            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3),
                        ),
                    },
                    BodyPose {
                        name: "target".into(),
                        pose: Isometry3::translation(target.x, target.y, target.z),
                    },
                ],
                link_poses: vec![
                    BodyPose {
                        name: "panda_link0".into(),
                        pose: Pose::identity(),
                    },
                    BodyPose {
                        name: "panda_hand".into(),
                        pose: gripper_pose * Isometry3::translation(0.0, 0.0, -0.1034),
                    },
                ],
                observation: None,
            }
        })
        .collect();
    let mut ep = Episode {
        task: "synthetic_pick".into(),
        seed,
        variation: (seed % 3) as u32,
        success: true,
        labels: vec![
            LabelInfo {
                id: TABLE,
                name: "table".into(),
                kind: LabelKind::Background,
                graspable: false,
            },
            LabelInfo {
                id: LINK,
                name: "panda_link3".into(),
                kind: LabelKind::RobotArm,
                graspable: false,
            },
            LabelInfo {
                id: FINGER,
                name: "panda_leftfinger".into(),
                kind: LabelKind::Gripper,
                graspable: false,
            },
            LabelInfo {
                id: CUBE,
                name: "cube".into(),
                kind: LabelKind::Object,
                graspable: true,
            },
            LabelInfo {
                id: TARGET,
                name: "target".into(),
                kind: LabelKind::Object,
                graspable: false,
            },
        ],
        phases: vec![
            PhaseSpec::new("grasp", &[], false, false),
            PhaseSpec::new("place", &["cube"], true, false),
        ],
        frames: vec![],
        actions: vec![],
        events: vec![],
        scene: vec![
            SceneShape {
                name: "table".into(),
                frame: "world".into(),
                pose: Isometry3::translation(0.5, 0.0, 0.74),
                geometry: Geometry::Box {
                    size: [1.0, 1.2, 0.04],
                },
                color: [0.6, 0.45, 0.3, 1.0],
            },
            SceneShape {
                name: "cube".into(),
                frame: "cube".into(),
                pose: Pose::identity(),
                geometry: Geometry::Box { size: [0.04; 3] },
                color: [0.9, 0.1, 0.1, 1.0],
            },
            SceneShape {
                name: "target".into(),
                frame: "target".into(),
                pose: Pose::identity(),
                geometry: Geometry::Cylinder {
                    radius: 0.04,
                    length: 0.005,
                },
                color: [0.1, 0.8, 0.1, 0.5],
            },
            SceneShape {
                name: "marker".into(),
                frame: "tcp".into(),
                pose: Pose::identity(),
                geometry: Geometry::Sphere { radius: 0.005 },
                color: [0.1, 0.1, 0.9, 1.0],
            },
        ],
        cameras: vec![CameraConfig {
            name: "front".into(),
            width: 4,
            height: 3,
            intrinsics: [4.0, 4.0, 2.0, 1.5],
            mount: "world".into(),
            mount_pose: Isometry3::face_towards(
                &nalgebra::Point3::new(1.5, 0.0, 1.3),
                &nalgebra::Point3::new(0.5, 0.0, 0.8),
                &Vector3::new(0.0, 0.0, -1.0),
            ),
        }],
        sim_version: format!("synthetic {}", env!("CARGO_PKG_VERSION")),
    };
    ep.frames = std::mem::take(&mut frames);
    let keyframes = ep.keyframes(&KeyframeParams::default()).unwrap_or_default();
    for &k in std::iter::once(&0).chain(&keyframes) {
        let f = &ep.frames[k];
        let mut cloud = PointCloud::default();
        blob(
            &mut rng,
            Vector3::new(0.5, 0.0, 0.76),
            40,
            TABLE,
            &mut cloud,
        );
        blob(&mut rng, Vector3::new(0.2, 0.0, 1.0), 20, LINK, &mut cloud);
        blob(
            &mut rng,
            f.gripper_pose.translation.vector,
            30,
            FINGER,
            &mut cloud,
        );
        blob(
            &mut rng,
            f.object_poses[0].pose.translation.vector,
            30,
            CUBE,
            &mut cloud,
        );
        blob(&mut rng, target, 20, TARGET, &mut cloud);
        let cam = &ep.cameras[0];
        let px = (cam.width * cam.height) as usize;
        let image = CameraImage {
            camera: cam.name.clone(),
            width: cam.width,
            height: cam.height,
            rgb: (0..px * 3).map(|_| rng.random()).collect(),
            depth: (0..px).map(|_| rng.random_range(0.5f32..2.0)).collect(),
            labels: (0..px).map(|_| rng.random_range(-1..6)).collect(),
            intrinsics: cam.intrinsics,
            extrinsics: cam.mount_pose,
        };
        ep.frames[k].observation = Some(Observation {
            cloud,
            images: vec![image],
        });
    }
    for (p, &k) in ep.phases.iter().zip(&keyframes) {
        ep.actions.push(Action {
            frame: if k == keyframes[0] { 0 } else { keyframes[0] },
            pose: ep.frames[k].gripper_pose,
            gripper_open: p.gripper_open,
            ignore_collisions: p.ignore_collisions,
        });
    }
    for (i, _) in ep.frames.iter().enumerate() {
        if keyframes.contains(&i) {
            ep.events.push(Event::Keyframe { frame: i });
        }
        if i == GRASP_FRAME {
            ep.events.push(Event::Grasp {
                frame: i,
                object: "cube".into(),
            });
        }
    }
    ep.events.push(Event::Success { frame: FRAMES - 1 });
    ep
}
