//! [`RapierWorld`]: the robot as a rapier reduced-coordinate multibody on a ground half-space.

use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use signbot_core::kinematics::forward_kinematics_with_velocity;
use signbot_core::model::{Geometry, RobotModel};
use signbot_core::sim::{
    check_input, check_link_poses, normalized_configuration, Actuator, Command, CommandBuffer,
    DynamicsParams, Imu, Pose, RobotState, SimError, World, WorldDims, WorldSpec,
};
use signbot_core::spatial::{Inertia, Se3};

use crate::convert::{f64_of, pose, real, rot, se3, vec, vec_f64};
use crate::rapier::dynamics::FixedJointBuilder;
use crate::rapier::dynamics::{
    CoefficientCombineRule, FrictionModel, GenericJointBuilder, IntegrationParameters,
    JointAxesMask, JointAxis, MassProperties, MotorModel, MultibodyDofCoupling, MultibodyIndex,
    RigidBodyBuilder, RigidBodyHandle,
};
use crate::rapier::geometry::{
    ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode, SharedShape,
};
use crate::rapier::math::{Pose as RPose, Rotation, Vector};
use crate::rapier::pipeline::PhysicsWorld;
use crate::rapier::utils::OrthonormalBasis;
use crate::robot::{mass_props, Attach, DofKind, Robot};
use crate::settings::{MeshPolicy, PdMode, Settings};
use crate::NAME;

fn invalid(detail: impl Into<String>) -> SimError {
    SimError::InvalidSpec {
        detail: detail.into(),
    }
}

fn backend_error(message: impl Into<String>) -> SimError {
    SimError::Backend {
        backend: NAME.into(),
        message: message.into(),
    }
}

/// The rotation taking +x to the unit vector `axis` (rapier's 1-DoF joints move along/about
/// their local x axis).
fn x_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // axis = −x: half a turn about z.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// rapier's index of a 1-DoF joint's coordinate in `MultibodyJoint::coords` and its axis.
fn rapier_axis(kind: DofKind) -> (usize, JointAxis) {
    match kind {
        DofKind::Revolute => (3, JointAxis::AngX),
        DofKind::Prismatic => (0, JointAxis::LinX),
    }
}

/// Environment of the robot: what `set_dynamics` and the spec set besides the robot.
#[derive(Debug, Clone)]
struct Env {
    dt: f64,
    gravity: [f64; 3],
    friction: f64,
    restitution: f64,
    ground: bool,
}

/// What drives one DoF during a step (kept to report the applied torque).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Drive {
    /// A torque applied explicitly (as equal and opposite body torques / forces).
    Explicit(f64),
    /// Implicit PD `k (rest − q) − d q̇` (`k > 0`, `rest` = target + ff / k within the joint's
    /// range) or `−d q̇ + ff` (`k = 0`): a joint spring-damper (`motor = false`, not clipped
    /// within the step; with `k = 0` the feed-forward is an explicit effort) or a force-limited
    /// joint motor (`motor = true`, clipped).
    Implicit {
        k: f64,
        d: f64,
        rest: f64,
        ff: f64,
        limit: f64,
        motor: bool,
    },
}

impl Drive {
    /// The torque the drive applies at joint position `q` and rate `v`.
    fn torque(&self, q: f64, v: f64) -> f64 {
        match *self {
            Self::Explicit(t) => t,
            Self::Implicit {
                k,
                d,
                rest,
                ff,
                limit,
                motor,
            } => {
                let t = if k > 0.0 {
                    k * (rest - q) - d * v
                } else {
                    -d * v + ff
                };
                if motor {
                    t.clamp(-limit, limit)
                } else {
                    t
                }
            }
        }
    }
}

/// Where a part sits in rapier's multibodies.
#[derive(Debug, Clone, Copy)]
struct MbLink {
    multibody: MultibodyIndex,
    /// Link id in the multibody.
    id: usize,
    /// Index of its joint's coordinate in the multibody's generalized vectors (0 for a root).
    assembly: usize,
}

/// The rapier side of a world.
struct Sim {
    physics: PhysicsWorld,
    /// Rigid body of each part.
    bodies: Vec<RigidBodyHandle>,
    /// Each part's place in a multibody (none for a part alone).
    links: Vec<Option<MbLink>>,
    /// Each part's rapier frame is its frame translated by this: the centre of mass for free
    /// parts (rapier integrates a free multibody root's origin with the velocity of its centre
    /// of mass, so the two must coincide), zero for the others.
    offsets: Vec<Vector3<f64>>,
    /// Every robot collider and its link.
    colliders: Vec<(ColliderHandle, usize)>,
    ground: Option<ColliderHandle>,
}

impl Sim {
    /// The pose of part `p`'s frame in the world.
    fn part_pose(&self, p: usize) -> Se3 {
        let rb = &self.physics.bodies[self.bodies[p]];
        se3(rb.position()).compose(&Se3::from_translation(-self.offsets[p]))
    }

    /// Linear velocity of the centre of mass and angular velocity of a free part [world].
    fn free_velocity(&self, p: usize) -> (Vector3<f64>, Vector3<f64>) {
        let mb = self.links[p].and_then(|l| {
            let mb = self.physics.multibody_joints.get_multibody(l.multibody)?;
            (l.id == 0 && mb.ndofs() >= 6).then_some(mb)
        });
        match mb {
            Some(mb) => {
                let g = mb.generalized_velocity();
                (
                    Vector3::new(f64_of(g[0]), f64_of(g[1]), f64_of(g[2])),
                    Vector3::new(f64_of(g[3]), f64_of(g[4]), f64_of(g[5])),
                )
            }
            None => {
                let rb = &self.physics.bodies[self.bodies[p]];
                (vec_f64(rb.linvel()), vec_f64(rb.angvel()))
            }
        }
    }
}

/// A world of the rapier backend. See the crate documentation for conventions and settings.
pub struct RapierWorld {
    robot: Robot,
    settings: Settings,
    env: Env,
    actuators: Vec<Actuator>,
    gain_scale: Vec<[f64; 2]>,
    params: DynamicsParams,
    /// Inertia of each part, in its frame.
    inertias: Vec<Inertia>,
    /// Joint damping of each part's joint (URDF `<dynamics>`).
    joint_damping: Vec<f64>,
    /// Position range of each DoF (±∞ for continuous joints).
    ranges: Vec<(f64, f64)>,
    contact_links: Vec<usize>,
    /// Contact slot of each link.
    contact_slot: Vec<Option<usize>>,
    command: CommandBuffer,
    drives: Vec<Drive>,
    sim: Sim,
    state: RobotState,
    diverged: bool,
    skipped_meshes: Vec<String>,
    /// The convex hull of each mesh collision shape, by (link, shape index): read once, used by
    /// every rebuild.
    hulls: Hulls,
    // Scratch.
    q_joint: Vec<f64>,
    v_joint: Vec<f64>,
    explicit: Vec<f64>,
}

impl fmt::Debug for RapierWorld {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RapierWorld")
            .field("robot", &self.robot.model.name())
            .field("dims", &self.dims())
            .field("time", &self.state.time)
            .field("settings", &self.settings)
            .field("diverged", &self.diverged)
            .finish_non_exhaustive()
    }
}

impl RapierWorld {
    /// Builds the world of `spec`.
    pub fn new(spec: &WorldSpec) -> Result<Self, SimError> {
        let settings = Settings::from_options(&spec.options)?;
        spec.check_environment()?;
        let friction = spec.ground_friction();
        let restitution = match &spec.ground {
            Some(g) if !(g.restitution.is_finite() && (0.0..=1.0).contains(&g.restitution)) => {
                return Err(invalid(format!(
                    "ground restitution {}; expected a value in [0, 1]",
                    g.restitution
                )));
            }
            Some(g) => g.restitution,
            None => 0.0,
        };
        let signbot_core::sim::ResolvedSpec {
            model,
            contact_links,
            contact_slot,
            ..
        } = spec.resolve()?;
        let dof = model.dof();
        let env = Env {
            dt: spec.dt,
            gravity: spec.gravity,
            friction,
            restitution,
            ground: spec.ground.is_some(),
        };
        let params = DynamicsParams::nominal(dof, friction, spec.gravity);
        let robot = Robot::new(model, &settings.split_links)?;
        let inertias = robot.part_inertias(&params)?;
        let joint_damping = robot
            .parts
            .iter()
            .map(|p| {
                let joint = robot.model.bodies()[p.body].joint;
                match (p.attach, joint) {
                    (Attach::Joint(_), Some(j)) => robot.model.joints()[j].dynamics.damping,
                    _ => 0.0,
                }
            })
            .collect();
        let ranges = robot
            .model
            .dof_joints()
            .iter()
            .map(|&j| {
                let l = robot.model.joints()[j].limits;
                (l.lower, l.upper)
            })
            .collect();
        let nq = robot.model.nq();
        let nv = robot.model.nv();
        let q0 = normalized_configuration("initial q", &spec.initial_q, &robot.model)
            .map_err(|e| invalid(format!("initial state: {e}")))?;
        check_input("initial v", &spec.initial_v, nv)
            .map_err(|e| invalid(format!("initial state: {e}")))?;
        let hulls = mesh_hulls(&robot.model, &spec.mesh_locator, settings.meshes)?;
        let (sim, skipped_meshes) = build(
            &robot,
            &settings,
            &env,
            &inertias,
            &hulls,
            &q0,
            &spec.initial_v,
        )?;
        let mut world = Self {
            state: RobotState::zeros(nq, nv, dof, contact_links.len()),
            settings,
            env,
            actuators: spec.actuators.clone(),
            gain_scale: vec![[1.0, 1.0]; dof],
            params,
            inertias,
            joint_damping,
            ranges,
            contact_links,
            contact_slot,
            command: CommandBuffer::limp(dof),
            drives: vec![Drive::Explicit(0.0); dof],
            sim,
            diverged: false,
            skipped_meshes,
            hulls,
            q_joint: vec![0.0; dof],
            v_joint: vec![0.0; dof],
            explicit: vec![0.0; dof],
            robot,
        };
        world.read_state(None);
        Ok(world)
    }

    /// The model the world simulates.
    pub fn model(&self) -> &RobotModel {
        &self.robot.model
    }

    /// The settings in force.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Mesh collision shapes that were skipped (`link: file`), see [`MeshPolicy`].
    pub fn skipped_meshes(&self) -> &[String] {
        &self.skipped_meshes
    }

    /// Total mass of the moving bodies as rapier holds it \[kg\] (a fixed root is not counted,
    /// as in [`RobotModel::total_mass`]).
    pub fn rapier_total_mass(&self) -> f64 {
        self.moving_bodies()
            .map(|b| f64_of(self.sim.physics.bodies[self.sim.bodies[b]].mass()))
            .sum()
    }

    /// Centre of mass of the moving bodies as rapier holds it, world frame \[m\].
    pub fn rapier_center_of_mass(&self) -> Vector3<f64> {
        let mut moment = Vector3::zeros();
        let mut mass = 0.0;
        for b in self.moving_bodies() {
            let rb = &self.sim.physics.bodies[self.sim.bodies[b]];
            let m = f64_of(rb.mass());
            moment += vec_f64(rb.center_of_mass()) * m;
            mass += m;
        }
        moment / mass
    }

    /// Mass \[kg\], centre of mass (world) and rotational inertia about it (world axes) of model
    /// body `body` as rapier holds them (summed over its parts when it is split).
    pub fn rapier_body_inertia(&self, body: usize) -> Option<(f64, Vector3<f64>, Matrix3<f64>)> {
        let mut total = Inertia::zero();
        for (p, part) in self.robot.parts.iter().enumerate() {
            if part.body != body {
                continue;
            }
            let rb = self.sim.physics.bodies.get(self.sim.bodies[p])?;
            let local = rb
                .mass_properties()
                .local_mprops
                .reconstruct_inertia_matrix();
            let r = se3(rb.position()).rotation;
            let local = Matrix3::from_column_slice(&local.to_cols_array().map(f64_of));
            let world = Inertia::new(
                f64_of(rb.mass()),
                vec_f64(rb.center_of_mass()),
                r * local * r.transpose(),
            );
            total = total.combine(&world);
        }
        (total.mass > 0.0).then_some((total.mass, total.com, total.rotational))
    }

    /// The pairs of colliders in contact after the last step, by link name (`"ground"` for the
    /// ground), for diagnostics.
    pub fn contacts(&self) -> Vec<(String, String)> {
        let physics = &self.sim.physics;
        let name = |h: ColliderHandle| -> String {
            let link = physics
                .colliders
                .get(h)
                .and_then(|c| usize::try_from(c.user_data).ok())
                .and_then(|u| u.checked_sub(1));
            match link {
                Some(l) => self.robot.model.links()[l].name.clone(),
                None => "ground".into(),
            }
        };
        physics
            .narrow_phase
            .contact_pairs()
            .filter(|p| p.has_any_active_contact())
            .map(|p| (name(p.collider1), name(p.collider2)))
            .collect()
    }

    /// The rapier integration parameters in use.
    pub fn integration_parameters(&self) -> &IntegrationParameters {
        &self.sim.physics.integration_parameters
    }

    fn moving_bodies(&self) -> std::ops::Range<usize> {
        usize::from(!self.robot.model.is_floating())..self.sim.bodies.len()
    }

    /// Rebuilds the rapier world at `q`, `v` (after a reset or a change of masses).
    fn rebuild(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        let (sim, skipped) = build(
            &self.robot,
            &self.settings,
            &self.env,
            &self.inertias,
            &self.hulls,
            q,
            v,
        )?;
        self.sim = sim;
        self.skipped_meshes = skipped;
        Ok(())
    }

    fn diverge(&mut self, detail: String) -> SimError {
        self.diverged = true;
        SimError::Diverged {
            time: self.state.time,
            detail,
        }
    }

    /// Decides how each DoF is driven this step (from the state after the last step).
    fn plan_drives(&mut self) {
        let dof = self.robot.model.dof();
        let (qo, vo) = (self.robot.model.q_offset(), self.robot.model.v_offset());
        self.q_joint.copy_from_slice(&self.state.q[qo..qo + dof]);
        self.v_joint.copy_from_slice(&self.state.v[vo..vo + dof]);
        let explicit_law = self.settings.pd == PdMode::Explicit;
        match &self.command {
            CommandBuffer::Pd {
                targets,
                feedforward,
            } if !explicit_law => {
                for i in 0..dof {
                    let a = &self.actuators[i];
                    let k = self.gain_scale[i][0] * a.kp;
                    let d = self.gain_scale[i][1] * a.kd;
                    let ff = feedforward[i];
                    let limit = a.torque_limit;
                    self.drives[i] = if k == 0.0 && d == 0.0 {
                        Drive::Explicit(ff.clamp(-limit, limit))
                    } else {
                        // The rest position stays within the joint's range: beyond it the
                        // spring or motor would only push into the stop (same motion), and a
                        // saturated motor fighting a limit through the multibody's coupled
                        // inertia can blow rapier up.
                        let (lo, hi) = self.ranges[i];
                        let rest = if k > 0.0 {
                            (targets[i] + ff / k).clamp(lo, hi)
                        } else {
                            0.0
                        };
                        let drive = Drive::Implicit {
                            k,
                            d,
                            rest,
                            ff,
                            limit,
                            motor: false,
                        };
                        let estimate = drive.torque(self.q_joint[i], self.v_joint[i]);
                        Drive::Implicit {
                            k,
                            d,
                            rest,
                            ff,
                            limit,
                            motor: estimate.abs() > limit,
                        }
                    };
                }
            }
            command => {
                command.torques(
                    &self.actuators,
                    &self.gain_scale,
                    &self.q_joint,
                    &self.v_joint,
                    &mut self.explicit,
                );
                for i in 0..dof {
                    self.drives[i] = Drive::Explicit(self.explicit[i]);
                }
            }
        }
    }

    /// Puts the drives into rapier: springs, dampers, motors and explicit joint efforts.
    fn apply_drives(&mut self) {
        let sim = &mut self.sim;
        let physics = &mut sim.physics;
        for &h in &sim.bodies {
            let rb = &mut physics.bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        // Implicit parts, on the multibodies.
        for &p in &self.robot.mimic_parts {
            if let Some(l) = sim.links[p] {
                if let Some(mb) = physics.multibody_joints.get_multibody_mut(l.multibody) {
                    mb.damping_mut()[l.assembly] = real(self.joint_damping[p]);
                }
            }
        }
        for (i, drive) in self.drives.iter().enumerate() {
            let p = self.robot.dof_part[i];
            let (Some(joint), Some(l)) = (self.robot.joint(p), sim.links[p]) else {
                continue;
            };
            let Some(mb) = physics.multibody_joints.get_multibody_mut(l.multibody) else {
                continue;
            };
            let (coord, axis) = rapier_axis(joint.kind);
            let mut damping = self.joint_damping[p];
            let Some(link) = mb.link_mut(l.id) else {
                continue;
            };
            link.joint.data.motor_axes.remove(axis.into());
            link.joint.set_spring(coord, 0.0, 0.0);
            if let Drive::Implicit {
                k,
                d,
                rest,
                ff,
                limit,
                motor,
            } = *drive
            {
                if motor {
                    // Force-limited implicit motor: k (q_t − q⁺) + (k dt + d)(v_t − v⁺) clipped
                    // to ±limit, with the feed-forward in the target (position, or velocity
                    // without stiffness).
                    let (target_pos, target_vel) =
                        if k > 0.0 { (rest, 0.0) } else { (0.0, ff / d) };
                    let data = &mut link.joint.data;
                    data.set_motor(axis, real(target_pos), real(target_vel), real(k), real(d));
                    data.set_motor_model(axis, MotorModel::ForceBased);
                    data.set_motor_max_force(axis, real(limit));
                } else if k > 0.0 {
                    // Implicit joint spring at the target (+ feed-forward) and damper.
                    link.joint.set_spring(coord, real(k), real(rest));
                    damping += d;
                } else {
                    damping += d;
                }
            }
            mb.damping_mut()[l.assembly] = real(damping);
        }
        // Explicit efforts, as equal and opposite body torques (forces) on child and parent.
        for (i, drive) in self.drives.iter().enumerate() {
            let tau = match *drive {
                Drive::Explicit(t) => t,
                // Damper + explicit feed-forward.
                Drive::Implicit {
                    k,
                    ff,
                    motor: false,
                    ..
                } if k <= 0.0 => ff,
                Drive::Implicit { .. } => continue,
            };
            if tau == 0.0 {
                continue;
            }
            let p = self.robot.dof_part[i];
            let (Some(joint), Some(parent)) = (self.robot.joint(p), self.robot.parts[p].parent)
            else {
                continue;
            };
            let (child_h, parent_h) = (sim.bodies[p], sim.bodies[parent]);
            let child = &physics.bodies[child_h];
            let axis_world = child.rotation() * vec(&joint.axis);
            let effort = axis_world * real(tau);
            match joint.kind {
                DofKind::Revolute => {
                    physics.bodies[child_h].add_torque(effort, false);
                    physics.bodies[parent_h].add_torque(-effort, false);
                }
                DofKind::Prismatic => {
                    let point = child.center_of_mass();
                    physics.bodies[child_h].add_force(effort, false);
                    physics.bodies[parent_h].add_force_at_point(-effort, point, false);
                }
            }
        }
    }

    /// Reads q, v, base, IMU, contacts (and tau, after a step) from rapier.
    fn read_state(&mut self, prev_base_velocity: Option<Vector3<f64>>) {
        let model = &self.robot.model;
        let sim = &self.sim;
        let physics = &sim.physics;
        let (qo, vo) = (model.q_offset(), model.v_offset());
        let root_pose = sim.part_pose(0);
        let rotation = UnitQuaternion::from_matrix(&root_pose.rotation);
        let base_position = root_pose.translation;
        let (v_com, omega) = if model.is_floating() {
            sim.free_velocity(0)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let v_origin = v_com - omega.cross(&(root_pose.rotation * sim.offsets[0]));
        let s = &mut self.state;
        for (i, &p) in self.robot.dof_part.iter().enumerate() {
            let (Some(joint), Some(l)) = (self.robot.joint(p), sim.links[p]) else {
                continue;
            };
            let Some(mb) = physics.multibody_joints.get_multibody(l.multibody) else {
                continue;
            };
            let (coord, _) = rapier_axis(joint.kind);
            if let Some(link) = mb.link(l.id) {
                s.q[qo + i] = f64_of(link.joint.coords()[coord]);
            }
            s.v[vo + i] = f64_of(mb.generalized_velocity()[l.assembly]);
        }
        if model.is_floating() {
            let c = rotation.coords;
            s.q[..7].copy_from_slice(&[
                base_position.x,
                base_position.y,
                base_position.z,
                c[0],
                c[1],
                c[2],
                c[3],
            ]);
            let v_local = rotation.inverse_transform_vector(&v_origin);
            let w_local = rotation.inverse_transform_vector(&omega);
            s.v[..3].copy_from_slice(v_local.as_slice());
            s.v[3..6].copy_from_slice(w_local.as_slice());
        }
        s.base_position = base_position.into();
        let c = rotation.coords;
        s.base_orientation_xyzw = [c[0], c[1], c[2], c[3]];
        s.base_linear_velocity = v_origin.into();
        s.base_angular_velocity = omega.into();
        let acc = match prev_base_velocity {
            Some(prev) if model.is_floating() => (v_origin - prev) / self.env.dt,
            _ => Vector3::zeros(),
        };
        s.imu = Imu::from_base_motion(
            &rotation,
            &rotation.inverse_transform_vector(&omega),
            &acc,
            &Vector3::from(self.env.gravity),
        );
        self.read_contacts();
    }

    /// Net contact force on each contact link, from the solver impulses of the last step.
    fn read_contacts(&mut self) {
        let forces = &mut self.state.contact_forces;
        forces.iter_mut().for_each(|f| *f = [0.0; 3]);
        if forces.is_empty() {
            return;
        }
        let physics = &self.sim.physics;
        let inv_dt = 1.0 / self.env.dt;
        let slot_of = |h: ColliderHandle| -> Option<usize> {
            let ud = physics.colliders.get(h)?.user_data;
            let link = usize::try_from(ud).ok()?.checked_sub(1)?;
            *self.contact_slot.get(link)?
        };
        for pair in physics.narrow_phase.contact_pairs() {
            let (s1, s2) = (slot_of(pair.collider1), slot_of(pair.collider2));
            if s1.is_none() && s2.is_none() {
                continue;
            }
            // Impulse on collider 1 (minus it on collider 2).
            let mut impulse = Vector3::zeros();
            for m in pair.solver_manifolds() {
                let dir1: Vector = -m.data.normal;
                let t1 = dir1.orthonormal_vector();
                let t2 = dir1.cross(t1);
                for sc in &m.data.solver_contacts {
                    let Some(p) = m.points.get(sc.contact_indices()[0] as usize) else {
                        continue;
                    };
                    let j = dir1 * p.data.impulse
                        + t1 * p.data.tangent_impulse[0]
                        + t2 * p.data.tangent_impulse[1];
                    impulse += vec_f64(j);
                }
            }
            let force = impulse * inv_dt;
            if let Some(s) = s1 {
                for k in 0..3 {
                    forces[s][k] += force[k];
                }
            }
            if let Some(s) = s2 {
                for k in 0..3 {
                    forces[s][k] -= force[k];
                }
            }
        }
    }

    /// The torque each drive applied in the step just taken.
    fn read_tau(&mut self) {
        let (qo, vo) = (self.robot.model.q_offset(), self.robot.model.v_offset());
        for (i, drive) in self.drives.iter().enumerate() {
            self.state.tau[i] = drive.torque(self.state.q[qo + i], self.state.v[vo + i]);
        }
    }
}

/// The rapier shape of a collision primitive, and the pose of rapier's shape frame in the
/// primitive's frame (rapier cylinders run along y, URDF ones along z).
fn shape(geometry: &Geometry) -> Option<(SharedShape, RPose)> {
    let half = |x: f64| real(0.5 * x);
    Some(match geometry {
        Geometry::Box { size } => (
            SharedShape::cuboid(half(size.x), half(size.y), half(size.z)),
            RPose::IDENTITY,
        ),
        Geometry::Cylinder { radius, length } => (
            SharedShape::cylinder(half(*length), real(*radius)),
            RPose::from_rotation(Rotation::from_rotation_x(real(std::f64::consts::FRAC_PI_2))),
        ),
        Geometry::Capsule { radius, length } => (
            SharedShape::capsule_z(half(*length), real(*radius)),
            RPose::IDENTITY,
        ),
        Geometry::Sphere { radius } => (SharedShape::ball(real(*radius)), RPose::IDENTITY),
        Geometry::Mesh { .. } => return None,
    })
}

/// Convex hulls of mesh collision shapes, by (link, shape index).
type Hulls = std::collections::HashMap<(usize, usize), SharedShape>;

/// The convex hull of every mesh collision shape of `model` (when `policy` asks for them), each
/// file read once; a mesh that cannot be found or read is an error naming the link and file.
fn mesh_hulls(
    model: &RobotModel,
    locator: &signbot_core::model::mesh_path::MeshLocator,
    policy: MeshPolicy,
) -> Result<Hulls, SimError> {
    let mut hulls = Hulls::new();
    if policy != MeshPolicy::ConvexHull {
        return Ok(hulls);
    }
    let mut cache = crate::mesh::HullCache::default();
    for (l, link) in model.links().iter().enumerate() {
        for (si, s) in link.collisions.iter().enumerate() {
            if let Geometry::Mesh { filename, scale } = &s.geometry {
                let hull = cache.hull(locator, filename, scale).map_err(|e| {
                    invalid(format!(
                        "link '{}': {e} (or set mesh_collisions = \"skip\")",
                        link.name
                    ))
                })?;
                hulls.insert((l, si), hull);
            }
        }
    }
    Ok(hulls)
}

/// Builds the rapier world of the robot at `q`, `v` (checked), with the given part inertias.
// Set-up in rapier's order (bodies, colliders, joints, multibodies, ground) over shared handles.
#[allow(clippy::too_many_lines)]
fn build(
    robot: &Robot,
    settings: &Settings,
    env: &Env,
    inertias: &[Inertia],
    hulls: &Hulls,
    q: &[f64],
    v: &[f64],
) -> Result<(Sim, Vec<String>), SimError> {
    let model = &robot.model;
    let floating = model.is_floating();
    let parts = &robot.parts;
    let mut fk = model.data();
    forward_kinematics_with_velocity(model, &mut fk, q, v).map_err(|e| SimError::InvalidInput {
        what: "state".into(),
        detail: e.to_string(),
    })?;
    let offsets: Vec<Vector3<f64>> = parts
        .iter()
        .zip(inertias)
        .map(|(p, i)| {
            if p.is_free(floating) {
                i.com
            } else {
                Vector3::zeros()
            }
        })
        .collect();

    let mut physics = PhysicsWorld::new();
    physics.gravity = vec(&Vector3::from(env.gravity));
    let ip = &mut physics.integration_parameters;
    ip.dt = real(env.dt);
    ip.num_solver_iterations = settings.solver_iterations;
    ip.num_internal_pgs_iterations = settings.pgs_iterations;
    ip.friction_model = FrictionModel::Coulomb;
    ip.max_ccd_substeps = usize::from(settings.ccd);

    // Rigid bodies, one per part, with the model's mass properties and velocities.
    let mut bodies = Vec::with_capacity(parts.len());
    for (p, part) in parts.iter().enumerate() {
        let body_pose = fk.body_pose(part.body);
        let frame = body_pose.compose(&part.in_body);
        let world_pose = frame.compose(&Se3::from_translation(offsets[p]));
        let moving = p > 0 || floating;
        let builder = if moving {
            let m = mass_props(robot.part_name(p), &inertias[p], &offsets[p])?;
            let principal_frame = UnitQuaternion::from_matrix(&m.frame);
            let mprops = MassProperties::with_principal_inertia_frame(
                vec(&m.com),
                real(m.mass),
                vec(&m.principal),
                rot(&principal_frame),
            );
            let vel = fk.body_velocity(part.body);
            let com_in_body = part.in_body.transform_point(&inertias[p].com);
            let r = body_pose.rotation;
            let linvel = r * (vel.linear + vel.angular.cross(&com_in_body));
            let angvel = r * vel.angular;
            RigidBodyBuilder::dynamic()
                .additional_mass_properties(mprops)
                .linvel(vec(&linvel))
                .angvel(vec(&angvel))
        } else {
            RigidBodyBuilder::fixed()
        };
        let builder = builder
            .pose(pose(&world_pose))
            .can_sleep(false)
            .ccd_enabled(settings.ccd);
        bodies.push(physics.insert_body(builder));
    }

    // Colliders: the links' collision primitives, massless (the mass comes from the model).
    let robot_groups = InteractionGroups::new(
        Group::GROUP_1,
        if settings.self_collision {
            Group::GROUP_1 | Group::GROUP_2
        } else {
            Group::GROUP_2
        },
        InteractionTestMode::And,
    );
    let mut colliders = Vec::new();
    let mut skipped = Vec::new();
    for (l, link) in model.links().iter().enumerate() {
        let (p, in_part) = robot.link_part[l];
        let to_rapier = Se3::from_translation(-offsets[p]).compose(&in_part);
        for (si, s) in link.collisions.iter().enumerate() {
            let hull = hulls.get(&(l, si)).map(|h| (h.clone(), RPose::IDENTITY));
            let Some((shape, shape_frame)) = hull.or_else(|| shape(&s.geometry)) else {
                if let Geometry::Mesh { filename, .. } = &s.geometry {
                    if settings.meshes == MeshPolicy::Error {
                        return Err(invalid(format!(
                            "link '{}' collides with mesh '{filename}', and mesh_collisions = \
                             \"error\" refuses meshes",
                            link.name
                        )));
                    }
                    skipped.push(format!("{}: {filename}", link.name));
                }
                continue;
            };
            let position = pose(&to_rapier.compose(&s.origin)) * shape_frame;
            // The shape's pose lives inside a one-shape compound and the collider sits at the
            // body's origin: a massless collider away from the origin makes rapier re-combine
            // the body's mass properties, re-diagonalizing its inertia with glamx's 3×3
            // eigensolver, which is wrong by up to ~90 % for small tensors (finger links,
            // ~1e-7 kg·m²). At the origin its (zero) mass properties are skipped exactly.
            let collider = ColliderBuilder::new(SharedShape::compound(vec![(position, shape)]))
                .density(0.0)
                .friction(real(env.friction))
                .restitution(0.0)
                .collision_groups(robot_groups)
                .user_data(l as u128 + 1);
            colliders.push((physics.insert_collider(collider, Some(bodies[p])), l));
        }
    }
    // Mass properties now (rapier would compute them at the first step), so that the multibody
    // set-up below and the accessors see them.
    for &h in &bodies {
        let physics = &mut physics;
        physics.bodies[h].recompute_mass_properties_from_colliders(&physics.colliders);
    }

    // Joints: multibody joints for the model's joints, fixed impulse joints at the splits.
    for (p, part) in parts.iter().enumerate().skip(1) {
        let Some(parent) = part.parent else {
            return Err(backend_error(format!("part {p} has no parent")));
        };
        let in_parent = Se3::from_translation(-offsets[parent]).compose(&part.placement);
        match part.attach {
            Attach::Joint(joint) => {
                let (_, axis) = rapier_axis(joint.kind);
                let locked = match joint.kind {
                    DofKind::Revolute => JointAxesMask::LOCKED_REVOLUTE_AXES,
                    DofKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
                };
                let align = Se3::from_translation_quaternion(-offsets[p], &x_to(&joint.axis));
                let mut builder = GenericJointBuilder::new(locked)
                    .local_frame1(pose(&in_parent.compose(&Se3::from_translation_quaternion(
                        Vector3::zeros(),
                        &x_to(&joint.axis),
                    ))))
                    .local_frame2(pose(&align))
                    .contacts_enabled(false);
                let model_joint = model.bodies()[part.body].joint.map(|j| &model.joints()[j]);
                if let Some(j) = model_joint.filter(|j| j.mimic.is_none()) {
                    let (lo, hi) = (j.limits.lower, j.limits.upper);
                    if lo.is_finite() && hi.is_finite() {
                        builder = builder.limits(axis, [real(lo), real(hi)]);
                    }
                }
                physics
                    .insert_multibody_joint(bodies[parent], bodies[p], builder.build())
                    .ok_or_else(|| {
                        backend_error(format!(
                            "rapier refused the joint of body '{}'",
                            robot.part_name(p)
                        ))
                    })?;
            }
            Attach::Fixed => {
                let joint = FixedJointBuilder::new()
                    .local_frame1(pose(&in_parent))
                    .local_frame2(pose(&Se3::from_translation(-offsets[p])))
                    .contacts_enabled(false);
                physics.insert_impulse_joint(bodies[parent], bodies[p], joint);
            }
            Attach::Root => return Err(backend_error(format!("part {p} is a second root"))),
        }
    }

    // The multibodies: numbering, default damping off, mimic couplings, the configuration.
    let mut links: Vec<Option<MbLink>> = vec![None; parts.len()];
    let mut multibodies: Vec<MultibodyIndex> = Vec::new();
    for (p, &h) in bodies.iter().enumerate() {
        if let Some(link) = physics.multibody_joints.rigid_body_link(h).copied() {
            if !multibodies.contains(&link.multibody) {
                multibodies.push(link.multibody);
            }
            links[p] = Some(MbLink {
                multibody: link.multibody,
                id: link.id,
                assembly: 0,
            });
        }
    }
    let (qo, vo) = (model.q_offset(), model.v_offset());
    for &index in &multibodies {
        let mb = physics
            .multibody_joints
            .get_multibody_mut(index)
            .ok_or_else(|| backend_error("a multibody vanished"))?;
        mb.set_self_contacts_enabled(settings.self_collision);
        // Settles the root's type (fixed roots have no DoF) and reads its pose.
        mb.forward_kinematics(&physics.bodies, true);
        let mut expected = 0;
        for (p, slot) in links.iter_mut().enumerate() {
            let Some(l) = slot.as_mut().filter(|l| l.multibody == index) else {
                continue;
            };
            l.assembly = mb
                .link(l.id)
                .map(|x| x.assembly_id())
                .ok_or_else(|| backend_error(format!("multibody has no link {}", l.id)))?;
            expected += match parts[p].attach {
                Attach::Joint(_) => 1,
                _ if parts[p].is_free(floating) => 6,
                _ => 0,
            };
        }
        let ndofs = mb.ndofs();
        if ndofs != expected {
            return Err(backend_error(format!(
                "a multibody has {ndofs} DoFs; expected {expected}"
            )));
        }
        mb.damping_mut().fill(0.0);
        // URDF joint friction: rapier's dry joint friction (MuJoCo's frictionloss).
        for (p, part) in parts.iter().enumerate() {
            let Some(l) = links[p].filter(|l| l.multibody == index) else {
                continue;
            };
            if let (Attach::Joint(_), Some(j)) = (part.attach, model.bodies()[part.body].joint) {
                mb.frictions_mut()[l.assembly] = real(model.joints()[j].dynamics.friction);
            }
        }
        // Joint coordinates and rates (free roots take theirs from their rigid bodies).
        let mut disp = vec![real(0.0); ndofs];
        let mut vel = vec![real(0.0); ndofs];
        for (p, part) in parts.iter().enumerate() {
            let Some(l) = links[p].filter(|l| l.multibody == index) else {
                continue;
            };
            if let Attach::Joint(_) = part.attach {
                let body = &model.bodies()[part.body];
                disp[l.assembly] = real(body.multiplier * q[qo + body.dof] + body.offset);
                vel[l.assembly] = real(body.multiplier * v[vo + body.dof]);
            } else if part.is_free(floating) {
                let rb = &physics.bodies[bodies[p]];
                let (lin, ang) = (rb.linvel(), rb.angvel());
                vel[..6].copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
            }
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().copy_from_slice(&vel);
        mb.forward_kinematics(&physics.bodies, false);
        mb.update_rigid_bodies(&mut physics.bodies, true);
    }
    for &p in &robot.mimic_parts {
        let body = &model.bodies()[parts[p].body];
        let source = robot.dof_part[body.dof];
        let (Some(jm), Some(js), Some(lm), Some(ls)) =
            (robot.joint(p), robot.joint(source), links[p], links[source])
        else {
            continue;
        };
        if lm.multibody != ls.multibody {
            return Err(invalid(format!(
                "mimic joint of '{}' and its source end up in different multibodies; split \
                 elsewhere",
                robot.part_name(p)
            )));
        }
        if let Some(mb) = physics.multibody_joints.get_multibody_mut(lm.multibody) {
            mb.add_dof_coupling(MultibodyDofCoupling {
                link1: ls.id,
                dof1: 0,
                axis1: rapier_axis(js.kind).0,
                link2: lm.id,
                dof2: 0,
                axis2: rapier_axis(jm.kind).0,
                coeff: real(body.multiplier),
                offset: real(body.offset),
            });
        }
    }

    // The ground: a half-space below z = 0.
    let ground = env.ground.then(|| {
        let collider = ColliderBuilder::new(SharedShape::halfspace(Vector::Z))
            .friction(real(env.friction))
            .restitution(real(env.restitution))
            .restitution_combine_rule(CoefficientCombineRule::Max)
            .collision_groups(InteractionGroups::new(
                Group::GROUP_2,
                Group::GROUP_1,
                InteractionTestMode::And,
            ))
            .user_data(0);
        physics.insert_collider(collider, None)
    });

    Ok((
        Sim {
            physics,
            bodies,
            links,
            offsets,
            colliders,
            ground,
        },
        skipped,
    ))
}

impl World for RapierWorld {
    fn dims(&self) -> WorldDims {
        let m = &self.robot.model;
        WorldDims {
            nq: m.nq(),
            nv: m.nv(),
            dof: m.dof(),
            contacts: self.contact_links.len(),
            links: m.links().len(),
        }
    }

    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        let q = normalized_configuration("reset q", q, &self.robot.model)?;
        check_input("reset v", v, self.robot.model.nv())?;
        self.rebuild(&q, v)?;
        self.state.time = 0.0;
        self.state.tau.iter_mut().for_each(|t| *t = 0.0);
        self.command = CommandBuffer::limp(self.robot.model.dof());
        self.drives
            .iter_mut()
            .for_each(|d| *d = Drive::Explicit(0.0));
        self.diverged = false;
        self.read_state(None);
        Ok(())
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
        self.command = CommandBuffer::from_command(command, self.robot.model.dof())?;
        Ok(())
    }

    fn step(&mut self) -> Result<(), SimError> {
        if self.diverged {
            return Err(SimError::Diverged {
                time: self.state.time,
                detail: "the world diverged earlier; reset it".into(),
            });
        }
        let prev_base_velocity = Vector3::from(self.state.base_linear_velocity);
        self.plan_drives();
        self.apply_drives();
        let physics = &mut self.sim.physics;
        if let Err(panic) = catch_unwind(AssertUnwindSafe(|| physics.step())) {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            return Err(self.diverge(format!("rapier panicked: {message}")));
        }
        if !self.sim.physics.quarantine().is_empty() {
            let n = self.sim.physics.quarantine().bodies().len();
            return Err(self.diverge(format!(
                "rapier quarantined {n} bodies whose state became non-finite"
            )));
        }
        self.state.time += self.env.dt;
        self.read_state(Some(prev_base_velocity));
        self.read_tau();
        if !self.state.is_finite() {
            return Err(self.diverge("the state became non-finite".into()));
        }
        Ok(())
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn push(&mut self, delta: [f64; 3]) -> Result<(), SimError> {
        check_input("push", &delta, 3)?;
        if !self.robot.model.is_floating() {
            return Err(SimError::Unsupported {
                backend: NAME.into(),
                what: "pushing a fixed-base robot".into(),
            });
        }
        // Every free part (the root and the roots of split-off parts) gets the velocity change;
        // joint rates are unchanged, so every body's velocity changes by `delta`.
        let d = vec(&Vector3::from(delta));
        let sim = &mut self.sim;
        for (p, part) in self.robot.parts.iter().enumerate() {
            if !part.is_free(true) {
                continue;
            }
            let root_of_mb = sim.links[p].filter(|l| l.id == 0);
            match root_of_mb
                .and_then(|l| sim.physics.multibody_joints.get_multibody_mut(l.multibody))
            {
                Some(mb) => {
                    let mut g = mb.generalized_velocity_mut();
                    g[0] += d.x;
                    g[1] += d.y;
                    g[2] += d.z;
                }
                None => {
                    let rb = &mut sim.physics.bodies[sim.bodies[p]];
                    let v = rb.linvel() + d;
                    rb.set_linvel(v, true);
                }
            }
        }
        let imu = self.state.imu.linear_acceleration;
        self.read_state(None);
        // A push is not an acceleration the IMU sees; keep its last reading.
        self.state.imu.linear_acceleration = imu;
        Ok(())
    }

    fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError> {
        params.validate(self.robot.model.dof())?;
        let masses_changed = params.added_mass != self.params.added_mass
            || params.link_mass_scale != self.params.link_mass_scale;
        let inertias = if masses_changed {
            let inertias = self.robot.part_inertias(params)?;
            for b in self.moving_bodies() {
                mass_props(self.robot.part_name(b), &inertias[b], &Vector3::zeros()).map_err(
                    |e| SimError::InvalidInput {
                        what: "masses".into(),
                        detail: e.to_string(),
                    },
                )?;
            }
            Some(inertias)
        } else {
            None
        };
        // Everything is checked: apply.
        self.gain_scale.clone_from(&params.gain_scale);
        self.env.gravity = params.gravity;
        self.env.friction = params.friction;
        self.params = params.clone();
        if let Some(inertias) = inertias {
            // New masses move the root's centre of mass, the origin of its rapier frame: the
            // rapier world is rebuilt at the current state.
            self.inertias = inertias;
            let (q, v) = (self.state.q.clone(), self.state.v.clone());
            let prev = self.state.clone();
            self.rebuild(&q, &v)?;
            self.read_state(None);
            self.state.imu = prev.imu;
            self.state.tau = prev.tau;
            self.state.contact_forces = prev.contact_forces;
        } else {
            let physics = &mut self.sim.physics;
            physics.gravity = vec(&Vector3::from(params.gravity));
            let friction = real(params.friction);
            for (h, _) in &self.sim.colliders {
                if let Some(c) = physics.colliders.get_mut(*h) {
                    c.set_friction(friction);
                }
            }
            if let Some(c) = self.sim.ground.and_then(|h| physics.colliders.get_mut(h)) {
                c.set_friction(friction);
            }
            // Gravity in the IMU's projected gravity.
            self.state.imu.projected_gravity = Imu::projected_gravity(
                &self.state.base_orientation(),
                &Vector3::from(params.gravity),
            );
        }
        Ok(())
    }

    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
        check_link_poses(out, self.robot.model.links().len())?;
        for (l, (part, in_part)) in self.robot.link_part.iter().enumerate() {
            out[l] = Pose::from_se3(&self.sim.part_pose(*part).compose(in_part));
        }
        Ok(())
    }
}
