//! Bad URDF and bad states give typed errors that name the offending element, never a panic.
//!
//! One test per bad input, each on a small inline URDF, asserting the exact [`ModelError`] or
//! [`StateError`] variant, that its fields name the offending link or joint, and that its message
//! does too. The last test mutates a valid fixture thousands of times (deterministically) and
//! checks that neither loading nor evaluating a model ever panics.

use std::panic::{catch_unwind, AssertUnwindSafe};

use signbot_core::dynamics;
use signbot_core::kinematics::{self, ReferenceFrame};
use signbot_core::model::{BaseJoint, ModelError, RobotModel, StateError};

// ---------------------------------------------------------------------------------------------
// Building blocks of the inline URDFs.

/// A valid inertial block: 1 kg, a small solid body.
const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;

/// A link with [`INERTIAL`].
fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{INERTIAL}</link>"#)
}

/// A link with the given `<inertial>` contents (mass, inertia, origin).
fn link_with_inertial(name: &str, inertial: &str) -> String {
    format!(r#"<link name="{name}"><inertial>{inertial}</inertial></link>"#)
}

/// A link with one `<mass>` and a diagonal inertia.
fn link_with_mass(name: &str, mass: &str) -> String {
    link_with_inertial(
        name,
        &format!(
            r#"<mass value="{mass}"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>"#
        ),
    )
}

/// A link without mass (no `<inertial>`).
fn massless(name: &str) -> String {
    format!(r#"<link name="{name}"/>"#)
}

/// A revolute joint about z with valid limits; `extra` goes inside `<joint>`.
fn revolute(name: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="5"/>{extra}</joint>"#
    )
}

/// A joint of any type; `body` is everything inside `<joint>` after parent and child.
fn joint(name: &str, kind: &str, parent: &str, child: &str, body: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{body}</joint>"#
    )
}

/// A fixed joint.
fn fixed(name: &str, parent: &str, child: &str) -> String {
    joint(name, "fixed", parent, child, "")
}

/// `<robot name="test">` around the parts.
fn robot(parts: &[String]) -> String {
    format!(r#"<robot name="test">{}</robot>"#, parts.concat())
}

/// The error of loading `xml`, which must fail.
fn load_err(xml: &str, base: BaseJoint) -> ModelError {
    match RobotModel::from_urdf_str(xml, base) {
        Ok(model) => panic!(
            "expected an error, the URDF loaded ({} links, {} DoF):\n{xml}",
            model.links().len(),
            model.dof()
        ),
        Err(e) => e,
    }
}

/// The model of `xml`, which must load.
fn load_ok(xml: &str, base: BaseJoint) -> RobotModel {
    RobotModel::from_urdf_str(xml, base)
        .unwrap_or_else(|e| panic!("expected the URDF to load, got {e:?}:\n{xml}"))
}

/// Asserts that the error's message contains every name.
fn assert_mentions(err: &dyn std::error::Error, names: &[&str]) {
    let message = err.to_string();
    for name in names {
        assert!(
            message.contains(name),
            "message {message:?} does not mention {name:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Control: the building blocks make a valid robot, so each error below is the one injected.

#[test]
fn control_urdf_loads() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        massless("tip"),
        revolute("shoulder", "base", "arm", ""),
        fixed("tip_mount", "arm", "tip"),
    ]);
    let model = load_ok(&xml, BaseJoint::Fixed);
    assert_eq!(model.dof(), 1);
    assert_eq!(model.links().len(), 3);
}

// ---------------------------------------------------------------------------------------------
// Files and XML.

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/urdf/signbot_model_errors_no_such_file.urdf");
    let err = RobotModel::from_urdf_file(&path, BaseJoint::Fixed).unwrap_err();
    assert!(
        matches!(&err, ModelError::Io { path: p, source }
            if *p == path && source.kind() == std::io::ErrorKind::NotFound),
        "{err:?}"
    );
    assert_mentions(&err, &["signbot_model_errors_no_such_file.urdf"]);
}

#[test]
fn malformed_xml_is_a_typed_error() {
    // `<link name="arm">` is never closed. The XML parser urdf-rs uses (RustyXML) reports only
    // "Elements not properly nested", without the element or a position, so the message cannot
    // name `arm`; the error is still typed.
    let xml = format!(
        r#"<robot name="test">{}<link name="arm">{INERTIAL}</robot>"#,
        massless("base")
    );
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::Malformed { message } if message.contains("not properly nested")),
        "{err:?}"
    );
    assert_mentions(&err, &["malformed URDF"]);
}

#[test]
fn unterminated_tag_is_a_typed_error() {
    // `<link name="arm"` lacks its `>`; the parser finds no complete element.
    let xml = format!(
        r#"<robot name="test">{}<link name="arm"</robot>"#,
        massless("base")
    );
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::Malformed { message } if message.contains("No elements")),
        "{err:?}"
    );
}

#[test]
fn unknown_joint_type_is_a_schema_error() {
    // Not a URDF joint type at all: urdf-rs refuses it while deserializing and lists the valid
    // ones (its message does not name the joint).
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint("elbow", "hinge", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::Malformed { message }
            if message.contains("`hinge`") && message.contains("revolute")),
        "{err:?}"
    );
    assert_mentions(&err, &["hinge"]);
}

#[test]
fn robot_without_links_is_refused() {
    let err = load_err(r#"<robot name="empty"></robot>"#, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NoLinks { robot } if robot == "empty"),
        "{err:?}"
    );
    assert_mentions(&err, &["empty"]);
}

// ---------------------------------------------------------------------------------------------
// Names and tree structure.

#[test]
fn unknown_parent_link_is_named() {
    let xml = robot(&[
        link("base"),
        link("arm"),
        revolute("shoulder", "ghost", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::UnknownLink { joint, role, link }
            if joint == "shoulder" && *role == "parent" && link == "ghost"),
        "{err:?}"
    );
    assert_mentions(&err, &["shoulder", "parent", "ghost"]);
}

#[test]
fn unknown_child_link_is_named() {
    let xml = robot(&[
        link("base"),
        link("arm"),
        revolute("shoulder", "base", "ghost", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::UnknownLink { joint, role, link }
            if joint == "shoulder" && *role == "child" && link == "ghost"),
        "{err:?}"
    );
    assert_mentions(&err, &["shoulder", "child", "ghost"]);
}

#[test]
fn kinematic_loop_is_a_cycle_naming_its_links() {
    // `base` is the root; `a` and `b` are each other's parent, so neither hangs off the root.
    let xml = robot(&[
        link("base"),
        link("a"),
        link("b"),
        revolute("a_to_b", "a", "b", ""),
        revolute("b_to_a", "b", "a", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::Cycle { links } if *links == ["a", "b"]),
        "{err:?}"
    );
    assert_mentions(&err, &["kinematic loop", "a, b"]);
}

#[test]
fn loop_through_every_link_is_a_cycle_naming_them_all() {
    // No link is without a parent, so there is no root at all.
    let xml = robot(&[
        link("a"),
        link("b"),
        link("c"),
        revolute("ab", "a", "b", ""),
        revolute("bc", "b", "c", ""),
        revolute("ca", "c", "a", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::Cycle { links } if *links == ["a", "b", "c"]),
        "{err:?}"
    );
    assert_mentions(&err, &["a, b, c"]);
}

#[test]
fn loop_closing_onto_the_tree_is_a_link_with_two_parents() {
    // base → left → tip and base → right → tip: `tip` closes a loop.
    let xml = robot(&[
        massless("base"),
        link("left"),
        link("right"),
        link("tip"),
        revolute("base_left", "base", "left", ""),
        revolute("base_right", "base", "right", ""),
        revolute("left_tip", "left", "tip", ""),
        revolute("right_tip", "right", "tip", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MultipleParents { link, first, second }
            if link == "tip" && first == "left_tip" && second == "right_tip"),
        "{err:?}"
    );
    assert_mentions(&err, &["tip", "left_tip", "right_tip"]);
}

#[test]
fn two_roots_are_refused_naming_both() {
    let xml = robot(&[
        link("base"),
        link("arm"),
        link("stray"),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MultipleRoots { roots } if *roots == ["base", "stray"]),
        "{err:?}"
    );
    assert_mentions(&err, &["2 root links", "base", "stray"]);
}

#[test]
fn duplicate_link_name_is_refused() {
    let xml = robot(&[
        link("base"),
        link("arm"),
        link("arm"),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::DuplicateLink { name } if name == "arm"),
        "{err:?}"
    );
    assert_mentions(&err, &["duplicate link", "arm"]);
}

#[test]
fn duplicate_joint_name_is_refused() {
    let xml = robot(&[
        link("base"),
        link("arm"),
        link("hand"),
        revolute("hinge", "base", "arm", ""),
        revolute("hinge", "arm", "hand", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::DuplicateJoint { name } if name == "hinge"),
        "{err:?}"
    );
    assert_mentions(&err, &["duplicate joint", "hinge"]);
}

// ---------------------------------------------------------------------------------------------
// Mass and inertia.

#[test]
fn negative_mass_on_a_moving_link_is_refused() {
    let xml = robot(&[
        massless("base"),
        link_with_mass("arm", "-1.5"),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonPositiveMass { link, mass, reason }
            if link == "arm" && *mass == -1.5 && reason.contains("negative")),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "-1.5"]);
}

#[test]
fn zero_mass_on_a_moving_leaf_is_refused() {
    let xml = robot(&[
        massless("base"),
        link_with_mass("arm", "0"),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonPositiveMass { link, mass, reason }
            if link == "arm" && *mass == 0.0 && reason.contains("moving")),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "0 kg"]);
}

#[test]
fn zero_mass_on_a_moving_link_between_moving_links_is_refused() {
    // The rule is per rigid body: a massless link driven by its own joint is refused even when
    // the links beyond it (on other moving joints) carry mass.
    let xml = robot(&[
        massless("base"),
        massless("hip_yaw"),
        link("thigh"),
        revolute("yaw", "base", "hip_yaw", ""),
        revolute("pitch", "hip_yaw", "thigh", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonPositiveMass { link, mass, .. }
            if link == "hip_yaw" && *mass == 0.0),
        "{err:?}"
    );
    assert_mentions(&err, &["hip_yaw"]);
}

#[test]
fn zero_mass_on_a_fixed_leaf_is_accepted() {
    // A massless sensor frame fixed to a massive moving link merges into that body.
    let xml = robot(&[
        massless("base"),
        link("arm"),
        massless("camera"),
        revolute("shoulder", "base", "arm", ""),
        fixed("camera_mount", "arm", "camera"),
    ]);
    let model = load_ok(&xml, BaseJoint::Fixed);
    let body_of = |name: &str| model.links()[model.link_id(name).expect(name)].body;
    assert_eq!(body_of("camera"), body_of("arm"));
}

#[test]
fn zero_mass_moving_link_carrying_a_massive_fixed_link_is_accepted() {
    // The moving body is the link plus everything fixed to it: 0 + 1 kg.
    let xml = robot(&[
        massless("base"),
        massless("flange"),
        link("gripper"),
        revolute("wrist", "base", "flange", ""),
        fixed("gripper_mount", "flange", "gripper"),
    ]);
    let model = load_ok(&xml, BaseJoint::Fixed);
    assert_eq!(model.total_mass(), 1.0);
}

#[test]
fn zero_mass_on_a_fixed_base_root_is_accepted() {
    // With a fixed base the root body is the world and needs no mass.
    let xml = robot(&[
        massless("base"),
        link("arm"),
        revolute("shoulder", "base", "arm", ""),
    ]);
    load_ok(&xml, BaseJoint::Fixed);
}

#[test]
fn zero_mass_on_a_floating_root_is_refused() {
    // The same robot with a floating base: the root body moves, so it needs mass.
    let xml = robot(&[
        massless("base"),
        link("arm"),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Floating);
    assert!(
        matches!(&err, ModelError::NonPositiveMass { link, mass, reason }
            if link == "base" && *mass == 0.0 && reason.contains("moving")),
        "{err:?}"
    );
    assert_mentions(&err, &["base"]);
}

#[test]
fn inertia_not_positive_definite_is_refused() {
    let xml = robot(&[
        massless("base"),
        link_with_inertial(
            "arm",
            r#"<mass value="1"/><inertia ixx="-0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>"#,
        ),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InertiaNotPositiveDefinite { link, principal }
            if link == "arm" && principal[0] < 0.0),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "positive-definite"]);
}

#[test]
fn zero_inertia_with_mass_is_not_positive_definite() {
    // A point mass on a moving link has a singular rotational inertia.
    let xml = robot(&[
        massless("base"),
        link_with_inertial(
            "bob",
            r#"<mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>"#,
        ),
        revolute("hinge", "base", "bob", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InertiaNotPositiveDefinite { link, principal }
            if link == "bob" && *principal == [0.0; 3]),
        "{err:?}"
    );
    assert_mentions(&err, &["bob"]);
}

#[test]
fn negative_inertia_on_a_massless_link_is_refused() {
    // A massless link skips the positive-definiteness check (its inertia is usually all zeros),
    // but a negative principal moment would still be merged into the body it is fixed to.
    let xml = robot(&[
        massless("base"),
        link("arm"),
        link_with_inertial(
            "marker",
            r#"<mass value="0"/><inertia ixx="-0.5" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>"#,
        ),
        revolute("shoulder", "base", "arm", ""),
        fixed("marker_mount", "arm", "marker"),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InertiaNotPositiveDefinite { link, principal }
            if link == "marker" && principal[0] == -0.5),
        "{err:?}"
    );
    assert_mentions(&err, &["marker"]);
}

#[test]
fn inertia_breaking_triangle_inequality_is_refused() {
    // Principal moments 1, 1, 3: 1 + 1 < 3.
    let xml = robot(&[
        massless("base"),
        link_with_inertial(
            "arm",
            r#"<mass value="1"/><inertia ixx="1" iyy="1" izz="3" ixy="0" ixz="0" iyz="0"/>"#,
        ),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InertiaTriangleInequality { link, principal }
            if link == "arm" && *principal == [1.0, 1.0, 3.0]),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "triangle"]);
}

// ---------------------------------------------------------------------------------------------
// Non-finite numbers. urdf-rs parses "NaN" and "inf" as f64, so they reach the validator.

#[test]
fn nan_in_joint_origin_xyz_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        revolute("shoulder", "base", "arm", r#"<origin xyz="0 NaN 0"/>"#),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "joint 'shoulder'" && *field == "origin xyz" && value.is_nan()),
        "{err:?}"
    );
    assert_mentions(&err, &["shoulder", "origin xyz", "NaN"]);
}

#[test]
fn nan_in_inertial_origin_is_refused() {
    let xml = robot(&[
        massless("base"),
        link_with_inertial(
            "arm",
            r#"<origin xyz="0 0 0" rpy="0 nan 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>"#,
        ),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "link 'arm' inertial" && *field == "origin rpy" && value.is_nan()),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "origin rpy"]);
}

#[test]
fn inf_in_mass_is_refused() {
    let xml = robot(&[
        massless("base"),
        link_with_mass("arm", "inf"),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "link 'arm' inertial" && *field == "mass" && *value == f64::INFINITY),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "mass", "inf"]);
}

#[test]
fn inf_in_inertia_is_refused() {
    let xml = robot(&[
        massless("base"),
        link_with_inertial(
            "arm",
            r#"<mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="-inf" ixz="0" iyz="0"/>"#,
        ),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "link 'arm' inertial" && *field == "inertia"
                && *value == f64::NEG_INFINITY),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "inertia"]);
}

#[test]
fn nan_in_axis_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "elbow",
            "continuous",
            "base",
            "arm",
            r#"<axis xyz="0 0 NaN"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "joint 'elbow'" && *field == "axis" && value.is_nan()),
        "{err:?}"
    );
    assert_mentions(&err, &["elbow", "axis"]);
}

#[test]
fn nan_in_limit_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "elbow",
            "revolute",
            "base",
            "arm",
            r#"<axis xyz="0 0 1"/><limit lower="NaN" upper="1" effort="10" velocity="5"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, value, .. }
            if element == "joint 'elbow' limit" && value.is_nan()),
        "{err:?}"
    );
    assert_mentions(&err, &["elbow", "limit"]);
}

#[test]
fn nan_in_mimic_multiplier_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("left"),
        link("right"),
        revolute("leader", "base", "left", ""),
        revolute(
            "follower",
            "base",
            "right",
            r#"<mimic joint="leader" multiplier="NaN"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "joint 'follower' mimic" && *field == "multiplier/offset"
                && value.is_nan()),
        "{err:?}"
    );
    assert_mentions(&err, &["follower", "mimic"]);
}

#[test]
fn mass_overflowing_when_links_merge_is_refused() {
    // Each mass is finite, but the body `arm` + `weight` (fixed together) has 2e308 kg = ∞.
    let xml = robot(&[
        massless("base"),
        link_with_mass("arm", "1e308"),
        link_with_mass("weight", "1e308"),
        revolute("shoulder", "base", "arm", ""),
        fixed("weight_mount", "arm", "weight"),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "link 'arm' (with the links fixed to it)"
                && *field == "merged inertia or placement" && *value == f64::INFINITY),
        "{err:?}"
    );
    assert_mentions(&err, &["arm"]);
}

#[test]
fn mimic_chain_overflowing_its_multiplier_is_refused() {
    // a = 1e200 b, b = 1e200 c: each factor is finite, a = 1e400 c is not.
    let xml = robot(&[
        massless("base"),
        link("la"),
        link("lb"),
        link("lc"),
        revolute(
            "a",
            "base",
            "la",
            r#"<mimic joint="b" multiplier="1e200"/>"#,
        ),
        revolute(
            "b",
            "base",
            "lb",
            r#"<mimic joint="c" multiplier="1e200"/>"#,
        ),
        revolute("c", "base", "lc", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, value, .. }
            if element == "joint 'a' mimic" && *value == f64::INFINITY),
        "{err:?}"
    );
    assert_mentions(&err, &["'a'", "mimic chain"]);
}

// ---------------------------------------------------------------------------------------------
// Joints.

#[test]
fn zero_joint_axis_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "slider",
            "prismatic",
            "base",
            "arm",
            r#"<axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::ZeroAxis { joint } if joint == "slider"),
        "{err:?}"
    );
    assert_mentions(&err, &["slider", "zero axis"]);
}

#[test]
fn huge_joint_axis_is_normalized_not_zeroed() {
    // |axis|² overflows to ∞ for components near f64::MAX; the axis must still come out unit.
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "elbow",
            "continuous",
            "base",
            "arm",
            r#"<axis xyz="1e308 0 1e308"/>"#,
        ),
    ]);
    let model = load_ok(&xml, BaseJoint::Fixed);
    let axis = model.joints()[0].axis;
    let expected = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (axis.x - expected).abs() < 1e-15 && axis.y == 0.0 && (axis.z - expected).abs() < 1e-15,
        "axis {axis:?}"
    );
}

#[test]
fn lower_limit_above_upper_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "elbow",
            "revolute",
            "base",
            "arm",
            r#"<axis xyz="0 1 0"/><limit lower="1.5" upper="-0.5" effort="10" velocity="5"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InvertedLimits { joint, lower, upper }
            if joint == "elbow" && *lower == 1.5 && *upper == -0.5),
        "{err:?}"
    );
    assert_mentions(&err, &["elbow", "1.5", "-0.5"]);
}

#[test]
fn negative_velocity_limit_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "elbow",
            "revolute",
            "base",
            "arm",
            r#"<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="-5"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NegativeLimit { joint, field, value }
            if joint == "elbow" && *field == "velocity" && *value == -5.0),
        "{err:?}"
    );
    assert_mentions(&err, &["elbow", "velocity", "-5"]);
}

#[test]
fn negative_effort_limit_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "elbow",
            "continuous",
            "base",
            "arm",
            r#"<axis xyz="0 1 0"/><limit effort="-10" velocity="5"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NegativeLimit { joint, field, value }
            if joint == "elbow" && *field == "effort" && *value == -10.0),
        "{err:?}"
    );
    assert_mentions(&err, &["elbow", "effort", "-10"]);
}

#[test]
fn negative_limit_in_urdf_1_2_is_refused_by_the_parser() {
    // URDF ≥ 1.2 limits are checked by urdf-rs itself; its message names the joint.
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "elbow",
            "revolute",
            "base",
            "arm",
            r#"<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="-5"/>"#,
        ),
    ])
    .replace(
        r#"<robot name="test">"#,
        r#"<robot name="test" version="1.2">"#,
    );
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::Malformed { message }
            if message.contains("elbow") && message.contains("velocity")),
        "{err:?}"
    );
    assert_mentions(&err, &["elbow"]);
}

#[test]
fn revolute_joint_without_limit_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint("elbow", "revolute", "base", "arm", r#"<axis xyz="0 1 0"/>"#),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MissingLimits { joint, kind }
            if joint == "elbow" && *kind == "revolute"),
        "{err:?}"
    );
    assert_mentions(&err, &["elbow", "revolute", "<limit>"]);
}

#[test]
fn prismatic_joint_without_limit_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        joint(
            "slider",
            "prismatic",
            "base",
            "arm",
            r#"<axis xyz="1 0 0"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MissingLimits { joint, kind }
            if joint == "slider" && *kind == "prismatic"),
        "{err:?}"
    );
    assert_mentions(&err, &["slider", "prismatic"]);
}

#[test]
fn planar_joint_is_unsupported() {
    let xml = robot(&[
        massless("base"),
        link("puck"),
        joint("table", "planar", "base", "puck", r#"<axis xyz="0 0 1"/>"#),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::UnsupportedJointType { joint, kind }
            if joint == "table" && kind == "planar"),
        "{err:?}"
    );
    assert_mentions(&err, &["table", "planar"]);
}

#[test]
fn spherical_joint_is_unsupported() {
    let xml = robot(&[
        massless("base"),
        link("ball"),
        joint("socket", "spherical", "base", "ball", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::UnsupportedJointType { joint, kind }
            if joint == "socket" && kind == "spherical"),
        "{err:?}"
    );
    assert_mentions(&err, &["socket", "spherical"]);
}

#[test]
fn floating_joint_not_at_root_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        link("drone"),
        revolute("shoulder", "base", "arm", ""),
        joint("free", "floating", "arm", "drone", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Floating);
    assert!(
        matches!(&err, ModelError::FloatingJointNotAtRoot { joint } if joint == "free"),
        "{err:?}"
    );
    assert_mentions(&err, &["free", "floating"]);
}

#[test]
fn floating_joint_beside_other_root_joints_is_refused() {
    // The root link carries the floating joint and another one: the root is not just "the world".
    let xml = robot(&[
        massless("world"),
        link("pelvis"),
        link("pole"),
        joint("free", "floating", "world", "pelvis", ""),
        revolute("pole_hinge", "world", "pole", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Floating);
    assert!(
        matches!(&err, ModelError::FloatingJointNotAtRoot { joint } if joint == "free"),
        "{err:?}"
    );
    assert_mentions(&err, &["free"]);
}

#[test]
fn floating_root_joint_with_fixed_base_is_refused() {
    let xml = robot(&[
        massless("world"),
        link("pelvis"),
        joint("free", "floating", "world", "pelvis", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::FloatingJointWithFixedBase { joint } if joint == "free"),
        "{err:?}"
    );
    assert_mentions(&err, &["free", "fixed base"]);
    // The same file with a floating base is the usual "world" + free-flyer idiom.
    let model = load_ok(&xml, BaseJoint::Floating);
    assert_eq!(model.links()[0].name, "pelvis");
    assert_eq!(model.nq(), 7);
}

#[test]
fn mimic_of_unknown_joint_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("finger"),
        revolute("knuckle", "base", "finger", r#"<mimic joint="ghost"/>"#),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MimicUnknownJoint { joint, target }
            if joint == "knuckle" && target == "ghost"),
        "{err:?}"
    );
    assert_mentions(&err, &["knuckle", "ghost"]);
}

#[test]
fn mimic_cycle_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("left"),
        link("right"),
        revolute(
            "left_finger",
            "base",
            "left",
            r#"<mimic joint="right_finger"/>"#,
        ),
        revolute(
            "right_finger",
            "base",
            "right",
            r#"<mimic joint="left_finger"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MimicCycle { joint } if joint == "left_finger"),
        "{err:?}"
    );
    assert_mentions(&err, &["left_finger", "loop"]);
}

#[test]
fn mimic_of_itself_is_a_cycle() {
    let xml = robot(&[
        massless("base"),
        link("finger"),
        revolute("knuckle", "base", "finger", r#"<mimic joint="knuckle"/>"#),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MimicCycle { joint } if joint == "knuckle"),
        "{err:?}"
    );
    assert_mentions(&err, &["knuckle"]);
}

#[test]
fn mimic_loop_behind_a_chain_is_a_cycle() {
    // a → b → c → b: the loop does not pass through `a`, whose resolution must still stop.
    let xml = robot(&[
        massless("base"),
        link("la"),
        link("lb"),
        link("lc"),
        revolute("a", "base", "la", r#"<mimic joint="b"/>"#),
        revolute("b", "base", "lb", r#"<mimic joint="c"/>"#),
        revolute("c", "base", "lc", r#"<mimic joint="b"/>"#),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MimicCycle { joint } if joint == "a"),
        "{err:?}"
    );
    assert_mentions(&err, &["'a'"]);
}

#[test]
fn mimic_by_a_fixed_joint_is_refused() {
    let xml = robot(&[
        massless("base"),
        link("arm"),
        link("plate"),
        revolute("shoulder", "base", "arm", ""),
        joint(
            "plate_mount",
            "fixed",
            "base",
            "plate",
            r#"<mimic joint="shoulder"/>"#,
        ),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::MimicNotMoving { joint, target }
            if joint == "plate_mount" && target == "shoulder"),
        "{err:?}"
    );
    assert_mentions(&err, &["plate_mount", "shoulder"]);
}

// ---------------------------------------------------------------------------------------------
// Geometry.

/// A massive link with one visual or collision geometry.
fn link_with_geometry(name: &str, what: &str, geometry: &str) -> String {
    format!(
        r#"<link name="{name}">{INERTIAL}<{what}><geometry>{geometry}</geometry></{what}></link>"#
    )
}

#[test]
fn negative_box_size_is_invalid_geometry() {
    let xml = robot(&[
        massless("base"),
        link_with_geometry("arm", "visual", r#"<box size="0.1 -0.2 0.3"/>"#),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InvalidGeometry { link, what, detail }
            if link == "arm" && *what == "visual" && detail.contains("box size y")),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "visual", "-0.2"]);
}

#[test]
fn zero_sphere_radius_is_invalid_geometry() {
    let xml = robot(&[
        massless("base"),
        link_with_geometry("arm", "collision", r#"<sphere radius="0"/>"#),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InvalidGeometry { link, what, detail }
            if link == "arm" && *what == "collision" && detail.contains("sphere radius")),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "collision"]);
}

#[test]
fn nan_cylinder_length_is_invalid_geometry() {
    let xml = robot(&[
        massless("base"),
        link_with_geometry(
            "arm",
            "collision",
            r#"<cylinder radius="0.05" length="NaN"/>"#,
        ),
        revolute("shoulder", "base", "arm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InvalidGeometry { link, detail, .. }
            if link == "arm" && detail.contains("cylinder length")),
        "{err:?}"
    );
    assert_mentions(&err, &["arm", "NaN"]);
}

#[test]
fn negative_capsule_length_is_invalid_geometry() {
    let xml = robot(&[
        massless("base"),
        link_with_geometry(
            "forearm",
            "collision",
            r#"<capsule radius="0.04" length="-0.3"/>"#,
        ),
        revolute("elbow", "base", "forearm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InvalidGeometry { link, what, detail }
            if link == "forearm" && *what == "collision" && detail.contains("capsule length")),
        "{err:?}"
    );
    assert_mentions(&err, &["forearm", "-0.3"]);
}

#[test]
fn zero_capsule_radius_is_invalid_geometry() {
    let xml = robot(&[
        massless("base"),
        link_with_geometry("forearm", "visual", r#"<capsule radius="0" length="0.3"/>"#),
        revolute("elbow", "base", "forearm", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::InvalidGeometry { link, what, detail }
            if link == "forearm" && *what == "visual" && detail.contains("capsule radius")),
        "{err:?}"
    );
    assert_mentions(&err, &["forearm"]);
}

#[test]
fn capsule_with_zero_length_is_a_sphere_and_accepted() {
    let xml = robot(&[
        massless("base"),
        link_with_geometry(
            "forearm",
            "collision",
            r#"<capsule radius="0.04" length="0"/>"#,
        ),
        revolute("elbow", "base", "forearm", ""),
    ]);
    load_ok(&xml, BaseJoint::Fixed);
}

#[test]
fn nan_mesh_scale_is_refused() {
    let xml = robot(&[
        massless("base"),
        link_with_geometry(
            "hand",
            "visual",
            r#"<mesh filename="package://hand.stl" scale="1 NaN 1"/>"#,
        ),
        revolute("wrist", "base", "hand", ""),
    ]);
    let err = load_err(&xml, BaseJoint::Fixed);
    assert!(
        matches!(&err, ModelError::NonFinite { element, field, value }
            if element == "link 'hand' visual" && *field == "mesh scale" && value.is_nan()),
        "{err:?}"
    );
    assert_mentions(&err, &["hand", "mesh scale"]);
}

// ---------------------------------------------------------------------------------------------
// State errors.

/// A floating-base robot with one revolute joint: nq = 8, nv = 7, two links.
fn floating_arm() -> RobotModel {
    let xml = robot(&[
        link("base"),
        link("arm"),
        revolute("shoulder", "base", "arm", r#"<origin xyz="0 0 0.2"/>"#),
    ]);
    load_ok(&xml, BaseJoint::Floating)
}

#[test]
fn q_of_wrong_length_is_a_dimension_mismatch() {
    let model = floating_arm();
    let mut data = model.data();
    let err = kinematics::forward_kinematics(&model, &mut data, &[0.0; 7]).unwrap_err();
    assert_eq!(
        err,
        StateError::DimensionMismatch {
            what: "q",
            expected: 8,
            got: 7
        }
    );
    assert_mentions(&err, &["q has length 7", "8"]);
}

#[test]
fn v_of_wrong_length_is_a_dimension_mismatch() {
    let model = floating_arm();
    let mut data = model.data();
    let q = model.neutral_configuration();
    let err = dynamics::rnea(&model, &mut data, q.as_slice(), &[0.0; 8], &[0.0; 7]).unwrap_err();
    assert_eq!(
        err,
        StateError::DimensionMismatch {
            what: "v",
            expected: 7,
            got: 8
        }
    );
    assert_mentions(&err, &["v has length 8"]);
}

#[test]
fn nan_in_q_is_non_finite_with_its_index() {
    let model = floating_arm();
    let mut data = model.data();
    let mut q = model.neutral_configuration();
    q[7] = f64::NAN;
    let err = kinematics::forward_kinematics(&model, &mut data, q.as_slice()).unwrap_err();
    assert!(
        matches!(err, StateError::NonFinite { what: "q", index: 7, value } if value.is_nan()),
        "{err:?}"
    );
    assert_mentions(&err, &["q[7]", "NaN"]);
}

#[test]
fn inf_in_tau_is_non_finite_with_its_index() {
    let model = floating_arm();
    let mut data = model.data();
    let q = model.neutral_configuration();
    let mut tau = [0.0; 7];
    tau[2] = f64::NEG_INFINITY;
    let err = dynamics::aba(&model, &mut data, q.as_slice(), &[0.0; 7], &tau).unwrap_err();
    assert!(
        matches!(err, StateError::NonFinite { what: "tau", index: 2, value }
            if value == f64::NEG_INFINITY),
        "{err:?}"
    );
    assert_mentions(&err, &["tau[2]"]);
}

#[test]
fn non_unit_base_quaternion_is_refused() {
    let model = floating_arm();
    let mut data = model.data();
    // xyzw = (0, 0, 0, 2): norm 2.
    let q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0];
    let err = kinematics::forward_kinematics(&model, &mut data, &q).unwrap_err();
    assert_eq!(err, StateError::NotUnitQuaternion { norm: 2.0 });
    assert_mentions(&err, &["quaternion", "norm 2"]);
}

#[test]
fn zero_base_quaternion_is_refused() {
    let model = floating_arm();
    let mut data = model.data();
    let err = dynamics::rnea(&model, &mut data, &[0.0; 8], &[0.0; 7], &[0.0; 7]).unwrap_err();
    assert_eq!(err, StateError::NotUnitQuaternion { norm: 0.0 });
}

#[test]
fn unknown_link_is_none_by_name_and_an_error_by_index() {
    let model = floating_arm();
    assert_eq!(model.link_id("ghost"), None);
    let mut data = model.data();
    let q = model.neutral_configuration();
    let err = kinematics::link_jacobian(&model, &mut data, q.as_slice(), 2, ReferenceFrame::World)
        .unwrap_err();
    assert_eq!(err, StateError::UnknownLink { index: 2, count: 2 });
    assert_mentions(&err, &["link index 2", "2 links"]);
}

// ---------------------------------------------------------------------------------------------
// No panics on mutated input.

/// xorshift64*: small, deterministic, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Byte ranges of the numbers in `text` (a digit, optionally signed, then number characters).
fn number_spans(text: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let signed = text[i] == b'-' && text.get(i + 1).is_some_and(u8::is_ascii_digit);
        if text[i].is_ascii_digit() || signed {
            let start = i;
            i += 1;
            while i < text.len()
                && matches!(text[i], b'0'..=b'9' | b'.' | b'e' | b'E' | b'-' | b'+')
            {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// Byte ranges of the attribute values (between double quotes) in `text`.
fn quoted_spans(text: &[u8]) -> Vec<(usize, usize)> {
    let quotes: Vec<usize> = (0..text.len()).filter(|&i| text[i] == b'"').collect();
    quotes.chunks_exact(2).map(|q| (q[0] + 1, q[1])).collect()
}

/// Applies one random mutation.
fn mutate(rng: &mut Rng, text: &mut Vec<u8>) {
    const NUMBERS: [&str; 8] = ["NaN", "inf", "-inf", "-1", "0", "1e308", "-1e308", "1e-300"];
    if text.is_empty() {
        return;
    }
    match rng.below(6) {
        // Delete a byte range.
        0 => {
            let start = rng.below(text.len());
            let end = (start + 1 + rng.below(64)).min(text.len());
            text.drain(start..end);
        }
        // Duplicate a byte range in place.
        1 => {
            let start = rng.below(text.len());
            let end = (start + 1 + rng.below(256)).min(text.len());
            let copy = text[start..end].to_vec();
            text.splice(end..end, copy);
        }
        // Truncate.
        2 => {
            let at = rng.below(text.len());
            text.truncate(at);
        }
        // Replace a number by a hostile one (twice as likely: it reaches the validator).
        3 | 4 => {
            let spans = number_spans(text);
            if !spans.is_empty() {
                let (start, end) = spans[rng.below(spans.len())];
                let value = NUMBERS[rng.below(NUMBERS.len())];
                text.splice(start..end, value.bytes());
            }
        }
        // Replace an attribute value by another one from the document: rewires parents and
        // children, duplicates names, changes joint types, retargets mimics.
        _ => {
            let spans = quoted_spans(text);
            if spans.len() >= 2 {
                let (start, end) = spans[rng.below(spans.len())];
                let (from, to) = spans[rng.below(spans.len())];
                let value = text[from..to].to_vec();
                text.splice(start..end, value);
            }
        }
    }
}

/// Loads `xml` and, if it loads, evaluates it at the neutral configuration. Errors are fine.
/// Returns whether the model loaded.
fn load_and_evaluate(xml: &str, base: BaseJoint) -> bool {
    let Ok(model) = RobotModel::from_urdf_str(xml, base) else {
        return false;
    };
    let mut data = model.data();
    let q = model.neutral_configuration();
    let zeros = vec![0.0; model.nv()];
    let _ = kinematics::forward_kinematics(&model, &mut data, q.as_slice());
    let _ = dynamics::rnea(&model, &mut data, q.as_slice(), &zeros, &zeros);
    let _ = dynamics::aba(&model, &mut data, q.as_slice(), &zeros, &zeros);
    let _ = dynamics::crba(&model, &mut data, q.as_slice());
    let _ = kinematics::center_of_mass(&model, &mut data, q.as_slice());
    let last = model.links().len() - 1;
    let _ = kinematics::link_jacobian(&model, &mut data, q.as_slice(), last, ReferenceFrame::Local);
    true
}

#[test]
fn mutated_urdf_never_panics() {
    const SOURCE: &str = include_str!("fixtures/urdf/random_08_floating.urdf");
    const CASES: u64 = 2000;
    assert!(
        load_and_evaluate(SOURCE, BaseJoint::Floating),
        "the fixture itself must load"
    );
    // Every case has its own seed, so a failure is reproducible from its number alone and the
    // cases can be shared among threads (URDF parsing dominates and is slow in debug builds).
    let run_case = |case: u64| -> Result<bool, String> {
        let mut rng = Rng((0x5167_4e62_6f74_2024 ^ case.wrapping_mul(0x9e37_79b9_7f4a_7c15)) | 1);
        let mut text = SOURCE.as_bytes().to_vec();
        // Mostly one mutation, so that enough mutants still load and reach the algorithms.
        let mutations = if rng.below(2) == 0 {
            1
        } else {
            1 + rng.below(3)
        };
        for _ in 0..mutations {
            mutate(&mut rng, &mut text);
        }
        let xml = String::from_utf8_lossy(&text).into_owned();
        let base = if case.is_multiple_of(2) {
            BaseJoint::Floating
        } else {
            BaseJoint::Fixed
        };
        catch_unwind(AssertUnwindSafe(|| load_and_evaluate(&xml, base)))
            .map_err(|_| format!("case {case} ({base:?}) panicked on this URDF:\n{xml}"))
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(4)) as u64;
    let outcomes: Vec<Result<bool, String>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    (t..CASES)
                        .step_by(threads as usize)
                        .map(run_case)
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("worker thread"))
            .collect()
    });
    let mut loaded = 0;
    for outcome in &outcomes {
        match outcome {
            Ok(true) => loaded += 1,
            Ok(false) => {}
            Err(failure) => panic!("{failure}"),
        }
    }
    let refused = outcomes.len() - loaded;
    // The mutations must exercise both outcomes, or the test proves little (about 14 % load).
    let twentieth = outcomes.len() / 20;
    assert!(
        loaded > twentieth && refused > twentieth,
        "{loaded} loaded, {refused} refused"
    );
}
