//! # taxsim
//!
//! A rapier3d Franka Panda task simulator that replaces CoppeliaSim/RLBench for TAX-Policy:
//! a dynamic arm under joint-motor control, RLBench's attach-on-close grasp, ray-cast RGB,
//! depth and segmentation cameras, and RLBench10-style tasks with seeded scenes, experts and
//! success conditions.

pub mod camera;
pub mod cli;
pub mod convert;
pub mod demos;
pub mod env;
pub mod error;
pub mod labels;
pub mod physics;
pub mod png_export;
pub mod render;
pub mod replay;
pub mod robot;
pub mod scene;
pub mod sensors;
pub mod task;
pub mod tasks;
pub mod tracking;
pub mod world;

pub use env::{run_expert, Env, EnvConfig, StepInfo};
pub use error::{SimError, SimResult};
pub use physics::PhysicsSettings;
pub use world::Sim;
