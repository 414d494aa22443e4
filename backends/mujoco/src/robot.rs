//! The robot as the backend sees it: the SDK model, the checked spec, and the mass properties of
//! every body (nominal, or changed by `set_dynamics`) in MuJoCo's terms.

use nalgebra::{UnitQuaternion, Vector3};
use signbot_core::model::RobotModel;
use signbot_core::sim::{principal_axes, Actuator, DynamicsParams, SimError, WorldSpec};
use signbot_core::spatial::{Inertia, Se3};

fn invalid(detail: impl Into<String>) -> SimError {
    SimError::InvalidSpec {
        detail: detail.into(),
    }
}

/// The world around the robot, from the spec (and later `set_dynamics`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Env {
    pub(crate) dt: f64,
    pub(crate) gravity: [f64; 3],
    pub(crate) ground: bool,
    pub(crate) friction: f64,
}

/// A body's mass properties in MuJoCo's terms (`<inertial pos quat mass diaginertia>`), body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MassProps {
    pub(crate) mass: f64,
    pub(crate) com: Vector3<f64>,
    /// Principal axes in the body frame.
    pub(crate) frame: UnitQuaternion<f64>,
    /// Principal moments about the centre of mass [kg·m²].
    pub(crate) principal: Vector3<f64>,
}

/// The checked spec and the model built from it.
#[derive(Debug, Clone)]
#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
pub(crate) struct Robot {
    pub(crate) model: RobotModel,
    pub(crate) actuators: Vec<Actuator>,
    /// Link index of each contact slot.
    pub(crate) contact_links: Vec<usize>,
    /// Contact slot of each link.
    pub(crate) contact_slot: Vec<Option<usize>>,
    /// Bodies moved by mimic joints.
    pub(crate) mimic_bodies: Vec<usize>,
    /// Each link's body and its pose in the body's frame.
    link_bodies: Vec<(usize, Se3)>,
    /// Where the URDF's collision meshes are.
    pub(crate) mesh_locator: signbot_core::model::mesh_path::MeshLocator,
}

impl Robot {
    /// Checks the spec and builds the model (everything MuJoCo would otherwise trip over).
    pub(crate) fn from_spec(spec: &WorldSpec) -> Result<(Self, Env), SimError> {
        spec.check_environment()?;
        if let Some(g) = spec.ground.filter(|g| g.restitution != 0.0) {
            return Err(SimError::Unsupported {
                backend: crate::NAME.into(),
                what: format!(
                    "ground restitution {} (MuJoCo's soft contacts have no coefficient of \
                     restitution: a spring-damper contact bounces far less than its damping \
                     ratio suggests; use restitution 0)",
                    g.restitution
                ),
            });
        }
        let friction = spec.ground_friction();
        let signbot_core::sim::ResolvedSpec {
            model,
            contact_links,
            contact_slot,
            ..
        } = spec.resolve()?;
        let dof = model.dof();
        let mut dof_body = vec![usize::MAX; dof];
        let mut mimic_bodies = Vec::new();
        for (b, body) in model.bodies().iter().enumerate().skip(1) {
            match body.joint.and_then(|j| model.joints()[j].dof) {
                Some(d) => dof_body[d] = b,
                None => mimic_bodies.push(b),
            }
        }
        if let Some(d) = dof_body.iter().position(|&b| b == usize::MAX) {
            return Err(invalid(format!("DoF {d} drives no body")));
        }
        let link_bodies = model
            .links()
            .iter()
            .map(|l| (l.body, l.placement))
            .collect();
        let env = Env {
            dt: spec.dt,
            gravity: spec.gravity,
            ground: spec.ground.is_some(),
            friction,
        };
        Ok((
            Self {
                model,
                actuators: spec.actuators.clone(),
                contact_links,
                contact_slot,
                mimic_bodies,
                link_bodies,
                mesh_locator: spec.mesh_locator.clone(),
            },
            env,
        ))
    }

    /// Whether body `b` moves (every body of a floating robot; all but the root of a fixed one).
    pub(crate) fn is_moving(&self, b: usize) -> bool {
        b > 0 || self.model.is_floating()
    }

    /// The name of a body (its own link's), as in the MJCF.
    pub(crate) fn body_name(&self, b: usize) -> &str {
        &self.model.links()[self.model.bodies()[b].link].name
    }

    /// The body inertias under `params` (link mass scales, added point masses).
    pub(crate) fn body_inertias(&self, params: &DynamicsParams) -> Result<Vec<Inertia>, SimError> {
        params.body_inertias(&self.model, &self.link_bodies, self.model.bodies().len())
    }

    /// MuJoCo's mass properties of every body; a moving body needs a positive mass.
    pub(crate) fn mass_props(&self, inertias: &[Inertia]) -> Result<Vec<MassProps>, SimError> {
        inertias
            .iter()
            .enumerate()
            .map(|(b, inertia)| {
                if self.is_moving(b) && !(inertia.mass.is_finite() && inertia.mass > 0.0) {
                    return Err(invalid(format!(
                        "body '{}' has mass {} kg; MuJoCo needs a positive mass on every moving \
                         body (give the link, or a link fixed to it, an <inertial>)",
                        self.body_name(b),
                        inertia.mass
                    )));
                }
                Ok(principal(inertia))
            })
            .collect()
    }
}

/// Principal axes and moments of an inertia (a proper rotation; moments clamped at 0).
pub(crate) fn principal(inertia: &Inertia) -> MassProps {
    let (frame, moments) = principal_axes(inertia);
    let rotation = nalgebra::Rotation3::from_matrix_unchecked(frame);
    MassProps {
        mass: inertia.mass,
        com: inertia.com,
        frame: UnitQuaternion::from_rotation_matrix(&rotation),
        principal: moments.map(|m| m.max(0.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn principal_axes_reproduce_the_tensor() {
        let r = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let d = Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.025));
        let tensor =
            r.to_rotation_matrix().matrix() * d * r.to_rotation_matrix().matrix().transpose();
        let m = principal(&Inertia::new(2.0, Vector3::new(0.1, 0.0, -0.2), tensor));
        let back = m.frame.to_rotation_matrix().matrix()
            * Matrix3::from_diagonal(&m.principal)
            * m.frame.to_rotation_matrix().matrix().transpose();
        assert!((back - tensor).norm() < 1e-15, "{back} vs {tensor}");
        assert!(m.frame.to_rotation_matrix().matrix().determinant() > 0.0);
    }
}
