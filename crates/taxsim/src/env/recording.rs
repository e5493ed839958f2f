//! The recording stage: one frame of state per control period, the episode with renderings at
//! the frames that need them, and the scene's shapes for Foxglove's scene view.

use std::collections::HashMap;

use nalgebra::{Isometry3, Vector3};
use rapier3d::prelude::RigidBodyHandle;
use taxpose_core::episode::{Geometry, SceneShape};
use taxpose_core::{Episode, Event, Frame, KeyframeParams};

use super::{Env, VERSION};
use crate::convert::to_iso;
use crate::error::SimResult;
use crate::scene::BodyKind;
use crate::world::Sim;

impl Env {
    pub(super) fn record_frame(&mut self) -> SimResult<()> {
        let sim = self.sim()?;
        let frame = Frame {
            time: sim.time,
            joint_positions: sim.joint_positions(),
            // Not the multibody's velocity state: see `Sim::joint_position_rates`.
            joint_velocities: sim.joint_position_rates(),
            finger_positions: sim.finger_positions(),
            gripper_open: sim.gripper_open(),
            gripper_pose: sim.tcp_pose(),
            object_poses: sim.dynamic_poses(),
            link_poses: sim.link_poses(),
            observation: None,
        };
        let snap = sim.snapshot();
        self.frames.push(frame);
        self.snapshots.push(snap);
        Ok(())
    }

    /// The episode so far, with observations rendered at frame 0, at every keyframe, at the
    /// last frame and at `extra` frames.
    pub fn episode(&self, with_images: bool, extra: &[usize]) -> SimResult<Episode> {
        let sim = self.sim()?;
        let mut ep = Episode {
            task: self.task.name().to_owned(),
            seed: self.seed,
            variation: 0,
            success: self.success,
            labels: sim.labels.infos.clone(),
            phases: self.task.phases(),
            frames: self.frames.clone(),
            actions: self.actions.clone(),
            events: self.events.clone(),
            scene: scene_shapes(sim),
            cameras: self.camera_configs(),
            sim_version: VERSION.to_owned(),
        };
        let keyframes = ep.keyframes(&KeyframeParams::default())?;
        ep.events
            .extend(keyframes.iter().map(|&frame| Event::Keyframe { frame }));
        ep.events.sort_by_key(|e| e.frame());
        let mut wanted = keyframes;
        wanted.push(0);
        wanted.push(self.frames.len() - 1);
        wanted.extend(extra.iter().copied().filter(|&i| i < self.frames.len()));
        wanted.sort_unstable();
        wanted.dedup();
        for i in wanted {
            ep.frames[i].observation = Some(self.render_frame(i, with_images)?);
        }
        Ok(ep)
    }
}

/// Primitive shapes of every collider, in the frame of the body that carries it, for
/// Foxglove's scene view.
pub fn scene_shapes(sim: &Sim) -> Vec<SceneShape> {
    let mut body_names: HashMap<RigidBodyHandle, (String, bool)> = sim
        .robot
        .bodies
        .iter()
        .map(|(n, h)| (*h, (n.clone(), true)))
        .collect();
    for o in &sim.objects {
        let fixed = !matches!(o.spec.kind, BodyKind::Dynamic { .. });
        body_names.insert(o.body, (o.spec.name.clone(), fixed));
    }
    let mut out = Vec::new();
    for (i, (handle, c)) in sim.physics.colliders.iter().enumerate() {
        let Some((parent, local)) = sim.collider_frame(handle) else {
            continue;
        };
        let Some((body_name, fixed)) = body_names.get(&parent) else {
            continue;
        };
        let local = to_iso(&local);
        let robot = sim.robot.bodies.iter().any(|(_, h)| *h == parent);
        let (frame, pose) = if *fixed && !robot {
            ("world".to_owned(), to_iso(c.position()))
        } else {
            (body_name.clone(), local)
        };
        let z_from_y = Isometry3::rotation(Vector3::x() * -std::f64::consts::FRAC_PI_2);
        let (geometry, pose) = if let Some(b) = c.shape().as_cuboid() {
            let h = b.half_extents;
            (
                Geometry::Box {
                    size: [2.0 * h.x as f64, 2.0 * h.y as f64, 2.0 * h.z as f64],
                },
                pose,
            )
        } else if let Some(b) = c.shape().as_ball() {
            (
                Geometry::Sphere {
                    radius: b.radius as f64,
                },
                pose,
            )
        } else if let Some(cy) = c.shape().as_cylinder() {
            (
                Geometry::Cylinder {
                    radius: cy.radius as f64,
                    length: 2.0 * cy.half_height as f64,
                },
                pose * z_from_y,
            )
        } else if let Some(cap) = c.shape().as_capsule() {
            // Drawn as a cylinder over the capsule's full length.
            let seg = cap.segment;
            let len = (seg.b - seg.a).length() as f64 + 2.0 * cap.radius as f64;
            (
                Geometry::Cylinder {
                    radius: cap.radius as f64,
                    length: len,
                },
                pose,
            )
        } else {
            continue;
        };
        let label = c.user_data as i32;
        let rgb = sim.labels.color(label);
        out.push(SceneShape {
            name: format!("{}/{i}", body_name),
            frame,
            pose,
            geometry,
            color: [rgb[0], rgb[1], rgb[2], 1.0],
        });
    }
    out
}
