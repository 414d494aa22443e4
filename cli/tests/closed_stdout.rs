//! A closed stdout (`signbot embodiment check h1 --json | head`) ends the output quietly: the
//! command exits with status 0 and nothing on stderr, instead of panicking with "failed printing
//! to stdout".

use std::process::{Command, Output, Stdio};

/// Runs `signbot` with stdout a pipe whose reading end is closed before the command starts, so
/// that its first write fails (EPIPE) whatever the timing — as `| head` does once it has its
/// lines.
fn with_closed_stdout(args: &[&str]) -> Output {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    Command::new(env!("CARGO_BIN_EXE_signbot"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .env_remove("SIGNBOT_PLUGIN_PATH")
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("the signbot binary runs")
}

#[test]
fn closed_stdout_exits_quietly_with_status_zero() {
    for args in [
        &["embodiment", "check", "h1", "--json"][..],
        &["embodiment", "check", "h1"],
        &["embodiment", "list"],
        &["metrics", "conventions", "--json"],
        &["--help"],
    ] {
        let out = with_closed_stdout(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(out.status.success(), "{args:?}: {:?}: {stderr}", out.status);
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
}

#[test]
fn reading_one_line_then_closing_stdout_exits_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_signbot"))
        .args(["embodiment", "check", "h1", "--json"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the signbot binary runs");
    let mut first = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(child.stdout.take().expect("piped")),
        &mut first,
    )
    .expect("one line");
    assert_eq!(first.trim(), "{");
    let out = child.wait_with_output().expect("the command ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}
