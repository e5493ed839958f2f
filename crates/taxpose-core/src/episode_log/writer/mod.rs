//! Episode -> MCAP.
//!
//! This module lays out the channels and writes every frame's messages in order; [`messages`]
//! builds the Foxglove and JSON messages themselves.

mod messages;

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::{Seek, Write};

use foxglove::messages::{FrameTransforms, PointCloud, PoseInFrame, SceneUpdate};
use foxglove::Encode;
use mcap::records::MessageHeader;
use serde_json::json;

use self::messages::{
    calibration, event_json, fox_pose, point_cloud, pose_json, raw_image, scene_update, transform,
};
use super::schema::*;
use super::{log_err, ObservationFrames, WriteOptions};
use crate::episode::{CameraImage, Episode, Event, Observation};
use crate::error::{CoreError, Result};

/// Check what the reader will insist on, so that a written file always reads back.
fn validate(ep: &Episode) -> Result<()> {
    for (i, f) in ep.frames.iter().enumerate() {
        let Some(obs) = &f.observation else { continue };
        let c = &obs.cloud;
        if c.rgb.len() != c.xyz.len() || c.labels.len() != c.xyz.len() {
            return Err(CoreError::InvalidEpisode(format!(
                "frame {i}: cloud columns differ in length (xyz {}, rgb {}, labels {})",
                c.xyz.len(),
                c.rgb.len(),
                c.labels.len()
            )));
        }
        let mut seen = BTreeSet::new();
        for img in &obs.images {
            if !seen.insert(img.camera.as_str()) {
                return Err(CoreError::InvalidEpisode(format!(
                    "frame {i}: camera {:?} appears twice",
                    img.camera
                )));
            }
            check_image(i, img)?;
        }
    }
    Ok(())
}

fn check_image(frame: usize, img: &CameraImage) -> Result<()> {
    if img.camera.is_empty() || img.camera.contains('/') {
        return Err(CoreError::InvalidEpisode(format!(
            "frame {frame}: camera name {:?} must be non-empty and contain no '/'",
            img.camera
        )));
    }
    let px = img.width as usize * img.height as usize;
    for (what, len, per) in [
        ("rgb", img.rgb.len(), 3),
        ("depth", img.depth.len(), 1),
        ("labels", img.labels.len(), 1),
    ] {
        if len != 0 && len != px * per {
            return Err(CoreError::InvalidEpisode(format!(
                "frame {frame}, camera {:?}: {what} has {len} values, expected {} ({}x{}) or none",
                img.camera,
                px * per,
                img.width,
                img.height
            )));
        }
    }
    Ok(())
}

struct Out<W: Write + Seek> {
    w: mcap::Writer<W>,
    schemas: HashMap<String, u16>,
    channels: HashMap<String, u16>,
}

impl<W: Write + Seek> Out<W> {
    fn schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> Result<u16> {
        if let Some(&id) = self.schemas.get(name) {
            return Ok(id);
        }
        let id = self.w.add_schema(name, encoding, data).map_err(log_err)?;
        self.schemas.insert(name.to_owned(), id);
        Ok(id)
    }

    /// Channel of a Foxglove protobuf message type.
    fn fox_channel<T: Encode>(&mut self, topic: &str) -> Result<u16> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let s = T::get_schema().ok_or_else(|| CoreError::Log("foxglove schema missing".into()))?;
        let sid = match self.schemas.get(&s.name) {
            Some(&id) => id,
            None => {
                let id = self
                    .w
                    .add_schema(&s.name, &s.encoding, &s.data)
                    .map_err(log_err)?;
                self.schemas.insert(s.name, id);
                id
            }
        };
        self.channel_with(sid, topic, &T::get_message_encoding())
    }

    fn channel_with(&mut self, sid: u16, topic: &str, encoding: &str) -> Result<u16> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let id = self
            .w
            .add_channel(sid, topic, encoding, &BTreeMap::new())
            .map_err(log_err)?;
        self.channels.insert(topic.to_owned(), id);
        Ok(id)
    }

    fn put(&mut self, channel: u16, seq: usize, time: f64, data: &[u8]) -> Result<()> {
        let t = time_ns(time);
        self.w
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: channel,
                    sequence: u32::try_from(seq).unwrap_or(u32::MAX),
                    log_time: t,
                    publish_time: t,
                },
                data,
            )
            .map_err(log_err)
    }

    fn put_fox<T: Encode>(&mut self, topic: &str, seq: usize, time: f64, msg: &T) -> Result<()> {
        let ch = self.fox_channel::<T>(topic)?;
        let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
        msg.encode(&mut buf)
            .map_err(|e| CoreError::Log(format!("encoding {topic}: {e}")))?;
        self.put(ch, seq, time, &buf)
    }
}

/// Which frames get their observation written.
fn observed_frames(ep: &Episode, which: ObservationFrames) -> Result<BTreeSet<usize>> {
    let present = ep
        .frames
        .iter()
        .enumerate()
        .filter(|(_, f)| f.observation.is_some())
        .map(|(i, _)| i);
    Ok(match which {
        ObservationFrames::All => present.collect(),
        ObservationFrames::None => BTreeSet::new(),
        ObservationFrames::Keyframes => {
            let mut keep: BTreeSet<usize> = keyframes_of(ep).into_iter().collect();
            if keep.is_empty() {
                keep.extend(ep.keyframes(&Default::default())?);
            }
            keep.insert(0);
            present.filter(|i| keep.contains(i)).collect()
        }
    })
}

pub(crate) fn keyframes_of(ep: &Episode) -> Vec<usize> {
    ep.events
        .iter()
        .filter_map(|e| match e {
            Event::Keyframe { frame } => Some(*frame),
            _ => None,
        })
        .collect()
}

fn metadata(ep: &Episode) -> Result<BTreeMap<String, String>> {
    let js = |v: serde_json::Value| v.to_string();
    let cameras: Vec<serde_json::Value> = ep
        .cameras
        .iter()
        .map(|c| {
            json!({
                "name": c.name, "width": c.width, "height": c.height,
                "intrinsics": c.intrinsics, "mount": c.mount, "mount_pose": pose_json(&c.mount_pose),
            })
        })
        .collect();
    let labels = serde_json::to_string(&ep.labels).map_err(|e| CoreError::Log(e.to_string()))?;
    let phases = serde_json::to_string(&ep.phases).map_err(|e| CoreError::Log(e.to_string()))?;
    Ok(BTreeMap::from([
        ("format_version".into(), FORMAT_VERSION.to_string()),
        ("task".into(), ep.task.clone()),
        ("seed".into(), ep.seed.to_string()),
        ("variation".into(), ep.variation.to_string()),
        ("success".into(), ep.success.to_string()),
        ("sim_version".into(), ep.sim_version.clone()),
        ("frames".into(), ep.frames.len().to_string()),
        ("keyframes".into(), js(json!(keyframes_of(ep)))),
        ("labels".into(), labels),
        ("phases".into(), phases),
        ("cameras".into(), js(json!(cameras))),
    ]))
}

/// Writes `ep` as MCAP into `w`; see [`super::write_episode`].
pub fn write_episode_to<W: Write + Seek>(ep: &Episode, w: W, opts: &WriteOptions) -> Result<W> {
    validate(ep)?;
    let observed = observed_frames(ep, opts.observations)?;
    let mut mopts = mcap::WriteOptions::new()
        .profile(PROFILE)
        .library(format!("taxpose-core {}", env!("CARGO_PKG_VERSION")))
        .chunk_size(Some(opts.chunk_size));
    mopts = match opts.compression_level {
        Some(level) => mopts
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(level)
            .compression_threads(0),
        None => mopts.compression(None),
    };
    let mut out = Out {
        w: mopts.create(w).map_err(log_err)?,
        schemas: HashMap::new(),
        channels: HashMap::new(),
    };

    out.w
        .write_metadata(&mcap::records::Metadata {
            name: METADATA_EPISODE.into(),
            metadata: metadata(ep)?,
        })
        .map_err(log_err)?;

    // Channels that every file has, in a fixed order so ids are stable.
    let s = out.schema(SCHEMA_FRAME, BINARY_ENCODING, FRAME_LAYOUT.as_bytes())?;
    let ch_frame = out.channel_with(s, TOPIC_FRAME, BINARY_ENCODING)?;
    let s = out.schema(SCHEMA_ACTION, BINARY_ENCODING, ACTION_LAYOUT.as_bytes())?;
    let ch_action = out.channel_with(s, TOPIC_ACTION, BINARY_ENCODING)?;
    let s = out.schema(
        SCHEMA_JOINT_STATE,
        "jsonschema",
        JOINT_STATE_SCHEMA.as_bytes(),
    )?;
    let ch_joints = out.channel_with(s, TOPIC_JOINT_STATES, "json")?;
    let s = out.schema(SCHEMA_EVENT, "jsonschema", EVENT_SCHEMA.as_bytes())?;
    let ch_events = out.channel_with(s, TOPIC_EVENTS, "json")?;
    out.fox_channel::<FrameTransforms>(TOPIC_TF)?;
    out.fox_channel::<PoseInFrame>(TOPIC_ACTION_POSE)?;
    out.fox_channel::<PointCloud>(TOPIC_POINTS)?;
    out.fox_channel::<SceneUpdate>(TOPIC_SCENE)?;

    let t0 = ep.frames.first().map_or(0.0, |f| f.time);
    let t_end = ep.frames.last().map_or(0.0, |f| f.time);
    let frame_time = |i: usize| ep.frames.get(i).map_or(t_end, |f| f.time);
    out.put_fox(TOPIC_SCENE, 0, t0, &scene_update(ep))?;

    // Actions and events go out at the frame they belong to (or at the end if beyond).
    let mut actions: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (k, a) in ep.actions.iter().enumerate() {
        actions
            .entry(a.frame.min(ep.frames.len()))
            .or_default()
            .push(k);
    }
    let mut events: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (k, e) in ep.events.iter().enumerate() {
        events
            .entry(e.frame().min(ep.frames.len()))
            .or_default()
            .push(k);
    }

    for i in 0..=ep.frames.len() {
        if let Some(f) = ep.frames.get(i) {
            let t = f.time;
            out.put(ch_frame, i, t, &encode_frame(i, f)?)?;
            let js = json!({
                "timestamp": {"sec": timestamp(t).sec(), "nsec": timestamp(t).nsec()},
                "frame": i,
                "name": JOINT_NAMES,
                "position": f.joint_positions,
                "velocity": f.joint_velocities,
                "finger_positions": f.finger_positions,
                "gripper_open": f.gripper_open,
            });
            out.put(ch_joints, i, t, js.to_string().as_bytes())?;

            let mut tf = vec![transform(t, TCP_FRAME, &f.gripper_pose)];
            tf.extend(f.link_poses.iter().map(|b| transform(t, &b.name, &b.pose)));
            tf.extend(
                f.object_poses
                    .iter()
                    .map(|b| transform(t, &b.name, &b.pose)),
            );
            let obs = f.observation.as_ref().filter(|_| observed.contains(&i));
            if let (Some(obs), true) = (obs, opts.images) {
                tf.extend(
                    obs.images
                        .iter()
                        .map(|img| transform(t, &camera_frame(&img.camera), &img.extrinsics)),
                );
            }
            out.put_fox(TOPIC_TF, i, t, &FrameTransforms { transforms: tf })?;

            if let Some(obs) = obs {
                out.put_fox(TOPIC_POINTS, i, t, &point_cloud(t, obs))?;
                if opts.images {
                    write_images(&mut out, i, t, obs)?;
                }
            }
        }
        for &k in actions.get(&i).map_or(&[][..], |v| v.as_slice()) {
            let a = &ep.actions[k];
            let t = frame_time(a.frame);
            out.put(ch_action, k, t, &encode_action(k, a))?;
            let msg = PoseInFrame {
                timestamp: Some(timestamp(t)),
                frame_id: WORLD.into(),
                pose: Some(fox_pose(&a.pose)),
            };
            out.put_fox(TOPIC_ACTION_POSE, k, t, &msg)?;
        }
        for &k in events.get(&i).map_or(&[][..], |v| v.as_slice()) {
            let e = &ep.events[k];
            let js = event_json(k, e).to_string();
            out.put(ch_events, k, frame_time(e.frame()), js.as_bytes())?;
        }
    }
    out.w.finish().map_err(log_err)?;
    Ok(out.w.into_inner())
}

fn write_images<W: Write + Seek>(
    out: &mut Out<W>,
    i: usize,
    t: f64,
    obs: &Observation,
) -> Result<()> {
    for img in &obs.images {
        let cam = &img.camera;
        out.put_fox(
            &camera_topic(cam, "calibration"),
            i,
            t,
            &calibration(t, img),
        )?;
        if !img.rgb.is_empty() {
            let msg = raw_image(t, img, "rgb8", 3, img.rgb.clone());
            out.put_fox(&camera_topic(cam, "rgb"), i, t, &msg)?;
        }
        if !img.depth.is_empty() {
            let data = img.depth.iter().flat_map(|v| v.to_le_bytes()).collect();
            let msg = raw_image(t, img, "32FC1", 4, data);
            out.put_fox(&camera_topic(cam, "depth"), i, t, &msg)?;
        }
        if !img.labels.is_empty() {
            let data = img.labels.iter().flat_map(|v| v.to_le_bytes()).collect();
            let msg = raw_image(t, img, "32SC1", 4, data);
            out.put_fox(&camera_topic(cam, "labels"), i, t, &msg)?;
        }
    }
    Ok(())
}
