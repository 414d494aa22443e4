//! Hostile and careless output paths and inputs (issue 21): a `--out` that is a device, a FIFO,
//! a symlink, a missing folder or one of the inputs is refused before the work starts, with a
//! message saying what is wrong, and nothing but the named output is ever touched; silent
//! substitutions are errors.

mod common;
use common::signbot;

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::Output;

use signbot::motion::io::{write_clip, NativeFormat};
use signbot::motion::{SmplxClip, POSE_VALUES};

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A scratch folder, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("signbot-hostile-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    fn s(&self, name: &str) -> String {
        self.path(name).to_str().unwrap().to_owned()
    }

    fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn mkfifo(path: &Path) {
    assert!(std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap()
        .success());
}

fn is_fifo(path: &Path) -> bool {
    std::fs::symlink_metadata(path)
        .unwrap()
        .file_type()
        .is_fifo()
}

fn dev_null_is_a_char_device() -> bool {
    std::fs::symlink_metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device()
}

/// A short SMPL-X clip (arms lowered from the T-pose, flat hands).
fn clip_file(dir: &Scratch, name: &str, seconds: f64) -> PathBuf {
    let fps = 30.0;
    let frames = (seconds * fps) as usize + 1;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for f in 0..frames {
        let p = &mut poses[f * POSE_VALUES..(f + 1) * POSE_VALUES];
        p[16 * 3 + 2] = -1.1;
        p[17 * 3 + 2] = 1.1;
    }
    let clip = SmplxClip {
        fps,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![0.0; 10],
        flat_hand_mean: true,
        text: None,
    };
    let path = dir.path(name);
    write_clip(&path, &clip, NativeFormat::Json).unwrap();
    path
}

// ---- run, chat, train, eval: the output folder is checked before the episode ----

#[test]
fn run_with_a_fifo_where_metrics_go_fails_before_the_episode_and_keeps_the_fifo() {
    let s = Scratch::new("run-fifo");
    let clip = clip_file(&s, "clip.json", 2.0);
    std::fs::create_dir_all(s.path("out")).unwrap();
    mkfifo(&s.path("out/metrics.json"));
    let out = signbot(&[
        "run",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--lower",
        "pd-stand",
        "--out",
        &s.s("out"),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("metrics.json") && err.contains("FIFO"),
        "{err}"
    );
    // No episode ran: nothing of it printed, nothing written, the FIFO still a FIFO.
    assert!(stdout(&out).is_empty(), "{}", stdout(&out));
    assert!(is_fifo(&s.path("out/metrics.json")));
    assert!(!s.path("out/trajectory.json").exists());
}

#[test]
fn run_into_dev_null_says_it_is_a_device_and_leaves_it_one() {
    let s = Scratch::new("run-null");
    let clip = clip_file(&s, "clip.json", 2.0);
    let out = signbot(&[
        "run",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--lower",
        "pd-stand",
        "--out",
        "/dev/null",
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    // Before: "cannot create /dev/null: File exists", after the whole episode.
    assert!(
        err.contains("/dev/null is a character device, not a folder"),
        "{err}"
    );
    assert!(stdout(&out).is_empty());
    assert!(dev_null_is_a_char_device());
}

#[test]
fn chat_into_dev_null_fails_before_any_stage() {
    let out = signbot(&["chat", "--text", "hello", "--out", "/dev/null"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("character device"),
        "{}",
        stderr(&out)
    );
    // Not one stage ran (the old code translated, replied, generated and retargeted first).
    assert!(!stdout(&out).contains("[retarget]"), "{}", stdout(&out));
    assert!(dev_null_is_a_char_device());
}

#[test]
#[cfg(feature = "train")]
fn train_with_a_fifo_for_lower_body_json_fails_before_training() {
    let s = Scratch::new("train-fifo");
    mkfifo(&s.path("lower_body.json"));
    let out = signbot(&[
        "train",
        "--embodiment",
        "h1",
        "--backend",
        "rapier",
        "--out",
        &s.s(""),
        "--iterations",
        "1000",
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("FIFO"), "{}", stderr(&out));
    assert!(is_fifo(&s.path("lower_body.json")));
    assert_eq!(s.names(), ["lower_body.json"]);
}

#[test]
fn eval_with_an_output_folder_under_a_file_fails_before_the_episodes() {
    let s = Scratch::new("eval-under-file");
    std::fs::write(s.path("plain"), b"x").unwrap();
    let out = signbot(&["eval", "--embodiment", "h1", "--out", &s.s("plain/sub")]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("is a regular file, not a folder"), "{err}");
    assert!(stdout(&out).is_empty());
    assert_eq!(std::fs::read(s.path("plain")).unwrap(), b"x");
}

#[test]
fn eval_sentences_out_of_range_is_an_error_not_a_clamp() {
    for n in ["0", "100"] {
        let out = signbot(&["eval", "--embodiment", "h1", "--sentences", n]);
        assert!(!out.status.success(), "--sentences {n} ran");
        let err = stderr(&out);
        assert!(
            err.contains("--sentences") && err.contains("1..=6"),
            "{err}"
        );
    }
}

// ---- retarget: one output file ----

#[test]
fn retarget_out_in_a_missing_folder_fails_before_retargeting() {
    let s = Scratch::new("retarget-missing");
    let clip = clip_file(&s, "clip.json", 1.0);
    let out = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--out",
        &s.s("no/such/ref.sbm"),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("no/such") && err.contains("does not exist"),
        "{err}"
    );
    assert_eq!(s.names(), ["clip.json"]);
}

#[test]
fn retarget_out_equal_to_the_input_is_refused_and_the_input_kept() {
    let s = Scratch::new("retarget-self");
    let clip = clip_file(&s, "clip.json", 1.0);
    let before = std::fs::read(&clip).unwrap();
    let out = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--out",
        clip.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("is the input"), "{err}");
    assert_eq!(std::fs::read(&clip).unwrap(), before);
}

#[test]
fn retarget_out_with_a_trailing_slash_says_it_names_a_folder() {
    let s = Scratch::new("retarget-slash");
    let clip = clip_file(&s, "clip.json", 1.0);
    let out = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--out",
        &format!("{}/", s.s("refs")),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    // Before: "cannot write …/refs/: Not a directory (os error 20)".
    assert!(err.contains("names a folder"), "{err}");
    assert_eq!(s.names(), ["clip.json"]);
}

#[test]
fn retarget_into_a_symlink_replaces_its_target_and_keeps_the_link() {
    let s = Scratch::new("retarget-link");
    let clip = clip_file(&s, "clip.json", 1.0);
    std::fs::write(s.path("real.json"), b"old").unwrap();
    std::os::unix::fs::symlink("real.json", s.path("link.json")).unwrap();
    let out = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--out",
        &s.s("link.json"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let link = std::fs::symlink_metadata(s.path("link.json")).unwrap();
    assert!(link.file_type().is_symlink(), "the link was replaced");
    let written = std::fs::read_to_string(s.path("real.json")).unwrap();
    assert!(written.contains("\"q\""), "{written}");
    // A dangling link is refused and nothing is created where it points.
    std::os::unix::fs::symlink("nowhere.json", s.path("dangling.json")).unwrap();
    let out = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--out",
        &s.s("dangling.json"),
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("symbolic link"), "{}", stderr(&out));
    assert!(!s.path("nowhere.json").exists());
}

#[test]
fn retarget_json_report_is_structured_json_not_debug_text() {
    let s = Scratch::new("retarget-report");
    let clip = clip_file(&s, "clip.json", 1.0);
    let out = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--out",
        &s.s("ref.sbm"),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["motion_kind"], "smplx");
    let report = &summary["report"];
    assert!(report.is_object(), "{report}");
    assert!(report["frames"].as_u64().unwrap() > 0, "{report}");
    for key in ["clamps", "residuals", "ik"] {
        assert!(report[key].is_array(), "{key}: {report}");
    }
    if let Some(arm) = report["ik"].as_array().unwrap().first() {
        assert!(arm["side"] == "left" || arm["side"] == "right", "{report}");
        assert!(arm["mean_after"].is_number(), "{report}");
    }
}

// ---- conformance: --json / --markdown files ----

#[test]
fn conformance_markdown_in_a_missing_folder_fails_before_the_suite() {
    let s = Scratch::new("conformance-missing");
    let out = signbot(&[
        "conformance",
        "--backend",
        "reference",
        "--markdown",
        &s.s("no/such/table.md"),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("--markdown") && err.contains("does not exist"),
        "{err}"
    );
    // The suite did not run: no report printed.
    assert!(
        !stdout(&out).contains("backend reference"),
        "{}",
        stdout(&out)
    );
}

#[test]
fn conformance_json_and_markdown_to_one_file_is_refused() {
    let s = Scratch::new("conformance-same");
    let path = s.s("report");
    let out = signbot(&[
        "conformance",
        "--backend",
        "reference",
        "--json",
        &path,
        "--markdown",
        &path,
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("same file"), "{}", stderr(&out));
    assert!(s.names().is_empty());
}

// ---- embodiment new: the manifest's file name ----

fn urdf_named(s: &Scratch, robot: &str) -> PathBuf {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sdk/core/tests/fixtures/urdf/humanoid55_floating.urdf");
    let text = std::fs::read_to_string(fixture).unwrap().replace(
        "<robot name=\"humanoid55_floating\">",
        &format!("<robot name=\"{robot}\">"),
    );
    assert!(text.contains(robot));
    let path = s.path("robot.urdf");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn embodiment_new_keeps_a_urdf_robot_name_with_dots_inside_out() {
    let s = Scratch::new("new-dotdot");
    let urdf = urdf_named(&s, "../../evil");
    let out = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        &s.s("a/b"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("notice") && stderr(&out).contains("'evil'"));
    assert!(s.path("a/b/evil.toml").is_file());
    // Nothing outside --out: the old code wrote <scratch>/evil.toml.
    assert_eq!(s.names(), ["a", "robot.urdf"]);
}

#[test]
fn embodiment_new_keeps_an_absolute_urdf_robot_name_inside_out() {
    let s = Scratch::new("new-abs");
    let absolute = format!("/tmp/signbot-hostile-abs-{}", std::process::id());
    let urdf = urdf_named(&s, &absolute);
    let out = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        &s.s("out"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!Path::new(&format!("{absolute}.toml")).exists());
    let written: Vec<_> = std::fs::read_dir(s.path("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        written,
        [format!(
            "tmp_signbot-hostile-abs-{}.toml",
            std::process::id()
        )]
    );
}

#[test]
fn embodiment_new_refuses_an_empty_or_path_like_name() {
    let s = Scratch::new("new-bad-name");
    let urdf = urdf_named(&s, "fine_robot");
    for (name, why) in [
        ("", "is empty"),
        ("../x", "path separator"),
        (".hidden", "does not start with a letter or digit"),
        ("a..b", "'..'"),
    ] {
        let out = signbot(&[
            "embodiment",
            "new",
            "--urdf",
            urdf.to_str().unwrap(),
            "--out",
            &s.s("out"),
            "--name",
            name,
        ]);
        assert!(!out.status.success(), "--name '{name}' was accepted");
        let err = stderr(&out);
        assert!(err.contains("--name") && err.contains(why), "{name}: {err}");
        assert!(!s.path("out").exists(), "--name '{name}' wrote something");
    }
}

// ---- absurd inputs: a policy with NaN weights, a reference with q = 1e300 ----

#[test]
fn a_policy_with_nan_weights_is_refused_naming_the_tensor() {
    let s = Scratch::new("nan-policy");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../policies/h1");
    let policy = s.path("policy");
    std::fs::create_dir_all(&policy).unwrap();
    std::fs::copy(
        shipped.join("lower_body.json"),
        policy.join("lower_body.json"),
    )
    .unwrap();
    let mut bytes = std::fs::read(shipped.join("policy.safetensors")).unwrap();
    // safetensors: an 8-byte little-endian header length, the JSON header, then the data.
    let header = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let data = 8 + header;
    bytes[data..data + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(policy.join("policy.safetensors"), bytes).unwrap();
    let clip = clip_file(&s, "clip.json", 1.0);
    let out = signbot(&[
        "run",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--lower",
        "ppo",
        "--policy",
        policy.to_str().unwrap(),
        "--out",
        &s.s("out"),
    ]);
    assert!(!out.status.success(), "{}", stdout(&out));
    let err = stderr(&out);
    assert!(
        err.contains("non-finite") && err.contains("tensor '"),
        "{err}"
    );
    assert!(!s.path("out").exists());
}

#[test]
fn a_reference_with_an_absurd_joint_position_is_refused() {
    let s = Scratch::new("absurd-q");
    let clip = clip_file(&s, "clip.json", 1.0);
    let reference = s.path("ref.json");
    let out = signbot(&[
        "retarget",
        "--embodiment",
        "h1",
        "--motion",
        clip.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&reference).unwrap()).unwrap();
    doc["q"][0][0] = serde_json::json!(1e300);
    std::fs::write(&reference, serde_json::to_vec(&doc).unwrap()).unwrap();
    let out = signbot(&[
        "run",
        "--embodiment",
        "h1",
        "--motion",
        reference.to_str().unwrap(),
        "--lower",
        "pd-stand",
        "--out",
        &s.s("out"),
    ]);
    assert!(!out.status.success(), "{}", stdout(&out));
    let err = stderr(&out);
    assert!(
        err.contains("1e300") && err.contains("joint position"),
        "{err}"
    );
    assert!(!s.path("out").exists());
}
