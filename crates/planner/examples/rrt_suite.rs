//! Runs the fixed 100-problem RRT-Connect suite in the cluttered table-top scene and
//! prints median/p95 solve time, success rate and the 10x-finer re-check result.
//!
//! `cargo run -p planner --release --example rrt_suite [shortcut_iters resolution step [padding]]`
//!
//! Times are per-thread CPU time (immune to other processes on a shared machine) and
//! are reported for RRT-Connect alone (comparable to OMPL's `solve`) and for the whole
//! `plan_to_joints` pipeline (RRT + shortcutting + time parameterization).

use planner::scenes::{
    free_validity, mounted_panda, near_seeds, problem_suite, random_configs, tabletop_scene,
};
use planner::{rrt_connect, AllowedContacts, PlanOptions, Planner, DEFAULT_PADDING};

fn thread_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

fn stats(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    (v[n / 2], v[(n * 95).div_ceil(100) - 1], v[n - 1])
}

/// FK, IK and collision-check throughput (per second of thread CPU time).
fn throughput(planner: &Planner, world: &planner::CollisionWorld) {
    let panda = planner.panda();
    let qs = random_configs(panda, 4096, 3);
    let rate = |n: usize, ms: f64| n as f64 / (ms * 1e-3);
    let t0 = thread_cpu_ms();
    let mut acc = 0.0;
    for _ in 0..50 {
        for q in &qs {
            acc += panda.fk_tcp(q).translation.x;
        }
    }
    let fk = rate(50 * qs.len(), thread_cpu_ms() - t0);
    let t0 = thread_cpu_ms();
    for _ in 0..50 {
        for q in &qs {
            acc += panda.fk_all(q, 0.04)[12].translation.x;
        }
    }
    let fk_all = rate(50 * qs.len(), thread_cpu_ms() - t0);
    let opts = planner::IkOptions::default();
    let targets: Vec<_> = qs.iter().take(1000).map(|q| panda.fk_tcp(q)).collect();
    let near = near_seeds(panda, &qs[..1000]);
    let t0 = thread_cpu_ms();
    let ok_near = targets
        .iter()
        .zip(&near)
        .filter(|(t, s)| panda.ik(t, Some(s), 0, &opts).is_ok())
        .count();
    let ik_near = rate(targets.len(), thread_cpu_ms() - t0);
    let t0 = thread_cpu_ms();
    let ok_home = targets
        .iter()
        .filter(|t| panda.ik(t, None, 0, &opts).is_ok())
        .count();
    let ik_home = rate(targets.len(), thread_cpu_ms() - t0);
    let none = AllowedContacts::none();
    let cq = planner
        .nominal_collider()
        .query(world, &none, 0.04)
        .expect("q");
    let t0 = thread_cpu_ms();
    let mut hits = 0;
    for _ in 0..10 {
        hits += qs.iter().filter(|q| cq.in_collision(q)).count();
    }
    let cc = rate(10 * qs.len(), thread_cpu_ms() - t0);
    let free: Vec<_> = qs.iter().copied().filter(|q| !cq.in_collision(q)).collect();
    let t0 = thread_cpu_ms();
    for _ in 0..10 {
        hits += free.iter().filter(|q| cq.in_collision(q)).count();
    }
    let cc_free = rate(10 * free.len(), thread_cpu_ms() - t0);
    println!(
        "FK (TCP): {:.2} M/s, FK (all 13 frames): {:.2} M/s",
        fk * 1e-6,
        fk_all * 1e-6
    );
    println!(
        "IK near seed: {:.0} k/s, success {ok_near}/{n}; IK from home with restarts: {:.1} k/s, success {ok_home}/{n}",
        ik_near * 1e-3,
        ik_home * 1e-3,
        n = targets.len()
    );
    println!(
        "collision checks ({} obstacles): {:.0} k/s on random configs ({:.0}% colliding), {:.0} k/s on free configs",
        world.len(),
        cc * 1e-3,
        100.0 * (hits as f64 / 10.0) / qs.len() as f64,
        cc_free * 1e-3
    );
    std::hint::black_box(acc);
}

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let padding = args.get(3).copied().unwrap_or(DEFAULT_PADDING);
    let planner = Planner::new(mounted_panda(), padding).expect("planner");
    println!("padding {padding} m");
    let world = tabletop_scene(14, 7);
    throughput(&planner, &world);
    let problems = problem_suite(&planner, &world, 100, 42);
    let mut opts = PlanOptions {
        try_straight_line: false,
        ..PlanOptions::default()
    };
    if let [si, res, step, ..] = args[..] {
        opts.shortcut_iterations = si as usize;
        opts.edge_resolution = res;
        opts.rrt_step = step;
    }
    let none = AllowedContacts::none();
    let (lo, hi) = (
        *planner.panda().lower_limits(),
        *planner.panda().upper_limits(),
    );
    let (mut rrt_t, mut full_t) = (Vec::new(), Vec::new());
    let (mut rrt_ok, mut ok, mut bad, mut checks, mut wps) = (0, 0, 0, 0u64, 0);
    let (mut len, mut dur) = (0.0, 0.0);
    for (k, p) in problems.iter().enumerate() {
        let v = free_validity(&planner, &world);
        let ro = opts.rrt_options(k as u64);
        let t0 = thread_cpu_ms();
        let (r, _) = rrt_connect(&v, &p.start, &[p.goal], &lo, &hi, &ro);
        rrt_t.push(thread_cpu_ms() - t0);
        rrt_ok += usize::from(r.is_ok());

        let o = PlanOptions {
            seed: k as u64,
            ..opts.clone()
        };
        let t0 = thread_cpu_ms();
        let r = planner
            .plan_to_joints(&p.start, &p.goal, &world, &o)
            .expect("valid input");
        full_t.push(thread_cpu_ms() - t0);
        checks += r.stats.collision_checks;
        if r.success() {
            ok += 1;
            wps += r.path.len();
            len += planner::state_space::path_length(&r.path);
            dur += r.trajectory.duration();
            let fine = o.edge_resolution / 10.0;
            let free = planner
                .path_is_collision_free(&r.path, &world, &none, 0.04, fine)
                .expect("recheck");
            bad += usize::from(!free);
        } else {
            println!("problem {k} failed: {:?}", r.failure);
        }
    }
    // The same problems as TCP pose goals, through the whole request pipeline with its
    // default heuristics (IK goal set, straight lines first, perturbation).
    let (mut pose_t, mut pose_ok, mut pose_bad, mut straight) = (Vec::new(), 0, 0, 0);
    for (k, p) in problems.iter().enumerate() {
        let goal = planner.panda().fk_tcp(&p.goal);
        let o = PlanOptions {
            seed: k as u64,
            ..PlanOptions::default()
        };
        let t0 = thread_cpu_ms();
        let r = planner
            .plan_to_pose(&p.start, &goal, &world, &o)
            .expect("valid input");
        pose_t.push(thread_cpu_ms() - t0);
        if r.success() {
            pose_ok += 1;
            straight += usize::from(r.heuristics.straight_line);
            let fine = o.edge_resolution / 10.0;
            let free = planner
                .path_is_collision_free(&r.path, &world, &none, 0.04, fine)
                .expect("recheck");
            pose_bad += usize::from(!free);
        }
    }
    let n = problems.len();
    let (m, p95, mx) = stats(pose_t);
    println!(
        "plan_to_pose (defaults): success {pose_ok}/{n} ({straight} by a straight line), median {m:.3} ms, p95 {p95:.3} ms, max {mx:.3} ms, {pose_bad} colliding on re-check"
    );
    let (m, p95, mx) = stats(rrt_t);
    println!(
        "RRT-Connect solve: success {rrt_ok}/{n}, median {m:.3} ms, p95 {p95:.3} ms, max {mx:.3} ms"
    );
    let (m, p95, mx) = stats(full_t);
    println!(
        "full plan_to_joints: success {ok}/{n}, median {m:.3} ms, p95 {p95:.3} ms, max {mx:.3} ms"
    );
    println!(
        "re-check at 10x finer resolution: {bad} colliding paths; mean checks/plan {:.0}, mean waypoints {:.1}",
        checks as f64 / n as f64,
        wps as f64 / ok.max(1) as f64
    );
    println!(
        "mean path length {:.3} rad, mean trajectory duration {:.3} s",
        len / ok.max(1) as f64,
        dur / ok.max(1) as f64
    );
}
