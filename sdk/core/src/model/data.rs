//! The preallocated workspace of the kinematics and dynamics algorithms.

use nalgebra::{DMatrix, DVector, Matrix6, Vector3};

use super::RobotModel;
use crate::spatial::{Force, Motion, OriginInertia, Se3};

/// Scratch and results of the algorithms for one [`RobotModel`] (like pinocchio's `Data`).
///
/// Create it once with [`RobotModel::data`] and reuse it: the algorithms allocate nothing (the
/// mimic-joint forward dynamics excepted) but the nv × nv mass matrix, which the first call that
/// needs it ([`crate::dynamics::crba`], forward dynamics with mimic joints) allocates. Results stay valid until the next call that
/// overwrites them.
#[derive(Debug, Clone)]
pub struct ModelData {
    /// Joint position of each body (mimic couplings applied).
    pub(crate) body_q: Vec<f64>,
    /// Pose of each body in its parent body (`liMi`).
    pub(crate) parent_m_body: Vec<Se3>,
    /// Pose of each body in the world (`oMi`).
    pub(crate) world_m_body: Vec<Se3>,
    /// Spatial velocity of each body, in the body frame.
    pub(crate) velocity: Vec<Motion>,
    /// Spatial acceleration of each body (gravity included as a base acceleration), body frame.
    pub(crate) acceleration: Vec<Motion>,
    /// Net spatial force of each subtree, body frame.
    pub(crate) force: Vec<Force>,
    /// Composite rigid-body inertia of each subtree, world frame (CRBA).
    pub(crate) composite: Vec<OriginInertia>,
    /// Each body's motion subspace (times its mimic multiplier), world frame (CRBA).
    pub(crate) world_subspace: Vec<Motion>,
    /// Bodies from the root to a link's body, root first (link Jacobian).
    pub(crate) chain: Vec<usize>,
    /// Articulated-body inertia (ABA), body frame.
    pub(crate) articulated: Vec<Matrix6<f64>>,
    /// Articulated bias force (ABA), body frame.
    pub(crate) bias_force: Vec<Force>,
    /// Velocity-product acceleration `v × vJ` (ABA), body frame.
    pub(crate) bias_acceleration: Vec<Motion>,
    /// `U = IA S` (ABA).
    pub(crate) aba_u: Vec<Force>,
    /// `1 / (Sᵀ IA S)` (ABA).
    pub(crate) aba_d_inv: Vec<f64>,
    /// `τ − Sᵀ pA` (ABA).
    pub(crate) aba_u_scalar: Vec<f64>,
    /// Subtree mass (centre-of-mass Jacobian).
    pub(crate) subtree_mass: Vec<f64>,
    /// Subtree first mass moment `Σ m c` in the world (centre-of-mass Jacobian).
    pub(crate) subtree_moment: Vec<Vector3<f64>>,
    /// Joint torques (RNEA) or generalized gravity.
    pub(crate) tau: DVector<f64>,
    /// Generalized accelerations (ABA).
    pub(crate) ddq: DVector<f64>,
    /// Joint-space mass matrix (CRBA), nv × nv: allocated by the first call that needs it
    /// (0 × 0 before), since nv² grows fast (10,000 DoFs: 800 MB) and most uses never need it.
    pub(crate) mass_matrix: DMatrix<f64>,
    /// Frame Jacobian, 6 × nv.
    pub(crate) jacobian: DMatrix<f64>,
    /// Centre-of-mass Jacobian, 3 × nv.
    pub(crate) com_jacobian: DMatrix<f64>,
    /// Centre of mass in the world.
    pub(crate) com: Vector3<f64>,
}

impl ModelData {
    pub(crate) fn new(model: &RobotModel) -> Self {
        let nb = model.bodies().len();
        let nv = model.nv();
        Self {
            body_q: vec![0.0; nb],
            parent_m_body: vec![Se3::identity(); nb],
            world_m_body: vec![Se3::identity(); nb],
            velocity: vec![Motion::zero(); nb],
            acceleration: vec![Motion::zero(); nb],
            force: vec![Force::zero(); nb],
            composite: vec![OriginInertia::default(); nb],
            world_subspace: vec![Motion::zero(); nb],
            chain: Vec::with_capacity(nb),
            articulated: vec![Matrix6::zeros(); nb],
            bias_force: vec![Force::zero(); nb],
            bias_acceleration: vec![Motion::zero(); nb],
            aba_u: vec![Force::zero(); nb],
            aba_d_inv: vec![0.0; nb],
            aba_u_scalar: vec![0.0; nb],
            subtree_mass: vec![0.0; nb],
            subtree_moment: vec![Vector3::zeros(); nb],
            tau: DVector::zeros(nv),
            ddq: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(0, 0),
            jacobian: DMatrix::zeros(6, nv),
            com_jacobian: DMatrix::zeros(3, nv),
            com: Vector3::zeros(),
        }
    }

    /// Pose of body `body` in the world, after forward kinematics.
    pub fn body_pose(&self, body: usize) -> &Se3 {
        &self.world_m_body[body]
    }

    /// Spatial velocity of body `body` in its own frame, after RNEA, ABA or
    /// [`crate::kinematics::forward_kinematics_with_velocity`].
    pub fn body_velocity(&self, body: usize) -> &Motion {
        &self.velocity[body]
    }

    /// The last joint torques computed (RNEA, gravity).
    pub fn tau(&self) -> &DVector<f64> {
        &self.tau
    }

    /// The last generalized accelerations computed (ABA).
    pub fn ddq(&self) -> &DVector<f64> {
        &self.ddq
    }

    /// The last mass matrix computed (CRBA); 0 × 0 before the first.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }

    /// The last centre of mass computed.
    pub fn com(&self) -> &Vector3<f64> {
        &self.com
    }

    /// The last frame Jacobian computed, 6 × nv (angular rows last, as
    /// [`crate::kinematics::link_jacobian`] writes it).
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
    }
}
