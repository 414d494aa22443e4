//! Helpers shared by the integration tests (those shared with the rapier backend's tests live in
//! `signbot_testing`).
#![allow(dead_code, unreachable_pub, unused_imports)]

use signbot_core::sim::WorldSpec;
pub use signbot_testing::{box_urdf, pendulum_urdf, repository_embodiment};

/// Whether MuJoCo can be used. When it cannot, prints why (once per test) and returns false, so
/// the test returns early; with `SIGNBOT_REQUIRE_MUJOCO` set (scripts/test.sh sets it) it panics
/// instead, so a suite that must run MuJoCo cannot pass by skipping.
pub fn mujoco_available(test: &str) -> bool {
    match signbot_backend_mujoco::availability() {
        Ok(()) => true,
        Err(e) => {
            if std::env::var_os("SIGNBOT_REQUIRE_MUJOCO").is_some() {
                panic!("{test}: MuJoCo is required (SIGNBOT_REQUIRE_MUJOCO is set) but: {e}");
            }
            println!("SKIPPED {test}: MuJoCo is not available: {e}");
            false
        }
    }
}

/// Returns from the test when MuJoCo is not available (see [`mujoco_available`]).
#[macro_export]
macro_rules! require_mujoco {
    () => {
        if !common::mujoco_available(module_path!()) {
            return;
        }
    };
    ($name:expr) => {
        if !common::mujoco_available($name) {
            return;
        }
    };
}

/// A sphere of mass `m` [kg] and radius `r` [m].
pub fn ball_urdf(m: f64, r: f64) -> String {
    let i = 0.4 * m * r * r;
    format!(
        r#"<robot name="ball"><link name="ball">
          <inertial><mass value="{m}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>
          <collision><geometry><sphere radius="{r}"/></geometry></collision></link></robot>"#
    )
}

/// A floating body of 2 kg with an off-centre, rotated inertia and a fixed child link (a sensor
/// frame), for convention checks.
pub const LOPSIDED: &str = r#"<robot name="lopsided">
  <link name="base"><inertial><origin xyz="0.1 -0.05 0.02" rpy="0.3 0.2 -0.4"/><mass value="2"/>
    <inertia ixx="0.02" iyy="0.03" izz="0.04" ixy="0.001" ixz="0" iyz="-0.002"/></inertial></link>
  <joint name="imu_mount" type="fixed"><parent link="base"/><child link="imu"/>
    <origin xyz="0.05 0 0.1" rpy="0 0 1.0"/></joint>
  <link name="imu"/>
</robot>"#;

/// A 10 g finger 1.5 cm from a hinge about y (±3 rad), fixed base, with SignBot's finger gains
/// (Kp 10000, Kd 0): a stiff servo on a light link (ω dt ≈ 280 at 5 ms).
pub fn stiff_finger() -> WorldSpec {
    let urdf = r#"<robot name="finger"><link name="palm"/>
      <joint name="j" type="revolute"><parent link="palm"/><child link="f"/><axis xyz="0 1 0"/>
        <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
      <link name="f"><inertial><origin xyz="0.015 0 0"/><mass value="0.01"/>
        <inertia ixx="1e-7" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;
    let mut spec = WorldSpec::from_urdf(urdf, false).unwrap();
    spec.actuators[0].kp = 10000.0;
    spec.actuators[0].kd = 0.0;
    spec
}

/// Largest absolute difference of two slices.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
