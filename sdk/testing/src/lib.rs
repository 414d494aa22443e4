//! Helpers shared by the workspace's tests: the repository's embodiments and small robots as URDF
//! text for the backend tests (rapier, MuJoCo), a canned HTTP server for the chat responder's, and the
//! test plugins built for the plugin tests.
//! Not a stable API.

#![warn(missing_docs)]

pub mod canned_http;
pub mod humanoids;
pub mod meshes;
pub mod plugins;

use signbot_core::embodiment::EmbodimentSpec;

/// An embodiment of this repository: the manifest `embodiments/<dir>/<manifest>`.
///
/// # Panics
/// When the manifest cannot be read or is invalid (with the path and the reason).
pub fn repository_embodiment(dir: &str, manifest: &str) -> EmbodimentSpec {
    let path = format!(
        "{}/../../embodiments/{dir}/{manifest}",
        env!("CARGO_MANIFEST_DIR")
    );
    EmbodimentSpec::from_manifest_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A box of mass `m` \[kg\] and side lengths `size` \[m\] (one link; its collision is the box).
pub fn box_urdf(m: f64, size: [f64; 3]) -> String {
    let [x, y, z] = size;
    let i = |a: f64, b: f64| m * (a * a + b * b) / 12.0;
    format!(
        r#"<robot name="box"><link name="box">
          <inertial><mass value="{m}"/><inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/></inertial>
          <collision><geometry><box size="{x} {y} {z}"/></geometry></collision></link></robot>"#,
        i(y, z),
        i(x, z),
        i(x, y)
    )
}

/// A pendulum: a bob of 1 kg `l` m below a hinge about y (small inertia about its centre).
pub fn pendulum_urdf(l: f64) -> String {
    format!(
        r#"<robot name="pendulum"><link name="base"/>
      <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>
      <link name="bob"><inertial><origin xyz="0 0 -{l}"/><mass value="1"/>
        <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
    </robot>"#
    )
}
