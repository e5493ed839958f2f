//! The phase table: every phase of every task declares its goal symmetry about the TCP z axis,
//! and the declarations are the ones argued in the task files.

use taxpose_core::GoalSymmetry::{self, Continuous, None as Asym, Order};
use taxsim::tasks;

fn expected(task: &str) -> Vec<(&'static str, GoalSymmetry)> {
    match task {
        "reach_target" => vec![("reach", Continuous)],
        "push_button" => vec![("prepush", Order(4)), ("postpush", Order(4))],
        "pick_and_lift" => vec![
            ("pregrasp", Order(4)),
            ("grasp", Order(4)),
            ("lift", Order(2)),
            ("final", Order(2)),
        ],
        "slide_block_to_target" => vec![("preslide", Order(2)), ("postslide", Order(2))],
        "pick_up_cup" => vec![("pregrasp", Order(2)), ("grasp", Order(2)), ("lift", Asym)],
        "take_umbrella_out_of_umbrella_stand" => vec![
            ("pregasp", Order(2)),
            ("grasp", Order(2)),
            ("lift", Order(2)),
        ],
        "put_knife_on_chopping_board" => vec![
            ("pregrasp", Order(2)),
            ("grasp", Order(2)),
            ("lift", Asym),
            ("place", Asym),
        ],
        "put_money_in_safe" => vec![
            ("pregrasp", Order(2)),
            ("grasp", Order(2)),
            ("lift", Asym),
            ("preplace", Asym),
            ("place", Asym),
        ],
        "take_money_out_safe" => vec![
            ("pregrasp", Order(2)),
            ("grasp", Order(2)),
            ("lift", Asym),
            ("place", Asym),
        ],
        "stack_wine" => vec![
            ("pregrasp", Order(2)),
            ("grasp", Order(2)),
            ("lift", Asym),
            ("preplace", Asym),
            ("place", Asym),
        ],
        other => panic!("no expected phase table for task {other:?}"),
    }
}

#[test]
fn every_phase_declares_its_symmetry() {
    let all = tasks::all();
    assert_eq!(all.len(), 10);
    for task in all {
        let phases = task.phases();
        let got: Vec<(&str, Option<GoalSymmetry>)> = phases
            .iter()
            .map(|p| (p.name.as_str(), p.symmetry))
            .collect();
        let want: Vec<(&str, Option<GoalSymmetry>)> = expected(task.name())
            .into_iter()
            .map(|(n, s)| (n, Some(s)))
            .collect();
        assert_eq!(got, want, "{}", task.name());
    }
}

#[test]
fn held_objects_allow_at_most_the_hands_half_turn() {
    // A held object breaks every turn unless it is centred on the TCP axis (pick_and_lift's
    // cube, the umbrella); then only the hand's half turn leaves the cloud as it was.
    // reach_target's action object is the visual target, not held.
    let centred = ["pick_and_lift", "take_umbrella_out_of_umbrella_stand"];
    for task in tasks::all() {
        for p in task.phases() {
            let held = !p.action_objects.is_empty() && task.name() != "reach_target";
            let allowed: &[GoalSymmetry] = if !held {
                &[Order(2), Order(4), Continuous]
            } else if centred.contains(&task.name()) {
                &[Order(2)]
            } else {
                &[Asym]
            };
            let s = p.symmetry.unwrap();
            assert!(
                allowed.contains(&s),
                "{} {}: {s:?} with {:?} in the action cloud",
                task.name(),
                p.name,
                p.action_objects
            );
        }
    }
}
