//! The stack_wine expert succeeds with RLBench's keyframe count.

use taxpose_core::KeyframeParams;
use taxsim::{run_expert, Env, EnvConfig};

#[test]
fn stack_wine_expert_succeeds() {
    let mut env = Env::new("stack_wine", EnvConfig::default()).expect("task");
    let names: Vec<String> = env.phases().iter().map(|p| p.name.clone()).collect();
    assert_eq!(names, ["pregrasp", "grasp", "lift", "preplace", "place"]);
    for seed in [1, 2, 5] {
        let ep = run_expert(&mut env, seed).expect("expert runs");
        assert!(ep.success, "seed {seed} not successful");
        let k = ep
            .keyframes(&KeyframeParams::default())
            .expect("keyframes")
            .len();
        assert!((5..=6).contains(&k), "seed {seed}: {k} keyframes");
    }
}
