//! The gripper's two fingers: force-limited prismatic motors that travel to a commanded opening,
//! and welded to the hand while they rest.
//!
//! Each finger is a link and a DOF of the arm's multibody, and rapier rebuilds and factors the
//! multibody's mass matrix every step, at a cost that grows with links times DOFs squared: with
//! the fingers, ten links and nine DOFs, a step of the physics benchmark took 19.1-19.3 us, and
//! 13.6-13.9 us with them welded. A finger that has arrived at its command and stopped is
//! therefore welded: its colliders and mass move onto the hand body at its opening, and its body
//! leaves the multibody, disabled. A new command gives it back its body and joint before the
//! step that moves it. A finger held against something (closed on an object that was not
//! attached) never settles at its command and keeps its motor, so its squeeze is unchanged; what
//! a weld changes is only that a resting finger no longer yields to a contact that pushes it
//! harder than the motor's 20 N.

use rapier3d::prelude::*;

use super::Sim;

/// Finger joint travel (m per finger) of a fully open Panda gripper.
pub const FINGER_OPEN: f64 = 0.04;

/// A resting finger is within this distance of its command (m)...
const REST_POSITION: f64 = 1e-4;
/// ...and moves slower than this (m/s).
const REST_SPEED: f64 = 1e-3;

/// A finger while welded: its prismatic joint, to restore, its opening, its body's pose in the
/// hand body's frame, and its colliders with their poses in its own frame.
#[derive(Debug, Clone)]
struct WeldedFinger {
    joint: GenericJoint,
    opening: f64,
    in_hand: Pose,
    colliders: Vec<(ColliderHandle, Pose)>,
}

/// The welded fingers, and the hand body's own mass properties to restore.
#[derive(Debug, Clone)]
pub(super) struct Weld {
    fingers: [WeldedFinger; 2],
    hand_mass: MassProperties,
}

impl Weld {
    /// The finger body and pose in its frame of a collider moved onto the hand, if it is one.
    fn finger_collider(&self, c: ColliderHandle) -> Option<(usize, Pose)> {
        self.fingers.iter().enumerate().find_map(|(i, f)| {
            f.colliders
                .iter()
                .find(|(h, _)| *h == c)
                .map(|(_, local)| (i, *local))
        })
    }
}

fn additional_mass(body: &RigidBody) -> MassProperties {
    match body.mass_properties().additional_local_mprops.as_deref() {
        Some(RigidBodyAdditionalMassProps::MassProps(mp)) => *mp,
        _ => MassProperties::default(),
    }
}

impl Sim {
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

    /// True while the fingers are welded to the hand (see the module's notes).
    pub fn fingers_welded(&self) -> bool {
        self.finger_weld.is_some()
    }

    pub fn finger_positions(&self) -> [f64; 2] {
        match &self.finger_weld {
            Some(w) => w.fingers.each_ref().map(|f| f.opening),
            None => std::array::from_fn(|i| self.joint_coord(self.robot.fingers[i], 0).0),
        }
    }

    pub fn finger_velocities(&self) -> [f64; 2] {
        match &self.finger_weld {
            Some(_) => [0.0; 2],
            None => std::array::from_fn(|i| self.joint_coord(self.robot.fingers[i], 0).1),
        }
    }

    /// RLBench's rule: open while the first finger is more than 90% open.
    pub fn gripper_open(&self) -> bool {
        self.finger_positions()[0] / FINGER_OPEN > 0.9
    }

    /// Advances the finger command by one physics step, welding resting fingers and freeing
    /// them to move.
    pub(super) fn step_fingers(&mut self) {
        let max_step = self.settings.finger_speed * self.settings.dt;
        let delta = (self.finger_target - self.finger_cmd).clamp(-max_step, max_step);
        if delta != 0.0 {
            self.unweld_fingers();
        }
        self.finger_cmd += delta;
        if self.finger_weld.is_some() {
            return;
        }
        self.apply_finger_motor(delta / self.settings.dt);
        if self.settings.weld_resting_fingers && self.fingers_resting() {
            self.weld_fingers();
        }
    }

    fn fingers_resting(&self) -> bool {
        let (q, v) = (self.finger_positions(), self.finger_velocities());
        !self.fingers_moving()
            && q.iter()
                .all(|q| (q - self.finger_cmd).abs() < REST_POSITION)
            && v.iter().all(|v| v.abs() < REST_SPEED)
    }

    pub(super) fn apply_finger_motor(&mut self, velocity: f64) {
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

    /// Welds each finger to the hand: its colliders and mass move onto the hand body at its
    /// current opening, and its body leaves the multibody (disabled). A finger joint's handle is
    /// its body's, so the handles stay valid across welds.
    fn weld_fingers(&mut self) {
        let hand = self.robot.hand_body;
        let openings = self.finger_positions();
        let mut fingers = Vec::with_capacity(2);
        for (h, opening) in self.robot.fingers.into_iter().zip(openings) {
            let joint = self.physics.multibody_joints.get(h).and_then(|(mb, id)| {
                let link = mb.link(id)?;
                Some((link.joint().data, link.joint().body_to_parent()))
            });
            let body = self.physics.bodies.get(RigidBodyHandle(h.0));
            let (Some((joint, in_hand)), Some(body)) = (joint, body) else {
                return;
            };
            let colliders = body
                .colliders()
                .iter()
                .map(|&c| {
                    let local = self.physics.colliders[c].position_wrt_parent().copied();
                    (c, local.unwrap_or(Pose::IDENTITY))
                })
                .collect();
            fingers.push(WeldedFinger {
                joint,
                opening,
                in_hand,
                colliders,
            });
        }
        let Ok(fingers) = <[WeldedFinger; 2]>::try_from(fingers) else {
            return;
        };
        let hand_mass = additional_mass(&self.physics.bodies[hand]);
        let mut welded_mass = hand_mass;
        for (h, f) in self.robot.fingers.into_iter().zip(&fingers) {
            let body = RigidBodyHandle(h.0);
            welded_mass += additional_mass(&self.physics.bodies[body]).transform_by(&f.in_hand);
            self.physics.multibody_joints.remove(h, false);
            for &(c, local) in &f.colliders {
                let p = &mut self.physics;
                p.colliders.set_parent(c, Some(hand), &mut p.bodies);
                p.colliders[c].set_position_wrt_parent(f.in_hand * local);
            }
            self.physics.bodies[body].set_enabled(false);
        }
        self.physics.bodies[hand].set_additional_mass_properties(welded_mass, false);
        self.finger_weld = Some(Weld { fingers, hand_mass });
    }

    /// Gives the fingers back their bodies, colliders and prismatic joints, at rest at the
    /// openings they were welded at.
    pub(super) fn unweld_fingers(&mut self) {
        let Some(weld) = self.finger_weld.take() else {
            return;
        };
        let hand = self.robot.hand_body;
        self.physics.bodies[hand].set_additional_mass_properties(weld.hand_mass, false);
        let hand_pose = *self.physics.bodies[hand].position();
        let mut openings = Vec::with_capacity(2);
        for (h, f) in self.robot.fingers.into_iter().zip(weld.fingers) {
            let body = RigidBodyHandle(h.0);
            let p = &mut self.physics;
            p.bodies[body].set_enabled(true);
            p.bodies[body].set_position(hand_pose * f.in_hand, false);
            for (c, local) in f.colliders {
                p.colliders.set_parent(c, Some(body), &mut p.bodies);
                p.colliders[c].set_position_wrt_parent(local);
            }
            // Cannot fail: the finger is free and the hand is in the arm's multibody.
            let _ = p.multibody_joints.insert(hand, body, f.joint, false);
            openings.push((h, f.opening, 0));
        }
        // Cannot fail either: both fingers are links of the arm's multibody again.
        let _ = self.move_joints(&openings, false);
    }

    /// The robot body a collider belongs to and its pose in that body's frame, as the robot
    /// model has them: a welded finger's colliders are carried by the hand but belong to the
    /// finger.
    pub fn collider_frame(&self, c: ColliderHandle) -> Option<(RigidBodyHandle, Pose)> {
        if let Some((i, local)) = self.finger_weld.as_ref().and_then(|w| w.finger_collider(c)) {
            return Some((RigidBodyHandle(self.robot.fingers[i].0), local));
        }
        let col = self.physics.colliders.get(c)?;
        Some((
            col.parent()?,
            col.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY),
        ))
    }

    /// A welded finger body's pose in the world (its disabled body is not moved while welded).
    pub(super) fn welded_finger_pose(&self, body: RigidBodyHandle) -> Option<Pose> {
        let weld = self.finger_weld.as_ref()?;
        let i = self.robot.fingers.iter().position(|h| h.0 == body.0)?;
        Some(*self.physics.bodies[self.robot.hand_body].position() * weld.fingers[i].in_hand)
    }
}
