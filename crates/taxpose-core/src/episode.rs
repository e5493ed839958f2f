//! The in-memory episode: what a demo or a rollout recorded, frame by frame.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::keyframe::{detect_keyframes, KeyframeParams};
use crate::phase::PhaseSpec;
use crate::pointcloud::PointCloud;
use crate::se3::Pose;

/// Number of arm joints of the Panda.
pub const ARM_DOF: usize = 7;

/// What a segmentation label stands for; it decides which points go into action and anchor
/// clouds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LabelKind {
    /// Table, floor, walls: never part of an action or anchor cloud.
    Background,
    /// Panda links 0-6: removed from the anchor.
    RobotArm,
    /// Hand, fingers and the link-7 collar (it breaks the gripper's symmetry, as the authors
    /// note): the action cloud of every phase.
    Gripper,
    /// Everything else: task objects and distractors.
    Object,
}

/// One entry of the label map: an integer label, its body name and what it is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LabelInfo {
    pub id: i32,
    pub name: String,
    pub kind: LabelKind,
    pub graspable: bool,
}

/// One camera image with its calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraImage {
    pub camera: String,
    pub width: u32,
    pub height: u32,
    /// Row-major RGB8.
    pub rgb: Vec<u8>,
    /// Planar depth in metres; 0 where nothing was hit.
    pub depth: Vec<f32>,
    /// Per-pixel segmentation label; -1 where nothing was hit.
    pub labels: Vec<i32>,
    /// fx, fy, cx, cy in pixels.
    pub intrinsics: [f64; 4],
    /// Camera-to-world pose (x right, y down, z forward).
    pub extrinsics: Pose,
}

/// What the cameras saw at one frame: the fused world-frame cloud and, optionally, the images.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Observation {
    pub cloud: PointCloud,
    pub images: Vec<CameraImage>,
}

/// How one camera is set up: resolution, pinhole intrinsics and where it is mounted.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraConfig {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// fx, fy, cx, cy in pixels.
    pub intrinsics: [f64; 4],
    /// Body the camera is attached to (`"world"` for fixed cameras, a link name for the wrist).
    pub mount: String,
    /// Camera pose in the mount's frame (x right, y down, z forward).
    pub mount_pose: Pose,
}

/// Geometry of one primitive shape of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// Full edge lengths along x, y, z (m).
    Box {
        size: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    /// Axis along the shape's local z.
    Cylinder {
        radius: f64,
        length: f64,
    },
}

/// One primitive shape of the scene, for visualization (Foxglove `SceneUpdate`).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneShape {
    /// Unique entity id, e.g. `"table"` or `"cup/body"`.
    pub name: String,
    /// Frame the shape moves with: `"world"` for fixed geometry, otherwise the name of a body in
    /// [`Frame::object_poses`] or [`Frame::link_poses`].
    pub frame: String,
    /// Shape pose in `frame`.
    pub pose: Pose,
    pub geometry: Geometry,
    /// Linear RGBA in 0..1.
    pub color: [f32; 4],
}

/// Something that happened during an episode, recorded as it happened.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Event {
    /// The frame is a keyframe (the recorder's own rule, usually RLBench's).
    Keyframe { frame: usize },
    /// The gripper closed on `object`.
    Grasp { frame: usize, object: String },
    /// The gripper let go of `object`.
    Release { frame: usize, object: String },
    /// The task's success condition first held.
    Success { frame: usize },
}

impl Event {
    /// Frame index at which the event happened.
    pub fn frame(&self) -> usize {
        match self {
            Event::Keyframe { frame }
            | Event::Grasp { frame, .. }
            | Event::Release { frame, .. }
            | Event::Success { frame } => *frame,
        }
    }
}

/// The pose of a named body at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyPose {
    pub name: String,
    pub pose: Pose,
}

/// One recorded control step.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulation time in seconds.
    pub time: f64,
    pub joint_positions: [f64; ARM_DOF],
    pub joint_velocities: [f64; ARM_DOF],
    /// Finger joint positions (m), 0 closed to 0.04 open.
    pub finger_positions: [f64; 2],
    pub gripper_open: bool,
    /// TCP pose in the world frame.
    pub gripper_pose: Pose,
    /// Poses of the movable task bodies.
    pub object_poses: Vec<BodyPose>,
    /// World poses of the robot's links (for visualization; may be empty).
    pub link_poses: Vec<BodyPose>,
    pub observation: Option<Observation>,
}

impl Default for Frame {
    fn default() -> Self {
        Self {
            time: 0.0,
            joint_positions: [0.0; ARM_DOF],
            joint_velocities: [0.0; ARM_DOF],
            finger_positions: [0.0; 2],
            gripper_open: true,
            gripper_pose: Pose::identity(),
            object_poses: Vec::new(),
            link_poses: Vec::new(),
            observation: None,
        }
    }
}

/// A commanded action: a TCP pose, the gripper state after reaching it, and the planning flag.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// Frame index at which the action was issued.
    pub frame: usize,
    pub pose: Pose,
    pub gripper_open: bool,
    pub ignore_collisions: bool,
}

/// A whole demonstration or rollout.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Episode {
    pub task: String,
    pub seed: u64,
    pub variation: u32,
    pub success: bool,
    pub labels: Vec<LabelInfo>,
    pub phases: Vec<PhaseSpec>,
    pub frames: Vec<Frame>,
    pub actions: Vec<Action>,
    /// Keyframes, grasps, releases and success, in the order they happened.
    pub events: Vec<Event>,
    /// Primitive shapes of the scene (visualization only).
    pub scene: Vec<SceneShape>,
    /// The cameras' set-up.
    pub cameras: Vec<CameraConfig>,
    /// Version of the simulator that recorded the episode (empty if unknown).
    pub sim_version: String,
}

impl Episode {
    /// Label ids of one kind.
    pub fn labels_of_kind(&self, kind: LabelKind) -> Vec<i32> {
        labels_of_kind(&self.labels, kind)
    }

    /// Label ids of the named bodies; an unknown name is an error that lists the known ones.
    pub fn label_ids(&self, names: &[String]) -> Result<Vec<i32>> {
        label_ids(&self.labels, names)
    }

    /// The keyframes the recorder chose (its keyframe events, in frame order, deduplicated), or
    /// `None` when it recorded none.
    pub fn recorded_keyframes(&self) -> Option<Vec<usize>> {
        let mut kf: Vec<usize> = self
            .events
            .iter()
            .filter_map(|e| match e {
                Event::Keyframe { frame } => Some(*frame),
                _ => None,
            })
            .collect();
        kf.sort_unstable();
        kf.dedup();
        (!kf.is_empty()).then_some(kf)
    }

    /// Keyframes of the recorded frames under `params` (recomputed, whatever was recorded).
    pub fn keyframes(&self, params: &KeyframeParams) -> Result<Vec<usize>> {
        let vel: Vec<f64> = self
            .frames
            .iter()
            .flat_map(|f| f.joint_velocities)
            .collect();
        let open: Vec<bool> = self.frames.iter().map(|f| f.gripper_open).collect();
        detect_keyframes(&vel, ARM_DOF, &open, params)
    }
}

/// Label ids of one kind in a label map.
pub fn labels_of_kind(labels: &[LabelInfo], kind: LabelKind) -> Vec<i32> {
    labels
        .iter()
        .filter(|l| l.kind == kind)
        .map(|l| l.id)
        .collect()
}

/// Label ids of the named bodies of a label map; an unknown name is an error that lists the
/// known ones.
pub fn label_ids(labels: &[LabelInfo], names: &[String]) -> Result<Vec<i32>> {
    names
        .iter()
        .map(|n| {
            labels
                .iter()
                .find(|l| &l.name == n)
                .map(|l| l.id)
                .ok_or_else(|| {
                    let known: BTreeSet<&str> = labels.iter().map(|l| l.name.as_str()).collect();
                    CoreError::InvalidEpisode(format!("no label named {n:?}; labels are {known:?}"))
                })
        })
        .collect()
}
