//! The reference backend: the model's own articulated-body dynamics (ABA, checked against
//! pinocchio) integrated with semi-implicit Euler, in free space.
//!
//! It has **no contacts, no ground and no joint limits**: it is what the conformance suite
//! integrates to get reference values (pendulums, PD responses) and the trivial implementation of
//! [`PhysicsBackend`]. A spec with a ground plane is refused rather than silently ignored.

use nalgebra::{UnitQuaternion, Vector3};

use super::{
    check_configuration, check_input, check_link_poses, Actuator, Command, CommandBuffer,
    DynamicsParams, Imu, PhysicsBackend, Pose, RobotState, SimError, World, WorldDims, WorldSpec,
};
use crate::dynamics::aba;
use crate::kinematics::{forward_kinematics, link_pose};
use crate::model::{ModelData, RobotModel};

/// The reference backend (name `reference`).
#[derive(Debug, Clone, Copy, Default)]
pub struct ReferenceBackend;

const NAME: &str = "reference";

impl PhysicsBackend for ReferenceBackend {
    fn name(&self) -> &str {
        NAME
    }

    fn create_world(&self, spec: &WorldSpec) -> Result<Box<dyn World>, SimError> {
        if let Some(world) = super::kinematic_joints::create_world(self, spec)? {
            return Ok(world);
        }
        ReferenceWorld::new(spec).map(|w| Box::new(w) as Box<dyn World>)
    }
}

/// A world of the reference backend.
#[derive(Debug, Clone)]
pub struct ReferenceWorld {
    model: RobotModel,
    data: ModelData,
    dt: f64,
    actuators: Vec<Actuator>,
    gain_scale: Vec<[f64; 2]>,
    command: CommandBuffer,
    tau_full: Vec<f64>,
    state: RobotState,
    diverged: bool,
}

fn invalid(detail: impl Into<String>) -> SimError {
    SimError::InvalidSpec {
        detail: detail.into(),
    }
}

impl ReferenceWorld {
    /// Builds the world.
    pub fn new(spec: &WorldSpec) -> Result<Self, SimError> {
        if spec.ground.is_some() {
            return Err(SimError::Unsupported {
                backend: NAME.into(),
                what: "a ground plane (the reference backend has no contacts; use WorldSpec::without_ground)".into(),
            });
        }
        if !spec.contact_links.is_empty() {
            return Err(SimError::Unsupported {
                backend: NAME.into(),
                what: "contact links (the reference backend has no contacts)".into(),
            });
        }
        spec.check_environment()?;
        // Lenient loading and the mass policy, as every backend (the actuators checked too).
        let mut model = spec.resolve()?.model;
        if spec.gravity.iter().any(|g| !g.is_finite()) {
            return Err(invalid("gravity is not finite"));
        }
        model.set_gravity(spec.gravity.into());
        // `resolve` checked one actuator per DoF.
        let dof = model.dof();
        let data = model.data();
        let mut world = Self {
            state: RobotState::zeros(model.nq(), model.nv(), dof, 0),
            tau_full: vec![0.0; model.nv()],
            gain_scale: vec![[1.0, 1.0]; dof],
            command: CommandBuffer::limp(dof),
            actuators: spec.actuators.clone(),
            dt: spec.dt,
            data,
            model,
            diverged: false,
        };
        world
            .reset(&spec.initial_q, &spec.initial_v)
            .map_err(|e| invalid(format!("initial state: {e}")))?;
        Ok(world)
    }

    /// The model the world simulates.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Base quantities of the state from q and v (and the base acceleration, for the IMU).
    fn update_base(&mut self, base_acc: Option<Vector3<f64>>) {
        let s = &mut self.state;
        if !self.model.is_floating() {
            return;
        }
        let rot = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            s.q[6], s.q[3], s.q[4], s.q[5],
        ));
        let v_lin = Vector3::new(s.v[0], s.v[1], s.v[2]);
        let omega = Vector3::new(s.v[3], s.v[4], s.v[5]);
        s.base_position = [s.q[0], s.q[1], s.q[2]];
        s.base_orientation_xyzw = [s.q[3], s.q[4], s.q[5], s.q[6]];
        s.base_linear_velocity = (rot * v_lin).into();
        s.base_angular_velocity = (rot * omega).into();
        let gravity = self.model.gravity();
        let g_local = rot.inverse_transform_vector(&gravity);
        s.imu.angular_velocity = omega.into();
        s.imu.projected_gravity = Imu::projected_gravity(&rot, &gravity);
        // Specific force in the base frame: p̈ = R (v̇ + ω × v), minus gravity (from the base-frame
        // quantities ABA gives, rather than through the world frame as `Imu::from_base_motion`).
        let acc = base_acc.unwrap_or_else(Vector3::zeros);
        s.imu.linear_acceleration = (acc + omega.cross(&v_lin) - g_local).into();
    }
}

impl World for ReferenceWorld {
    fn dims(&self) -> WorldDims {
        WorldDims {
            nq: self.model.nq(),
            nv: self.model.nv(),
            dof: self.model.dof(),
            contacts: 0,
            links: self.model.links().len(),
        }
    }

    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        check_configuration("reset q", q, &self.model)?;
        check_input("reset v", v, self.model.nv())?;
        self.state.q.copy_from_slice(q);
        self.state.v.copy_from_slice(v);
        self.state.time = 0.0;
        self.state.tau.iter_mut().for_each(|t| *t = 0.0);
        self.command = CommandBuffer::limp(self.model.dof());
        self.diverged = false;
        self.update_base(None);
        Ok(())
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
        self.command = CommandBuffer::from_command(command, self.model.dof())?;
        Ok(())
    }

    fn step(&mut self) -> Result<(), SimError> {
        if self.diverged {
            return Err(SimError::Diverged {
                time: self.state.time,
                detail: "the world diverged earlier; reset it".into(),
            });
        }
        let (qo, vo) = (self.model.q_offset(), self.model.v_offset());
        let dof = self.model.dof();
        {
            let s = &mut self.state;
            let (q, v) = (&s.q[qo..], &s.v[vo..]);
            self.command
                .torques(&self.actuators, &self.gain_scale, q, v, &mut s.tau);
        }
        self.tau_full.iter_mut().for_each(|t| *t = 0.0);
        for i in 0..dof {
            let joint = &self.model.joints()[self.model.dof_joints()[i]];
            self.tau_full[vo + i] =
                self.state.tau[i] - joint.dynamics.damping * self.state.v[vo + i];
        }
        let ddq = match aba(
            &self.model,
            &mut self.data,
            &self.state.q,
            &self.state.v,
            &self.tau_full,
        ) {
            Ok(a) => a.clone(),
            Err(e) => {
                self.diverged = true;
                return Err(SimError::Diverged {
                    time: self.state.time,
                    detail: e.to_string(),
                });
            }
        };
        let dt = self.dt;
        let s = &mut self.state;
        for (v, a) in s.v.iter_mut().zip(ddq.iter()) {
            *v += dt * a;
        }
        if self.model.is_floating() {
            let rot = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                s.q[6], s.q[3], s.q[4], s.q[5],
            ));
            let v_lin = Vector3::new(s.v[0], s.v[1], s.v[2]);
            let omega = Vector3::new(s.v[3], s.v[4], s.v[5]);
            let p = Vector3::new(s.q[0], s.q[1], s.q[2]) + rot * v_lin * dt;
            let rot = rot * UnitQuaternion::from_scaled_axis(omega * dt);
            let c = rot.coords; // [x, y, z, w]
            s.q[..7].copy_from_slice(&[p.x, p.y, p.z, c[0], c[1], c[2], c[3]]);
        }
        for i in 0..dof {
            s.q[qo + i] += dt * s.v[vo + i];
        }
        s.time += dt;
        let base_acc = self
            .model
            .is_floating()
            .then(|| Vector3::new(ddq[0], ddq[1], ddq[2]));
        self.update_base(base_acc);
        if !self.state.is_finite() {
            self.diverged = true;
            return Err(SimError::Diverged {
                time: self.state.time,
                detail: "the state became non-finite".into(),
            });
        }
        Ok(())
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn push(&mut self, delta: [f64; 3]) -> Result<(), SimError> {
        check_input("push", &delta, 3)?;
        if !self.model.is_floating() {
            return Err(SimError::Unsupported {
                backend: NAME.into(),
                what: "pushing a fixed-base robot".into(),
            });
        }
        let s = &mut self.state;
        let rot = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            s.q[6], s.q[3], s.q[4], s.q[5],
        ));
        let local = rot.inverse_transform_vector(&Vector3::from(delta));
        for k in 0..3 {
            s.v[k] += local[k];
        }
        self.update_base(None);
        Ok(())
    }

    fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError> {
        check_input("gravity", &params.gravity, 3)?;
        if params.gain_scale.len() != self.model.dof() {
            return Err(SimError::InvalidInput {
                what: "gain scales".into(),
                detail: format!("{} for {} DoFs", params.gain_scale.len(), self.model.dof()),
            });
        }
        if !params.added_mass.is_empty() || !params.link_mass_scale.is_empty() {
            return Err(SimError::Unsupported {
                backend: NAME.into(),
                what: "changing link masses".into(),
            });
        }
        self.model.set_gravity(params.gravity.into());
        self.gain_scale.clone_from(&params.gain_scale);
        Ok(())
    }

    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
        check_link_poses(out, self.model.links().len())?;
        let mut data = self.model.data();
        forward_kinematics(&self.model, &mut data, &self.state.q).map_err(|e| {
            SimError::Diverged {
                time: self.state.time,
                detail: e.to_string(),
            }
        })?;
        for (i, pose) in out.iter_mut().enumerate() {
            *pose = Pose::from_se3(&link_pose(&self.model, &data, i));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PENDULUM: &str = r#"<robot name="pendulum"><link name="base"/>
      <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>
      <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="1"/>
        <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
    </robot>"#;

    const BODY: &str = r#"<robot name="body"><link name="base"><inertial><mass value="2"/>
        <inertia ixx="0.1" iyy="0.2" izz="0.25" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;

    #[test]
    fn small_pendulum_has_the_analytic_period() {
        let mut spec = WorldSpec::from_urdf(PENDULUM, false).unwrap().with_dt(1e-4);
        spec.initial_q[0] = 0.05;
        let mut world = ReferenceBackend.create_world(&spec).unwrap();
        // Time of the first return through zero going the same way = one period.
        let mut crossings = Vec::new();
        let mut last = world.state().q[0];
        while crossings.len() < 2 {
            world.step().unwrap();
            let q = world.state().q[0];
            if last > 0.0 && q <= 0.0 {
                crossings.push(world.state().time);
            }
            last = q;
        }
        let period = crossings[1] - crossings[0];
        let analytic = 2.0 * std::f64::consts::PI * (1.0f64 / 9.81).sqrt();
        assert!(
            (period - analytic).abs() / analytic < 2e-3,
            "{period} vs {analytic}"
        );
    }

    #[test]
    fn free_fall_of_a_floating_body() {
        let mut spec = WorldSpec::from_urdf(BODY, true).unwrap().with_dt(1e-3);
        spec.initial_q[2] = 10.0;
        let mut world = ReferenceBackend.create_world(&spec).unwrap();
        for _ in 0..1000 {
            world.step().unwrap();
        }
        let s = world.state();
        // Semi-implicit Euler: z = z0 − g dt² n(n+1)/2.
        let expected = 10.0 - 9.81 * 1e-6 * 1000.0 * 1001.0 / 2.0;
        assert!(
            (s.base_position[2] - expected).abs() < 1e-9,
            "{}",
            s.base_position[2]
        );
        assert!(
            s.imu.linear_acceleration.iter().all(|a| a.abs() < 1e-9),
            "free fall: no specific force"
        );
        assert_eq!(s.imu.projected_gravity, [0.0, 0.0, -1.0]);
    }

    #[test]
    fn nan_command_leaves_the_world_unchanged() {
        let spec = WorldSpec::from_urdf(PENDULUM, false).unwrap();
        let mut world = ReferenceBackend.create_world(&spec).unwrap();
        world.command(Command::Torque(&[1.0])).unwrap();
        assert!(world.command(Command::Torque(&[f64::NAN])).is_err());
        world.step().unwrap();
        assert_eq!(world.state().tau, vec![1.0]);
    }

    #[test]
    fn ground_is_refused_not_ignored() {
        let mut spec = WorldSpec::from_urdf(BODY, true).unwrap();
        spec.ground = Some(super::super::Ground::default());
        let err = ReferenceBackend.create_world(&spec).unwrap_err();
        assert!(matches!(err, SimError::Unsupported { .. }), "{err}");
    }

    #[test]
    fn push_changes_the_world_velocity() {
        let spec = WorldSpec::from_urdf(BODY, true).unwrap().with_dt(1e-3);
        let mut world = ReferenceBackend.create_world(&spec).unwrap();
        world.push([0.3, -0.2, 0.0]).unwrap();
        let v = world.state().base_linear_velocity;
        assert!((v[0] - 0.3).abs() < 1e-12 && (v[1] + 0.2).abs() < 1e-12);
    }
}
