//! Simulator benchmarks: physics steps per second of the Panda plus three cubes at 240 Hz under
//! sinusoidal motor control (the PyBullet and MuJoCo anchors' scenario) with the tracking error
//! it keeps, rendering of the five cameras, and seconds per expert demonstration.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Isometry3;
use planner::robot::HOME;
use taxsim::camera::{default_cameras, render_all};
use taxsim::scene::{cuboid, table, BodyKind, ObjectSpec, Part, TABLE_TOP_Z};
use taxsim::tracking::reference;
use taxsim::{run_expert, Env, EnvConfig, PhysicsSettings, Sim};

fn scene() -> Vec<ObjectSpec> {
    let mut objs = vec![table()];
    for (i, y) in [-0.15, 0.0, 0.15].iter().enumerate() {
        objs.push(ObjectSpec::new(
            &format!("cube{i}"),
            BodyKind::Dynamic { mass: 0.1 },
            vec![Part::at_origin(cuboid(0.05, 0.05, 0.05))],
            Isometry3::translation(0.4, *y, TABLE_TOP_Z + 0.025),
            [1.0, 0.2, 0.2],
        ));
    }
    objs
}

fn tracking(c: &mut Criterion) {
    let mut sim = Sim::new(&scene(), &HOME, PhysicsSettings::default()).unwrap();
    let converged = PhysicsSettings {
        pgs_iterations: 8,
        ..PhysicsSettings::default()
    };
    let mut sim8 = Sim::new(&scene(), &HOME, converged).unwrap();
    let mut t8 = 0.0;
    let dt = sim.settings.dt;
    let mut t = 0.0;
    // Warm-up second, then measure the error against the post-step reference.
    let mut max_err = 0.0f64;
    let mut sq = 0.0;
    let mut n = 0usize;
    let t0 = Instant::now();
    for step in 0..2400 * 3 {
        let (q, qd) = reference(t);
        sim.set_arm_targets(&q, &qd);
        sim.step();
        t += dt;
        if step >= 240 {
            let (qr, _) = reference(t);
            for (a, b) in sim.joint_positions().iter().zip(qr) {
                max_err = max_err.max((a - b).abs());
                sq += (a - b).powi(2);
                n += 1;
            }
        }
    }
    let rate = 7200.0 / t0.elapsed().as_secs_f64();
    println!(
        "tracking: {rate:.0} steps/s incl. error bookkeeping; max error {:.3} mrad, RMS {:.3} mrad",
        max_err * 1e3,
        (sq / n as f64).sqrt() * 1e3
    );
    c.bench_function("physics_step_panda_3_cubes_240hz", |b| {
        b.iter(|| {
            let (q, qd) = reference(t);
            sim.set_arm_targets(&q, &qd);
            sim.step();
            t += dt;
        })
    });
    // The setting that keeps every joint under 0.5 mrad (examples/tracking.rs).
    c.bench_function("physics_step_panda_3_cubes_240hz_pgs8", |b| {
        b.iter(|| {
            let (q, qd) = reference(t8);
            sim8.set_arm_targets(&q, &qd);
            sim8.step();
            t8 += dt;
        })
    });
}

fn rendering(c: &mut Criterion) {
    let sim = Sim::new(&scene(), &HOME, PhysicsSettings::default()).unwrap();
    let snap = sim.snapshot();
    for size in [128u32, 256] {
        let cams = default_cameras(size);
        c.bench_function(&format!("render_5_cameras_{size}px"), |b| {
            b.iter(|| black_box(render_all(&snap, &cams, &sim.labels)))
        });
    }
}

fn demos(c: &mut Criterion) {
    let mut g = c.benchmark_group("expert_demo");
    g.sample_size(10);
    let mut env = Env::new("pick_and_lift", EnvConfig::default()).unwrap();
    let mut seed = 0;
    g.bench_function("pick_and_lift_128px", |b| {
        b.iter(|| {
            seed += 1;
            black_box(run_expert(&mut env, seed).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, tracking, rendering, demos);
criterion_main!(benches);
