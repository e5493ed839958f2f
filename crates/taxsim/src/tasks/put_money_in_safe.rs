//! `put_money_in_safe`: take the money stack from the top of an open safe and put it on the
//! bottom shelf (RLBench's put_money_in_safe, variation 0, `reference/rlbench10-facts.md` 2.5).
//!
//! The safe is one fixed body (`safe_body`: floor, top, back and side walls, two shelves above
//! the floor) with its opening on the local -x face, plus the open door as a fixed box
//! (`safe_door`). The gripper reaches in along the safe's +x, tilted 42 degrees below the
//! horizontal (RLBench's z-axis (0.26, -0.70, -0.67) is the safe's +x in the saved layout).
//!
//! The grasp: the stack (0.093 x 0.136 x 0.032) is wider than the Panda's 7.8 cm finger gap,
//! so it cannot be pinched across; RLBench's fake grasp attaches it when the fingers touch it.
//! Our attach region lies inside the fingers' silhouette, so a flat face touching it would
//! also touch the fingers; the expert grasps the stack's top corner instead, with the approach
//! bisecting the corner (45 degrees to both edges), so that the corner pokes between the
//! open fingers into the attach region. The fingers close on the corner's two edges (the
//! stack's higher friction keeps the 90-degree wedge from squirting out). The grasp is defined
//! relative to the stack, as RLBench's wp1 is a child of the stack; the corner is the one of
//! the four whose bisector heading is closest to the safe's.
//!
//! Deviations: the task root is sampled in a smaller region than the whole workspace (half
//! extents 0.05 x 0.05) so the safe, which RLBench puts at (-0.048, -0.25) in the task frame,
//! stays in reach for both ends of the yaw range; shelf heights follow the decoded dummies.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, SceneSpec};
use crate::sensors::Volume;
use crate::task::{nearest_symmetric_yaw, planar, sample_root, SuccessProgress, Task, Waypoint};
use crate::world::Sim;

pub struct PutMoneyInSafe;

/// Outer size of the safe: depth (x, opening at -x), width (y), height (z).
pub(crate) const SAFE: [f64; 3] = [0.236, 0.31, 0.495];
/// Shelf surfaces (the floor first), from the `dummy_shelf{i}` heights minus half a stack.
pub(crate) const SHELF_TOPS: [f64; 3] = [0.025, 0.170, 0.325];
const SHELF_THICKNESS: f64 = 0.01;
/// The two upper shelves stop this far behind the front face (room for the hand).
const SHELF_INSET: f64 = 0.03;
const WALL: f64 = 0.012;
const BACK_WALL: f64 = 0.015;
const TOP_SLAB: f64 = 0.02;
/// Money stack: length (x), width (y), thickness (z).
pub(crate) const MONEY: [f64; 3] = [0.136, 0.093, 0.032];
pub(crate) const MONEY_MASS: f64 = 0.3;
pub(crate) const MONEY_FRICTION: f64 = 1.5;
/// Tilt of the approach below the horizontal (RLBench: about 42 degrees).
pub(crate) const TILT: f64 = 0.733;
/// The grasped corner lies this far behind the TCP along the approach axis.
pub(crate) const CORNER_DEPTH: f64 = 0.01;
/// Approach distance of the pre-grasp (RLBench: 12.6 cm back along the approach).
pub(crate) const APPROACH: f64 = 0.126;

/// A TCP pose tilted `TILT` below the horizontal, approaching along the world heading
/// `heading`, fingers opening horizontally. Columns: x (down-back), y (horizontal, right of
/// the approach, as `top_down(p, heading)` has it), z (approach).
pub(crate) fn tilted(p: Vector3<f64>, heading: f64) -> Isometry3<f64> {
    let (s, c) = TILT.sin_cos();
    let (sh, ch) = heading.sin_cos();
    let z = Vector3::new(c * ch, c * sh, -s);
    let y = Vector3::new(sh, -ch, 0.0);
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The safe's bodies at `pose` (origin at the bottom centre, on the table), the door hinged
/// on the `hinge_side` (+1 or -1) of local y, away from the robot.
pub(crate) fn safe_objects(pose: Isometry3<f64>, hinge_side: f64) -> Vec<ObjectSpec> {
    let [d, w, h] = SAFE;
    let bx = |sx: f64, sy: f64, sz: f64, x: f64, y: f64, z: f64| {
        Part::new(cuboid(sx, sy, sz), Isometry3::translation(x, y, z))
    };
    let mut parts = vec![
        bx(d, w, SHELF_TOPS[0], 0.0, 0.0, SHELF_TOPS[0] / 2.0),
        bx(d, w, TOP_SLAB, 0.0, 0.0, h - TOP_SLAB / 2.0),
        bx(BACK_WALL, w, h, d / 2.0 - BACK_WALL / 2.0, 0.0, h / 2.0),
        bx(d, WALL, h, 0.0, w / 2.0 - WALL / 2.0, h / 2.0),
        bx(d, WALL, h, 0.0, -w / 2.0 + WALL / 2.0, h / 2.0),
    ];
    let shelf_depth = d - BACK_WALL - SHELF_INSET;
    for top in &SHELF_TOPS[1..] {
        parts.push(bx(
            shelf_depth,
            w - 2.0 * WALL,
            SHELF_THICKNESS,
            -d / 2.0 + SHELF_INSET + shelf_depth / 2.0,
            0.0,
            top - SHELF_THICKNESS / 2.0,
        ));
    }
    let body = ObjectSpec::new("safe_body", BodyKind::Fixed, parts, pose, [0.35, 0.37, 0.4]);
    // The door, hinged at a front corner, swung 135 degrees open.
    let door_len = w;
    let hinge = Vector3::new(-d / 2.0 - 0.0075, hinge_side * w / 2.0, 0.0);
    let dir = hinge_side * 135f64.to_radians();
    let centre = hinge + Vector3::new(dir.cos(), dir.sin(), 0.0) * (door_len / 2.0 + 0.005);
    let door = ObjectSpec::new(
        "safe_door",
        BodyKind::Fixed,
        vec![Part::new(
            cuboid(door_len, 0.015, h - 0.01),
            Isometry3::translation(0.0, 0.0, h / 2.0),
        )],
        pose * planar(centre.x, centre.y, 0.0, dir),
        [0.3, 0.3, 0.33],
    );
    vec![body, door]
}

/// The money stack's body.
pub(crate) fn money_object(name: &str, pose: Isometry3<f64>) -> ObjectSpec {
    let mut o = ObjectSpec::new(
        name,
        BodyKind::Dynamic { mass: MONEY_MASS },
        vec![Part::at_origin(cuboid(MONEY[0], MONEY[1], MONEY[2]))],
        pose,
        [0.2, 0.6, 0.25],
    )
    .graspable();
    o.friction = MONEY_FRICTION;
    o
}

/// The tilted corner grasp of a stack at `money` whose approach heading is closest to
/// `preferred`: the TCP pose and the heading used.
pub(crate) fn corner_grasp(money: &Isometry3<f64>, preferred: f64) -> (Isometry3<f64>, f64) {
    let yaw = money.rotation.euler_angles().2;
    let heading = nearest_symmetric_yaw(
        yaw + std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_2,
        preferred,
    );
    let a = Vector3::new(heading.cos(), heading.sin(), 0.0);
    // The top corner the approach meets first.
    let corner = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .iter()
        .map(|&(sx, sy)| {
            money * nalgebra::Point3::new(sx * MONEY[0] / 2.0, sy * MONEY[1] / 2.0, MONEY[2] / 2.0)
        })
        .min_by(|p, q| a.dot(&p.coords).total_cmp(&a.dot(&q.coords)))
        .map(|p| p.coords)
        .unwrap_or(money.translation.vector);
    let probe = tilted(Vector3::zeros(), heading);
    let z = probe.rotation * Vector3::z();
    (tilted(corner + z * CORNER_DEPTH, heading), heading)
}

/// Moves a TCP pose `dist` back along its approach axis.
pub(crate) fn back_off(pose: &Isometry3<f64>, dist: f64) -> Isometry3<f64> {
    pose * Isometry3::translation(0.0, 0.0, -dist)
}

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
        // The tilted hand's half turn at the corner (the fingers stay horizontal). Held by a
        // corner, the stack hangs off the tilted TCP axis: a turn would tip it up.
        vec![
            PhaseSpec::new("pregrasp", &[], true, false).with_symmetry(GoalSymmetry::Order(2)),
            PhaseSpec::new("grasp", &[], false, false).with_symmetry(GoalSymmetry::Order(2)),
            PhaseSpec::new("lift", &["dollar_stack"], false, true)
                .with_symmetry(GoalSymmetry::None),
            PhaseSpec::new("preplace", &["dollar_stack"], false, false)
                .with_symmetry(GoalSymmetry::None),
            PhaseSpec::new("place", &["dollar_stack"], true, false)
                .with_symmetry(GoalSymmetry::None),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.05, 0.05, (0.0, std::f64::consts::FRAC_PI_2));
        let safe = root * planar(-0.048, -0.25, 0.0, (-69.9f64).to_radians());
        let mut objects = safe_objects(safe, 1.0);
        // `dollar_stack_boundary`: 0.223 x 0.283 on the top, shrunk by the stack's rotated
        // extents; yaw in [0, pi/2] relative to the safe.
        let yaw = rng.random_range(0.0..=std::f64::consts::FRAC_PI_2);
        let (sy, cy) = yaw.sin_cos();
        let ex = (MONEY[0] * cy.abs() + MONEY[1] * sy.abs()) / 2.0;
        let ey = (MONEY[0] * sy.abs() + MONEY[1] * cy.abs()) / 2.0;
        let hx = (0.223 / 2.0 - ex).max(0.0);
        let hy = (0.283 / 2.0 - ey).max(0.0);
        let x = rng.random_range(-hx..=hx);
        let y = rng.random_range(-hy..=hy);
        objects.push(money_object(
            "dollar_stack",
            safe * planar(x, y, SAFE[2] + MONEY[2] / 2.0 + 0.0005, yaw),
        ));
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
        let bottom_in_tcp =
            money.translation.vector.z - grasp.translation.vector.z - MONEY[2] / 2.0;
        let z = tilted(Vector3::zeros(), safe_heading).rotation * Vector3::z();
        let corner_local = Vector3::new(-SAFE[0] / 2.0 + 0.03, 0.0, 0.0);
        let mut tcp = (safe * nalgebra::Point3::from(corner_local)).coords + z * CORNER_DEPTH;
        tcp.z = safe.translation.vector.z + SHELF_TOPS[0] + 0.002 - bottom_in_tcp;
        let place = tilted(tcp, safe_heading);
        let pre_place = back_off(&place, 0.12);
        Ok(vec![
            Waypoint {
                pose: back_off(&grasp, APPROACH),
                gripper_open: true,
                ignore_collisions: false,
            },
            Waypoint {
                pose: grasp,
                gripper_open: false,
                ignore_collisions: false,
            },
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
