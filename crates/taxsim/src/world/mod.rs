//! The simulated world: rapier physics with the Panda multibody, the table and a task's objects,
//! joint-motor control, and RLBench's "stable fake grasp".
//!
//! `bodies` turns a scene's objects and springs into rapier bodies; `fingers` drives the gripper;
//! `grasp` is the grasp.

mod bodies;
mod feedforward;
mod fingers;
mod grasp;

use nalgebra::Isometry3;
use planner::robot::{JointVector, Panda, DOF};
use rapier3d::prelude::*;
use taxpose_core::{BodyPose, LabelKind};

use self::feedforward::Feedforward;
use self::fingers::Weld;
pub use self::fingers::FINGER_OPEN;
use self::grasp::Attachment;
use crate::convert::to_iso;
use crate::error::{SimError, SimResult};
use crate::labels::LabelMap;
use crate::physics::PhysicsSettings;
use crate::robot::{build_robot, RobotBodies};
use crate::scene::{BodyKind, ObjectSpec, SceneSpec, ROBOT_BASE};

/// A task body in the world.
#[derive(Debug, Clone)]
pub struct SimObject {
    pub spec: ObjectSpec,
    pub body: RigidBodyHandle,
    pub colliders: Vec<ColliderHandle>,
    pub label: i32,
}

/// Physics world plus everything needed to drive and observe it.
pub struct Sim {
    pub physics: PhysicsWorld,
    pub settings: PhysicsSettings,
    pub robot: RobotBodies,
    /// Kinematic model with the base mounted where the simulator puts it.
    pub panda: Panda,
    pub labels: LabelMap,
    pub objects: Vec<SimObject>,
    attached: Option<Attachment>,
    finger_cmd: f64,
    finger_target: f64,
    /// Set while the resting fingers are welded to the hand.
    finger_weld: Option<Weld>,
    /// Arm joint positions before the latest physics step, for [`Sim::joint_position_rates`].
    q_before_step: JointVector,
    arm_target: JointVector,
    /// Reference acceleration of the latest targets, fed forward at the next step only.
    arm_target_acceleration: JointVector,
    feedforward: Feedforward,
    /// Simulation time (s).
    pub time: f64,
}

impl Sim {
    /// A world with the Panda at `q0` (fingers open) and a task scene.
    pub fn with_scene(
        scene: &SceneSpec,
        q0: &JointVector,
        settings: PhysicsSettings,
    ) -> SimResult<Self> {
        let mut sim = Self::new(&scene.objects, q0, settings)?;
        for s in &scene.springs {
            sim.add_spring(s)?;
        }
        Ok(sim)
    }

    /// A world with the Panda at `q0` (fingers open) and `objects` at their spec poses.
    pub fn new(
        objects: &[ObjectSpec],
        q0: &JointVector,
        settings: PhysicsSettings,
    ) -> SimResult<Self> {
        let mut physics = PhysicsWorld::new();
        physics.gravity = rapier3d::math::Vector::new(0.0, 0.0, -9.81);
        physics.integration_parameters.dt = settings.dt as f32;
        physics.integration_parameters.num_solver_iterations = settings.solver_iterations.max(1);
        physics.integration_parameters.num_internal_pgs_iterations = settings.pgs_iterations.max(1);
        physics
            .integration_parameters
            .contact_softness
            .natural_frequency = settings.contact_frequency as f32;
        physics
            .integration_parameters
            .normalized_prediction_distance = settings.prediction_distance as f32;

        let mut panda = Panda::new();
        panda.set_base_pose(Isometry3::translation(
            ROBOT_BASE[0],
            ROBOT_BASE[1],
            ROBOT_BASE[2],
        ));
        let mut model = panda.model().clone();
        model.base_pose = panda.base_pose();
        let mut labels = LabelMap::default();
        let robot = build_robot(&mut physics, &model, &settings, &mut labels)?;
        let feedforward = Feedforward::new(&physics.multibody_joints, &robot.arm, &robot.effort)?;

        let mut sim = Self {
            physics,
            settings,
            robot,
            panda,
            labels,
            objects: Vec::new(),
            attached: None,
            finger_cmd: FINGER_OPEN,
            finger_target: FINGER_OPEN,
            finger_weld: None,
            q_before_step: *q0,
            arm_target: *q0,
            arm_target_acceleration: [0.0; DOF],
            feedforward,
            time: 0.0,
        };
        for spec in objects {
            sim.add_object(spec.clone())?;
        }
        sim.teleport_arm(q0, FINGER_OPEN)?;
        Ok(sim)
    }

    /// Puts the arm at `q` (and the fingers at `finger`) at rest, motors holding it there.
    pub fn teleport_arm(&mut self, q: &JointVector, finger: f64) -> SimResult<()> {
        self.unweld_fingers();
        let handles: Vec<(MultibodyJointHandle, f64, usize)> = self
            .robot
            .arm
            .iter()
            .zip(q)
            .map(|(h, &v)| (*h, v, 3))
            .chain(self.robot.fingers.iter().map(|h| (*h, finger, 0)))
            .collect();
        self.move_joints(&handles, true)?;
        self.set_arm_targets(q, &[0.0; DOF]);
        self.feedforward.reset();
        self.finger_cmd = finger;
        self.finger_target = finger;
        self.apply_finger_motor(0.0);
        // At rest: the next position rate reads zero, not the jump of the teleport.
        self.q_before_step = self.joint_positions();
        Ok(())
    }

    /// Moves each `(joint, value, coordinate index)` of the robot's multibody to `value` by the
    /// multibody's own displacement (with `at_rest`, every joint's velocity is zeroed too), then
    /// poses its bodies.
    pub(super) fn move_joints(
        &mut self,
        targets: &[(MultibodyJointHandle, f64, usize)],
        at_rest: bool,
    ) -> SimResult<()> {
        let (mb, _) = self
            .physics
            .multibody_joints
            .get_mut(self.robot.arm[0])
            .ok_or_else(|| SimError::Robot("robot multibody missing".into()))?;
        mb.forward_kinematics(&self.physics.bodies, true);
        let mut disp = vec![0.0f32; mb.ndofs()];
        for &(h, target, coord) in targets {
            let link_id = self
                .physics
                .multibody_joints
                .rigid_body_link(RigidBodyHandle(h.0))
                .map(|l| l.id)
                .ok_or_else(|| SimError::Robot("robot link missing".into()))?;
            let (mb, _) = self
                .physics
                .multibody_joints
                .get_mut(h)
                .expect("link checked above");
            let link = mb.link(link_id).expect("link id from the set");
            disp[link.assembly_id()] = target as f32 - link.joint().coords()[coord];
        }
        let (mb, _) = self
            .physics
            .multibody_joints
            .get_mut(self.robot.arm[0])
            .expect("checked above");
        mb.apply_displacements(&disp);
        if at_rest {
            mb.generalized_velocity_mut().fill(0.0);
        }
        mb.forward_kinematics(&self.physics.bodies, false);
        mb.update_rigid_bodies(&mut self.physics.bodies, true);
        Ok(())
    }

    /// Joint motor targets for the next physics step (position and feed-forward velocity), with
    /// no acceleration fed forward: for holding a pose or re-aiming the motors.
    pub fn set_arm_targets(&mut self, q: &JointVector, qd: &JointVector) {
        self.set_arm_reference(q, qd, &[0.0; DOF]);
    }

    /// Joint motor targets for the next physics step plus the reference acceleration over that
    /// step, `qdd`, which [`PhysicsSettings::inertial_feedforward`] feeds forward through the
    /// arm's mass matrix. A trajectory sampled at the physics rate gives
    /// `qdd[k] = (qd[k] - qd[k - 1]) / dt`: the velocity change its motors are asked for.
    pub fn set_arm_reference(&mut self, q: &JointVector, qd: &JointVector, qdd: &JointVector) {
        self.arm_target = *q;
        self.arm_target_acceleration = *qdd;
        let (k, d) = (
            self.settings.motor_stiffness as f32,
            self.settings.motor_damping as f32,
        );
        for (i, h) in self.robot.arm.iter().enumerate() {
            if let Some((mb, id)) = self.physics.multibody_joints.get_mut(*h) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint
                        .data
                        .set_motor(JointAxis::AngX, q[i] as f32, qd[i] as f32, k, d);
                }
            }
        }
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.step_fingers();
        self.q_before_step = self.joint_positions();
        let qdd = std::mem::replace(&mut self.arm_target_acceleration, [0.0; DOF]);
        if let Some((mb, _)) = self.physics.multibody_joints.get(self.robot.arm[0]) {
            let enabled = self.settings.inertial_feedforward;
            self.feedforward
                .apply(&mut self.physics.bodies, mb, &qdd, enabled);
        }
        self.physics.step();
        self.time += self.settings.dt;
    }

    fn joint_coord(&self, h: MultibodyJointHandle, coord: usize) -> (f64, f64) {
        self.physics
            .multibody_joints
            .get(h)
            .and_then(|(mb, id)| {
                mb.link(id).map(|link| {
                    let v = mb.joint_velocity(link);
                    (
                        link.joint().coords()[coord] as f64,
                        v.get(0).copied().unwrap_or(0.0) as f64,
                    )
                })
            })
            .unwrap_or((0.0, 0.0))
    }

    /// The joint motors' position targets.
    pub fn arm_targets(&self) -> JointVector {
        self.arm_target
    }

    pub fn joint_positions(&self) -> JointVector {
        std::array::from_fn(|i| self.joint_coord(self.robot.arm[i], 3).0)
    }

    /// The multibody's generalized velocities: the solver's velocity state, which is not always
    /// the rate at which the joints move (see [`Sim::joint_position_rates`]).
    pub fn joint_velocities(&self) -> JointVector {
        std::array::from_fn(|i| self.joint_coord(self.robot.arm[i], 3).1)
    }

    /// How fast the joints actually moved over the latest physics step (rad/s): the backward
    /// difference of the joint positions across that step (zero before the first step).
    ///
    /// Episodes record this rather than [`Sim::joint_velocities`], for keyframe discovery's
    /// "stopped" test. With a load on the arm the multibody velocities can disagree with the
    /// motion: put_money_in_safe seed 0 holds the money stack at the end of its lift reading
    /// 0.14 rad/s while the joints move at 0.002 rad/s, so that stop was lost.
    ///
    /// One physics step, not one 20 Hz frame: a motion ends exactly on a frame, and a difference
    /// across that whole last frame averages its deceleration (about `a * 0.025 s`, above the
    /// 0.1 rad/s threshold at the planner's accelerations). On the experts' seeds 0-99, frame
    /// differences changed the keyframe count of 2 to 86 demos in 100 on eight of the ten tasks;
    /// over one 1/240 s step, stops read at most 0.02 rad/s except where contacts shake the
    /// arm (up to 0.09). Recording them changes no control: trajectories stay bit-identical.
    pub fn joint_position_rates(&self) -> JointVector {
        let q = self.joint_positions();
        let dt = self.settings.dt;
        std::array::from_fn(|i| (q[i] - self.q_before_step[i]) / dt)
    }

    /// TCP pose from the measured joint positions (f64 forward kinematics of the URDF model).
    pub fn tcp_pose(&self) -> Isometry3<f64> {
        self.panda.fk_tcp(&self.joint_positions())
    }

    /// `panda_hand` pose as the physics engine has it.
    pub fn hand_pose(&self) -> Isometry3<f64> {
        let body = &self.physics.bodies[self.robot.hand_body];
        to_iso(body.position()) * self.robot.hand_in_body
    }

    pub fn object(&self, name: &str) -> SimResult<&SimObject> {
        self.objects
            .iter()
            .find(|o| o.spec.name == name)
            .ok_or_else(|| SimError::Scene(format!("no object named {name:?}")))
    }

    pub fn object_pose(&self, name: &str) -> SimResult<Isometry3<f64>> {
        let o = self.object(name)?;
        Ok(to_iso(self.physics.bodies[o.body].position()))
    }

    /// Poses of all movable bodies.
    pub fn dynamic_poses(&self) -> Vec<BodyPose> {
        self.objects
            .iter()
            .filter(|o| matches!(o.spec.kind, BodyKind::Dynamic { .. }))
            .map(|o| BodyPose {
                name: o.spec.name.clone(),
                pose: to_iso(self.physics.bodies[o.body].position()),
            })
            .collect()
    }

    /// Shapes, poses and labels of everything the cameras can see, right now.
    pub fn snapshot(&self) -> crate::camera::SceneSnapshot {
        let items = self
            .physics
            .colliders
            .iter()
            .map(|(_, c)| crate::camera::RenderItem {
                shape: c.shared_shape().clone(),
                pose: *c.position(),
                label: c.user_data as i32,
            })
            .collect();
        crate::camera::SceneSnapshot {
            items,
            hand: self.hand_pose(),
        }
    }

    /// World poses of the robot's bodies (link names), for visualization.
    pub fn link_poses(&self) -> Vec<BodyPose> {
        self.robot
            .bodies
            .iter()
            .map(|(name, h)| BodyPose {
                name: name.clone(),
                pose: to_iso(
                    &self
                        .welded_finger_pose(*h)
                        .unwrap_or(*self.physics.bodies[*h].position()),
                ),
            })
            .collect()
    }

    /// Label kind of every collider, for renderers and planners.
    pub fn label_kind(&self, label: i32) -> Option<LabelKind> {
        self.labels.infos.get(label as usize).map(|l| l.kind)
    }
}
