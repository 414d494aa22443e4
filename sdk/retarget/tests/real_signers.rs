//! Real signers: every recording of the fingerspelling lexicon (MediaPipe holistic `.pose` files
//! of real signers, listed in `$SIGNBOT_FINGERSPELLING_LEXICON/index.csv`) read as keypoint clips
//! and retargeted onto the Linker hand and onto H1 ([`retarget_keypoints`]).
//!
//! * Linker hand: the right hand (`linker_hand.toml`); a recording in which the right hand never
//!   appears (a left-handed signer) goes onto the left Linker hand (`linker_hand_left.toml`).
//! * H1: both arms and both hands.
//!
//! The test fails, with a message, when `SIGNBOT_FINGERSPELLING_LEXICON` is unset: it is the
//! directory of the `spoken_to_signed` package's `assets/fingerspelling_lexicon` (see
//! `scripts/requirements-test.txt`). Run with `--nocapture` for the figures.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::keypoints::KeypointClip;
use signbot_core::motion::RobotReference;
use signbot_core::side::Side;
use signbot_motion_io::read_keypoint_clip;
use signbot_retarget::keypoints::{
    retarget_keypoints, ErrorStats, KeypointRetargetOptions, KeypointRetargetReport,
};
use signbot_testing::repository_embodiment;

fn lexicon() -> PathBuf {
    match std::env::var_os("SIGNBOT_FINGERSPELLING_LEXICON") {
        Some(dir) => PathBuf::from(dir),
        None => panic!(
            "SIGNBOT_FINGERSPELLING_LEXICON is not set: point it at the fingerspelling lexicon of \
             the spoken_to_signed package (…/site-packages/spoken_to_signed/assets/\
             fingerspelling_lexicon, installed by scripts/requirements-test.txt); this test needs \
             its 600 real recordings"
        ),
    }
}

/// The distinct recordings of `index.csv` (its `path` column), in file order.
fn recordings(dir: &Path) -> Vec<PathBuf> {
    let index = dir.join("index.csv");
    let text =
        std::fs::read_to_string(&index).unwrap_or_else(|e| panic!("{}: {e}", index.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("index.csv has a header");
    let column = header
        .split(',')
        .position(|c| c.trim() == "path")
        .unwrap_or_else(|| panic!("{}: no `path` column in {header:?}", index.display()));
    let mut seen = HashSet::new();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .nth(column)
                .unwrap_or_else(|| panic!("{}: short line {l:?}", index.display()))
                .trim()
                .to_owned()
        })
        .filter(|p| seen.insert(p.clone()))
        .map(|p| dir.join(p))
        .collect()
}

fn check(spec: &EmbodimentSpec, clip: &KeypointClip, path: &Path) -> KeypointRetargetReport {
    let (reference, report): (RobotReference, _) =
        retarget_keypoints(spec, clip, &KeypointRetargetOptions::default())
            .unwrap_or_else(|e| panic!("{} onto {}: {e}", path.display(), spec.name()));
    assert_eq!(reference.frames(), report.frames, "{}", path.display());
    assert!(
        reference
            .q
            .iter()
            .chain(&reference.keypoints)
            .all(|v| v.is_finite()),
        "{} onto {}: non-finite reference",
        path.display(),
        spec.name()
    );
    report
}

fn show(what: &str, stats: Option<ErrorStats>) -> String {
    match stats {
        Some(s) => format!(
            "{what} mean {:.1} mm, max {:.1} mm ({} samples)",
            s.mean, s.max, s.samples
        ),
        None => format!("{what}: none"),
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "over 5 minutes in a debug build (15 s in release): run with --release"
)]
fn every_lexicon_recording_retargets_onto_the_linker_hand_and_h1() {
    let dir = lexicon();
    let files = recordings(&dir);
    assert_eq!(files.len(), 600, "{}: distinct recordings", dir.display());
    let right = repository_embodiment("linker_hand", "linker_hand.toml");
    let left = repository_embodiment("linker_hand", "linker_hand_left.toml");
    let h1 = repository_embodiment("h1", "h1.toml");
    let start = Instant::now();
    let (mut linker_hand, mut h1_hand, mut h1_arm) = (Vec::new(), Vec::new(), Vec::new());
    let (mut left_handed, mut frames, mut held) = (0, 0, [0usize; 2]);
    for (n, path) in files.iter().enumerate() {
        if n % 100 == 0 {
            eprintln!("{n} recordings in {:.1} s", start.elapsed().as_secs_f64());
        }
        let clip = read_keypoint_clip(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let linker = if clip.hand_frames(Side::Right) > 0 {
            &right
        } else {
            left_handed += 1;
            &left
        };
        let report = check(linker, &clip, path);
        let side = linker.hand_retarget()[0].side;
        assert!(
            report.held_frames(side) < report.frames,
            "{}: the {side:?} hand is never retargeted",
            path.display()
        );
        linker_hand.extend(report.hand_error_mm);
        let report = check(&h1, &clip, path);
        h1_hand.extend(report.hand_error_mm);
        h1_arm.push(report.arm_error_mm.expect("H1 has arms"));
        frames += report.frames;
        held[0] += report.held_frames(Side::Left);
        held[1] += report.held_frames(Side::Right);
    }
    let elapsed = start.elapsed();
    println!(
        "{} recordings ({left_handed} onto the left Linker hand), {frames} frames at 50 Hz, in {:.1} s",
        files.len(),
        elapsed.as_secs_f64()
    );
    println!(
        "held (hand absent) on H1: left {} frames, right {} frames",
        held[0], held[1]
    );
    println!(
        "Linker hand: {}",
        show("hand error", ErrorStats::combine(&linker_hand))
    );
    println!("H1: {}", show("hand error", ErrorStats::combine(&h1_hand)));
    println!("H1: {}", show("arm error", ErrorStats::combine(&h1_arm)));
    assert!(ErrorStats::combine(&linker_hand).is_some());
    assert!(ErrorStats::combine(&h1_arm).is_some());
}
