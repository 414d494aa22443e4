//! Backend settings read from `WorldSpec::options`.

use serde_json::Value;
use signbot_core::sim::{backend_options, SimError};

/// How PD commands are applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PdMode {
    /// Implicit (backward-Euler) PD inside rapier's multibody solve: a joint spring and damper
    /// on the DoF while the law is below the torque limit, a force-limited joint motor when it
    /// saturates. Unconditionally stable; the default.
    Implicit,
    /// The SDK's explicit law ([`signbot_core::sim::CommandBuffer::torques`]) evaluated at the start
    /// of each step and applied as a joint torque. Unstable for stiff gains on light links.
    Explicit,
}

/// What to do with `<mesh>` collision geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshPolicy {
    /// Collide through each mesh's convex hull (STL or OBJ, found through the spec's
    /// `mesh_locator`; a missing or unreadable file is an error naming it). The default.
    ConvexHull,
    /// Skip mesh collisions (listed by [`crate::RapierWorld::skipped_meshes`]).
    Skip,
    /// Refuse the spec.
    Error,
}

/// The settings of a rapier world. Keys of `WorldSpec::options` (bare or prefixed `rapier.`;
/// keys prefixed with another backend's name, `mujoco.…`, are ignored):
///
/// | key | type | default | meaning |
/// | --- | --- | --- | --- |
/// | `solver_iterations` | integer ≥ 1 | 3 | rapier's solver substeps per step (`num_solver_iterations`) |
/// | `pgs_iterations` | integer ≥ 1 | 2 | PGS iterations per substep (`num_internal_pgs_iterations`) |
/// | `pd` | `"implicit"` / `"explicit"` | `"implicit"` | how PD commands are applied ([`PdMode`]) |
/// | `self_collision` | bool | false | collide the robot's links with each other (never parent/child) |
/// | `ccd` | bool | false | continuous collision detection on the robot's bodies |
/// | `mesh_collisions` | `"convex_hull"` / `"skip"` / `"error"` | `"convex_hull"` | mesh collision geometry ([`MeshPolicy`]) |
/// | `split_links` | array of link names | `[]` | cut the multibody at these links (see below) |
///
/// `split_links` trades exactness for speed: each named link (which must hang from its parent by
/// a fixed joint, e.g. a hand's base) and everything below it leave the robot's multibody. The
/// link becomes a free rigid body fixed to the rest of its body by a fixed *impulse* joint (a
/// constraint rapier's solver satisfies iteratively), and the bodies moving below it form a
/// multibody of their own. Every DoF stays a reduced coordinate; rapier's cost per step, which
/// grows as bodies × DoFs² of each multibody, drops several-fold for a 55-DoF humanoid cut at
/// its hands.
///
/// The defaults (3 substeps of 2 PGS iterations, rapier's own are 4 of 1) cut the cost of a
/// step by a quarter: each substep rebuilds every multibody's mass matrix, about 80 % of a step.
/// The implicit PD needs no substeps for stability; on H1 performing `h1_sign`'s sentence the
/// paper's tracking figures stay within 7 % of those at 4 substeps, and W1's MPC still turns to
/// within 1.5° of a person, which it misses by 2° at 2 substeps (README.md, Settings).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Solver substeps per step.
    pub solver_iterations: usize,
    /// PGS iterations per substep.
    pub pgs_iterations: usize,
    /// PD mode.
    pub pd: PdMode,
    /// Self-collision of the robot.
    pub self_collision: bool,
    /// CCD on the robot.
    pub ccd: bool,
    /// Mesh collisions.
    pub meshes: MeshPolicy,
    /// Links where the multibody is cut.
    pub split_links: Vec<String>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            solver_iterations: 3,
            pgs_iterations: 2,
            pd: PdMode::Implicit,
            self_collision: false,
            ccd: false,
            meshes: MeshPolicy::ConvexHull,
            split_links: Vec::new(),
        }
    }
}

fn invalid(detail: String) -> SimError {
    SimError::InvalidSpec { detail }
}

const KEYS: [&str; 7] = [
    "solver_iterations",
    "pgs_iterations",
    "pd",
    "self_collision",
    "ccd",
    "mesh_collisions",
    "split_links",
];

impl Settings {
    /// Reads the settings from a spec's options; unknown keys and wrong types are errors.
    pub fn from_options(options: &serde_json::Map<String, Value>) -> Result<Self, SimError> {
        let mut s = Self::default();
        for (key, bare, value) in backend_options(options, crate::NAME) {
            let count = |v: &Value| -> Result<usize, SimError> {
                match v.as_u64() {
                    Some(n) if (1..=1000).contains(&n) => Ok(n as usize),
                    _ => Err(invalid(format!(
                        "option '{key}' = {v}; expected an integer in 1..=1000"
                    ))),
                }
            };
            let flag = |v: &Value| -> Result<bool, SimError> {
                v.as_bool()
                    .ok_or_else(|| invalid(format!("option '{key}' = {v}; expected true or false")))
            };
            match bare {
                "solver_iterations" => s.solver_iterations = count(value)?,
                "pgs_iterations" => s.pgs_iterations = count(value)?,
                "self_collision" => s.self_collision = flag(value)?,
                "ccd" => s.ccd = flag(value)?,
                "pd" => {
                    s.pd = match value.as_str() {
                        Some("implicit") => PdMode::Implicit,
                        Some("explicit") => PdMode::Explicit,
                        _ => {
                            return Err(invalid(format!(
                                "option '{key}' = {value}; expected \"implicit\" or \"explicit\""
                            )))
                        }
                    }
                }
                "split_links" => {
                    let names = value.as_array().and_then(|a| {
                        a.iter()
                            .map(|v| v.as_str().map(str::to_owned))
                            .collect::<Option<Vec<_>>>()
                    });
                    s.split_links = names.ok_or_else(|| {
                        invalid(format!(
                            "option '{key}' = {value}; expected an array of link names"
                        ))
                    })?;
                }
                "mesh_collisions" => {
                    s.meshes = match value.as_str() {
                        Some("convex_hull") => MeshPolicy::ConvexHull,
                        Some("skip") => MeshPolicy::Skip,
                        Some("error") => MeshPolicy::Error,
                        _ => {
                            return Err(invalid(format!(
                                "option '{key}' = {value}; expected \"convex_hull\", \"skip\" \
                                 or \"error\""
                            )))
                        }
                    }
                }
                _ => {
                    return Err(invalid(format!(
                        "unknown option '{key}' for the rapier backend; known: {}",
                        KEYS.join(", ")
                    )))
                }
            }
        }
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
            "solver_iterations": 8, "rapier.pd": "explicit", "mujoco.iterations": 50
        })))
        .unwrap();
        assert_eq!(s.solver_iterations, 8);
        assert_eq!(s.pd, PdMode::Explicit);
        let e = Settings::from_options(&map(json!({"solver_iterations": 0}))).unwrap_err();
        assert!(e.to_string().contains("solver_iterations"), "{e}");
        let e = Settings::from_options(&map(json!({"iterations": 3}))).unwrap_err();
        assert!(e.to_string().contains("unknown option 'iterations'"), "{e}");
        let e = Settings::from_options(&map(json!({"pd": "magic"}))).unwrap_err();
        assert!(e.to_string().contains("implicit"), "{e}");
    }
}
