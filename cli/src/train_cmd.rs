//! `signbot train`: PPO for a legged robot's lower body on simulated worlds (SignBot's setup:
//! rewards, pushes, randomization, observation noise), with a progress bar, checkpoints, a
//! training curve (CSV + PNG) and the policy file at the end.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use signbot::control::observation::ObservationLayout;
use signbot::control::policy::ActionConfig;
use signbot::embodiment::{EmbodimentSpec, LowerBodyKind};
use signbot_ppo::sim_env::{random_upper_body_motions, LowerBase, SimEnvConfig, SimVecEnv};
use signbot_ppo::{LowerBodyFile, Trainer, TrainerConfig, LOWER_BODY_FILE};

use crate::{backends, embodiment_cmd, files, run_cmd};

/// Sentences signed by the built-in lexicon for training (none of them is an evaluation
/// sentence).
pub(crate) const TRAINING_SENTENCES: &[&str] = &[
    "good morning, how are you?",
    "I want to buy water and bread, please",
    "yes, I have a card",
    "no, thank you, I do not need a bag",
    "where is the milk? I need help",
    "how much is the apple? it is two dollars",
    "my name is anna, nice to meet you",
    "do you pay with cash or card?",
    "see you tomorrow, have a good day",
    "I am happy to help you today, what do you need?",
];

/// What `train` was asked to do.
#[derive(Debug)]
pub(crate) struct TrainArgs<'a> {
    pub(crate) embodiment: &'a str,
    pub(crate) backend: &'a str,
    pub(crate) out: &'a Path,
    pub(crate) iterations: u64,
    pub(crate) envs: usize,
    pub(crate) motions: &'a [PathBuf],
    pub(crate) random_motions: usize,
    pub(crate) signed_sentences: usize,
    pub(crate) base: LowerBase,
    pub(crate) resume: Option<&'a Path>,
    pub(crate) seed: u64,
    pub(crate) init_std: f32,
    pub(crate) output_init_scale: Option<f32>,
    pub(crate) entropy_coef: f64,
    pub(crate) no_randomize: bool,
    pub(crate) no_pushes: bool,
    pub(crate) checkpoint_interval: u64,
    pub(crate) json: bool,
}

pub(crate) fn run(args: &TrainArgs<'_>, plugins: &[PathBuf]) -> Result<(), String> {
    let spec = embodiment_cmd::load(plugins, args.embodiment)?;
    if spec.lower_body() != LowerBodyKind::Legged {
        return Err(format!(
            "'{}' is {}; PPO trains legged lower bodies (wheeled robots use the MPC controller)",
            spec.name(),
            spec.lower_body().key()
        ));
    }
    let backend = backends::resolve(args.backend, plugins)?;
    let mut motions = Vec::new();
    for path in args.motions {
        motions.push(run_cmd::load_reference(&spec, path)?.0);
    }
    motions.extend(
        random_upper_body_motions(&spec, args.random_motions, 12.0, args.seed)
            .map_err(|e| e.to_string())?,
    );
    let signed = args.signed_sentences.min(TRAINING_SENTENCES.len());
    motions.extend(crate::eval_cmd::sentence_references(
        &spec,
        &TRAINING_SENTENCES[..signed],
    )?);
    if motions.is_empty() {
        return Err("no motions: give --motion files or --random-motions > 0".into());
    }
    let mut env_config = SimEnvConfig::signbot_h1(&spec, args.envs, args.seed);
    if spec.name() != "h1" || spec.model().dof() != 55 {
        env_config.episode.layout = ObservationLayout::generic(&spec);
        env_config.action = generic_actions(&spec);
    }
    env_config.base = args.base;
    if args.no_randomize {
        env_config.episode.randomization = None;
    }
    if args.no_pushes {
        env_config.episode.pushes = None;
    }
    let lower_body = LowerBodyFile {
        embodiment: spec.name().to_owned(),
        backend: backend.name().to_owned(),
        policy: "policy.safetensors".into(),
        layout: env_config.episode.layout.clone(),
        action: env_config.action.clone(),
        base: env_config.base,
    };
    let motions_count = motions.len();
    let env =
        SimVecEnv::new(&spec, backend.as_ref(), &motions, env_config).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let mut trainer = match args.resume {
        Some(checkpoint) => Trainer::resume(checkpoint, env).map_err(|e| e.to_string())?,
        None => {
            let mut config = TrainerConfig {
                seed: args.seed,
                ..TrainerConfig::default()
            };
            config.network.init_std = args.init_std;
            config.network.output_init_scale = args.output_init_scale.unwrap_or(match args.base {
                LowerBase::DefaultPose => 1.0,
                _ => 0.01,
            });
            config.ppo.entropy_coef = args.entropy_coef;
            // SignBot's critic also reads 1448 always-zero slots (rl.md §11.4); they change
            // nothing but cost time, so it reads the first 763 (history, proprio, demo).
            let layout = lower_body
                .layout
                .resolve(spec.model())
                .map_err(|e| e.to_string())?;
            config.network.critic_inputs = Some(layout.size() - zero_tail(&lower_body.layout));
            config.network.actor_input = signbot_ppo::ActorInput {
                history_frames: history_frames(&lower_body.layout),
                proprio: layout.proprio_size(),
                demo: layout.demo_size(),
                offset: 0,
            };
            Trainer::new(config, env).map_err(|e| e.to_string())?
        }
    };
    trainer.set_log_dir(Some(args.out.to_path_buf()));
    trainer
        .set_checkpoint_interval(args.checkpoint_interval)
        .map_err(|e| e.to_string())?;
    files::write_atomically(
        &args.out.join(LOWER_BODY_FILE),
        &serde_json::to_string_pretty(&lower_body).expect("serializes"),
    )?;
    if args.iterations == 0 {
        // Export only: the policy of the (resumed) networks, nothing trained.
        let path = args.out.join(&lower_body.policy);
        trainer.export_policy(&path).map_err(|e| e.to_string())?;
        if args.json {
            let summary = serde_json::json!({
                "embodiment": spec.name(),
                "backend": backend.name(),
                "out": args.out.display().to_string(),
                "exported_only": true,
                "iteration": trainer.iteration(),
                "policy": path.display().to_string(),
                "lower_body": args.out.join(LOWER_BODY_FILE).display().to_string(),
            });
            println!(
                "{}",
                serde_json::to_string_pretty(&summary).expect("serializes")
            );
        } else {
            println!(
                "exported the policy of iteration {} to {}",
                trainer.iteration(),
                path.display()
            );
        }
        return Ok(());
    }
    let bar = crate::progress_bar(
        args.iterations,
        "{elapsed_precise} [{bar:30}] {pos}/{len} it  {msg}",
        args.json,
    );
    let started = std::time::Instant::now();
    trainer
        .train(args.iterations, |s| {
            bar.set_position(s.iteration.min(args.iterations));
            bar.set_message(format!(
                "reward {} len {} std {:.2} {:.0} steps/s (collect {:.1} s, learn {:.1} s)",
                s.mean_episode_reward
                    .map_or("-".into(), |r| format!("{r:.2}")),
                s.mean_episode_length
                    .map_or("-".into(), |l| format!("{l:.0}")),
                s.action_std,
                s.steps_per_second,
                s.collection_seconds,
                s.learning_seconds
            ));
            ControlFlow::Continue(())
        })
        .map_err(|e| e.to_string())?;
    bar.finish();
    let last = trainer.history().last().cloned();
    if args.json {
        let summary = serde_json::json!({
            "embodiment": spec.name(),
            "backend": backend.name(),
            "out": args.out.display().to_string(),
            "exported_only": false,
            "iteration": trainer.iteration(),
            "iterations_run": args.iterations,
            "env_steps": trainer.env_steps(),
            "seconds": started.elapsed().as_secs_f64(),
            "envs": args.envs,
            "motions": motions_count,
            "policy": args.out.join(&lower_body.policy).display().to_string(),
            "lower_body": args.out.join(LOWER_BODY_FILE).display().to_string(),
            "training_csv": args.out.join("training.csv").display().to_string(),
            "mean_episode_reward": last.as_ref().and_then(|s| s.mean_episode_reward),
            "mean_episode_length": last.as_ref().and_then(|s| s.mean_episode_length),
            "last": last,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).expect("serializes")
        );
        return Ok(());
    }
    println!(
        "trained {} iterations ({} env steps) in {:.0} s on {}; policy and curve in {}",
        trainer.iteration(),
        trainer.env_steps(),
        started.elapsed().as_secs_f64(),
        backend.name(),
        args.out.display()
    );
    if let Some(s) = last {
        println!(
            "  last: mean episode reward {}, mean episode length {}",
            s.mean_episode_reward
                .map_or("-".into(), |r| format!("{r:.3}")),
            s.mean_episode_length
                .map_or("-".into(), |l| format!("{l:.0} steps"))
        );
    }
    Ok(())
}

fn zero_tail(layout: &ObservationLayout) -> usize {
    use signbot::control::observation::Section;
    layout
        .sections
        .iter()
        .rev()
        .take_while(|s| matches!(s, Section::Zeros { .. }))
        .map(|s| match s {
            Section::Zeros { count, .. } => *count,
            _ => 0,
        })
        .sum()
}

fn history_frames(layout: &ObservationLayout) -> usize {
    use signbot::control::observation::Section;
    match layout.sections.first() {
        Some(Section::History { frames }) => *frames,
        _ => 0,
    }
}

/// One action per leg and torso DoF, SignBot's scale and clip.
fn generic_actions(spec: &EmbodimentSpec) -> ActionConfig {
    use signbot::embodiment::JointGroup;
    let mut dofs: Vec<usize> = spec.group(JointGroup::Legs);
    dofs.extend(spec.group(JointGroup::Torso));
    dofs.sort_unstable();
    let names: Vec<&str> = spec.model().dof_names().collect();
    ActionConfig {
        dofs: dofs.iter().map(|&d| names[d].to_owned()).collect(),
        scale: 0.25,
        clip: 40.0,
        per_dof_clip: Vec::new(),
    }
}
