//! Joint tracking error of the sinusoid reference of the PyBullet/MuJoCo anchors, per joint.
use planner::robot::HOME;
use taxsim::scene::table;
use taxsim::{PhysicsSettings, Sim};

fn main() {
    let mut sim = Sim::new(&[table()], &HOME, PhysicsSettings::default()).unwrap();
    let w = std::f64::consts::TAU * 0.5;
    let r = |t: f64| -> ([f64; 7], [f64; 7]) {
        (
            std::array::from_fn(|i| HOME[i] + 0.3 * (w * t + 0.7 * i as f64).sin()),
            std::array::from_fn(|i| 0.3 * w * (w * t + 0.7 * i as f64).cos()),
        )
    };
    let dt = sim.settings.dt;
    let mut t = 0.0;
    let mut max = [0.0f64; 7];
    let mut worst = (0.0, 0usize);
    for step in 0..4800 {
        let (q, qd) = r(t);
        sim.set_arm_targets(&q, &qd);
        sim.step();
        t += dt;
        let (qr, _) = r(t);
        for (j, (a, b)) in sim.joint_positions().iter().zip(qr).enumerate() {
            let e = (a - b).abs();
            if step >= 960 {
                max[j] = max[j].max(e);
                if e > worst.0 {
                    worst = (e, step);
                }
            }
        }
    }
    println!(
        "max error per joint (mrad): {:?}",
        max.map(|e| (e * 1e4).round() / 10.0)
    );
    println!("worst {:.3} mrad at step {}", worst.0 * 1e3, worst.1);
}
