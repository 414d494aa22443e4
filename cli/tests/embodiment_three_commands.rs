//! Issue 20: from a URDF to a signing robot in three commands, nothing edited by hand —
//! `embodiment new`, `embodiment check`, `run --text` — for H1's URDF with its manifest taken
//! away and for humanoids of our own that differ in naming and chain structure
//! (`signbot_testing::humanoids`).

mod common;
use common::signbot;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

use signbot::embodiment::EmbodimentSpec;
use signbot::motion::io::{read_motion, write_clip, NativeFormat};
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::{HumanMotion, SmplxClip};
use signbot::retarget::position::{
    retarget_clip_positions, retarget_keypoint_positions, PositionRetargetOptions,
};

/// What is signed: short, so that the debug build's episodes stay a few seconds.
const TEXT: &str = "hello, thank you";

/// Bound on the mean distance of the retargeted elbows and wrists from their robot-scaled
/// targets \[mm\]. The targets are built from the robot's own segment lengths, so they are always
/// within reach: what remains is the joint limits (a human elbow bent past the robot's range), the
/// smoothness term's lag (≈3 % of a frame's motion) and the IK's few steps per frame. H1's
/// mapped path (the body retargeter) leaves 8 mm mean on keypoint arms; twice that is allowed.
const MEAN_ERROR_MM: f64 = 16.0;

/// Bound on the largest such distance \[mm\]: a limit-bound frame may leave a few centimetres.
const MAX_ERROR_MM: f64 = 75.0;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-three-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn ok(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: {}\n{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
}

fn mujoco_missing(run: &Output) -> bool {
    let err = String::from_utf8_lossy(&run.stderr);
    let missing = !run.status.success() && err.contains("MuJoCo") && err.contains("feature");
    if missing && std::env::var_os("SIGNBOT_REQUIRE_MUJOCO").is_some() {
        panic!("SIGNBOT_REQUIRE_MUJOCO is set but MuJoCo is not linked: {err}");
    }
    if missing {
        eprintln!("skipped: MuJoCo is not linked into this build ({err})");
    }
    missing
}

/// `embodiment new` then `embodiment check` on `urdf`; returns the manifest.
fn new_and_check(dir: &Path, urdf: &Path, name: &str, fixed: bool) -> PathBuf {
    let out_dir = dir.join(name);
    let mut args = vec![
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ];
    if fixed {
        args.push("--fixed-base");
    }
    ok(&signbot(&args), "embodiment new");
    let manifest = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "toml"))
        .expect("new wrote a manifest");
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(!text.contains("TODO"), "nothing left to fill in:\n{text}");
    let check = signbot(&["embodiment", "check", manifest.to_str().unwrap()]);
    ok(&check, "embodiment check");
    let err = String::from_utf8_lossy(&check.stderr);
    // The guesses are listed as warnings, the keypoints and hands among them.
    assert!(
        err.contains("warning: guessed:") && err.contains("left_elbow"),
        "{err}"
    );
    manifest
}

/// The keypoint error of the retargeted reference of [`TEXT`] \[mm\]: (mean, max).
fn keypoint_error(manifest: &Path) -> (f64, f64) {
    let spec = EmbodimentSpec::from_manifest_file(manifest).unwrap();
    assert!(spec.body_retarget().is_none());
    let (reference, report) = retarget_clip_positions(
        &spec,
        &HumanSkeleton::default(),
        signed(),
        &PositionRetargetOptions::default(),
    )
    .unwrap();
    assert_eq!(report.arms.len(), 2);
    assert!(reference.frames() > 10);
    let arm = report.arm_error_mm.unwrap();
    eprintln!(
        "{}: {} DoF, arm keypoint error mean {:.1} / max {:.1} mm, knuckles {:?}, fingers {:?}",
        spec.name(),
        spec.model().dof(),
        arm.mean,
        arm.max,
        report.palm_error_mm.map(|e| (e.mean, e.max)),
        report.hand_error_mm.map(|e| (e.mean, e.max)),
    );
    // A real signer as MediaPipe saw her (pose-format, spoken-to-signed's lexicon): no bound of
    // its own beyond the targets' (its arms are what the estimator made of them), reported.
    let real = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sdk/motion-io/tests/fixtures/pose/real/ase_H.pose"
    );
    let HumanMotion::Keypoints(clip) = read_motion(Path::new(real)).unwrap() else {
        panic!("a .pose file is a keypoint clip");
    };
    let (_, real) =
        retarget_keypoint_positions(&spec, &clip, &PositionRetargetOptions::default()).unwrap();
    let real = real.arm_error_mm.unwrap();
    eprintln!(
        "{}: real signer (ase_H.pose) arm keypoint error mean {:.1} / max {:.1} mm",
        spec.name(),
        real.mean,
        real.max
    );
    assert!(
        real.mean < MEAN_ERROR_MM && real.max < MAX_ERROR_MM,
        "{real:?}"
    );
    (arm.mean, arm.max)
}

/// [`TEXT`] signed by the built-in generator, once per test process (the lexicon's synthesis
/// is the slow part of a debug `run --text`).
fn signed() -> &'static SmplxClip {
    static CLIP: OnceLock<SmplxClip> = OnceLock::new();
    CLIP.get_or_init(|| {
        let config = serde_json::json!({ "responder": "fixed" });
        let mut cerebral = signbot_cerebral::stack::default_cerebral(&config).unwrap();
        cerebral.generator.generate(TEXT).unwrap()
    })
}

/// `run` on `backend`, of `--text` [`TEXT`] as the issue's third command (`by_text`), else of
/// the same clip from a file (a debug build's `--text` spends seconds synthesizing it); `None`
/// when MuJoCo is not built in. Asserts the episode completed standing; returns its metrics.
fn run(dir: &Path, manifest: &Path, backend: &str, by_text: bool) -> Option<serde_json::Value> {
    let out = dir.join(format!("run-{backend}"));
    let clip = dir.join("signed.json");
    let motion: [&str; 2] = if by_text {
        ["--text", TEXT]
    } else {
        write_clip(&clip, signed(), NativeFormat::Json).unwrap();
        ["--motion", clip.to_str().unwrap()]
    };
    let run = signbot(&[
        "run",
        "--embodiment",
        manifest.to_str().unwrap(),
        "--backend",
        backend,
        motion[0],
        motion[1],
        "--no-pictures",
        "--no-trajectory",
        "--out",
        out.to_str().unwrap(),
    ]);
    if backend == "mujoco" && mujoco_missing(&run) {
        return None;
    }
    ok(&run, "run");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["end"]["kind"], "completed", "{metrics}");
    assert_eq!(metrics["metrics"]["survived"], true, "{metrics}");
    Some(metrics)
}

fn three_commands(name: &str, urdf_text: &str, fixed: bool, backend: &str) {
    let dir = temp_dir(&format!("{name}-{backend}"));
    let urdf = dir.join(format!("{name}.urdf"));
    std::fs::write(&urdf, urdf_text).unwrap();
    let manifest = new_and_check(&dir, &urdf, name, fixed);
    if backend == "rapier" {
        let (mean, max) = keypoint_error(&manifest);
        assert!(
            mean < MEAN_ERROR_MM && max < MAX_ERROR_MM,
            "{mean} / {max} mm"
        );
    }
    // H1 takes the issue's three commands as written; the others the same clip from a file.
    let run_err = run(&dir, &manifest, backend, name == "h1");
    if let Some(metrics) = run_err {
        let lower = metrics["lower_body"]
            .as_str()
            .unwrap_or_default()
            .to_owned();
        // A legged robot without a policy stands on the model-based balance; a fixed base on
        // nothing but its PD.
        assert_eq!(
            lower,
            if fixed { "pd_stand" } else { "ankle_balance" },
            "{metrics}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn h1_urdf() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../embodiments/h1/h1.urdf"
    ))
    .unwrap()
}

#[test]
fn h1_urdf_alone_signs_on_rapier_after_new_and_check() {
    three_commands("h1", &h1_urdf(), false, "rapier");
}

#[test]
fn h1_urdf_alone_signs_on_mujoco_after_new_and_check() {
    three_commands("h1", &h1_urdf(), false, "mujoco");
}

/// Shoulder links of 10 g: what the guessed mass policy makes of massless ones
/// (`bound_mass = 0.01`), written into the URDF itself.
const BOUNDED_SHOULDER_LINK: f64 = 0.01;

#[test]
fn massless_shoulder_links_get_a_guessed_mass_policy_and_check_passes() {
    let dir = temp_dir("massless-check");
    let urdf = dir.join("three_finger_humanoid.urdf");
    std::fs::write(
        &urdf,
        signbot_testing::humanoids::three_finger_humanoid(0.0),
    )
    .unwrap();
    let manifest = new_and_check(&dir, &urdf, "three_finger_humanoid", false);
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(
        text.contains("[simulation]\nmass_policy = { bound_mass = 0.01"),
        "{text}"
    );
    let (mean, max) = keypoint_error(&manifest);
    assert!(
        mean < MEAN_ERROR_MM && max < MAX_ERROR_MM,
        "{mean} / {max} mm"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A massless moving link runs once the guessed mass policy bounds it (the regression this
/// guards: the policy's fix reached the body but not the links the backends build from).
#[test]
fn a_three_finger_humanoid_with_massless_shoulder_links_signs_on_rapier() {
    three_commands(
        "three_finger_massless",
        &signbot_testing::humanoids::three_finger_humanoid(0.0),
        false,
        "rapier",
    );
}

#[test]
fn a_three_finger_humanoid_signs_on_rapier() {
    three_commands(
        "three_finger_humanoid",
        &signbot_testing::humanoids::three_finger_humanoid(BOUNDED_SHOULDER_LINK),
        false,
        "rapier",
    );
}

/// The same on MuJoCo.
#[test]
fn a_three_finger_humanoid_with_massless_shoulder_links_signs_on_mujoco() {
    three_commands(
        "three_finger_massless",
        &signbot_testing::humanoids::three_finger_humanoid(0.0),
        false,
        "mujoco",
    );
}

#[test]
fn a_three_finger_humanoid_signs_on_mujoco() {
    three_commands(
        "three_finger_humanoid",
        &signbot_testing::humanoids::three_finger_humanoid(BOUNDED_SHOULDER_LINK),
        false,
        "mujoco",
    );
}

#[test]
fn a_fixed_base_upper_body_with_sideless_names_signs_on_rapier() {
    three_commands(
        "camel_case_upper_body",
        &signbot_testing::humanoids::camel_case_upper_body(),
        true,
        "rapier",
    );
}

#[test]
fn a_fixed_base_upper_body_with_sideless_names_signs_on_mujoco() {
    three_commands(
        "camel_case_upper_body",
        &signbot_testing::humanoids::camel_case_upper_body(),
        true,
        "mujoco",
    );
}

/// A joint on the midline of a fixed base that no name, side or tree rule places: `new` leaves
/// it a TODO and `check` refuses the manifest naming it (nothing is invented).
#[test]
fn what_new_cannot_infer_is_a_check_error_naming_the_joint() {
    let dir = temp_dir("uninferable");
    let urdf = dir.join("turntable.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="turntable"><link name="base"/>
          <joint name="j7" type="revolute"><parent link="base"/><child link="plate"/>
            <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
            <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
          <link name="plate"><inertial><mass value="1"/>
            <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
        </robot>"#,
    )
    .unwrap();
    let out_dir = dir.join("turntable");
    let new = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--fixed-base",
    ]);
    ok(&new, "embodiment new");
    assert!(String::from_utf8_lossy(&new.stdout).contains("TODO"));
    let manifest = out_dir.join("turntable.toml");
    let check = signbot(&["embodiment", "check", manifest.to_str().unwrap()]);
    assert!(!check.status.success());
    let err = String::from_utf8_lossy(&check.stderr);
    assert!(err.contains("j7"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `signbot retarget` of a real signer's `.pose` onto an inferred manifest moves the arms by the
/// keypoint IK as `run` does (it went through the mapped robots' keypoint path, which has no
/// arms to place on a map-less manifest, and only moved the hands).
#[test]
fn retarget_of_a_real_signer_on_an_inferred_manifest_moves_the_arms() {
    let dir = temp_dir("retarget-pose");
    let urdf = dir.join("h1.urdf");
    std::fs::write(&urdf, h1_urdf()).unwrap();
    let manifest = new_and_check(&dir, &urdf, "h1", false);
    let real = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sdk/motion-io/tests/fixtures/pose/real/ase_H.pose"
    );
    let out = dir.join("ase_H.sbm");
    let retarget = signbot(&[
        "retarget",
        "--embodiment",
        manifest.to_str().unwrap(),
        "--motion",
        real,
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    ok(&retarget, "retarget");
    let summary: serde_json::Value = serde_json::from_slice(&retarget.stdout).unwrap();
    let arm = &summary["arm_error_mm"];
    assert!(arm["mean"].as_f64().unwrap() < MEAN_ERROR_MM, "{summary}");
    let spec = EmbodimentSpec::from_manifest_file(&manifest).unwrap();
    let reference = signbot::motion::io::read_reference(&out).unwrap();
    let elbow = spec
        .model()
        .dof_names()
        .position(|n| n == "left_elbow_joint")
        .unwrap();
    let (lo, hi) = (0..reference.frames())
        .map(|f| reference.q(f)[elbow])
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    assert!(hi - lo > 0.1, "the left elbow moved {} rad", hi - lo);
    std::fs::remove_dir_all(&dir).ok();
}

/// The project's Linker hand with its manifest taken away: a hand on its own, its finger joints
/// named without a side (`index_joint1`). `new` takes its base as fixed (nothing reaches the
/// ground) and the whole hand as one side (the robot's name's), rather than splitting it down
/// its midline by position; the fingers then sign by the vector method.
#[test]
fn linker_hand_urdf_alone_signs_after_new_and_check() {
    let dir = temp_dir("linker-hand");
    let urdf = dir.join("linker_hand_right.urdf");
    std::fs::write(
        &urdf,
        std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../embodiments/linker_hand/linker_hand_right.urdf"
        ))
        .unwrap(),
    )
    .unwrap();
    let out_dir = dir.join("hand");
    let new = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    ok(&new, "embodiment new");
    assert!(
        String::from_utf8_lossy(&new.stderr).contains("its base is taken as fixed"),
        "{}",
        String::from_utf8_lossy(&new.stderr)
    );
    let manifest = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "toml"))
        .unwrap();
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(
        !text.contains("TODO") && !text.contains("left_hand ="),
        "{text}"
    );
    ok(
        &signbot(&["embodiment", "check", manifest.to_str().unwrap()]),
        "embodiment check",
    );
    let spec = EmbodimentSpec::from_manifest_file(&manifest).unwrap();
    assert_eq!(spec.hand_retarget().len(), 1);
    let metrics = run(&dir, &manifest, "rapier", false).unwrap();
    assert_eq!(metrics["lower_body"], "pd_stand", "{metrics}");
    std::fs::remove_dir_all(&dir).ok();
}
