//! One physics step of H1 (55 DoF) through the plugin ABI against the same backend linked
//! statically, for the reference backend (a cheap step: one ABA, close to the worst case for the
//! ABI's relative overhead) and for rapier (H1 standing on the ground under PD, as it is used).

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use signbot_core::sim::{reference::ReferenceBackend, Command, PhysicsBackend, World, WorldSpec};
use signbot_plugin::Plugin;

/// A plugin library, built in this bench's profile (cargo does not build a cdylib for a bench).
fn library(package: &str) -> PathBuf {
    let status = std::process::Command::new(env!("CARGO"))
        .args(["build", "--quiet", "--release", "-p", package])
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building the plugin {package} failed");
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().join(format!(
        "{}{}.{}",
        std::env::consts::DLL_PREFIX,
        package.replace('-', "_"),
        std::env::consts::DLL_EXTENSION
    ))
}

fn spec() -> WorldSpec {
    let h1 = signbot_embodiment_h1::spec().expect("the H1 manifest resolves");
    let mut spec = WorldSpec::for_embodiment(&h1).without_ground();
    spec.contact_links.clear();
    // The explicit PD law is only stable at dt = 5 ms on the heavy links: keep the manifest's
    // gains on legs and torso (DoFs 0-10), leave arms, wrists and fingers limp.
    for a in spec.actuators.iter_mut().skip(11) {
        a.kp = 0.0;
        a.kd = 0.0;
    }
    spec
}

fn run(world: &mut dyn World, targets: &[f64], steps: &mut u32) {
    if *steps == 1000 {
        let (q, v) = (spec().initial_q, spec().initial_v);
        world.reset(&q, &v).unwrap();
        world
            .command(Command::Pd {
                targets,
                feedforward: None,
            })
            .unwrap();
        *steps = 0;
    }
    world.step().unwrap();
    *steps += 1;
}

fn bench(c: &mut Criterion) {
    let spec = spec();
    let targets: Vec<f64> = spec.initial_q[7..].to_vec();
    let plugin = Plugin::load(library("signbot-backend-reference")).expect("the plugin loads");
    let dynamic = plugin.backend().unwrap();
    let mut group = c.benchmark_group("h1_step");
    for (name, backend) in [
        ("static", &ReferenceBackend as &dyn PhysicsBackend),
        ("dynamic", &dynamic as &dyn PhysicsBackend),
    ] {
        let mut world = backend.create_world(&spec).unwrap();
        let mut steps = 1000;
        group.bench_function(name, |b| {
            b.iter(|| run(world.as_mut(), &targets, &mut steps))
        });
    }
    group.finish();

    // rapier: H1 on the ground, PD to the default pose (the manifest's gains), reset every 1 s.
    let h1 = signbot_embodiment_h1::spec().expect("the H1 manifest resolves");
    let spec = WorldSpec::for_embodiment(&h1);
    let targets = h1.default_pose().to_vec();
    let rapier_plugin =
        Plugin::load(library("signbot-backend-rapier-plugin")).expect("the plugin loads");
    let rapier_dynamic = rapier_plugin.backend().unwrap();
    let mut group = c.benchmark_group("h1_step_rapier");
    group.sample_size(20);
    for (name, backend) in [
        (
            "static",
            &signbot_backend_rapier::RapierBackend as &dyn PhysicsBackend,
        ),
        ("dynamic", &rapier_dynamic as &dyn PhysicsBackend),
    ] {
        let mut world = backend.create_world(&spec).unwrap();
        let mut steps = 0u32;
        group.bench_function(name, |b| {
            b.iter(|| {
                if steps.is_multiple_of(200) {
                    world.reset(&spec.initial_q, &spec.initial_v).unwrap();
                    world
                        .command(Command::Pd {
                            targets: &targets,
                            feedforward: None,
                        })
                        .unwrap();
                }
                world.step().unwrap();
                steps += 1;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
