//! Criterion benchmarks: FK, IK, full-arm collision checks in a 20-obstacle table-top
//! scene, and RRT-Connect on the fixed 100-problem suite (its median/p95/success/re-check
//! statistics are printed before the timed runs; see also `examples/rrt_suite.rs`).

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use planner::scenes::{
    free_validity, mounted_panda, near_seeds, problem_suite, random_configs, tabletop_scene,
};
use planner::{rrt_connect, AllowedContacts, IkOptions, PlanOptions, Planner, DEFAULT_PADDING};

fn kinematics(c: &mut Criterion) {
    let panda = mounted_panda();
    let qs = random_configs(&panda, 1024, 1);
    let mut g = c.benchmark_group("kinematics");
    g.throughput(Throughput::Elements(qs.len() as u64));
    g.bench_function("fk_tcp", |b| {
        b.iter(|| {
            for q in &qs {
                black_box(panda.fk_tcp(black_box(q)));
            }
        })
    });
    g.bench_function("fk_all_frames", |b| {
        b.iter(|| {
            for q in &qs {
                black_box(panda.fk_all(black_box(q), 0.04));
            }
        })
    });
    // IK from a seed 0.1 rad away per joint (the planner's typical Cartesian-line case)
    // and from the home configuration with restarts (the goal-set case).
    let targets: Vec<_> = qs.iter().take(256).map(|q| panda.fk_tcp(q)).collect();
    let near = near_seeds(&panda, &qs[..256]);
    let opts = IkOptions::default();
    let (mut ok_near, mut ok_home) = (0, 0);
    for (t, s) in targets.iter().zip(&near) {
        ok_near += usize::from(panda.ik(t, Some(s), 0, &opts).is_ok());
        ok_home += usize::from(panda.ik(t, None, 0, &opts).is_ok());
    }
    println!(
        "IK success: near seed {ok_near}/{n}, from home with restarts {ok_home}/{n}",
        n = targets.len()
    );
    g.throughput(Throughput::Elements(targets.len() as u64));
    g.bench_function("ik_near_seed", |b| {
        b.iter(|| {
            for (t, s) in targets.iter().zip(&near) {
                let _ = black_box(panda.ik(t, Some(s), 0, &opts));
            }
        })
    });
    g.sample_size(10);
    g.bench_function("ik_from_home_with_restarts", |b| {
        b.iter(|| {
            for t in &targets {
                let _ = black_box(panda.ik(t, None, 0, &opts));
            }
        })
    });
    g.finish();
}

fn collision(c: &mut Criterion) {
    let planner = Planner::new(mounted_panda(), DEFAULT_PADDING).expect("planner");
    let world = tabletop_scene(14, 7);
    assert_eq!(world.len(), 20);
    let qs = random_configs(planner.panda(), 1024, 2);
    let none = AllowedContacts::none();
    let cq = planner
        .nominal_collider()
        .query(&world, &none, 0.04)
        .expect("query");
    let colliding = qs.iter().filter(|q| cq.in_collision(q)).count();
    println!(
        "collision: {colliding}/{} random configurations collide",
        qs.len()
    );
    let mut g = c.benchmark_group("collision");
    g.throughput(Throughput::Elements(qs.len() as u64));
    g.bench_function("full_arm_check_20_obstacles", |b| {
        b.iter(|| {
            for q in &qs {
                black_box(cq.in_collision(black_box(q)));
            }
        })
    });
    // Collision-free configurations must run every test (no early exit).
    let free: Vec<_> = qs.iter().copied().filter(|q| !cq.in_collision(q)).collect();
    g.throughput(Throughput::Elements(free.len() as u64));
    g.bench_function("full_arm_check_free_configs", |b| {
        b.iter(|| {
            for q in &free {
                black_box(cq.in_collision(black_box(q)));
            }
        })
    });
    g.finish();
}

fn rrt(c: &mut Criterion) {
    let planner = Planner::new(mounted_panda(), DEFAULT_PADDING).expect("planner");
    let world = tabletop_scene(14, 7);
    let problems = problem_suite(&planner, &world, 100, 42);
    let opts = PlanOptions {
        try_straight_line: false,
        ..PlanOptions::default()
    };
    let mut times = Vec::new();
    let (mut ok, mut bad) = (0, 0);
    for (k, p) in problems.iter().enumerate() {
        let o = PlanOptions {
            seed: k as u64,
            ..opts.clone()
        };
        let t0 = Instant::now();
        let r = planner
            .plan_to_joints(&p.start, &p.goal, &world, &o)
            .expect("input");
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        if r.success() {
            ok += 1;
            let fine = o.edge_resolution / 10.0;
            let free = planner
                .path_is_collision_free(&r.path, &world, &o.allowed, 0.04, fine)
                .expect("recheck");
            bad += usize::from(!free);
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "RRT suite: success {ok}/100, median {:.3} ms, p95 {:.3} ms, colliding on 10x re-check {bad}",
        times[50],
        times[94]
    );
    let (lo, hi) = (
        *planner.panda().lower_limits(),
        *planner.panda().upper_limits(),
    );
    let mut g = c.benchmark_group("rrt_connect");
    g.sample_size(10);
    g.throughput(Throughput::Elements(problems.len() as u64));
    g.bench_function("solve_suite_100_problems", |b| {
        b.iter(|| {
            for (k, p) in problems.iter().enumerate() {
                let v = free_validity(&planner, &world);
                let ro = opts.rrt_options(k as u64);
                let _ = black_box(rrt_connect(&v, &p.start, &[p.goal], &lo, &hi, &ro));
            }
        })
    });
    g.bench_function("plan_to_joints_suite_100_problems", |b| {
        b.iter(|| {
            for (k, p) in problems.iter().enumerate() {
                let o = PlanOptions {
                    seed: k as u64,
                    ..opts.clone()
                };
                black_box(
                    planner
                        .plan_to_joints(&p.start, &p.goal, &world, &o)
                        .expect("input"),
                );
            }
        })
    });
    g.finish();
}

criterion_group!(benches, kinematics, collision, rrt);
criterion_main!(benches);
