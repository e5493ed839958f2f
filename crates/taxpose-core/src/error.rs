//! The one error type of the crate.

use thiserror::Error;

/// Everything that can go wrong in taxpose-core. Messages name the offending input so that a
/// Python user reading the `ValueError` knows what to fix.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CoreError {
    /// Two arrays that must have the same length do not.
    #[error("length mismatch: {what} ({left} vs {right})")]
    LengthMismatch {
        what: &'static str,
        left: usize,
        right: usize,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    /// An input that must not be empty is empty.
    #[error("empty input: {0}")]
    Empty(&'static str),
    /// A numeric parameter is outside its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter { name: &'static str, reason: String },
    /// Fewer samples were requested than the input can provide.
    #[error("cannot sample {requested} points from a cloud of {available}")]
    NotEnoughPoints { requested: usize, available: usize },
    /// Procrustes input does not determine a unique rotation.
    #[error("degenerate Procrustes problem: {0}")]
    Degenerate(String),
    /// An episode or phase description is inconsistent.
    #[error("invalid episode: {0}")]
    InvalidEpisode(String),
    /// A k-d tree could not be built.
    #[error("spatial index: {0}")]
    Index(String),
    /// An episode log (MCAP) could not be written or read: truncated, corrupted, foreign or
    /// inconsistent.
    #[error("episode log: {0}")]
    Log(String),
    /// A file could not be opened, read or written.
    #[error("I/O error: {0}")]
    Io(String),
    /// A file does not exist.
    #[error("file not found: {0}")]
    NotFound(String),
}

/// Result alias used throughout the crate.
pub type Result<T> = std::result::Result<T, CoreError>;

pub(crate) fn ensure_finite3<T: Copy + Into<f64>>(
    pts: &[[T; 3]],
    what: &'static str,
) -> Result<()> {
    if pts
        .iter()
        .any(|p| !(p[0].into().is_finite() && p[1].into().is_finite() && p[2].into().is_finite()))
    {
        return Err(CoreError::NonFinite(what));
    }
    Ok(())
}
