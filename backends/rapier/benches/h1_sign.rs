//! H1 (55 DoF, floating base, two Linker hands) performing the `h1_sign` example's sentence on
//! rapier: the PD targets of one recorded episode (`fixtures/h1_sign_targets.json`: "hello, nice
//! to meet you", seed 123, 140 control ticks at 50 Hz, 2.8 s) replayed open loop, 4 physics steps
//! of 5 ms per tick, for each setting below in turn. Open loop, the policy's leg targets cannot
//! balance H1 (it falls within the episode at the manifest's gains, and stiffer legs chasing
//! them blow rapier up), so the legs and torso hold the default pose 10× stiffer (Kd √10×) as in
//! `h1_stand`: H1 stands while its arms and hands sign at the manifest's gains, on the
//! episode's multibody, contacts and drives.
//!
//! `cargo bench -p signbot-backend-rapier --bench h1_sign`. It prints, per setting, the median
//! wall time of the 2.8 s episode over the runs, its real-time factor (simulated / wall time),
//! its speed against the first setting (rapier 0.36's own defaults, this backend's until it
//! took 2 substeps of 2 PGS iterations; measured in the same run) and the lowest base height
//! (H1 stood throughout if it stays near its 1 m).
//!
//! The last setting drives the hands' 30 DoFs kinematically (`WorldSpec::kinematic_joints`, H1's
//! manifest's default since issue 22), so rapier's multibody carries 25 DoFs; the others simulate
//! all 55 whatever the manifest says.
//!
//! Open loop, so only the physics is timed: the episode's controller (PPO policy, Ruckig
//! tracker, rewards) costs the same on any backend.

use std::time::Instant;

use serde_json::Value;
use signbot_backend_rapier::RapierBackend;
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::sim::{Command, PhysicsBackend, WorldSpec};

const MANIFEST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
const TARGETS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/benches/fixtures/h1_sign_targets.json"
);
/// Timed runs of each setting (alternating, so that a drift of the machine's speed hits all).
const RUNS: usize = 5;

/// The recorded targets, one row per control tick, and the control period [s].
fn targets(dofs: &[String]) -> (Vec<Vec<f64>>, f64) {
    let text = std::fs::read_to_string(TARGETS).expect("the targets fixture");
    let v: Value = serde_json::from_str(&text).expect("JSON");
    let names: Vec<&str> = v["dof_names"]
        .as_array()
        .expect("dof_names")
        .iter()
        .map(|n| n.as_str().expect("a DoF name"))
        .collect();
    assert_eq!(names, dofs, "the fixture's DoFs are the model's, in order");
    let rows = v["targets"]
        .as_array()
        .expect("targets")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("a row")
                .iter()
                .map(|x| x.as_f64().expect("a number"))
                .collect()
        })
        .collect();
    (rows, v["control_dt"].as_f64().expect("control_dt"))
}

/// One replay of the episode, the hands' DoFs driven kinematically (`WorldSpec::kinematic_joints`)
/// or simulated; returns the wall time [s] and the lowest base height [m].
fn episode(
    e: &EmbodimentSpec,
    options: &Value,
    kinematic_hands: bool,
    rows: &[Vec<f64>],
    control_dt: f64,
) -> (f64, f64) {
    let mut spec = WorldSpec::for_embodiment(e);
    spec.kinematic_joints = if kinematic_hands {
        let model = e.model();
        e.group(JointGroup::LeftHand)
            .into_iter()
            .chain(e.group(JointGroup::RightHand))
            .map(|d| model.joints()[model.dof_joints()[d]].name.clone())
            .collect()
    } else {
        Vec::new()
    };
    let held: Vec<usize> = e
        .group(JointGroup::Legs)
        .into_iter()
        .chain(e.group(JointGroup::Torso))
        .collect();
    for &d in &held {
        spec.actuators[d].kp *= 10.0;
        spec.actuators[d].kd *= 10f64.sqrt();
    }
    if let Value::Object(m) = options {
        spec.options.extend(m.clone());
    }
    let decimation = (control_dt / spec.dt).round() as usize;
    let mut targets = e.default_pose().to_vec();
    let mut world = RapierBackend.create_world(&spec).expect("H1 world");
    // Settled on its feet first (1 s at the default pose, untimed), as in `h1_stand`.
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .expect("command");
    for _ in 0..200 {
        world.step().expect("warm-up");
    }
    let start = Instant::now();
    let mut lowest = f64::INFINITY;
    let mut fell = None;
    for row in rows {
        for (d, (t, r)) in targets.iter_mut().zip(row).enumerate() {
            if !held.contains(&d) {
                *t = *r;
            }
        }
        world
            .command(Command::Pd {
                targets: &targets,
                feedforward: None,
            })
            .expect("command");
        for _ in 0..decimation {
            world.step().expect("step");
        }
        lowest = lowest.min(world.state().base_position[2]);
        if lowest < 0.5 && fell.is_none() {
            fell = Some(world.state().time);
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    if let Some(t) = fell {
        eprintln!("h1_sign: {options} fell (base below 0.5 m) at t = {t:.2} s");
    }
    (elapsed, lowest)
}

fn main() {
    let e = EmbodimentSpec::from_manifest_file(MANIFEST).expect("H1 manifest");
    let model = e.model();
    let dofs: Vec<String> = model
        .dof_joints()
        .iter()
        .map(|&j| model.joints()[j].name.clone())
        .collect();
    let (rows, control_dt) = targets(&dofs);
    let simulated = rows.len() as f64 * control_dt;
    let settings = [
        (
            "rapier's defaults (4 substeps, 1 PGS iteration)",
            serde_json::json!({"solver_iterations": 4, "pgs_iterations": 1}),
            false,
        ),
        (
            "this backend's defaults (3 substeps, 2 PGS iterations)",
            serde_json::json!({}),
            false,
        ),
        (
            "1 substep, 2 PGS iterations",
            serde_json::json!({"solver_iterations": 1}),
            false,
        ),
        (
            "hands split off (split_links), defaults",
            serde_json::json!({"split_links": ["L_base_link", "R_base_link"]}),
            false,
        ),
        (
            "kinematic hands (kinematic_joints), defaults",
            serde_json::json!({}),
            true,
        ),
    ];
    let mut times = vec![Vec::new(); settings.len()];
    let mut heights = vec![0.0; settings.len()];
    for _ in 0..RUNS {
        for (i, (_, options, kinematic)) in settings.iter().enumerate() {
            let (t, z) = episode(&e, options, *kinematic, &rows, control_dt);
            times[i].push(t);
            heights[i] = z;
        }
    }
    let median = |t: &mut Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let medians: Vec<f64> = times.iter_mut().map(median).collect();
    for (i, (name, _, _)) in settings.iter().enumerate() {
        eprintln!(
            "h1_sign {name}: {:.3} s for {simulated:.2} s = {:.2}x real time, {:.2}x the first; \
             lowest base height {:.3} m (median of {RUNS})",
            medians[i],
            simulated / medians[i],
            medians[0] / medians[i],
            heights[i],
        );
    }
}
