//! The Foxglove (protobuf) and JSON messages of an episode log, built from an episode: poses,
//! the scene, transforms, point clouds, camera images and calibrations, events.

use foxglove::messages::{
    packed_element_field::NumericType, CameraCalibration, Color, CubePrimitive, CylinderPrimitive,
    FrameTransform, PackedElementField, PointCloud, Quaternion, RawImage, SceneEntity, SceneUpdate,
    SpherePrimitive, Vector3,
};
use serde_json::json;

use crate::episode::{CameraImage, Episode, Event, Geometry, Observation};
use crate::episode_log::schema::{camera_frame, pose_parts, timestamp, WORLD};
use crate::se3::Pose;

/// Size of one point in `/points`: xyz f32, rgb u8, one pad byte, label i32.
const POINT_STRIDE: usize = 20;

pub(super) fn fox_pose(p: &Pose) -> foxglove::messages::Pose {
    let (t, q) = pose_parts(p);
    foxglove::messages::Pose {
        position: Some(Vector3 {
            x: t[0],
            y: t[1],
            z: t[2],
        }),
        orientation: Some(Quaternion {
            x: q[0],
            y: q[1],
            z: q[2],
            w: q[3],
        }),
    }
}

pub(super) fn pose_json(p: &Pose) -> serde_json::Value {
    let (t, q) = pose_parts(p);
    json!({"t": t, "q": q})
}

pub(super) fn scene_update(ep: &Episode) -> SceneUpdate {
    let entities = ep
        .scene
        .iter()
        .map(|s| {
            let color = Some(Color {
                r: s.color[0] as f64,
                g: s.color[1] as f64,
                b: s.color[2] as f64,
                a: s.color[3] as f64,
            });
            let pose = Some(fox_pose(&s.pose));
            let mut e = SceneEntity {
                frame_id: s.frame.clone(),
                id: s.name.clone(),
                frame_locked: true,
                ..Default::default()
            };
            match s.geometry {
                Geometry::Box { size } => e.cubes.push(CubePrimitive {
                    pose,
                    size: Some(Vector3 {
                        x: size[0],
                        y: size[1],
                        z: size[2],
                    }),
                    color,
                }),
                Geometry::Sphere { radius } => e.spheres.push(SpherePrimitive {
                    pose,
                    size: Some(Vector3 {
                        x: 2.0 * radius,
                        y: 2.0 * radius,
                        z: 2.0 * radius,
                    }),
                    color,
                }),
                Geometry::Cylinder { radius, length } => e.cylinders.push(CylinderPrimitive {
                    pose,
                    size: Some(Vector3 {
                        x: 2.0 * radius,
                        y: 2.0 * radius,
                        z: length,
                    }),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color,
                }),
            }
            e
        })
        .collect();
    SceneUpdate {
        deletions: vec![],
        entities,
    }
}

pub(super) fn transform(time: f64, child: &str, p: &Pose) -> FrameTransform {
    let fp = fox_pose(p);
    FrameTransform {
        timestamp: Some(timestamp(time)),
        parent_frame_id: WORLD.into(),
        child_frame_id: child.into(),
        translation: fp.position,
        rotation: fp.orientation,
    }
}

pub(super) fn point_cloud(time: f64, obs: &Observation) -> PointCloud {
    let c = &obs.cloud;
    let mut data = Vec::with_capacity(c.len() * POINT_STRIDE);
    for ((p, rgb), l) in c.xyz.iter().zip(&c.rgb).zip(&c.labels) {
        for v in p {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(rgb);
        data.push(0);
        data.extend_from_slice(&l.to_le_bytes());
    }
    let field = |name: &str, offset: u32, t: NumericType| PackedElementField {
        name: name.into(),
        offset,
        r#type: t as i32,
    };
    PointCloud {
        timestamp: Some(timestamp(time)),
        frame_id: WORLD.into(),
        pose: Some(fox_pose(&Pose::identity())),
        point_stride: POINT_STRIDE as u32,
        fields: vec![
            field("x", 0, NumericType::Float32),
            field("y", 4, NumericType::Float32),
            field("z", 8, NumericType::Float32),
            field("red", 12, NumericType::Uint8),
            field("green", 13, NumericType::Uint8),
            field("blue", 14, NumericType::Uint8),
            field("label", 16, NumericType::Int32),
        ],
        data: data.into(),
    }
}

pub(super) fn raw_image(
    time: f64,
    img: &CameraImage,
    encoding: &str,
    bpp: u32,
    data: Vec<u8>,
) -> RawImage {
    RawImage {
        timestamp: Some(timestamp(time)),
        frame_id: camera_frame(&img.camera),
        width: img.width,
        height: img.height,
        encoding: encoding.into(),
        step: img.width * bpp,
        data: data.into(),
    }
}

pub(super) fn calibration(time: f64, img: &CameraImage) -> CameraCalibration {
    let [fx, fy, cx, cy] = img.intrinsics;
    CameraCalibration {
        timestamp: Some(timestamp(time)),
        frame_id: camera_frame(&img.camera),
        width: img.width,
        height: img.height,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: vec![fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: vec![fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }
}

pub(super) fn event_json(index: usize, e: &Event) -> serde_json::Value {
    match e {
        Event::Keyframe { frame } => json!({"index": index, "frame": frame, "kind": "keyframe"}),
        Event::Grasp { frame, object } => {
            json!({"index": index, "frame": frame, "kind": "grasp", "object": object})
        }
        Event::Release { frame, object } => {
            json!({"index": index, "frame": frame, "kind": "release", "object": object})
        }
        Event::Success { frame } => json!({"index": index, "frame": frame, "kind": "success"}),
    }
}
