//! [`WheeledMpc`]: the lower-body controller.

use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

use nalgebra::{Matrix2, Vector2, Vector3};
use signbot::control::{
    roll_pitch_yaw, ControlError, ControlInput, JointTargets, LowerBodyController,
};
use signbot::embodiment::{EmbodimentSpec, JointGroup};
use signbot::model::{ModelData, RobotModel};
use signbot::rotation::{quat_from_xyzw, wrap_angle};
use signbot::sim::RobotState;

use crate::config::MpcConfig;
use crate::drive::{DiffDrive, LEFT, RIGHT};
use crate::goal::{BaseGoal, HeadingGoal, MpcHandle, PositionGoal, Shared};
use crate::qp::{self, Layout, QpData, QpInput, Stage, StepModel, NS, NU};
use crate::report::{Mode, Outcome, TickReport};
use crate::solver::QpSolver;
use crate::{MpcError, NAME};

/// Model predictive control of a differential-drive base (the wheeled W1's lower body).
///
/// Every control tick it solves one QP over the horizon (the linear time-varying unicycle
/// model with wheel-speed lag of [`crate::qp`]; hard wheel speed and acceleration limits) and
/// sends the first command to the wheels as PD targets (see the crate docs, "Output"). It reads
/// only [`ControlInput`] and writes only its own DoFs — the two wheels and the torso-column
/// joints the retargeting does not drive — so it sits beneath any
/// [`UpperTracker`](signbot::control::UpperTracker).
///
/// A solve that fails (infeasible, iteration or time limit, numerical trouble) or an input
/// that holds NaN never reaches the wheels: the controller decelerates them to zero within the
/// acceleration limit, says why through [`fallback`](LowerBodyController::fallback), and tries
/// again next tick.
///
/// # Example
/// ```
/// use signbot::control::{ControlInput, JointTargets, LowerBodyController, ReferenceSample};
/// use signbot::embodiment::EmbodimentSpec;
/// use signbot::sim::RobotState;
/// use signbot_mpc::{MpcConfig, WheeledMpc};
///
/// let w1 = EmbodimentSpec::from_manifest_file(concat!(
///     env!("CARGO_MANIFEST_DIR"), "/../../embodiments/w1/w1.toml"))?;
/// let mut mpc = WheeledMpc::new(&w1, MpcConfig::default())?;
/// // W1 at rest at its spawn pose; the reference holds it there.
/// let model = w1.model();
/// let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 3);
/// state.q = w1.default_configuration();
/// state.base_position = [0.0, 0.0, w1.spawn_height()];
/// let mut reference = ReferenceSample::zeros(model.dof(), w1.keypoints().len());
/// reference.root_position = state.base_position;
/// let input = ControlInput { time: 0.0, period: 0.02, state: &state, reference: &reference,
///                            preview: &reference };
/// mpc.reset(&input)?;
/// // Then: turn to face a person standing 1 m to the left, from wherever the app decides so.
/// let handle = mpc.handle();
/// handle.face_point([0.0, 1.0]);
/// let mut out = JointTargets::new(w1.default_pose());
/// mpc.update(&input, &mut out)?;
/// let tick = handle.last_tick();
/// assert!(mpc.fallback().is_none());
/// // Turning left: the right wheel forward, the left back, within the acceleration limit.
/// let [left, right] = tick.wheel_speed;
/// assert!(right > 0.0 && left < 0.0 && right <= 6.0 * 0.02 + 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct WheeledMpc {
    cfg: MpcConfig,
    drive: DiffDrive,
    model: RobotModel,
    data: ModelData,
    dofs: Vec<usize>,
    torso: Vec<usize>,
    default_pose: Vec<f64>,
    speed_limit: [f64; 2],
    step_model: StepModel,
    layout: Layout,
    solver: QpSolver,
    qp_in: QpInput,
    qp: QpData,
    // ---- run state
    /// The command applied last tick (forward-positive) \[rad/s\].
    u_prev: [f64; 2],
    /// Wheel joint trajectory at the start of this tick \[rad\].
    wheel_traj: [f64; 2],
    /// The last plan: step durations and commands.
    plan: Vec<(f64, [f64; 2])>,
    plan_valid: bool,
    yaw: Option<f64>,
    heading_anchor: Option<f64>,
    /// The bearing an approach drives along, frozen once within `approach_radius` (close to the
    /// goal the bearing swings with every millimetre of sideways error).
    approach_bearing: f64,
    mode: Mode,
    inertia: Matrix2<f64>,
    torso_ff: Vec<f64>,
    fallback: Option<String>,
    shared: Arc<Mutex<Shared>>,
}

impl std::fmt::Debug for WheeledMpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WheeledMpc")
            .field("config", &self.cfg)
            .field("drive", &self.drive)
            .field("dofs", &self.dofs)
            .field("mode", &self.mode)
            .field("u_prev", &self.u_prev)
            .field("fallback", &self.fallback)
            .field("solver", &self.solver)
            .finish_non_exhaustive()
    }
}

/// The measured quantities the controller uses.
#[derive(Debug, Clone, Copy)]
struct Measured {
    x: f64,
    y: f64,
    yaw_wrapped: f64,
    /// Forward-positive wheel speeds \[rad/s\].
    w: [f64; 2],
    /// Wheel joint angles \[rad\].
    q: [f64; 2],
}

impl WheeledMpc {
    /// A controller for `embodiment`'s wheels, with `config`. Fails if the embodiment has no
    /// usable differential drive or a setting is out of range.
    pub fn new(embodiment: &EmbodimentSpec, config: MpcConfig) -> Result<Self, MpcError> {
        config.validate()?;
        let drive = DiffDrive::from_embodiment(embodiment, config.wheel_radius)?;
        let mut speed_limit = drive.velocity_limit;
        for s in &mut speed_limit {
            if let Some(cap) = config.max_wheel_speed {
                *s = s.min(cap);
            }
            if !s.is_finite() {
                return Err(MpcError::Config {
                    what: "max_wheel_speed",
                    detail: "the URDF gives the wheels no velocity limit; set one".into(),
                });
            }
        }
        let model = embodiment.model().clone();
        let retargeted: Vec<usize> = embodiment
            .body_retarget()
            .map(|m| m.entries.iter().flat_map(|e| e.dofs.clone()).collect())
            .unwrap_or_default();
        let torso: Vec<usize> = if config.hold_torso {
            embodiment
                .group(JointGroup::Torso)
                .into_iter()
                .filter(|d| !retargeted.contains(d))
                .collect()
        } else {
            Vec::new()
        };
        let mut dofs: Vec<usize> = drive.dofs.iter().copied().chain(torso.clone()).collect();
        dofs.sort_unstable();
        let step_model = StepModel {
            radius: drive.radius,
            track: drive.track,
            lag: config.servo_lag,
        };
        let layout = Layout {
            horizon: config.horizon,
            workspace: config.workspace.is_some(),
        };
        let h0 = 1.0 / embodiment.rates().control_hz;
        let qp_in = QpInput {
            s0: [0.0; NS],
            u_prev: [0.0; NU],
            stages: (0..config.horizon)
                .map(|k| Stage {
                    h: if k == 0 { h0 } else { config.prediction_step },
                    v_bar: 0.0,
                    phi_bar: 0.0,
                    position: [0.0; 2],
                    heading: 0.0,
                    axis: 0.0,
                    speed: [0.0; 2],
                })
                .collect(),
            speed_limit,
            accel_limit: config.max_wheel_acceleration,
        };
        let mut qp = QpData::default();
        qp::assemble(
            &layout,
            &step_model,
            &config.weights,
            config.workspace.as_ref(),
            &qp_in,
            &mut qp,
        );
        let solver = QpSolver::new(layout, &qp, config.max_iterations, config.solve_time_limit)?;
        let data = model.data();
        let torso_ff = vec![0.0; torso.len()];
        Ok(Self {
            cfg: config,
            drive,
            data,
            dofs,
            torso,
            default_pose: embodiment.default_pose().to_vec(),
            speed_limit,
            step_model,
            layout,
            solver,
            qp_in,
            qp,
            model,
            u_prev: [0.0; 2],
            wheel_traj: [0.0; 2],
            plan: Vec::new(),
            plan_valid: false,
            yaw: None,
            heading_anchor: None,
            approach_bearing: 0.0,
            mode: Mode::Hold,
            inertia: Matrix2::zeros(),
            torso_ff,
            fallback: None,
            shared: Arc::new(Mutex::new(Shared::default())),
        })
    }

    /// The settings.
    pub fn config(&self) -> &MpcConfig {
        &self.cfg
    }

    /// The drive it controls.
    pub fn drive(&self) -> &DiffDrive {
        &self.drive
    }

    /// The hard wheel speed limits in force `[left, right]` \[rad/s\].
    pub fn speed_limit(&self) -> [f64; 2] {
        self.speed_limit
    }

    /// The torso-column DoFs it holds (those the retargeting does not drive).
    pub fn held_torso_dofs(&self) -> &[usize] {
        &self.torso
    }

    /// A handle to set the goal and read the last tick while the controller runs.
    pub fn handle(&self) -> MpcHandle {
        MpcHandle {
            shared: Arc::clone(&self.shared),
        }
    }

    /// Sets the goal (see [`MpcHandle::set_goal`]).
    pub fn set_goal(&mut self, goal: BaseGoal) -> bool {
        self.handle().set_goal(goal)
    }

    /// What the last tick did.
    pub fn last_tick(&self) -> TickReport {
        self.handle().last_tick()
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Reads what the controller needs from the state; `Err` names what is not finite.
    fn measure(&self, state: &RobotState) -> Result<Measured, String> {
        let finite = |what: &str, v: &[f64]| {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                Err(format!("non-finite {what} (entry {i} is {})", v[i]))
            } else {
                Ok(())
            }
        };
        finite("base position", &state.base_position)?;
        finite("base orientation", &state.base_orientation_xyzw)?;
        let qj = state.joint_positions();
        let vj = state.joint_velocities();
        let [l, r] = self.drive.dofs;
        finite("wheel angles", &[qj[l], qj[r]])?;
        finite("wheel speeds", &[vj[l], vj[r]])?;
        let o = &state.base_orientation_xyzw;
        let rot = quat_from_xyzw(o);
        let p = Vector3::from(state.base_position) + rot * self.drive.axle_midpoint;
        Ok(Measured {
            x: p.x,
            y: p.y,
            yaw_wrapped: roll_pitch_yaw(o)[2],
            w: [
                self.drive.signs[LEFT] * vj[l],
                self.drive.signs[RIGHT] * vj[r],
            ],
            q: [qj[l], qj[r]],
        })
    }

    fn check_sizes(
        &self,
        input: &ControlInput<'_>,
        out: &JointTargets,
    ) -> Result<(), ControlError> {
        let m = &self.model;
        let s = input.state;
        let bad = |detail: String| {
            Err(ControlError::InvalidConfig {
                what: "mpc input".into(),
                detail,
            })
        };
        if s.q.len() != m.nq() || s.v.len() != m.nv() || s.tau.len() != m.dof() {
            return bad(format!(
                "state of sizes q {}, v {}, τ {}; the model has nq {}, nv {}, {} DoFs",
                s.q.len(),
                s.v.len(),
                s.tau.len(),
                m.nq(),
                m.nv(),
                m.dof()
            ));
        }
        if out.q.len() != m.dof() || out.feedforward.len() != m.dof() {
            return bad(format!(
                "targets for {} DoFs, the model has {}",
                out.q.len(),
                m.dof()
            ));
        }
        if !(input.period.is_finite() && input.period > 0.0) {
            return bad(format!("control period {} s", input.period));
        }
        Ok(())
    }

    /// The goal position of the axle midpoint `t` seconds ahead \[m\].
    fn goal_position(&self, goal: &BaseGoal, input: &ControlInput<'_>, t: f64) -> [f64; 2] {
        let r = input.reference;
        match goal.position {
            PositionGoal::Fixed(p) => p,
            PositionGoal::Reference => {
                let yaw = r.root_roll_pitch_yaw()[2];
                let (c, s) = (yaw.cos(), yaw.sin());
                let p = self.drive.axle_midpoint;
                [
                    r.root_position[0] + r.root_linear_velocity[0] * t + c * p.x - s * p.y,
                    r.root_position[1] + r.root_linear_velocity[1] * t + s * p.x + c * p.y,
                ]
            }
        }
    }

    /// The goal yaw (wrapped) at t = 0 and the yaw rate it moves with.
    fn goal_heading(&self, goal: &BaseGoal, input: &ControlInput<'_>, m: &Measured) -> (f64, f64) {
        match goal.heading {
            HeadingGoal::Fixed(y) => (y, 0.0),
            HeadingGoal::Reference => (
                input.reference.root_roll_pitch_yaw()[2],
                input.reference.root_angular_velocity[2],
            ),
            HeadingGoal::Toward(p) => {
                let (dx, dy) = (p[0] - m.x, p[1] - m.y);
                if dx.hypot(dy) < 1e-3 {
                    // On top of the point: keep facing where we face.
                    (self.heading_anchor.unwrap_or(m.yaw_wrapped), 0.0)
                } else {
                    (dy.atan2(dx), 0.0)
                }
            }
        }
    }

    /// The safe stop: wheels decelerated toward zero within the acceleration limit.
    fn safe_stop(
        &mut self,
        reason: String,
        input: &ControlInput<'_>,
        m: Option<&Measured>,
        out: &mut JointTargets,
    ) {
        let dmax = self.cfg.max_wheel_acceleration * input.period;
        let u: [f64; 2] = std::array::from_fn(|j| {
            let prev = self.u_prev[j].clamp(-self.speed_limit[j], self.speed_limit[j]);
            prev - prev.clamp(-dmax, dmax)
        });
        self.plan_valid = false;
        self.apply(u, input, m, out);
        self.fallback = Some(reason.clone());
        let mut sh = self.lock();
        sh.report.outcome = Outcome::Fallback(reason);
        sh.report.clipped = 0.0;
    }

    /// Writes command `u` (forward-positive, within the limits) to the wheels and the torso
    /// holds to `out`, and records it.
    fn apply(
        &mut self,
        u: [f64; 2],
        input: &ControlInput<'_>,
        m: Option<&Measured>,
        out: &mut JointTargets,
    ) {
        let t = input.period;
        let accel = [(u[0] - self.u_prev[0]) / t, (u[1] - self.u_prev[1]) / t];
        let torque = self.inertia * Vector2::new(accel[0], accel[1]);
        let mut speed = [0.0; 2];
        let mut acc = [0.0; 2];
        for j in 0..2 {
            let dof = self.drive.dofs[j];
            let sign = self.drive.signs[j];
            let rate = sign * u[j];
            if let Some(m) = m {
                let e = self.cfg.windup_limit;
                self.wheel_traj[j] = self.wheel_traj[j].clamp(m.q[j] - e, m.q[j] + e);
            }
            out.q[dof] = self.wheel_traj[j] + 0.5 * rate * t;
            self.wheel_traj[j] += rate * t;
            let mut ff = 0.0;
            if self.cfg.feedforward.damping {
                ff += self.drive.kd[j] * rate;
            }
            if self.cfg.feedforward.inertia {
                ff += sign * torque[j];
            }
            let lim = self.drive.torque_limit[j];
            out.feedforward[dof] = ff.clamp(-lim, lim);
            speed[j] = rate;
            acc[j] = sign * accel[j];
        }
        for (i, &d) in self.torso.iter().enumerate() {
            out.q[d] = self.default_pose[d];
            out.feedforward[d] = self.torso_ff[i];
        }
        self.u_prev = u;
        let mut sh = self.lock();
        sh.report.time = input.time;
        sh.report.wheel_speed = speed;
        sh.report.wheel_acceleration = acc;
        sh.report.mode = self.mode;
    }

    /// Updates the model-based feed-forward terms (wheel inertia, torso gravity) from the
    /// measured configuration; keeps the last ones if it cannot.
    fn update_dynamics(&mut self, state: &RobotState) {
        if !state.q.iter().all(|x| x.is_finite()) {
            return;
        }
        if self.cfg.feedforward.inertia {
            if let Some(i) = self
                .drive
                .effective_inertia(&self.model, &mut self.data, &state.q)
            {
                if i.iter().all(|x| x.is_finite()) {
                    self.inertia = i;
                }
            }
        }
        if !self.torso.is_empty() {
            if let Ok(g) = signbot::dynamics::gravity_torques(&self.model, &mut self.data, &state.q)
            {
                let vo = self.model.v_offset();
                for (i, &d) in self.torso.iter().enumerate() {
                    let x = g[vo + d];
                    if x.is_finite() {
                        self.torso_ff[i] = x;
                    }
                }
            }
        }
    }

    /// The command of the last plan at time `t` after that plan's start.
    fn planned(&self, t: f64) -> [f64; 2] {
        let mut start = 0.0;
        for &(h, u) in &self.plan {
            if t < start + h - 1e-12 {
                return u;
            }
            start += h;
        }
        self.plan.last().map_or(self.u_prev, |&(_, u)| u)
    }

    /// Builds this tick's QP input: the stages' references and the nominal rollout.
    fn build(&mut self, input: &ControlInput<'_>, m: &Measured, goal: &BaseGoal) -> [f64; 3] {
        let yaw = match self.yaw {
            Some(prev) => prev + wrap_angle(m.yaw_wrapped - prev),
            None => m.yaw_wrapped,
        };
        self.yaw = Some(yaw);
        let s0 = [m.x, m.y, yaw, m.w[LEFT], m.w[RIGHT]];
        // Mode.
        let p_goal = self.goal_position(goal, input, 0.0);
        let (dx, dy) = (p_goal[0] - m.x, p_goal[1] - m.y);
        let dist = dx.hypot(dy);
        let in_approach = matches!(self.mode, Mode::Approach { .. });
        if !in_approach || dist >= self.cfg.approach_radius {
            self.approach_bearing = dy.atan2(dx);
        }
        let bearing = self.approach_bearing;
        self.mode = match self.mode {
            Mode::Hold if dist > self.cfg.approach_radius => Mode::Approach {
                reverse: wrap_angle(bearing - yaw).abs() > PI / 2.0,
            },
            // Arrived, or as close as driving along the (frozen) bearing gets: the rest of the
            // error is sideways, within `approach_radius`, and is left to Hold.
            Mode::Approach { .. }
                if dist < self.cfg.arrive_radius
                    || (dist < self.cfg.approach_radius
                        && (dx * bearing.cos() + dy * bearing.sin()).abs()
                            < self.cfg.arrive_radius) =>
            {
                Mode::Hold
            }
            Mode::Approach { reverse } => {
                // Flip direction only when the goal is clearly on the other side.
                let off = wrap_angle(bearing + if reverse { PI } else { 0.0 } - yaw).abs();
                Mode::Approach {
                    reverse: if off > 2.0 * PI / 3.0 {
                        !reverse
                    } else {
                        reverse
                    },
                }
            }
            hold => hold,
        };
        // Heading reference, unwrapped continuously.
        let (goal_yaw, goal_rate) = self.goal_heading(goal, input, m);
        let anchor = self.heading_anchor.unwrap_or(yaw);
        let mut hold_yaw = anchor + wrap_angle(goal_yaw - anchor);
        if (hold_yaw - yaw).abs() > PI + 0.5 {
            hold_yaw = yaw + wrap_angle(goal_yaw - yaw);
        }
        self.heading_anchor = Some(hold_yaw);
        let approach_yaw =
            |reverse: bool| yaw + wrap_angle(bearing + if reverse { PI } else { 0.0 } - yaw);
        // Reference speeds (from the reference's root motion only).
        let r = input.reference;
        let ref_v = if goal.position == PositionGoal::Reference {
            [r.root_linear_velocity[0], r.root_linear_velocity[1]]
        } else {
            [0.0, 0.0]
        };
        let ref_w = if goal.heading == HeadingGoal::Reference {
            goal_rate
        } else {
            0.0
        };
        // Nominal rollout of the last plan, shifted by one tick.
        let mut t = 0.0;
        let mut s = s0;
        let period = input.period;
        self.qp_in.stages[0].h = period;
        let mut stages = std::mem::take(&mut self.qp_in.stages);
        for st in stages.iter_mut() {
            let u_bar = if self.plan_valid {
                self.planned(t + period)
            } else {
                self.u_prev
            };
            let (next, v_bar, mid) = self.step_model.step(&s, &u_bar, st.h);
            st.v_bar = v_bar;
            st.phi_bar = mid;
            t += st.h;
            let (heading, axis) = match self.mode {
                Mode::Hold => (hold_yaw + goal_rate * t, hold_yaw + goal_rate * t),
                Mode::Approach { reverse } => {
                    let a = approach_yaw(reverse);
                    (a, a)
                }
            };
            st.position = self.goal_position(goal, input, t);
            st.heading = heading;
            st.axis = axis;
            let v_fwd = ref_v[0] * heading.cos() + ref_v[1] * heading.sin();
            let w = self.drive.wheel_speeds(v_fwd, ref_w);
            st.speed = [
                w[0].clamp(-self.speed_limit[0], self.speed_limit[0]),
                w[1].clamp(-self.speed_limit[1], self.speed_limit[1]),
            ];
            s = next;
        }
        self.qp_in.stages = stages;
        self.qp_in.s0 = s0;
        self.qp_in.u_prev = self.u_prev;
        [p_goal[0], p_goal[1], self.qp_in.stages[0].heading]
    }
}

impl LowerBodyController for WheeledMpc {
    fn name(&self) -> &str {
        NAME
    }

    fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    fn reset(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        let dof = self.model.dof();
        let probe = JointTargets::new(&vec![0.0; dof]);
        self.check_sizes(input, &probe)?;
        let m = self
            .measure(input.state)
            .map_err(|detail| ControlError::NonFinite {
                what: "state at reset".into(),
                detail,
            })?;
        for j in 0..2 {
            self.u_prev[j] = m.w[j].clamp(-self.speed_limit[j], self.speed_limit[j]);
        }
        self.wheel_traj = m.q;
        self.plan.clear();
        self.plan_valid = false;
        self.yaw = None;
        self.heading_anchor = None;
        self.mode = Mode::Hold;
        self.fallback = None;
        self.inertia = Matrix2::zeros();
        self.torso_ff.fill(0.0);
        self.update_dynamics(input.state);
        let mut sh = self.lock();
        sh.report = TickReport::default();
        Ok(())
    }

    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError> {
        let start = std::time::Instant::now();
        self.check_sizes(input, out)?;
        self.fallback = None;
        let goal = self.lock().goal;
        let m = match self.measure(input.state) {
            Ok(m) => m,
            Err(why) => {
                self.safe_stop(format!("{why}: safe stop"), input, None, out);
                self.lock().report.update_time = start.elapsed().as_secs_f64();
                return Ok(());
            }
        };
        self.update_dynamics(input.state);
        let reference_ok = {
            let r = input.reference;
            r.root_position
                .iter()
                .chain(&r.root_orientation_xyzw)
                .chain(&r.root_linear_velocity)
                .chain(&r.root_angular_velocity)
                .all(|x| x.is_finite())
        };
        let uses_reference =
            goal.position == PositionGoal::Reference || goal.heading == HeadingGoal::Reference;
        if uses_reference && !reference_ok {
            self.safe_stop(
                "non-finite reference root pose or velocity: safe stop".into(),
                input,
                Some(&m),
                out,
            );
            self.lock().report.update_time = start.elapsed().as_secs_f64();
            return Ok(());
        }
        let goal_pose = self.build(input, &m, &goal);
        qp::assemble(
            &self.layout,
            &self.step_model,
            &self.cfg.weights,
            self.cfg.workspace.as_ref(),
            &self.qp_in,
            &mut self.qp,
        );
        let result = self.solver.solve(&self.qp);
        let pose = [m.x, m.y, self.yaw.unwrap_or(m.yaw_wrapped)];
        {
            let mut sh = self.lock();
            sh.report.pose = pose;
            sh.report.goal = goal_pose;
        }
        let info = match result {
            Ok(info) if info.is_usable() => info,
            Ok(info) => {
                self.safe_stop(
                    format!(
                        "QP not solved ({:?} after {} iterations, {:.0} µs): safe stop",
                        info.status,
                        info.iterations,
                        info.solve_time * 1e6
                    ),
                    input,
                    Some(&m),
                    out,
                );
                self.lock().report.update_time = start.elapsed().as_secs_f64();
                return Ok(());
            }
            Err(e) => {
                self.safe_stop(format!("{e}: safe stop"), input, Some(&m), out);
                self.lock().report.update_time = start.elapsed().as_secs_f64();
                return Ok(());
            }
        };
        let x = self.solver.solution();
        if x.iter().any(|v| !v.is_finite()) {
            self.safe_stop(
                "QP solution holds NaN: safe stop".into(),
                input,
                Some(&m),
                out,
            );
            self.lock().report.update_time = start.elapsed().as_secs_f64();
            return Ok(());
        }
        // The first command, clipped onto the hard limits (it is within them to the solver's
        // tolerance already).
        let dmax = self.cfg.max_wheel_acceleration * input.period;
        let mut u = [0.0; 2];
        let mut clipped: f64 = 0.0;
        for (j, uj) in u.iter_mut().enumerate() {
            let raw = x[self.layout.u(0) + j];
            let lo = (self.u_prev[j] - dmax).max(-self.speed_limit[j]);
            let hi = (self.u_prev[j] + dmax).min(self.speed_limit[j]);
            *uj = raw.clamp(lo.min(hi), hi.max(lo));
            clipped = clipped.max((raw - *uj).abs());
        }
        self.plan.clear();
        for (k, st) in self.qp_in.stages.iter().enumerate() {
            let i = self.layout.u(k);
            self.plan.push((st.h, [x[i], x[i + 1]]));
        }
        self.plan_valid = true;
        self.apply(u, input, Some(&m), out);
        let mut sh = self.lock();
        sh.report.outcome = Outcome::Solved(info);
        sh.report.clipped = clipped;
        sh.report.update_time = start.elapsed().as_secs_f64();
        Ok(())
    }

    fn fallback(&self) -> Option<&str> {
        self.fallback.as_deref()
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]
mod tests {
    use super::*;
    use crate::config::Workspace;
    use signbot::control::ReferenceSample;

    fn w1() -> EmbodimentSpec {
        signbot_testing::repository_embodiment("w1", "w1.toml")
    }

    fn standing(e: &EmbodimentSpec) -> RobotState {
        let m = e.model();
        let mut s = RobotState::zeros(m.nq(), m.nv(), m.dof(), 3);
        s.q = e.default_configuration();
        s.base_position = [s.q[0], s.q[1], s.q[2]];
        s
    }

    struct Rig {
        e: EmbodimentSpec,
        mpc: WheeledMpc,
        state: RobotState,
        reference: ReferenceSample,
        out: JointTargets,
        time: f64,
    }

    impl Rig {
        fn new(configure: impl FnOnce(&mut MpcConfig)) -> Self {
            let e = w1();
            let mut cfg = MpcConfig::default();
            configure(&mut cfg);
            let mpc = WheeledMpc::new(&e, cfg).unwrap();
            let state = standing(&e);
            let mut reference = ReferenceSample::zeros(e.model().dof(), e.keypoints().len());
            reference.root_position = state.base_position;
            let out = JointTargets::new(e.default_pose());
            let mut rig = Self {
                e,
                mpc,
                state,
                reference,
                out,
                time: 0.0,
            };
            rig.reset();
            rig
        }

        fn reset(&mut self) {
            let input = ControlInput {
                time: self.time,
                period: 0.02,
                state: &self.state,
                reference: &self.reference,
                preview: &self.reference,
            };
            self.mpc.reset(&input).unwrap();
        }

        fn try_tick(&mut self) -> Result<(), ControlError> {
            let input = ControlInput {
                time: self.time,
                period: 0.02,
                state: &self.state,
                reference: &self.reference,
                preview: &self.reference,
            };
            self.mpc.update(&input, &mut self.out)
        }

        /// One tick on a frozen state; returns the report.
        fn tick(&mut self) -> TickReport {
            let input = ControlInput {
                time: self.time,
                period: 0.02,
                state: &self.state,
                reference: &self.reference,
                preview: &self.reference,
            };
            self.mpc.update(&input, &mut self.out).unwrap();
            self.time += 0.02;
            assert!(self.out.is_finite(), "{:?}", self.out);
            self.mpc.last_tick()
        }
    }

    const DV: f64 = 6.0 * 0.02; // α_max · T

    #[test]
    fn it_drives_the_wheels_and_the_untracked_torso_joints_only() {
        let rig = Rig::new(|_| {});
        let names: Vec<&str> = rig.e.model().dof_names().collect();
        let driven: Vec<&str> = rig.mpc.dofs().iter().map(|&d| names[d]).collect();
        assert_eq!(
            driven,
            ["LEFT_WHEEL", "RIGHT_WHEEL", "ANKLE", "KNEE", "BUTTOCK"],
            "WAIST is retargeted from the human spine: the upper tracker's"
        );
        assert_eq!(rig.mpc.speed_limit(), [16.0, 16.0]);
    }

    #[test]
    fn at_the_goal_it_commands_nothing() {
        let mut rig = Rig::new(|_| {});
        for _ in 0..5 {
            let t = rig.tick();
            assert!(matches!(t.outcome, Outcome::Solved(_)), "{t:?}");
            assert!(t.wheel_speed.iter().all(|w| w.abs() < 1e-6), "{t:?}");
        }
        // Torso lift held at the default pose, against gravity.
        for (i, &d) in rig.mpc.held_torso_dofs().iter().enumerate() {
            assert_eq!(rig.out.q[d], rig.e.default_pose()[d]);
            assert_eq!(rig.out.feedforward[d], rig.mpc.torso_ff[i]);
        }
        assert!(
            rig.mpc.torso_ff.iter().any(|g| g.abs() > 1.0),
            "{:?}",
            rig.mpc.torso_ff
        );
    }

    #[test]
    fn a_goal_ahead_accelerates_both_wheels_forward_at_the_limit() {
        let mut rig = Rig::new(|_| {});
        rig.mpc.set_goal(BaseGoal::pose(1.0, 0.0, 0.0));
        let mut prev = [0.0; 2];
        for k in 0..10 {
            let t = rig.tick();
            assert!(matches!(t.mode, Mode::Approach { reverse: false }), "{t:?}");
            let [l, r] = t.wheel_speed;
            assert!((l - r).abs() < 1e-6, "straight: {l} vs {r}");
            // The state is frozen (the base "does not move"), so the MPC keeps accelerating.
            assert!(
                (l - prev[0] - DV).abs() < 1e-6,
                "tick {k}: {l} after {}",
                prev[0]
            );
            prev = t.wheel_speed;
        }
        // The position targets lead the measured (frozen) angle by at most the windup limit
        // plus half a tick of motion; the feed-forward carries kd·ω plus the inertia term.
        let d = rig.mpc.drive().dofs[LEFT];
        let lead = rig.out.q[d] - rig.state.joint_positions()[d];
        assert!(
            lead > 0.0 && lead <= 0.3 + 0.5 * prev[0] * 0.02 + 1e-12,
            "{lead}"
        );
        let inertia_term = rig.mpc.inertia.row(0).sum() * 6.0;
        let ff = rig.out.feedforward[d];
        assert!((ff - (2.0 * prev[0] + inertia_term)).abs() < 1e-9, "{ff}");
        // A goal behind is approached backwards.
        let mut rig = Rig::new(|_| {});
        rig.mpc.set_goal(BaseGoal::pose(-1.0, 0.0, 0.0));
        let t = rig.tick();
        assert!(matches!(t.mode, Mode::Approach { reverse: true }), "{t:?}");
        assert!(t.wheel_speed[0] < 0.0 && t.wheel_speed[1] < 0.0, "{t:?}");
    }

    /// Asserts a safe stop from `start`: every command within the limits and decelerating by
    /// at most α T per tick to zero, with the fallback reported at every tick.
    fn assert_safe_stop(rig: &mut Rig, start: [f64; 2], expect: &str) {
        let mut prev = start;
        let ticks = (start[0].abs().max(start[1].abs()) / DV).ceil() as usize;
        for k in 0..ticks + 2 {
            let t = rig.tick();
            let why = rig
                .mpc
                .fallback()
                .unwrap_or_else(|| panic!("tick {k}: no fallback"));
            assert!(why.contains(expect), "tick {k}: {why}");
            assert!(matches!(t.outcome, Outcome::Fallback(_)));
            for j in 0..2 {
                let w = t.wheel_speed[j];
                assert!(w.abs() <= 16.0);
                assert!(
                    (w - prev[j]).abs() <= DV + 1e-12,
                    "tick {k}: {w} after {}",
                    prev[j]
                );
                assert!(w.abs() <= prev[j].abs() + 1e-12, "decelerating");
                assert!(w * prev[j] >= 0.0, "no reversal");
            }
            prev = t.wheel_speed;
        }
        assert_eq!(prev, [0.0, 0.0], "stopped within {ticks} ticks");
    }

    #[test]
    fn a_nan_in_the_state_stops_the_wheels_safely_and_it_recovers() {
        let mut rig = Rig::new(|_| {});
        rig.mpc.set_goal(BaseGoal::pose(1.0, 0.0, 0.0));
        for _ in 0..15 {
            rig.tick();
        }
        let moving = rig.mpc.last_tick().wheel_speed;
        assert!(moving[0] > 1.5, "{moving:?}");
        let good = rig.state.clone();
        let d = rig.mpc.drive().dofs[RIGHT];
        let nv = rig.state.v.len();
        rig.state.v[nv - rig.state.tau.len() + d] = f64::NAN;
        assert_safe_stop(&mut rig, moving, "wheel speeds");
        rig.state = good;
        rig.state.base_orientation_xyzw[2] = f64::INFINITY;
        rig.tick();
        assert!(rig.mpc.fallback().unwrap().contains("base orientation"));
        rig.state.base_orientation_xyzw = [0.0, 0.0, 0.0, 1.0];
        let t = rig.tick();
        assert!(rig.mpc.fallback().is_none(), "recovers: {t:?}");
        assert!(matches!(t.outcome, Outcome::Solved(_)));
    }

    #[test]
    fn an_infeasible_qp_stops_the_wheels_safely() {
        // A hard workspace |x|, |y| ≤ 2 m: feasible while the base is inside; once it is (as if
        // pushed) 0.3 m outside, no command within the acceleration limit gets it back in the
        // first step.
        let mut rig = Rig::new(|c| {
            c.workspace = Some(Workspace {
                x_min: -2.0,
                x_max: 2.0,
                y_min: -2.0,
                y_max: 2.0,
            })
        });
        rig.mpc.set_goal(BaseGoal::pose(1.0, 0.0, 0.0));
        for _ in 0..15 {
            let t = rig.tick();
            assert!(matches!(t.outcome, Outcome::Solved(_)), "feasible: {t:?}");
        }
        let moving = rig.mpc.last_tick().wheel_speed;
        // Now the base is (as if) pushed outside.
        rig.state.base_position[1] = 2.3;
        assert_safe_stop(&mut rig, moving, "Infeasible");
    }

    #[test]
    fn an_iteration_limit_too_small_stops_the_wheels_safely() {
        let mut rig = Rig::new(|c| c.max_iterations = 1);
        rig.mpc.u_prev = [3.0, -2.0];
        assert_safe_stop(&mut rig, [3.0, -2.0], "MaxIterations");
    }

    #[test]
    fn a_non_finite_reference_is_a_fallback_only_when_the_goal_uses_it() {
        let mut rig = Rig::new(|_| {});
        rig.reference.root_position[0] = f64::NAN;
        rig.tick();
        assert!(rig.mpc.fallback().unwrap().contains("reference"));
        rig.mpc.set_goal(BaseGoal::pose(0.0, 0.0, 0.0));
        rig.tick();
        assert!(rig.mpc.fallback().is_none());
        assert!(!rig
            .mpc
            .handle()
            .set_goal(BaseGoal::pose(f64::NAN, 0.0, 0.0)));
    }

    #[test]
    fn bad_settings_and_inputs_are_errors() {
        let e = w1();
        let mut cfg = MpcConfig::default();
        cfg.horizon = 1;
        let err = WheeledMpc::new(&e, cfg).unwrap_err();
        assert!(err.to_string().contains("horizon"), "{err}");
        let mut cfg = MpcConfig::default();
        cfg.arrive_radius = 0.5;
        assert!(WheeledMpc::new(&e, cfg).is_err());
        let mut rig = Rig::new(|_| {});
        rig.state.q.pop();
        let err = rig.try_tick().unwrap_err();
        assert!(matches!(err, ControlError::InvalidConfig { .. }), "{err}");
    }

    #[test]
    fn heading_goals_unwrap_continuously() {
        let mut rig = Rig::new(|_| {});
        // The robot faces 179°; a goal of −179° is 2° to its left, not 358° to its right.
        let q = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 179f64.to_radians());
        rig.state.base_orientation_xyzw = [q.i, q.j, q.k, q.w];
        rig.reset();
        rig.mpc.handle().face_heading((-179f64).to_radians());
        let t = rig.tick();
        assert!((t.goal[2] - 181f64.to_radians()).abs() < 1e-9, "{t:?}");
        assert!(
            t.wheel_speed[1] > 0.0 && t.wheel_speed[0] < 0.0,
            "turns left: {t:?}"
        );
    }
}
