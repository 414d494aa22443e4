//! The `signbot model` command, run as a user runs it.

mod common;
use common::signbot;

#[test]
fn model_reports_the_humanoid_as_json() {
    let out = signbot(&[
        "model",
        "sdk/core/tests/fixtures/urdf/humanoid55_floating.urdf",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["dof"], 55);
    assert_eq!(report["nq"], 62);
    assert_eq!(report["quaternion_order"], "xyzw");
    assert_eq!(report["dofs"].as_array().unwrap().len(), 55);
    let mass = report["total_mass"].as_f64().unwrap();
    assert!((50.0..60.0).contains(&mass), "mass {mass}");
}

#[test]
fn model_of_a_missing_file_fails_with_a_message() {
    let out = signbot(&["model", "no/such/robot.urdf"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no/such/robot.urdf"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn model_of_a_malformed_urdf_fails_with_a_message() {
    let dir = std::env::temp_dir().join(format!("signbot-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.urdf");
    std::fs::write(
        &path,
        r#"<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/><child link="ghost"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"#,
    )
    .unwrap();
    let out = signbot(&["model", path.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("ghost"), "{err}");
}
