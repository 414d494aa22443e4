//! Hostile and careless robot descriptions: deep XML, deep kinematic chains, devices in place of
//! files, absurd rates, huge models. Each is refused with a clear error (or handled in bounded
//! memory), never a stack overflow, a hang or an allocation that runs out of memory.

use std::path::PathBuf;

use signbot_core::dynamics::crba;
use signbot_core::embodiment::{EmbodimentSpec, ManifestError, EXAMPLE_MANIFEST};
use signbot_core::limits::MAX_NESTING_DEPTH;
use signbot_core::model::{BaseJoint, ModelError, RobotModel};
use signbot_core::sim::WorldSpec;

const LINK: &str = r#"<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
const JOINT: &str = r#"<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;

/// A robot of `links` links, link `i`'s parent given by `parent(i)`.
fn tree(links: usize, parent: impl Fn(usize) -> usize) -> String {
    let mut xml = String::from(r#"<robot name="tree">"#);
    for i in 0..links {
        xml.push_str(&LINK.replace("{i}", &i.to_string()));
    }
    for i in 1..links {
        xml.push_str(
            &JOINT
                .replace("{i}", &i.to_string())
                .replace("{p}", &parent(i).to_string()),
        );
    }
    xml.push_str("</robot>");
    xml
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-hostile-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn xml_nested_past_the_depth_limit_is_refused_with_its_position() {
    // 15,000 nested elements inside <robot>: urdf-rs recursed once per level and overflowed the
    // stack (the process aborted). Parsed on a thread with the default 2 MiB test stack.
    let xml = format!(
        "<robot name=\"deep\">\n<link name=\"l0\"/>\n{}{}</robot>",
        "<a>".repeat(15_000),
        "</a>".repeat(15_000)
    );
    let err = std::thread::spawn(move || RobotModel::from_urdf_str(&xml, BaseJoint::Fixed))
        .join()
        .expect("no stack overflow")
        .unwrap_err();
    // <robot> is level 1; the element past the limit starts on line 3.
    let column = 1 + 3 * (MAX_NESTING_DEPTH - 1);
    assert!(
        matches!(&err, ModelError::TooDeep { location, limit }
            if *limit == MAX_NESTING_DEPTH && *location == format!("line 3, column {column}")),
        "{err:?}"
    );
    assert!(err.to_string().contains("512 levels"), "{err}");
}

#[test]
fn a_kinematic_chain_past_the_depth_limit_is_refused() {
    let links = MAX_NESTING_DEPTH + 10;
    let xml = tree(links, |i| i - 1);
    let err = RobotModel::from_urdf_str(&xml, BaseJoint::Fixed).unwrap_err();
    let first_past = format!("l{}", MAX_NESTING_DEPTH + 1);
    assert!(
        matches!(&err, ModelError::ChainTooDeep { link, depth, limit }
            if *link == first_past && *depth == MAX_NESTING_DEPTH + 1 && *limit == MAX_NESTING_DEPTH),
        "{err:?}"
    );
    // A chain at the limit loads.
    let model =
        RobotModel::from_urdf_str(&tree(MAX_NESTING_DEPTH + 1, |i| i - 1), BaseJoint::Fixed)
            .unwrap();
    assert_eq!(model.dof(), MAX_NESTING_DEPTH);
}

#[cfg(unix)]
#[test]
fn dev_zero_as_a_urdf_file_is_refused_unread() {
    let err = RobotModel::from_urdf_file("/dev/zero", BaseJoint::Fixed).unwrap_err();
    assert!(matches!(err, ModelError::Refused { .. }), "{err:?}");
    let message = err.to_string();
    assert!(
        message.contains("/dev/zero") && message.contains("not a regular file"),
        "{message}"
    );
}

#[cfg(unix)]
#[test]
fn a_manifest_naming_dev_zero_as_its_urdf_is_refused_unread() {
    let dir = temp_dir("zero-manifest");
    let manifest = dir.join("robot.toml");
    let text = EXAMPLE_MANIFEST.replacen(
        "urdf = \"../../tests/fixtures/urdf/humanoid55_floating.urdf\"",
        "urdf = \"/dev/zero\"",
        1,
    );
    assert!(text.contains("/dev/zero"));
    std::fs::write(&manifest, text).unwrap();
    let err = EmbodimentSpec::from_manifest_file(&manifest).unwrap_err();
    assert!(matches!(err, ManifestError::Refused { .. }), "{err:?}");
    assert!(err.to_string().contains("/dev/zero"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_malformed_urdf_file_error_names_the_file_and_where() {
    let dir = temp_dir("malformed");
    let path = dir.join("arm.urdf");
    std::fs::write(
        &path,
        "<robot name=\"r\">\n  <link name=\"base\"/>\n  <link name=\"arm\">\n</robot>\n",
    )
    .unwrap();
    let err = RobotModel::from_urdf_file(&path, BaseJoint::Fixed).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains(&path.display().to_string())
            && message
                .contains("</robot> at line 4, column 1 closes <link> opened at line 3, column 3"),
        "{message}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn model_data_allocates_the_mass_matrix_only_when_crba_needs_it() {
    // 2,000 links in 20 chains of 100: nv² f64 would be 32 MB up front (10,000 links: 800 MB).
    let xml = tree(2_001, |i| if (i - 1) % 100 == 0 { 0 } else { i - 1 });
    let model = RobotModel::from_urdf_str(&xml, BaseJoint::Fixed).unwrap();
    let mut data = model.data();
    assert_eq!(data.mass_matrix().shape(), (0, 0));
    let q = model.neutral_configuration();
    let m = crba(&model, &mut data, q.as_slice()).unwrap();
    assert_eq!(m.shape(), (model.nv(), model.nv()));
    assert!(m[(0, 0)] > 0.0);
}

fn manifest_problems(manifest: &str) -> String {
    let urdf = include_str!("fixtures/urdf/humanoid55_floating.urdf");
    let err = EmbodimentSpec::from_sources(manifest, "robots/example.toml", urdf).unwrap_err();
    assert!(matches!(err, ManifestError::Invalid { .. }), "{err:?}");
    err.to_string()
}

#[test]
fn a_manifest_with_an_absurd_physics_rate_is_invalid() {
    // 1.8e19 Hz is a whole multiple of 4.5e18 Hz, so only the range check can refuse it.
    let text = EXAMPLE_MANIFEST
        .replacen("physics_hz = 200", "physics_hz = 1.8e19", 1)
        .replacen("control_hz = 50", "control_hz = 4.5e18", 1);
    let message = manifest_problems(&text);
    assert!(
        message.contains("physics_hz")
            && message.contains("control_hz")
            && message.contains("accepted are 1 to 100000 Hz"),
        "{message}"
    );
    let message =
        manifest_problems(&EXAMPLE_MANIFEST.replacen("control_hz = 50", "control_hz = 0.01", 1));
    assert!(message.contains("control_hz"), "{message}");
}

#[test]
fn a_world_spec_with_a_picosecond_step_is_refused() {
    let urdf = tree(2, |_| 0);
    let spec = WorldSpec::from_urdf(&urdf, false).unwrap();
    assert!(spec.check_environment().is_ok());
    let err = spec.with_dt(1e-12).check_environment().unwrap_err();
    assert!(
        err.to_string().contains("accepted are 1 to 100000 Hz"),
        "{err}"
    );
}
