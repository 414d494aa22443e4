//! The MJCF of a world: generated from the SDK's robot model (not a copy of any hand-written file).
//!
//! - One `<body>` per body of the model (links joined by fixed joints merged, their combined
//!   inertia as `<inertial pos quat mass diaginertia>`), nested as the model's tree, named after
//!   the body's own link; every merged link keeps its frame as a `<site>` of its name.
//! - One `<joint>` per moving body (hinge or slide, at the body origin, with the URDF's range,
//!   damping and Coulomb friction as `frictionloss`, plus any `armature` option), named as in the
//!   URDF; mimic joints are `<equality><joint polycoef>` couplings. A floating root gets a
//!   `<freejoint>`.
//! - Collision primitives as geoms (box, sphere, cylinder, capsule), and meshes (STL, OBJ) as
//!   mesh assets MuJoCo collides through their convex hulls, or skipped (listed in a comment) or
//!   refused, see [`MeshPolicy`]. Geoms carry no mass (`inertiafromgeom="false"`):
//!   the mass properties are exactly the model's.
//! - One actuator per DoF, in the SDK's DoF order: `<position kp kv forcerange>` servos (implicit
//!   PD) or `<motor ctrlrange>` (explicit PD), clipped at ± the spec's torque limit.
//! - A ground plane at z = 0 from `spec.ground`, and a keyframe `initial` with the spec's initial
//!   state (MuJoCo's conventions: free joint `qpos = [x y z qw qx qy qz]`,
//!   `qvel = [v_world, ω_local]`).

use std::fmt::Write as _;

use nalgebra::{UnitQuaternion, Vector3};
use signbot_core::model::{BodyMotion, Geometry, JointKind};
use signbot_core::rotation::quat_from_xyzw;
use signbot_core::sim::SimError;
use signbot_core::spatial::Se3;

use crate::robot::{Env, MassProps, Robot};
use crate::settings::{MeshPolicy, PdMode, Settings};

/// The MJCF text of a world and what the world needs to find its parts by name.
#[derive(Debug, Clone)]
#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
pub(crate) struct Mjcf {
    /// The XML.
    pub(crate) xml: String,
    /// Mesh collision shapes left out (`link: file`).
    pub(crate) skipped_meshes: Vec<String>,
    /// Every robot geom: its MJCF name and its link.
    pub(crate) geoms: Vec<(String, usize)>,
    /// The name of the free joint (floating base).
    pub(crate) free_joint: Option<String>,
}

/// Escapes text for an XML attribute value or comment.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Text safe inside an XML comment (no `--`).
fn comment(s: &str) -> String {
    esc(s).replace("--", "- -")
}

/// Numbers, space separated, each printed to round-trip exactly.
fn nums(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| {
            if *v == 0.0 {
                "0".to_owned()
            } else {
                format!("{v}")
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = q.coords; // [x, y, z, w]
    [c[3], c[0], c[1], c[2]]
}

/// ` pos=".." quat=".."` of a pose (each left out when it is the identity).
fn pose_attrs(p: &Se3) -> String {
    let mut out = String::new();
    let t = p.translation;
    if t != Vector3::zeros() {
        let _ = write!(out, " pos=\"{}\"", nums(&[t.x, t.y, t.z]));
    }
    let q = p.quaternion();
    if q.angle() != 0.0 {
        let _ = write!(out, " quat=\"{}\"", nums(&wxyz(&q)));
    }
    out
}

/// The name of the free joint: `floating_base`, unless a URDF joint has it.
fn free_joint_name(robot: &Robot) -> String {
    let mut name = "floating_base".to_owned();
    while robot.model.joint_id(&name).is_some() {
        name.push('_');
    }
    name
}

struct Writer<'a> {
    robot: &'a Robot,
    settings: &'a Settings,
    props: &'a [MassProps],
    out: String,
    skipped: Vec<String>,
    /// Mesh assets in order of first use: the file, its scale, the asset's name and the mesh
    /// (read here and written inline: MuJoCo's own reader takes binary STL only).
    mesh_assets: Vec<(
        std::path::PathBuf,
        [f64; 3],
        String,
        signbot_mesh_io::TriMesh,
    )>,
    geoms: Vec<(String, usize)>,
    free_joint: Option<String>,
    /// Joint names in MJCF order (= MuJoCo's qpos order after the free joint).
    joint_order: Vec<String>,
}

impl Writer<'_> {
    /// The asset name of a collision mesh, located and read now: a missing or unreadable file
    /// is an error naming the link and the file.
    fn mesh_asset(
        &mut self,
        link: &str,
        filename: &str,
        scale: &nalgebra::Vector3<f64>,
    ) -> Result<String, SimError> {
        let invalid = |detail: String| SimError::InvalidSpec {
            detail: format!("link '{link}': {detail} (or set mesh_collisions = \"skip\")"),
        };
        let path = self
            .robot
            .mesh_locator
            .locate(filename)
            .map_err(|e| invalid(e.to_string()))?;
        let path = path.canonicalize().unwrap_or(path);
        let scale = [scale.x, scale.y, scale.z];
        if let Some((_, _, name, _)) = self
            .mesh_assets
            .iter()
            .find(|(p, s, _, _)| *p == path && *s == scale)
        {
            return Ok(name.clone());
        }
        let mesh = signbot_mesh_io::read_mesh(&path).map_err(|e| invalid(e.to_string()))?;
        let name = format!("mesh{}", self.mesh_assets.len());
        self.mesh_assets.push((path, scale, name.clone(), mesh));
        Ok(name)
    }

    /// The geom of collision shape `k` of link `l` (a primitive, a mesh asset, or a comment
    /// for a skipped mesh).
    fn collision_geom(&mut self, d: usize, l: usize, k: usize) -> Result<(), SimError> {
        let link = &self.robot.model.links()[l];
        let shape = &link.collisions[k];
        let pose = link.placement.compose(&shape.origin);
        let (kind, size) = match &shape.geometry {
            Geometry::Box { size } => ("box", vec![size.x / 2.0, size.y / 2.0, size.z / 2.0]),
            Geometry::Sphere { radius } => ("sphere", vec![*radius]),
            Geometry::Cylinder { radius, length } => ("cylinder", vec![*radius, length / 2.0]),
            Geometry::Capsule { radius, length } => ("capsule", vec![*radius, length / 2.0]),
            Geometry::Mesh { filename, scale } if self.settings.meshes == MeshPolicy::Load => {
                let asset = self.mesh_asset(&link.name, filename, scale)?;
                let geom_name = format!("{}:{k}", link.name);
                self.line(
                    d,
                    &format!(
                        "<geom name=\"{}\" type=\"mesh\" mesh=\"{asset}\"{}/>",
                        esc(&geom_name),
                        pose_attrs(&pose)
                    ),
                );
                self.geoms.push((geom_name, l));
                return Ok(());
            }
            Geometry::Mesh { filename, .. } => {
                if self.settings.meshes == MeshPolicy::Error {
                    return Err(SimError::InvalidSpec {
                        detail: format!(
                            "link '{}' collides with mesh '{filename}', and \
                             mesh_collisions = \"error\" refuses meshes",
                            link.name
                        ),
                    });
                }
                self.skipped.push(format!("{}: {filename}", link.name));
                self.line(
                    d,
                    &format!(
                        "<!-- link '{}': mesh '{}' skipped (mesh_collisions = \"skip\") -->",
                        comment(&link.name),
                        comment(filename)
                    ),
                );
                return Ok(());
            }
        };
        let geom_name = format!("{}:{k}", link.name);
        self.line(
            d,
            &format!(
                "<geom name=\"{}\" type=\"{kind}\" size=\"{}\"{}/>",
                esc(&geom_name),
                nums(&size),
                pose_attrs(&pose)
            ),
        );
        self.geoms.push((geom_name, l));
        Ok(())
    }

    fn line(&mut self, depth: usize, text: &str) {
        for _ in 0..depth {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
    }

    fn body(&mut self, b: usize, depth: usize, root_pose: &Se3) -> Result<(), SimError> {
        let model = &self.robot.model;
        let body = &model.bodies()[b];
        let name = esc(self.robot.body_name(b));
        let placement = if b == 0 { root_pose } else { &body.placement };
        self.line(
            depth,
            &format!("<body name=\"{name}\"{}>", pose_attrs(placement)),
        );
        let d = depth + 1;
        // Joint.
        match body.motion {
            BodyMotion::Root(base) => {
                if base == signbot_core::model::BaseJoint::Floating {
                    let free = free_joint_name(self.robot);
                    self.line(d, &format!("<freejoint name=\"{}\"/>", esc(&free)));
                    self.free_joint = Some(free);
                }
            }
            BodyMotion::Revolute(axis) | BodyMotion::Prismatic(axis) => {
                let kind = if matches!(body.motion, BodyMotion::Revolute(_)) {
                    "hinge"
                } else {
                    "slide"
                };
                let j = body.joint.ok_or_else(|| SimError::InvalidSpec {
                    detail: format!("body '{name}' moves but has no joint"),
                })?;
                let joint = &model.joints()[j];
                let mut attrs = format!(
                    "<joint name=\"{}\" type=\"{kind}\" axis=\"{}\"",
                    esc(&joint.name),
                    nums(&[axis.x, axis.y, axis.z])
                );
                let (lo, hi) = (joint.limits.lower, joint.limits.upper);
                if joint.mimic.is_none()
                    && joint.kind != JointKind::Continuous
                    && lo.is_finite()
                    && hi.is_finite()
                {
                    let _ = write!(attrs, " range=\"{}\"", nums(&[lo, hi]));
                }
                if joint.dynamics.damping > 0.0 {
                    let _ = write!(attrs, " damping=\"{}\"", nums(&[joint.dynamics.damping]));
                }
                if joint.dynamics.friction > 0.0 {
                    let _ = write!(
                        attrs,
                        " frictionloss=\"{}\"",
                        nums(&[joint.dynamics.friction])
                    );
                }
                let armature = self.settings.armature.of(&joint.name);
                if armature > 0.0 {
                    let _ = write!(attrs, " armature=\"{}\"", nums(&[armature]));
                }
                attrs.push_str("/>");
                self.line(d, &attrs);
                self.joint_order.push(joint.name.clone());
            }
        }
        // Mass properties.
        let m = self.props[b];
        if m.mass > 0.0 {
            let inertial = Se3::from_translation_quaternion(m.com, &m.frame);
            let mut attrs = pose_attrs(&inertial);
            if !attrs.contains("pos=") {
                // MuJoCo requires the position of an inertial frame.
                attrs.insert_str(0, " pos=\"0 0 0\"");
            }
            self.line(
                d,
                &format!(
                    "<inertial{attrs} mass=\"{}\" diaginertia=\"{}\"/>",
                    nums(&[m.mass]),
                    nums(&[m.principal.x, m.principal.y, m.principal.z])
                ),
            );
        }
        // Geoms and sites of the links of this body.
        for (l, link) in model.links().iter().enumerate() {
            if link.body != b {
                continue;
            }
            for k in 0..link.collisions.len() {
                self.collision_geom(d, l, k)?;
            }
            if l != model.bodies()[b].link {
                self.line(
                    d,
                    &format!(
                        "<site name=\"{}\" size=\"0.005\"{}/>",
                        esc(&link.name),
                        pose_attrs(&link.placement)
                    ),
                );
            }
        }
        // Children, in the model's order.
        for (c, child) in model.bodies().iter().enumerate() {
            if child.parent == Some(b) {
                self.body(c, d, root_pose)?;
            }
        }
        self.line(depth, "</body>");
        Ok(())
    }
}

/// The MJCF of the robot in its environment, with the given mass properties and initial state
/// (`q`, `v` checked, SDK conventions).
// One MJCF document written top to bottom (options, defaults, body tree, actuators, initial state).
#[allow(clippy::too_many_lines)]
pub(crate) fn build(
    robot: &Robot,
    settings: &Settings,
    env: &Env,
    props: &[MassProps],
    q: &[f64],
    v: &[f64],
) -> Result<Mjcf, SimError> {
    let model = &robot.model;
    let floating = model.is_floating();
    // Names must be unique per MuJoCo object type; URDF link and joint names already are.
    let mut w = Writer {
        robot,
        settings,
        props,
        out: String::new(),
        skipped: Vec::new(),
        mesh_assets: Vec::new(),
        geoms: Vec::new(),
        free_joint: None,
        joint_order: Vec::new(),
    };
    let name = esc(model.name());
    w.line(0, &format!("<mujoco model=\"{name}\">"));
    w.line(
        1,
        &format!(
            "<!-- Generated by signbot-backend-mujoco from the URDF of '{}'. Bodies are the model's \
             rigid bodies (links joined by fixed joints merged, kept as sites); actuators follow \
             the SDK's DoF order. MuJoCo's free joint: qpos [x y z qw qx qy qz], qvel [v_world, \
             omega_local]. -->",
            comment(model.name())
        ),
    );
    w.line(
        1,
        "<compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\" fusestatic=\"false\"/>",
    );
    let g = env.gravity;
    w.line(
        1,
        &format!(
            "<option timestep=\"{}\" gravity=\"{}\" integrator=\"{}\" iterations=\"{}\">",
            nums(&[env.dt]),
            nums(&g),
            settings.integrator.mjcf_name(),
            settings.iterations
        ),
    );
    w.line(
        2,
        "<!-- No automatic reset: a diverging state stays visible (the backend reports it). -->",
    );
    w.line(2, "<flag autoreset=\"disable\"/>");
    w.line(1, "</option>");
    w.line(1, &format!("<size memory=\"{}M\"/>", settings.memory_mib));
    // Robot geoms collide with the ground (contype 1 vs conaffinity 1 of the ground) and, with
    // self_collision, with each other; never parent with child (MuJoCo's filterparent).
    let affinity = u8::from(settings.self_collision);
    w.line(1, "<default>");
    w.line(
        2,
        &format!(
            "<geom contype=\"1\" conaffinity=\"{affinity}\" friction=\"{} 0.005 0.0001\"/>",
            nums(&[env.friction])
        ),
    );
    w.line(1, "</default>");
    w.line(1, "<worldbody>");
    if env.ground {
        w.line(
            2,
            &format!(
                "<geom name=\"ground\" type=\"plane\" size=\"0 0 1\" contype=\"0\" \
                 conaffinity=\"1\" priority=\"1\" friction=\"{} 0.005 0.0001\"/>",
                nums(&[env.friction])
            ),
        );
    }
    let root_pose = if floating {
        Se3::from_translation_quaternion(
            Vector3::new(q[0], q[1], q[2]),
            &quat_from_xyzw(&[q[3], q[4], q[5], q[6]]),
        )
    } else {
        Se3::identity()
    };
    w.body(0, 2, &root_pose)?;
    w.line(1, "</worldbody>");
    if !robot.mimic_bodies.is_empty() {
        w.line(1, "<equality>");
        for &b in &robot.mimic_bodies {
            let body = &model.bodies()[b];
            let (Some(j), Some(&source)) = (body.joint, model.dof_joints().get(body.dof)) else {
                continue;
            };
            w.line(
                2,
                &format!(
                    "<joint joint1=\"{}\" joint2=\"{}\" polycoef=\"{} 0 0 0\"/>",
                    esc(&model.joints()[j].name),
                    esc(&model.joints()[source].name),
                    nums(&[body.offset, body.multiplier])
                ),
            );
        }
        w.line(1, "</equality>");
    }
    w.line(1, "<actuator>");
    for (i, name) in model.dof_names().enumerate() {
        let a = &robot.actuators[i];
        let limit = a.torque_limit;
        let line = match settings.pd {
            PdMode::Implicit => {
                let range = if limit.is_finite() {
                    format!(" forcerange=\"{}\"", nums(&[-limit, limit]))
                } else {
                    String::new()
                };
                format!(
                    "<position name=\"{0}\" joint=\"{0}\" kp=\"{1}\" kv=\"{2}\"{range}/>",
                    esc(name),
                    nums(&[a.kp]),
                    nums(&[a.kd])
                )
            }
            PdMode::Explicit => {
                let range = if limit.is_finite() {
                    format!(" ctrlrange=\"{}\"", nums(&[-limit, limit]))
                } else {
                    String::new()
                };
                format!(
                    "<motor name=\"{0}\" joint=\"{0}\" gear=\"1\"{range}/>",
                    esc(name)
                )
            }
        };
        w.line(2, &line);
    }
    w.line(1, "</actuator>");
    // The initial state in MuJoCo's coordinates.
    let (qo, vo) = (model.q_offset(), model.v_offset());
    let mut qpos = Vec::new();
    let mut qvel = Vec::new();
    if floating {
        let rot = quat_from_xyzw(&[q[3], q[4], q[5], q[6]]);
        let v_world = rot * Vector3::new(v[0], v[1], v[2]);
        qpos.extend_from_slice(&[q[0], q[1], q[2], q[6], q[3], q[4], q[5]]);
        qvel.extend_from_slice(&[v_world.x, v_world.y, v_world.z, v[3], v[4], v[5]]);
    }
    for joint_name in &w.joint_order {
        let Some(j) = model.joint_id(joint_name) else {
            continue;
        };
        let Some(b) = model.joints()[j].body else {
            continue;
        };
        let body = &model.bodies()[b];
        qpos.push(body.multiplier * q[qo + body.dof] + body.offset);
        qvel.push(body.multiplier * v[vo + body.dof]);
    }
    let ctrl: Vec<f64> = match settings.pd {
        PdMode::Implicit => q[qo..].to_vec(),
        PdMode::Explicit => vec![0.0; model.dof()],
    };
    // The collision meshes the bodies named (MuJoCo resolves names after parsing the file).
    if !w.mesh_assets.is_empty() {
        let assets: Vec<String> = w
            .mesh_assets
            .iter()
            .map(|(path, scale, name, mesh)| {
                let vertex: Vec<f64> = mesh.vertices.iter().flatten().map(|&x| x.into()).collect();
                let face: Vec<String> = mesh
                    .triangles
                    .iter()
                    .flatten()
                    .map(ToString::to_string)
                    .collect();
                format!(
                    "<!-- {} -->\n    <mesh name=\"{name}\" scale=\"{}\" vertex=\"{}\" face=\"{}\"/>",
                    comment(&path.to_string_lossy()),
                    nums(scale),
                    nums(&vertex),
                    face.join(" ")
                )
            })
            .collect();
        w.line(1, "<asset>");
        for a in &assets {
            w.line(2, a);
        }
        w.line(1, "</asset>");
    }
    w.line(1, "<keyframe>");
    let ctrl_attr = if ctrl.is_empty() {
        String::new()
    } else {
        format!(" ctrl=\"{}\"", nums(&ctrl))
    };
    w.line(
        2,
        &format!(
            "<key name=\"initial\" qpos=\"{}\" qvel=\"{}\"{ctrl_attr}/>",
            nums(&qpos),
            nums(&qvel)
        ),
    );
    w.line(1, "</keyframe>");
    w.line(0, "</mujoco>");
    Ok(Mjcf {
        xml: w.out,
        skipped_meshes: w.skipped,
        geoms: w.geoms,
        free_joint: w.free_joint,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(esc("a&b<\"c\">"), "a&amp;b&lt;&quot;c&quot;&gt;");
        assert_eq!(comment("x--y"), "x- -y");
        assert_eq!(nums(&[0.1, -0.0, 1e-7, 2.0]), "0.1 0 0.0000001 2");
    }
}
