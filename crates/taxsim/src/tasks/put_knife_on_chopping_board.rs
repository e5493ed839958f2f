//! `put_knife_on_chopping_board`: pull the knife out of its block with a horizontal grasp and
//! lay it on the chopping board (RLBench's put_knife_on_chopping_board,
//! `reference/rlbench10-facts.md` 2.4).
//!
//! Bodies: the knife (blade 0.003 x 0.028 x 0.155 plus handle 0.016 x 0.026 x 0.061, 21.6 cm
//! long, 0.1 kg) stands blade-down in a slot of the static knife block (0.08 x 0.09 x 0.16,
//! tilted -5 degrees about its x axis, built as a floor, two side slabs and two slot ends); the
//! static chopping board (0.408 x 0.200 x 0.015) is fixed in the task frame.
//!
//! Deviations from RLBench:
//! - The grasp is 2.1 cm below the handle top (task z ~0.215; RLBench 0.198), so that the
//!   horizontal hand keeps 2 cm above the knife block.
//! - wp0 and wp2 lie along the knife's (tilted) axis, 7.5 cm and 18 cm (RLBench: 15 cm) above
//!   the grasp, so the blade leaves the tilted slot without scraping it and clears the block by
//!   more than the planner's padding before the collision-checked move to the board.
//! - RLBench's fixed waypoints are out of reach in many of our scenes, so the expert falls back
//!   through a fixed order of alternatives: the place spot on the board (RLBench's wp3 first, then
//!   its mirror images), the approach face (away from the robot first), and only then the hand
//!   roll by joint travel. A fixed order keeps the label a function of the scene that a
//!   regression can learn: choosing all of them by joint travel made the place label jump between
//!   four spots across similar scenes.
//! - The task root is sampled within +-5 cm of the workspace centre.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use planner::robot::{JointVector, HOME};
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{cuboid, BodyKind, ObjectSpec, Part, SceneSpec, ROBOT_BASE};
use crate::sensors::Volume;
use crate::task::{
    grasp_phases, planar, random_yaw, sample_root, spawn_in_boundary, SuccessProgress, Task,
    Waypoint,
};
use crate::world::Sim;

pub struct PutKnifeOnChoppingBoard;

const BLOCK_SIZE: [f64; 3] = [0.08, 0.09, 0.16];
const BLOCK_TILT_DEG: f64 = -5.0;
/// Slot floor height in the block frame and the slot's inner size (x, y).
const SLOT_FLOOR: f64 = 0.02;
const SLOT: (f64, f64) = (0.006, 0.034);
const BLADE: [f64; 3] = [0.003, 0.028, 0.155];
const HANDLE: [f64; 3] = [0.016, 0.026, 0.061];
/// Grasp point on the knife axis, from the blade tip.
const GRASP: f64 = 0.195;
/// wp0 and wp2 offsets along the knife axis from the grasp.
const PRE_GRASP: f64 = 0.075;
const LIFT: f64 = 0.18;
const BOARD_SIZE: [f64; 3] = [0.408, 0.200, 0.015];
const BOARD_XY: (f64, f64) = (0.0, -0.101);
/// wp3 in the board frame (TCP).
const PLACE: [f64; 3] = [-0.058, 0.042, 0.037];
/// Knife-block boundary: plane 0.50 x 0.25 at (0, 0.15).
const BOUNDARY_CENTER: (f64, f64) = (0.0, 0.15);
const BOUNDARY_HALF: (f64, f64) = (0.25, 0.125);

fn block_parts() -> Vec<Part> {
    let [sx, sy, sz] = BLOCK_SIZE;
    let wall_h = sz - SLOT_FLOOR;
    let wz = SLOT_FLOOR + wall_h / 2.0;
    let side_w = (sx - SLOT.0) / 2.0;
    let end_l = (sy - SLOT.1) / 2.0;
    vec![
        Part::new(
            cuboid(sx, sy, SLOT_FLOOR),
            Isometry3::translation(0.0, 0.0, SLOT_FLOOR / 2.0),
        ),
        Part::new(
            cuboid(side_w, sy, wall_h),
            Isometry3::translation(-(SLOT.0 + side_w) / 2.0, 0.0, wz),
        ),
        Part::new(
            cuboid(side_w, sy, wall_h),
            Isometry3::translation((SLOT.0 + side_w) / 2.0, 0.0, wz),
        ),
        Part::new(
            cuboid(SLOT.0, end_l, wall_h),
            Isometry3::translation(0.0, -(SLOT.1 + end_l) / 2.0, wz),
        ),
        Part::new(
            cuboid(SLOT.0, end_l, wall_h),
            Isometry3::translation(0.0, (SLOT.1 + end_l) / 2.0, wz),
        ),
    ]
}

/// The knife in its own frame: origin at the blade tip, the handle up along +z.
fn knife_parts() -> Vec<Part> {
    vec![
        Part::new(
            cuboid(BLADE[0], BLADE[1], BLADE[2]),
            Isometry3::translation(0.0, 0.0, BLADE[2] / 2.0),
        ),
        Part::new(
            cuboid(HANDLE[0], HANDLE[1], HANDLE[2]),
            Isometry3::translation(0.0, 0.0, BLADE[2] + HANDLE[2] / 2.0),
        ),
    ]
}

fn frame(x: Vector3<f64>, y: Vector3<f64>, z: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

fn pose(p: Vector3<f64>, r: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(p), r)
}

/// Where the planner's first try, a 50-step Cartesian line followed by IK, ends from `q`;
/// `None` if IK switches branches on the way. Falls back to plain IK when the line breaks.
fn line_end(
    sim: &Sim,
    q: &JointVector,
    goal: &Isometry3<f64>,
    seed: u64,
) -> Option<Vec<JointVector>> {
    let opts = planner::ik::IkOptions::default();
    let from = sim.panda.fk_tcp(q);
    let mut path = vec![*q];
    let mut cur = *q;
    for k in 1..=50 {
        let pose = from.lerp_slerp(goal, k as f64 / 50.0);
        match sim.panda.ik_from(&pose, &cur, &opts) {
            Some(next) if next.iter().zip(cur).all(|(a, b)| (a - b).abs() <= 0.25) => {
                cur = next;
                path.push(cur);
            }
            _ => {
                return sim
                    .panda
                    .ik(goal, Some(q), seed, &opts)
                    .ok()
                    .map(|g| vec![*q, g])
            }
        }
    }
    Some(path)
}

/// Joint travel from HOME through the waypoints as the planner would likely move, or `None`
/// when a waypoint is out of reach or the motion comes within `MARGIN` of a joint limit.
fn joint_travel(sim: &Sim, poses: &[Isometry3<f64>]) -> Option<f64> {
    const MARGIN: f64 = 0.08;
    let limits = sim.panda.joint_limits();
    let mut q: JointVector = HOME;
    let mut travel = 0.0;
    for (i, p) in poses.iter().enumerate() {
        let path = line_end(sim, &q, p, i as u64)?;
        let inside = path.iter().all(|c| {
            c.iter()
                .zip(limits)
                .all(|(v, (lo, hi))| *v > lo + MARGIN && *v < hi - MARGIN)
        });
        if !inside {
            return None;
        }
        let end = *path.last()?;
        travel += end.iter().zip(q).map(|(a, b)| (a - b).abs()).sum::<f64>();
        q = end;
    }
    Some(travel)
}

/// True when the hand (its collision box, padded by 1.5 cm) at TCP pose `tcp` stays clear of
/// the knife block.
fn hand_clear(sim: &Sim, tcp: &Isometry3<f64>) -> bool {
    let hand_box = Volume::Box {
        pose: tcp * Isometry3::translation(0.0, 0.0, 0.03 - 0.1034),
        half: Vector3::new(0.05, 0.1225, 0.05),
    };
    !hand_box.detects(sim, "knife_block").unwrap_or(true)
}

impl Task for PutKnifeOnChoppingBoard {
    fn name(&self) -> &'static str {
        "put_knife_on_chopping_board"
    }

    fn description(&self) -> &'static str {
        "take the knife out of the knife block and lay it on the chopping board"
    }

    fn phases(&self) -> Vec<PhaseSpec> {
        // The horizontal hand's half turn at the handle (its roll, which the expert treats as
        // equivalent). Held, the knife lies across the TCP axis, blade one way: a half turn
        // would point the blade up out of the slot, or off the board.
        let [pregrasp, grasp] = grasp_phases(GoalSymmetry::Order(2), false);
        vec![
            pregrasp,
            grasp,
            PhaseSpec::new("lift", &["knife"], false, true).with_symmetry(GoalSymmetry::None),
            PhaseSpec::new("place", &["knife"], true, false).with_symmetry(GoalSymmetry::None),
        ]
    }

    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec> {
        // Root yaw in [-pi, 0]: the knife block (task +y) is never between the task centre and
        // the robot, where the horizontal grasp is out of reach.
        let root = sample_root(rng, 0.05, 0.05, (-std::f64::consts::PI, 0.0));
        let r = 0.061; // the block's half diagonal
        let spot = spawn_in_boundary(
            rng,
            BOUNDARY_CENTER,
            (BOUNDARY_HALF.0 - r, BOUNDARY_HALF.1 - r),
            1,
            0.0,
            &[],
        )?[0];
        let yaw = random_yaw(rng, -std::f64::consts::PI, std::f64::consts::PI);
        let block_pose = root
            * planar(spot.0, spot.1, 0.0, yaw)
            * Isometry3::rotation(Vector3::x() * BLOCK_TILT_DEG.to_radians());
        let block = ObjectSpec::new(
            "knife_block",
            BodyKind::Fixed,
            block_parts(),
            block_pose,
            [0.4, 0.25, 0.12],
        );
        let knife = ObjectSpec::new(
            "knife",
            BodyKind::Dynamic { mass: 0.1 },
            knife_parts(),
            block_pose * Isometry3::translation(0.0, 0.0, SLOT_FLOOR + 0.0005),
            [0.75, 0.75, 0.75],
        )
        .graspable();
        let board = ObjectSpec::new(
            "chopping_board",
            BodyKind::Fixed,
            vec![Part::new(
                cuboid(BOARD_SIZE[0], BOARD_SIZE[1], BOARD_SIZE[2]),
                Isometry3::translation(0.0, 0.0, BOARD_SIZE[2] / 2.0),
            )],
            root * planar(BOARD_XY.0, BOARD_XY.1, 0.0, 0.0),
            [0.85, 0.65, 0.4],
        );
        Ok(SceneSpec {
            objects: vec![block, knife, board],
            springs: vec![],
        })
    }

    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>> {
        let knife = sim.object_pose("knife")?;
        let board = sim.object_pose("chopping_board")?;
        let (kx, ky, kz) = (
            knife.rotation * Vector3::x(),
            knife.rotation * Vector3::y(),
            knife.rotation * Vector3::z(),
        );
        let grasp = (knife * Isometry3::translation(0.0, 0.0, GRASP))
            .translation
            .vector;
        let base = Vector3::new(ROBOT_BASE[0], ROBOT_BASE[1], ROBOT_BASE[2]);
        let mut chosen = None;
        let mut fallback = None;
        let outward = {
            let d = grasp - base;
            Vector3::new(d.x, d.y, 0.0).normalize()
        };
        let board_x = board.rotation * Vector3::x();
        let first = if ky.dot(&outward) >= 0.0 { 1.0 } else { -1.0 };
        // RLBench's horizontal approach first; where no horizontal grasp is reachable, the
        // approach tilts downwards about the finger axis (it stays across the handle).
        for alpha in [0.0f64, 0.45, 0.9] {
            let mut candidates = Vec::new();
            for (approach_rank, approach_sign) in [first, -first].into_iter().enumerate() {
                for finger_sign in [1.0, -1.0] {
                    let z = ky * approach_sign * alpha.cos() - kz * alpha.sin();
                    let y = kx * finger_sign;
                    let hold = frame(y.cross(&z), y, z);
                    let knife_in_hand = hold.inverse() * knife.rotation;
                    // On the board the knife is held on edge along the board's x (it then
                    // tips onto its side): RLBench's wp3 with the blade towards +x, or its
                    // mirror images (the blade towards -x, or the other half of the board);
                    // the hand points down as far as the grasp allows.
                    let spots = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
                    for (spot_rank, (blade, dy)) in spots.into_iter().enumerate() {
                        let kz3 = -board_x * blade;
                        let r3 = [1.0, -1.0]
                            .map(|up: f64| {
                                let ky3 = Vector3::z() * up;
                                frame(ky3.cross(&kz3), ky3, kz3) * knife_in_hand.inverse()
                            })
                            .into_iter()
                            .max_by(|a, b| {
                                let down = |r: &UnitQuaternion<f64>| -(r * Vector3::z()).z;
                                down(a).total_cmp(&down(b))
                            })
                            .unwrap_or(hold);
                        let at = (board
                            * Isometry3::translation(
                                -blade * PLACE[0].abs(),
                                dy * PLACE[1],
                                PLACE[2],
                            ))
                        .translation
                        .vector;
                        candidates.push((
                            (spot_rank, approach_rank),
                            [
                                pose(grasp + PRE_GRASP * kz, hold),
                                pose(grasp, hold),
                                pose(grasp + LIFT * kz, hold),
                                pose(at, r3),
                            ],
                        ));
                    }
                }
            }
            // Among the candidates whose hand clears the knife block on the board and whose
            // motions stay clear of the joint limits: the first spot, then the first approach,
            // in preference order; the hand roll by the least joint travel.
            let best = candidates
                .iter()
                .filter(|(_, p)| hand_clear(sim, &p[3]))
                .filter_map(|(rank, p)| joint_travel(sim, &p[..]).map(|t| (*rank, t, *p)))
                .min_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            if let Some((_, _, p)) = best {
                chosen = Some(p);
                break;
            }
            fallback.get_or_insert(candidates[0].1);
        }
        let chosen = chosen
            .or(fallback)
            .ok_or_else(|| crate::error::SimError::Scene("no knife grasp candidates".into()))?;
        let flags = [(true, false), (false, false), (false, true), (true, false)];
        Ok(chosen
            .iter()
            .zip(flags)
            .map(|(&pose, (gripper_open, ignore_collisions))| Waypoint {
                pose,
                gripper_open,
                ignore_collisions,
            })
            .collect())
    }

    fn success(&self, sim: &Sim, progress: &mut SuccessProgress) -> bool {
        // ConditionSet([Detected(knife, success), NothingGrasped], order_matters=True).
        if progress.stage == 0 {
            let Ok(board) = sim.object_pose("chopping_board") else {
                return false;
            };
            // The sensor: 0.25 x 0.20, 2 cm range from 1.3 cm up, at (-0.075, -0.101).
            let volume = Volume::Box {
                pose: board * Isometry3::translation(-0.075, 0.0, 0.023),
                half: Vector3::new(0.125, 0.10, 0.01),
            };
            if volume.detects(sim, "knife").unwrap_or(false) {
                progress.stage = 1;
            }
        }
        if progress.stage == 1 && sim.held_object().is_none() {
            progress.stage = 2;
        }
        progress.stage >= 2
    }
}
