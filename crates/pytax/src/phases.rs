//! Task phases as Python dicts, with each phase's goal symmetry resolved.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use taxpose_core::{GoalSymmetry, PhaseSpec};

/// The goal symmetry of every phase: as declared, else (episodes recorded before phases
/// declared it) the current table of the task of that name when its phase at the same index
/// has the same name, else none.
pub(crate) fn resolved_symmetries(task: &str, phases: &[PhaseSpec]) -> Vec<GoalSymmetry> {
    let table = taxsim::tasks::by_name(task)
        .map(|t| t.phases())
        .unwrap_or_default();
    phases
        .iter()
        .enumerate()
        .map(|(i, p)| {
            p.symmetry
                .or_else(|| {
                    table
                        .get(i)
                        .filter(|t| t.name == p.name)
                        .and_then(|t| t.symmetry)
                })
                .unwrap_or_default()
        })
        .collect()
}

/// Dicts {name, action_objects, gripper_open, ignore_collisions, symmetry}; `symmetry` is
/// `GoalSymmetry::code` (1 none, n >= 2 n-fold, -1 continuous).
pub(crate) fn phase_dicts<'py>(
    py: Python<'py>,
    task: &str,
    phases: &[PhaseSpec],
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    phases
        .iter()
        .zip(resolved_symmetries(task, phases))
        .map(|(p, symmetry)| {
            let d = PyDict::new(py);
            d.set_item("name", &p.name)?;
            d.set_item("action_objects", PyList::new(py, &p.action_objects)?)?;
            d.set_item("gripper_open", p.gripper_open)?;
            d.set_item("ignore_collisions", p.ignore_collisions)?;
            d.set_item("symmetry", symmetry.code())?;
            Ok(d)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undeclared_phases_take_the_task_table() {
        let mut phases = taxsim::tasks::by_name("pick_and_lift").unwrap().phases();
        let declared: Vec<GoalSymmetry> = phases.iter().map(|p| p.symmetry.unwrap()).collect();
        for p in &mut phases {
            p.symmetry = None;
        }
        assert_eq!(resolved_symmetries("pick_and_lift", &phases), declared);
        // A renamed phase or an unknown task falls back to none.
        phases[1].name = "other".into();
        let got = resolved_symmetries("pick_and_lift", &phases);
        assert_eq!(got[1], GoalSymmetry::None);
        assert_eq!(got[0], declared[0]);
        assert!(resolved_symmetries("no_such_task", &phases)
            .iter()
            .all(|s| *s == GoalSymmetry::None));
        // A declared symmetry wins over the table.
        phases[0].symmetry = Some(GoalSymmetry::Order(2));
        assert_eq!(
            resolved_symmetries("pick_and_lift", &phases)[0],
            GoalSymmetry::Order(2)
        );
    }
}
