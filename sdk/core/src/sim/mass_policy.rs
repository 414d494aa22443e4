//! What a simulated body needs of its mass properties, and what to do when a URDF does not give
//! it (issue 20).
//!
//! Loading is lenient: a massless link between two joints, a singular inertia or one breaking
//! the triangle inequality are legal for kinematics and for pinocchio. A physics engine needs
//! more: every moving body with positive mass and a positive-definite inertia that a real body
//! could have. [`MassPolicy`] says what happens to the bodies that lack it. By default they are
//! refused, all of them listed ([`SimError::NonPhysical`]); each option fixes one kind of defect,
//! as MuJoCo's compiler options of the same names do, and every change is reported
//! ([`MassChange`]).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

use super::SimError;
use crate::model::{BaseJoint, Geometry, RobotModel};
use crate::spatial::{Inertia, Se3};

/// Relative tolerance of the triangle inequality (URDF values are rounded); as the loader's.
const TRIANGLE_RELATIVE: f64 = 1e-6;

/// How to treat moving bodies whose mass properties a physics engine cannot simulate.
///
/// Applied in this order, each to the bodies that still need it: `inertia_from_geometry`,
/// `balance_inertia`, `bound_mass`, `bound_inertia`. What is still unfit after them is refused.
///
/// # Example
///
/// ```
/// use signbot_core::sim::{MassPolicy, WorldSpec};
///
/// // A hip built from two revolute joints with a massless link between them.
/// let urdf = r#"<robot name="leg">
///   <link name="pelvis"/>
///   <joint name="hip_roll" type="revolute"><parent link="pelvis"/><child link="hip"/>
///     <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="50" velocity="10"/></joint>
///   <link name="hip"/>
///   <joint name="hip_pitch" type="revolute"><parent link="hip"/><child link="thigh"/>
///     <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="50" velocity="10"/></joint>
///   <link name="thigh"><inertial><mass value="2"/><origin xyz="0 0 -0.2"/>
///     <inertia ixx="0.02" iyy="0.02" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
/// </robot>"#;
/// let mut spec = WorldSpec::from_urdf(urdf, false)?;
/// // Refused by default, naming the link.
/// let refused = spec.resolve().unwrap_err().to_string();
/// assert!(refused.contains("'hip'"), "{refused}");
/// // Fixed on request, and the change reported.
/// spec.mass_policy = MassPolicy { bound_mass: Some(0.01), bound_inertia: Some(1e-6), ..MassPolicy::default() };
/// let resolved = spec.resolve()?;
/// assert_eq!(resolved.mass_changes.len(), 2);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MassPolicy {
    /// A body without mass gets the mass properties of its collision shapes (its visual ones
    /// when it has none) filled at this density \[kg/m³\] (MuJoCo's `inertiafromgeom`, whose
    /// default density is 1000). Boxes, cylinders, capsules and spheres; meshes are not.
    pub inertia_from_geometry: Option<f64>,
    /// An inertia breaking the triangle inequality `I1 + I2 ≥ I3` is replaced by one with
    /// all three principal moments at their mean, in the same axes (MuJoCo's
    /// `balanceinertia`).
    pub balance_inertia: bool,
    /// Bodies lighter than this mass \[kg\] get it (MuJoCo's `boundmass`).
    pub bound_mass: Option<f64>,
    /// Principal moments below this \[kg·m²\] are raised to it (MuJoCo's `boundinertia`).
    pub bound_inertia: Option<f64>,
}

/// One change [`MassPolicy`] made to a body. Its `Display` is one line naming the link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MassChange {
    /// The body's link (the body holds it and every link fixed to it).
    pub link: String,
    /// The option that made the change (`inertia_from_geometry`, `balance_inertia`,
    /// `bound_mass`, `bound_inertia`).
    pub option: String,
    /// What changed.
    pub detail: String,
}

impl std::fmt::Display for MassChange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "link '{}': {} ({})", self.link, self.detail, self.option)
    }
}

/// A moving body a physics engine cannot simulate, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NonPhysicalBody {
    /// The body's link.
    pub link: String,
    /// What is wrong, and the option that would fix it.
    pub reason: String,
}

impl std::fmt::Display for NonPhysicalBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "'{}': {}", self.link, self.reason)
    }
}

/// Principal moments, ascending, and the axes (columns) they are about.
fn principal(rotational: &Matrix3<f64>) -> ([f64; 3], Matrix3<f64>) {
    let eigen = SymmetricEigen::new(*rotational);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let moments = order.map(|i| eigen.eigenvalues[i]);
    let axes = Matrix3::from_columns(&order.map(|i| eigen.eigenvectors.column(i).into_owned()));
    (moments, axes)
}

fn from_principal(moments: [f64; 3], axes: &Matrix3<f64>) -> Matrix3<f64> {
    axes * Matrix3::from_diagonal(&Vector3::from(moments)) * axes.transpose()
}

/// What is wrong with a body's mass properties, if anything.
fn defect(inertia: &Inertia) -> Option<String> {
    if !(inertia.mass.is_finite() && inertia.mass > 0.0) {
        return Some(format!(
            "mass {} kg (a moving body needs mass > 0: `bound_mass`, or \
             `inertia_from_geometry` from its shapes)",
            inertia.mass
        ));
    }
    let (m, _) = principal(&inertia.rotational);
    if m[0] <= 0.0 {
        return Some(format!(
            "principal moments [{:.3e}, {:.3e}, {:.3e}] kg·m² (a moving body needs them > 0: \
             `bound_inertia`)",
            m[0], m[1], m[2]
        ));
    }
    if m[0] + m[1] < m[2] * (1.0 - TRIANGLE_RELATIVE) {
        return Some(format!(
            "principal moments [{:.3e}, {:.3e}, {:.3e}] kg·m² break the triangle inequality \
             I1 + I2 >= I3 (no rigid body has them: `balance_inertia`)",
            m[0], m[1], m[2]
        ));
    }
    None
}

/// The inertia of a solid primitive of `density` about its centre, in its own axes, with its
/// mass; `None` for a mesh.
fn solid(geometry: &Geometry, density: f64) -> Option<(f64, Matrix3<f64>)> {
    use std::f64::consts::PI;
    let diag = |x: f64, y: f64, z: f64| Matrix3::from_diagonal(&Vector3::new(x, y, z));
    match *geometry {
        Geometry::Box { size } => {
            let m = density * size.x * size.y * size.z;
            let (x2, y2, z2) = (size.x * size.x, size.y * size.y, size.z * size.z);
            Some((
                m,
                diag(
                    m * (y2 + z2) / 12.0,
                    m * (x2 + z2) / 12.0,
                    m * (x2 + y2) / 12.0,
                ),
            ))
        }
        Geometry::Cylinder { radius, length } => {
            let m = density * PI * radius * radius * length;
            let side = m * (3.0 * radius * radius + length * length) / 12.0;
            Some((m, diag(side, side, m * radius * radius / 2.0)))
        }
        Geometry::Sphere { radius } => {
            let m = density * 4.0 / 3.0 * PI * radius.powi(3);
            let i = 0.4 * m * radius * radius;
            Some((m, diag(i, i, i)))
        }
        Geometry::Capsule { radius, length } => {
            // A cylinder and two hemispheres whose centres of mass sit 3r/8 from the cylinder's
            // ends (parallel-axis theorem).
            let (r, h) = (radius, length);
            let mc = density * PI * r * r * h;
            let ms = density * 4.0 / 3.0 * PI * r.powi(3);
            let axial = mc * r * r / 2.0 + ms * 0.4 * r * r;
            let d = h / 2.0 + 3.0 * r / 8.0;
            let hemi_own = ms * (0.4 * r * r - (3.0 * r / 8.0).powi(2));
            let side = mc * (3.0 * r * r + h * h) / 12.0 + hemi_own + ms * d * d;
            Some((mc + ms, diag(side, side, axial)))
        }
        Geometry::Mesh { .. } => None,
    }
}

/// The mass properties of a body's shapes (collision, else visual) at `density`, in the body
/// frame; `None` when it has no shape or a mesh among them.
fn from_geometry(model: &RobotModel, body: usize, density: f64) -> Option<Inertia> {
    let mut total = Inertia::zero();
    let mut shapes = 0;
    for link in model.links().iter().filter(|l| l.body == body) {
        let list = if link.collisions.is_empty() {
            &link.visuals
        } else {
            &link.collisions
        };
        for shape in list {
            let (mass, own) = solid(&shape.geometry, density)?;
            let pose: Se3 = link.placement.compose(&shape.origin);
            let part = Inertia::new(
                mass,
                pose.translation,
                pose.rotation * own * pose.rotation.transpose(),
            );
            total = total.combine(&part);
            shapes += 1;
        }
    }
    (shapes > 0 && total.mass > 0.0).then_some(total)
}

impl MassPolicy {
    /// Checks and, as the options say, fixes every moving body of `model` (every body but a
    /// fixed root). Returns the changes made, or every body still unfit.
    pub fn apply(&self, model: &mut RobotModel) -> Result<Vec<MassChange>, SimError> {
        self.check()?;
        let fixed_root = model.base() == BaseJoint::Fixed;
        let mut changes = Vec::new();
        let mut unfit = Vec::new();
        for b in 0..model.bodies().len() {
            if b == 0 && fixed_root {
                continue;
            }
            let link = model.links()[model.bodies()[b].link].name.clone();
            let mut inertia = model.bodies()[b].inertia;
            let change = |option: &str, detail: String| MassChange {
                link: link.clone(),
                option: option.into(),
                detail,
            };
            if defect(&inertia).is_none() {
                continue;
            }
            if let Some(density) = self.inertia_from_geometry {
                if inertia.mass <= 0.0 {
                    if let Some(from_shapes) = from_geometry(model, b, density) {
                        changes.push(change(
                            "inertia_from_geometry",
                            format!(
                                "mass 0 → {:.4} kg from its shapes at {density} kg/m³",
                                from_shapes.mass
                            ),
                        ));
                        inertia = from_shapes;
                    }
                }
            }
            if self.balance_inertia && inertia.mass > 0.0 {
                let (m, axes) = principal(&inertia.rotational);
                if m[0] + m[1] < m[2] * (1.0 - TRIANGLE_RELATIVE) {
                    let mean = (m[0] + m[1] + m[2]) / 3.0;
                    inertia.rotational = from_principal([mean; 3], &axes);
                    changes.push(change(
                        "balance_inertia",
                        format!(
                            "principal moments [{:.3e}, {:.3e}, {:.3e}] → {mean:.3e} kg·m² each",
                            m[0], m[1], m[2]
                        ),
                    ));
                }
            }
            if let Some(min) = self.bound_mass {
                if inertia.mass.is_nan() || inertia.mass < min {
                    changes.push(change(
                        "bound_mass",
                        format!("mass {} → {min} kg", inertia.mass),
                    ));
                    inertia.mass = min;
                }
            }
            if let Some(min) = self.bound_inertia {
                let (m, axes) = principal(&inertia.rotational);
                if m.iter().any(|&x| x.is_nan() || x < min) {
                    let raised = m.map(|x| if x >= min { x } else { min });
                    inertia.rotational = from_principal(raised, &axes);
                    changes.push(change(
                        "bound_inertia",
                        format!(
                            "principal moments [{:.3e}, {:.3e}, {:.3e}] → [{:.3e}, {:.3e}, {:.3e}] kg·m²",
                            m[0], m[1], m[2], raised[0], raised[1], raised[2]
                        ),
                    ));
                }
            }
            match defect(&inertia) {
                Some(reason) => unfit.push(NonPhysicalBody { link, reason }),
                None => model.set_body_inertia(b, inertia),
            }
        }
        if unfit.is_empty() {
            Ok(changes)
        } else {
            Err(SimError::NonPhysical { bodies: unfit })
        }
    }

    /// The options' own values: positive and finite.
    fn check(&self) -> Result<(), SimError> {
        let options = [
            ("inertia_from_geometry", self.inertia_from_geometry),
            ("bound_mass", self.bound_mass),
            ("bound_inertia", self.bound_inertia),
        ];
        for (name, value) in options {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0) {
                    return Err(SimError::InvalidSpec {
                        detail: format!("mass_policy.{name} = {v}; expected a positive value"),
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{LoadOptions, RobotModel};

    fn model(urdf: &str) -> RobotModel {
        RobotModel::from_urdf_str_with(urdf, BaseJoint::Fixed, LoadOptions::lenient())
            .unwrap()
            .0
    }

    /// base → (revolute) arm → (revolute) hand; the hand valid, the arm as given (a massless
    /// arm loads: the hand beyond it carries mass).
    fn arm(inertial: &str, shapes: &str) -> String {
        format!(
            r#"<robot name="r"><link name="base"/>
            <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
              <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="5" velocity="5"/></joint>
            <link name="arm">{inertial}{shapes}</link>
            <joint name="wrist" type="revolute"><parent link="arm"/><child link="hand"/>
              <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="5" velocity="5"/></joint>
            <link name="hand"><inertial><mass value="0.5"/>
              <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
            </robot>"#
        )
    }

    #[test]
    fn a_valid_body_is_left_alone() {
        let mut m = model(&arm(
            r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#,
            "",
        ));
        let before = m.bodies()[1].inertia;
        assert!(MassPolicy::default().apply(&mut m).unwrap().is_empty());
        assert_eq!(m.bodies()[1].inertia, before);
    }

    #[test]
    fn triangle_inequality_refused_then_balanced() {
        let urdf = arm(
            r#"<inertial><mass value="1"/><inertia ixx="0.001" iyy="0.001" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#,
            "",
        );
        let mut m = model(&urdf);
        match MassPolicy::default().apply(&mut m) {
            Err(SimError::NonPhysical { bodies }) => {
                assert_eq!(bodies.len(), 1);
                assert_eq!(bodies[0].link, "arm");
                assert!(
                    bodies[0].reason.contains("balance_inertia"),
                    "{}",
                    bodies[0]
                );
            }
            other => panic!("{other:?}"),
        }
        let policy = MassPolicy {
            balance_inertia: true,
            ..MassPolicy::default()
        };
        let changes = policy.apply(&mut m).unwrap();
        assert_eq!(changes.len(), 1);
        let i = m.bodies()[1].inertia.rotational;
        assert!((i[(0, 0)] - 0.004).abs() < 1e-12 && (i[(2, 2)] - 0.004).abs() < 1e-12);
        // Mass and centre of mass are untouched.
        assert_eq!(m.bodies()[1].inertia.mass, 1.0);
    }

    /// The regression this guards: the backends build their bodies from the links' inertials
    /// (`DynamicsParams::body_inertias`), so a fix that reached only the body was lost and a
    /// robot the policy had fixed was refused at `run` though `check` passed.
    #[test]
    fn a_fixed_body_reaches_the_links_it_is_built_from() {
        // The arm is massless with a sensor fixed to it that is a point mass: the body is a point
        // mass (singular), and the policy's fix must land on the arm's own link and leave the
        // sensor's inertial as it is.
        let urdf = arm("", "").replace(
            "</robot>",
            r#"<joint name="sensor_mount" type="fixed"><parent link="arm"/><child link="sensor"/>
              <origin xyz="0.05 0 -0.1" rpy="0.3 0 0"/></joint>
            <link name="sensor"><inertial><origin xyz="0.01 0 0"/><mass value="0.2"/>
              <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
            </robot>"#,
        );
        let mut m = model(&urdf);
        let sensor = m.link_id("sensor").unwrap();
        let sensor_before = m.links()[sensor].inertial;
        let policy = MassPolicy {
            bound_mass: Some(0.05),
            bound_inertia: Some(1e-4),
            ..MassPolicy::default()
        };
        assert!(!policy.apply(&mut m).unwrap().is_empty());
        let body = m.bodies()[1].inertia;
        assert!(body.mass >= 0.05 && defect(&body).is_none());
        let links = (0..m.links().len())
            .filter(|&l| m.links()[l].body == 1)
            .map(|l| {
                let link = &m.links()[l];
                link.placement.act_inertia(&link.inertial.in_link_frame())
            })
            .fold(Inertia::zero(), |a, b| a.combine(&b));
        assert!((links.mass - body.mass).abs() < 1e-12, "{links:?} {body:?}");
        assert!((links.com - body.com).norm() < 1e-12, "{links:?} {body:?}");
        assert!(
            (links.rotational - body.rotational).norm() < 1e-12,
            "{links:?} {body:?}"
        );
        assert_eq!(m.links()[sensor].inertial, sensor_before);
    }

    #[test]
    fn inertia_from_geometry_matches_the_solid_box() {
        let mut m = model(&arm(
            "",
            r#"<collision><origin xyz="0 0 -0.1"/><geometry><box size="0.1 0.2 0.4"/></geometry></collision>"#,
        ));
        let policy = MassPolicy {
            inertia_from_geometry: Some(1000.0),
            ..MassPolicy::default()
        };
        let changes = policy.apply(&mut m).unwrap();
        assert_eq!(changes[0].option, "inertia_from_geometry");
        let i = m.bodies()[1].inertia;
        let mass = 1000.0 * 0.1 * 0.2 * 0.4;
        assert!((i.mass - mass).abs() < 1e-12);
        assert!((i.com - Vector3::new(0.0, 0.0, -0.1)).norm() < 1e-12);
        assert!((i.rotational[(0, 0)] - mass * (0.04 + 0.16) / 12.0).abs() < 1e-12);
        assert!((i.rotational[(2, 2)] - mass * (0.01 + 0.04) / 12.0).abs() < 1e-12);
    }

    #[test]
    fn capsule_inertia_is_between_its_cylinder_and_its_bounding_cylinder() {
        let (r, h, rho) = (0.05, 0.3, 1000.0);
        let (m, i) = solid(
            &Geometry::Capsule {
                radius: r,
                length: h,
            },
            rho,
        )
        .unwrap();
        let (mc, ic) = solid(
            &Geometry::Cylinder {
                radius: r,
                length: h,
            },
            rho,
        )
        .unwrap();
        let (mb, ib) = solid(
            &Geometry::Cylinder {
                radius: r,
                length: h + 2.0 * r,
            },
            rho,
        )
        .unwrap();
        assert!(mc < m && m < mb);
        assert!(ic[(0, 0)] < i[(0, 0)] && i[(0, 0)] < ib[(0, 0)]);
        assert!(ic[(2, 2)] < i[(2, 2)] && i[(2, 2)] < ib[(2, 2)]);
    }

    #[test]
    fn a_mesh_only_body_stays_refused_and_says_why() {
        let mut m = model(&arm(
            "",
            r#"<collision><geometry><mesh filename="arm.stl"/></geometry></collision>"#,
        ));
        let policy = MassPolicy {
            inertia_from_geometry: Some(1000.0),
            ..MassPolicy::default()
        };
        let err = policy.apply(&mut m).unwrap_err().to_string();
        assert!(err.contains("'arm'") && err.contains("bound_mass"), "{err}");
    }

    #[test]
    fn bad_option_values_are_refused() {
        let mut m = model(&arm("", ""));
        let policy = MassPolicy {
            bound_mass: Some(f64::NAN),
            ..MassPolicy::default()
        };
        assert!(matches!(
            policy.apply(&mut m),
            Err(SimError::InvalidSpec { .. })
        ));
    }
}
