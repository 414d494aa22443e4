//! The collision-mesh scenario both physics backends are tested on (issue 20): a body whose only
//! collision shape is a real robot description's STL cube (example-robot-data's `box.stl`,
//! committed with its licence in `sdk/mesh-io/tests/fixtures/example-robot-data/`).

use signbot_core::sim::{Ground, PhysicsBackend, WorldSpec};

/// The real ASCII STL unit cube.
pub const REAL_CUBE_STL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../mesh-io/tests/fixtures/example-robot-data/simple_humanoid_box.stl"
);

/// A floating 1 kg body colliding through `mesh` (a filename as a URDF writes it) scaled to a
/// 0.2 m cube, 0.3 m above the ground.
pub fn mesh_body(mesh: &str) -> WorldSpec {
    let urdf = format!(
        r#"<robot name="cube"><link name="cube"><inertial><mass value="1"/>
        <inertia ixx="0.0067" iyy="0.0067" izz="0.0067" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><mesh filename="{mesh}" scale="0.2 0.2 0.2"/></geometry></collision>
        </link></robot>"#
    );
    let mut spec = WorldSpec::from_urdf(&urdf, true).expect("the scenario's URDF loads");
    spec.ground = Some(Ground::default());
    spec.initial_q[2] = 0.3;
    spec
}

/// The body's height after `seconds` in `backend`.
pub fn height_after(backend: &dyn PhysicsBackend, spec: &WorldSpec, seconds: f64) -> f64 {
    let mut world = backend.create_world(spec).expect("the world builds");
    for _ in 0..(seconds / spec.dt).round() as usize {
        world.step().expect("the world steps");
    }
    world.state().base_position[2]
}
