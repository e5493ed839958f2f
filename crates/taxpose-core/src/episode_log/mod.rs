//! The episode log: one zstd-compressed MCAP file per episode (format in
//! `docs/episode-format.md`).
//!
//! * Exact state goes to our own binary channels `/taxsim/frame` and `/taxsim/action` (f64 bits
//!   as stored, so [`read_episode`] reproduces joint values and poses bit for bit); the label
//!   map, phases, cameras and scalars go to the `taxsim.episode` metadata record.
//! * Visualization channels use Foxglove's well-known protobuf schemas: `/tf`
//!   (`foxglove.FrameTransforms`), `/points` (`foxglove.PointCloud`), `/camera/{name}/*`
//!   (`foxglove.RawImage`, `foxglove.CameraCalibration`), `/scene` (`foxglove.SceneUpdate`),
//!   `/action_pose` (`foxglove.PoseInFrame`); `/joint_states` and `/events` are JSON.
//! * Log times are simulation time, so writing the same episode twice gives the same bytes.
//! * Truncated, corrupted or foreign files are [`CoreError::Log`] errors, never panics.
//!
//! ```
//! use taxpose_core::episode_log::{read_episode_bytes, write_episode_bytes, WriteOptions};
//! use taxpose_core::{Episode, Frame};
//!
//! let ep = Episode { task: "reach".into(), frames: vec![Frame::default(); 3], ..Default::default() };
//! let bytes = write_episode_bytes(&ep, &WriteOptions::default()).unwrap();
//! assert_eq!(read_episode_bytes(&bytes).unwrap(), ep);
//! assert!(read_episode_bytes(&bytes[..bytes.len() / 2]).is_err());
//! ```

mod reader;
mod records;
pub mod schema;
mod summary;
#[cfg(feature = "synthetic")]
mod synthetic;
mod writer;

use std::fs::File;
use std::io::{BufReader, BufWriter, Cursor, Write};
use std::path::Path;

use crate::episode::Episode;
use crate::error::{CoreError, Result};

pub use reader::read_episode_bytes;
pub use summary::{summarize_reader, EpisodeSummary};
#[cfg(feature = "synthetic")]
pub use synthetic::synthetic_episode;
pub use writer::write_episode_to;

/// Which frames get their observation (cloud and images) written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObservationFrames {
    /// Every frame that carries one.
    #[default]
    All,
    /// Frame 0 and the keyframes (the episode's keyframe events, or the RLBench rule with
    /// default parameters when it has none): what `keyframe_samples` needs.
    Keyframes,
    /// None: state, actions and events only.
    None,
}

/// The zstd level episodes are written with unless told otherwise: a pick_and_lift demo writes
/// in 29 ms instead of level 3's 41-47 ms, 4% larger.
pub const DEFAULT_COMPRESSION_LEVEL: u32 = 1;

/// How to write an episode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriteOptions {
    /// zstd level (1..=19, 0 for zstd's default), or `None` for uncompressed chunks; by
    /// default [`DEFAULT_COMPRESSION_LEVEL`].
    pub compression_level: Option<u32>,
    pub observations: ObservationFrames,
    /// Write the camera images of the observations written (the clouds are always written).
    pub images: bool,
    /// Uncompressed chunk size in bytes.
    pub chunk_size: u64,
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self {
            compression_level: Some(DEFAULT_COMPRESSION_LEVEL),
            observations: ObservationFrames::All,
            images: true,
            chunk_size: 4 << 20,
        }
    }
}

pub(crate) fn log_err(e: mcap::McapError) -> CoreError {
    CoreError::Log(format!("MCAP: {e}"))
}

pub(crate) fn mcap_err(e: mcap::McapError) -> CoreError {
    CoreError::Log(format!(
        "not a readable MCAP file (truncated, corrupted or not MCAP): {e}"
    ))
}

fn open_err(path: &Path, e: std::io::Error) -> CoreError {
    if e.kind() == std::io::ErrorKind::NotFound {
        CoreError::NotFound(path.display().to_string())
    } else {
        CoreError::Io(format!("{}: {e}", path.display()))
    }
}

/// Writes `episode` to `path` (created or truncated).
pub fn write_episode(episode: &Episode, path: impl AsRef<Path>, opts: &WriteOptions) -> Result<()> {
    let path = path.as_ref();
    let file = File::create(path).map_err(|e| open_err(path, e))?;
    let mut w = write_episode_to(episode, BufWriter::new(file), opts)?;
    w.flush()
        .map_err(|e| CoreError::Io(format!("{}: {e}", path.display())))
}

/// The MCAP bytes of `episode`.
pub fn write_episode_bytes(episode: &Episode, opts: &WriteOptions) -> Result<Vec<u8>> {
    Ok(write_episode_to(episode, Cursor::new(Vec::new()), opts)?.into_inner())
}

/// Reads an episode file written by [`write_episode`].
pub fn read_episode(path: impl AsRef<Path>) -> Result<Episode> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| open_err(path, e))?;
    read_episode_bytes(&bytes).map_err(|e| match e {
        CoreError::Log(m) => CoreError::Log(format!("{}: {m}", path.display())),
        other => other,
    })
}

/// Summary of an episode file (metadata and channel statistics; no message is decoded).
pub fn summarize(path: impl AsRef<Path>) -> Result<EpisodeSummary> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|e| open_err(path, e))?;
    summarize_reader(BufReader::new(file)).map_err(|e| match e {
        CoreError::Log(m) => CoreError::Log(format!("{}: {m}", path.display())),
        other => other,
    })
}

/// Summary of an episode held in memory.
pub fn summarize_bytes(bytes: &[u8]) -> Result<EpisodeSummary> {
    summarize_reader(Cursor::new(bytes))
}
