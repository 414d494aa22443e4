//! # signbot-backend-mujoco
//!
//! The [MuJoCo](https://mujoco.org) 3.17 physics backend of signbot: [`MujocoBackend`] (name
//! `mujoco`) builds a [`MujocoWorld`] from a [`WorldSpec`], implementing the SDK's
//! [`PhysicsBackend`] and [`World`] traits through the `mujoco-rs` crate.
//!
//! The robot is an **MJCF generated from the SDK's robot model** ([`mjcf_from_spec`] returns it,
//! so it can be written to a file and loaded in MuJoCo's own tools): one MuJoCo body per model
//! body (fixed links merged, kept as sites), hinge/slide joints with the URDF's ranges, damping
//! and friction, the model's exact mass properties, the collision primitives as geoms (meshes
//! are skipped: see [`MeshPolicy`]), one actuator per DoF, a ground plane and a free joint for a
//! floating base. The robot does not collide with itself unless `self_collision` is set.
//!
//! # Linking
//! MuJoCo is a C library. It is linked only with the cargo feature **`mujoco`**, which needs
//! `MUJOCO_DYNAMIC_LINK_DIR` (a directory holding `libmujoco.so` of MuJoCo 3.17.0) at build time
//! and the library on the loader path at run time; `scripts/test.sh` sets both up from the PyPI
//! wheel `mujoco==3.17.0`. Without the feature the crate still builds everywhere,
//! [`mjcf_from_spec`] works, and [`MujocoBackend::create_world`] returns an error that says how
//! to get MuJoCo ([`availability`]). See `README.md`.
//!
//! # Conventions
//! State in the SDK's conventions (those of pinocchio): floating base
//! `q = [x, y, z, qx, qy, qz, qw, joints]` (**xyzw**; MuJoCo's free joint stores `[x y z qw qx qy
//! qz]`), `v = [v_lin, ω]` of the root link origin **in the root link frame** (MuJoCo's free joint
//! velocity is `[v_world, ω_local]`), then joint rates in the model's DoF order.
//!
//! # Actuation
//! PD commands are **implicit** by default ([`PdMode::Implicit`]): MuJoCo position servos whose
//! gains are the SDK's `s_p·Kp`, `s_d·Kd`, with the feed-forward torque as a constant bias,
//! integrated by MuJoCo's `discrete` integrator, which treats both the stiffness and the damping
//! of the servo implicitly: the applied torque is the law at the end of the step. The torque
//! limit clips that torque (a servo over its limit runs the step again at ± the limit; MuJoCo's
//! own start-of-step `forcerange` clamp is off in the world). SignBot's Kp 10000 / Kd 0 finger
//! gains at 5 ms are stable that way, but not with an explicit law, nor with MuJoCo's
//! `implicitfast` integrator, which makes only velocity terms implicit (see `README.md` for the
//! figures). [`PdMode::Explicit`] applies the SDK's law ([`CommandBuffer::torques`]) from the
//! state at the start of each step through `<motor>` actuators. Raw torques
//! (`Command::Torque`) are applied as they are (clipped) in both modes.
//!
//! [`CommandBuffer::torques`]: signbot_core::sim::CommandBuffer::torques
//!
//! # Errors and divergence
//! MuJoCo's log handler is replaced once per process (through mujoco-rs) so that MuJoCo writes
//! nothing to the console or to `MUJOCO_LOG.TXT`. A MuJoCo *error* cannot be turned into an
//! `Err`: MuJoCo cannot continue after one and mujoco-rs ends the process; the backend therefore
//! checks every input before MuJoCo sees it. MuJoCo's *warnings* while stepping (bad qacc,
//! contact buffer full, ...) and non-finite states are [`SimError::Diverged`]; the world then
//! refuses to step until reset.
//!
//! # Example
//! ```
//! use signbot_core::sim::{Command, PhysicsBackend, SimError, WorldSpec};
//! use signbot_backend_mujoco::{mjcf_from_spec, MujocoBackend};
//!
//! let urdf = r#"<robot name="pendulum"><link name="base"/>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>
//!   <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="1"/>
//!     <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
//! </robot>"#;
//! let mut spec = WorldSpec::from_urdf(urdf, false).unwrap();
//! spec.initial_q[0] = 0.5; // rad
//! assert!(mjcf_from_spec(&spec)?.contains(r#"<joint name="hinge" type="hinge""#));
//! match MujocoBackend.create_world(&spec) {
//!     Ok(mut world) => {
//!         world.command(Command::Torque(&[0.0]))?;
//!         for _ in 0..100 {
//!             world.step()?;
//!         }
//!         assert!(world.state().q[0] < 0.1, "the pendulum swings back");
//!     }
//!     // Built without the `mujoco` feature: the error says how to get MuJoCo.
//!     Err(e) => assert!(e.to_string().contains("pip install mujoco==3.17.0")),
//! }
//! # Ok::<(), SimError>(())
//! ```

#![warn(missing_docs)]

mod mjcf;
mod robot;
mod settings;

#[cfg(feature = "mujoco")]
mod world;
#[cfg(not(feature = "mujoco"))]
#[path = "stub.rs"]
mod world;

use signbot_core::sim::{DynamicsParams, PhysicsBackend, SimError, World, WorldSpec};

pub use settings::{Armature, Integrator, MeshPolicy, PdMode, Settings};
pub use world::MujocoWorld;

/// The backend's name.
pub const NAME: &str = "mujoco";

/// The MuJoCo version the backend is built for.
pub const MUJOCO_VERSION: &str = "3.17.0";

/// Whether this build links MuJoCo (the `mujoco` cargo feature).
pub const LINKED: bool = cfg!(feature = "mujoco");

/// How to get MuJoCo, for the error of a build without it.
pub const HOW_TO_GET_MUJOCO: &str = "install MuJoCo 3.17.0 with `pip install mujoco==3.17.0` (the \
wheel ships libmujoco.so.3.17.0 in its `mujoco` package directory), put a `libmujoco.so` symlink \
to it in a directory, export MUJOCO_DYNAMIC_LINK_DIR=<that directory> for the build and add it to \
LD_LIBRARY_PATH for the run, and build with `--features signbot-backend-mujoco/mujoco`; \
scripts/with-mujoco.sh does all of this for a cargo command (`scripts/with-mujoco.sh cargo run \
--release --example h1_sign -- --backend mujoco`), as scripts/test.sh does for the tests";

/// Whether MuJoCo can be used: `Ok` in a build with the `mujoco` feature whose loaded library is
/// MuJoCo 3.17.0; otherwise the error [`MujocoBackend::create_world`] would return, which says
/// how to get it.
pub fn availability() -> Result<(), SimError> {
    world::init()
}

/// The MuJoCo physics backend (name `mujoco`).
#[derive(Debug, Clone, Copy, Default)]
pub struct MujocoBackend;

impl PhysicsBackend for MujocoBackend {
    fn name(&self) -> &str {
        NAME
    }

    fn create_world(&self, spec: &WorldSpec) -> Result<Box<dyn World>, SimError> {
        // DoFs driven kinematically: the SDK builds the reduced model, this backend simulates it.
        if let Some(world) = signbot_core::sim::kinematic_joints::create_world(self, spec)? {
            return Ok(world);
        }
        MujocoWorld::new(spec).map(|w| Box::new(w) as Box<dyn World>)
    }
}

/// The MJCF (MuJoCo XML) of the world of `spec`: the robot generated from its URDF with the
/// settings of `spec.options`, the ground, the actuators, and a keyframe `initial` holding the
/// spec's initial state. It is exactly what [`MujocoWorld`] loads, and needs no MuJoCo to be
/// generated. Write it to a file to open the world in MuJoCo's tools (e.g. `simulate`).
///
/// # Errors
/// [`SimError::InvalidSpec`] for a spec the backend cannot build (bad URDF, sizes, gains, a
/// massless moving body, a mesh with `mesh_collisions = "error"`, ...).
pub fn mjcf_from_spec(spec: &WorldSpec) -> Result<String, SimError> {
    let settings = Settings::from_options(&spec.options)?;
    let (robot, env) = robot::Robot::from_spec(spec)?;
    let q = signbot_core::sim::normalized_configuration("initial q", &spec.initial_q, &robot.model)
        .map_err(|e| invalid_initial(&e))?;
    signbot_core::sim::check_input("initial v", &spec.initial_v, robot.model.nv())
        .map_err(|e| invalid_initial(&e))?;
    let params = DynamicsParams::nominal(robot.model.dof(), env.friction, env.gravity);
    let props = robot.mass_props(&robot.body_inertias(&params)?)?;
    Ok(mjcf::build(&robot, &settings, &env, &props, &q, &spec.initial_v)?.xml)
}

fn invalid_initial(e: &SimError) -> SimError {
    SimError::InvalidSpec {
        detail: format!("initial state: {e}"),
    }
}
