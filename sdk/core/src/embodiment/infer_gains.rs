//! PD gains from a robot's model, for a robot no one has tuned yet (issue 20, `embodiment new`).
//!
//! Each joint is treated as a second-order system about its axis: the inertia it moves with every
//! other joint locked is the diagonal of the joint-space mass matrix (CRBA), `I_j = S_jᵀ I^c_j
//! S_j`, the composite inertia of its subtree. A PD loop `τ = kp (q* − q) − kd q̇` on it has the
//! natural frequency `ω = √(kp / I_j)`; for a target bandwidth ω and critical damping,
//! `kp = I_j ω²` and `kd = 2 I_j ω`. Two bounds keep the guess usable:
//! - gravity: the subtree's weight at its farthest from the axis, `τ_g = m g⊥ r`, must not bend the
//!   joint more than [`GRAVITY_SAG`] (a finger that barely weighs would otherwise sag limply);
//! - effort: the joint must not need more than its effort limit before [`SATURATION_ERROR`] of
//!   error (stiffer than that, the torque clips and the loop is no longer linear).
//!
//! The gravity bound wins over the bandwidth, the effort bound over both (a motor cannot do more).

use nalgebra::Vector3;

use crate::dynamics::crba;
use crate::kinematics::{forward_kinematics, link_pose};
use crate::model::{JointKind, RobotModel};

use super::infer_chains::subtree_links;

/// Target closed-loop bandwidth \[Hz\]: signing's hand and arm motion lies below about 3 Hz
/// (fingerspelling at 5–6 letters per second is the fastest), so a few hertz of margin.
pub const BANDWIDTH_HZ: f64 = 5.0;

/// The steady-state error the subtree's own weight may cause at most \[rad or m\].
pub const GRAVITY_SAG: f64 = 0.05;

/// The error at which the stiffness reaches the joint's effort limit \[rad or m\].
pub const SATURATION_ERROR: f64 = 0.5;

/// The guessed gains of one DoF, with what they came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InferredGains {
    /// Stiffness \[N·m/rad or N/m\].
    pub kp: f64,
    /// Damping \[N·m·s/rad or N·s/m\].
    pub kd: f64,
    /// The reflected inertia `I_j` \[kg·m² or kg\].
    pub inertia: f64,
    /// The subtree's largest gravity torque `m g r` \[N·m or N\].
    pub gravity_torque: f64,
    /// Which bound set `kp`.
    pub bound: GainBound,
}

/// What decided a guessed stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainBound {
    /// The target bandwidth.
    Bandwidth,
    /// Holding the subtree's weight within [`GRAVITY_SAG`].
    Gravity,
    /// The effort limit at [`SATURATION_ERROR`].
    Effort,
}

impl GainBound {
    /// The bound's name, for a manifest comment.
    pub fn key(self) -> &'static str {
        match self {
            Self::Bandwidth => "bandwidth",
            Self::Gravity => "gravity",
            Self::Effort => "effort limit",
        }
    }
}

/// Gains for every DoF of `model` at configuration `q` (the default pose), in DoF order; `None`
/// when `q` does not fit the model.
///
/// # Example
/// ```
/// use signbot_core::embodiment::infer_gains::{infer_gains, BANDWIDTH_HZ};
/// use signbot_core::model::{BaseJoint, RobotModel};
///
/// // A 1 kg point mass 0.5 m from a hinge (I = 0.25 kg·m²).
/// let urdf = r#"<robot name="pendulum"><link name="base"/>
///   <joint name="hinge" type="revolute"><parent link="base"/><child link="bob"/>
///     <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1000" velocity="10"/></joint>
///   <link name="bob"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
///     <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
/// </robot>"#;
/// let model = RobotModel::from_urdf_str(urdf, BaseJoint::Fixed)?;
/// let g = infer_gains(&model, model.neutral_configuration().as_slice()).unwrap()[0];
/// let omega = 2.0 * std::f64::consts::PI * BANDWIDTH_HZ;
/// assert!((g.inertia - 0.25).abs() < 1e-5);
/// assert!((g.kp - 0.25 * omega * omega).abs() < 1e-2);
/// assert!((g.kd - 2.0 * 0.25 * omega).abs() < 1e-3);
/// # Ok::<(), signbot_core::model::ModelError>(())
/// ```
pub fn infer_gains(model: &RobotModel, q: &[f64]) -> Option<Vec<InferredGains>> {
    let mut data = model.data();
    let mass_matrix = crba(model, &mut data, q).ok()?.clone();
    forward_kinematics(model, &mut data, q).ok()?;
    let omega = 2.0 * std::f64::consts::PI * BANDWIDTH_HZ;
    let gravity = model.gravity().norm();
    let v0 = model.v_offset();
    // Each link's mass and world centre of mass, and which links each joint moves.
    let link_mass: Vec<(f64, Vector3<f64>)> = (0..model.links().len())
        .map(|l| {
            let link = &model.links()[l];
            let pose = link_pose(model, &data, l);
            (
                link.inertial.mass,
                pose.transform_point(&link.inertial.origin.translation),
            )
        })
        .collect();
    let mut out = Vec::with_capacity(model.dof());
    for (dof, &j) in model.dof_joints().iter().enumerate() {
        let joint = &model.joints()[j];
        let inertia = mass_matrix[(v0 + dof, v0 + dof)].max(0.0);
        // The joint's axis in the world, through the child link's origin.
        let child = link_pose(model, &data, joint.child_link);
        let axis = child.rotation * joint.axis;
        let (mut mass, mut moment) = (0.0, Vector3::zeros());
        for l in subtree_links(model, joint.child_link) {
            let (m, c) = link_mass[l];
            mass += m;
            moment += c * m;
        }
        let gravity_torque = if mass > 0.0 {
            match joint.kind {
                // Weight along a prismatic axis: at most all of it.
                JointKind::Prismatic => mass * gravity,
                // The weight's torque about the axis as the joint turns: at most the weight's
                // component across the axis times the centre of mass's distance from it (zero
                // for a vertical yaw axis).
                _ => {
                    let d = moment / mass - child.translation;
                    let r = (d - axis * axis.dot(&d)).norm();
                    let across = if gravity > 0.0 {
                        let g = model.gravity() / gravity;
                        (1.0 - axis.dot(&g).powi(2)).max(0.0).sqrt()
                    } else {
                        0.0
                    };
                    mass * gravity * across * r
                }
            }
        } else {
            0.0
        };
        let mut kp = inertia * omega * omega;
        let mut bound = GainBound::Bandwidth;
        if kp * GRAVITY_SAG < gravity_torque {
            kp = gravity_torque / GRAVITY_SAG;
            bound = GainBound::Gravity;
        }
        let effort = joint.limits.effort;
        if effort.is_finite() && kp * SATURATION_ERROR > effort {
            kp = effort / SATURATION_ERROR;
            bound = GainBound::Effort;
        }
        // Critical damping of the loop as it now is: kd = 2 √(kp I).
        let kd = 2.0 * (kp * inertia).sqrt();
        out.push(InferredGains {
            kp,
            kd,
            inertia,
            gravity_torque,
            bound,
        });
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::BaseJoint;

    fn arm(effort: f64, bob_mass: f64) -> RobotModel {
        RobotModel::from_urdf_str(
            &format!(
                r#"<robot name="r"><link name="base"/>
                <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
                  <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="{effort}" velocity="10"/></joint>
                <link name="upper"><inertial><origin xyz="0 0 -0.15"/><mass value="1"/>
                  <inertia ixx="0.002" iyy="0.002" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial></link>
                <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
                  <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="{effort}" velocity="10"/></joint>
                <link name="fore"><inertial><origin xyz="0.1 0 0"/><mass value="{bob_mass}"/>
                  <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
                </robot>"#
            ),
            BaseJoint::Fixed,
        )
        .unwrap()
    }

    #[test]
    fn the_shoulder_moves_the_whole_arm_and_the_elbow_its_forearm() {
        let m = arm(1e6, 0.5);
        let g = infer_gains(&m, &[0.0, 0.0]).unwrap();
        // Elbow: 0.5 kg at 0.1 m (+1e-6): I = 0.005 kg·m².
        assert!(
            (g[1].inertia - (0.5 * 0.01 + 1e-6)).abs() < 1e-9,
            "{:?}",
            g[1]
        );
        // Shoulder: the upper arm about its end plus the forearm mass at (0.1, 0, -0.3).
        let shoulder = 0.002 + 1.0 * 0.15 * 0.15 + 0.5 * (0.01 + 0.09) + 1e-6;
        assert!((g[0].inertia - shoulder).abs() < 1e-9, "{:?}", g[0]);
        // The shoulder by its bandwidth; the elbow's light forearm by its weight (next test).
        assert_eq!(g[0].bound, GainBound::Bandwidth);
        assert_eq!(g[1].bound, GainBound::Gravity);
        for x in &g {
            // Critically damped.
            assert!((x.kd * x.kd - 4.0 * x.kp * x.inertia).abs() < 1e-6 * x.kp * x.inertia);
        }
    }

    #[test]
    fn a_weak_motor_caps_the_stiffness_at_its_effort() {
        let g = infer_gains(&arm(2.0, 0.5), &[0.0, 0.0]).unwrap();
        assert_eq!(g[0].bound, GainBound::Effort);
        assert!((g[0].kp - 2.0 / SATURATION_ERROR).abs() < 1e-12);
    }

    #[test]
    fn a_vertical_axis_carries_no_weight() {
        let m = RobotModel::from_urdf_str(
            r#"<robot name="r"><link name="base"/>
            <joint name="yaw" type="revolute"><parent link="base"/><child link="arm"/>
              <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
            <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="2"/>
              <inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
            </robot>"#,
            BaseJoint::Fixed,
        )
        .unwrap();
        let g = infer_gains(&m, &[0.0]).unwrap()[0];
        assert!(g.gravity_torque.abs() < 1e-12, "{g:?}");
        assert_eq!(g.bound, GainBound::Bandwidth);
    }

    #[test]
    fn a_light_link_far_out_is_held_against_its_weight() {
        // A forearm whose inertia is all in a tiny tensor would get a floppy bandwidth stiffness
        // were its weight not counted: 0.5 kg · g · 0.1 m ≈ 0.49 N·m, at most 0.05 rad of sag.
        let m = arm(1e6, 0.5);
        let g = infer_gains(&m, &[0.0, 0.0]).unwrap();
        let g0 = m.gravity().norm();
        assert!(
            (g[1].gravity_torque - 0.5 * g0 * 0.1).abs() < 1e-9,
            "{:?}",
            g[1]
        );
        assert!(g[1].kp * GRAVITY_SAG >= g[1].gravity_torque - 1e-12);
    }
}
