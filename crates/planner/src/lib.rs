//! # planner
//!
//! The robot brain shared by the simulator's expert and the learned policy: every
//! commanded gripper pose becomes a collision-free, time-parameterized joint trajectory
//! for a Franka Emika Panda. There is no physics here.
//!
//! * [`urdf`]: the embedded `assets/panda.urdf` (or any URDF string/file) parsed into a
//!   public [`RobotModel`] with everything a multibody builder needs (joint origins, axes,
//!   limits, efforts, mimic; link masses, inertias and primitive collision shapes).
//! * [`robot`]: [`Panda`] forward kinematics of all 13 frames, TCP pose, geometric
//!   Jacobian, limits and the RLBench home configuration.
//! * [`ik`]: damped-least-squares IK with joint-limit clamping and seeded restarts.
//! * [`collision`], [`world`], [`shape`], [`narrow_phase`]: parry3d checks of posed link
//!   primitives against a named [`CollisionWorld`] (BVH broad phase), attached objects,
//!   self-collision and per-query [`AllowedContacts`].
//! * [`state_space`]: joint-space distance, interpolation, bounds and edge sampling.
//! * [`validity`]: state validity and edge (motion) validity, padded-then-exact, the
//!   only view of the world the planners get.
//! * [`motion_planner`], [`mod@rrt_connect`], [`smooth`]: the [`MotionPlanner`] interface,
//!   seeded RRT-Connect with a goal set behind it, shortcutting and
//!   velocity/acceleration-limited time parameterization.
//! * [`request`]: [`Planner::plan_to_pose`], the whole pipeline with the straight-line
//!   first, goal perturbation and post-grasp z-offset heuristics.
//! * `scenes` (feature `test-support`): the seeded table-top scene and problem suite
//!   used by tests and benches.
//!
//! Poses are `nalgebra::Isometry3<f64>` in the world frame; units are metres, radians and
//! seconds. Everything random takes a seed, and the same seed gives a bit-identical path.
//! parry's f32 glam types only appear behind [`convert`].
//!
//! Paths are validated against a robot inflated by [`request::DEFAULT_PADDING`] at the
//! coarse edge resolution; samples inside the padding are re-checked finely against the
//! nominal robot (see [`validity`]). Planned paths therefore stay collision-free when
//! re-checked at ten times finer resolution, while grasps may still come close to a table.
//!
//! ```
//! use nalgebra::{Isometry3, Translation3, Vector3};
//! use planner::{CollisionWorld, PlanOptions, Planner, Shape, DEFAULT_PADDING};
//!
//! // The Panda mounted on a table, as in the simulator.
//! let mut panda = planner::Panda::new();
//! panda.set_base_pose(Isometry3::translation(-0.268, 0.0, 0.752));
//!
//! // Forward kinematics and IK.
//! let home = panda.home();
//! let tcp = panda.fk_tcp(&home);
//! let goal = Isometry3::from_parts(
//!     Translation3::from(tcp.translation.vector + Vector3::new(0.05, 0.15, -0.25)),
//!     tcp.rotation,
//! );
//! let q = panda.ik(&goal, Some(&home), 0, &planner::IkOptions::default()).unwrap();
//! assert!((panda.fk_tcp(&q).translation.vector - goal.translation.vector).norm() < 1e-4);
//!
//! // A world with a table and a box, then a plan.
//! let mut world = CollisionWorld::new();
//! world.add_obstacle("table", &Shape::cuboid(1.6, 1.6, 0.05), Isometry3::translation(0.2, 0.0, 0.727)).unwrap();
//! world.add_obstacle("box", &Shape::cuboid(0.06, 0.06, 0.1), Isometry3::translation(0.45, -0.3, 0.802)).unwrap();
//! let planner = Planner::new(panda, DEFAULT_PADDING).unwrap();
//! let result = planner.plan_to_pose(&home, &goal, &world, &PlanOptions::default()).unwrap();
//! assert!(result.success());
//! let traj = &result.trajectory; // sampled every 0.05 s, starting and ending at rest
//! assert_eq!(traj.positions[0], home);
//! ```

// Joint loops index several parallel `[f64; 7]` arrays at once; iterator chains over
// zipped arrays read worse there.
#![allow(clippy::needless_range_loop)]

pub mod collision;
pub mod convert;
pub mod error;
pub mod ik;
pub mod motion_planner;
pub mod narrow_phase;
pub mod request;
pub mod robot;
pub mod rrt_connect;
#[cfg(any(test, feature = "test-support"))]
pub mod scenes;
pub mod shape;
pub mod smooth;
pub mod state_space;
pub mod urdf;
pub mod validity;
pub mod world;

pub use collision::{
    AllowedContacts, Body, CollisionQuery, CollisionWorld, Contact, ContactRule, RobotCollider,
    Shape,
};
pub use error::{PlanFailure, PlannerError};
pub use ik::IkOptions;
pub use motion_planner::{MotionPlanner, SolveStats};
pub use request::{
    plan_to_pose, HeuristicsReport, PlanOptions, PlanResult, PlanStats, Planner, Workspace,
    DEFAULT_PADDING,
};
pub use robot::{JointVector, Panda, PandaFrame, DOF, FINGER_OPEN, FRAME_NAMES, HOME, NUM_FRAMES};
pub use rrt_connect::{rrt_connect, RrtConnect, RrtOptions, RrtStats};
pub use smooth::{shortcut, time_parameterize, time_parameterize_with_corners, Trajectory};
pub use state_space::JointSpace;
pub use urdf::{
    CollisionPrimitive, Geometry, Inertial, JointKind, JointLimits, JointModel, LinkModel, Mimic,
    RobotModel, PANDA_URDF,
};
pub use validity::{MotionValidity, PaddedValidity, StateValidity, Validity};
