//! `stack_wine`: grasp the standing wine bottle by the neck and slide it, lying down, into the
//! rack's slot (RLBench's stack_wine, `reference/rlbench10-facts.md` 2.8).
//!
//! Scene: the bottle (body cylinder 0.06 x 0.18 plus neck 0.024 x 0.067, 0.247 tall) upright
//! at (0.099, -0.284) in the task frame; the rack (fixed) spans x [-0.114, 0.215],
//! y [0.154, 0.396]: `rack_bottom` is the base board, two end walls and two cradle rods per
//! slot (diameter 0.0128, 0.18 long), `rack_top` the dividers between the slots. The success
//! slot is at x = 0.110; RLBench's sensor is a cylinder of radius 0.02 along -y from
//! (0.110, 0.375, 0.113), 0.2 long.
//!
//! Deviations: the dividers stop at 0.12 m (RLBench's rack reaches 0.132 m) so the opening
//! fingers clear them; the task root is sampled within 0.05 x 0.1 m of the workspace centre
//! (RLBench: the whole workspace) so both the bottle and the slot stay in reach.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, Primitive, SceneSpec};
use crate::sensors::Volume;
use crate::task::{grasp_phases, planar, sample_root, top_down, SuccessProgress, Task, Waypoint};
use crate::world::Sim;

pub struct StackWine;

const BODY_RADIUS: f64 = 0.03;
const BODY_HEIGHT: f64 = 0.18;
const NECK_RADIUS: f64 = 0.012;
const HEIGHT: f64 = 0.247;
const NECK_START: f64 = 0.174;
const GRASP_Z: f64 = 0.222;
const BOTTLE_MASS: f64 = 0.3;
const BOTTLE_XY: (f64, f64) = (0.099, -0.284);
/// Slot centres (x) and the success slot.
const SLOTS: [f64; 2] = [0.110, 0.010];
const ROD_OFFSET: f64 = 0.025;
const ROD_RADIUS: f64 = 0.0064;
const ROD_Z: f64 = 0.0865;
const RACK_Y: (f64, f64) = (0.154, 0.396);
const DIVIDERS: [f64; 3] = [-0.04, 0.06, 0.16];
const DIVIDER_TOP: f64 = 0.12;
/// The bottle's axis height at wp3/wp4.
const CARRY_Z: f64 = 0.141;

fn task_root(sim: &Sim) -> SimResult<Isometry3<f64>> {
    sim.object_pose("rack_bottom")
}

fn along_y(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
        * Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)
}

fn sensor(root: &Isometry3<f64>) -> Volume {
    Volume::Cylinder {
        pose: root * along_y(0.110, 0.275, 0.113),
        radius: 0.02,
        half_height: 0.1,
    }
}

/// A horizontal TCP pose approaching along the task frame's +x (heading `yaw`), fingers
/// horizontal, hand x up.
fn horizontal(p: Vector3<f64>, yaw: f64) -> Isometry3<f64> {
    let (s, c) = yaw.sin_cos();
    let z = Vector3::new(c, s, 0.0);
    let x = Vector3::z();
    let y = z.cross(&x);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

impl Task for StackWine {
    fn name(&self) -> &'static str {
        "stack_wine"
    }

    fn description(&self) -> &'static str {
        "grasp the wine bottle by the neck and put it lying down into the rack's slot"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // The horizontal hand's half turn at the neck (the fingers stay horizontal; a quarter
        // turn would close them along the neck). Held, the bottle lies across the TCP axis: a
        // half turn would stand it on its head, or turn its bottom away from the slot.
        let [pregrasp, grasp] = grasp_phases(GoalSymmetry::Order(2), false);
        vec![
            pregrasp,
            grasp,
            PhaseSpec::new("lift", &["wine_bottle"], false, true).with_symmetry(GoalSymmetry::None),
            PhaseSpec::new("preplace", &["wine_bottle"], false, false)
                .with_symmetry(GoalSymmetry::None),
            PhaseSpec::new("place", &["wine_bottle"], true, false)
                .with_symmetry(GoalSymmetry::None),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        let root = sample_root(rng, 0.05, 0.1, (-0.785, 0.785));
        let neck_half = (HEIGHT - NECK_START) / 2.0;
        let bottle = ObjectSpec::new(
            "wine_bottle",
            BodyKind::Dynamic { mass: BOTTLE_MASS },
            vec![
                Part::new(
                    Primitive::Cylinder {
                        radius: BODY_RADIUS,
                        half_height: BODY_HEIGHT / 2.0,
                    },
                    Isometry3::translation(0.0, 0.0, BODY_HEIGHT / 2.0),
                ),
                Part::new(
                    Primitive::Cylinder {
                        radius: NECK_RADIUS,
                        half_height: neck_half,
                    },
                    Isometry3::translation(0.0, 0.0, NECK_START + neck_half),
                ),
            ],
            root * planar(BOTTLE_XY.0, BOTTLE_XY.1, 0.0005, 0.0),
            [0.1, 0.35, 0.15],
        )
        .graspable();

        let (y0, y1) = RACK_Y;
        let ym = (y0 + y1) / 2.0;
        let x0 = -0.114;
        let x1 = 0.215;
        let bx = |sx: f64, sy: f64, sz: f64, x: f64, y: f64, z: f64| {
            Part::new(cuboid(sx, sy, sz), Isometry3::translation(x, y, z))
        };
        let mut bottom = vec![
            bx(x1 - x0, y1 - y0, 0.012, (x0 + x1) / 2.0, ym, 0.006),
            // End walls under the rods, low enough for a lying bottle (bottom at 0.083).
            bx(0.2, 0.012, 0.066, 0.06, y0 + 0.016, 0.045),
            bx(0.2, 0.012, 0.066, 0.06, y1 - 0.016, 0.045),
        ];
        for sx in SLOTS {
            for side in [-1.0, 1.0] {
                bottom.push(Part::new(
                    Primitive::Cylinder {
                        radius: ROD_RADIUS,
                        half_height: 0.09,
                    },
                    along_y(sx + side * ROD_OFFSET, ym, ROD_Z),
                ));
            }
        }
        let rack_bottom = ObjectSpec::new(
            "rack_bottom",
            BodyKind::Fixed,
            bottom,
            root,
            [0.45, 0.28, 0.12],
        );
        let top = DIVIDERS
            .iter()
            .map(|&x| {
                bx(
                    0.008,
                    y1 - y0,
                    DIVIDER_TOP - 0.012,
                    x,
                    ym,
                    0.012 + (DIVIDER_TOP - 0.012) / 2.0,
                )
            })
            .collect();
        let rack_top = ObjectSpec::new("rack_top", BodyKind::Fixed, top, root, [0.55, 0.35, 0.18]);
        Ok(SceneSpec {
            objects: vec![rack_bottom, rack_top, bottle],
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let root = task_root(sim)?;
        let yaw = root.rotation.euler_angles().2;
        let bottle = sim.object_pose("wine_bottle")?;
        let neck = (bottle * nalgebra::Point3::new(0.0, 0.0, GRASP_Z)).coords;
        let ax = root.rotation * Vector3::x();
        let at = |x: f64, y: f64, z: f64| (root * nalgebra::Point3::new(x, y, z)).coords;
        Ok(vec![
            Waypoint {
                pose: horizontal(neck - ax * 0.05, yaw),
                gripper_open: true,
                ignore_collisions: false,
            },
            Waypoint {
                pose: horizontal(neck, yaw),
                gripper_open: false,
                ignore_collisions: false,
            },
            Waypoint {
                pose: horizontal(neck + Vector3::z() * 0.025, yaw),
                gripper_open: false,
                ignore_collisions: true,
            },
            // Gripper down, the bottle lying along the task +y (hand x = -y).
            Waypoint {
                pose: top_down(at(0.113, -0.05, CARRY_Z), yaw - std::f64::consts::FRAC_PI_2),
                gripper_open: false,
                ignore_collisions: false,
            },
            Waypoint {
                pose: top_down(at(0.113, 0.15, CARRY_Z), yaw - std::f64::consts::FRAC_PI_2),
                gripper_open: true,
                ignore_collisions: false,
            },
        ])
    }

    fn success(&self, sim: &Sim, _progress: &mut SuccessProgress) -> bool {
        task_root(sim)
            .and_then(|root| sensor(&root).detects(sim, "wine_bottle"))
            .unwrap_or(false)
    }
}
