//! End-to-end planning: validity at 10x finer resolution, determinism, failure reasons
//! and the z-offset / perturbation heuristics.

use nalgebra::{Isometry3, Translation3, Vector3};
use planner::collision::{AllowedContacts, CollisionWorld, Shape};
use planner::error::{PlanFailure, PlannerError};
use planner::request::{PlanOptions, PlanResult, Planner, Workspace, DEFAULT_PADDING};
use planner::robot::{PandaFrame, DOF};
use planner::scenes::{mounted_panda, problem_suite, tabletop_scene, TABLE_Z};

fn planner() -> Planner {
    Planner::new(mounted_panda(), DEFAULT_PADDING).expect("planner")
}

fn table_only() -> CollisionWorld {
    let mut w = CollisionWorld::new();
    w.add_obstacle(
        "table",
        &Shape::cuboid(1.6, 1.6, 0.05),
        Isometry3::translation(0.2, 0.0, TABLE_Z - 0.025),
    )
    .expect("table");
    w
}

/// A reachable goal in front of the robot with the gripper pointing down.
/// Adds an obstacle centred at `centre` (axis-aligned).
fn add_at(
    world: &mut CollisionWorld,
    name: &str,
    shape: Shape,
    centre: impl Into<Translation3<f64>>,
) {
    world
        .add_obstacle(name, &shape, centre.into().into())
        .expect("a new obstacle name");
}

const GOAL_Q: [f64; 7] = [0.3, 0.4, 0.0, -1.8, 0.0, 2.2, 0.8];

fn check_trajectory(p: &Planner, r: &PlanResult, o: &PlanOptions, start: &[f64; 7]) {
    let tr = &r.trajectory;
    assert!(tr.len() >= 2);
    assert_eq!(tr.positions[0], *start);
    assert_eq!(tr.positions.last(), r.path.last());
    assert!(tr.velocities[0].iter().all(|v| v.abs() < 1e-12));
    assert!(tr
        .velocities
        .last()
        .expect("last")
        .iter()
        .all(|v| *v == 0.0));
    let vmax = p.panda().velocity_limits();
    for (k, (t, v)) in tr.times.iter().zip(&tr.velocities).enumerate() {
        assert!((t - k as f64 * o.control_period).abs() < 1e-9);
        for i in 0..DOF {
            assert!(v[i].abs() <= vmax[i] * o.velocity_scale + 1e-9);
        }
    }
}

#[test]
fn planned_paths_survive_a_ten_times_finer_recheck() {
    let p = planner();
    let world = tabletop_scene(14, 7);
    let problems = problem_suite(&p, &world, 12, 99);
    let mut rrt_used = 0;
    for (k, pr) in problems.iter().enumerate() {
        let goal = p.panda().fk_tcp(&pr.goal);
        let o = PlanOptions {
            seed: k as u64,
            ..PlanOptions::default()
        };
        let r = p
            .plan_to_pose(&pr.start, &goal, &world, &o)
            .expect("valid input");
        assert!(r.success(), "problem {k}: {:?}", r.failure);
        if !r.heuristics.straight_line {
            rrt_used += 1;
        }
        let fine = o.edge_resolution / 10.0;
        let free = p
            .path_is_collision_free(&r.path, &world, &o.allowed, o.finger_opening, fine)
            .expect("recheck");
        assert!(free, "problem {k} collides on the fine re-check");
        let reached = p.panda().fk_tcp(&r.final_q().expect("path"));
        let used = r.heuristics.goal_used;
        assert!((reached.translation.vector - used.translation.vector).norm() < 1e-4);
        assert!(reached.rotation.angle_to(&used.rotation) < 1e-3);
        check_trajectory(&p, &r, &o, &pr.start);
    }
    assert!(
        rrt_used > 0,
        "the suite should need RRT-Connect at least once"
    );
}

#[test]
fn joint_space_plans_survive_the_recheck() {
    let p = planner();
    let world = tabletop_scene(14, 7);
    for (k, pr) in problem_suite(&p, &world, 20, 5).iter().enumerate() {
        let o = PlanOptions {
            seed: k as u64,
            ..PlanOptions::default()
        };
        let r = p
            .plan_to_joints(&pr.start, &pr.goal, &world, &o)
            .expect("input");
        assert!(r.success(), "problem {k}: {:?}", r.failure);
        assert!(p
            .path_is_collision_free(&r.path, &world, &o.allowed, 0.04, o.edge_resolution / 10.0)
            .expect("recheck"));
    }
}

#[test]
fn planning_is_deterministic_per_seed() {
    let p = planner();
    let world = tabletop_scene(14, 7);
    let pr = problem_suite(&p, &world, 3, 1)[2];
    let goal = p.panda().fk_tcp(&pr.goal);
    let run = |seed| {
        let o = PlanOptions {
            seed,
            try_straight_line: false,
            ..PlanOptions::default()
        };
        p.plan_to_pose(&pr.start, &goal, &world, &o).expect("input")
    };
    let (a, b, c) = (run(4), run(4), run(5));
    assert!(a.success() && c.success());
    assert_eq!(a.path, b.path);
    assert_eq!(a.trajectory, b.trajectory);
    assert_eq!(a.heuristics, b.heuristics);
    assert_eq!(a.stats.collision_checks, b.stats.collision_checks);
    assert_ne!(a.path, c.path, "another seed should explore differently");
}

#[test]
fn straight_line_suffices_in_free_space() {
    let p = planner();
    let world = table_only();
    let start = p.panda().home();
    let goal = p.panda().fk_tcp(&GOAL_Q);
    let o = PlanOptions::default();
    let r = p.plan_to_pose(&start, &goal, &world, &o).expect("input");
    assert!(r.success(), "{:?}", r.failure);
    assert!(r.heuristics.straight_line);
    assert_eq!(r.stats.rrt_iterations, 0);
    assert_eq!(r.heuristics.perturbation_tries, 0);
    check_trajectory(&p, &r, &o, &start);
}

#[test]
fn ignore_collisions_follows_a_cartesian_line_through_obstacles() {
    let p = planner();
    let mut world = table_only();
    let start = p.panda().home();
    let a = p.panda().fk_tcp(&start);
    let goal = Isometry3::from_parts(
        Translation3::from(a.translation.vector + Vector3::new(0.05, 0.2, -0.2)),
        a.rotation,
    );
    let mid = a.translation.vector.lerp(&goal.translation.vector, 0.5);
    add_at(&mut world, "wall", Shape::cuboid(0.4, 0.02, 0.4), mid);
    let blocked = p
        .plan_to_pose(
            &start,
            &goal,
            &world,
            &PlanOptions {
                max_iterations: 50,
                ..PlanOptions::default()
            },
        )
        .expect("input");
    let o = PlanOptions {
        ignore_collisions: true,
        ..PlanOptions::default()
    };
    let r = p.plan_to_pose(&start, &goal, &world, &o).expect("input");
    assert!(r.success(), "{:?}", r.failure);
    assert!(r.heuristics.straight_line);
    assert_eq!(r.path.len(), o.cartesian_steps + 1);
    let (pa, pb) = (a.translation.vector, goal.translation.vector);
    for q in &r.path {
        let x = p.panda().fk_tcp(q).translation.vector;
        let t = ((x - pa).dot(&(pb - pa)) / (pb - pa).norm_squared()).clamp(0.0, 1.0);
        assert!(
            (x - (pa + (pb - pa) * t)).norm() < 1e-3,
            "TCP leaves the line"
        );
    }
    assert!(!p
        .path_is_collision_free(&r.path, &world, &o.allowed, 0.04, 0.01)
        .expect("check"));
    // With collision checking the wall forces a detour (or a failure in 50 iterations).
    assert!(!blocked.success() || !blocked.heuristics.straight_line);
}

#[test]
fn unreachable_goal_fails_fast_with_the_right_reason() {
    let p = planner();
    let world = table_only();
    let far = Isometry3::translation(2.5, 0.0, 1.0);
    let r = p
        .plan_to_pose(&p.panda().home(), &far, &world, &PlanOptions::default())
        .expect("input");
    assert_eq!(r.failure, Some(PlanFailure::Unreachable));
    assert_eq!(r.stats.rrt_iterations, 0);
    assert_eq!(
        r.heuristics.perturbation_tries, 0,
        "no point nudging a goal metres away"
    );
    assert!(r.path.is_empty() && r.trajectory.is_empty());
    // Just beyond the arm's reach: IK restarts and perturbations run, then give up.
    let base = p.panda().base_pose().translation.vector;
    let edge = Isometry3::translation(base.x + 1.0, base.y, base.z + 0.333);
    let r = p
        .plan_to_pose(&p.panda().home(), &edge, &world, &PlanOptions::default())
        .expect("input");
    assert_eq!(r.failure, Some(PlanFailure::Unreachable));
    assert_eq!(r.stats.rrt_iterations, 0);
}

#[test]
fn other_failure_reasons() {
    let p = planner();
    let mut world = table_only();
    let home = p.panda().home();
    let goal = p.panda().fk_tcp(&GOAL_Q);
    let o = PlanOptions {
        max_perturbation_tries: 0,
        ..PlanOptions::default()
    };
    // Goal inside a box.
    let g = goal.translation.vector;
    add_at(&mut world, "crate", Shape::cuboid(0.3, 0.3, 0.3), g);
    let r = p.plan_to_pose(&home, &goal, &world, &o).expect("input");
    assert_eq!(r.failure, Some(PlanFailure::GoalInCollision));
    let r = p
        .plan_to_pose(&home, &goal, &world, &PlanOptions::default())
        .expect("input");
    assert_eq!(r.failure, Some(PlanFailure::GoalInCollision));
    assert_eq!(
        r.heuristics.perturbation_tries, 10,
        "every try is used and reported"
    );
    world.remove("crate").expect("remove");
    // Start in collision, then allowed by RLBench's rule.
    let hand = p.panda().fk_all(&home, 0.04)[PandaFrame::Link5 as usize]
        .translation
        .vector;
    add_at(&mut world, "bar", Shape::Sphere { radius: 0.05 }, hand);
    let r = p.plan_to_pose(&home, &goal, &world, &o).expect("input");
    assert_eq!(r.failure, Some(PlanFailure::StartInCollision));
    let relaxed = PlanOptions {
        ignore_start_contacts: true,
        ..o.clone()
    };
    let r = p
        .plan_to_pose(&home, &goal, &world, &relaxed)
        .expect("input");
    assert!(r.success(), "{:?}", r.failure);
    assert!(r.heuristics.start_contacts_relaxed >= 1);
    world.remove("bar").expect("remove");
    // Outside RLBench's workspace (below the table top).
    let low = Isometry3::from_parts(Translation3::new(0.3, 0.0, 0.70), goal.rotation);
    let ws = PlanOptions {
        workspace: Some(Workspace::rlbench()),
        ..o.clone()
    };
    let r = p.plan_to_pose(&home, &low, &world, &ws).expect("input");
    assert_eq!(r.failure, Some(PlanFailure::OutsideWorkspace));
    // Start outside the joint limits.
    let mut bad = home;
    bad[3] = 0.5;
    let r = p.plan_to_pose(&bad, &goal, &world, &o).expect("input");
    assert_eq!(r.failure, Some(PlanFailure::StartOutOfLimits));
    // Invalid input is an error, not a panic.
    let mut nan = goal;
    nan.translation.vector.y = f64::NAN;
    assert!(matches!(
        p.plan_to_pose(&home, &nan, &world, &o),
        Err(PlannerError::InvalidInput(_))
    ));
    let mut nanq = home;
    nanq[0] = f64::NAN;
    assert!(matches!(
        p.plan_to_pose(&nanq, &goal, &world, &o),
        Err(PlannerError::InvalidInput(_))
    ));
    let bad_opts = PlanOptions {
        control_period: 0.0,
        ..o.clone()
    };
    assert!(p.plan_to_pose(&home, &goal, &world, &bad_opts).is_err());
    let unknown = PlanOptions {
        allowed: AllowedContacts::none().gripper("ghost"),
        ..o
    };
    assert!(matches!(
        p.plan_to_pose(&home, &goal, &world, &unknown),
        Err(PlannerError::UnknownName(_))
    ));
}

#[test]
fn allowed_contacts_let_the_gripper_close_on_an_object() {
    let p = planner();
    let mut world = table_only();
    let goal = p.panda().fk_tcp(&GOAL_Q);
    let g = goal.translation.vector;
    add_at(&mut world, "ball", Shape::Sphere { radius: 0.05 }, g);
    let o = PlanOptions {
        max_perturbation_tries: 0,
        ..PlanOptions::default()
    };
    let r = p
        .plan_to_pose(&p.panda().home(), &goal, &world, &o)
        .expect("input");
    assert_eq!(r.failure, Some(PlanFailure::GoalInCollision));
    let o = PlanOptions {
        allowed: AllowedContacts::none().gripper("ball"),
        ..o
    };
    let r = p
        .plan_to_pose(&p.panda().home(), &goal, &world, &o)
        .expect("input");
    assert!(r.success(), "{:?}", r.failure);
}

#[test]
fn perturbation_heuristic_moves_the_goal_off_a_small_obstacle() {
    let p = planner();
    let mut world = table_only();
    let goal = p.panda().fk_tcp(&GOAL_Q);
    // A pebble in the left finger at the goal: every IK solution collides, since the
    // finger pose depends only on the TCP pose.
    let finger = p.panda().fk_all(&GOAL_Q, 0.04)[PandaFrame::LeftFinger as usize];
    let c = finger * nalgebra::Point3::new(0.0, 0.0105, 0.03);
    add_at(&mut world, "pebble", Shape::Sphere { radius: 0.005 }, c);
    let home = p.panda().home();
    let off = PlanOptions {
        max_perturbation_tries: 0,
        ..PlanOptions::default()
    };
    let r = p.plan_to_pose(&home, &goal, &world, &off).expect("input");
    assert_eq!(r.failure, Some(PlanFailure::GoalInCollision));
    let on = PlanOptions {
        perturbation_sigma: 0.03,
        max_perturbation_tries: 10,
        ..PlanOptions::default()
    };
    let r = p.plan_to_pose(&home, &goal, &world, &on).expect("input");
    assert!(r.success(), "{:?}", r.failure);
    let tries = r.heuristics.perturbation_tries;
    assert!((1..=10).contains(&tries));
    let used = r.heuristics.goal_used;
    let shift = used.translation.vector - goal.translation.vector;
    assert!(shift.norm() > 0.0 && shift.norm() < 0.3);
    assert!(
        used.rotation.angle_to(&goal.rotation) < 1e-12,
        "only the position is perturbed"
    );
    let reached = p.panda().fk_tcp(&r.final_q().expect("path"));
    assert!((reached.translation.vector - used.translation.vector).norm() < 1e-4);
}

#[test]
fn z_offset_waypoint_is_inserted_only_when_holding_an_object() {
    let p = planner();
    let mut world = table_only();
    let home = p.panda().home();
    let goal = p.panda().fk_tcp(&GOAL_Q);
    let o = PlanOptions::default();
    let dz = o.post_grasp_z_offset.expect("default on");
    let above = goal.translation.vector + Vector3::new(0.0, 0.0, dz);
    let passes_above = |r: &PlanResult| {
        r.path
            .iter()
            .any(|q| (p.panda().fk_tcp(q).translation.vector - above).norm() < 1e-4)
    };
    let free = p.plan_to_pose(&home, &goal, &world, &o).expect("input");
    assert!(free.success());
    assert!(!free.heuristics.z_offset_waypoint);
    assert!(!passes_above(&free));
    // A 10 cm cube held 5 cm beyond the TCP (it overlaps the fingers, which is allowed
    // for attached objects).
    world
        .add_obstacle("cube", &Shape::cuboid(0.1, 0.1, 0.1), Isometry3::identity())
        .expect("add");
    world
        .attach("cube", Isometry3::translation(0.0, 0.0, 0.1534))
        .expect("attach");
    let held = p.plan_to_pose(&home, &goal, &world, &o).expect("input");
    assert!(held.success(), "{:?}", held.failure);
    assert!(held.heuristics.z_offset_waypoint);
    assert!(
        passes_above(&held),
        "path must pass the waypoint above the goal"
    );
    // The last leg goes straight down from the waypoint.
    let last = p.panda().fk_tcp(&held.final_q().expect("path"));
    assert!((last.translation.vector - goal.translation.vector).norm() < 1e-4);
    let off = PlanOptions {
        post_grasp_z_offset: None,
        ..o.clone()
    };
    let r = p.plan_to_pose(&home, &goal, &world, &off).expect("input");
    assert!(r.success() && !r.heuristics.z_offset_waypoint && !passes_above(&r));
    // The held cube is checked too: this goal keeps the fingers 8 cm above the table
    // but pushes the cube 1 cm into it.
    let low = Isometry3::from_parts(
        Translation3::new(goal.translation.x, goal.translation.y, TABLE_Z + 0.09),
        goal.rotation,
    );
    let r = p
        .plan_to_pose(
            &home,
            &low,
            &world,
            &PlanOptions {
                max_perturbation_tries: 0,
                ..off
            },
        )
        .expect("input");
    assert_eq!(r.failure, Some(PlanFailure::GoalInCollision));
}

#[test]
fn planner_is_shareable_across_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Planner>();
    send_sync::<CollisionWorld>();
    let p = planner();
    let world = table_only();
    let home = p.panda().home();
    assert_eq!(
        p.first_collision(&home, &world, &AllowedContacts::none(), 0.04),
        Ok(None)
    );
    let goal = p.panda().fk_tcp(&GOAL_Q);
    let results: Vec<_> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2)
            .map(|_| s.spawn(|| p.plan_to_pose(&home, &goal, &world, &PlanOptions::default())))
            .collect();
        hs.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    assert_eq!(
        results[0].as_ref().map(|r| &r.path),
        results[1].as_ref().map(|r| &r.path)
    );
}

#[test]
fn grasp_goals_may_come_closer_to_the_table_than_the_padding() {
    let p = planner();
    let world = table_only();
    let home = p.panda().home();
    let down = p.panda().fk_tcp(&GOAL_Q).rotation;
    // Finger boxes end 12.5 mm beyond the TCP: this goal leaves 2.5 mm to the table,
    // inside the 1 cm planning padding but free for the nominal robot.
    let goal = Isometry3::from_parts(Translation3::new(0.35, 0.1, TABLE_Z + 0.015), down);
    let q = p
        .panda()
        .ik(&goal, Some(&GOAL_Q), 0, &Default::default())
        .expect("ik");
    assert_eq!(
        p.first_collision(&q, &world, &AllowedContacts::none(), 0.04),
        Ok(None)
    );
    let padded = p
        .padded_collider()
        .query(&world, &AllowedContacts::none(), 0.04)
        .expect("q");
    assert!(
        padded.in_collision(&q),
        "the goal must lie inside the padding for this test"
    );
    let o = PlanOptions {
        max_perturbation_tries: 0,
        ..PlanOptions::default()
    };
    let r = p.plan_to_pose(&home, &goal, &world, &o).expect("input");
    assert!(r.success(), "{:?}", r.failure);
    assert!(p
        .path_is_collision_free(&r.path, &world, &o.allowed, 0.04, o.edge_resolution / 10.0)
        .expect("recheck"));
    // 5 mm into the table is rejected.
    let into = Isometry3::from_parts(Translation3::new(0.35, 0.1, TABLE_Z + 0.0075), down);
    let r = p.plan_to_pose(&home, &into, &world, &o).expect("input");
    assert_eq!(r.failure, Some(PlanFailure::GoalInCollision));
}

#[test]
fn exhausted_budget_reports_no_path() {
    let p = planner();
    let world = tabletop_scene(14, 7);
    let pr = problem_suite(&p, &world, 1, 3)[0];
    let o = PlanOptions {
        max_iterations: 1,
        try_straight_line: false,
        max_perturbation_tries: 0,
        ..PlanOptions::default()
    };
    let r = p
        .plan_to_joints(&pr.start, &pr.goal, &world, &o)
        .expect("input");
    assert_eq!(r.failure, Some(PlanFailure::NoPathInBudget));
    assert_eq!(r.stats.rrt_iterations, 1);
    let goal = p.panda().fk_tcp(&pr.goal);
    let o = PlanOptions {
        max_iterations: 0,
        ..o
    };
    let r = p.plan_to_pose(&pr.start, &goal, &world, &o).expect("input");
    assert_eq!(r.failure, Some(PlanFailure::NoPathInBudget));
}
