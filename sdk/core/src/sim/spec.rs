//! What a backend needs to build a world: plain data, serializable, so it crosses the plugin ABI
//! as JSON unchanged.

use serde::{Deserialize, Serialize};

use super::actuation::Actuator;
use super::{MassChange, MassPolicy};
use crate::embodiment::EmbodimentSpec;
use crate::model::mesh_path::MeshLocator;
use crate::model::{BaseJoint, LoadOptions, Repair, RobotModel};

/// A flat ground plane at z = 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ground {
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Restitution (0: no bounce).
    pub restitution: f64,
}

impl Default for Ground {
    fn default() -> Self {
        Self {
            friction: 1.0,
            restitution: 0.0,
        }
    }
}

/// A spec's model with its contact links resolved ([`WorldSpec::resolve`]).
#[derive(Debug, Clone)]
pub struct ResolvedSpec {
    /// The robot model.
    pub model: RobotModel,
    /// Link index of each contact link, in the spec's order.
    pub contact_links: Vec<usize>,
    /// For each link, its slot in `contact_links` (if it is one).
    pub contact_slot: Vec<Option<usize>>,
    /// What lenient loading repaired in the URDF (merged frames, assumed limits, …).
    pub repairs: Vec<Repair>,
    /// What the spec's [`MassPolicy`] changed.
    pub mass_changes: Vec<MassChange>,
}

/// A world to build: one robot, optionally a ground plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldSpec {
    /// The robot's name.
    pub robot: String,
    /// The robot's URDF text.
    pub urdf: String,
    /// Whether the root link floats (true) or is bolted to the world (false).
    pub floating_base: bool,
    /// Physics time step \[s\].
    pub dt: f64,
    /// Gravity [m/s²] in the world frame.
    pub gravity: [f64; 3],
    /// The ground plane, if any.
    pub ground: Option<Ground>,
    /// One actuator per DoF, canonical order.
    pub actuators: Vec<Actuator>,
    /// Links whose contact forces the state reports, in this order.
    pub contact_links: Vec<String>,
    /// Initial configuration (nq; floating base `[x y z qx qy qz qw, joints]`, quaternion xyzw).
    pub initial_q: Vec<f64>,
    /// Initial velocity (nv; floating base `[v_lin, ω]` in the base frame, then joint rates).
    pub initial_v: Vec<f64>,
    /// Seed of everything random inside the backend.
    pub seed: u64,
    /// What to do with moving bodies a physics engine cannot simulate (refuse them, by
    /// default, or fix them as named: [`MassPolicy`]).
    #[serde(default)]
    pub mass_policy: MassPolicy,
    /// Where the URDF's mesh files are (its folder, the `package://` search list): a backend
    /// that loads collision meshes locates them with it, when it needs them.
    #[serde(default)]
    pub mesh_locator: MeshLocator,
    /// Backend-specific settings (e.g. solver iterations), by key: bare, or prefixed with the
    /// backend's name to address one backend only ([`super::backend_options`]).
    #[serde(default)]
    pub options: serde_json::Map<String, serde_json::Value>,
    /// DoFs driven kinematically rather than simulated, by name or glob pattern over the
    /// model's DoF names (e.g. a humanoid's fingers): every backend simulates them as fixed
    /// joints at their initial position (their links' mass lumped into the parent body) and
    /// reports them at their PD targets, clamped to the joint limits
    /// ([`super::kinematic_joints`]). Empty: every DoF is simulated.
    #[serde(default)]
    pub kinematic_joints: Vec<String>,
}

impl WorldSpec {
    /// The world of an embodiment: its URDF, PD gains and torque limits, contact links, default
    /// pose at the spawn height, physics dt from its rates, standard gravity and a ground plane.
    pub fn for_embodiment(spec: &EmbodimentSpec) -> Self {
        let model = spec.model();
        let actuators = spec
            .pd_gains()
            .iter()
            .map(|g| Actuator {
                kp: g.kp,
                kd: g.kd,
                torque_limit: g.torque_limit,
            })
            .collect();
        Self {
            robot: spec.name().to_owned(),
            urdf: spec.urdf().to_owned(),
            floating_base: model.is_floating(),
            dt: spec.rates().physics_dt(),
            gravity: model.gravity().into(),
            ground: Some(Ground::default()),
            actuators,
            contact_links: spec
                .contact_links()
                .iter()
                .map(|&l| model.links()[l].name.clone())
                .collect(),
            initial_q: spec.default_configuration(),
            initial_v: vec![0.0; model.nv()],
            seed: 0,
            mass_policy: spec.mass_policy(),
            mesh_locator: MeshLocator::with_env(
                spec.urdf_path().parent().map(Into::into),
                spec.package_paths().to_vec(),
            ),
            options: Default::default(),
            kinematic_joints: spec.kinematic_joints().to_vec(),
        }
    }

    /// A world for a bare URDF: dt 5 ms, standard gravity, no ground, actuators with zero gains
    /// and the URDF effort limits, the neutral configuration at rest.
    pub fn from_urdf(urdf: &str, floating_base: bool) -> Result<Self, crate::model::ModelError> {
        let base = if floating_base {
            BaseJoint::Floating
        } else {
            BaseJoint::Fixed
        };
        let (model, _) = RobotModel::from_urdf_str_with(urdf, base, LoadOptions::lenient())?;
        let actuators = model
            .dof_joints()
            .iter()
            .map(|&j| Actuator {
                kp: 0.0,
                kd: 0.0,
                torque_limit: model.joints()[j].limits.effort,
            })
            .collect();
        Ok(Self {
            robot: model.name().to_owned(),
            urdf: urdf.to_owned(),
            floating_base,
            dt: 0.005,
            gravity: model.gravity().into(),
            ground: None,
            actuators,
            contact_links: Vec::new(),
            initial_q: model.neutral_configuration().as_slice().to_vec(),
            initial_v: vec![0.0; model.nv()],
            seed: 0,
            mass_policy: MassPolicy::default(),
            mesh_locator: MeshLocator::with_env(None, Vec::new()),
            options: Default::default(),
            kinematic_joints: Vec::new(),
        })
    }

    /// The robot model of the spec (URDF parsed with its base), its actuators checked (one per
    /// DoF, finite non-negative gains, positive limits) and its contact links resolved to link
    /// indices, as every backend needs them before building a world.
    pub fn resolve(&self) -> Result<ResolvedSpec, super::SimError> {
        let invalid = |detail: String| super::SimError::InvalidSpec { detail };
        let base = if self.floating_base {
            BaseJoint::Floating
        } else {
            BaseJoint::Fixed
        };
        // Lenient, as every URDF loads (issue 20): what matters to a physics engine is checked
        // (and fixed if asked) by the mass policy below.
        let (mut model, repairs) =
            RobotModel::from_urdf_str_with(&self.urdf, base, LoadOptions::lenient())
                .map_err(|e| invalid(format!("URDF: {e}")))?;
        let mass_changes = self.mass_policy.apply(&mut model)?;
        let dof = model.dof();
        if self.actuators.len() != dof {
            return Err(invalid(format!(
                "{} actuators for {dof} DoFs",
                self.actuators.len()
            )));
        }
        for ((i, a), name) in self.actuators.iter().enumerate().zip(model.dof_names()) {
            if !(a.kp.is_finite() && a.kp >= 0.0 && a.kd.is_finite() && a.kd >= 0.0) {
                return Err(invalid(format!(
                    "actuator {i} ('{name}'): kp = {}, kd = {}; expected finite values >= 0",
                    a.kp, a.kd
                )));
            }
            if a.torque_limit.is_nan() || a.torque_limit <= 0.0 {
                return Err(invalid(format!(
                    "actuator {i} ('{name}'): torque limit {}; expected a value > 0",
                    a.torque_limit
                )));
            }
        }
        let mut contact_slot = vec![None; model.links().len()];
        let mut contact_links = Vec::with_capacity(self.contact_links.len());
        for (slot, name) in self.contact_links.iter().enumerate() {
            let l = model
                .link_id(name)
                .ok_or_else(|| invalid(format!("contact link '{name}' is not in the URDF")))?;
            if contact_slot[l].is_some() {
                return Err(invalid(format!("contact link '{name}' is listed twice")));
            }
            contact_slot[l] = Some(slot);
            contact_links.push(l);
        }
        Ok(ResolvedSpec {
            model,
            contact_links,
            contact_slot,
            repairs,
            mass_changes,
        })
    }

    /// Checks what surrounds the robot, as every backend must before building a world: a
    /// positive, finite time step whose rate `1 / dt` is in
    /// [`RATE_RANGE`](crate::limits::RATE_RANGE), finite gravity and, with a ground, a finite
    /// friction >= 0.
    /// (Restitution is left to the backends: what they support differs.)
    pub fn check_environment(&self) -> Result<(), super::SimError> {
        let invalid = |detail: String| super::SimError::InvalidSpec { detail };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(invalid(format!(
                "dt = {} s; expected a positive time step",
                self.dt
            )));
        }
        // A time step of 1e-12 s would have every episode take 1e12 steps a simulated second.
        crate::limits::check_rate("the physics rate 1/dt", 1.0 / self.dt)
            .map_err(|e| invalid(format!("dt = {} s: {e}", self.dt)))?;
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err(invalid(format!("gravity {:?} is not finite", self.gravity)));
        }
        if let Some(g) = &self.ground {
            if !(g.friction.is_finite() && g.friction >= 0.0) {
                return Err(invalid(format!(
                    "ground friction {}; expected a finite value >= 0",
                    g.friction
                )));
            }
        }
        Ok(())
    }

    /// The ground's friction coefficient, or the default [`Ground`]'s when there is no ground
    /// (what [`DynamicsParams::nominal`](super::DynamicsParams::nominal) starts from).
    pub fn ground_friction(&self) -> f64 {
        self.ground.unwrap_or_default().friction
    }

    /// The same spec with a backend option set (see [`super::backend_options`] for the keys).
    pub fn with_option(mut self, key: &str, value: serde_json::Value) -> Self {
        self.options.insert(key.to_owned(), value);
        self
    }

    /// The same spec with another time step.
    pub fn with_dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// The same spec without a ground plane.
    pub fn without_ground(mut self) -> Self {
        self.ground = None;
        self
    }

    /// The same spec with these DoFs (names or glob patterns) driven kinematically
    /// ([`super::kinematic_joints`]).
    pub fn with_kinematic_joints<S: Into<String>>(
        mut self,
        joints: impl IntoIterator<Item = S>,
    ) -> Self {
        self.kinematic_joints = joints.into_iter().map(Into::into).collect();
        self
    }

    /// The same spec with another seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
}
