//! `Env::observe` renders each recorded frame once: observing again before anything moved (a
//! step whose planning failed) returns that frame's rendering, and every observation equals a
//! fresh rendering of the frame it shows.

use nalgebra::Isometry3;
use taxsim::task::Waypoint;
use taxsim::{Env, EnvConfig};

fn config() -> EnvConfig {
    EnvConfig {
        image_size: 16,
        action_repeats: 0,
        ..EnvConfig::default()
    }
}

fn fresh(env: &Env) -> taxpose_core::Observation {
    env.render_frame(env.frames().len() - 1, true).unwrap()
}

#[test]
fn observations_follow_the_recorded_frames() {
    let mut env = Env::new("reach_target", config()).unwrap();
    env.reset(0).unwrap();
    let (_, first) = env.observe(true).unwrap();
    assert_eq!(first, fresh(&env));

    let home = env.sim().unwrap().tcp_pose();
    let far = Waypoint {
        pose: Isometry3::from_parts(nalgebra::Translation3::new(3.0, 3.0, 3.0), home.rotation),
        gripper_open: true,
        ignore_collisions: false,
    };
    let frames = env.frames().len();
    assert!(env.step(&far).unwrap().failure.is_some());
    assert_eq!(env.frames().len(), frames);
    let (_, again) = env.observe(true).unwrap();
    assert_eq!(again, first);
    let (_, no_images) = env.observe(false).unwrap();
    assert!(no_images.images.is_empty() && no_images.cloud == first.cloud);

    let mut lower = home;
    lower.translation.vector.z -= 0.1;
    let down = Waypoint {
        pose: lower,
        gripper_open: true,
        ignore_collisions: false,
    };
    assert!(env.step(&down).unwrap().failure.is_none());
    let (_, moved) = env.observe(true).unwrap();
    assert_ne!(moved, first);
    assert_eq!(moved, fresh(&env));

    env.reset(1).unwrap();
    let (_, other) = env.observe(true).unwrap();
    assert_eq!(other, fresh(&env));
    assert_ne!(other, first);
}
