//! URDF loading: `urdf-rs` structures converted into our own [`RobotModel`], which
//! carries everything the planner and the simulator's multibody builder need.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::PlannerError;

/// The Panda URDF shipped with the crate, embedded so nothing is read at run time.
pub const PANDA_URDF: &str = include_str!("../assets/panda.urdf");

/// Joint type; continuous joints are mapped to revolute with infinite limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about `axis`.
    Revolute,
    /// Translation along `axis`.
    Prismatic,
    /// Rigid connection.
    Fixed,
}

/// Position/velocity/effort limits of a joint (radians or metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Maximum speed (rad/s or m/s).
    pub velocity: f64,
    /// Maximum torque/force (N·m or N).
    pub effort: f64,
}

/// `q = multiplier * q_master + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// Name of the master joint.
    pub joint: String,
    /// Gain on the master joint position.
    pub multiplier: f64,
    /// Offset added after scaling.
    pub offset: f64,
}

/// One joint of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct JointModel {
    /// Joint name, e.g. `panda_joint1`.
    pub name: String,
    /// Revolute, prismatic or fixed.
    pub kind: JointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits (None for fixed joints).
    pub limits: Option<JointLimits>,
    /// Mimic relation, if any.
    pub mimic: Option<Mimic>,
}

/// Collision primitive in link coordinates. Cylinders and capsules are along local z,
/// as in URDF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// Axis-aligned box with half extents.
    Box {
        /// Half extents along x, y, z.
        half_extents: Vector3<f64>,
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Full length along z.
        length: f64,
    },
    /// Capsule along z; `length` is the distance between the cap centres.
    Capsule {
        /// Radius.
        radius: f64,
        /// Length of the cylindrical part.
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
}

/// A collision primitive with its pose in the link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionPrimitive {
    /// Pose of the primitive in the link frame.
    pub origin: Isometry3<f64>,
    /// The primitive.
    pub geometry: Geometry,
}

/// Mass properties of a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass in kg (0 when the URDF has no `<inertial>`).
    pub mass: f64,
    /// Centre-of-mass frame in the link frame; the inertia tensor is expressed in it.
    pub origin: Isometry3<f64>,
    /// Inertia tensor about the centre of mass (kg·m²).
    pub inertia: Matrix3<f64>,
}

/// One link of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkModel {
    /// Link name, e.g. `panda_link3`.
    pub name: String,
    /// Mass properties.
    pub inertial: Inertial,
    /// Collision primitives (meshes are rejected at load time).
    pub collisions: Vec<CollisionPrimitive>,
}

/// A robot as a tree of links and joints, plus the pose of its root link in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// Robot name from the URDF.
    pub name: String,
    /// Links in URDF order.
    pub links: Vec<LinkModel>,
    /// Joints in URDF order.
    pub joints: Vec<JointModel>,
    /// Pose of the root link in the world (identity by default).
    pub base_pose: Isometry3<f64>,
}

/// URDF fixed-axis roll/pitch/yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
pub(crate) fn pose_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), r)
}

fn finite3(v: [f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn convert_pose(p: &urdf_rs::Pose, what: &str) -> Result<Isometry3<f64>, PlannerError> {
    if !finite3(p.xyz.0) || !finite3(p.rpy.0) {
        return Err(PlannerError::InvalidModel(format!(
            "non-finite origin in {what}"
        )));
    }
    Ok(pose_from_xyz_rpy(p.xyz.0, p.rpy.0))
}

fn convert_geometry(g: &urdf_rs::Geometry, link: &str) -> Result<Geometry, PlannerError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let geom = match g {
        urdf_rs::Geometry::Box { size } => {
            if !size.0.iter().all(|&s| positive(s)) {
                return Err(PlannerError::InvalidModel(format!(
                    "bad box size in {link}"
                )));
            }
            Geometry::Box {
                half_extents: Vector3::new(size.0[0], size.0[1], size.0[2]) * 0.5,
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            if !positive(*radius) || !positive(*length) {
                return Err(PlannerError::InvalidModel(format!(
                    "bad cylinder in {link}"
                )));
            }
            Geometry::Cylinder {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            if !(positive(*radius) && length.is_finite() && *length >= 0.0) {
                return Err(PlannerError::InvalidModel(format!("bad capsule in {link}")));
            }
            Geometry::Capsule {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Sphere { radius } => {
            if !positive(*radius) {
                return Err(PlannerError::InvalidModel(format!("bad sphere in {link}")));
            }
            Geometry::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Mesh { filename, .. } => {
            return Err(PlannerError::InvalidModel(format!(
                "mesh collision geometry ({filename}) in {link} is not supported; use primitives"
            )))
        }
    };
    Ok(geom)
}

impl RobotModel {
    /// The embedded Franka Emika Panda model.
    pub fn panda() -> Self {
        // The embedded asset is covered by tests, so failing here is a build defect.
        Self::from_urdf_str(PANDA_URDF).expect("embedded panda.urdf is valid")
    }

    /// Parses a URDF document.
    pub fn from_urdf_str(text: &str) -> Result<Self, PlannerError> {
        let robot =
            urdf_rs::read_from_string(text).map_err(|e| PlannerError::UrdfParse(e.to_string()))?;
        Self::from_urdf_robot(&robot)
    }

    /// Reads and parses a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self, PlannerError> {
        let text = std::fs::read_to_string(path.as_ref())
            .map_err(|e| PlannerError::Io(format!("{}: {e}", path.as_ref().display())))?;
        Self::from_urdf_str(&text)
    }

    /// Converts an already parsed `urdf_rs::Robot`.
    pub fn from_urdf_robot(robot: &urdf_rs::Robot) -> Result<Self, PlannerError> {
        let mut links = Vec::with_capacity(robot.links.len());
        for l in &robot.links {
            let i = &l.inertial;
            let inertia = Matrix3::new(
                i.inertia.ixx,
                i.inertia.ixy,
                i.inertia.ixz,
                i.inertia.ixy,
                i.inertia.iyy,
                i.inertia.iyz,
                i.inertia.ixz,
                i.inertia.iyz,
                i.inertia.izz,
            );
            if !i.mass.value.is_finite()
                || i.mass.value < 0.0
                || !inertia.iter().all(|x| x.is_finite())
            {
                return Err(PlannerError::InvalidModel(format!(
                    "bad inertial in {}",
                    l.name
                )));
            }
            let mut collisions = Vec::with_capacity(l.collision.len());
            for c in &l.collision {
                collisions.push(CollisionPrimitive {
                    origin: convert_pose(&c.origin, &l.name)?,
                    geometry: convert_geometry(&c.geometry, &l.name)?,
                });
            }
            links.push(LinkModel {
                name: l.name.clone(),
                inertial: Inertial {
                    mass: i.mass.value,
                    origin: convert_pose(&i.origin, &l.name)?,
                    inertia,
                },
                collisions,
            });
        }
        let mut joints = Vec::with_capacity(robot.joints.len());
        for j in &robot.joints {
            let kind = match j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    JointKind::Revolute
                }
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                ref other => {
                    return Err(PlannerError::InvalidModel(format!(
                        "joint {} has unsupported type {other:?}",
                        j.name
                    )))
                }
            };
            let a = Vector3::new(j.axis.xyz.0[0], j.axis.xyz.0[1], j.axis.xyz.0[2]);
            let axis = if kind == JointKind::Fixed {
                Unit::new_normalize(if a.norm() > 0.0 { a } else { Vector3::x() })
            } else {
                Unit::try_new(a, 1e-9).ok_or_else(|| {
                    PlannerError::InvalidModel(format!("joint {} has a zero axis", j.name))
                })?
            };
            let limits = match (kind, &j.joint_type) {
                (JointKind::Fixed, _) => None,
                (_, urdf_rs::JointType::Continuous) => Some(JointLimits {
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    velocity: j.limit.velocity,
                    effort: j.limit.effort,
                }),
                _ => Some(JointLimits {
                    lower: j.limit.lower,
                    upper: j.limit.upper,
                    velocity: j.limit.velocity,
                    effort: j.limit.effort,
                }),
            };
            if let Some(l) = &limits {
                if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
                    return Err(PlannerError::InvalidModel(format!(
                        "bad limits on {}",
                        j.name
                    )));
                }
            }
            joints.push(JointModel {
                name: j.name.clone(),
                kind,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: convert_pose(&j.origin, &j.name)?,
                axis,
                limits,
                mimic: j.mimic.as_ref().map(|m| Mimic {
                    joint: m.joint.clone(),
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                }),
            });
        }
        for j in &joints {
            for end in [&j.parent, &j.child] {
                if !links.iter().any(|l| &l.name == end) {
                    return Err(PlannerError::InvalidModel(format!(
                        "joint {} references missing link {end}",
                        j.name
                    )));
                }
            }
        }
        Ok(Self {
            name: robot.name.clone(),
            links,
            joints,
            base_pose: Isometry3::identity(),
        })
    }

    /// Looks up a link by name.
    pub fn link(&self, name: &str) -> Option<&LinkModel> {
        self.links.iter().find(|l| l.name == name)
    }

    /// Looks up a joint by name.
    pub fn joint(&self, name: &str) -> Option<&JointModel> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// The joint whose child is `link`, if any (None for the root).
    pub fn parent_joint(&self, link: &str) -> Option<&JointModel> {
        self.joints.iter().find(|j| j.child == link)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panda_parses_with_expected_names() {
        let m = RobotModel::panda();
        for i in 0..=8 {
            assert!(m.link(&format!("panda_link{i}")).is_some());
        }
        for n in [
            "panda_hand",
            "panda_leftfinger",
            "panda_rightfinger",
            "panda_hand_tcp",
        ] {
            assert!(m.link(n).is_some(), "{n}");
        }
        for i in 1..=7 {
            let j = m.joint(&format!("panda_joint{i}")).expect("joint");
            assert_eq!(j.kind, JointKind::Revolute);
        }
        let f2 = m.joint("panda_finger_joint2").expect("finger");
        assert_eq!(
            f2.mimic.as_ref().map(|x| x.joint.as_str()),
            Some("panda_finger_joint1")
        );
        let l4 = m
            .joint("panda_joint4")
            .and_then(|j| j.limits)
            .expect("limits");
        assert!((l4.upper + 0.0698).abs() < 1e-12);
    }

    #[test]
    fn rpy_is_fixed_axis_zyx() {
        let p = pose_from_xyz_rpy([0.0; 3], [0.3, -0.2, 0.7]);
        let expect = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -0.2)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        assert!(p.rotation.angle_to(&expect) < 1e-12);
    }

    #[test]
    fn bad_urdf_is_an_error() {
        assert!(RobotModel::from_urdf_str("<robot").is_err());
        let mesh = r#"<robot name="r"><link name="a"><collision><geometry><mesh filename="x.stl"/></geometry></collision></link></robot>"#;
        assert!(matches!(
            RobotModel::from_urdf_str(mesh),
            Err(PlannerError::InvalidModel(_))
        ));
    }
}
