//! Rust errors and panics become Python exceptions with the Rust message. Simulator and planner
//! failures get their own classes (registered in the module), so that Python tells them apart by
//! type rather than by message:
//!
//! ```text
//! RuntimeError
//! └── SimulationError
//!     └── PlanningError          (.kind: a stable snake_case code)
//!         ├── UnreachableError, GoalInCollisionError, StartInCollisionError, NoPathError,
//!         └── OutsideWorkspaceError, StartOutOfLimitsError, LineInfeasibleError
//! ```

use std::panic::{catch_unwind, AssertUnwindSafe};

use planner::{PlanFailure, PlannerError};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyType;
use pyo3::PyErr;
use taxpose_core::CoreError;
use taxsim::SimError;

create_exception!(
    pytax._native,
    SimulationError,
    PyRuntimeError,
    "The simulator failed (scene, robot model, episode, planner or I/O)."
);
create_exception!(
    pytax._native,
    PlanningError,
    SimulationError,
    "No motion to the goal could be planned; the subclass (and `kind`) says why."
);
create_exception!(
    pytax._native,
    UnreachableError,
    PlanningError,
    "No IK solution for the goal pose."
);
create_exception!(
    pytax._native,
    GoalInCollisionError,
    PlanningError,
    "Every goal configuration collides."
);
create_exception!(
    pytax._native,
    StartInCollisionError,
    PlanningError,
    "The start configuration collides."
);
create_exception!(
    pytax._native,
    NoPathError,
    PlanningError,
    "No path within the planning budget."
);
create_exception!(
    pytax._native,
    OutsideWorkspaceError,
    PlanningError,
    "The goal is outside the workspace."
);
create_exception!(
    pytax._native,
    StartOutOfLimitsError,
    PlanningError,
    "The start violates joint limits."
);
create_exception!(
    pytax._native,
    LineInfeasibleError,
    PlanningError,
    "An ignore-collisions line is infeasible."
);

/// The exception class of a planning failure (what `Env.step` reports in `info["error"]`: a
/// class rather than an instance, so that equal steps give equal infos).
pub fn planning_error_type(py: Python<'_>, f: PlanFailure) -> Bound<'_, PyType> {
    match f {
        PlanFailure::Unreachable => py.get_type::<UnreachableError>(),
        PlanFailure::GoalInCollision => py.get_type::<GoalInCollisionError>(),
        PlanFailure::StartInCollision => py.get_type::<StartInCollisionError>(),
        PlanFailure::NoPathInBudget => py.get_type::<NoPathError>(),
        PlanFailure::OutsideWorkspace => py.get_type::<OutsideWorkspaceError>(),
        PlanFailure::StartOutOfLimits => py.get_type::<StartOutOfLimitsError>(),
        PlanFailure::LineInfeasible => py.get_type::<LineInfeasibleError>(),
    }
}

/// The stable code of a planning failure: its class's `kind` and `info["failure_kind"]`.
pub fn planning_kind(f: PlanFailure) -> &'static str {
    match f {
        PlanFailure::Unreachable => "unreachable",
        PlanFailure::GoalInCollision => "goal_in_collision",
        PlanFailure::StartInCollision => "start_in_collision",
        PlanFailure::NoPathInBudget => "no_path_in_budget",
        PlanFailure::OutsideWorkspace => "outside_workspace",
        PlanFailure::StartOutOfLimits => "start_out_of_limits",
        PlanFailure::LineInfeasible => "line_infeasible",
    }
}

const ALL_FAILURES: [PlanFailure; 7] = [
    PlanFailure::Unreachable,
    PlanFailure::GoalInCollision,
    PlanFailure::StartInCollision,
    PlanFailure::NoPathInBudget,
    PlanFailure::OutsideWorkspace,
    PlanFailure::StartOutOfLimits,
    PlanFailure::LineInfeasible,
];

/// Adds the exception classes to the module, each planning class with its `kind`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    py.get_type::<PlanningError>().setattr("kind", "planning")?;
    for f in ALL_FAILURES {
        let cls = planning_error_type(py, f);
        cls.setattr("kind", planning_kind(f))?;
        m.add(cls.name()?.to_string(), cls)?;
    }
    Ok(())
}

/// Input problems are ValueError; planning failures their `PlanningError` class; everything else
/// the simulator reports is `SimulationError`.
pub fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::UnknownTask { .. } | SimError::InvalidAction(_) | SimError::Core(_) => {
            PyValueError::new_err(e.to_string())
        }
        SimError::Planner(PlannerError::IkFailed(f)) => {
            let msg = f.to_string();
            Python::attach(|py| PyErr::from_type(planning_error_type(py, f), msg))
        }
        _ => SimulationError::new_err(e.to_string()),
    }
}

/// Input errors are `ValueError`.
pub fn core_err(e: CoreError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Runs `f`, turning a panic into `RuntimeError` so that none reaches Python as a
/// `PanicException` (which is not an `Exception` and escapes ordinary handlers).
pub fn guard<T>(f: impl FnOnce() -> Result<T, PyErr>) -> Result<T, PyErr> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in pytax (please report): {msg}"
            )))
        }
    }
}

pub fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}
