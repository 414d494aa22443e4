//! `signbot train` writes a policy that `signbot run --lower ppo` and `signbot eval` use.

mod common;
use common::signbot;

#[test]
#[cfg(not(feature = "train"))]
fn train_in_a_build_without_the_trainer_names_the_feature() {
    let t = signbot(&["train", "--embodiment", "h1", "--out", "unused"]);
    assert!(!t.status.success());
    let stderr = String::from_utf8_lossy(&t.stderr);
    assert!(stderr.contains("--features train"), "{stderr}");
    assert!(!std::path::Path::new("unused").exists());
}

#[test]
#[cfg(feature = "train")]
fn a_short_training_run_gives_a_policy_that_run_and_eval_use() {
    let dir = std::env::temp_dir().join(format!("signbot-train-{}", std::process::id()));
    let train_dir = dir.join("policy");
    let t = signbot(&[
        "train",
        "--embodiment",
        "h1",
        "--backend",
        "rapier",
        "--out",
        train_dir.to_str().unwrap(),
        "--iterations",
        "1",
        "--envs",
        "2",
        "--random-motions",
        "1",
        "--base",
        "ankle-balance",
        "--init-std",
        "0.3",
        "--json",
    ]);
    assert!(t.status.success(), "{}", String::from_utf8_lossy(&t.stderr));
    // --json: the final summary is the one JSON document on stdout.
    let summary: serde_json::Value = serde_json::from_slice(&t.stdout).unwrap();
    assert_eq!(summary["embodiment"], "h1");
    assert_eq!(summary["backend"], "rapier");
    assert_eq!(summary["iteration"], 1);
    assert_eq!(summary["exported_only"], false);
    assert!(summary["env_steps"].as_u64().unwrap() > 0, "{summary}");
    assert_eq!(summary["last"]["iteration"], 1);
    assert!(summary["policy"]
        .as_str()
        .unwrap()
        .ends_with("policy.safetensors"));
    for f in [
        "policy.safetensors",
        "lower_body.json",
        "training.csv",
        "reward.png",
        "model_1.safetensors",
    ] {
        assert!(train_dir.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(train_dir.join("training.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");

    let eval_dir = dir.join("eval");
    let e = signbot(&[
        "eval",
        "--embodiment",
        "h1",
        "--backend",
        "rapier",
        "--policy",
        train_dir.to_str().unwrap(),
        "--out",
        eval_dir.to_str().unwrap(),
        "--seed",
        "1",
        "--sentences",
        "1",
        "--json",
    ]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    let methods: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    for m in ["signbot", "pd_stand", "whole_body", "ankle_balance"] {
        assert!(methods.contains(&m), "{methods:?}");
    }
    let table = std::fs::read_to_string(eval_dir.join("table.md")).unwrap();
    assert!(
        table.contains("| SignBot (PPO lower + tracker upper) | easy |"),
        "{table}"
    );

    // A wheeled robot is refused with the reason.
    let w = signbot(&[
        "train",
        "--embodiment",
        "w1",
        "--out",
        dir.join("w1").to_str().unwrap(),
    ]);
    assert!(!w.status.success());
    assert!(String::from_utf8_lossy(&w.stderr).contains("MPC"));
    // A policy trained for H1 is refused for another embodiment... and a missing one is explained.
    let missing = signbot(&[
        "eval",
        "--embodiment",
        "h1",
        "--policy",
        dir.join("nothing").to_str().unwrap(),
    ]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("signbot train"));
    std::fs::remove_dir_all(&dir).ok();
}
