//! An arm held back by contact: the step reads it as stalled and the arm holds where it stopped,
//! so the motors stop pressing (a release under that load threw put_knife's knife).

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

/// The closed gripper at its home orientation, straight down to TCP height `z`.
fn down_to(env: &Env, z: f64, ignore_collisions: bool) -> Waypoint {
    let home = env.sim().unwrap().tcp_pose();
    let mut t = home.translation;
    t.vector.z = z;
    Waypoint {
        pose: Isometry3::from_parts(t, home.rotation),
        gripper_open: false,
        ignore_collisions,
    }
}

fn max_gap(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// TCP 2 cm below the table top with collisions ignored: the line is planned, the fingers stop
/// on the table, and the motors are re-aimed at where the arm stopped.
#[test]
fn an_arm_held_by_contact_holds_where_it_stopped() {
    let table = taxsim::scene::TABLE_TOP_Z;
    let mut env = Env::new("reach_target", config()).unwrap();
    env.reset(0).unwrap();
    let info = env.step(&down_to(&env, table - 0.02, true)).unwrap();
    // The simulation is deterministic: measured stall 0.244 rad (5x the bound) and TCP error
    // 35.0 mm (3.5x the 10 mm bound).
    assert!(info.stalled && info.stall > 0.05, "{info:?}");
    assert!(
        info.final_error.0 > 0.01,
        "the table held the TCP up: {info:?}"
    );
    let sim = env.sim().unwrap();
    let gap = max_gap(&sim.arm_targets(), &sim.joint_positions());
    // Measured: 0.037 of a 0.244 rad stall, the arm springing back as the press lets go.
    assert!(
        gap < info.stall / 4.0,
        "motor targets {gap} rad from the arm after a {} rad stall",
        info.stall
    );

    // With stalls not detected, the motors keep pulling towards the trajectory's end.
    let mut env = Env::new(
        "reach_target",
        EnvConfig {
            stall_tolerance: f64::INFINITY,
            ..config()
        },
    )
    .unwrap();
    env.reset(0).unwrap();
    let info = env.step(&down_to(&env, table - 0.02, true)).unwrap();
    assert!(!info.stalled);
    let sim = env.sim().unwrap();
    let gap = max_gap(&sim.arm_targets(), &sim.joint_positions());
    assert!(info.stall > 0.05);
    // Measured 0.257 rad against a 0.244 rad stall: the targets stay at the trajectory's end.
    assert!(
        gap > info.stall * 0.9,
        "motor targets {gap} rad from the arm after a {} rad stall",
        info.stall
    );
}

/// A free-space motion tracks its trajectory to well under the tolerance.
#[test]
fn free_motion_does_not_read_as_stalled() {
    let mut env = Env::new("reach_target", config()).unwrap();
    env.reset(0).unwrap();
    let goal = down_to(&env, taxsim::scene::TABLE_TOP_Z + 0.2, false);
    let info = env.step(&goal).unwrap();
    assert!(info.failure.is_none() && !info.stalled, "{info:?}");
    // Free motions here measured 6.5e-5 to 1.3e-4 rad; the bound is 1 mrad (8x over the worst).
    assert!(info.stall < env.config().stall_tolerance / 10.0, "{info:?}");
}
