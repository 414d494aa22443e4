//! Backend settings read from `WorldSpec::options`.

use std::collections::BTreeMap;

use serde_json::Value;
use signbot_core::sim::{backend_options, SimError};

/// How PD commands are applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PdMode {
    /// MuJoCo position servos (`<position kp kv>`, i.e. a `general` actuator with an affine bias)
    /// integrated by MuJoCo's `discrete` integrator, which solves each step in the effective
    /// metric `M + h D + h² K` and so treats the stiffness **and** the damping of the servo
    /// implicitly (backward Euler); the torque limit clips the end-of-step torque. Stable for
    /// stiff gains on light links (SignBot's Kp 10000 / Kd 0 fingers at 5 ms). The default.
    Implicit,
    /// The SDK's explicit law ([`signbot_core::sim::CommandBuffer::torques`]) evaluated from the state
    /// at the start of each step and applied through `<motor>` actuators. Unstable for stiff
    /// gains on light links.
    Explicit,
}

/// What to do with `<mesh>` collision geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshPolicy {
    /// Load each mesh (STL or OBJ, found through the spec's `mesh_locator`) as a MuJoCo mesh
    /// asset, which MuJoCo collides through its convex hull; a missing file is an error naming
    /// it. The default.
    Load,
    /// Skip mesh collisions (listed by `skipped_meshes` and as comments in the MJCF).
    Skip,
    /// Refuse the spec.
    Error,
}

/// MuJoCo's numerical integrators (`<option integrator>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Semi-implicit Euler (joint damping implicit).
    Euler,
    /// 4th-order Runge-Kutta.
    Rk4,
    /// Implicit in velocity.
    Implicit,
    /// Implicit in velocity, without the RNE derivative.
    ImplicitFast,
    /// The constraint solve in the effective metric `M + h D + h² K`: stiffness and damping of
    /// springs and position servos implicit.
    Discrete,
}

impl Integrator {
    /// The MJCF name.
    pub fn mjcf_name(self) -> &'static str {
        match self {
            Self::Euler => "Euler",
            Self::Rk4 => "RK4",
            Self::Implicit => "implicit",
            Self::ImplicitFast => "implicitfast",
            Self::Discrete => "discrete",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        Some(match s.to_ascii_lowercase().as_str() {
            "euler" => Self::Euler,
            "rk4" => Self::Rk4,
            "implicit" => Self::Implicit,
            "implicitfast" => Self::ImplicitFast,
            "discrete" => Self::Discrete,
            _ => return None,
        })
    }
}

/// Rotor inertia added to the DoF joints (MJCF `armature`; the URDF has none).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Armature {
    /// None.
    #[default]
    None,
    /// The same value on every DoF joint [kg·m² or kg].
    All(f64),
    /// By joint name; joints not named get none.
    ByJoint(BTreeMap<String, f64>),
}

impl Armature {
    /// The armature of a joint.
    pub fn of(&self, joint: &str) -> f64 {
        match self {
            Self::None => 0.0,
            Self::All(a) => *a,
            Self::ByJoint(map) => map.get(joint).copied().unwrap_or(0.0),
        }
    }
}

/// The settings of a MuJoCo world. Keys of `WorldSpec::options` (bare or prefixed `mujoco.`;
/// keys prefixed with another backend's name, `rapier.…`, are ignored):
///
/// | key | type | default | meaning |
/// | --- | --- | --- | --- |
/// | `pd` | `"implicit"` / `"explicit"` | `"implicit"` | how PD commands are applied ([`PdMode`]) |
/// | `integrator` | `"euler"`, `"rk4"`, `"implicit"`, `"implicitfast"`, `"discrete"` | `discrete` (implicit PD), `implicitfast` (explicit PD) | MuJoCo's integrator ([`Integrator`]) |
/// | `iterations` | integer ≥ 1 | 100 | constraint solver iterations |
/// | `self_collision` | bool | false | collide the robot's links with each other (never parent/child) |
/// | `mesh_collisions` | `"load"` / `"skip"` / `"error"` | `"load"` | mesh collision geometry ([`MeshPolicy`]) |
/// | `armature` | number ≥ 0, or `{joint: number}` | none | rotor inertia on the DoF joints ([`Armature`]) |
/// | `memory_mib` | integer ≥ 1 | 16 | MuJoCo's arena (contacts, constraints) per world \[MiB\] |
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// PD mode.
    pub pd: PdMode,
    /// Integrator.
    pub integrator: Integrator,
    /// Solver iterations.
    pub iterations: usize,
    /// Self-collision of the robot.
    pub self_collision: bool,
    /// Mesh collisions.
    pub meshes: MeshPolicy,
    /// Armature of the DoF joints.
    pub armature: Armature,
    /// Arena size \[MiB\].
    pub memory_mib: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            pd: PdMode::Implicit,
            integrator: Integrator::Discrete,
            iterations: 100,
            self_collision: false,
            meshes: MeshPolicy::Load,
            armature: Armature::None,
            memory_mib: 16,
        }
    }
}

fn invalid(detail: String) -> SimError {
    SimError::InvalidSpec { detail }
}

const KEYS: [&str; 7] = [
    "pd",
    "integrator",
    "iterations",
    "self_collision",
    "mesh_collisions",
    "armature",
    "memory_mib",
];

fn armature_value(key: &str, joint: Option<&str>, v: &Value) -> Result<f64, SimError> {
    match v.as_f64() {
        Some(a) if a.is_finite() && a >= 0.0 => Ok(a),
        _ => Err(invalid(match joint {
            Some(j) => format!("option '{key}': armature of '{j}' = {v}; expected a number >= 0"),
            None => format!("option '{key}' = {v}; expected a number >= 0 or {{joint: number}}"),
        })),
    }
}

impl Settings {
    /// Reads the settings from a spec's options; unknown keys and wrong types are errors.
    pub fn from_options(options: &serde_json::Map<String, Value>) -> Result<Self, SimError> {
        let mut s = Self::default();
        let mut integrator = None;
        for (key, bare, value) in backend_options(options, crate::NAME) {
            let count = |v: &Value, max: u64| -> Result<usize, SimError> {
                match v.as_u64() {
                    Some(n) if (1..=max).contains(&n) => Ok(n as usize),
                    _ => Err(invalid(format!(
                        "option '{key}' = {v}; expected an integer in 1..={max}"
                    ))),
                }
            };
            let choice = |v: &Value, choices: &[&str]| -> Result<String, SimError> {
                match v.as_str() {
                    Some(c) if choices.contains(&c.to_ascii_lowercase().as_str()) => {
                        Ok(c.to_ascii_lowercase())
                    }
                    _ => Err(invalid(format!(
                        "option '{key}' = {v}; expected one of {}",
                        choices
                            .iter()
                            .map(|c| format!("\"{c}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))),
                }
            };
            match bare {
                "pd" => {
                    s.pd = match choice(value, &["implicit", "explicit"])?.as_str() {
                        "implicit" => PdMode::Implicit,
                        _ => PdMode::Explicit,
                    }
                }
                "integrator" => {
                    let name = choice(
                        value,
                        &["euler", "rk4", "implicit", "implicitfast", "discrete"],
                    )?;
                    integrator = Integrator::parse(&name);
                }
                "iterations" => s.iterations = count(value, 10_000)?,
                "memory_mib" => s.memory_mib = count(value, 16_384)?,
                "self_collision" => {
                    s.self_collision = value.as_bool().ok_or_else(|| {
                        invalid(format!("option '{key}' = {value}; expected true or false"))
                    })?
                }
                "mesh_collisions" => {
                    s.meshes = match choice(value, &["load", "skip", "error"])?.as_str() {
                        "load" => MeshPolicy::Load,
                        "skip" => MeshPolicy::Skip,
                        _ => MeshPolicy::Error,
                    }
                }
                "armature" => {
                    s.armature = match value {
                        Value::Object(map) => {
                            let mut out = BTreeMap::new();
                            for (joint, v) in map {
                                out.insert(joint.clone(), armature_value(key, Some(joint), v)?);
                            }
                            Armature::ByJoint(out)
                        }
                        v => Armature::All(armature_value(key, None, v)?),
                    }
                }
                _ => {
                    return Err(invalid(format!(
                        "unknown option '{key}' for the mujoco backend; known: {}",
                        KEYS.join(", ")
                    )))
                }
            }
        }
        s.integrator = integrator.unwrap_or(match s.pd {
            PdMode::Implicit => Integrator::Discrete,
            PdMode::Explicit => Integrator::ImplicitFast,
        });
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn map(v: Value) -> serde_json::Map<String, Value> {
        v.as_object().unwrap().clone()
    }

    #[test]
    fn options_parse_and_errors_name_the_key() {
        let s = Settings::from_options(&map(json!({
            "iterations": 50, "mujoco.pd": "explicit", "rapier.solver_iterations": 8,
            "armature": {"knee": 0.01}
        })))
        .unwrap();
        assert_eq!(s.iterations, 50);
        assert_eq!(s.pd, PdMode::Explicit);
        assert_eq!(
            s.integrator,
            Integrator::ImplicitFast,
            "explicit PD default"
        );
        assert_eq!(s.armature.of("knee"), 0.01);
        assert_eq!(s.armature.of("hip"), 0.0);
        assert_eq!(
            Settings::from_options(&map(json!({}))).unwrap().integrator,
            Integrator::Discrete
        );
        let e = Settings::from_options(&map(json!({"iterations": 0}))).unwrap_err();
        assert!(e.to_string().contains("iterations"), "{e}");
        let e = Settings::from_options(&map(json!({"solver_iterations": 3}))).unwrap_err();
        assert!(
            e.to_string().contains("unknown option 'solver_iterations'"),
            "{e}"
        );
        let e = Settings::from_options(&map(json!({"integrator": "verlet"}))).unwrap_err();
        assert!(e.to_string().contains("\"discrete\""), "{e}");
        let e = Settings::from_options(&map(json!({"armature": -1.0}))).unwrap_err();
        assert!(e.to_string().contains(">= 0"), "{e}");
    }
}
