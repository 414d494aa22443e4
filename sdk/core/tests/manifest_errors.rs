//! A broken manifest is a typed error that names the manifest and the element, never a panic.

use signbot_core::embodiment::{EmbodimentSpec, ManifestError, ManifestProblem, EXAMPLE_MANIFEST};

const URDF: &str = include_str!("fixtures/urdf/humanoid55_floating.urdf");
const PATH: &str = "robots/example.toml";

fn load(manifest: &str) -> Result<EmbodimentSpec, ManifestError> {
    EmbodimentSpec::from_sources(manifest, PATH, URDF)
}

/// The example with `from` replaced by `to` (which must occur).
fn edited(from: &str, to: &str) -> String {
    assert!(
        EXAMPLE_MANIFEST.contains(from),
        "the example has no '{from}'"
    );
    EXAMPLE_MANIFEST.replacen(from, to, 1)
}

fn problems(manifest: &str) -> Vec<ManifestProblem> {
    match load(manifest) {
        Err(ManifestError::Invalid { path, problems }) => {
            assert_eq!(path.to_str(), Some(PATH));
            problems
        }
        other => panic!("expected problems, got {other:?}"),
    }
}

fn message(manifest: &str) -> String {
    load(manifest).unwrap_err().to_string()
}

#[test]
fn example_manifest_loads() {
    load(EXAMPLE_MANIFEST).unwrap();
}

#[test]
fn malformed_toml_names_file_and_line() {
    let text = edited("[control]", "[control");
    let err = load(&text).unwrap_err();
    assert!(matches!(err, ManifestError::Toml { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains(PATH) && msg.contains("line"), "{msg}");
}

#[test]
fn misspelt_group_lists_the_valid_ones() {
    let msg = message(&edited("torso = [", "torsoo = ["));
    assert!(msg.contains("torsoo") && msg.contains("left_arm"), "{msg}");
}

#[test]
fn missing_required_key_is_named() {
    let msg = message(&edited("physics_hz = 200\n", ""));
    assert!(msg.contains("physics_hz"), "{msg}");
}

#[test]
fn invalid_urdf_is_reported_with_both_files() {
    let err =
        EmbodimentSpec::from_sources(EXAMPLE_MANIFEST, PATH, "<robot name='x'><link name='a'/>")
            .unwrap_err();
    assert!(matches!(err, ManifestError::Urdf { .. }), "{err:?}");
    assert!(err.to_string().contains(PATH), "{err}");
}

#[test]
fn missing_urdf_file_is_an_io_error_naming_it() {
    let dir = std::env::temp_dir().join(format!("signbot-manifest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("robot.toml");
    std::fs::write(
        &path,
        edited(
            "../../tests/fixtures/urdf/humanoid55_floating.urdf",
            "nowhere.urdf",
        ),
    )
    .unwrap();
    let err = EmbodimentSpec::from_manifest_file(&path).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    assert!(matches!(err, ManifestError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("nowhere.urdf"), "{err}");
}

#[test]
fn unknown_joint_name_is_named() {
    let p = problems(&edited(
        "torso = [\"waist_yaw\"]",
        "torso = [\"waist_yaww\"]",
    ));
    assert!(
        p.iter().any(
            |p| matches!(p, ManifestProblem::UnknownJoint { name, .. } if name == "waist_yaww")
        ),
        "{p:?}"
    );
    // …and the joint it should have named is now in no group.
    assert!(p
        .iter()
        .any(|p| matches!(p, ManifestProblem::DofInNoGroup { joint } if joint == "waist_yaw")));
}

#[test]
fn fixed_joint_in_a_group_says_it_is_fixed() {
    let p = problems(&edited(
        "torso = [\"waist_yaw\"",
        "torso = [\"neck_joint\", \"waist_yaw\"",
    ));
    assert!(
        p.iter().any(
            |p| matches!(p, ManifestProblem::UnknownJoint { hint, .. } if hint.contains("fixed"))
        ),
        "{p:?}"
    );
}

#[test]
fn pattern_matching_nothing_is_reported() {
    let p = problems(&edited(
        "left_wrist = [\"left_wrist_*\"]",
        "left_wrist = [\"left_wrist_*\", \"left_wirst_*\"]",
    ));
    assert!(
        p.iter().any(|p| matches!(p, ManifestProblem::PatternMatchesNothing { pattern, .. } if pattern == "left_wirst_*")),
        "{p:?}"
    );
}

#[test]
fn dof_in_two_groups_names_both() {
    let p = problems(&edited(
        "torso = [\"waist_yaw\"]",
        "torso = [\"waist_yaw\", \"left_knee\"]",
    ));
    assert!(
        p.iter().any(
            |p| matches!(p, ManifestProblem::DofInTwoGroups { joint, first, second }
            if joint == "left_knee" && first == "legs" && second == "torso")
        ),
        "{p:?}"
    );
}

#[test]
fn dof_in_no_group_is_named() {
    let p = problems(&edited("torso = [\"waist_yaw\"]\n", ""));
    assert_eq!(
        p,
        vec![ManifestProblem::DofInNoGroup {
            joint: "waist_yaw".into()
        }]
    );
}

#[test]
fn default_pose_outside_limits_is_reported() {
    let p = problems(&edited("\"*_knee\" = 0.8", "\"*_knee\" = 3.5"));
    assert!(
        p.iter().any(|p| matches!(p, ManifestProblem::OutsideLimits { joint, value, .. } if joint == "left_knee" && *value == 3.5)),
        "{p:?}"
    );
}

#[test]
fn conflicting_default_patterns_are_ambiguous() {
    let p = problems(&edited(
        "\"*_knee\" = 0.8",
        "\"*_knee\" = 0.8\n\"left_*nee\" = 0.5",
    ));
    assert!(
        p.iter().any(
            |p| matches!(p, ManifestProblem::AmbiguousDefault { joint, .. } if joint == "left_knee")
        ),
        "{p:?}"
    );
    // An exact name settles it.
    load(&edited(
        "\"*_knee\" = 0.8",
        "\"*_knee\" = 0.8\n\"left_*nee\" = 0.5\nleft_knee = 0.6",
    ))
    .unwrap();
}

#[test]
fn non_positive_gain_is_reported_with_its_entry() {
    let p = problems(&edited("kp = 300.0", "kp = -300.0"));
    assert!(
        p.iter().any(|p| matches!(
            p,
            ManifestProblem::BadGain {
                entry: 3,
                field: "kp",
                ..
            }
        )),
        "{p:?}"
    );
    let p = problems(&edited("torque_limit = 100.0", "torque_limit = 0.0"));
    assert!(
        p.iter().any(|p| matches!(
            p,
            ManifestProblem::BadGain {
                field: "torque_limit",
                ..
            }
        )),
        "{p:?}"
    );
}

#[test]
fn joint_without_gains_is_named() {
    let p = problems(&edited("joints = [\"*\"]", "joints = [\"left_*\"]"));
    assert!(
        p.iter().any(
            |p| matches!(p, ManifestProblem::MissingGains { joint } if joint == "right_elbow")
        ),
        "{p:?}"
    );
}

#[test]
fn unknown_keypoint_link_is_named() {
    let p = problems(&edited(
        "link = \"left_elbow_link\"",
        "link = \"left_elbow_lnk\"",
    ));
    assert!(
        p.iter().any(
            |p| matches!(p, ManifestProblem::UnknownLink { name, .. } if name == "left_elbow_lnk")
        ),
        "{p:?}"
    );
}

#[test]
fn unknown_contact_link_is_named() {
    let p = problems(&edited(
        "\"left_foot_link\", \"right_foot_link\"",
        "\"left_foot_link\", \"right_feet\"",
    ));
    assert!(
        p.iter().any(
            |p| matches!(p, ManifestProblem::UnknownLink { name, .. } if name == "right_feet")
        ),
        "{p:?}"
    );
}

#[test]
fn unknown_smplx_joint_is_named() {
    let p = problems(&edited("smplx = \"spine3\"", "smplx = \"spine4\""));
    assert!(
        p.iter()
            .any(|p| matches!(p, ManifestProblem::UnknownSmplxJoint { name } if name == "spine4")),
        "{p:?}"
    );
}

#[test]
fn rates_must_divide() {
    let msg = message(&edited("control_hz = 50", "control_hz = 60"));
    assert!(msg.contains("whole multiple"), "{msg}");
}

#[test]
fn floating_base_needs_a_spawn_height() {
    let msg = message(&edited("spawn_height = 1.0\n", ""));
    assert!(msg.contains("spawn_height"), "{msg}");
}

#[test]
fn lower_body_must_fit_the_base() {
    let msg = message(&edited(
        "lower_body = \"legged\"",
        "lower_body = \"fixed_base\"",
    ));
    assert!(msg.contains("lower_body"), "{msg}");
}

#[test]
fn hand_vectors_must_have_matching_lengths_and_ranges() {
    let msg = message(&edited(
        "human_task = [4, 8, 12, 16, 20]",
        "human_task = [4, 8, 12, 16, 21]",
    ));
    assert!(msg.contains("21") && msg.contains("out of range"), "{msg}");
    let msg = message(&edited(
        "human_origin = [0, 0, 0, 0, 0]",
        "human_origin = [0, 0, 0, 0]",
    ));
    assert!(msg.contains("one entry per vector"), "{msg}");
    let msg = message(&edited("low_pass_alpha = 0.8", "low_pass_alpha = 1.8"));
    assert!(msg.contains("low_pass_alpha"), "{msg}");
}

#[test]
fn every_problem_is_listed_at_once() {
    let text = edited("kp = 300.0", "kp = 0.0").replacen("torso = [\"waist_yaw\"]\n", "", 1);
    let p = problems(&text);
    assert!(p.len() >= 2, "{p:?}");
    let msg = message(&text);
    assert!(msg.contains("problems:"), "{msg}");
}
