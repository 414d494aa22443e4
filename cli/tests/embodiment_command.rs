//! `signbot embodiment …`, run as a user runs it.

mod common;
use common::signbot;

use std::path::{Path, PathBuf};
use std::process::Output;

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("signbot-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

#[test]
fn new_writes_a_manifest_with_guessed_gains_that_check_accepts() {
    let dir = TempDir::new("new");
    let urdf = repo("sdk/core/tests/fixtures/urdf/humanoid55_floating.urdf");
    let out = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        dir.0.to_str().unwrap(),
        "--name",
        "probe",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let manifest = dir.0.join("probe.toml");

    // As written, with the gains guessed from the model, it passes and reports the robot.
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(text.contains("# guessed: I = "), "{text}");
    assert!(!text.contains("kp = 0.0"), "{text}");
    let out = signbot(&["embodiment", "check", manifest.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["dof"], 55);
    assert_eq!(report["groups"]["legs"], 10);
    assert_eq!(report["groups"]["right_hand"], 15);

    // A second `new` does not overwrite the user's work.
    let out = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        dir.0.to_str().unwrap(),
        "--name",
        "probe",
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("--force"));
}

#[test]
fn joints_with_uninformative_names_are_left_for_the_user() {
    let dir = TempDir::new("unnamed");
    let urdf = repo("sdk/core/tests/fixtures/urdf/random_05_fixed.urdf");
    let out = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        dir.0.to_str().unwrap(),
        "--fixed-base",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let manifest = std::fs::read_dir(&dir.0)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let out = signbot(&["embodiment", "check", manifest.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("is in no group"), "{}", stderr(&out));
}

#[test]
fn check_of_an_unknown_name_lists_the_built_ins() {
    let out = signbot(&["embodiment", "check", "no_such_robot"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("neither a known embodiment"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn check_of_a_broken_manifest_names_file_and_line() {
    let dir = TempDir::new("broken");
    let manifest = dir.0.join("broken.toml");
    std::fs::write(&manifest, "[robot]\nname = \"x\"\nurdf = 3\n").unwrap();
    let out = signbot(&["embodiment", "check", manifest.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("broken.toml") && err.contains("line"), "{err}");
}

#[test]
fn built_in_embodiments_check_with_their_figures() {
    for (name, dof, lower) in [
        ("h1", 55, "legged"),
        ("w1", 52, "wheeled"),
        ("linker_hand", 15, "fixed_base"),
        ("linker_hand_left", 15, "fixed_base"),
        ("linker_hand_l20", 16, "fixed_base"),
    ] {
        let out = signbot(&["embodiment", "check", name, "--json"]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(report["dof"], dof, "{name}");
        assert_eq!(report["lower_body"], lower, "{name}");
    }
    let out = signbot(&["embodiment", "check", "h1", "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mass = report["total_mass_kg"].as_f64().unwrap();
    assert!((mass - 52.359).abs() < 0.01, "H1 mass {mass}");
    assert_eq!(report["keypoints"].as_array().unwrap().len(), 14);
}

#[test]
fn list_shows_the_built_ins() {
    let out = signbot(&["embodiment", "list"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for name in ["h1", "w1", "linker_hand"] {
        assert!(text.lines().any(|l| l.starts_with(name)), "{text}");
    }
}
