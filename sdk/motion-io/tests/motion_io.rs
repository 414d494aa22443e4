//! The motion file readers and writers (`signbot_motion_io`) against committed fixtures.
//!
//! The fixtures in `tests/fixtures/motion/` are written by
//! `scripts/fixtures/make_motion_fixtures.py` with numpy, joblib and pickle themselves, and
//! `expected.json` holds what each reader must return, computed there independently of the Rust
//! mapping code. The `.pose` fixture and its expected values are copies of the pose-format
//! reference vector (`pose_format_tiny_fixture.json`). The last tests mutate every fixture
//! (truncations, bit flips) and check that no reader panics and that whatever a reader accepts
//! is valid.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use serde_json::Value;
use signbot_core::motion::{RobotReference, SmplxClip, POSE_VALUES};
use signbot_motion_io::{self as io, MotionError, NativeFormat, PoseKeypoints};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/motion")
        .join(name)
}

fn json_file(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture(name)).unwrap()).unwrap()
}

fn expected() -> Value {
    json_file("expected.json")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Equal up to how serde_json (without `float_roundtrip`) reads expected.json: 1 ulp.
fn close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            a == b || (a - b).abs() <= 2.0 * f64::EPSILON * b.abs(),
            "{what}[{i}]: {a} != {b}"
        );
    }
}

fn assert_clip(clip: &SmplxClip, want: &Value) {
    clip.validate().unwrap();
    assert_eq!(clip.fps, want["fps"].as_f64().unwrap());
    assert_eq!(clip.frames(), want["frames"].as_u64().unwrap() as usize);
    assert_eq!(
        clip.flat_hand_mean,
        want["flat_hand_mean"].as_bool().unwrap()
    );
    assert_eq!(clip.text.as_deref(), want["text"].as_str());
    close("poses", &clip.poses, &floats(&want["poses"]));
    close("trans", &clip.trans, &floats(&want["trans"]));
    close("betas", &clip.betas, &floats(&want["betas"]));
}

fn clip_want(name: &str) -> Value {
    expected()["clips"][name].clone()
}

/// A scratch folder under the target directory, emptied.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("motion_io")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// ---------------------------------------------------------------------------------------------
// AMASS-style npz

#[test]
fn amass_smplx_npz() {
    let clip = io::read_amass_npz(fixture("amass_smplx.npz")).unwrap();
    assert_clip(&clip, &clip_want("amass_smplx.npz"));
    assert!(clip.flat_hand_mean, "AMASS is flat-hand (no mean)");
    assert_eq!(clip.betas.len(), 16);
}

#[test]
fn amass_smplh_npz_is_mapped_to_the_smplx_layout() {
    let clip = io::read_amass_npz(fixture("amass_smplh.npz")).unwrap();
    assert_clip(&clip, &clip_want("amass_smplh.npz"));
    for f in 0..clip.frames() {
        assert!(
            clip.pose(f)[66..75].iter().all(|&x| x == 0.0),
            "jaw and eyes are zero"
        );
    }
    assert_eq!(clip.fps, 60.0, "mocap_framerate (the SMPL+H spelling)");
}

#[test]
fn amass_split_keys_and_memory_layouts() {
    let clip = io::read_amass_npz(fixture("amass_split.npz")).unwrap();
    assert_clip(&clip, &clip_want("amass_split.npz"));
    let clip = io::read_amass_npz(fixture("amass_fortran_be.npz")).unwrap();
    assert_clip(&clip, &clip_want("amass_fortran_be.npz"));
}

#[test]
fn bad_npz_files_name_what_is_wrong() {
    let err = |name: &str| io::read_amass_npz(fixture(name)).unwrap_err();
    match err("amass_nan.npz") {
        MotionError::NonFinite {
            key,
            frame,
            index,
            file,
            ..
        } => {
            assert_eq!((key.as_str(), frame, index), ("poses", 1, 70));
            assert!(file.ends_with("amass_nan.npz"));
        }
        e => panic!("{e}"),
    }
    assert!(matches!(err("amass_zero_fps.npz"), MotionError::BadFps { fps, .. } if fps == 0.0));
    assert!(matches!(
        err("amass_no_frames.npz"),
        MotionError::NoFrames { .. }
    ));
    match err("amass_bad_width.npz") {
        MotionError::Shape {
            key,
            expected,
            found,
            ..
        } => {
            assert_eq!((key.as_str(), found), ("poses", vec![2, 160]));
            assert!(expected.contains("(T, 165)") && expected.contains("(T, 156)"));
        }
        e => panic!("{e}"),
    }
    match err("amass_int_poses.npz") {
        MotionError::Dtype { key, found, .. } => {
            assert_eq!((key.as_str(), found.as_str()), ("poses", "<i4"))
        }
        e => panic!("{e}"),
    }
    assert!(
        matches!(err("amass_no_trans.npz"), MotionError::MissingKey { key, .. } if key == "trans")
    );
    match err("amass_trans_frames.npz") {
        MotionError::Shape {
            key,
            expected,
            found,
            ..
        } => assert_eq!(
            (key.as_str(), expected.as_str(), found),
            ("trans", "(2, 3)", vec![3, 3])
        ),
        e => panic!("{e}"),
    }
    assert!(matches!(err("expected.json"), MotionError::NotZip { .. }));
    assert!(matches!(err("no_such_file.npz"), MotionError::Io { .. }));
    // Messages carry the file and the key.
    let msg = err("amass_nan.npz").to_string();
    assert!(
        msg.contains("amass_nan.npz") && msg.contains("poses") && msg.contains("frame 1"),
        "{msg}"
    );
}

#[test]
fn truncated_npz_is_refused() {
    let bytes = std::fs::read(fixture("amass_smplx.npz")).unwrap();
    for n in [0, 10, 100, bytes.len() / 2, bytes.len() - 1] {
        let e = io::amass_npz_from_bytes(&bytes[..n], Path::new("cut.npz")).unwrap_err();
        assert!(
            matches!(
                e,
                MotionError::NotZip { .. } | MotionError::Truncated { .. }
            ),
            "{n}: {e}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// SignAvatars pickles

#[test]
fn signavatars_pickles_in_every_encoding() {
    let want = clip_want("signavatars");
    // joblib (inline arrays after NumpyArrayWrapper), joblib zlib and gzip, pickle protocol 2.
    for name in [
        "signavatars.pkl",
        "signavatars_zlib.pkl",
        "signavatars_gzip.pkl",
        "signavatars_p2.pkl",
    ] {
        let clip = io::read_signavatars_pkl(fixture(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_clip(&clip, &want);
        assert_eq!(clip.fps, io::SIGNAVATARS_FPS);
        assert!(
            !clip.flat_hand_mean,
            "SignAvatars hand poses are relative to the mean hand"
        );
    }
}

#[test]
fn bad_signavatars_pickles() {
    match io::read_signavatars_pkl(fixture("signavatars_bad_width.pkl")).unwrap_err() {
        MotionError::Shape { key, found, .. } => {
            assert_eq!((key.as_str(), found), ("smplx", vec![3, 169]))
        }
        e => panic!("{e}"),
    }
    let npz = std::fs::read(fixture("amass_smplx.npz")).unwrap();
    let e = io::signavatars_from_bytes(&npz, Path::new("x.pkl")).unwrap_err();
    assert!(matches!(e, MotionError::Malformed { .. }), "{e}");
    // A pickle of something else than a dict.
    let e = io::signavatars_from_bytes(b"\x80\x04K\x05.", Path::new("x.pkl")).unwrap_err();
    assert!(matches!(e, MotionError::Dtype { .. }), "{e}");
    // Cut joblib stream: the array data is missing.
    let bytes = std::fs::read(fixture("signavatars.pkl")).unwrap();
    let e =
        io::signavatars_from_bytes(&bytes[..bytes.len() - 100], Path::new("x.pkl")).unwrap_err();
    assert!(matches!(e, MotionError::Truncated { .. }), "{e}");
}

// ---------------------------------------------------------------------------------------------
// SOKE per-frame folders

#[test]
fn soke_folder_in_frame_order() {
    let clip = io::read_soke_dir(fixture("soke"), 25.0).unwrap();
    assert_clip(&clip, &clip_want("soke"));
    assert!(!clip.flat_hand_mean);
    // The order is the natural one (1, 2, 10, 11), not the string order (10, 11, 1, 2: `0` sorts
    // before `_`).
    let order: Vec<String> = expected()["soke_order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let lexicographic: Vec<PathBuf> = {
        let mut v: Vec<_> = order.iter().map(|n| fixture("soke").join(n)).collect();
        v.sort();
        v
    };
    let other = io::read_soke_frames(&lexicographic, 25.0).unwrap();
    assert_eq!(
        other.pose(0),
        clip.pose(2),
        "string order puts clip_10 first"
    );
    assert_eq!(other.pose(1), clip.pose(3));
    assert_eq!(other.pose(2), clip.pose(0));

    let clip = io::read_soke_dir(fixture("soke_nocam"), 30.0).unwrap();
    let mut want = clip_want("soke_nocam");
    want["fps"] = 30.0.into();
    assert_clip(&clip, &want);
}

#[test]
fn soke_errors() {
    for fps in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            io::read_soke_dir(fixture("soke"), fps),
            Err(MotionError::BadFps { .. })
        ));
    }
    let empty = scratch("soke_empty");
    assert!(matches!(
        io::read_soke_dir(&empty, 25.0),
        Err(MotionError::NoFrames { .. })
    ));
    assert!(matches!(
        io::read_soke_dir(fixture("no_such_dir"), 25.0),
        Err(MotionError::Io { .. })
    ));
    // One frame with cam_trans, one without.
    let a = fixture("soke/clip_1_3D.pkl");
    let b = fixture("soke_nocam/images0001.pkl");
    let frames = [
        (a.clone(), std::fs::read(&a).unwrap()),
        (b.clone(), std::fs::read(&b).unwrap()),
    ];
    match io::soke_from_frame_bytes(Path::new("clip"), &frames, 25.0).unwrap_err() {
        MotionError::MissingKey { key, file } => {
            assert_eq!(key, "cam_trans");
            assert_eq!(file, b);
        }
        e => panic!("{e}"),
    }
    // A frame that is an AMASS file.
    let frames = [(
        fixture("amass_smplx.npz"),
        std::fs::read(fixture("amass_smplx.npz")).unwrap(),
    )];
    assert!(io::soke_from_frame_bytes(Path::new("clip"), &frames, 25.0).is_err());
}

// ---------------------------------------------------------------------------------------------
// pose-format

fn tiny() -> Value {
    json_file("pose_format_tiny_fixture.json")
}

#[test]
fn pose_tiny_v0_2_decodes_to_the_reference_values() {
    let v = tiny();
    let bytes = std::fs::read(fixture("tiny_v0_2.pose")).unwrap();
    assert_eq!(bytes.len() as u64, v["file_bytes"].as_u64().unwrap());
    let pose = PoseKeypoints::read(fixture("tiny_v0_2.pose")).unwrap();
    let h = &pose.header;
    assert_eq!(
        h.version as f64,
        v["version"].as_f64().unwrap() as f32 as f64
    );
    assert_eq!(h.width as u64, v["width"].as_u64().unwrap());
    assert_eq!(h.height as u64, v["height"].as_u64().unwrap());
    assert_eq!(h.depth as u64, v["depth"].as_u64().unwrap());
    assert_eq!(h.encoded_len() as u64, v["header_bytes"].as_u64().unwrap());
    let comps = v["components"].as_array().unwrap();
    assert_eq!(h.components.len(), comps.len());
    for (c, w) in h.components.iter().zip(comps) {
        check_component(c, w);
    }
    assert_eq!(pose.fps as f64, v["fps"].as_f64().unwrap());
    assert_eq!(pose.frames as u64, v["frames"].as_u64().unwrap());
    assert_eq!(pose.people as u64, v["people"].as_u64().unwrap());
    assert_eq!(pose.points as u64, v["points"].as_u64().unwrap());
    assert_eq!(pose.dims as u64, v["dims"].as_u64().unwrap());
    let data: Vec<f64> = flatten(&v["data"]);
    let conf: Vec<f64> = flatten(&v["conf"]);
    assert_eq!(
        pose.data.iter().map(|&x| x as f64).collect::<Vec<_>>(),
        data
    );
    assert_eq!(
        pose.confidence
            .iter()
            .map(|&x| x as f64)
            .collect::<Vec<_>>(),
        conf
    );
    // Frame 1, person 0, point 3 has confidence 0: masked (pose-format masks all 3 coordinates).
    assert_eq!(
        v["masked_by_pose_format"].as_array().unwrap().len(),
        pose.dims
    );
    assert!(pose.is_masked(1, 0, 3));
    assert_eq!(pose.point(1, 0, 3), None);
    assert_eq!(pose.point(1, 0, 2), Some(&[10.5f32, 11.0, 11.5][..]));
    assert_eq!(h.point_index("HAND", "TIP"), Some(4));
    // Writing it back gives the same bytes.
    assert_eq!(pose.to_bytes(), bytes);
}

fn check_component(c: &io::PoseComponent, w: &Value) {
    assert_eq!(c.name, w["name"].as_str().unwrap());
    assert_eq!(c.format, w["format"].as_str().unwrap());
    assert_eq!(c.points.len() as u64, w["n_points"].as_u64().unwrap());
    assert_eq!(c.limbs.len() as u64, w["n_limbs"].as_u64().unwrap());
    assert_eq!(c.colors.len() as u64, w["n_colors"].as_u64().unwrap());
    for (p, want) in c.points.iter().zip(w["first_points"].as_array().unwrap()) {
        assert_eq!(p, want.as_str().unwrap());
    }
    for (l, want) in c.limbs.iter().zip(w["first_limbs"].as_array().unwrap()) {
        assert_eq!([l.0 as f64, l.1 as f64].to_vec(), floats(want));
    }
    for (rgb, want) in c.colors.iter().zip(w["first_colors"].as_array().unwrap()) {
        assert_eq!(
            rgb.iter().map(|&x| x as f64).collect::<Vec<_>>(),
            floats(want)
        );
    }
}

fn flatten(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(flatten).collect(),
        v => vec![v.as_f64().unwrap()],
    }
}

#[test]
fn pose_v0_1_reads_the_same_keypoints() {
    let v01 = PoseKeypoints::read(fixture("tiny_v0_1.pose")).unwrap();
    let v02 = PoseKeypoints::read(fixture("tiny_v0_2.pose")).unwrap();
    assert!((v01.header.version - 0.1).abs() < 1e-7);
    assert_eq!(v01.fps, 30.0);
    assert_eq!((v01.frames, v01.people, v01.points, v01.dims), (3, 1, 5, 3));
    assert_eq!(v01.data, v02.data);
    assert_eq!(v01.confidence, v02.confidence);
    // Written back, it is the v0.2 file.
    assert_eq!(
        v01.to_bytes(),
        std::fs::read(fixture("tiny_v0_2.pose")).unwrap()
    );
}

#[test]
fn pose_real_file_vector_header() {
    // The MediaPipe-holistic file of spoken-to-signed is not in the repository: only its
    // recorded fields. Its first 16 bytes are a header prefix that must decode as recorded and
    // then stop, cut, inside the first component's name.
    let v = json_file("pose_format_real_file_vector.json");
    let hex = v["first_16_bytes_hex"].as_str().unwrap();
    let prefix: Vec<u8> = (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
        .collect();
    let comps = v["components"].as_array().unwrap();
    let first = comps[0]["name"].as_str().unwrap();
    match PoseKeypoints::from_bytes(&prefix, Path::new("real.pose")).unwrap_err() {
        MotionError::Truncated {
            what,
            offset,
            expected,
            found,
            ..
        } => {
            assert_eq!(what, "component 0 name");
            assert_eq!((offset, expected, found), (14, first.len() as u64, 2));
            assert_eq!(&prefix[14..], &first.as_bytes()[..2]);
        }
        e => panic!("{e}"),
    }
    // A file with the recorded header fields (point names past the recorded first ones, limbs
    // and colours are placeholders) and body size: it decodes to the recorded values, starts
    // with the recorded 16 bytes, and its body length is the real file's (file − header bytes).
    let (frames, people, points, dims) = (24usize, 1usize, 586usize, 3usize);
    let mut header = Vec::new();
    let s = |out: &mut Vec<u8>, t: &str| {
        out.extend_from_slice(&(t.len() as u16).to_le_bytes());
        out.extend_from_slice(t.as_bytes());
    };
    header.extend_from_slice(&(v["version"].as_f64().unwrap() as f32).to_le_bytes());
    for k in ["width", "height", "depth"] {
        header.extend_from_slice(&(v[k].as_u64().unwrap() as u16).to_le_bytes());
    }
    header.extend_from_slice(&(comps.len() as u16).to_le_bytes());
    for c in comps {
        s(&mut header, c["name"].as_str().unwrap());
        s(&mut header, c["format"].as_str().unwrap());
        let n = |k: &str| c[k].as_u64().unwrap() as usize;
        for k in ["n_points", "n_limbs", "n_colors"] {
            header.extend_from_slice(&(n(k) as u16).to_le_bytes());
        }
        let names = c["first_points"].as_array().unwrap();
        for i in 0..n("n_points") {
            let name = names
                .get(i)
                .map_or(format!("p{i}"), |p| p.as_str().unwrap().into());
            s(&mut header, &name);
        }
        let limbs = c["first_limbs"].as_array().unwrap();
        for i in 0..n("n_limbs") {
            let l = limbs.get(i).map_or(vec![0.0, 0.0], floats);
            l.iter()
                .for_each(|&x| header.extend_from_slice(&(x as u16).to_le_bytes()));
        }
        let colors = c["first_colors"].as_array().unwrap();
        for i in 0..n("n_colors") {
            let rgb = colors.get(i).map_or(vec![0.0; 3], floats);
            rgb.iter()
                .for_each(|&x| header.extend_from_slice(&(x as u16).to_le_bytes()));
        }
    }
    assert_eq!(&header[..16], &prefix[..]);
    let mut body = Vec::new();
    body.extend_from_slice(&(v["fps"].as_f64().unwrap() as f32).to_le_bytes());
    body.extend_from_slice(&(frames as u32).to_le_bytes());
    body.extend_from_slice(&(people as u16).to_le_bytes());
    let p0 = floats(&v["data_frame0_point0"]);
    let c5 = floats(&v["conf_frame0_first5"]);
    let n_data = frames * people * points * dims;
    let data = p0.iter().map(|&x| x as f32).chain(std::iter::repeat(0.5));
    data.take(n_data)
        .for_each(|x| body.extend_from_slice(&x.to_le_bytes()));
    let conf = c5.iter().map(|&x| x as f32).chain(std::iter::repeat(1.0));
    conf.take(frames * people * points)
        .for_each(|x| body.extend_from_slice(&x.to_le_bytes()));
    let real_body = v["file_bytes"].as_u64().unwrap() - v["header_bytes"].as_u64().unwrap();
    assert_eq!(
        body.len() as u64,
        real_body,
        "v0.2 body layout vs the real file's size"
    );
    let file = [header, body].concat();
    let pose = PoseKeypoints::from_bytes(&file, Path::new("real_like.pose")).unwrap();
    assert_eq!(pose.header.width, 500);
    assert_eq!(pose.header.components.len(), 5);
    for (c, w) in pose.header.components.iter().zip(comps) {
        check_component(c, w);
    }
    assert_eq!(pose.fps, 25.0);
    assert_eq!(
        (pose.frames, pose.people, pose.points, pose.dims),
        (frames, people, points, dims)
    );
    let got: Vec<f64> = pose
        .point(0, 0, 0)
        .unwrap()
        .iter()
        .map(|&x| x as f64)
        .collect();
    close("frame 0 point 0", &got, &p0);
    let conf: Vec<f64> = pose.confidence[..5].iter().map(|&x| x as f64).collect();
    close("confidence", &conf, &c5);
}

#[test]
fn bad_pose_files() {
    let good = std::fs::read(fixture("tiny_v0_2.pose")).unwrap();
    let f = Path::new("t.pose");
    let parse = |b: &[u8]| PoseKeypoints::from_bytes(b, f);
    let body = 114; // header bytes
    let data = body + 10;
    let conf = data + 3 * 5 * 3 * 4;
    // Cut in the data.
    assert!(matches!(
        parse(&good[..conf - 1]),
        Err(MotionError::Truncated { .. })
    ));
    // Unknown version.
    let mut b = good.clone();
    b[..4].copy_from_slice(&0.3f32.to_le_bytes());
    assert!(matches!(
        parse(&b),
        Err(MotionError::UnsupportedVersion { .. })
    ));
    // Trailing bytes (v0.2 declares its frame count).
    let mut b = good.clone();
    b.extend_from_slice(&[0; 4]);
    assert!(matches!(parse(&b), Err(MotionError::Malformed { .. })));
    // fps 0.
    let mut b = good.clone();
    b[body..body + 4].copy_from_slice(&0f32.to_le_bytes());
    assert!(matches!(parse(&b), Err(MotionError::BadFps { .. })));
    // No frames.
    let mut b = good[..data].to_vec();
    b[body + 4..body + 8].copy_from_slice(&0u32.to_le_bytes());
    assert!(matches!(parse(&b), Err(MotionError::NoFrames { .. })));
    // NaN at frame 2, point 1, y of a confident point: refused with its place.
    let mut b = good.clone();
    let at = data + ((2 * 5 + 1) * 3 + 1) * 4;
    b[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    match parse(&b) {
        Err(MotionError::NonFinite {
            key, frame, index, ..
        }) => assert_eq!((key.as_str(), frame, index), ("data", 2, 4)),
        other => panic!("{other:?}"),
    }
    // NaN in a masked point (frame 1, point 3: confidence 0): accepted.
    let mut b = good.clone();
    let at = data + ((5 + 3) * 3) * 4;
    b[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let pose = parse(&b).unwrap();
    assert!(pose.is_masked(1, 0, 3));
}

// ---------------------------------------------------------------------------------------------
// signbot formats

#[test]
fn signbot_clip_fixtures_match_and_json_is_exact() {
    let want = clip_want("signbot_clip_v1");
    let json = io::read_clip(fixture("clip_v1.json")).unwrap();
    let bin = io::read_clip(fixture("clip_v1.sbm")).unwrap();
    assert_clip(&json, &want);
    assert_clip(&bin, &want);
    // The binary file holds the bits; the JSON (Python's repr) must read back to the same bits.
    assert_eq!(json, bin);
    assert_eq!(json.text.as_deref(), Some("HELLO — ÜBER"));
}

#[test]
fn signbot_reference_fixtures() {
    let want = &expected()["references"]["signbot_reference_v1"];
    for name in ["reference_v1.json", "reference_v1.sbm"] {
        let r = io::read_reference(fixture(name)).unwrap();
        assert_eq!(r.embodiment, "h1");
        assert_eq!(r.fps, 50.0);
        assert_eq!(r.frames(), 2);
        assert_eq!(r.dof_names.len(), 3);
        assert_eq!(r.keypoint_names, ["left_hand", "right_hand"]);
        assert_eq!(r.text, None);
        close("q", &r.q, &floats(&want["q"]));
        close("qd", &r.qd, &floats(&want["qd"]));
        close("keypoints", &r.keypoints, &floats(&want["keypoints"]));
        close(
            "root_position",
            &r.root_position,
            &floats(&want["root_position"]),
        );
        close(
            "root_orientation_xyzw",
            &r.root_orientation_xyzw,
            &floats(&want["root_orientation_xyzw"]),
        );
        close(
            "root_linear_velocity",
            &r.root_linear_velocity,
            &floats(&want["root_linear_velocity"]),
        );
        close(
            "root_angular_velocity",
            &r.root_angular_velocity,
            &floats(&want["root_angular_velocity"]),
        );
    }
    assert_eq!(
        io::read_reference(fixture("reference_v1.json")).unwrap(),
        io::read_reference(fixture("reference_v1.sbm")).unwrap()
    );
    // The wrong kind of file.
    let e = io::read_clip(fixture("reference_v1.json")).unwrap_err();
    assert!(
        matches!(e, MotionError::Malformed { ref what, .. } if what == "format tag"),
        "{e}"
    );
    let e = io::read_reference(fixture("clip_v1.sbm")).unwrap_err();
    assert!(
        matches!(e, MotionError::Malformed { ref what, .. } if what == "format tag"),
        "{e}"
    );
}

#[test]
fn bad_signbot_files() {
    match io::read_clip(fixture("clip_v1_nan.sbm")).unwrap_err() {
        MotionError::NonFinite {
            key, frame, index, ..
        } => assert_eq!((key.as_str(), frame, index), ("poses", 1, 5)),
        e => panic!("{e}"),
    }
    match io::read_clip(fixture("clip_v1_null.json")).unwrap_err() {
        MotionError::NonFinite {
            key, frame, index, ..
        } => assert_eq!((key.as_str(), frame, index), ("poses", 0, 7)),
        e => panic!("{e}"),
    }
    match io::read_clip(fixture("clip_v99.sbm")).unwrap_err() {
        MotionError::UnsupportedVersion { version, .. } => assert_eq!(version, "99"),
        e => panic!("{e}"),
    }
    // Every truncation of a binary file is refused, most as truncated with the sizes.
    let bin = std::fs::read(fixture("clip_v1.sbm")).unwrap();
    for n in 0..bin.len() {
        let e = io::clip_from_bytes(&bin[..n], Path::new("cut.sbm")).unwrap_err();
        if n > 16 + 300 {
            match e {
                MotionError::Truncated {
                    expected, found, ..
                } => assert!(found < expected),
                e => panic!("{n}: {e}"),
            }
        }
    }
    // A flipped bit in the data: the CRC catches it.
    let mut b = bin.clone();
    let at = b.len() - 100;
    b[at] ^= 4;
    let e = io::clip_from_bytes(&b, Path::new("flip.sbm")).unwrap_err();
    assert!(e.to_string().contains("CRC"), "{e}");
    // Truncated JSON.
    let json = std::fs::read(fixture("clip_v1.json")).unwrap();
    let e = io::clip_from_bytes(&json[..json.len() / 2], Path::new("cut.json")).unwrap_err();
    assert!(matches!(e, MotionError::Truncated { .. }), "{e}");
    // NaN written by Python's json module.
    let text = String::from_utf8(json)
        .unwrap()
        .replacen("\"fps\": 29.97", "\"fps\": NaN", 1);
    assert!(text.contains("NaN"));
    let e = io::clip_from_bytes(text.as_bytes(), Path::new("nan.json")).unwrap_err();
    assert!(e.to_string().contains("NaN"), "{e}");
}

/// Deterministic values with full 53-bit mantissas.
fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
        })
        .collect()
}

fn sample_clip() -> SmplxClip {
    SmplxClip {
        fps: 1.0 / 0.033,
        poses: noise(3 * POSE_VALUES, 1),
        trans: noise(9, 2),
        betas: noise(10, 3),
        flat_hand_mean: true,
        text: Some("WIE \"GEHT\"\n 你好".into()),
    }
}

fn sample_reference() -> RobotReference {
    let t = 4;
    RobotReference {
        embodiment: "h1".into(),
        fps: 50.0,
        dof_names: vec!["a".into(), "b".into()],
        q: noise(t * 2, 4),
        qd: noise(t * 2, 5),
        keypoint_names: vec!["k".into(), "l".into(), "m".into()],
        keypoints: noise(t * 9, 6),
        root_position: noise(t * 3, 7),
        root_orientation_xyzw: noise(t * 4, 8),
        root_linear_velocity: noise(t * 3, 9),
        root_angular_velocity: noise(t * 3, 10),
        text: Some("hello".into()),
    }
}

#[test]
fn clips_and_references_round_trip_bit_for_bit() {
    let dir = scratch("round_trip");
    let clip = sample_clip();
    let r = sample_reference();
    for (format, ext) in [(NativeFormat::Json, "json"), (NativeFormat::Binary, "sbm")] {
        let path = dir.join(format!("clip.{ext}"));
        io::write_clip(&path, &clip, format).unwrap();
        assert_eq!(io::read_clip(&path).unwrap(), clip, "{ext}");
        // Overwrite in place.
        io::write_clip(&path, &clip, format).unwrap();
        let path = dir.join(format!("ref.{ext}"));
        io::write_reference(&path, &r, format).unwrap();
        assert_eq!(io::read_reference(&path).unwrap(), r, "{ext}");
    }
    // Binary arrays start 8-byte aligned.
    let bin = io::clip_to_binary(&clip).unwrap();
    let h = u32::from_le_bytes(bin[12..16].try_into().unwrap()) as usize;
    assert_eq!((16 + h) % 8, 0);
    assert_eq!(bin[..8], io::BINARY_MAGIC);
    // JSON is one frame per line and carries its tag and version.
    let json = io::clip_to_json(&clip).unwrap();
    assert!(json.contains("\"format\": \"signbot.smplx_clip\"") && json.contains("\"version\": 1"));
    // `{`, 7 scalar fields, poses and trans (opening line, 3 frames, closing line each), `}`.
    assert_eq!(json.lines().count(), 1 + 7 + 2 * (1 + 3 + 1) + 1);
    // No temporary files are left.
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["clip.json", "clip.sbm", "ref.json", "ref.sbm"]);
}

#[test]
fn writers_refuse_invalid_values_and_write_nothing() {
    let dir = scratch("refuse");
    let mut clip = sample_clip();
    clip.poses[POSE_VALUES + 9] = f64::INFINITY;
    for format in [NativeFormat::Json, NativeFormat::Binary] {
        let path = dir.join("bad.clip");
        match io::write_clip(&path, &clip, format).unwrap_err() {
            MotionError::NonFinite {
                key,
                frame,
                index,
                file,
                ..
            } => {
                assert_eq!((key.as_str(), frame, index), ("poses", 1, 9));
                assert_eq!(file, path);
            }
            e => panic!("{e}"),
        }
        assert!(!path.exists());
    }
    let mut r = sample_reference();
    r.qd.pop();
    let path = dir.join("bad.ref");
    assert!(matches!(
        io::write_reference(&path, &r, NativeFormat::Binary),
        Err(MotionError::Shape { ref key, .. }) if key == "qd"
    ));
    let mut clip = sample_clip();
    clip.fps = 0.0;
    assert!(matches!(
        io::write_clip(&path, &clip, NativeFormat::Json),
        Err(MotionError::BadFps { .. })
    ));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn read_clip_tells_formats_apart() {
    assert_eq!(
        io::read_clip(fixture("amass_smplx.npz")).unwrap(),
        io::read_amass_npz(fixture("amass_smplx.npz")).unwrap()
    );
    for name in [
        "signavatars.pkl",
        "signavatars_zlib.pkl",
        "signavatars_gzip.pkl",
        "signavatars_p2.pkl",
    ] {
        assert_eq!(
            io::read_clip(fixture(name)).unwrap(),
            io::read_signavatars_pkl(fixture(name)).unwrap()
        );
    }
    assert!(io::read_clip(fixture("tiny_v0_2.pose")).is_err());
}

// ---------------------------------------------------------------------------------------------
// No input makes a reader panic

/// Which reader a fixture goes to; every accepted value must be valid.
fn parse_any(name: &str, bytes: &[u8]) -> Result<(), MotionError> {
    let f = Path::new(name);
    let check = |c: SmplxClip| {
        c.validate()
            .unwrap_or_else(|e| panic!("{name}: accepted an invalid clip: {e}"));
    };
    if name.ends_with(".npz") {
        io::amass_npz_from_bytes(bytes, f).map(check)
    } else if name.starts_with("soke") {
        io::soke_from_frame_bytes(
            Path::new("clip"),
            &[(f.to_path_buf(), bytes.to_vec())],
            25.0,
        )
        .map(check)
    } else if name.ends_with(".pkl") {
        io::signavatars_from_bytes(bytes, f).map(check)
    } else if name.ends_with(".pose") {
        PoseKeypoints::from_bytes(bytes, f).map(|p| {
            assert!(p.frames > 0 && p.fps > 0.0);
            assert_eq!(p.data.len(), p.frames * p.people * p.points * p.dims);
            assert_eq!(p.confidence.len(), p.frames * p.people * p.points);
        })
    } else if name.starts_with("reference") {
        io::reference_from_bytes(bytes, f).map(|r| r.validate().unwrap())
    } else {
        io::clip_from_bytes(bytes, f).map(check)
    }
}

/// The fixtures that hold one defect each.
const BAD_FIXTURES: [&str; 11] = [
    "amass_bad_width.npz",
    "amass_int_poses.npz",
    "amass_nan.npz",
    "amass_no_frames.npz",
    "amass_no_trans.npz",
    "amass_trans_frames.npz",
    "amass_zero_fps.npz",
    "clip_v1_nan.sbm",
    "clip_v1_null.json",
    "clip_v99.sbm",
    "signavatars_bad_width.pkl",
];

fn fuzz_files() -> Vec<String> {
    let mut names = Vec::new();
    for dir in ["", "soke/", "soke_nocam/"] {
        for e in std::fs::read_dir(fixture(dir)).unwrap() {
            let n = e.unwrap().file_name().into_string().unwrap();
            let keep = [".npz", ".pkl", ".pose", ".sbm", ".json"]
                .iter()
                .any(|x| n.ends_with(x))
                && ![
                    "expected.json",
                    "pose_format_tiny_fixture.json",
                    "pose_format_real_file_vector.json",
                ]
                .contains(&n.as_str());
            if keep {
                names.push(format!("{dir}{n}"));
            }
        }
    }
    names.sort();
    assert!(names.len() >= 25, "{names:?}");
    names
}

fn no_panic(name: &str, what: &str, bytes: &[u8]) {
    if catch_unwind(AssertUnwindSafe(|| parse_any(name, bytes))).is_err() {
        panic!("{name}: the reader panicked on {what}");
    }
}

#[test]
fn truncated_fixtures_never_panic() {
    for name in fuzz_files() {
        let bytes = std::fs::read(fixture(&name)).unwrap();
        let refused = BAD_FIXTURES.contains(&name.as_str());
        assert_eq!(parse_any(&name, &bytes).is_err(), refused, "{name}");
        // Every length for small files, 2 000 evenly spread otherwise (always the last 64).
        let step = (bytes.len() / 2000).max(1);
        let lengths = (0..bytes.len())
            .step_by(step)
            .chain(bytes.len().saturating_sub(64)..bytes.len());
        for n in lengths {
            no_panic(&name, &format!("the first {n} bytes"), &bytes[..n]);
        }
    }
}

#[test]
fn bit_flipped_fixtures_never_panic() {
    let mut seed = 0x853C_49E6_748F_EA9Bu64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for name in fuzz_files() {
        let bytes = std::fs::read(fixture(&name)).unwrap();
        for k in 0..1500 {
            let mut m = bytes.clone();
            let flips = 1 + (k % 3);
            for _ in 0..flips {
                let r = next();
                let at = (r as usize) % m.len();
                if k % 5 == 4 {
                    m[at] = (r >> 40) as u8; // a whole byte
                } else {
                    m[at] ^= 1 << ((r >> 32) % 8);
                }
            }
            no_panic(&name, &format!("mutation {k}"), &m);
        }
    }
}
