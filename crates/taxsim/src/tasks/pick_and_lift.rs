//! `pick_and_lift`: grasp the red block among two distractors and lift it into the success
//! region (RLBench's pick_and_lift, `reference/rlbench10-facts.md` 2.1).

use nalgebra::{Isometry3, Vector3};
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, Primitive, SceneSpec, COLORS};
use crate::sensors::Volume;
use crate::task::{
    distractor_colors, grasp_phases, nearest_symmetric_yaw, planar, random_yaw, sample_root,
    spawn_in_boundary, top_down, top_down_pick, SuccessProgress, Task, Waypoint, ANY_YAW,
};
use crate::world::Sim;

pub struct PickAndLift;

const BLOCK: f64 = 0.05;
/// Height of the success cone's apex above the table.
const SENSOR_Z: f64 = 0.248;
/// Boundary plane 0.43 x 0.565 at (-0.074, -0.007) in the task frame.
const BOUNDARY_CENTER: (f64, f64) = (-0.074, -0.007);
const BOUNDARY_HALF: (f64, f64) = (0.215, 0.2825);

impl PickAndLift {
    fn sensor_pose(sim: &Sim) -> SimResult<Isometry3<f64>> {
        // The marker sphere sits 1.7 cm below the cone's apex.
        Ok(sim.object_pose("success_visual")? * Isometry3::translation(0.0, 0.0, 0.017))
    }
}

impl Task for PickAndLift {
    fn name(&self) -> &'static str {
        "pick_and_lift"
    }

    fn description(&self) -> &'static str {
        "pick up the red block (two distractor blocks) and lift it into the marked region"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // Above and at the cube: quarter turns (a top-down grasp of the cube from either pair
        // of faces; the expert takes the one nearest its home yaw). Holding it: half turns
        // only, under which hand and cube (centred on the TCP axis) look the same. The round
        // success cone would accept any yaw, but other yaws are told apart by the cloud, and a
        // twist on the straight-line lift is often infeasible for the arm (lift and final
        // turned 180 degrees: 4 of 10 seeds succeed; the fold picks the untwisted goal).
        let [pregrasp, grasp] = grasp_phases(GoalSymmetry::Order(4), false);
        vec![
            pregrasp,
            grasp,
            PhaseSpec::new("lift", &["pick_and_lift_target"], false, true)
                .with_symmetry(GoalSymmetry::Order(2)),
            PhaseSpec::new("final", &["pick_and_lift_target"], false, true)
                .with_symmetry(GoalSymmetry::Order(2)),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.05, 0.05, ANY_YAW);
        let inner = (BOUNDARY_HALF.0 - BLOCK, BOUNDARY_HALF.1 - BLOCK);
        let sensor = spawn_in_boundary(rng, BOUNDARY_CENTER, inner, 1, 0.0, &[])?[0];
        let blocks = spawn_in_boundary(rng, BOUNDARY_CENTER, inner, 3, 0.1, &[])?;
        let colors = distractor_colors(rng, 2);
        let names = [
            "pick_and_lift_target",
            "stack_blocks_distractor0",
            "stack_blocks_distractor1",
        ];
        let mut objects = Vec::new();
        for (i, ((name, (x, y)), color)) in names
            .iter()
            .zip(blocks)
            .zip([COLORS[0].1, colors[0], colors[1]])
            .enumerate()
        {
            let yaw = random_yaw(rng, -std::f64::consts::PI, std::f64::consts::PI);
            let mut o = ObjectSpec::new(
                name,
                BodyKind::Dynamic { mass: 0.125 },
                vec![Part::at_origin(cuboid(BLOCK, BLOCK, BLOCK))],
                root * planar(x, y, BLOCK / 2.0, yaw),
                color,
            );
            if i == 0 {
                o = o.graspable();
            }
            objects.push(o);
        }
        objects.push(ObjectSpec::new(
            "success_visual",
            BodyKind::Visual,
            vec![Part::at_origin(Primitive::Sphere { radius: 0.04 })],
            root * planar(sensor.0, sensor.1, SENSOR_Z - 0.017, 0.0),
            [0.2, 0.8, 0.2],
        ));
        Ok(SceneSpec {
            objects,
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let block = sim.object_pose("pick_and_lift_target")?;
        // The block is symmetric under quarter turns; grasp it from the side closest to the
        // hand's home yaw.
        let yaw = nearest_symmetric_yaw(
            block.rotation.euler_angles().2,
            std::f64::consts::FRAC_PI_2,
            0.0,
        );
        let c = block.translation.vector;
        let sensor = Self::sensor_pose(sim)?.translation.vector;
        let above = c + Vector3::new(0.0, 0.0, 0.043);
        let mut waypoints = top_down_pick(above, c, above, yaw);
        waypoints.push(Waypoint {
            pose: top_down(sensor, yaw),
            gripper_open: false,
            ignore_collisions: true,
        });
        Ok(waypoints)
    }

    fn success(&self, sim: &Sim, _progress: &mut SuccessProgress) -> bool {
        let held = sim.held_object() == Some("pick_and_lift_target");
        held && Self::sensor_pose(sim)
            .and_then(|pose| {
                Volume::ConeDown {
                    pose,
                    range: 0.05,
                    half_angle: std::f64::consts::FRAC_PI_4,
                }
                .detects(sim, "pick_and_lift_target")
            })
            .unwrap_or(false)
    }
}
