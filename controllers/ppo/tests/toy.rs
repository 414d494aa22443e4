//! The trainer end to end on a toy task: a 2-D point mass that must be brought to a random target
//! and held there, observed SignBot-style as `[history frames | proprio | demo (target) | zeros]`.
// The trainer is in builds with the feature `train` (the test command turns it on).
#![cfg(feature = "train")]

use std::ops::ControlFlow;
use std::path::Path;

use signbot::control::policy::Policy;
use signbot_ppo::{
    ActorInput, IterationStats, LrSchedule, PpoError, PpoPolicy, StdParam, Trainer, TrainerConfig,
    VecEnv,
};

/// SplitMix64: the env's own seeded randomness.
#[derive(Debug, Clone)]
struct EnvRng(u64);

impl EnvRng {
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 40) as f32 / (1u64 << 24) as f32)
    }
}

const PROPRIO: usize = 4; // position (2), velocity (2)
const DEMO: usize = 2; // target
const PAD: usize = 2; // always-zero slots (as SignBot's privileged blocks)
const EPISODE: u32 = 40;

/// Point masses: a ∈ [−1, 1]² is an acceleration; reward exp(−‖x − target‖²/0.25) per step;
/// leaving the [−2, 2]² box ends the episode (done, not a time-out); 40 steps is a time-out.
#[derive(Debug, Clone)]
struct PointMass {
    n: usize,
    frames: usize,
    pos: Vec<[f32; 2]>,
    vel: Vec<[f32; 2]>,
    target: Vec<[f32; 2]>,
    t: Vec<u32>,
    history: Vec<Vec<[f32; PROPRIO]>>,
    rng: EnvRng,
}

impl PointMass {
    fn new(n: usize, frames: usize, seed: u64) -> Self {
        Self {
            n,
            frames,
            pos: vec![[0.0; 2]; n],
            vel: vec![[0.0; 2]; n],
            target: vec![[0.0; 2]; n],
            t: vec![0; n],
            history: vec![Vec::new(); n],
            rng: EnvRng(seed),
        }
    }

    fn size(frames: usize) -> usize {
        frames * PROPRIO + PROPRIO + DEMO + PAD
    }

    fn start(&mut self, e: usize) {
        let r = &mut self.rng;
        self.pos[e] = [r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0)];
        self.target[e] = [r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0)];
        self.vel[e] = [0.0; 2];
        self.t[e] = 0;
        let f = self.frame(e);
        self.history[e] = vec![f; self.frames];
    }

    fn frame(&self, e: usize) -> [f32; PROPRIO] {
        [
            self.pos[e][0],
            self.pos[e][1],
            self.vel[e][0],
            self.vel[e][1],
        ]
    }

    fn write(&self, e: usize, obs: &mut [f32]) {
        let o = &mut obs[e * Self::size(self.frames)..(e + 1) * Self::size(self.frames)];
        for (k, f) in self.history[e].iter().enumerate() {
            o[k * PROPRIO..(k + 1) * PROPRIO].copy_from_slice(f);
        }
        let c = self.frames * PROPRIO;
        o[c..c + PROPRIO].copy_from_slice(&self.frame(e));
        o[c + PROPRIO..c + PROPRIO + DEMO].copy_from_slice(&self.target[e]);
        o[c + PROPRIO + DEMO..].fill(0.0);
    }
}

impl VecEnv for PointMass {
    fn num_envs(&self) -> usize {
        self.n
    }
    fn observation_size(&self) -> usize {
        Self::size(self.frames)
    }
    fn action_size(&self) -> usize {
        2
    }
    fn reset(&mut self, obs: &mut [f32]) -> Result<(), PpoError> {
        for e in 0..self.n {
            self.start(e);
            self.write(e, obs);
        }
        Ok(())
    }
    fn step(
        &mut self,
        actions: &[f32],
        obs: &mut [f32],
        rewards: &mut [f32],
        dones: &mut [bool],
        timeouts: &mut [bool],
    ) -> Result<(), PpoError> {
        for e in 0..self.n {
            if self.frames > 0 {
                let f = self.frame(e);
                self.history[e].remove(0);
                self.history[e].push(f);
            }
            for d in 0..2 {
                let a = actions[e * 2 + d].clamp(-1.0, 1.0);
                self.vel[e][d] = 0.9 * self.vel[e][d] + 0.2 * a;
                self.pos[e][d] += 0.1 * self.vel[e][d];
            }
            self.t[e] += 1;
            let out = self.pos[e].iter().any(|p| p.abs() > 2.0);
            let d2: f32 = (0..2)
                .map(|d| (self.pos[e][d] - self.target[e][d]).powi(2))
                .sum();
            rewards[e] = if out { 0.0 } else { (-d2 / 0.25).exp() };
            timeouts[e] = !out && self.t[e] >= EPISODE;
            dones[e] = out || timeouts[e];
            if dones[e] {
                self.start(e);
            }
            self.write(e, obs);
        }
        Ok(())
    }
}

fn config(frames: usize, seed: u64) -> TrainerConfig {
    let mut c = TrainerConfig {
        seed,
        ..TrainerConfig::default()
    };
    c.network.actor_input = ActorInput {
        history_frames: frames,
        proprio: PROPRIO,
        demo: DEMO,
        offset: 0,
    };
    c.network.frame_encoder = vec![16, 8];
    c.network.history_features = 8;
    c.network.actor_hidden = vec![32, 32];
    c.network.critic_hidden = vec![32, 32];
    c
}

/// Mean return of the mean action over `episodes` fresh episodes (full 40 steps each, no reset).
fn evaluate(policy: &mut PpoPolicy, frames: usize, seed: u64) -> f64 {
    let n = 64;
    let mut env = PointMass::new(n, frames, seed);
    let o = PointMass::size(frames);
    let mut obs = vec![0.0; n * o];
    env.reset(&mut obs).unwrap();
    let (mut r, mut d, mut t) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut actions = vec![0.0; n * 2];
    let mut total = 0.0f64;
    let mut alive = vec![true; n];
    for _ in 0..EPISODE {
        for e in 0..n {
            policy
                .act(&obs[e * o..(e + 1) * o], &mut actions[e * 2..e * 2 + 2])
                .unwrap();
        }
        env.step(&actions, &mut obs, &mut r, &mut d, &mut t)
            .unwrap();
        for e in 0..n {
            if alive[e] {
                total += r[e] as f64;
            }
            alive[e] &= !d[e];
        }
    }
    total / n as f64
}

fn comparable(s: &IterationStats) -> IterationStats {
    IterationStats {
        steps_per_second: 0.0,
        collection_seconds: 0.0,
        learning_seconds: 0.0,
        wall_seconds: 0.0,
        ..s.clone()
    }
}

#[test]
fn ppo_learns_to_reach_and_hold_a_target() {
    let frames = 2;
    // The run's outputs (CSV, PNG, checkpoint, policy); kept for a look with SIGNBOT_PPO_KEEP=1.
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = config(frames, 7);
    cfg.log_dir = Some(dir.path().to_path_buf());
    let mut trainer = Trainer::new(cfg, PointMass::new(32, frames, 11)).unwrap();
    let before = evaluate(&mut trainer.policy().unwrap(), frames, 99);
    let mut curve = Vec::new();
    let t0 = std::time::Instant::now();
    trainer
        .train(40, |s| {
            curve.push((
                s.iteration,
                s.mean_episode_reward,
                s.mean_step_reward,
                s.learning_rate,
                s.action_std,
            ));
            eprintln!(
                "{} {:.3} {:.3}",
                s.iteration, s.collection_seconds, s.learning_seconds
            );
            ControlFlow::Continue(())
        })
        .unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let after = evaluate(&mut trainer.policy().unwrap(), frames, 99);
    for c in curve.iter().step_by(5) {
        eprintln!("iteration {:>3}: mean episode reward {:?}, mean step reward {:.4}, lr {:.2e}, std {:.3}", c.0, c.1.map(|r| (r * 100.0).round() / 100.0), c.2, c.3, c.4);
    }
    eprintln!("{:.3} s per iteration; evaluation of the mean action: {before:.2} before, {after:.2} after", secs / 40.0);
    let first = curve[0].2;
    let last: f64 = curve[35..].iter().map(|c| c.2).sum::<f64>() / 5.0;
    assert!(
        last > 4.0 * first && last > 0.3,
        "mean step reward {first:.4} → {last:.4}"
    );
    let ep_last = curve.last().unwrap().1.unwrap();
    assert!(ep_last > 12.0, "mean episode reward {ep_last}");
    assert_eq!(
        files(dir.path()),
        [
            "model_40.json",
            "model_40.safetensors",
            "policy.safetensors",
            "reward.png",
            "training.csv"
        ]
    );
    let mut exported = PpoPolicy::load(dir.path().join("policy.safetensors")).unwrap();
    assert_eq!(evaluate(&mut exported, frames, 99), after);
    if std::env::var_os("SIGNBOT_PPO_KEEP").is_some() {
        eprintln!("outputs kept in {}", dir.keep().display());
    }
    assert!(
        after > 20.0 && after > 3.0 * before,
        "evaluation {before} → {after}"
    );
}

#[test]
fn seeded_runs_are_identical_and_seeds_matter() {
    let run = |seed: u64| {
        let mut t = Trainer::new(config(1, seed), PointMass::new(8, 1, 3)).unwrap();
        t.train(2, |_| ControlFlow::Continue(())).unwrap();
        (
            t.history().iter().map(comparable).collect::<Vec<_>>(),
            t.policy().unwrap().weights().clone(),
        )
    };
    let (a, wa) = run(5);
    let (b, wb) = run(5);
    assert_eq!(a, b);
    assert_eq!(wa, wb);
    let (c, _) = run(6);
    assert_ne!(a, c);
}

#[test]
fn checkpoint_resume_gives_identical_next_iterations() {
    for (frames, norm) in [(2, true), (0, false)] {
        let dir = tempfile::tempdir().unwrap();
        let mut cfg = config(frames, 21);
        if !norm {
            cfg.ppo.reward_normalization = None;
            cfg.network.std_param = StdParam::Log;
        }
        let mut a = Trainer::new(cfg, PointMass::new(8, frames, 4)).unwrap();
        a.train(3, |_| ControlFlow::Continue(())).unwrap();
        let ckpt = dir.path().join("ckpt");
        a.save(&ckpt).unwrap();
        assert!(
            dir.path().join("ckpt.safetensors").is_file() && dir.path().join("ckpt.json").is_file()
        );
        let env_b = a.env().clone();
        let mut b = Trainer::resume(dir.path().join("ckpt.json"), env_b).unwrap();
        assert_eq!(
            (b.iteration(), b.env_steps(), b.learning_rate()),
            (3, a.env_steps(), a.learning_rate())
        );
        assert_eq!(b.history(), a.history());
        a.train(2, |_| ControlFlow::Continue(())).unwrap();
        b.train(2, |_| ControlFlow::Continue(())).unwrap();
        let ha: Vec<_> = a.history().iter().map(comparable).collect();
        let hb: Vec<_> = b.history().iter().map(comparable).collect();
        assert_eq!(ha, hb, "frames {frames}");
        assert_eq!(ha.len(), 5);
        assert_eq!(a.policy().unwrap().weights(), b.policy().unwrap().weights());
        let obs: Vec<f32> = (0..PointMass::size(frames) * 3)
            .map(|i| (i as f32 * 0.7).sin())
            .collect();
        assert_eq!(a.value(&obs).unwrap(), b.value(&obs).unwrap());
        assert_eq!(a.action_std().unwrap(), b.action_std().unwrap());
    }
}

#[test]
fn exported_policy_gives_the_trainers_mean_action() {
    for frames in [2, 0] {
        let dir = tempfile::tempdir().unwrap();
        let mut t = Trainer::new(config(frames, 3), PointMass::new(8, frames, 1)).unwrap();
        t.train(2, |_| ControlFlow::Continue(())).unwrap();
        let path = dir.path().join("policy.safetensors");
        t.export_policy(&path).unwrap();
        let mut p = PpoPolicy::load(&path).unwrap();
        let o = PointMass::size(frames);
        assert_eq!((p.observation_size(), p.action_size()), (o, 2));
        let k = 50;
        let obs: Vec<f32> = (0..k * o)
            .map(|i| 1.5 * ((i * 7919 % 1000) as f32 / 500.0 - 1.0))
            .collect();
        let mut want = vec![0.0; k * 2];
        t.act_mean(&obs, &mut want).unwrap();
        let mut worst = 0f32;
        for e in 0..k {
            let mut got = [0.0; 2];
            p.act(&obs[e * o..(e + 1) * o], &mut got).unwrap();
            for d in 0..2 {
                worst = worst.max((got[d] - want[e * 2 + d]).abs());
            }
        }
        assert!(worst < 1e-5, "frames {frames}: max difference {worst}");
        let w = p.weights();
        assert_eq!(w.frame_encoder.len(), if frames > 0 { 2 } else { 0 });
        assert_eq!(
            w.mlp
                .iter()
                .map(|l| (l.inputs, l.outputs))
                .collect::<Vec<_>>(),
            [(if frames > 0 { 8 } else { 0 } + 6, 32), (32, 32), (32, 2)]
        );
    }
}

/// Wraps an env to fail at a given step: a NaN reward, a huge reward, or an error.
#[derive(Debug, Clone)]
struct Faulty {
    inner: PointMass,
    step: usize,
    at: usize,
    fault: Fault,
}

#[derive(Debug, Clone, Copy)]
enum Fault {
    NanReward,
    NanObservation,
    HugeReward,
    Error,
}

impl VecEnv for Faulty {
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }
    fn observation_size(&self) -> usize {
        self.inner.observation_size()
    }
    fn action_size(&self) -> usize {
        2
    }
    fn reset(&mut self, obs: &mut [f32]) -> Result<(), PpoError> {
        self.inner.reset(obs)
    }
    fn step(
        &mut self,
        actions: &[f32],
        obs: &mut [f32],
        rewards: &mut [f32],
        dones: &mut [bool],
        timeouts: &mut [bool],
    ) -> Result<(), PpoError> {
        self.inner.step(actions, obs, rewards, dones, timeouts)?;
        self.step += 1;
        if self.step >= self.at {
            match self.fault {
                Fault::NanReward => rewards[3] = f32::NAN,
                Fault::NanObservation => obs[obs.len() - 1] = f32::INFINITY,
                Fault::HugeReward => rewards.fill(3e19),
                Fault::Error => {
                    return Err(PpoError::Env {
                        detail: "simulator exploded".into(),
                    })
                }
            }
        }
        Ok(())
    }
}

#[test]
fn non_finite_data_and_losses_stop_training_with_the_iteration() {
    let steps = 24;
    let make = |fault, at| Faulty {
        inner: PointMass::new(4, 0, 1),
        step: 0,
        at,
        fault,
    };
    let mut cfg = config(0, 1);
    cfg.ppo.reward_normalization = None;
    // Step 2·24 + 5 is in iteration 3.
    let at = 2 * steps + 5;
    let mut seen = 0;
    let err = Trainer::new(cfg.clone(), make(Fault::NanReward, at))
        .unwrap()
        .train(10, |_| {
            seen += 1;
            ControlFlow::Continue(())
        });
    match err {
        Err(PpoError::NonFiniteEnvData {
            iteration: 3,
            env: 3,
            ref what,
            value,
        }) if what == "reward" && value.is_nan() => {}
        other => panic!("{other:?}"),
    }
    assert_eq!(seen, 2, "the callback saw the two good iterations only");
    match Trainer::new(cfg.clone(), make(Fault::NanObservation, at))
        .unwrap()
        .train(10, |_| ControlFlow::Continue(()))
    {
        Err(PpoError::NonFiniteEnvData {
            iteration: 3,
            env: 3,
            ref what,
            ..
        }) if what == "observation 7" => {}
        other => panic!("{other:?}"),
    }
    // Rewards of 3e19: finite, but the squared value error overflows f32 in the first update
    // after them.
    let e = Trainer::new(cfg.clone(), make(Fault::HugeReward, at))
        .unwrap()
        .train(10, |_| ControlFlow::Continue(()))
        .unwrap_err();
    match &e {
        PpoError::NonFiniteLoss {
            iteration: 3,
            term,
            value,
        } => assert!(term == "value loss" && value.is_infinite(), "{e}"),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("iteration 3"), "{e}");
    match Trainer::new(cfg, make(Fault::Error, 1))
        .unwrap()
        .train(10, |_| ControlFlow::Continue(()))
    {
        Err(PpoError::Env { detail }) => assert_eq!(detail, "simulator exploded"),
        other => panic!("{other:?}"),
    }
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn log_dir_gets_checkpoints_curves_and_the_policy() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run");
    let mut cfg = config(1, 2);
    cfg.log_dir = Some(log.clone());
    cfg.checkpoint_interval = 2;
    cfg.curve_interval = 100;
    let mut t = Trainer::new(cfg, PointMass::new(8, 1, 2)).unwrap();
    t.train(5, |_| ControlFlow::Continue(())).unwrap();
    assert_eq!(
        files(&log),
        [
            "model_2.json",
            "model_2.safetensors",
            "model_4.json",
            "model_4.safetensors",
            "model_5.json",
            "model_5.safetensors",
            "policy.safetensors",
            "reward.png",
            "training.csv"
        ]
    );
    let csv = std::fs::read_to_string(log.join("training.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(csv.lines().nth(5).unwrap().starts_with("5,"));
    // Resume from model_4: the curve is cut there and continues.
    let mut r = Trainer::resume(log.join("model_4"), PointMass::new(8, 1, 2)).unwrap();
    assert_eq!(r.history().len(), 4);
    r.set_log_dir(Some(dir.path().join("resumed")));
    let mut its = Vec::new();
    r.train(2, |s| {
        its.push(s.iteration);
        ControlFlow::Break(())
    })
    .unwrap();
    assert_eq!(its, [5], "break stops after the first iteration");
    let csv = std::fs::read_to_string(dir.path().join("resumed/training.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(files(&dir.path().join("resumed")).contains(&"model_5.json".to_string()));
    let p = PpoPolicy::load(log.join("policy.safetensors")).unwrap();
    assert_eq!(p.weights(), t.policy().unwrap().weights());
}

#[test]
fn bad_checkpoints_and_sizes_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Trainer::new(config(1, 2), PointMass::new(4, 1, 2)).unwrap();
    t.train(1, |_| ControlFlow::Continue(())).unwrap();
    let ck = dir.path().join("m");
    t.save(&ck).unwrap();
    // Wrong env sizes.
    let e = Trainer::resume(&ck, PointMass::new(4, 2, 2)).unwrap_err();
    assert!(matches!(e, PpoError::Size { .. }), "{e}");
    // A network whose shapes differ (edit the JSON's hidden sizes).
    let json = std::fs::read_to_string(dir.path().join("m.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["config"]["network"]["actor_hidden"][0] = 48.into();
    std::fs::write(dir.path().join("m.json"), v.to_string()).unwrap();
    let e = Trainer::resume(&ck, PointMass::new(4, 1, 2)).unwrap_err();
    assert!(
        matches!(e, PpoError::Format { ref path, .. } if path.ends_with("m.safetensors"))
            && e.to_string().contains("actor.0.weight"),
        "{e}"
    );
    // Garbage JSON, missing tensors file.
    std::fs::write(dir.path().join("m.json"), "{").unwrap();
    let e = Trainer::resume(&ck, PointMass::new(4, 1, 2)).unwrap_err();
    assert!(
        matches!(e, PpoError::Format { ref path, .. } if path.ends_with("m.json")),
        "{e}"
    );
    std::fs::write(dir.path().join("m.json"), &json).unwrap();
    std::fs::remove_file(dir.path().join("m.safetensors")).unwrap();
    let e = Trainer::resume(&ck, PointMass::new(4, 1, 2)).unwrap_err();
    assert!(
        matches!(e, PpoError::Io { ref path, .. } if path.ends_with("m.safetensors")),
        "{e}"
    );
    // A policy file is not a checkpoint and vice versa.
    t.export_policy(dir.path().join("m.safetensors")).unwrap();
    let e = Trainer::resume(&ck, PointMass::new(4, 1, 2)).unwrap_err();
    assert!(e.to_string().contains("m.safetensors"), "{e}");
    t.save(&ck).unwrap();
    let e = PpoPolicy::load(dir.path().join("m.safetensors")).unwrap_err();
    assert!(
        matches!(e, PpoError::Format { .. }) && e.to_string().contains("format"),
        "{e}"
    );
    // Invalid configs name the field.
    let mut cfg = config(1, 2);
    cfg.ppo.schedule = LrSchedule::Adaptive {
        desired_kl: 0.01,
        factor: 0.5,
        min_lr: 1e-5,
        max_lr: 1e-2,
    };
    let e = Trainer::new(cfg, PointMass::new(4, 1, 2)).unwrap_err();
    assert!(e.to_string().contains("ppo.schedule.factor"), "{e}");
}
