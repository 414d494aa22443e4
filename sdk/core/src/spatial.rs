//! Spatial algebra: rigid transforms, spatial motion and force vectors, spatial inertias.
//!
//! Conventions (those of Featherstone and pinocchio):
//! - A spatial motion is `[linear; angular]` = `(v, ω)`, the velocity of the point at the frame
//!   origin and the angular velocity, both in the frame's axes.
//! - A spatial force is `[linear; angular]` = `(f, n)`, force and moment about the frame origin.
//! - [`Se3`] `a_m_b` is the pose of frame B in frame A: `p_a = R p_b + t`. `act` maps B
//!   quantities into A, `act_inv` maps A quantities into B.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// Skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation by `angle` about the unit `axis` (Rodrigues' formula).
#[inline]
pub fn axis_angle_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// `r · R(axis, angle)`, with the common case of a coordinate axis (±x, ±y, ±z) done as a mix of
/// two columns of `r` (12 products instead of Rodrigues' formula and a 3×3 product).
#[inline]
pub fn rotate_about_axis(r: &Matrix3<f64>, axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    // For axis k: columns (i, j) = the next two axes in cyclic order, and the sign of the axis.
    let (i, j, s) = match (axis.x, axis.y, axis.z) {
        (x, 0.0, 0.0) if x.abs() == 1.0 => (1, 2, s * x),
        (0.0, y, 0.0) if y.abs() == 1.0 => (2, 0, s * y),
        (0.0, 0.0, z) if z.abs() == 1.0 => (0, 1, s * z),
        _ => return r * axis_angle_rotation(axis, angle),
    };
    let (ri, rj) = (r.column(i).into_owned(), r.column(j).into_owned());
    let mut out = *r;
    out.set_column(i, &(ri * c + rj * s));
    out.set_column(j, &(rj * c - ri * s));
    out
}

/// URDF fixed-axis roll-pitch-yaw: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy_rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// A rigid transform (rotation matrix + translation), the pose of one frame in another.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use signbot_core::spatial::Se3;
/// let a_m_b = Se3::from_translation(Vector3::new(1.0, 0.0, 0.0));
/// assert_eq!(a_m_b.transform_point(&Vector3::zeros()), Vector3::new(1.0, 0.0, 0.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation of the child axes in the parent axes.
    pub rotation: Matrix3<f64>,
    /// Position of the child origin in the parent frame \[m\].
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A transform from its parts.
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation.
    #[inline]
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self::new(Matrix3::identity(), translation)
    }

    /// A transform from a URDF `<origin xyz rpy>`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(
            rpy_rotation(rpy[0], rpy[1], rpy[2]),
            Vector3::new(xyz[0], xyz[1], xyz[2]),
        )
    }

    /// A transform from a position and a unit quaternion.
    pub fn from_translation_quaternion(
        translation: Vector3<f64>,
        quaternion: &UnitQuaternion<f64>,
    ) -> Self {
        Self::new(quaternion.to_rotation_matrix().into_inner(), translation)
    }

    /// The rotation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_matrix(&self.rotation)
    }

    /// `self * other`: the pose of C in A from A←B and B←C.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// The inverse transform.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Maps a point given in the child frame into the parent frame.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Maps a child-frame motion into the parent frame.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        Motion {
            linear: self.rotation * m.linear + self.translation.cross(&angular),
            angular,
        }
    }

    /// Maps a parent-frame motion into the child frame.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion {
            linear: rt * (m.linear - self.translation.cross(&m.angular)),
            angular: rt * m.angular,
        }
    }

    /// Maps a child-frame force into the parent frame.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        Force {
            angular: self.rotation * f.angular + self.translation.cross(&linear),
            linear,
        }
    }

    /// Maps a parent-frame force into the child frame.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force {
            linear: rt * f.linear,
            angular: rt * (f.angular - self.translation.cross(&f.linear)),
        }
    }

    /// Maps a child-frame spatial inertia into the parent frame.
    #[inline]
    pub fn act_inertia(&self, inertia: &Inertia) -> Inertia {
        Inertia {
            mass: inertia.mass,
            com: self.transform_point(&inertia.com),
            rotational: self.rotation * inertia.rotational * self.rotation.transpose(),
        }
    }

    /// Maps a child-frame 6×6 spatial inertia matrix (`[linear; angular]` order) into the
    /// parent frame: `X* I X⁻¹`.
    pub fn act_inertia_matrix(&self, m: &Matrix6<f64>) -> Matrix6<f64> {
        let r = &self.rotation;
        let rt = r.transpose();
        let a: Matrix3<f64> = r * m.fixed_view::<3, 3>(0, 0) * rt;
        let b: Matrix3<f64> = r * m.fixed_view::<3, 3>(0, 3) * rt;
        let c: Matrix3<f64> = r * m.fixed_view::<3, 3>(3, 3) * rt;
        let p = skew(&self.translation);
        // [[1,0],[P,1]] [[A,B],[Bᵀ,C]] [[1,-P],[0,1]]
        let lower_left = p * a + b.transpose();
        let upper_right = b - a * p;
        let lower_right = p * b - lower_left * p + c;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&upper_right);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&lower_left);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&lower_right);
        out
    }
}

/// A spatial motion vector `(linear, angular)`: a twist or a spatial acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear part: velocity of the point at the frame origin \[m/s\].
    pub linear: Vector3<f64>,
    /// Angular part \[rad/s\].
    pub angular: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    /// A motion from its parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// As a 6-vector `[linear; angular]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// From a 6-vector `[linear; angular]`.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            linear: Vector3::new(v[0], v[1], v[2]),
            angular: Vector3::new(v[3], v[4], v[5]),
        }
    }

    /// Motion cross product `self × other` (the derivative of `other` in a frame moving with
    /// `self`).
    #[inline]
    pub fn cross_motion(&self, other: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&other.linear) + self.linear.cross(&other.angular),
            angular: self.angular.cross(&other.angular),
        }
    }

    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }

    /// Power pairing `self · f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion::new(self.linear + o.linear, self.angular + o.angular)
    }
}

impl std::ops::AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl std::ops::Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, s: f64) -> Motion {
        Motion::new(self.linear * s, self.angular * s)
    }
}

/// A spatial force vector `(linear, angular)`: a wrench about the frame origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Force \[N\].
    pub linear: Vector3<f64>,
    /// Moment about the frame origin \[N·m\].
    pub angular: Vector3<f64>,
}

impl Force {
    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    /// A force from its parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// As a 6-vector `[linear; angular]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// From a 6-vector `[linear; angular]`.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            linear: Vector3::new(v[0], v[1], v[2]),
            angular: Vector3::new(v[3], v[4], v[5]),
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force::new(self.linear + o.linear, self.angular + o.angular)
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl std::ops::SubAssign for Force {
    #[inline]
    fn sub_assign(&mut self, o: Force) {
        self.linear -= o.linear;
        self.angular -= o.angular;
    }
}

/// A rigid body's spatial inertia: mass, centre of mass and rotational inertia about the centre
/// of mass, all in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass \[kg\].
    pub mass: f64,
    /// Centre of mass in the body frame \[m\].
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the body axes \[kg·m²\].
    pub rotational: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// The inertia of nothing.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// An inertia from its parts.
    pub fn new(mass: f64, com: Vector3<f64>, rotational: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            rotational,
        }
    }

    /// The combined inertia of two bodies expressed in the same frame (parallel-axis theorem).
    pub fn combine(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            // Massless parts: their rotational inertias add (no parallel-axis term moves them).
            // A mass policy's bounded inertia on a massless link is one (`set_body_inertia`).
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                rotational: self.rotational + other.rotational,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |i: &Inertia| {
            let d = i.com - com;
            // Parallel axis: I + m (|d|² 1 − d dᵀ) = I − m [d]×².
            let s = skew(&d);
            i.rotational - s * s * i.mass
        };
        Inertia {
            mass,
            com,
            rotational: shift(self) + shift(other),
        }
    }

    /// `I · v`: the momentum of a body moving with spatial velocity `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let linear = (v.linear - self.com.cross(&v.angular)) * self.mass;
        Force {
            angular: self.rotational * v.angular + self.com.cross(&linear),
            linear,
        }
    }

    /// The 6×6 matrix in `[linear; angular]` order.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let c = skew(&self.com);
        let m = self.mass;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-c * m));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(c * m));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.rotational - c * c * m));
        out
    }
}

impl std::ops::AddAssign for Inertia {
    fn add_assign(&mut self, o: Inertia) {
        *self = self.combine(&o);
    }
}

/// A spatial inertia about the origin of the frame it is expressed in: mass `m`, first mass
/// moment `h = m c` and rotational inertia about the origin `I_o = I_c − m [c]×²`.
///
/// Unlike [`Inertia`] this form is linear: the inertia of a union of bodies expressed in the same
/// frame is the plain sum, which makes the composite inertias of CRBA (in world axes) cheap.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct OriginInertia {
    pub(crate) mass: f64,
    pub(crate) moment: Vector3<f64>,
    pub(crate) rotational: Matrix3<f64>,
}

impl OriginInertia {
    /// `inertia` (given in frame B) expressed in frame A, about A's origin, for `a_m_b`.
    #[inline]
    pub(crate) fn from_inertia(a_m_b: &Se3, inertia: &Inertia) -> Self {
        let m = inertia.mass;
        let c = a_m_b.transform_point(&inertia.com);
        let r = &a_m_b.rotation;
        // R I_c Rᵀ − m [c]×² = R I_c Rᵀ + m (|c|² 1 − c cᵀ)
        let mut rotational = r * inertia.rotational * r.transpose();
        let cc = c.norm_squared();
        for i in 0..3 {
            for j in 0..3 {
                let d = if i == j { cc } else { 0.0 };
                rotational[(i, j)] += m * (d - c[i] * c[j]);
            }
        }
        Self {
            mass: m,
            moment: c * m,
            rotational,
        }
    }

    /// `I · v`: the momentum of the body moving with spatial velocity `v` (same frame).
    #[inline]
    pub(crate) fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            linear: v.linear * self.mass - self.moment.cross(&v.angular),
            angular: self.rotational * v.angular + self.moment.cross(&v.linear),
        }
    }

    /// The 6×6 matrix (`[linear; angular]` order) of this inertia expressed in frame B, where
    /// `self` is expressed in frame A and `a_m_b` is B's pose in A.
    pub(crate) fn matrix_in(&self, a_m_b: &Se3) -> Matrix6<f64> {
        let (m, h, t) = (self.mass, &self.moment, &a_m_b.translation);
        let rt = a_m_b.rotation.transpose();
        // About B's origin, A's axes: I_t = I_o + [h]×[t]× + [t]×[h]× − m [t]×².
        let (sh, st) = (skew(h), skew(t));
        let about_t = self.rotational + sh * st + st * sh - st * st * m;
        let rotational = rt * about_t * a_m_b.rotation;
        let hb = skew(&(rt * (h - t * m)));
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hb));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&hb);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&rotational);
        out
    }
}

impl std::ops::AddAssign for OriginInertia {
    #[inline]
    fn add_assign(&mut self, o: OriginInertia) {
        self.mass += o.mass;
        self.moment += o.moment;
        self.rotational += o.rotational;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_se3() -> Se3 {
        Se3::new(rpy_rotation(0.3, -0.7, 1.1), Vector3::new(0.2, -0.5, 0.9))
    }

    #[test]
    fn motion_round_trip_through_act_and_act_inv() {
        let x = sample_se3();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.4, 0.5, 0.6));
        let back = x.act_inv_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-14);
        let f = Force::new(Vector3::new(0.1, -2.0, 0.3), Vector3::new(4.0, 0.5, -0.6));
        let back = x.act_inv_force(&x.act_force(&f));
        assert!((back.to_vector() - f.to_vector()).norm() < 1e-14);
    }

    #[test]
    fn power_is_frame_invariant() {
        let x = sample_se3();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.4, 0.5, 0.6));
        let f = Force::new(Vector3::new(0.1, -2.0, 0.3), Vector3::new(4.0, 0.5, -0.6));
        let p_child = m.dot(&f);
        let p_parent = x.act_motion(&m).dot(&x.act_force(&f));
        assert!((p_child - p_parent).abs() < 1e-12);
    }

    #[test]
    fn inertia_matrix_transform_matches_inertia_transform() {
        let x = sample_se3();
        let i = Inertia::new(
            2.5,
            Vector3::new(0.1, 0.2, -0.3),
            Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.5),
        );
        let via_inertia = x.act_inertia(&i).to_matrix();
        let via_matrix = x.act_inertia_matrix(&i.to_matrix());
        assert!((via_inertia - via_matrix).norm() < 1e-12);
    }

    #[test]
    fn origin_inertia_matches_inertia() {
        let x = sample_se3();
        let i = Inertia::new(
            2.5,
            Vector3::new(0.1, 0.2, -0.3),
            Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.5),
        );
        let o = OriginInertia::from_inertia(&x, &i);
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.4, 0.5, 0.6));
        let direct = x.act_inertia(&i).mul_motion(&m).to_vector();
        assert!((o.mul_motion(&m).to_vector() - direct).norm() < 1e-12);
        // Back into the body frame.
        assert!((o.matrix_in(&x) - i.to_matrix()).norm() < 1e-12);
        // Sums are unions.
        let mut two = o;
        two += OriginInertia::from_inertia(&Se3::identity(), &i);
        let union = x.act_inertia(&i).combine(&i).mul_motion(&m).to_vector();
        assert!((two.mul_motion(&m).to_vector() - union).norm() < 1e-12);
    }

    #[test]
    fn inertia_times_motion_matches_matrix() {
        let i = Inertia::new(
            1.5,
            Vector3::new(0.1, -0.2, 0.3),
            Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.5),
        );
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.4, 0.5, 0.6));
        let a = i.mul_motion(&m).to_vector();
        let b = i.to_matrix() * m.to_vector();
        assert!((a - b).norm() < 1e-13);
    }

    #[test]
    fn rotate_about_axis_matches_rodrigues() {
        let r = rpy_rotation(0.3, -0.7, 1.1);
        let axes = [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            -Vector3::x(),
            -Vector3::y(),
            -Vector3::z(),
            Vector3::new(0.0, 0.6, 0.8),
        ];
        for axis in axes {
            let expected = r * axis_angle_rotation(&axis, 0.77);
            assert!((rotate_about_axis(&r, &axis, 0.77) - expected).norm() < 1e-14);
        }
    }

    #[test]
    fn rpy_matches_nalgebra_euler_angles() {
        let r = rpy_rotation(0.3, -0.7, 1.1);
        let q = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        assert!((r - q.into_inner()).norm() < 1e-14);
    }

    #[test]
    fn axis_angle_matches_nalgebra() {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.2, 0.9));
        let r = axis_angle_rotation(&axis, 0.77);
        let q = nalgebra::Rotation3::from_axis_angle(&axis, 0.77);
        assert!((r - q.into_inner()).norm() < 1e-14);
    }
}
