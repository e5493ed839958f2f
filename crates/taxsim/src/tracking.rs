//! The joint-tracking reference of the PyBullet and MuJoCo anchor scripts: every arm joint
//! follows `HOME + 0.3 sin(pi t + 0.7 i)` with its velocity (and, in ours, its acceleration) fed
//! forward, one target per physics step. The benchmarks, the tracking example and the accuracy
//! test share it.

use planner::robot::HOME;

use crate::error::SimResult;
use crate::physics::PhysicsSettings;
use crate::scene::ObjectSpec;
use crate::world::Sim;

/// Reference joint positions, velocities and accelerations at time `t` (s): +-0.3 rad at
/// 0.5 Hz, phase 0.7 i.
pub fn reference(t: f64) -> ([f64; 7], [f64; 7], [f64; 7]) {
    let w = std::f64::consts::TAU * 0.5;
    let phase = |i: usize| w * t + 0.7 * i as f64;
    let q = std::array::from_fn(|i| HOME[i] + 0.3 * phase(i).sin());
    let qd = std::array::from_fn(|i| 0.3 * w * phase(i).cos());
    let qdd = std::array::from_fn(|i| -0.3 * w * w * phase(i).sin());
    (q, qd, qdd)
}

/// Commands the reference for `steps` physics steps from `HOME` and returns the largest error
/// (rad) of each joint against the reference at the end of each step, after `warmup` steps.
pub fn max_tracking_error(
    objects: &[ObjectSpec],
    settings: PhysicsSettings,
    steps: usize,
    warmup: usize,
) -> SimResult<[f64; 7]> {
    let mut sim = Sim::new(objects, &HOME, settings)?;
    let dt = sim.settings.dt;
    let mut max = [0.0f64; 7];
    for step in 0..steps {
        let t = step as f64 * dt;
        let (q, qd, qdd) = reference(t);
        sim.set_arm_reference(&q, &qd, &qdd);
        sim.step();
        if step >= warmup {
            let (qr, _, _) = reference(t + dt);
            for (m, (a, b)) in max.iter_mut().zip(sim.joint_positions().iter().zip(qr)) {
                *m = m.max((a - b).abs());
            }
        }
    }
    Ok(max)
}
