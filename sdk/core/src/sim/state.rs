//! What a world reports after each step.

use nalgebra::{UnitQuaternion, Vector3};

/// Inertial measurement at the base (root link) frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Imu {
    /// Angular velocity in the base frame [rad/s].
    pub angular_velocity: [f64; 3],
    /// Specific force (acceleration minus gravity) in the base frame [m/s²]; +9.81 up at rest.
    pub linear_acceleration: [f64; 3],
    /// The unit gravity direction in the base frame ((0, 0, −1) when upright).
    pub projected_gravity: [f64; 3],
}

impl Imu {
    /// The reading of an IMU at the base (root link) frame: `angular_velocity` is the base's
    /// angular velocity in its own frame, `acceleration` the world acceleration of the base
    /// origin, `gravity` the world's gravity, and `orientation` the base's orientation in the
    /// world. The specific force is `Rᵀ (acceleration − gravity)` (+|g| up at rest), the projected
    /// gravity [`Imu::projected_gravity`].
    ///
    /// A backend computes it after each step from its own base state, e.g. with the base
    /// acceleration as the difference of the base's world velocity over the step.
    ///
    /// ```
    /// use nalgebra::{UnitQuaternion, Vector3};
    /// use signbot_core::sim::Imu;
    ///
    /// let g = Vector3::new(0.0, 0.0, -9.81);
    /// let upright = UnitQuaternion::identity();
    /// let imu = Imu::from_base_motion(&upright, &Vector3::zeros(), &Vector3::zeros(), &g);
    /// assert_eq!(imu.linear_acceleration, [0.0, 0.0, 9.81]);
    /// assert_eq!(imu.projected_gravity, [0.0, 0.0, -1.0]);
    /// ```
    pub fn from_base_motion(
        orientation: &UnitQuaternion<f64>,
        angular_velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
        gravity: &Vector3<f64>,
    ) -> Self {
        Self {
            angular_velocity: (*angular_velocity).into(),
            linear_acceleration: orientation
                .inverse_transform_vector(&(acceleration - gravity))
                .into(),
            projected_gravity: Self::projected_gravity(orientation, gravity),
        }
    }

    /// The unit direction of `gravity` (world frame) in the frame of a base at `orientation`:
    /// (0, 0, −1) when upright, and (0, 0, −1) as well when there is no gravity.
    pub fn projected_gravity(
        orientation: &UnitQuaternion<f64>,
        gravity: &Vector3<f64>,
    ) -> [f64; 3] {
        let local = orientation.inverse_transform_vector(gravity);
        let norm = local.norm();
        if norm > 0.0 {
            (local / norm).into()
        } else {
            [0.0, 0.0, -1.0]
        }
    }
}

/// The robot's state in a world.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotState {
    /// Simulated time \[s\].
    pub time: f64,
    /// Configuration (nq; floating base `[x y z qx qy qz qw, joints]`, quaternion xyzw).
    pub q: Vec<f64>,
    /// Velocity (nv; floating base `[v_lin, ω]` in the base frame, then joint rates).
    pub v: Vec<f64>,
    /// Torques applied in the last step, per DoF [N·m or N].
    pub tau: Vec<f64>,
    /// Base position in the world \[m\].
    pub base_position: [f64; 3],
    /// Base orientation in the world, quaternion **xyzw**.
    pub base_orientation_xyzw: [f64; 4],
    /// Base linear velocity in the world frame [m/s].
    pub base_linear_velocity: [f64; 3],
    /// Base angular velocity in the world frame [rad/s].
    pub base_angular_velocity: [f64; 3],
    /// The IMU at the base.
    pub imu: Imu,
    /// Net contact force on each of the spec's contact links, world frame \[N\].
    pub contact_forces: Vec<[f64; 3]>,
}

impl RobotState {
    /// A zero state of the given sizes (upright base at the origin).
    pub fn zeros(nq: usize, nv: usize, dof: usize, contacts: usize) -> Self {
        Self {
            time: 0.0,
            q: vec![0.0; nq],
            v: vec![0.0; nv],
            tau: vec![0.0; dof],
            base_position: [0.0; 3],
            base_orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            base_linear_velocity: [0.0; 3],
            base_angular_velocity: [0.0; 3],
            imu: Imu {
                projected_gravity: [0.0, 0.0, -1.0],
                ..Imu::default()
            },
            contact_forces: vec![[0.0; 3]; contacts],
        }
    }

    /// The joint positions (the last `dof` entries of q).
    pub fn joint_positions(&self) -> &[f64] {
        &self.q[self.q.len() - self.tau.len()..]
    }

    /// The joint velocities (the last `dof` entries of v).
    pub fn joint_velocities(&self) -> &[f64] {
        &self.v[self.v.len() - self.tau.len()..]
    }

    /// The base orientation as a unit quaternion.
    pub fn base_orientation(&self) -> UnitQuaternion<f64> {
        let [x, y, z, w] = self.base_orientation_xyzw;
        UnitQuaternion::new_normalize(nalgebra::Quaternion::new(w, x, y, z))
    }

    /// Base linear velocity in the base frame [m/s].
    pub fn base_linear_velocity_local(&self) -> Vector3<f64> {
        self.base_orientation()
            .inverse_transform_vector(&Vector3::from(self.base_linear_velocity))
    }

    /// Base angular velocity in the base frame [rad/s].
    pub fn base_angular_velocity_local(&self) -> Vector3<f64> {
        self.base_orientation()
            .inverse_transform_vector(&Vector3::from(self.base_angular_velocity))
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        let all = |s: &[f64]| s.iter().all(|x| x.is_finite());
        all(&self.q)
            && all(&self.v)
            && all(&self.tau)
            && all(&self.imu.linear_acceleration)
            && self.contact_forces.iter().all(|f| all(f))
    }
}
