//! Kinematically driven joints ([`WorldSpec::kinematic_joints`]): DoFs set by position each step
//! instead of simulated, honoured the same way by every backend.
//!
//! SignBot drives a humanoid's fingers by position (Qiao et al., §IV-B: the hands are tracked by
//! the upper-body tracker, not by the policy, and their dynamics do not matter to the balance the
//! policy keeps). In a reduced-coordinate engine the fingers are most of the cost: rapier builds
//! the multibody mass matrix in `O(links · DoF²)` per substep, and a humanoid's two hands are a
//! third of its links and half its DoFs. So a spec may name DoFs to drive kinematically, and
//! every backend then sees a **reduced model**:
//!
//! - each kinematic joint (and every mimic joint following one) is a **fixed** joint at its
//!   **rest position** — the spec's initial position clamped to the joint's limits (a mimic
//!   joint at `multiplier · rest + offset`) — so its links' mass, inertia and collision shapes
//!   merge into the parent body, as lenient loading merges every fixed joint, at that pose;
//! - the other DoFs, the base, the contacts and the links are simulated as usual.
//!
//! [`KinematicWorld`] wraps the backend's world of the reduced model and shows the **full**
//! model to its caller: commands, state, torques and link poses in the full canonical DoF order,
//! mapped by name. A kinematic DoF's reported position is its PD target clamped to the joint's
//! position limits (not rate-limited by the velocity limit: the upper-body tracker that writes the
//! targets is already jerk- and velocity-limited, §IV-B, and the DoF follows its target exactly);
//! its velocity is that position's finite difference over the step; its torque is reported as 0
//! (no actuator effort is simulated). A torque command holds the kinematic DoFs where they are.
//! A reset puts them at the reset position and velocity.
//!
//! # What the reduction costs in accuracy
//!
//! - **Mass distribution.** The kinematic links' mass stays where the rest pose puts it, while
//!   the reported pose moves. At the rest pose the reduced model's total mass, centre of mass and
//!   every subtree's gravity torque equal the full model's exactly (lumping is exact at the pose
//!   it is done at). Elsewhere the robot's first moment of mass is off by at most
//!   [`KinematicJoints::mass_moment_bound`]: `Σ_l m_l Σ_j 2 L_j sin(min(Δ_j, π)/2)` over the
//!   kinematic links `l` and the kinematic joints `j` above them, with `Δ_j` the joint's largest
//!   excursion from rest within its limits and `L_j` the chain length from the joint to the
//!   link's centre of mass (each rotation moves a point by at most the chord at its distance
//!   from the axis; prismatic joints add their travel). The centre of mass of the whole robot is
//!   off by that divided by its mass; [`KinematicJoints::mass_moment_error`] gives the actual
//!   error at a configuration.
//! - **Inertial reaction.** The fingers' own accelerations push nothing on the hand (at most the
//!   finger mass times its acceleration), and their rotational inertia stays at the rest pose.
//! - **Collisions.** The kinematic links' collision shapes stay on the parent body at the rest
//!   pose. The SDK's backends collide robot links with the ground only (self-collision is off by
//!   default) and a humanoid's ground contacts are its feet, so a finger's shape never touches
//!   anything; with self-collision on, fingers collide at their rest pose.
//!
//! A backend honours the option by calling [`create_world`] first in its
//! [`PhysicsBackend::create_world`]: the reduced spec it gets back names no kinematic joint, so
//! the backend builds it as any other. The plugin host does the same on its side of the C ABI,
//! so a backend plugin gets the reduced spec (one built against an older core honours the option
//! without knowing it).

use std::collections::HashMap;

use nalgebra::{Rotation3, UnitQuaternion, Vector3};

use super::{
    check_configuration, check_input, check_link_poses, Command, CommandBuffer, DynamicsParams,
    PhysicsBackend, Pose, RobotState, SimError, World, WorldDims, WorldSpec,
};
use crate::kinematics::{center_of_mass, forward_kinematics, link_pose};
use crate::model::{BaseJoint, JointKind, LoadOptions, RobotModel};
use crate::spatial::{axis_angle_rotation, Se3};

const OPTION: &str = "kinematic_joints";

fn invalid(detail: impl Into<String>) -> SimError {
    SimError::InvalidSpec {
        detail: format!("{OPTION}: {}", detail.into()),
    }
}

/// Builds the world of `spec` on `backend` when the spec names kinematic joints: the backend's
/// world of the reduced model, wrapped in a [`KinematicWorld`]. `None` when it names none (the
/// backend then builds `spec` itself).
///
/// ```
/// use signbot_core::sim::{reference::ReferenceBackend, Command, PhysicsBackend, WorldSpec};
///
/// let urdf = r#"<robot name="arm"><link name="base"/>
///   <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
///     <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="5"/></joint>
///   <link name="arm"><inertial><origin xyz="0 0 -0.3"/><mass value="1"/>
///     <inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
///   <joint name="finger" type="revolute"><parent link="arm"/><child link="tip"/>
///     <origin xyz="0 0 -0.6"/><axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="5"/></joint>
///   <link name="tip"><inertial><origin xyz="0 0 -0.05"/><mass value="0.05"/>
///     <inertia ixx="1e-5" iyy="1e-5" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
/// </robot>"#;
/// let spec = WorldSpec::from_urdf(urdf, false)?.with_kinematic_joints(["finger"]);
/// let mut world = ReferenceBackend.create_world(&spec)?;
/// assert_eq!(world.dims().dof, 2, "the caller sees every DoF");
/// world.command(Command::Pd { targets: &[0.0, 2.0], feedforward: None })?;
/// world.step()?;
/// assert_eq!(world.state().q[1], 1.5, "the finger is at its target, clamped to its limit");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn create_world(
    backend: &dyn PhysicsBackend,
    spec: &WorldSpec,
) -> Result<Option<Box<dyn World>>, SimError> {
    if spec.kinematic_joints.is_empty() {
        return Ok(None);
    }
    let plan = KinematicJoints::new(spec)?;
    let inner = backend.create_world(plan.reduced_spec())?;
    Ok(Some(Box::new(KinematicWorld::new(plan, inner, spec)?)))
}

/// A spec's kinematic joints resolved against its model: the reduced spec a backend builds and
/// the maps between the full and the reduced DoFs.
#[derive(Debug, Clone)]
pub struct KinematicJoints {
    full: RobotModel,
    reduced: WorldSpec,
    /// Full DoF index of each kinematic DoF, canonical order.
    kinematic: Vec<usize>,
    /// Full DoF index of each reduced DoF.
    simulated: Vec<usize>,
    /// Rest position of each kinematic DoF.
    rest: Vec<f64>,
    /// Position limits of each kinematic DoF.
    limits: Vec<(f64, f64)>,
    /// Links moved by a kinematic joint, each with the link its pose is taken relative to (the
    /// parent link of the topmost kinematic joint above it).
    frozen_links: Vec<(usize, usize)>,
    lumped_mass: f64,
    moment_bound: f64,
}

impl KinematicJoints {
    /// Resolves `spec.kinematic_joints` (DoF names or glob patterns) and builds the reduced
    /// spec. An entry naming no DoF is [`SimError::UnknownJoint`].
    pub fn new(spec: &WorldSpec) -> Result<Self, SimError> {
        let base = if spec.floating_base {
            BaseJoint::Floating
        } else {
            BaseJoint::Fixed
        };
        let (full, _) = RobotModel::from_urdf_str_with(&spec.urdf, base, LoadOptions::lenient())
            .map_err(|e| SimError::InvalidSpec {
                detail: format!("URDF: {e}"),
            })?;
        let dof = full.dof();
        if spec.actuators.len() != dof {
            return Err(SimError::InvalidSpec {
                detail: format!("{} actuators for {dof} DoFs", spec.actuators.len()),
            });
        }
        check_configuration("initial q", &spec.initial_q, &full)?;
        check_input("initial v", &spec.initial_v, full.nv())?;

        let mut is_kinematic = vec![false; dof];
        for entry in &spec.kinematic_joints {
            for d in matching_dofs(&full, entry)? {
                is_kinematic[d] = true;
            }
        }
        let kinematic: Vec<usize> = (0..dof).filter(|&d| is_kinematic[d]).collect();
        let simulated: Vec<usize> = (0..dof).filter(|&d| !is_kinematic[d]).collect();
        let joint_of = |d: usize| &full.joints()[full.dof_joints()[d]];
        let limits: Vec<(f64, f64)> = kinematic
            .iter()
            .map(|&d| (joint_of(d).limits.lower, joint_of(d).limits.upper))
            .collect();
        let q0 = full.q_offset();
        let rest: Vec<f64> = kinematic
            .iter()
            .zip(&limits)
            .map(|(&d, &(lo, hi))| spec.initial_q[q0 + d].max(lo).min(hi))
            .collect();

        // The joints to freeze (kinematic DoFs and the mimic joints following them) and where.
        let mut frozen: HashMap<usize, f64> = HashMap::new();
        let mut rest_of_dof = vec![None; dof];
        for (&d, &r) in kinematic.iter().zip(&rest) {
            rest_of_dof[d] = Some(r);
        }
        for (j, joint) in full.joints().iter().enumerate() {
            if let Some(d) = joint.dof {
                if let Some(r) = rest_of_dof[d] {
                    frozen.insert(j, r);
                }
            } else if let Some(m) = joint.mimic {
                if let Some(r) = full.joints()[m.source].dof.and_then(|d| rest_of_dof[d]) {
                    frozen.insert(j, m.multiplier * r + m.offset);
                }
            }
        }

        let urdf = frozen_urdf(&spec.urdf, &full, &frozen)?;
        let (reduced_model, _) =
            RobotModel::from_urdf_str_with(&urdf, base, LoadOptions::lenient())
                .map_err(|e| invalid(format!("the reduced URDF does not load: {e}")))?;
        // The reduced model must be the full one minus the kinematic DoFs, links unchanged.
        let names: Vec<&str> = full.dof_names().collect();
        let expected: Vec<&str> = simulated.iter().map(|&d| names[d]).collect();
        let got: Vec<&str> = reduced_model.dof_names().collect();
        let same_links = reduced_model.links().len() == full.links().len()
            && reduced_model
                .links()
                .iter()
                .zip(full.links())
                .all(|(a, b)| a.name == b.name);
        if got != expected || !same_links {
            return Err(invalid(
                "the reduced model's DoFs or links differ from the full model's (a URDF the \
                 rewrite does not preserve)",
            ));
        }

        let v0 = full.v_offset();
        let pick = |values: &[f64], offset: usize| -> Vec<f64> {
            let mut out = values[..offset].to_vec();
            out.extend(simulated.iter().map(|&d| values[offset + d]));
            out
        };
        let reduced = WorldSpec {
            urdf,
            actuators: simulated.iter().map(|&d| spec.actuators[d]).collect(),
            initial_q: pick(&spec.initial_q, q0),
            initial_v: pick(&spec.initial_v, v0),
            kinematic_joints: Vec::new(),
            ..spec.clone()
        };

        let (frozen_links, lumped_mass, moment_bound) = lumping(&full, &frozen, &rest_of_dof);
        Ok(Self {
            full,
            reduced,
            kinematic,
            simulated,
            rest,
            limits,
            frozen_links,
            lumped_mass,
            moment_bound,
        })
    }

    /// The spec of the reduced model, as the backend builds it.
    pub fn reduced_spec(&self) -> &WorldSpec {
        &self.reduced
    }

    /// The full model.
    pub fn model(&self) -> &RobotModel {
        &self.full
    }

    /// The kinematic DoFs (full canonical indices, ascending).
    pub fn kinematic_dofs(&self) -> &[usize] {
        &self.kinematic
    }

    /// The full DoF index of each DoF of the reduced model.
    pub fn simulated_dofs(&self) -> &[usize] {
        &self.simulated
    }

    /// The rest position of each kinematic DoF (where the reduced model holds it) [rad or m].
    pub fn rest_positions(&self) -> &[f64] {
        &self.rest
    }

    /// The mass of the links moved by kinematic joints, lumped into their parents \[kg\].
    pub fn lumped_mass(&self) -> f64 {
        self.lumped_mass
    }

    /// An upper bound of the error of the robot's first moment of mass `Σ m c` \[kg·m\] over
    /// every configuration of the kinematic DoFs within their limits (see the module's
    /// documentation); divided by the total mass it bounds the centre of mass's error, times
    /// `|g|` the gravity torque's.
    pub fn mass_moment_bound(&self) -> f64 {
        self.moment_bound
    }

    /// The actual error of the first moment of mass \[kg·m\] at the full configuration `q`
    /// (nq): `M · |c(q) − c(q_rest)|`, with `q_rest` equal to `q` but the kinematic DoFs at rest.
    pub fn mass_moment_error(&self, q: &[f64]) -> Result<f64, SimError> {
        check_configuration("q", q, &self.full)?;
        let mut data = self.full.data();
        let at = |q: &[f64], data: &mut crate::model::ModelData| {
            center_of_mass(&self.full, data, q).map_err(|e| SimError::InvalidInput {
                what: "q".into(),
                detail: e.to_string(),
            })
        };
        let actual = at(q, &mut data)?;
        let mut q_rest = q.to_vec();
        let q0 = self.full.q_offset();
        for (&d, &r) in self.kinematic.iter().zip(&self.rest) {
            q_rest[q0 + d] = r;
        }
        let lumped = at(&q_rest, &mut data)?;
        Ok(self.moving_mass() * (actual - lumped).norm())
    }

    fn moving_mass(&self) -> f64 {
        self.full
            .moving_bodies()
            .map(|b| self.full.bodies()[b].inertia.mass)
            .sum()
    }

    fn clamp(&self, k: usize, q: f64) -> f64 {
        let (lo, hi) = self.limits[k];
        q.max(lo).min(hi)
    }
}

/// Whether a kinematic-joints entry is a glob pattern.
fn is_pattern(s: &str) -> bool {
    s.contains(['*', '?', '['])
}

/// The DoFs an entry (a DoF name or a glob pattern over DoF names) selects.
fn matching_dofs(model: &RobotModel, entry: &str) -> Result<Vec<usize>, SimError> {
    let unknown = |detail: String| SimError::UnknownJoint {
        option: OPTION.into(),
        detail,
    };
    if !is_pattern(entry) {
        if let Some(d) = model.dof_id(entry) {
            return Ok(vec![d]);
        }
        let hint = match model.joint_id(entry).map(|j| &model.joints()[j]) {
            Some(j) if j.mimic.is_some() => {
                " (a mimic joint: name the joint it mimics, it follows)"
            }
            Some(j) if j.kind == JointKind::Fixed => " (a fixed joint)",
            Some(_) => " (the floating base)",
            None => "",
        };
        return Err(unknown(format!(
            "'{entry}' is not a DoF of the model{hint}"
        )));
    }
    let pattern = glob::Pattern::new(entry)
        .map_err(|e| unknown(format!("'{entry}' is not a valid glob pattern: {}", e.msg)))?;
    let dofs: Vec<usize> = model
        .dof_names()
        .enumerate()
        .filter(|(_, n)| pattern.matches(n))
        .map(|(d, _)| d)
        .collect();
    if dofs.is_empty() {
        return Err(unknown(format!("the pattern '{entry}' matches no DoF")));
    }
    Ok(dofs)
}

/// The URDF with each joint of `frozen` (index → position) a fixed joint at that position: its
/// origin composed with the joint's motion there, its mimic coupling dropped.
fn frozen_urdf(
    text: &str,
    model: &RobotModel,
    frozen: &HashMap<usize, f64>,
) -> Result<String, SimError> {
    let mut robot = urdf_rs::read_from_string(text)
        .map_err(|e| invalid(format!("re-reading the URDF: {e}")))?;
    for joint in &mut robot.joints {
        let Some(j) = model.joint_id(&joint.name) else {
            continue;
        };
        let Some(&position) = frozen.get(&j) else {
            continue;
        };
        let axis = model.joints()[j].axis;
        let motion = match model.joints()[j].kind {
            JointKind::Prismatic => Se3::from_translation(axis * position),
            _ => Se3::new(axis_angle_rotation(&axis, position), Vector3::zeros()),
        };
        let origin = Se3::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0).compose(&motion);
        let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(origin.rotation).euler_angles();
        joint.origin.xyz.0 = origin.translation.into();
        joint.origin.rpy.0 = [roll, pitch, yaw];
        joint.joint_type = urdf_rs::JointType::Fixed;
        joint.mimic = None;
    }
    urdf_rs::write_to_string(&robot).map_err(|e| invalid(format!("writing the reduced URDF: {e}")))
}

/// The links moved by frozen joints (each with its anchor link), their mass, and the bound of
/// the first moment's error (see the module's documentation).
fn lumping(
    model: &RobotModel,
    frozen: &HashMap<usize, f64>,
    rest_of_dof: &[Option<f64>],
) -> (Vec<(usize, usize)>, f64, f64) {
    // Each frozen joint's largest excursion from rest within its limits.
    let excursion = |j: usize| -> f64 {
        let joint = &model.joints()[j];
        let (dof, scale) = match (joint.dof, joint.mimic) {
            (Some(d), _) => (d, 1.0),
            (None, Some(m)) => match model.joints()[m.source].dof {
                Some(d) => (d, m.multiplier.abs()),
                None => return 0.0,
            },
            _ => return 0.0,
        };
        let source = &model.joints()[model.dof_joints()[dof]];
        let rest = rest_of_dof[dof].unwrap_or(0.0);
        let (lo, hi) = (source.limits.lower, source.limits.upper);
        scale * (hi - rest).max(rest - lo)
    };
    // How far a joint can carry its child's frame along its axis (prismatic travel).
    let reach = |j: usize| -> f64 {
        let joint = &model.joints()[j];
        let travel = if joint.kind == JointKind::Prismatic {
            joint.limits.lower.abs().max(joint.limits.upper.abs())
        } else {
            0.0
        };
        joint.origin.translation.norm() + travel
    };
    let mut frozen_links = Vec::new();
    let (mut mass, mut bound) = (0.0, 0.0);
    for (l, link) in model.links().iter().enumerate() {
        // The joints from the link up to the root.
        let mut path = Vec::new();
        let mut at = link.parent_joint;
        while let Some(j) = at {
            path.push(j);
            at = model.links()[model.joints()[j].parent_link].parent_joint;
        }
        let Some(&top) = path.iter().rev().find(|j| frozen.contains_key(j)) else {
            continue;
        };
        frozen_links.push((l, model.joints()[top].parent_link));
        let m = link.inertial.mass.max(0.0);
        mass += m;
        // Walking up from the link: `length` is the chain from the current joint to the
        // link's centre of mass, whatever the joints below it do.
        let mut length = link.inertial.origin.translation.norm();
        let mut shift = 0.0;
        for &j in &path {
            if frozen.contains_key(&j) {
                let delta = excursion(j);
                shift += if model.joints()[j].kind == JointKind::Prismatic {
                    delta
                } else {
                    2.0 * length * (delta.min(std::f64::consts::PI) / 2.0).sin()
                };
            }
            length += reach(j);
        }
        bound += m * shift;
    }
    (frozen_links, mass, bound)
}

/// A world of the reduced model ([`KinematicJoints`]) shown as the full one.
#[derive(Debug)]
pub struct KinematicWorld {
    inner: Box<dyn World>,
    plan: KinematicJoints,
    dt: f64,
    /// Target, position and velocity of each kinematic DoF.
    target: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    state: RobotState,
}

impl KinematicWorld {
    /// Wraps `inner`, a world built from `plan.reduced_spec()`; `spec` is the full spec.
    pub fn new(
        plan: KinematicJoints,
        inner: Box<dyn World>,
        spec: &WorldSpec,
    ) -> Result<Self, SimError> {
        let dims = inner.dims();
        if dims.dof != plan.simulated.len() || dims.links != plan.full.links().len() {
            return Err(invalid(format!(
                "the backend's world has {} DoFs and {} links, the reduced model {} and {}",
                dims.dof,
                dims.links,
                plan.simulated.len(),
                plan.full.links().len()
            )));
        }
        let (q0, v0) = (plan.full.q_offset(), plan.full.v_offset());
        let q: Vec<f64> = plan
            .kinematic
            .iter()
            .map(|&d| spec.initial_q[q0 + d])
            .collect();
        let v = plan
            .kinematic
            .iter()
            .map(|&d| spec.initial_v[v0 + d])
            .collect();
        let full = &plan.full;
        let state = RobotState::zeros(full.nq(), full.nv(), full.dof(), dims.contacts);
        let mut world = Self {
            inner,
            dt: spec.dt,
            target: q.clone(),
            q,
            v,
            state,
            plan,
        };
        world.sync();
        Ok(world)
    }

    /// The reduction this world simulates.
    pub fn kinematic_joints(&self) -> &KinematicJoints {
        &self.plan
    }

    /// The full state from the inner world's and the kinematic DoFs'.
    fn sync(&mut self) {
        let inner = self.inner.state();
        let full = &self.plan.full;
        let (q0, v0) = (full.q_offset(), full.v_offset());
        let s = &mut self.state;
        s.time = inner.time;
        s.q[..q0].copy_from_slice(&inner.q[..q0]);
        s.v[..v0].copy_from_slice(&inner.v[..v0]);
        for (r, &d) in self.plan.simulated.iter().enumerate() {
            s.q[q0 + d] = inner.q[q0 + r];
            s.v[v0 + d] = inner.v[v0 + r];
            s.tau[d] = inner.tau[r];
        }
        for (k, &d) in self.plan.kinematic.iter().enumerate() {
            s.q[q0 + d] = self.q[k];
            s.v[v0 + d] = self.v[k];
            s.tau[d] = 0.0;
        }
        s.base_position = inner.base_position;
        s.base_orientation_xyzw = inner.base_orientation_xyzw;
        s.base_linear_velocity = inner.base_linear_velocity;
        s.base_angular_velocity = inner.base_angular_velocity;
        s.imu = inner.imu;
        s.contact_forces.clone_from(&inner.contact_forces);
    }

    fn split(&self, values: &[f64], offset: usize) -> Vec<f64> {
        let mut out = values[..offset].to_vec();
        out.extend(self.plan.simulated.iter().map(|&d| values[offset + d]));
        out
    }
}

impl World for KinematicWorld {
    fn dims(&self) -> WorldDims {
        let full = &self.plan.full;
        WorldDims {
            nq: full.nq(),
            nv: full.nv(),
            dof: full.dof(),
            ..self.inner.dims()
        }
    }

    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        let full = &self.plan.full;
        check_configuration("reset q", q, full)?;
        check_input("reset v", v, full.nv())?;
        let (q0, v0) = (full.q_offset(), full.v_offset());
        self.inner.reset(&self.split(q, q0), &self.split(v, v0))?;
        for (k, &d) in self.plan.kinematic.iter().enumerate() {
            self.q[k] = q[q0 + d];
            self.v[k] = v[v0 + d];
        }
        // Limp: the kinematic DoFs hold where they were put.
        self.target.clone_from(&self.q);
        self.sync();
        Ok(())
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
        let dof = self.plan.full.dof();
        let pick = |values: &[f64]| -> Vec<f64> {
            self.plan.simulated.iter().map(|&d| values[d]).collect()
        };
        match CommandBuffer::from_command(command, dof)? {
            CommandBuffer::Pd {
                targets,
                feedforward,
            } => {
                let (t, f) = (pick(&targets), pick(&feedforward));
                self.inner.command(Command::Pd {
                    targets: &t,
                    feedforward: Some(&f),
                })?;
                for (k, &d) in self.plan.kinematic.iter().enumerate() {
                    self.target[k] = self.plan.clamp(k, targets[d]);
                }
            }
            CommandBuffer::Torque(tau) => {
                self.inner.command(Command::Torque(&pick(&tau)))?;
                self.target.clone_from(&self.q);
            }
        }
        Ok(())
    }

    fn step(&mut self) -> Result<(), SimError> {
        self.inner.step()?;
        for k in 0..self.q.len() {
            self.v[k] = (self.target[k] - self.q[k]) / self.dt;
            self.q[k] = self.target[k];
        }
        self.sync();
        Ok(())
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn push(&mut self, delta: [f64; 3]) -> Result<(), SimError> {
        self.inner.push(delta)?;
        self.sync();
        Ok(())
    }

    fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError> {
        params.validate(self.plan.full.dof())?;
        let reduced = DynamicsParams {
            gain_scale: self
                .plan
                .simulated
                .iter()
                .map(|&d| params.gain_scale[d])
                .collect(),
            ..params.clone()
        };
        self.inner.set_dynamics(&reduced)?;
        self.sync();
        Ok(())
    }

    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
        check_link_poses(out, self.plan.full.links().len())?;
        self.inner.link_poses(out)?;
        if self.plan.frozen_links.is_empty() {
            return Ok(());
        }
        // A link below a kinematic joint: its anchor's simulated pose, then the full model's
        // kinematics from the anchor to it at the reported configuration.
        let full = &self.plan.full;
        let mut data = full.data();
        forward_kinematics(full, &mut data, &self.state.q).map_err(|e| SimError::Diverged {
            time: self.state.time,
            detail: format!("link poses: {e}"),
        })?;
        let se3 = |p: &Pose| {
            let [x, y, z, w] = p.orientation_xyzw;
            Se3::from_translation_quaternion(
                Vector3::from(p.position),
                &UnitQuaternion::new_normalize(nalgebra::Quaternion::new(w, x, y, z)),
            )
        };
        for &(l, anchor) in &self.plan.frozen_links {
            let relative = link_pose(full, &data, anchor)
                .inverse()
                .compose(&link_pose(full, &data, l));
            out[l] = Pose::from_se3(&se3(&out[anchor]).compose(&relative));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::gravity_torques;
    use crate::sim::reference::ReferenceBackend;

    /// A two-link arm with a two-finger hand (one finger mimicked), fixed base.
    const ARM: &str = r#"<robot name="arm"><link name="base"/>
      <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
        <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="5"/></joint>
      <link name="upper"><inertial><origin xyz="0 0 -0.15"/><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="elbow" type="revolute"><parent link="upper"/><child link="hand"/>
        <origin xyz="0 0 -0.3"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="50" velocity="5"/></joint>
      <link name="hand"><inertial><origin xyz="0 0.02 -0.05"/><mass value="0.4"/>
        <inertia ixx="1e-3" iyy="1e-3" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="finger_a" type="revolute"><parent link="hand"/><child link="a"/>
        <origin xyz="0.02 0 -0.1" rpy="0.1 0 0.2"/><axis xyz="0 1 0"/><limit lower="-0.2" upper="1.4" effort="1" velocity="5"/></joint>
      <link name="a"><inertial><origin xyz="0 0 -0.03"/><mass value="0.03"/>
        <inertia ixx="1e-5" iyy="1e-5" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="finger_a_tip" type="revolute"><parent link="a"/><child link="a_tip"/>
        <origin xyz="0 0 -0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="5"/>
        <mimic joint="finger_a" multiplier="1.1" offset="0.05"/></joint>
      <link name="a_tip"><inertial><origin xyz="0 0 -0.02"/><mass value="0.02"/>
        <inertia ixx="1e-6" iyy="1e-6" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="finger_b" type="revolute"><parent link="hand"/><child link="b"/>
        <origin xyz="-0.02 0 -0.1"/><axis xyz="0 -1 0"/><limit lower="-0.2" upper="1.4" effort="1" velocity="5"/></joint>
      <link name="b"><inertial><origin xyz="0 0 -0.03"/><mass value="0.03"/>
        <inertia ixx="1e-5" iyy="1e-5" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
    </robot>"#;

    fn spec() -> WorldSpec {
        let mut spec = WorldSpec::from_urdf(ARM, false).unwrap();
        spec.initial_q = vec![0.3, -0.4, 0.5, 0.9];
        spec.with_kinematic_joints(["finger_*"])
    }

    #[test]
    fn the_reduced_model_lumps_the_fingers_at_rest() {
        let spec = spec();
        let plan = KinematicJoints::new(&spec).unwrap();
        assert_eq!(plan.kinematic_dofs(), &[2, 3]);
        assert_eq!(plan.simulated_dofs(), &[0, 1]);
        let reduced = plan.reduced_spec().resolve().unwrap().model;
        assert_eq!(reduced.dof(), 2);
        assert_eq!(
            reduced.bodies().len(),
            3,
            "the fingers merged into the hand"
        );
        assert!((reduced.total_mass() - plan.model().total_mass()).abs() < 1e-12);
        assert!((plan.lumped_mass() - 0.08).abs() < 1e-12);
        // Every frame where the full model has it at the rest pose (incl. the mimic tip).
        let (mut full_data, mut red_data) = (plan.model().data(), reduced.data());
        forward_kinematics(plan.model(), &mut full_data, &spec.initial_q).unwrap();
        forward_kinematics(&reduced, &mut red_data, &spec.initial_q[..2]).unwrap();
        for l in 0..reduced.links().len() {
            let (a, b) = (
                link_pose(plan.model(), &full_data, l),
                link_pose(&reduced, &red_data, l),
            );
            assert!((a.translation - b.translation).norm() < 1e-12, "link {l}");
            assert!((a.rotation - b.rotation).norm() < 1e-12, "link {l}");
        }
        // And the gravity torques of the simulated DoFs.
        let full_g = gravity_torques(plan.model(), &mut full_data, &spec.initial_q)
            .unwrap()
            .clone();
        let red_g = gravity_torques(&reduced, &mut red_data, &spec.initial_q[..2]).unwrap();
        for r in 0..2 {
            assert!((full_g[r] - red_g[r]).abs() < 1e-12);
        }
    }

    #[test]
    fn the_bound_holds_at_the_limits() {
        let plan = KinematicJoints::new(&spec()).unwrap();
        let bound = plan.mass_moment_bound();
        assert!(bound > 0.0 && bound < 0.08 * 0.2, "{bound}");
        let mut worst = 0.0f64;
        for a in [-0.2, 0.6, 1.4] {
            for b in [-0.2, 0.6, 1.4] {
                let e = plan.mass_moment_error(&[0.3, -0.4, a, b]).unwrap();
                assert!(e <= bound, "{e} > {bound}");
                worst = worst.max(e);
            }
        }
        assert!(
            worst > 0.1 * bound,
            "the bound is not loose by 10×: {worst} vs {bound}"
        );
        assert_eq!(plan.mass_moment_error(&[0.3, -0.4, 0.5, 0.9]).unwrap(), 0.0);
    }

    #[test]
    fn the_world_shows_the_full_model() {
        let spec = spec().without_ground();
        let mut world = ReferenceBackend.create_world(&spec).unwrap();
        let dims = world.dims();
        assert_eq!((dims.nq, dims.nv, dims.dof, dims.links), (4, 4, 4, 6));
        assert_eq!(world.state().q, spec.initial_q);
        world
            .command(Command::Pd {
                targets: &[0.3, -0.4, 2.0, 0.1],
                feedforward: None,
            })
            .unwrap();
        world.step().unwrap();
        let s = world.state();
        assert_eq!(s.q[2], 1.4, "clamped to the limit");
        assert_eq!(s.q[3], 0.1);
        assert!((s.v[3] - (0.1 - 0.9) / spec.dt).abs() < 1e-9);
        assert_eq!(s.tau[2], 0.0);
        world.step().unwrap();
        assert_eq!(world.state().v[3], 0.0);
        // Link poses: the fingers where the full model's kinematics puts them.
        let q = world.state().q.clone();
        let mut poses = vec![
            Pose {
                position: [0.0; 3],
                orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
            };
            6
        ];
        world.link_poses(&mut poses).unwrap();
        let plan = KinematicJoints::new(&spec).unwrap();
        let mut data = plan.model().data();
        forward_kinematics(plan.model(), &mut data, &q).unwrap();
        for (l, pose) in poses.iter().enumerate() {
            let expected = link_pose(plan.model(), &data, l).translation;
            assert!(
                (Vector3::from(pose.position) - expected).norm() < 1e-9,
                "link {l}"
            );
        }
        // A torque command holds them; reset puts them where asked.
        world.command(Command::Torque(&[0.0; 4])).unwrap();
        world.step().unwrap();
        assert_eq!(&world.state().q[2..], &[1.4, 0.1]);
        world.reset(&[0.0, 0.0, 0.2, 0.3], &[0.0; 4]).unwrap();
        assert_eq!(world.state().q, vec![0.0, 0.0, 0.2, 0.3]);
        assert!(world.command(Command::Torque(&[0.0; 2])).is_err());
    }

    #[test]
    fn a_manifest_names_groups_joints_and_patterns() {
        use crate::embodiment::{EmbodimentSpec, JointGroup, EXAMPLE_MANIFEST};
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/embodiment");
        let urdf =
            std::fs::read_to_string(dir.join("../../tests/fixtures/urdf/humanoid55_floating.urdf"))
                .unwrap();
        let with = |list: &str| {
            let text = EXAMPLE_MANIFEST.replace(
                "[simulation]\n",
                &format!("[simulation]\nkinematic_joints = {list}\n"),
            );
            EmbodimentSpec::from_sources(&text, dir.join("example_manifest.toml"), &urdf)
        };
        let e = with(r#"["left_hand", "right_thumb_*", "waist_yaw"]"#).unwrap();
        let model = e.model();
        let name = |d: usize| model.joints()[model.dof_joints()[d]].name.clone();
        let mut expected: Vec<usize> = e.group(JointGroup::LeftHand);
        expected.extend(e.group(JointGroup::Torso));
        expected.extend(
            e.group(JointGroup::RightHand)
                .into_iter()
                .filter(|&d| name(d).starts_with("right_thumb_")),
        );
        expected.sort_unstable();
        let expected: Vec<String> = expected.into_iter().map(name).collect();
        assert!(expected.len() > 3);
        assert_eq!(e.kinematic_joints(), expected.as_slice());
        let spec = WorldSpec::for_embodiment(&e);
        assert_eq!(spec.kinematic_joints, expected);
        let plan = KinematicJoints::new(&spec).unwrap();
        assert_eq!(plan.kinematic_dofs().len(), expected.len());
        let err = with(r#"["left_hnd"]"#).unwrap_err().to_string();
        assert!(
            err.contains("'left_hnd'") && err.contains("joint group"),
            "{err}"
        );
    }

    #[test]
    fn unknown_names_are_refused_by_name() {
        for (entry, says) in [
            ("thumb", "'thumb' is not a DoF"),
            ("finger_a_tip", "mimic joint"),
            ("toe_*", "matches no DoF"),
        ] {
            let spec = WorldSpec::from_urdf(ARM, false)
                .unwrap()
                .with_kinematic_joints([entry]);
            match KinematicJoints::new(&spec) {
                Err(e @ SimError::UnknownJoint { .. }) => {
                    assert!(e.to_string().contains(says), "{e}")
                }
                other => panic!("{entry}: {other:?}"),
            }
        }
    }
}
