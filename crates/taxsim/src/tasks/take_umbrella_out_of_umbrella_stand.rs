//! `take_umbrella_out_of_umbrella_stand`: grasp the umbrella's handle and lift it out of its
//! stand (RLBench's take_umbrella_out_of_umbrella_stand, `reference/rlbench10-facts.md` 2.10).
//!
//! The umbrella is one compound body (a foot cap, the folded canopy, the shaft and a straight
//! 7 cm handle bar on top, AABB 0.07 x 0.042 x 0.247) standing on the floor of a hollow stand
//! (floor plus four walls, 0.105 x 0.105 x 0.203). wp2 is straight above the handle (RLBench:
//! a root-fixed point 0.482 high). The task root is sampled with x in [0.16, 0.28] (centred
//! 3 cm nearer the robot than the workspace centre) and y within +-0.15 m, so that the high wp2
//! stays within reach.

use nalgebra::{Isometry3, Vector3};
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, Primitive, SceneSpec, TABLE_TOP_Z};
use crate::sensors::Volume;
use crate::task::{
    nearest_symmetric_yaw, planar, sample_root, top_down_pick, SuccessProgress, Task, Waypoint,
    ANY_YAW,
};
use crate::world::Sim;

pub struct TakeUmbrellaOutOfUmbrellaStand;

/// Stand centre in the task frame and its size.
const STAND_XY: (f64, f64) = (0.051, -0.099);
const STAND_SIZE: f64 = 0.105;
const STAND_HEIGHT: f64 = 0.203;
const STAND_WALL: f64 = 0.008;
/// Top of the stand's floor = bottom of the umbrella.
const FLOOR_TOP: f64 = 0.024;
/// Grasp height on the handle relative to the umbrella's bottom (task z 0.257).
const GRASP: f64 = 0.232;
/// wp0 and wp2 heights (task frame).
const PRE_GRASP_Z: f64 = 0.313;
const LIFT_Z: f64 = 0.482;

fn umbrella_parts() -> Vec<Part> {
    let cyl = |radius: f64, z0: f64, z1: f64| {
        Part::new(
            Primitive::Cylinder {
                radius,
                half_height: (z1 - z0) / 2.0,
            },
            Isometry3::translation(0.0, 0.0, (z0 + z1) / 2.0),
        )
    };
    vec![
        cyl(0.018, 0.0, 0.01),
        cyl(0.021, 0.01, 0.20),
        cyl(0.005, 0.20, 0.223),
        Part::new(
            cuboid(0.07, 0.02, 0.025),
            Isometry3::translation(0.0, 0.0, 0.2345),
        ),
    ]
}

fn stand_parts() -> Vec<Part> {
    let h = STAND_SIZE / 2.0;
    let wall_h = STAND_HEIGHT - FLOOR_TOP;
    let wz = FLOOR_TOP + wall_h / 2.0;
    vec![
        Part::new(
            cuboid(STAND_SIZE, STAND_SIZE, FLOOR_TOP),
            Isometry3::translation(0.0, 0.0, FLOOR_TOP / 2.0),
        ),
        Part::new(
            cuboid(STAND_WALL, STAND_SIZE, wall_h),
            Isometry3::translation(h - STAND_WALL / 2.0, 0.0, wz),
        ),
        Part::new(
            cuboid(STAND_WALL, STAND_SIZE, wall_h),
            Isometry3::translation(-h + STAND_WALL / 2.0, 0.0, wz),
        ),
        Part::new(
            cuboid(STAND_SIZE - 2.0 * STAND_WALL, STAND_WALL, wall_h),
            Isometry3::translation(0.0, h - STAND_WALL / 2.0, wz),
        ),
        Part::new(
            cuboid(STAND_SIZE - 2.0 * STAND_WALL, STAND_WALL, wall_h),
            Isometry3::translation(0.0, -h + STAND_WALL / 2.0, wz),
        ),
    ]
}

impl Task for TakeUmbrellaOutOfUmbrellaStand {
    fn name(&self) -> &'static str {
        "take_umbrella_out_of_umbrella_stand"
    }

    fn description(&self) -> &'static str {
        "grasp the umbrella by its handle and lift it out of the stand"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // "pregasp" is the TAX-Pose authors' spelling.
        // Half turns throughout: the handle bar and the hand are both half-turn symmetric, and
        // the umbrella, held on its axis, is round below the bar. Other yaws of the lift are
        // told apart by the bar and are no equally good goals: a twist on the straight-line
        // lift is often infeasible for the arm (turned 90 degrees: 7 of 10 seeds succeed).
        vec![
            PhaseSpec::new("pregasp", &[], true, false).with_symmetry(GoalSymmetry::Order(2)),
            PhaseSpec::new("grasp", &[], false, false).with_symmetry(GoalSymmetry::Order(2)),
            PhaseSpec::new("lift", &["umbrella"], false, true)
                .with_symmetry(GoalSymmetry::Order(2)),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        // x in [0.16, 0.28], y within +-0.15: wp2, 0.48 m above the table, is out of reach
        // further out.
        let root = Isometry3::translation(-0.03, 0.0, 0.0) * sample_root(rng, 0.06, 0.15, ANY_YAW);
        let stand_pose = root * planar(STAND_XY.0, STAND_XY.1, 0.0, 0.0);
        let stand = ObjectSpec::new(
            "stand",
            BodyKind::Fixed,
            stand_parts(),
            stand_pose,
            [0.45, 0.3, 0.2],
        );
        let umbrella = ObjectSpec::new(
            "umbrella",
            BodyKind::Dynamic { mass: 0.2 },
            umbrella_parts(),
            stand_pose * Isometry3::translation(0.0, 0.0, FLOOR_TOP + 0.0005),
            [0.1, 0.1, 0.45],
        )
        .graspable();
        Ok(SceneSpec {
            objects: vec![stand, umbrella],
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let umbrella = sim.object_pose("umbrella")?;
        let grasp = (umbrella * Isometry3::translation(0.0, 0.0, GRASP))
            .translation
            .vector;
        // Fingers open across the handle bar (the umbrella's y); top_down's finger axis is
        // (sin yaw, -cos yaw).
        let phi = umbrella.rotation.euler_angles().2;
        let yaw = nearest_symmetric_yaw(phi, std::f64::consts::PI, 0.0);
        let at = |z: f64| Vector3::new(grasp.x, grasp.y, TABLE_TOP_Z + z);
        Ok(top_down_pick(at(PRE_GRASP_Z), grasp, at(LIFT_Z), yaw))
    }

    fn success(&self, sim: &Sim, _progress: &mut SuccessProgress) -> bool {
        let Ok(stand) = sim.object_pose("stand") else {
            return false;
        };
        // RLBench's sensor: 8 x 8 cm, from 1.75 cm up to 11.75 cm inside the stand.
        let volume = Volume::Box {
            pose: stand * Isometry3::translation(0.0, 0.0, 0.0675),
            half: Vector3::new(0.04, 0.04, 0.05),
        };
        !volume.detects(sim, "umbrella").unwrap_or(true)
    }
}
