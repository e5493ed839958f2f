//! `slide_block_to_target`: push a (non-graspable) block along the table onto a target square
//! (RLBench's slide_block_to_target, `reference/rlbench10-facts.md` 2.7).
//!
//! Deviations from RLBench:
//! - wp1 (the end of the push) is placed so that the pusher leaves the block centred on the
//!   target: with our finger geometry (fingers 2.4 cm deep along the push) RLBench's 27 cm push
//!   would carry the block centre 3.5 cm past the target centre, out of the success box. Our push
//!   is about 23.7 cm.
//! - wp1 is 1.8 cm above the table (RLBench: 0.8 cm), so that the fingertips (1.25 cm beyond the
//!   TCP) stay clear of the table top.
//! - The gripper closes fully at wp0 (RLBench: half-way; our gripper action is binary).
//! - The task root is sampled within +-8 cm (x) / +-10 cm (y) of the workspace centre so that
//!   every low top-down waypoint is reachable whatever the yaw.

use nalgebra::{Isometry3, Vector3};
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, SceneSpec, COLORS, TABLE_TOP_Z};
use crate::sensors::Volume;
use crate::task::{
    nearest_symmetric_yaw, planar, sample_root, top_down, SuccessProgress, Task, Waypoint, ANY_YAW,
};
use crate::world::Sim;

pub struct SlideBlockToTarget;

const BLOCK: f64 = 0.0563;
/// Block centre and target centre in the task frame (table plane).
const BLOCK_XY: (f64, f64) = (0.025, -0.025);
const TARGET_XY: (f64, f64) = (0.025, 0.15);
/// wp0: 10.2 cm behind the block centre, at the block's mid-height.
const WP0_BEHIND: f64 = 0.102;
const WP0_Z: f64 = 0.027;
const WP1_Z: f64 = 0.018;
/// Half depth of the Panda finger boxes along the hand x axis (the push direction).
const FINGER_HALF_DEPTH: f64 = 0.012;

impl Task for SlideBlockToTarget {
    fn name(&self) -> &'static str {
        "slide_block_to_target"
    }

    fn description(&self) -> &'static str {
        "push the block along the table onto the target square"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // The closed hand's half turn: it pushes with the same finger faces. A quarter turn
        // would push with the fingers' edges.
        vec![
            PhaseSpec::new("preslide", &[], false, false).with_symmetry(GoalSymmetry::Order(2)),
            PhaseSpec::new("postslide", &[], false, true).with_symmetry(GoalSymmetry::Order(2)),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.08, 0.10, ANY_YAW);
        let mut block = ObjectSpec::new(
            "block",
            BodyKind::Dynamic { mass: 0.356 },
            vec![Part::at_origin(cuboid(BLOCK, BLOCK, BLOCK))],
            root * planar(BLOCK_XY.0, BLOCK_XY.1, BLOCK / 2.0 + 0.0005, 0.0),
            COLORS[0].1,
        );
        // Low friction (0.6 against the table, rapier averages the coefficients): the block
        // slides instead of tipping when pushed at mid-height.
        block.friction = 0.4;
        let target = ObjectSpec::new(
            "target",
            BodyKind::Visual,
            vec![Part::at_origin(cuboid(0.10, 0.10, 0.002))],
            root * planar(TARGET_XY.0, TARGET_XY.1, 0.001, 0.0),
            COLORS[2].1,
        );
        Ok(SceneSpec {
            objects: vec![block, target],
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let target = sim.object_pose("target")?;
        let block = sim.object_pose("block")?.translation.vector;
        let t = target.translation.vector;
        // Push along the task +y (the target frame's y); fingers open along the task x.
        let dir = target.rotation * Vector3::y();
        let dir = Vector3::new(dir.x, dir.y, 0.0).normalize();
        let theta = target.rotation.euler_angles().2;
        let yaw = nearest_symmetric_yaw(
            theta + std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            0.0,
        );
        let flat = |p: Vector3<f64>, z: f64| Vector3::new(p.x, p.y, TABLE_TOP_Z + z);
        let start = flat(block - WP0_BEHIND * dir, WP0_Z);
        // The pusher's front face ends just short of putting the block's centre on the target's.
        let end = flat(t - (BLOCK / 2.0 + FINGER_HALF_DEPTH + 0.001) * dir, WP1_Z);
        Ok(vec![
            Waypoint {
                pose: top_down(start, yaw),
                gripper_open: false,
                ignore_collisions: false,
            },
            Waypoint {
                pose: top_down(end, yaw),
                gripper_open: false,
                ignore_collisions: true,
            },
        ])
    }

    fn success(&self, sim: &Sim, _progress: &mut SuccessProgress) -> bool {
        let Ok(target) = sim.object_pose("target") else {
            return false;
        };
        // RLBench's sensor: a 1 cm box at the target centre, sensing upward.
        let volume = Volume::Box {
            pose: target * Isometry3::translation(0.0, 0.0, 0.005),
            half: Vector3::new(0.005, 0.005, 0.005),
        };
        volume.detects(sim, "block").unwrap_or(false)
    }
}
