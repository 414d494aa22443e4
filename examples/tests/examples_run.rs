//! Runs each example binary as a user would (on the embedded rapier backend) and checks what it
//! leaves behind: the metrics it reports, and pictures that really show the robot (decoded
//! pixels of the robot's links and of the reference keypoints, not only files that exist).
//!
//! `cargo test` builds the examples beside the test binaries (`target/<profile>/examples/`).

use std::path::{Path, PathBuf};
use std::process::Command;

use signbot_viz::animation::{REFERENCE_KEYPOINT, ROBOT_LINK};
use signbot_viz::RgbColor;

fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    // target/<profile>/deps/<test> → target/<profile>/examples/<name>
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>")
        .join("examples");
    let path = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        path.is_file(),
        "{} is not built (cargo test -p signbot-examples builds it)",
        path.display()
    );
    path
}

fn run(name: &str, args: &[&str], out: &Path) -> serde_json::Value {
    let output = Command::new(example(name))
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--json")
        .output()
        .expect("runs");
    assert!(
        output.status.success(),
        "{name} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "{name} --json printed no JSON ({e}):\n{}",
            String::from_utf8_lossy(&output.stdout)
        )
    })
}

/// Counts pixels of `colour` in every frame of a GIF (frames composed as a viewer shows them).
fn gif_colour_counts(path: &Path, colour: [u8; 3]) -> Vec<usize> {
    let file = std::fs::File::open(path).expect("gif exists");
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(file).expect("a GIF");
    let (w, h) = (decoder.width() as usize, decoder.height() as usize);
    let mut screen = vec![0u8; w * h * 4];
    let mut counts = Vec::new();
    while let Some(frame) = decoder.read_next_frame().expect("a frame") {
        for y in 0..frame.height as usize {
            for x in 0..frame.width as usize {
                let src = 4 * (y * frame.width as usize + x);
                if frame.buffer[src + 3] == 0 {
                    continue; // transparent: the previous frame shows through
                }
                let dst = 4 * ((y + frame.top as usize) * w + x + frame.left as usize);
                screen[dst..dst + 4].copy_from_slice(&frame.buffer[src..src + 4]);
            }
        }
        counts.push(screen.chunks_exact(4).filter(|p| p[..3] == colour).count());
    }
    counts
}

fn rgb(c: signbot_viz::Rgb888) -> [u8; 3] {
    [c.r(), c.g(), c.b()]
}

fn png_is_a_plot(path: &Path) {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("png exists"),
    ));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("pixels");
    let pixels = &buf[..info.buffer_size()];
    let coloured = pixels
        .chunks_exact(3)
        .filter(|p| {
            let (max, min) = (p.iter().max().unwrap(), p.iter().min().unwrap());
            max - min > 60 // a saturated series colour, not the white, grey or black of the axes
        })
        .count();
    assert!(
        coloured > 500,
        "{}: {coloured} coloured pixels",
        path.display()
    );
}

fn pictures_show_the_robot(animation: &Path, tracking: &Path) {
    let links = gif_colour_counts(animation, rgb(ROBOT_LINK));
    let reference = gif_colour_counts(animation, rgb(REFERENCE_KEYPOINT));
    assert!(links.len() > 5, "{} frames", links.len());
    assert!(
        links.iter().all(|&n| n > 200),
        "robot link pixels: {links:?}"
    );
    assert!(
        reference.iter().all(|&n| n > 20),
        "reference pixels: {reference:?}"
    );
    png_is_a_plot(tracking);
}

#[test]
fn h1_sign_signs_a_sentence_and_draws_it() {
    let dir = tempfile::tempdir().unwrap();
    let v = run("h1_sign", &["--text", "hello, thank you"], dir.path());
    let report = &v["report"];
    assert_eq!(report["embodiment"], "h1");
    assert_eq!(report["backend"], "rapier");
    assert_eq!(report["lower_body"], "ppo");
    assert_eq!(report["metrics"]["survived"], true, "{report}");
    let files = &v["files"];
    pictures_show_the_robot(
        Path::new(files["animation"].as_str().unwrap()),
        Path::new(files["tracking_plot"].as_str().unwrap()),
    );
    assert!(dir.path().join("metrics.json").is_file());
}

#[test]
fn w1_cashier_answers_and_signs_with_mpc_holding_the_base() {
    let dir = tempfile::tempdir().unwrap();
    let v = run("w1_cashier", &["--turn", "hello"], dir.path());
    let turns = v.as_array().expect("one result per turn");
    assert_eq!(turns.len(), 1);
    let t = &turns[0];
    assert_eq!(t["reply"], "Hello! What do you want to buy?");
    assert_eq!(t["report"]["lower_body"], "mpc");
    assert_eq!(t["report"]["metrics"]["survived"], true);
    assert!(t["base_drift_m"].as_f64().unwrap() < 0.05, "{t}");
    pictures_show_the_robot(
        Path::new(t["animation"].as_str().unwrap()),
        Path::new(t["tracking_plot"].as_str().unwrap()),
    );
}

#[test]
fn linker_hand_fingerspells_a_word() {
    let dir = tempfile::tempdir().unwrap();
    let v = run("linker_hand_fingerspell", &["--word", "abc"], dir.path());
    assert_eq!(v["word"], "abc");
    assert_eq!(v["report"]["embodiment"], "linker_hand");
    assert_eq!(v["report"]["metrics"]["survived"], true);
    pictures_show_the_robot(
        Path::new(v["animation"].as_str().unwrap()),
        Path::new(v["tracking_plot"].as_str().unwrap()),
    );
}

#[test]
fn an_unknown_backend_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(example("linker_hand_fingerspell"))
        .args(["--backend", "bullet", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("unknown backend \"bullet\""), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn soak_keeps_memory_flat_over_repeated_turns() {
    // The short form of the 30-minute soak (examples/soak.rs): turns and episodes in one process,
    // the resident memory sampled every 10 s, the run failing on growth past its bound.
    let output = Command::new(example("soak"))
        .args(["--minutes", "0.75", "--interval", "10", "--json"])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "soak failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let samples = v["samples"].as_array().unwrap();
    assert!(samples.len() >= 2, "{v}");
    assert!(
        samples.last().unwrap()["turns"].as_u64().unwrap() >= 2,
        "{v}"
    );
    assert!(v["growth_mb"].as_f64().unwrap() <= v["max_growth_mb"].as_f64().unwrap());
}
