//! `push_button`: press a spring-returned button more than 3 mm (RLBench's push_button,
//! `reference/rlbench10-facts.md` 2.3).

use nalgebra::Isometry3;
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, Primitive, SceneSpec, SpringJoint, COLORS};
use crate::task::{
    nearest_symmetric_yaw, sample_root, top_down, SuccessProgress, Task, Waypoint, ANY_YAW,
};
use crate::world::Sim;

pub struct PushButton;

/// Base box 10 x 10 x 2 cm; the plate's top rests at 2.6 cm, travel [-7, +3] mm.
const BASE_TOP: f64 = 0.018;
const PLATE_TOP: f64 = 0.026;
const PRESSED: f64 = 0.003;

impl Task for PushButton {
    fn name(&self) -> &'static str {
        "push_button"
    }

    fn description(&self) -> &'static str {
        "press the red button on a maroon base past 3 mm"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // Quarter turns: the closed hand presses the centre of a round plate on a square base,
        // and the expert aligns its yaw with the base's quarter turn nearest its home yaw, which
        // an augmented sample no longer shows (both goals turned 90, 180 or 270 degrees: 9, 9
        // and 10 of 10 seeds succeed; the half turn's miss is the arm's, the hand is the same).
        vec![
            PhaseSpec::new("prepush", &[], false, false).with_symmetry(GoalSymmetry::Order(4)),
            PhaseSpec::new("postpush", &[], false, true).with_symmetry(GoalSymmetry::Order(4)),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.15, 0.25, ANY_YAW);
        let base = ObjectSpec::new(
            "push_button_target",
            BodyKind::Fixed,
            vec![Part::new(
                cuboid(0.10, 0.10, 0.02),
                Isometry3::translation(0.0, 0.0, BASE_TOP - 0.01),
            )],
            root,
            COLORS[1].1, // variation 0: maroon base
        );
        let plate_height = PLATE_TOP - BASE_TOP;
        let plate_rest = Isometry3::translation(0.0, 0.0, BASE_TOP + plate_height / 2.0 + 0.0005);
        let plate = ObjectSpec::new(
            "target_button_topPlate",
            BodyKind::Dynamic { mass: 0.05 },
            vec![Part::at_origin(Primitive::Cylinder {
                radius: 0.028,
                half_height: plate_height / 2.0,
            })],
            root * plate_rest,
            COLORS[0].1,
        );
        // RLBench's spring: 250 N max, k = 250 N/m about the rest position.
        let spring = SpringJoint {
            parent: "push_button_target".into(),
            child: "target_button_topPlate".into(),
            rest_in_parent: plate_rest,
            limits: [-0.007, 0.003],
            stiffness: 250.0,
            damping: 6.25,
            max_force: 250.0,
        };
        Ok(SceneSpec {
            objects: vec![base, plate],
            springs: vec![spring],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let root = sim.object_pose("push_button_target")?;
        let yaw = nearest_symmetric_yaw(
            root.rotation.euler_angles().2,
            std::f64::consts::FRAC_PI_2,
            0.0,
        );
        let at = |z: f64| {
            (root * Isometry3::translation(0.0, 0.0, z))
                .translation
                .vector
        };
        Ok(vec![
            Waypoint {
                pose: top_down(at(0.091), yaw),
                gripper_open: false,
                ignore_collisions: false,
            },
            Waypoint {
                // 1 cm below the resting plate top: the plate bottoms out at -7 mm first.
                pose: top_down(at(0.016), yaw),
                gripper_open: false,
                ignore_collisions: true,
            },
        ])
    }

    fn success(&self, sim: &Sim, progress: &mut SuccessProgress) -> bool {
        // RLBench's ConditionSet(order_matters): once pressed, the task stays solved.
        if progress.stage > 0 {
            return true;
        }
        let (Ok(base), Ok(plate)) = (
            sim.object_pose("push_button_target"),
            sim.object_pose("target_button_topPlate"),
        ) else {
            return false;
        };
        let rest = BASE_TOP + (PLATE_TOP - BASE_TOP) / 2.0 + 0.0005;
        let z = (base.inverse() * plate).translation.vector.z;
        let pressed = rest - z > PRESSED;
        if pressed {
            progress.stage = 1;
        }
        pressed
    }
}
