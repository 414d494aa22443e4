//! Hostile and careless input (issue 21): devices and FIFOs, pickle and zip bombs, absurd frame
//! rates, files of no known format, old pickle protocols, shared rows and deep nesting. Every
//! case is refused (or read) at once, with a message that says what it is, and none allocates
//! in proportion to what the file claims rather than what it holds.
//!
//! The tests assume `SIGNBOT_MAX_INPUT_MB` is not set (the default limit of 512 MiB).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use signbot_core::limits::{MAX_NESTING_DEPTH, MAX_PICKLE_OBJECTS};
use signbot_core::motion::{SmplxClip, POSE_VALUES};
use signbot_motion_io::{
    clip_from_bytes, clip_to_json, detect, read_amass_npz, read_clip, read_keypoint_clip,
    read_motion, read_reference, read_signavatars_pkl, read_soke_dir, signavatars_from_bytes,
    soke_from_frame_bytes, MotionError, MotionFileKind, PoseKeypoints,
};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-hostile-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `data` as a gzip stream (what joblib writes with `compress=('gzip', …)`).
fn gzip(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 255];
    out.extend(miniz_oxide::deflate::compress_to_vec(data, 1));
    out.extend_from_slice(&crc32fast::hash(data).to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out
}

/// A protocol-2 pickle of `{'smplx': <list>}` whose list `items` builds (between MARK and
/// APPENDS).
fn smplx_list_pickle(items: &[u8]) -> Vec<u8> {
    let mut p = b"\x80\x02}q\x00X\x05\x00\x00\x00smplxq\x01]q\x02(".to_vec();
    p.extend_from_slice(items);
    p.extend_from_slice(b"es.");
    p
}

fn binfloat(v: f64) -> Vec<u8> {
    let mut b = vec![b'G'];
    b.extend_from_slice(&v.to_be_bytes());
    b
}

/// `[[row] * rows]`: one row list of 182 floats, referenced `rows` times (memo BINGET), as
/// Python pickles `[[...] * 182] * T`.
fn shared_rows_pickle(rows: usize) -> Vec<u8> {
    let mut items = b"]q\x03(".to_vec();
    for i in 0..182 {
        items.extend(binfloat(0.001 * i as f64));
    }
    items.push(b'e');
    for _ in 1..rows {
        items.extend_from_slice(b"h\x03");
    }
    smplx_list_pickle(&items)
}

fn clip() -> SmplxClip {
    SmplxClip {
        fps: 30.0,
        poses: vec![0.0; 2 * POSE_VALUES],
        trans: vec![0.0; 6],
        betas: vec![],
        flat_hand_mean: false,
        text: None,
    }
}

#[test]
fn dev_zero_and_a_fifo_are_refused_at_once_by_every_reader() {
    let dir = temp_dir("fifo");
    let fifo = dir.join("pipe.pkl");
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(status.success());
    for (path, what) in [
        (Path::new("/dev/zero"), "a character device"),
        (fifo.as_path(), "a FIFO"),
        (dir.as_path(), "a folder"),
    ] {
        let start = Instant::now();
        let errors: Vec<MotionError> = vec![
            read_motion(path).unwrap_err(),
            read_clip(path).unwrap_err(),
            detect(path).unwrap_err(),
            read_amass_npz(path).unwrap_err(),
            read_signavatars_pkl(path).unwrap_err(),
            read_reference(path).unwrap_err(),
            PoseKeypoints::read(path).unwrap_err(),
            read_keypoint_clip(path).unwrap_err(),
        ];
        for e in errors {
            assert!(matches!(e, MotionError::Input { .. }), "{e}");
            let msg = e.to_string();
            assert!(
                msg.contains(what) && msg.contains("not a regular file"),
                "{msg}"
            );
        }
        assert!(start.elapsed() < Duration::from_secs(5), "{path:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_gzip_pickle_bomb_of_dup_and_appends_is_refused_by_the_object_limit() {
    // One float, then DUP a million times over the object limit: 6 bytes of gzip per KB.
    let mut items = binfloat(0.0);
    items.extend(std::iter::repeat_n(b'2', MAX_PICKLE_OBJECTS + 1_000_000));
    let bomb = gzip(&smplx_list_pickle(&items));
    assert!(bomb.len() < 64 << 10, "{}", bomb.len());
    let e = signavatars_from_bytes(&bomb, Path::new("dup.pkl")).unwrap_err();
    assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("MAX_PICKLE_OBJECTS") && msg.contains(&MAX_PICKLE_OBJECTS.to_string()),
        "{msg}"
    );
}

#[test]
fn a_gzip_pickle_bomb_of_memo_gets_is_refused_by_the_object_limit() {
    let mut items = binfloat(0.0);
    items.extend_from_slice(b"q\x04");
    for _ in 0..MAX_PICKLE_OBJECTS + 1000 {
        items.extend_from_slice(b"h\x04");
    }
    let bomb = gzip(&smplx_list_pickle(&items));
    let e = signavatars_from_bytes(&bomb, Path::new("memo.pkl")).unwrap_err();
    assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
    assert!(e.to_string().contains("MAX_PICKLE_OBJECTS"), "{e}");
}

#[test]
fn shared_rows_read_as_a_two_dimensional_array() {
    let p = shared_rows_pickle(50);
    let clip = signavatars_from_bytes(&p, Path::new("shared.pkl")).unwrap();
    assert_eq!(clip.frames(), 50);
    // Row value 5 (in the root/body block) of the last frame.
    assert!((clip.poses[49 * POSE_VALUES + 5] - 0.005).abs() < 1e-12);
    // cam_trans [179:182] is the translation.
    assert!((clip.trans[49 * 3] - 0.179).abs() < 1e-12);
}

#[test]
fn shared_rows_expanding_past_the_byte_limit_are_refused_before_expanding() {
    // 800 KB of BINGETs for 400 000 rows: 73 million values, 580 MB as f64.
    let p = shared_rows_pickle(400_000);
    let start = Instant::now();
    let e = signavatars_from_bytes(&p, Path::new("shared.pkl")).unwrap_err();
    assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("(400000, 182)"), "{msg}");
    assert!(msg.contains("SIGNBOT_MAX_INPUT_MB"), "{msg}");
    assert!(start.elapsed() < Duration::from_secs(20));
}

#[test]
fn pickle_marks_nested_past_the_depth_limit_are_refused() {
    let mut p = b"\x80\x02".to_vec();
    p.extend(std::iter::repeat_n(b'(', MAX_NESTING_DEPTH + 1));
    p.push(b'.');
    let e = signavatars_from_bytes(&p, Path::new("deep.pkl")).unwrap_err();
    assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
    assert!(e.to_string().contains("MAX_NESTING_DEPTH"), "{e}");
}

/// `{'smplx': [[0.0, 0.5, …] × 182] × 2}` as Python 2 writes it with protocol 0 (text opcodes).
fn protocol_0_pickle() -> Vec<u8> {
    let mut p = b"(dp0\nVsmplx\np1\n(lp2\n".to_vec();
    for r in 0..2 {
        p.extend_from_slice(format!("(lp{}\n", 3 + r).as_bytes());
        for i in 0..182 {
            p.extend_from_slice(format!("F{}\na", 0.5 * i as f64).as_bytes());
        }
        p.push(b'a');
    }
    p.extend_from_slice(b"s.");
    p
}

/// The same in protocol 1 (binary opcodes, no PROTO header).
fn protocol_1_pickle() -> Vec<u8> {
    let mut p = b"}q\x00(X\x05\x00\x00\x00smplxq\x01]q\x02(".to_vec();
    for r in 0..2u8 {
        p.extend_from_slice(&[b']', b'q', 3 + r, b'(']);
        for i in 0..182 {
            p.extend(binfloat(0.5 * i as f64));
        }
        p.push(b'e');
    }
    p.extend_from_slice(b"eu.");
    p
}

#[test]
fn protocol_0_and_1_pickles_are_detected_and_read() {
    let dir = temp_dir("protocols");
    for (name, bytes) in [
        ("p0.pkl", protocol_0_pickle()),
        ("p1.pkl", protocol_1_pickle()),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        assert_eq!(detect(&path).unwrap(), MotionFileKind::Pickle, "{name}");
        let clip = read_clip(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(clip.frames(), 2, "{name}");
        assert_eq!(clip.poses[POSE_VALUES + 3], 1.5, "{name}");
        assert!(read_motion(&path).is_ok(), "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_and_unrecognised_files_say_what_they_are() {
    let dir = temp_dir("unknown");
    let cases: [(&str, &[u8], &str); 4] = [
        ("empty.pkl", b"", "empty file"),
        (
            "random.npz",
            &[0x13, 0x37, 0xde, 0xad, 0xbe, 0xef, 1, 2, 3, 4],
            "not a motion file (unrecognised format: starts with bytes 13 37 de ad be ef 01 02 …",
        ),
        (
            "text.json",
            b"hello world",
            "not a motion file (unrecognised format: starts with `hello wo` …",
        ),
        ("list.json", b"[1, 2, 3]", "not a motion file"),
    ];
    for (name, bytes, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        for e in [
            read_motion(&path).unwrap_err(),
            read_clip(&path).unwrap_err(),
            detect(&path).unwrap_err(),
        ] {
            let msg = e.to_string();
            assert!(msg.contains(expected), "{name}: {msg}");
            assert!(!msg.contains("JSON"), "{name}: {msg}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A zip archive of `(name, deflated, contents, declared uncompressed size)` members.
fn zip(members: &[(&str, bool, &[u8], u32)]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for &(name, deflated, contents, declared) in members {
        let data = if deflated {
            miniz_oxide::deflate::compress_to_vec(contents, 6)
        } else {
            contents.to_vec()
        };
        let method = if deflated { 8u8 } else { 0 };
        let offset = out.len() as u32;
        let fields = |v: &mut Vec<u8>| {
            v.extend_from_slice(&[20, 0, 0, 0, method, 0, 0, 0, 0, 0]);
            v.extend_from_slice(&crc32fast::hash(contents).to_le_bytes());
            v.extend_from_slice(&(data.len() as u32).to_le_bytes());
            v.extend_from_slice(&declared.to_le_bytes());
            v.extend_from_slice(&(name.len() as u16).to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes());
        };
        out.extend_from_slice(b"PK\x03\x04");
        fields(&mut out);
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(&data);
        central.extend_from_slice(b"PK\x01\x02\x14\x00");
        fields(&mut central);
        // Comment length, disk, internal and external attributes.
        central.extend_from_slice(&[0; 10]);
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(name.as_bytes());
    }
    let cd = out.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(b"PK\x05\x06\0\0\0\0");
    let n = (members.len() as u16).to_le_bytes();
    out.extend_from_slice(&[n[0], n[1], n[0], n[1]]);
    out.extend_from_slice(&(central.len() as u32).to_le_bytes());
    out.extend_from_slice(&cd.to_le_bytes());
    out.extend_from_slice(&[0, 0]);
    out
}

/// A version 1.0 `.npy` of `header` (a Python dict literal) and `data`.
fn npy(header: &str, data: &[u8]) -> Vec<u8> {
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

#[test]
fn an_npz_member_declared_over_the_byte_limit_is_refused_before_inflating() {
    let fps = npy(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (), }",
        &30.0f64.to_le_bytes(),
    );
    // `poses.npy` says it inflates to 4 GB (over the 512 MiB limit); its data is 1 KB.
    let z = zip(&[
        ("mocap_frame_rate.npy", false, &fps, fps.len() as u32),
        ("poses.npy", true, &[0u8; 1024], 0xFFFF_FF00),
    ]);
    let dir = temp_dir("npz");
    let path = dir.join("bomb.npz");
    std::fs::write(&path, &z).unwrap();
    let e = read_amass_npz(&path).unwrap_err();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("`poses.npy`")
            && msg.contains("4294967040 bytes")
            && msg.contains("SIGNBOT_MAX_INPUT_MB"),
        "{msg}"
    );
}

#[test]
fn absurd_frame_rates_are_refused_where_clips_are_read() {
    let json = clip_to_json(&clip()).unwrap();
    assert!(json.contains("\"fps\": 30.0"), "{json}");
    for fps in ["1e-6", "1e300", "0.0", "-24.0"] {
        let bad = json.replace("\"fps\": 30.0", &format!("\"fps\": {fps}"));
        let e = clip_from_bytes(bad.as_bytes(), Path::new("clip.json")).unwrap_err();
        assert!(matches!(e, MotionError::BadFps { .. }), "{fps}: {e}");
        assert!(e.to_string().contains("accepted are 0.1 to 10000"), "{e}");
        assert!(e.to_string().len() < 200, "{e}");
    }
    // SOKE frame rates come from the caller (the CLI's --soke-fps): refused before reading.
    for fps in [1e-9, 1e12, f64::NAN] {
        let e = soke_from_frame_bytes(Path::new("soke"), &[], fps).unwrap_err();
        assert!(matches!(e, MotionError::BadFps { .. }), "{fps}: {e}");
        let dir = temp_dir("soke");
        let e = read_soke_dir(&dir, fps).unwrap_err();
        assert!(matches!(e, MotionError::BadFps { .. }), "{fps}: {e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn json_nested_past_the_reader_limit_says_so() {
    let deep = format!(
        "{{\"format\": \"signbot.smplx_clip\", \"x\": {}{}}}",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let e = clip_from_bytes(deep.as_bytes(), Path::new("deep.json")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("nested more than 128 deep"), "{msg}");
}
