//! Scene descriptions: what a task puts into the world, with names, labels, colours and flags.
//! The physics world, the cameras, the planner's collision world and the episode's label map are
//! all built from these, so they agree by construction.

use nalgebra::{Isometry3, Vector3};
use taxpose_core::LabelKind;

/// A collision/visual primitive in its body's frame. Cylinders and capsules run along local z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    Box { half_extents: Vector3<f64> },
    Sphere { radius: f64 },
    Cylinder { radius: f64, half_height: f64 },
    Capsule { radius: f64, half_height: f64 },
}

/// One primitive with its pose in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    pub primitive: Primitive,
    pub local: Isometry3<f64>,
}

impl Part {
    pub fn new(primitive: Primitive, local: Isometry3<f64>) -> Self {
        Self { primitive, local }
    }

    pub fn at_origin(primitive: Primitive) -> Self {
        Self::new(primitive, Isometry3::identity())
    }
}

pub fn cuboid(sx: f64, sy: f64, sz: f64) -> Primitive {
    Primitive::Box {
        half_extents: Vector3::new(sx / 2.0, sy / 2.0, sz / 2.0),
    }
}

/// How a body takes part in physics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BodyKind {
    /// Moves under gravity and contacts.
    Dynamic { mass: f64 },
    /// Never moves, collides.
    Fixed,
    /// Seen by the cameras, ignored by physics and the planner (targets, success markers).
    Visual,
}

/// An RGB colour in [0, 1].
pub type Color = [f32; 3];

/// RLBench's colour list (`rlbench.const.colors`), in order.
pub const COLORS: [(&str, Color); 20] = [
    ("red", [1.0, 0.0, 0.0]),
    ("maroon", [0.5, 0.0, 0.0]),
    ("lime", [0.0, 1.0, 0.0]),
    ("green", [0.0, 0.5, 0.0]),
    ("blue", [0.0, 0.0, 1.0]),
    ("navy", [0.0, 0.0, 0.5]),
    ("yellow", [1.0, 1.0, 0.0]),
    ("cyan", [0.0, 1.0, 1.0]),
    ("magenta", [1.0, 0.0, 1.0]),
    ("silver", [0.75, 0.75, 0.75]),
    ("gray", [0.5, 0.5, 0.5]),
    ("orange", [1.0, 0.5, 0.0]),
    ("olive", [0.5, 0.5, 0.0]),
    ("purple", [0.5, 0.0, 0.5]),
    ("teal", [0.0, 0.5, 0.5]),
    ("azure", [0.0, 0.5, 1.0]),
    ("violet", [0.5, 0.0, 1.0]),
    ("rose", [1.0, 0.0, 0.5]),
    ("black", [0.0, 0.0, 0.0]),
    ("white", [1.0, 1.0, 1.0]),
];

/// A named body of the task scene.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    pub name: String,
    pub kind: BodyKind,
    pub parts: Vec<Part>,
    pub pose: Isometry3<f64>,
    pub color: Color,
    pub graspable: bool,
    /// Table and similar: dropped from action/anchor clouds.
    pub background: bool,
    pub friction: f64,
}

impl ObjectSpec {
    pub fn new(
        name: &str,
        kind: BodyKind,
        parts: Vec<Part>,
        pose: Isometry3<f64>,
        color: Color,
    ) -> Self {
        Self {
            name: name.to_owned(),
            kind,
            parts,
            pose,
            color,
            graspable: false,
            background: false,
            friction: 0.8,
        }
    }

    pub fn graspable(mut self) -> Self {
        self.graspable = true;
        self
    }

    pub fn background(mut self) -> Self {
        self.background = true;
        self
    }

    pub fn label_kind(&self) -> LabelKind {
        if self.background {
            LabelKind::Background
        } else {
            LabelKind::Object
        }
    }
}

/// Height of the table top (RLBench's task root height).
pub const TABLE_TOP_Z: f64 = 0.752;
/// Centre of the RLBench workspace on the table.
pub const WORKSPACE_CENTER: [f64; 3] = [0.25, 0.0, TABLE_TOP_Z];
/// Where the Panda base (`panda_link0`) stands.
pub const ROBOT_BASE: [f64; 3] = [-0.268, 0.0, TABLE_TOP_Z];

/// The table every task shares: 1.2 m (x) by 1.6 m (y), 4 cm thick, top at [`TABLE_TOP_Z`].
pub fn table() -> ObjectSpec {
    ObjectSpec::new(
        "table",
        BodyKind::Fixed,
        vec![Part::at_origin(cuboid(1.2, 1.6, 0.04))],
        Isometry3::translation(0.2, 0.0, TABLE_TOP_Z - 0.02),
        [0.55, 0.42, 0.3],
    )
    .background()
}

/// A spring-loaded prismatic joint between two bodies (e.g. a push button's plate on its base).
#[derive(Debug, Clone, PartialEq)]
pub struct SpringJoint {
    pub parent: String,
    pub child: String,
    /// The child's rest pose in the parent's frame; the joint slides along this frame's z.
    pub rest_in_parent: Isometry3<f64>,
    /// Travel limits along z (m).
    pub limits: [f64; 2],
    /// Spring stiffness (N/m) and damping (N s/m) towards the rest position.
    pub stiffness: f64,
    pub damping: f64,
    /// Largest spring force (N).
    pub max_force: f64,
}

/// Everything a task puts on the table for one episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneSpec {
    pub objects: Vec<ObjectSpec>,
    pub springs: Vec<SpringJoint>,
}
