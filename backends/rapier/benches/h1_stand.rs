//! H1 (55 DoF, floating base, two Linker hands) standing under PD on the ground: physics steps
//! per second at dt = 5 ms, for rapier's solver substep counts 1, 2 and 4 with the robot as one
//! exact multibody, and 1 and 2 with the hands split off (`split_links`, see the README).
//!
//! `cargo bench -p signbot-backend-rapier --bench h1_stand`. Besides criterion's time per step,
//! it prints steps/s and the real-time factor of a plain 2000-step (10 s) run per setting.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use signbot_backend_rapier::RapierWorld;
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::sim::{Command, World, WorldSpec};

const MANIFEST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");

/// H1 standing: the manifest's gains with the legs and torso 10× stiffer (the manifest's RL
/// gains cannot hold the default pose; see tests/h1.rs), warmed up for 1 s.
fn standing_h1(solver_iterations: usize, split_hands: bool) -> (RapierWorld, f64) {
    let e = EmbodimentSpec::from_manifest_file(MANIFEST).expect("H1 manifest");
    let mut spec = WorldSpec::for_embodiment(&e);
    for d in e
        .group(JointGroup::Legs)
        .into_iter()
        .chain(e.group(JointGroup::Torso))
    {
        spec.actuators[d].kp *= 10.0;
        spec.actuators[d].kd *= 10f64.sqrt();
    }
    spec.options
        .insert("solver_iterations".into(), solver_iterations.into());
    if split_hands {
        spec.options.insert(
            "split_links".into(),
            serde_json::json!(["L_base_link", "R_base_link"]),
        );
    }
    let dt = spec.dt;
    let mut world = RapierWorld::new(&spec).expect("H1 world");
    let targets = e.default_pose().to_vec();
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .expect("command");
    for _ in 0..200 {
        world.step().expect("warm-up");
    }
    (world, dt)
}

fn h1_stand(c: &mut Criterion) {
    for (iterations, split) in [(1, false), (2, false), (4, false), (1, true), (2, true)] {
        let name = format!(
            "solver_iterations_{iterations}{}",
            if split { "_split_hands" } else { "" }
        );
        // A plain timing for the report: 10 s of simulated time.
        let (mut world, dt) = standing_h1(iterations, split);
        let z0 = world.state().base_position[2];
        let start = Instant::now();
        for _ in 0..2000 {
            world.step().expect("step");
        }
        let rate = 2000.0 / start.elapsed().as_secs_f64();
        let z1 = world.state().base_position[2];
        eprintln!(
            "h1_stand {name}: {rate:.0} steps/s = {:.2}x real time \
             (dt {dt} s); base height {z0:.4} -> {z1:.4} m over 10 s",
            rate * dt
        );

        let (mut world, _) = standing_h1(iterations, split);
        let mut group = c.benchmark_group("h1_stand");
        group.sample_size(20);
        group.bench_function(name, |b| {
            b.iter(|| {
                world.step().expect("step");
                black_box(world.state().base_position[2])
            })
        });
        group.finish();
    }
}

criterion_group!(benches, h1_stand);
criterion_main!(benches);
