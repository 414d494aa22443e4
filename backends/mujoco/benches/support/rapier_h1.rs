//! The rapier side of `scripts/bench_mujoco_vs_native.sh`: H1 steps per second through
//! `signbot-backend-rapier` in the scenarios of `h1_vs_native.rs` (`scenario.rs`), with rapier's
//! default settings. The script builds it as a throw-away crate in `target/` (so the MuJoCo
//! backend does not depend on the rapier one):
//!
//! `rapier_h1 MANIFEST STEPS REPS [SCENARIO]`, printing `RESULT rapier <scenario> <steps/s>`.

#[path = "scenario.rs"]
mod scenario;

use scenario::{median, run, Scenario};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::sim::World;
use signbot_backend_rapier::RapierWorld;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    assert!(
        args.len() >= 4,
        "usage: rapier_h1 MANIFEST STEPS REPS [SCENARIO]"
    );
    let e = EmbodimentSpec::from_manifest_file(&args[1]).expect("H1 manifest");
    let steps: usize = args[2].parse().expect("STEPS");
    let reps: usize = args[3].parse().expect("REPS");
    let scenarios = match args.get(4) {
        Some(s) => vec![Scenario::parse(s).expect("scenario: fixed or floating")],
        None => Scenario::ALL.to_vec(),
    };
    let targets = e.default_pose().to_vec();
    for scenario in scenarios {
        let name = scenario.name();
        let spec = scenario.spec(&e);
        let reset_every = scenario.reset_every(spec.dt);
        let mut world = RapierWorld::new(&spec).expect("H1 world");
        let rates: Vec<f64> = (0..reps)
            .map(|_| {
                run(
                    &mut world,
                    &spec,
                    &targets,
                    steps,
                    reset_every,
                    |_: &dyn World| {},
                )
                .expect("rapier run")
            })
            .collect();
        let r = median(&rates);
        println!("h1 {name} (rapier): {steps} steps x {reps}: {r:.0} steps/s (runs {rates:.0?})");
        println!("RESULT rapier {name} {r:.1}");
    }
}
