//! The translator (SMPL-X sign motion → text, the [`signbot::cerebral::Translator`] trait):
//! [`LexiconTranslator`] recognises the lexicon's signs in continuous motion.
//!
//! 1. **Features** per frame, from the SDK's [`HumanSkeleton`] forward kinematics: both wrists
//!    relative to the chest (spine3) in shoulder widths, both hands' palm normal and pointing
//!    direction, and both hands' five fingertips in the wrist frame in hand lengths (the
//!    handshape), weighted (dominant hand first).
//! 2. **Holds and rest**: hand speed (wrists and fingertips, low-passed) marks holds; frames with
//!    both hands lowered at the sides are rest.
//! 3. **Segmentation and matching** in one pass (connected-sign DTW, "level building"): every
//!    sign of the lexicon is a template (its synthesized active span, capped as the stitcher caps
//!    it); a path through the motion is a sequence of templates, each matched by DTW (steps that
//!    stay, advance or skip a template frame), with a filler state for rest and transitions
//!    between signs. A template may be entered up to 40% into it and left from 60% on: the
//!    stitcher's seam search cuts that much (up to 40% is allowed, for the blur of a base hand
//!    rising between signs). Leaving a sign costs a per-sign penalty, cheaper at
//!    a hold, so boundaries fall at holds where there are holds, and at the best transition
//!    where spoken-to-signed's seams have cut them away. The cheapest path gives the glosses.
//! 4. **Text**: each sign prints its first word; consecutive fingerspelled letters join into one
//!    word, which ends after a letter (not its first) held about twice as long (the ×2 stretch
//!    of a word's last letter).
//!
//! **Keypoint clips** (real signers through a pose estimator, robots through their
//! `signbot::embodiment::signer` view) are read by the same recogniser on features of their
//! landmarks ([`keypoints`]: the same layout, without the SMPL-X joint rotations), against the
//! same templates turned into keypoints by forward kinematics ([`KeypointClip::from_smplx`]).
//! [`LexiconTranslator::read`] gives the text with the glosses and a confidence.
//!
//! A slot for learned translators (the paper's Uni-Sign) is the same trait.
//!
//! # Example
//! ```
//! use std::sync::Arc;
//! use signbot::cerebral::{Generator, Translator};
//! use signbot_cerebral::generate::{LexiconGenerator, SignBank};
//! use signbot_cerebral::translate::LexiconTranslator;
//!
//! let bank = Arc::new(SignBank::builtin().unwrap());
//! let mut generator = LexiconGenerator::new(bank.clone());
//! let mut translator = LexiconTranslator::new(bank).unwrap();
//! let mut clip = generator.generate("hello, where do you want milk").unwrap();
//! clip.text = None; // the translator reads the motion, not the label
//! assert_eq!(translator.translate(&clip).unwrap(), "hello where do you want milk");
//! ```

pub mod keypoints;

use std::sync::Arc;

use nalgebra::Vector3;
use signbot::cerebral::{CerebralError, Translator};
use signbot::motion::keypoints::KeypointClip;
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::SmplxClip;
use signbot::side::Side;
use signbot::spatial::Se3;

use crate::error::Error;
use crate::generate::SignBank;
use crate::lexicon::SignKind;
use crate::synth::stitch::{cap_duration, slice, StitchOptions};

/// Features per frame.
pub const FEATURES: usize = 3 + 3 + 6 + 6 + 15 + 15;

/// Feature weights: dominant wrist, other wrist, dominant orientation, other orientation,
/// dominant fingertips, other fingertips.
const WEIGHTS: [f64; 6] = [3.0, 1.0, 0.8, 0.4, 2.5, 0.8];

/// Per-frame features of a clip (`frames × FEATURES`).
pub fn features(
    clip: &SmplxClip,
    skeleton: &HumanSkeleton,
    dominant: Side,
) -> Result<Vec<[f64; FEATURES]>, Error> {
    clip.validate().map_err(|e| Error::InvalidClip {
        detail: e.to_string(),
    })?;
    if !clip.flat_hand_mean && skeleton.hands_mean().is_none() {
        return Err(Error::InvalidClip {
            detail: "the clip's hand poses are relative to the SMPL-X mean hand and the \
                     skeleton has none (HumanSkeleton::with_hands_mean)"
                .into(),
        });
    }
    let other = match dominant {
        Side::Left => Side::Right,
        Side::Right => Side::Left,
    };
    let r = skeleton.rest_positions();
    let width = (r[16] - r[17]).norm().max(1e-6);
    let hl = |side: Side| {
        let w = if side == Side::Left { 20 } else { 21 };
        (skeleton.rest_fingertips(side)[2] - r[w]).norm().max(1e-6)
    };
    let mut joints = vec![Se3::identity(); 55];
    let mut out = Vec::with_capacity(clip.frames());
    let mut absolute = vec![0.0; 165];
    for f in 0..clip.frames() {
        let t = &clip.trans[3 * f..3 * f + 3];
        absolute.copy_from_slice(clip.pose(f));
        if !clip.flat_hand_mean {
            let mean = skeleton.hands_mean().expect("checked");
            for (k, m) in mean[0].iter().enumerate() {
                absolute[75 + k] += m;
            }
            for (k, m) in mean[1].iter().enumerate() {
                absolute[120 + k] += m;
            }
        }
        // Root orientation and translation removed: features are body-relative.
        let root = signbot::spatial::Se3::identity();
        skeleton.forward_with_root_into(&absolute, &root.rotation, &r[0], &mut joints)?;
        let _ = t;
        let chest = joints[9].translation;
        let mut v = [0.0; FEATURES];
        let mut k = 0;
        let mut push = |x: Vector3<f64>, w: f64, v: &mut [f64; FEATURES]| {
            for i in 0..3 {
                v[k + i] = x[i] * w;
            }
            k += 3;
        };
        for (side, w_pos) in [(dominant, WEIGHTS[0]), (other, WEIGHTS[1])] {
            let wj = if side == Side::Left { 20 } else { 21 };
            push((joints[wj].translation - chest) / width, w_pos, &mut v);
        }
        for (side, w_o) in [(dominant, WEIGHTS[2]), (other, WEIGHTS[3])] {
            let wj = if side == Side::Left { 20 } else { 21 };
            let rot = joints[wj].rotation;
            let along = if side == Side::Left {
                Vector3::x()
            } else {
                -Vector3::x()
            };
            push(rot * Vector3::new(0.0, -1.0, 0.0), w_o, &mut v);
            push(rot * along, w_o, &mut v);
        }
        for (side, w_t) in [(dominant, WEIGHTS[4]), (other, WEIGHTS[5])] {
            let wj = if side == Side::Left { 20 } else { 21 };
            let kp = skeleton.hand_keypoints_from(&joints, side);
            let inv = joints[wj].rotation.transpose();
            for tip in [4, 8, 12, 16, 20] {
                let p = inv * (Vector3::from(kp[tip]) - joints[wj].translation) / hl(side);
                push(p, w_t, &mut v);
            }
        }
        out.push(v);
    }
    Ok(out)
}

fn dist(a: &[f64; FEATURES], b: &[f64; FEATURES]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// One recognisable sign.
#[derive(Debug, Clone)]
struct Template {
    /// What it prints (a word, or letters).
    output: String,
    /// The lexicon's gloss (a letter's doubled variant: the gloss twice).
    gloss: String,
    /// The keypoint features of the same frames ([`keypoints::keypoint_features`]).
    keypoint_frames: Vec<[f64; FEATURES]>,
    /// Letter(s) of the manual alphabet.
    letter: bool,
    /// Extra penalty (doubled letters: half a sign more).
    penalty: f64,
    frames: Vec<[f64; FEATURES]>,
}

/// Options of the recogniser.
#[derive(Debug, Clone, PartialEq)]
pub struct TranslateOptions {
    /// Cost of one frame in the filler (transition) state.
    pub filler_cost: f64,
    /// Cost of one frame of rest (both hands down).
    pub rest_cost: f64,
    /// Penalty per recognised sign.
    pub sign_penalty: f64,
    /// Penalty for staying on a template frame (time stretch).
    pub stay_penalty: f64,
    /// Fraction of a template that may be cut at either end.
    pub cut: f64,
    /// Read the manual alphabet only (fingerspelling: the lexicon's letters, no lexical signs).
    /// Letters and lexical signs share handshapes (ASL's W and 6, V and 2), which a hold alone
    /// cannot tell apart; a reader who knows the signer is spelling reads letters.
    pub fingerspelling_only: bool,
}

impl Default for TranslateOptions {
    fn default() -> Self {
        Self {
            filler_cost: 2.0,
            rest_cost: 0.2,
            sign_penalty: 3.0,
            stay_penalty: 0.05,
            cut: 0.4,
            fingerspelling_only: false,
        }
    }
}

/// A recognised sign.
#[derive(Debug, Clone, PartialEq)]
pub struct Recognised {
    /// What it prints.
    pub output: String,
    /// The lexicon's gloss.
    pub gloss: String,
    /// Whether it is fingerspelling.
    pub letter: bool,
    /// Frames `[start, end)` it covers.
    pub frames: (usize, usize),
    /// Its matching cost per frame.
    pub cost: f64,
}

/// What [`LexiconTranslator::read`] reads in a keypoint clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The text (as [`Translator::translate_keypoints`] returns it).
    pub text: String,
    /// The lexicon glosses recognised, in order (a doubled letter: its gloss twice).
    pub glosses: Vec<String>,
    /// In \[0, 1\]: the weakest recognised sign's `1 − cost / filler_cost` (its mean distance to
    /// its template against the cost of a transition frame); 0 when nothing is recognised.
    pub confidence: f64,
}

/// Sign motion → text by matching the lexicon's signs. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct LexiconTranslator {
    bank: Arc<SignBank>,
    templates: Vec<Template>,
    options: TranslateOptions,
    /// Span lengths of letter templates (for word ends).
    letter_len: f64,
}

impl LexiconTranslator {
    /// A translator for a bank's lexicon (synthesizes every sign once).
    pub fn new(bank: Arc<SignBank>) -> Result<Self, Error> {
        let stitch = StitchOptions::default();
        let synth = bank.synthesizer();
        let dominant = synth.options().dominant;
        let mut templates = Vec::new();
        let mut letter_lens = Vec::new();
        let signs: Vec<_> = bank.lexicon().signs().to_vec();
        for sign in &signs {
            let letter = sign.kind == SignKind::Letter;
            let mut variants = vec![(
                bank.sign(&sign.gloss)?,
                sign.words[0].clone(),
                sign.gloss.clone(),
            )];
            if letter {
                variants.push((
                    bank.doubled(&sign.gloss)?,
                    sign.words[0].repeat(2),
                    format!("{} {}", sign.gloss, sign.gloss),
                ));
            }
            for (c, output, gloss) in variants {
                let span = slice(&c.clip, c.span.0, c.span.1);
                let span = match stitch.max_sign_seconds {
                    Some(m) => cap_duration(&span, m),
                    None => span,
                };
                if letter && output.chars().count() == 1 {
                    letter_lens.push(span.frames() as f64);
                }
                let penalty = if output.chars().count() > 1 && letter {
                    0.5
                } else {
                    0.0
                };
                let seen = KeypointClip::from_smplx(&span, synth.skeleton()).map_err(|e| {
                    Error::InvalidClip {
                        detail: e.to_string(),
                    }
                })?;
                let seen = keypoints::keypoint_features(&seen).0;
                templates.push(Template {
                    output,
                    gloss,
                    // A static letter is its hold; ASL's J and Z are their movement.
                    keypoint_frames: if letter && sign.movement.is_empty() {
                        keypoints::held_template(seen)
                    } else {
                        seen
                    },
                    letter,
                    penalty,
                    frames: features(&span, synth.skeleton(), dominant)?,
                });
            }
        }
        let letter_len = if letter_lens.is_empty() {
            8.0
        } else {
            letter_lens.iter().sum::<f64>() / letter_lens.len() as f64
        };
        Ok(Self {
            bank,
            templates,
            options: TranslateOptions::default(),
            letter_len,
        })
    }

    /// With other options.
    pub fn with_options(mut self, options: TranslateOptions) -> Self {
        self.options = options;
        self
    }

    /// Rest frames: both wrists low (below the pelvis plus a third of the way to the chest)
    /// and at the sides (less than 0.4 shoulder widths in front of the pelvis).
    fn rest(&self, clip: &SmplxClip) -> Result<Vec<bool>, Error> {
        let sk = self.bank.synthesizer().skeleton();
        let r = sk.rest_positions();
        let limit = r[0].y + 0.35 * (r[9].y - r[0].y);
        let front = r[0].z + 0.4 * (r[16] - r[17]).norm();
        let mut joints = vec![Se3::identity(); 55];
        let mut out = Vec::with_capacity(clip.frames());
        for f in 0..clip.frames() {
            sk.forward_with_root_into(
                clip.pose(f),
                &nalgebra::Matrix3::identity(),
                &r[0],
                &mut joints,
            )?;
            let down =
                |j: usize| joints[j].translation.y < limit && joints[j].translation.z < front;
            out.push(down(20) && down(21));
        }
        Ok(out)
    }

    /// Hold frames: smoothed hand speed below a threshold (dominant wrist and fingertips).
    pub fn holds(&self, feats: &[[f64; FEATURES]], fps: f64) -> Vec<bool> {
        holds(feats, fps, HOLD_SPEED)
    }
}

/// How much more a transition frame costs when reading keypoints ([`LexiconTranslator::read`]).
const KEYPOINT_FILLER_FACTOR: f64 = 1.5;

/// The hold speed of SMPL-X features (weighted units per second).
const HOLD_SPEED: f64 = 2.0;
/// The same for keypoint features, whose location and fingertip weights are about 2.75 times
/// smaller (1.0 against 3.0 and 2.5).
const KEYPOINT_HOLD_SPEED: f64 = HOLD_SPEED / 2.75;

/// Hold frames of weighted features: smoothed speed of the dominant wrist and fingertips below
/// `threshold`.
fn holds(feats: &[[f64; FEATURES]], fps: f64, threshold: f64) -> Vec<bool> {
    {
        let n = feats.len();
        let mut speed = vec![0.0; n];
        for f in 1..n {
            let a = &feats[f];
            let b = &feats[f - 1];
            let s: f64 = (0..FEATURES)
                .filter(|&i| i < 3 || (18..33).contains(&i))
                .map(|i| (a[i] - b[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            speed[f] = s * fps;
        }
        if n > 1 {
            speed[0] = speed[1];
        }
        // Three-frame moving average against noise.
        let smooth: Vec<f64> = (0..n)
            .map(|f| {
                let lo = f.saturating_sub(1);
                let hi = (f + 1).min(n - 1);
                speed[lo..=hi].iter().sum::<f64>() / (hi - lo + 1) as f64
            })
            .collect();
        smooth.iter().map(|&s| s < threshold).collect()
    }
}

impl LexiconTranslator {
    /// Recognises the signs of a clip (see the module docs).
    pub fn recognise(&self, clip: &SmplxClip) -> Result<Vec<Recognised>, Error> {
        let synth = self.bank.synthesizer();
        let feats = features(clip, synth.skeleton(), synth.options().dominant)?;
        let rest = self.rest(clip)?;
        let holds = self.holds(&feats, clip.fps);
        Ok(self.recognise_frames(&feats, &rest, &holds, false))
    }

    /// Recognises the signs of a keypoint clip (see the module docs): its landmark features
    /// against the templates' own.
    pub fn recognise_keypoints(&self, clip: &KeypointClip) -> Result<Vec<Recognised>, Error> {
        clip.validate().map_err(|e| Error::InvalidClip {
            detail: e.to_string(),
        })?;
        let (feats, dominant) = keypoints::keypoint_features(clip);
        let rest = keypoints::rest_frames(clip, dominant);
        let holds = holds(&feats, clip.fps, KEYPOINT_HOLD_SPEED);
        Ok(self.recognise_frames(&feats, &rest, &holds, true))
    }

    /// What a keypoint clip signs: the text, the glosses recognised, and a confidence.
    pub fn read(&self, clip: &KeypointClip) -> Result<Reading, Error> {
        let signs = self.recognise_keypoints(clip)?;
        // A person spells at their own pace: an ordinary letter is as long as this clip's
        // letters are (their median), not as long as the synthesizer's.
        let mut letters: Vec<f64> = signs
            .iter()
            .filter(|s| s.letter && s.output.chars().count() == 1)
            .map(|s| (s.frames.1 - s.frames.0) as f64)
            .collect();
        letters.sort_by(f64::total_cmp);
        let letter_len = if letters.len() >= 2 {
            letters[(letters.len() - 1) / 2]
        } else {
            self.letter_len * clip.fps / self.bank.synthesizer().options().fps
        };
        let text = self.text_with_letter_length(&signs, letter_len);
        let glosses = signs.iter().map(|s| s.gloss.clone()).collect();
        // A sign matched no better than a transition frame (the filler's cost) is no evidence;
        // one matched exactly is full evidence. The reading is as sure as its weakest sign.
        let confidence = signs
            .iter()
            .map(|s| {
                (1.0 - s.cost / (self.options.filler_cost * KEYPOINT_FILLER_FACTOR)).clamp(0.0, 1.0)
            })
            .fold(None, |m: Option<f64>, c| Some(m.map_or(c, |m| m.min(c))))
            .unwrap_or(0.0);
        Ok(Reading {
            text,
            glosses,
            confidence,
        })
    }

    /// The connected-sign DTW over per-frame features (SMPL-X or keypoint templates).
    fn recognise_frames(
        &self,
        feats: &[[f64; FEATURES]],
        rest: &[bool],
        holds: &[bool],
        keypoint: bool,
    ) -> Vec<Recognised> {
        fn frames_of(t: &Template, keypoint: bool) -> &[[f64; FEATURES]] {
            if keypoint {
                &t.keypoint_frames
            } else {
                &t.frames
            }
        }
        let dist = |a: &[f64; FEATURES], b: &[f64; FEATURES]| {
            if keypoint {
                keypoints::distance(a, b)
            } else {
                dist(a, b)
            }
        };
        let n = feats.len();
        let o = &self.options;
        // A real signer's frames are farther from any synthesized template than synthesized
        // frames are (estimator noise, a person's own way of forming a handshape): a transition
        // frame costs that much more before a sign is preferred to it.
        let filler_cost = if keypoint {
            o.filler_cost * KEYPOINT_FILLER_FACTOR
        } else {
            o.filler_cost
        };
        // State layout: per template, its frames.
        let offsets: Vec<usize> = self
            .templates
            .iter()
            .scan(0, |acc, t| {
                let s = *acc;
                *acc += frames_of(t, keypoint).len();
                Some(s)
            })
            .collect();
        let states: usize = self
            .templates
            .iter()
            .map(|t| frames_of(t, keypoint).len())
            .sum();
        const INF: f64 = f64::INFINITY;
        let mut d = vec![INF; states];
        let mut next = vec![INF; states];
        // Back pointers: for each (frame, state) the frame the template was entered at.
        let mut entered = vec![0usize; states];
        let mut entered_next = vec![0usize; states];
        // Filler state per frame: cost, and how it was reached (None = from filler, Some((t,
        // entered frame)) = a sign ended here).
        let mut filler = vec![INF; n + 1];
        let mut filler_from: Vec<Option<(usize, usize)>> = vec![None; n + 1];
        filler[0] = 0.0;
        for f in 0..n {
            let frame_cost = if rest[f] { o.rest_cost } else { filler_cost };
            // Filler stays.
            let stay = filler[f] + frame_cost;
            // Templates advance.
            for (ti, t) in self.templates.iter().enumerate() {
                if o.fingerspelling_only && !t.letter {
                    continue;
                }
                let len = frames_of(t, keypoint).len();
                let base = offsets[ti];
                let max_entry = ((o.cut * len as f64).floor() as usize).min(len - 1);
                for k in 0..len {
                    let c = dist(&feats[f], &frames_of(t, keypoint)[k]);
                    let mut best = INF;
                    let mut from = 0;
                    let cand = [
                        (d[base + k] + o.stay_penalty, k, 0),
                        (
                            if k >= 1 { d[base + k - 1] } else { INF },
                            k.wrapping_sub(1),
                            0,
                        ),
                        (
                            if k >= 2 { d[base + k - 2] } else { INF },
                            k.wrapping_sub(2),
                            0,
                        ),
                    ];
                    for (v, j, _) in cand {
                        if v < best {
                            best = v;
                            from = entered[base + j];
                        }
                    }
                    if k <= max_entry && filler[f] < best {
                        best = filler[f];
                        from = f;
                    }
                    next[base + k] = best + c;
                    entered_next[base + k] = from;
                }
            }
            std::mem::swap(&mut d, &mut next);
            std::mem::swap(&mut entered, &mut entered_next);
            // Leaving a sign after frame f.
            let mut best = stay;
            let mut from = None;
            let penalty = if holds[f] || rest[f] {
                0.6 * o.sign_penalty
            } else {
                o.sign_penalty
            };
            for (ti, t) in self.templates.iter().enumerate() {
                if o.fingerspelling_only && !t.letter {
                    continue;
                }
                let len = frames_of(t, keypoint).len();
                let min_exit = ((1.0 - o.cut) * len as f64).ceil() as usize;
                for k in min_exit.saturating_sub(1)..len {
                    let v = d[offsets[ti] + k] + penalty + t.penalty * o.sign_penalty;
                    if v < best {
                        best = v;
                        from = Some((ti, entered[offsets[ti] + k]));
                    }
                }
            }
            filler[f + 1] = best;
            filler_from[f + 1] = from;
        }
        // Backtrace from the filler at the end.
        let mut out = Vec::new();
        let mut f = n;
        while f > 0 {
            match filler_from[f] {
                None => f -= 1,
                Some((ti, start)) => {
                    let t = &self.templates[ti];
                    out.push(Recognised {
                        output: t.output.clone(),
                        gloss: t.gloss.clone(),
                        letter: t.letter,
                        frames: (start, f),
                        cost: 0.0,
                    });
                    f = start;
                }
            }
        }
        out.reverse();
        for r in &mut out {
            let (a, b) = r.frames;
            let t = self
                .templates
                .iter()
                .find(|t| t.output == r.output)
                .expect("a template");
            // Mean distance to the template, for reporting.
            let m = frames_of(t, keypoint).len();
            r.cost = (a..b)
                .map(|f| {
                    let k = ((f - a) * m / (b - a).max(1)).min(m - 1);
                    dist(&feats[f], &frames_of(t, keypoint)[k])
                })
                .sum::<f64>()
                / (b - a).max(1) as f64;
        }
        out
    }

    /// Recognised signs → text: letters joined into words; a word ends after a letter held
    /// about twice as long as a letter is.
    pub fn text(&self, signs: &[Recognised]) -> String {
        self.text_with_letter_length(signs, self.letter_len)
    }

    /// [`Self::text`] with the length \[frames\] of an ordinary letter.
    fn text_with_letter_length(&self, signs: &[Recognised], letter_len: f64) -> String {
        let mut words: Vec<String> = Vec::new();
        let mut spelling: Option<String> = None;
        for s in signs {
            if s.letter {
                let w = spelling.get_or_insert_with(String::new);
                let first = w.is_empty();
                w.push_str(&s.output);
                let held = (s.frames.1 - s.frames.0) as f64;
                // A word's first letter is held long too (see the generator); only a later one
                // ends the word.
                if !first && held >= 1.6 * letter_len {
                    words.push(spelling.take().expect("spelling"));
                }
            } else {
                if let Some(w) = spelling.take() {
                    words.push(w);
                }
                words.push(s.output.clone());
            }
        }
        if let Some(w) = spelling.take() {
            words.push(w);
        }
        words.join(" ")
    }
}

impl Translator for LexiconTranslator {
    fn translate(&mut self, clip: &SmplxClip) -> Result<String, CerebralError> {
        let signs = self.recognise(clip)?;
        Ok(self.text(&signs))
    }

    fn translate_keypoints(&mut self, clip: &KeypointClip) -> Result<String, CerebralError> {
        Ok(self.read(clip)?.text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_letters_keep_their_movement_in_keypoint_templates() {
        let translator = LexiconTranslator::new(Arc::new(SignBank::builtin().unwrap())).unwrap();
        let frames = |gloss: &str| {
            &translator
                .templates
                .iter()
                .find(|t| t.gloss == gloss)
                .unwrap()
                .keypoint_frames
        };
        // A static letter is its hold: every frame the same.
        let a = frames("A");
        assert!(a.iter().all(|f| keypoints::distance(f, &a[0]) < 1e-12));
        // J and Z are their movement: the hand's location and orientation change.
        for gloss in ["J", "Z"] {
            let m = frames(gloss);
            let far = m
                .iter()
                .map(|f| keypoints::distance(f, &m[0]))
                .fold(0.0, f64::max);
            assert!(far > 0.1, "{gloss}: the template moves by {far}");
        }
    }
}
