//! `signbot metrics text` and `signbot metrics motion` run as a user would: the built binary on
//! small files in a temporary folder; the JSON is checked against golden values, and bad input
//! must end with a clear message and a non-zero exit, never a panic.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;
use signbot::motion::io::{write_clip, write_reference, NativeFormat};
use signbot::motion::{RobotReference, SmplxClip, POSE_VALUES};

/// A fresh temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("signbot-metrics-cli-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn signbot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_signbot"))
        .args(args)
        .output()
        .expect("the signbot binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json_of(o: &Output) -> Value {
    assert!(o.status.success(), "failed: {}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("stdout is JSON")
}

/// A failure with a message and no panic.
fn assert_clean_failure(o: &Output, needle: &str) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected a failure, got success");
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn close(a: &Value, e: f64) {
    let a = a.as_f64().expect("a number");
    assert!((a - e).abs() <= 1e-9 * e.abs().max(1e-300), "{a} vs {e}");
}

// The `en_corpus3` case of the golden vectors (sacrebleu 2.6.0, rouge-score 0.1.2, rouge 1.0.1).
const HYP: &str = "the cat is on the mat\ni really like that\nnow the front squat develops your teardrop muscle\n";
const REF: &str =
    "the cat sat on the mat\ni really like that .\nnow , the front squat develops your teardrop .\n";

#[test]
fn text_json_matches_the_golden_values_for_every_convention() {
    let dir = temp_dir("text");
    let hyp = write(&dir, "hyp.txt", HYP);
    let reference = write(&dir, "ref.txt", REF);
    let run = |convention: &str| {
        json_of(&signbot(&[
            "metrics",
            "text",
            "--hyp",
            &hyp,
            "--ref",
            &reference,
            "--convention",
            convention,
            "--json",
        ]))
    };
    // (convention, BLEU-1, BLEU-4, ROUGE-L F)
    let golden = [
        (
            "sacrebleu",
            79.54127260572176,
            57.37409556306034,
            92.22222222222221,
        ),
        (
            "soke",
            79.54127260572176,
            57.37409556306034,
            83.96490001374771,
        ),
        (
            "signjoey",
            79.54127260572176,
            57.37409556306034,
            83.98824669817037,
        ),
        (
            "slrt",
            79.54127260572176,
            57.37409556306034,
            89.16666616666667,
        ),
    ];
    for (name, b1, b4, rl) in golden {
        let v = run(name);
        assert_eq!(v["convention"], name);
        assert_eq!(v["sentences"], 3);
        assert_eq!(v["level"], "word");
        close(&v["bleu"]["bleu1"], b1);
        close(&v["bleu"]["bleu4"], b4);
        close(&v["rouge_l"]["f"], rl);
        assert!(v["signature"]
            .as_str()
            .unwrap()
            .starts_with(&format!("convention:{name}|")));
    }
    let v = run("sacrebleu");
    assert_eq!(
        v["bleu"]["signature"],
        "nrefs:1|case:mixed|eff:no|tok:13a|smooth:exp|version:2.6.0"
    );
    assert_eq!(v["bleu"]["counts"], serde_json::json!([16, 11, 7, 4]));
    assert_eq!(v["bleu"]["totals"], serde_json::json!([18, 15, 12, 9]));
    assert_eq!(
        (v["bleu"]["sys_len"].as_u64(), v["bleu"]["ref_len"].as_u64()),
        (Some(18), Some(20))
    );
    // The default convention is sacrebleu; overriding one part makes it "custom".
    let default = json_of(&signbot(&[
        "metrics", "text", "--hyp", &hyp, "--ref", &reference, "--json",
    ]));
    assert_eq!(default["convention"], "sacrebleu");
    let custom = json_of(&signbot(&[
        "metrics",
        "text",
        "--hyp",
        &hyp,
        "--ref",
        &reference,
        "--rouge",
        "tf-seq2seq",
        "--json",
    ]));
    assert_eq!(custom["convention"], "custom");
    close(&custom["rouge_l"]["f"], 83.96490001374771);
    close(&custom["bleu"]["bleu4"], 57.37409556306034);
    // The table form runs too and names the convention.
    let table = signbot(&[
        "metrics",
        "text",
        "--hyp",
        &hyp,
        "--ref",
        &reference,
        "--convention",
        "slrt",
    ]);
    assert!(table.status.success());
    let out = String::from_utf8(table.stdout).unwrap();
    assert!(
        out.contains("convention slrt") && out.contains("BLEU-4  57.3741"),
        "{out}"
    );
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn chinese_character_level_and_the_zh_tokenizer() {
    let dir = temp_dir("zh");
    let hyp = write(&dir, "hyp.txt", "我喜欢吃苹果\n");
    let reference = write(&dir, "ref.txt", "我很喜欢吃苹果\n");
    // Character level with SOKE's convention = the zh_char_level vector.
    let v = json_of(&signbot(&[
        "metrics",
        "text",
        "--hyp",
        &hyp,
        "--ref",
        &reference,
        "--convention",
        "soke",
        "--char-level",
        "--json",
    ]));
    assert_eq!(v["level"], "char");
    close(&v["bleu"]["bleu1"], 84.64817248906144);
    close(&v["bleu"]["bleu4"], 67.31821382417488);
    close(&v["rouge_l"]["f"], 91.23434704826732);
    // sacrebleu's zh tokenizer on the unsegmented text gives the same BLEU-4.
    let v = json_of(&signbot(&[
        "metrics",
        "text",
        "--hyp",
        &hyp,
        "--ref",
        &reference,
        "--bleu",
        "sacrebleu-zh",
        "--json",
    ]));
    close(&v["bleu"]["bleu4"], 67.31821382417488);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn text_input_errors_are_clear_and_non_zero() {
    let dir = temp_dir("text-errors");
    let hyp = write(&dir, "hyp.txt", HYP);
    let two = write(&dir, "two.txt", "a b\nc d\n");
    let empty = write(&dir, "empty.txt", "");
    let o = signbot(&["metrics", "text", "--hyp", &hyp, "--ref", &two]);
    assert_clean_failure(&o, "has 3 lines but --ref");
    assert!(stderr(&o).contains("has 2"), "{}", stderr(&o));
    assert_clean_failure(
        &signbot(&["metrics", "text", "--hyp", &empty, "--ref", &two]),
        "is empty",
    );
    let missing = dir.join("missing.txt").display().to_string();
    assert_clean_failure(
        &signbot(&["metrics", "text", "--hyp", &missing, "--ref", &two]),
        "--hyp",
    );
    let latin1 = dir.join("latin1.txt");
    fs::write(&latin1, b"caf\xe9\n").unwrap();
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "text",
            "--hyp",
            &latin1.display().to_string(),
            "--ref",
            &hyp,
        ]),
        "not UTF-8",
    );
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "text",
            "--hyp",
            &hyp,
            "--ref",
            &hyp,
            "--convention",
            "bleurt",
        ]),
        "unknown text convention `bleurt` (known: sacrebleu, soke, signjoey, slrt)",
    );
    fs::remove_dir_all(&dir).unwrap();
}

/// A clip whose left and right elbows and middle fingers follow `angle(t)` over `frames` frames.
fn clip(frames: usize, angle: impl Fn(f64) -> f64, flat_hand_mean: bool) -> SmplxClip {
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for f in 0..frames {
        let a = angle(f as f64 / (frames - 1) as f64);
        let p = &mut poses[f * POSE_VALUES..(f + 1) * POSE_VALUES];
        p[18 * 3 + 1] = a; // left elbow
        p[19 * 3 + 1] = -0.5 * a; // right elbow
        p[28 * 3 + 2] = 0.8 * a; // left middle1
        p[43 * 3 + 2] = 0.3 * a; // right middle1
    }
    SmplxClip {
        fps: 30.0,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![0.0; 10],
        flat_hand_mean,
        text: None,
    }
}

/// Every frame of `c` shown `k` times.
fn stretched(c: &SmplxClip, k: usize) -> SmplxClip {
    let mut out = c.clone();
    out.poses = (0..c.frames())
        .flat_map(|f| std::iter::repeat_n(c.pose(f).to_vec(), k).flatten())
        .collect();
    out.trans = vec![0.0; c.frames() * k * 3];
    out
}

fn accumulated(v: &Value, part: &str, metric: &str) -> f64 {
    v["parts"][part]["metrics"][metric]["accumulated_cost"]
        .as_f64()
        .unwrap_or_else(|| panic!("{part}/{metric} missing in {v}"))
}

#[test]
fn motion_json_for_smplx_clips() {
    let dir = temp_dir("motion");
    let reference = clip(12, |t| 1.2 * t, true);
    let path = |n: &str| dir.join(n).display().to_string();
    write_clip(path("ref.json"), &reference, NativeFormat::Json).unwrap();
    write_clip(
        path("slow.sbm"),
        &stretched(&reference, 3),
        NativeFormat::Binary,
    )
    .unwrap();
    let other = clip(20, |t| 1.2 * t * t + 0.1, true);
    write_clip(path("other.json"), &other, NativeFormat::Json).unwrap();
    let run = |pred: &str| {
        json_of(&signbot(&[
            "metrics",
            "motion",
            "--pred",
            &path(pred),
            "--ref",
            &path("ref.json"),
            "--json",
        ]))
    };
    // The same clip: zero distance on every part, the diagonal path.
    let v = run("ref.json");
    assert_eq!(v["kind"], "smplx");
    assert_eq!(v["soke_decoding"], true);
    for part in ["body", "left_hand", "right_hand"] {
        for metric in ["dtw_jpe", "dtw_pa_jpe"] {
            assert!(accumulated(&v, part, metric) < 1e-9, "{part} {metric}");
        }
        assert_eq!(v["parts"][part]["metrics"]["dtw_jpe"]["path_len"], 12);
    }
    assert_eq!(
        v["parts"]["body"]["keypoints"],
        serde_json::json!([
            "neck",
            "left_shoulder",
            "right_shoulder",
            "left_elbow",
            "right_elbow",
            "left_wrist",
            "right_wrist"
        ])
    );
    assert_eq!(v["parts"]["body"]["alignment_keypoint"], "pelvis");
    assert_eq!(
        v["parts"]["left_hand"]["keypoints"]
            .as_array()
            .unwrap()
            .len(),
        21
    );
    assert_eq!(v["parts"]["right_hand"]["alignment_keypoint"], "wrist");
    // Three times slower (binary file): DTW absorbs it.
    let v = run("slow.sbm");
    assert_eq!(v["pred"]["frames"], 36);
    for part in ["body", "left_hand", "right_hand"] {
        assert!(accumulated(&v, part, "dtw_jpe") < 1e-9, "{part}");
        assert_eq!(v["parts"][part]["metrics"]["dtw_jpe"]["path_len"], 36);
    }
    // A different motion: positive costs, the hand mean is the mean of the two hands.
    let v = run("other.json");
    let (l, r) = (
        accumulated(&v, "left_hand", "dtw_pa_jpe"),
        accumulated(&v, "right_hand", "dtw_pa_jpe"),
    );
    assert!(accumulated(&v, "body", "dtw_jpe") > 1e-3 && l > 1e-4 && r > 1e-4);
    close(&v["hands_mean_of_left_right"]["dtw_pa_jpe"], 0.5 * (l + r));
    let d = &v["parts"]["body"]["metrics"]["dtw_jpe"];
    close(
        &d["per_ref_frame"],
        d["accumulated_cost"].as_f64().unwrap() / 12.0,
    );
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mean_relative_hands_are_skipped_without_a_mean_and_scored_with_one() {
    let dir = temp_dir("hands-mean");
    let path = |n: &str| dir.join(n).display().to_string();
    write_clip(path("a.json"), &clip(8, |t| t, false), NativeFormat::Json).unwrap();
    write_clip(
        path("b.json"),
        &clip(8, |t| 0.5 * t, false),
        NativeFormat::Json,
    )
    .unwrap();
    let v = json_of(&signbot(&[
        "metrics",
        "motion",
        "--pred",
        &path("a.json"),
        "--ref",
        &path("b.json"),
        "--json",
    ]));
    assert!(v["parts"]["left_hand"].is_null());
    assert!(v["skipped"]["hands"]
        .as_str()
        .unwrap()
        .contains("--hands-mean"));
    assert!(accumulated(&v, "body", "dtw_jpe") > 1e-3);
    let mean = serde_json::json!({"hands_meanl": vec![0.05; 45], "hands_meanr": vec![-0.05; 45]});
    let mean_path = write(&dir, "mean.json", &mean.to_string());
    let v = json_of(&signbot(&[
        "metrics",
        "motion",
        "--pred",
        &path("a.json"),
        "--ref",
        &path("b.json"),
        "--hands-mean",
        &mean_path,
        "--json",
    ]));
    assert!(accumulated(&v, "left_hand", "dtw_pa_jpe") > 1e-4);
    let bad = write(&dir, "bad.json", "{\"hands_meanl\": [1, 2]}");
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &path("a.json"),
            "--ref",
            &path("b.json"),
            "--hands-mean",
            &bad,
        ]),
        "hands_meanr",
    );
    fs::remove_dir_all(&dir).unwrap();
}

fn robot_reference(embodiment: &str, names: &[&str], frames: usize) -> RobotReference {
    let k = names.len();
    RobotReference {
        embodiment: embodiment.into(),
        fps: 50.0,
        dof_names: vec!["j".into()],
        q: vec![0.0; frames],
        qd: vec![0.0; frames],
        keypoint_names: names.iter().map(|s| s.to_string()).collect(),
        keypoints: (0..frames * k * 3)
            .map(|i| 0.01 * (i % 7) as f64 + 0.1 * (i / (k * 3)) as f64 * ((i % 3) as f64))
            .collect(),
        root_position: vec![0.0; frames * 3],
        root_orientation_xyzw: (0..frames).flat_map(|_| [0.0, 0.0, 0.0, 1.0]).collect(),
        root_linear_velocity: vec![0.0; frames * 3],
        root_angular_velocity: vec![0.0; frames * 3],
        text: None,
    }
}

#[test]
fn motion_of_robot_references_and_its_errors() {
    let dir = temp_dir("references");
    let path = |n: &str| dir.join(n).display().to_string();
    let names = ["pelvis", "left_hand", "right_hand", "head"];
    write_reference(
        path("a.json"),
        &robot_reference("h1", &names, 6),
        NativeFormat::Json,
    )
    .unwrap();
    write_reference(
        path("b.sbr"),
        &robot_reference("h1", &names, 9),
        NativeFormat::Binary,
    )
    .unwrap();
    let v = json_of(&signbot(&[
        "metrics",
        "motion",
        "--pred",
        &path("a.json"),
        "--ref",
        &path("a.json"),
        "--json",
    ]));
    assert_eq!(v["kind"], "robot_reference");
    assert!(accumulated(&v, "keypoints", "dtw_jpe") < 1e-12);
    let v = json_of(&signbot(&[
        "metrics",
        "motion",
        "--pred",
        &path("a.json"),
        "--ref",
        &path("b.sbr"),
        "--json",
    ]));
    assert!(accumulated(&v, "keypoints", "dtw_jpe") > 0.0);
    // Different joint (keypoint) counts.
    write_reference(
        path("w1.json"),
        &robot_reference("w1", &names[..3], 6),
        NativeFormat::Json,
    )
    .unwrap();
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &path("a.json"),
            "--ref",
            &path("w1.json"),
        ]),
        "has 3 joints, expected 4",
    );
    // Same count, other keypoints.
    write_reference(
        path("other.json"),
        &robot_reference("x", &["pelvis", "a", "b", "c"], 6),
        NativeFormat::Json,
    )
    .unwrap();
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &path("a.json"),
            "--ref",
            &path("other.json"),
        ]),
        "keypoint 1 is `left_hand` in the prediction but `a` in the reference",
    );
    // A clip against a reference.
    write_clip(path("clip.json"), &clip(5, |t| t, true), NativeFormat::Json).unwrap();
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &path("clip.json"),
            "--ref",
            &path("a.json"),
        ]),
        "or two robot references",
    );
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn motion_input_errors_are_clear_and_non_zero() {
    let dir = temp_dir("motion-errors");
    let path = |n: &str| dir.join(n).display().to_string();
    write_clip(path("ok.json"), &clip(5, |t| t, true), NativeFormat::Json).unwrap();
    // NaN in a clip (JSON has no NaN: a null where a number belongs).
    let mut v: Value = serde_json::from_str(&fs::read_to_string(path("ok.json")).unwrap()).unwrap();
    v["poses"][2][7] = Value::Null;
    let nan = write(&dir, "nan.json", &v.to_string());
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &nan,
            "--ref",
            &path("ok.json"),
        ]),
        "not finite at frame 2, index 7",
    );
    let empty = write(&dir, "empty.json", "");
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &path("ok.json"),
            "--ref",
            &empty,
        ]),
        "--ref",
    );
    let missing = path("missing.json");
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &missing,
            "--ref",
            &path("ok.json"),
        ]),
        "--pred",
    );
    // A SOKE folder needs its frame rate.
    fs::create_dir_all(dir.join("soke")).unwrap();
    assert_clean_failure(
        &signbot(&[
            "metrics",
            "motion",
            "--pred",
            &path("soke"),
            "--ref",
            &path("ok.json"),
        ]),
        "--soke-fps",
    );
    fs::remove_dir_all(&dir).unwrap();
}
