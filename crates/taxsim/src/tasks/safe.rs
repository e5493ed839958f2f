//! The safe and the money stack of `put_money_in_safe` and `take_money_out_safe`, and the
//! tilted corner grasp both use.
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

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::scene::{cuboid, BodyKind, ObjectSpec, Part};
use crate::task::{nearest_symmetric_yaw, planar, Waypoint};

/// Outer size of the safe: depth (x, opening at -x), width (y), height (z).
pub(crate) const SAFE: [f64; 3] = [0.236, 0.31, 0.495];
/// Shelf surfaces (the floor first), from the `dummy_shelf{i}` heights minus half a stack.
pub(crate) const SHELF_TOPS: [f64; 3] = [0.025, 0.170, 0.325];
const SHELF_THICKNESS: f64 = 0.01;
/// The two upper shelves stop this far behind the front face (room for the hand).
const SHELF_INSET: f64 = 0.03;
const WALL: f64 = 0.012;
pub(crate) const BACK_WALL: f64 = 0.015;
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

/// Half extents along the safe's x and y of a stack lying at `yaw` relative to the safe.
pub(crate) fn money_extents(yaw: f64) -> (f64, f64) {
    let (s, c) = yaw.sin_cos();
    let ex = (MONEY[0] * c.abs() + MONEY[1] * s.abs()) / 2.0;
    let ey = (MONEY[0] * s.abs() + MONEY[1] * c.abs()) / 2.0;
    (ex, ey)
}

/// A stack lying on the surface at height `surface` of the safe, at `(x, y, yaw)` in the
/// safe's frame, half a millimetre above it so that it settles rather than starts in contact.
pub(crate) fn money_object_on(
    name: &str,
    safe: &Isometry3<f64>,
    surface: f64,
    (x, y, yaw): (f64, f64, f64),
) -> ObjectSpec {
    money_object(
        name,
        safe * planar(x, y, surface + MONEY[2] / 2.0 + 0.0005, yaw),
    )
}

/// Height of the bottom of a stack at `money` above the TCP of its `grasp`, which stays fixed
/// while it is held (grasp and place differ by a yaw about the world z).
pub(crate) fn held_bottom(money: &Isometry3<f64>, grasp: &Isometry3<f64>) -> f64 {
    money.translation.vector.z - grasp.translation.vector.z - MONEY[2] / 2.0
}

/// The pre-grasp (open, `APPROACH` back) and the closing corner grasp, both planned
/// collision-checked.
pub(crate) fn grasp_waypoints(grasp: Isometry3<f64>) -> [Waypoint; 2] {
    [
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
    ]
}

/// A phase that moves the held `stack`. Held by a corner, the stack hangs off the tilted TCP
/// axis, so a turn about it would swing the stack: the goal has no symmetry.
pub(crate) fn stack_phase(
    name: &str,
    stack: &str,
    gripper_open: bool,
    ignore_collisions: bool,
) -> PhaseSpec {
    PhaseSpec::new(name, &[stack], gripper_open, ignore_collisions)
        .with_symmetry(GoalSymmetry::None)
}
