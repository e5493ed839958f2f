//! The paper's planning heuristics around the motion planner: straight lines first
//! (Cartesian, then joint space), goal perturbation after a failure, and the post-grasp
//! z-offset waypoint.

use nalgebra::{Isometry3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{PlanOptions, Planner};
use crate::collision::CollisionWorld;
use crate::error::{PlanFailure, PlannerError};
use crate::ik::IkOptions;
use crate::robot::{JointVector, DOF};
use crate::validity::{MotionValidity, PaddedValidity, StateValidity};

/// One planned leg: the path, whether a straight line sufficed, and the goal actually
/// reached (a perturbed one after a retry).
pub(super) struct Leg {
    pub(super) path: Vec<JointVector>,
    pub(super) straight: bool,
    pub(super) goal: Isometry3<f64>,
}

/// What the legs of one request share: validity and options, and the counters that
/// end up in the request's report.
pub(super) struct Ctx<'a> {
    pub(super) v: PaddedValidity<'a>,
    opts: &'a PlanOptions,
    pub(super) rrt_iterations: usize,
    pub(super) perturbation_tries: usize,
}

/// Failure of one attempt; `retry` says whether a perturbed goal could help.
struct Fail {
    reason: PlanFailure,
    retry: bool,
}

impl<'a> Ctx<'a> {
    pub(super) fn new(v: PaddedValidity<'a>, opts: &'a PlanOptions) -> Self {
        Self {
            v,
            opts,
            rrt_iterations: 0,
            perturbation_tries: 0,
        }
    }
}

impl Planner {
    /// The post-grasp z-offset heuristic around [`Self::plan_leg`]: with an object in
    /// hand, first to the goal raised by the offset, then down to it; when either leg
    /// fails, the direct leg. Returns the legs and whether the waypoint was used.
    pub(super) fn plan_legs(
        &self,
        ctx: &mut Ctx<'_>,
        start: &JointVector,
        goal: &Isometry3<f64>,
        world: &CollisionWorld,
    ) -> (Result<Vec<Leg>, PlanFailure>, bool) {
        let opts = ctx.opts;
        let use_z =
            !opts.ignore_collisions && world.has_attached() && opts.post_grasp_z_offset.is_some();
        if use_z {
            let dz = opts.post_grasp_z_offset.unwrap_or(0.0);
            let above = Isometry3::from_parts(
                Translation3::from(goal.translation.vector + Vector3::z() * dz),
                goal.rotation,
            );
            if let Ok(l1) = self.plan_leg(ctx, start, &above, 0) {
                let q_above = *l1.path.last().unwrap_or(start);
                if let Ok(l2) = self.plan_leg(ctx, &q_above, goal, 1) {
                    return (Ok(vec![l1, l2]), true);
                }
            }
        }
        (self.plan_leg(ctx, start, goal, 0).map(|l| vec![l]), false)
    }

    /// One leg with the perturbation heuristic around it.
    fn plan_leg(
        &self,
        ctx: &mut Ctx<'_>,
        start: &JointVector,
        goal: &Isometry3<f64>,
        leg: u64,
    ) -> Result<Leg, PlanFailure> {
        let o = ctx.opts;
        let base_seed = o
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(leg * 1000);
        let first = match self.attempt(ctx, start, goal, base_seed) {
            Ok((path, straight)) => {
                return Ok(Leg {
                    path,
                    straight,
                    goal: *goal,
                })
            }
            Err(f) => f,
        };
        if !first.retry || o.max_perturbation_tries == 0 || o.perturbation_sigma == 0.0 {
            return Err(first.reason);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(base_seed ^ 0x005e_ed0f_9e27);
        let normal = Normal::new(0.0, o.perturbation_sigma).map_err(|_| first.reason)?;
        for k in 1..=o.max_perturbation_tries {
            ctx.perturbation_tries += 1;
            let d = Vector3::new(
                normal.sample(&mut rng),
                normal.sample(&mut rng),
                normal.sample(&mut rng),
            );
            let g = Isometry3::from_parts(
                Translation3::from(goal.translation.vector + d),
                goal.rotation,
            );
            if let Some(ws) = &o.workspace {
                if !ws.contains(&g.translation.vector) {
                    continue;
                }
            }
            match self.attempt(ctx, start, &g, base_seed.wrapping_add(k as u64)) {
                Ok((path, straight)) => {
                    return Ok(Leg {
                        path,
                        straight,
                        goal: g,
                    })
                }
                Err(f) => {
                    if !f.retry {
                        break;
                    }
                }
            }
        }
        // The requested goal's own failure is what the caller can act on.
        Err(first.reason)
    }

    /// IK along the Cartesian segment from the current TCP pose to `goal`.
    fn cartesian_line(
        &self,
        start: &JointVector,
        goal: &Isometry3<f64>,
        steps: usize,
        ik: &IkOptions,
    ) -> Option<Vec<JointVector>> {
        let from = self.panda.fk_tcp(start);
        let steps = steps.max(1);
        let mut q = *start;
        let mut path = vec![q];
        for k in 1..=steps {
            let t = k as f64 / steps as f64;
            let pose = from.lerp_slerp(goal, t);
            let next = self.panda.ik_from(&pose, &q, ik)?;
            // A jump means IK switched branches: the line is not followable.
            if (0..DOF).any(|i| (next[i] - q[i]).abs() > 0.25) {
                return None;
            }
            q = next;
            path.push(q);
        }
        Some(path)
    }

    fn attempt(
        &self,
        ctx: &mut Ctx<'_>,
        start: &JointVector,
        goal: &Isometry3<f64>,
        seed: u64,
    ) -> Result<(Vec<JointVector>, bool), Fail> {
        let o = ctx.opts;
        if o.ignore_collisions {
            return match self.cartesian_line(start, goal, o.cartesian_steps, &o.ik) {
                Some(p) => Ok((p, true)),
                None => {
                    let reach = self.panda.ik(goal, Some(start), seed, &o.ik);
                    let reason = if reach.is_ok() {
                        PlanFailure::LineInfeasible
                    } else {
                        PlanFailure::Unreachable
                    };
                    Err(Fail {
                        reason,
                        retry: true,
                    })
                }
            };
        }
        let res = o.edge_resolution;
        let cq = &ctx.v;
        let goals = match self
            .panda
            .ik_many(goal, Some(start), seed, o.goal_configs.max(1), &o.ik)
        {
            Ok(g) => g,
            Err(PlannerError::IkFailed(_)) => {
                // Far beyond reach: a 1 cm nudge cannot help.
                let far = (goal.translation.vector
                    - self.panda.fk_all(&[0.0; DOF], 0.0)[2].translation.vector)
                    .norm()
                    > self.panda.reach_bound() + 5.0 * o.perturbation_sigma;
                return Err(Fail {
                    reason: PlanFailure::Unreachable,
                    retry: !far,
                });
            }
            Err(_) => {
                return Err(Fail {
                    reason: PlanFailure::Unreachable,
                    retry: false,
                })
            }
        };
        let free: Vec<JointVector> = goals.into_iter().filter(|g| cq.config_free(g)).collect();
        if free.is_empty() {
            return Err(Fail {
                reason: PlanFailure::GoalInCollision,
                retry: true,
            });
        }
        if o.try_straight_line {
            if let Some(line) = self.cartesian_line(start, goal, o.cartesian_steps, &o.ik) {
                if line.windows(2).all(|w| cq.edge_free(&w[0], &w[1], res)) {
                    return Ok((line, true));
                }
            }
            for g in free.iter().take(2) {
                if cq.edge_free(start, g, res) {
                    return Ok((vec![*start, *g], true));
                }
            }
        }
        let (r, iterations) = self.search(cq, start, &free, o, seed);
        ctx.rrt_iterations += iterations;
        r.map(|p| (p, false)).map_err(|reason| Fail {
            reason,
            retry: true,
        })
    }
}
