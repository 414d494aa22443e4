//! The generated MJCF (needs no MuJoCo: these run in every build).

mod common;

use common::*;
use signbot_backend_mujoco::{mjcf_from_spec, MujocoBackend};
use signbot_core::model::JointKind;
use signbot_core::sim::{Ground, PhysicsBackend, SimError, WorldSpec};

fn count(xml: &str, needle: &str) -> usize {
    xml.matches(needle).count()
}

#[test]
fn h1_mjcf_mirrors_the_model() {
    let e = repository_embodiment("h1", "h1.toml");
    let spec = WorldSpec::for_embodiment(&e);
    let xml = mjcf_from_spec(&spec).unwrap();
    let model = e.model();
    assert!(xml.starts_with("<mujoco model=\"h1\">"));
    assert_eq!(
        count(&xml, "<body "),
        model.bodies().len(),
        "one body per model body"
    );
    assert_eq!(
        count(&xml, "<freejoint "),
        1,
        "a free joint for the floating base"
    );
    assert_eq!(
        count(&xml, "<joint name="),
        model.dof(),
        "one joint per DoF (no mimic)"
    );
    assert_eq!(
        count(&xml, "<site "),
        model.links().len() - model.bodies().len(),
        "every merged link keeps its frame as a site"
    );
    assert_eq!(count(&xml, "<inertial "), model.bodies().len());
    assert_eq!(
        count(&xml, "<position "),
        model.dof(),
        "implicit PD servos by default"
    );
    let collisions: usize = model.links().iter().map(|l| l.collisions.len()).sum();
    assert_eq!(count(&xml, "<geom name=\"ground\""), 1);
    assert_eq!(
        count(&xml, "<geom name="),
        collisions + 1,
        "primitives + ground"
    );
    // Ranges of the limited joints, and the torque limits.
    let knee = &model.joints()[model.joint_id("left_knee_joint").unwrap()];
    assert_eq!(knee.kind, JointKind::Revolute);
    assert!(xml.contains(&format!(
        "<joint name=\"left_knee_joint\" type=\"hinge\" axis=\"0 1 0\" range=\"{} {}\"/>",
        knee.limits.lower, knee.limits.upper
    )));
    assert!(xml.contains(
        "<position name=\"left_knee_joint\" joint=\"left_knee_joint\" kp=\"300\" kv=\"6\" forcerange=\"-255 255\"/>"
    ));
    assert!(xml.contains("integrator=\"discrete\""));
    assert!(xml.contains("<key name=\"initial\" qpos=\"0 0 0.98 1 0 0 0 "));
    // The keyframe has MuJoCo's sizes: 7 + dof positions, 6 + dof velocities.
    let key = xml.lines().find(|l| l.contains("<key ")).unwrap();
    let attr = |name: &str| {
        let start = key.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
        key[start..].split('"').next().unwrap().split(' ').count()
    };
    assert_eq!(attr("qpos"), model.nq());
    assert_eq!(attr("qvel"), model.nv());
    assert_eq!(attr("ctrl"), model.dof());
}

#[test]
fn explicit_pd_uses_motors() {
    let e = repository_embodiment("h1", "h1.toml");
    let spec = WorldSpec::for_embodiment(&e).with_option("pd", serde_json::json!("explicit"));
    let xml = mjcf_from_spec(&spec).unwrap();
    assert_eq!(count(&xml, "<motor "), e.model().dof());
    assert!(xml.contains(
        "<motor name=\"left_knee_joint\" joint=\"left_knee_joint\" gear=\"1\" ctrlrange=\"-255 255\"/>"
    ));
    assert!(xml.contains("integrator=\"implicitfast\""));
}

#[test]
fn mimic_joints_are_equality_couplings() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../embodiments/linker_hand/linker_hand_l20_right.urdf"
    );
    let urdf = std::fs::read_to_string(path).unwrap();
    let spec = WorldSpec::from_urdf(&urdf, false).unwrap();
    let model = signbot_core::model::RobotModel::from_urdf_str(
        &urdf,
        signbot_core::model::BaseJoint::Fixed,
    )
    .unwrap();
    assert!(model.has_mimic());
    let xml = mjcf_from_spec(&spec).unwrap();
    let mimics = model.joints().iter().filter(|j| j.mimic.is_some()).count();
    assert_eq!(count(&xml, "<joint joint1="), mimics);
    assert_eq!(
        count(&xml, "<position "),
        model.dof(),
        "mimic joints have no actuator"
    );
}

#[test]
fn meshes_are_skipped_with_a_reason_or_refused() {
    let urdf = r#"<robot name="m"><link name="base"><inertial><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><mesh filename="package://m/base.stl"/></geometry></collision>
        <collision><geometry><sphere radius="0.1"/></geometry></collision></link></robot>"#;
    let spec = WorldSpec::from_urdf(urdf, true).unwrap();
    // Loaded by default (meshes.rs): this one's package is nowhere, an error naming it.
    let missing = mjcf_from_spec(&spec).unwrap_err().to_string();
    assert!(missing.contains("package 'm'"), "{missing}");
    let spec = spec.with_option("mesh_collisions", serde_json::json!("skip"));
    let xml = mjcf_from_spec(&spec).unwrap();
    assert!(
        xml.contains("<!-- link 'base': mesh 'package://m/base.stl' skipped"),
        "{xml}"
    );
    assert_eq!(count(&xml, "type=\"sphere\""), 1);
    let refuse = spec.with_option("mesh_collisions", serde_json::json!("error"));
    let err = mjcf_from_spec(&refuse).unwrap_err();
    assert!(err.to_string().contains("refuses meshes"), "{err}");
}

#[test]
fn bad_specs_are_refused_before_mujoco() {
    // A moving body without mass.
    let urdf = r#"<robot name="r"><link name="base"/>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint><link name="arm"/></robot>"#;
    let good = WorldSpec::from_urdf(&pendulum_urdf(1.0), false).unwrap();
    let mut massless = good.clone();
    massless.urdf = urdf.to_owned();
    // Loaded (a massless leaf is fine for kinematics), refused by the world's mass policy.
    let err = mjcf_from_spec(&massless).unwrap_err();
    assert!(matches!(err, SimError::NonPhysical { .. }), "{err}");
    assert!(err.to_string().contains("arm"), "{err}");
    // Wrong sizes and values.
    let mut bad = good.clone();
    bad.actuators.clear();
    assert!(matches!(
        mjcf_from_spec(&bad),
        Err(SimError::InvalidSpec { .. })
    ));
    let bad = good.clone().with_dt(0.0);
    assert!(mjcf_from_spec(&bad)
        .unwrap_err()
        .to_string()
        .contains("dt = 0"));
    let mut bad = good.clone();
    bad.initial_q = vec![f64::NAN];
    assert!(mjcf_from_spec(&bad)
        .unwrap_err()
        .to_string()
        .contains("NaN"));
    let mut bad = good.clone();
    bad.ground = Some(Ground {
        friction: -1.0,
        restitution: 0.0,
    });
    assert!(mjcf_from_spec(&bad)
        .unwrap_err()
        .to_string()
        .contains("friction"));
    let bad = good.with_option("iterations", serde_json::json!("many"));
    assert!(mjcf_from_spec(&bad)
        .unwrap_err()
        .to_string()
        .contains("iterations"));
}

#[test]
fn a_build_without_mujoco_says_how_to_get_it() {
    let spec = WorldSpec::from_urdf(&pendulum_urdf(1.0), false).unwrap();
    let result = MujocoBackend.create_world(&spec);
    if signbot_backend_mujoco::LINKED {
        result.unwrap();
    } else {
        {
            let e = result.unwrap_err();
            let text = e.to_string();
            assert!(text.contains("pip install mujoco==3.17.0"), "{text}");
            assert!(text.contains("scripts/test.sh"), "{text}");
            assert!(text.contains("MUJOCO_DYNAMIC_LINK_DIR"), "{text}");
        }
    }
    assert_eq!(MujocoBackend.name(), "mujoco");
}
