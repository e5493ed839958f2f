//! The task interface: a seeded scene, expert waypoints relative to the objects, a success
//! condition and the phase specs used for training.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use taxpose_core::{GoalSymmetry, PhaseSpec};

use crate::error::SimResult;
use crate::scene::{SceneSpec, COLORS, WORKSPACE_CENTER};
use crate::world::Sim;

/// One commanded gripper pose with what to do after reaching it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// TCP pose in the world frame.
    pub pose: Isometry3<f64>,
    /// Gripper state once the pose is reached.
    pub gripper_open: bool,
    /// Plan a straight line without collision checks.
    pub ignore_collisions: bool,
}

/// Progress of order-dependent success conditions (RLBench's `ConditionSet`), reset per episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SuccessProgress {
    pub stage: usize,
}

/// An RLBench-style task.
pub trait Task: Send + Sync {
    fn name(&self) -> &'static str;
    /// One line for `taxsim tasks`.
    fn description(&self) -> &'static str;
    fn phases(&self) -> Vec<PhaseSpec>;
    /// The task's bodies (the table is added by the environment) for one seeded episode.
    fn build_scene(&self, rng: &mut ChaCha8Rng) -> SimResult<SceneSpec>;
    /// The expert's waypoints for the settled scene.
    fn expert(&self, sim: &Sim) -> SimResult<Vec<Waypoint>>;
    /// RLBench's success condition, evaluated on the current state.
    fn success(&self, sim: &Sim, progress: &mut SuccessProgress) -> bool;
    /// Called after every physics step (springs, colour changes).
    fn after_step(&self, _sim: &mut Sim) {}
}

/// A TCP pose pointing straight down (approach = world -z) with the TCP x axis along the
/// direction `yaw` in the table plane; the fingers open along (sin yaw, -cos yaw).
pub fn top_down(p: Vector3<f64>, yaw: f64) -> Isometry3<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    Isometry3::from_parts(Translation3::from(p), turn * down)
}

/// The top-down pick that grasp-and-lift experts start with: open above the grasp, close at the
/// grasp, then lift without collision checks (RLBench's `ignore_collisions` lift waypoint).
pub fn top_down_pick(
    above: Vector3<f64>,
    grasp: Vector3<f64>,
    lifted: Vector3<f64>,
    yaw: f64,
) -> Vec<Waypoint> {
    vec![
        Waypoint {
            pose: top_down(above, yaw),
            gripper_open: true,
            ignore_collisions: false,
        },
        Waypoint {
            pose: top_down(grasp, yaw),
            gripper_open: false,
            ignore_collisions: false,
        },
        Waypoint {
            pose: top_down(lifted, yaw),
            gripper_open: false,
            ignore_collisions: true,
        },
    ]
}

/// The yaw among `yaw + k * period` closest to `preferred`: symmetric objects can be grasped
/// from several sides, and the closest keeps the wrist away from its joint limits.
pub fn nearest_symmetric_yaw(yaw: f64, period: f64, preferred: f64) -> f64 {
    let k = ((preferred - yaw) / period).round();
    yaw + k * period
}

/// Uniform yaw in [lo, hi].
pub fn random_yaw(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..=hi)
}

/// A pose on the table in a task frame.
pub fn planar(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

/// `sample_root`'s yaw range for tasks that may face any way.
pub const ANY_YAW: (f64, f64) = (-std::f64::consts::PI, std::f64::consts::PI);

/// The phases of a pre-grasp (open) and its grasp (closing), both goals symmetric by
/// `symmetry` about the TCP axis; `grasp_ignores_collisions` is the grasp phase's flag.
pub fn grasp_phases(symmetry: GoalSymmetry, grasp_ignores_collisions: bool) -> [PhaseSpec; 2] {
    [
        PhaseSpec::new("pregrasp", &[], true, false).with_symmetry(symmetry),
        PhaseSpec::new("grasp", &[], false, grasp_ignores_collisions).with_symmetry(symmetry),
    ]
}

/// RLBench's task placement: the task root anywhere in the workspace (shrunk by `margin` so
/// the task's bodies stay on the table and in reach) with yaw in `yaw_range`.
pub fn sample_root(
    rng: &mut ChaCha8Rng,
    half_x: f64,
    half_y: f64,
    yaw_range: (f64, f64),
) -> Isometry3<f64> {
    let c = WORKSPACE_CENTER;
    planar(
        c[0] + rng.random_range(-half_x..=half_x),
        c[1] + rng.random_range(-half_y..=half_y),
        c[2],
        rng.random_range(yaw_range.0..=yaw_range.1),
    )
}

/// Variation-0 target colour (red) and `n` distinct distractor colours from the rest.
pub fn distractor_colors(rng: &mut ChaCha8Rng, n: usize) -> Vec<[f32; 3]> {
    let mut pool: Vec<usize> = (1..COLORS.len()).collect();
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let i = rng.random_range(0..pool.len());
        out.push(COLORS[pool.swap_remove(i)].1);
    }
    out
}

/// Samples `n` points in a rectangle (task frame) at least `min_distance` apart and from
/// `avoid`; RLBench allows 100 tries per object.
pub fn spawn_in_boundary(
    rng: &mut ChaCha8Rng,
    center: (f64, f64),
    half: (f64, f64),
    n: usize,
    min_distance: f64,
    avoid: &[(f64, f64)],
) -> SimResult<Vec<(f64, f64)>> {
    let mut placed: Vec<(f64, f64)> = Vec::with_capacity(n);
    for _ in 0..n {
        let mut ok = None;
        for _ in 0..100 {
            let p = (
                center.0 + rng.random_range(-half.0..=half.0),
                center.1 + rng.random_range(-half.1..=half.1),
            );
            let far =
                |q: &(f64, f64)| ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt() >= min_distance;
            if placed.iter().all(far) && avoid.iter().all(far) {
                ok = Some(p);
                break;
            }
        }
        placed.push(ok.ok_or_else(|| {
            crate::error::SimError::Scene("could not place an object in its boundary".into())
        })?);
    }
    Ok(placed)
}
