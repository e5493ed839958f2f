//! Seeded bidirectional RRT-Connect in joint space (Kuffner & LaValle 2000) with a goal
//! *set*: every collision-free IK solution is a root of the goal tree, so the planner can
//! reach whichever arm posture is easiest. [`RrtConnect`] is the [`MotionPlanner`] the
//! request pipeline uses.

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::PlanFailure;
use crate::motion_planner::{MotionPlanner, SolveStats};
use crate::robot::JointVector;
use crate::state_space::{dist2, JointSpace};
use crate::validity::{MotionValidity, Validity};

/// RRT-Connect settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtOptions {
    /// Largest extension per step (joint-space Euclidean distance, rad).
    pub step: f64,
    /// Edge validity resolution: largest joint move between collision checks (rad).
    pub resolution: f64,
    /// Iteration budget (each iteration is one sample plus one connect attempt).
    pub max_iterations: usize,
    /// Wall-clock cap. Only meant as a safety net: results are reproducible only
    /// while the iteration budget, not the time budget, ends the search.
    pub time_budget: Duration,
    /// RNG seed.
    pub seed: u64,
}

impl Default for RrtOptions {
    fn default() -> Self {
        Self {
            step: 0.8,
            resolution: 0.02,
            max_iterations: 4000,
            time_budget: Duration::from_secs(5),
            seed: 0,
        }
    }
}

/// [`SolveStats`] under the name callers of [`rrt_connect`] already use.
pub type RrtStats = SolveStats;

const ROOT: u32 = u32::MAX;

struct Tree {
    q: Vec<JointVector>,
    parent: Vec<u32>,
}

impl Tree {
    fn new(roots: &[JointVector]) -> Self {
        Self {
            q: roots.to_vec(),
            parent: vec![ROOT; roots.len()],
        }
    }

    // Linear scan: trees stay in the hundreds of nodes for table-top problems, where a
    // kd-tree's rebuild cost would dominate.
    fn nearest(&self, q: &JointVector) -> usize {
        let mut best = 0;
        let mut bd = f64::INFINITY;
        for (i, n) in self.q.iter().enumerate() {
            let d = dist2(n, q);
            if d < bd {
                bd = d;
                best = i;
            }
        }
        best
    }

    fn path_to_root(&self, mut i: usize) -> Vec<JointVector> {
        let mut out = vec![self.q[i]];
        while self.parent[i] != ROOT {
            i = self.parent[i] as usize;
            out.push(self.q[i]);
        }
        out
    }
}

#[derive(PartialEq, Eq)]
enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

fn extend<V: MotionValidity + ?Sized>(
    tree: &mut Tree,
    target: &JointVector,
    cq: &V,
    o: &RrtOptions,
) -> Extend {
    let near = tree.nearest(target);
    let qn = tree.q[near];
    let d = dist2(&qn, target).sqrt();
    let (qnew, reached) = if d <= o.step {
        (*target, true)
    } else {
        let s = o.step / d;
        (
            std::array::from_fn(|i| qn[i] + (target[i] - qn[i]) * s),
            false,
        )
    };
    if !cq.edge_free(&qn, &qnew, o.resolution) {
        return Extend::Trapped;
    }
    tree.q.push(qnew);
    tree.parent.push(near as u32);
    let idx = tree.q.len() - 1;
    if reached {
        Extend::Reached(idx)
    } else {
        Extend::Advanced(idx)
    }
}

fn connect<V: MotionValidity + ?Sized>(
    tree: &mut Tree,
    target: &JointVector,
    cq: &V,
    o: &RrtOptions,
) -> Extend {
    loop {
        match extend(tree, target, cq, o) {
            Extend::Advanced(_) => continue,
            other => return other,
        }
    }
}

/// RRT-Connect as a [`MotionPlanner`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RrtConnect {
    /// Step, resolution, budgets and seed.
    pub options: RrtOptions,
}

impl MotionPlanner for RrtConnect {
    fn solve<V: Validity + ?Sized>(
        &self,
        cq: &V,
        space: &JointSpace,
        start: &JointVector,
        goals: &[JointVector],
    ) -> (Result<Vec<JointVector>, PlanFailure>, SolveStats) {
        let opts = &self.options;
        let mut stats = SolveStats::default();
        if goals.is_empty() {
            return (Err(PlanFailure::GoalInCollision), stats);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let t0 = Instant::now();
        let mut a = Tree::new(std::slice::from_ref(start));
        let mut b = Tree::new(goals);
        let mut a_is_start = true;
        for it in 0..opts.max_iterations {
            stats.iterations = it + 1;
            if it % 16 == 15 && t0.elapsed() > opts.time_budget {
                break;
            }
            let sample = space.sample_uniform(&mut rng);
            let new = match extend(&mut a, &sample, cq, opts) {
                Extend::Trapped => None,
                Extend::Advanced(i) | Extend::Reached(i) => Some(i),
            };
            if let Some(ia) = new {
                let qa = a.q[ia];
                if let Extend::Reached(ib) = connect(&mut b, &qa, cq, opts) {
                    let mut pa = a.path_to_root(ia);
                    let pb = b.path_to_root(ib);
                    pa.reverse();
                    // pa ends at qa and pb starts at the same configuration.
                    pa.extend(pb.into_iter().skip(1));
                    if !a_is_start {
                        pa.reverse();
                    }
                    stats.nodes = a.q.len() + b.q.len();
                    return (Ok(pa), stats);
                }
            }
            std::mem::swap(&mut a, &mut b);
            a_is_start = !a_is_start;
        }
        stats.nodes = a.q.len() + b.q.len();
        (Err(PlanFailure::NoPathInBudget), stats)
    }
}

/// [`RrtConnect::solve`] with the joint limits given as two vectors.
pub fn rrt_connect<V: Validity + ?Sized>(
    cq: &V,
    start: &JointVector,
    goals: &[JointVector],
    lower: &JointVector,
    upper: &JointVector,
    opts: &RrtOptions,
) -> (Result<Vec<JointVector>, PlanFailure>, RrtStats) {
    let space = JointSpace {
        lower: *lower,
        upper: *upper,
    };
    RrtConnect { options: *opts }.solve(cq, &space, start, goals)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{AllowedContacts, CollisionQuery, CollisionWorld, RobotCollider, Shape};
    use crate::robot::Panda;
    use crate::scenes::at;

    #[test]
    fn finds_path_around_wall_and_is_deterministic() {
        let panda = Panda::new();
        let rc = RobotCollider::new(&panda, 0.0).expect("collider");
        let mut w = CollisionWorld::new();
        w.add_obstacle("wall", &Shape::cuboid(0.4, 0.02, 0.4), at(0.5, 0.0, 0.4))
            .expect("add");
        let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
        let start = [-0.8, 0.4, 0.0, -1.8, 0.0, 2.2, 0.8];
        let goal = [0.8, 0.4, 0.0, -1.8, 0.0, 2.2, 0.8];
        assert!(!cq.in_collision(&start) && !cq.in_collision(&goal));
        assert!(
            !CollisionQuery::edge_free(&cq, &start, &goal, 0.02),
            "the wall must block the straight line"
        );
        let o = RrtOptions {
            seed: 3,
            ..RrtOptions::default()
        };
        let solve = || {
            rrt_connect(
                &cq,
                &start,
                &[goal],
                panda.lower_limits(),
                panda.upper_limits(),
                &o,
            )
            .0
        };
        let (r1, r2) = (solve(), solve());
        let p1 = r1.expect("path");
        assert_eq!(p1, r2.expect("path"));
        assert_eq!(p1[0], start);
        assert_eq!(*p1.last().expect("non-empty"), goal);
        for s in p1.windows(2) {
            assert!(CollisionQuery::edge_free(&cq, &s[0], &s[1], 0.002));
        }
    }
}
