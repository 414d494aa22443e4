//! Rigid-body dynamics: inverse dynamics (RNEA), the mass matrix (CRBA) and forward dynamics
//! (ABA), Featherstone's algorithms as pinocchio implements them: RNEA and ABA in body-local
//! coordinates, CRBA in world axes (pinocchio's `Convention::WORLD`).
//!
//! The equation of motion is `M(q) a + b(q, v) = τ`, with `b` the Coriolis, centrifugal and
//! gravity terms; for a floating base the first six rows of `τ` are the wrench on the base
//! (`[force; moment]` in the base frame), zero when nothing but gravity acts on it.
//!
//! Mimic joints: `q`, `v`, `a` and `τ` hold only independent DoF; a mimic joint's torque is
//! mapped onto its source joint (`τ_source += multiplier · τ_mimic`), the mass matrix is the
//! projected `Gᵀ M G`, and forward dynamics solves with it (a dense Cholesky solve instead of
//! ABA's recursion).
//!
//! # Example
//! ```
//! use signbot_core::dynamics;
//! use signbot_core::model::{BaseJoint, RobotModel};
//! // A 1 kg point-like bob 0.5 m below a hinge about y.
//! let model = RobotModel::from_urdf_str(r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="bob"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
//!     <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>
//! </robot>"#, BaseJoint::Fixed)?;
//! let mut data = model.data();
//! // Horizontal (q = π/2): gravity's moment is m g l = 4.905 N·m.
//! let g = dynamics::gravity_torques(&model, &mut data, &[std::f64::consts::FRAC_PI_2])?;
//! assert!((g[0].abs() - 4.905).abs() < 1e-9);
//! // Holding that torque, the pendulum does not accelerate.
//! let tau = [g[0]];
//! let a = dynamics::aba(&model, &mut data, &[std::f64::consts::FRAC_PI_2], &[0.0], &tau)?;
//! assert!(a[0].abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use nalgebra::{DVector, Matrix6, Vector3, Vector6};

use crate::kinematics::{check_vector, propagate_velocity, subspace, update_placements};
use crate::model::{BodyMotion, ModelData, RobotModel, StateError};
use crate::spatial::{Force, Motion, OriginInertia};

/// The acceleration the root "feels" from gravity, in its own frame.
fn root_acceleration(model: &RobotModel, data: &ModelData) -> Motion {
    let g = Motion::new(-model.gravity(), Vector3::zeros());
    data.parent_m_body[0].act_inv_motion(&g)
}

/// Inverse dynamics (recursive Newton–Euler): `τ = M(q) a + b(q, v)`.
pub fn rnea<'d>(
    model: &RobotModel,
    data: &'d mut ModelData,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<&'d DVector<f64>, StateError> {
    update_placements(model, data, q)?;
    check_vector("v", v, model.nv())?;
    check_vector("a", a, model.nv())?;
    rnea_pass(model, data, v, Some(a));
    Ok(&data.tau)
}

/// The generalized gravity `g(q)`: the joint torques that hold the robot still.
pub fn gravity_torques<'d>(
    model: &RobotModel,
    data: &'d mut ModelData,
    q: &[f64],
) -> Result<&'d DVector<f64>, StateError> {
    update_placements(model, data, q)?;
    let zero = vec![0.0; model.nv()];
    rnea_pass(model, data, &zero, None);
    Ok(&data.tau)
}

/// The nonlinear effects `b(q, v)` (Coriolis, centrifugal, gravity): RNEA with `a = 0`.
pub fn nonlinear_effects<'d>(
    model: &RobotModel,
    data: &'d mut ModelData,
    q: &[f64],
    v: &[f64],
) -> Result<&'d DVector<f64>, StateError> {
    update_placements(model, data, q)?;
    check_vector("v", v, model.nv())?;
    rnea_pass(model, data, v, None);
    Ok(&data.tau)
}

/// RNEA on current placements; `a = None` means zero acceleration.
fn rnea_pass(model: &RobotModel, data: &mut ModelData, v: &[f64], a: Option<&[f64]>) {
    let bodies = model.bodies();
    let vo = model.v_offset();
    let floating = model.is_floating();
    let root_a = root_acceleration(model, data);
    if floating {
        data.velocity[0] = Motion::new(
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        );
        data.acceleration[0] = match a {
            Some(a) => {
                root_a
                    + Motion::new(
                        Vector3::new(a[0], a[1], a[2]),
                        Vector3::new(a[3], a[4], a[5]),
                    )
            }
            None => root_a,
        };
        let inertia = &bodies[0].inertia;
        data.force[0] = inertia.mul_motion(&data.acceleration[0])
            + data.velocity[0].cross_force(&inertia.mul_motion(&data.velocity[0]));
    } else {
        data.velocity[0] = Motion::zero();
        data.acceleration[0] = root_a;
    }
    for (i, body) in bodies.iter().enumerate().skip(1) {
        let parent = body.parent.expect("non-root body has a parent");
        let s = subspace(&body.motion);
        let x = &data.parent_m_body[i];
        let vj = s * (body.multiplier * v[vo + body.dof]);
        let vel = x.act_inv_motion(&data.velocity[parent]) + vj;
        let mut acc = x.act_inv_motion(&data.acceleration[parent]) + vel.cross_motion(&vj);
        if let Some(a) = a {
            acc += s * (body.multiplier * a[vo + body.dof]);
        }
        let inertia = &body.inertia;
        data.force[i] = inertia.mul_motion(&acc) + vel.cross_force(&inertia.mul_motion(&vel));
        data.velocity[i] = vel;
        data.acceleration[i] = acc;
    }
    data.tau.fill(0.0);
    for (i, body) in bodies.iter().enumerate().skip(1).rev() {
        let parent = body.parent.expect("non-root body has a parent");
        let f = data.force[i];
        data.tau[vo + body.dof] += body.multiplier * subspace(&body.motion).dot(&f);
        let fp = data.parent_m_body[i].act_force(&f);
        data.force[parent] += fp;
    }
    if floating {
        let f = data.force[0].to_vector();
        for k in 0..6 {
            data.tau[k] = f[k];
        }
    }
}

/// The joint-space mass matrix `M(q)` (composite rigid-body algorithm), nv × nv, symmetric.
pub fn crba<'d>(
    model: &RobotModel,
    data: &'d mut ModelData,
    q: &[f64],
) -> Result<&'d nalgebra::DMatrix<f64>, StateError> {
    update_placements(model, data, q)?;
    crba_pass(model, data);
    Ok(&data.mass_matrix)
}

/// CRBA in world axes (pinocchio's `Convention::WORLD`): composite inertias about the world
/// origin add up without transforms, and `M[j, i] = S_jᵀ F_i` needs no force transport along the
/// path from body `i` to its ancestor `j`. Placements must be current.
fn crba_pass(model: &RobotModel, data: &mut ModelData) {
    let bodies = model.bodies();
    let vo = model.v_offset();
    let nv = model.nv();
    let floating = model.is_floating();
    for (i, body) in bodies.iter().enumerate() {
        let pose = &data.world_m_body[i];
        data.composite[i] = OriginInertia::from_inertia(pose, &body.inertia);
        data.world_subspace[i] = pose.act_motion(&subspace(&body.motion)) * body.multiplier;
    }
    if data.mass_matrix.shape() != (nv, nv) {
        data.mass_matrix = nalgebra::DMatrix::zeros(nv, nv);
    }
    let m = data.mass_matrix.as_mut_slice();
    m.fill(0.0);
    let root = data.world_m_body[0];
    for (i, body) in bodies.iter().enumerate().skip(1).rev() {
        let s = data.world_subspace[i];
        let ci = vo + body.dof;
        let f = data.composite[i].mul_motion(&s);
        m[ci * nv + ci] += s.dot(&f);
        let mut p = body.parent.expect("non-root body has a parent");
        while p != 0 {
            let pb = &bodies[p];
            let cp = vo + pb.dof;
            let value = data.world_subspace[p].dot(&f);
            m[ci * nv + cp] += value;
            m[cp * nv + ci] += value;
            p = pb.parent.expect("non-root body has a parent");
        }
        if floating {
            // The base columns: the force in the root frame.
            let fr = root.act_inv_force(&f).to_vector();
            for k in 0..6 {
                m[ci * nv + k] += fr[k];
                m[k * nv + ci] += fr[k];
            }
        }
        let parent = body.parent.expect("non-root body has a parent");
        let c = data.composite[i];
        data.composite[parent] += c;
    }
    if floating {
        let base = data.composite[0].matrix_in(&root);
        data.mass_matrix.view_mut((0, 0), (6, 6)).copy_from(&base);
    }
}

/// Forward dynamics: the accelerations `a = M(q)⁻¹ (τ − b(q, v))` (articulated-body
/// algorithm; a Cholesky solve of the projected system when the model has mimic joints).
pub fn aba<'d>(
    model: &RobotModel,
    data: &'d mut ModelData,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, StateError> {
    update_placements(model, data, q)?;
    check_vector("v", v, model.nv())?;
    check_vector("tau", tau, model.nv())?;
    if model.has_mimic() {
        rnea_pass(model, data, v, None);
        crba_pass(model, data);
        let rhs = DVector::from_column_slice(tau) - &data.tau;
        let chol = data
            .mass_matrix
            .clone()
            .cholesky()
            .ok_or(StateError::SingularMassMatrix)?;
        data.ddq = chol.solve(&rhs);
        return Ok(&data.ddq);
    }
    aba_pass(model, data, v, tau)?;
    Ok(&data.ddq)
}

fn aba_pass(
    model: &RobotModel,
    data: &mut ModelData,
    v: &[f64],
    tau: &[f64],
) -> Result<(), StateError> {
    let bodies = model.bodies();
    let vo = model.v_offset();
    let floating = model.is_floating();
    propagate_velocity(model, data, v);
    // Pass 1: bias terms and rigid-body inertias.
    for (i, body) in bodies.iter().enumerate() {
        let inertia = &body.inertia;
        let vel = data.velocity[i];
        data.articulated[i] = inertia.to_matrix();
        data.bias_force[i] = vel.cross_force(&inertia.mul_motion(&vel));
        data.bias_acceleration[i] = if i == 0 {
            Motion::zero()
        } else {
            let vj = subspace(&body.motion) * (body.multiplier * v[vo + body.dof]);
            vel.cross_motion(&vj)
        };
    }
    // Pass 2: articulated inertias, leaves to root.
    for (i, body) in bodies.iter().enumerate().skip(1).rev() {
        let parent = body.parent.expect("non-root body has a parent");
        let ia = &data.articulated[i];
        let u = match body.motion {
            BodyMotion::Revolute(axis) => ia.fixed_view::<6, 3>(0, 3) * axis,
            BodyMotion::Prismatic(axis) => ia.fixed_view::<6, 3>(0, 0) * axis,
            BodyMotion::Root(_) => unreachable!("only body 0 is the root"),
        };
        let u_force = Force::from_vector(&u);
        let s = subspace(&body.motion);
        let d = s.dot(&u_force);
        let d_inv = 1.0 / d;
        let u_scalar = tau[vo + body.dof] - s.dot(&data.bias_force[i]);
        data.aba_u[i] = u_force;
        data.aba_d_inv[i] = d_inv;
        data.aba_u_scalar[i] = u_scalar;
        if parent == 0 && !floating {
            continue;
        }
        let ia_reduced: Matrix6<f64> = ia - u * u.transpose() * d_inv;
        let c = data.bias_acceleration[i].to_vector();
        let pa: Vector6<f64> =
            data.bias_force[i].to_vector() + ia_reduced * c + u * (u_scalar * d_inv);
        let x = data.parent_m_body[i];
        let moved = x.act_inertia_matrix(&ia_reduced);
        data.articulated[parent] += moved;
        let pf = x.act_force(&Force::from_vector(&pa));
        data.bias_force[parent] += pf;
    }
    // Pass 3: accelerations, root to leaves.
    let root_a = root_acceleration(model, data);
    if floating {
        let rhs = Vector6::from_column_slice(&tau[0..6])
            - data.bias_force[0].to_vector()
            - data.articulated[0] * root_a.to_vector();
        let chol = data.articulated[0]
            .cholesky()
            .ok_or(StateError::SingularMassMatrix)?;
        let base_acc = chol.solve(&rhs);
        for k in 0..6 {
            data.ddq[k] = base_acc[k];
        }
        data.acceleration[0] = root_a + Motion::from_vector(&base_acc);
    } else {
        data.acceleration[0] = root_a;
    }
    for (i, body) in bodies.iter().enumerate().skip(1) {
        let parent = body.parent.expect("non-root body has a parent");
        let a_prev = data.parent_m_body[i].act_inv_motion(&data.acceleration[parent])
            + data.bias_acceleration[i];
        let qdd = (data.aba_u_scalar[i] - a_prev.dot(&data.aba_u[i])) * data.aba_d_inv[i];
        data.ddq[vo + body.dof] = qdd;
        data.acceleration[i] = a_prev + subspace(&body.motion) * qdd;
    }
    Ok(())
}
