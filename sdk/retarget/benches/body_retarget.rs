//! Body retargeting throughput on H1 (55 DoF), single thread: frames per second of
//! `BodyRetargeter::retarget_frame` (human FK, rotation transfer and decomposition of the 13 map
//! entries, IK refinement of both arms) and of a whole clip through `retarget_clip` (plus
//! resampling, keypoint FK, finite differences); also the body with both Linker hands filled by
//! `retarget::hand::HandRetargeter` through the hand-stage hook.
//!
//! The clip is procedural (no data files): 10 s at 50 Hz of arms moving through the signing space
//! in front of the body, wrists turning, fingers flexing.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::{SmplxClip, POSE_VALUES};
use signbot_core::side::Side;
use signbot_retarget::body::{
    retarget_clip, retarget_clip_with_hands, BodyRetargetOptions, BodyRetargeter, HandInput,
};
use signbot_retarget::hand::{operator_frame_keypoints, HandRetargeter};
use std::hint::black_box;

const H1: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");

/// A rotation vector for `R = exp(a) exp(b)` (small helper through quaternions).
fn compose(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    use nalgebra::{UnitQuaternion, Vector3};
    let q = UnitQuaternion::from_scaled_axis(Vector3::from(a))
        * UnitQuaternion::from_scaled_axis(Vector3::from(b));
    q.scaled_axis().into()
}

fn clip(seconds: f64, fps: f64) -> SmplxClip {
    let frames = (seconds * fps) as usize + 1;
    let mut poses = Vec::with_capacity(frames * POSE_VALUES);
    for k in 0..frames {
        let t = k as f64 / fps;
        let s = |f: f64, phase: f64| (std::f64::consts::TAU * f * t + phase).sin();
        let mut pose = vec![0.0; POSE_VALUES];
        // Shoulders: down 75°, forward 35°, both swinging; elbows bent 1.2–2.0 rad.
        let l = compose(
            [-0.6 + 0.3 * s(0.4, 0.0), 0.0, 0.0],
            [0.0, 0.2 * s(0.3, 1.0), -1.3 + 0.3 * s(0.5, 2.0)],
        );
        let r = compose(
            [-0.6 + 0.3 * s(0.45, 0.5), 0.0, 0.0],
            [0.0, 0.2 * s(0.35, 2.0), 1.3 + 0.3 * s(0.55, 0.3)],
        );
        pose[48..51].copy_from_slice(&l);
        pose[51..54].copy_from_slice(&r);
        pose[55] = -1.6 + 0.4 * s(0.6, 0.0);
        pose[58] = 1.6 + 0.4 * s(0.65, 1.0);
        // Wrists, torso, head.
        pose[60] = 0.5 * s(0.7, 0.0);
        pose[62] = 0.3 * s(0.8, 1.0);
        pose[63] = 0.5 * s(0.75, 2.0);
        pose[65] = 0.3 * s(0.85, 0.5);
        pose[28] = 0.2 * s(0.2, 0.0);
        pose[46] = 0.2 * s(0.25, 0.0);
        // Fingers: flex every finger joint about its z axis (palmar).
        for j in 25..55 {
            let side = if j < 40 { -1.0 } else { 1.0 };
            pose[3 * j + 2] = side * (0.6 + 0.5 * s(1.0, j as f64));
        }
        poses.extend_from_slice(&pose);
    }
    SmplxClip {
        fps,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![0.0; 10],
        flat_hand_mean: true,
        text: None,
    }
}

fn bench(c: &mut Criterion) {
    let spec = EmbodimentSpec::from_manifest_file(H1).expect("H1 manifest");
    let skeleton = HumanSkeleton::default_adult();
    let options = BodyRetargetOptions::default();
    let clip = clip(10.0, spec.rates().control_hz);
    let frames = clip.frames();

    let mut group = c.benchmark_group("body_retarget_h1");
    group.throughput(Throughput::Elements(frames as u64));
    group.sample_size(20);

    let mut retargeter = BodyRetargeter::new(&spec, &skeleton, &options).unwrap();
    group.bench_function("retarget_frame (body, IK on)", |b| {
        b.iter(|| {
            retargeter.reset();
            for k in 0..frames {
                black_box(retargeter.retarget_frame(clip.pose(k), [0.0; 3]).unwrap());
            }
        })
    });
    let mut no_ik = options.clone();
    no_ik.ik = None;
    let mut plain = BodyRetargeter::new(&spec, &skeleton, &no_ik).unwrap();
    group.bench_function("retarget_frame (body, IK off)", |b| {
        b.iter(|| {
            plain.reset();
            for k in 0..frames {
                black_box(plain.retarget_frame(clip.pose(k), [0.0; 3]).unwrap());
            }
        })
    });
    group.bench_function("retarget_clip (body)", |b| {
        b.iter(|| black_box(retarget_clip(&spec, &skeleton, &clip, &options).unwrap()))
    });

    let fixed = spec.default_configuration();
    let configs = spec.hand_retarget();
    let mut hands: Vec<HandRetargeter> = configs
        .iter()
        .map(|c| HandRetargeter::new(spec.model(), c, &fixed).unwrap())
        .collect();
    group.bench_function("retarget_clip_with_hands (body + 2 hands)", |b| {
        b.iter(|| {
            hands.iter_mut().for_each(HandRetargeter::reset);
            let mut stage = |input: &HandInput<'_>,
                             q: &mut [f64]|
             -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
                for hand in hands.iter_mut() {
                    let side: Side = hand.side();
                    let keypoints = input.keypoints(side)?;
                    hand.retarget(&operator_frame_keypoints(&keypoints, side))?;
                    for (&d, &v) in hand.dofs().iter().zip(hand.output()) {
                        q[d] = v;
                    }
                }
                Ok(())
            };
            black_box(
                retarget_clip_with_hands(&spec, &skeleton, &clip, &options, Some(&mut stage))
                    .unwrap(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
