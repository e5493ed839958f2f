//! The segmentation label map: one integer per body part, stable across resets of a task.

use taxpose_core::{LabelInfo, LabelKind};

use crate::scene::Color;

/// Labels handed out in insertion order: robot links first, then the table, then task objects.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabelMap {
    pub infos: Vec<LabelInfo>,
    pub colors: Vec<Color>,
}

/// The Panda's colours: a light grey arm and a dark gripper, like the real robot.
const ARM_COLOR: Color = [0.85, 0.85, 0.88];
const GRIPPER_COLOR: Color = [0.2, 0.2, 0.22];

impl LabelMap {
    pub fn add(&mut self, name: &str, kind: LabelKind, graspable: bool, color: Color) -> i32 {
        if let Some(existing) = self.infos.iter().find(|l| l.name == name) {
            return existing.id;
        }
        let id = self.infos.len() as i32;
        self.infos.push(LabelInfo {
            id,
            name: name.to_owned(),
            kind,
            graspable,
        });
        self.colors.push(color);
        id
    }

    pub fn robot_link(&mut self, name: &str, gripper: bool) -> i32 {
        if gripper {
            self.add(name, LabelKind::Gripper, false, GRIPPER_COLOR)
        } else {
            self.add(name, LabelKind::RobotArm, false, ARM_COLOR)
        }
    }

    pub fn color(&self, label: i32) -> Color {
        self.colors
            .get(label as usize)
            .copied()
            .unwrap_or([0.5, 0.5, 0.5])
    }

    pub fn id(&self, name: &str) -> Option<i32> {
        self.infos.iter().find(|l| l.name == name).map(|l| l.id)
    }

    pub fn name(&self, label: i32) -> Option<&str> {
        self.infos.get(label as usize).map(|l| l.name.as_str())
    }
}
