//! The synthesizer: signs in the notation ([`crate::lexicon`]) → SMPL-X motion at 30 fps, and
//! sentence stitching ([`stitch`]).
//!
//! Per sign:
//! 1. every handshape of the inventory becomes 45 SMPL-X hand joint values per hand (thumbs of
//!    contact handshapes are solved by inverse kinematics on the skeleton);
//! 2. the locations resolve on the skeleton ([`SiteFrame`]; base-hand sites on the posed base
//!    hand), the palm and finger directions give the hand's orientation;
//! 3. the movement segments make a path of the contact point (straight and arc with a
//!    minimum-jerk profile, circles, taps, shakes), of the orientation (slerp, twist, nod) and of
//!    the handshape (interpolated, wiggles), with holds and repetitions;
//! 4. each frame, a damped least-squares IK on the arm (shoulder, elbow, wrist; the SDK's
//!    [`HumanSkeleton`] forward kinematics) puts the wrist where the contact point and the
//!    orientation want it, warm-started from the previous frame;
//! 5. the sign is framed by an onset from the neutral rest pose (arms down, hands relaxed) and an
//!    offset back to it, in joint space; the frames between them are the sign's active span
//!    ([`SignClip::span`]), which the stitcher trims to.
//!
//! The output is in SMPL-X's frame (y up, the body facing +z), root at rest, `trans` zero, hand
//! poses absolute (`flat_hand_mean = true`), betas zero.
//!
//! # Example
//! ```
//! use signbot_cerebral::lexicon::Lexicon;
//! use signbot_cerebral::synth::{SynthOptions, Synthesizer};
//!
//! let lexicon = Lexicon::builtin();
//! let synth = Synthesizer::new(lexicon.clone(), Default::default(), SynthOptions::default()).unwrap();
//! let sign = synth.synthesize(lexicon.lookup_gloss("THANK-YOU").unwrap()).unwrap();
//! assert_eq!(sign.clip.fps, 30.0);
//! let (start, end) = sign.span;
//! assert!(start > 0 && end < sign.clip.frames(), "an onset and an offset frame the sign");
//! assert!(sign.max_position_error < 0.02, "the IK reaches every target within 2 cm");
//! ```

mod hand;
mod ik;
pub(crate) mod math;
mod sites;
pub mod stitch;

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::{SmplxClip, POSE_VALUES};
use signbot::side::Side;
use signbot::spatial::Se3;

pub use hand::HandPose;
pub use sites::SiteFrame;

use crate::error::Error;
use crate::lexicon::{
    Direction, HandConfig, HandPoint, Hands, Lexicon, Location, Motion, Plane, Segment, Sign, Site,
    Target,
};
use hand::{along, hand_point_local, handshape_pose, write_hand, PALMAR};
use ik::{solve, solve_cold, ArmChain, ArmJoints, ArmState, TRACK_MU};
use math::{
    axis_rot, exp, frame_rotation, min_jerk, mirror_point, mirror_rot, mirror_rotvec, quat,
    set_joint, slerp_pose,
};

/// Options of the synthesizer.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthOptions {
    /// Frame rate of the clips \[Hz\].
    pub fps: f64,
    /// The signer's dominant hand.
    pub dominant: Side,
    /// Duration of the onset from the rest pose \[s\] (default 0.4).
    pub onset: f64,
    /// Duration of the offset back to the rest pose \[s\].
    pub offset: f64,
    /// Gap kept between a contact point and a body surface \[m\] (joints have no skin).
    pub clearance: f64,
}

impl Default for SynthOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            dominant: Side::Right,
            onset: 0.4,
            offset: 0.4,
            clearance: 0.008,
        }
    }
}

/// A synthesized sign.
#[derive(Debug, Clone, PartialEq)]
pub struct SignClip {
    /// The sign's gloss.
    pub gloss: String,
    /// The motion: onset, the sign, offset.
    pub clip: SmplxClip,
    /// The active span `[start, end)` in frames (without onset and offset).
    pub span: (usize, usize),
    /// The largest wrist position error of the IK over the span \[m\].
    pub max_position_error: f64,
    /// The largest hand orientation error of the IK over the span \[rad\].
    pub max_orientation_error: f64,
}

/// The state of one hand at an instant: contact point, orientation, handshape.
#[derive(Debug, Clone, Copy)]
struct Key {
    /// Contact point (world) \[m\].
    p: Vector3<f64>,
    /// Hand (wrist joint) rotation, world.
    r: Matrix3<f64>,
    /// Hand joint values.
    hand: HandPose,
    /// Surface normal at the location, when on a surface.
    normal: Option<Vector3<f64>>,
}

#[derive(Debug, Clone)]
enum Piece {
    Hold(Key),
    Segment(Segment, Key, Key),
    Return(Key, Key),
}

#[derive(Debug, Clone)]
struct Timeline {
    pieces: Vec<(f64, Piece)>,
    total: f64,
    /// Start and end of the movement (after the first hold, before the last) \[s\].
    movement: (f64, f64),
    /// Duration of one repetition \[s\].
    cycle: f64,
}

/// The posed base hand: its arm state, hand, and world keypoints.
struct BaseHand {
    state: ArmState,
    hand: HandPose,
    keypoints: [Vector3<f64>; 21],
    rotation: Matrix3<f64>,
    wrist: Vector3<f64>,
    elbow: Vector3<f64>,
    palm_point: Vector3<f64>,
    back_point: Vector3<f64>,
    heel_point: Vector3<f64>,
}

/// Turns signs into SMPL-X clips on one skeleton. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct Synthesizer {
    lexicon: Arc<Lexicon>,
    skeleton: HumanSkeleton,
    options: SynthOptions,
    sites: SiteFrame,
    rest: Vec<f64>,
    hands: HashMap<String, [HandPose; 2]>,
    thumb_residual: f64,
}

fn other(side: Side) -> Side {
    match side {
        Side::Left => Side::Right,
        Side::Right => Side::Left,
    }
}

/// +1 for the right hand, −1 for the left (supination sign about the pointing direction).
fn sigma(side: Side) -> f64 {
    match side {
        Side::Left => -1.0,
        Side::Right => 1.0,
    }
}

impl Synthesizer {
    /// A synthesizer for a lexicon on a skeleton. Computes every handshape of the inventory for
    /// both hands.
    pub fn new(
        lexicon: Arc<Lexicon>,
        skeleton: HumanSkeleton,
        options: SynthOptions,
    ) -> Result<Self, Error> {
        if !(options.fps.is_finite() && options.fps > 0.0 && options.fps <= 1000.0) {
            return Err(Error::InvalidOption {
                option: "fps",
                detail: format!("{} is not in (0, 1000]", options.fps),
            });
        }
        for (name, v) in [("onset", options.onset), ("offset", options.offset)] {
            if !(v.is_finite() && (0.0..=3.0).contains(&v)) {
                return Err(Error::InvalidOption {
                    option: if name == "onset" { "onset" } else { "offset" },
                    detail: format!("{v} s is not in [0, 3]"),
                });
            }
        }
        if !(options.clearance.is_finite() && (0.0..=0.1).contains(&options.clearance)) {
            return Err(Error::InvalidOption {
                option: "clearance",
                detail: format!("{} m is not in [0, 0.1]", options.clearance),
            });
        }
        let mut hands = HashMap::new();
        let mut thumb_residual: f64 = 0.0;
        for shape in lexicon.handshapes().iter() {
            let (l, rl) = handshape_pose(&skeleton, shape, Side::Left);
            let (r, rr) = handshape_pose(&skeleton, shape, Side::Right);
            thumb_residual = thumb_residual.max(rl).max(rr);
            hands.insert(shape.name.clone(), [l, r]);
        }
        let sites = SiteFrame::new(&skeleton, options.dominant);
        let mut rest = vec![0.0; POSE_VALUES];
        for side in [Side::Left, Side::Right] {
            let s = sigma(side);
            let state = ArmState {
                shoulder: exp(&Vector3::new(0.0, 0.0, s * 1.3)),
                flex: 0.25,
                twist: 0.0,
                wflex: 0.0,
                wdev: 0.0,
            };
            state.write(side, &mut rest);
            if let Some(lax) = hands.get("lax") {
                write_hand(&mut rest, side, &lax[side.index()]);
            }
        }
        Ok(Self {
            lexicon,
            skeleton,
            options,
            sites,
            rest,
            hands,
            thumb_residual,
        })
    }

    /// The lexicon.
    pub fn lexicon(&self) -> &Arc<Lexicon> {
        &self.lexicon
    }

    /// The skeleton.
    pub fn skeleton(&self) -> &HumanSkeleton {
        &self.skeleton
    }

    /// The options.
    pub fn options(&self) -> &SynthOptions {
        &self.options
    }

    /// The body sites.
    pub fn sites(&self) -> &SiteFrame {
        &self.sites
    }

    /// The neutral rest pose (165 values): arms down, hands relaxed.
    pub fn rest_pose(&self) -> &[f64] {
        &self.rest
    }

    /// The largest thumb-contact residual over the inventory \[m\] (how well contact handshapes
    /// close on this skeleton).
    pub fn thumb_residual(&self) -> f64 {
        self.thumb_residual
    }

    /// The 45 hand values of a handshape on one side.
    pub fn handshape(&self, name: &str, side: Side) -> Option<&HandPose> {
        self.hands.get(name).map(|h| &h[side.index()])
    }

    fn hand(&self, name: &str, side: Side) -> HandPose {
        *self
            .handshape(name, side)
            .expect("validated lexicons only name inventory handshapes")
    }

    /// A still clip of the rest pose (`frames` frames).
    pub fn rest_clip(&self, frames: usize) -> SmplxClip {
        let frames = frames.max(1);
        SmplxClip {
            fps: self.options.fps,
            poses: self.rest.repeat(frames),
            trans: vec![0.0; 3 * frames],
            betas: vec![0.0; 10],
            flat_hand_mean: true,
            text: None,
        }
    }

    /// Rest-frame hand axes of a side: along the hand and the palm normal.
    fn rest_axes(side: Side) -> (Vector3<f64>, Vector3<f64>) {
        (along(side), PALMAR)
    }

    fn orientation(&self, side: Side, palm: &Direction, fingers: &Direction) -> Matrix3<f64> {
        let (f0, n0) = Self::rest_axes(side);
        let f = self.sites.direction(fingers);
        let n = self.sites.direction(palm);
        frame_rotation(&f0, &n0, &f, &n)
    }

    fn resolve(
        &self,
        loc: &Location,
        side: Side,
        base: Option<&BaseHand>,
    ) -> Result<(Vector3<f64>, Option<Vector3<f64>>), Error> {
        let off = self.sites.offset(&loc.offset);
        let c = self.options.clearance;
        if let Some((p, n)) = self.sites.body_site(loc.site, side) {
            return Ok((p + off + n.map_or(Vector3::zeros(), |n| n * c), n));
        }
        let b = base.ok_or_else(|| Error::InvalidOption {
            option: "location",
            detail: format!("{} needs a base hand", loc.site),
        })?;
        let bside = other(self.options.dominant);
        let (f0, n0) = Self::rest_axes(bside);
        let n = b.rotation * n0;
        let f = b.rotation * f0;
        let (p, normal) = match loc.site {
            Site::BasePalm => (b.palm_point, n),
            Site::BaseBack => (b.back_point, -n),
            Site::BaseFingertips => (b.keypoints[12], f),
            Site::BaseIndex => (b.keypoints[8], f),
            Site::BaseWrist => (
                b.wrist - n * hand::palm_thickness(&self.skeleton, bside),
                -n,
            ),
            Site::BaseHeel => (b.heel_point, n),
            Site::BaseForearm => (0.5 * (b.wrist + b.elbow) - n * 0.03, -n),
            _ => unreachable!("body sites resolved above"),
        };
        Ok((p + off + normal * c, Some(normal)))
    }

    fn key_of(&self, cfg: &HandConfig, side: Side, base: Option<&BaseHand>) -> Result<Key, Error> {
        let (p, normal) = self.resolve(&cfg.location, side, base)?;
        Ok(Key {
            p,
            r: self.orientation(side, &cfg.palm, &cfg.fingers),
            hand: self.hand(&cfg.handshape, side),
            normal,
        })
    }

    fn solve_base(&self, cfg: &HandConfig) -> Result<(BaseHand, f64, f64), Error> {
        let side = other(self.options.dominant);
        let key = self.key_of(cfg, side, None)?;
        let h = hand_point_local(&self.skeleton, side, &key.hand, cfg.contact);
        let target = key.p - key.r * h;
        let mut scratch = Vec::new();
        let chain = ArmChain::new(&self.skeleton, side, &self.rest, &mut scratch);
        let res = solve_cold(&chain, &target, &key.r, 100);
        let mut pose = self.rest.clone();
        res.state.write(side, &mut pose);
        write_hand(&mut pose, side, &key.hand);
        let joints = self.skeleton.forward(&pose, [0.0; 3])?;
        let kp = self.skeleton.hand_keypoints_from(&joints, side);
        let j = ArmJoints::of(side);
        let wrist = joints[j.wrist];
        let local = |pt: HandPoint| {
            wrist.transform_point(&hand_point_local(&self.skeleton, side, &key.hand, pt))
        };
        Ok((
            BaseHand {
                state: res.state,
                hand: key.hand,
                keypoints: std::array::from_fn(|i| Vector3::from(kp[i])),
                rotation: wrist.rotation,
                wrist: wrist.translation,
                elbow: joints[j.elbow].translation,
                palm_point: local(HandPoint::Palm),
                back_point: local(HandPoint::Back),
                heel_point: local(HandPoint::Heel),
            },
            res.position_error,
            res.orientation_error,
        ))
    }

    /// The end state of a segment started at `k0`.
    fn segment_end(
        &self,
        seg: &Segment,
        k0: &Key,
        side: Side,
        base: Option<&BaseHand>,
    ) -> Result<Key, Error> {
        let mut k1 = *k0;
        match &seg.motion {
            Motion::Straight { target } | Motion::Arc { target, .. } => match target {
                Target::To(loc) => {
                    let (p, n) = self.resolve(loc, side, base)?;
                    k1.p = p;
                    k1.normal = n;
                }
                Target::By(off) => {
                    k1.p = k0.p + self.sites.offset(off);
                    k1.normal = None;
                }
            },
            _ => {}
        }
        if seg.palm.is_some() || seg.fingers.is_some() {
            let (f0, n0) = Self::rest_axes(side);
            let f = seg.fingers.map_or(k0.r * f0, |d| self.sites.direction(&d));
            let n = seg.palm.map_or(k0.r * n0, |d| self.sites.direction(&d));
            k1.r = frame_rotation(&f0, &n0, &f, &n);
        }
        if let Motion::Twist { angle } = seg.motion {
            let (f0, _) = Self::rest_axes(side);
            k1.r = axis_rot(&(k1.r * f0), sigma(side) * angle) * k1.r;
        }
        if let Some(h) = &seg.handshape {
            k1.hand = self.hand(h, side);
        }
        Ok(k1)
    }

    fn timeline(
        &self,
        sign: &Sign,
        start: Key,
        side: Side,
        base: Option<&BaseHand>,
    ) -> Result<Timeline, Error> {
        let mut pieces = Vec::new();
        if sign.hold_start > 0.0 {
            pieces.push((sign.hold_start, Piece::Hold(start)));
        }
        let t_a = sign.hold_start;
        let mut cur = start;
        let mut cycle = 0.0;
        for rep in 0..sign.repeat {
            let mut d_rep = 0.0;
            for seg in &sign.movement {
                let end = self.segment_end(seg, &cur, side, base)?;
                pieces.push((seg.duration, Piece::Segment(seg.clone(), cur, end)));
                d_rep += seg.duration;
                cur = end;
            }
            if rep + 1 < sign.repeat {
                let moved = (cur.p - start.p).norm() > 1e-3
                    || quat(&(cur.r * start.r.transpose())).angle() > 0.02
                    || cur
                        .hand
                        .iter()
                        .zip(&start.hand)
                        .any(|(a, b)| (a - b).abs() > 1e-3);
                if moved {
                    let d = (0.5 * d_rep).max(0.12);
                    pieces.push((d, Piece::Return(cur, start)));
                    d_rep += d;
                }
                cur = start;
            }
            cycle = d_rep;
        }
        let t_b = pieces.iter().map(|p| p.0).sum::<f64>();
        if sign.hold_end > 0.0 || pieces.is_empty() {
            pieces.push((sign.hold_end.max(1.0 / self.options.fps), Piece::Hold(cur)));
        }
        let total = pieces.iter().map(|p| p.0).sum();
        Ok(Timeline {
            pieces,
            total,
            movement: (t_a, t_b),
            cycle,
        })
    }

    fn eval(&self, tl: &Timeline, t: f64, side: Side) -> Key {
        let mut acc = 0.0;
        for (i, (d, piece)) in tl.pieces.iter().enumerate() {
            let last = i + 1 == tl.pieces.len();
            if t <= acc + d || last {
                let tau = ((t - acc) / d).clamp(0.0, 1.0);
                return self.eval_piece(piece, tau, side);
            }
            acc += d;
        }
        unreachable!("a timeline has at least one piece")
    }

    fn eval_piece(&self, piece: &Piece, tau: f64, side: Side) -> Key {
        match piece {
            Piece::Hold(k) => *k,
            Piece::Return(a, b) => lerp_key(a, b, min_jerk(tau)),
            Piece::Segment(seg, k0, k1) => {
                let s = min_jerk(tau);
                let (f0, n0) = Self::rest_axes(side);
                let mut k = *k0;
                // Orientation: slerp towards the end orientation (twist handled explicitly).
                let twist = match seg.motion {
                    Motion::Twist { angle } => sigma(side) * angle,
                    _ => 0.0,
                };
                let r1 = axis_rot(&(k1.r * f0), -twist) * k1.r;
                let q = quat(&k0.r).slerp(&quat(&r1), s);
                k.r = q.to_rotation_matrix().into_inner();
                if twist != 0.0 {
                    k.r = axis_rot(&(k.r * f0), twist * s) * k.r;
                }
                for (h, (a, b)) in k.hand.iter_mut().zip(k0.hand.iter().zip(&k1.hand)) {
                    *h = a + (b - a) * s;
                }
                let dp = k1.p - k0.p;
                k.p = k0.p + dp * s;
                match seg.motion {
                    Motion::Arc { bulge, height, .. } => {
                        let mut b = self.sites.direction(&bulge);
                        if dp.norm() > 1e-9 {
                            let u = dp.normalize();
                            b -= u * b.dot(&u);
                            if b.norm() > 1e-9 {
                                b = b.normalize();
                            }
                        }
                        k.p += b * height * (std::f64::consts::PI * s).sin();
                    }
                    Motion::Circle {
                        plane,
                        radius,
                        turns,
                        clockwise,
                    } => {
                        let d =
                            |x: &str| self.sites.direction(&Direction::parse(x).expect("valid"));
                        let (centre_dir, tangent) = match plane {
                            Plane::Frontal => (d("down"), d("ipsi")),
                            Plane::Horizontal => (d("forward"), d("contra")),
                            Plane::Sagittal => (d("down"), d("forward")),
                        };
                        let tangent = if clockwise { tangent } else { -tangent };
                        let phi = 2.0 * std::f64::consts::PI * turns * s;
                        k.p =
                            k0.p + (centre_dir * (1.0 - phi.cos()) + tangent * phi.sin()) * radius;
                    }
                    Motion::Tap {
                        count,
                        distance,
                        direction,
                    } => {
                        let dir = direction
                            .map(|d| self.sites.direction(&d))
                            .or(k0.normal)
                            .unwrap_or_else(|| -(k0.r * n0));
                        let bump =
                            0.5 * (1.0 - (2.0 * std::f64::consts::PI * count as f64 * tau).cos());
                        k.p += dir * distance * bump;
                    }
                    Motion::Shake {
                        count,
                        distance,
                        direction,
                    } => {
                        let dir = self.sites.direction(&direction);
                        k.p += dir
                            * distance
                            * (2.0 * std::f64::consts::PI * count as f64 * tau).sin();
                    }
                    Motion::Nod { count, angle } => {
                        let f = k.r * f0;
                        let n = k.r * n0;
                        let axis = f.cross(&n).normalize();
                        let bump =
                            0.5 * (1.0 - (2.0 * std::f64::consts::PI * count as f64 * tau).cos());
                        k.r = axis_rot(&axis, angle * bump) * k.r;
                    }
                    Motion::Wiggle { count, amplitude } => {
                        let env = (std::f64::consts::PI * tau).sin();
                        // Flexion axis of the fingers: −z on the left hand, +z on the right.
                        let zs = match side {
                            Side::Left => -1.0,
                            Side::Right => 1.0,
                        };
                        for (f, block) in [0usize, 3, 9, 6].iter().enumerate() {
                            let phase =
                                2.0 * std::f64::consts::PI * (count as f64 * tau - f as f64 / 4.0);
                            let delta = amplitude * env * 0.5 * (1.0 - phase.cos());
                            for j in 0..2 {
                                k.hand[3 * (block + j) + 2] += zs * delta;
                            }
                        }
                    }
                    _ => {}
                }
                k
            }
        }
    }

    /// Synthesizes one sign of the lexicon (or any valid sign over its inventory).
    pub fn synthesize(&self, sign: &Sign) -> Result<SignClip, Error> {
        let fps = self.options.fps;
        let dom = self.options.dominant;
        let oth = other(dom);
        let mut max_p: f64 = 0.0;
        let mut max_o: f64 = 0.0;
        let base = match (&sign.hands, &sign.base) {
            (Hands::Base, Some(cfg)) => {
                let (b, ep, eo) = self.solve_base(cfg)?;
                max_p = max_p.max(ep);
                max_o = max_o.max(eo);
                Some(b)
            }
            _ => None,
        };
        let start = self.key_of(&sign.dominant, dom, base.as_ref())?;
        let tl = self.timeline(sign, start, dom, base.as_ref())?;
        let n_span = ((tl.total * fps).round() as usize).max(1);
        let mut span_poses: Vec<f64> = Vec::with_capacity(n_span * POSE_VALUES);
        let mut scratch: Vec<Se3> = Vec::new();
        let mut dom_state = ArmState::preferred(dom);
        let mut oth_state = ArmState::preferred(oth);
        // The torso does not move: both chains hang from the rest pose's collars.
        let dom_chain = ArmChain::new(&self.skeleton, dom, &self.rest, &mut scratch);
        let oth_chain = ArmChain::new(&self.skeleton, oth, &self.rest, &mut scratch);
        let mut hand_cache: Option<(HandPose, Vector3<f64>)> = None;
        for k in 0..n_span {
            let t = if n_span > 1 {
                tl.total * k as f64 / (n_span - 1) as f64
            } else {
                0.0
            };
            let key = self.eval(&tl, t, dom);
            let h = match &hand_cache {
                Some((hand, h)) if *hand == key.hand => *h,
                _ => {
                    let h = hand_point_local(&self.skeleton, dom, &key.hand, sign.dominant.contact);
                    hand_cache = Some((key.hand, h));
                    h
                }
            };
            let wrist_p = key.p - key.r * h;
            let mut pose = self.rest.clone();
            let iters = if k == 0 { 100 } else { 25 };
            let res = if k == 0 {
                solve_cold(&dom_chain, &wrist_p, &key.r, iters)
            } else {
                solve(
                    &dom_chain, &wrist_p, &key.r, dom_state, iters, &dom_state, TRACK_MU,
                )
            };
            dom_state = res.state;
            max_p = max_p.max(res.position_error);
            max_o = max_o.max(res.orientation_error);
            dom_state.write(dom, &mut pose);
            write_hand(&mut pose, dom, &key.hand);
            match sign.hands {
                Hands::One => {}
                Hands::Base => {
                    let b = base.as_ref().expect("base solved above");
                    b.state.write(oth, &mut pose);
                    write_hand(&mut pose, oth, &b.hand);
                }
                Hands::Both | Hands::Alternating => {
                    let key2 = if sign.hands == Hands::Alternating && tl.cycle > 0.0 {
                        let (a, b) = tl.movement;
                        if t >= a && t <= b && b > a {
                            let shifted = a + (t - a + 0.5 * tl.cycle).rem_euclid(b - a);
                            let k2 = self.eval(&tl, shifted, dom);
                            (
                                k2,
                                hand_point_local(
                                    &self.skeleton,
                                    dom,
                                    &k2.hand,
                                    sign.dominant.contact,
                                ),
                            )
                        } else {
                            (key, h)
                        }
                    } else {
                        (key, h)
                    };
                    let (k2, h2) = key2;
                    let wp = mirror_point(&(k2.p - k2.r * h2));
                    let wr = mirror_rot(&k2.r);
                    let res2 = if k == 0 {
                        solve_cold(&oth_chain, &wp, &wr, iters)
                    } else {
                        solve(&oth_chain, &wp, &wr, oth_state, iters, &oth_state, TRACK_MU)
                    };
                    oth_state = res2.state;
                    max_p = max_p.max(res2.position_error);
                    max_o = max_o.max(res2.orientation_error);
                    oth_state.write(oth, &mut pose);
                    let mirrored: HandPose = std::array::from_fn(|i| {
                        let j = i / 3;
                        let v = mirror_rotvec(&Vector3::new(
                            k2.hand[3 * j],
                            k2.hand[3 * j + 1],
                            k2.hand[3 * j + 2],
                        ));
                        v[i % 3]
                    });
                    write_hand(&mut pose, oth, &mirrored);
                }
            }
            span_poses.extend_from_slice(&pose);
        }
        // Onset and offset in joint space.
        let n_on = (self.options.onset * fps).round() as usize;
        let n_off = (self.options.offset * fps).round() as usize;
        let first = span_poses[..POSE_VALUES].to_vec();
        let last = span_poses[(n_span - 1) * POSE_VALUES..].to_vec();
        let mut poses = Vec::with_capacity((n_on + n_span + n_off) * POSE_VALUES);
        let mut buf = vec![0.0; POSE_VALUES];
        for k in 0..n_on {
            slerp_pose(
                &self.rest,
                &first,
                min_jerk(k as f64 / n_on as f64),
                &mut buf,
            );
            poses.extend_from_slice(&buf);
        }
        poses.extend_from_slice(&span_poses);
        for k in 1..=n_off {
            slerp_pose(
                &last,
                &self.rest,
                min_jerk(k as f64 / n_off as f64),
                &mut buf,
            );
            poses.extend_from_slice(&buf);
        }
        let frames = n_on + n_span + n_off;
        let _ = set_joint;
        Ok(SignClip {
            gloss: sign.gloss.clone(),
            clip: SmplxClip {
                fps,
                poses,
                trans: vec![0.0; 3 * frames],
                betas: vec![0.0; 10],
                flat_hand_mean: true,
                text: Some(sign.gloss.clone()),
            },
            span: (n_on, n_on + n_span),
            max_position_error: max_p,
            max_orientation_error: max_o,
        })
    }
}

fn lerp_key(a: &Key, b: &Key, s: f64) -> Key {
    let mut k = *a;
    k.p = a.p + (b.p - a.p) * s;
    k.r = quat(&a.r)
        .slerp(&quat(&b.r), s)
        .to_rotation_matrix()
        .into_inner();
    for (h, (x, y)) in k.hand.iter_mut().zip(a.hand.iter().zip(&b.hand)) {
        *h = x + (y - x) * s;
    }
    k
}
