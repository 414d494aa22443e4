//! pose-format keypoints → a [`KeypointClip`] in the signer frame ([`read_keypoint_clip`]).

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use signbot_core::motion::keypoints::{
    hanging_arms_body, BodyPoint, KeypointClip, KeypointClipError, KeypointScale, BODY_POINT_COUNT,
    NOMINAL_SHOULDER_WIDTH,
};
use signbot_core::motion::skeleton::{HumanSkeleton, HAND_KEYPOINT_COUNT};
use signbot_core::side::Side;

use super::pose::PoseKeypoints;
use super::MotionError;

/// Options of the conversion.
#[derive(Debug, Clone, PartialEq)]
pub struct KeypointOptions {
    /// The longest gap \[s\] in a hand's track that is filled by interpolation (default 0.2 s:
    /// about one frame of MediaPipe dropping a fast-moving hand at 25 fps, times five).
    pub max_gap_seconds: f64,
    /// Which person of a multi-person file (default 0).
    pub person: usize,
}

impl Default for KeypointOptions {
    fn default() -> Self {
        Self {
            max_gap_seconds: 0.2,
            person: 0,
        }
    }
}

/// What the conversion did beyond reading: filled gaps, estimated points.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct KeypointRepairs {
    /// Human-readable notes, one per repair (e.g. "left elbow never seen: placed by the built-in
    /// skeleton's proportions").
    pub notes: Vec<String>,
}

/// The names of one layout's components and points.
struct Layout {
    name: &'static str,
    body: &'static str,
    world: Option<&'static str>,
    hands: [&'static str; 2],
    /// Hand point names in MediaPipe order; `None` = by index.
    hand_points: Option<[&'static str; HAND_KEYPOINT_COUNT]>,
    face: &'static str,
    chin: &'static str,
    /// Body point names in [`BodyPoint`] order, without the chin.
    body_points: [&'static str; BODY_POINT_COUNT - 1],
    /// Whether z is MediaPipe's normalized depth (pixels = z × width).
    z_normalized: bool,
}

const MEDIAPIPE: Layout = Layout {
    name: "MediaPipe holistic",
    body: "POSE_LANDMARKS",
    world: Some("POSE_WORLD_LANDMARKS"),
    hands: ["LEFT_HAND_LANDMARKS", "RIGHT_HAND_LANDMARKS"],
    hand_points: Some([
        "WRIST",
        "THUMB_CMC",
        "THUMB_MCP",
        "THUMB_IP",
        "THUMB_TIP",
        "INDEX_FINGER_MCP",
        "INDEX_FINGER_PIP",
        "INDEX_FINGER_DIP",
        "INDEX_FINGER_TIP",
        "MIDDLE_FINGER_MCP",
        "MIDDLE_FINGER_PIP",
        "MIDDLE_FINGER_DIP",
        "MIDDLE_FINGER_TIP",
        "RING_FINGER_MCP",
        "RING_FINGER_PIP",
        "RING_FINGER_DIP",
        "RING_FINGER_TIP",
        "PINKY_MCP",
        "PINKY_PIP",
        "PINKY_DIP",
        "PINKY_TIP",
    ]),
    face: "FACE_LANDMARKS",
    chin: "152",
    body_points: [
        "LEFT_SHOULDER",
        "RIGHT_SHOULDER",
        "LEFT_ELBOW",
        "RIGHT_ELBOW",
        "LEFT_WRIST",
        "RIGHT_WRIST",
        "LEFT_HIP",
        "RIGHT_HIP",
    ],
    z_normalized: true,
};

const OPENPOSE: Layout = Layout {
    name: "OpenPose",
    body: "pose_keypoints_2d",
    world: None,
    hands: ["hand_left_keypoints_2d", "hand_right_keypoints_2d"],
    hand_points: None,
    face: "face_keypoints_2d",
    chin: "FB_8",
    body_points: [
        "LShoulder",
        "RShoulder",
        "LElbow",
        "RElbow",
        "LWrist",
        "RWrist",
        "LHip",
        "RHip",
    ],
    z_normalized: false,
};

/// Camera axes (x right, y down, z away) → signer frame (x towards the camera, y the signer's
/// left, z up): `p_signer = R p_camera`.
fn camera_to_signer() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0)
}

/// One point track: per frame the camera-axis coordinates, `None` when masked.
type Track = Vec<Option<Vector3<f64>>>;

impl PoseKeypoints {
    /// The file as a keypoint clip, with what was repaired (`file` names the source in errors).
    /// How layouts, coordinates, scale and gaps are handled: [`read_keypoint_clip`].
    pub fn to_keypoint_clip(
        &self,
        options: &KeypointOptions,
        file: &Path,
    ) -> Result<(KeypointClip, KeypointRepairs), MotionError> {
        convert(self, options, file)
    }
}

/// Reads a `.pose` file as a keypoint clip with the default options.
///
/// Two layouts are known, by component name:
///
/// | layout | body | hands | chin | world |
/// |---|---|---|---|---|
/// | MediaPipe holistic | `POSE_LANDMARKS` (`LEFT_SHOULDER`, …) | `LEFT_HAND_LANDMARKS`, `RIGHT_HAND_LANDMARKS` (`WRIST`, `THUMB_CMC`, …) | `FACE_LANDMARKS` point `152` | `POSE_WORLD_LANDMARKS` |
/// | OpenPose (BODY_25 / COCO) | `pose_keypoints_2d` (`LShoulder`, …) | `hand_left_keypoints_2d`, `hand_right_keypoints_2d` (21 points in OpenPose order) | `face_keypoints_2d` point `FB_8` | — |
///
/// **Coordinates.** Image components hold x, y in pixels (x right, y down) and, for MediaPipe, z
/// as MediaPipe's normalized depth (pose-format's `holistic.py` multiplies x and y by the frame
/// size but not z), so depth in pixels is `z × width`. World landmarks hold `x × width`,
/// `y × height` and z in metres (the same conversion). The camera looks at the signer, so the
/// signer frame is `x = −z_cam` (towards the camera), `y = x_cam` (the signer's left is the
/// image's right), `z = −y_cam`.
///
/// The chin (a face landmark) is placed from its image position relative to the shoulders, at
/// the shoulders' depth: each MediaPipe component's depth has its own origin.
///
/// **Scale.** With world landmarks the body is metric and the hands (image only) are scaled by
/// the ratio of the world to the image shoulder width (medians over the clip); without them
/// everything is scaled so that the median shoulder width is
/// [`NOMINAL_SHOULDER_WIDTH`]. Each hand is placed at the body's wrist.
///
/// Each hand's depth is rescaled per frame so that its bones keep their lengths (MediaPipe's hand
/// depth scale varies from frame to frame; see `constrain_hand_depth`).
///
/// A hand whose palm is longer in the image than the shoulders are wide, or one with a bone more
/// than twice its length after the depth scaling, is an estimator failure: that frame's hand is
/// dropped (and may be filled as a gap).
///
/// **Gaps.** A body point masked in some frames is interpolated (held at the ends); one that is
/// never seen is placed where the built-in skeleton's proportions put it (a repair the clip
/// reports); shoulders that are never seen are refused. A hand counts as seen in a frame when all
/// 21 points are unmasked; gaps of up to [`KeypointOptions::max_gap_seconds`] between seen frames
/// are interpolated, longer ones stay absent. A clip with fewer than two frames or no hand in any
/// frame is refused.
pub fn read_keypoint_clip(path: impl AsRef<Path>) -> Result<KeypointClip, MotionError> {
    let path = path.as_ref();
    let pose = PoseKeypoints::read(path)?;
    Ok(pose.to_keypoint_clip(&KeypointOptions::default(), path)?.0)
}

fn clip_error(file: &Path, e: KeypointClipError) -> MotionError {
    MotionError::unsupported(file, "keypoint clip", e.to_string())
}

/// One file being converted: its layout, the person, and how to read a point track.
struct Reader<'a> {
    pose: &'a PoseKeypoints,
    layout: &'static Layout,
    person: usize,
    file: &'a Path,
    depth: bool,
    /// Pixels per unit of each stored image coordinate (x, y, z).
    pixels: [f64; 3],
    to_signer: Matrix3<f64>,
}

/// The body of a clip: `frames × BODY_POINT_COUNT × 3` in the signer frame, and the scale.
struct Body {
    values: Vec<f64>,
    metres_per_pixel: f64,
    image_shoulder_width: f64,
    scale: KeypointScale,
}

impl Reader<'_> {
    fn frames(&self) -> usize {
        self.pose.frames
    }

    fn has(&self, component: &str) -> bool {
        self.pose
            .header
            .components
            .iter()
            .any(|c| c.name == component)
    }

    fn point(&self, component: &str, name: &str) -> Option<usize> {
        self.pose.header.point_index(component, name)
    }

    /// A point's track in the stored axes, each coordinate multiplied by `scale`.
    fn track(&self, index: usize, scale: [f64; 3]) -> Track {
        (0..self.frames())
            .map(|f| {
                self.pose.point(f, self.person, index).map(|p| {
                    let z = if self.depth { f64::from(p[2]) } else { 0.0 };
                    Vector3::new(
                        f64::from(p[0]) * scale[0],
                        f64::from(p[1]) * scale[1],
                        z * scale[2],
                    )
                })
            })
            .collect()
    }

    /// The layout's body points (without the chin) of a component.
    fn named(&self, component: &str, scale: [f64; 3]) -> Vec<Option<Track>> {
        self.layout
            .body_points
            .iter()
            .map(|n| self.point(component, n).map(|i| self.track(i, scale)))
            .collect()
    }

    fn refuse(&self, detail: impl Into<String>) -> MotionError {
        MotionError::unsupported(self.file, "keypoint clip", detail)
    }

    /// The body: world landmarks when there are any (metric), else the image scaled to the
    /// nominal shoulder width; gaps filled; the chin from the face; never-seen points placed by
    /// the built-in skeleton's proportions.
    fn body(&self, repairs: &mut KeypointRepairs) -> Result<Body, MotionError> {
        let (width, height) = (
            f64::from(self.pose.header.width.max(1)),
            f64::from(self.pose.header.height.max(1)),
        );
        let image_body = self.named(self.layout.body, self.pixels);
        let image_width = median_shoulder_width(&image_body, false).ok_or_else(|| {
            self.refuse(format!(
                "no frame shows both shoulders ({} layout)",
                self.layout.name
            ))
        })?;
        let world = self
            .layout
            .world
            .filter(|w| self.has(w))
            .map(|w| self.named(w, [1.0 / width, 1.0 / height, 1.0]))
            .and_then(|w| median_shoulder_width(&w, true).map(|m| (w, m)));
        let (metres_per_pixel, body, scale) = match world {
            Some((world, metres)) if metres > 0.0 => {
                (metres / image_width, world, KeypointScale::Metric)
            }
            _ => {
                let m = NOMINAL_SHOULDER_WIDTH / image_width;
                let scaled = image_body
                    .iter()
                    .map(|t| {
                        t.as_ref()
                            .map(|t| t.iter().map(|p| p.map(|p| p * m)).collect())
                    })
                    .collect();
                (m, scaled, KeypointScale::ShoulderWidth)
            }
        };
        // Filled tracks in the signer frame, the chin first.
        let mut filled: Vec<Option<Vec<Vector3<f64>>>> = vec![None];
        for (k, t) in body.iter().enumerate() {
            let filled_track = t.as_deref().and_then(fill_all).map(|(values, gaps)| {
                if gaps > 0 {
                    let name = BodyPoint::ALL[k + 1].name();
                    repairs
                        .notes
                        .push(format!("{name}: {gaps} masked frame(s) interpolated"));
                }
                values.into_iter().map(|p| self.to_signer * p).collect()
            });
            filled.push(filled_track);
        }
        let (Some(left), Some(right)) = (filled[1].clone(), filled[2].clone()) else {
            return Err(self.refuse("a shoulder is in no frame"));
        };
        filled[0] = self.chin(&image_body, metres_per_pixel).map(|chin| {
            (0..self.frames())
                .map(|f| 0.5 * (left[f] + right[f]) + chin[f])
                .collect()
        });
        let values = self.assemble_body(&filled, &left, &right, repairs)?;
        Ok(Body {
            values,
            metres_per_pixel,
            image_shoulder_width: image_width,
            scale,
        })
    }

    /// The chin relative to the shoulders' midpoint in the signer frame \[m\], per frame: the
    /// face landmark's image position relative to the image shoulders, in the image plane only
    /// (each MediaPipe component's depth has its own origin, so the chin takes the shoulders').
    fn chin(
        &self,
        image_body: &[Option<Track>],
        metres_per_pixel: f64,
    ) -> Option<Vec<Vector3<f64>>> {
        let chin = self.track(self.point(self.layout.face, self.layout.chin)?, self.pixels);
        let relative: Track = (0..self.frames())
            .map(|f| {
                let mid = 0.5 * (image_body[0].as_ref()?[f]? + image_body[1].as_ref()?[f]?);
                let d = chin[f]? - mid;
                Some(self.to_signer * (Vector3::new(d.x, d.y, 0.0) * metres_per_pixel))
            })
            .collect();
        fill_all(&relative).map(|(values, _)| values)
    }

    /// The body values, frame by frame; points never seen placed by the built-in skeleton's
    /// proportions (arms hanging) scaled by the frame's shoulder width.
    fn assemble_body(
        &self,
        filled: &[Option<Vec<Vector3<f64>>>],
        left: &[Vector3<f64>],
        right: &[Vector3<f64>],
        repairs: &mut KeypointRepairs,
    ) -> Result<Vec<f64>, MotionError> {
        let rest =
            hanging_arms_body(&HumanSkeleton::default()).map_err(|e| clip_error(self.file, e))?;
        let rest_width =
            (rest[BodyPoint::LeftShoulder.index()] - rest[BodyPoint::RightShoulder.index()]).norm();
        for (k, track) in filled.iter().enumerate() {
            if track.is_none() {
                repairs.notes.push(format!(
                    "{}: in no frame, placed by the built-in skeleton's proportions",
                    BodyPoint::ALL[k].name()
                ));
            }
        }
        let mut values = Vec::with_capacity(self.frames() * BODY_POINT_COUNT * 3);
        for f in 0..self.frames() {
            let centre = 0.5 * (left[f] + right[f]);
            let ratio = (left[f] - right[f]).norm() / rest_width.max(1e-9);
            for (k, track) in filled.iter().enumerate() {
                let p = match track {
                    Some(t) => t[f],
                    None => centre + rest[k] * ratio,
                };
                values.extend(p.iter());
            }
        }
        Ok(values)
    }

    /// The global indices of a hand component's 21 points in MediaPipe order.
    fn hand_indices(&self, component: &str) -> Option<Vec<usize>> {
        match self.layout.hand_points {
            Some(names) => names.iter().map(|n| self.point(component, n)).collect(),
            None => {
                let c = self
                    .pose
                    .header
                    .components
                    .iter()
                    .find(|c| c.name == component)?;
                let base = point_base(self.pose, component)?;
                (c.points.len() == HAND_KEYPOINT_COUNT)
                    .then(|| (base..base + HAND_KEYPOINT_COUNT).collect())
            }
        }
    }

    /// One hand per frame relative to its wrist in the signer frame \[m\], `None` when unseen.
    fn hand(
        &self,
        side: Side,
        body: &Body,
        max_gap: usize,
        repairs: &mut KeypointRepairs,
    ) -> Vec<Option<[Vector3<f64>; HAND_KEYPOINT_COUNT]>> {
        let component = self.layout.hands[side.index()];
        let side_name = if side == Side::Left { "left" } else { "right" };
        let mut seen = vec![None; self.frames()];
        let mut implausible = 0;
        if let Some(indices) = self.hand_indices(component) {
            let tracks: Vec<Track> = indices
                .iter()
                .map(|&i| self.track(i, self.pixels))
                .collect();
            for (f, slot) in seen.iter_mut().enumerate() {
                let Some(points) = tracks.iter().map(|t| t[f]).collect::<Option<Vec<_>>>() else {
                    continue;
                };
                let wrist = points[0];
                // A palm (wrist → middle knuckle, about a quarter of the shoulder width) that
                // is longer in the image than the shoulders are wide is an estimator failure.
                if (points[9] - wrist).xy().norm() > body.image_shoulder_width {
                    implausible += 1;
                    continue;
                }
                *slot = Some(std::array::from_fn(|k| {
                    self.to_signer * ((points[k] - wrist) * body.metres_per_pixel)
                }));
            }
        }
        if implausible > 0 {
            repairs.notes.push(format!(
                "{side_name} hand: {implausible} frame(s) dropped, the palm longer than the \
                 shoulders are wide"
            ));
        }
        let mut lost = if self.depth {
            constrain_hand_depth(&mut seen)
        } else {
            0
        };
        // An adult hand reaches about 0.2 m from the wrist, some 0.55 shoulder widths (a hand
        // nearer the camera than the shoulders looks larger): a landmark more than 1.2 shoulder
        // widths away is on something else.
        let reach = 1.2 * body.image_shoulder_width * body.metres_per_pixel;
        for slot in seen.iter_mut() {
            if slot.is_some_and(|h| h.iter().any(|p| p.norm() > reach)) {
                *slot = None;
                lost += 1;
            }
        }
        if lost > 0 {
            repairs.notes.push(format!(
                "{side_name} hand: {lost} frame(s) dropped, not the shape of a hand"
            ));
        }
        let gaps = fill_hand_gaps(&mut seen, max_gap);
        if gaps > 0 {
            repairs.notes.push(format!(
                "{side_name} hand: {gaps} frame(s) in short gaps interpolated"
            ));
        }
        seen
    }
}

fn convert(
    pose: &PoseKeypoints,
    options: &KeypointOptions,
    file: &Path,
) -> Result<(KeypointClip, KeypointRepairs), MotionError> {
    let header = &pose.header;
    let layout = [&MEDIAPIPE, &OPENPOSE]
        .into_iter()
        .find(|l| header.components.iter().any(|c| c.name == l.body))
        .ok_or_else(|| {
            let names: Vec<&str> = header.components.iter().map(|c| c.name.as_str()).collect();
            MotionError::unsupported(
                file,
                "keypoint layout",
                format!(
                    "components {names:?}: expected MediaPipe holistic (POSE_LANDMARKS, \
                     LEFT_HAND_LANDMARKS, RIGHT_HAND_LANDMARKS, …) or OpenPose \
                     (pose_keypoints_2d, hand_left_keypoints_2d, …)"
                ),
            )
        })?;
    if pose.people == 0 || options.person >= pose.people {
        return Err(MotionError::unsupported(
            file,
            "person",
            format!(
                "person {} asked for, the file has {} per frame",
                options.person, pose.people
            ),
        ));
    }
    if pose.frames < 2 {
        return Err(clip_error(
            file,
            KeypointClipError::TooShort {
                frames: pose.frames,
            },
        ));
    }
    let width = f64::from(header.width.max(1));
    let reader = Reader {
        pose,
        layout,
        person: options.person,
        file,
        depth: pose.dims >= 3,
        pixels: [1.0, 1.0, if layout.z_normalized { width } else { 1.0 }],
        to_signer: camera_to_signer(),
    };
    let mut repairs = KeypointRepairs::default();
    let body = reader.body(&mut repairs)?;
    let max_gap = (options.max_gap_seconds * f64::from(pose.fps))
        .floor()
        .max(0.0) as usize;
    let frames = pose.frames;
    let mut hands = [Vec::new(), Vec::new()];
    let mut present = [Vec::new(), Vec::new()];
    for (s, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let wrist = BodyPoint::wrist(side).index();
        // Each hand at the body's wrist.
        for (f, hand) in reader
            .hand(side, &body, max_gap, &mut repairs)
            .iter()
            .enumerate()
        {
            let i = (f * BODY_POINT_COUNT + wrist) * 3;
            let at = Vector3::new(body.values[i], body.values[i + 1], body.values[i + 2]);
            match hand {
                Some(points) => points.iter().for_each(|p| hands[s].extend((at + p).iter())),
                None => hands[s].extend(std::iter::repeat_n(0.0, HAND_KEYPOINT_COUNT * 3)),
            }
            present[s].push(hand.is_some());
        }
        debug_assert_eq!(present[s].len(), frames);
    }
    if !reader.depth {
        repairs
            .notes
            .push("2-D file: no depth, every point lies in the image plane (x = 0)".into());
    }
    let mut clip = KeypointClip {
        fps: f64::from(pose.fps),
        body: body.values,
        hands,
        hand_present: present,
        scale: body.scale,
        depth: reader.depth,
        text: None,
    };
    clip.centre_on_shoulders();
    clip.validate().map_err(|e| clip_error(file, e))?;
    Ok((clip, repairs))
}

/// The global index of a component's first point.
fn point_base(pose: &PoseKeypoints, component: &str) -> Option<usize> {
    let mut base = 0;
    for c in &pose.header.components {
        if c.name == component {
            return Some(base);
        }
        base += c.points.len();
    }
    None
}

/// The median over frames of the shoulder distance (3-D when `depth`, else in the image plane)
/// from the first two tracks (left, right shoulder); `None` when no frame has both.
fn median_shoulder_width(body: &[Option<Track>], depth: bool) -> Option<f64> {
    let (l, r) = (body.first()?.as_ref()?, body.get(1)?.as_ref()?);
    let mut widths: Vec<f64> = l
        .iter()
        .zip(r)
        .filter_map(|(a, b)| {
            let d = (*a)? - (*b)?;
            Some(if depth { d.norm() } else { d.xy().norm() })
        })
        .filter(|w| w.is_finite() && *w > 0.0)
        .collect();
    if widths.is_empty() {
        return None;
    }
    widths.sort_by(f64::total_cmp);
    Some(widths[widths.len() / 2])
}

/// A track with every masked frame filled: interpolated between seen frames, held before the
/// first and after the last; with the number of filled frames. `None` when never seen.
fn fill_all(track: &[Option<Vector3<f64>>]) -> Option<(Vec<Vector3<f64>>, usize)> {
    let seen: Vec<usize> = (0..track.len()).filter(|&f| track[f].is_some()).collect();
    let (&first, &last) = (seen.first()?, seen.last()?);
    let mut out = Vec::with_capacity(track.len());
    let mut gaps = 0;
    let mut prev = first;
    for f in 0..track.len() {
        match track[f] {
            Some(p) => {
                prev = f;
                out.push(p);
            }
            None => {
                gaps += 1;
                if f < first {
                    out.push(track[first].expect("seen"));
                } else if f > last {
                    out.push(track[last].expect("seen"));
                } else {
                    let next = seen[seen.partition_point(|&s| s < f)];
                    let t = (f - prev) as f64 / (next - prev) as f64;
                    out.push(
                        track[prev].expect("seen") * (1.0 - t) + track[next].expect("seen") * t,
                    );
                }
            }
        }
    }
    Some((out, gaps))
}

/// The 20 bones of the MediaPipe hand (parent, child landmark).
#[rustfmt::skip]
const HAND_BONES: [(usize, usize); 20] = [
    (0, 1), (1, 2), (2, 3), (3, 4),
    (0, 5), (5, 6), (6, 7), (7, 8),
    (0, 9), (9, 10), (10, 11), (11, 12),
    (0, 13), (13, 14), (14, 15), (15, 16),
    (0, 17), (17, 18), (18, 19), (19, 20),
];

/// MediaPipe's hand depth (relative to the wrist) is weakly estimated: its scale against the
/// image plane varies from frame to frame, up to several times the true depth. Bones do not
/// change length, so each frame's depths (x in the signer frame, about the wrist) are scaled by
/// the `k` that best keeps the bones at their lengths `L_b`, each taken as the 90th percentile
/// of the bone's image-plane length over the clip (a bone parallel to the image shows its whole
/// length): `k²` minimises `Σ_b (p_b² + k² d_b² − L_b²)²` for image-plane lengths `p_b` and depths
/// `d_b`, so `k² = Σ d_b² (L_b² − p_b²) / Σ d_b⁴` (at least 0). The usual bone-length constraint
/// of lifting 2-D keypoints to 3-D; with twenty bones it stays well conditioned, and the scaled
/// depths stay within the bones' lengths however small the measured ones are.
///
/// Returns the frames dropped because a bone stays more than twice its length after the
/// scaling: no hand looks like that, the estimator lost it.
fn constrain_hand_depth(hand: &mut [Option<[Vector3<f64>; HAND_KEYPOINT_COUNT]>]) -> usize {
    let plane = |v: &Vector3<f64>| v.yz().norm();
    let mut full = [0.0; HAND_BONES.len()];
    for (b, &(i, j)) in HAND_BONES.iter().enumerate() {
        let mut lengths: Vec<f64> = hand
            .iter()
            .flatten()
            .map(|h| plane(&(h[j] - h[i])))
            .filter(|l| l.is_finite())
            .collect();
        if lengths.is_empty() {
            return 0;
        }
        lengths.sort_by(f64::total_cmp);
        full[b] = lengths[(lengths.len() * 9 / 10).min(lengths.len() - 1)];
    }
    let mut dropped = 0;
    for slot in hand.iter_mut() {
        let Some(h) = slot.as_mut() else {
            continue;
        };
        let (mut numerator, mut denominator) = (0.0, 0.0);
        for (b, &(i, j)) in HAND_BONES.iter().enumerate() {
            let bone = h[j] - h[i];
            let (p2, d2) = (plane(&bone).powi(2), bone.x * bone.x);
            numerator += d2 * (full[b] * full[b] - p2);
            denominator += d2 * d2;
        }
        if denominator >= 1e-30 {
            let k = (numerator / denominator).max(0.0).sqrt();
            let wrist = h[0];
            for p in h.iter_mut() {
                p.x = wrist.x + (p.x - wrist.x) * k;
            }
        }
        let overlong = HAND_BONES
            .iter()
            .zip(&full)
            .any(|(&(i, j), &l)| (h[j] - h[i]).norm() > 2.0 * l);
        if overlong {
            *slot = None;
            dropped += 1;
        }
    }
    dropped
}

/// Fills gaps of at most `max_gap` frames between two seen frames by interpolating every
/// landmark; returns the number of frames filled.
fn fill_hand_gaps(
    hand: &mut [Option<[Vector3<f64>; HAND_KEYPOINT_COUNT]>],
    max_gap: usize,
) -> usize {
    let mut filled = 0;
    let mut last_seen: Option<usize> = None;
    for f in 0..hand.len() {
        if hand[f].is_none() {
            continue;
        }
        if let Some(a) = last_seen {
            let gap = f - a - 1;
            if gap > 0 && gap <= max_gap {
                let (pa, pb) = (hand[a].expect("seen"), hand[f].expect("seen"));
                for (g, slot) in hand[a + 1..f].iter_mut().enumerate() {
                    let t = (g + 1) as f64 / (f - a) as f64;
                    *slot = Some(std::array::from_fn(|k| pa[k] * (1.0 - t) + pb[k] * t));
                    filled += 1;
                }
            }
        }
        last_seen = Some(f);
    }
    filled
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_to_signer_is_a_rotation_facing_the_camera() {
        let r = camera_to_signer();
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        // Towards the camera (−z_cam) is forward; image right is the signer's left; up is −y.
        assert_eq!(r * Vector3::new(0.0, 0.0, -1.0), Vector3::x());
        assert_eq!(r * Vector3::new(1.0, 0.0, 0.0), Vector3::y());
        assert_eq!(r * Vector3::new(0.0, -1.0, 0.0), Vector3::z());
    }

    #[test]
    fn fill_all_interpolates_and_holds() {
        let v = |x: f64| Some(Vector3::new(x, 0.0, 0.0));
        let (out, gaps) = fill_all(&[None, v(1.0), None, None, v(4.0), None]).unwrap();
        let xs: Vec<f64> = out.iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![1.0, 1.0, 2.0, 3.0, 4.0, 4.0]);
        assert_eq!(gaps, 4);
        assert!(fill_all(&[None, None]).is_none());
    }

    #[test]
    fn depth_scaling_keeps_bones_at_their_length_even_when_a_palm_is_edge_on() {
        // A straight hand along +z (fingers up), 8 cm palm, 2 cm phalanges, seen flat; in the
        // other its depth (x) is a tiny 1e-9 per bone: the old palm-only rule multiplied that by
        // 1e7. The bone rule gives each bone its full 2 cm at most.
        let flat: [Vector3<f64>; HAND_KEYPOINT_COUNT] = std::array::from_fn(|k| {
            let finger = if k == 0 { 0 } else { (k - 1) / 4 };
            let along = if k == 0 { 0 } else { (k - 1) % 4 + 1 };
            let z = if along == 0 {
                0.0
            } else {
                0.06 + 0.02 * along as f64
            };
            Vector3::new(0.0, 0.01 * finger as f64, z)
        });
        let mut tilted = flat;
        for (k, p) in tilted.iter_mut().enumerate() {
            p.x = 1e-9 * k as f64;
            p.z *= 0.5;
        }
        let mut hand = vec![Some(flat), Some(flat), Some(tilted)];
        assert_eq!(constrain_hand_depth(&mut hand), 0);
        let h = hand[2].unwrap();
        for (i, j) in HAND_BONES {
            let length = (h[j] - h[i]).norm();
            assert!(length < 0.1, "bone {i}-{j}: {length}");
        }
        assert_eq!(hand[0].unwrap(), flat, "a flat hand keeps no depth");
    }

    #[test]
    fn hand_gaps_longer_than_the_limit_stay_absent() {
        let h = |x: f64| Some([Vector3::new(x, 0.0, 0.0); HAND_KEYPOINT_COUNT]);
        let mut track = vec![h(0.0), None, h(2.0), None, None, None, h(6.0)];
        assert_eq!(fill_hand_gaps(&mut track, 2), 1);
        assert_eq!(track[1].unwrap()[0].x, 1.0);
        assert!(track[3].is_none() && track[4].is_none() && track[5].is_none());
    }
}
