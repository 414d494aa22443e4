//! `--smplx-model`: an SMPL-X model file gives mean-relative clips (SignAvatars) their hands in
//! `retarget`, `run` and `metrics motion`. The model is made up by
//! scripts/fixtures/make_smplx_model.py in the real files' layout (never a real model).

mod common;
use common::signbot;

const SIGNAVATARS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sdk/motion-io/tests/fixtures/motion/signavatars.pkl"
);

/// A made-up model in a fresh folder.
fn model(dir: &std::path::Path) -> std::path::PathBuf {
    let python = std::env::var_os("SIGNBOT_PYTHON").expect(
        "SIGNBOT_PYTHON is not set: run scripts/test.sh, which installs numpy into target/pyenv",
    );
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scripts/fixtures/make_smplx_model.py"
    );
    let status = std::process::Command::new(python)
        .args([script, "--out", dir.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "make_smplx_model.py failed");
    dir.join("SMPLX_FAKE.npz")
}

#[test]
fn a_model_file_gives_a_signavatars_clip_its_hands() {
    let dir = std::env::temp_dir().join(format!("signbot-smplx-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = model(&dir);
    let out = dir.join("h1.sbm");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "retarget",
            "--embodiment",
            "h1",
            "--motion",
            SIGNAVATARS,
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        signbot(&a)
    };
    // Without the model: refused, with the advice.
    let refused = args(&[]);
    let err = String::from_utf8_lossy(&refused.stderr).into_owned();
    assert_eq!(refused.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--smplx-model") && err.contains("--no-hands"),
        "{err}"
    );
    assert!(!out.exists());
    // With it: the hands are retargeted, and differ from the body-only reference.
    let with = args(&["--smplx-model", model.to_str().unwrap(), "--json"]);
    assert!(
        with.status.success(),
        "{}",
        String::from_utf8_lossy(&with.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&with.stdout).unwrap();
    assert_eq!(report["hands"], true);
    let hands = signbot::motion::io::read_reference(&out).unwrap();
    let body_only = args(&["--no-hands"]);
    assert!(body_only.status.success());
    let plain = signbot::motion::io::read_reference(&out).unwrap();
    let finger = hands
        .dof_names
        .iter()
        .position(|n| n.starts_with("index_joint"))
        .expect("H1's right index finger");
    let dof = hands.dof();
    let moved = (0..hands.frames())
        .any(|f| (hands.q[f * dof + finger] - plain.q[f * dof + finger]).abs() > 1e-6);
    // metrics motion takes the model too (and refuses it together with --hands-mean).
    let metrics = signbot(&[
        "metrics",
        "motion",
        "--pred",
        SIGNAVATARS,
        "--ref",
        SIGNAVATARS,
        "--smplx-model",
        model.to_str().unwrap(),
        "--json",
    ]);
    let both = signbot(&[
        "metrics",
        "motion",
        "--pred",
        SIGNAVATARS,
        "--ref",
        SIGNAVATARS,
        "--smplx-model",
        model.to_str().unwrap(),
        "--hands-mean",
        "x.json",
    ]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(moved, "the mean hand moves the fingers");
    assert!(
        metrics.status.success(),
        "{}",
        String::from_utf8_lossy(&metrics.stderr)
    );
    let m: serde_json::Value = serde_json::from_slice(&metrics.stdout).unwrap();
    assert!(m["parts"]["left_hand"].is_object(), "{m}");
    assert_eq!(both.status.code(), Some(2), "clap refuses the pair");
}

#[test]
fn a_missing_model_file_is_a_clear_error() {
    // A writable --out (the output is checked before the model is read), never written.
    let out =
        std::env::temp_dir().join(format!("signbot-missing-model-{}.sbm", std::process::id()));
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        SIGNAVATARS,
        "--out",
        out.to_str().unwrap(),
        "--smplx-model",
        "/nonexistent/SMPLX_NEUTRAL.npz",
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--smplx-model") && err.contains("SMPLX_NEUTRAL.npz"),
        "{err}"
    );
    assert!(!out.exists());
}
