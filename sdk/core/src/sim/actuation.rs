//! The SDK's one actuation law, used by every backend at physics rate.

/// Gains and limit of one actuator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Actuator {
    /// Stiffness [N·m/rad or N/m].
    pub kp: f64,
    /// Damping [N·m·s/rad or N·s/m].
    pub kd: f64,
    /// Torque (force) limit [N·m or N]; the applied torque is clipped to ±this. May be
    /// infinite (no limit): JSON has no infinity, so it is written as the string `"inf"`.
    #[serde(with = "float_or_infinity")]
    pub torque_limit: f64,
}

/// Serde for an f64 that may be ±infinity (JSON numbers cannot be): finite values as numbers,
/// infinities as the strings `"inf"` / `"-inf"`.
mod float_or_infinity {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
    }

    pub(super) fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *x {
            f64::INFINITY => "inf".serialize(s),
            f64::NEG_INFINITY => "-inf".serialize(s),
            x => x.serialize(s),
        }
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Number(x) => Ok(x),
            Repr::Text(t) if t == "inf" => Ok(f64::INFINITY),
            Repr::Text(t) if t == "-inf" => Ok(f64::NEG_INFINITY),
            Repr::Text(t) => Err(serde::de::Error::custom(format!(
                "expected a number, \"inf\" or \"-inf\", got \"{t}\""
            ))),
        }
    }
}

/// What the actuators are told to do until the next command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command<'a> {
    /// PD towards `targets` (one per DoF) at physics rate, plus an optional feed-forward torque.
    Pd {
        /// Position targets q* [rad or m].
        targets: &'a [f64],
        /// Feed-forward torques added before clipping.
        feedforward: Option<&'a [f64]>,
    },
    /// Raw torques (one per DoF), still clipped to the torque limits.
    Torque(&'a [f64]),
}

/// An owned copy of a [`Command`], as worlds keep it between steps.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandBuffer {
    /// See [`Command::Pd`]; `feedforward` is all zeros when none was given.
    Pd {
        /// Targets.
        targets: Vec<f64>,
        /// Feed-forward torques.
        feedforward: Vec<f64>,
    },
    /// See [`Command::Torque`].
    Torque(Vec<f64>),
}

impl CommandBuffer {
    /// Zero torque on `dof` joints (a limp robot).
    pub fn limp(dof: usize) -> Self {
        Self::Torque(vec![0.0; dof])
    }

    /// Checks a command against `dof` and copies it.
    pub fn from_command(cmd: Command<'_>, dof: usize) -> Result<Self, super::SimError> {
        use super::error::check_input;
        match cmd {
            Command::Pd {
                targets,
                feedforward,
            } => {
                check_input("pd targets", targets, dof)?;
                if let Some(ff) = feedforward {
                    check_input("feed-forward torques", ff, dof)?;
                }
                Ok(Self::Pd {
                    targets: targets.to_vec(),
                    feedforward: feedforward.map_or_else(|| vec![0.0; dof], <[f64]>::to_vec),
                })
            }
            Command::Torque(tau) => {
                check_input("torques", tau, dof)?;
                Ok(Self::Torque(tau.to_vec()))
            }
        }
    }

    /// The torques to apply now: τ = clip(s_p·kp (q* − q) − s_d·kd q̇ + τ_ff, ±τ_max) for PD,
    /// clip(τ, ±τ_max) for raw torques. `gain_scale` holds (s_p, s_d) per DoF (motor strength
    /// and PD-gain randomization).
    pub fn torques(
        &self,
        actuators: &[Actuator],
        gain_scale: &[[f64; 2]],
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) {
        for i in 0..out.len() {
            let a = &actuators[i];
            let raw = match self {
                Self::Pd {
                    targets,
                    feedforward,
                } => {
                    gain_scale[i][0] * a.kp * (targets[i] - q[i]) - gain_scale[i][1] * a.kd * qd[i]
                        + feedforward[i]
                }
                Self::Torque(tau) => tau[i],
            };
            out[i] = raw.clamp(-a.torque_limit, a.torque_limit);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_law_is_clipped_to_the_torque_limit() {
        let act = [Actuator {
            kp: 100.0,
            kd: 10.0,
            torque_limit: 5.0,
        }; 2];
        let cmd = CommandBuffer::from_command(
            Command::Pd {
                targets: &[0.01, 1.0],
                feedforward: None,
            },
            2,
        )
        .unwrap();
        let mut tau = [0.0; 2];
        cmd.torques(&act, &[[1.0, 1.0]; 2], &[0.0, 0.0], &[0.05, 0.0], &mut tau);
        assert!((tau[0] - (1.0 - 0.5)).abs() < 1e-12);
        assert_eq!(tau[1], 5.0);
    }

    #[test]
    fn gain_scales_multiply_kp_and_kd() {
        let act = [Actuator {
            kp: 10.0,
            kd: 1.0,
            torque_limit: f64::INFINITY,
        }];
        let cmd = CommandBuffer::from_command(
            Command::Pd {
                targets: &[1.0],
                feedforward: Some(&[0.5]),
            },
            1,
        )
        .unwrap();
        let mut tau = [0.0];
        cmd.torques(&act, &[[1.2, 0.8]], &[0.0], &[1.0], &mut tau);
        assert!((tau[0] - (12.0 - 0.8 + 0.5)).abs() < 1e-12);
    }

    #[test]
    fn infinite_torque_limits_survive_json() {
        let a = Actuator {
            kp: 1.5,
            kd: 0.25,
            torque_limit: f64::INFINITY,
        };
        let json = serde_json::to_string(&a).unwrap();
        assert!(json.contains("\"inf\""), "{json}");
        let back: Actuator = serde_json::from_str(&json).unwrap();
        assert_eq!(back, a);
        let finite: Actuator =
            serde_json::from_str(r#"{"kp":1.0,"kd":0.0,"torque_limit":34.0}"#).unwrap();
        assert_eq!(finite.torque_limit, 34.0);
        assert!(
            serde_json::from_str::<Actuator>(r#"{"kp":1,"kd":0,"torque_limit":"lots"}"#).is_err()
        );
    }

    #[test]
    fn nan_command_is_refused() {
        let err = CommandBuffer::from_command(Command::Torque(&[0.0, f64::NAN]), 2).unwrap_err();
        assert!(err.to_string().contains("value 1 is NaN"), "{err}");
        assert!(CommandBuffer::from_command(Command::Torque(&[0.0]), 2).is_err());
    }
}
