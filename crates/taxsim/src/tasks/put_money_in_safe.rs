//! `put_money_in_safe`: take the money stack from the top of an open safe and put it on the
//! bottom shelf (RLBench's put_money_in_safe, variation 0, `reference/rlbench10-facts.md` 2.5).
//!
//! The safe, the stack and the corner grasp are built in `safe.rs` (shared with
//! `take_money_out_safe`).
//!
//! Deviations: the task root is sampled in a smaller region than the whole workspace (half
//! extents 0.05 x 0.05) so the safe, which RLBench puts at (-0.048, -0.25) in the task frame,
//! stays in reach for both ends of the yaw range; shelf heights follow the decoded dummies.

use nalgebra::{Isometry3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use super::safe::{
    back_off, corner_grasp, grasp_waypoints, held_bottom, money_extents, money_object_on,
    safe_objects, stack_phase, tilted, BACK_WALL, CORNER_DEPTH, SAFE, SHELF_TOPS,
};
use crate::error::SimResult;
use crate::scene::SceneSpec;
use crate::sensors::Volume;
use crate::task::{grasp_phases, planar, sample_root, SuccessProgress, Task, Waypoint};
use crate::world::Sim;

pub struct PutMoneyInSafe;

/// The safe's frame: the body's pose.
fn safe_frame(sim: &Sim) -> SimResult<Isometry3<f64>> {
    sim.object_pose("safe_body")
}

/// Success detector of the bottom shelf: a 0.20 x 0.20 box, 1 cm high, on the floor.
fn detector(safe: &Isometry3<f64>) -> Volume {
    let inner_centre = -BACK_WALL / 2.0;
    Volume::Box {
        pose: safe * Isometry3::translation(inner_centre, 0.0, SHELF_TOPS[0] + 0.001),
        half: Vector3::new(0.1, 0.1, 0.005),
    }
}

impl Task for PutMoneyInSafe {
    fn name(&self) -> &'static str {
        "put_money_in_safe"
    }

    fn description(&self) -> &'static str {
        "take the money stack from the top of the safe and put it on the bottom shelf"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // The tilted hand's half turn at the corner (the fingers stay horizontal); none once
        // the stack is held (`stack_phase`).
        let [pregrasp, grasp] = grasp_phases(GoalSymmetry::Order(2), false);
        vec![
            pregrasp,
            grasp,
            stack_phase("lift", "dollar_stack", false, true),
            stack_phase("preplace", "dollar_stack", false, false),
            stack_phase("place", "dollar_stack", true, false),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.05, 0.05, (0.0, std::f64::consts::FRAC_PI_2));
        let safe = root * planar(-0.048, -0.25, 0.0, (-69.9f64).to_radians());
        let mut objects = safe_objects(safe, 1.0);
        // `dollar_stack_boundary`: 0.223 x 0.283 on the top, shrunk by the stack's rotated
        // extents; yaw in [0, pi/2] relative to the safe.
        let yaw = rng.random_range(0.0..=std::f64::consts::FRAC_PI_2);
        let (ex, ey) = money_extents(yaw);
        let hx = (0.223 / 2.0 - ex).max(0.0);
        let hy = (0.283 / 2.0 - ey).max(0.0);
        let x = rng.random_range(-hx..=hx);
        let y = rng.random_range(-hy..=hy);
        objects.push(money_object_on("dollar_stack", &safe, SAFE[2], (x, y, yaw)));
        Ok(SceneSpec {
            objects,
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let safe = safe_frame(sim)?;
        let safe_heading = safe.rotation.euler_angles().2;
        let money = sim.object_pose("dollar_stack")?;
        let (grasp, _) = corner_grasp(&money, safe_heading);
        // Retreat in front of and above the safe (fixed to the safe body), keeping the
        // grasp's orientation so that the straight line stays feasible.
        let retreat = safe * Isometry3::translation(-0.15, 0.0, SAFE[2] + 0.1);
        let retreat = Isometry3::from_parts(retreat.translation, grasp.rotation);
        // On the bottom shelf: the grasped corner 3 cm inside the front face, the stack 2 mm
        // above the floor. The held stack's bottom is fixed relative to the TCP.
        // Grasp and place orientations differ by a yaw about the world z, so the stack's
        // height below the TCP is the same.
        let bottom_in_tcp = held_bottom(&money, &grasp);
        let z = tilted(Vector3::zeros(), safe_heading).rotation * Vector3::z();
        let corner_local = Vector3::new(-SAFE[0] / 2.0 + 0.03, 0.0, 0.0);
        let mut tcp = (safe * nalgebra::Point3::from(corner_local)).coords + z * CORNER_DEPTH;
        tcp.z = safe.translation.vector.z + SHELF_TOPS[0] + 0.002 - bottom_in_tcp;
        let place = tilted(tcp, safe_heading);
        let pre_place = back_off(&place, 0.12);
        let [pregrasp, grasp] = grasp_waypoints(grasp);
        Ok(vec![
            pregrasp,
            grasp,
            Waypoint {
                pose: retreat,
                gripper_open: false,
                ignore_collisions: true,
            },
            Waypoint {
                pose: pre_place,
                gripper_open: false,
                ignore_collisions: false,
            },
            Waypoint {
                pose: place,
                gripper_open: true,
                ignore_collisions: false,
            },
        ])
    }

    fn success(&self, sim: &Sim, _progress: &mut SuccessProgress) -> bool {
        sim.held_object().is_none()
            && safe_frame(sim)
                .and_then(|safe| detector(&safe).detects(sim, "dollar_stack"))
                .unwrap_or(false)
    }
}
