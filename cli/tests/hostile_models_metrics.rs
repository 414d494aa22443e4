//! `signbot model`, `embodiment check`, `run` and `metrics` on hostile input: each ends at once
//! with a clear message and a non-zero exit, never an abort, a hang or memory running out.

mod common;

use std::fs;
use std::path::PathBuf;
use std::process::Output;

use common::signbot;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "signbot-hostile-models-metrics-{}-{name}",
        std::process::id()
    ));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn refused(out: &Output, wanted: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for w in wanted {
        assert!(stderr.contains(w), "no {w:?} in: {stderr}");
    }
}

#[test]
fn model_of_xml_nested_15000_deep_is_refused_not_aborted() {
    let dir = temp_dir("nested");
    let path = dir.join("nested.urdf");
    let xml = format!(
        "<robot name=\"n\"><link name=\"l0\"/>{}{}</robot>",
        "<a>".repeat(15_000),
        "</a>".repeat(15_000)
    );
    fs::write(&path, xml).unwrap();
    let out = signbot(&["model", &path.display().to_string()]);
    refused(
        &out,
        &["nest more than 512 levels", "nested.urdf, line 1, column"],
    );
    fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn embodiment_check_of_a_manifest_whose_urdf_is_dev_zero_is_refused_unread() {
    let dir = temp_dir("zero");
    let manifest = fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../embodiments/h1/h1.toml"),
    )
    .unwrap();
    let start = manifest
        .find("urdf = ")
        .expect("the manifest names its URDF");
    let end = start + manifest[start..].find('\n').unwrap();
    let text = format!(
        "{}urdf = \"/dev/zero\"{}",
        &manifest[..start],
        &manifest[end..]
    );
    let path = dir.join("zero.toml");
    fs::write(&path, text).unwrap();
    let out = signbot(&["embodiment", "check", &path.display().to_string()]);
    refused(&out, &["/dev/zero", "not a regular file"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn embodiment_check_refuses_an_absurd_rate() {
    let dir = temp_dir("rate");
    let h1 = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../embodiments/h1");
    let manifest = fs::read_to_string(h1.join("h1.toml")).unwrap();
    assert!(manifest.contains("physics_hz = 200\n") && manifest.contains("control_hz = 50\n"));
    let text = manifest
        .replacen("physics_hz = 200\n", "physics_hz = 1.8e19\n", 1)
        .replacen("control_hz = 50\n", "control_hz = 4.5e18\n", 1);
    fs::copy(h1.join("h1.urdf"), dir.join("h1.urdf")).unwrap();
    let path = dir.join("fast.toml");
    fs::write(&path, text).unwrap();
    let out = signbot(&["embodiment", "check", &path.display().to_string()]);
    refused(&out, &["physics_hz", "accepted are 1 to 100000 Hz"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn metrics_text_of_dev_zero_is_refused_unread() {
    let dir = temp_dir("text");
    let reference = dir.join("ref.txt");
    fs::write(&reference, "hello\n").unwrap();
    let out = signbot(&[
        "metrics",
        "text",
        "--hyp",
        "/dev/zero",
        "--ref",
        &reference.display().to_string(),
    ]);
    refused(&out, &["--hyp /dev/zero", "not a regular file"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn metrics_motion_refuses_an_absurd_soke_fps() {
    let dir = temp_dir("soke-fps");
    let out = signbot(&[
        "metrics",
        "motion",
        "--pred",
        &dir.display().to_string(),
        "--ref",
        &dir.display().to_string(),
        "--soke-fps",
        "1e12",
    ]);
    refused(&out, &["--soke-fps", "accepted are 0.1 to 10000 Hz"]);
    fs::remove_dir_all(&dir).unwrap();
}
