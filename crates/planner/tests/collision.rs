//! Collision world API, shape conversions and BVH broad phase vs brute force.

use nalgebra::{Isometry3, Point3};
use planner::collision::{AllowedContacts, CollisionWorld, RobotCollider, Shape};
use planner::error::PlannerError;
use planner::robot::{Panda, PandaFrame};
use planner::scenes::{mounted_panda, tabletop_scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn world_api_and_errors() {
    let mut w = CollisionWorld::new();
    let id = Isometry3::identity();
    w.add_obstacle("a", &Shape::Sphere { radius: 0.1 }, id)
        .expect("add");
    assert!(matches!(
        w.add_obstacle("a", &Shape::Sphere { radius: 0.1 }, id),
        Err(PlannerError::DuplicateName(_))
    ));
    assert!(w
        .add_obstacle("panda_hand", &Shape::Sphere { radius: 0.1 }, id)
        .is_err());
    assert!(matches!(
        w.add_obstacle("b", &Shape::Sphere { radius: f64::NAN }, id),
        Err(PlannerError::InvalidShape(_))
    ));
    assert!(w
        .add_obstacle("b", &Shape::cuboid(0.1, -0.1, 0.1), id)
        .is_err());
    let flat = Shape::ConvexHull(vec![Point3::origin(); 4]);
    assert!(w.add_obstacle("b", &flat, id).is_err());
    let mut nan = id;
    nan.translation.vector.x = f64::NAN;
    assert!(w
        .add_obstacle("b", &Shape::Sphere { radius: 0.1 }, nan)
        .is_err());
    assert!(matches!(
        w.set_pose("zzz", id),
        Err(PlannerError::UnknownName(_))
    ));
    assert!(w.remove("zzz").is_err());
    assert!(w.attach("zzz", id).is_err());
    let hull = Shape::ConvexHull(vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.1, 0.0, 0.0),
        Point3::new(0.0, 0.1, 0.0),
        Point3::new(0.0, 0.0, 0.1),
    ]);
    w.add_obstacle("hull", &hull, id).expect("hull");
    let comp = Shape::Compound(vec![
        (
            Isometry3::translation(0.1, 0.0, 0.0),
            Shape::Cylinder {
                half_height: 0.1,
                radius: 0.02,
            },
        ),
        (
            Isometry3::translation(-0.1, 0.0, 0.0),
            Shape::Capsule {
                half_height: 0.1,
                radius: 0.02,
            },
        ),
    ]);
    w.add_obstacle("comp", &comp, id).expect("compound");
    assert_eq!(w.len(), 3);
    assert_eq!(w.names(), vec!["a", "hull", "comp"]);
    w.set_pose("a", Isometry3::translation(1.0, 0.0, 0.0))
        .expect("move");
    assert_eq!(w.pose("a").map(|p| p.translation.x), Some(1.0));
    w.attach("a", id).expect("attach");
    assert!(w.has_attached());
    assert_eq!(w.attached_names(), vec!["a"]);
    w.detach("a", id).expect("detach");
    assert!(!w.has_attached());
    w.remove("hull").expect("remove");
    assert_eq!(w.len(), 2);
}

#[test]
fn cylinders_are_z_aligned_like_urdf() {
    let panda = Panda::new();
    let rc = RobotCollider::new(&panda, 0.0).expect("rc");
    let q = panda.home();
    let tcp = panda.fk_tcp(&q).translation.vector;
    let mut w = CollisionWorld::new();
    // A long thin vertical cylinder 0.3 m beside the TCP along x does not reach it; a
    // y-aligned (wrong) one of the same size would.
    let c = Shape::Cylinder {
        half_height: 0.5,
        radius: 0.01,
    };
    w.add_obstacle(
        "pole",
        &c,
        Isometry3::translation(tcp.x, tcp.y + 0.35, tcp.z),
    )
    .expect("add");
    let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
    assert!(!cq.in_collision(&q));
    drop(cq);
    w.set_pose("pole", Isometry3::translation(tcp.x, tcp.y, tcp.z - 0.3))
        .expect("move");
    let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
    assert!(
        cq.in_collision(&q),
        "the vertical pole passes through the open gripper"
    );
}

#[test]
fn bvh_broad_phase_agrees_with_brute_force() {
    let panda = mounted_panda();
    let rc = RobotCollider::new(&panda, 0.0).expect("rc");
    let world = tabletop_scene(14, 3);
    assert_eq!(world.len(), 20);
    // One world per obstacle, with the same names (allowed-contact rules stay valid).
    let singles: Vec<CollisionWorld> = world
        .names()
        .iter()
        .map(|n| {
            let mut w = tabletop_scene(14, 3);
            for other in world.names() {
                if other != *n {
                    w.remove(other).expect("remove");
                }
            }
            w
        })
        .collect();
    let none = AllowedContacts::none();
    let empty = CollisionWorld::new();
    let cq_all = rc.query(&world, &none, 0.04).expect("q");
    let cq_self = rc.query(&empty, &none, 0.04).expect("q");
    let cq_single: Vec<_> = singles
        .iter()
        .map(|w| rc.query(w, &none, 0.04).expect("q"))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut hits = 0;
    for _ in 0..500 {
        let q: [f64; 7] = std::array::from_fn(|i| {
            let (lo, hi) = panda.joint_limits()[i];
            rng.random_range(lo..hi)
        });
        let brute = cq_self.in_collision(&q) || cq_single.iter().any(|c| c.in_collision(&q));
        assert_eq!(cq_all.in_collision(&q), brute);
        hits += usize::from(brute);
    }
    assert!(
        hits > 50 && hits < 450,
        "the scene should be neither empty nor solid ({hits})"
    );
}

#[test]
fn finger_opening_changes_finger_geometry() {
    let panda = Panda::new();
    let rc = RobotCollider::new(&panda, 0.0).expect("rc");
    let q = panda.home();
    let f = panda.fk_all(&q, 0.04);
    // A 1 cm ball just outside the open left finger, 3 cm from the TCP axis.
    let hand = f[PandaFrame::Hand as usize];
    let p = hand * Point3::new(0.0, 0.03, 0.09);
    let mut w = CollisionWorld::new();
    w.add_obstacle(
        "ball",
        &Shape::Sphere { radius: 0.005 },
        Isometry3::translation(p.x, p.y, p.z),
    )
    .expect("add");
    let open = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
    let closed = rc.query(&w, &AllowedContacts::none(), 0.0).expect("q");
    let half = rc.query(&w, &AllowedContacts::none(), 0.025).expect("q");
    assert!(!open.in_collision(&q) && !closed.in_collision(&q));
    assert!(half.in_collision(&q));
}

#[test]
fn checks_run_in_parallel_with_rayon() {
    use rayon::prelude::*;
    let panda = mounted_panda();
    let rc = RobotCollider::new(&panda, 0.0).expect("rc");
    let world = tabletop_scene(14, 3);
    let cq = rc.query(&world, &AllowedContacts::none(), 0.04).expect("q");
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let qs: Vec<[f64; 7]> = (0..256)
        .map(|_| {
            std::array::from_fn(|i| {
                let (lo, hi) = panda.joint_limits()[i];
                rng.random_range(lo..hi)
            })
        })
        .collect();
    let serial: Vec<bool> = qs.iter().map(|q| cq.in_collision(q)).collect();
    let parallel: Vec<bool> = qs.par_iter().map(|q| cq.in_collision(q)).collect();
    assert_eq!(serial, parallel);
    assert_eq!(cq.checks(), 512);
}
