//! Collision meshes (issue 20): a body whose only collision shape is a mesh (a real robot
//! description's STL cube, example-robot-data's `box.stl`) rests on the ground through it, and
//! falls through it when meshes are skipped; a missing mesh file is an error naming it.

mod common;

use serde_json::json;
use signbot_backend_mujoco::MujocoBackend;
use signbot_core::sim::{PhysicsBackend, SimError};
use signbot_testing::meshes::{height_after, mesh_body, REAL_CUBE_STL as CUBE};

#[test]
fn a_body_rests_on_its_collision_mesh() {
    require_mujoco!("a_body_rests_on_its_collision_mesh");
    let z = height_after(&MujocoBackend, &mesh_body(CUBE), 1.5);
    // The cube's half height above the ground, within the contact's give.
    assert!((z - 0.1).abs() < 0.01, "resting at z = {z}");
}

#[test]
fn skipped_meshes_let_the_body_fall_through() {
    require_mujoco!("skipped_meshes_let_the_body_fall_through");
    let spec = mesh_body(CUBE).with_option("mesh_collisions", json!("skip"));
    assert!(height_after(&MujocoBackend, &spec, 1.0) < 0.0);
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
