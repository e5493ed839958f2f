//! The Foxglove (protobuf) and JSON messages of an episode log, decoded and checked: events,
//! point clouds, the scene and camera images.

use foxglove::messages::{
    packed_element_field::NumericType, PointCloud as FoxCloud, RawImage, SceneUpdate,
};
use serde_json::Value;

use super::{bad, PartialImage};
use crate::episode::{CameraImage, Event, Geometry, SceneShape};
use crate::episode_log::schema::pose_from_parts;
use crate::error::Result;
use crate::pointcloud::PointCloud;
use crate::se3::Pose;

pub(super) fn parse_event(data: &[u8]) -> Result<(usize, Event)> {
    let v: Value =
        serde_json::from_slice(data).map_err(|e| bad(format!("/events: bad JSON ({e})")))?;
    let int = |k: &str| {
        v.get(k)
            .and_then(Value::as_u64)
            .and_then(|x| usize::try_from(x).ok())
            .ok_or_else(|| bad(format!("/events: missing or bad {k:?}")))
    };
    let (index, frame) = (int("index")?, int("frame")?);
    let object = || {
        v.get("object")
            .and_then(Value::as_str)
            .map(str::to_owned)
            .ok_or_else(|| bad("/events: grasp/release without \"object\""))
    };
    let e = match v.get("kind").and_then(Value::as_str) {
        Some("keyframe") => Event::Keyframe { frame },
        Some("grasp") => Event::Grasp {
            frame,
            object: object()?,
        },
        Some("release") => Event::Release {
            frame,
            object: object()?,
        },
        Some("success") => Event::Success { frame },
        other => return Err(bad(format!("/events: unknown kind {other:?}"))),
    };
    Ok((index, e))
}

pub(super) fn parse_cloud(msg: &FoxCloud, frame: usize) -> Result<PointCloud> {
    let stride = msg.point_stride as usize;
    let field = |name: &str, t: NumericType, size: usize| -> Result<usize> {
        let f = msg
            .fields
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| bad(format!("/points {frame}: no field {name:?}")))?;
        let off = f.offset as usize;
        if f.r#type != t as i32 || off.checked_add(size).is_none_or(|end| end > stride) {
            return Err(bad(format!(
                "/points {frame}: field {name:?} has a bad type or offset"
            )));
        }
        Ok(off)
    };
    let [ox, oy, oz] = [
        field("x", NumericType::Float32, 4)?,
        field("y", NumericType::Float32, 4)?,
        field("z", NumericType::Float32, 4)?,
    ];
    let [or, og, ob] = [
        field("red", NumericType::Uint8, 1)?,
        field("green", NumericType::Uint8, 1)?,
        field("blue", NumericType::Uint8, 1)?,
    ];
    let ol = field("label", NumericType::Int32, 4)?;
    let data = &msg.data[..];
    if stride == 0 || !data.len().is_multiple_of(stride) {
        return Err(bad(format!(
            "/points {frame}: {} data bytes is not a multiple of the point stride {stride}",
            data.len()
        )));
    }
    let n = data.len() / stride;
    let mut xyz = Vec::with_capacity(n);
    let mut rgb = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    let f32_at = |p: &[u8], o: usize| f32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]);
    for p in data.chunks_exact(stride) {
        xyz.push([f32_at(p, ox), f32_at(p, oy), f32_at(p, oz)]);
        rgb.push([p[or], p[og], p[ob]]);
        labels.push(i32::from_le_bytes([p[ol], p[ol + 1], p[ol + 2], p[ol + 3]]));
    }
    PointCloud::new(xyz, rgb, labels).map_err(|e| bad(format!("/points {frame}: {e}")))
}

pub(super) fn parse_scene(msg: SceneUpdate) -> Result<Vec<SceneShape>> {
    msg.entities
        .into_iter()
        .map(|e| {
            let err = || {
                bad(format!(
                    "/scene: entity {:?} is not one cube, sphere or cylinder",
                    e.id
                ))
            };
            let n = e.cubes.len() + e.spheres.len() + e.cylinders.len();
            if n != 1 {
                return Err(err());
            }
            let vec =
                |v: Option<foxglove::messages::Vector3>| v.map(|v| [v.x, v.y, v.z]).ok_or_else(err);
            let (pose, color, geometry) = if let Some(c) = e.cubes.first() {
                (c.pose, c.color, Geometry::Box { size: vec(c.size)? })
            } else if let Some(s) = e.spheres.first() {
                (
                    s.pose,
                    s.color,
                    Geometry::Sphere {
                        radius: vec(s.size)?[0] / 2.0,
                    },
                )
            } else {
                let c = &e.cylinders[0];
                let s = vec(c.size)?;
                (
                    c.pose,
                    c.color,
                    Geometry::Cylinder {
                        radius: s[0] / 2.0,
                        length: s[2],
                    },
                )
            };
            let pose = pose.ok_or_else(err)?;
            let (Some(p), Some(q)) = (pose.position, pose.orientation) else {
                return Err(err());
            };
            let c = color.ok_or_else(err)?;
            Ok(SceneShape {
                name: e.id.clone(),
                frame: e.frame_id.clone(),
                pose: pose_from_parts([p.x, p.y, p.z], [q.x, q.y, q.z, q.w]),
                geometry,
                color: [c.r as f32, c.g as f32, c.b as f32, c.a as f32],
            })
        })
        .collect()
}

fn raw(
    img: &RawImage,
    cam: &str,
    frame: usize,
    encoding: &str,
    bpp: usize,
    w: u32,
    h: u32,
) -> Result<Vec<u8>> {
    let what = format!("/camera/{cam}/{encoding} at frame {frame}");
    if img.encoding != encoding || img.width != w || img.height != h {
        return Err(bad(format!(
            "{what}: got {}x{} {:?}, calibration says {w}x{h}",
            img.width, img.height, img.encoding
        )));
    }
    let row = w as usize * bpp;
    if img.step as usize != row || img.data.len() != row * h as usize {
        return Err(bad(format!(
            "{what}: step {} and {} data bytes do not fit {w}x{h}",
            img.step,
            img.data.len()
        )));
    }
    Ok(img.data.to_vec())
}

pub(super) fn assemble_image(
    frame: usize,
    cam: String,
    p: PartialImage,
    pose: Option<Pose>,
) -> Result<CameraImage> {
    let cal = p.calibration.ok_or_else(|| {
        bad(format!(
            "frame {frame}, camera {cam:?}: image without calibration"
        ))
    })?;
    if cal.k.len() != 9 {
        return Err(bad(format!(
            "frame {frame}, camera {cam:?}: calibration K must have 9 entries"
        )));
    }
    let extrinsics = pose.ok_or_else(|| {
        bad(format!(
            "frame {frame}, camera {cam:?}: no camera pose in /tf"
        ))
    })?;
    let (w, h) = (cal.width, cal.height);
    let rgb = match &p.rgb {
        Some(i) => raw(i, &cam, frame, "rgb8", 3, w, h)?,
        None => vec![],
    };
    let four = |v: Vec<u8>| -> Vec<[u8; 4]> {
        v.chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect()
    };
    let depth = match &p.depth {
        Some(i) => four(raw(i, &cam, frame, "32FC1", 4, w, h)?)
            .into_iter()
            .map(f32::from_le_bytes)
            .collect(),
        None => vec![],
    };
    let labels = match &p.labels {
        Some(i) => four(raw(i, &cam, frame, "32SC1", 4, w, h)?)
            .into_iter()
            .map(i32::from_le_bytes)
            .collect(),
        None => vec![],
    };
    Ok(CameraImage {
        camera: cam,
        width: w,
        height: h,
        rgb,
        depth,
        labels,
        intrinsics: [cal.k[0], cal.k[4], cal.k[2], cal.k[5]],
        extrinsics,
    })
}
