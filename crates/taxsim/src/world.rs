//! The simulated world: rapier physics with the Panda multibody, the table and a task's objects,
//! joint-motor control, and RLBench's "stable fake grasp".

use nalgebra::{Isometry3, Vector3};
use planner::robot::{JointVector, Panda, DOF};
use rapier3d::parry::query::intersection_test;
use rapier3d::prelude::*;
use taxpose_core::{BodyPose, LabelKind};

use crate::convert::{to_iso, to_pose};
use crate::error::{SimError, SimResult};
use crate::labels::LabelMap;
use crate::physics::PhysicsSettings;
use crate::robot::{build_robot, RobotBodies};
use crate::scene::{BodyKind, ObjectSpec, Part, Primitive, SceneSpec, SpringJoint, ROBOT_BASE};

/// Finger joint travel (m per finger) of a fully open Panda gripper.
pub const FINGER_OPEN: f64 = 0.04;
/// RLBench's attach sensor in the hand frame: 2 cm (x) by 10 cm (finger axis y), spanning
/// 6.4-10.9 cm past the flange along the approach axis.
const ATTACH_HALF: [f64; 3] = [0.01, 0.05, 0.0225];
const ATTACH_CENTER_Z: f64 = 0.0865;

/// A task body in the world.
#[derive(Debug, Clone)]
pub struct SimObject {
    pub spec: ObjectSpec,
    pub body: RigidBodyHandle,
    pub colliders: Vec<ColliderHandle>,
    pub label: i32,
}

#[derive(Debug, Clone)]
struct Attachment {
    object: usize,
    joint: MultibodyJointHandle,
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
    /// Arm joint positions before the latest physics step, for [`Sim::joint_position_rates`].
    q_before_step: JointVector,
    /// Simulation time (s).
    pub time: f64,
}

fn part_shape(p: &Primitive) -> SharedShape {
    match *p {
        Primitive::Box { half_extents: h } => {
            SharedShape::cuboid(h.x as f32, h.y as f32, h.z as f32)
        }
        Primitive::Sphere { radius } => SharedShape::ball(radius as f32),
        Primitive::Cylinder {
            radius,
            half_height,
        } => SharedShape::cylinder(half_height as f32, radius as f32),
        Primitive::Capsule {
            radius,
            half_height,
        } => SharedShape::capsule_z(half_height as f32, radius as f32),
    }
}

/// Parts are z-aligned; parry's cylinder is y-aligned.
fn part_pose(p: &Part) -> Isometry3<f64> {
    match p.primitive {
        Primitive::Cylinder { .. } => {
            p.local * Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)
        }
        _ => p.local,
    }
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

    fn add_spring(&mut self, s: &SpringJoint) -> SimResult<()> {
        let parent = self.object(&s.parent)?.body;
        let child = self.object(&s.child)?.body;
        // The free axis of a generic prismatic joint is its frame's x: turn x onto z.
        let x_to_z = Isometry3::rotation(Vector3::y() * -std::f64::consts::FRAC_PI_2);
        let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
            .local_frame1(to_pose(&(s.rest_in_parent * x_to_z)))
            .local_frame2(to_pose(&x_to_z))
            .limits(JointAxis::LinX, [s.limits[0] as f32, s.limits[1] as f32])
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_position(JointAxis::LinX, 0.0, s.stiffness as f32, s.damping as f32)
            .motor_max_force(JointAxis::LinX, s.max_force as f32)
            .contacts_enabled(false);
        self.physics
            .impulse_joints
            .insert(parent, child, joint, true);
        Ok(())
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
            q_before_step: *q0,
            time: 0.0,
        };
        for spec in objects {
            sim.add_object(spec.clone())?;
        }
        sim.teleport_arm(q0, FINGER_OPEN)?;
        Ok(sim)
    }

    fn add_object(&mut self, spec: ObjectSpec) -> SimResult<()> {
        if self.labels.id(&spec.name).is_some() {
            return Err(SimError::Scene(format!(
                "duplicate body name {:?}",
                spec.name
            )));
        }
        if spec.parts.is_empty() {
            return Err(SimError::Scene(format!(
                "body {:?} has no parts",
                spec.name
            )));
        }
        let label = self
            .labels
            .add(&spec.name, spec.label_kind(), spec.graspable, spec.color);
        let builder = match spec.kind {
            BodyKind::Dynamic { .. } => RigidBodyBuilder::dynamic().can_sleep(false),
            BodyKind::Fixed | BodyKind::Visual => RigidBodyBuilder::fixed(),
        };
        let body = self.physics.insert_body(builder.pose(to_pose(&spec.pose)));
        let shapes: Vec<(SharedShape, Isometry3<f64>)> = spec
            .parts
            .iter()
            .map(|p| (part_shape(&p.primitive), part_pose(p)))
            .collect();
        let volume: f32 = shapes
            .iter()
            .map(|(s, _)| s.mass_properties(1.0).mass())
            .sum();
        let mut colliders = Vec::new();
        for (shape, local) in shapes {
            let part_volume = shape.mass_properties(1.0).mass();
            let mut c = ColliderBuilder::new(shape)
                .position(to_pose(&local))
                .friction(spec.friction as f32)
                .user_data(label as u128);
            c = match spec.kind {
                BodyKind::Dynamic { mass } => c.mass(mass as f32 * part_volume / volume.max(1e-12)),
                BodyKind::Fixed => c,
                BodyKind::Visual => c.sensor(true),
            };
            colliders.push(self.physics.colliders.insert_with_parent(
                c,
                body,
                &mut self.physics.bodies,
            ));
        }
        self.objects.push(SimObject {
            spec,
            body,
            colliders,
            label,
        });
        Ok(())
    }

    /// Puts the arm at `q` (and the fingers at `finger`) at rest, motors holding it there.
    pub fn teleport_arm(&mut self, q: &JointVector, finger: f64) -> SimResult<()> {
        let handles: Vec<(MultibodyJointHandle, f64, usize)> = self
            .robot
            .arm
            .iter()
            .zip(q)
            .map(|(h, &v)| (*h, v, 3))
            .chain(self.robot.fingers.iter().map(|h| (*h, finger, 0)))
            .collect();
        let (mb, _) = self
            .physics
            .multibody_joints
            .get_mut(self.robot.arm[0])
            .ok_or_else(|| SimError::Robot("robot multibody missing".into()))?;
        mb.forward_kinematics(&self.physics.bodies, true);
        let mut disp = vec![0.0f32; mb.ndofs()];
        for &(h, target, coord) in &handles {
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
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(&self.physics.bodies, false);
        mb.update_rigid_bodies(&mut self.physics.bodies, true);
        self.set_arm_targets(q, &[0.0; DOF]);
        self.finger_cmd = finger;
        self.finger_target = finger;
        self.apply_finger_motor(0.0);
        // At rest: the next position rate reads zero, not the jump of the teleport.
        self.q_before_step = self.joint_positions();
        Ok(())
    }

    /// Joint motor targets for the next physics step (position and feed-forward velocity).
    pub fn set_arm_targets(&mut self, q: &JointVector, qd: &JointVector) {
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

    fn apply_finger_motor(&mut self, velocity: f64) {
        let (k, d) = self.settings.finger_gains();
        let (k, d) = (k as f32, d as f32);
        for h in self.robot.fingers {
            if let Some((mb, id)) = self.physics.multibody_joints.get_mut(h) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint.data.set_motor(
                        JointAxis::LinX,
                        self.finger_cmd as f32,
                        velocity as f32,
                        k,
                        d,
                    );
                }
            }
        }
    }

    /// Where the fingers should go (m per finger, 0 closed .. 0.04 open); they travel there at
    /// `settings.finger_speed` over the next steps.
    pub fn command_fingers(&mut self, opening: f64) {
        self.finger_target = opening.clamp(0.0, FINGER_OPEN);
    }

    /// Stops the fingers where they are (used once an object is attached: the fingers would
    /// otherwise close through it, since robot-object contacts become self-contacts).
    pub fn freeze_fingers(&mut self) {
        let f = self.finger_positions();
        let now = (f[0] + f[1]) / 2.0;
        self.finger_cmd = now;
        self.finger_target = now;
        self.apply_finger_motor(0.0);
    }

    /// True while the finger command is still travelling.
    pub fn fingers_moving(&self) -> bool {
        (self.finger_cmd - self.finger_target).abs() > 1e-9
    }

    /// One physics step.
    pub fn step(&mut self) {
        let max_step = self.settings.finger_speed * self.settings.dt;
        let delta = (self.finger_target - self.finger_cmd).clamp(-max_step, max_step);
        self.finger_cmd += delta;
        self.apply_finger_motor(delta / self.settings.dt);
        self.q_before_step = self.joint_positions();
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

    pub fn finger_positions(&self) -> [f64; 2] {
        std::array::from_fn(|i| self.joint_coord(self.robot.fingers[i], 0).0)
    }

    pub fn finger_velocities(&self) -> [f64; 2] {
        std::array::from_fn(|i| self.joint_coord(self.robot.fingers[i], 0).1)
    }

    /// RLBench's rule: open while the first finger is more than 90% open.
    pub fn gripper_open(&self) -> bool {
        self.finger_positions()[0] / FINGER_OPEN > 0.9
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

    /// Name of the attached object, if any.
    pub fn held_object(&self) -> Option<&str> {
        self.attached
            .as_ref()
            .map(|a| self.objects[a.object].spec.name.as_str())
    }

    /// Graspable objects touching RLBench's attach region between the fingers.
    pub fn objects_between_fingers(&self) -> Vec<usize> {
        let region =
            to_pose(&(self.hand_pose() * Isometry3::translation(0.0, 0.0, ATTACH_CENTER_Z)));
        let sensor = Cuboid::new(rapier3d::math::Vector::new(
            ATTACH_HALF[0] as f32,
            ATTACH_HALF[1] as f32,
            ATTACH_HALF[2] as f32,
        ));
        self.objects
            .iter()
            .enumerate()
            .filter(|(_, o)| o.spec.graspable)
            .filter(|(_, o)| {
                o.colliders.iter().any(|&c| {
                    let col = &self.physics.colliders[c];
                    intersection_test(&region, &sensor, col.position(), col.shape())
                        .map(|r| r.intersecting)
                        .unwrap_or(false)
                })
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// Attaches the first graspable object between the fingers with a fixed multibody joint
    /// (exact, no drift) and freezes the fingers. Returns its name.
    pub fn grasp(&mut self) -> Option<String> {
        if self.attached.is_some() {
            return None;
        }
        let &object = self.objects_between_fingers().first()?;
        let hand_body_pose = *self.physics.bodies[self.robot.hand_body].position();
        let obj_pose = *self.physics.bodies[self.objects[object].body].position();
        let rel = hand_body_pose.inverse() * obj_pose;
        let joint = FixedJointBuilder::new()
            .local_frame1(rel)
            .local_frame2(Pose::IDENTITY)
            .contacts_enabled(false);
        let handle = self.physics.multibody_joints.insert(
            self.robot.hand_body,
            self.objects[object].body,
            joint,
            true,
        )?;
        self.attached = Some(Attachment {
            object,
            joint: handle,
        });
        self.freeze_fingers();
        Some(self.objects[object].spec.name.clone())
    }

    /// Releases the held object, if any. Returns its name.
    pub fn release(&mut self) -> Option<String> {
        let a = self.attached.take()?;
        self.physics.multibody_joints.remove(a.joint, true);
        Some(self.objects[a.object].spec.name.clone())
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
                pose: to_iso(self.physics.bodies[*h].position()),
            })
            .collect()
    }

    /// Label kind of every collider, for renderers and planners.
    pub fn label_kind(&self, label: i32) -> Option<LabelKind> {
        self.labels.infos.get(label as usize).map(|l| l.kind)
    }
}
