//! `lower_body.json` is read within the text limit: a huge file or a FIFO in its place is
//! refused with an error naming it, instead of filling memory or blocking forever.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

use signbot::limits::MAX_TEXT_BYTES;
use signbot_ppo::lower_body::{LowerBodyFile, LOWER_BODY_FILE};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "signbot-ppo-lower-body-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Reads the lower body of `dir` on a thread, failing the test if it takes over 30 s.
fn read_within_30_s(dir: PathBuf) -> String {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let result = LowerBodyFile::read(&dir)
            .map(|_| ())
            .map_err(|e| e.to_string());
        let _ = tx.send(result);
    });
    let result = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("reading lower_body.json did not return within 30 s");
    result.expect_err("the file is refused")
}

#[test]
fn a_lower_body_file_over_the_text_limit_is_refused_by_its_size() {
    let dir = temp_dir("huge");
    // Sparse: no disk is used for the 64 MiB + 1 of zeros.
    let file = std::fs::File::create(dir.join(LOWER_BODY_FILE)).unwrap();
    file.set_len(MAX_TEXT_BYTES + 1).unwrap();
    let err = read_within_30_s(dir.clone());
    assert!(
        err.contains(LOWER_BODY_FILE) && err.contains(&MAX_TEXT_BYTES.to_string()),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn a_fifo_as_lower_body_file_is_refused_without_blocking() {
    let dir = temp_dir("fifo");
    let fifo = dir.join(LOWER_BODY_FILE);
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(status.success());
    let err = read_within_30_s(dir.clone());
    assert!(
        err.contains("FIFO") && err.contains(LOWER_BODY_FILE),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
