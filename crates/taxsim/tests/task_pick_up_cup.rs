//! The pick_up_cup expert succeeds with RLBench's keyframe count.

use taxpose_core::KeyframeParams;
use taxsim::{run_expert, Env, EnvConfig};

#[test]
fn expert_succeeds_with_3_keyframes() {
    let mut env = Env::new("pick_up_cup", EnvConfig::default()).unwrap();
    for seed in 0..3 {
        let ep = run_expert(&mut env, seed).unwrap();
        assert!(ep.success, "seed {seed} failed");
        let kf = ep.keyframes(&KeyframeParams::default()).unwrap();
        assert_eq!(kf.len(), 3, "seed {seed}: keyframes {kf:?}");
    }
}

#[test]
fn phase_names_match_taxpose() {
    let env = Env::new("pick_up_cup", EnvConfig::default()).unwrap();
    let names: Vec<String> = env.phases().iter().map(|p| p.name.clone()).collect();
    assert_eq!(names, ["pregrasp", "grasp", "lift"]);
}
