//! Hand retargeting throughput: frames per second on a smooth synthetic 300-frame keypoint
//! sequence with warm start, single thread.
//!
//! - `hand_retarget/linker_right/<solver>`: one Linker hand (15 DoF, standalone URDF) per solver;
//! - `hand_retarget/h1_both_hands`: both hands of the 55-DoF H1, body fixed at its default pose.
//!
//! Criterion reports the throughput in frames/s ("elem/s"). Before timing, each case prints the
//! mean objective evaluations per frame and the fingertip-vector errors on the sequence.
//! `scripts/bench/dex_retargeting_timing.py` times dex-retargeting on the same keypoints (the same
//! formula, evaluated with pinocchio's forward kinematics).
//!
//! The sequence (shared with the Python script): frame k at t = k/30 s; joint j of
//! [`JOINTS`] at `lo + (hi − lo)(0.5 + 0.4 sin(2π(0.3 + 0.05 j) t + 0.9 j))`; human keypoint of
//! vector i (thumb, index, middle, ring, little tip; wrist 0 at the origin) at
//! `R_palmᵀ(p_tip − p_palm)/s + 3 mm · (sin(1.3t + i), cos(0.7t + 2i), sin(0.5t + 3i))`, so the
//! targets are near the hand's workspace but not exactly reachable.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Vector3;
use signbot_core::embodiment::{EmbodimentSpec, HandRetargetConfig};
use signbot_core::kinematics::{forward_kinematics, link_pose};
use signbot_retarget::hand::{HandRetargeter, HandSolver, HandSolverOptions};

/// The SignBot target joints, in its configuration's order (the phase index of the formula).
const JOINTS: [&str; 15] = [
    "thumb_joint1",
    "thumb_joint3",
    "thumb_joint4",
    "index_joint1",
    "index_joint2",
    "index_joint3",
    "middle_joint1",
    "middle_joint2",
    "middle_joint3",
    "ring_joint1",
    "ring_joint2",
    "ring_joint3",
    "little_joint1",
    "little_joint2",
    "little_joint3",
];
const FRAMES: usize = 300;
const FPS: f64 = 30.0;

fn manifest(name: &str) -> EmbodimentSpec {
    let path = format!("{}/../../embodiments/{name}", env!("CARGO_MANIFEST_DIR"));
    EmbodimentSpec::from_manifest_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The keypoint sequence of one hand; `prefix` is the joint-name prefix inside the model
/// (`"L_"` for the H1's left hand).
fn sequence(
    spec: &EmbodimentSpec,
    config: &HandRetargetConfig,
    prefix: &str,
) -> Vec<[[f64; 3]; 21]> {
    let model = spec.model();
    let mut q = spec.default_configuration();
    let mut data = model.data();
    (0..FRAMES)
        .map(|k| {
            let t = k as f64 / FPS;
            for (j, name) in JOINTS.iter().enumerate() {
                let dof = model
                    .dof_id(&format!("{prefix}{name}"))
                    .unwrap_or_else(|| panic!("no joint {prefix}{name}"));
                let l = model.joints()[model.dof_joints()[dof]].limits;
                let phase =
                    2.0 * std::f64::consts::PI * (0.3 + 0.05 * j as f64) * t + 0.9 * j as f64;
                q[model.q_offset() + dof] =
                    l.lower + (l.upper - l.lower) * (0.5 + 0.4 * phase.sin());
            }
            forward_kinematics(model, &mut data, &q).unwrap();
            let palm = link_pose(model, &data, config.origin_links[0]);
            let mut kp = [[0.0; 3]; 21];
            for (i, (&task, &human)) in config.task_links.iter().zip(&config.human_task).enumerate()
            {
                let v = palm.rotation.transpose()
                    * (link_pose(model, &data, task).translation - palm.translation);
                let fi = i as f64;
                let noise = Vector3::new(
                    (1.3 * t + fi).sin(),
                    (0.7 * t + 2.0 * fi).cos(),
                    (0.5 * t + 3.0 * fi).sin(),
                );
                let p = v / config.scaling + noise * 0.003;
                kp[human] = [p.x, p.y, p.z];
            }
            kp
        })
        .collect()
}

/// Mean evaluations per frame and fingertip-vector errors (unfiltered solution vs the scaled
/// human vectors) over the sequence.
fn report(
    label: &str,
    hand: &mut HandRetargeter,
    config: &HandRetargetConfig,
    frames: &[[[f64; 3]; 21]],
) {
    hand.reset();
    let (mut evals, mut sum, mut max, mut count) = (0usize, 0.0, 0.0_f64, 0usize);
    for kp in frames {
        hand.retarget(kp).unwrap();
        evals += hand.last_stats().evaluations;
        let x = hand.solution().to_vec();
        let robot = hand.robot_vectors(&x).unwrap();
        for (i, r) in robot.iter().enumerate() {
            let (o, t) = (kp[config.human_origin[i]], kp[config.human_task[i]]);
            let target = Vector3::new(t[0] - o[0], t[1] - o[1], t[2] - o[2]) * config.scaling;
            let e = (Vector3::new(r[0], r[1], r[2]) - target).norm();
            sum += e;
            max = max.max(e);
            count += 1;
        }
    }
    eprintln!(
        "{label}: {:.2} evaluations/frame, fingertip-vector error mean {:.3} mm, max {:.3} mm",
        evals as f64 / frames.len() as f64,
        sum / count as f64 * 1e3,
        max * 1e3
    );
}

fn run(hand: &mut HandRetargeter, frames: &[[[f64; 3]; 21]]) {
    hand.reset();
    for kp in frames {
        black_box(hand.retarget(black_box(kp)).unwrap());
    }
}

fn bench(c: &mut Criterion) {
    let linker = manifest("linker_hand/linker_hand.toml");
    let config = &linker.hand_retarget()[0];
    let frames = sequence(&linker, config, "");
    let mut group = c.benchmark_group("hand_retarget/linker_right");
    group.throughput(Throughput::Elements(FRAMES as u64));
    for (name, solver) in [
        ("gauss_newton", HandSolver::ProjectedGaussNewton),
        ("lbfgs", HandSolver::ProjectedLbfgs),
        ("gradient", HandSolver::ProjectedGradient),
    ] {
        let options = HandSolverOptions {
            solver,
            ..Default::default()
        };
        let mut hand = HandRetargeter::with_options(linker.model(), config, &[], options).unwrap();
        report(&format!("linker_right/{name}"), &mut hand, config, &frames);
        group.bench_function(name, |b| b.iter(|| run(&mut hand, &frames)));
    }
    group.finish();

    let h1 = manifest("h1/h1.toml");
    let q = h1.default_configuration();
    let mut hands: Vec<(HandRetargeter, Vec<[[f64; 3]; 21]>)> = h1
        .hand_retarget()
        .iter()
        .map(|config| {
            let prefix = match config.side {
                signbot_core::side::Side::Left => "L_",
                signbot_core::side::Side::Right => "",
            };
            let mut hand = HandRetargeter::new(h1.model(), config, &q).unwrap();
            let frames = sequence(&h1, config, prefix);
            report(&format!("h1/{:?}", config.side), &mut hand, config, &frames);
            (hand, frames)
        })
        .collect();
    let mut group = c.benchmark_group("hand_retarget");
    group.throughput(Throughput::Elements(FRAMES as u64));
    group.bench_function("h1_both_hands", |b| {
        b.iter(|| {
            for (hand, frames) in hands.iter_mut() {
                run(hand, frames);
            }
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(4)).sample_size(30);
    targets = bench
}
criterion_main!(benches);
