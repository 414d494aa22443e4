//! [`MujocoWorld`]: the robot's generated MJCF, compiled and stepped by MuJoCo 3.17.

use std::ffi::CStr;
use std::fmt;
use std::io::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use mujoco_rs::mujoco_c;
use mujoco_rs::prelude::{MjData, MjLogMessage, MjModel, MjtLogLevel, MjtObjBase};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use signbot_core::model::RobotModel;
use signbot_core::rotation::quat_from_xyzw;
use signbot_core::sim::{
    check_input, check_link_poses, normalized_configuration, Command, CommandBuffer,
    DynamicsParams, Imu, Pose, RobotState, SimError, World, WorldDims, WorldSpec,
};

use crate::mjcf;
use crate::robot::{Env, MassProps, Robot};
use crate::settings::{PdMode, Settings};
use crate::{MUJOCO_VERSION, NAME};

type Data = MjData<Box<MjModel>>;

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

/// MuJoCo's log messages: warnings are reported through the per-world warning counters
/// (`mjData.warning`), so the handler only keeps MuJoCo from printing them and from writing
/// `MUJOCO_LOG.TXT`. An error is fatal in MuJoCo (mujoco-rs ends the process after this handler
/// returns): it is printed with the backend's name so the cause is visible.
fn log_handler(message: &MjLogMessage) {
    if message.level() != MjtLogLevel::mjLOG_ERROR {
        return;
    }
    // The subject getter panics on non-UTF-8 text; a panic must not cross MuJoCo's C frames.
    let subject = catch_unwind(AssertUnwindSafe(|| message.subject().to_owned()))
        .unwrap_or_else(|_| "(message not UTF-8)".to_owned());
    let _ = writeln!(
        std::io::stderr(),
        "signbot-backend-mujoco: MuJoCo error: {subject}\n  MuJoCo cannot continue after an \
         error, so the process exits. The backend checks its inputs to prevent this: please \
         report it with the spec that caused it."
    );
}

/// Checks the loaded library's version and installs the log handler, once per process.
pub(crate) fn init() -> Result<(), SimError> {
    static INIT: OnceLock<Result<(), String>> = OnceLock::new();
    INIT.get_or_init(|| {
        // SAFETY: mj_version only reads a constant of the loaded library.
        let linked = unsafe { mujoco_c::mj_version() };
        if u32::try_from(linked).ok() != Some(mujoco_c::mjVERSION_HEADER) {
            return Err(format!(
                "the loaded MuJoCo library is version {linked}, this backend (mujoco-rs 7) needs \
                 {MUJOCO_VERSION} ({}): install it with `pip install mujoco==3.17.0` and put its \
                 directory first on LD_LIBRARY_PATH",
                mujoco_c::mjVERSION_HEADER
            ));
        }
        // SAFETY: MuJoCo is used in this process only through this crate, and every use goes
        // through `init` first; `get_or_init` blocks those other callers until this closure has
        // returned, so no thread uses MuJoCo while the handler is installed.
        unsafe { mujoco_rs::prelude::set_log_handler(log_handler) };
        Ok(())
    })
    .clone()
    .map_err(backend_error)
}

/// The text of MuJoCo warning `warning` with its last info.
fn warning_text(warning: usize, info: i32) -> String {
    let (Ok(w), Ok(i)) = (i32::try_from(warning), usize::try_from(info.max(0))) else {
        return format!("MuJoCo warning {warning}");
    };
    // SAFETY: mju_warningText formats into a static buffer and returns it NUL-terminated; the
    // text is copied out before any other MuJoCo call.
    unsafe {
        let text = mujoco_c::mju_warningText(w, i);
        if text.is_null() {
            format!("MuJoCo warning {warning}")
        } else {
            CStr::from_ptr(text).to_string_lossy().into_owned()
        }
    }
}

/// Where the SDK's coordinates live in MuJoCo's arrays.
#[derive(Debug, Clone)]
struct Layout {
    /// `qpos` / `qvel` address of the free joint.
    free: Option<(usize, usize)>,
    /// `qpos` and `qvel` address of each DoF's joint.
    dof_qpos: Vec<usize>,
    dof_qvel: Vec<usize>,
    /// Mimic joints: `qpos`, `qvel` address, the DoF they follow, multiplier, offset.
    mimic: Vec<(usize, usize, usize, f64, f64)>,
    /// MuJoCo body id of each model body.
    body: Vec<usize>,
    /// Contact slot of each MuJoCo geom (via its link).
    geom_slot: Vec<Option<usize>>,
    /// Every geom id (robot and ground): their sliding friction follows the world's.
    geoms: Vec<usize>,
}

impl Layout {
    fn new(robot: &Robot, mjcf: &mjcf::Mjcf, m: &MjModel) -> Result<Self, SimError> {
        let model = &robot.model;
        let missing = |what: &str, name: &str| {
            backend_error(format!("the compiled MJCF has no {what} '{name}'"))
        };
        let joint = |name: &str| -> Result<(usize, usize), SimError> {
            let j = m
                .name_to_id(MjtObjBase::mjOBJ_JOINT, name)
                .ok_or_else(|| missing("joint", name))?;
            let adr = |a: i32| usize::try_from(a).map_err(|_| missing("joint address of", name));
            Ok((adr(m.jnt_qposadr()[j])?, adr(m.jnt_dofadr()[j])?))
        };
        let free = mjcf.free_joint.as_deref().map(joint).transpose()?;
        let mut dof_qpos = Vec::with_capacity(model.dof());
        let mut dof_qvel = Vec::with_capacity(model.dof());
        for name in model.dof_names() {
            let (qa, va) = joint(name)?;
            dof_qpos.push(qa);
            dof_qvel.push(va);
        }
        let mut mimic = Vec::new();
        for &b in &robot.mimic_bodies {
            let body = &model.bodies()[b];
            let Some(j) = body.joint else { continue };
            let (qa, va) = joint(&model.joints()[j].name)?;
            mimic.push((qa, va, body.dof, body.multiplier, body.offset));
        }
        let body = (0..model.bodies().len())
            .map(|b| {
                let name = robot.body_name(b);
                m.name_to_id(MjtObjBase::mjOBJ_BODY, name)
                    .ok_or_else(|| missing("body", name))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let ngeom = m.ffi().ngeom as usize;
        let mut geom_slot = vec![None; ngeom];
        let mut geoms = Vec::with_capacity(ngeom);
        for (name, link) in &mjcf.geoms {
            let g = m
                .name_to_id(MjtObjBase::mjOBJ_GEOM, name)
                .ok_or_else(|| missing("geom", name))?;
            geom_slot[g] = robot.contact_slot[*link];
            geoms.push(g);
        }
        if let Some(g) = m.name_to_id(MjtObjBase::mjOBJ_GEOM, "ground") {
            geoms.push(g);
        }
        // Actuator i drives DoF i.
        for (i, name) in model.dof_names().enumerate() {
            if m.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, name) != Some(i) {
                return Err(backend_error(format!(
                    "actuator {i} of the compiled MJCF is not the one of joint '{name}'"
                )));
            }
        }
        Ok(Self {
            free,
            dof_qpos,
            dof_qvel,
            mimic,
            body,
            geom_slot,
            geoms,
        })
    }
}

/// A world of the MuJoCo backend. See the crate documentation for conventions and settings.
pub struct MujocoWorld {
    robot: Robot,
    settings: Settings,
    env: Env,
    params: DynamicsParams,
    gain_scale: Vec<[f64; 2]>,
    command: CommandBuffer,
    layout: Layout,
    data: Data,
    mjcf: String,
    skipped_meshes: Vec<String>,
    state: RobotState,
    diverged: bool,
    // Scratch: the joint state at the start of the step, the explicit torques, the servos that
    // ran saturated in the last step (at ± their limit), MuJoCo's state before the step.
    q_joint: Vec<f64>,
    v_joint: Vec<f64>,
    explicit: Vec<f64>,
    saturated: Vec<Option<f64>>,
    saved: Vec<f64>,
    /// Each link's placement in its body, as translation and quaternion (converted once: the
    /// matrix-to-quaternion conversion is iterative).
    link_placements: Vec<(Vector3<f64>, UnitQuaternion<f64>)>,
}

/// MuJoCo's whole integration state (`mjSTATE_INTEGRATION`).
const INTEGRATION_STATE: u32 = mujoco_c::mjtState::mjSTATE_INTEGRATION as u32;

impl fmt::Debug for MujocoWorld {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MujocoWorld")
            .field("robot", &self.robot.model.name())
            .field("dims", &self.dims())
            .field("time", &self.state.time)
            .field("settings", &self.settings)
            .field("diverged", &self.diverged)
            .finish_non_exhaustive()
    }
}

impl MujocoWorld {
    /// Builds the world of `spec`: checks it, generates its MJCF, compiles it with MuJoCo and puts
    /// the robot at `spec.initial_q`, `spec.initial_v`, limp.
    pub fn new(spec: &WorldSpec) -> Result<Self, SimError> {
        init()?;
        let settings = Settings::from_options(&spec.options)?;
        let (robot, env) = Robot::from_spec(spec)?;
        let dof = robot.model.dof();
        let q0 = normalized_configuration("initial q", &spec.initial_q, &robot.model)
            .map_err(|e| invalid(format!("initial state: {e}")))?;
        check_input("initial v", &spec.initial_v, robot.model.nv())
            .map_err(|e| invalid(format!("initial state: {e}")))?;
        let params = DynamicsParams::nominal(dof, env.friction, env.gravity);
        let props = robot.mass_props(&robot.body_inertias(&params)?)?;
        let mjcf = mjcf::build(&robot, &settings, &env, &props, &q0, &spec.initial_v)?;
        let model = MjModel::from_xml_string(&mjcf.xml)
            .map_err(|e| invalid(format!("MuJoCo refused the generated MJCF: {e}")))?;
        let layout = Layout::new(&robot, &mjcf, &model)?;
        let mut data = MjData::try_new(Box::new(model))
            .map_err(|e| backend_error(format!("MuJoCo could not allocate the world: {e}")))?;
        if settings.pd == PdMode::Implicit {
            // MuJoCo clamps a servo by its start-of-step force and then applies the clamped force
            // explicitly, which throws a stiff servo on a light link far past its target; the
            // world clips by the servo's implicit (end-of-step) torque instead (`step`).
            // SAFETY: only flag values change (no size, index or address).
            let limited = unsafe { data.model_mut() }.actuator_forcelimited_mut();
            limited.iter_mut().for_each(|l| *l = false);
        }
        let saved = vec![0.0; data.model().state_size(INTEGRATION_STATE)];
        let (nq, nv) = (robot.model.nq(), robot.model.nv());
        let contacts = robot.contact_links.len();
        let mut world = Self {
            state: RobotState::zeros(nq, nv, dof, contacts),
            settings,
            env,
            params,
            gain_scale: vec![[1.0, 1.0]; dof],
            command: CommandBuffer::limp(dof),
            layout,
            data,
            mjcf: mjcf.xml,
            skipped_meshes: mjcf.skipped_meshes,
            diverged: false,
            q_joint: vec![0.0; dof],
            v_joint: vec![0.0; dof],
            explicit: vec![0.0; dof],
            saturated: vec![None; dof],
            saved,
            link_placements: robot
                .model
                .links()
                .iter()
                .map(|l| (l.placement.translation, l.placement.quaternion()))
                .collect(),
            robot,
        };
        world.put(&q0, &spec.initial_v);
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

    /// The MJCF the world was built from (what [`crate::mjcf_from_spec`] returns for its spec).
    pub fn mjcf(&self) -> &str {
        &self.mjcf
    }

    /// Mesh collision shapes that were skipped (`link: file`), see [`crate::MeshPolicy`].
    pub fn skipped_meshes(&self) -> &[String] {
        &self.skipped_meshes
    }

    /// MuJoCo's data (and, through [`MjData::model`], its model), read-only.
    pub fn mj_data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// The moving bodies' total mass as MuJoCo holds it (`body_subtreemass` of the root body for
    /// a floating base, of its children for a fixed one, whose root is part of the world) \[kg\].
    pub fn mujoco_total_mass(&self) -> f64 {
        self.mujoco_subtrees().map(|(m, _)| m).sum()
    }

    /// The moving bodies' centre of mass as MuJoCo computes it (`subtree_com`, weighted as in
    /// [`Self::mujoco_total_mass`]), world frame \[m\], at the current state.
    pub fn mujoco_center_of_mass(&self) -> Vector3<f64> {
        let (mut mass, mut moment) = (0.0, Vector3::zeros());
        for (m, c) in self.mujoco_subtrees() {
            mass += m;
            moment += c * m;
        }
        moment / mass
    }

    /// (mass, centre of mass) of the subtrees that make up the moving robot.
    fn mujoco_subtrees(&self) -> impl Iterator<Item = (f64, Vector3<f64>)> + '_ {
        let m = self.data.model();
        let root = self.layout.body[0];
        let floating = self.robot.model.is_floating();
        let parents = m.body_parentid();
        let subtree_mass = m.body_subtreemass();
        let subtree_com = self.data.subtree_com();
        (0..parents.len())
            .filter(move |&b| {
                if floating {
                    b == root
                } else {
                    usize::try_from(parents[b]).ok() == Some(root) && b != root
                }
            })
            .map(move |b| (subtree_mass[b], Vector3::from(subtree_com[b])))
    }

    fn diverge(&mut self, detail: String) -> SimError {
        self.diverged = true;
        SimError::Diverged {
            time: self.state.time,
            detail,
        }
    }

    /// Writes `q`, `v` (checked, SDK conventions) into MuJoCo's fresh data, limp, time 0.
    fn put(&mut self, q: &[f64], v: &[f64]) {
        self.data.reset();
        let model = &self.robot.model;
        let (qo, vo) = (model.q_offset(), model.v_offset());
        let layout = &self.layout;
        {
            let qpos = self.data.qpos_mut();
            if let Some((qa, _)) = layout.free {
                qpos[qa..qa + 7].copy_from_slice(&[q[0], q[1], q[2], q[6], q[3], q[4], q[5]]);
            }
            for (i, &a) in layout.dof_qpos.iter().enumerate() {
                qpos[a] = q[qo + i];
            }
            for &(qa, _, dof, mult, offset) in &layout.mimic {
                qpos[qa] = mult * q[qo + dof] + offset;
            }
        }
        {
            let qvel = self.data.qvel_mut();
            if let Some((_, va)) = layout.free {
                let rot = quat_from_xyzw(&[q[3], q[4], q[5], q[6]]);
                let v_world = rot * Vector3::new(v[0], v[1], v[2]);
                qvel[va..va + 6]
                    .copy_from_slice(&[v_world.x, v_world.y, v_world.z, v[3], v[4], v[5]]);
            }
            for (i, &a) in layout.dof_qvel.iter().enumerate() {
                qvel[a] = v[vo + i];
            }
            for &(_, va, dof, mult, _) in &layout.mimic {
                qvel[va] = mult * v[vo + dof];
            }
        }
        self.command = CommandBuffer::limp(model.dof());
        self.apply_command();
        self.diverged = false;
        self.data.kinematics();
        self.data.com_pos();
        self.read_state(None);
        self.state.time = 0.0;
        self.state.tau.iter_mut().for_each(|t| *t = 0.0);
    }

    /// Puts the command into MuJoCo's actuators. Implicit PD: servo gains `s_p·kp`, `s_d·kd`,
    /// bias = the feed-forward, control = the targets; raw torques: gain 1, no bias, control =
    /// the torque (explicit PD: `step` writes the law's torques into the `<motor>` controls).
    fn apply_command(&mut self) {
        let overrides = vec![None; self.robot.model.dof()];
        self.write_servos(&overrides);
    }

    /// [`Self::apply_command`], with the servos of `overrides` set to apply a constant torque.
    fn write_servos(&mut self, overrides: &[Option<f64>]) {
        if self.settings.pd == PdMode::Explicit {
            return;
        }
        let dof = self.robot.model.dof();
        let mut ctrl = vec![0.0; dof];
        let mut gains = vec![(0.0, [0.0; 3]); dof];
        for i in 0..dof {
            (ctrl[i], gains[i]) = match (&self.command, overrides[i]) {
                (_, Some(tau)) => (0.0, (0.0, [tau, 0.0, 0.0])),
                (
                    CommandBuffer::Pd {
                        targets,
                        feedforward,
                    },
                    None,
                ) => {
                    let a = &self.robot.actuators[i];
                    let k = self.gain_scale[i][0] * a.kp;
                    let d = self.gain_scale[i][1] * a.kd;
                    (targets[i], (k, [feedforward[i], -k, -d]))
                }
                (CommandBuffer::Torque(tau), None) => {
                    let l = self.robot.actuators[i].torque_limit;
                    (tau[i].clamp(-l, l), (1.0, [0.0; 3]))
                }
            };
        }
        // SAFETY: only actuator parameter values change (no size, index or address), and the
        // gain and bias types stay `fixed` / `affine`, for which these are plain coefficients.
        let m = unsafe { self.data.model_mut() };
        // SAFETY: as above: values of the fixed-gain coefficients only.
        let gainprm = unsafe { m.actuator_gainprm_mut() };
        for (g, (k, _)) in gainprm.iter_mut().zip(&gains) {
            g[0] = *k;
        }
        for (b, (_, bias)) in m.actuator_biasprm_mut().iter_mut().zip(&gains) {
            b[..3].copy_from_slice(bias);
        }
        self.data.ctrl_mut().copy_from_slice(&ctrl);
    }

    /// Implicit PD: the servos' torques at the end of the step just taken, `s_p·kp (q* − q⁺) −
    /// s_d·kd q̇⁺ + τ_ff` (what a backward-Euler servo applied over the step), and which of them
    /// exceed their limit (the torque to apply instead).
    fn implicit_torques(&self, out: &mut [f64], over: &mut [Option<f64>]) {
        let CommandBuffer::Pd {
            targets,
            feedforward,
        } = &self.command
        else {
            return;
        };
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        for i in 0..out.len() {
            let a = &self.robot.actuators[i];
            let k = self.gain_scale[i][0] * a.kp;
            let d = self.gain_scale[i][1] * a.kd;
            let (q, v) = (qpos[self.layout.dof_qpos[i]], qvel[self.layout.dof_qvel[i]]);
            out[i] = k * (targets[i] - q) - d * v + feedforward[i];
            over[i] = (out[i].abs() > a.torque_limit)
                .then(|| out[i].clamp(-a.torque_limit, a.torque_limit));
        }
    }

    /// Reads q, v, base, IMU and contacts from MuJoCo (after a step: `prev_base_velocity` is the
    /// base's world velocity before it, for the IMU).
    fn read_state(&mut self, prev_base_velocity: Option<Vector3<f64>>) {
        let model = &self.robot.model;
        let (qo, vo) = (model.q_offset(), model.v_offset());
        let layout = &self.layout;
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let s = &mut self.state;
        s.time = self.data.time();
        let (rotation, v_world, omega_local) = match layout.free {
            Some((qa, va)) => {
                let p = &qpos[qa..qa + 7];
                let rot = UnitQuaternion::new_normalize(Quaternion::new(p[3], p[4], p[5], p[6]));
                let c = rot.coords;
                s.q[..7].copy_from_slice(&[p[0], p[1], p[2], c[0], c[1], c[2], c[3]]);
                let v_world = Vector3::new(qvel[va], qvel[va + 1], qvel[va + 2]);
                let omega = Vector3::new(qvel[va + 3], qvel[va + 4], qvel[va + 5]);
                let v_local = rot.inverse_transform_vector(&v_world);
                s.v[..3].copy_from_slice(v_local.as_slice());
                s.v[3..6].copy_from_slice(omega.as_slice());
                s.base_position = [p[0], p[1], p[2]];
                (rot, v_world, omega)
            }
            None => (
                UnitQuaternion::identity(),
                Vector3::zeros(),
                Vector3::zeros(),
            ),
        };
        for (i, &a) in layout.dof_qpos.iter().enumerate() {
            s.q[qo + i] = qpos[a];
        }
        for (i, &a) in layout.dof_qvel.iter().enumerate() {
            s.v[vo + i] = qvel[a];
        }
        let c = rotation.coords;
        s.base_orientation_xyzw = [c[0], c[1], c[2], c[3]];
        s.base_linear_velocity = v_world.into();
        s.base_angular_velocity = (rotation * omega_local).into();
        let acc = match prev_base_velocity {
            Some(prev) if layout.free.is_some() => (v_world - prev) / self.env.dt,
            _ => Vector3::zeros(),
        };
        let gravity = Vector3::from(self.env.gravity);
        s.imu = Imu::from_base_motion(&rotation, &omega_local, &acc, &gravity);
        self.read_contacts();
    }

    /// Net contact force on each contact link, world frame: `mj_contactForce` of every contact,
    /// rotated out of its contact frame, added to the link of its second geom and subtracted from
    /// the link of its first (MuJoCo's contact force acts on geom 2, along the normal from geom 1).
    fn read_contacts(&mut self) {
        let forces = &mut self.state.contact_forces;
        forces.iter_mut().for_each(|f| *f = [0.0; 3]);
        if forces.is_empty() {
            return;
        }
        let slot = |g: i32| {
            usize::try_from(g)
                .ok()
                .and_then(|g| self.layout.geom_slot.get(g).copied().flatten())
        };
        for (i, c) in self.data.contact().iter().enumerate() {
            let (s1, s2) = (slot(c.geom[0]), slot(c.geom[1]));
            if s1.is_none() && s2.is_none() {
                continue;
            }
            let Ok(f) = self.data.try_contact_force(i) else {
                continue;
            };
            let fr = &c.frame;
            let world: [f64; 3] =
                std::array::from_fn(|k| f[0] * fr[k] + f[1] * fr[3 + k] + f[2] * fr[6 + k]);
            for k in 0..3 {
                if let Some(s) = s2 {
                    forces[s][k] += world[k];
                }
                if let Some(s) = s1 {
                    forces[s][k] -= world[k];
                }
            }
        }
    }

    /// The torque each actuator applied in the step just taken.
    fn read_tau(&mut self) {
        let dof = self.robot.model.dof();
        match (&self.command, self.settings.pd) {
            (_, PdMode::Explicit) => self.state.tau.copy_from_slice(&self.explicit),
            (CommandBuffer::Torque(tau), PdMode::Implicit) => {
                for ((out, t), a) in self
                    .state
                    .tau
                    .iter_mut()
                    .zip(tau)
                    .zip(&self.robot.actuators)
                {
                    *out = t.clamp(-a.torque_limit, a.torque_limit);
                }
            }
            (CommandBuffer::Pd { .. }, PdMode::Implicit) => {
                let mut tau = vec![0.0; dof];
                let mut over = vec![None; dof];
                self.implicit_torques(&mut tau, &mut over);
                for ((out, t), sat) in self.state.tau.iter_mut().zip(&tau).zip(&self.saturated) {
                    *out = sat.unwrap_or(*t);
                }
            }
        }
    }

    /// Writes mass properties into MuJoCo's model and recomputes its derived constants
    /// (`mj_setConst`), keeping the simulation state.
    fn write_masses(&mut self, props: &[MassProps]) {
        let ids = self.layout.body.clone();
        {
            // SAFETY: only values of mass properties change (no size, index or address), which
            // MuJoCo allows between steps; `set_const` below recomputes what depends on them.
            let m = unsafe { self.data.model_mut() };
            for (b, p) in props.iter().enumerate() {
                let id = ids[b];
                let q = p.frame.coords;
                m.body_mass_mut()[id] = p.mass;
                m.body_ipos_mut()[id] = [p.com.x, p.com.y, p.com.z];
                m.body_iquat_mut()[id] = [q[3], q[0], q[1], q[2]];
                m.body_inertia_mut()[id] = [p.principal.x, p.principal.y, p.principal.z];
            }
        }
        // mj_setConst works in the data (it puts the model at qpos0): keep the state around it.
        let qpos = self.data.qpos().to_vec();
        let qvel = self.data.qvel().to_vec();
        let act = self.data.act().to_vec();
        let ctrl = self.data.ctrl().to_vec();
        let warm = self.data.qacc_warmstart().to_vec();
        let time = self.data.time();
        self.data.set_const();
        self.data.qpos_mut().copy_from_slice(&qpos);
        self.data.qvel_mut().copy_from_slice(&qvel);
        self.data.act_mut().copy_from_slice(&act);
        self.data.ctrl_mut().copy_from_slice(&ctrl);
        self.data.qacc_warmstart_mut().copy_from_slice(&warm);
        self.data.set_time(time);
        self.data.kinematics();
        self.data.com_pos();
    }
}

impl World for MujocoWorld {
    fn dims(&self) -> WorldDims {
        let m = &self.robot.model;
        WorldDims {
            nq: m.nq(),
            nv: m.nv(),
            dof: m.dof(),
            contacts: self.robot.contact_links.len(),
            links: m.links().len(),
        }
    }

    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        let q = normalized_configuration("reset q", q, &self.robot.model)?;
        check_input("reset v", v, self.robot.model.nv())?;
        self.put(&q, v);
        Ok(())
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
        self.command = CommandBuffer::from_command(command, self.robot.model.dof())?;
        self.apply_command();
        Ok(())
    }

    fn step(&mut self) -> Result<(), SimError> {
        if self.diverged {
            return Err(SimError::Diverged {
                time: self.state.time,
                detail: "the world diverged earlier; reset it".into(),
            });
        }
        let model = &self.robot.model;
        let (qo, vo, dof) = (model.q_offset(), model.v_offset(), model.dof());
        self.q_joint.copy_from_slice(&self.state.q[qo..qo + dof]);
        self.v_joint.copy_from_slice(&self.state.v[vo..vo + dof]);
        let prev_base_velocity = Vector3::from(self.state.base_linear_velocity);
        if self.settings.pd == PdMode::Explicit {
            self.command.torques(
                &self.robot.actuators,
                &self.gain_scale,
                &self.q_joint,
                &self.v_joint,
                &mut self.explicit,
            );
            self.data.ctrl_mut().copy_from_slice(&self.explicit);
        }
        let before: Vec<i32> = self.data.warning().iter().map(|w| w.number).collect();
        self.saturated.iter_mut().for_each(|s| *s = None);
        let clip = self.settings.pd == PdMode::Implicit
            && matches!(self.command, CommandBuffer::Pd { .. })
            && self
                .robot
                .actuators
                .iter()
                .any(|a| a.torque_limit.is_finite());
        if clip {
            self.data
                .read_state_into(INTEGRATION_STATE, &mut self.saved);
        }
        self.data.step();
        if clip {
            // A servo whose implicit torque exceeds its limit ran the step at ± the limit: the
            // step is taken again from the saved state with those servos as constant torques.
            let mut tau = vec![0.0; dof];
            let mut over = vec![None; dof];
            self.implicit_torques(&mut tau, &mut over);
            if over.iter().any(Option::is_some) {
                self.data
                    .set_state(&self.saved, INTEGRATION_STATE)
                    .map_err(|e| backend_error(format!("restoring MuJoCo's state: {e}")))?;
                self.write_servos(&over);
                self.data.step();
                self.saturated = over;
                self.apply_command();
            }
        }
        let warning = self
            .data
            .warning()
            .iter()
            .enumerate()
            .find(|(i, w)| w.number > before[*i])
            .map(|(i, w)| warning_text(i, w.lastinfo));
        self.data.kinematics();
        self.data.com_pos();
        self.read_state(Some(prev_base_velocity));
        self.read_tau();
        if let Some(text) = warning {
            return Err(self.diverge(format!("MuJoCo: {}", text.trim())));
        }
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
        let Some((_, va)) = self.layout.free else {
            return Err(SimError::Unsupported {
                backend: NAME.into(),
                what: "pushing a fixed-base robot".into(),
            });
        };
        let qvel = self.data.qvel_mut();
        for k in 0..3 {
            qvel[va + k] += delta[k];
        }
        // A push is not an acceleration the IMU sees: keep its last reading.
        let imu = self.state.imu.linear_acceleration;
        let contacts = self.state.contact_forces.clone();
        self.read_state(None);
        self.state.imu.linear_acceleration = imu;
        self.state.contact_forces = contacts;
        Ok(())
    }

    fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError> {
        params.validate(self.robot.model.dof())?;
        let masses_changed = params.added_mass != self.params.added_mass
            || params.link_mass_scale != self.params.link_mass_scale;
        let props = if masses_changed {
            let inertias = self.robot.body_inertias(params)?;
            let props = self
                .robot
                .mass_props(&inertias)
                .map_err(|e| SimError::InvalidInput {
                    what: "masses".into(),
                    detail: e.to_string(),
                })?;
            Some(props)
        } else {
            None
        };
        // Everything is checked: apply.
        self.gain_scale.clone_from(&params.gain_scale);
        self.env.gravity = params.gravity;
        self.env.friction = params.friction;
        self.params = params.clone();
        self.data.model_opt_mut().gravity = params.gravity;
        {
            let geoms = self.layout.geoms.clone();
            // SAFETY: only friction values change (no size, index or address).
            let friction = unsafe { self.data.model_mut() }.geom_friction_mut();
            for g in geoms {
                friction[g][0] = params.friction;
            }
        }
        if let Some(props) = props {
            self.write_masses(&props);
        }
        self.apply_command();
        self.state.imu.projected_gravity = Imu::projected_gravity(
            &self.state.base_orientation(),
            &Vector3::from(params.gravity),
        );
        Ok(())
    }

    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
        let model = &self.robot.model;
        check_link_poses(out, model.links().len())?;
        let xpos = self.data.xpos();
        let xquat = self.data.xquat();
        for (l, link) in model.links().iter().enumerate() {
            let id = self.layout.body[link.body];
            let [w, x, y, z] = xquat[id];
            let body = UnitQuaternion::new_normalize(Quaternion::new(w, x, y, z));
            let (t, r) = &self.link_placements[l];
            out[l] = Pose::new(&(Vector3::from(xpos[id]) + body * t), &(body * r));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worlds_are_send() {
        fn send<T: Send>() {}
        send::<MujocoWorld>();
    }
}
