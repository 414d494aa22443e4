//! An episode as one self-contained web page (`episode.html`): the robot in 3-D, drawn from its
//! URDF shapes and posed at every stored tick, against its reference, with a timeline, camera
//! presets and the tracking-error plots.
//!
//! Everything the page shows is computed here: the link world poses of each stored tick by
//! forward kinematics (fingers included), the reference pose (the ghost) from
//! `q_reference`, the keypoints and the tracking-error series ([`crate::tracking_error_figure`]).
//! The page does no kinematics: it places meshes. The 3-D library is three.js, vendored in
//! `viz/assets/three/` (`scripts/vendor_three.sh`) and inlined into the page, so the page opens
//! offline from disk, with nothing to install.
//!
//! # Data and frames
//! Poses are stored in the world frame of the SDK (z up, x forward, metres), quantized to
//! 16-bit integers (positions in steps of [`EpisodePage::position_step`], a quaternion's **xyzw**
//! components in steps of 1/32767) and base64-encoded. The page converts z-up to three.js's
//! y-up once: every object hangs under one group rotated by −90° about x.
//!
//! # Shapes
//! A link is drawn from its visual shapes, or its collision shapes when it has no visual:
//! boxes, cylinders, capsules and spheres, in the URDF's material colour (else a colour of the
//! link's joint group). Mesh shapes (STL, OBJ) are embedded when their files are found; those
//! that cannot be are left out, and the page says
//! how many it left out.
//!
//! # URL fragment
//! `episode.html#t=2.5&view=hand&play=0&flat=1&ghost=0` opens at 2.5 s, paused, with the hand
//! close-up camera, unlit flat colours and no ghost. Views: `front`, `side`, `signer`, `hand`.
//! The page sets `data-status` on `<body>` to `ready` after its first frame (and
//! `data-ready-ms` to the milliseconds since navigation), or to `error` (with the message in
//! `#errors`) on any script error.
//!
//! # Cameras
//! Orbit with the left button, pan with the right, zoom with the wheel. Presets: `front` (from
//! +x, the robot facing the viewer), `side` (from −y), `signer` (the deaf interlocutor's eyes: in
//! front of the robot near its head height, looking at its chest and hands) and `hand` (a
//! close-up of the right hand, else the left, at the shown tick).

use std::path::Path;

use nalgebra::{Matrix3, UnitQuaternion};
use serde_json::{json, Value};
use signbot::control::episode::Trajectory;
use signbot::embodiment::{EmbodimentSpec, JointGroup};
use signbot::kinematics::{forward_kinematics, link_pose};
use signbot::model::{Geometry, RobotModel, Shape};
use signbot::side::Side;

use embedded_graphics::pixelcolor::RgbColor;

use crate::check::check;
use crate::{tracking_error_figure, VizError};

/// The page's file name next to the other pictures of an episode.
pub const EPISODE_HTML: &str = "episode.html";

/// three.js, bundled and minified as one classic script defining the global `THREE`.
const THREE_JS: &str = include_str!("../../assets/three/three.min.js");
/// three.js's version (first line of `viz/assets/three/VERSION`).
const THREE_VERSION: &str = include_str!("../../assets/three/VERSION");
const APP_JS: &str = include_str!("viewer.js");
const STYLE_CSS: &str = include_str!("viewer.css");
/// The first script of the page: it catches every later error into the page.
const ERRORS_JS: &str = include_str!("errors.js");

/// The page stores at most this many ticks (a longer episode is subsampled evenly).
pub const MAX_STORED_TICKS: usize = 3000;
/// The page stores at most this many ticks per second of episode time.
pub const MAX_STORED_RATE: f64 = 60.0;

/// What the page says beside the episode.
#[derive(Debug, Clone, PartialEq)]
pub struct PageOptions {
    /// The page title (default: the embodiment's name and "episode").
    pub title: Option<String>,
    /// The text being signed, shown in the caption.
    pub text: Option<String>,
    /// Glosses over time, shown in the caption while they are signed.
    pub glosses: Vec<GlossSpan>,
    /// Draw the reference pose as a translucent ghost (the page can hide it).
    pub ghost: bool,
    /// The human signer's keypoints, for an episode performed from a keypoint or SMPL-X clip:
    /// drawn beside the robot, in step with it.
    pub human: Option<signbot::motion::keypoints::KeypointClip>,
}

impl Default for PageOptions {
    /// No title, text, gloss or human; the ghost drawn.
    fn default() -> Self {
        Self {
            title: None,
            text: None,
            glosses: Vec::new(),
            ghost: true,
            human: None,
        }
    }
}

/// A gloss and when it is signed.
#[derive(Debug, Clone, PartialEq)]
pub struct GlossSpan {
    /// Start \[s\], episode time.
    pub start: f64,
    /// End \[s\].
    pub end: f64,
    /// The gloss.
    pub gloss: String,
}

/// A drawn link of the page.
#[derive(Debug, Clone, PartialEq)]
pub struct PageLink {
    /// The link's name.
    pub name: String,
    /// Its colour, sRGB.
    pub colour: [u8; 3],
    /// The link moves with a finger joint (or is the palm the fingers hang on).
    pub hand: bool,
    /// The hand it belongs to, for a hand link.
    pub side: Option<Side>,
    /// The link moves with an arm or wrist joint.
    pub arm: bool,
}

/// An episode page, built and ready to be written.
///
/// # Example
/// ```
/// use signbot::control::episode::Trajectory;
/// use signbot_viz::html::{EpisodePage, PageOptions};
///
/// let spec = signbot_embodiment_linker_hand::right().unwrap();
/// let pose = spec.default_pose().to_vec();
/// let trajectory = Trajectory {
///     dof_names: spec.model().dof_names().map(str::to_owned).collect(),
///     time: vec![0.02, 0.04],
///     q: [pose.clone(), pose.clone()].concat(),
///     q_reference: [pose.clone(), pose].concat(),
///     base_position: vec![0.0; 6],
///     base_orientation_xyzw: [0.0, 0.0, 0.0, 1.0].repeat(2),
///     ..Trajectory::default()
/// };
/// let page = EpisodePage::new(&spec, &trajectory, &PageOptions::default()).unwrap();
/// assert_eq!(page.stored_ticks(), 2);
/// assert!(page.html().starts_with("<!DOCTYPE html>"));
/// let dir = tempfile::tempdir().unwrap();
/// page.write(&dir.path().join("episode.html")).unwrap();
/// ```
#[derive(Debug, Clone)]
pub struct EpisodePage {
    html: String,
    links: Vec<PageLink>,
    stored_ticks: usize,
    step: f64,
    skipped_meshes: usize,
}

impl EpisodePage {
    /// Checks `trajectory` against `spec` and builds the page.
    ///
    /// Errors for a trajectory with no tick, arrays that do not match its sizes, another
    /// robot's DoFs, non-finite times, joint positions, base poses or keypoints, or a
    /// configuration forward kinematics refuses.
    pub fn new(
        spec: &EmbodimentSpec,
        trajectory: &Trajectory,
        options: &PageOptions,
    ) -> Result<Self, VizError> {
        let dims = check(spec, trajectory)?;
        for g in &options.glosses {
            if !(g.start.is_finite() && g.end.is_finite() && g.start <= g.end) {
                return Err(VizError::options(format!(
                    "gloss {:?} from {} s to {} s",
                    g.gloss, g.start, g.end
                )));
            }
        }
        let model = spec.model();
        let ticks = stored_ticks(&trajectory.time);
        let colours = urdf_colours(spec);
        let mut mesh_table = meshes::MeshTable::new(spec);
        let (drawn, skipped_meshes) = drawn_links(spec, &colours, &mut mesh_table);
        let (mesh_data, meshes_left_out) = mesh_table.into_json();

        // Link world poses of each stored tick, of the robot and of its reference.
        let robot_poses = poses(model, trajectory, &ticks, &drawn, false)?;
        let ghost = if options.ghost {
            Some(poses(model, trajectory, &ticks, &drawn, true)?)
        } else {
            None
        };
        let k = dims.keypoints;
        let keypoints_of = |v: &[f64]| -> Vec<f64> {
            ticks
                .iter()
                .flat_map(|&t| v[3 * k * t..3 * k * (t + 1)].iter().copied())
                .collect()
        };
        let keypoints = keypoints_of(&trajectory.keypoints);
        let reference = keypoints_of(&trajectory.reference_keypoints);

        let human = options
            .human
            .as_ref()
            .map(|clip| human::beside_robot(clip, trajectory, &keypoints, &ticks));
        // One position step for everything: the largest coordinate fits 16 bits.
        let positions = robot_poses
            .iter()
            .chain(ghost.iter().flatten())
            .flat_map(|p| p[..3].iter())
            .chain(keypoints.iter())
            .chain(reference.iter())
            .chain(human.iter().flatten().filter(|x| x.is_finite()));
        let largest = positions.fold(0.0f64, |m, x| m.max(x.abs()));
        let step = (largest / 32000.0).max(1e-6);
        // The camera frames the human too (an absent hand's NaN triples left out whole).
        let keypoints_and_human: Vec<f64> = keypoints
            .iter()
            .copied()
            .chain(human.iter().flatten().copied().filter(|x| x.is_finite()))
            .collect();
        let (lo, hi) = bounds(
            robot_poses.iter().map(|p| &p[..3]),
            &keypoints_and_human,
            &reference,
        );

        let figure = tracking_error_figure(spec, trajectory)?;
        let plots: Vec<Value> = figure
            .panels
            .iter()
            .map(|panel| {
                let series: Vec<Value> = panel
                    .series
                    .iter()
                    .filter(|s| s.points.len() == dims.ticks)
                    .map(|s| {
                        let values: Vec<Value> = ticks
                            .iter()
                            .map(|&t| {
                                let v = s.points[t].1;
                                if v.is_finite() {
                                    json!(round(v, 4))
                                } else {
                                    Value::Null
                                }
                            })
                            .collect();
                        json!({
                            "label": s.label,
                            "colour": hex([s.colour.r(), s.colour.g(), s.colour.b()]),
                            "values": values,
                        })
                    })
                    .collect();
                json!({ "title": panel.y_label, "empty": panel.empty_text, "series": series })
            })
            .collect();

        let links: Vec<PageLink> = drawn
            .iter()
            .map(|d| PageLink {
                name: model.links()[d.link].name.clone(),
                colour: d.colour,
                hand: d.hand,
                side: d.side,
                arm: d.arm,
            })
            .collect();
        let title = options
            .title
            .clone()
            .unwrap_or_else(|| format!("{}: episode", spec.name()));
        let data = json!({
            "name": spec.name(),
            "title": title,
            "text": options.text,
            "glosses": options.glosses.iter().map(|g| json!({
                "start": g.start, "end": g.end, "gloss": g.gloss
            })).collect::<Vec<_>>(),
            "floating": model.is_floating(),
            "times": ticks.iter().map(|&t| round(trajectory.time[t], 4)).collect::<Vec<_>>(),
            "step": step,
            "links": drawn.iter().zip(&links).map(|(d, l)| json!({
                "name": l.name,
                "colour": hex(l.colour),
                "hand": l.hand,
                "side": l.side.map(|s| if s == Side::Left { "left" } else { "right" }),
                "arm": l.arm,
                "shapes": d.shapes.iter().map(shape_json).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "poses": encode_poses(&robot_poses, step),
            "ghost": ghost.as_ref().map(|g| encode_poses(g, step)),
            "keypoint_names": trajectory.keypoint_names,
            "keypoints": encode_positions(&keypoints, step),
            "reference_keypoints": encode_positions(&reference, step),
            "bounds": { "lo": lo, "hi": hi },
            "plots": plots,
            "skipped_meshes": skipped_meshes,
            "human": human.as_ref().map(|h| human::json_of(encode_positions(h, step))),
            "meshes": mesh_data,
            "meshes_left_out": meshes_left_out,
        });
        // JSON inside a <script> element must neither close it nor open an HTML comment: every
        // "<" (only ever inside a JSON string) is written "\u003c".
        let data = data.to_string().replace('<', "\\u003c");
        let three_version = THREE_VERSION.lines().next().unwrap_or("three");
        let html = format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta name=\"generator\" content=\"signbot-viz {version}, {three_version}\">\n\
             <title>{title}</title>\n<style>\n{STYLE_CSS}</style>\n\
             <script>\n{ERRORS_JS}</script>\n</head>\n<body data-status=\"loading\">\n\
             <div id=\"errors\" hidden></div>\n\
             <script type=\"application/json\" id=\"episode-data\">{data}</script>\n\
             <script>\n{THREE_JS}\n</script>\n<script>\n{APP_JS}</script>\n</body>\n</html>\n",
            version = env!("CARGO_PKG_VERSION"),
            title = escape_html(&title),
        );
        Ok(Self {
            html,
            links,
            stored_ticks: ticks.len(),
            step,
            skipped_meshes,
        })
    }

    /// The page.
    pub fn html(&self) -> &str {
        &self.html
    }

    /// The links drawn, in the page's order.
    pub fn links(&self) -> &[PageLink] {
        &self.links
    }

    /// The number of ticks the page stores (at most [`MAX_STORED_TICKS`], at most
    /// [`MAX_STORED_RATE`] per second).
    pub fn stored_ticks(&self) -> usize {
        self.stored_ticks
    }

    /// The quantization step of positions \[m\].
    pub fn position_step(&self) -> f64 {
        self.step
    }

    /// The mesh shapes left out (not found, unreadable, or over the page's budget).
    pub fn skipped_meshes(&self) -> usize {
        self.skipped_meshes
    }

    /// Writes the page to `path`, atomically (following [`signbot::fs`]'s output policy).
    pub fn write(&self, path: &Path) -> Result<(), VizError> {
        signbot::fs::write_atomically(path, self.html.as_bytes()).map_err(|e| VizError::io(path, e))
    }
}

/// Builds the page of an episode and writes it to `path` (atomically: on any error nothing is
/// written).
pub fn write_episode_page(
    spec: &EmbodimentSpec,
    trajectory: &Trajectory,
    options: &PageOptions,
    path: &Path,
) -> Result<EpisodePage, VizError> {
    let page = EpisodePage::new(spec, trajectory, options)?;
    page.write(path)?;
    Ok(page)
}

/// The ticks the page stores: at most [`MAX_STORED_RATE`] per second, then at most
/// [`MAX_STORED_TICKS`] evenly; the first and last always.
fn stored_ticks(time: &[f64]) -> Vec<usize> {
    let last = time.len() - 1;
    let mut kept = vec![0];
    for (i, &t) in time.iter().enumerate().skip(1) {
        if i == last || t - time[*kept.last().unwrap_or(&0)] >= 1.0 / MAX_STORED_RATE - 1e-9 {
            kept.push(i);
        }
    }
    if kept.len() > MAX_STORED_TICKS {
        let n = kept.len();
        kept = (0..MAX_STORED_TICKS)
            .map(|j| kept[j * (n - 1) / (MAX_STORED_TICKS - 1)])
            .collect();
    }
    kept
}

#[derive(Debug, Clone)]
struct DrawnLink {
    link: usize,
    shapes: Vec<Shape>,
    colour: [u8; 3],
    hand: bool,
    side: Option<Side>,
    arm: bool,
}

/// The URDF's material colours, per link name and visual index (sRGB, alpha dropped).
fn urdf_colours(spec: &EmbodimentSpec) -> std::collections::HashMap<(String, usize), [u8; 3]> {
    let mut out = std::collections::HashMap::new();
    // The model was built from this text, so it parses; without it, group colours are used.
    let Ok(robot) = urdf_rs::read_from_string(spec.urdf()) else {
        return out;
    };
    let named: std::collections::HashMap<&str, [f64; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), c.rgba.0)))
        .collect();
    for link in &robot.links {
        for (i, v) in link.visual.iter().enumerate() {
            let rgba = v.material.as_ref().and_then(|m| {
                m.color
                    .as_ref()
                    .map(|c| c.rgba.0)
                    .or_else(|| named.get(m.name.as_str()).copied())
            });
            if let Some(c) = rgba {
                let byte = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
                out.insert((link.name.clone(), i), [byte(c[0]), byte(c[1]), byte(c[2])]);
            }
        }
    }
    out
}

/// The colour of a link without a material: by the group of the joint that moves it.
fn group_colour(group: Option<JointGroup>) -> [u8; 3] {
    match group {
        Some(JointGroup::Legs) => [96, 108, 118],
        Some(JointGroup::Wheels) => [60, 64, 70],
        Some(JointGroup::LeftArm | JointGroup::RightArm) => [52, 120, 200],
        Some(JointGroup::LeftWrist | JointGroup::RightWrist) => [40, 150, 170],
        Some(JointGroup::LeftHand | JointGroup::RightHand) => [230, 140, 50],
        _ => [150, 156, 166],
    }
}

/// The links with something to draw, their shapes, colours and roles; and the number of mesh
/// shapes left out.
fn drawn_links(
    spec: &EmbodimentSpec,
    colours: &std::collections::HashMap<(String, usize), [u8; 3]>,
    meshes: &mut meshes::MeshTable,
) -> (Vec<DrawnLink>, usize) {
    let model = spec.model();
    // The group of the nearest moving joint at or above each link.
    let groups = spec.group_of_dof();
    let group_of_link = |mut link: usize| -> Option<JointGroup> {
        loop {
            let j = model.links()[link].parent_joint?;
            let joint = &model.joints()[j];
            let dof = joint.dof.or_else(|| {
                joint
                    .mimic
                    .as_ref()
                    .and_then(|m| model.joints()[m.source].dof)
            });
            if let Some(d) = dof {
                return groups.get(d).copied();
            }
            link = joint.parent_link;
        }
    };
    let is_hand =
        |g: Option<JointGroup>| matches!(g, Some(JointGroup::LeftHand | JointGroup::RightHand));
    // The rigid body a finger hangs on (the palm, with every link fixed to it) counts as hand.
    // It takes the side of its fingers.
    let mut palm_body: Vec<Option<JointGroup>> = vec![None; model.bodies().len()];
    for j in model.joints() {
        let child = group_of_link(j.child_link);
        if is_hand(child) && !is_hand(group_of_link(j.parent_link)) {
            palm_body[model.links()[j.parent_link].body] = child;
        }
    }
    let palm: Vec<Option<JointGroup>> = model.links().iter().map(|l| palm_body[l.body]).collect();
    let mut skipped = 0;
    let mut drawn = Vec::new();
    for (i, link) in model.links().iter().enumerate() {
        let (shapes, visual) = if link.visuals.is_empty() {
            (&link.collisions, false)
        } else {
            (&link.visuals, true)
        };
        let group = group_of_link(i);
        let mut colour = None;
        let mut kept = Vec::new();
        for (s, shape) in shapes.iter().enumerate() {
            let mut shape = shape.clone();
            if let Geometry::Mesh { filename, .. } = &shape.geometry {
                match meshes.add(&link.name, filename) {
                    // The table's index stands in the filename's place in the page.
                    Some(i) => {
                        if let Geometry::Mesh { filename, .. } = &mut shape.geometry {
                            *filename = i.to_string();
                        }
                    }
                    None => {
                        skipped += 1;
                        continue;
                    }
                }
            }
            if visual && colour.is_none() {
                colour = colours.get(&(link.name.clone(), s)).copied();
            }
            kept.push(shape);
        }
        if kept.is_empty() {
            continue;
        }
        let hand_group = if is_hand(group) { group } else { palm[i] };
        drawn.push(DrawnLink {
            link: i,
            shapes: kept,
            colour: colour.unwrap_or_else(|| group_colour(hand_group.or(group))),
            hand: hand_group.is_some(),
            side: match hand_group {
                Some(JointGroup::LeftHand) => Some(Side::Left),
                Some(JointGroup::RightHand) => Some(Side::Right),
                _ => None,
            },
            arm: matches!(
                group,
                Some(
                    JointGroup::LeftArm
                        | JointGroup::RightArm
                        | JointGroup::LeftWrist
                        | JointGroup::RightWrist
                )
            ),
        });
    }
    (drawn, skipped)
}

/// World poses `[x, y, z, qx, qy, qz, qw]` of the drawn links at the stored ticks
/// (`ticks × links`), of the robot or (`reference`) of its reference joint positions on the
/// robot's base pose; a NaN reference joint position takes the robot's.
fn poses(
    model: &RobotModel,
    trajectory: &Trajectory,
    ticks: &[usize],
    drawn: &[DrawnLink],
    reference: bool,
) -> Result<Vec<[f64; 7]>, VizError> {
    let (nq, off, dof) = (model.nq(), model.q_offset(), model.dof());
    let mut data = model.data();
    let mut q = vec![0.0; nq];
    let mut out = Vec::with_capacity(ticks.len() * drawn.len());
    for &tick in ticks {
        if model.is_floating() {
            q[..3].copy_from_slice(&trajectory.base_position[3 * tick..3 * tick + 3]);
            let quat = &trajectory.base_orientation_xyzw[4 * tick..4 * tick + 4];
            let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
            for (d, s) in q[3..7].iter_mut().zip(quat) {
                *d = s / n;
            }
        }
        let row = dof * tick..dof * (tick + 1);
        for (i, (&a, &r)) in trajectory.q[row.clone()]
            .iter()
            .zip(&trajectory.q_reference[row])
            .enumerate()
        {
            q[off + i] = if reference && r.is_finite() { r } else { a };
        }
        forward_kinematics(model, &mut data, &q).map_err(|e| VizError::Kinematics {
            tick,
            detail: e.to_string(),
        })?;
        for d in drawn {
            let pose = link_pose(model, &data, d.link);
            let p = pose.translation;
            let r = quaternion(&pose.rotation);
            out.push([p.x, p.y, p.z, r[0], r[1], r[2], r[3]]);
        }
    }
    Ok(out)
}

/// A rotation matrix as a unit quaternion **xyzw** with w ≥ 0.
fn quaternion(m: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_matrix(m);
    let [x, y, z, w] = signbot::rotation::quat_to_xyzw(&q);
    if w < 0.0 {
        [-x, -y, -z, -w]
    } else {
        [x, y, z, w]
    }
}

fn bounds<'a>(
    links: impl Iterator<Item = &'a [f64]>,
    keypoints: &'a [f64],
    reference: &'a [f64],
) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let points = links
        .chain(keypoints.chunks_exact(3))
        .chain(reference.chunks_exact(3));
    for p in points {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (lo.map(|x| round(x, 4)), hi.map(|x| round(x, 4)))
}

fn shape_json(s: &Shape) -> Value {
    let p = s.origin.translation;
    let origin = [p.x, p.y, p.z].map(|x| round(x, 6));
    let q = quaternion(&s.origin.rotation).map(|x| round(x, 6));
    let geometry = match &s.geometry {
        Geometry::Box { size } => json!({ "kind": "box", "size": [size.x, size.y, size.z] }),
        Geometry::Cylinder { radius, length } => {
            json!({ "kind": "cylinder", "radius": radius, "length": length })
        }
        Geometry::Capsule { radius, length } => {
            json!({ "kind": "capsule", "radius": radius, "length": length })
        }
        Geometry::Sphere { radius } => json!({ "kind": "sphere", "radius": radius }),
        // `drawn_links` put the mesh's index in the page's table in the filename's place.
        Geometry::Mesh { filename, scale } => json!({
            "kind": "mesh",
            "mesh": filename.parse::<usize>().unwrap_or(usize::MAX),
            "scale": [scale.x, scale.y, scale.z],
        }),
    };
    json!({ "geometry": geometry, "origin": origin, "quat_xyzw": q })
}

fn quantize(x: f64, step: f64) -> i16 {
    (x / step).round().clamp(-32767.0, 32767.0) as i16
}

fn encode_poses(poses: &[[f64; 7]], step: f64) -> String {
    let mut bytes = Vec::with_capacity(poses.len() * 14);
    for p in poses {
        for (i, &x) in p.iter().enumerate() {
            let v = if i < 3 {
                quantize(x, step)
            } else {
                quantize(x, 1.0 / 32767.0)
            };
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    base64(&bytes)
}

/// Positions as int16 multiples of `step`; a NaN (an absent hand) as `i16::MIN`.
fn encode_positions(v: &[f64], step: f64) -> String {
    let bytes: Vec<u8> = v
        .iter()
        .flat_map(|&x| {
            if x.is_nan() {
                i16::MIN
            } else {
                quantize(x, step)
            }
            .to_le_bytes()
        })
        .collect();
    base64(&bytes)
}

fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(char::from(ALPHABET[(n >> (18 - 6 * i)) as usize & 63]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn round(x: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    (x * f).round() / f
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod browser_tests;
mod human;
mod meshes;
#[cfg(test)]
mod tests;
