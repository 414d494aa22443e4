//! Training throughput on MuJoCo (issue 22, goal 3): SignBot's env step on H1 as the trainer
//! takes it — the actor and critic forward passes and the action noise (candle, batched over the
//! envs), then `SimVecEnv::step`: the decoupled controller, `decimation` physics steps, pushes
//! and randomization, rewards, termination and resets, the next observation — against the bare
//! physics of the same worlds (`SimVecEnv::step_physics`: the same worlds, the same number of
//! physics steps, in parallel the same way, nothing else), in the same run.
//!
//! ```sh
//! root=$PWD venv=$PWD/target/pyenv; . scripts/mujoco-env.sh
//! cargo bench -p signbot-ppo --features train,signbot-backend-mujoco/mujoco \
//!     --bench env_vs_physics -- [--envs N] [--reps R]
//! ```
//!
//! `R` times in turn: one training iteration (`steps_per_env` = 24 env steps of all `N`
//! environments, then the PPO update), then the physics of 24 env steps of the same worlds alone.
//! The env step's cost is the iteration's collection time (`IterationStats::collection_seconds`:
//! actor, critic, noise, env steps, GAE); the update is reported beside it, not in the ratio.
//! Reported: the medians of env steps/s, of the bare physics (in env steps/s and physics
//! steps/s), their ratio (goal ≤ 1.5), and the steps/s of whole iterations (collection and
//! update, what `signbot train` prints). The trainer is set up as `signbot train` sets it up for
//! H1 (SignBot's history-encoder actor, the critic on the first 763 values); the motions are four
//! random upper-body motions as `--random-motions` makes. Threads: rayon's pool
//! (`RAYON_NUM_THREADS`, default one per core). One line starts with `RESULT` for scripts:
//! `RESULT env_vs_physics <envs> <env steps/s> <bare env steps/s> <ratio> <iteration steps/s>
//! <env-alone ratio>`. After the trainer's repetitions, `R` more of the env alone
//! (`SimVecEnv::step` with zero actions, no actor or critic) against the bare physics split the
//! env step's cost between the trainer and the environment, and `R` more with N(0, 1) actions
//! (the untrained actor's exploration) show what the actions' noise costs the physics.

use std::ops::ControlFlow;
use std::time::Instant;

use signbot::control::observation::Section;
use signbot::control::policy::Policy;
use signbot::embodiment::EmbodimentSpec;
use signbot_backend_mujoco::{availability, MujocoBackend};
use signbot_ppo::sim_env::{random_upper_body_motions, SimEnvConfig, SimVecEnv};
use signbot_ppo::{ActorInput, Trainer, TrainerConfig, VecEnv};

const MANIFEST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");

struct Args {
    envs: usize,
    reps: usize,
}

fn args() -> Result<Args, String> {
    let mut args = Args { envs: 8, reps: 5 };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| -> Result<usize, String> {
            it.next()
                .and_then(|v| v.parse().ok())
                .filter(|&v: &usize| v > 0)
                .ok_or_else(|| format!("{name} needs an integer > 0"))
        };
        match a.as_str() {
            "--envs" => args.envs = value("--envs")?,
            "--reps" => args.reps = value("--reps")?,
            // `cargo bench` passes `--bench`; filters and other harness flags are ignored.
            _ => {}
        }
    }
    Ok(args)
}

fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// `reps` times, `steps_per_env` env steps of `env` with zero actions and then the bare physics
/// of as many; then the same with N(0, 1) actions: [env steps/s, env / physics] of each.
fn env_alone(
    env: &mut SimVecEnv,
    steps_per_env: usize,
    reps: usize,
) -> Result<[Vec<f64>; 4], String> {
    let (mut alone_rates, mut alone_ratios) = (vec![], vec![]);
    let (mut noisy_rates, mut noisy_ratios) = (vec![], vec![]);
    {
        let (n, m, k) = (env.observation_size(), env.action_size(), env.num_envs());
        let (mut obs, mut actions) = (vec![0f32; k * n], vec![0f32; k * m]);
        let (mut rewards, mut dones, mut timeouts) =
            (vec![0f32; k], vec![false; k], vec![false; k]);
        env.reset(&mut obs).map_err(|e| e.to_string())?;
        // Then the same with the untrained actor's exploration, N(0, 1) actions (init_std 1.0):
        // what the first iterations' physics sees.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        for noisy in [false, true] {
            for _ in 0..reps {
                let t = Instant::now();
                for _ in 0..steps_per_env {
                    if noisy {
                        for a in &mut actions {
                            let (u, v) = (uniform(), uniform());
                            *a =
                                ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32;
                        }
                    }
                    env.step(&actions, &mut obs, &mut rewards, &mut dones, &mut timeouts)
                        .map_err(|e| e.to_string())?;
                }
                let alone = t.elapsed().as_secs_f64();
                let t = Instant::now();
                env.step_physics(steps_per_env).map_err(|e| e.to_string())?;
                let bare = t.elapsed().as_secs_f64();
                let (rates, ratios) = if noisy {
                    (&mut noisy_rates, &mut noisy_ratios)
                } else {
                    (&mut alone_rates, &mut alone_ratios)
                };
                rates.push((k * steps_per_env) as f64 / alone);
                ratios.push(alone / bare);
            }
        }
    }
    Ok([alone_rates, alone_ratios, noisy_rates, noisy_ratios])
}

fn run() -> Result<(), String> {
    let args = args()?;
    if let Err(e) = availability() {
        println!("SKIPPED env_vs_physics: MuJoCo is not available: {e}");
        return Ok(());
    }
    let spec = EmbodimentSpec::from_manifest_file(MANIFEST).map_err(|e| e.to_string())?;
    let motions = random_upper_body_motions(&spec, 4, 12.0, 1).map_err(|e| e.to_string())?;
    let config = SimEnvConfig::signbot(&spec, args.envs, 1).map_err(|e| e.to_string())?;
    // The trainer as `signbot train` sets it up (cli/src/train_cmd/training.rs).
    let layout = config
        .episode
        .layout
        .resolve(spec.model())
        .map_err(|e| e.to_string())?;
    let zero_tail: usize = layout
        .layout()
        .sections
        .iter()
        .rev()
        .map_while(|s| match s {
            Section::Zeros { count, .. } => Some(*count),
            _ => None,
        })
        .sum();
    let mut trainer_config = TrainerConfig {
        seed: 1,
        ..TrainerConfig::default()
    };
    trainer_config.network.critic_inputs = Some(layout.size() - zero_tail);
    trainer_config.network.actor_input =
        ActorInput::for_layout(&layout).map_err(|e| e.to_string())?;
    let steps_per_env = trainer_config.ppo.steps_per_env;
    let env = SimVecEnv::new(&spec, &MujocoBackend, &motions, config).map_err(|e| e.to_string())?;
    let mut trainer = Trainer::new(trainer_config, env).map_err(|e| e.to_string())?;
    let iteration = |trainer: &mut Trainer<SimVecEnv>| -> Result<(f64, f64, usize), String> {
        let mut last = None;
        trainer
            .train(1, |s| {
                last = Some((s.collection_seconds, s.learning_seconds, s.episodes));
                ControlFlow::Continue(())
            })
            .map_err(|e| e.to_string())?;
        last.ok_or_else(|| "the iteration reported nothing".to_owned())
    };
    // Warm-up (caches, allocations, first resets), untimed.
    iteration(&mut trainer)?;
    let (mut env_rates, mut bare_rates, mut ratios, mut whole) = (vec![], vec![], vec![], vec![]);
    let mut ended = 0;
    let steps = (args.envs * steps_per_env) as f64;
    for _ in 0..args.reps {
        let (collect, learn, episodes) = iteration(&mut trainer)?;
        ended += episodes;
        let t = Instant::now();
        trainer
            .env_mut()
            .step_physics(steps_per_env)
            .map_err(|e| e.to_string())?;
        let bare = t.elapsed().as_secs_f64();
        env_rates.push(steps / collect);
        bare_rates.push(steps / bare);
        ratios.push(collect / bare);
        whole.push(steps / (collect + learn));
    }
    let (rate, bare, ratio, iter_rate) = (
        median(&env_rates),
        median(&bare_rates),
        median(&ratios),
        median(&whole),
    );
    // The same worlds without the trainer: `SimVecEnv::step` with zero actions (the legs at the
    // default pose) against the bare physics, to split the env step's cost between the trainer
    // (actor, critic, noise) and the environment (controller, observation, reward, resets).
    let [alone_rates, alone_ratios, noisy_rates, noisy_ratios] =
        env_alone(trainer.env_mut(), steps_per_env, args.reps)?;
    let (alone_rate, alone_ratio) = (median(&alone_rates), median(&alone_ratios));
    let (noisy_rate, noisy_ratio) = (median(&noisy_rates), median(&noisy_ratios));
    // The trainer's forward passes on one batch (what every rollout step runs once each).
    let forward = {
        let env = trainer.env();
        let (n, m, k) = (env.observation_size(), env.action_size(), env.num_envs());
        let obs = vec![0.1f32; k * n];
        let mut actions = vec![0f32; k * m];
        let mut times = vec![];
        let (mut actor_times, mut plain_times) = (vec![], vec![]);
        let mut plain = trainer.policy().map_err(|e| e.to_string())?;
        for _ in 0..args.reps * 10 {
            let t = Instant::now();
            trainer
                .act_mean(&obs, &mut actions)
                .map_err(|e| e.to_string())?;
            let actor = t.elapsed().as_secs_f64();
            trainer.value(&obs).map_err(|e| e.to_string())?;
            times.push(t.elapsed().as_secs_f64());
            actor_times.push(actor);
            let t = Instant::now();
            for (o, a) in obs.chunks(n).zip(actions.chunks_mut(m)) {
                plain.act(o, a).map_err(|e| e.to_string())?;
            }
            plain_times.push(t.elapsed().as_secs_f64());
        }
        (median(&times), median(&actor_times), median(&plain_times))
    };
    let (forward, actor_forward, plain_forward) = forward;
    let d = trainer.env().decimation();
    println!(
        "h1 on mujoco, {} envs, {} threads, {} iterations of {steps_per_env} env steps \
         ({d} physics steps each): env {rate:.0} env steps/s, bare physics {bare:.0} env steps/s \
         ({:.0} physics steps/s), env / physics {ratio:.3}; whole iterations (with the update) \
         {iter_rate:.0} env steps/s; {ended} episodes ended",
        args.envs,
        rayon::current_num_threads(),
        args.reps,
        bare * d as f64,
    );
    println!(
        "  env runs [env steps/s]:  {env_rates:.0?}\n  bare runs [env steps/s]: \
         {bare_rates:.0?}\n  ratios: {ratios:.3?}"
    );
    println!(
        "  the env alone (zero actions, no trainer): {alone_rate:.0} env steps/s, env / physics \
         {alone_ratio:.3} (runs {alone_rates:.0?}, ratios {alone_ratios:.3?})"
    );
    println!(
        "  the env alone with N(0, 1) actions: {noisy_rate:.0} env steps/s, env / physics \
         {noisy_ratio:.3} (runs {noisy_rates:.0?}, ratios {noisy_ratios:.3?})"
    );
    println!(
        "  actor + critic forward on one batch of {} observations: {:.3} ms, {:.3} of the bare \
         physics of one env step of all envs",
        args.envs,
        1e3 * forward,
        forward * bare / args.envs as f64
    );
    println!(
        "  of which the actor: {:.3} ms; the same actor as the runtime policy (plain f32, row by \
         row): {:.3} ms",
        1e3 * actor_forward,
        1e3 * plain_forward
    );
    println!(
        "RESULT env_vs_physics {} {rate:.1} {bare:.1} {ratio:.4} {iter_rate:.1} {alone_ratio:.4}",
        args.envs
    );
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("env_vs_physics: {e}");
        std::process::exit(1);
    }
}
