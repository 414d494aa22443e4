//! A robot whose URDF loads (leniently) but has bodies no physics engine can simulate (issue 20):
//! `embodiment check` refuses it with every such link listed, and passes with the manifest's
//! `[simulation] mass_policy`, each change a warning.

mod common;
use common::signbot;

/// A fixture with massless links between joints, a round-off base inertia and an inertia
/// breaking the triangle inequality.
const LENIENT_LEG: &str = "sdk/core/tests/fixtures/lenient/lenient_leg.urdf";

/// Writes a manifest for the fixture (copied beside it) with this `[simulation]` table.
fn manifest(tag: &str, simulation: &str) -> std::path::PathBuf {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let dir = std::env::temp_dir().join(format!("signbot-mass-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(root.join(LENIENT_LEG), dir.join("leg.urdf")).unwrap();
    let text = format!(
        r#"[robot]
name = "lenient_leg"
urdf = "leg.urdf"
base = "floating"
spawn_height = 0.6

[control]
lower_body = "legged"
physics_hz = 200
control_hz = 50

[groups]
legs = ["*"]

[[pd]]
joints = ["*"]
kp = 50.0
kd = 2.0
torque_limit = 40.0

[frames]
contact_links = ["foot_link"]

{simulation}
"#
    );
    let path = dir.join("leg.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn check_lists_every_body_no_engine_can_simulate() {
    let path = manifest("refused", "");
    let out = signbot(&["embodiment", "check", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    for link in ["'hip_yaw_link'", "'hip_roll_link'", "'thigh_link'"] {
        assert!(stderr.contains(link), "{link} missing: {stderr}");
    }
    assert!(stderr.contains("bound_mass"), "{stderr}");
    assert!(stderr.contains("balance_inertia"), "{stderr}");
    // The loader's repairs are warnings, not the reason for the refusal.
    assert!(stderr.contains("warning: joint 'hip_roll'"), "{stderr}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn check_passes_with_a_mass_policy_and_reports_each_change() {
    let path = manifest(
        "fixed",
        "[simulation]\nmass_policy = { balance_inertia = true, bound_mass = 0.01, bound_inertia = 1e-6 }",
    );
    let out = signbot(&["embodiment", "check", path.to_str().unwrap(), "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: mass policy: link 'hip_yaw_link': mass 0 → 0.01 kg (bound_mass)"),
        "{stderr}"
    );
    assert!(
        stderr.contains("link 'thigh_link'") && stderr.contains("(balance_inertia)"),
        "{stderr}"
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let changes = json["mass_changes"].as_array().unwrap();
    // hip_yaw and hip_roll: mass and inertia; the thigh: balanced.
    assert!(changes.len() >= 5, "{changes:?}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn an_unknown_mass_policy_option_is_a_manifest_error() {
    let path = manifest("typo", "[simulation]\nmass_policy = { boundmass = 0.01 }");
    let out = signbot(&["embodiment", "check", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("boundmass"), "{stderr}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}
