//! The Panda as a rapier multibody, built from the planner's URDF model so that kinematics have
//! one source of truth. Links joined by fixed joints (link8, hand, TCP) are merged into their
//! parent body; revolute arm joints and prismatic fingers carry position motors.

use std::collections::HashMap;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use planner::urdf::{Geometry, JointKind, RobotModel};
use rapier3d::prelude::*;

use crate::convert::{to_pose, to_vec};
use crate::error::{SimError, SimResult};
use crate::labels::LabelMap;
use crate::physics::PhysicsSettings;

/// Arm joint names in chain order (the episode log's `joint_positions` order).
pub use taxpose_core::episode_log::schema::JOINT_NAMES as ARM_JOINTS;
/// Finger joint names (left, right).
pub const FINGER_JOINTS: [&str; 2] = ["panda_finger_joint1", "panda_finger_joint2"];

/// Links whose points form the gripper cloud: hand, fingers and the link-7 collar.
pub const GRIPPER_LINKS: [&str; 5] = [
    "panda_link7",
    "panda_link8",
    "panda_hand",
    "panda_leftfinger",
    "panda_rightfinger",
];

/// Handles of the robot inside the physics world.
#[derive(Debug, Clone)]
pub struct RobotBodies {
    pub arm: [MultibodyJointHandle; 7],
    pub fingers: [MultibodyJointHandle; 2],
    /// The body that carries link7, the flange and the hand.
    pub hand_body: RigidBodyHandle,
    /// Pose of `panda_hand` in the hand body's frame.
    pub hand_in_body: Isometry3<f64>,
    /// Effort limits of the arm joints (N m).
    pub effort: [f64; 7],
    /// Every robot body with the link it carries.
    pub bodies: Vec<(String, RigidBodyHandle)>,
}

fn align_x_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    // rapier's revolute/prismatic free axis is the joint frame's x; URDF gives an arbitrary axis.
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // axis == -x: any half-turn about an orthogonal axis.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

fn shared_shape(g: &Geometry) -> (SharedShape, Isometry3<f64>) {
    // Cylinders and capsules are z-aligned in URDF and y-aligned in parry.
    let z_from_y = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
    match *g {
        Geometry::Box { half_extents: h } => (
            SharedShape::cuboid(h.x as f32, h.y as f32, h.z as f32),
            Isometry3::identity(),
        ),
        Geometry::Sphere { radius } => (SharedShape::ball(radius as f32), Isometry3::identity()),
        Geometry::Cylinder { radius, length } => (
            SharedShape::cylinder((length / 2.0) as f32, radius as f32),
            z_from_y,
        ),
        Geometry::Capsule { radius, length } => (
            SharedShape::capsule_z((length / 2.0) as f32, radius as f32),
            Isometry3::identity(),
        ),
    }
}

/// Inserts the robot into `world` with its base at `model.base_pose` and joints at `q0`.
pub fn build_robot(
    world: &mut PhysicsWorld,
    model: &RobotModel,
    settings: &PhysicsSettings,
    labels: &mut LabelMap,
) -> SimResult<RobotBodies> {
    let root = model
        .links
        .first()
        .ok_or_else(|| SimError::Robot("the robot model has no links".into()))?;
    // body handle and the link's pose in that body's frame
    let mut link_body: HashMap<String, (RigidBodyHandle, Isometry3<f64>)> = HashMap::new();
    let base = world.insert_body(RigidBodyBuilder::fixed().pose(to_pose(&model.base_pose)));
    link_body.insert(root.name.clone(), (base, Isometry3::identity()));
    let mut bodies = vec![(root.name.clone(), base)];
    let mut joint_handles: HashMap<String, MultibodyJointHandle> = HashMap::new();
    let mut effort = [0.0; 7];

    // URDF joints are listed parent-before-child for the Panda; insist on it rather than sort.
    for joint in &model.joints {
        let &(parent_body, parent_in_body) = link_body.get(&joint.parent).ok_or_else(|| {
            SimError::Robot(format!(
                "joint {} refers to parent {} before it is built",
                joint.name, joint.parent
            ))
        })?;
        let child_in_parent_body = parent_in_body * joint.origin;
        match joint.kind {
            JointKind::Fixed => {
                link_body.insert(joint.child.clone(), (parent_body, child_in_parent_body));
            }
            JointKind::Revolute | JointKind::Prismatic => {
                let world_pose = model.base_pose * child_in_parent_body; // at q = 0
                let body = world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .pose(to_pose(&world_pose))
                        .gravity_scale(0.0) // ideal gravity compensation, as a Franka controller does
                        .can_sleep(false),
                );
                let align = align_x_to(&joint.axis);
                let frame1 = child_in_parent_body * align;
                let frame2 = Isometry3::from_parts(Default::default(), align);
                let limits = joint.limits.ok_or_else(|| {
                    SimError::Robot(format!("joint {} has no limits", joint.name))
                })?;
                let prismatic = joint.kind == JointKind::Prismatic;
                let (mask, axis) = if prismatic {
                    (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX)
                } else {
                    (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX)
                };
                // Fingers are force-limited grippers (absolute N/m gains, 20 N cap); arm joints are
                // stiff, mass-scaled position servos.
                let (model_kind, max_force, (k, d)) = if prismatic {
                    (
                        MotorModel::ForceBased,
                        settings.finger_force,
                        settings.finger_gains(),
                    )
                } else {
                    (
                        MotorModel::AccelerationBased,
                        limits.effort,
                        (settings.motor_stiffness, settings.motor_damping),
                    )
                };
                let builder = GenericJointBuilder::new(mask)
                    .local_frame1(to_pose(&frame1))
                    .local_frame2(to_pose(&frame2))
                    .motor_model(axis, model_kind)
                    .motor_max_force(axis, max_force as f32)
                    .set_motor(axis, 0.0, 0.0, k as f32, d as f32)
                    .limits(axis, [limits.lower as f32, limits.upper as f32])
                    .contacts_enabled(false);
                let handle = world
                    .multibody_joints
                    .insert(parent_body, body, builder.build(), true)
                    .ok_or_else(|| {
                        SimError::Robot(format!("rapier rejected joint {}", joint.name))
                    })?;
                if let Some(i) = ARM_JOINTS.iter().position(|n| *n == joint.name) {
                    effort[i] = limits.effort;
                }
                joint_handles.insert(joint.name.clone(), handle);
                link_body.insert(joint.child.clone(), (body, Isometry3::identity()));
                bodies.push((joint.child.clone(), body));
            }
        }
    }

    // Colliders and mass properties per body, from every link merged into it.
    let mut mass: HashMap<RigidBodyHandle, MassProperties> = HashMap::new();
    for link in &model.links {
        let Some(&(body, link_in_body)) = link_body.get(&link.name) else {
            continue;
        };
        let gripper = GRIPPER_LINKS.contains(&link.name.as_str());
        let label = labels.robot_link(&link.name, gripper);
        for prim in &link.collisions {
            let (shape, fix) = shared_shape(&prim.geometry);
            let local = link_in_body * prim.origin * fix;
            let collider = ColliderBuilder::new(shape)
                .position(to_pose(&local))
                .density(0.0)
                .friction(1.0)
                .user_data(label as u128);
            world
                .colliders
                .insert_with_parent(collider, body, &mut world.bodies);
        }
        if link.inertial.mass > 0.0 {
            let i = link.inertial.inertia;
            let mp = MassProperties::new(
                rapier3d::math::Vector::ZERO,
                link.inertial.mass as f32,
                to_vec(&Vector3::new(i[(0, 0)], i[(1, 1)], i[(2, 2)]).map(|v| v.max(1e-6))),
            )
            .transform_by(&to_pose(&(link_in_body * link.inertial.origin)));
            *mass.entry(body).or_default() += mp;
        }
    }
    for (body, mp) in mass {
        if let Some(b) = world.bodies.get_mut(body) {
            if !b.is_fixed() {
                b.set_additional_mass_properties(mp, true);
            }
        }
    }

    let get = |n: &str| {
        joint_handles
            .get(n)
            .copied()
            .ok_or_else(|| SimError::Robot(format!("the robot model has no joint {n}")))
    };
    let arm = [
        get(ARM_JOINTS[0])?,
        get(ARM_JOINTS[1])?,
        get(ARM_JOINTS[2])?,
        get(ARM_JOINTS[3])?,
        get(ARM_JOINTS[4])?,
        get(ARM_JOINTS[5])?,
        get(ARM_JOINTS[6])?,
    ];
    let fingers = [get(FINGER_JOINTS[0])?, get(FINGER_JOINTS[1])?];
    let &(hand_body, hand_in_body) = link_body
        .get("panda_hand")
        .ok_or_else(|| SimError::Robot("the robot model has no panda_hand link".into()))?;
    if let Some((mb, _)) = world.multibody_joints.get_mut(arm[0]) {
        mb.set_self_contacts_enabled(false);
    }
    Ok(RobotBodies {
        arm,
        fingers,
        hand_body,
        hand_in_body,
        effort,
        bodies,
    })
}
