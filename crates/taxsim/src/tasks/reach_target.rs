//! `reach_target`: touch a red sphere among two distractor spheres (RLBench's reach_target,
//! `reference/rlbench10-facts.md` 2.6).

use nalgebra::{Isometry3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::{SimError, SimResult};
use crate::scene::{
    BodyKind, ObjectSpec, Part, Primitive, SceneSpec, COLORS, TABLE_TOP_Z, WORKSPACE_CENTER,
};
use crate::sensors::Volume;
use crate::task::{distractor_colors, top_down, SuccessProgress, Task, Waypoint};
use crate::world::Sim;

pub struct ReachTarget;

const RADIUS: f64 = 0.025;
/// The decoded success cylinder: 5 cm radius, +-4 cm about the target centre.
const SUCCESS_RADIUS: f64 = 0.05;
const SUCCESS_HALF_HEIGHT: f64 = 0.04;

impl Task for ReachTarget {
    fn name(&self) -> &'static str {
        "reach_target"
    }

    fn description(&self) -> &'static str {
        "move the gripper tip to the red sphere (two distractor spheres)"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // Any yaw: success only asks for the tip inside the cylinder about the target (a
        // visual, non-respondable sphere), and the expert's yaw is a fixed world yaw that an
        // augmented sample cannot show (the expert's goal turned 45, 90 or 180 degrees: 10 of
        // 10 seeds succeed each).
        vec![PhaseSpec::new("reach", &["target"], true, false)
            .with_symmetry(GoalSymmetry::Continuous)]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        // The 0.5 x 0.7 x 0.5 boundary over the workspace centre, shrunk by the sphere radius;
        // spheres at least 0.2 m apart (3-D centre distance); the workspace is static.
        let c = WORKSPACE_CENTER;
        let mut centres: Vec<Vector3<f64>> = Vec::new();
        for _ in 0..3 {
            let mut placed = None;
            for _ in 0..100 {
                let p = Vector3::new(
                    c[0] + rng.random_range(-0.225..=0.225),
                    c[1] + rng.random_range(-0.325..=0.325),
                    TABLE_TOP_Z + rng.random_range(0.025..=0.475),
                );
                if centres.iter().all(|q| (p - q).norm() >= 0.2) {
                    placed = Some(p);
                    break;
                }
            }
            centres
                .push(placed.ok_or_else(|| SimError::Scene("could not place the spheres".into()))?);
        }
        let colors = distractor_colors(rng, 2);
        let names = ["target", "distractor0", "distractor1"];
        let objects = names
            .iter()
            .zip(centres)
            .zip([COLORS[0].1, colors[0], colors[1]])
            .map(|((name, p), color)| {
                ObjectSpec::new(
                    name,
                    BodyKind::Visual,
                    vec![Part::at_origin(Primitive::Sphere { radius: RADIUS })],
                    Isometry3::translation(p.x, p.y, p.z),
                    color,
                )
            })
            .collect();
        Ok(SceneSpec {
            objects,
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let t = sim.object_pose("target")?.translation.vector;
        Ok(vec![Waypoint {
            pose: top_down(t, 0.0),
            gripper_open: true,
            ignore_collisions: false,
        }])
    }

    fn success(&self, sim: &Sim, _progress: &mut SuccessProgress) -> bool {
        let Ok(target) = sim.object_pose("target") else {
            return false;
        };
        Volume::Cylinder {
            pose: target,
            radius: SUCCESS_RADIUS,
            half_height: SUCCESS_HALF_HEIGHT,
        }
        .contains_point(&sim.tcp_pose().translation.vector)
    }
}
