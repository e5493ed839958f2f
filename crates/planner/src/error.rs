//! Error types: [`PlannerError`] for bad input or bad models, [`PlanFailure`] for
//! planning problems that are an expected outcome (the caller may retry or skip).

use thiserror::Error;

/// Hard errors: invalid input, malformed URDF, unknown names.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlannerError {
    /// The URDF text could not be parsed.
    #[error("URDF parse error: {0}")]
    UrdfParse(String),
    /// The URDF parsed but does not describe a model we can use.
    #[error("invalid robot model: {0}")]
    InvalidModel(String),
    /// A numeric input was NaN/inf or otherwise out of its domain.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A named obstacle/link/joint does not exist.
    #[error("unknown name: {0}")]
    UnknownName(String),
    /// An obstacle with this name already exists.
    #[error("duplicate name: {0}")]
    DuplicateName(String),
    /// A shape could not be built (e.g. a degenerate convex hull).
    #[error("invalid shape: {0}")]
    InvalidShape(String),
    /// Inverse kinematics found no solution within its restarts.
    #[error("IK failed: {0}")]
    IkFailed(PlanFailure),
    /// Reading a file failed.
    #[error("I/O error: {0}")]
    Io(String),
}

/// Why a plan could not be produced. Reported in [`crate::PlanResult::failure`].
#[derive(Debug, Error, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlanFailure {
    /// No IK solution for the goal pose (outside reach or joint limits).
    #[error("goal pose is unreachable")]
    Unreachable,
    /// IK solutions exist but all of them collide.
    #[error("all goal configurations are in collision")]
    GoalInCollision,
    /// The start configuration collides (after the allowed-contact rules).
    #[error("start configuration is in collision")]
    StartInCollision,
    /// RRT-Connect used its iteration or time budget without connecting.
    #[error("no path found within the planning budget")]
    NoPathInBudget,
    /// The goal position lies outside the configured workspace box.
    #[error("goal is outside the workspace")]
    OutsideWorkspace,
    /// The start configuration violates joint limits.
    #[error("start configuration violates joint limits")]
    StartOutOfLimits,
    /// An `ignore_collisions` Cartesian line could not be followed by IK.
    #[error("Cartesian line is not kinematically feasible")]
    LineInfeasible,
}
