//! The small robots the physical cases use, and their world specs.

use signbot::sim::{Actuator, Ground, WorldSpec};

/// Side of the test box [m] and its mass [kg].
pub(crate) const BOX_SIDE: f64 = 0.2;
pub(crate) const BOX_MASS: f64 = 2.0;

/// A 2 kg, 0.2 m cube (solid-cube inertia m s²/6).
pub(crate) fn box_urdf() -> String {
    let i = BOX_MASS * BOX_SIDE * BOX_SIDE / 6.0;
    format!(
        r#"<robot name="box"><link name="box">
  <inertial><mass value="{BOX_MASS}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>
  <collision><geometry><box size="{BOX_SIDE} {BOX_SIDE} {BOX_SIDE}"/></geometry></collision>
</link></robot>"#
    )
}

/// Pendulum length [m] and bob mass [kg].
pub(crate) const PENDULUM_LENGTH: f64 = 1.0;
pub(crate) const PENDULUM_MASS: f64 = 1.0;

/// A fixed-base pendulum swinging about y: a small sphere of radius 1 cm at 1 m (its own inertia
/// 2/5 m r² is included in the references). `limit` = symmetric position limit (rad), if any.
pub(crate) fn pendulum_urdf(limit: Option<f64>) -> String {
    let r: f64 = 0.01;
    let i = 0.4 * PENDULUM_MASS * r * r;
    let (kind, lim) = match limit {
        Some(l) => (
            "revolute",
            format!(
                r#"<limit lower="{}" upper="{l}" effort="100" velocity="50"/>"#,
                -l
            ),
        ),
        None => ("continuous", String::new()),
    };
    format!(
        r#"<robot name="pendulum">
  <link name="base"/>
  <joint name="hinge" type="{kind}"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>{lim}</joint>
  <link name="bob">
    <inertial><origin xyz="0 0 -{PENDULUM_LENGTH}"/><mass value="{PENDULUM_MASS}"/>
      <inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -{PENDULUM_LENGTH}"/><geometry><sphere radius="{r}"/></geometry></collision>
  </link>
</robot>"#
    )
}

/// The pendulum's moment of inertia about the hinge [kg m²].
pub(crate) fn pendulum_inertia() -> f64 {
    PENDULUM_MASS * PENDULUM_LENGTH * PENDULUM_LENGTH + 0.4 * PENDULUM_MASS * 1e-4
}

/// A fixed-base double pendulum: two 0.5 m links with 1 kg point-like bobs at their ends.
pub(crate) fn double_pendulum_urdf() -> String {
    let i = 0.4 * 1e-4;
    let link = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
      <inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.5"/><geometry><sphere radius="0.01"/></geometry></collision></link>"#
        )
    };
    format!(
        r#"<robot name="double_pendulum">
  <link name="base"/>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/></joint>
  {}
  <joint name="elbow" type="continuous"><parent link="upper"/><child link="lower"/><origin xyz="0 0 -0.5"/><axis xyz="0 1 0"/></joint>
  {}
</robot>"#,
        link("upper"),
        link("lower")
    )
}

/// A spec for a URDF with the given base, dt, ground, and limp actuators without torque limits.
pub(crate) fn spec(urdf: &str, floating: bool, dt: f64, ground: Option<Ground>) -> WorldSpec {
    let mut spec = WorldSpec::from_urdf(urdf, floating).expect("the suite's models are valid");
    spec.dt = dt;
    spec.ground = ground;
    for a in &mut spec.actuators {
        *a = Actuator {
            kp: 0.0,
            kd: 0.0,
            torque_limit: a.torque_limit,
        };
    }
    spec
}

/// The box resting on the ground (bottom face at z = 0).
pub(crate) fn box_on_ground(friction: f64) -> WorldSpec {
    let mut s = spec(
        &box_urdf(),
        true,
        0.005,
        Some(Ground {
            friction,
            restitution: 0.0,
        }),
    );
    s.initial_q[2] = BOX_SIDE / 2.0;
    s
}

/// A fixed-base arm (shoulder pitch and roll) with a hand and two fingers, one of them with a
/// mimicked tip: the robot of the kinematic-joints cases. The fingers' DoFs are `finger_a` and
/// `finger_b`; their links weigh 0.13 kg against the arm's 1.5 kg.
pub(crate) fn hand_urdf() -> String {
    let link = |name: &str, mass: f64, com: &str| {
        let i = mass * 1e-3;
        format!(
            r#"<link name="{name}"><inertial><origin xyz="{com}"/><mass value="{mass}"/>
      <inertia ixx="{i}" iyy="{i}" izz="{}" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
            i / 2.0
        )
    };
    format!(
        r#"<robot name="hand">
  <link name="base"/>
  <joint name="shoulder_pitch" type="revolute"><parent link="base"/><child link="shoulder"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
  {}
  <joint name="shoulder_roll" type="revolute"><parent link="shoulder"/><child link="upper"/>
    <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
  {}
  <joint name="wrist" type="fixed"><parent link="upper"/><child link="palm"/><origin xyz="0 0 -0.4" rpy="0 0.2 0"/></joint>
  {}
  <joint name="finger_a" type="revolute"><parent link="palm"/><child link="a"/>
    <origin xyz="0.03 0.01 -0.08" rpy="0.1 0 0.3"/><axis xyz="0 1 0"/><limit lower="-0.2" upper="1.5" effort="2" velocity="8"/></joint>
  {}
  <joint name="finger_a_tip" type="revolute"><parent link="a"/><child link="a_tip"/>
    <origin xyz="0 0 -0.04"/><axis xyz="0 1 0"/><limit lower="0" upper="1.7" effort="2" velocity="8"/>
    <mimic joint="finger_a" multiplier="1.1" offset="0.05"/></joint>
  {}
  <joint name="finger_b" type="revolute"><parent link="palm"/><child link="b"/>
    <origin xyz="-0.03 0 -0.08"/><axis xyz="0 -1 0"/><limit lower="-0.2" upper="1.5" effort="2" velocity="8"/></joint>
  {}
</robot>"#,
        link("shoulder", 0.2, "0 0 -0.02"),
        link("upper", 1.0, "0 0.02 -0.2"),
        link("palm", 0.3, "0.01 0 -0.04"),
        link("a", 0.05, "0 0 -0.02"),
        link("a_tip", 0.03, "0 0 -0.015"),
        link("b", 0.05, "0 0 -0.02"),
    )
}

/// [`hand_urdf`] in free space, its fingers driven kinematically, the arm held away from the
/// vertical (so gravity loads both shoulder joints) and the fingers bent.
pub(crate) fn kinematic_hand() -> WorldSpec {
    let mut s = spec(&hand_urdf(), false, 0.005, None);
    s.initial_q = vec![0.6, -0.4, 0.7, 0.3];
    s.with_kinematic_joints(["finger_*"])
}

/// The box of [`box_on_ground`] carrying a 0.5 kg flap on a kinematic hinge (no collision shape),
/// bent at rest: the floating robot of the kinematic-joints weight case.
pub(crate) fn box_with_kinematic_flap() -> WorldSpec {
    let urdf = box_urdf().replace(
        "</link></robot>",
        r#"</link>
  <joint name="flap" type="revolute"><parent link="box"/><child link="flap"/>
    <origin xyz="0.1 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="flap"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>"#,
    );
    let mut s = spec(
        &urdf,
        true,
        0.005,
        Some(Ground {
            friction: 1.0,
            restitution: 0.0,
        }),
    );
    s.initial_q[2] = BOX_SIDE / 2.0;
    s.initial_q[7] = -0.5;
    s.with_kinematic_joints(["flap"])
}
