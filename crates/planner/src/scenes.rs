//! Reproducible test and benchmark scenes: an RLBench-like table-top with a shelf and
//! boxes, and a fixed suite of seeded joint-space planning problems in it.
//!
//! A test fixture, not part of the planner: it is compiled for the crate's own unit
//! tests and behind the `test-support` feature, which the crate's dev-dependency on
//! itself turns on for its integration tests, benches and examples.

use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::collision::{AllowedContacts, CollisionWorld, Shape};
use crate::request::Planner;
use crate::robot::{JointVector, Panda, DOF};
use crate::validity::PaddedValidity;

/// Translation-only pose, shorthand when building scenes.
pub fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
}

/// Where the simulator mounts the robot base (RLBench: world (-0.268, 0, 0.752)).
pub fn rlbench_base_pose() -> Isometry3<f64> {
    Isometry3::translation(-0.268, 0.0, 0.752)
}

/// A Panda mounted at [`rlbench_base_pose`].
pub fn mounted_panda() -> Panda {
    let mut p = Panda::new();
    p.set_base_pose(rlbench_base_pose());
    p
}

/// Table top height (m).
pub const TABLE_Z: f64 = 0.752;

/// A table, a shelf (two sides, back, middle board, top) and `boxes` seeded boxes on the
/// table, kept away from the robot base. `boxes = 14` gives a 20-obstacle scene.
pub fn tabletop_scene(boxes: usize, seed: u64) -> CollisionWorld {
    let mut w = CollisionWorld::new();
    let add = |w: &mut CollisionWorld, name: &str, s: Shape, x: f64, y: f64, z: f64| {
        // Names are unique and shapes valid by construction.
        w.add_obstacle(name, &s, Isometry3::translation(x, y, z))
            .expect("scene obstacle");
    };
    add(
        &mut w,
        "table",
        Shape::cuboid(1.6, 1.6, 0.05),
        0.2,
        0.0,
        TABLE_Z - 0.025,
    );
    // Shelf in front-left of the robot, opening towards -x (the robot).
    let (sx, sy) = (0.55, 0.3);
    add(
        &mut w,
        "shelf_left",
        Shape::cuboid(0.3, 0.02, 0.5),
        sx,
        sy - 0.2,
        TABLE_Z + 0.25,
    );
    add(
        &mut w,
        "shelf_right",
        Shape::cuboid(0.3, 0.02, 0.5),
        sx,
        sy + 0.2,
        TABLE_Z + 0.25,
    );
    add(
        &mut w,
        "shelf_back",
        Shape::cuboid(0.02, 0.42, 0.5),
        sx + 0.15,
        sy,
        TABLE_Z + 0.25,
    );
    add(
        &mut w,
        "shelf_board",
        Shape::cuboid(0.3, 0.42, 0.02),
        sx,
        sy,
        TABLE_Z + 0.25,
    );
    add(
        &mut w,
        "shelf_top",
        Shape::cuboid(0.3, 0.42, 0.02),
        sx,
        sy,
        TABLE_Z + 0.5,
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut k = 0;
    while k < boxes {
        let x = rng.random_range(0.05..0.6);
        let y = rng.random_range(-0.5..0.05);
        let s = Vector3::new(
            rng.random_range(0.04..0.12),
            rng.random_range(0.04..0.12),
            rng.random_range(0.04..0.25),
        );
        add(
            &mut w,
            &format!("box{k}"),
            Shape::cuboid(s.x, s.y, s.z),
            x,
            y,
            TABLE_Z + s.z * 0.5,
        );
        k += 1;
    }
    w
}

/// A joint-space planning problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problem {
    /// Start configuration.
    pub start: JointVector,
    /// Goal configuration.
    pub goal: JointVector,
}

/// `n` seeded problems in `world` whose start and goal are collision-free for the
/// padded robot, have the TCP above the table in front of the robot, and whose straight
/// joint-space line collides (so RRT-Connect has to work).
pub fn problem_suite(
    planner: &Planner,
    world: &CollisionWorld,
    n: usize,
    seed: u64,
) -> Vec<Problem> {
    let panda = planner.panda();
    // Querying with no rules cannot fail on names.
    let cq = planner
        .padded_collider()
        .query(world, &AllowedContacts::none(), 0.04)
        .expect("query without rules");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = (*panda.lower_limits(), *panda.upper_limits());
    let sample = |rng: &mut ChaCha8Rng| loop {
        let q: JointVector = std::array::from_fn(|i| rng.random_range(lo[i]..=hi[i]));
        let t = panda.fk_tcp(&q).translation.vector;
        if t.z > TABLE_Z + 0.05 && t.z < TABLE_Z + 0.7 && t.x > -0.1 && !cq.in_collision(&q) {
            return q;
        }
    };
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let start = sample(&mut rng);
        let goal = sample(&mut rng);
        let m = (0..DOF)
            .map(|i| (goal[i] - start[i]).abs())
            .fold(0.0, f64::max);
        if m > 0.5 && !cq.edge_free(&start, &goal, 0.02) {
            out.push(Problem { start, goal });
        }
    }
    out
}

/// `n` configurations drawn uniformly within the joint limits from `seed`.
pub fn random_configs(panda: &Panda, n: usize, seed: u64) -> Vec<JointVector> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            std::array::from_fn(|i| {
                let (lo, hi) = panda.joint_limits()[i];
                rng.random_range(lo..hi)
            })
        })
        .collect()
}

/// IK seeds 0.1 rad away from each of `qs` per joint (alternating sign, clamped to the
/// limits): the planner's typical Cartesian-line case.
pub fn near_seeds(panda: &Panda, qs: &[JointVector]) -> Vec<JointVector> {
    qs.iter()
        .map(|q| {
            let mut s = *q;
            for (i, x) in s.iter_mut().enumerate() {
                *x += if i % 2 == 0 { 0.1 } else { -0.1 };
            }
            panda.clamp(&mut s);
            s
        })
        .collect()
}

/// The padded and nominal validity of `planner` in `world` with no allowed contacts.
pub fn free_validity<'a>(planner: &'a Planner, world: &'a CollisionWorld) -> PaddedValidity<'a> {
    // Querying with no rules cannot fail on names.
    let none = AllowedContacts::none();
    PaddedValidity {
        padded: planner
            .padded_collider()
            .query(world, &none, 0.04)
            .expect("query without rules"),
        nominal: planner
            .nominal_collider()
            .query(world, &none, 0.04)
            .expect("query without rules"),
    }
}
