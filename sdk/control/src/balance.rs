//! A model-based standing balance for legged robots (no learning): the base the shipped PPO
//! policy's actions are added to, and a lower body of its own.

use nalgebra::Vector3;

use super::{roll_pitch_yaw, ControlError, ControlInput, JointTargets, LowerBodyController};
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::model::{Geometry, ModelData, RobotModel, StateError};
use signbot_core::rotation::wrap_angle;

/// Standing balance by the ankles, with the base's heading and pitch held by the hips.
///
/// - **Sagittal: a capture-point (DCM) ankle strategy.** The divergent component of motion
///   ξ = x + ẋ/ω (x the centre of mass ahead of the ankles along the feet, ẋ from the CoM
///   Jacobian, ω = √(g/h)) is driven to x₀ by placing the centre of pressure at
///   p = x₀ + (1 + k/ω)(ξ − x₀), so ξ decays as e^(−k t). The ankles deliver the torque
///   F·p as feed-forward (their PD target follows the measured angle, so the PD only damps),
///   shared in proportion to what each can hold: its foot's measured load at the heel or toe,
///   within its torque limit. So a push that shifts the weight onto one foot still gets the
///   other foot's toe. x₀ is the middle of the range the ankles have with the weight shared
///   evenly: H1's feet reach 0.09 m behind and 0.19 m ahead of the ankle and its two ankles hold
///   2 × 34 N·m ≈ 0.14 m of CoP, so x₀ ≈ +0.02 m leaves about 0.1 m either way — more than the
///   capture step of SignBot's 0.3 m/s pushes (0.3 / ω ≈ 0.09 m).
/// - **Heading and trunk: the hips servo the base to the reference's yaw and pitch.** With
///   the feet planted, turning a hip joint by δ turns the base by −δ, so the hip-yaw and
///   hip-pitch targets are q + k·(base angle − reference angle).
/// - Every other leg joint holds the default pose; a foot in the air is held flat.
///
/// It does not step: a push whose capture point leaves the feet still topples it. The learned
/// policy is for that.
///
/// # Example
///
/// ```
/// use signbot_control::{AnkleBalance, ControlInput, JointTargets, LowerBodyController,
///     ReferenceSample};
/// use signbot_core::embodiment::EmbodimentSpec;
/// use signbot_core::sim::RobotState;
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
/// let spec = EmbodimentSpec::from_manifest_file(path)?;
/// let mut balance = AnkleBalance::new(&spec)?;
/// let model = spec.model();
/// let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
/// state.q = spec.default_configuration();
/// let half_weight = model.total_mass() * 9.81 / 2.0;
/// state.contact_forces = vec![[0.0, 0.0, half_weight]; 2]; // both feet on the ground
/// let still = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
/// let input = ControlInput { time: 0.0, period: 0.02, state: &state, reference: &still, preview: &still };
/// let mut out = JointTargets::new(spec.default_pose());
/// balance.update(&input, &mut out)?;
/// // Standing still, symmetric: both ankles give the same torque, within their 34 N·m.
/// let left = out.feedforward[model.dof_id("left_ankle_joint").unwrap()];
/// let right = out.feedforward[model.dof_id("right_ankle_joint").unwrap()];
/// assert!((left - right).abs() < 1e-9 && left != 0.0 && left.abs() < 34.0);
/// // Facing the reference's heading: the hip yaws hold their angle.
/// let hip_yaw = model.dof_id("left_hip_yaw_joint").unwrap();
/// assert_eq!(out.q[hip_yaw], 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct AnkleBalance {
    dofs: Vec<usize>,
    pose: Vec<f64>,
    model: RobotModel,
    data: ModelData,
    ankles: Vec<Actuated>,
    hip_yaws: Vec<Actuated>,
    hip_pitches: Vec<Actuated>,
    soles: Vec<Sole>,
    mass: f64,
    dcm_gain: f64,
    yaw_gain: f64,
    pitch_gain: f64,
}

/// A DoF the balance drives beyond holding it: its axis sign and limits.
#[derive(Debug, Clone, Copy)]
struct Actuated {
    dof: usize,
    /// The contact (index into the spec's contact links) the joint's child link is, if it is one.
    contact: Option<usize>,
    /// The joint's child link (its origin is the joint's pivot).
    link: usize,
    /// The sign of the joint axis's y (ankles) or z (hip yaws) component.
    sign: f64,
    torque_limit: f64,
    lower: f64,
    upper: f64,
}

/// A foot: its sole's centre in the link frame and its half length along the link's x axis
/// (`∞` when the shape is not a box: then only the ankle torque bounds the CoP).
#[derive(Debug, Clone, Copy)]
struct Sole {
    link: usize,
    center: Vector3<f64>,
    half_length: f64,
}

impl AnkleBalance {
    /// The capture-point feedback gain k [1/s]: ξ decays as e^(−k t).
    pub const DEFAULT_DCM_GAIN: f64 = 3.0;
    /// The heading gain k_ψ [rad of hip yaw per rad of base yaw error].
    pub const DEFAULT_YAW_GAIN: f64 = 4.0;
    /// The trunk gain k_θ [rad of hip pitch per rad of base pitch error].
    pub const DEFAULT_PITCH_GAIN: f64 = 4.0;
    /// How much of the CoP range is kept as a margin at each end.
    const COP_MARGIN: f64 = 0.05;
    /// A foot carrying less than this [N] is in the air.
    const MIN_LOAD: f64 = 5.0;

    /// For a legged embodiment: its ankle-pitch DoFs are the leg joints named "ankle" turning
    /// about y, its hip yaws the leg joints named "hip_yaw" turning about z; its soles are the
    /// contact links' first collision shapes.
    pub fn new(embodiment: &EmbodimentSpec) -> Result<Self, ControlError> {
        let model = embodiment.model().clone();
        let dofs = embodiment.group(JointGroup::Legs);
        let select = |name: &str, axis: fn(&Vector3<f64>) -> f64| -> Vec<Actuated> {
            dofs.iter()
                .map(|&d| (d, &model.joints()[model.dof_joints()[d]]))
                .filter(|(_, j)| j.name.contains(name) && axis(&j.axis).abs() > 0.9)
                .map(|(d, j)| Actuated {
                    dof: d,
                    contact: embodiment
                        .contact_links()
                        .iter()
                        .position(|&l| l == j.child_link),
                    link: j.child_link,
                    sign: axis(&j.axis).signum(),
                    torque_limit: embodiment.pd_gains()[d].torque_limit.min(j.limits.effort),
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                })
                .collect()
        };
        let ankles = select("ankle", |a| a.y);
        let hip_yaws = select("hip_yaw", |a| a.z);
        let hip_pitches = select("hip_pitch", |a| a.y);
        if ankles.is_empty() || embodiment.contact_links().is_empty() || !model.is_floating() {
            return Err(ControlError::InvalidConfig {
                what: "ankle balance".into(),
                detail: format!(
                    "'{}' needs a floating base, leg joints named 'ankle' turning about y, and contact links",
                    embodiment.name()
                ),
            });
        }
        if let Some(a) = ankles
            .iter()
            .find(|a| !(a.torque_limit.is_finite() && a.torque_limit > 0.0))
        {
            return Err(ControlError::InvalidConfig {
                what: "ankle balance".into(),
                detail: format!(
                    "the ankle DoF {} of '{}' needs a finite, positive torque limit",
                    a.dof,
                    embodiment.name()
                ),
            });
        }
        let soles = embodiment
            .contact_links()
            .iter()
            .map(|&link| {
                let shape = model.links()[link].collisions.first();
                Sole {
                    link,
                    center: shape.map_or(Vector3::zeros(), |c| c.origin.translation),
                    half_length: match shape.map(|c| &c.geometry) {
                        Some(Geometry::Box { size }) => size.x / 2.0,
                        _ => f64::INFINITY,
                    },
                }
            })
            .collect();
        Ok(Self {
            dofs,
            pose: embodiment.default_pose().to_vec(),
            data: model.data(),
            mass: model.total_mass(),
            model,
            ankles,
            hip_yaws,
            hip_pitches,
            soles,
            dcm_gain: Self::DEFAULT_DCM_GAIN,
            yaw_gain: Self::DEFAULT_YAW_GAIN,
            pitch_gain: Self::DEFAULT_PITCH_GAIN,
        })
    }

    /// Sets the capture-point gain k [1/s], the heading gain k_ψ and the trunk gain k_θ (0
    /// turns the hip servo off: the hip holds the default pose).
    pub fn with_gains(mut self, dcm_gain: f64, yaw_gain: f64, pitch_gain: f64) -> Self {
        self.dcm_gain = dcm_gain;
        self.yaw_gain = yaw_gain;
        self.pitch_gain = pitch_gain;
        self
    }

    /// The weight each ankle carries [N]: its foot's measured vertical contact force, or an
    /// equal share of m g for an ankle whose link is not a contact link.
    fn loads(&self, contact_forces: &[[f64; 3]]) -> Vec<f64> {
        let share = self.mass * self.model.gravity().norm() / self.ankles.len() as f64;
        self.ankles
            .iter()
            .map(|a| match a.contact {
                Some(c) => contact_forces.get(c).map_or(0.0, |f| f[2].max(0.0)),
                None => share,
            })
            .collect()
    }

    /// Each ankle's torque [N·m, about +y of the world, toes down positive] for the centre of
    /// pressure the capture point asks for, from the state's centre of mass and its velocity
    /// and each foot's load; `None` when no foot carries weight.
    fn ankle_torques(
        &mut self,
        q: &[f64],
        v: &[f64],
        loads: &[f64],
    ) -> Result<Option<Vec<f64>>, StateError> {
        let total: f64 = loads.iter().filter(|&&f| f > Self::MIN_LOAD).sum();
        if total <= 0.0 {
            return Ok(None);
        }
        let com_velocity =
            signbot_core::kinematics::center_of_mass_jacobian(&self.model, &mut self.data, q)?
                * nalgebra::DVector::from_column_slice(v);
        // The CoM Jacobian has placed every body: the link poses below read those placements.
        let com = *self.data.com();
        let pose = |link| signbot_core::kinematics::link_pose(&self.model, &self.data, link);
        // The feet's forward direction on the ground.
        let mut forward = Vector3::zeros();
        for s in &self.soles {
            let x = pose(s.link).rotation.column(0).into_owned();
            forward += Vector3::new(x.x, x.y, 0.0)
                .try_normalize(1e-9)
                .unwrap_or(Vector3::x());
        }
        let forward = forward.try_normalize(1e-9).unwrap_or(Vector3::x());
        let ankle = self
            .ankles
            .iter()
            .map(|a| pose(a.link).translation)
            .sum::<Vector3<f64>>()
            / self.ankles.len() as f64;
        // The soles' heel-to-toe span ahead of the ankles, less a margin at each end.
        let (mut heel, mut toe, mut ground) = (0.0, 0.0, 0.0);
        for s in &self.soles {
            let center = pose(s.link).transform_point(&s.center);
            let ahead = (center - ankle).dot(&forward);
            heel += ahead - s.half_length;
            toe += ahead + s.half_length;
            ground += center.z;
        }
        let n = self.soles.len() as f64;
        let g = self.model.gravity().norm();
        let (heel, toe) = (heel / n, toe / n);
        let margin = Self::COP_MARGIN * (toe - heel).min(1.0);
        let (heel, toe) = (heel + margin, toe - margin);
        // What each loaded ankle can hold toward the toes and toward the heel: its foot's load
        // at the sole's end, within its torque limit. Together they bound the CoP.
        let capacity = |end: f64| -> Vec<f64> {
            self.ankles
                .iter()
                .zip(loads)
                .map(|(a, &f)| {
                    if f > Self::MIN_LOAD {
                        a.torque_limit.min(f * end.abs())
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        let (ahead, behind) = (capacity(toe.max(0.0)), capacity(heel.min(0.0)));
        let (hi, lo) = (
            ahead.iter().sum::<f64>() / total,
            -behind.iter().sum::<f64>() / total,
        );
        // At rest the CoM sits in the middle of the range the ankles have with the weight
        // shared evenly, which leaves the same room for a push either way.
        let even = self.ankles.iter().map(|a| a.torque_limit).sum::<f64>() / (self.mass * g);
        let middle = (0.5 * (heel.max(-even) + toe.min(even))).clamp(lo, hi);
        let height = (com.z - ground / n).max(0.1);
        let omega = (g / height).sqrt();
        let x = (com - ankle).dot(&forward);
        let dcm = x + com_velocity.dot(&forward) / omega;
        let cop = (middle + (1.0 + self.dcm_gain / omega) * (dcm - middle)).clamp(lo, hi);
        // The torque F·p, shared by the ankles in proportion to what each can hold.
        let torque = total * cop;
        let (share, capacity_sum) = if torque >= 0.0 {
            (&ahead, hi * total)
        } else {
            (&behind, -lo * total)
        };
        Ok(Some(
            share
                .iter()
                .map(|c| {
                    if capacity_sum > 0.0 {
                        torque * c / capacity_sum
                    } else {
                        0.0
                    }
                })
                .collect(),
        ))
    }
}

impl LowerBodyController for AnkleBalance {
    fn name(&self) -> &str {
        "ankle_balance"
    }

    fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    fn reset(&mut self, _input: &ControlInput<'_>) -> Result<(), ControlError> {
        Ok(())
    }

    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError> {
        let state = input.state;
        let loads = self.loads(&state.contact_forces);
        let torques = self
            .ankle_torques(&state.q, &state.v, &loads)
            .map_err(|e| ControlError::NonFinite {
                what: "state".into(),
                detail: e.to_string(),
            })?;
        for &j in &self.dofs {
            out.q[j] = self.pose[j];
            out.feedforward[j] = 0.0;
        }
        let offset = self.model.q_offset();
        let joint = |a: &Actuated| state.q[offset + a.dof];
        // On a loaded foot the PD target follows the measured angle (kept 0.05 rad inside the
        // limits) so the PD only damps, and the torque is the feed-forward; a foot in the air is
        // held at the default pose so it lands flat.
        for (i, (a, load)) in self.ankles.iter().zip(&loads).enumerate() {
            match &torques {
                Some(t) if *load > Self::MIN_LOAD => {
                    out.q[a.dof] = joint(a).clamp(a.lower + 0.05, a.upper - 0.05);
                    out.feedforward[a.dof] = (a.sign * t[i]).clamp(-a.torque_limit, a.torque_limit);
                }
                _ => out.q[a.dof] = self.pose[a.dof],
            }
        }
        // With the feet planted, turning a hip joint by δ turns the base by −δ about its axis:
        // the hip targets q + k·(base angle − reference angle) servo the base to the reference.
        let [_, pitch, yaw] = roll_pitch_yaw(&state.base_orientation_xyzw);
        let [_, reference_pitch, reference_yaw] =
            roll_pitch_yaw(&input.reference.root_orientation_xyzw);
        for (hips, error) in [
            (
                &self.hip_yaws,
                self.yaw_gain * wrap_angle(yaw - reference_yaw),
            ),
            (
                &self.hip_pitches,
                self.pitch_gain * (pitch - reference_pitch),
            ),
        ] {
            for h in hips {
                out.q[h.dof] = (joint(h) + h.sign * error).clamp(h.lower + 0.05, h.upper - 0.05);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ReferenceSample;
    use signbot_core::sim::RobotState;

    fn h1() -> EmbodimentSpec {
        signbot_testing::repository_embodiment("h1", "h1.toml")
    }

    /// H1 at its default configuration, still, with these vertical loads on its feet [N].
    fn standing(spec: &EmbodimentSpec, loads: [f64; 2]) -> RobotState {
        let model = spec.model();
        let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
        state.q = spec.default_configuration();
        state.contact_forces = loads.iter().map(|&f| [0.0, 0.0, f]).collect();
        state
    }

    fn update(spec: &EmbodimentSpec, state: &RobotState) -> JointTargets {
        let still = ReferenceSample::zeros(spec.model().dof(), spec.keypoints().len());
        let input = ControlInput {
            time: 0.0,
            period: 0.02,
            state,
            reference: &still,
            preview: &still,
        };
        let mut out = JointTargets::new(spec.default_pose());
        AnkleBalance::new(spec)
            .unwrap()
            .update(&input, &mut out)
            .unwrap();
        out
    }

    fn dof(spec: &EmbodimentSpec, name: &str) -> usize {
        spec.model().dof_id(name).unwrap()
    }

    #[test]
    fn a_forward_moving_centre_of_mass_gets_more_toe_down_ankle_torque() {
        let spec = h1();
        let weight = spec.model().total_mass() * 9.81;
        let still = standing(&spec, [weight / 2.0; 2]);
        let mut moving = still.clone();
        moving.v[0] = 0.2; // the base (and the whole robot) moving forward at 0.2 m/s
        let ankle = dof(&spec, "left_ankle_joint");
        let (at_rest, pushed) = (
            update(&spec, &still).feedforward[ankle],
            update(&spec, &moving).feedforward[ankle],
        );
        assert!(pushed > at_rest + 5.0, "{at_rest} → {pushed} N·m");
        // Backward: the torque turns to lift the toes.
        moving.v[0] = -0.2;
        assert!(update(&spec, &moving).feedforward[ankle] < 0.0);
    }

    #[test]
    fn the_ankle_torque_is_shared_by_what_each_foot_can_hold() {
        let spec = h1();
        let weight = spec.model().total_mass() * 9.81;
        let mut state = standing(&spec, [0.8 * weight, 0.2 * weight]);
        state.v[0] = 0.4; // a capture point far ahead: both ankles at what they can give
        let out = update(&spec, &state);
        let (left, right) = (
            out.feedforward[dof(&spec, "left_ankle_joint")],
            out.feedforward[dof(&spec, "right_ankle_joint")],
        );
        let limit = spec.pd_gains()[dof(&spec, "left_ankle_joint")].torque_limit;
        assert!(left <= limit + 1e-9 && right <= limit + 1e-9);
        // The lightly loaded foot gives less, but not nothing: it presses its toe.
        assert!(right > 0.2 * left && right < left, "{left} vs {right}");
    }

    #[test]
    fn a_foot_in_the_air_gets_no_ankle_torque_and_is_held_flat() {
        let spec = h1();
        let weight = spec.model().total_mass() * 9.81;
        let mut state = standing(&spec, [weight, 0.0]);
        let right = dof(&spec, "right_ankle_joint");
        // Move the measured right ankle off its default: the target must not follow it.
        state.q[spec.model().q_offset() + right] += 0.2;
        let out = update(&spec, &state);
        assert_eq!(out.feedforward[right], 0.0);
        assert_eq!(out.q[right], spec.default_pose()[right]);
        let airborne = update(&spec, &standing(&spec, [0.0, 0.0]));
        assert!(airborne.feedforward.iter().all(|&t| t == 0.0));
    }

    #[test]
    fn a_turned_or_tilted_base_turns_the_hips_back() {
        let spec = h1();
        let weight = spec.model().total_mass() * 9.81;
        let mut state = standing(&spec, [weight / 2.0; 2]);
        // Base turned +0.05 rad about z and pitched +0.02 rad about y (quaternion xyzw).
        let rotation = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.02, 0.05);
        let xyzw = [rotation.i, rotation.j, rotation.k, rotation.w];
        state.base_orientation_xyzw = xyzw;
        state.q[3..7].copy_from_slice(&xyzw);
        let out = update(&spec, &state);
        let gain = AnkleBalance::DEFAULT_YAW_GAIN;
        let pitch_gain = AnkleBalance::DEFAULT_PITCH_GAIN;
        for side in ["left", "right"] {
            let yaw = dof(&spec, &format!("{side}_hip_yaw_joint"));
            assert!((out.q[yaw] - gain * 0.05).abs() < 1e-9, "{}", out.q[yaw]);
            let pitch = dof(&spec, &format!("{side}_hip_pitch_joint"));
            let expected = spec.default_pose()[pitch] + pitch_gain * 0.02;
            assert!((out.q[pitch] - expected).abs() < 1e-9, "{}", out.q[pitch]);
        }
    }

    #[test]
    fn a_robot_without_ankles_is_refused_with_its_name() {
        let spec = signbot_testing::repository_embodiment("linker_hand", "linker_hand.toml");
        let err = AnkleBalance::new(&spec).unwrap_err().to_string();
        assert!(err.contains(spec.name()), "{err}");
    }
}
