//! The training run of `signbot train` (feature `train`): environments, trainer, progress,
//! checkpoints and the final report.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use signbot::control::observation::ObservationLayout;
use signbot::embodiment::{EmbodimentSpec, LowerBodyKind};
use signbot_ppo::sim_env::{random_upper_body_motions, LowerBase, SimEnvConfig, SimVecEnv};
use signbot_ppo::{LowerBodyFile, Trainer, TrainerConfig, VecEnv, LOWER_BODY_FILE};

use super::TrainArgs;
use crate::{backends, embodiment_cmd, files, run_cmd};

/// Checks `--out` before training: a bad one fails now, not after the first iterations.
fn check_outputs(args: &TrainArgs) -> Result<(), String> {
    let mut inputs: Vec<&Path> = args.motions.iter().map(PathBuf::as_path).collect();
    inputs.push(Path::new(&args.embodiment));
    // A checkpoint is two files beside each other (`model_500.safetensors`, `model_500.json`).
    let resume: Vec<PathBuf> = args
        .resume
        .iter()
        .flat_map(|c| [c.with_extension("safetensors"), c.with_extension("json")])
        .collect();
    inputs.extend(resume.iter().map(PathBuf::as_path));
    files::check_output_dir(
        "--out",
        &args.out,
        &[
            LOWER_BODY_FILE,
            "policy.safetensors",
            "training.csv",
            "reward.png",
        ],
        &inputs,
    )
}

// `signbot train` step by step (embodiment, motions, env, trainer, report) over shared locals.
#[allow(clippy::too_many_lines)]
pub(super) fn run(args: &TrainArgs, plugins: &[PathBuf]) -> Result<(), String> {
    check_outputs(args)?;
    // Workers only for training: exporting a checkpoint's policy (0 iterations) steps nothing.
    let ray = args.ray.as_ref().filter(|_| args.iterations > 0);
    // --ray's own mistakes (split, interpreter) fail before the motions are built.
    if let Some(address) = ray {
        super::ray::precheck(args, address)?;
    }
    let spec = embodiment_cmd::load(plugins, &args.embodiment)?;
    if spec.lower_body() != LowerBodyKind::Legged {
        return Err(format!(
            "'{}' is {}; PPO trains legged lower bodies (wheeled robots use the MPC controller)",
            spec.name(),
            spec.lower_body().key()
        ));
    }
    let backend = backends::resolve(&args.backend, plugins)?;
    let mut motions = Vec::new();
    for path in &args.motions {
        motions.push(run_cmd::load_motion(&spec, path, None)?.0);
    }
    motions.extend(
        random_upper_body_motions(&spec, args.random_motions, 12.0, args.seed)
            .map_err(|e| e.to_string())?,
    );
    // In 0..=TRAINING_SENTENCES.len(), by the argument's range.
    let signed = usize::try_from(args.signed_sentences)
        .map_or(super::TRAINING_SENTENCES.len(), |n| {
            n.min(super::TRAINING_SENTENCES.len())
        });
    motions.extend(crate::eval_cmd::sentence_references(
        &spec,
        &super::TRAINING_SENTENCES[..signed],
    )?);
    if motions.is_empty() {
        return Err("no motions: give --motion files or --random-motions > 0".into());
    }
    let mut env_config =
        SimEnvConfig::signbot(&spec, args.envs, args.seed).map_err(|e| e.to_string())?;
    env_config.base = args.base.into();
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
    let run = Run {
        args,
        spec: &spec,
        backend: backend.name(),
        motions: motions.len(),
        lower_body: &lower_body,
    };
    match ray {
        None => {
            let env = SimVecEnv::new(&spec, backend.as_ref(), &motions, env_config)
                .map_err(|e| e.to_string())?;
            train_on(&run, env)
        }
        Some(address) => {
            let (env, driver) = super::ray::start(args, address, &spec, &motions, &env_config)?;
            // The trainer (and with it the workers' connections, which it closes) ends first;
            // then the driver, whose actors have returned.
            train_on(&run, env)?;
            driver.finish()
        }
    }
}

/// What the training run reports about itself.
struct Run<'a> {
    args: &'a TrainArgs,
    spec: &'a EmbodimentSpec,
    backend: &'a str,
    motions: usize,
    lower_body: &'a LowerBodyFile,
}

/// Trains on `env` (local or remote environments) and reports.
#[allow(clippy::too_many_lines)]
fn train_on<E: VecEnv>(run: &Run<'_>, env: E) -> Result<(), String> {
    let Run {
        args,
        spec,
        lower_body,
        ..
    } = *run;
    let motions_count = run.motions;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let mut trainer = match &args.resume {
        Some(checkpoint) => Trainer::resume(checkpoint, env).map_err(|e| e.to_string())?,
        None => {
            let mut config = TrainerConfig {
                seed: args.seed,
                ..TrainerConfig::default()
            };
            config.network.init_std = args.init_std;
            config.network.output_init_scale =
                args.output_init_scale
                    .unwrap_or(match LowerBase::from(args.base) {
                        LowerBase::DefaultPose => 1.0,
                        _ => 0.01,
                    });
            config.ppo.entropy_coef = args.entropy_coef;
            // SignBot's critic also reads 1448 always-zero slots (3 + 115 + 1330); they change
            // nothing but cost time, so it reads the first 763 (history, proprio, demo).
            let layout = lower_body
                .layout
                .resolve(spec.model())
                .map_err(|e| e.to_string())?;
            config.network.critic_inputs = Some(layout.size() - zero_tail(&lower_body.layout));
            config.network.actor_input =
                signbot_ppo::ActorInput::for_layout(&layout).map_err(|e| e.to_string())?;
            Trainer::new(config, env).map_err(|e| e.to_string())?
        }
    };
    trainer.set_log_dir(Some(args.out.to_path_buf()));
    trainer
        .set_checkpoint_interval(args.checkpoint_interval)
        .map_err(|e| e.to_string())?;
    files::write_atomically(
        &args.out.join(LOWER_BODY_FILE),
        &serde_json::to_string_pretty(lower_body).expect("serializes"),
    )?;
    if args.iterations == 0 {
        // Export only: the policy of the (resumed) networks, nothing trained.
        let path = args.out.join(&lower_body.policy);
        trainer.export_policy(&path).map_err(|e| e.to_string())?;
        if args.json {
            let summary = serde_json::json!({
                "embodiment": spec.name(),
                "backend": run.backend,
                "out": args.out.display().to_string(),
                "exported_only": true,
                "iteration": trainer.iteration(),
                "policy": path.display().to_string(),
                "lower_body": args.out.join(LOWER_BODY_FILE).display().to_string(),
            });
            stdoutln!(
                "{}",
                serde_json::to_string_pretty(&summary).expect("serializes")
            );
        } else {
            stdoutln!(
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
            "backend": run.backend,
            "out": args.out.display().to_string(),
            "exported_only": false,
            "iteration": trainer.iteration(),
            "iterations_run": args.iterations,
            "env_steps": trainer.env_steps(),
            "seconds": started.elapsed().as_secs_f64(),
            "envs": args.envs,
            "ray": args.ray.as_ref().map(|address| serde_json::json!({
                "address": address,
                "workers": args.ray_workers,
                "envs_per_worker": args.envs / args.ray_workers as usize,
            })),
            "motions": motions_count,
            "policy": args.out.join(&lower_body.policy).display().to_string(),
            "lower_body": args.out.join(LOWER_BODY_FILE).display().to_string(),
            "training_csv": args.out.join("training.csv").display().to_string(),
            "mean_episode_reward": last.as_ref().and_then(|s| s.mean_episode_reward),
            "mean_episode_length": last.as_ref().and_then(|s| s.mean_episode_length),
            "last": last,
        });
        stdoutln!(
            "{}",
            serde_json::to_string_pretty(&summary).expect("serializes")
        );
        return Ok(());
    }
    stdoutln!(
        "trained {} iterations ({} env steps) in {:.0} s on {}; policy and curve in {}",
        trainer.iteration(),
        trainer.env_steps(),
        started.elapsed().as_secs_f64(),
        run.backend,
        args.out.display()
    );
    if let Some(s) = last {
        stdoutln!(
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
