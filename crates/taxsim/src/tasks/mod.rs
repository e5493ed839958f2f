//! The task registry. One file per task.

mod pick_and_lift;
mod pick_up_cup;
mod push_button;
mod put_knife_on_chopping_board;
mod put_money_in_safe;
mod reach_target;
mod safe;
mod slide_block_to_target;
mod stack_wine;
mod take_money_out_safe;
mod take_umbrella_out_of_umbrella_stand;

use crate::error::{SimError, SimResult};
use crate::task::Task;

pub use pick_and_lift::PickAndLift;
pub use pick_up_cup::PickUpCup;
pub use push_button::PushButton;
pub use put_knife_on_chopping_board::PutKnifeOnChoppingBoard;
pub use put_money_in_safe::PutMoneyInSafe;
pub use reach_target::ReachTarget;
pub use slide_block_to_target::SlideBlockToTarget;
pub use stack_wine::StackWine;
pub use take_money_out_safe::TakeMoneyOutSafe;
pub use take_umbrella_out_of_umbrella_stand::TakeUmbrellaOutOfUmbrellaStand;

/// Every task, in the order `taxsim tasks` lists them.
pub fn all() -> Vec<Box<dyn Task>> {
    vec![
        Box::new(ReachTarget),
        Box::new(PushButton),
        Box::new(PickAndLift),
        Box::new(SlideBlockToTarget),
        Box::new(PickUpCup),
        Box::new(TakeUmbrellaOutOfUmbrellaStand),
        Box::new(PutKnifeOnChoppingBoard),
        Box::new(PutMoneyInSafe),
        Box::new(TakeMoneyOutSafe),
        Box::new(StackWine),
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
