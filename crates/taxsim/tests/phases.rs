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
            ("lift", Continuous),
            ("final", Continuous),
        ],
        "slide_block_to_target" => vec![("preslide", Order(2)), ("postslide", Order(2))],
        "pick_up_cup" => vec![("pregrasp", Order(2)), ("grasp", Order(2)), ("lift", Asym)],
        "take_umbrella_out_of_umbrella_stand" => vec![
            ("pregasp", Order(2)),
            ("grasp", Order(2)),
            ("lift", Continuous),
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
fn symmetry_never_outlives_an_off_axis_hold() {
    // A held object breaks every symmetry unless it is centred on the TCP axis; the three
    // tasks whose held object is (a cube, the umbrella) or that hold nothing (reach_target's
    // action object is the visual target) are the only ones allowed a symmetry while holding.
    let centred = [
        "reach_target",
        "pick_and_lift",
        "take_umbrella_out_of_umbrella_stand",
    ];
    for task in tasks::all() {
        for p in task.phases() {
            let gripper_only = p.action_objects.is_empty();
            if !gripper_only && !centred.contains(&task.name()) {
                assert_eq!(
                    p.symmetry,
                    Some(Asym),
                    "{} {}: holds {:?} off the TCP axis",
                    task.name(),
                    p.name,
                    p.action_objects
                );
            }
            if gripper_only {
                // The gripper alone is always half-turn symmetric: every gripper-only goal
                // declares at least that.
                assert!(
                    matches!(p.symmetry, Some(Order(n)) if n % 2 == 0)
                        || p.symmetry == Some(Continuous),
                    "{} {}: {:?}",
                    task.name(),
                    p.name,
                    p.symmetry
                );
            }
        }
    }
}
