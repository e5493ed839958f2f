//! MCAP -> Episode. Every malformed input is an error, never a panic.
//!
//! This module walks the MCAP records and gathers each channel's messages by frame, then
//! assembles the episode; [`messages`] decodes the Foxglove and JSON messages themselves.

mod messages;

use std::collections::{BTreeMap, HashMap};

use foxglove::messages::{
    CameraCalibration, FrameTransforms, PointCloud as FoxCloud, RawImage, SceneUpdate,
};
use foxglove::Decode;
use serde_json::Value;

use self::messages::{assemble_image, parse_cloud, parse_event, parse_scene};
use super::mcap_err;
use super::records as rec;
use super::schema::*;
use crate::episode::{CameraConfig, Episode, Event, Frame, LabelInfo, Observation, SceneShape};
use crate::error::{CoreError, Result};
use crate::phase::PhaseSpec;
use crate::pointcloud::PointCloud;
use crate::se3::Pose;

fn bad(msg: impl Into<String>) -> CoreError {
    CoreError::Log(msg.into())
}

fn decode<T: Decode>(topic: &str, seq: u32, data: &[u8]) -> Result<T> {
    T::decode(data).map_err(|e| bad(format!("{topic} message {seq}: bad protobuf ({e})")))
}

#[derive(Default)]
struct PartialImage {
    calibration: Option<CameraCalibration>,
    rgb: Option<RawImage>,
    depth: Option<RawImage>,
    labels: Option<RawImage>,
}

#[derive(Default)]
struct State {
    schemas: HashMap<u16, String>,
    /// channel id -> (topic, schema name)
    channels: HashMap<u16, (String, String)>,
    meta: Option<BTreeMap<String, String>>,
    frames: BTreeMap<usize, Frame>,
    actions: BTreeMap<usize, crate::episode::Action>,
    events: BTreeMap<usize, Event>,
    clouds: BTreeMap<usize, PointCloud>,
    /// frame -> cameras in order of first appearance
    images: BTreeMap<usize, Vec<(String, PartialImage)>>,
    /// (frame, camera) -> camera-to-world pose from /tf
    camera_poses: HashMap<(usize, String), Pose>,
    scene: Option<Vec<SceneShape>>,
}

impl State {
    fn record(&mut self, opcode: u8, body: &[u8]) -> Result<()> {
        match opcode {
            rec::OP_SCHEMA => {
                let (id, name) = rec::schema(body)?;
                self.schemas.insert(id, name);
            }
            rec::OP_CHANNEL => {
                let c = rec::channel(body)?;
                let schema = if c.schema_id == 0 {
                    String::new()
                } else {
                    self.schemas.get(&c.schema_id).cloned().ok_or_else(|| {
                        bad(format!(
                            "channel {:?} refers to unknown schema {}",
                            c.topic, c.schema_id
                        ))
                    })?
                };
                self.channels.insert(c.id, (c.topic, schema));
            }
            rec::OP_METADATA => {
                let (name, map) = rec::metadata(body)?;
                if name == METADATA_EPISODE {
                    if self.meta.is_some() {
                        return Err(bad("two taxsim.episode metadata records"));
                    }
                    self.meta = Some(map);
                }
            }
            rec::OP_MESSAGE => {
                let (ch, seq, _, data) = rec::message(body)?;
                let (topic, schema) = self
                    .channels
                    .get(&ch)
                    .cloned()
                    .ok_or_else(|| bad(format!("message on unknown channel {ch}")))?;
                self.message(&topic, &schema, seq, data)?;
            }
            _ => {}
        }
        Ok(())
    }

    fn message(&mut self, topic: &str, schema: &str, seq: u32, data: &[u8]) -> Result<()> {
        let frame = seq as usize;
        match topic {
            TOPIC_FRAME => {
                expect_schema(topic, schema, SCHEMA_FRAME)?;
                let (i, f) = decode_frame(data)?;
                if self.frames.insert(i, f).is_some() {
                    return Err(bad(format!("frame {i} recorded twice")));
                }
            }
            TOPIC_ACTION => {
                expect_schema(topic, schema, SCHEMA_ACTION)?;
                let (i, a) = decode_action(data)?;
                if self.actions.insert(i, a).is_some() {
                    return Err(bad(format!("action {i} recorded twice")));
                }
            }
            TOPIC_EVENTS => {
                expect_schema(topic, schema, SCHEMA_EVENT)?;
                let (i, e) = parse_event(data)?;
                if self.events.insert(i, e).is_some() {
                    return Err(bad(format!("event {i} recorded twice")));
                }
            }
            TOPIC_POINTS => {
                let msg: FoxCloud = decode(topic, seq, data)?;
                if self
                    .clouds
                    .insert(frame, parse_cloud(&msg, frame)?)
                    .is_some()
                {
                    return Err(bad(format!("two point clouds at frame {frame}")));
                }
            }
            TOPIC_TF => {
                let msg: FrameTransforms = decode(topic, seq, data)?;
                for t in msg.transforms {
                    if let Some(cam) = t.child_frame_id.strip_prefix("camera/") {
                        let (Some(p), Some(q)) = (t.translation, t.rotation) else {
                            return Err(bad(format!("/tf {frame}: camera transform without pose")));
                        };
                        let pose = pose_from_parts([p.x, p.y, p.z], [q.x, q.y, q.z, q.w]);
                        self.camera_poses.insert((frame, cam.to_owned()), pose);
                    }
                }
            }
            TOPIC_SCENE => {
                let msg: SceneUpdate = decode(topic, seq, data)?;
                self.scene = Some(parse_scene(msg)?);
            }
            _ => {
                if let Some(rest) = topic.strip_prefix("/camera/") {
                    if let Some((cam, what)) = rest.split_once('/') {
                        self.image(cam, what, frame, seq, topic, data)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn image(
        &mut self,
        cam: &str,
        what: &str,
        frame: usize,
        seq: u32,
        topic: &str,
        data: &[u8],
    ) -> Result<()> {
        let cams = self.images.entry(frame).or_default();
        let idx = match cams.iter().position(|(c, _)| c == cam) {
            Some(i) => i,
            None => {
                cams.push((cam.to_owned(), PartialImage::default()));
                cams.len() - 1
            }
        };
        let p = &mut cams[idx].1;
        let dup = match what {
            "calibration" => p.calibration.replace(decode(topic, seq, data)?).is_some(),
            "rgb" => p.rgb.replace(decode(topic, seq, data)?).is_some(),
            "depth" => p.depth.replace(decode(topic, seq, data)?).is_some(),
            "labels" => p.labels.replace(decode(topic, seq, data)?).is_some(),
            _ => false,
        };
        if dup {
            return Err(bad(format!("{topic}: two messages for frame {frame}")));
        }
        Ok(())
    }
}

fn expect_schema(topic: &str, got: &str, want: &str) -> Result<()> {
    if got != want {
        return Err(bad(format!(
            "{topic} has schema {got:?}, expected {want:?}"
        )));
    }
    Ok(())
}

fn meta_str<'a>(m: &'a BTreeMap<String, String>, key: &str) -> Result<&'a str> {
    m.get(key)
        .map(String::as_str)
        .ok_or_else(|| bad(format!("taxsim.episode metadata has no {key:?}")))
}

fn meta_parse<T: std::str::FromStr>(m: &BTreeMap<String, String>, key: &str) -> Result<T> {
    let s = meta_str(m, key)?;
    s.parse()
        .map_err(|_| bad(format!("taxsim.episode metadata: bad {key:?} value {s:?}")))
}

fn meta_json<T: serde::de::DeserializeOwned>(m: &BTreeMap<String, String>, key: &str) -> Result<T> {
    serde_json::from_str(meta_str(m, key)?)
        .map_err(|e| bad(format!("taxsim.episode metadata: bad {key:?} ({e})")))
}

fn json_pose(v: &Value) -> Option<Pose> {
    let arr = |k: &str, n: usize| -> Option<Vec<f64>> {
        let a = v.get(k)?.as_array()?;
        (a.len() == n).then_some(())?;
        a.iter().map(Value::as_f64).collect()
    };
    let (t, q) = (arr("t", 3)?, arr("q", 4)?);
    Some(pose_from_parts(
        [t[0], t[1], t[2]],
        [q[0], q[1], q[2], q[3]],
    ))
}

fn parse_cameras(m: &BTreeMap<String, String>) -> Result<Vec<CameraConfig>> {
    let v: Vec<Value> = meta_json(m, "cameras")?;
    v.iter()
        .map(|c| {
            let err = || bad(format!("taxsim.episode metadata: bad camera {c}"));
            let u32_of = |k: &str| {
                c.get(k)
                    .and_then(Value::as_u64)
                    .and_then(|x| u32::try_from(x).ok())
            };
            let s = |k: &str| c.get(k).and_then(Value::as_str).map(str::to_owned);
            let k: Vec<f64> = c
                .get("intrinsics")
                .and_then(Value::as_array)
                .map(|a| a.iter().filter_map(Value::as_f64).collect())
                .unwrap_or_default();
            Ok(CameraConfig {
                name: s("name").ok_or_else(err)?,
                width: u32_of("width").ok_or_else(err)?,
                height: u32_of("height").ok_or_else(err)?,
                intrinsics: k.try_into().map_err(|_| err())?,
                mount: s("mount").ok_or_else(err)?,
                mount_pose: c.get("mount_pose").and_then(json_pose).ok_or_else(err)?,
            })
        })
        .collect()
}

/// Largest expansion zstd can achieve (an RLE block of 128 KiB from a few bytes).
const MAX_ZSTD_RATIO: usize = 1 << 15;
/// Largest record accepted (no writer of ours comes near).
const MAX_RECORD_BYTES: usize = 1 << 31;

/// Parses an MCAP episode held in memory.
///
/// Records are limited to what the file's size can decompress to, so a corrupted length field
/// is an error rather than a huge allocation.
pub fn read_episode_bytes(bytes: &[u8]) -> Result<Episode> {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let limit = bytes
        .len()
        .saturating_mul(MAX_ZSTD_RATIO)
        .saturating_add(1 << 20)
        .min(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(limit)
            .with_validate_chunk_crcs(true)
            .with_validate_data_section_crc(true),
    );
    let mut st = State::default();
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event.map_err(mcap_err)? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { data, opcode } => st.record(opcode, data)?,
        }
    }
    assemble(st)
}

fn assemble(st: State) -> Result<Episode> {
    let m = st.meta.as_ref().ok_or_else(|| {
        bad("not a taxsim episode: the MCAP file has no \"taxsim.episode\" metadata record")
    })?;
    let version: u32 = meta_parse(m, "format_version")?;
    if version != FORMAT_VERSION {
        return Err(bad(format!(
            "episode format version {version} is not supported (this reader knows {FORMAT_VERSION})"
        )));
    }
    let n: usize = meta_parse(m, "frames")?;
    if st.frames.len() != n || st.frames.keys().next_back().is_some_and(|&k| k + 1 != n) {
        return Err(bad(format!(
            "metadata says {n} frames but {} {TOPIC_FRAME} messages with indices 0..{n} were found \
             (truncated or corrupted file?)",
            st.frames.len()
        )));
    }
    let labels: Vec<LabelInfo> = meta_json(m, "labels")?;
    let phases: Vec<PhaseSpec> = meta_json(m, "phases")?;
    let cameras = parse_cameras(m)?;
    let mut images = st.images;
    let mut camera_poses = st.camera_poses;
    let mut clouds = st.clouds;
    if let Some((&k, _)) = images.iter().find(|(k, _)| !clouds.contains_key(k)) {
        return Err(bad(format!("frame {k} has images but no /points message")));
    }
    if let Some(&k) = clouds.keys().find(|&&k| k >= n) {
        return Err(bad(format!(
            "/points message for frame {k} beyond the {n} frames"
        )));
    }
    let mut frames = Vec::with_capacity(n);
    for (i, mut f) in st.frames {
        if let Some(cloud) = clouds.remove(&i) {
            let imgs = images
                .remove(&i)
                .unwrap_or_default()
                .into_iter()
                .map(|(cam, p)| {
                    let pose = camera_poses.remove(&(i, cam.clone()));
                    assemble_image(i, cam, p, pose)
                })
                .collect::<Result<Vec<_>>>()?;
            f.observation = Some(Observation {
                cloud,
                images: imgs,
            });
        }
        frames.push(f);
    }
    let check_dense = |what: &str, keys: Vec<usize>| -> Result<()> {
        match keys.iter().enumerate().find(|(i, k)| *i != **k) {
            Some((i, _)) => Err(bad(format!("{what} {i} is missing"))),
            None => Ok(()),
        }
    };
    check_dense("action", st.actions.keys().copied().collect())?;
    check_dense("event", st.events.keys().copied().collect())?;
    Ok(Episode {
        task: meta_str(m, "task")?.to_owned(),
        seed: meta_parse(m, "seed")?,
        variation: meta_parse(m, "variation")?,
        success: meta_parse(m, "success")?,
        labels,
        phases,
        frames,
        actions: st.actions.into_values().collect(),
        events: st.events.into_values().collect(),
        scene: st.scene.unwrap_or_default(),
        cameras,
        sim_version: meta_str(m, "sim_version")?.to_owned(),
    })
}
