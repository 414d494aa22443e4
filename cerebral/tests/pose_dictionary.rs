//! The pose dictionary on spoken-to-signed's real fingerspelling lexicon
//! (`$SIGNBOT_FINGERSPELLING_LEXICON`, e.g.
//! `target/pyenv/lib/python3.11/site-packages/spoken_to_signed/assets/fingerspelling_lexicon`).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use signbot::motion::keypoints::KeypointClip;
use signbot::side::Side;
use signbot_cerebral::error::Error;
use signbot_cerebral::generate::pose_dictionary::{active_span, resample, PoseDictionary};

/// The lexicon folder; fails (not skips) when the variable is unset.
fn lexicon() -> PathBuf {
    let dir = std::env::var_os("SIGNBOT_FINGERSPELLING_LEXICON").unwrap_or_else(|| {
        panic!(
            "SIGNBOT_FINGERSPELLING_LEXICON is not set: point it at spoken-to-signed's \
             assets/fingerspelling_lexicon folder (pip install spoken-to-signed; e.g. \
             target/pyenv/lib/python3.11/site-packages/spoken_to_signed/assets/fingerspelling_lexicon)"
        )
    });
    let dir = PathBuf::from(dir);
    assert!(
        dir.join("index.csv").is_file(),
        "SIGNBOT_FINGERSPELLING_LEXICON={} has no index.csv",
        dir.display()
    );
    dir
}

/// A hand's shape: landmarks relative to the wrist over the palm length (wrist → middle MCP).
fn shape(clip: &KeypointClip, frame: usize) -> Option<Vec<Vector3<f64>>> {
    let h = clip.hand(frame, Side::Right)?;
    let w = Vector3::from(h[0]);
    let palm = (Vector3::from(h[9]) - w).norm().max(1e-9);
    Some(h.iter().map(|p| (Vector3::from(*p) - w) / palm).collect())
}

fn distance(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).norm()).sum::<f64>() / a.len() as f64
}

#[test]
fn cab_is_fingerspelled_from_three_recordings() {
    let t0 = std::time::Instant::now();
    let d = PoseDictionary::open(&lexicon(), "ase", "en").unwrap();
    assert_eq!(d.letters().len(), 26);
    let signed = d.sign("cab").unwrap();
    eprintln!("signed \"cab\" in {:?}", t0.elapsed());
    assert_eq!(signed.glosses, ["fs:C-A-B"]);
    let clip = &signed.clip;
    clip.validate().unwrap();
    assert_eq!(clip.text.as_deref(), Some("cab"));
    assert_eq!(signed.segments, [(0, clip.frames())]);

    // The trimmed parts: each letter cut to its active span and capped at 0.8 s, the last
    // stretched ×2 first.
    let letters = d.spell("cab").unwrap();
    let words: Vec<&str> = letters.iter().map(|e| e.word.as_str()).collect();
    assert_eq!(words, ["C", "A", "B"]);
    let options = d.options().stitch.clone();
    let mut parts = Vec::new();
    let mut lengths = Vec::new();
    for (k, e) in letters.iter().enumerate() {
        let (mut c, _) = d.clip(e).unwrap();
        assert!(c.frames() >= 10, "{}: {} frames", e.word, c.frames());
        if k == 2 {
            c = resample(&c, 2 * c.frames());
        }
        let (a, b) = active_span(&c);
        let cap = (options.max_sign_seconds.unwrap() * c.fps).round() as usize;
        lengths.push((b - a).min(cap));
        parts.push(c.slice(a, b));
    }
    let sum: usize = lengths.iter().sum();
    let fps = clip.fps;
    let window = (options.window * fps).ceil() as usize;
    let gaps = 2 * (options.gap_seconds * fps) as usize;
    let n = clip.frames();
    eprintln!("parts {lengths:?} (sum {sum}), stitched {n} frames at {fps} fps");
    assert!(
        n <= sum + gaps && n + 2 * 2 * window >= sum,
        "{n} frames against {sum} frames of trimmed parts"
    );

    // The dominant hand is there throughout, and each letter's hand shape shows in its third.
    let present = (0..n)
        .filter(|&f| clip.hand(f, Side::Right).is_some())
        .count();
    assert!(
        present * 100 >= 95 * n,
        "right hand in {present} of {n} frames"
    );
    let references: Vec<Vec<Vector3<f64>>> = parts
        .iter()
        .map(|c| shape(c, c.frames() / 2).expect("the letter's hand"))
        .collect();
    for (k, word) in words.iter().enumerate() {
        let third = (k * n / 3)..((k + 1) * n / 3);
        assert!(
            third.clone().all(|f| clip.hand(f, Side::Right).is_some()),
            "no hand somewhere in {word}'s frames {third:?}"
        );
        let f = (2 * k + 1) * n / 6;
        let s = shape(clip, f).unwrap();
        let d: Vec<f64> = references.iter().map(|r| distance(&s, r)).collect();
        let nearest = d
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        assert_eq!(
            nearest, k,
            "frame {f} looks like {} ({d:?})",
            words[nearest]
        );
    }
}

#[test]
fn unknown_language_pair_lists_the_available_ones() {
    let e = PoseDictionary::open(&lexicon(), "xsl", "en").unwrap_err();
    let message = e.to_string();
    match e {
        Error::LanguagePair { available, .. } => {
            assert!(available.len() >= 20, "{available:?}");
            assert!(available.iter().any(|p| p == "ase/en"), "{available:?}");
            assert!(available.iter().any(|p| p == "gsg/de"), "{available:?}");
        }
        e => panic!("{e}"),
    }
    assert!(
        message.contains("\"xsl\"") && message.contains("ase/en"),
        "{message}"
    );
}

#[test]
fn a_word_with_a_missing_letter_errors() {
    let d = PoseDictionary::open(&lexicon(), "ase", "en").unwrap();
    let e = d.sign("the café is open").unwrap_err();
    let message = e.to_string();
    match e {
        Error::MissingLetters { word, letters, .. } => {
            assert_eq!(word, "café");
            assert_eq!(letters, ["é"]);
        }
        e => panic!("{e}"),
    }
    assert!(
        message.contains("café") && message.contains('é'),
        "{message}"
    );
}

#[test]
fn a_malformed_index_errors_with_the_line() {
    let dir = std::env::temp_dir().join(format!("signbot-pose-index-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let source = lexicon().join("index.csv");
    let text = std::fs::read_to_string(&source).unwrap();
    let mut lines: Vec<String> = text.lines().take(5).map(str::to_owned).collect();
    // Line 4: the end is not a number.
    let mut fields: Vec<&str> = lines[3].split(',').collect();
    fields[4] = "three seconds";
    lines[3] = fields.join(",");
    std::fs::write(dir.join("index.csv"), lines.join("\n")).unwrap();
    let e = PoseDictionary::open(Path::new(&dir), "ase", "en").unwrap_err();
    let message = e.to_string();
    assert!(
        matches!(e, Error::Dictionary { .. })
            && message.contains("line 4")
            && message.contains("three seconds"),
        "{message}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
