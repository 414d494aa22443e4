//! Building a [`RobotModel`] from URDF (parsed by `urdf-rs`), with validation.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::xml_scan::{self, Scan};
use super::{
    BaseJoint, Body, BodyMotion, Geometry, Inertial, Joint, JointDynamics, JointKind, JointLimits,
    Link, LoadOptions, Mimic, ModelError, Repair, RobotModel, Shape, STANDARD_GRAVITY,
};
use crate::limits::{self, InputError};
use crate::spatial::{Inertia, Se3};

/// Relative tolerance of the inertia triangle inequality (URDF values are rounded).
const TRIANGLE_TOLERANCE: f64 = 1e-9;

/// Relative tolerance below zero of the smallest principal moment of a massless link's inertia
/// (a singular tensor comes out of the eigensolver a rounding error below zero).
const MASSLESS_INERTIA_TOLERANCE: f64 = 1e-12;

/// Lenient loading clamps principal moments at most this much (times the trace) below zero…
const ROUND_OFF_RELATIVE: f64 = 1e-12;

/// …or at most this much below zero \[kg·m²\] (CAD exports print −2.2e-22 for a zero moment).
const ROUND_OFF_ABSOLUTE: f64 = 1e-15;

impl RobotModel {
    /// Builds a model from a URDF file (read with [`limits::read_to_string_bounded`]: a regular
    /// file of at most [`limits::MAX_TEXT_BYTES`]; errors in the text name the file). Strict:
    /// see [`from_urdf_file_with`](Self::from_urdf_file_with) for lenient loading.
    pub fn from_urdf_file(path: impl AsRef<Path>, base: BaseJoint) -> Result<Self, ModelError> {
        Self::from_urdf_file_with(path, base, LoadOptions::strict()).map(|(model, _)| model)
    }

    /// Builds a model from a URDF file as [`LoadOptions`] say, with what loading repaired.
    pub fn from_urdf_file_with(
        path: impl AsRef<Path>,
        base: BaseJoint,
        options: LoadOptions,
    ) -> Result<(Self, Vec<Repair>), ModelError> {
        let path = path.as_ref();
        let xml =
            limits::read_to_string_bounded(path, limits::MAX_TEXT_BYTES).map_err(|e| match e {
                InputError::Io { path, source } => ModelError::Io { path, source },
                source => ModelError::Refused { source },
            })?;
        Self::from_urdf_named(&xml, base, Some(path), options)
    }

    /// Builds a model from URDF text. Elements nested more than
    /// [`limits::MAX_NESTING_DEPTH`] levels deep are refused before parsing. Strict: see
    /// [`from_urdf_str_with`](Self::from_urdf_str_with) for lenient loading.
    pub fn from_urdf_str(xml: &str, base: BaseJoint) -> Result<Self, ModelError> {
        Self::from_urdf_str_with(xml, base, LoadOptions::strict()).map(|(model, _)| model)
    }

    /// Builds a model from URDF text as [`LoadOptions`] say, with what loading repaired (in
    /// document order of the links, then the joints; see [`Repair`]).
    ///
    /// ```
    /// use signbot_core::model::{BaseJoint, LoadOptions, Repair, RobotModel};
    /// // A revolute joint without <limit> (URDF requires one): loaded unlimited, with a warning.
    /// let urdf = r#"<robot name="r"><link name="base"/>
    ///   <link name="arm"><inertial><mass value="1"/>
    ///     <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
    ///   <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/></joint>
    /// </robot>"#;
    /// let (model, repairs) = RobotModel::from_urdf_str_with(urdf, BaseJoint::Fixed, LoadOptions::default())?;
    /// assert_eq!(model.dof(), 1);
    /// assert!(matches!(&repairs[..], [Repair::AssumedLimits { joint, .. }] if joint == "hinge"));
    /// assert!(RobotModel::from_urdf_str_with(urdf, BaseJoint::Fixed, LoadOptions::strict()).is_err());
    /// # Ok::<(), signbot_core::model::ModelError>(())
    /// ```
    pub fn from_urdf_str_with(
        xml: &str,
        base: BaseJoint,
        options: LoadOptions,
    ) -> Result<(Self, Vec<Repair>), ModelError> {
        Self::from_urdf_named(xml, base, None, options)
    }

    /// [`from_urdf_str_with`](Self::from_urdf_str_with) with the file the text came from, for
    /// messages.
    fn from_urdf_named(
        xml: &str,
        base: BaseJoint,
        file: Option<&Path>,
        options: LoadOptions,
    ) -> Result<(Self, Vec<Repair>), ModelError> {
        let located = |what: String| match file {
            Some(f) => format!("{}: {what}", f.display()),
            None => what,
        };
        let scan = xml_scan::scan(xml);
        if let Scan::TooDeep { at } = scan {
            return Err(ModelError::TooDeep {
                location: match file {
                    Some(f) => format!("{}, {at}", f.display()),
                    None => at.to_string(),
                },
                limit: limits::MAX_NESTING_DEPTH,
            });
        }
        let mut repairs = Repairs {
            strict: options.strict,
            list: Vec::new(),
        };
        // urdf-rs refuses `<texture/>` without a filename ("missing field `filename`"); the ROS
        // parser ignores it.
        let cleaned;
        let xml = if options.strict {
            xml
        } else {
            let (text, dropped) = xml_scan::drop_empty_textures(xml);
            repairs
                .list
                .extend(dropped.into_iter().map(|at| Repair::DroppedEmptyTexture {
                    location: located(at.to_string()),
                }));
            cleaned = text;
            &cleaned
        };
        let robot = urdf_rs::read_from_string(xml).map_err(|e| {
            let mut message = e.to_string();
            // The parser says "Elements not properly nested" or "No elements found" without a
            // position; the scan knows where.
            if let Scan::Nesting(detail) = &scan {
                if message.contains("not properly nested") || message.contains("No elements") {
                    message = format!("{message}: {detail}");
                }
            }
            ModelError::Malformed {
                message: located(message),
            }
        })?;
        let model = build(&robot, base, &mut repairs)?;
        Ok((model, repairs.list))
    }
}

/// The loading mode and what it repaired so far.
struct Repairs {
    strict: bool,
    list: Vec<Repair>,
}

fn finite(
    element: &dyn Fn() -> String,
    field: &'static str,
    values: &[f64],
) -> Result<(), ModelError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(ModelError::NonFinite {
            element: element(),
            field,
            value,
        }),
        None => Ok(()),
    }
}

fn not_nan(
    element: &dyn Fn() -> String,
    field: &'static str,
    values: &[f64],
) -> Result<(), ModelError> {
    match values.iter().find(|v| v.is_nan()) {
        Some(&value) => Err(ModelError::NonFinite {
            element: element(),
            field,
            value,
        }),
        None => Ok(()),
    }
}

fn pose(element: &dyn Fn() -> String, p: &urdf_rs::Pose) -> Result<Se3, ModelError> {
    finite(element, "origin xyz", &p.xyz.0)?;
    finite(element, "origin rpy", &p.rpy.0)?;
    Ok(Se3::from_xyz_rpy(p.xyz.0, p.rpy.0))
}

fn shape(
    link: &str,
    what: &'static str,
    name: &Option<String>,
    origin: &urdf_rs::Pose,
    geometry: &urdf_rs::Geometry,
) -> Result<Shape, ModelError> {
    let element = || format!("link '{link}' {what}");
    let origin = pose(&element, origin)?;
    let invalid = |detail: String| ModelError::InvalidGeometry {
        link: link.to_owned(),
        what,
        detail,
    };
    let positive = |label: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(invalid(format!("{label} = {v}, must be finite and > 0")))
        }
    };
    let geometry = match geometry {
        urdf_rs::Geometry::Box { size } => {
            for (axis, &s) in ["x", "y", "z"].iter().zip(size.0.iter()) {
                positive(&format!("box size {axis}"), s)?;
            }
            Geometry::Box {
                size: Vector3::from(size.0),
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            positive("cylinder radius", *radius)?;
            positive("cylinder length", *length)?;
            Geometry::Cylinder {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            positive("capsule radius", *radius)?;
            if !(length.is_finite() && *length >= 0.0) {
                return Err(invalid(format!(
                    "capsule length = {length}, must be finite and >= 0"
                )));
            }
            Geometry::Capsule {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Sphere { radius } => {
            positive("sphere radius", *radius)?;
            Geometry::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
            finite(&element, "mesh scale", &scale)?;
            Geometry::Mesh {
                filename: filename.clone(),
                scale: Vector3::from(scale),
            }
        }
    };
    Ok(Shape {
        name: name.clone(),
        origin,
        geometry,
    })
}

fn inertial(link: &urdf_rs::Link, repairs: &mut Repairs) -> Result<Inertial, ModelError> {
    let element = || format!("link '{}' inertial", link.name);
    let i = &link.inertial;
    let origin = pose(&element, &i.origin)?;
    finite(&element, "mass", &[i.mass.value])?;
    let t = &i.inertia;
    finite(
        &element,
        "inertia",
        &[t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz],
    )?;
    let mut inertia = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    if i.mass.value < 0.0 {
        return Err(ModelError::NonPositiveMass {
            link: link.name.clone(),
            mass: i.mass.value,
            reason: "mass must not be negative",
        });
    }
    if i.mass.value > 0.0 {
        if repairs.strict {
            check_inertia(&link.name, &inertia)?;
        } else {
            inertia = repair_inertia(&link.name, &inertia, &mut repairs.list)?;
        }
    } else {
        // A massless link (a frame) needs no inertia, but whatever it gives is merged into the
        // body it is fixed to: a negative principal moment would make that body unphysical.
        let principal = principal_moments(&inertia);
        if principal[0] < -MASSLESS_INERTIA_TOLERANCE * principal[2].abs() {
            if repairs.strict {
                return Err(ModelError::InertiaNotPositiveDefinite {
                    link: link.name.clone(),
                    principal,
                });
            }
            repairs.list.push(Repair::IndefiniteInertia {
                link: link.name.clone(),
                principal,
            });
        }
    }
    Ok(Inertial {
        mass: i.mass.value,
        origin,
        inertia,
    })
}

/// The principal moments of a (finite, symmetric) inertia tensor, ascending.
fn principal_moments(inertia: &Matrix3<f64>) -> [f64; 3] {
    let mut principal: Vec<f64> = SymmetricEigen::new(*inertia)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    principal.sort_by(f64::total_cmp);
    [principal[0], principal[1], principal[2]]
}

fn check_inertia(link: &str, inertia: &Matrix3<f64>) -> Result<(), ModelError> {
    let principal = principal_moments(inertia);
    if principal[0] <= 0.0 {
        return Err(ModelError::InertiaNotPositiveDefinite {
            link: link.to_owned(),
            principal,
        });
    }
    if principal[0] + principal[1] < principal[2] * (1.0 - TRIANGLE_TOLERANCE) {
        return Err(ModelError::InertiaTriangleInequality {
            link: link.to_owned(),
            principal,
        });
    }
    Ok(())
}

/// Lenient [`check_inertia`]: clamps principal moments a rounding error below zero (see
/// [`ROUND_OFF_RELATIVE`]) and reports a singular tensor or a broken triangle inequality instead
/// of refusing it. A moment clearly below zero is still refused: no tool makes sense of it.
fn repair_inertia(
    link: &str,
    inertia: &Matrix3<f64>,
    repairs: &mut Vec<Repair>,
) -> Result<Matrix3<f64>, ModelError> {
    let principal = principal_moments(inertia);
    let tolerance = (ROUND_OFF_RELATIVE * inertia.trace().abs()).max(ROUND_OFF_ABSOLUTE);
    let mut out = *inertia;
    let mut moments = principal;
    if principal[0] < -tolerance {
        // What pinocchio loads, lenient loading loads: as is, and said.
        repairs.push(Repair::IndefiniteInertia {
            link: link.to_owned(),
            principal,
        });
        return Ok(out);
    }
    if principal[0] < 0.0 {
        let eigen = SymmetricEigen::new(*inertia);
        let clamped = eigen.eigenvalues.map(|l| l.max(0.0));
        let v = &eigen.eigenvectors;
        let rebuilt = v * Matrix3::from_diagonal(&clamped) * v.transpose();
        out = (rebuilt + rebuilt.transpose()) * 0.5;
        moments = principal.map(|l| l.max(0.0));
        repairs.push(Repair::ClampedEigenvalues {
            link: link.to_owned(),
            principal,
        });
    } else if principal[0] == 0.0 {
        repairs.push(Repair::SingularInertia {
            link: link.to_owned(),
            principal,
        });
    }
    if moments[0] + moments[1] < moments[2] * (1.0 - TRIANGLE_TOLERANCE) {
        repairs.push(Repair::TriangleInequality {
            link: link.to_owned(),
            principal: moments,
        });
    }
    Ok(out)
}

fn joint_kind(j: &urdf_rs::Joint) -> Result<JointKind, ModelError> {
    Ok(match j.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Floating => JointKind::Floating,
        urdf_rs::JointType::Planar | urdf_rs::JointType::Spherical => {
            return Err(ModelError::UnsupportedJointType {
                joint: j.name.clone(),
                kind: format!("{:?}", j.joint_type).to_lowercase(),
            })
        }
    })
}

fn limits(
    j: &urdf_rs::Joint,
    kind: JointKind,
    repairs: &mut Repairs,
) -> Result<JointLimits, ModelError> {
    let element = || format!("joint '{}' limit", j.name);
    let l = &j.limit;
    not_nan(
        &element,
        "lower/upper/effort/velocity",
        &[l.lower, l.upper, l.effort, l.velocity],
    )?;
    for (field, value) in [("velocity", l.velocity), ("effort", l.effort)] {
        if value < 0.0 {
            return Err(ModelError::NegativeLimit {
                joint: j.name.clone(),
                field,
                value,
            });
        }
    }
    // urdf-rs gives 0 for a missing attribute (URDF < 1.2) and ∞ for URDF 1.2; 0 effort or
    // velocity would make the joint unusable, so both mean "no limit given".
    let none_given = |v: f64| if v == 0.0 { f64::INFINITY } else { v };
    let mut out = JointLimits {
        lower: l.lower,
        upper: l.upper,
        velocity: none_given(l.velocity),
        effort: none_given(l.effort),
    };
    match kind {
        JointKind::Revolute | JointKind::Prismatic => {
            if l.lower == 0.0 && l.upper == 0.0 && l.effort == 0.0 && l.velocity == 0.0 {
                let kind = if kind == JointKind::Revolute {
                    "revolute"
                } else {
                    "prismatic"
                };
                if repairs.strict {
                    return Err(ModelError::MissingLimits {
                        joint: j.name.clone(),
                        kind,
                    });
                }
                // No limits at all (±∞), as pinocchio gives a joint whose URDF says none.
                repairs.list.push(Repair::AssumedLimits {
                    joint: j.name.clone(),
                    kind,
                });
                return Ok(JointLimits::unlimited());
            }
            if l.lower > l.upper {
                return Err(ModelError::InvertedLimits {
                    joint: j.name.clone(),
                    lower: l.lower,
                    upper: l.upper,
                });
            }
        }
        JointKind::Continuous => {
            out.lower = f64::NEG_INFINITY;
            out.upper = f64::INFINITY;
        }
        JointKind::Fixed | JointKind::Floating => out = JointLimits::unlimited(),
    }
    Ok(out)
}

// The URDF → model stages (names, tree, order, links, joints, mimics, bodies) share index maps.
#[allow(clippy::too_many_lines)]
fn build(
    robot: &urdf_rs::Robot,
    base: BaseJoint,
    repairs: &mut Repairs,
) -> Result<RobotModel, ModelError> {
    if robot.links.is_empty() {
        return Err(ModelError::NoLinks {
            robot: robot.name.clone(),
        });
    }
    // Names are unique.
    let mut link_by_name: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_by_name.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateLink {
                name: l.name.clone(),
            });
        }
    }
    let mut joint_by_name: HashMap<&str, usize> = HashMap::new();
    for (i, j) in robot.joints.iter().enumerate() {
        if joint_by_name.insert(j.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateJoint {
                name: j.name.clone(),
            });
        }
    }
    // Tree structure: every link has at most one parent joint, exactly one root.
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        let lookup = |role: &'static str, name: &str| {
            link_by_name
                .get(name)
                .copied()
                .ok_or_else(|| ModelError::UnknownLink {
                    joint: j.name.clone(),
                    role,
                    link: name.to_owned(),
                })
        };
        let parent = lookup("parent", &j.parent.link)?;
        let child = lookup("child", &j.child.link)?;
        if let Some(first) = parent_joint[child] {
            return Err(ModelError::MultipleParents {
                link: j.child.link.clone(),
                first: robot.joints[first].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_joint[child] = Some(ji);
        child_joints[parent].push(ji);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let mut root = match roots.as_slice() {
        [] => {
            return Err(ModelError::Cycle {
                links: robot.links.iter().map(|l| l.name.clone()).collect(),
            })
        }
        [r] => *r,
        _ => {
            return Err(ModelError::MultipleRoots {
                roots: roots.iter().map(|&r| robot.links[r].name.clone()).collect(),
            })
        }
    };
    // A floating joint may only connect the root (the world) to the base.
    let mut dropped_root = None;
    for j in &robot.joints {
        if j.joint_type == urdf_rs::JointType::Floating {
            let parent = link_by_name[j.parent.link.as_str()];
            if parent != root || child_joints[root].len() != 1 {
                return Err(ModelError::FloatingJointNotAtRoot {
                    joint: j.name.clone(),
                });
            }
            if base == BaseJoint::Fixed {
                return Err(ModelError::FloatingJointWithFixedBase {
                    joint: j.name.clone(),
                });
            }
        }
    }
    if let [only] = child_joints[root].as_slice() {
        if robot.joints[*only].joint_type == urdf_rs::JointType::Floating {
            dropped_root = Some(root);
            root = link_by_name[robot.joints[*only].child.link.as_str()];
        }
    }
    // Depth-first order, children in document order.
    let mut link_order: Vec<usize> = Vec::with_capacity(robot.links.len());
    let mut joint_order: Vec<usize> = Vec::with_capacity(robot.joints.len());
    // The walk is iterative; the depth is bounded all the same, since the algorithms walk each
    // body's chain to the root (CRBA, Jacobians: depth × links) and so may other crates.
    let mut stack = vec![(root, 0usize)];
    let mut visited = vec![false; robot.links.len()];
    while let Some((l, depth)) = stack.pop() {
        if depth > limits::MAX_NESTING_DEPTH {
            return Err(ModelError::ChainTooDeep {
                link: robot.links[l].name.clone(),
                depth,
                limit: limits::MAX_NESTING_DEPTH,
            });
        }
        visited[l] = true;
        link_order.push(l);
        if l != root {
            joint_order.push(parent_joint[l].expect("non-root link has a parent joint"));
        }
        for &cj in child_joints[l].iter().rev() {
            stack.push((
                link_by_name[robot.joints[cj].child.link.as_str()],
                depth + 1,
            ));
        }
    }
    let unreachable: Vec<String> = (0..robot.links.len())
        .filter(|&l| !visited[l] && Some(l) != dropped_root)
        .map(|l| robot.links[l].name.clone())
        .collect();
    if !unreachable.is_empty() {
        return Err(ModelError::Cycle { links: unreachable });
    }

    let mut new_link_index = vec![usize::MAX; robot.links.len()];
    for (new, &old) in link_order.iter().enumerate() {
        new_link_index[old] = new;
    }
    let mut new_joint_index: HashMap<&str, usize> = HashMap::new();
    for (new, &old) in joint_order.iter().enumerate() {
        new_joint_index.insert(robot.joints[old].name.as_str(), new);
    }

    // Links (validated), in canonical order.
    let mut links = Vec::with_capacity(link_order.len());
    for &old in &link_order {
        let l = &robot.links[old];
        let inertial = inertial(l, repairs)?;
        let collisions = l
            .collision
            .iter()
            .map(|c| shape(&l.name, "collision", &c.name, &c.origin, &c.geometry))
            .collect::<Result<Vec<_>, _>>()?;
        let visuals = l
            .visual
            .iter()
            .map(|v| shape(&l.name, "visual", &v.name, &v.origin, &v.geometry))
            .collect::<Result<Vec<_>, _>>()?;
        links.push(Link {
            name: l.name.clone(),
            inertial,
            visuals,
            collisions,
            parent_joint: None,
            body: 0,
            placement: Se3::identity(),
        });
    }

    // Mimic tags that cannot couple anything: lenient loading ignores them (pinocchio ignores
    // every mimic tag), strict loading refuses them below.
    let mut ignored_mimic = vec![false; robot.joints.len()];
    if !repairs.strict {
        for &old in &joint_order {
            let j = &robot.joints[old];
            let Some(m) = &j.mimic else { continue };
            let moves = |j: &urdf_rs::Joint| joint_kind(j).is_ok_and(JointKind::is_one_dof);
            let reason = if !moves(j) {
                Some("the joint itself does not move")
            } else {
                match joint_by_name.get(m.joint.as_str()) {
                    None => Some("no joint has that name"),
                    Some(&t) if !moves(&robot.joints[t]) => Some("that joint does not move"),
                    Some(_) => None,
                }
            };
            if let Some(reason) = reason {
                ignored_mimic[old] = true;
                repairs.list.push(Repair::IgnoredMimic {
                    joint: j.name.clone(),
                    target: m.joint.clone(),
                    reason,
                });
            }
        }
    }
    let mimic_of = |old: usize| {
        robot.joints[old]
            .mimic
            .as_ref()
            .filter(|_| !ignored_mimic[old])
    };

    // Joints (validated), in canonical order; DoFs for independent moving joints.
    let mut joints = Vec::with_capacity(joint_order.len());
    let mut dof_joints = Vec::new();
    for (new, &old) in joint_order.iter().enumerate() {
        let j = &robot.joints[old];
        let kind = joint_kind(j)?;
        let element = || format!("joint '{}'", j.name);
        let origin = pose(&element, &j.origin)?;
        let limits = limits(j, kind, repairs)?;
        let dynamics = match &j.dynamics {
            Some(d) => {
                finite(
                    &element,
                    "dynamics damping/friction",
                    &[d.damping, d.friction],
                )?;
                JointDynamics {
                    damping: d.damping,
                    friction: d.friction,
                }
            }
            None => JointDynamics::default(),
        };
        let axis = if kind.is_one_dof() {
            finite(&element, "axis", &j.axis.xyz.0)?;
            let a = Vector3::from(j.axis.xyz.0);
            if a.norm() < 1e-12 {
                return Err(ModelError::ZeroAxis {
                    joint: j.name.clone(),
                });
            }
            // Scale by the largest component first: the norm of a huge (finite) axis such as
            // `1e308 0 0` overflows to ∞, and dividing by it would give a zero axis.
            let a = a / a.amax();
            a / a.norm()
        } else {
            Vector3::zeros()
        };
        let dof = if kind.is_one_dof() && mimic_of(old).is_none() {
            dof_joints.push(new);
            Some(dof_joints.len() - 1)
        } else {
            None
        };
        let child_link = new_link_index[link_by_name[j.child.link.as_str()]];
        links[child_link].parent_joint = Some(new);
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent_link: new_link_index[link_by_name[j.parent.link.as_str()]],
            child_link,
            origin,
            axis,
            limits,
            dynamics,
            mimic: None,
            dof,
            body: None,
        });
    }
    // A floating root joint is not in `joint_order`: the DFS starts at the base it carries.

    // Mimic couplings, resolved through chains to an independent joint.
    let mut has_mimic = false;
    for ji in 0..joints.len() {
        let old_index = joint_by_name[joints[ji].name.as_str()];
        let old = &robot.joints[old_index];
        let Some(m) = mimic_of(old_index) else {
            continue;
        };
        has_mimic = true;
        let (mut multiplier, mut offset) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
        finite(
            &|| format!("joint '{}' mimic", old.name),
            "multiplier/offset",
            &[multiplier, offset],
        )?;
        let mut target_name = m.joint.clone();
        let mut steps = 0;
        loop {
            let Some(&t) = new_joint_index.get(target_name.as_str()) else {
                return Err(ModelError::MimicUnknownJoint {
                    joint: old.name.clone(),
                    target: target_name,
                });
            };
            if !joints[ji].kind.is_one_dof() || !joints[t].kind.is_one_dof() {
                return Err(ModelError::MimicNotMoving {
                    joint: old.name.clone(),
                    target: target_name,
                });
            }
            match mimic_of(joint_by_name[target_name.as_str()]) {
                None => {
                    // Finite factors can still overflow when multiplied along a chain.
                    finite(
                        &|| format!("joint '{}' mimic", old.name),
                        "multiplier/offset resolved through the mimic chain",
                        &[multiplier, offset],
                    )?;
                    joints[ji].mimic = Some(Mimic {
                        source: t,
                        multiplier,
                        offset,
                    });
                    break;
                }
                Some(next) => {
                    steps += 1;
                    if steps > joints.len() || next.joint == old.name {
                        return Err(ModelError::MimicCycle {
                            joint: old.name.clone(),
                        });
                    }
                    // q = m1 (m2 q' + o2) + o1
                    let (m2, o2) = (next.multiplier.unwrap_or(1.0), next.offset.unwrap_or(0.0));
                    offset += multiplier * o2;
                    multiplier *= m2;
                    target_name = next.joint.clone();
                }
            }
        }
    }

    // Rigid bodies: the root, then one per 1-DoF joint; fixed links merge into their parent.
    let floating = base == BaseJoint::Floating;
    let mut bodies = vec![Body {
        link: 0,
        parent: None,
        joint: None,
        placement: Se3::identity(),
        motion: BodyMotion::Root(base),
        inertia: Inertia::zero(),
        dof: 0,
        multiplier: 1.0,
        offset: 0.0,
    }];
    for ji in 0..joints.len() {
        let (parent_link, child_link) = (joints[ji].parent_link, joints[ji].child_link);
        let parent_body = links[parent_link].body;
        let placement = links[parent_link].placement.compose(&joints[ji].origin);
        match joints[ji].kind {
            JointKind::Fixed => {
                links[child_link].body = parent_body;
                links[child_link].placement = placement;
            }
            JointKind::Floating => unreachable!("floating joints are removed above"),
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                let axis = joints[ji].axis;
                let (dof, multiplier, offset) = match (joints[ji].dof, joints[ji].mimic) {
                    (Some(d), _) => (d, 1.0, 0.0),
                    (None, Some(m)) => (
                        joints[m.source].dof.expect("mimic source is independent"),
                        m.multiplier,
                        m.offset,
                    ),
                    (None, None) => unreachable!("1-DoF joint is independent or mimic"),
                };
                bodies.push(Body {
                    link: child_link,
                    parent: Some(parent_body),
                    joint: Some(ji),
                    placement,
                    motion: if joints[ji].kind == JointKind::Prismatic {
                        BodyMotion::Prismatic(axis)
                    } else {
                        BodyMotion::Revolute(axis)
                    },
                    inertia: Inertia::zero(),
                    dof,
                    multiplier,
                    offset,
                });
                joints[ji].body = Some(bodies.len() - 1);
                links[child_link].body = bodies.len() - 1;
                links[child_link].placement = Se3::identity();
            }
        }
    }
    for link in &links {
        let i = link.placement.act_inertia(&link.inertial.in_link_frame());
        let body = &mut bodies[link.body];
        body.inertia = body.inertia.combine(&i);
    }
    // The mass of each body's subtree (bodies come after their parents).
    let mut subtree_mass: Vec<f64> = bodies.iter().map(|b| b.inertia.mass).collect();
    for bi in (1..bodies.len()).rev() {
        let parent = bodies[bi].parent.expect("non-root body has a parent");
        subtree_mass[parent] += subtree_mass[bi];
    }
    for (bi, body) in bodies.iter().enumerate() {
        if bi == 0 && !floating {
            continue;
        }
        // Every number in the URDF is finite, but merging and chaining them can overflow (two
        // links of 1e308 kg fixed together, a centre of mass 1e308 m out): refuse such a body
        // rather than hand NaN to the algorithms.
        let (i, p) = (&body.inertia, &body.placement);
        finite(
            &|| {
                format!(
                    "link '{}' (with the links fixed to it)",
                    links[body.link].name
                )
            },
            "merged inertia or placement",
            &[
                &[i.mass][..],
                i.com.as_slice(),
                i.rotational.as_slice(),
                p.translation.as_slice(),
                p.rotation.as_slice(),
            ]
            .concat(),
        )?;
        if body.inertia.mass <= 0.0 {
            // Lenient: a massless body is fine for kinematics and, with mass beyond it, for
            // dynamics (its joint still moves inertia); with none, the mass matrix is singular.
            // A massless floating base is refused all the same: its six coordinates and its
            // first joints would move the same inertia (a singular mass matrix).
            let reason = if repairs.strict {
                Some("a moving link (with the links fixed to it) needs mass > 0")
            } else if bi == 0 {
                Some("a floating base (with the links fixed to it) needs mass > 0")
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(ModelError::NonPositiveMass {
                    link: links[body.link].name.clone(),
                    mass: body.inertia.mass,
                    reason,
                });
            }
            let link = links[body.link].name.clone();
            repairs.list.push(if subtree_mass[bi] <= 0.0 {
                // Its joint moves no inertia: pinocchio loads it; kinematics are fine, and a
                // simulation's mass policy refuses or fixes it.
                Repair::MasslessLeaf { link }
            } else {
                Repair::MasslessBody { link }
            });
        }
    }
    // Massless links on fixed joints are frames of the body they are fixed to.
    for link in &links {
        let on_fixed_joint = link
            .parent_joint
            .is_some_and(|j| joints[j].kind == JointKind::Fixed);
        let i = &link.inertial;
        if on_fixed_joint && i.mass == 0.0 && i.inertia.iter().all(|&x| x == 0.0) {
            repairs.list.push(Repair::MergedFrame {
                link: link.name.clone(),
                body: links[bodies[link.body].link].name.clone(),
            });
        }
    }

    let link_names = links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.clone(), i))
        .collect();
    let joint_names = joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.clone(), i))
        .collect();
    Ok(RobotModel {
        name: robot.name.clone(),
        base,
        links,
        joints,
        bodies,
        dof_joints,
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        has_mimic,
        link_names,
        joint_names,
    })
}
