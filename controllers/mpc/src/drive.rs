//! The differential-drive base as the controller sees it: which DoFs are the wheels, their
//! radius, the track, the joint signs, limits and gains, and the effective inertia the wheels
//! drive (from the SDK's mass matrix).

use nalgebra::{DMatrix, Matrix2, Vector3};
use signbot::embodiment::{EmbodimentSpec, JointGroup};
use signbot::model::{Geometry, JointKind, ModelData, RobotModel};

use crate::MpcError;

/// Index of the left wheel in every `[left, right]` pair.
pub const LEFT: usize = 0;
/// Index of the right wheel in every `[left, right]` pair.
pub const RIGHT: usize = 1;

/// A two-wheel differential drive read from an embodiment.
///
/// Wheel speeds in this crate are *forward-positive*: `+1 rad/s` on either wheel rolls that side
/// of the robot forward (+x), whatever the sign of the joint axis; `joint rate = sign · speed`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiffDrive {
    /// Canonical DoF index of the `[left, right]` wheel joints.
    pub dofs: [usize; 2],
    /// Joint rate per forward-positive wheel speed (±1), `[left, right]`.
    pub signs: [f64; 2],
    /// Wheel radius \[m\].
    pub radius: f64,
    /// Distance between the two wheel contact lines \[m\] (left y − right y).
    pub track: f64,
    /// The axle midpoint in the root link frame \[m\]: the point whose pose the controller tracks.
    pub axle_midpoint: Vector3<f64>,
    /// URDF velocity limit of each wheel joint \[rad/s\] (may be infinite).
    pub velocity_limit: [f64; 2],
    /// PD stiffness of each wheel actuator \[N·m/rad\].
    pub kp: [f64; 2],
    /// PD damping of each wheel actuator \[N·m·s/rad\].
    pub kd: [f64; 2],
    /// Torque limit of each wheel actuator \[N·m\].
    pub torque_limit: [f64; 2],
}

impl DiffDrive {
    /// Reads the drive from an embodiment: exactly two joints in its `wheels` group, continuous
    /// or revolute, rigidly attached to the root link with coaxial, lateral axes; the radius from
    /// each wheel's collision cylinder (or sphere) unless `radius` is given.
    pub fn from_embodiment(spec: &EmbodimentSpec, radius: Option<f64>) -> Result<Self, MpcError> {
        let bad = |m: String| Err(MpcError::Embodiment(m));
        let model = spec.model();
        if !model.is_floating() {
            return bad(format!(
                "'{}' has a fixed base; a wheeled base needs a floating root link",
                spec.name()
            ));
        }
        let wheels = spec.group(JointGroup::Wheels);
        if wheels.len() != 2 {
            return bad(format!(
                "'{}' has {} joints in its `wheels` group; a differential drive has 2",
                spec.name(),
                wheels.len()
            ));
        }
        let names: Vec<&str> = model.dof_names().collect();
        let mut found = Vec::with_capacity(2);
        for &dof in &wheels {
            let j = model.dof_joints()[dof];
            let joint = &model.joints()[j];
            if !matches!(joint.kind, JointKind::Continuous | JointKind::Revolute) {
                return bad(format!("wheel joint '{}' is not revolute", joint.name));
            }
            let (rotation, position) = chain_to_root(model, j)?;
            let axis = rotation * joint.axis.normalize();
            if axis.y.abs() < 0.99 {
                return bad(format!(
                    "wheel joint '{}' turns about {:?} in the root frame; expected a lateral \
                     (±y) axis",
                    joint.name,
                    axis.as_slice()
                ));
            }
            let r = match radius {
                Some(r) => r,
                None => wheel_radius(model, joint.child_link, &joint.axis).ok_or_else(|| {
                    MpcError::Embodiment(format!(
                        "wheel '{}' has no collision cylinder about its axis (or sphere) to take \
                         the radius from; set MpcConfig::wheel_radius",
                        model.links()[joint.child_link].name
                    ))
                })?,
            };
            // Rolling without slip: v_centre = r q̇ (a × ẑ); its x part is r q̇ a_y.
            found.push((dof, axis.y.signum(), position, r));
        }
        // Left is the wheel further along +y.
        if found[0].2.y < found[1].2.y {
            found.swap(0, 1);
        }
        let (l, rt) = (found[LEFT], found[RIGHT]);
        let track = l.2.y - rt.2.y;
        if track < 1e-3 {
            return bad(format!("the wheels are {track} m apart"));
        }
        if (l.2.x - rt.2.x).abs() > 1e-6 || (l.2.z - rt.2.z).abs() > 1e-6 {
            return bad(format!(
                "wheels '{}' and '{}' are not coaxial (centres {:?} and {:?} in the root frame)",
                names[l.0],
                names[rt.0],
                l.2.as_slice(),
                rt.2.as_slice()
            ));
        }
        if (l.3 - rt.3).abs() > 1e-9 * l.3.max(rt.3) {
            return bad(format!("wheel radii differ: {} m and {} m", l.3, rt.3));
        }
        let radius = l.3;
        if !(radius.is_finite() && radius > 0.0) {
            return bad(format!("wheel radius {radius} m"));
        }
        let gains = spec.pd_gains();
        let pair = |f: &dyn Fn(usize) -> f64| [f(l.0), f(rt.0)];
        let limit = |dof: usize| model.joints()[model.dof_joints()[dof]].limits.velocity;
        Ok(Self {
            dofs: [l.0, rt.0],
            signs: [l.1, rt.1],
            radius,
            track,
            axle_midpoint: (l.2 + rt.2) / 2.0,
            velocity_limit: pair(&limit),
            kp: pair(&|d| gains[d].kp),
            kd: pair(&|d| gains[d].kd),
            torque_limit: pair(&|d| gains[d].torque_limit),
        })
    }

    /// Base forward speed \[m/s\] and yaw rate \[rad/s\] of forward-positive wheel speeds.
    pub fn twist(&self, w: [f64; 2]) -> (f64, f64) {
        (
            self.radius * (w[LEFT] + w[RIGHT]) / 2.0,
            self.radius * (w[RIGHT] - w[LEFT]) / self.track,
        )
    }

    /// Forward-positive wheel speeds \[rad/s\] of a base forward speed and yaw rate.
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> [f64; 2] {
        let half = omega * self.track / 2.0;
        [(v - half) / self.radius, (v + half) / self.radius]
    }

    /// The 2 × 2 inertia the wheels see, `Sᵀ M(q) S`, with `S` (nv × 2) mapping forward-positive
    /// wheel speeds to the generalized velocity of the rolling robot (base forward and yaw
    /// motion of the axle midpoint plus the wheel joint rates; every other joint still).
    /// `τ = Sᵀ M S ẇ` is then the wheel torque (forward-positive) that gives the acceleration
    /// `ẇ`, contact forces doing no work under rolling.
    pub fn effective_inertia(
        &self,
        model: &RobotModel,
        data: &mut ModelData,
        q: &[f64],
    ) -> Option<Matrix2<f64>> {
        let m = signbot::dynamics::crba(model, data, q).ok()?;
        let s = self.rolling_map(model);
        let i = s.transpose() * m * &s;
        Some(Matrix2::new(i[(0, 0)], i[(0, 1)], i[(1, 0)], i[(1, 1)]))
    }

    /// The map `S` of [`effective_inertia`](Self::effective_inertia).
    fn rolling_map(&self, model: &RobotModel) -> DMatrix<f64> {
        let nv = model.nv();
        let vo = model.v_offset();
        let mut s = DMatrix::zeros(nv, 2);
        let p = self.axle_midpoint;
        for (k, col) in [(LEFT, -1.0), (RIGHT, 1.0)] {
            // d(v, ω)/dw_k
            let dv = self.radius / 2.0;
            let dw = col * self.radius / self.track;
            // Root origin velocity (root frame) = v x̂ + ω ẑ × (−p).
            s[(0, k)] = dv + dw * p.y;
            s[(1, k)] = -dw * p.x;
            s[(5, k)] = dw;
            s[(vo + self.dofs[k], k)] = self.signs[k];
        }
        s
    }
}

/// The rotation and position of joint `j`'s frame in the root link frame, through fixed joints
/// only.
fn chain_to_root(
    model: &RobotModel,
    j: usize,
) -> Result<(nalgebra::Matrix3<f64>, Vector3<f64>), MpcError> {
    let joints = model.joints();
    let mut rotation = joints[j].origin.rotation;
    let mut position = joints[j].origin.translation;
    let mut link = joints[j].parent_link;
    while let Some(pj) = model.links()[link].parent_joint {
        let parent = &joints[pj];
        match parent.kind {
            JointKind::Fixed => {
                position = parent.origin.rotation * position + parent.origin.translation;
                rotation = parent.origin.rotation * rotation;
                link = parent.parent_link;
            }
            JointKind::Floating => break,
            _ => {
                return Err(MpcError::Embodiment(format!(
                    "wheel joint '{}' hangs below the moving joint '{}'; wheels must be fixed to \
                     the chassis",
                    joints[j].name, parent.name
                )))
            }
        }
    }
    Ok((rotation, position))
}

/// The radius of a wheel link: a collision cylinder whose axis is the joint axis, or a sphere.
fn wheel_radius(model: &RobotModel, link: usize, axis: &Vector3<f64>) -> Option<f64> {
    let axis = axis.normalize();
    model.links()[link]
        .collisions
        .iter()
        .find_map(|shape| match shape.geometry {
            Geometry::Cylinder { radius, .. } => {
                let z = shape.origin.rotation * Vector3::z();
                (z.dot(&axis).abs() > 0.999).then_some(radius)
            }
            Geometry::Sphere { radius } => Some(radius),
            _ => None,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w1() -> EmbodimentSpec {
        signbot_testing::repository_embodiment("w1", "w1.toml")
    }

    #[test]
    fn reads_w1s_drive_from_its_urdf_and_manifest() {
        let e = w1();
        let d = DiffDrive::from_embodiment(&e, None).unwrap();
        let names: Vec<&str> = e.model().dof_names().collect();
        assert_eq!(names[d.dofs[LEFT]], "LEFT_WHEEL");
        assert_eq!(names[d.dofs[RIGHT]], "RIGHT_WHEEL");
        assert_eq!(d.signs, [1.0, 1.0], "axis +y: +q rolls forward");
        assert!((d.radius - 0.09).abs() < 1e-12, "{}", d.radius);
        assert!((d.track - 0.47).abs() < 1e-12, "{}", d.track);
        assert!(d.axle_midpoint.norm() < 1e-12);
        assert_eq!(d.velocity_limit, [16.0, 16.0]);
        assert_eq!(
            (d.kp, d.kd, d.torque_limit),
            ([20.0; 2], [2.0; 2], [40.0; 2])
        );
        let (v, w) = d.twist(d.wheel_speeds(0.3, -0.7));
        assert!((v - 0.3).abs() < 1e-12 && (w + 0.7).abs() < 1e-12);
    }

    #[test]
    fn effective_inertia_is_the_rolling_robots() {
        let e = w1();
        let d = DiffDrive::from_embodiment(&e, None).unwrap();
        let model = e.model();
        let mut data = model.data();
        let q = e.default_configuration();
        let i = d.effective_inertia(model, &mut data, &q).unwrap();
        // Straight-line acceleration: (I_LL + I_LR + I_RL + I_RR) ẇ = total wheel torque, and
        // total torque / r = M a with a = r ẇ, plus the wheels' own spin inertia (2 × 0.010125).
        let m = model.total_mass();
        let straight = i.sum();
        let expected = m * d.radius * d.radius + 2.0 * 0.010125;
        assert!(
            (straight - expected).abs() < 1e-9 * expected,
            "{straight} vs {expected}"
        );
        assert!((i[(0, 1)] - i[(1, 0)]).abs() < 1e-12);
        // Turning in place needs less than driving (yaw inertia over (track/2)² < mass).
        let turn = i[(0, 0)] + i[(1, 1)] - 2.0 * i[(0, 1)];
        assert!(turn > 0.0 && turn < straight, "{turn} vs {straight}");
    }
}
