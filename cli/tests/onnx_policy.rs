//! `signbot run --policy actor.onnx --policy-layout layout.toml`: an ONNX actor written by the
//! test (as one trained in Isaac Lab or rsl_rl would be exported) drives H1's lower body.

mod common;
use common::signbot;

use std::path::{Path, PathBuf};

use signbot::motion::io::{write_clip, NativeFormat};
use signbot::motion::{SmplxClip, POSE_VALUES};
use signbot_onnx::{export_mlp, Activation, DenseLayer, PolicyLayout};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-onnx-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 1 s SMPL-X clip of arms waving at the shoulders (flat hands).
fn clip_file(dir: &Path) -> PathBuf {
    let fps = 30.0;
    let frames = 31;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for f in 0..frames {
        let wave = (2.0 * std::f64::consts::PI * 0.7 * f as f64 / fps).sin();
        let p = &mut poses[f * POSE_VALUES..(f + 1) * POSE_VALUES];
        p[16 * 3 + 2] = -1.1 + 0.3 * wave;
        p[17 * 3 + 2] = 1.1 - 0.3 * wave;
    }
    let clip = SmplxClip {
        fps,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![0.0; 10],
        flat_hand_mean: true,
        text: None,
    };
    let path = dir.join("wave.json");
    write_clip(&path, &clip, NativeFormat::Json).unwrap();
    path
}

/// H1's own layout (its manifest's `[policy]` tables) written as the layout file.
fn layout_file(dir: &Path) -> (PathBuf, PolicyLayout) {
    let spec = signbot_embodiment_h1::spec().unwrap();
    let layout = PolicyLayout::for_embodiment(&spec).unwrap();
    let path = dir.join("layout.toml");
    std::fs::write(&path, layout.to_toml().unwrap()).unwrap();
    assert_eq!(
        PolicyLayout::read(&path).unwrap(),
        layout,
        "the layout file round-trips"
    );
    (path, layout)
}

/// The action every tick: small distinct values (none reaches a clip).
fn bias(actions: usize) -> Vec<f32> {
    (0..actions)
        .map(|i| 0.4 * (i as f32 + 1.0) / actions as f32 - 0.2)
        .collect()
}

/// An MLP obs → 16 (ELU, random weights) → actions whose last layer has zero weights: its
/// action is its last bias whatever the observation.
fn actor_file(dir: &Path, observations: usize, actions: usize) -> PathBuf {
    let hidden = 16;
    let weight = (0..hidden * observations)
        .map(|i| ((i * 7919 % 1000) as f32 / 1000.0 - 0.5) * 0.1)
        .collect();
    let layers = [
        DenseLayer {
            weight,
            bias: vec![0.01; hidden],
            activation: Activation::Elu,
        },
        DenseLayer {
            weight: vec![0.0; actions * hidden],
            bias: bias(actions),
            activation: Activation::Identity,
        },
    ];
    let path = dir.join("actor.onnx");
    std::fs::write(&path, export_mlp(&layers, "obs", "actions").unwrap()).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn an_onnx_actor_drives_h1s_legs_through_signbot_run() {
    let dir = temp_dir("run");
    let spec = signbot_embodiment_h1::spec().unwrap();
    let (layout_path, layout) = layout_file(&dir);
    let observations = layout.observation.resolve(spec.model()).unwrap().size();
    let actions = layout.actions.dofs.len();
    let actor = actor_file(&dir, observations, actions);
    let motion = clip_file(&dir);
    let out = dir.join("out");
    let run = signbot(&[
        "run",
        "--embodiment",
        "h1",
        "--motion",
        s(&motion),
        "--policy",
        s(&actor),
        "--policy-layout",
        s(&layout_path),
        "--duration",
        "0.2",
        "--no-pictures",
        "--out",
        s(&out),
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "signbot run failed: {stderr}");
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(report["lower_body"], "onnx", "{report}");
    assert_eq!(report["ticks"], 10, "0.2 s at 50 Hz: {report}");
    // Every tick's target of each action joint is q0 + 0.25 · (the actor's action).
    let trajectory: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("trajectory.json")).unwrap())
            .unwrap();
    let names: Vec<&str> = trajectory["dof_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    let dof = names.len();
    let targets: Vec<f64> = trajectory["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let ticks = targets.len() / dof;
    assert_eq!(ticks, 10);
    let b = bias(actions);
    for (a, name) in layout.actions.dofs.iter().enumerate() {
        let d = names.iter().position(|n| n == name).unwrap();
        let expected = spec.default_pose()[d] + layout.actions.scale * f64::from(b[a]);
        for t in 0..ticks {
            let got = targets[t * dof + d];
            assert!(
                (got - expected).abs() < 1e-5,
                "tick {t}, {name}: target {got}, expected {expected}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn onnx_policy_mistakes_are_clear_errors() {
    let dir = temp_dir("errors");
    let spec = signbot_embodiment_h1::spec().unwrap();
    let (layout_path, layout) = layout_file(&dir);
    let observations = layout.observation.resolve(spec.model()).unwrap().size();
    let actions = layout.actions.dofs.len();
    let motion = clip_file(&dir);
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "--embodiment",
            "h1",
            "--motion",
            s(&motion),
            "--duration",
            "0.1",
            "--no-pictures",
            "--out",
            s(&out),
        ];
        args.extend_from_slice(extra);
        let o = signbot(&args);
        assert!(!o.status.success(), "{extra:?} succeeded");
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(!err.contains("panicked"), "{err}");
        err
    };
    let actor = actor_file(&dir, observations, actions);
    // No layout.
    let err = run(&["--policy", s(&actor)]);
    assert!(err.contains("--policy-layout"), "{err}");
    // A layout without an ONNX policy.
    let err = run(&["--policy-layout", s(&layout_path)]);
    assert!(err.contains("ONNX"), "{err}");
    // Another lower body asked for beside the actor.
    let err = run(&[
        "--policy",
        s(&actor),
        "--policy-layout",
        s(&layout_path),
        "--lower",
        "pd-stand",
    ]);
    assert!(err.contains("--lower pd-stand"), "{err}");
    // An actor whose input is not the layout's size names both.
    let small = dir.join("small");
    std::fs::create_dir_all(&small).unwrap();
    let wrong = actor_file(&small, observations - 1, actions);
    let err = run(&["--policy", s(&wrong), "--policy-layout", s(&layout_path)]);
    assert!(
        err.contains(&observations.to_string()) && err.contains(&(observations - 1).to_string()),
        "{err}"
    );
    // A layout file that is not a layout.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[observation]\nname = 3\n").unwrap();
    let err = run(&["--policy", s(&actor), "--policy-layout", s(&bad)]);
    assert!(err.contains("bad.toml"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
