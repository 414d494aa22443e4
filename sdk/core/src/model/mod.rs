//! The robot model: links, joints, rigid bodies and frames, built from URDF.
//!
//! # Canonical order
//! Links, joints and bodies are numbered **depth-first from the root link, visiting the child
//! joints of a link in the order they appear in the URDF file**. The degrees of freedom (DoF) are
//! the moving joints (revolute, continuous, prismatic) in that order, **except mimic joints**,
//! which follow the joint they mimic and take no DoF. This is the order of `q`, `v`, `a` and `τ`
//! everywhere in signbot; look joints up by name ([`RobotModel::joint_id`],
//! [`RobotModel::dof_id`]) at the edges.
//!
//! # Configuration and velocity
//! - Fixed base: `q` and `v` hold one scalar per DoF (angle \[rad\] or displacement \[m\];
//!   a continuous joint's `q` is its angle).
//! - Floating base: `q = [x, y, z, qx, qy, qz, qw, joints…]`: the root link's position in the world
//!   and its orientation as a unit quaternion in **xyzw** order (`nq = 7 + dof`);
//!   `v = [vx, vy, vz, ωx, ωy, ωz, joints…]`: the root link's linear velocity (of its origin) and
//!   angular velocity **expressed in the root link frame** (`nv = 6 + dof`). These are pinocchio's
//!   free-flyer conventions, so values compare one to one.
//!
//! # Bodies and frames
//! Links joined by fixed joints are merged into one rigid [`Body`] (their inertias combined), as
//! every rigid-body library does; every link survives as a frame ([`Link::body`],
//! [`Link::placement`]), so sensor and keypoint frames keep their names.
//!
//! # Strict and lenient loading
//! [`RobotModel::from_urdf_str`] and [`RobotModel::from_urdf_file`] are strict: they refuse
//! what no physical body has (a massless moving link, an inertia breaking the triangle
//! inequality, …). [`RobotModel::from_urdf_str_with`] and [`RobotModel::from_urdf_file_with`]
//! take [`LoadOptions`]; lenient (their default) loads what pinocchio loads and returns a
//! [`Repair`] for everything it did to get there.
//!
//! # Example
//! ```
//! use signbot_core::model::{BaseJoint, RobotModel};
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
//!     <inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
//!   <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/>
//!     <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
//! </robot>"#;
//! let model = RobotModel::from_urdf_str(urdf, BaseJoint::Fixed)?;
//! assert_eq!(model.nq(), 1);
//! assert_eq!(model.dof_id("hinge"), Some(0));
//! # Ok::<(), signbot_core::model::ModelError>(())
//! ```

mod data;
mod error;
pub mod mesh_path;
mod repair;
mod urdf;
mod xml_scan;

pub use data::ModelData;
pub use error::{ModelError, StateError};
pub use repair::{LoadOptions, Repair};

use std::collections::HashMap;

use nalgebra::{DVector, Matrix3, Vector3};

use crate::spatial::{Inertia, Se3};

/// Standard gravity \[m/s²\], pointing along −z.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// How the root link is attached to the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BaseJoint {
    /// The root link is the world frame.
    Fixed,
    /// The root link moves freely: 7 configuration and 6 velocity coordinates.
    #[default]
    Floating,
}

/// The type of a URDF joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis within position limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// No motion; the child link merges into the parent body.
    Fixed,
    /// Six-DoF free motion; accepted only between the root link and the base.
    Floating,
}

impl JointKind {
    /// Whether the joint has one degree of freedom of its own (revolute, continuous, prismatic).
    pub fn is_one_dof(self) -> bool {
        matches!(self, Self::Revolute | Self::Continuous | Self::Prismatic)
    }
}

/// Position, velocity and effort limits of a joint (`±∞` where the URDF gives none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit \[rad or m\].
    pub lower: f64,
    /// Upper position limit \[rad or m\].
    pub upper: f64,
    /// Velocity limit \[rad/s or m/s\].
    pub velocity: f64,
    /// Effort limit \[N·m or N\].
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub fn unlimited() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }
}

/// Viscous damping and Coulomb friction of a joint, as the URDF `<dynamics>` gives them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointDynamics {
    /// Viscous damping \[N·m·s/rad or N·s/m\].
    pub damping: f64,
    /// Coulomb friction \[N·m or N\].
    pub friction: f64,
}

/// A mimic coupling: `q_this = multiplier · q_source + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mimic {
    /// The joint mimicked (resolved through mimic chains to an independent joint).
    pub source: usize,
    /// Multiplier.
    pub multiplier: f64,
    /// Offset \[rad or m\].
    pub offset: f64,
}

/// A URDF joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name as in the URDF.
    pub name: String,
    /// Type.
    pub kind: JointKind,
    /// Parent link index.
    pub parent_link: usize,
    /// Child link index.
    pub child_link: usize,
    /// Pose of the joint (= child link) frame in the parent link frame at zero position.
    pub origin: Se3,
    /// Unit axis in the joint frame (zero for fixed and floating joints).
    pub axis: Vector3<f64>,
    /// Limits (unlimited position for continuous joints).
    pub limits: JointLimits,
    /// Damping and friction.
    pub dynamics: JointDynamics,
    /// The mimic coupling, for a mimic joint.
    pub mimic: Option<Mimic>,
    /// The DoF index for an independent moving joint.
    pub dof: Option<usize>,
    /// The body this joint moves (1-DoF joints only).
    pub body: Option<usize>,
}

/// The mass properties of a link, as URDF `<inertial>` gives them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass \[kg\].
    pub mass: f64,
    /// Pose of the inertial frame (origin at the centre of mass) in the link frame.
    pub origin: Se3,
    /// Inertia tensor about the centre of mass in the inertial frame's axes \[kg·m²\].
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    /// The spatial inertia in the link frame.
    pub fn in_link_frame(&self) -> Inertia {
        let r = &self.origin.rotation;
        Inertia::new(
            self.mass,
            self.origin.translation,
            r * self.inertia * r.transpose(),
        )
    }
}

/// A geometric primitive or mesh.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Box with full side lengths \[m\].
    Box {
        /// Side lengths along x, y, z.
        size: Vector3<f64>,
    },
    /// Cylinder along the local z axis.
    Cylinder {
        /// Radius \[m\].
        radius: f64,
        /// Length \[m\].
        length: f64,
    },
    /// Capsule along the local z axis (a common URDF extension); `length` excludes the caps.
    Capsule {
        /// Radius \[m\].
        radius: f64,
        /// Length of the cylindrical part \[m\].
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius \[m\].
        radius: f64,
    },
    /// A mesh file, by path as written in the URDF (`package://`, `file://` or relative).
    Mesh {
        /// The file name as written.
        filename: String,
        /// Scale along x, y, z.
        scale: Vector3<f64>,
    },
}

/// A collision or visual shape of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Optional name.
    pub name: Option<String>,
    /// Pose of the shape in the link frame.
    pub origin: Se3,
    /// The geometry.
    pub geometry: Geometry,
}

/// A URDF link; also a named frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name as in the URDF.
    pub name: String,
    /// Mass properties (mass 0 when the URDF has no `<inertial>`).
    pub inertial: Inertial,
    /// Visual shapes.
    pub visuals: Vec<Shape>,
    /// Collision shapes.
    pub collisions: Vec<Shape>,
    /// The joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// The rigid body this link belongs to.
    pub body: usize,
    /// Pose of the link frame in the body frame (identity for a body's own link).
    pub placement: Se3,
}

/// How a body moves relative to its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BodyMotion {
    /// The root body: fixed to the world or floating.
    Root(BaseJoint),
    /// Rotation about a unit axis of the body frame.
    Revolute(Vector3<f64>),
    /// Translation along a unit axis of the body frame.
    Prismatic(Vector3<f64>),
}

/// A rigid body of the kinematic tree: a moving link with every link fixed to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The body's own link.
    pub link: usize,
    /// Parent body (`None` for the root).
    pub parent: Option<usize>,
    /// The joint that moves it (`None` for the root).
    pub joint: Option<usize>,
    /// Pose of the joint frame in the parent body frame at zero position.
    pub placement: Se3,
    /// How the body moves.
    pub motion: BodyMotion,
    /// Combined inertia of all its links, in the body frame.
    pub inertia: Inertia,
    /// The DoF driving this body (its own, or the mimicked one); unused for the root.
    pub dof: usize,
    /// `q_body = multiplier · q[dof] + offset` (1 and 0 unless mimic).
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
}

/// A robot model: the URDF tree, its rigid bodies and its degrees of freedom.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    base: BaseJoint,
    links: Vec<Link>,
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    dof_joints: Vec<usize>,
    gravity: Vector3<f64>,
    has_mimic: bool,
    link_names: HashMap<String, usize>,
    joint_names: HashMap<String, usize>,
}

impl RobotModel {
    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// How the root link is attached.
    pub fn base(&self) -> BaseJoint {
        self.base
    }

    /// Whether the base floats.
    pub fn is_floating(&self) -> bool {
        self.base == BaseJoint::Floating
    }

    /// Number of independent joint DoF (without the base).
    pub fn dof(&self) -> usize {
        self.dof_joints.len()
    }

    /// Length of the configuration vector `q`.
    pub fn nq(&self) -> usize {
        self.q_offset() + self.dof()
    }

    /// Length of the velocity vector `v` (and of `a`, `τ`).
    pub fn nv(&self) -> usize {
        self.v_offset() + self.dof()
    }

    /// Index of the first joint coordinate in `q` (7 for a floating base, else 0).
    pub fn q_offset(&self) -> usize {
        if self.is_floating() {
            7
        } else {
            0
        }
    }

    /// Index of the first joint coordinate in `v` (6 for a floating base, else 0).
    pub fn v_offset(&self) -> usize {
        if self.is_floating() {
            6
        } else {
            0
        }
    }

    /// Gravity acceleration in the world frame \[m/s²\] (default `(0, 0, −9.81)`).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Sets the gravity acceleration in the world frame.
    pub fn set_gravity(&mut self, gravity: Vector3<f64>) {
        self.gravity = gravity;
    }

    /// All links, in canonical order (index = link id = frame id).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints (fixed ones too), in canonical order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The rigid bodies; body 0 is the root, parents come before children.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// Replaces a body's combined inertia (in the body frame): what a simulation's
    /// [`MassPolicy`](crate::sim::MassPolicy) fixes. The body's own link takes the difference,
    /// so that its links' inertials still sum to the body's: backends that build their bodies
    /// from the links (cut at other places, scaled per link by domain randomization) see the
    /// fixed inertia too. The other links keep their URDF inertials.
    ///
    /// # Panics
    /// If `body` is out of range.
    pub fn set_body_inertia(&mut self, body: usize, inertia: Inertia) {
        let own = self.bodies[body].link;
        // Spatial inertias about the body origin add linearly in (mass, first moment, rotational
        // inertia about the origin): the own link's share is the new total less the others'.
        let about_origin = |i: &Inertia| {
            let s = crate::spatial::skew(&i.com);
            (i.mass, i.com * i.mass, i.rotational - s * s * i.mass)
        };
        let (mut mass, mut moment, mut rotational) = about_origin(&inertia);
        for (l, link) in self.links.iter().enumerate() {
            if link.body == body && l != own {
                let part = link.placement.act_inertia(&link.inertial.in_link_frame());
                let (m, h, r) = about_origin(&part);
                mass -= m;
                moment -= h;
                rotational -= r;
            }
        }
        let com = if mass > 0.0 {
            moment / mass
        } else {
            Vector3::zeros()
        };
        let s = crate::spatial::skew(&com);
        self.links[own].inertial = Inertial {
            mass: mass.max(0.0),
            origin: Se3::from_translation(com),
            inertia: rotational + s * s * mass.max(0.0),
        };
        self.bodies[body].inertia = inertia;
    }

    /// The joint index of each DoF, in DoF order.
    pub fn dof_joints(&self) -> &[usize] {
        &self.dof_joints
    }

    /// The names of the DoF joints, in DoF order.
    pub fn dof_names(&self) -> impl Iterator<Item = &str> + '_ {
        self.dof_joints
            .iter()
            .map(move |&j| self.joints[j].name.as_str())
    }

    /// Whether any joint mimics another.
    pub fn has_mimic(&self) -> bool {
        self.has_mimic
    }

    /// Link (= frame) index by name.
    pub fn link_id(&self, name: &str) -> Option<usize> {
        self.link_names.get(name).copied()
    }

    /// Joint index by name.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joint_names.get(name).copied()
    }

    /// DoF index (0-based among joint DoF, without the base) of an independent joint by name.
    pub fn dof_id(&self, name: &str) -> Option<usize> {
        self.joint_id(name).and_then(|j| self.joints[j].dof)
    }

    /// Total mass of the moving bodies \[kg\]. For a fixed base the root body is part of the
    /// world and is not counted (as in pinocchio).
    pub fn total_mass(&self) -> f64 {
        self.moving_bodies()
            .map(|b| self.bodies[b].inertia.mass)
            .sum()
    }

    /// Indices of the bodies that move (all bodies for a floating base, all but the root for a
    /// fixed one).
    pub(crate) fn moving_bodies(&self) -> std::ops::Range<usize> {
        let first = usize::from(!self.is_floating());
        first..self.bodies.len()
    }

    /// The neutral configuration: base at the origin with identity orientation, joints at 0.
    pub fn neutral_configuration(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.nq());
        if self.is_floating() {
            q[6] = 1.0;
        }
        q
    }

    /// A fresh workspace for the algorithms of [`crate::kinematics`] and [`crate::dynamics`].
    pub fn data(&self) -> ModelData {
        ModelData::new(self)
    }
}
