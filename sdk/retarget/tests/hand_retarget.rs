//! Hand retargeting (dex-retargeting vector method) on the Linker hand, the L20 with mimic joints
//! and the hands of the 55-DoF H1. Run with `--nocapture` to see the measured figures.

use nalgebra::{Rotation3, Vector3};
use signbot_core::embodiment::{EmbodimentSpec, HandRetargetConfig};
use signbot_core::kinematics::{forward_kinematics, link_pose};
use signbot_core::side::Side;
use signbot_retarget::hand::{
    operator_frame_keypoints, signbot_palm_frame_keypoints, HandRetargetError, HandRetargeter,
    HandSolverOptions,
};

fn manifest(name: &str) -> EmbodimentSpec {
    let path = format!("{}/../../embodiments/{name}", env!("CARGO_MANIFEST_DIR"));
    EmbodimentSpec::from_manifest_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn linker() -> EmbodimentSpec {
    manifest("linker_hand/linker_hand.toml")
}

/// The configuration without the smoothing term: the data term alone, whose minimum is exact
/// for a reachable pose.
fn without_smoothing(config: &HandRetargetConfig) -> HandRetargetConfig {
    HandRetargetConfig {
        normal_delta: 0.0,
        ..config.clone()
    }
}

/// A small deterministic generator (xorshift64*), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn signed(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }

    fn rotation(&mut self) -> Rotation3<f64> {
        let axis = Vector3::new(self.signed(), self.signed(), self.signed());
        Rotation3::new(axis.normalize() * (std::f64::consts::PI * self.signed()))
    }
}

/// Joint limits of the configured DoFs.
fn limits(spec: &EmbodimentSpec, config: &HandRetargetConfig) -> Vec<(f64, f64)> {
    let model = spec.model();
    config
        .dofs
        .iter()
        .map(|&d| {
            let l = model.joints()[model.dof_joints()[d]].limits;
            (l.lower, l.upper)
        })
        .collect()
}

fn random_hand(rng: &mut Rng, limits: &[(f64, f64)]) -> Vec<f64> {
    limits
        .iter()
        .map(|&(lo, hi)| lo + (hi - lo) * rng.uniform())
        .collect()
}

/// The robot's vectors (task − origin) in the frame of the first origin link (the palm), by
/// forward kinematics of the full configuration `q` (empty: the default one) with the hand DoFs
/// set to `x`.
fn fk_vectors(
    spec: &EmbodimentSpec,
    config: &HandRetargetConfig,
    q: &[f64],
    x: &[f64],
) -> Vec<Vector3<f64>> {
    let model = spec.model();
    let mut q = if q.is_empty() {
        spec.default_configuration()
    } else {
        q.to_vec()
    };
    for (k, &d) in config.dofs.iter().enumerate() {
        q[model.q_offset() + d] = x[k];
    }
    let mut data = model.data();
    forward_kinematics(model, &mut data, &q).unwrap();
    let palm = link_pose(model, &data, config.origin_links[0]);
    (0..config.task_links.len())
        .map(|i| {
            let t = link_pose(model, &data, config.task_links[i]).translation;
            let o = link_pose(model, &data, config.origin_links[i]).translation;
            palm.rotation.transpose() * (t - o)
        })
        .collect()
}

/// Human keypoints whose configured vectors are `vectors / scaling`, the wrist at `wrist`.
fn keypoints_for(
    config: &HandRetargetConfig,
    vectors: &[Vector3<f64>],
    wrist: Vector3<f64>,
) -> [[f64; 3]; 21] {
    let mut kp = [[wrist.x, wrist.y, wrist.z]; 21];
    for (i, v) in vectors.iter().enumerate() {
        assert_eq!(config.human_origin[i], 0, "the test assumes wrist origins");
        let p = wrist + v / config.scaling;
        kp[config.human_task[i]] = [p.x, p.y, p.z];
    }
    kp
}

fn max_error(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

/// Mean and max.
fn summary(values: &[f64]) -> (f64, f64) {
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    (mean, values.iter().copied().fold(0.0, f64::max))
}

/// Retargets `trials` random reachable poses, each from a fresh start (reset, one frame), and
/// returns the worst fingertip-vector error of each [m] and the mean evaluations per solve.
fn known_answer(
    spec: &EmbodimentSpec,
    config: &HandRetargetConfig,
    fixed_q: &[f64],
    trials: usize,
    seed: u64,
) -> (Vec<f64>, f64) {
    let lim = limits(spec, config);
    let mut hand = HandRetargeter::new(spec.model(), config, fixed_q).unwrap();
    let mut rng = Rng(seed);
    let mut evaluations = 0;
    let errors = (0..trials)
        .map(|_| {
            let x = random_hand(&mut rng, &lim);
            let wanted = fk_vectors(spec, config, fixed_q, &x);
            let wrist = Vector3::new(rng.signed(), rng.signed(), rng.signed()) * 0.1;
            hand.reset();
            let got = hand
                .retarget(&keypoints_for(config, &wanted, wrist))
                .unwrap()
                .to_vec();
            evaluations += hand.last_stats().evaluations;
            // The first output of a clip is the unfiltered solution, clipped to the limits.
            let clipped: Vec<f64> = hand
                .solution()
                .iter()
                .zip(&lim)
                .map(|(x, l)| x.clamp(l.0, l.1))
                .collect();
            assert_eq!(got, clipped);
            max_error(&fk_vectors(spec, config, fixed_q, &got), &wanted)
        })
        .collect();
    (errors, evaluations as f64 / trials as f64)
}

/// Like [`known_answer`], the worst error over the non-thumb vectors only.
fn known_answer_fingers(
    spec: &EmbodimentSpec,
    config: &HandRetargetConfig,
    trials: usize,
    seed: u64,
) -> f64 {
    let lim = limits(spec, config);
    let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let mut rng = Rng(seed);
    let fingers: Vec<usize> = (0..config.task_links.len())
        .filter(|&i| config.human_task[i] != 4)
        .collect();
    let mut worst = 0.0_f64;
    for _ in 0..trials {
        let x = random_hand(&mut rng, &lim);
        let wanted = fk_vectors(spec, config, &[], &x);
        let wrist = Vector3::new(rng.signed(), rng.signed(), rng.signed()) * 0.1;
        hand.reset();
        let got = hand
            .retarget(&keypoints_for(config, &wanted, wrist))
            .unwrap()
            .to_vec();
        let got = fk_vectors(spec, config, &[], &got);
        for &i in &fingers {
            worst = worst.max((got[i] - wanted[i]).norm());
        }
    }
    worst
}

#[test]
fn reproduces_reachable_fingertip_vectors_of_the_linker_hand() {
    let spec = linker();
    let config = without_smoothing(&spec.hand_retarget()[0]);
    let (errors, evaluations) = known_answer(&spec, &config, &[], 200, 7);
    let (mean, max) = summary(&errors);
    println!(
        "linker right, 200 random poses, one frame from the mid-range start: \
         fingertip-vector error mean {:.4} mm, max {:.4} mm, {evaluations:.1} evaluations/solve",
        mean * 1e3,
        max * 1e3
    );
    assert!(max < 2e-3, "max error {max}");
    assert!(mean < 0.1e-3, "mean error {mean}");
}

#[test]
fn the_smoothing_term_converges_on_a_held_pose() {
    // With λ = 4e-3 (the manifest's normal_delta) the first frame from the mid-range start is
    // pulled towards that start, by design; a held pose then converges frame by frame.
    let spec = linker();
    let config = &spec.hand_retarget()[0];
    assert_eq!(config.normal_delta, 4e-3);
    let lim = limits(&spec, config);
    let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let mut rng = Rng(5);
    let checkpoints = [1, 10, 30, 60];
    let mut errors = vec![Vec::new(); checkpoints.len()];
    for _ in 0..100 {
        let x = random_hand(&mut rng, &lim);
        let wanted = fk_vectors(&spec, config, &[], &x);
        let kp = keypoints_for(config, &wanted, Vector3::zeros());
        hand.reset();
        for frame in 1..=60 {
            let y = hand.retarget(&kp).unwrap().to_vec();
            if let Some(c) = checkpoints.iter().position(|&c| c == frame) {
                errors[c].push(max_error(&fk_vectors(&spec, config, &[], &y), &wanted));
            }
        }
    }
    let figures: Vec<(f64, f64)> = errors.iter().map(|e| summary(e)).collect();
    for (c, (mean, max)) in checkpoints.iter().zip(&figures) {
        println!(
            "held pose, filtered output after {c:2} frames: mean {:.3} mm, max {:.3} mm",
            mean * 1e3,
            max * 1e3
        );
    }
    assert!(
        figures[0].0 > 3e-3,
        "the smoothing term biases the first frame"
    );
    assert!(figures.windows(2).all(|w| w[1].0 < w[0].0));
    let (mean, max) = figures[3];
    assert!(mean < 0.5e-3 && max < 2e-3, "{mean} {max}");
}

#[test]
fn warm_start_makes_a_repeated_frame_cheap() {
    let spec = linker();
    let config = &spec.hand_retarget()[0];
    let lim = limits(&spec, config);
    let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let mut rng = Rng(3);
    let (mut cold, mut warm) = (0, 0);
    for _ in 0..50 {
        let wanted = fk_vectors(&spec, config, &[], &random_hand(&mut rng, &lim));
        let kp = keypoints_for(config, &wanted, Vector3::zeros());
        hand.reset();
        hand.retarget(&kp).unwrap();
        let first = hand.last_stats();
        let solution = hand.solution().to_vec();
        hand.retarget(&kp).unwrap();
        let second = hand.last_stats();
        assert!(
            second.evaluations < first.evaluations,
            "{first:?} {second:?}"
        );
        assert!(second.evaluations <= 4, "{second:?}");
        // The repeated frame only moves by what the smoothing term held back.
        let moved = solution
            .iter()
            .zip(hand.solution())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(moved < 0.5, "{moved}");
        cold += first.evaluations;
        warm += second.evaluations;
    }
    println!(
        "evaluations per solve: cold start {:.2}, same frame again {:.2}",
        cold as f64 / 50.0,
        warm as f64 / 50.0
    );
}

#[test]
fn warm_start_is_cheaper_than_cold_starts_on_a_smooth_motion() {
    let spec = linker();
    let config = &spec.hand_retarget()[0];
    let lim = limits(&spec, config);
    let mut rng = Rng(9);
    let (a, b) = (random_hand(&mut rng, &lim), random_hand(&mut rng, &lim));
    let frames: Vec<_> = (0..60)
        .map(|k| {
            let s = 0.5 - 0.5 * (std::f64::consts::PI * k as f64 / 59.0).cos();
            let x: Vec<f64> = a.iter().zip(&b).map(|(p, q)| p + s * (q - p)).collect();
            keypoints_for(
                config,
                &fk_vectors(&spec, config, &[], &x),
                Vector3::zeros(),
            )
        })
        .collect();
    let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let (mut warm, mut cold) = (0, 0);
    for kp in &frames {
        hand.retarget(kp).unwrap();
        warm += hand.last_stats().evaluations;
    }
    for kp in &frames {
        hand.reset();
        hand.retarget(kp).unwrap();
        cold += hand.last_stats().evaluations;
    }
    println!(
        "smooth 60-frame motion: {:.2} evaluations/frame warm, {:.2} cold",
        warm as f64 / 60.0,
        cold as f64 / 60.0
    );
    assert!(10 * warm < 7 * cold, "warm {warm} cold {cold}");
}

#[test]
fn output_stays_within_the_joint_limits_when_the_optimum_is_past_them() {
    // Fingertip vectors of poses at the joint limits: the optimiser's box (limits ± 1e-3) lets
    // the solution sit past a limit; what is written into a reference must not (it did, by up to
    // 1 mrad, on H1's fingers).
    let spec = linker();
    let config = &spec.hand_retarget()[0];
    let lim = limits(&spec, config);
    let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let mut past = 0usize;
    for corner in 0..8 {
        let pose: Vec<f64> = lim
            .iter()
            .enumerate()
            .map(|(k, &(lo, hi))| if (corner >> (k % 3)) & 1 == 1 { hi } else { lo })
            .collect();
        let wanted = fk_vectors(&spec, config, &[], &pose);
        for _ in 0..20 {
            let y = hand
                .retarget(&keypoints_for(config, &wanted, Vector3::zeros()))
                .unwrap()
                .to_vec();
            for (k, (&v, &(lo, hi))) in y.iter().zip(&lim).enumerate() {
                assert!(lo <= v && v <= hi, "DoF {k}: {v} outside [{lo}, {hi}]");
            }
            let x = hand.solution();
            past += x
                .iter()
                .zip(&lim)
                .filter(|(v, l)| **v < l.0 || **v > l.1)
                .count();
        }
    }
    // The case this guards: the unclipped solution does leave the limits here.
    assert!(
        past > 0,
        "no solution went past a limit: the test no longer tests the clip"
    );
}

#[test]
fn low_pass_filter_follows_its_recurrence() {
    let spec = linker();
    let config = &spec.hand_retarget()[0];
    let alpha = config.low_pass_alpha;
    assert_eq!(alpha, 0.8);
    let lim = limits(&spec, config);
    let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let mut rng = Rng(21);
    for _clip in 0..2 {
        hand.reset();
        let mut previous: Option<Vec<f64>> = None;
        for _ in 0..8 {
            let wanted = fk_vectors(&spec, config, &[], &random_hand(&mut rng, &lim));
            let y = hand
                .retarget(&keypoints_for(config, &wanted, Vector3::zeros()))
                .unwrap()
                .to_vec();
            let x = hand.solution();
            match &previous {
                // y₀ = clip(x₀), also after a reset.
                None => {
                    for k in 0..y.len() {
                        assert_eq!(y[k], x[k].clamp(lim[k].0, lim[k].1), "{k}");
                    }
                }
                Some(prev) => {
                    for k in 0..y.len() {
                        let expected =
                            (prev[k] + alpha * (x[k] - prev[k])).clamp(lim[k].0, lim[k].1);
                        assert!((y[k] - expected).abs() < 1e-15, "{k}: {} {expected}", y[k]);
                    }
                    assert!(y != x, "the filter lags the solution");
                }
            }
            assert_eq!(hand.output(), &y[..]);
            previous = Some(y);
        }
    }
    // α = 1: no filtering.
    let unfiltered = HandRetargetConfig {
        low_pass_alpha: 1.0,
        ..config.clone()
    };
    let mut hand = HandRetargeter::new(spec.model(), &unfiltered, &[]).unwrap();
    for _ in 0..3 {
        let wanted = fk_vectors(&spec, config, &[], &random_hand(&mut rng, &lim));
        let y = hand
            .retarget(&keypoints_for(config, &wanted, Vector3::zeros()))
            .unwrap()
            .to_vec();
        assert_eq!(y, hand.solution());
    }
}

#[test]
fn mimic_joints_of_the_l20_follow_their_sources() {
    let spec = manifest("linker_hand/linker_hand_l20.toml");
    let model = spec.model();
    assert!(model.has_mimic());
    let config = without_smoothing(&spec.hand_retarget()[0]);
    assert_eq!(config.dofs.len(), 16, "mimic joints take no DoF");
    let (errors, evaluations) = known_answer(&spec, &config, &[], 100, 13);
    let (mean, max) = summary(&errors);
    let misses = errors.iter().filter(|&&e| e >= 2e-3).count();
    println!(
        "L20 (mimic joints), 100 random poses: fingertip-vector error mean {:.4} mm, max {:.4} mm, \
         {misses} above 2 mm, {evaluations:.1} evaluations/solve",
        mean * 1e3,
        max * 1e3
    );
    // The L20 thumb (four joints, two of them crossing near its lower limits) has local minima a
    // solve from the mid-range start can end in (measured: 2 of these 100 poses, in the thumb
    // vector only, 2.1 and 7.8 mm); the finger vectors, whose distal joints are mimic joints, are
    // always reproduced.
    assert!(misses <= 3, "{misses} poses above 2 mm");
    let fingers = known_answer_fingers(&spec, &config, 100, 13);
    println!(
        "L20 finger vectors (thumb excluded): max {:.4} mm",
        fingers * 1e3
    );
    assert!(fingers < 2e-3, "{fingers}");
    // The output drives the mimic joints through the model: index_joint3 = 1.06399 index_joint2.
    let mut hand = HandRetargeter::new(model, &spec.hand_retarget()[0], &[]).unwrap();
    let x = random_hand(&mut Rng(2), &limits(&spec, &config));
    let wanted = fk_vectors(&spec, &config, &[], &x);
    hand.retarget(&keypoints_for(&config, &wanted, Vector3::zeros()))
        .unwrap();
    let mut q = spec.default_configuration();
    hand.write_configuration(&mut q);
    let mut data = model.data();
    forward_kinematics(model, &mut data, &q).unwrap();
    let j2 = q[model.dof_id("index_joint2").unwrap()];
    let link2 = model.link_id("index_Link2").unwrap();
    let link3 = model.link_id("index_Link3").unwrap();
    let joint3 = &model.joints()[model.joint_id("index_joint3").unwrap()];
    let relative = link_pose(model, &data, link2).rotation.transpose()
        * link_pose(model, &data, link3).rotation;
    let joint_rotation = joint3.origin.rotation.transpose() * relative;
    let expected = Rotation3::new(joint3.axis * (1.06399 * j2)).into_inner();
    assert!(j2 > 0.05, "a bent finger: {j2}");
    assert!((joint_rotation - expected).norm() < 1e-9);
}

#[test]
fn h1_hands_retarget_inside_the_55_dof_model_with_the_body_fixed() {
    let spec = manifest("h1/h1.toml");
    let model = spec.model();
    assert_eq!(model.dof(), 55);
    let q0 = spec.default_configuration();
    for config in spec.hand_retarget() {
        assert_eq!(config.dofs.len(), 15);
        let plain = without_smoothing(config);
        let (errors, evaluations) = known_answer(&spec, &plain, &q0, 50, 17);
        let (mean, max) = summary(&errors);
        println!(
            "H1 {:?} hand, 50 random poses: fingertip-vector error mean {:.4} mm, max {:.4} mm, \
             {evaluations:.1} evaluations/solve",
            config.side,
            mean * 1e3,
            max * 1e3
        );
        assert!(max < 2e-3, "{:?}: max error {max}", config.side);

        // The body stays where it was, and the result does not depend on it: the vectors are
        // compared in the palm frame.
        let mut hand = HandRetargeter::new(model, config, &q0).unwrap();
        assert_eq!(
            model.links()[hand.palm_link()].name,
            config_palm_name(config.side)
        );
        let lim = limits(&spec, config);
        let mut rng = Rng(23);
        let frames: Vec<_> = (0..5)
            .map(|_| {
                let w = fk_vectors(&spec, config, &q0, &random_hand(&mut rng, &lim));
                keypoints_for(config, &w, Vector3::zeros())
            })
            .collect();
        let outputs: Vec<Vec<f64>> = frames
            .iter()
            .map(|kp| hand.retarget(kp).unwrap().to_vec())
            .collect();
        let mut q = q0.clone();
        hand.write_configuration(&mut q);
        let hand_q: Vec<usize> = config.dofs.iter().map(|d| model.q_offset() + d).collect();
        for i in 0..q.len() {
            if !hand_q.contains(&i) {
                assert_eq!(q[i], q0[i], "body coordinate {i} moved");
            }
        }
        let mut moved_body = q0.clone();
        for (i, v) in moved_body.iter_mut().enumerate().skip(model.q_offset()) {
            if !hand_q.contains(&i) {
                *v += 0.4 * rng.signed();
            }
        }
        let mut other = HandRetargeter::new(model, config, &moved_body).unwrap();
        for (kp, expected) in frames.iter().zip(&outputs) {
            let y = other.retarget(kp).unwrap();
            for (a, b) in y.iter().zip(expected) {
                assert!((a - b).abs() < 1e-6, "{a} {b}");
            }
        }
    }
}

fn config_palm_name(side: Side) -> &'static str {
    match side {
        Side::Left => "L_base_link",
        Side::Right => "R_base_link",
    }
}

#[test]
fn non_finite_keypoints_are_errors_and_leave_the_state_alone() {
    let spec = linker();
    let config = &spec.hand_retarget()[0];
    let wanted = fk_vectors(&spec, config, &[], &[0.5; 15]);
    let kp = keypoints_for(config, &wanted, Vector3::zeros());
    let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let mut reference = hand.clone();
    hand.retarget(&kp).unwrap();
    reference.retarget(&kp).unwrap();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut broken = kp;
        broken[12][1] = bad;
        match hand.retarget(&broken) {
            Err(HandRetargetError::NonFiniteKeypoint { index, axis, .. }) => {
                assert_eq!((index, axis), (12, 1));
            }
            other => panic!("{other:?}"),
        }
    }
    // Even a keypoint no vector uses is rejected.
    let mut broken = kp;
    broken[2][0] = f64::NAN;
    assert!(hand.retarget(&broken).is_err());
    assert_eq!(
        hand.retarget(&kp).unwrap(),
        reference.retarget(&kp).unwrap()
    );
    // A degenerate palm gives NaN operator coordinates, hence an error too.
    let flat = [[0.0; 3]; 21];
    let op = operator_frame_keypoints(&flat, Side::Right);
    assert!(matches!(
        hand.retarget(&op),
        Err(HandRetargetError::NonFiniteKeypoint { .. })
    ));
}

#[test]
fn bad_configurations_are_errors() {
    let spec = linker();
    let model = spec.model();
    let config = &spec.hand_retarget()[0];
    let err = HandRetargeter::new(model, config, &[0.0; 3]).unwrap_err();
    assert!(
        matches!(err, HandRetargetError::FixedConfiguration { .. }),
        "{err}"
    );
    let mut nan_q = vec![0.0; model.nq()];
    nan_q[config.dofs[0]] = f64::NAN; // an optimised DoF: ignored
    HandRetargeter::new(model, config, &nan_q).unwrap();

    type Check = fn(&HandRetargetError) -> bool;
    let cases: Vec<(HandRetargetConfig, Check)> = vec![
        (
            HandRetargetConfig {
                scaling: 0.0,
                ..config.clone()
            },
            |e| {
                matches!(
                    e,
                    HandRetargetError::InvalidParameter {
                        name: "scaling",
                        ..
                    }
                )
            },
        ),
        (
            HandRetargetConfig {
                low_pass_alpha: 1.5,
                ..config.clone()
            },
            |e| {
                matches!(
                    e,
                    HandRetargetError::InvalidParameter {
                        name: "low_pass_alpha",
                        ..
                    }
                )
            },
        ),
        (
            HandRetargetConfig {
                dofs: vec![0, 99],
                ..config.clone()
            },
            |e| matches!(e, HandRetargetError::DofOutOfRange { dof: 99, .. }),
        ),
        (
            HandRetargetConfig {
                dofs: vec![0, 0],
                ..config.clone()
            },
            |e| matches!(e, HandRetargetError::DuplicateDof { dof: 0, .. }),
        ),
        (
            HandRetargetConfig {
                human_task: vec![4, 8, 12, 16, 21],
                ..config.clone()
            },
            |e| matches!(e, HandRetargetError::KeypointOutOfRange { index: 21 }),
        ),
        (
            HandRetargetConfig {
                task_links: vec![],
                ..config.clone()
            },
            |e| matches!(e, HandRetargetError::NoVectors),
        ),
        (
            HandRetargetConfig {
                // Only the index finger is optimised: the thumb tip cannot follow.
                dofs: vec![model.dof_id("index_joint1").unwrap()],
                ..config.clone()
            },
            |e| matches!(e, HandRetargetError::TaskLinkNotMoved { .. }),
        ),
    ];
    for (bad, check) in cases {
        let err = HandRetargeter::new(model, &bad, &[]).unwrap_err();
        assert!(check(&err), "{err}");
    }
    let options = HandSolverOptions {
        ftol_abs: f64::NAN,
        ..Default::default()
    };
    assert!(HandRetargeter::with_options(model, config, &[], options).is_err());
}

// ---------------------------------------------------------------------------------------------
// Operator frame.

/// An idealised right hand in operator coordinates: +z wrist → middle finger, +y towards the
/// thumb, fingers flexed towards +x (the palm normal); the middle MCP on the z axis and the
/// index MCP in the yz plane, so the palm-plane frame is exactly these axes.
fn operator_right_hand() -> [[f64; 3]; 21] {
    let mut kp = [[0.0; 3]; 21];
    kp[1] = [0.01, 0.025, 0.03];
    kp[2] = [0.02, 0.045, 0.05];
    kp[3] = [0.03, 0.055, 0.07];
    kp[4] = [0.04, 0.06, 0.09];
    for (finger, (y, mcp_z, flex)) in [
        (0.025, 0.09, 0.3),
        (0.0, 0.095, 0.5),
        (-0.02, 0.09, 0.8),
        (-0.038, 0.082, 1.1),
    ]
    .into_iter()
    .enumerate()
    {
        let base = 5 + 4 * finger;
        kp[base] = [0.0, y, mcp_z];
        let (mut x, mut z, mut angle) = (0.0, mcp_z, 0.0);
        for (segment, length) in [0.045, 0.028, 0.022].into_iter().enumerate() {
            angle += flex * (1.0 + 0.3 * segment as f64);
            let a: f64 = angle;
            x += length * a.sin();
            z += length * a.cos();
            kp[base + 1 + segment] = [x, y, z];
        }
    }
    kp
}

fn mirror_y(kp: &[[f64; 3]; 21]) -> [[f64; 3]; 21] {
    kp.map(|p| [p[0], -p[1], p[2]])
}

fn transform(kp: &[[f64; 3]; 21], r: &Rotation3<f64>, t: Vector3<f64>) -> [[f64; 3]; 21] {
    kp.map(|p| {
        let w = r * Vector3::new(p[0], p[1], p[2]) + t;
        [w.x, w.y, w.z]
    })
}

fn max_diff(a: &[[f64; 3]; 21], b: &[[f64; 3]; 21]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn operator_frame_undoes_any_rigid_motion() {
    let right = operator_right_hand();
    // A left hand in its own operator frame: the mirror image (+y from the thumb to the little
    // finger, as on the left Linker palm).
    let left = mirror_y(&right);
    let mut rng = Rng(31);
    for _ in 0..20 {
        let r = rng.rotation();
        let t = Vector3::new(rng.signed(), rng.signed(), rng.signed());
        let got = operator_frame_keypoints(&transform(&right, &r, t), Side::Right);
        assert!(max_diff(&got, &right) < 1e-12);
        let got = operator_frame_keypoints(&transform(&left, &r, t), Side::Left);
        assert!(max_diff(&got, &left) < 1e-12);
        // A right hand mirrored in the world is a left hand.
        let mirrored = transform(&right, &r, t).map(|p| [-p[0], p[1], p[2]]);
        let got = operator_frame_keypoints(&mirrored, Side::Left);
        assert!(max_diff(&got, &left) < 1e-12);
        // Read with the wrong side, a hand comes out mirrored and upside down in x.
        let wrong = operator_frame_keypoints(&transform(&right, &r, t), Side::Left);
        assert!(max_diff(&wrong, &right.map(|p| [-p[0], -p[1], p[2]])) < 1e-12);
    }
    // Palm normal out of the palm: the flexed fingertips lie on +x.
    for tip in [8, 12, 16, 20] {
        assert!(right[tip][0] > 0.02);
    }
}

#[test]
fn signbot_frame_matches_the_operator_frame_for_a_bent_middle_finger() {
    let right = operator_right_hand();
    let mut rng = Rng(37);
    for _ in 0..20 {
        let r = rng.rotation();
        let t = Vector3::new(rng.signed(), rng.signed(), rng.signed());
        let world = transform(&right, &r, t);
        let got = signbot_palm_frame_keypoints(&world);
        assert!(max_diff(&got, &right) < 1e-12);
        // The same rule on a left hand (no mirroring): +z along the middle finger, +x its flexion.
        let left = signbot_palm_frame_keypoints(&mirror_y(&world));
        assert!(left[9][0].abs() < 1e-12 && left[9][1].abs() < 1e-12 && left[9][2] > 0.0);
        assert!(left[11][1].abs() < 1e-12 && left[11][0] > 0.0);
    }
    // Pointing straight down (−z): the antiparallel case is aligned too.
    let down = transform(
        &right,
        &Rotation3::new(Vector3::x() * std::f64::consts::PI),
        Vector3::zeros(),
    );
    let got = signbot_palm_frame_keypoints(&down);
    assert!(max_diff(&got, &right) < 1e-12);
}

#[test]
fn signbot_frame_is_unstable_for_a_straight_middle_finger() {
    // Straighten the middle finger along z; its DIP then sits 0.1 mm off the axis, once towards
    // +x + y and once towards +x − y: a sub-millimetre difference.
    let mut hand = operator_right_hand();
    for (k, z) in [(10, 0.14), (11, 0.168), (12, 0.19)] {
        hand[k] = [0.0, 0.0, z];
    }
    let mut a = hand;
    a[11] = [1e-4, 1e-4, 0.168];
    let mut b = hand;
    b[11] = [1e-4, -1e-4, 0.168];
    let (sa, sb) = (
        signbot_palm_frame_keypoints(&a),
        signbot_palm_frame_keypoints(&b),
    );
    let (oa, ob) = (
        operator_frame_keypoints(&a, Side::Right),
        operator_frame_keypoints(&b, Side::Right),
    );
    // SignBot's frame turns by 90° about z: the thumb tip jumps by centimetres.
    let jump =
        |p: &[[f64; 3]; 21], q: &[[f64; 3]; 21]| (Vector3::from(p[4]) - Vector3::from(q[4])).norm();
    println!(
        "0.2 mm DIP change: thumb tip moves {:.1} mm in SignBot's frame, {:.1e} mm in the operator frame",
        jump(&sa, &sb) * 1e3,
        jump(&oa, &ob) * 1e3
    );
    assert!(jump(&sa, &sb) > 0.05);
    assert!(jump(&oa, &ob) < 1e-12);
}
