//! `signbot retarget` on several clips or a folder of clips: one reference per clip in the
//! `--out` directory, a failing clip named while the others are still written.

mod common;
use common::signbot;

use std::path::{Path, PathBuf};

const FIXTURES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sdk/motion-io/tests/fixtures/motion"
);

/// A scratch directory removed at the end of the test.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("signbot-{tag}-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    fn path(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }

    fn s(&self, rel: &str) -> String {
        self.path(rel).to_str().unwrap().to_owned()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

fn fixture(name: &str) -> PathBuf {
    Path::new(FIXTURES).join(name)
}

fn copy(from: &str, to: &Path) {
    std::fs::copy(fixture(from), to).unwrap();
}

fn copy_dir(from: &str, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(fixture(from)).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_folder_of_clips_becomes_a_folder_of_references_and_a_bad_clip_is_named() {
    let s = Scratch::new("retarget-batch");
    let clips = s.path("clips");
    std::fs::create_dir_all(&clips).unwrap();
    copy("amass_smplx.npz", &clips.join("walk.npz"));
    copy("amass_smplh.npz", &clips.join("wave.npz"));
    copy("amass_nan.npz", &clips.join("broken.npz"));
    copy_dir("soke", &clips.join("soke_clip"));
    std::fs::write(clips.join("notes.txt"), "not a clip").unwrap();
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        &s.s("clips"),
        "--out",
        &s.s("refs"),
        "--soke-fps",
        "24",
        "--no-hands",
        "--json",
    ]);
    // One clip failed: a non-zero exit naming it, the others written.
    assert!(!run.status.success());
    let err = stderr(&run);
    assert!(
        err.contains("1 of 4 clips failed") && err.contains("broken.npz"),
        "{err}"
    );
    let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(summary["clips"], 4);
    assert_eq!(summary["written"], 3);
    assert_eq!(summary["format"], "binary");
    assert_eq!(summary["embodiment"], "h1");
    let failed = summary["failed"].as_array().unwrap();
    assert_eq!(failed.len(), 1);
    assert!(failed[0].as_str().unwrap().ends_with("broken.npz"));
    let results = summary["results"].as_array().unwrap();
    assert_eq!(results.len(), 4);
    let broken = results
        .iter()
        .find(|r| r["motion"].as_str().unwrap().ends_with("broken.npz"))
        .unwrap();
    assert_eq!(broken["ok"], false);
    assert!(
        broken["error"].as_str().unwrap().contains("not finite"),
        "{broken}"
    );
    assert_eq!(
        names_in(&s.path("refs")),
        ["soke_clip.sbm", "walk.sbm", "wave.sbm"],
        "nothing half-written for the broken clip"
    );
    for name in ["walk", "wave", "soke_clip"] {
        let r = signbot::motion::io::read_reference(s.path(&format!("refs/{name}.sbm"))).unwrap();
        assert_eq!(r.embodiment, "h1");
        assert_eq!(r.dof(), 55);
        r.validate().unwrap();
        let entry = results
            .iter()
            .find(|e| e["out"].as_str().unwrap().ends_with(&format!("{name}.sbm")))
            .unwrap();
        assert_eq!(entry["ok"], true);
        assert_eq!(entry["frames"], r.frames());
    }
}

#[test]
fn several_motion_files_are_a_batch_in_the_chosen_format() {
    let s = Scratch::new("retarget-several");
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        fixture("amass_smplx.npz").to_str().unwrap(),
        "--motion",
        fixture("amass_split.npz").to_str().unwrap(),
        "--out",
        &s.s("out"),
        "--format",
        "json",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(
        names_in(&s.path("out")),
        ["amass_smplx.json", "amass_split.json"]
    );
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(
        text.contains("retargeted 2 of 2 clips") && text.contains("amass_split.json"),
        "{text}"
    );
    let r = signbot::motion::io::read_reference(s.path("out/amass_split.json")).unwrap();
    assert_eq!(r.embodiment, "h1");
    // JSON on disk (not the binary layout).
    let head = std::fs::read(s.path("out/amass_split.json")).unwrap();
    assert_eq!(head.first(), Some(&b'{'));
}

#[test]
fn a_soke_folder_stays_one_clip_and_one_file() {
    let s = Scratch::new("retarget-soke");
    let out = s.path("soke.sbm");
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        fixture("soke").to_str().unwrap(),
        "--soke-fps",
        "24",
        "--no-hands",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(summary["clip_frames"], 4);
    assert_eq!(summary["clip_fps"], 24.0);
    assert!(out.is_file());
    // Without its frame rate it is still refused with the advice.
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        fixture("soke").to_str().unwrap(),
        "--out",
        s.s("never.sbm").as_str(),
    ]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("--soke-fps"), "{}", stderr(&run));
    assert!(!s.path("never.sbm").exists());
}

#[test]
fn clashing_names_and_a_file_as_out_are_refused_before_writing() {
    let s = Scratch::new("retarget-clash");
    std::fs::create_dir_all(s.path("a")).unwrap();
    std::fs::create_dir_all(s.path("b")).unwrap();
    copy("amass_smplx.npz", &s.path("a/clip.npz"));
    copy("amass_smplx.npz", &s.path("b/clip.npz"));
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        &s.s("a"),
        "--motion",
        &s.s("b"),
        "--out",
        &s.s("out"),
    ]);
    assert!(!run.status.success());
    let err = stderr(&run);
    assert!(
        err.contains("clip.sbm") && err.contains("distinct names"),
        "{err}"
    );
    assert!(!s.path("out").exists());

    std::fs::write(s.path("file_out"), "x").unwrap();
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        &s.s("a"),
        "--out",
        &s.s("file_out"),
    ]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("is a file"), "{}", stderr(&run));

    std::fs::create_dir_all(s.path("empty")).unwrap();
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        &s.s("empty"),
        "--out",
        &s.s("out"),
    ]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("no motion clips"), "{}", stderr(&run));
}

#[test]
fn a_batch_in_text_mode_names_the_failure_on_stderr() {
    let s = Scratch::new("retarget-text");
    let run = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        fixture("amass_smplx.npz").to_str().unwrap(),
        "--motion",
        fixture("signavatars.pkl").to_str().unwrap(),
        "--out",
        &s.s("out"),
    ]);
    // The SignAvatars clip's hands are relative to the mean hand: refused without --no-hands.
    assert!(!run.status.success());
    let err = stderr(&run);
    assert!(
        err.contains("failed") && err.contains("signavatars.pkl") && err.contains("--no-hands"),
        "{err}"
    );
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(text.contains("retargeted 1 of 2 clips"), "{text}");
    assert!(
        !text.contains('\u{1b}'),
        "no progress bar escapes on stdout: {text:?}"
    );
    assert_eq!(names_in(&s.path("out")), ["amass_smplx.sbm"]);
}
