//! Reference tracker cost: one `update` (one control tick) on H1's 45 upper-body DoFs (torso,
//! arms, extra wrists, Linker fingers) with default limits, following a moving reference.
//!
//! The reference: DoF j at time t = k·0.02 s sits at `mid + 0.15·range·sin(2π(0.3 + 0.01 j)t + j)`
//! with its exact velocity, so every tick brings a new target and a full Ruckig recalculation
//! per DoF (the tracker's real use). 1500 reference ticks (30 s) are precomputed and cycled.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use signbot_control::{
    ControlInput, JointTargets, ReferenceSample, ReferenceTracker, TrackerConfig, UpperTracker,
};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::sim::RobotState;

const DT: f64 = 0.02;
const TICKS: usize = 1500;

fn input<'a>(state: &'a RobotState, r: &'a ReferenceSample) -> ControlInput<'a> {
    ControlInput {
        time: r.time,
        period: DT,
        state,
        reference: r,
        preview: r,
    }
}

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
    let spec = EmbodimentSpec::from_manifest_file(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let model = spec.model();
    let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
    assert_eq!(tracker.dofs().len(), 45);
    let bounds: Vec<(usize, f64, f64)> = tracker
        .tracked()
        .iter()
        .map(|t| (t.dof, t.lower, t.upper))
        .collect();
    let samples: Vec<ReferenceSample> = (0..TICKS)
        .map(|k| {
            let t = k as f64 * DT;
            let mut r = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
            r.time = t;
            r.q.copy_from_slice(spec.default_pose());
            for (i, &(j, lo, hi)) in bounds.iter().enumerate() {
                let w = 2.0 * PI * (0.3 + 0.01 * i as f64);
                let amp = 0.15 * (hi - lo);
                r.q[j] = 0.5 * (lo + hi) + amp * (w * t + i as f64).sin();
                r.qd[j] = amp * w * (w * t + i as f64).cos();
            }
            r
        })
        .collect();
    let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
    let offset = model.nq() - model.dof();
    state.q[offset..].copy_from_slice(&samples[0].q);
    let mut out = JointTargets::new(spec.default_pose());
    tracker.reset(&input(&state, &samples[0])).unwrap();
    let mut k = 0;
    c.bench_function("tracker/h1_upper_45dof_update", |b| {
        b.iter(|| {
            k = (k + 1) % TICKS;
            tracker
                .update(black_box(&input(&state, &samples[k])), &mut out)
                .unwrap();
            black_box(&out);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
