//! Collision queries: one robot, one world and one set of allowed contacts, checked at
//! many configurations.

use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::Isometry3;
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::{Pose, Vector};

use super::{AllowedContacts, Body, CollisionWorld, Contact, ContactRule, RobotCollider};
use crate::convert::pose_to_parry;
use crate::error::PlannerError;
use crate::narrow_phase::{hit, segment_distance2, within};
use crate::robot::{JointVector, PandaFrame, FRAME_NAMES, NUM_FRAMES};
use crate::validity::discrete_edge_free;

const GRIPPER_MASK: u16 = (1 << PandaFrame::Hand as usize)
    | (1 << PandaFrame::LeftFinger as usize)
    | (1 << PandaFrame::RightFinger as usize);
const ALL_LINKS: u16 = (1 << NUM_FRAMES) - 1;
/// Links that a held object may always touch: it sits in the hand.
const ATTACHED_DEFAULT_MASK: u16 =
    GRIPPER_MASK | (1 << PandaFrame::Link7 as usize) | (1 << PandaFrame::Link8 as usize);

/// Broad-phase candidates kept on the stack; more spill to a `Vec`.
const MAX_CANDIDATES: usize = 64;

/// Robot shapes handled per query (the Panda has 12); extra shapes are ignored.
const MAX_SHAPES: usize = 16;

impl RobotCollider {
    /// Prepares a query against `world` under `allowed`; fails on unknown names.
    pub fn query<'a>(
        &'a self,
        world: &'a CollisionWorld,
        allowed: &AllowedContacts,
        finger: f64,
    ) -> Result<CollisionQuery<'a>, PlannerError> {
        // Rules are resolved once into per-obstacle link bitmasks and index pairs: the
        // per-configuration loop then tests bits instead of matching names.
        let nobs = world.obstacles.len();
        let mut link_mask = vec![0u16; nobs];
        for (i, o) in world.obstacles.iter().enumerate() {
            if o.attached.is_some() {
                link_mask[i] = ATTACHED_DEFAULT_MASK;
            }
        }
        let mut obs_pairs = Vec::new();
        let mut self_off = vec![false; self.self_pairs.len()];
        let link_index = |n: &str| FRAME_NAMES.iter().position(|f| *f == n);
        for rule in &allowed.rules {
            match rule {
                ContactRule::ObstacleVsRobot(n) => link_mask[world.index(n)?] = ALL_LINKS,
                ContactRule::ObstacleVsGripper(n) => link_mask[world.index(n)?] |= GRIPPER_MASK,
                ContactRule::Pair(a, b) => match (link_index(a), link_index(b)) {
                    (Some(la), Some(lb)) => {
                        for (k, &(x, y)) in self.self_pairs.iter().enumerate() {
                            let (fx, fy) =
                                (self.links[x as usize].frame, self.links[y as usize].frame);
                            if (fx == la && fy == lb) || (fx == lb && fy == la) {
                                self_off[k] = true;
                            }
                        }
                    }
                    (Some(l), None) => link_mask[world.index(b)?] |= 1 << l,
                    (None, Some(l)) => link_mask[world.index(a)?] |= 1 << l,
                    (None, None) => {
                        let (ia, ib) = (world.index(a)?, world.index(b)?);
                        obs_pairs.push((ia.min(ib), ia.max(ib)));
                    }
                },
            }
        }
        let finger = if finger.is_finite() {
            finger
        } else {
            crate::robot::FINGER_OPEN
        };
        Ok(CollisionQuery {
            robot: self,
            world,
            link_mask,
            obs_pairs,
            self_off,
            finger,
            checks: AtomicU64::new(0),
        })
    }
}

/// A robot + world + allowed-contact combination ready for repeated checks.
/// `Sync`, so edge or configuration checks can be spread over rayon workers.
pub struct CollisionQuery<'a> {
    robot: &'a RobotCollider,
    world: &'a CollisionWorld,
    link_mask: Vec<u16>,
    obs_pairs: Vec<(usize, usize)>,
    self_off: Vec<bool>,
    finger: f64,
    checks: AtomicU64,
}

impl<'a> CollisionQuery<'a> {
    /// Number of configuration checks performed so far.
    pub fn checks(&self) -> u64 {
        self.checks.load(Ordering::Relaxed)
    }

    /// The robot collider.
    pub fn robot(&self) -> &'a RobotCollider {
        self.robot
    }

    /// Also allows every contact present at `q` (RLBench makes shapes that already
    /// touch the arm non-collidable before planning). Returns how many obstacles were
    /// relaxed.
    pub fn allow_contacts_at(&mut self, q: &JointVector) -> usize {
        let mut n = 0;
        while let Some(c) = self.first_collision(q) {
            let mut changed = false;
            for (body, other) in [(c.a, c.b), (c.b, c.a)] {
                if let Body::Obstacle(i) = body {
                    match other {
                        Body::Link(l) => {
                            self.link_mask[i] |= 1 << l;
                            changed = true;
                        }
                        Body::Obstacle(j) => {
                            self.obs_pairs.push((i.min(j), i.max(j)));
                            changed = true;
                        }
                    }
                    break;
                }
            }
            if !changed {
                // Self-collision cannot be relaxed by ignoring obstacles.
                break;
            }
            n += 1;
        }
        n
    }

    fn obs_pair_allowed(&self, a: usize, b: usize) -> bool {
        let p = (a.min(b), a.max(b));
        self.obs_pairs.contains(&p)
    }

    /// True when `q` collides.
    #[inline]
    pub fn in_collision(&self, q: &JointVector) -> bool {
        self.first_collision(q).is_some()
    }

    /// The first collision found at `q`, if any.
    pub fn first_collision(&self, q: &JointVector) -> Option<Contact> {
        self.checks.fetch_add(1, Ordering::Relaxed);
        let robot = self.robot;
        let mut frames = [Isometry3::identity(); NUM_FRAMES];
        robot.panda.fk_all_into(q, self.finger, &mut frames);
        let mut poses = [Pose::IDENTITY; MAX_SHAPES];
        let mut aabbs = [Aabb::new_invalid(); MAX_SHAPES];
        let nl = robot.links.len().min(MAX_SHAPES);
        let mut fposes = [Pose::IDENTITY; NUM_FRAMES];
        for (f, p) in fposes.iter_mut().zip(frames.iter()) {
            *f = pose_to_parry(p);
        }
        let mut axes = [Vector::ZERO; MAX_SHAPES];
        for (k, l) in robot.links.iter().take(nl).enumerate() {
            poses[k] = fposes[l.frame] * l.local;
            aabbs[k] = l.aabb(&poses[k]);
            if let Some((h, _)) = l.capsule {
                axes[k] = poses[k].rotation * Vector::Z * h;
            }
        }
        let obs = &self.world.obstacles;
        // Robot links vs free obstacles. link0 never moves, so it is skipped: its
        // contact with the mounting table is permanent and meaningless.
        // One BVH query with the union of the moving links' boxes, then per-link box
        // tests on the candidates: a BVH traversal per link cost more than the tests.
        let mut union = Aabb::new_invalid();
        for k in 0..nl {
            if robot.links[k].frame != PandaFrame::Link0 as usize {
                union.merge(&aabbs[k]);
            }
        }
        let mut cand = [0usize; MAX_CANDIDATES];
        let mut nc = 0;
        let mut spill: Vec<usize> = Vec::new();
        for leaf in self.world.bvh.intersect_aabb(&union) {
            let i = self.world.bvh_ids[leaf as usize];
            if nc < MAX_CANDIDATES {
                cand[nc] = i;
                nc += 1;
            } else {
                spill.push(i);
            }
        }
        for &i in cand[..nc].iter().chain(spill.iter()) {
            let o = &obs[i];
            for k in 0..nl {
                let l = &robot.links[k];
                if l.frame == PandaFrame::Link0 as usize
                    || self.link_mask[i] & (1 << l.frame) != 0
                    || !o.aabb.intersects(&aabbs[k])
                {
                    continue;
                }
                if hit(&poses[k], &l.shape, &o.world, &o.shape) {
                    return Some(Contact {
                        a: Body::Link(l.frame),
                        b: Body::Obstacle(i),
                    });
                }
            }
        }
        // Attached objects vs obstacles and vs the arm. A held object is padded like the
        // links, so that paths keep it clear of the scene by the same margin (unpadded, a
        // path could graze a shelf with it, and the slightest tracking error then pushes the
        // held object into the shelf).
        let pad = robot.padding as f32;
        for (i, o) in obs.iter().enumerate() {
            let Some(rel) = o.attached else { continue };
            let wp = pose_to_parry(&(frames[PandaFrame::Hand as usize] * rel)) * o.local;
            let bb = o.shape.compute_aabb(&wp);
            let padded_bb = bb.loosened(pad);
            for leaf in self.world.bvh.intersect_aabb(&padded_bb) {
                let j = self.world.bvh_ids[leaf as usize];
                if j == i || self.obs_pair_allowed(i, j) || !obs[j].aabb.intersects(&padded_bb) {
                    continue;
                }
                if within(&wp, &o.shape, &obs[j].world, &obs[j].shape, pad) {
                    return Some(Contact {
                        a: Body::Obstacle(i),
                        b: Body::Obstacle(j),
                    });
                }
            }
            for k in 0..nl {
                let l = &robot.links[k];
                if self.link_mask[i] & (1 << l.frame) != 0 || !aabbs[k].intersects(&bb) {
                    continue;
                }
                if hit(&poses[k], &l.shape, &wp, &o.shape) {
                    return Some(Contact {
                        a: Body::Link(l.frame),
                        b: Body::Obstacle(i),
                    });
                }
            }
        }
        for (k, &(a, b)) in robot.self_pairs.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            if self.self_off[k] || !aabbs[a].intersects(&aabbs[b]) {
                continue;
            }
            let (la, lb) = (&robot.links[a], &robot.links[b]);
            let touching = match (la.capsule, lb.capsule) {
                (Some((_, ra)), Some((_, rb))) => {
                    let (ca, cb) = (poses[a].translation, poses[b].translation);
                    let d2 =
                        segment_distance2(ca - axes[a], ca + axes[a], cb - axes[b], cb + axes[b]);
                    d2 <= (ra + rb) * (ra + rb)
                }
                _ => hit(&poses[a], &la.shape, &poses[b], &lb.shape),
            };
            if touching {
                return Some(Contact {
                    a: Body::Link(robot.links[a].frame),
                    b: Body::Link(robot.links[b].frame),
                });
            }
        }
        None
    }

    /// True when the straight joint-space segment `a -> b` is collision-free when sampled
    /// so that no joint moves more than `resolution` rad between samples. Endpoint `a`
    /// is assumed checked; `b` is checked. Samples are visited coarse-to-fine so that
    /// colliding edges are rejected early.
    pub fn edge_free(&self, a: &JointVector, b: &JointVector, resolution: f64) -> bool {
        discrete_edge_free(self, a, b, resolution)
    }
}
