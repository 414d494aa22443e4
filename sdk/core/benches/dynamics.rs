//! Kinematics and dynamics on a 55-DoF floating-base humanoid tree.
//!
//! `scripts/bench_vs_pinocchio.sh` runs this and times pinocchio on the same URDF and states in
//! the same run, then prints the ratio table.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use signbot_core::kinematics::{self, ReferenceFrame};
use signbot_core::model::{BaseJoint, RobotModel};
use signbot_core::{dynamics, model::ModelData};
use std::hint::black_box;

const URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/urdf/humanoid55_floating.urdf"
);

/// A deterministic state away from singularities (same formula as the pinocchio timing script).
fn state(model: &RobotModel) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut q = model.neutral_configuration();
    let (qo, vo) = (model.q_offset(), model.v_offset());
    // Base: position (0.1, -0.2, 1.0), quaternion xyzw normalized from (0.1, 0.2, 0.3, 0.9).
    let quat = [0.1_f64, 0.2, 0.3, 0.9];
    let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
    q[0] = 0.1;
    q[1] = -0.2;
    q[2] = 1.0;
    for k in 0..4 {
        q[3 + k] = quat[k] / n;
    }
    for i in 0..model.dof() {
        q[qo + i] = 0.3 * ((i as f64) * 0.7).sin();
    }
    let v = DVector::from_fn(model.nv(), |i, _| 0.5 * ((i as f64) * 1.3).cos());
    let a = DVector::from_fn(model.nv(), |i, _| 0.4 * ((i as f64) * 0.9).sin());
    let _ = vo;
    (q, v, a)
}

fn bench(c: &mut Criterion) {
    let model = RobotModel::from_urdf_file(URDF, BaseJoint::Floating).expect("benchmark URDF");
    assert_eq!(model.dof(), 55, "benchmark tree must have 55 joint DoF");
    let mut data: ModelData = model.data();
    let (q, v, a) = state(&model);
    let tau = dynamics::rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice())
        .expect("valid state")
        .clone();
    // The deepest frame: the last link in canonical order is a fingertip.
    let frame = model.links().len() - 1;

    let mut group = c.benchmark_group("humanoid55");
    group.bench_function("forward_kinematics", |b| {
        b.iter(|| {
            kinematics::forward_kinematics(&model, &mut data, black_box(q.as_slice())).unwrap()
        })
    });
    group.bench_function("frame_jacobian", |b| {
        b.iter(|| {
            kinematics::link_jacobian(
                &model,
                &mut data,
                black_box(q.as_slice()),
                frame,
                ReferenceFrame::LocalWorldAligned,
            )
            .map(|j| j[(0, 0)])
            .unwrap()
        })
    });
    group.bench_function("rnea", |b| {
        b.iter(|| {
            dynamics::rnea(
                &model,
                &mut data,
                black_box(q.as_slice()),
                v.as_slice(),
                a.as_slice(),
            )
            .map(|t| t[0])
            .unwrap()
        })
    });
    group.bench_function("crba", |b| {
        b.iter(|| {
            dynamics::crba(&model, &mut data, black_box(q.as_slice()))
                .map(|m| m[(0, 0)])
                .unwrap()
        })
    });
    group.bench_function("aba", |b| {
        b.iter(|| {
            dynamics::aba(
                &model,
                &mut data,
                black_box(q.as_slice()),
                v.as_slice(),
                tau.as_slice(),
            )
            .map(|t| t[0])
            .unwrap()
        })
    });
    group.bench_function("center_of_mass_jacobian", |b| {
        b.iter(|| {
            kinematics::center_of_mass_jacobian(&model, &mut data, black_box(q.as_slice()))
                .map(|j| j[(0, 0)])
                .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
