//! The default lower-body policy is found beside the binary (a checkout's `target/<profile>/`
//! reaches the repository's `policies/`) or through SIGNBOT_POLICY_PATH, never by a path
//! compiled in: a moved binary without one says on stderr that the PD stand stands in, and a
//! `--policy` that is not there is an error naming it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use signbot::motion::io::{write_clip, NativeFormat};
use signbot::motion::{SmplxClip, POSE_VALUES};

const REPOSITORY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-policy-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 0.3 s clip of lowered arms (flat hands): enough for a few control ticks.
fn clip_file(dir: &Path) -> PathBuf {
    let fps = 30.0;
    let frames = 10;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for p in poses.chunks_mut(POSE_VALUES) {
        // SMPL-X joints 16/17: left/right shoulder (axis-angle).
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
    let path = dir.join("arms.json");
    write_clip(&path, &clip, NativeFormat::Json).unwrap();
    path
}

/// The built `signbot` linked (or copied) into `dir`: the same program away from the checkout.
fn moved_binary(dir: &Path) -> PathBuf {
    let moved = dir.join("signbot");
    let built = Path::new(env!("CARGO_BIN_EXE_signbot"));
    if std::fs::hard_link(built, &moved).is_err() {
        std::fs::copy(built, &moved).unwrap();
    }
    moved
}

fn run_h1(
    exe: &Path,
    motion: &Path,
    out: &Path,
    extra: &[&str],
    policy_path: Option<&Path>,
) -> Output {
    let mut cmd = Command::new(exe);
    cmd.args(["run", "--embodiment", "h1", "--motion"])
        .arg(motion)
        .arg("--out")
        .arg(out)
        .args(["--duration", "0.1", "--no-trajectory", "--no-pictures"])
        .args(extra)
        .current_dir(REPOSITORY)
        .env_remove("SIGNBOT_POLICY_PATH");
    if let Some(p) = policy_path {
        cmd.env("SIGNBOT_POLICY_PATH", p);
    }
    cmd.output().expect("signbot runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn moved_binary_without_a_policy_says_the_pd_stand_stands_in() {
    let dir = temp_dir("moved");
    let motion = clip_file(&dir);
    let exe = moved_binary(&dir);
    let out = dir.join("out");

    // No policy beside the moved binary: the PD stand, with a notice saying how to point at one.
    let run = run_h1(&exe, &motion, &out, &[], None);
    let (stdout, stderr) = (text(&run.stdout), text(&run.stderr));
    assert!(run.status.success(), "{stderr}");
    assert!(stdout.contains("lower: pd_stand"), "{stdout}");
    for needle in [
        "no trained policy for 'h1'",
        "PD stand",
        "--policy",
        "SIGNBOT_POLICY_PATH",
    ] {
        assert!(stderr.contains(needle), "{needle:?} missing: {stderr}");
    }

    // Asking for the policy explicitly is an error, not a silent PD stand.
    let ppo = run_h1(&exe, &motion, &out, &["--lower", "ppo"], None);
    assert!(!ppo.status.success());
    assert!(
        text(&ppo.stderr).contains("no trained policy for 'h1'"),
        "{}",
        text(&ppo.stderr)
    );

    // SIGNBOT_POLICY_PATH names the folder of policies: the PPO lower body, no notice.
    let policies = Path::new(REPOSITORY).join("policies");
    let found = run_h1(&exe, &motion, &out, &[], Some(&policies));
    let (stdout, stderr) = (text(&found.stdout), text(&found.stderr));
    assert!(found.status.success(), "{stderr}");
    assert!(stdout.contains("lower: ppo"), "{stdout}");
    assert!(!stderr.contains("notice"), "{stderr}");

    // ... or a policy directory itself (what `signbot train --out` writes).
    let found = run_h1(&exe, &motion, &out, &[], Some(&policies.join("h1")));
    assert!(
        text(&found.stdout).contains("lower: ppo"),
        "{}",
        text(&found.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn built_binary_finds_the_repository_policy_and_a_missing_policy_flag_is_an_error() {
    let dir = temp_dir("built");
    let motion = clip_file(&dir);
    let out = dir.join("out");
    let exe = Path::new(env!("CARGO_BIN_EXE_signbot"));
    // target/<profile>/signbot reaches the repository's policies/ (a target directory outside
    // the checkout, CARGO_TARGET_DIR, would not: then there is nothing to check here).
    let checkout = Path::new(REPOSITORY).canonicalize().unwrap();
    if exe.canonicalize().unwrap().starts_with(&checkout) {
        let run = run_h1(exe, &motion, &out, &[], None);
        assert!(run.status.success(), "{}", text(&run.stderr));
        assert!(
            text(&run.stdout).contains("lower: ppo"),
            "{}",
            text(&run.stdout)
        );
        assert!(
            !text(&run.stderr).contains("notice"),
            "{}",
            text(&run.stderr)
        );
    }

    let missing = dir.join("no_such_policy");
    for lower in [&[][..], &["--lower", "pd-stand"]] {
        let run = run_h1(
            exe,
            &motion,
            &out,
            &[&["--policy", missing.to_str().unwrap()][..], lower].concat(),
            None,
        );
        let stderr = text(&run.stderr);
        assert!(!run.status.success(), "{lower:?}: {}", text(&run.stdout));
        assert!(stderr.contains(missing.to_str().unwrap()), "{stderr}");
        assert!(stderr.contains("no such directory"), "{stderr}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
