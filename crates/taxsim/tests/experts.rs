use taxpose_core::KeyframeParams;
use taxsim::{run_expert, Env, EnvConfig};

fn config() -> EnvConfig {
    EnvConfig {
        image_size: 32,
        ..EnvConfig::default()
    }
}

/// Runs the expert on a few seeds: it succeeds and keyframe discovery on its frames finds
/// RLBench's count, one keyframe per phase.
fn check(task: &str, keyframes: usize) {
    let mut env = Env::new(task, config()).unwrap();
    assert_eq!(env.phases().len(), keyframes);
    for seed in 0..3 {
        let ep = run_expert(&mut env, seed).unwrap();
        assert!(ep.success, "{task} seed {seed}: expert failed");
        let kf = ep.keyframes(&KeyframeParams::default()).unwrap();
        assert_eq!(kf.len(), keyframes, "{task} seed {seed}: keyframes {kf:?}");
        // Observations are rendered where training needs them.
        for &k in &kf {
            assert!(ep.frames[k].observation.is_some());
        }
        assert!(ep.frames[0].observation.is_some());
    }
}

#[test]
fn reach_target_expert() {
    check("reach_target", 1);
}

#[test]
fn push_button_expert() {
    check("push_button", 2);
}

#[test]
fn pick_and_lift_expert() {
    check("pick_and_lift", 4);
}

#[test]
fn same_seed_gives_bit_identical_frames() {
    let mut a = Env::new("pick_and_lift", config()).unwrap();
    let mut b = Env::new("pick_and_lift", config()).unwrap();
    let ea = run_expert(&mut a, 7).unwrap();
    let eb = run_expert(&mut b, 7).unwrap();
    assert_eq!(ea.frames.len(), eb.frames.len());
    for (fa, fb) in ea.frames.iter().zip(&eb.frames) {
        assert_eq!(
            fa.joint_positions.map(f64::to_bits),
            fb.joint_positions.map(f64::to_bits)
        );
        assert_eq!(fa.object_poses, fb.object_poses);
        assert_eq!(fa.observation, fb.observation);
    }
    let ec = run_expert(&mut a, 8).unwrap();
    assert_ne!(ea.frames[0].object_poses, ec.frames[0].object_poses);
}

#[test]
fn unknown_task_is_a_clear_error() {
    let err = Env::new("make_coffee", config()).err().unwrap().to_string();
    assert!(
        err.contains("make_coffee") && err.contains("reach_target"),
        "{err}"
    );
}
