//! `signbot train --ray`'s errors: each a clear message and a non-zero exit, never a hang or a
//! process left behind. (The training itself on a local Ray cluster is tested by
//! python/tests/test_ray_train.py, which needs the wheel.)
#![cfg(feature = "train")]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;
use common::signbot;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-train-ray-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A stand-in for the Python interpreter: `-c` (the import check) runs `check`, `-m` (the
/// driver) writes its pid beside it and runs `driver`.
fn fake_python(dir: &Path, check: &str, driver: &str) -> PathBuf {
    let path = dir.join("python");
    let pid = dir.join("driver.pid");
    std::fs::write(
        &path,
        format!(
            "#!/bin/sh\nif [ \"$1\" = \"-c\" ]; then\n{check}\nfi\necho $$ > '{}'\n{driver}\n",
            pid.display()
        ),
    )
    .unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    path
}

fn train(dir: &Path, python: &Path, extra: &[&str]) -> (bool, String, Duration) {
    let out = dir.join("out");
    let mut args = vec![
        "train",
        "--embodiment",
        "h1",
        "--out",
        out.to_str().unwrap(),
        "--iterations",
        "1",
        "--envs",
        "4",
        "--random-motions",
        "1",
        "--signed-sentences",
        "0",
        "--ray",
        "auto",
        "--python",
        python.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    if !extra.contains(&"--backend") {
        args.extend_from_slice(&["--backend", "rapier"]);
    }
    let start = Instant::now();
    let t = signbot(&args);
    (
        t.status.success(),
        String::from_utf8_lossy(&t.stderr).into_owned(),
        start.elapsed(),
    )
}

#[test]
fn an_uneven_split_is_refused_at_once() {
    let dir = scratch("split");
    let python = fake_python(&dir, "exit 0", "exit 0");
    let (ok, stderr, took) = train(&dir, &python, &["--ray-workers", "3"]);
    assert!(!ok);
    assert!(
        stderr.contains("--envs 4 is not divisible by --ray-workers 3")
            && stderr.contains("--envs 6"),
        "{stderr}"
    );
    assert!(took < Duration::from_secs(30), "{took:?}");
    assert!(!dir.join("driver.pid").exists(), "no driver was started");
}

#[test]
fn a_python_without_ray_or_signbot_is_named() {
    let dir = scratch("python");
    let (ok, stderr, _) = train(&dir, &dir.join("no-such-python"), &[]);
    assert!(!ok);
    assert!(
        stderr.contains("cannot run the Python interpreter"),
        "{stderr}"
    );
    let python = fake_python(
        &dir,
        "echo \"ModuleNotFoundError: No module named 'ray'\" >&2; exit 1",
        "exit 0",
    );
    let (ok, stderr, _) = train(&dir, &python, &[]);
    assert!(!ok);
    assert!(
        stderr.contains("cannot import ray and signbot")
            && stderr.contains("No module named 'ray'")
            && stderr.contains("--python"),
        "{stderr}"
    );
}

#[test]
fn a_plugin_backend_by_name_is_refused() {
    let dir = scratch("backend");
    let python = fake_python(&dir, "exit 0", "exit 0");
    let (ok, stderr, _) = train(&dir, &python, &["--backend", "some_plugin"]);
    assert!(!ok);
    assert!(
        stderr.contains("--backend some_plugin with --ray"),
        "{stderr}"
    );
}

#[test]
fn a_driver_that_fails_ends_the_run_at_once() {
    let dir = scratch("driver-fails");
    let python = fake_python(
        &dir,
        "exit 0",
        "echo 'cannot reach the cluster' >&2; exit 3",
    );
    let (ok, stderr, took) = train(&dir, &python, &[]);
    assert!(!ok);
    assert!(
        stderr.contains("the Ray driver (signbot.ray.train_workers) exited with exit status: 3")
            && stderr.contains("before all 2 workers connected")
            && stderr.contains("cannot reach the cluster"),
        "{stderr}"
    );
    assert!(took < Duration::from_secs(60), "{took:?}");
}

#[test]
fn workers_that_never_connect_time_out_and_the_driver_is_stopped() {
    let dir = scratch("timeout");
    // A driver that starts no worker and waits for its stdin to close, as the real one does.
    let python = fake_python(&dir, "exit 0", "cat > /dev/null; exit 0");
    let (ok, stderr, took) = train(&dir, &python, &["--ray-timeout", "2"]);
    assert!(!ok);
    assert!(
        stderr.contains("0 of 2 rollout workers connected to 127.0.0.1:")
            && stderr.contains("within 2 s"),
        "{stderr}"
    );
    assert!(took < Duration::from_secs(60), "{took:?}");
    let pid = std::fs::read_to_string(dir.join("driver.pid")).unwrap();
    assert!(
        !Path::new(&format!("/proc/{}", pid.trim())).exists(),
        "the driver {pid} is still running"
    );
}
