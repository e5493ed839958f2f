//! Collision checking with parry3d: robot link primitives posed by FK against the named
//! [`CollisionWorld`] (BVH broad phase), attached (grasped) objects, self-collision over
//! non-adjacent links and per-query allowed contacts.
//!
//! Split by stage: [`contacts`] says which contacts count, [`robot_collider`] builds
//! the robot's geometry once per padding, and [`query`] checks configurations of that
//! geometry against one world.

pub mod contacts;
pub mod query;
pub mod robot_collider;
#[cfg(test)]
mod tests;

pub use crate::shape::Shape;
pub use crate::world::CollisionWorld;
pub use contacts::{AllowedContacts, Body, Contact, ContactRule};
pub use query::CollisionQuery;
pub use robot_collider::RobotCollider;

// Queries are shared by rayon workers in the simulator and the benches.
#[allow(dead_code)]
fn _assert_sync() {
    fn is_sync<T: Send + Sync>() {}
    is_sync::<CollisionWorld>();
    is_sync::<RobotCollider>();
    is_sync::<CollisionQuery<'static>>();
}
