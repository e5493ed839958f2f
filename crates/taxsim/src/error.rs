//! Errors of the simulator.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum SimError {
    #[error("unknown task {name:?}; available tasks: {available}")]
    UnknownTask { name: String, available: String },
    #[error("robot model: {0}")]
    Robot(String),
    #[error("scene: {0}")]
    Scene(String),
    #[error("invalid action: {0}")]
    InvalidAction(String),
    #[error("episode: {0}")]
    Episode(String),
    #[error(transparent)]
    Planner(#[from] planner::PlannerError),
    #[error(transparent)]
    Core(#[from] taxpose_core::CoreError),
    #[error("I/O: {0}")]
    Io(#[from] std::io::Error),
}

pub type SimResult<T> = Result<T, SimError>;
