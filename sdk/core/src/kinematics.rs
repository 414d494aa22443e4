//! Forward kinematics, frame Jacobians and the centre of mass.
//!
//! Every function takes the model, its [`ModelData`] workspace and the state, validates the state
//! (lengths, finiteness, a unit base quaternion) and writes its results into the workspace.
//!
//! # Example
//! ```
//! use signbot_core::kinematics::{self, ReferenceFrame};
//! use signbot_core::model::{BaseJoint, RobotModel};
//! let model = RobotModel::from_urdf_str(r#"<robot name="r">
//!   <link name="base"/>
//!   <link name="arm"><inertial><mass value="1"/>
//!     <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
//!   <link name="tip"/>
//!   <joint name="j" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
//!   <joint name="t" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="1 0 0"/></joint>
//! </robot>"#, BaseJoint::Fixed)?;
//! let mut data = model.data();
//! let tip = model.link_id("tip").unwrap();
//! kinematics::forward_kinematics(&model, &mut data, &[std::f64::consts::FRAC_PI_2])?;
//! let pose = kinematics::link_pose(&model, &data, tip);
//! assert!((pose.translation - nalgebra::Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
//! let j = kinematics::link_jacobian(&model, &mut data, &[0.0], tip, ReferenceFrame::LocalWorldAligned)?;
//! assert!((j[(1, 0)] - 1.0).abs() < 1e-12); // the tip moves along +y
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use nalgebra::{DMatrix, Quaternion, UnitQuaternion, Vector3};

use crate::model::{Body, BodyMotion, ModelData, RobotModel, StateError};
use crate::spatial::{rotate_about_axis, Motion, Se3};

/// Frame in which a Jacobian expresses the velocity (pinocchio's `ReferenceFrame`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// Spatial velocity at the world origin, in world axes.
    World,
    /// Velocity of the frame origin, in world axes.
    LocalWorldAligned,
    /// Velocity of the frame origin, in the frame's own axes.
    Local,
}

/// Tolerance on the base quaternion norm.
const UNIT_QUATERNION_TOLERANCE: f64 = 1e-6;

pub(crate) fn check_vector(
    what: &'static str,
    x: &[f64],
    expected: usize,
) -> Result<(), StateError> {
    if x.len() != expected {
        return Err(StateError::DimensionMismatch {
            what,
            expected,
            got: x.len(),
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(StateError::NonFinite { what, index, value });
    }
    Ok(())
}

/// The base pose from `q[0..7]` (position, quaternion xyzw).
pub(crate) fn base_pose(q: &[f64]) -> Result<Se3, StateError> {
    let quat = Quaternion::new(q[6], q[3], q[4], q[5]);
    let norm = quat.norm();
    if (norm - 1.0).abs() > UNIT_QUATERNION_TOLERANCE {
        return Err(StateError::NotUnitQuaternion { norm });
    }
    Ok(Se3::from_translation_quaternion(
        Vector3::new(q[0], q[1], q[2]),
        &UnitQuaternion::new_unchecked(quat / norm),
    ))
}

/// The motion subspace `S` of a 1-DoF body (unit joint velocity), in the body frame.
#[inline]
pub(crate) fn subspace(motion: &BodyMotion) -> Motion {
    match motion {
        BodyMotion::Revolute(axis) => Motion::new(Vector3::zeros(), *axis),
        BodyMotion::Prismatic(axis) => Motion::new(*axis, Vector3::zeros()),
        BodyMotion::Root(_) => Motion::zero(),
    }
}

/// Computes every body's pose in its parent and in the world. Validates `q`.
pub(crate) fn update_placements(
    model: &RobotModel,
    data: &mut ModelData,
    q: &[f64],
) -> Result<(), StateError> {
    let root = root_pose(model, q)?;
    data.parent_m_body[0] = root;
    data.world_m_body[0] = root;
    for (i, body) in model.bodies().iter().enumerate().skip(1) {
        update_body(model, data, q, i, body);
    }
    Ok(())
}

/// The root pose from `q` (identity for a fixed base), after checking `q`.
#[inline]
fn root_pose(model: &RobotModel, q: &[f64]) -> Result<Se3, StateError> {
    check_vector("q", q, model.nq())?;
    if model.is_floating() {
        base_pose(q)
    } else {
        Ok(Se3::identity())
    }
}

/// Places non-root body `i` in its parent and in the world (the parent must be placed).
#[inline]
fn update_body(model: &RobotModel, data: &mut ModelData, q: &[f64], i: usize, body: &Body) {
    let qi = body.multiplier * q[model.q_offset() + body.dof] + body.offset;
    data.body_q[i] = qi;
    let p = &body.placement;
    let local = match body.motion {
        BodyMotion::Revolute(axis) => {
            Se3::new(rotate_about_axis(&p.rotation, &axis, qi), p.translation)
        }
        BodyMotion::Prismatic(axis) => {
            Se3::new(p.rotation, p.translation + p.rotation * (axis * qi))
        }
        BodyMotion::Root(_) => unreachable!("only body 0 is the root"),
    };
    data.parent_m_body[i] = local;
    let parent = body.parent.expect("non-root body has a parent");
    data.world_m_body[i] = data.world_m_body[parent].compose(&local);
}

/// Places the bodies from the root to `last` only (left in `data.chain`, root first).
fn update_chain_placements(
    model: &RobotModel,
    data: &mut ModelData,
    q: &[f64],
    last: usize,
) -> Result<(), StateError> {
    let root = root_pose(model, q)?;
    data.parent_m_body[0] = root;
    data.world_m_body[0] = root;
    let bodies = model.bodies();
    data.chain.clear();
    let mut b = last;
    while let Some(parent) = bodies[b].parent {
        data.chain.push(b);
        b = parent;
    }
    data.chain.push(0);
    data.chain.reverse();
    for k in 1..data.chain.len() {
        let i = data.chain[k];
        update_body(model, data, q, i, &bodies[i]);
    }
    Ok(())
}

/// Forward kinematics: the world pose of every body (read them with [`ModelData::body_pose`] or
/// per link with [`link_pose`]).
pub fn forward_kinematics(
    model: &RobotModel,
    data: &mut ModelData,
    q: &[f64],
) -> Result<(), StateError> {
    update_placements(model, data, q)
}

/// Forward kinematics with velocities: poses and every body's spatial velocity (body frame).
pub fn forward_kinematics_with_velocity(
    model: &RobotModel,
    data: &mut ModelData,
    q: &[f64],
    v: &[f64],
) -> Result<(), StateError> {
    update_placements(model, data, q)?;
    check_vector("v", v, model.nv())?;
    propagate_velocity(model, data, v);
    Ok(())
}

/// Body velocities from `v` (placements must be current).
pub(crate) fn propagate_velocity(model: &RobotModel, data: &mut ModelData, v: &[f64]) {
    let v_offset = model.v_offset();
    data.velocity[0] = if model.is_floating() {
        Motion::new(
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )
    } else {
        Motion::zero()
    };
    for (i, body) in model.bodies().iter().enumerate().skip(1) {
        let parent = body.parent.expect("non-root body has a parent");
        let qd = body.multiplier * v[v_offset + body.dof];
        data.velocity[i] = data.parent_m_body[i].act_inv_motion(&data.velocity[parent])
            + subspace(&body.motion) * qd;
    }
}

/// World pose of link (frame) `link`, from the last forward kinematics.
pub fn link_pose(model: &RobotModel, data: &ModelData, link: usize) -> Se3 {
    let l = &model.links()[link];
    data.world_m_body[l.body].compose(&l.placement)
}

/// The Jacobian of link (frame) `link`: 6 × nv, rows `[linear; angular]`, such that `J v` is the
/// frame's velocity in `reference`.
///
/// Runs the forward kinematics of the bodies that carry the link (from the root to the link's
/// body) only, as pinocchio's `computeFrameJacobian` does: the world poses of other bodies in
/// `data` are left as they were; call [`forward_kinematics`] for all of them.
pub fn link_jacobian<'d>(
    model: &RobotModel,
    data: &'d mut ModelData,
    q: &[f64],
    link: usize,
    reference: ReferenceFrame,
) -> Result<&'d DMatrix<f64>, StateError> {
    if link >= model.links().len() {
        return Err(StateError::UnknownLink {
            index: link,
            count: model.links().len(),
        });
    }
    let frame_body = model.links()[link].body;
    update_chain_placements(model, data, q, frame_body)?;
    let v_offset = model.v_offset();
    let frame = link_pose(model, data, link);
    // A column as the world-frame motion `m` (velocity of the point at the world origin):
    // re-expressed at the frame origin (`+ ω × p`), and in the frame's axes for `Local`.
    let express = |m: Motion| -> Motion {
        match reference {
            ReferenceFrame::World => m,
            ReferenceFrame::LocalWorldAligned => {
                Motion::new(m.linear + m.angular.cross(&frame.translation), m.angular)
            }
            ReferenceFrame::Local => {
                let rt = frame.rotation.transpose();
                Motion::new(
                    rt * (m.linear + m.angular.cross(&frame.translation)),
                    rt * m.angular,
                )
            }
        }
    };
    let jac = data.jacobian.as_mut_slice();
    jac.fill(0.0);
    let mut put = |col: usize, m: &Motion, scale: f64| {
        let c = &mut jac[6 * col..6 * col + 6];
        for r in 0..3 {
            c[r] += scale * m.linear[r];
            c[r + 3] += scale * m.angular[r];
        }
    };
    let bodies = model.bodies();
    for &b in &data.chain[1..] {
        let body = &bodies[b];
        let column = express(data.world_m_body[b].act_motion(&subspace(&body.motion)));
        put(v_offset + body.dof, &column, body.multiplier);
    }
    if model.is_floating() {
        let root = &data.world_m_body[0];
        for k in 0..3 {
            // Root-frame unit linear velocity along axis k, then unit angular velocity.
            let axis = root.rotation.column(k).into_owned();
            put(k, &express(Motion::new(axis, Vector3::zeros())), 1.0);
            let angular = Motion::new(root.translation.cross(&axis), axis);
            put(k + 3, &express(angular), 1.0);
        }
    }
    Ok(&data.jacobian)
}

/// Centre of mass of the moving bodies in the world \[m\] (a fixed base's root is not counted).
pub fn center_of_mass(
    model: &RobotModel,
    data: &mut ModelData,
    q: &[f64],
) -> Result<Vector3<f64>, StateError> {
    update_placements(model, data, q)?;
    let mut moment = Vector3::zeros();
    let mut mass = 0.0;
    for b in model.moving_bodies() {
        let i = &model.bodies()[b].inertia;
        moment += data.world_m_body[b].transform_point(&i.com) * i.mass;
        mass += i.mass;
    }
    data.com = moment / mass;
    Ok(data.com)
}

/// Jacobian of the centre of mass, 3 × nv (world axes); also updates [`ModelData::com`].
pub fn center_of_mass_jacobian<'d>(
    model: &RobotModel,
    data: &'d mut ModelData,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, StateError> {
    update_placements(model, data, q)?;
    let bodies = model.bodies();
    for (b, body) in bodies.iter().enumerate() {
        let i = &body.inertia;
        data.subtree_mass[b] = i.mass;
        data.subtree_moment[b] = data.world_m_body[b].transform_point(&i.com) * i.mass;
    }
    if !model.is_floating() {
        data.subtree_mass[0] = 0.0;
        data.subtree_moment[0] = Vector3::zeros();
    }
    for b in (1..bodies.len()).rev() {
        let parent = bodies[b].parent.expect("non-root body has a parent");
        data.subtree_mass[parent] += data.subtree_mass[b];
        let m = data.subtree_moment[b];
        data.subtree_moment[parent] += m;
    }
    let total = data.subtree_mass[0];
    data.com = data.subtree_moment[0] / total;
    let v_offset = model.v_offset();
    let jac = &mut data.com_jacobian;
    jac.fill(0.0);
    for (b, body) in bodies.iter().enumerate().skip(1) {
        let s = data.world_m_body[b].act_motion(&subspace(&body.motion));
        // Velocity of the subtree's centre of mass due to this joint, weighted by its mass share.
        let col = (s.linear * data.subtree_mass[b] + s.angular.cross(&data.subtree_moment[b]))
            * (body.multiplier / total);
        for r in 0..3 {
            jac[(r, v_offset + body.dof)] += col[r];
        }
    }
    if model.is_floating() {
        let root = &data.world_m_body[0];
        for k in 0..6 {
            let mut e = Motion::zero();
            if k < 3 {
                e.linear[k] = 1.0;
            } else {
                e.angular[k - 3] = 1.0;
            }
            let s = root.act_motion(&e);
            let col = (s.linear * total + s.angular.cross(&data.subtree_moment[0])) / total;
            for r in 0..3 {
                jac[(r, k)] = col[r];
            }
        }
    }
    Ok(&data.com_jacobian)
}
