//! Collision checking with parry3d: robot link primitives posed by FK against the named
//! [`CollisionWorld`] (BVH broad phase), attached (grasped) objects, self-collision over
//! non-adjacent links and per-query allowed contacts.

use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::Isometry3;
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::{Pose, Vector};
use parry3d::query;
use parry3d::shape::SharedShape;

use crate::convert::pose_to_parry;
use crate::error::PlannerError;
use crate::narrow_phase::{hit, segment_distance2, within};
use crate::robot::{JointVector, Panda, PandaFrame, DOF, FRAME_NAMES, HOME, NUM_FRAMES};
pub use crate::shape::Shape;
use crate::urdf::Geometry;
pub use crate::world::CollisionWorld;

/// One allowed-contact rule; names are obstacle names or robot link names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ContactRule {
    /// Two named bodies (obstacle/obstacle, obstacle/link or link/link).
    Pair(String, String),
    /// An obstacle against every robot link.
    ObstacleVsRobot(String),
    /// An obstacle against the two fingers and the hand (e.g. the object to grasp).
    ObstacleVsGripper(String),
}

/// Per-query list of contacts that do not count as collisions.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AllowedContacts {
    /// The rules.
    pub rules: Vec<ContactRule>,
}

impl AllowedContacts {
    /// No exceptions.
    pub fn none() -> Self {
        Self::default()
    }

    /// Allows contact between two named bodies.
    pub fn pair(mut self, a: &str, b: &str) -> Self {
        self.rules.push(ContactRule::Pair(a.into(), b.into()));
        self
    }

    /// Allows an obstacle to touch any robot link.
    pub fn robot(mut self, obstacle: &str) -> Self {
        self.rules
            .push(ContactRule::ObstacleVsRobot(obstacle.into()));
        self
    }

    /// Allows an obstacle to touch the hand and fingers.
    pub fn gripper(mut self, obstacle: &str) -> Self {
        self.rules
            .push(ContactRule::ObstacleVsGripper(obstacle.into()));
        self
    }
}

/// Which two bodies touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    /// A robot link (index into [`FRAME_NAMES`]).
    Link(usize),
    /// An obstacle (index in the world).
    Obstacle(usize),
}

/// A detected collision between two bodies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// First body.
    pub a: Body,
    /// Second body.
    pub b: Body,
}

impl Contact {
    /// Human-readable names of both bodies.
    pub fn names(&self, world: &CollisionWorld) -> (String, String) {
        let n = |b: Body| match b {
            Body::Link(i) => FRAME_NAMES[i].to_string(),
            Body::Obstacle(i) => world
                .obstacles
                .get(i)
                .map(|o| o.name.clone())
                .unwrap_or_default(),
        };
        (n(self.a), n(self.b))
    }
}

#[derive(Clone)]
struct LinkShape {
    frame: usize,
    shape: SharedShape,
    local: Pose,
    /// `(half_height, radius)` for capsules, whose AABB is computed in closed form
    /// (parry's generic path goes through support points and showed up in profiles).
    capsule: Option<(f32, f32)>,
}

impl LinkShape {
    #[inline]
    fn aabb(&self, pose: &Pose) -> Aabb {
        match self.capsule {
            Some((h, r)) => {
                let axis = pose.rotation * Vector::Z * h;
                let c = pose.translation;
                let ext = axis.abs() + Vector::splat(r);
                Aabb::new(c - ext, c + ext)
            }
            None => self.shape.compute_aabb(pose),
        }
    }
}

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

/// Robot collision geometry (optionally inflated by `padding`) and its self-collision
/// pairs. Immutable, `Send + Sync`.
#[derive(Clone)]
pub struct RobotCollider {
    panda: Panda,
    links: Vec<LinkShape>,
    self_pairs: Vec<(u16, u16)>,
    padding: f64,
}

impl std::fmt::Debug for RobotCollider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotCollider")
            .field("shapes", &self.links.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("padding", &self.padding)
            .finish()
    }
}

fn inflate(g: &Geometry, pad: f64) -> Shape {
    match *g {
        Geometry::Box { half_extents } => Shape::Box {
            half_extents: half_extents.add_scalar(pad),
        },
        Geometry::Cylinder { radius, length } => Shape::Cylinder {
            half_height: length * 0.5 + pad,
            radius: radius + pad,
        },
        Geometry::Capsule { radius, length } => Shape::Capsule {
            half_height: length * 0.5,
            radius: radius + pad,
        },
        Geometry::Sphere { radius } => Shape::Sphere {
            radius: radius + pad,
        },
    }
}

/// Pairs of frames that are kinematically adjacent once geometry-less frames are
/// collapsed; their shapes overlap at the joints by construction.
const ADJACENT: [(usize, usize); 10] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 4),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 9),
    (9, 10),
    (9, 11),
];

impl RobotCollider {
    /// Builds the collider from the robot's URDF collision primitives, each inflated by
    /// `padding` metres. Self-collision pairs exclude adjacent links and pairs that
    /// overlap at the home or zero configuration.
    pub fn new(panda: &Panda, padding: f64) -> Result<Self, PlannerError> {
        let mut me = Self::shapes_only(panda, padding)?;
        let mut pairs = Vec::new();
        let n = me.links.len();
        for a in 0..n {
            for b in (a + 1)..n {
                let (fa, fb) = (me.links[a].frame, me.links[b].frame);
                if fa == fb || ADJACENT.contains(&(fa.min(fb), fa.max(fb))) {
                    continue;
                }
                pairs.push((a as u16, b as u16));
            }
        }
        let mut keep = vec![true; pairs.len()];
        for q in [HOME, [0.0; DOF]] {
            for finger in [0.0, 0.04] {
                let poses = me.shape_poses(&q, finger);
                for (k, &(a, b)) in pairs.iter().enumerate() {
                    if me.pair_hits(&poses, a as usize, b as usize) {
                        keep[k] = false;
                    }
                }
            }
        }
        me.self_pairs = pairs
            .into_iter()
            .zip(keep)
            .filter(|(_, k)| *k)
            .map(|(p, _)| p)
            .collect();
        Ok(me)
    }

    fn shapes_only(panda: &Panda, padding: f64) -> Result<Self, PlannerError> {
        if !(padding.is_finite() && padding >= 0.0) {
            return Err(PlannerError::InvalidInput("padding must be >= 0".into()));
        }
        let mut links: Vec<LinkShape> = Vec::new();
        for (frame, name) in FRAME_NAMES.iter().enumerate() {
            let Some(link) = panda.model().link(name) else {
                continue;
            };
            for c in &link.collisions {
                let inflated = inflate(&c.geometry, padding);
                let capsule = match inflated {
                    Shape::Capsule {
                        half_height,
                        radius,
                    } => Some((half_height as f32, radius as f32)),
                    _ => None,
                };
                let (shape, local) = inflated.to_parry()?;
                let local = pose_to_parry(&c.origin) * local;
                links.push(LinkShape {
                    frame,
                    shape,
                    local,
                    capsule,
                });
            }
        }
        Ok(Self {
            panda: panda.clone(),
            links,
            self_pairs: Vec::new(),
            padding,
        })
    }

    /// The same robot and self-collision pairs with another padding. Planning uses a
    /// padded collider and validates with its unpadded twin; both must agree on which
    /// pairs are checked, or the twin would flag contacts the planner never saw.
    pub fn with_padding(&self, padding: f64) -> Result<Self, PlannerError> {
        let mut other = Self::shapes_only(&self.panda, padding)?;
        other.self_pairs = self.self_pairs.clone();
        Ok(other)
    }

    /// The robot this collider poses.
    pub fn panda(&self) -> &Panda {
        &self.panda
    }

    /// Padding the shapes were inflated by.
    pub fn padding(&self) -> f64 {
        self.padding
    }

    /// Self-collision pairs as link-name pairs (for inspection).
    pub fn self_collision_pairs(&self) -> Vec<(&'static str, &'static str)> {
        self.self_pairs
            .iter()
            .map(|&(a, b)| {
                (
                    FRAME_NAMES[self.links[a as usize].frame],
                    FRAME_NAMES[self.links[b as usize].frame],
                )
            })
            .collect()
    }

    fn shape_poses(&self, q: &JointVector, finger: f64) -> Vec<Pose> {
        let frames = self.panda.fk_all(q, finger);
        self.links
            .iter()
            .map(|l| pose_to_parry(&frames[l.frame]) * l.local)
            .collect()
    }

    fn pair_hits(&self, poses: &[Pose], a: usize, b: usize) -> bool {
        query::intersection_test(
            &poses[a],
            self.links[a].shape.as_ref(),
            &poses[b],
            self.links[b].shape.as_ref(),
        )
        .map(|r| r.intersecting)
        .unwrap_or(false)
    }

    /// Prepares a query against `world` under `allowed`; fails on unknown names.
    pub fn query<'a>(
        &'a self,
        world: &'a CollisionWorld,
        allowed: &AllowedContacts,
        finger: f64,
    ) -> Result<CollisionQuery<'a>, PlannerError> {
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
        let n = segments(a, b, resolution);
        if self.in_collision(b) {
            return false;
        }
        coarse_to_fine(n).all(|i| !self.in_collision(&lerp(a, b, i as f64 / n as f64)))
    }
}

/// The interior sample indices `1..n` of an edge, coarse to fine (odd multiples of each
/// power-of-two stride, largest stride first), each once: colliding edges are rejected early.
pub(crate) fn coarse_to_fine(n: usize) -> impl Iterator<Item = usize> {
    let mut top = 1usize;
    while top * 2 < n {
        top *= 2;
    }
    std::iter::successors(Some(top), |&s| (s > 1).then_some(s / 2))
        .flat_map(move |stride| (stride..n).step_by(2 * stride))
}

/// Number of segments so that no joint moves more than `resolution` per segment.
pub(crate) fn segments(a: &JointVector, b: &JointVector, resolution: f64) -> usize {
    let m = (0..DOF).map(|i| (b[i] - a[i]).abs()).fold(0.0, f64::max);
    ((m / resolution.max(1e-6)).ceil() as usize).max(1)
}

/// Linear interpolation in joint space.
#[inline]
pub fn lerp(a: &JointVector, b: &JointVector, t: f64) -> JointVector {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

/// Translation-only pose, shorthand when building scenes.
pub fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
}

#[allow(dead_code)]
fn _assert_sync() {
    fn is_sync<T: Send + Sync>() {}
    is_sync::<CollisionWorld>();
    is_sync::<RobotCollider>();
    is_sync::<CollisionQuery<'static>>();
}

#[cfg(test)]
mod tests {
    #[test]
    fn coarse_to_fine_visits_every_interior_index_once() {
        for n in 1..40 {
            let mut v: Vec<usize> = super::coarse_to_fine(n).collect();
            v.sort_unstable();
            assert_eq!(v, (1..n).collect::<Vec<_>>(), "n = {n}");
        }
        assert_eq!(
            super::coarse_to_fine(8).collect::<Vec<_>>(),
            [4, 2, 6, 1, 3, 5, 7]
        );
    }

    use super::*;

    #[test]
    fn home_is_free_and_box_at_tcp_collides() {
        let panda = Panda::new();
        let rc = RobotCollider::new(&panda, 0.0).expect("collider");
        assert!(!rc.self_collision_pairs().is_empty());
        let mut w = CollisionWorld::new();
        let q = panda.home();
        let tcp = panda.fk_tcp(&q);
        w.add_obstacle("far", &Shape::cuboid(0.1, 0.1, 0.1), at(2.0, 0.0, 0.0))
            .expect("add");
        {
            let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("query");
            assert!(cq.first_collision(&q).is_none());
        }
        w.add_obstacle("blk", &Shape::Sphere { radius: 0.05 }, tcp)
            .expect("add");
        let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("query");
        let c = cq.first_collision(&q).expect("collides");
        assert_eq!(c.names(&w).1, "blk");
        let cq = rc
            .query(&w, &AllowedContacts::none().robot("blk"), 0.04)
            .expect("query");
        assert!(cq.first_collision(&q).is_none());
        assert!(rc
            .query(&w, &AllowedContacts::none().robot("nope"), 0.04)
            .is_err());
    }

    #[test]
    fn attached_object_moves_with_hand() {
        let panda = Panda::new();
        let rc = RobotCollider::new(&panda, 0.0).expect("collider");
        let mut w = CollisionWorld::new();
        let q = panda.home();
        let hand = panda.fk_hand(&q);
        w.add_obstacle("held", &Shape::cuboid(0.04, 0.04, 0.04), at(5.0, 0.0, 0.0))
            .expect("add");
        // A wall just below the hand, not touching the arm itself.
        let below = hand * Isometry3::translation(0.0, 0.0, 0.30);
        w.add_obstacle("wall", &Shape::cuboid(0.3, 0.3, 0.02), below)
            .expect("add");
        let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
        assert!(cq.first_collision(&q).is_none());
        drop(cq);
        w.attach("held", Isometry3::translation(0.0, 0.0, 0.27))
            .expect("attach");
        let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
        let c = cq.first_collision(&q).expect("held object hits the wall");
        assert_eq!(c.names(&w), ("held".to_string(), "wall".to_string()));
        let cq = rc
            .query(&w, &AllowedContacts::none().pair("held", "wall"), 0.04)
            .expect("q");
        assert!(cq.first_collision(&q).is_none());
    }

    #[test]
    fn held_object_is_padded_like_the_links() {
        let panda = Panda::new();
        let q = panda.home();
        let hand = panda.fk_hand(&q);
        let mut w = CollisionWorld::new();
        w.add_obstacle("held", &Shape::cuboid(0.04, 0.04, 0.04), at(5.0, 0.0, 0.0))
            .expect("add");
        // The held box's face ends at 0.29 along the hand's z; the wall's face starts 5 mm on.
        let wall = hand * Isometry3::translation(0.0, 0.0, 0.305);
        w.add_obstacle("wall", &Shape::cuboid(0.3, 0.3, 0.02), wall)
            .expect("add");
        w.attach("held", Isometry3::translation(0.0, 0.0, 0.27))
            .expect("attach");
        let nominal = RobotCollider::new(&panda, 0.0).expect("collider");
        let cq = nominal
            .query(&w, &AllowedContacts::none(), 0.04)
            .expect("q");
        assert!(cq.first_collision(&q).is_none(), "5 mm apart is free");
        let padded = nominal.with_padding(0.01).expect("padded");
        let cq = padded.query(&w, &AllowedContacts::none(), 0.04).expect("q");
        let c = cq.first_collision(&q).expect("within the 1 cm padding");
        assert_eq!(c.names(&w), ("held".to_string(), "wall".to_string()));
        let padded = nominal.with_padding(0.004).expect("padded");
        let cq = padded.query(&w, &AllowedContacts::none(), 0.04).expect("q");
        assert!(cq.first_collision(&q).is_none(), "beyond a 4 mm padding");
    }

    #[test]
    fn self_collision_detected() {
        let panda = Panda::new();
        let rc = RobotCollider::new(&panda, 0.0).expect("collider");
        let w = CollisionWorld::new();
        let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
        // Elbow fully folded with the wrist bent back onto the upper arm.
        let q = [0.0, 0.0, 0.0, -3.05, 0.0, 0.2, 0.0];
        assert!(cq.in_collision(&q));
    }
}
