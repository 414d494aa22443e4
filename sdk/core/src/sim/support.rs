//! Checks and conversions every backend needs, backend-independent: the configuration and link
//! pose buffer checks, the spec options meant for one backend, and principal axes of inertia for
//! engines that take mass properties that way.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde_json::{Map, Value};

use super::{check_input, Pose, SimError};
use crate::model::RobotModel;
use crate::spatial::Inertia;

/// Checks a configuration for `model` (a reset or initial state): `nq` finite values and, for a
/// floating base, a unit base quaternion (`q[3..7]`, xyzw, norm within 1e-6 of 1).
pub fn check_configuration(
    what: &'static str,
    q: &[f64],
    model: &RobotModel,
) -> Result<(), SimError> {
    check_input(what, q, model.nq())?;
    if model.is_floating() {
        let n = base_quaternion_norm(q);
        if (n - 1.0).abs() > 1e-6 {
            return Err(SimError::InvalidInput {
                what: what.into(),
                detail: format!("base quaternion q[3..7] (xyzw) has norm {n}, expected 1"),
            });
        }
    }
    Ok(())
}

/// [`check_configuration`], then the configuration with its base quaternion renormalized.
pub fn normalized_configuration(
    what: &'static str,
    q: &[f64],
    model: &RobotModel,
) -> Result<Vec<f64>, SimError> {
    check_configuration(what, q, model)?;
    let mut q = q.to_vec();
    if model.is_floating() {
        let n = base_quaternion_norm(&q);
        q[3..7].iter_mut().for_each(|c| *c /= n);
    }
    Ok(q)
}

fn base_quaternion_norm(q: &[f64]) -> f64 {
    (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt()
}

/// Checks that a buffer for [`World::link_poses`](super::World::link_poses) has one entry per
/// link (`links` = the model's link count, `dims().links`).
pub fn check_link_poses(out: &[Pose], links: usize) -> Result<(), SimError> {
    if out.len() == links {
        Ok(())
    } else {
        Err(SimError::InvalidInput {
            what: "link pose buffer".into(),
            detail: format!("has {} entries, the model has {links} links", out.len()),
        })
    }
}

/// The entries of a spec's `options` meant for the backend named `backend`, as `(key, bare key,
/// value)`: keys bare (`iterations`) or prefixed with the backend's name (`mujoco.iterations`,
/// bare key `iterations`). Keys prefixed with another name (`rapier.solver_iterations`) belong to
/// another backend and are skipped, so one spec can carry the options of several.
///
/// ```
/// use signbot_core::sim::backend_options;
///
/// let options = serde_json::json!({"iterations": 50, "mujoco.pd": "explicit", "rapier.ccd": true});
/// let mine: Vec<(&str, &str)> = backend_options(options.as_object().unwrap(), "mujoco")
///     .map(|(key, bare, _)| (key, bare))
///     .collect();
/// assert_eq!(mine, [("iterations", "iterations"), ("mujoco.pd", "pd")]);
/// ```
pub fn backend_options<'a>(
    options: &'a Map<String, Value>,
    backend: &'a str,
) -> impl Iterator<Item = (&'a str, &'a str, &'a Value)> + 'a {
    options
        .iter()
        .filter_map(move |(key, value)| match key.split_once('.') {
            Some((prefix, bare)) if prefix == backend => Some((key.as_str(), bare, value)),
            Some(_) => None,
            None => Some((key.as_str(), key.as_str(), value)),
        })
}

/// The principal axes and moments of an inertia's rotational part (about its centre of mass,
/// in its frame), for engines that take mass properties that way: `(axes, moments)` with the
/// axes as the columns of a proper rotation (determinant +1) and `axes · diag(moments) · axesᵀ`
/// the symmetrized tensor. The moments are not clamped: round-off can leave a point mass's
/// slightly negative.
pub fn principal_axes(inertia: &Inertia) -> (Matrix3<f64>, Vector3<f64>) {
    let sym = 0.5 * (inertia.rotational + inertia.rotational.transpose());
    let eigen = SymmetricEigen::new(sym);
    let mut axes = eigen.eigenvectors;
    let mut moments = eigen.eigenvalues;
    if axes.determinant() < 0.0 {
        axes.swap_columns(1, 2);
        moments.swap_rows(1, 2);
    }
    (axes, moments)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::BaseJoint;
    use nalgebra::UnitQuaternion;

    const BODY: &str = r#"<robot name="body"><link name="base"><inertial><mass value="2"/>
        <inertia ixx="0.1" iyy="0.2" izz="0.25" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;

    #[test]
    fn configurations_are_checked_and_renormalized() {
        let model = RobotModel::from_urdf_str(BODY, BaseJoint::Floating).unwrap();
        let mut q = vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 + 1e-7];
        let n = normalized_configuration("reset q", &q, &model).unwrap();
        assert!((n[6] - 1.0).abs() < 1e-15 && n[2] == 1.0);
        q[6] = 2.0;
        let e = check_configuration("reset q", &q, &model).unwrap_err();
        assert!(e.to_string().contains("norm 2"), "{e}");
        let e = check_configuration("reset q", &q[..6], &model).unwrap_err();
        assert!(e.to_string().contains("has 6 values"), "{e}");
    }

    #[test]
    fn link_pose_buffers_need_one_entry_per_link() {
        let out = vec![Pose::new(&Vector3::zeros(), &UnitQuaternion::identity()); 2];
        assert!(check_link_poses(&out, 2).is_ok());
        let e = check_link_poses(&out, 3).unwrap_err();
        assert!(e.to_string().contains("has 2 entries"), "{e}");
    }

    #[test]
    fn principal_axes_are_a_proper_rotation() {
        // Tensors R D Rᵀ for proper and improper R (a reflection gives the same tensor), and
        // a slightly asymmetric one (symmetrized).
        let d = Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.025));
        for (k, flip) in [(0.0, 1.0), (0.7, -1.0), (2.1, 1.0), (-1.3, -1.0)] {
            let r = UnitQuaternion::from_euler_angles(0.3 * k, -0.2, 1.1 * k).to_rotation_matrix();
            let r = r.matrix() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, flip));
            let mut tensor = r * d * r.transpose();
            tensor[(0, 1)] += 1e-12;
            let (axes, moments) = principal_axes(&Inertia::new(1.0, Vector3::zeros(), tensor));
            assert!((axes.determinant() - 1.0).abs() < 1e-12, "{axes}");
            let back = axes * Matrix3::from_diagonal(&moments) * axes.transpose();
            assert!((back - tensor).norm() < 1e-11, "{back} vs {tensor}");
        }
    }
}
