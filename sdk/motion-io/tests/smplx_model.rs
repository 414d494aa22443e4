//! `read_smplx_model` on made-up SMPL-X model files in the real files' layout, written by
//! `scripts/fixtures/make_smplx_model.py` through `SIGNBOT_PYTHON` (set by scripts/test.sh; the
//! tests fail rather than skip without it). The script also writes the joints the file must
//! give, computed with numpy; broken variants are derived from the good file with numpy.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;
use signbot_core::side::Side;
use signbot_motion_io::{read_smplx_model, MotionError};

fn python() -> PathBuf {
    match std::env::var_os("SIGNBOT_PYTHON") {
        Some(v) if !v.is_empty() => PathBuf::from(v),
        _ => panic!(
            "SIGNBOT_PYTHON is not set: it must be a Python with numpy (target/pyenv/bin/python, \
             set by scripts/test.sh); this test fails rather than skip"
        ),
    }
}

fn run(args: &[&std::ffi::OsStr]) {
    let out = Command::new(python())
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run SIGNBOT_PYTHON: {e}"));
    assert!(
        out.status.success(),
        "{args:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The generated models (written once per test binary): float64 and float32.
fn models() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("smplx_model");
        let _ = std::fs::remove_dir_all(&dir);
        let script = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scripts/fixtures/make_smplx_model.py");
        for (dtype, name) in [("float64", "SMPLX_F64"), ("float32", "SMPLX_F32")] {
            run(&[
                script.as_os_str(),
                "--out".as_ref(),
                dir.as_os_str(),
                "--dtype".as_ref(),
                dtype.as_ref(),
                "--name".as_ref(),
                name.as_ref(),
            ]);
        }
        dir
    })
}

fn expected(name: &str) -> Value {
    let path = models().join(format!("{name}.expected.json"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(row) => row.iter().map(|y| y.as_f64().unwrap()).collect(),
            None => vec![x.as_f64().unwrap()],
        })
        .collect()
}

fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= tol,
            "{what}[{i}]: {a} vs {b} (tolerance {tol})"
        );
    }
}

fn check_model(name: &str) {
    let want = expected(name);
    assert_eq!(want["not_a_real_model"], true);
    let model = read_smplx_model(models().join(format!("{name}.npz"))).unwrap();
    assert_eq!(model.vertices(), 10475);
    assert_eq!(model.shape_components(), 20);
    let betas = floats(&want["betas"]);
    assert_eq!(betas.len(), 10);
    // numpy and the reader sum in other orders: a few ulps of ~1 m.
    let tol = 1e-12;
    let flat = |j: Vec<[f64; 3]>| j.into_iter().flatten().collect::<Vec<f64>>();
    let template = flat(model.joints(&[]).unwrap());
    assert_close(
        &format!("{name} template joints"),
        &template,
        &floats(&want["joints_template"]),
        tol,
    );
    let shaped = flat(model.joints(&betas).unwrap());
    assert_close(
        &format!("{name} joints for betas"),
        &shaped,
        &floats(&want["joints_betas"]),
        tol,
    );
    // The shape moves the joints (the test would not see a reader that ignores shapedirs).
    let moved = template
        .iter()
        .zip(&shaped)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "{name}: betas move the joints by {moved}");

    let skeleton = model.skeleton(&betas).unwrap();
    let rest: Vec<f64> = skeleton
        .rest_positions()
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .collect();
    assert_eq!(rest, shaped);
    let mean = skeleton
        .hands_mean()
        .expect("the skeleton carries the hand mean");
    assert_eq!(
        mean[0].to_vec(),
        floats(&want["hands_meanl"]),
        "{name} hands_meanl"
    );
    assert_eq!(
        mean[1].to_vec(),
        floats(&want["hands_meanr"]),
        "{name} hands_meanr"
    );
    assert!(mean[0].iter().any(|&v| v != 0.0));
    assert_eq!(model.hands_mean()[1], mean[1].as_slice());

    // Mean-relative hand poses now evaluate: zero offsets are the mean hand.
    let mut pose = vec![0.0; 165];
    let zero = skeleton
        .hand_keypoints(&pose, [0.0; 3], Side::Left, false)
        .unwrap();
    pose[75..120].copy_from_slice(&mean[0]);
    let absolute = skeleton
        .hand_keypoints(&pose, [0.0; 3], Side::Left, true)
        .unwrap();
    assert_eq!(zero, absolute);

    // More betas than components is an error, not a panic.
    let err = model.skeleton(&[0.1; 21]).unwrap_err().to_string();
    assert!(err.contains("21") && err.contains("20"), "{err}");
}

#[test]
fn a_float64_model_gives_the_joints_and_the_hand_mean_it_was_written_with() {
    check_model("SMPLX_F64");
}

#[test]
fn a_float32_model_gives_the_joints_and_the_hand_mean_it_was_written_with() {
    check_model("SMPLX_F32");
}

/// Variants of the float64 model, each with one defect, written with numpy.
fn broken() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("smplx_model_broken");
        std::fs::create_dir_all(&dir).unwrap();
        let good = models().join("SMPLX_F64.npz");
        let code = r#"
import sys, numpy as np
good, out = sys.argv[1], sys.argv[2]
base = dict(np.load(good, allow_pickle=True))
def write(name, **changes):
    d = dict(base)
    for k, v in changes.items():
        if v is None:
            del d[k]
        else:
            d[k] = v
    np.savez(out + "/" + name + ".npz", **d)
write("no_hands_meanr", hands_meanr=None)
write("no_shapedirs", shapedirs=None)
write("no_kintree", kintree_table=None)
write("regressor_shape", J_regressor=base["J_regressor"][:, :-1])
write("shapedirs_2d", shapedirs=base["shapedirs"][:, :, 0])
write("template_shape", v_template=base["v_template"][:, :2])
write("hands_shape", hands_meanl=base["hands_meanl"][:15])
write("hands_int", hands_meanl=np.zeros(45, dtype=np.int32))
nan = base["v_template"].copy(); nan[7, 1] = np.nan
write("template_nan", v_template=nan)
write("smpl_tree", kintree_table=np.array([[4294967295] + list(range(23)), list(range(24))]))
wrong = base["kintree_table"].copy(); wrong[0, 30] = 3
write("wrong_parent", kintree_table=wrong)
"#;
        run(&[
            "-c".as_ref(),
            code.as_ref(),
            good.as_os_str(),
            dir.as_os_str(),
        ]);
        std::fs::write(dir.join("not_a_zip.npz"), b"this is not an npz").unwrap();
        dir
    })
}

fn refused(name: &str) -> (MotionError, String) {
    let path = broken().join(format!("{name}.npz"));
    let err = read_smplx_model(&path).expect_err(name);
    let msg = err.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "{name}: the message does not name the file: {msg}"
    );
    (err, msg)
}

#[test]
fn missing_keys_are_errors_naming_the_key() {
    for (name, key) in [
        ("no_hands_meanr", "hands_meanr"),
        ("no_shapedirs", "shapedirs"),
        ("no_kintree", "kintree_table"),
    ] {
        let (e, msg) = refused(name);
        assert!(matches!(e, MotionError::MissingKey { .. }), "{name}: {msg}");
        assert!(
            msg.contains(&format!("missing key `{key}`")),
            "{name}: {msg}"
        );
    }
}

#[test]
fn wrong_shapes_and_dtypes_are_errors_naming_the_key() {
    for (name, key, shape) in [
        ("regressor_shape", "J_regressor", "(55, 10474)"),
        ("shapedirs_2d", "shapedirs", "(10475, 3)"),
        ("template_shape", "v_template", "(10475, 2)"),
        ("hands_shape", "hands_meanl", "(15,)"),
        ("smpl_tree", "kintree_table", "(2, 24)"),
    ] {
        let (e, msg) = refused(name);
        assert!(matches!(e, MotionError::Shape { .. }), "{name}: {msg}");
        assert!(
            msg.contains(&format!("`{key}` has shape {shape}")),
            "{name}: {msg}"
        );
    }
    let (e, msg) = refused("hands_int");
    assert!(matches!(e, MotionError::Dtype { .. }), "{msg}");
    assert!(msg.contains("`hands_meanl` has dtype <i4"), "{msg}");
    let (e, msg) = refused("template_nan");
    assert!(matches!(e, MotionError::NonFinite { .. }), "{msg}");
    assert!(
        msg.contains("`v_template` is not finite at frame 0, index 22"),
        "{msg}"
    );
    let (_, msg) = refused("wrong_parent");
    assert!(
        msg.contains("`kintree_table`") && msg.contains("joint 30"),
        "{msg}"
    );
    let (e, msg) = refused("not_a_zip");
    assert!(matches!(e, MotionError::NotZip { .. }), "{msg}");
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no/such/SMPLX_NEUTRAL.npz");
    let msg = read_smplx_model(&path).unwrap_err().to_string();
    assert!(msg.contains("no/such/SMPLX_NEUTRAL.npz"), "{msg}");
}
