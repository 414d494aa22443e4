//! signbot's `.pose` reader ([`PoseKeypoints`]) against pose-format's own reader (`Pose.read`,
//! pose-format 0.15.0), on real MediaPipe-holistic recordings.
//!
//! * The three committed recordings in `tests/fixtures/pose/real/` (from spoken-to-signed 0.4.0,
//!   MIT; see the README there) against `pose_format_golden.json`, which
//!   `scripts/golden/pose_format_golden.py --out` wrote from pose-format: header, fps, counts,
//!   CRC-32 of the float32 bytes of data and confidence, the masked points, sampled values as
//!   float32 bit patterns. Exact: no tolerance anywhere.
//! * The same script's `--check` (the committed golden is what pose-format reads today).
//! * Every `.pose` file of the spoken-to-signed fingerspelling lexicon
//!   (`SIGNBOT_FINGERSPELLING_LEXICON`), summarised by the script run through `SIGNBOT_PYTHON`
//!   into this crate's target temp dir. Both variables are set by `scripts/test.sh`; these tests
//!   fail, rather than skip, when they are not.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;
use signbot_motion_io::PoseKeypoints;

/// The number of recordings spoken-to-signed 0.4.0 ships in its fingerspelling lexicon.
const LEXICON_FILES: usize = 600;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/pose/real")
}

fn script() -> PathBuf {
    workspace_root().join("scripts/golden/pose_format_golden.py")
}

fn env_path(name: &str, what: &str) -> PathBuf {
    match std::env::var_os(name) {
        Some(v) if !v.is_empty() => PathBuf::from(v),
        _ => panic!(
            "{name} is not set: it must be {what}. scripts/test.sh sets it (it installs \
             scripts/requirements-test*.txt into target/pyenv); this test fails rather than skip"
        ),
    }
}

fn python() -> PathBuf {
    env_path(
        "SIGNBOT_PYTHON",
        "a Python with pose-format 0.15.0 and numpy (target/pyenv/bin/python)",
    )
}

fn run_script(args: &[&std::ffi::OsStr]) {
    let py = python();
    let out = Command::new(&py)
        .arg(script())
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run SIGNBOT_PYTHON={}: {e}", py.display()));
    assert!(
        out.status.success(),
        "{} {} {:?} failed ({}):\n{}\n{}",
        py.display(),
        script().display(),
        args,
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn load_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// CRC-32 (IEEE, as Python's `zlib.crc32`).
fn crc32(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// The little-endian bytes of float32 values (what numpy's `tobytes` gives for `<f4`).
fn f32_bytes(values: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(4 * values.len());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

#[test]
fn crc32_is_zlibs() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
}

fn uint(v: &Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("golden `{key}` is not an unsigned integer: {}", v[key]))
}

/// Every difference between what signbot read and what pose-format read, as messages.
///
/// `header` is the golden header, or `None` when this very header (equal as a [`PoseHeader`])
/// was already compared with the same golden header for another file.
///
/// [`PoseHeader`]: signbot_motion_io::PoseHeader
fn differences(
    name: &str,
    got: &PoseKeypoints,
    header: Option<&Value>,
    want: &Value,
) -> Vec<String> {
    let mut out = Vec::new();
    let mut eq = |what: &str, a: String, b: String| {
        if a != b {
            out.push(format!(
                "{name}: {what}: signbot reads {a}, pose-format {b}"
            ));
        }
    };
    let h = &got.header;
    if let Some(header) = header {
        header_differences(&mut eq, h, header);
    }
    body_differences(&mut eq, got, want);
    out
}

fn header_differences(
    eq: &mut impl FnMut(&str, String, String),
    h: &signbot_motion_io::PoseHeader,
    header: &Value,
) {
    eq(
        "version (f32 bits)",
        h.version.to_bits().to_string(),
        uint(header, "version_f32_bits").to_string(),
    );
    for key in ["width", "height", "depth"] {
        let v = match key {
            "width" => h.width,
            "height" => h.height,
            _ => h.depth,
        };
        eq(key, v.to_string(), uint(header, key).to_string());
    }
    let comps = header["components"].as_array().expect("golden components");
    eq(
        "component count",
        h.components.len().to_string(),
        comps.len().to_string(),
    );
    for (i, (c, w)) in h.components.iter().zip(comps).enumerate() {
        let what = |s: &str| format!("component {i} ({}) {s}", c.name);
        eq(
            &what("name"),
            c.name.clone(),
            w["name"].as_str().unwrap().into(),
        );
        eq(
            &what("format"),
            c.format.clone(),
            w["format"].as_str().unwrap().into(),
        );
        let points: Vec<String> = w["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_str().unwrap().to_owned())
            .collect();
        eq(
            &what("points"),
            format!("{:?}", c.points),
            format!("{points:?}"),
        );
        let limbs: Vec<(u16, u16)> = w["limbs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| (l[0].as_u64().unwrap() as u16, l[1].as_u64().unwrap() as u16))
            .collect();
        eq(
            &what("limbs"),
            format!("{:?}", c.limbs),
            format!("{limbs:?}"),
        );
        let colors: Vec<[u16; 3]> = w["colors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| std::array::from_fn(|k| c[k].as_u64().unwrap() as u16))
            .collect();
        eq(
            &what("colours"),
            format!("{:?}", c.colors),
            format!("{colors:?}"),
        );
    }
}

fn body_differences(eq: &mut impl FnMut(&str, String, String), got: &PoseKeypoints, want: &Value) {
    eq(
        "fps (f32 bits)",
        got.fps.to_bits().to_string(),
        uint(want, "fps_f32_bits").to_string(),
    );
    for (key, v) in [
        ("frames", got.frames),
        ("people", got.people),
        ("points", got.points),
        ("dims", got.dims),
    ] {
        eq(key, v.to_string(), uint(want, key).to_string());
    }
    let shape = |key: &str| -> String {
        let dims: Vec<u64> = want[key]
            .as_array()
            .unwrap_or_else(|| panic!("golden `{key}`"))
            .iter()
            .map(|d| d.as_u64().unwrap())
            .collect();
        format!("{dims:?}")
    };
    eq(
        "data shape",
        format!("{:?}", [got.frames, got.people, got.points, got.dims]),
        shape("data_shape"),
    );
    eq(
        "confidence shape",
        format!("{:?}", [got.frames, got.people, got.points]),
        shape("confidence_shape"),
    );
    eq(
        "data bytes",
        (4 * got.data.len()).to_string(),
        uint(want, "data_bytes").to_string(),
    );
    eq(
        "data CRC-32",
        format!("{:08x}", crc32(&f32_bytes(&got.data))),
        format!("{:08x}", uint(want, "data_crc32")),
    );
    eq(
        "confidence bytes",
        (4 * got.confidence.len()).to_string(),
        uint(want, "confidence_bytes").to_string(),
    );
    eq(
        "confidence CRC-32",
        format!("{:08x}", crc32(&f32_bytes(&got.confidence))),
        format!("{:08x}", uint(want, "confidence_crc32")),
    );
    let mut mask = Vec::with_capacity(got.confidence.len());
    for f in 0..got.frames {
        for p in 0..got.people {
            for k in 0..got.points {
                mask.push(got.is_masked(f, p, k) as u8);
            }
        }
    }
    eq(
        "masked points",
        mask.iter().filter(|&&m| m == 1).count().to_string(),
        uint(want, "masked_count").to_string(),
    );
    eq(
        "mask CRC-32",
        format!("{:08x}", crc32(&mask)),
        format!("{:08x}", uint(want, "mask_crc32")),
    );
}

/// The full golden of a committed fixture: the masked points one by one and the samples.
fn full_differences(name: &str, got: &PoseKeypoints, want: &Value) -> Vec<String> {
    let mut out = Vec::new();
    let listed: BTreeSet<(usize, usize, usize)> = want["masked_points"]
        .as_array()
        .expect("golden masked_points")
        .iter()
        .map(|m| {
            let i = |k: usize| m[k].as_u64().unwrap() as usize;
            (i(0), i(1), i(2))
        })
        .collect();
    let mut masked = BTreeSet::new();
    for f in 0..got.frames {
        for p in 0..got.people {
            for k in 0..got.points {
                if got.is_masked(f, p, k) {
                    masked.insert((f, p, k));
                }
            }
        }
    }
    if masked != listed {
        let extra: Vec<_> = masked.difference(&listed).take(5).collect();
        let missing: Vec<_> = listed.difference(&masked).take(5).collect();
        out.push(format!(
            "{name}: masked points differ: signbot masks {extra:?}… that pose-format does not, \
             and does not mask {missing:?}…"
        ));
    }
    let samples = want["samples"].as_array().expect("golden samples");
    if samples.is_empty() {
        out.push(format!("{name}: the golden has no samples"));
    }
    for s in samples {
        let (f, p, k) = (
            uint(s, "frame") as usize,
            uint(s, "person") as usize,
            uint(s, "point") as usize,
        );
        let i = (f * got.people + p) * got.points + k;
        let at = format!("{name}: frame {f} person {p} point {k}");
        let conf = got.confidence.get(i).map(|c| c.to_bits() as u64);
        if conf != Some(uint(s, "confidence_f32_bits")) {
            out.push(format!(
                "{at}: confidence bits {conf:?}, pose-format {}",
                s["confidence_f32_bits"]
            ));
        }
        let bits: Vec<u64> = got
            .data
            .get(i * got.dims..(i + 1) * got.dims)
            .unwrap_or(&[])
            .iter()
            .map(|v| v.to_bits() as u64)
            .collect();
        let want_bits: Vec<u64> = s["data_f32_bits"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.as_u64().unwrap())
            .collect();
        if bits != want_bits {
            out.push(format!(
                "{at}: data bits {bits:?}, pose-format {want_bits:?}"
            ));
        }
        let want_masked = s["masked"].as_bool().unwrap();
        if got.point(f, p, k).is_none() != want_masked {
            out.push(format!(
                "{at}: masked {}, pose-format {want_masked}",
                !want_masked
            ));
        }
        if let Some(xyz) = got.point(f, p, k) {
            let decimals: Vec<f32> = s["data"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap() as f32)
                .collect();
            if xyz != decimals.as_slice() {
                out.push(format!("{at}: point {xyz:?}, pose-format {decimals:?}"));
            }
        }
    }
    out
}

fn header_of<'a>(golden: &'a Value, file: &Value) -> &'a Value {
    let i = uint(file, "header") as usize;
    golden["headers"]
        .get(i)
        .unwrap_or_else(|| panic!("golden header index {i} out of range"))
}

fn assert_none(problems: Vec<String>, checked: usize) {
    assert!(
        problems.is_empty(),
        "{} difference(s) between signbot's reader and pose-format over {checked} file(s); \
         the first ones:\n{}",
        problems.len(),
        problems
            .iter()
            .take(20)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn committed_real_recordings_read_as_pose_format_reads_them() {
    let golden = load_json(&fixtures().join("pose_format_golden.json"));
    assert_eq!(
        golden["pose_format"], "0.15.0",
        "golden written by another pose-format"
    );
    let files = golden["files"].as_object().expect("golden files");
    let on_disk: BTreeSet<String> = std::fs::read_dir(fixtures())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".pose"))
        .collect();
    let listed: BTreeSet<String> = files.keys().cloned().collect();
    assert_eq!(
        on_disk, listed,
        "the .pose fixtures and the golden's files differ"
    );
    assert_eq!(listed.len(), 3);
    let mut problems = Vec::new();
    for (name, want) in files {
        let got = PoseKeypoints::read(fixtures().join(name))
            .unwrap_or_else(|e| panic!("signbot cannot read {name}, pose-format can: {e}"));
        problems.extend(differences(
            name,
            &got,
            Some(header_of(&golden, want)),
            want,
        ));
        problems.extend(full_differences(name, &got, want));
        // Real recordings mask points (a hand out of view): the fixtures exercise the mask.
        assert!(uint(want, "masked_count") > 0, "{name}: nothing masked");
    }
    assert_none(problems, files.len());
}

#[test]
fn committed_golden_is_what_pose_format_reads_today() {
    run_script(&["--check".as_ref(), fixtures().as_os_str()]);
}

#[test]
fn every_lexicon_recording_reads_as_pose_format_reads_it() {
    let lexicon = env_path(
        "SIGNBOT_FINGERSPELLING_LEXICON",
        "the fingerspelling_lexicon folder of spoken-to-signed 0.4.0 (600 .pose files, index.csv)",
    );
    assert!(
        lexicon.join("index.csv").is_file(),
        "SIGNBOT_FINGERSPELLING_LEXICON={} has no index.csv",
        lexicon.display()
    );
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pose_format_lexicon_summary.json");
    let _ = std::fs::remove_file(&out);
    run_script(&[
        "--summary".as_ref(),
        lexicon.as_os_str(),
        "--json".as_ref(),
        out.as_os_str(),
    ]);
    let golden = load_json(&out);
    let files = golden["files"].as_object().expect("summary files");

    // Every recording on disk is in the summary, and every one index.csv names.
    let mut on_disk = BTreeSet::new();
    let mut stack = vec![lexicon.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "pose") {
                let rel = path.strip_prefix(&lexicon).unwrap();
                on_disk.insert(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let listed: BTreeSet<String> = files.keys().cloned().collect();
    assert_eq!(
        on_disk, listed,
        "the summary does not cover the lexicon's .pose files"
    );
    assert_eq!(
        listed.len(),
        LEXICON_FILES,
        "spoken-to-signed 0.4.0 ships {LEXICON_FILES} recordings; {} has {}",
        lexicon.display(),
        listed.len()
    );
    let index = std::fs::read_to_string(lexicon.join("index.csv")).unwrap();
    for line in index.lines().skip(1).filter(|l| !l.is_empty()) {
        let rel = line.split(',').next().unwrap();
        assert!(
            listed.contains(rel),
            "index.csv names {rel}, which is not in the lexicon"
        );
    }

    let mut problems = Vec::new();
    // The headers already compared field by field, with the golden header index they matched.
    let mut verified: Vec<(u64, signbot_motion_io::PoseHeader)> = Vec::new();
    for (rel, want) in files {
        match PoseKeypoints::read(lexicon.join(rel)) {
            Ok(got) => {
                let index = uint(want, "header");
                let seen = verified
                    .iter()
                    .any(|(i, h)| *i == index && *h == got.header);
                let header = (!seen).then(|| header_of(&golden, want));
                let found = differences(rel, &got, header, want);
                if !seen && found.is_empty() {
                    verified.push((index, got.header.clone()));
                }
                problems.extend(found);
            }
            Err(e) => problems.push(format!(
                "{rel}: signbot refuses it, pose-format reads it: {e}"
            )),
        }
    }
    assert_none(problems, files.len());
}
