//! One control tick on the 55-DoF H1 (issue 9's goal: ≤ 100 µs): the SignBot observation
//! (2211 values, with the key-body forward kinematics), the Ruckig reference tracker on the 45
//! upper-body DoFs, the lower body (PD stand, or the model-based ankle balance with its centre
//! of mass), and the PD law's torques for all 55 DoFs over the 4 physics sub-steps.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use signbot_control::observation::{ObservationBuilder, ObservationLayout};
use signbot_control::tracker::{ReferenceTracker, TrackerConfig};
use signbot_control::{
    AnkleBalance, ControlInput, DecoupledController, LowerBodyController, PdStand, ReferenceSample,
};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::sim::{Actuator, Command, CommandBuffer, RobotState};
use std::hint::black_box;

fn h1() -> EmbodimentSpec {
    EmbodimentSpec::from_manifest_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../embodiments/h1/h1.toml"
    ))
    .expect("the H1 manifest loads")
}

fn bench_lower(c: &mut Criterion, name: &str, lower: Box<dyn LowerBodyController>) {
    let spec = h1();
    let model = spec.model();
    let dof = model.dof();
    let tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
    let mut controller =
        DecoupledController::new(Box::new(tracker), lower, spec.default_pose()).unwrap();
    let layout = ObservationLayout::for_embodiment(&spec).expect("the H1 manifest's layout");
    let mut builder = ObservationBuilder::new(&layout, &spec).unwrap();
    let mut state = RobotState::zeros(model.nq(), model.nv(), dof, 2);
    state.q = spec.default_configuration();
    let mut reference = ReferenceSample::zeros(dof, spec.keypoints().len());
    reference.q = spec.default_pose().to_vec();
    reference.root_position = [0.0, 0.0, 0.98];
    let actuators: Vec<Actuator> = spec
        .pd_gains()
        .iter()
        .map(|g| Actuator {
            kp: g.kp,
            kd: g.kd,
            torque_limit: g.torque_limit,
        })
        .collect();
    let gain_scale = vec![[1.0, 1.0]; dof];
    let mut torques = vec![0.0; dof];
    let mut rng = rand::rngs::SmallRng::seed_from_u64(1);
    let last_action = [0.0; 11];
    let mut tick = 0usize;
    {
        let input = ControlInput {
            time: 0.0,
            period: 0.02,
            state: &state,
            reference: &reference,
            preview: &reference,
        };
        controller.reset(&input).unwrap();
    }
    c.bench_function(&format!("control_tick/h1_55/{name}"), |b| {
        b.iter(|| {
            tick += 1;
            // A moving reference: every upper-body joint on its own slow sinusoid.
            let t = tick as f64 * 0.02;
            for j in 11..dof {
                reference.q[j] = spec.default_pose()[j] + 0.2 * (t + j as f64).sin();
            }
            let input = ControlInput {
                time: t,
                period: 0.02,
                state: &state,
                reference: &reference,
                preview: &reference,
            };
            let obs = builder.build(&input, &last_action, &mut rng).unwrap();
            black_box(obs);
            let targets = controller.tick(&input).unwrap();
            let cmd = CommandBuffer::from_command(
                Command::Pd {
                    targets: &targets.q,
                    feedforward: Some(&targets.feedforward),
                },
                dof,
            )
            .unwrap();
            for _ in 0..4 {
                cmd.torques(
                    &actuators,
                    &gain_scale,
                    state.joint_positions(),
                    state.joint_velocities(),
                    &mut torques,
                );
            }
            black_box(&torques);
        })
    });
}

fn bench(c: &mut Criterion) {
    let spec = h1();
    bench_lower(c, "pd_stand", Box::new(PdStand::new(&spec)));
    bench_lower(
        c,
        "ankle_balance",
        Box::new(AnkleBalance::new(&spec).unwrap()),
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
