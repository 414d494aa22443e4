//! Bad plugin files and careless arguments: a truncated, empty or foreign `.so` on the plugin
//! path is a warning to the commands that look for plugins (`plugins list`, `embodiment list`,
//! `chat`), never a crash; `plugins inspect` of one exits non-zero with the reason; the
//! conformance suite names the signal that killed a backend and refuses an unknown
//! `--embodiment` before running any backend.
//!
//! The good plugin is the C backend `sdk/plugin/tests/c_plugins/joints.c`, compiled here with
//! `gcc` under a name of its own (so it clashes with no plugin beside the binary). Linux only.

#![cfg(target_os = "linux")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const GOOD_NAME: &str = "cli-hostile-joints";

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn signbot(args: &[&str], plugin_path: Option<&Path>, env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_signbot"));
    cmd.args(args)
        .current_dir(root())
        .env_remove("SIGNBOT_PLUGIN_PATH");
    if let Some(p) = plugin_path {
        cmd.env("SIGNBOT_PLUGIN_PATH", p);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("the signbot binary runs")
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exited on its own with status 1 (an error message), not killed by a signal.
fn assert_clean_failure(out: &Output) {
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}\nstderr: {}",
        out.status,
        stderr(out)
    );
}

/// This test process's scratch directory.
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("hostile_plugins-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::canonicalize(&dir).unwrap()
    })
}

/// The C backend, compiled once per test process (outside any plugin directory).
fn good_plugin() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        let library = scratch().join("libcli_hostile_joints.so");
        signbot_testing::plugins::compile_c_plugin(
            "joints.c",
            &library,
            &[format!("-DSBT_NAME=\"{GOOD_NAME}\"")],
        );
        library
    })
}

/// A fresh plugin directory `name` holding the given files.
fn plugin_dir(name: &str, files: &[(&str, Vec<u8>)]) -> PathBuf {
    let dir = scratch().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    for (file, bytes) in files {
        std::fs::write(dir.join(file), bytes).unwrap();
    }
    dir
}

/// The good plugin's first 8000 bytes: its segments reach past the end (SIGBUS in `dlopen`).
fn truncated() -> Vec<u8> {
    let mut bytes = std::fs::read(good_plugin()).unwrap();
    bytes.truncate(8000);
    bytes
}

fn good() -> Vec<u8> {
    std::fs::read(good_plugin()).unwrap()
}

/// A directory with the good plugin and three bad files beside it.
fn mixed_dir(name: &str) -> PathBuf {
    plugin_dir(
        name,
        &[
            ("libgood.so", good()),
            ("bad.so", truncated()),
            ("empty.so", Vec::new()),
            ("text.so", b"not a shared library\n".to_vec()),
        ],
    )
}

fn assert_warns_about(err: &str, file: &Path, reason: &str) {
    let line = err
        .lines()
        .find(|l| l.starts_with("warning: ") && l.contains(&file.display().to_string()))
        .unwrap_or_else(|| panic!("no warning naming {}:\n{err}", file.display()));
    assert!(line.contains(reason), "{line}");
}

#[test]
fn plugins_list_lists_the_good_plugin_and_warns_about_each_bad_file() {
    let dir = mixed_dir("list");
    let out = signbot(&["plugins", "list"], Some(&dir), &[]);
    assert!(out.status.success(), "{}\n{}", out.status, stderr(&out));
    assert!(stdout(&out).contains(GOOD_NAME), "{}", stdout(&out));
    let err = stderr(&out);
    assert_warns_about(&err, &dir.join("bad.so"), "truncated: segment");
    assert_warns_about(&err, &dir.join("bad.so"), "file is 8000 bytes");
    assert_warns_about(&err, &dir.join("empty.so"), "empty (0 bytes)");
    assert_warns_about(&err, &dir.join("text.so"), "not an ELF file");

    let out = signbot(&["plugins", "list", "--json"], Some(&dir), &[]);
    assert!(out.status.success(), "{}\n{}", out.status, stderr(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(report["plugins"]
        .as_array()
        .unwrap()
        .iter()
        .any(|p| p["name"] == GOOD_NAME));
    let problems = report["problems"].as_array().unwrap();
    for file in ["bad.so", "empty.so", "text.so"] {
        let path = dir.join(file).display().to_string();
        assert!(
            problems.iter().any(|p| p.as_str().unwrap().contains(&path)),
            "{report:#}"
        );
    }
}

#[test]
fn plugins_inspect_of_a_truncated_plugin_exits_non_zero_with_the_reason() {
    let dir = plugin_dir("inspect", &[("bad.so", truncated())]);
    let bad = dir.join("bad.so");
    let out = signbot(&["plugins", "inspect", bad.to_str().unwrap()], None, &[]);
    assert_clean_failure(&out);
    let err = stderr(&out);
    assert!(err.contains(&bad.display().to_string()), "{err}");
    assert!(err.contains("truncated: segment"), "{err}");
    assert!(err.contains("file is 8000 bytes"), "{err}");
}

#[test]
fn plugins_inspect_of_an_empty_or_text_so_exits_non_zero_with_the_reason() {
    let dir = plugin_dir(
        "inspect_foreign",
        &[
            ("empty.so", Vec::new()),
            ("text.so", b"#!/bin/sh\n".to_vec()),
        ],
    );
    for (file, reason) in [
        ("empty.so", "the file is empty (0 bytes)"),
        (
            "text.so",
            "not an ELF file (it starts with bytes 23 21 2f 62",
        ),
    ] {
        let path = dir.join(file);
        let out = signbot(&["plugins", "inspect", path.to_str().unwrap()], None, &[]);
        assert_clean_failure(&out);
        let err = stderr(&out);
        assert!(err.contains(&path.display().to_string()), "{err}");
        assert!(err.contains(reason), "{err}");
    }
}

#[test]
fn embodiment_list_warns_about_a_truncated_plugin_and_lists_the_rest() {
    let dir = mixed_dir("embodiment_list");
    let out = signbot(&["embodiment", "list"], Some(&dir), &[]);
    assert!(out.status.success(), "{}\n{}", out.status, stderr(&out));
    assert!(stdout(&out).contains("h1"), "{}", stdout(&out));
    let err = stderr(&out);
    assert_warns_about(&err, &dir.join("bad.so"), "truncated: segment");
    assert_warns_about(&err, &dir.join("empty.so"), "empty (0 bytes)");
}

#[test]
fn chat_searching_for_a_plugin_backend_warns_about_a_truncated_plugin() {
    let dir = mixed_dir("chat");
    let out = signbot(
        &["chat", "--text", "hello", "--backend", "no-such-backend"],
        Some(&dir),
        &[],
    );
    // The search itself survives the bad file; the unknown backend is the error.
    assert_clean_failure(&out);
    let err = stderr(&out);
    assert_warns_about(&err, &dir.join("bad.so"), "truncated: segment");
    assert!(
        err.contains("no backend plugin named 'no-such-backend'"),
        "{err}"
    );
    // Each problem is reported once, however often the plugins are searched.
    let bad = dir.join("bad.so").display().to_string();
    assert_eq!(
        err.lines()
            .filter(|l| l.starts_with("warning: ") && l.contains(&bad))
            .count(),
        1,
        "{err}"
    );
}

/// The test plugin that can abort the process (built in this test's profile).
fn aborting_plugin() -> PathBuf {
    signbot_testing::plugins::build_rust_plugin("signbot-test-plugin-panicking")
}

#[test]
fn conformance_names_the_signal_that_killed_a_backend() {
    let lib = aborting_plugin();
    let json = scratch().join("signal.json");
    let out = signbot(
        &[
            "conformance",
            "--backend",
            lib.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ],
        None,
        &[("SIGNBOT_TEST_ABORT_IN", "step")],
    );
    assert_clean_failure(&out);
    let reports: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let why = reports[0]["cases"][0]["error"].as_str().unwrap();
    assert!(why.contains("signal 6 (SIGABRT, aborted"), "{why}");
}

#[test]
fn conformance_refuses_an_unknown_embodiment_before_running_any_backend() {
    let out = signbot(
        &[
            "conformance",
            "--backend",
            "reference",
            "--embodiment",
            "no_such_robot",
        ],
        None,
        &[],
    );
    assert_clean_failure(&out);
    let err = stderr(&out);
    assert!(
        err.contains("unknown embodiment 'no_such_robot' (known: h1, w1"),
        "{err}"
    );
    // No backend ran: no report, and not a backend's failure.
    assert!(
        !stdout(&out).contains("backend reference"),
        "{}",
        stdout(&out)
    );
    assert!(!err.contains("conformance failed for"), "{err}");
}
