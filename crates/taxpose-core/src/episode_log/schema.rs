//! Channel names, schema names and our own lossless encodings (see `docs/episode-format.md`).
//!
//! The Foxglove channels (`/tf`, `/points`, `/camera/*`, `/scene`, `/action_pose`) use the
//! well-known protobuf schemas of the `foxglove` crate. Exact state lives in two channels of our
//! own with a little-endian binary layout (`taxsim.Frame`, `taxsim.Action`): f64 values are
//! stored as their IEEE-754 bits, so a read reproduces them bit for bit (NaN included), which
//! JSON cannot promise. `/joint_states` and `/events` are JSON with a JSON Schema so that
//! Foxglove can plot and list them.

use crate::episode::{Action, BodyPose, Frame, ARM_DOF};
use crate::error::{CoreError, Result};
use crate::se3::Pose;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};

/// Version of the layout described here; stored in the `taxsim.episode` metadata record.
pub const FORMAT_VERSION: u32 = 1;
/// Profile string of the MCAP header.
pub const PROFILE: &str = "taxsim";

pub const TOPIC_FRAME: &str = "/taxsim/frame";
pub const TOPIC_ACTION: &str = "/taxsim/action";
pub const TOPIC_JOINT_STATES: &str = "/joint_states";
pub const TOPIC_TF: &str = "/tf";
pub const TOPIC_ACTION_POSE: &str = "/action_pose";
pub const TOPIC_POINTS: &str = "/points";
pub const TOPIC_SCENE: &str = "/scene";
pub const TOPIC_EVENTS: &str = "/events";

/// `/camera/{name}/{rgb,depth,labels,calibration}`.
pub fn camera_topic(camera: &str, what: &str) -> String {
    format!("/camera/{camera}/{what}")
}

/// tf frame of a camera's optical frame.
pub fn camera_frame(camera: &str) -> String {
    format!("camera/{camera}")
}

/// Root tf frame.
pub const WORLD: &str = "world";
/// tf frame of the TCP (`Frame::gripper_pose`).
pub const TCP_FRAME: &str = "tcp";

pub const SCHEMA_FRAME: &str = "taxsim.Frame";
pub const SCHEMA_ACTION: &str = "taxsim.Action";
pub const SCHEMA_JOINT_STATE: &str = "taxsim.JointState";
pub const SCHEMA_EVENT: &str = "taxsim.Event";
/// Schema and message encoding of our binary channels.
pub const BINARY_ENCODING: &str = "x-taxsim-le";

/// Name of the metadata record with the episode's scalar fields, label map, phases and cameras.
pub const METADATA_EPISODE: &str = "taxsim.episode";

/// Panda arm joint names, in `joint_positions` order.
pub const JOINT_NAMES: [&str; ARM_DOF] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// Schema data of `taxsim.Frame` (a description of the layout, for humans and other readers).
pub const FRAME_LAYOUT: &str = "taxsim.Frame v1, little-endian:
u64 frame index | f64 time (s) | f64[7] joint_positions | f64[7] joint_velocities |
f64[2] finger_positions | u8 gripper_open (0/1) | pose gripper_pose |
u32 n_objects, n_objects x body | u32 n_links, n_links x body
pose = f64[7] tx ty tz qx qy qz qw (unit quaternion as stored)
body = u16 name length, name (UTF-8), pose
";

/// Schema data of `taxsim.Action`.
pub const ACTION_LAYOUT: &str = "taxsim.Action v1, little-endian:
u64 action index | u64 frame index | pose | u8 gripper_open (0/1) | u8 ignore_collisions (0/1)
pose = f64[7] tx ty tz qx qy qz qw (unit quaternion as stored)
";

pub const JOINT_STATE_SCHEMA: &str = r#"{
  "title": "taxsim.JointState",
  "type": "object",
  "properties": {
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
    "frame": {"type": "integer"},
    "name": {"type": "array", "items": {"type": "string"}},
    "position": {"type": "array", "items": {"type": "number"}},
    "velocity": {"type": "array", "items": {"type": "number"}},
    "finger_positions": {"type": "array", "items": {"type": "number"}},
    "gripper_open": {"type": "boolean"}
  }
}"#;

pub const EVENT_SCHEMA: &str = r#"{
  "title": "taxsim.Event",
  "type": "object",
  "properties": {
    "frame": {"type": "integer"},
    "kind": {"type": "string", "enum": ["keyframe", "grasp", "release", "success"]},
    "object": {"type": "string"}
  },
  "required": ["frame", "kind"]
}"#;

// ---------------------------------------------------------------------------------------------
// Binary encoding.

fn put_f64s(buf: &mut Vec<u8>, v: &[f64]) {
    for x in v {
        buf.extend_from_slice(&x.to_le_bytes());
    }
}

fn put_pose(buf: &mut Vec<u8>, p: &Pose) {
    let t = p.translation.vector;
    let q = p.rotation.coords; // i j k w
    put_f64s(buf, &[t.x, t.y, t.z, q[0], q[1], q[2], q[3]]);
}

fn put_bodies(buf: &mut Vec<u8>, bodies: &[BodyPose]) -> Result<()> {
    let n = u32::try_from(bodies.len()).map_err(|_| CoreError::Log("too many bodies".into()))?;
    buf.extend_from_slice(&n.to_le_bytes());
    for b in bodies {
        let len = u16::try_from(b.name.len()).map_err(|_| {
            CoreError::Log(format!(
                "body name longer than 65535 bytes: {:.40}...",
                b.name
            ))
        })?;
        buf.extend_from_slice(&len.to_le_bytes());
        buf.extend_from_slice(b.name.as_bytes());
        put_pose(buf, &b.pose);
    }
    Ok(())
}

/// `taxsim.Frame` bytes of frame `index` (the observation is not part of it).
pub fn encode_frame(index: usize, f: &Frame) -> Result<Vec<u8>> {
    let mut buf = Vec::with_capacity(256 + 70 * (f.object_poses.len() + f.link_poses.len()));
    buf.extend_from_slice(&(index as u64).to_le_bytes());
    put_f64s(&mut buf, &[f.time]);
    put_f64s(&mut buf, &f.joint_positions);
    put_f64s(&mut buf, &f.joint_velocities);
    put_f64s(&mut buf, &f.finger_positions);
    buf.push(u8::from(f.gripper_open));
    put_pose(&mut buf, &f.gripper_pose);
    put_bodies(&mut buf, &f.object_poses)?;
    put_bodies(&mut buf, &f.link_poses)?;
    Ok(buf)
}

/// `taxsim.Action` bytes of action `index`.
pub fn encode_action(index: usize, a: &Action) -> Vec<u8> {
    let mut buf = Vec::with_capacity(74);
    buf.extend_from_slice(&(index as u64).to_le_bytes());
    buf.extend_from_slice(&(a.frame as u64).to_le_bytes());
    put_pose(&mut buf, &a.pose);
    buf.push(u8::from(a.gripper_open));
    buf.push(u8::from(a.ignore_collisions));
    buf
}

/// Bounds-checked little-endian reader over one message.
struct Cursor<'a> {
    buf: &'a [u8],
    what: &'static str,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.buf.len() < n {
            return Err(CoreError::Log(format!(
                "{} message is truncated (needs {n} more bytes, has {})",
                self.what,
                self.buf.len()
            )));
        }
        let (head, rest) = self.buf.split_at(n);
        self.buf = rest;
        Ok(head)
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn bool(&mut self) -> Result<bool> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(CoreError::Log(format!(
                "{} message: boolean byte is {v}, expected 0 or 1",
                self.what
            ))),
        }
    }
    fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().expect("2 bytes"),
        ))
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn usize(&mut self) -> Result<usize> {
        let v = self.u64()?;
        usize::try_from(v)
            .map_err(|_| CoreError::Log(format!("{}: index {v} too large", self.what)))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn f64s<const N: usize>(&mut self) -> Result<[f64; N]> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }
    fn pose(&mut self) -> Result<Pose> {
        let v: [f64; 7] = self.f64s()?;
        Ok(pose_from_parts(
            [v[0], v[1], v[2]],
            [v[3], v[4], v[5], v[6]],
        ))
    }
    fn bodies(&mut self) -> Result<Vec<BodyPose>> {
        let n = self.u32()? as usize;
        // Each body needs at least 58 bytes: refuse counts the message cannot hold.
        if n > self.buf.len() / 58 {
            return Err(CoreError::Log(format!(
                "{} message claims {n} bodies but has {} bytes left",
                self.what,
                self.buf.len()
            )));
        }
        (0..n)
            .map(|_| {
                let len = self.u16()? as usize;
                let name = std::str::from_utf8(self.take(len)?)
                    .map_err(|_| {
                        CoreError::Log(format!("{} message: body name is not UTF-8", self.what))
                    })?
                    .to_owned();
                Ok(BodyPose {
                    name,
                    pose: self.pose()?,
                })
            })
            .collect()
    }
    fn finish(&self) -> Result<()> {
        if self.buf.is_empty() {
            Ok(())
        } else {
            Err(CoreError::Log(format!(
                "{} message has {} trailing bytes",
                self.what,
                self.buf.len()
            )))
        }
    }
}

/// A pose from translation and quaternion coordinates (x, y, z, w) exactly as stored; no
/// renormalization, so a round trip is bit-exact.
pub fn pose_from_parts(t: [f64; 3], q_xyzw: [f64; 4]) -> Pose {
    Pose::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::new_unchecked(Quaternion::new(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2])),
    )
}

/// Translation and quaternion (x, y, z, w) of a pose, as stored.
pub fn pose_parts(p: &Pose) -> ([f64; 3], [f64; 4]) {
    let t = p.translation.vector;
    let q = p.rotation.coords;
    ([t.x, t.y, t.z], [q[0], q[1], q[2], q[3]])
}

/// Decodes a `taxsim.Frame` message: (frame index, frame without observation).
pub fn decode_frame(bytes: &[u8]) -> Result<(usize, Frame)> {
    let mut c = Cursor {
        buf: bytes,
        what: SCHEMA_FRAME,
    };
    let index = c.usize()?;
    let frame = Frame {
        time: c.f64()?,
        joint_positions: c.f64s()?,
        joint_velocities: c.f64s()?,
        finger_positions: c.f64s()?,
        gripper_open: c.bool()?,
        gripper_pose: c.pose()?,
        object_poses: c.bodies()?,
        link_poses: c.bodies()?,
        observation: None,
    };
    c.finish()?;
    Ok((index, frame))
}

/// Decodes a `taxsim.Action` message: (action index, action).
pub fn decode_action(bytes: &[u8]) -> Result<(usize, Action)> {
    let mut c = Cursor {
        buf: bytes,
        what: SCHEMA_ACTION,
    };
    let index = c.usize()?;
    let action = Action {
        frame: c.usize()?,
        pose: c.pose()?,
        gripper_open: c.bool()?,
        ignore_collisions: c.bool()?,
    };
    c.finish()?;
    Ok((index, action))
}

/// Simulation time (s) as MCAP nanoseconds: rounded, negative and NaN clamp to 0.
pub fn time_ns(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        // `as` saturates at u64::MAX.
        (t * 1e9).round() as u64
    } else {
        0
    }
}

/// Foxglove timestamp of simulation time `t` (s).
pub fn timestamp(t: f64) -> foxglove::messages::Timestamp {
    let ns = time_ns(t);
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    foxglove::messages::Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}
