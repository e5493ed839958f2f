//! Simulator benchmarks: physics steps per second of the Panda plus three cubes at 240 Hz under
//! sinusoidal motor control (the PyBullet and MuJoCo anchors' scenario; `examples/tracking.rs`
//! gives the tracking error it keeps), rendering of the five cameras, and seconds per expert
//! demonstration.

// The allocator of pytax and the taxsim CLI, so that these figures are theirs.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Isometry3;
use planner::robot::HOME;
use taxsim::camera::default_cameras;
use taxsim::render::render_all;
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

/// Physics steps under the anchors' reference, one motor target per step. The tracking error
/// they keep is `examples/tracking.rs`'s figure.
fn bench_steps(c: &mut Criterion, name: &str, settings: PhysicsSettings) {
    let mut sim = Sim::new(&scene(), &HOME, settings).unwrap();
    let dt = sim.settings.dt;
    let mut t = 0.0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (q, qd, qdd) = reference(t);
            sim.set_arm_reference(&q, &qd, &qdd);
            sim.step();
            t += dt;
        })
    });
}

fn physics(c: &mut Criterion) {
    let default = PhysicsSettings::default();
    let variants = [
        ("", default),
        // What the inertial feed-forward (every joint within 0.05 mrad instead of 2) costs.
        (
            "_no_feedforward",
            PhysicsSettings {
                inertial_feedforward: false,
                ..default
            },
        ),
        // What welding the resting fingers to the hand (eight multibody links and seven DOFs
        // instead of ten and nine) saves.
        (
            "_fingers_free",
            PhysicsSettings {
                weld_resting_fingers: false,
                ..default
            },
        ),
        // What letting the resting cubes sleep saves.
        (
            "_objects_awake",
            PhysicsSettings {
                objects_sleep: false,
                ..default
            },
        ),
    ];
    for (suffix, settings) in variants {
        bench_steps(
            c,
            &format!("physics_step_panda_3_cubes_240hz{suffix}"),
            settings,
        );
    }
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
            // A seed the expert cannot solve costs its time all the same.
            black_box(run_expert(&mut env, seed).ok())
        })
    });
    g.finish();
}

criterion_group!(benches, physics, rendering, demos);
criterion_main!(benches);
