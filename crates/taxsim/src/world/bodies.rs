//! A scene's objects and springs as rapier bodies, colliders and joints.

use nalgebra::{Isometry3, Vector3};
use rapier3d::prelude::*;

use super::{Sim, SimObject};
use crate::convert::to_pose;
use crate::error::{SimError, SimResult};
use crate::scene::{BodyKind, ObjectSpec, Part, Primitive, SpringJoint};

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
    pub(super) fn add_spring(&mut self, s: &SpringJoint) -> SimResult<()> {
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
        // Sprung bodies stay awake: with push_button's plate allowed to sleep at rest, the
        // expert's press of seed 78 popped back before the success test read it.
        if let Some(b) = self.physics.bodies.get_mut(child) {
            *b.activation_mut() = RigidBodyActivation::cannot_sleep();
        }
        Ok(())
    }

    pub(super) fn add_object(&mut self, spec: ObjectSpec) -> SimResult<()> {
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
            BodyKind::Dynamic { .. } => {
                RigidBodyBuilder::dynamic().can_sleep(self.settings.objects_sleep)
            }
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
}
