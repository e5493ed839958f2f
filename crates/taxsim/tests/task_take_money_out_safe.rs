//! The take_money_out_safe expert succeeds with RLBench's keyframe count.

use taxpose_core::KeyframeParams;
use taxsim::{run_expert, Env, EnvConfig};

#[test]
fn take_money_out_safe_expert_succeeds() {
    let mut env = Env::new("take_money_out_safe", EnvConfig::default()).expect("task");
    let names: Vec<String> = env.phases().iter().map(|p| p.name.clone()).collect();
    assert_eq!(names, ["pregrasp", "grasp", "lift", "place"]);
    for seed in [1, 2, 5] {
        let ep = run_expert(&mut env, seed).expect("expert runs");
        assert!(ep.success, "seed {seed} not successful");
        let k = ep
            .keyframes(&KeyframeParams::default())
            .expect("keyframes")
            .len();
        assert!((4..=4).contains(&k), "seed {seed}: {k} keyframes");
    }
}
