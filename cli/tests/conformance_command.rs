//! `signbot conformance`: each backend in its own process.

use std::process::{Command, Output};

fn signbot(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_signbot"));
    cmd.args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .env_remove("SIGNBOT_PLUGIN_PATH");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("the signbot binary runs")
}

/// The test plugin that can abort the process (built into this binary's target directory).
fn aborting_plugin() -> std::path::PathBuf {
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["build", "--quiet", "-p", "signbot-test-plugin-panicking"]);
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    assert!(cmd.status().expect("cargo runs").success());
    let exe = std::path::PathBuf::from(env!("CARGO_BIN_EXE_signbot"));
    exe.parent().unwrap().join(format!(
        "{}signbot_test_plugin_panicking.{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_EXTENSION
    ))
}

#[test]
fn a_backend_that_aborts_fails_its_cases_not_the_suite() {
    let lib = aborting_plugin();
    let dir = std::env::temp_dir().join(format!("signbot-conf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("report.json");
    let out = signbot(
        &[
            "conformance",
            "--backend",
            lib.to_str().unwrap(),
            "--backend",
            "reference",
            "--json",
            json.to_str().unwrap(),
        ],
        &[("SIGNBOT_TEST_ABORT_IN", "step")],
    );
    // The suite itself finished: it wrote both reports and says which backend failed.
    let reports: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(!out.status.success());
    let aborted = &reports[0];
    assert_eq!(aborted["cases"][0]["name"], "backend_process");
    let why = aborted["cases"][0]["error"].as_str().unwrap();
    assert!(why.contains("signal") || why.contains("exit code"), "{why}");
    // The second backend ran in its own process and produced its full report.
    assert_eq!(reports[1]["backend"], "reference");
    assert_eq!(reports[1]["cases"].as_array().unwrap().len(), 25);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("conformance failed"), "{stderr}");
}

#[test]
fn unknown_backend_is_a_clear_error() {
    let out = signbot(&["conformance", "--backend", "no_such_backend"], &[]);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("no backend plugin named 'no_such_backend'"),
        "{stdout}"
    );
}
