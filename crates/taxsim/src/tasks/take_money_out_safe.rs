//! `take_money_out_safe`: take the money stack off the bottom shelf of an open safe and put
//! it on the table (RLBench's take_money_out_safe, variation 0,
//! `reference/rlbench10-facts.md` 2.9).
//!
//! The safe and the grasp are those of `put_money_in_safe` (built in `safe.rs`): the gripper reaches
//! into the safe tilted 42 degrees below the horizontal and grasps the stack's top corner,
//! approaching along the corner's bisector; the grasp is defined relative to the target stack,
//! as RLBench re-attaches wp1 to it.
//!
//! Deviations:
//! - The stacks lie on their shelves turned 45 degrees (plus RLBench's yaw in [-pi/10, 0]),
//!   their corner towards the opening, so that the corner grasp reaches in along the safe's
//!   axis; the corner is 1-2.6 cm inside the front face.
//! - wp2 backs off 21.8 cm horizontally (RLBench: along the tilted approach axis, which here
//!   would drag the stack through the shelf above).
//! - wp3's random offset in the placement boundary is drawn from a generator seeded by the
//!   settled stacks' poses (the expert sees only the simulation).
//! - The task root is sampled in a smaller region (half extents 0.05 x 0.05) and yaw in
//!   [-pi/2 + 0.45, pi/4] rather than [-pi/2, pi/2]: at the far end the opening faces away
//!   from the robot, at the near end the pull-out crosses a singularity (`MIN_ROOT_YAW`).
//! - The stacks' centres are sampled within 2 cm of the safe's axis (`LATERAL`).

use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use super::safe::{
    corner_grasp, grasp_waypoints, held_bottom, money_extents, money_object_on, safe_objects,
    stack_phase, tilted, SAFE, SHELF_TOPS,
};
use crate::error::SimResult;
use crate::scene::SceneSpec;
use crate::sensors::Volume;
use crate::task::{grasp_phases, planar, sample_root, SuccessProgress, Task, Waypoint};
use crate::world::Sim;

pub struct TakeMoneyOutSafe;

const STACKS: [&str; 3] = ["dollar_stack0", "dollar_stack1", "dollar_stack2"];
/// The safe in the task frame (RLBench's saved layout).
const SAFE_IN_TASK: (f64, f64, f64) = (0.115, 0.308, 1.5725);
/// `placement_boundary` on the table: centre and half extents, task frame.
const PLACE_CENTER: (f64, f64) = (0.066, -0.124);
const PLACE_HALF: (f64, f64) = (0.0895, 0.0825);
/// wp3's approach heading in the task frame (z-axis (0.74, -0.06, -0.67)).
const PLACE_HEADING: f64 = -0.081;
/// Lower end of the task root's yaw. Below it the safe's opening faces the robot's base nearly
/// head-on, and the straight pull-out towards the base needs more wrist flexion than joint 6's
/// upper limit allows; with joint 6 pinned there and joint 2 passing zero (joints 1 and 3
/// aligned) the line cannot be followed (14 of 200 seeds failed so with the safe's yaw under
/// 0.37 rad).
const MIN_ROOT_YAW: f64 = -std::f64::consts::FRAC_PI_2 + 0.45;
/// Lateral range of the stacks' centres in the safe (m). RLBench's `money_boundary` allows
/// more; beyond 2 cm the corner grasp, which approaches up to 18 degrees off the safe's axis,
/// brings the hand against a side wall at the ends of the yaw range.
const LATERAL: f64 = 0.02;

fn task_root(sim: &Sim) -> SimResult<Isometry3<f64>> {
    let safe = sim.object_pose("safe_body")?;
    let (x, y, yaw) = SAFE_IN_TASK;
    Ok(safe * planar(x, y, 0.0, yaw).inverse())
}

/// `success_detector`: box 0.223 x 0.283, 1 cm high, on the table at the placement boundary.
fn detector(root: &Isometry3<f64>) -> Volume {
    Volume::Box {
        pose: root * Isometry3::translation(PLACE_CENTER.0, PLACE_CENTER.1, 0.005),
        half: Vector3::new(0.1115, 0.1415, 0.005),
    }
}

impl Task for TakeMoneyOutSafe {
    fn name(&self) -> &'static str {
        "take_money_out_safe"
    }

    fn description(&self) -> &'static str {
        "take the money stack off the bottom shelf of the safe and put it on the table"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // As put_money_in_safe: the tilted hand's half turn at the corner; none once the
        // stack hangs from it.
        let [pregrasp, grasp] = grasp_phases(GoalSymmetry::Order(2), true);
        vec![
            pregrasp,
            grasp,
            stack_phase("lift", "dollar_stack0", false, true),
            stack_phase("place", "dollar_stack0", true, false),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.05, 0.05, (MIN_ROOT_YAW, 0.785));
        let (sx, sy, syaw) = SAFE_IN_TASK;
        let safe = root * planar(sx, sy, 0.0, syaw);
        let mut objects = safe_objects(safe, -1.0);
        for (i, name) in STACKS.iter().enumerate() {
            let yaw =
                std::f64::consts::FRAC_PI_4 + rng.random_range(-std::f64::consts::PI / 10.0..=0.0);
            let (ex, _) = money_extents(yaw);
            // The front-most point 1-2.6 cm (bottom shelf) or 3.5-5 cm (upper shelves, which
            // start 3 cm inside) behind the front face.
            let inside = if i == 0 {
                rng.random_range(0.01..=0.026)
            } else {
                rng.random_range(0.035..=0.05)
            };
            let x = -SAFE[0] / 2.0 + inside + ex;
            let y = rng.random_range(-LATERAL..=LATERAL);
            objects.push(money_object_on(name, &safe, SHELF_TOPS[i], (x, y, yaw)));
        }
        Ok(SceneSpec {
            objects,
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let safe = sim.object_pose("safe_body")?;
        let safe_heading = safe.rotation.euler_angles().2;
        let root = task_root(sim)?;
        let root_yaw = root.rotation.euler_angles().2;
        let money = sim.object_pose(STACKS[0])?;
        let (grasp, heading) = corner_grasp(&money, safe_heading);
        let a = Vector3::new(heading.cos(), heading.sin(), 0.0);
        let pull = Isometry3::from_parts(
            (grasp.translation.vector - a * 0.218 + Vector3::z() * 0.01).into(),
            grasp.rotation,
        );
        // wp3: sampled in the placement boundary, yaw within +-pi/12 of the saved heading.
        let mut seed = 0u64;
        for name in STACKS {
            let p = sim.object_pose(name)?.translation.vector;
            for v in p.iter() {
                seed = seed.rotate_left(17) ^ v.to_bits();
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let px = PLACE_CENTER.0 + rng.random_range(-PLACE_HALF.0..=PLACE_HALF.0);
        let py = PLACE_CENTER.1 + rng.random_range(-PLACE_HALF.1..=PLACE_HALF.1);
        let place_heading = root_yaw
            + PLACE_HEADING
            + rng.random_range(-std::f64::consts::PI / 12.0..=std::f64::consts::PI / 12.0);
        let bottom_in_tcp = held_bottom(&money, &grasp);
        let mut p = (root * nalgebra::Point3::new(px, py, 0.0)).coords;
        p.z = root.translation.vector.z + 0.004 - bottom_in_tcp;
        let place = tilted(p, place_heading);
        // RLBench plans wp1 without collision checks; a straight line here can swing the
        // wrist into the shelf above, so the expert plans it collision-checked (the open
        // fingers do not touch the stack at the grasp pose).
        let [pregrasp, grasp] = grasp_waypoints(grasp);
        Ok(vec![
            pregrasp,
            grasp,
            Waypoint {
                pose: pull,
                gripper_open: false,
                ignore_collisions: true,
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
            && task_root(sim)
                .and_then(|root| detector(&root).detects(sim, STACKS[0]))
                .unwrap_or(false)
    }
}
