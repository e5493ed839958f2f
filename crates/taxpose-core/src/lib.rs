//! # taxpose-core
//!
//! The geometry and data layer of taxpolicy: no physics, no planner, no Python.
//!
//! * [`pointcloud`]: [`PointCloud`] (f32 xyz, u8 rgb, i32 labels), transforms, label selection,
//!   cropping, concatenation.
//! * [`sampling`]: seeded farthest point sampling and voxel down-sampling (indices).
//! * [`neighbors`]: radius outlier removal and the static kNN graph (kiddo k-d tree).
//! * [`procrustes`](mod@procrustes): weighted, reflection-safe Kabsch in f64, batched, and TAX-Pose's two-way solve.
//! * [`se3`]: pose conversions, composition, errors and the cross-pose `T* = T_{h+1} T_h^-1`.
//! * [`keyframe`]: RLBench keypoint discovery (and the authors' pregrasp variant).
//! * [`phase`], [`episode`], [`dataset`]: task phases, recorded episodes and per-phase samples.
//! * [`episode_log`]: the MCAP episode log (writer, reader, summary).
//!
//! ```
//! use nalgebra::{Isometry3, Point3, Vector3};
//! use taxpose_core::{farthest_point_sample, procrustes};
//!
//! let src: Vec<[f64; 3]> = (0..50)
//!     .map(|i| { let t = i as f64 * 0.3; [t.sin(), t.cos(), 0.1 * t] })
//!     .collect();
//! let truth = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.2, 0.4, -0.1));
//! let dst: Vec<[f64; 3]> = src
//!     .iter()
//!     .map(|p| { let q = truth * Point3::new(p[0], p[1], p[2]); [q.x, q.y, q.z] })
//!     .collect();
//! let est = procrustes(&src, &dst, None).unwrap();
//! assert!((est.translation.vector - truth.translation.vector).norm() < 1e-9);
//!
//! let pts: Vec<[f32; 3]> = src.iter().map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]).collect();
//! let idx = farthest_point_sample(&pts, 8, 0).unwrap();
//! assert_eq!(idx.len(), 8);
//! ```

pub mod dataset;
pub mod episode;
pub mod episode_log;
pub mod error;
pub mod fps;
pub mod keyframe;
pub mod neighbors;
pub mod phase;
pub mod pointcloud;
pub mod procrustes;
pub mod sampling;
pub mod se3;

pub use dataset::{
    keyframe_samples, keyframe_samples_with, split_action_anchor, ActionPlacement, PhaseSample,
    SampleOptions, SplitLabels,
};
pub use episode::{
    Action, BodyPose, CameraImage, Episode, Frame, LabelInfo, LabelKind, Observation,
};
pub use episode::{CameraConfig, Event, Geometry, SceneShape};
pub use episode_log::{read_episode, summarize, write_episode, EpisodeSummary, WriteOptions};
pub use error::{CoreError, Result};
pub use fps::farthest_point_sample;
pub use keyframe::{detect_keyframes, KeyframeParams, KeyframeVariant};
pub use neighbors::{knn, remove_outliers};
pub use phase::{GoalSymmetry, PhaseSpec};
pub use pointcloud::PointCloud;
pub use procrustes::{
    procrustes, procrustes_batch, procrustes_batch_flat, two_way_procrustes, Coordinate,
};
pub use sampling::{downsample, voxel_downsample, DownsampleParams};
pub use se3::{cross_pose, Pose};
