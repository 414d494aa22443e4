//! The W1 model against the public arm kinematics (EmbodiChain's standard-DH table, limits and
//! test vectors, copied here), plus the sanity checks of our own estimates: mirror symmetry, DoF
//! order, mass, ground contact at the spawn height, and the manifest.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use nalgebra::{Matrix3, Matrix4, SymmetricEigen, Vector3};
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::kinematics;
use signbot_core::model::{BaseJoint, Geometry, RobotModel};
use signbot_core::spatial::Se3;

const URDF: &str = include_str!("../w1.urdf");
const MANIFEST: &str = include_str!("../w1.toml");

// ---- Public figures (EmbodiChain DexForce W1, V021) -------------------------------------------

/// Standard-DH rows (d, α, a, θ0), arm_base → last DH frame.
const DH: [(f64, f64, f64, f64); 7] = [
    (0.0, -FRAC_PI_2, 0.0, 0.0),
    (0.0, FRAC_PI_2, 0.0, 0.0),
    (0.260, FRAC_PI_2, 0.0, FRAC_PI_2),
    (0.0, -FRAC_PI_2, 0.0, 0.0),
    (0.264, -FRAC_PI_2, 0.0, 0.0),
    (0.0, FRAC_PI_2, 0.0, FRAC_PI_2),
    (0.0, 0.0, 0.0, 0.0),
];
/// Joint signs s_i: θ_i = θ0_i + s_i q_i.
const SIGNS_LEFT: [f64; 7] = [1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 1.0];
const SIGNS_RIGHT: [f64; 7] = [1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0];
/// Joint limits [deg].
const LIMITS_LEFT: [(f64, f64); 7] = [
    (-170.0, 170.0),
    (-120.0, 90.0),
    (-170.0, 170.0),
    (-135.0, 90.0),
    (-170.0, 170.0),
    (-45.0, 45.0),
    (-90.0, 60.0),
];
const LIMITS_RIGHT: [(f64, f64); 7] = [
    (-170.0, 170.0),
    (-90.0, 120.0),
    (-170.0, 170.0),
    (-90.0, 135.0),
    (-170.0, 170.0),
    (-45.0, 45.0),
    (-60.0, 90.0),
];
/// T_b_ob: arm_base → first DH frame.
const ARM_BASE_TO_DH: f64 = 0.1025;

const TOL: f64 = 1e-9;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Side {
    Left,
    Right,
}

impl Side {
    fn prefix(self) -> &'static str {
        match self {
            Side::Left => "LEFT",
            Side::Right => "RIGHT",
        }
    }
    fn lower(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
    fn signs(self) -> [f64; 7] {
        match self {
            Side::Left => SIGNS_LEFT,
            Side::Right => SIGNS_RIGHT,
        }
    }
    fn limits_rad(self) -> [(f64, f64); 7] {
        let deg = match self {
            Side::Left => LIMITS_LEFT,
            Side::Right => LIMITS_RIGHT,
        };
        deg.map(|(lo, hi)| (lo.to_radians(), hi.to_radians()))
    }
}

/// A(d, α, a, θ) = Rz(θ) Tz(d) Tx(a) Rx(α).
fn dh(d: f64, alpha: f64, a: f64, theta: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct,
        st,
        ct * ca,
        -ct * sa,
        a * st,
        0.0,
        sa,
        ca,
        d,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// arm_base → ee from the DH table: T_b_ob · Π A_i · T_e_oe.
fn dh_forward(side: Side, q: &[f64; 7]) -> Matrix4<f64> {
    let mut t = Matrix4::identity();
    t[(2, 3)] = ARM_BASE_TO_DH;
    let s = side.signs();
    for (i, &(d, alpha, a, theta0)) in DH.iter().enumerate() {
        t *= dh(d, alpha, a, theta0 + s[i] * q[i]);
    }
    // T_e_oe: rotation rows [[0, 0, −1], [0, 1, 0], [1, 0, 0]], translation (−0.066, 0, 0).
    let t_e_oe = Matrix4::new(
        0.0, 0.0, -1.0, -0.066, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    );
    t * t_e_oe
}

fn to_matrix(p: &Se3) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&p.rotation);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&p.translation);
    m
}

fn max_abs(m: Matrix4<f64>) -> f64 {
    m.iter().fold(0.0, |acc, x| acc.max(x.abs()))
}

fn rows(r: [[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_row_slice(&r.concat())
}

// ---- Helpers -----------------------------------------------------------------------------------

fn model() -> RobotModel {
    RobotModel::from_urdf_str(URDF, BaseJoint::Floating).expect("our model accepts w1.urdf")
}

/// SplitMix64, for reproducible configurations without a dependency.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// A random configuration: base pose anywhere, every joint within its limits (wheels ±π).
fn random_configuration(m: &RobotModel, rng: &mut Rng) -> Vec<f64> {
    let mut q = m.neutral_configuration().as_slice().to_vec();
    for x in q.iter_mut().take(3) {
        *x = rng.uniform(-2.0, 2.0);
    }
    let quat: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
    for k in 0..4 {
        q[3 + k] = quat[k] / n;
    }
    for (k, &j) in m.dof_joints().iter().enumerate() {
        let l = m.joints()[j].limits;
        let (lo, hi) = if l.lower.is_finite() {
            (l.lower, l.upper)
        } else {
            (-PI, PI)
        };
        q[7 + k] = rng.uniform(lo, hi);
    }
    q
}

fn arm_dofs(m: &RobotModel, side: Side) -> [usize; 7] {
    std::array::from_fn(|i| {
        m.dof_id(&format!("{}_J{}", side.prefix(), i + 1))
            .expect("arm joint exists")
    })
}

fn link(m: &RobotModel, name: &str) -> usize {
    m.link_id(name)
        .unwrap_or_else(|| panic!("link {name} exists"))
}

/// arm_base → ee (or any arm frame) from the model at configuration `q`.
fn model_arm_pose(m: &RobotModel, q: &[f64], side: Side, frame: &str) -> Matrix4<f64> {
    let mut data = m.data();
    kinematics::forward_kinematics(m, &mut data, q).unwrap();
    let base = kinematics::link_pose(m, &data, link(m, &format!("{}_arm_base", side.lower())));
    let ee = kinematics::link_pose(m, &data, link(m, &format!("{}_{frame}", side.lower())));
    to_matrix(&base.inverse().compose(&ee))
}

fn with_arm(m: &RobotModel, mut q: Vec<f64>, side: Side, arm: &[f64; 7]) -> Vec<f64> {
    for (dof, &v) in arm_dofs(m, side).iter().zip(arm) {
        q[7 + dof] = v;
    }
    q
}

// ---- Tests -------------------------------------------------------------------------------------

#[test]
fn all_dofs_are_listed_in_canonical_order() {
    let m = model();
    let fingers = [
        "index_joint1",
        "index_joint2",
        "index_joint3",
        "little_joint1",
        "little_joint2",
        "little_joint3",
        "middle_joint1",
        "middle_joint2",
        "middle_joint3",
        "ring_joint1",
        "ring_joint2",
        "ring_joint3",
        "thumb_joint1",
        "thumb_joint3",
        "thumb_joint4",
    ];
    let mut expected: Vec<String> = [
        "LEFT_WHEEL",
        "RIGHT_WHEEL",
        "ANKLE",
        "KNEE",
        "BUTTOCK",
        "WAIST",
        "NECK1",
        "NECK2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for side in [Side::Left, Side::Right] {
        expected.extend((1..=7).map(|i| format!("{}_J{i}", side.prefix())));
        expected.extend(
            fingers
                .iter()
                .map(|f| format!("{}_HAND_{f}", side.prefix())),
        );
    }
    let names: Vec<&str> = m.dof_names().collect();
    assert_eq!(names, expected);
    assert_eq!(m.dof(), 52);
    assert_eq!(m.nq(), 7 + 52);
    assert!(m.is_floating());
    assert_eq!(
        m.links()[0].name,
        "base_link",
        "the chassis is the root link"
    );
    for wheel in ["LEFT_WHEEL", "RIGHT_WHEEL"] {
        let j = &m.joints()[m.joint_id(wheel).unwrap()];
        assert_eq!(j.kind, signbot_core::model::JointKind::Continuous);
        assert!((j.axis - Vector3::y()).norm() < 1e-15, "{wheel} axis y");
    }
}

#[test]
fn arm_forward_kinematics_equals_the_standard_dh_product() {
    let m = model();
    let mut rng = Rng(0x5EED_0001);
    for side in [Side::Left, Side::Right] {
        // q = 0 with everything else at zero, then random configurations of the whole robot.
        let mut cases = vec![m.neutral_configuration().as_slice().to_vec()];
        cases.extend((0..200).map(|_| random_configuration(&m, &mut rng)));
        for q in cases {
            let dofs = arm_dofs(&m, side);
            let arm: [f64; 7] = std::array::from_fn(|i| q[7 + dofs[i]]);
            let got = model_arm_pose(&m, &q, side, "ee");
            let want = dh_forward(side, &arm);
            let err = max_abs(got - want);
            assert!(err < TOL, "{side:?} arm at {arm:?}: error {err:e}");
        }
    }
}

#[test]
fn arm_limits_are_the_public_ones() {
    let m = model();
    for side in [Side::Left, Side::Right] {
        for (i, (lo, hi)) in side.limits_rad().iter().enumerate() {
            let name = format!("{}_J{}", side.prefix(), i + 1);
            let l = m.joints()[m.joint_id(&name).unwrap()].limits;
            assert!((l.lower - lo).abs() < 1e-12, "{name} lower {}", l.lower);
            assert!((l.upper - hi).abs() < 1e-12, "{name} upper {}", l.upper);
            assert!(l.effort.is_finite() && l.effort > 0.0, "{name} effort");
            assert!(
                l.velocity.is_finite() && l.velocity > 0.0,
                "{name} velocity"
            );
        }
    }
    // Every DoF has finite, positive effort and velocity limits.
    for &j in m.dof_joints() {
        let joint = &m.joints()[j];
        let l = joint.limits;
        assert!(
            l.effort.is_finite() && l.effort > 0.0,
            "{} effort",
            joint.name
        );
        assert!(
            l.velocity.is_finite() && l.velocity > 0.0,
            "{} velocity",
            joint.name
        );
    }
}

#[test]
fn arm_test_vectors() {
    let m = model();
    let zero = m.neutral_configuration().as_slice().to_vec();
    let check = |got: Matrix4<f64>, p: [f64; 3], r: [[f64; 3]; 3], what: &str| {
        let mut want = Matrix4::identity();
        want.fixed_view_mut::<3, 3>(0, 0).copy_from(&rows(r));
        want.fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&Vector3::from(p));
        let err = max_abs(got - want);
        assert!(err < TOL, "{what}: error {err:e}\n got {got}");
    };
    // q = 0: ee 0.6925 straight along arm_base +z.
    for side in [Side::Left, Side::Right] {
        check(
            model_arm_pose(&m, &zero, side, "ee"),
            [0.0, 0.0, 0.6925],
            [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            "ee at q = 0",
        );
    }
    // q = 0 with EC's default solver TCP.
    check(
        model_arm_pose(&m, &zero, Side::Left, "tcp"),
        [-0.0675, 0.012, 0.8195],
        [[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "left TCP at q = 0",
    );
    check(
        model_arm_pose(&m, &zero, Side::Right, "tcp"),
        [0.0675, 0.012, 0.8195],
        [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "right TCP at q = 0",
    );
    // EC's mirrored demonstration pose.
    let left = [0.0, -FRAC_PI_4, 0.0, -FRAC_PI_2, -FRAC_PI_4, 0.0, 0.0];
    let right = left.map(|x| -x);
    let q = with_arm(
        &m,
        with_arm(&m, zero.clone(), Side::Left, &left),
        Side::Right,
        &right,
    );
    // The table gives 5 digits (0.26 sin 45° = 0.183848…, 0.1025 + 0.26 cos 45° = 0.286348…).
    let (p_l, p_r) = (
        model_arm_pose(&m, &q, Side::Left, "ee"),
        model_arm_pose(&m, &q, Side::Right, "ee"),
    );
    let near = |got: Matrix4<f64>, p: [f64; 3], r: [[f64; 3]; 3], what: &str| {
        for k in 0..3 {
            assert!((got[(k, 3)] - p[k]).abs() < 5e-6, "{what} position {got}");
        }
        let rot = got.fixed_view::<3, 3>(0, 0).into_owned();
        assert!((rot - rows(r)).abs().max() < TOL, "{what} rotation {got}");
    };
    near(
        p_l,
        [-0.18385, 0.33, 0.28635],
        [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
        "left demo pose",
    );
    near(
        p_r,
        [0.18385, 0.33, 0.28635],
        [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
        "right demo pose",
    );
    // …and exactly, from the DH product.
    assert!(max_abs(p_l - dh_forward(Side::Left, &left)) < TOL);
    assert!(max_abs(p_r - dh_forward(Side::Right, &right)) < TOL);
}

/// Mirrored postures are q_right = −q_left: every right arm frame is the left one mirrored in the
/// sagittal plane (points p_R = M p_L, M = diag(1, −1, 1)); the ee and palm frames flip their y
/// axis (R_R = M R_L E, E = diag(1, −1, 1)), the Linker convention of left and right hands.
#[test]
fn arms_are_mirror_symmetric() {
    let m = model();
    let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let mut rng = Rng(0x5EED_0002);
    let (left_dofs, right_dofs) = (arm_dofs(&m, Side::Left), arm_dofs(&m, Side::Right));
    let lim_r = Side::Right.limits_rad();
    for (i, (lo, hi)) in Side::Left.limits_rad().iter().enumerate() {
        assert!((lim_r[i].0 + hi).abs() < 1e-12 && (lim_r[i].1 + lo).abs() < 1e-12);
    }
    for case in 0..100 {
        let mut q = m.neutral_configuration().as_slice().to_vec();
        q[2] = 0.09;
        if case > 0 {
            // Sagittal torso/neck motion keeps the symmetry; WAIST and NECK1 (yaw) would not.
            for name in ["ANKLE", "KNEE", "BUTTOCK", "NECK2"] {
                let d = m.dof_id(name).unwrap();
                let l = m.joints()[m.dof_joints()[d]].limits;
                q[7 + d] = rng.uniform(l.lower, l.upper);
            }
            for (&dl, &dr) in left_dofs.iter().zip(&right_dofs) {
                let l = m.joints()[m.dof_joints()[dl]].limits;
                q[7 + dl] = rng.uniform(l.lower, l.upper);
                q[7 + dr] = -q[7 + dl];
            }
        }
        let mut data = m.data();
        kinematics::forward_kinematics(&m, &mut data, &q).unwrap();
        let pose = |name: &str| kinematics::link_pose(&m, &data, link(&m, name));
        let mut frames: Vec<String> = (1..=7).map(|i| format!("arm_link{i}")).collect();
        frames.extend(["arm_base", "ee", "hand_palm"].map(String::from));
        for f in &frames {
            let (l, r) = (pose(&format!("left_{f}")), pose(&format!("right_{f}")));
            let err = (r.translation - mirror * l.translation).norm();
            assert!(err < TOL, "{f}: position not mirrored ({err:e})");
        }
        for f in ["ee", "hand_palm"] {
            let (l, r) = (pose(&format!("left_{f}")), pose(&format!("right_{f}")));
            let err = (r.rotation - mirror * l.rotation * mirror).abs().max();
            assert!(err < TOL, "{f}: orientation not mirrored ({err:e})");
        }
    }
    // Mass properties mirror too.
    for i in 0..=7 {
        let name = |s: &str| {
            if i == 0 {
                format!("{s}_arm_base")
            } else {
                format!("{s}_arm_link{i}")
            }
        };
        let l = &m.links()[link(&m, &name("left"))].inertial;
        let r = &m.links()[link(&m, &name("right"))].inertial;
        assert!((l.mass - r.mass).abs() < 1e-12, "{} mass", name("left"));
    }
}

#[test]
fn masses_and_inertias_are_plausible() {
    let m = model();
    let total = m.total_mass();
    assert!((90.0..=120.0).contains(&total), "total mass {total} kg");
    let mass_of = |name: &str| m.links()[link(&m, name)].inertial.mass;
    assert!((40.0..=60.0).contains(&mass_of("base_link")), "chassis");
    for side in ["left", "right"] {
        let arm: f64 = m
            .links()
            .iter()
            .filter(|l| l.name.starts_with(&format!("{side}_arm")))
            .map(|l| l.inertial.mass)
            .sum();
        assert!((5.0..=12.0).contains(&arm), "{side} arm {arm} kg");
        let hand: f64 = m
            .links()
            .iter()
            .filter(|l| l.name.starts_with(&format!("{side}_hand_")))
            .map(|l| l.inertial.mass)
            .sum();
        assert!((0.15..=0.5).contains(&hand), "{side} hand {hand} kg");
    }
    for l in m.links() {
        let i = &l.inertial;
        if i.mass == 0.0 {
            continue;
        }
        assert!(i.mass > 0.0, "{}", l.name);
        let mut ev: Vec<f64> = SymmetricEigen::new(i.inertia)
            .eigenvalues
            .iter()
            .copied()
            .collect();
        ev.sort_by(f64::total_cmp);
        assert!(
            ev[0] > 0.0,
            "{} inertia not positive definite: {ev:?}",
            l.name
        );
        assert!(
            ev[0] + ev[1] >= ev[2] * (1.0 - 1e-9),
            "{} triangle: {ev:?}",
            l.name
        );
    }
    // Every moving body carries mass (the model also checks this).
    assert!(m.bodies().iter().all(|b| b.inertia.mass > 0.0));
}

/// The lowest point of a collision shape in the world, z.
fn lowest_z(pose: &Se3, geometry: &Geometry) -> f64 {
    let c = pose.translation.z;
    let r = &pose.rotation;
    match geometry {
        Geometry::Sphere { radius } => c - radius,
        Geometry::Box { size } => c - (0..3).map(|k| r[(2, k)].abs() * size[k] / 2.0).sum::<f64>(),
        Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
            let az = r[(2, 2)].abs();
            let cap = if matches!(geometry, Geometry::Capsule { .. }) {
                *radius
            } else {
                radius * (1.0 - az * az).max(0.0).sqrt()
            };
            c - length / 2.0 * az - cap
        }
        Geometry::Mesh { .. } => panic!("W1 uses primitives only"),
    }
}

#[test]
fn wheels_and_casters_touch_the_ground_at_the_spawn_height() {
    let spec = EmbodimentSpec::from_sources(MANIFEST, "embodiments/w1/w1.toml", URDF).unwrap();
    let m = spec.model();
    assert!((spec.spawn_height() - 0.09).abs() < 1e-12);
    let zero = {
        let mut q = m.neutral_configuration().as_slice().to_vec();
        q[2] = spec.spawn_height();
        q
    };
    for q in [zero, spec.default_configuration()] {
        let mut data = m.data();
        kinematics::forward_kinematics(m, &mut data, &q).unwrap();
        let mut ground_shapes = 0;
        for (i, l) in m.links().iter().enumerate() {
            let frame = kinematics::link_pose(m, &data, i);
            for c in &l.collisions {
                let z = lowest_z(&frame.compose(&c.origin), &c.geometry);
                let touches = matches!(
                    (l.name.as_str(), &c.geometry),
                    ("left_wheel" | "right_wheel", _) | ("base_link", Geometry::Sphere { .. })
                );
                if touches {
                    assert!(
                        z.abs() < TOL,
                        "{} should touch the ground, lowest z {z}",
                        l.name
                    );
                    ground_shapes += 1;
                } else {
                    assert!(z > 0.02, "{} is {z} m above the ground", l.name);
                }
            }
        }
        assert_eq!(ground_shapes, 4, "two wheels and two casters");
    }
}

#[test]
fn eyes_camera_looks_forward_and_down() {
    let m = model();
    let mut q = m.neutral_configuration().as_slice().to_vec();
    q[2] = 0.09;
    let mut data = m.data();
    kinematics::forward_kinematics(&m, &mut data, &q).unwrap();
    let eyes = kinematics::link_pose(&m, &data, link(&m, "eyes"));
    // OpenGL convention: view along −z, +y up. 15° down, 1.59 m above the ground.
    let view = -eyes.rotation.column(2);
    let up = eyes.rotation.column(1);
    assert!(
        view.x > 0.96 && view.z < -0.25 && view.y.abs() < 1e-12,
        "view {view}"
    );
    assert!(up.z > 0.96, "up {up}");
    assert!((eyes.translation - Vector3::new(0.091, 0.0, 1.591)).norm() < 1e-9);
    let optical = kinematics::link_pose(&m, &data, link(&m, "eyes_optical"));
    assert!(
        (optical.rotation.column(2) - view).norm() < 1e-12,
        "OpenCV z = view"
    );
}

#[test]
fn manifest_resolves_against_the_model() {
    let spec = EmbodimentSpec::from_sources(MANIFEST, "embodiments/w1/w1.toml", URDF).unwrap();
    let m = spec.model();
    assert_eq!(spec.name(), "w1");
    assert_eq!(spec.rates().decimation(), 4);
    let count = |g| spec.group(g).len();
    assert_eq!(count(JointGroup::Wheels), 2);
    assert_eq!(count(JointGroup::Torso), 4);
    assert_eq!(count(JointGroup::Head), 2);
    assert_eq!(count(JointGroup::LeftArm) + count(JointGroup::LeftWrist), 7);
    assert_eq!(
        count(JointGroup::RightArm) + count(JointGroup::RightWrist),
        7
    );
    assert_eq!(count(JointGroup::LeftHand), 15);
    assert_eq!(count(JointGroup::RightHand), 15);
    assert_eq!(count(JointGroup::Legs), 0);
    // The default pose is mirror-symmetric in the arms.
    let pose = spec.default_pose();
    for (&l, &r) in arm_dofs(m, Side::Left)
        .iter()
        .zip(&arm_dofs(m, Side::Right))
    {
        assert_eq!(pose[l], -pose[r]);
    }
    assert_eq!(spec.hand_retarget().len(), 2);
    for h in spec.hand_retarget() {
        assert_eq!(h.dofs.len(), 15);
        assert_eq!(h.task_links.len(), 5);
    }
    for g in spec.pd_gains() {
        assert!(g.kp > 0.0 && g.kd >= 0.0 && g.torque_limit > 0.0);
    }
}
