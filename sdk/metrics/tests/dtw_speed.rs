//! DTW on long sequences: the fast per-pair costs give the same values as [`frame_error`] on
//! every pair, and a timing of `metrics motion`'s work at 1,000 × 1,000 frames (run it with
//! `cargo test --release -p signbot-metrics --test dtw_speed -- --ignored --nocapture`).

use nalgebra::Vector3;
use signbot_metrics::motion::{
    dtw, dtw_jpe, dtw_pa_jpe, frame_error, jpe_metrics, Alignment, KeypointSeq, SOKE_BODY_JOINTS,
};

/// A deterministic wavy motion of `joints` points over `frames` frames (phase `phase`).
fn motion(frames: usize, joints: usize, phase: f64) -> KeypointSeq {
    let mut points = Vec::with_capacity(frames * joints);
    for f in 0..frames {
        let t = f as f64 * 0.03 + phase;
        for j in 0..joints {
            let k = j as f64;
            points.push(Vector3::new(
                (t * (1.0 + 0.1 * k)).sin() + 0.3 * k,
                (t * 0.7 + k).cos() * (1.0 + 0.05 * k),
                0.2 * (t * 1.3 - k).sin() + 0.1 * k * k.sqrt(),
            ));
        }
    }
    KeypointSeq::new(joints, points).expect("a sequence")
}

/// `seq` with every point moved by `f`.
fn mapped(seq: &KeypointSeq, f: impl Fn(&Vector3<f64>) -> Vector3<f64>) -> KeypointSeq {
    let points = (0..seq.frames())
        .flat_map(|i| seq.frame(i).iter().map(&f).collect::<Vec<_>>())
        .collect();
    KeypointSeq::new(seq.joints(), points).unwrap()
}

#[test]
fn dtw_costs_are_the_frame_errors_of_every_pair() {
    let (pred, reference) = (motion(23, 55, 0.4), motion(17, 55, 1.9));
    assert_same_as_frame_errors(&pred, &reference);
    // Planar and collinear frames: repeated eigenvalues, where the fast fit defers to the SVD.
    let planar = |p: &Vector3<f64>| Vector3::new(p.x, p.y, 0.0);
    assert_same_as_frame_errors(&mapped(&pred, planar), &mapped(&reference, planar));
    let line = |p: &Vector3<f64>| Vector3::new(1.0, 2.0, -0.5) * p.x;
    assert_same_as_frame_errors(&mapped(&pred, line), &mapped(&reference, line));
}

fn assert_same_as_frame_errors(pred: &KeypointSeq, reference: &KeypointSeq) {
    let subset = Some(&SOKE_BODY_JOINTS[..]);
    for alignment in [Alignment::Translation { joint: 0 }, Alignment::Procrustes] {
        let naive = dtw(pred.frames(), reference.frames(), |i, j| {
            frame_error(pred.frame(i), reference.frame(j), alignment, subset).unwrap()
        })
        .unwrap();
        let fast = match alignment {
            Alignment::Procrustes => dtw_pa_jpe(pred, reference, subset),
            _ => dtw_jpe(pred, reference, 0, subset),
        }
        .unwrap();
        assert_eq!(fast.path, naive.path, "{alignment:?}");
        let (a, b) = (fast.accumulated_cost, naive.accumulated_cost);
        assert!(
            (a - b).abs() <= 1e-12 * b.abs(),
            "{alignment:?}: {a} vs {b}"
        );
    }
}

/// The costs as `dtw_error` computed them before it kept per-frame features: [`frame_error`] of
/// every pair from scratch (the old cost, without its n × m cost table).
fn naive(
    pred: &KeypointSeq,
    reference: &KeypointSeq,
    alignment: Alignment,
    subset: Option<&[usize]>,
) -> f64 {
    dtw(pred.frames(), reference.frames(), |i, j| {
        frame_error(pred.frame(i), reference.frame(j), alignment, subset).unwrap()
    })
    .unwrap()
    .accumulated_cost
}

#[test]
#[ignore = "a timing: run in release with --ignored --nocapture"]
fn metrics_motion_at_1000_by_1000_frames() {
    let (mut before, mut after) = (0.0, 0.0);
    for (joints, subset) in [(55, Some(&SOKE_BODY_JOINTS[..])), (21, None), (21, None)] {
        let (pred, reference) = (motion(1000, joints, 0.0), motion(1000, joints, 0.5));
        let started = std::time::Instant::now();
        let old = [Alignment::Translation { joint: 0 }, Alignment::Procrustes]
            .map(|a| naive(&pred, &reference, a, subset));
        let old_s = started.elapsed().as_secs_f64();
        let started = std::time::Instant::now();
        let m = jpe_metrics(&pred, &reference, 0, subset).unwrap();
        let new_s = started.elapsed().as_secs_f64();
        before += old_s;
        after += new_s;
        println!(
            "{joints} joints: per pair {old_s:.3} s, per frame {new_s:.3} s; DTW-JPE {:.17e} vs {:.17e}, DTW-PA-JPE {:.17e} vs {:.17e}",
            old[0], m.dtw_jpe.accumulated_cost, old[1], m.dtw_pa_jpe.accumulated_cost
        );
    }
    println!(
        "body + two hands: per pair {before:.3} s, per frame {after:.3} s ({:.1}x)",
        before / after
    );
}
