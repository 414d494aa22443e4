//! Real signers through every command that takes motion: a MediaPipe-holistic `.pose` recording
//! of spoken-to-signed's fingerspelling lexicon (the ASL letter H, committed with its licence in
//! sdk/motion-io/tests/fixtures/pose/real/) is retargeted, performed, translated, scored and
//! answered; a broken one is refused with nothing written.

mod common;
use common::signbot;

const LETTER_H: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sdk/motion-io/tests/fixtures/pose/real/ase_H.pose"
);

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-real-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn json(run: &std::process::Output) -> serde_json::Value {
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_slice(&run.stdout).expect("one JSON document")
}

#[test]
fn a_pose_recording_retargets_onto_the_linker_hand_with_its_hand_error() {
    let dir = temp("retarget");
    let out = dir.join("h.sbm");
    let report = json(&signbot(&[
        "retarget",
        "--embodiment",
        "linker_hand",
        "--motion",
        LETTER_H,
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    let reference = signbot::motion::io::read_reference(&out).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    reference.validate().unwrap();
    assert_eq!(report["motion_kind"], "keypoints");
    let mean = report["hand_error_mm"]["mean"].as_f64().unwrap();
    let max = report["hand_error_mm"]["max"].as_f64().unwrap();
    assert!(mean > 0.0 && mean <= max, "{report}");
    // A hand alone has no arm.
    assert!(report["arm_error_mm"].is_null(), "{report}");
}

#[test]
fn translate_reads_a_pose_recording_as_json() {
    // The letter H, read as fingerspelling (measured: read right, see cerebral's real_letters).
    let spelled = json(&signbot(&[
        "translate",
        "--motion",
        LETTER_H,
        "--fingerspelling",
        "--json",
    ]));
    assert_eq!(spelled["text"], "h", "{spelled}");
    assert_eq!(spelled["glosses"], serde_json::json!(["H"]), "{spelled}");
    let report = json(&signbot(&["translate", "--motion", LETTER_H, "--json"]));
    assert!(report["text"].is_string(), "{report}");
    assert!(report["glosses"].is_array(), "{report}");
    let c = report["confidence"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&c), "{report}");
}

#[test]
fn chat_takes_a_pose_recording_end_to_end() {
    let dir = temp("chat");
    let report = json(&signbot(&[
        "chat",
        "--embodiment",
        "linker_hand",
        "--motion",
        LETTER_H,
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]));
    let wrote = dir.join("reply_reference.json").exists() && dir.join("metrics.json").exists();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        report["user"].is_string() && report["reply"].is_string(),
        "{report}"
    );
    assert!(wrote, "the reply's reference and metrics");
}

#[test]
fn metrics_motion_compares_two_recordings() {
    let report = json(&signbot(&[
        "metrics", "motion", "--pred", LETTER_H, "--ref", LETTER_H, "--json",
    ]));
    assert_eq!(report["kind"], "keypoints");
    // A recording against itself: no error on the body or on the signing (right) hand.
    for part in ["body", "right_hand"] {
        let cost = report["parts"][part]["metrics"]["dtw_jpe"]["accumulated_cost"]
            .as_f64()
            .unwrap();
        assert!(cost.abs() < 1e-9, "{part}: {cost}");
    }
}

#[test]
fn a_truncated_pose_file_is_refused_and_nothing_is_written() {
    let dir = temp("truncated");
    let bytes = std::fs::read(LETTER_H).unwrap();
    let bad = dir.join("cut.pose");
    std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
    let out = dir.join("never.sbm");
    for command in [
        vec![
            "retarget",
            "--embodiment",
            "linker_hand",
            "--motion",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        vec!["translate", "--motion", bad.to_str().unwrap()],
    ] {
        let run = signbot(&command);
        let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
        assert_eq!(run.status.code(), Some(1), "{command:?}: {stderr}");
        assert!(
            stderr.contains("cut.pose") && stderr.contains("truncated"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("cut.pose")],
        "nothing else written"
    );
}

#[test]
fn an_all_masked_pose_file_is_refused_with_the_reason() {
    let dir = temp("masked");
    let mut pose = signbot::motion::io::PoseKeypoints::read(LETTER_H).unwrap();
    pose.confidence.iter_mut().for_each(|c| *c = 0.0);
    let bad = dir.join("masked.pose");
    pose.write(&bad).unwrap();
    let out = dir.join("never.sbm");
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    let written = out.exists();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("masked.pose") && stderr.contains("shoulders"),
        "{stderr}"
    );
    assert!(!written);
}

#[test]
fn run_on_a_pose_recording_draws_the_signer_beside_the_robot() {
    let out = temp("run-page");
    let run = signbot(&[
        "run",
        "--embodiment",
        "h1",
        "--motion",
        LETTER_H,
        "--duration",
        "0.5",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let data = common::page_data(&out.join("episode.html"));
    let human = &data["human"];
    // Nine body points and both hands' 21 landmarks, joined by 8 + 2 × 21 bones.
    assert_eq!(human["count"], 51);
    assert_eq!(human["bones"].as_array().unwrap().len(), 50);
    assert!(!human["points"].as_str().unwrap().is_empty());
    std::fs::remove_dir_all(&out).unwrap();
}
