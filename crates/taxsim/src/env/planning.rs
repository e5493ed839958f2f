//! The planning stage of a step: the planner for the simulator's robot, the planner's collision
//! world built from the simulated scene (the held object attached), and one planning call.

use nalgebra::Isometry3;
use planner::collision::{AllowedContacts, Shape};
use planner::request::{PlanOptions, PlanResult, Planner};
use planner::CollisionWorld;

use super::Env;
use crate::error::SimResult;
use crate::scene::{BodyKind, Part, Primitive, ROBOT_BASE};
use crate::task::Waypoint;
use crate::world::{Sim, FINGER_OPEN};

/// The planner for the Panda where the simulator mounts it.
pub(super) fn new_planner() -> SimResult<Planner> {
    let mut panda = planner::robot::Panda::new();
    panda.set_base_pose(Isometry3::translation(
        ROBOT_BASE[0],
        ROBOT_BASE[1],
        ROBOT_BASE[2],
    ));
    Ok(Planner::new(panda, planner::request::DEFAULT_PADDING)?)
}

fn planner_shape(parts: &[Part]) -> Shape {
    let prim = |p: &Primitive| match *p {
        Primitive::Box { half_extents } => Shape::Box { half_extents },
        Primitive::Sphere { radius } => Shape::Sphere { radius },
        Primitive::Cylinder {
            radius,
            half_height,
        } => Shape::Cylinder {
            half_height,
            radius,
        },
        Primitive::Capsule {
            radius,
            half_height,
        } => Shape::Capsule {
            half_height,
            radius,
        },
    };
    if parts.len() == 1 && parts[0].local == Isometry3::identity() {
        prim(&parts[0].primitive)
    } else {
        Shape::Compound(
            parts
                .iter()
                .map(|p| (p.local, prim(&p.primitive)))
                .collect(),
        )
    }
}

fn collision_world(sim: &Sim) -> SimResult<CollisionWorld> {
    let mut world = CollisionWorld::new();
    for o in &sim.objects {
        let pose = sim.object_pose(&o.spec.name)?;
        match o.spec.kind {
            BodyKind::Visual => {}
            // One obstacle per part: the planner relaxes the obstacles a start touches, and
            // a relaxed safe body would let a plan from its floor pass through its shelves.
            BodyKind::Fixed if o.spec.parts.len() > 1 => {
                for (k, part) in o.spec.parts.iter().enumerate() {
                    world.add_obstacle(
                        &format!("{}#{k}", o.spec.name),
                        &planner_shape(std::slice::from_ref(part)),
                        pose,
                    )?;
                }
            }
            _ => world.add_obstacle(&o.spec.name, &planner_shape(&o.spec.parts), pose)?,
        }
    }
    if let Some(held) = sim.held_object() {
        let rel = sim.panda.fk_hand(&sim.joint_positions()).inverse() * sim.object_pose(held)?;
        world.attach(held, rel)?;
    }
    Ok(world)
}

impl Env {
    /// One planning call from the arm's current state to `action.pose`, seeded by the episode
    /// seed and the count of calls since reset, so that a replay plans identically.
    pub(super) fn plan_motion(&mut self, action: &Waypoint) -> SimResult<PlanResult> {
        self.plan_calls += 1;
        let sim = self.sim()?;
        // Motors can overshoot a goal at a joint limit by a hair; plan from the limit instead of
        // refusing the start.
        let mut start = sim.joint_positions();
        self.planner.panda().clamp(&mut start);
        let world = collision_world(sim)?;
        let opts = PlanOptions {
            ignore_collisions: action.ignore_collisions,
            allowed: AllowedContacts::none().pair("table", "panda_link0"),
            ignore_start_contacts: true,
            finger_opening: (sim.finger_positions()[0]).clamp(0.0, FINGER_OPEN),
            seed: self
                .seed
                .wrapping_mul(1_000_003)
                .wrapping_add(self.plan_calls),
            control_period: self.config.physics.dt,
            ..self.config.plan.clone()
        };
        Ok(self
            .planner
            .plan_to_pose(&start, &action.pose, &world, &opts)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::EnvConfig;

    #[test]
    fn fixed_bodies_are_one_obstacle_per_part() {
        let config = EnvConfig {
            image_size: 16,
            ..EnvConfig::default()
        };
        let mut env = Env::new("put_money_in_safe", config).unwrap();
        env.reset(0).unwrap();
        let sim = env.sim().unwrap();
        let world = collision_world(sim).unwrap();
        let names = world.names();
        // Single-part and dynamic bodies keep their names (allowed pairs refer to them).
        assert!(names.contains(&"table") && names.contains(&"dollar_stack"));
        assert!(!names.contains(&"safe_body"));
        let parts = sim.object("safe_body").unwrap().spec.parts.len();
        assert!(parts > 1);
        let split: Vec<_> = names
            .iter()
            .filter(|n| n.starts_with("safe_body#"))
            .collect();
        assert_eq!(split.len(), parts, "{names:?}");
    }
}
