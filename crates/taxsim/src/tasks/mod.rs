//! The task registry. One file per task.

mod pick_and_lift;
mod push_button;
mod reach_target;

use crate::error::{SimError, SimResult};
use crate::task::Task;

pub use pick_and_lift::PickAndLift;
pub use push_button::PushButton;
pub use reach_target::ReachTarget;

/// Every task, in the order `taxsim tasks` lists them.
pub fn all() -> Vec<Box<dyn Task>> {
    vec![
        Box::new(ReachTarget),
        Box::new(PushButton),
        Box::new(PickAndLift),
    ]
}

/// Task names.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|t| t.name()).collect()
}

/// The task called `name`; an unknown name is an error listing the known ones.
pub fn by_name(name: &str) -> SimResult<Box<dyn Task>> {
    all()
        .into_iter()
        .find(|t| t.name() == name)
        .ok_or_else(|| SimError::UnknownTask {
            name: name.to_owned(),
            available: names().join(", "),
        })
}
