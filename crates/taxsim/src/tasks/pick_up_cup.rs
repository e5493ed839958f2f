//! `pick_up_cup`: grasp the red cup by its wall and lift it (RLBench's pick_up_cup,
//! `reference/rlbench10-facts.md` 2.2).
//!
//! Each cup is one compound body: a disc base and a ring of 18 thin wall boxes (the RLBench
//! collision hull), plus a handle. The success sensor is a 5 x 5 x 2.5 cm box at cup1's initial
//! base; it is kept as the invisible marker body `success` (a 1 mm sphere inside the base disc,
//! background, physics-free), so that `success()` can find it.
//!
//! Deviations from RLBench: the cups keep at least 17 cm between their centres (RLBench: 10 cm
//! plus a bounding-box collision test), so that the outer finger never lands on the other cup;
//! the task root is sampled within +-5 cm of the workspace centre (the cups spread over the
//! 0.4 x 0.6 m boundary around it).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, Primitive, SceneSpec, COLORS};
use crate::sensors::Volume;
use crate::task::{
    distractor_colors, grasp_phases, nearest_symmetric_yaw, planar, random_yaw, sample_root,
    spawn_in_boundary, top_down_pick, SuccessProgress, Task, Waypoint, ANY_YAW,
};
use crate::world::Sim;

pub struct PickUpCup;

const CUP_RADIUS: f64 = 0.04;
const CUP_HEIGHT: f64 = 0.14;
const WALL_THICKNESS: f64 = 0.003;
const WALLS: usize = 18;
const CUP_MASS: f64 = 0.053;
/// Grasp height on the wall (task frame; the rim is at 0.14).
const GRASP_Z: f64 = 0.120;
/// Pre-grasp and lift offsets above the grasp (wp0, wp2).
const PRE_GRASP: f64 = 0.063;
const LIFT: f64 = 0.259;
const BOUNDARY_HALF: (f64, f64) = (0.20, 0.30);
const MIN_DISTANCE: f64 = 0.17;

/// A cup in its own frame: origin at the base centre on the table, handle along +x.
fn cup_parts() -> Vec<Part> {
    let mut parts = vec![Part::new(
        Primitive::Cylinder {
            radius: CUP_RADIUS,
            half_height: 0.0025,
        },
        Isometry3::translation(0.0, 0.0, 0.0025),
    )];
    for i in 0..WALLS {
        let a = i as f64 * std::f64::consts::TAU / WALLS as f64;
        parts.push(Part::new(
            cuboid(WALL_THICKNESS, 0.016, CUP_HEIGHT),
            Isometry3::from_parts(
                Translation3::new(CUP_RADIUS * a.cos(), CUP_RADIUS * a.sin(), CUP_HEIGHT / 2.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
            ),
        ));
    }
    let r = CUP_RADIUS + WALL_THICKNESS / 2.0;
    // Handle: a vertical bar and two connectors.
    parts.push(Part::new(
        cuboid(0.008, 0.012, 0.06),
        Isometry3::translation(r + 0.021, 0.0, 0.07),
    ));
    for z in [0.044, 0.096] {
        parts.push(Part::new(
            cuboid(0.024, 0.012, 0.008),
            Isometry3::translation(r + 0.011, 0.0, z),
        ));
    }
    parts
}

impl Task for PickUpCup {
    fn name(&self) -> &'static str {
        "pick_up_cup"
    }

    fn description(&self) -> &'static str {
        "pick up the red cup (one distractor cup) by its wall and lift it"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // The hand's half turn at the wall (the fingers stay radial). Once held, the cup
        // hangs off the TCP axis with its handle: a turn would swing it through the scene.
        let [pregrasp, grasp] = grasp_phases(GoalSymmetry::Order(2), false);
        vec![
            pregrasp,
            grasp,
            PhaseSpec::new("lift", &["cup1"], false, true).with_symmetry(GoalSymmetry::None),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.05, 0.05, ANY_YAW);
        let inner = (BOUNDARY_HALF.0 - 0.066, BOUNDARY_HALF.1 - 0.066);
        // RLBench samples cup2 first, then the success sensor carrying cup1.
        let spots = spawn_in_boundary(rng, (0.0, 0.0), inner, 2, MIN_DISTANCE, &[])?;
        let yaw2 = random_yaw(rng, -std::f64::consts::PI, std::f64::consts::PI);
        let yaw1 = random_yaw(rng, -std::f64::consts::PI, std::f64::consts::PI);
        let other = distractor_colors(rng, 1)[0];
        let cup1_pose = root * planar(spots[1].0, spots[1].1, 0.0005, yaw1);
        let cup1 = ObjectSpec::new(
            "cup1",
            BodyKind::Dynamic { mass: CUP_MASS },
            cup_parts(),
            cup1_pose,
            COLORS[0].1,
        )
        .graspable();
        let cup2 = ObjectSpec::new(
            "cup2",
            BodyKind::Dynamic { mass: CUP_MASS },
            cup_parts(),
            root * planar(spots[0].0, spots[0].1, 0.0005, yaw2),
            other,
        )
        .graspable();
        let marker = ObjectSpec::new(
            "success",
            BodyKind::Visual,
            vec![Part::at_origin(Primitive::Sphere { radius: 0.001 })],
            root * planar(spots[1].0, spots[1].1, 0.003, yaw1),
            [0.0, 1.0, 0.0],
        )
        .background();
        Ok(SceneSpec {
            objects: vec![cup2, cup1, marker],
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let cup = sim.object_pose("cup1")?;
        // wp1 sits on the wall opposite the handle, the fingers opening radially.
        let grasp = (cup * Isometry3::translation(-CUP_RADIUS, 0.0, GRASP_Z))
            .translation
            .vector;
        let phi = cup.rotation.euler_angles().2;
        // top_down's finger axis is (sin yaw, -cos yaw): radial means yaw = phi + pi/2.
        let yaw =
            nearest_symmetric_yaw(phi + std::f64::consts::FRAC_PI_2, std::f64::consts::PI, 0.0);
        let up = |dz: f64| grasp + Vector3::new(0.0, 0.0, dz);
        Ok(top_down_pick(up(PRE_GRASP), grasp, up(LIFT), yaw))
    }

    fn success(&self, sim: &Sim, _progress: &mut SuccessProgress) -> bool {
        if sim.held_object() != Some("cup1") {
            return false;
        }
        let Ok(marker) = sim.object_pose("success") else {
            return false;
        };
        // The sensor box: 5 x 5 cm, 2.5 cm tall, from the base upward.
        let volume = Volume::Box {
            pose: marker * Isometry3::translation(0.0, 0.0, 0.0125),
            half: Vector3::new(0.025, 0.025, 0.0125),
        };
        !volume.detects(sim, "cup1").unwrap_or(true)
    }
}
