//! Collision meshes (issue 20): a body whose only collision shape is a mesh (a real robot
//! description's STL cube, example-robot-data's `box.stl`) rests on the ground through it, and
//! falls through it when meshes are skipped; a missing mesh file is an error naming it.

mod common;

use serde_json::json;
use signbot_backend_mujoco::MujocoBackend;
use signbot_core::sim::{Ground, PhysicsBackend, SimError, WorldSpec};

/// A 1 kg body colliding through `mesh` (a path) scaled to a 0.2 m cube.
fn mesh_body(mesh: &str) -> WorldSpec {
    let urdf = format!(
        r#"<robot name="cube"><link name="cube"><inertial><mass value="1"/>
        <inertia ixx="0.0067" iyy="0.0067" izz="0.0067" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><mesh filename="{mesh}" scale="0.2 0.2 0.2"/></geometry></collision>
        </link></robot>"#
    );
    let mut spec = WorldSpec::from_urdf(&urdf, true).unwrap();
    spec.ground = Some(Ground::default());
    spec.initial_q[2] = 0.3;
    spec
}

const CUBE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../sdk/mesh-io/tests/fixtures/example-robot-data/simple_humanoid_box.stl"
);

fn height_after(spec: &WorldSpec, seconds: f64) -> f64 {
    let mut world = MujocoBackend.create_world(spec).unwrap();
    for _ in 0..(seconds / spec.dt).round() as usize {
        world.step().unwrap();
    }
    world.state().base_position[2]
}

#[test]
fn a_body_rests_on_its_collision_mesh() {
    require_mujoco!("a_body_rests_on_its_collision_mesh");
    let z = height_after(&mesh_body(CUBE), 1.5);
    // The cube's half height above the ground, within the contact's give.
    assert!((z - 0.1).abs() < 0.01, "resting at z = {z}");
}

#[test]
fn skipped_meshes_let_the_body_fall_through() {
    require_mujoco!("skipped_meshes_let_the_body_fall_through");
    let spec = mesh_body(CUBE).with_option("mesh_collisions", json!("skip"));
    assert!(height_after(&spec, 1.0) < 0.0);
}

#[test]
fn a_missing_mesh_is_an_error_naming_the_file() {
    require_mujoco!("a_missing_mesh_is_an_error_naming_the_file");
    let spec = mesh_body("package://nowhere/meshes/foot.stl");
    match MujocoBackend.create_world(&spec) {
        Err(SimError::InvalidSpec { detail }) => {
            assert!(detail.contains("package 'nowhere'"), "{detail}");
            assert!(detail.contains("mesh_collisions"), "{detail}");
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("created a world without its mesh"),
    }
}
