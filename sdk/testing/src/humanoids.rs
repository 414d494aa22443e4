//! Humanoid URDFs unlike the repository's robots, for the tests of `signbot embodiment new`
//! (issue 20): other joint names, other chain structures, other hands.

use std::fmt::Write as _;

/// URDF text under construction: links and joints appended in tree order.
struct Urdf {
    body: String,
}

impl Urdf {
    fn new() -> Self {
        Self {
            body: String::new(),
        }
    }

    /// A link of mass `m` \[kg\] with its centre `com` from the origin, a small uniform inertia
    /// (`m r²` with r = 5 cm, at least 1e-6), and an optional collision box `(size, centre)`.
    fn link(&mut self, name: &str, m: f64, com: [f64; 3], collision: Option<([f64; 3], [f64; 3])>) {
        let _ = write!(self.body, r#"<link name="{name}">"#);
        if m > 0.0 {
            let i = (m * 0.0025).max(1e-6);
            let [x, y, z] = com;
            let _ = write!(
                self.body,
                r#"<inertial><origin xyz="{x} {y} {z}"/><mass value="{m}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>"#
            );
        }
        if let Some(([sx, sy, sz], [cx, cy, cz])) = collision {
            let _ = write!(
                self.body,
                r#"<collision><origin xyz="{cx} {cy} {cz}"/><geometry><box size="{sx} {sy} {sz}"/></geometry></collision>"#
            );
        }
        self.body.push_str("</link>");
    }

    /// A revolute joint (`axis`, limits ±`range` rad, `effort` N·m) from `parent` to `child` at
    /// `xyz` in the parent frame; `fixed` joints take no axis or limits.
    // The arguments are the URDF joint's own fields, in the order it writes them.
    #[allow(clippy::too_many_arguments)]
    fn joint(
        &mut self,
        name: &str,
        kind: &str,
        parent: &str,
        child: &str,
        xyz: [f64; 3],
        axis: [f64; 3],
        range: (f64, f64),
        effort: f64,
    ) {
        let [x, y, z] = xyz;
        let _ = write!(
            self.body,
            r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="{x} {y} {z}"/>"#
        );
        if kind != "fixed" {
            let [ax, ay, az] = axis;
            let _ = write!(
                self.body,
                r#"<axis xyz="{ax} {ay} {az}"/><limit lower="{}" upper="{}" effort="{effort}" velocity="10"/>"#,
                range.0, range.1
            );
        }
        self.body.push_str("</joint>");
    }

    fn finish(self, name: &str) -> String {
        format!(r#"<robot name="{name}">{}</robot>"#, self.body)
    }
}

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];

/// A legged humanoid (about 1.25 m, 33 kg) named and built unlike the shipped ones: joints
/// `l_leg_hip_yaw`, `l_arm_j1`…`j4`, `l_wrist_a`/`b`; each shoulder three joints through two
/// links of `shoulder_link_mass` kg (0: massless, as exported URDFs often have them); a 2-DoF
/// wrist; a hand of three 2-joint fingers (thumb, index, middle) with
/// fixed tip frames; a waist yaw; box feet (the only collision shapes). Zero pose: standing
/// straight, arms hanging. Floating base: load it with `BaseJoint::Floating`.
// A URDF written out link by link, as it reads: splitting it would hide the tree.
#[allow(clippy::too_many_lines)]
pub fn three_finger_humanoid(shoulder_link_mass: f64) -> String {
    let mut u = Urdf::new();
    u.link("base", 8.0, [0.0, 0.0, 0.0], None);
    u.joint(
        "waist_yaw",
        "revolute",
        "base",
        "chest",
        [0.0, 0.0, 0.1],
        Z,
        (-1.0, 1.0),
        80.0,
    );
    u.link("chest", 10.0, [0.0, 0.0, 0.2], None);
    for (s, y) in [("l", 1.0), ("r", -1.0)] {
        let n = |x: &str| format!("{s}_{x}");
        // Arm: a 3-joint shoulder through two (massless) links.
        u.joint(
            &n("arm_j1"),
            "revolute",
            "chest",
            &n("sh1"),
            [0.0, 0.18 * y, 0.35],
            Y,
            (-2.5, 2.5),
            30.0,
        );
        u.link(&n("sh1"), shoulder_link_mass, [0.0; 3], None);
        u.joint(
            &n("arm_j2"),
            "revolute",
            &n("sh1"),
            &n("sh2"),
            [0.0; 3],
            X,
            if y > 0.0 { (-0.3, 2.8) } else { (-2.8, 0.3) },
            30.0,
        );
        u.link(&n("sh2"), shoulder_link_mass, [0.0; 3], None);
        u.joint(
            &n("arm_j3"),
            "revolute",
            &n("sh2"),
            &n("upper"),
            [0.0; 3],
            Z,
            (-2.0, 2.0),
            20.0,
        );
        u.link(&n("upper"), 1.0, [0.0, 0.0, -0.12], None);
        u.joint(
            &n("arm_j4"),
            "revolute",
            &n("upper"),
            &n("fore"),
            [0.0, 0.0, -0.25],
            Y,
            (-2.5, 0.1),
            20.0,
        );
        u.link(&n("fore"), 0.7, [0.0, 0.0, -0.11], None);
        // A 2-DoF wrist: pitch then roll.
        u.joint(
            &n("wrist_a"),
            "revolute",
            &n("fore"),
            &n("w1"),
            [0.0, 0.0, -0.22],
            Y,
            (-1.2, 1.2),
            5.0,
        );
        u.link(&n("w1"), 0.05, [0.0; 3], None);
        u.joint(
            &n("wrist_b"),
            "revolute",
            &n("w1"),
            &n("palm"),
            [0.0; 3],
            X,
            (-1.2, 1.2),
            5.0,
        );
        u.link(&n("palm"), 0.3, [0.0, 0.0, -0.04], None);
        // Three fingers; the palm faces the body (−y for the left hand), the thumb forward.
        for (f, at) in [
            ("thumb", [0.035, -0.01 * y, -0.03]),
            ("index", [0.015, 0.0, -0.085]),
            ("middle", [-0.015, 0.0, -0.09]),
        ] {
            let a = n(&format!("{f}1"));
            let b = n(&format!("{f}2"));
            let tip = n(&format!("{f}_tip"));
            u.joint(
                &n(&format!("{f}_1")),
                "revolute",
                &n("palm"),
                &a,
                at,
                X,
                (-0.1, 1.5),
                2.0,
            );
            u.link(&a, 0.02, [0.0, 0.0, -0.02], None);
            u.joint(
                &n(&format!("{f}_2")),
                "revolute",
                &a,
                &b,
                [0.0, 0.0, -0.04],
                X,
                (-0.1, 1.5),
                2.0,
            );
            u.link(&b, 0.01, [0.0, 0.0, -0.015], None);
            u.joint(
                &n(&format!("{f}_tip_frame")),
                "fixed",
                &b,
                &tip,
                [0.0, 0.0, -0.03],
                X,
                (0.0, 0.0),
                0.0,
            );
            u.link(&tip, 0.0, [0.0; 3], None);
        }
        // Leg: hip yaw, roll, pitch, knee, ankle pitch, a box foot.
        u.joint(
            &n("leg_hip_yaw"),
            "revolute",
            "base",
            &n("hip_y"),
            [0.0, 0.1 * y, -0.05],
            Z,
            (-0.8, 0.8),
            150.0,
        );
        u.link(&n("hip_y"), 0.5, [0.0; 3], None);
        u.joint(
            &n("leg_hip_roll"),
            "revolute",
            &n("hip_y"),
            &n("hip_r"),
            [0.0; 3],
            X,
            (-0.5, 0.5),
            150.0,
        );
        u.link(&n("hip_r"), 0.5, [0.0; 3], None);
        u.joint(
            &n("leg_hip_pitch"),
            "revolute",
            &n("hip_r"),
            &n("thigh"),
            [0.0; 3],
            Y,
            (-1.5, 1.5),
            150.0,
        );
        u.link(&n("thigh"), 3.0, [0.0, 0.0, -0.17], None);
        u.joint(
            &n("leg_knee"),
            "revolute",
            &n("thigh"),
            &n("shin"),
            [0.0, 0.0, -0.35],
            Y,
            (-0.1, 2.0),
            150.0,
        );
        u.link(&n("shin"), 2.0, [0.0, 0.0, -0.17], None);
        u.joint(
            &n("leg_ankle"),
            "revolute",
            &n("shin"),
            &n("foot"),
            [0.0, 0.0, -0.35],
            Y,
            (-0.8, 0.8),
            60.0,
        );
        u.link(
            &n("foot"),
            0.6,
            [0.03, 0.0, -0.04],
            Some(([0.22, 0.09, 0.04], [0.03, 0.0, -0.04])),
        );
    }
    u.finish("three_finger_humanoid")
}

/// A fixed-base upper body with CamelCase names that say no side (`LShoulderPitch`, …: the side
/// comes from where the joint is) and a 4-finger hand whose joints say nothing at all
/// (`LF1a`, …: fingers by the tree, below the wrist, and by order): waist yaw, a 3-joint shoulder whose
/// yaw turns about the sideways upper arm, an elbow about z, a forearm roll, a 1-DoF wrist. Zero pose: arms straight out sideways (a T-pose), which
/// the inferred default pose lowers. Load it with `BaseJoint::Fixed`.
#[allow(clippy::too_many_lines)]
pub fn camel_case_upper_body() -> String {
    let mut u = Urdf::new();
    u.link("Stand", 0.0, [0.0; 3], None);
    u.joint(
        "WaistYaw",
        "revolute",
        "Stand",
        "Chest",
        [0.0, 0.0, 0.1],
        Z,
        (-1.0, 1.0),
        80.0,
    );
    u.link("Chest", 8.0, [0.0, 0.0, 0.2], None);
    for (s, y) in [("L", 1.0), ("R", -1.0)] {
        let n = |x: &str| format!("{s}{x}");
        u.joint(
            &n("ShoulderPitch"),
            "revolute",
            "Chest",
            &n("ShoulderLink"),
            [0.0, 0.2 * y, 0.4],
            Y,
            (-2.5, 2.5),
            30.0,
        );
        u.link(&n("ShoulderLink"), 0.3, [0.0; 3], None);
        u.joint(
            &n("ShoulderRoll"),
            "revolute",
            &n("ShoulderLink"),
            &n("ShoulderRollLink"),
            [0.0, 0.0, 0.0],
            X,
            (-3.0, 3.0),
            30.0,
        );
        u.link(&n("ShoulderRollLink"), 0.2, [0.0; 3], None);
        // The yaw turns about the upper arm's own axis (y, the arm pointing sideways).
        u.joint(
            &n("ShoulderYaw"),
            "revolute",
            &n("ShoulderRollLink"),
            &n("UpperArm"),
            [0.0, 0.0, 0.0],
            Y,
            (-2.5, 2.5),
            20.0,
        );
        // The upper arm points sideways (+y left, −y right).
        u.link(&n("UpperArm"), 1.2, [0.0, 0.14 * y, 0.0], None);
        u.joint(
            &n("Elbow"),
            "revolute",
            &n("UpperArm"),
            &n("Forearm"),
            [0.0, 0.28 * y, 0.0],
            Z,
            (-2.4, 2.4),
            20.0,
        );
        u.link(&n("Forearm"), 0.8, [0.0, 0.1 * y, 0.0], None);
        u.joint(
            &n("ForearmTwist"),
            "revolute",
            &n("Forearm"),
            &n("ForearmOut"),
            [0.0, 0.1 * y, 0.0],
            Y,
            (-1.5, 1.5),
            5.0,
        );
        u.link(&n("ForearmOut"), 0.3, [0.0, 0.06 * y, 0.0], None);
        u.joint(
            &n("WristPitch"),
            "revolute",
            &n("ForearmOut"),
            &n("Palm"),
            [0.0, 0.13 * y, 0.0],
            X,
            (-1.2, 1.2),
            5.0,
        );
        u.link(&n("Palm"), 0.3, [0.0, 0.04 * y, 0.0], None);
        for (k, x) in [(1, 0.03), (2, 0.01), (3, -0.01), (4, -0.03)] {
            let a = n(&format!("F{k}a"));
            let b = n(&format!("F{k}b"));
            u.joint(
                &a,
                "revolute",
                &n("Palm"),
                &format!("{a}Seg"),
                [x, 0.09 * y, 0.0],
                X,
                (-0.1, 1.6),
                2.0,
            );
            u.link(&format!("{a}Seg"), 0.02, [0.0, 0.02 * y, 0.0], None);
            u.joint(
                &b,
                "revolute",
                &format!("{a}Seg"),
                &format!("{b}Seg"),
                [0.0, 0.04 * y, 0.0],
                X,
                (-0.1, 1.6),
                2.0,
            );
            u.link(&format!("{b}Seg"), 0.01, [0.0, 0.015 * y, 0.0], None);
        }
    }
    u.finish("camel_case_upper_body")
}
