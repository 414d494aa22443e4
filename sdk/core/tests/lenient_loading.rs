//! Lenient loading (issue 20, part 1): what pinocchio loads, signbot loads, with the same mass,
//! centre of mass and dynamics, and a [`Repair`] for each thing it did; strict loading refuses
//! the same files as before (those refusals are tested in `model_errors.rs`).
//!
//! One test per repair, each on a small inline URDF, then the repairs reported on the two
//! fixtures `fixtures/lenient/lenient_{leg,arm}.urdf`, which have them all but the massless leaf;
//! their mass, centre of mass, kinematics and dynamics are pinocchio's golden values
//! (`scripts/golden/pinocchio_golden.py`, checked in `tests/pinocchio_golden.rs`).

use signbot_core::dynamics;
use signbot_core::kinematics;
use signbot_core::model::{BaseJoint, LoadOptions, ModelError, Repair, RobotModel};

/// A valid inertial block: 1 kg, a small solid body.
const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;

fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{INERTIAL}</link>"#)
}

fn link_with_inertia(name: &str, mass: &str, inertia: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><mass value="{mass}"/><inertia {inertia}/></inertial></link>"#
    )
}

fn massless(name: &str) -> String {
    format!(r#"<link name="{name}"/>"#)
}

fn revolute(name: &str, parent: &str, child: &str) -> String {
    revolute_about(name, parent, child, "0 0 1")
}

fn revolute_about(name: &str, parent: &str, child: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>"#
    )
}

fn fixed(name: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 0.1"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!(r#"<robot name="test">{}</robot>"#, parts.concat())
}

fn lenient(xml: &str, base: BaseJoint) -> (RobotModel, Vec<Repair>) {
    RobotModel::from_urdf_str_with(xml, base, LoadOptions::default())
        .unwrap_or_else(|e| panic!("lenient loading refused it: {e}\n{xml}"))
}

fn strict_err(xml: &str, base: BaseJoint) -> ModelError {
    let strict = RobotModel::from_urdf_str_with(xml, base, LoadOptions::strict()).map(|_| ());
    let old = RobotModel::from_urdf_str(xml, base).map(|_| ());
    assert_eq!(
        strict.as_ref().map_err(ToString::to_string),
        old.as_ref().map_err(ToString::to_string),
        "strict options and from_urdf_str differ"
    );
    strict.expect_err("strict loading must refuse it")
}

/// The repairs other than merged frames.
fn deviations(repairs: &[Repair]) -> Vec<&Repair> {
    repairs
        .iter()
        .filter(|r| !matches!(r, Repair::MergedFrame { .. }))
        .collect()
}

#[test]
fn lenient_is_the_default_and_strict_is_what_from_urdf_str_does() {
    assert_eq!(LoadOptions::default(), LoadOptions::lenient());
    assert!(LoadOptions::strict().strict);
    // A valid file loads the same either way, with nothing to report.
    let xml = robot(&[
        massless("base"),
        link("arm"),
        revolute("shoulder", "base", "arm"),
    ]);
    let (model, repairs) = lenient(&xml, BaseJoint::Fixed);
    assert!(repairs.is_empty(), "{repairs:?}");
    let (strict, strict_repairs) =
        RobotModel::from_urdf_str_with(&xml, BaseJoint::Fixed, LoadOptions::strict()).unwrap();
    assert!(strict_repairs.is_empty());
    assert_eq!(model.total_mass(), strict.total_mass());
    assert_eq!(model.bodies(), strict.bodies());
}

// Item 1 --------------------------------------------------------------------------------------

#[test]
fn massless_fixed_children_are_frames_of_their_parent_body() {
    // A camera with its optical frame, an IMU without <inertial>, a contact frame and a
    // force-torque sensor frame with explicit zeros: frames of the body they are fixed to.
    let xml = robot(&[
        link("base"),
        link("arm"),
        massless("camera_link"),
        massless("camera_optical_frame"),
        massless("imu_link"),
        massless("hand_contact"),
        link_with_inertia(
            "ft_sensor_frame",
            "0",
            r#"ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0""#,
        ),
        revolute("shoulder", "base", "arm"),
        fixed("camera_joint", "base", "camera_link"),
        fixed(
            "camera_optical_joint",
            "camera_link",
            "camera_optical_frame",
        ),
        fixed("imu_joint", "base", "imu_link"),
        fixed("contact_joint", "arm", "hand_contact"),
        fixed("ft_joint", "arm", "ft_sensor_frame"),
    ]);
    for base in [BaseJoint::Floating, BaseJoint::Fixed] {
        let (model, repairs) = lenient(&xml, base);
        assert_eq!(model.bodies().len(), 2, "frames are not bodies");
        assert_eq!(model.links().len(), 7, "frames keep their names");
        let body_of = |name: &str| model.links()[model.link_id(name).expect(name)].body;
        for (frame, parent) in [
            ("camera_link", "base"),
            ("camera_optical_frame", "base"),
            ("imu_link", "base"),
            ("hand_contact", "arm"),
            ("ft_sensor_frame", "arm"),
        ] {
            assert_eq!(body_of(frame), body_of(parent), "{frame}");
            assert!(
                repairs.contains(&Repair::MergedFrame {
                    link: frame.into(),
                    body: parent.into()
                }),
                "{frame}: {repairs:?}"
            );
        }
        assert!(deviations(&repairs).is_empty(), "{repairs:?}");
        // The frames add nothing: mass as the two bodies alone.
        let expected = if base == BaseJoint::Floating {
            2.0
        } else {
            1.0
        };
        assert_eq!(model.total_mass(), expected);
        // No deviation from the URDF: strict loading agrees, merged frames and all.
        let (_, strict) =
            RobotModel::from_urdf_str_with(&xml, base, LoadOptions::strict()).unwrap();
        assert_eq!(strict, repairs);
    }
    let message = Repair::MergedFrame {
        link: "camera_link".into(),
        body: "base".into(),
    }
    .to_string();
    assert!(
        message.contains("'camera_link'") && message.contains("'base'"),
        "{message}"
    );
}

// Item 2 --------------------------------------------------------------------------------------

#[test]
fn round_off_negative_principal_moment_is_clamped_to_zero() {
    let xml = robot(&[
        link_with_inertia(
            "base_link",
            "3",
            r#"ixx="0.02" iyy="0.02" izz="-2.2e-22" ixy="0" ixz="0" iyz="0""#,
        ),
        link("arm"),
        revolute_about("shoulder", "base_link", "arm", "0 1 0"),
    ]);
    let (model, repairs) = lenient(&xml, BaseJoint::Floating);
    assert!(
        matches!(&repairs[..], [Repair::ClampedEigenvalues { link, principal }]
            if link == "base_link" && principal[0] == -2.2e-22 && principal[2] == 0.02),
        "{repairs:?}"
    );
    let base = &model.links()[model.link_id("base_link").unwrap()];
    assert_eq!(base.inertial.inertia[(2, 2)], 0.0);
    assert!((base.inertial.inertia[(1, 1)] - 0.02).abs() < 1e-17);
    assert!(repairs[0].to_string().contains("base_link"));
    assert!(matches!(
        strict_err(&xml, BaseJoint::Floating),
        ModelError::InertiaNotPositiveDefinite { link, .. } if link == "base_link"
    ));
    // The dynamics run on it: the arm's inertia completes the base's about z.
    let mut data = model.data();
    let q = model.neutral_configuration();
    let tau = vec![0.0; model.nv()];
    let a = dynamics::aba(&model, &mut data, q.as_slice(), &tau, &tau).unwrap();
    assert!(a.iter().all(|x| x.is_finite()), "{a}");
}

#[test]
fn clearly_negative_principal_moment_loads_as_is_with_a_warning() {
    // −1e-9 is no rounding error of a 0.05 kg·m² trace (the limit is 1e-12 · trace): pinocchio
    // loads it as is (example-robot-data's romeo_laas_small and tiago do have such tensors),
    // lenient loading too and says so; strict loading refuses it; a simulation refuses it
    // unless its mass policy bounds the inertia (sim::MassPolicy).
    let xml = robot(&[
        massless("base"),
        link_with_inertia(
            "arm",
            "1",
            r#"ixx="0.02" iyy="0.03" izz="-1e-9" ixy="0" ixz="0" iyz="0""#,
        ),
        revolute("shoulder", "base", "arm"),
    ]);
    let (model, repairs) = lenient(&xml, BaseJoint::Fixed);
    assert!(
        repairs.iter().any(
            |r| matches!(r, Repair::IndefiniteInertia { link, principal } if link == "arm" && principal[0] < 0.0)
        ),
        "{repairs:?}"
    );
    assert_eq!(model.links()[1].inertial.inertia[(2, 2)], -1e-9);
    assert!(matches!(
        strict_err(&xml, BaseJoint::Fixed),
        ModelError::InertiaNotPositiveDefinite { link, .. } if link == "arm"
    ));
}

#[test]
fn singular_inertia_with_mass_loads_with_a_warning() {
    // A point mass off the axis: pinocchio loads it; strict loading refuses it.
    let xml = robot(&[
        massless("base"),
        r#"<link name="bob"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>"#.to_string(),
        revolute("hinge", "base", "bob"),
    ]);
    let (_, repairs) = lenient(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&repairs[..], [Repair::SingularInertia { link, .. }] if link == "bob"),
        "{repairs:?}"
    );
    assert!(matches!(
        strict_err(&xml, BaseJoint::Fixed),
        ModelError::InertiaNotPositiveDefinite { .. }
    ));
}

// Item 3 --------------------------------------------------------------------------------------

#[test]
fn revolute_and_prismatic_joints_without_limit_are_unlimited() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        link("slider"),
        r#"<joint name="elbow" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/></joint>"#.into(),
        r#"<joint name="rail" type="prismatic"><parent link="arm"/><child link="slider"/><axis xyz="1 0 0"/></joint>"#.into(),
    ]);
    let (model, repairs) = lenient(&xml, BaseJoint::Fixed);
    assert_eq!(
        repairs,
        [
            Repair::AssumedLimits {
                joint: "elbow".into(),
                kind: "revolute"
            },
            Repair::AssumedLimits {
                joint: "rail".into(),
                kind: "prismatic"
            }
        ]
    );
    for name in ["elbow", "rail"] {
        let limits = model.joints()[model.joint_id(name).unwrap()].limits;
        assert_eq!(
            limits,
            signbot_core::model::JointLimits::unlimited(),
            "{name}"
        );
    }
    let message = repairs[0].to_string();
    assert!(
        message.contains("'elbow'") && message.contains("<limit>"),
        "{message}"
    );
    assert!(matches!(
        strict_err(&xml, BaseJoint::Fixed),
        ModelError::MissingLimits { joint, .. } if joint == "elbow"
    ));
}

// Item 4 --------------------------------------------------------------------------------------

#[test]
fn massless_links_between_joints_are_bodies_of_zero_inertia() {
    // A hip of three chained revolute joints through two massless links, and a massless finger
    // link with a massive tip beyond it.
    let xml = robot(&[
        link("pelvis"),
        massless("hip_yaw_link"),
        massless("hip_roll_link"),
        link("thigh"),
        massless("finger_proximal"),
        link("finger_tip"),
        revolute_about("hip_yaw", "pelvis", "hip_yaw_link", "0 0 1"),
        revolute_about("hip_roll", "hip_yaw_link", "hip_roll_link", "1 0 0"),
        revolute_about("hip_pitch", "hip_roll_link", "thigh", "0 1 0"),
        revolute_about("finger_base", "thigh", "finger_proximal", "0 0 1"),
        revolute_about("finger_joint", "finger_proximal", "finger_tip", "0 1 0"),
    ]);
    let (model, repairs) = lenient(&xml, BaseJoint::Floating);
    let massless_bodies: Vec<&str> = repairs
        .iter()
        .filter_map(|r| match r {
            Repair::MasslessBody { link } => Some(link.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(
        massless_bodies,
        ["hip_yaw_link", "hip_roll_link", "finger_proximal"]
    );
    assert_eq!(model.bodies().len(), 6);
    assert_eq!(model.total_mass(), 3.0);
    // Kinematics and dynamics never divide by a body's own mass.
    let mut data = model.data();
    let mut q = model.neutral_configuration();
    for (i, x) in q.iter_mut().enumerate().skip(7) {
        *x = 0.2 * i as f64;
    }
    let v: Vec<f64> = (0..model.nv()).map(|i| 0.1 * i as f64 - 0.3).collect();
    let tau: Vec<f64> = (0..model.nv()).map(|i| 0.05 * i as f64).collect();
    let com = kinematics::center_of_mass(&model, &mut data, q.as_slice()).unwrap();
    assert!(com.iter().all(|x| x.is_finite()));
    let a = dynamics::aba(&model, &mut data, q.as_slice(), &v, &tau)
        .unwrap()
        .clone();
    assert!(a.iter().all(|x| x.is_finite()), "{a}");
    // ABA agrees with RNEA: τ = RNEA(q, v, ABA(q, v, τ)).
    let back = dynamics::rnea(&model, &mut data, q.as_slice(), &v, a.as_slice()).unwrap();
    for (b, t) in back.iter().zip(&tau) {
        assert!((b - t).abs() < 1e-9, "{back} vs {tau:?}");
    }
    assert!(matches!(
        strict_err(&xml, BaseJoint::Floating),
        ModelError::NonPositiveMass { .. }
    ));
}

#[test]
fn massless_floating_base_is_refused_even_when_lenient() {
    // Its six coordinates and its first joint would move the same inertia.
    let xml = robot(&[
        massless("pelvis"),
        link("thigh"),
        revolute("hip", "pelvis", "thigh"),
    ]);
    let err = RobotModel::from_urdf_str_with(&xml, BaseJoint::Floating, LoadOptions::default())
        .unwrap_err();
    assert!(
        matches!(&err, ModelError::NonPositiveMass { link, reason, .. }
            if link == "pelvis" && reason.contains("floating base")),
        "{err:?}"
    );
    // On a fixed base the root is the world: loaded, strict or not.
    lenient(&xml, BaseJoint::Fixed);
}

#[test]
fn massless_moving_leaf_loads_for_kinematics_with_a_warning() {
    // Nothing of mass beyond the joint (a gripper finger without <inertial>, as in
    // example-robot-data's bravo7 and romeo): pinocchio loads it, and so does lenient loading,
    // saying that dynamics and simulation need mass; strict loading refuses it.
    let xml = robot(&[
        link("base"),
        massless("tip"),
        massless("tip_frame"),
        revolute("tip_joint", "base", "tip"),
        fixed("tip_frame_joint", "tip", "tip_frame"),
    ]);
    let (model, repairs) = lenient(&xml, BaseJoint::Floating);
    assert_eq!(model.dof(), 1);
    assert!(
        repairs
            .iter()
            .any(|r| matches!(r, Repair::MasslessLeaf { link } if link == "tip")),
        "{repairs:?}"
    );
    assert!(matches!(
        strict_err(&xml, BaseJoint::Floating),
        ModelError::NonPositiveMass { link, .. } if link == "tip"
    ));
}

#[test]
fn mimic_tags_that_couple_nothing_are_ignored_when_lenient() {
    // As in example-robot-data: talos's gripper has a <mimic> on a fixed joint, alex's hands
    // a mimic of a joint the file does not have. pinocchio ignores every mimic; lenient loading
    // ignores these and keeps the joint independent; strict loading refuses them.
    let with_mimic = |kind: &str, target: &str| {
        robot(&[
            link("base"),
            link("a"),
            link("b"),
            revolute("driver", "base", "a"),
            format!(
                r#"<joint name="follower" type="{kind}"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="{target}"/></joint>"#
            ),
        ])
    };
    let (model, repairs) = lenient(&with_mimic("revolute", "nowhere"), BaseJoint::Fixed);
    assert_eq!(model.dof(), 2, "the follower is independent");
    assert!(!model.has_mimic());
    assert!(repairs.iter().any(|r| matches!(
        r,
        Repair::IgnoredMimic { joint, target, .. } if joint == "follower" && target == "nowhere"
    )));
    assert!(matches!(
        strict_err(&with_mimic("revolute", "nowhere"), BaseJoint::Fixed),
        ModelError::MimicUnknownJoint { .. }
    ));
    let (model, repairs) = lenient(&with_mimic("fixed", "driver"), BaseJoint::Fixed);
    assert_eq!(model.dof(), 1);
    assert!(repairs
        .iter()
        .any(|r| matches!(r, Repair::IgnoredMimic { joint, .. } if joint == "follower")));
    // A mimic that couples two moving joints is kept.
    let (model, repairs) = lenient(&with_mimic("revolute", "driver"), BaseJoint::Fixed);
    assert_eq!(model.dof(), 1);
    assert!(model.has_mimic());
    assert!(!repairs
        .iter()
        .any(|r| matches!(r, Repair::IgnoredMimic { .. })));
}

// Item 5 --------------------------------------------------------------------------------------

#[test]
fn inertia_breaking_the_triangle_inequality_loads_with_a_warning() {
    for (inertia, principal) in [
        // Slightly: CAD rounding.
        (
            r#"ixx="0.01" iyy="0.01" izz="0.0201" ixy="0" ixz="0" iyz="0""#,
            [0.01, 0.01, 0.0201],
        ),
        // Grossly: a hand's sensor mount.
        (
            r#"ixx="1" iyy="1" izz="3" ixy="0" ixz="0" iyz="0""#,
            [1.0, 1.0, 3.0],
        ),
    ] {
        let xml = robot(&[
            massless("base"),
            link_with_inertia("mount", "0.2", inertia),
            revolute("wrist", "base", "mount"),
        ]);
        let (model, repairs) = lenient(&xml, BaseJoint::Fixed);
        assert_eq!(
            repairs,
            [Repair::TriangleInequality {
                link: "mount".into(),
                principal
            }]
        );
        let mount = &model.links()[model.link_id("mount").unwrap()];
        assert_eq!(mount.inertial.inertia[(2, 2)], principal[2], "loaded as is");
        assert!(repairs[0].to_string().contains("triangle"));
        assert!(matches!(
            strict_err(&xml, BaseJoint::Fixed),
            ModelError::InertiaTriangleInequality { link, .. } if link == "mount"
        ));
    }
}

// Item 6 --------------------------------------------------------------------------------------

#[test]
fn empty_texture_is_dropped_with_its_position() {
    let xml = format!(
        "<robot name=\"test\">\n{}\n<link name=\"arm\">{INERTIAL}<visual><geometry><sphere radius=\"0.1\"/></geometry>\n<material name=\"m\"><color rgba=\"1 0 0 1\"/><texture/></material></visual></link>\n{}</robot>",
        massless("base"),
        revolute("shoulder", "base", "arm")
    );
    let (model, repairs) = lenient(&xml, BaseJoint::Fixed);
    assert_eq!(model.dof(), 1);
    assert_eq!(
        repairs,
        [Repair::DroppedEmptyTexture {
            location: "line 4, column 43".into()
        }]
    );
    let err = strict_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::Malformed { message } if message.contains("filename")),
        "{err:?}"
    );
}

// All of them (their kinematics and dynamics against pinocchio: tests/pinocchio_golden.rs, which
// loads the fixtures marked "lenient" leniently) --------------------------------------------------

fn fixture() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lenient/lenient_leg.urdf")
}

#[test]
fn lenient_leg_reports_every_repair_and_strict_refuses_it() {
    let (_, repairs) =
        RobotModel::from_urdf_file_with(fixture(), BaseJoint::Floating, LoadOptions::default())
            .unwrap();
    let text: Vec<String> = repairs.iter().map(ToString::to_string).collect();
    let kinds: Vec<&str> = repairs
        .iter()
        .map(|r| match r {
            Repair::MergedFrame { .. } => "frame",
            Repair::ClampedEigenvalues { .. } => "clamped",
            Repair::SingularInertia { .. } => "singular",
            Repair::TriangleInequality { .. } => "triangle",
            Repair::AssumedLimits { .. } => "limits",
            Repair::MasslessBody { .. } => "massless",
            Repair::DroppedEmptyTexture { .. } => "texture",
            _ => "other",
        })
        .collect();
    assert_eq!(
        kinds,
        [
            "texture", "clamped", "triangle", "limits", "massless", "massless", "frame", "frame",
            "frame", "frame"
        ],
        "{text:#?}"
    );
    assert!(
        text[0].contains("lenient_leg.urdf") && text[0].contains("line 15"),
        "{}",
        text[0]
    );
    assert!(RobotModel::from_urdf_file(fixture(), BaseJoint::Floating).is_err());
}

#[test]
fn lenient_arm_reports_every_repair_and_strict_refuses_it() {
    // The second fixture of the pinocchio golden set (tests/pinocchio_golden.rs compares its
    // kinematics and dynamics): the repair classes the leg does not have.
    let path = fixture().with_file_name("lenient_arm.urdf");
    let (_, repairs) =
        RobotModel::from_urdf_file_with(&path, BaseJoint::Fixed, LoadOptions::default()).unwrap();
    let kinds: Vec<&str> = repairs
        .iter()
        .map(|r| match r {
            Repair::IndefiniteInertia { link, .. } if link == "forearm" => "indefinite",
            Repair::IgnoredMimic { joint, .. } if joint == "wrist" => "mimic of nothing",
            Repair::IgnoredMimic { joint, .. } if joint == "finger_pad_joint" => "mimic on fixed",
            Repair::AssumedLimits { joint, .. } if joint == "shoulder_roll" => "limits",
            Repair::MasslessBody { link, .. } if link == "shoulder_pitch_link" => "massless",
            _ => "other",
        })
        .collect();
    assert_eq!(
        kinds,
        [
            "indefinite",
            "mimic of nothing",
            "mimic on fixed",
            "limits",
            "massless"
        ],
        "{repairs:#?}"
    );
    assert!(RobotModel::from_urdf_file(&path, BaseJoint::Fixed).is_err());
}

#[test]
fn mutated_lenient_leg_never_panics_when_lenient() {
    // Lenient loading takes paths strict loading never reaches (clamping, massless bodies,
    // dropped textures): hostile numbers and cut bytes must still give errors, not panics.
    const SOURCE: &str = include_str!("fixtures/lenient/lenient_leg.urdf");
    const HOSTILE: [&str; 8] = [
        "NaN", "inf", "-inf", "-1", "0", "1e308", "-1e-300", "-1e-16",
    ];
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    let numbers: Vec<(usize, usize)> = {
        let b = SOURCE.as_bytes();
        let mut spans = Vec::new();
        let mut i = 0;
        while i < b.len() {
            if b[i] == b'"'
                && b.get(i + 1)
                    .is_some_and(|c| c.is_ascii_digit() || *c == b'-')
            {
                let end = i + 1 + SOURCE[i + 1..].find('"').unwrap();
                spans.push((i + 1, end));
                i = end;
            }
            i += 1;
        }
        spans
    };
    let mut loaded = 0;
    for case in 0..600 {
        let mut text = SOURCE.to_owned();
        if case % 4 == 3 {
            let start = next(text.len());
            let end = (start + 1 + next(40)).min(text.len());
            if text.is_char_boundary(start) && text.is_char_boundary(end) {
                text.replace_range(start..end, "");
            }
        } else {
            let (start, end) = numbers[next(numbers.len())];
            let value = HOSTILE[next(HOSTILE.len())];
            text = format!("{}{value}{}", &SOURCE[..start], &SOURCE[end..]);
        }
        let base = if case % 2 == 0 {
            BaseJoint::Floating
        } else {
            BaseJoint::Fixed
        };
        let outcome = std::panic::catch_unwind(|| {
            let Ok((model, _)) =
                RobotModel::from_urdf_str_with(&text, base, LoadOptions::default())
            else {
                return false;
            };
            let mut data = model.data();
            let q = model.neutral_configuration();
            let zeros = vec![0.0; model.nv()];
            let _ = kinematics::center_of_mass(&model, &mut data, q.as_slice());
            let _ = dynamics::rnea(&model, &mut data, q.as_slice(), &zeros, &zeros);
            let _ = dynamics::aba(&model, &mut data, q.as_slice(), &zeros, &zeros);
            let _ = dynamics::crba(&model, &mut data, q.as_slice());
            true
        });
        match outcome {
            Ok(true) => loaded += 1,
            Ok(false) => {}
            Err(_) => panic!("case {case} panicked on:\n{text}"),
        }
    }
    assert!(loaded > 100, "only {loaded} of 600 mutants loaded");
}
