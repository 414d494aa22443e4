//! Lenient loading: the options of [`RobotModel::from_urdf_str_with`](super::RobotModel) and
//! the repairs it reports.
//!
//! The reference of what a URDF loader should accept is pinocchio (and the ROS parser it builds
//! on): every file it loads, signbot loads too, with the same mass, centre of mass and dynamics.
//! Lenient loading (the default of [`LoadOptions`]) accepts what the strict checks refuse where
//! the field's tools accept it, and says what it did in a [`Repair`] for each case; strict
//! loading ([`LoadOptions::strict`], what [`from_urdf_str`](super::RobotModel::from_urdf_str)
//! does) refuses them with the typed [`ModelError`](super::ModelError) of today.

use std::fmt;

/// How to load a URDF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoadOptions {
    /// Refuse what lenient loading repairs (with the [`ModelError`](super::ModelError) it
    /// would have been) instead of repairing it. `false` (lenient) by default.
    pub strict: bool,
}

impl LoadOptions {
    /// Lenient loading: repair what pinocchio accepts, and report it.
    pub fn lenient() -> Self {
        Self { strict: false }
    }

    /// Strict loading: refuse what lenient loading repairs.
    pub fn strict() -> Self {
        Self { strict: true }
    }
}

/// Something the loader did that the URDF does not say in so many words. Its `Display` is one
/// line, naming the link or joint, for a warning.
///
/// [`MergedFrame`](Self::MergedFrame) is reported by strict loading too (it is no deviation from
/// the URDF, only how the model represents it); every other variant only by lenient loading,
/// where strict loading refuses the file.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Repair {
    /// A link without mass or inertia on a fixed joint (a camera, optical, contact or sensor
    /// frame) is a named frame of the body it is fixed to, not a body of its own.
    MergedFrame {
        /// The frame's link.
        link: String,
        /// The link of the body it belongs to.
        body: String,
    },
    /// Principal moments a rounding error below zero were clamped to zero (|λ| ≤ 1e-12 · trace
    /// or ≤ 1e-15 kg·m²); the tensor was rebuilt from the clamped moments.
    ClampedEigenvalues {
        /// The link.
        link: String,
        /// The principal moments as given, ascending \[kg·m²\].
        principal: [f64; 3],
    },
    /// A link with mass whose inertia tensor is singular (a zero principal moment: a point mass
    /// or a thin rod); loaded as is.
    SingularInertia {
        /// The link.
        link: String,
        /// The principal moments, ascending \[kg·m²\].
        principal: [f64; 3],
    },
    /// An inertia tensor breaking the triangle inequality `I1 + I2 ≥ I3`; loaded as is.
    TriangleInequality {
        /// The link.
        link: String,
        /// The principal moments, ascending \[kg·m²\].
        principal: [f64; 3],
    },
    /// A revolute or prismatic joint without `<limit>` (which the URDF specification requires):
    /// no position, velocity or effort limit (±∞). urdfdom, the parser of ROS and pinocchio,
    /// refuses such a joint; exporters write them all the same.
    AssumedLimits {
        /// The joint.
        joint: String,
        /// `"revolute"` or `"prismatic"`.
        kind: &'static str,
    },
    /// A moving body without mass (a link between two joints of a hip or a finger): a body of
    /// zero inertia, legal since the bodies beyond it carry mass.
    MasslessBody {
        /// The body's link.
        link: String,
    },
    /// A moving link without mass and nothing of mass beyond it (a finger tip, a gripper
    /// finger without `<inertial>`): its joint moves no inertia. Kinematics work; forward
    /// dynamics and simulation need mass (a world's `mass_policy`).
    MasslessLeaf {
        /// The body's link.
        link: String,
    },
    /// An inertia tensor with a principal moment clearly below zero (no rigid body has it;
    /// pinocchio loads it as is, and so does lenient loading). A simulation refuses it unless
    /// its `mass_policy` bounds the inertia.
    IndefiniteInertia {
        /// The link.
        link: String,
        /// The principal moments as given, ascending \[kg·m²\].
        principal: [f64; 3],
    },
    /// A `<mimic>` that cannot couple anything was ignored, the joint left independent (as
    /// pinocchio does with every mimic): on a fixed joint, or naming a joint that is missing or
    /// does not move.
    IgnoredMimic {
        /// The joint with the tag.
        joint: String,
        /// The joint it names.
        target: String,
        /// Why it cannot couple.
        reason: &'static str,
    },
    /// An empty `<texture/>` (no `filename`) was dropped from a material before parsing.
    DroppedEmptyTexture {
        /// Where it was: `line L, column C`.
        location: String,
    },
}

impl fmt::Display for Repair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MergedFrame { link, body } => write!(
                f,
                "link '{link}' has no mass: merged into the body of '{body}' as a frame"
            ),
            Self::ClampedEigenvalues { link, principal } => write!(
                f,
                "link '{link}': clamped principal moments a rounding error below zero to 0 \
                 (were {principal:?})"
            ),
            Self::SingularInertia { link, principal } => write!(
                f,
                "link '{link}': inertia tensor is singular (principal moments {principal:?}); \
                 loaded as is"
            ),
            Self::TriangleInequality { link, principal } => write!(
                f,
                "link '{link}': inertia tensor breaks the triangle inequality (principal \
                 moments {principal:?}); loaded as is"
            ),
            Self::AssumedLimits { joint, kind } => write!(
                f,
                "joint '{joint}' is {kind} but has no <limit>: assumed unlimited position, \
                 velocity and effort"
            ),
            Self::MasslessBody { link } => write!(
                f,
                "link '{link}' moves but has no mass: a body of zero inertia"
            ),
            Self::MasslessLeaf { link } => write!(
                f,
                "link '{link}' moves but neither it nor anything beyond it has mass: fine for \
                 kinematics; dynamics and simulation need mass (mass_policy)"
            ),
            Self::IndefiniteInertia { link, principal } => write!(
                f,
                "link '{link}': inertia tensor has a negative principal moment ({principal:?}); \
                 loaded as is, simulation needs mass_policy.bound_inertia"
            ),
            Self::IgnoredMimic {
                joint,
                target,
                reason,
            } => write!(
                f,
                "joint '{joint}': ignored its <mimic joint=\"{target}\"> ({reason}); the joint \
                 is independent"
            ),
            Self::DroppedEmptyTexture { location } => {
                write!(f, "dropped an empty <texture/> (no filename) at {location}")
            }
        }
    }
}
