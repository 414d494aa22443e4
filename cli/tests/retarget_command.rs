//! `signbot retarget`: an SMPL-X clip becomes a robot reference file.

mod common;
use common::signbot;

#[test]
fn an_amass_clip_becomes_an_h1_reference() {
    let dir = std::env::temp_dir().join(format!("signbot-retarget-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("h1.sbm");
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        "sdk/motion-io/tests/fixtures/motion/amass_smplx.npz",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let reference = signbot::motion::io::read_reference(&out).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(reference.embodiment, "h1");
    assert_eq!(reference.dof(), 55);
    assert_eq!(reference.fps, 50.0);
    assert_eq!(reference.keypoint_names.len(), 14);
    reference.validate().unwrap();
}

#[test]
fn mean_relative_hands_without_a_mean_are_refused_with_advice() {
    // A writable --out (the output is checked before the clip is read), never written.
    let out = std::env::temp_dir().join(format!(
        "signbot-retarget-mean-hand-{}.json",
        std::process::id()
    ));
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        "sdk/motion-io/tests/fixtures/motion/signavatars.pkl",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("mean hand") && err.contains("--no-hands"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_nan_clip_is_refused_and_nothing_is_written() {
    let dir = std::env::temp_dir().join(format!("signbot-retarget-nan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("never.sbm");
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        "sdk/motion-io/tests/fixtures/motion/amass_nan.npz",
        "--out",
        out.to_str().unwrap(),
    ]);
    let written = out.exists();
    std::fs::remove_dir_all(&dir).ok();
    assert!(!run.status.success());
    assert!(!written);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("not finite"), "{err}");
}
