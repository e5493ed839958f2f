//! RLBench's "stable fake grasp": on a close, the first graspable object touching the attach
//! region between the fingers is fixed to the hand; an open releases it.

use nalgebra::Isometry3;
use rapier3d::parry::query::intersection_test;
use rapier3d::prelude::*;

use super::Sim;
use crate::convert::to_pose;

/// RLBench's attach sensor in the hand frame: 2 cm (x) by 10 cm (finger axis y), spanning
/// 6.4-10.9 cm past the flange along the approach axis.
const ATTACH_HALF: [f64; 3] = [0.01, 0.05, 0.0225];
const ATTACH_CENTER_Z: f64 = 0.0865;

#[derive(Debug, Clone)]
pub(super) struct Attachment {
    object: usize,
    joint: MultibodyJointHandle,
}

impl Sim {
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
}
