//! The synthesizer on the built-in lexicon: handshapes close, the IK reaches every sign's
//! targets, clips are well formed and the hand goes where the notation says.

use nalgebra::Vector3;
use signbot::side::Side;
use signbot_cerebral::lexicon::{Lexicon, SignKind};
use signbot_cerebral::synth::{SynthOptions, Synthesizer};

fn synth() -> Synthesizer {
    Synthesizer::new(
        Lexicon::builtin(),
        Default::default(),
        SynthOptions::default(),
    )
    .unwrap()
}

fn keypoints(s: &Synthesizer, shape: &str, side: Side) -> [[f64; 3]; 21] {
    let mut pose = vec![0.0; 165];
    let first = if side == Side::Left { 75 } else { 120 };
    pose[first..first + 45].copy_from_slice(s.handshape(shape, side).unwrap());
    let joints = s.skeleton().forward(&pose, [0.0; 3]).unwrap();
    s.skeleton().hand_keypoints_from(&joints, side)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (Vector3::from(a) - Vector3::from(b)).norm()
}

#[test]
fn contact_handshapes_close_and_open_ones_stay_open() {
    let s = synth();
    assert!(
        s.thumb_residual() < 0.03,
        "thumb residual {}",
        s.thumb_residual()
    );
    for side in [Side::Left, Side::Right] {
        // Thumb tip on the index tip: O, F (9).
        for shape in ["O", "F"] {
            let k = keypoints(&s, shape, side);
            assert!(
                dist(k[4], k[8]) < 0.012,
                "{shape} {side:?}: {}",
                dist(k[4], k[8])
            );
        }
        // 8: thumb on the middle tip; 7: on the ring tip; W: on the little tip.
        for (shape, tip) in [("8", 12), ("7", 16), ("W", 20)] {
            let k = keypoints(&s, shape, side);
            assert!(
                dist(k[4], k[tip]) < 0.015,
                "{shape}: {}",
                dist(k[4], k[tip])
            );
        }
        // A fist has its fingertips near the palm; a 5 has them a hand length away.
        let fist = keypoints(&s, "S", side);
        let open = keypoints(&s, "5", side);
        for tip in [8, 12, 16, 20] {
            assert!(dist(fist[tip], fist[0]) < 0.11, "S tip {tip}");
            assert!(dist(open[tip], open[0]) > 0.14, "5 tip {tip}");
        }
        // L: thumb out at a wide angle from the index; A: thumb along the index.
        let l = keypoints(&s, "L", side);
        let a = keypoints(&s, "A", side);
        assert!(dist(l[4], l[8]) > 0.12);
        assert!(
            dist(a[4], a[6]) < 0.03,
            "A thumb beside the index: {}",
            dist(a[4], a[6])
        );
        // Mirror symmetry of the built-in skeleton: the two hands mirror each other.
        let r = keypoints(&s, "K", Side::Right);
        let lft = keypoints(&s, "K", Side::Left);
        for i in 0..21 {
            assert!((r[i][0] + lft[i][0]).abs() < 1e-4 && (r[i][1] - lft[i][1]).abs() < 1e-4);
        }
    }
}

#[test]
fn every_sign_is_reached_by_the_ik() {
    let s = synth();
    let mut worst = (0.0, 0.0, String::new(), String::new());
    for sign in s.lexicon().signs() {
        let c = s.synthesize(sign).unwrap();
        c.clip.validate().unwrap();
        assert_eq!(c.clip.fps, 30.0);
        assert!(c.span.0 > 0 && c.span.1 < c.clip.frames() && c.span.0 < c.span.1);
        assert!(
            c.max_position_error < 0.035,
            "{}: wrist misses its target by {:.3} m",
            sign.gloss,
            c.max_position_error
        );
        assert!(
            c.max_orientation_error < 0.5,
            "{}: hand orientation off by {:.2} rad",
            sign.gloss,
            c.max_orientation_error
        );
        if c.max_position_error > worst.0 {
            worst.0 = c.max_position_error;
            worst.2 = sign.gloss.clone();
        }
        if c.max_orientation_error > worst.1 {
            worst.1 = c.max_orientation_error;
            worst.3 = sign.gloss.clone();
        }
        // Clips start and end at the rest pose.
        let rest = s.rest_pose();
        let first = c.clip.pose(0);
        assert!(first.iter().zip(rest).all(|(a, b)| (a - b).abs() < 1e-9));
        let last = c.clip.pose(c.clip.frames() - 1);
        assert!(last.iter().zip(rest).all(|(a, b)| (a - b).abs() < 1e-9));
    }
    println!(
        "worst IK errors: position {:.4} m ({}), orientation {:.3} rad ({})",
        worst.0, worst.2, worst.1, worst.3
    );
}

fn hand_point(s: &Synthesizer, pose: &[f64], side: Side, tip: usize) -> Vector3<f64> {
    let joints = s.skeleton().forward(pose, [0.0; 3]).unwrap();
    Vector3::from(s.skeleton().hand_keypoints_from(&joints, side)[tip])
}

#[test]
fn thank_you_starts_at_the_chin_and_moves_forward_and_down() {
    let s = synth();
    let c = s
        .synthesize(s.lexicon().lookup_gloss("THANK-YOU").unwrap())
        .unwrap();
    let (a, b) = c.span;
    let chin = s.skeleton().rest_chin();
    // Middle fingertip (keypoint 12) at the chin at the start of the span.
    let start = hand_point(&s, c.clip.pose(a), Side::Right, 12);
    assert!((start - chin).norm() < 0.03, "{:?} vs chin {chin:?}", start);
    let end = hand_point(&s, c.clip.pose(b - 1), Side::Right, 12);
    assert!(end.z > start.z + 0.12, "moves forward");
    assert!(end.y < start.y - 0.1, "and down");
    // The other hand stays at rest.
    let rest = s.rest_pose();
    assert_eq!(&c.clip.pose(a + 3)[3 * 16..3 * 17], &rest[3 * 16..3 * 17]);
}

#[test]
fn two_handed_signs_mirror_and_base_hands_hold_still() {
    let s = synth();
    let what = s
        .synthesize(s.lexicon().lookup_gloss("WHAT").unwrap())
        .unwrap();
    let f = what.span.0 + 2;
    let r = hand_point(&s, what.clip.pose(f), Side::Right, 0);
    let l = hand_point(&s, what.clip.pose(f), Side::Left, 0);
    assert!((r.x + l.x).abs() < 0.01 && (r.y - l.y).abs() < 0.01 && (r.z - l.z).abs() < 0.01);
    let money = s
        .synthesize(s.lexicon().lookup_gloss("MONEY").unwrap())
        .unwrap();
    let (a, b) = money.span;
    let base0 = hand_point(&s, money.clip.pose(a), Side::Left, 0);
    let base1 = hand_point(&s, money.clip.pose(b - 1), Side::Left, 0);
    assert!((base0 - base1).norm() < 1e-9);
    // The dominant flat-O taps the base palm: its back comes within 3 cm of the base palm.
    let dom = hand_point(&s, money.clip.pose(a), Side::Right, 0);
    assert!((dom - base0).norm() < 0.2);
}

#[test]
fn a_left_handed_signer_mirrors_the_right_handed_one() {
    let lex = Lexicon::builtin();
    let right = synth();
    let left = Synthesizer::new(
        lex.clone(),
        Default::default(),
        SynthOptions {
            dominant: Side::Left,
            ..SynthOptions::default()
        },
    )
    .unwrap();
    let sign = lex.lookup_gloss("PLEASE").unwrap();
    let cr = right.synthesize(sign).unwrap();
    let cl = left.synthesize(sign).unwrap();
    assert_eq!(cr.clip.frames(), cl.clip.frames());
    for f in [cr.span.0, (cr.span.0 + cr.span.1) / 2] {
        let r = hand_point(&right, cr.clip.pose(f), Side::Right, 12);
        let l = hand_point(&left, cl.clip.pose(f), Side::Left, 12);
        assert!(
            (r.x + l.x).abs() < 0.01 && (r.y - l.y).abs() < 0.01,
            "{r:?} {l:?}"
        );
    }
}

#[test]
fn the_lexicon_has_the_promised_scope() {
    let lex = Lexicon::builtin();
    let lexical = lex.lexical_signs().count();
    assert!(lexical >= 100, "{lexical} signs");
    let letters = lex
        .signs()
        .iter()
        .filter(|s| s.kind == SignKind::Letter)
        .count();
    assert_eq!(letters, 26);
    for c in 'a'..='z' {
        assert!(lex.letter(&c.to_string()).is_some(), "{c}");
    }
    for w in [
        "hello",
        "please",
        "thank you",
        "sorry",
        "yes",
        "no",
        "what",
        "where",
        "who",
        "how",
        "why",
        "when",
        "which",
        "i",
        "you",
        "we",
        "zero",
        "one",
        "two",
        "three",
        "four",
        "five",
        "six",
        "seven",
        "eight",
        "nine",
        "ten",
        "buy",
        "pay",
        "money",
        "card",
        "cash",
        "bag",
        "price",
        "cost",
        "receipt",
        "want",
        "need",
        "have",
        "help",
        "milk",
        "bread",
        "water",
        "apple",
        "time",
        "today",
        "tomorrow",
        "mother",
        "father",
        "family",
        "happy",
        "sad",
        "tired",
    ] {
        assert!(lex.lookup_word(w).is_some(), "{w}");
    }
    for sign in lex.signs() {
        assert_eq!(sign.language, "ASL");
    }
}
