//! Errors of building a robot model and of evaluating it at a state.

use std::path::PathBuf;

/// What is wrong with a robot description. Every variant names the offending element.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The URDF file was refused before it was read: not a regular file (a device such as
    /// `/dev/zero`, a FIFO, a folder) or over the size limit.
    #[error("cannot read URDF file: {source}")]
    Refused {
        /// Why, naming the file and the limit.
        source: crate::limits::InputError,
    },
    /// The XML is malformed or does not follow the URDF schema.
    #[error("malformed URDF: {message}")]
    Malformed {
        /// The parser's message (with the file, and the line and column where they are known).
        message: String,
    },
    /// The XML nests elements deeper than [`MAX_NESTING_DEPTH`](crate::limits::MAX_NESTING_DEPTH)
    /// levels (refused before parsing: the parser recurses per level).
    #[error(
        "malformed URDF: elements nest more than {limit} levels deep at {location}; \
         a robot description needs fewer than 10"
    )]
    TooDeep {
        /// Where the element past the limit starts: `line L, column C`, after the file when
        /// there is one.
        location: String,
        /// The limit.
        limit: usize,
    },
    /// The kinematic tree is deeper than [`MAX_NESTING_DEPTH`](crate::limits::MAX_NESTING_DEPTH)
    /// joints (a humanoid's deepest chain is about 20).
    #[error(
        "the kinematic chain from the root to link '{link}' is {depth} joints deep, over the \
         limit of {limit}"
    )]
    ChainTooDeep {
        /// The first link found past the limit.
        link: String,
        /// Its depth \[joints from the root\].
        depth: usize,
        /// The limit.
        limit: usize,
    },
    /// The robot has no links.
    #[error("URDF robot '{robot}' has no links")]
    NoLinks {
        /// Robot name.
        robot: String,
    },
    /// Two links share a name.
    #[error("duplicate link name '{name}'")]
    DuplicateLink {
        /// The repeated name.
        name: String,
    },
    /// Two joints share a name.
    #[error("duplicate joint name '{name}'")]
    DuplicateJoint {
        /// The repeated name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint '{joint}' names unknown {role} link '{link}'")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints (the description is a graph, not a tree).
    #[error("link '{link}' is the child of two joints, '{first}' and '{second}'")]
    MultipleParents {
        /// The link.
        link: String,
        /// The first parent joint.
        first: String,
        /// The second parent joint.
        second: String,
    },
    /// More than one link has no parent joint.
    #[error("URDF has {} root links ({}); a robot has exactly one", roots.len(), roots.join(", "))]
    MultipleRoots {
        /// The links without a parent joint.
        roots: Vec<String>,
    },
    /// The joints form a kinematic loop.
    #[error("kinematic loop: links {} are not reachable from the root", links.join(", "))]
    Cycle {
        /// Links on or behind the loop.
        links: Vec<String>,
    },
    /// A number is NaN or infinite where a finite value is required.
    #[error("{element}: {field} is not finite ({value})")]
    NonFinite {
        /// The element, e.g. `joint 'knee'`.
        element: String,
        /// The attribute, e.g. `origin xyz`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A link has negative mass, or a moving body (a link with everything fixed to it) has no
    /// mass.
    #[error("link '{link}' has mass {mass} kg; {reason}")]
    NonPositiveMass {
        /// The link.
        link: String,
        /// Its mass (merged with fixed children for a moving body).
        mass: f64,
        /// Why that is refused.
        reason: &'static str,
    },
    /// An inertia tensor with a non-positive principal moment.
    #[error(
        "link '{link}': inertia tensor is not positive-definite (principal moments {principal:?})"
    )]
    InertiaNotPositiveDefinite {
        /// The link.
        link: String,
        /// Principal moments about the centre of mass \[kg·m²\].
        principal: [f64; 3],
    },
    /// An inertia tensor whose principal moments break `I1 + I2 ≥ I3`: no physical body has it.
    #[error("link '{link}': inertia tensor breaks the triangle inequality (principal moments {principal:?})")]
    InertiaTriangleInequality {
        /// The link.
        link: String,
        /// Principal moments about the centre of mass \[kg·m²\].
        principal: [f64; 3],
    },
    /// A moving joint with a zero axis.
    #[error("joint '{joint}' has a zero axis")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A joint whose lower position limit is above its upper one.
    #[error("joint '{joint}': lower limit {lower} is above upper limit {upper}")]
    InvertedLimits {
        /// The joint.
        joint: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A negative velocity or effort limit.
    #[error("joint '{joint}': {field} limit {value} is negative")]
    NegativeLimit {
        /// The joint.
        joint: String,
        /// `"velocity"` or `"effort"`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A revolute or prismatic joint without a `<limit>` element (URDF requires one).
    #[error("joint '{joint}' is {kind} but has no <limit> (URDF requires lower, upper, effort, velocity)")]
    MissingLimits {
        /// The joint.
        joint: String,
        /// `"revolute"` or `"prismatic"`.
        kind: &'static str,
    },
    /// A joint type the model does not support.
    #[error("joint '{joint}' has unsupported type '{kind}' (supported: revolute, continuous, prismatic, fixed, floating at the root)")]
    UnsupportedJointType {
        /// The joint.
        joint: String,
        /// The URDF type.
        kind: String,
    },
    /// A `floating` joint anywhere but between the root link and the base.
    #[error(
        "joint '{joint}' is floating but not attached to the root link; only the base may float"
    )]
    FloatingJointNotAtRoot {
        /// The joint.
        joint: String,
    },
    /// A `floating` root joint while a fixed base was asked for.
    #[error("joint '{joint}' makes the base floating, but a fixed base was requested")]
    FloatingJointWithFixedBase {
        /// The joint.
        joint: String,
    },
    /// A mimic joint names a joint that does not exist.
    #[error("joint '{joint}' mimics unknown joint '{target}'")]
    MimicUnknownJoint {
        /// The mimic joint.
        joint: String,
        /// The missing joint.
        target: String,
    },
    /// A mimic joint that is not revolute, continuous or prismatic, or that mimics such a joint.
    #[error("joint '{joint}' mimics '{target}', but mimic needs two moving 1-DoF joints")]
    MimicNotMoving {
        /// The mimic joint.
        joint: String,
        /// The mimicked joint.
        target: String,
    },
    /// Mimic joints that mimic each other in a loop.
    #[error("mimic joints form a loop through '{joint}'")]
    MimicCycle {
        /// A joint on the loop.
        joint: String,
    },
    /// A geometry with a non-positive or non-finite size.
    #[error("link '{link}': {what} geometry has invalid size: {detail}")]
    InvalidGeometry {
        /// The link.
        link: String,
        /// `"collision"` or `"visual"`.
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
}

/// What is wrong with a state (`q`, `v`, `a`, `τ`) handed to a kinematics or dynamics routine.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// A vector has the wrong length.
    #[error("{what} has length {got}, the model needs {expected}")]
    DimensionMismatch {
        /// Which input (`"q"`, `"v"`, …).
        what: &'static str,
        /// The model's size.
        expected: usize,
        /// The given size.
        got: usize,
    },
    /// A NaN or infinite entry.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The base quaternion (q\[3..7\], xyzw) is not of unit norm.
    #[error("base quaternion q[3..7] (xyzw) has norm {norm}, expected 1")]
    NotUnitQuaternion {
        /// Its norm.
        norm: f64,
    },
    /// The mass matrix is not positive-definite at this state.
    #[error("mass matrix is not positive-definite at this configuration")]
    SingularMassMatrix,
    /// A link index out of range.
    #[error("link index {index} out of range (model has {count} links)")]
    UnknownLink {
        /// The index.
        index: usize,
        /// Number of links.
        count: usize,
    },
}
