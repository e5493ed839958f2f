//! Contact detection against the world, held objects and the arm itself, and the
//! allowed-contact rules that silence it.

use nalgebra::Isometry3;

use super::*;
use crate::robot::Panda;
use crate::scenes::at;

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
