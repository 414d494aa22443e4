//! `signbot eval`: the paper's Table I on our simulators — SignBot (PPO lower body + reference
//! tracker) against the PD-stand baseline and whole-body tracking (plus the model-based ankle
//! balance), on signed sentences of the three difficulties, seeds 123, 321, 1, with SignBot's
//! pushes, on each backend. Writes `table.md` and `results.json`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use signbot::cerebral::Generator;
use signbot::control::episode::{
    EpisodeConfig, EpisodeReport, EpisodeRunner, MetricsSummary, StartPose,
};
use signbot::control::randomize::{Pushes, Randomization};
use signbot::control::{
    AnkleBalance, DecoupledController, LowerBodyController, PdStand, ReferenceSampler, WholeBodyPd,
};
use signbot::embodiment::EmbodimentSpec;
use signbot::motion::RobotReference;
use signbot::retarget::retarget_clip;
use signbot::sim::{PhysicsBackend, WorldSpec};
use signbot_cerebral::generate::LexiconGenerator;

use crate::{backends, embodiment_cmd, files, run_cmd};

/// The evaluation sentences: everyday and supermarket-cashier dialogue in the lexicon's
/// vocabulary, by the paper's difficulty buckets (≤ 10, 11–20, > 20 words).
pub(crate) const SENTENCES: &[&str] = &[
    "hello, what do you want to buy?",
    "thank you, goodbye",
    "do you want a bag for your milk and bread? it is free today",
    "I am sorry, we do not have water, but we have milk and apple",
    "hello, welcome to our shop, what do you want to buy today? we have milk, bread, water and apple, and you can pay with card or cash, thank you",
    "thank you for your help, my friend, I want to buy milk and bread for my family, how much money do I pay with my card, please?",
];

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
enum Method {
    Signbot,
    PdStand,
    WholeBody,
    AnkleBalance,
}

impl Method {
    fn label(self) -> &'static str {
        match self {
            Self::Signbot => "SignBot (PPO lower + tracker upper)",
            Self::PdStand => "PD stand (no lower-body policy)",
            Self::WholeBody => "Whole-body tracking (all joints PD)",
            Self::AnkleBalance => "Ankle balance (model-based, not in the paper)",
        }
    }
}

/// What `eval` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct EvalArgs {
    /// Embodiment: a built-in name or a manifest file (legged, with a trained policy).
    #[arg(long, default_value = "h1")]
    pub(crate) embodiment: String,
    /// A backend to evaluate on; repeatable.
    #[arg(long = "backend", value_name = "BACKEND", default_values_t = ["rapier".to_string(), "mujoco".to_string()])]
    pub(crate) backends: Vec<String>,
    #[command(flatten)]
    pub(crate) policy: crate::PolicyArg,
    /// With `--policy actor.onnx`: the actor's layout file (TOML naming the observation it reads
    /// and the joints its actions drive; see `signbot run --help`).
    #[arg(long, value_name = "TOML")]
    pub(crate) policy_layout: Option<PathBuf>,
    /// Output directory for table.md and results.json.
    #[arg(long, value_name = "DIR", default_value = "signbot-eval")]
    pub(crate) out: PathBuf,
    /// A seed (the paper's: 123, 321, 1); repeatable.
    #[arg(long = "seed", default_values_t = signbot::control::episode::EVALUATION_SEEDS)]
    pub(crate) seeds: Vec<u64>,
    /// How many of the built-in sentences (two per difficulty, easy first; 1 to 6).
    // A range, not a clamp: `--sentences 0` or `100` used to run 1 or 6 without a word.
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u64).range(1..=SENTENCES.len() as u64))]
    pub(crate) sentences: u64,
    /// Evaluate without SignBot's pushes.
    #[arg(long)]
    pub(crate) no_pushes: bool,
    /// With SignBot's domain randomization (friction, masses, gains, gravity), drawn per seed.
    #[arg(long)]
    pub(crate) randomize: bool,
    /// Also write each episode's 3-D page (`episodes/<backend>_<method>_<sentence>_<seed>.html`,
    /// about 0.5 MB per second of episode).
    #[arg(long)]
    pub(crate) pages: bool,
    /// Print the table's rows as a JSON array on stdout (results.json holds everything).
    #[arg(long)]
    pub(crate) json: bool,
    /// Instead of Table I: does the robot sign readably? Performs fingerspelled words (and, on
    /// a robot with arms, lexicon sentences) on each backend and has the translator read the
    /// robot's own keypoints; writes legibility.md and legibility.json (first --seed).
    #[arg(long)]
    pub(crate) legibility: bool,
    /// The embodiments of --legibility; repeatable.
    #[arg(long = "legibility-embodiment", value_name = "EMBODIMENT", default_values_t = ["h1".to_string(), "linker_hand".to_string()], requires = "legibility")]
    pub(crate) legibility_embodiments: Vec<String>,
}

#[derive(Debug, Serialize)]
struct Row {
    backend: String,
    method: Method,
    label: &'static str,
    difficulty: String,
    summary: MetricsSummary,
}

pub(crate) fn sentence_references(
    spec: &EmbodimentSpec,
    sentences: &[&str],
) -> Result<Vec<RobotReference>, String> {
    let mut generator = LexiconGenerator::builtin().map_err(|e| e.to_string())?;
    sentences
        .iter()
        .map(|text| {
            let clip = generator
                .generate(text)
                .map_err(|e| format!("signing '{text}': {e}"))?;
            let mut reference =
                retarget_clip(spec, &clip).map_err(|e| format!("retargeting '{text}': {e}"))?;
            reference.text = Some((*text).to_owned());
            Ok(reference)
        })
        .collect()
}

fn lower_body(
    method: Method,
    spec: &EmbodimentSpec,
    policy: &run_cmd::TrainedPolicy,
) -> Result<Box<dyn LowerBodyController>, String> {
    Ok(match method {
        Method::Signbot => run_cmd::load_trained(policy, spec)?,
        Method::PdStand => Box::new(PdStand::new(spec)),
        Method::WholeBody => Box::new(WholeBodyPd::new(spec)),
        Method::AnkleBalance => Box::new(AnkleBalance::new(spec).map_err(|e| e.to_string())?),
    })
}

/// One episode of the table: a method on a sentence with a seed, and where its page goes.
struct Job<'a> {
    method: Method,
    sampler: &'a ReferenceSampler,
    seed: u64,
    /// The page's path and the sentence for its caption (`--pages`).
    page: Option<(&'a Path, &'a str)>,
}

fn episode(
    spec: &EmbodimentSpec,
    backend: &dyn PhysicsBackend,
    policy: &run_cmd::TrainedPolicy,
    job: Job<'_>,
    args: &EvalArgs,
) -> Result<EpisodeReport, String> {
    let Job {
        method,
        sampler,
        seed,
        page,
    } = job;
    let mut controller =
        DecoupledController::with_reference_tracker(spec, lower_body(method, spec, policy)?)
            .map_err(|e| e.to_string())?;
    // The episode starts in the reference's pose (SignBot's reference-state initialisation) and
    // ends on a fall or a tilt. SignBot's training also ends episodes on a tracking error over
    // ln(10)/0.7 rad; the lexicon-signed references have stretches no arm can follow (forearm
    // rolls that wrap by 2π between frames), so that limit would score the reference rather than
    // the controller: the tracking error is reported in E_dof instead.
    let mut config = EpisodeConfig::for_embodiment(spec).map_err(|e| e.to_string())?;
    config.seed = seed;
    config.record_trajectory = page.is_some();
    config.start = StartPose::Reference;
    if !args.no_pushes {
        config.pushes = Some(Pushes::signbot());
    }
    if args.randomize {
        config.randomization =
            Some(Randomization::for_embodiment(spec).map_err(|e| e.to_string())?);
    }
    let mut world = backend
        .create_world(&WorldSpec::for_embodiment(spec).with_seed(seed))
        .map_err(|e| e.to_string())?;
    let episode = EpisodeRunner::new(spec, backend.name())
        .run(world.as_mut(), &mut controller, sampler, &config)
        .map_err(|e| e.to_string())?;
    if let (Some((path, text)), Some(trajectory)) = (page, &episode.trajectory) {
        let options = signbot_viz::PageOptions {
            text: Some(text.to_owned()),
            ..signbot_viz::PageOptions::default()
        };
        signbot_viz::write_episode_page(spec, trajectory, &options, path)
            .map_err(|e| format!("drawing {}: {e}", path.display()))?;
    }
    Ok(episode.report)
}

pub(crate) fn run(args: &EvalArgs, plugins: &[PathBuf]) -> Result<(), String> {
    if args.legibility {
        return crate::legibility::run(
            &args.legibility_embodiments,
            &args.backends,
            args.policy.given(),
            args.seeds.first().copied().unwrap_or(123),
            &args.out,
            args.json,
            plugins,
        );
    }
    files::check_output_dir(
        "--out",
        &args.out,
        &["results.json", "table.md"],
        &[Path::new(&args.embodiment)],
    )?;
    let spec = embodiment_cmd::load(plugins, &args.embodiment)?;
    let policy =
        run_cmd::required_policy(args.policy.given(), args.policy_layout.as_deref(), &spec)?;
    // Check the policy before the long part.
    run_cmd::load_trained(&policy, &spec)?;
    let backends: Vec<Box<dyn PhysicsBackend>> = args
        .backends
        .iter()
        .map(|b| backends::resolve(b, plugins))
        .collect::<Result<_, _>>()?;
    // In 1..=SENTENCES.len(), by the argument's range.
    let count = usize::try_from(args.sentences).map_or(SENTENCES.len(), |n| n.min(SENTENCES.len()));
    let references = sentence_references(&spec, &SENTENCES[..count])?;
    let samplers: Vec<ReferenceSampler> = references
        .into_iter()
        .map(|r| ReferenceSampler::for_embodiment(r, &spec).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let methods = [
        Method::Signbot,
        Method::PdStand,
        Method::WholeBody,
        Method::AnkleBalance,
    ];
    let mut jobs = Vec::new();
    for b in 0..backends.len() {
        for &m in &methods {
            for s in 0..samplers.len() {
                for &seed in &args.seeds {
                    jobs.push((b, m, s, seed));
                }
            }
        }
    }
    let bar = crate::progress_bar(
        jobs.len() as u64,
        "{elapsed_precise} [{bar:30}] {pos}/{len} episodes {msg}",
        args.json,
    );
    let pages = args.out.join("episodes");
    if args.pages {
        std::fs::create_dir_all(&pages)
            .map_err(|e| format!("cannot create {}: {e}", pages.display()))?;
    }
    let results: Vec<(usize, Method, EpisodeReport)> = jobs
        .par_iter()
        .map(|&(b, m, s, seed)| {
            let path = pages.join(format!(
                "{}_{}_{s}_{seed}.html",
                backends[b].name(),
                serde_json::to_value(m)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_default()
            ));
            let job = Job {
                method: m,
                sampler: &samplers[s],
                seed,
                page: args.pages.then_some((path.as_path(), SENTENCES[s])),
            };
            let r = episode(&spec, backends[b].as_ref(), &policy, job, args).map(|r| (b, m, r));
            bar.set_message(format!("{} {m:?} seed {seed}", backends[b].name()));
            bar.inc(1);
            r
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    let mut rows = Vec::new();
    for (b, backend) in backends.iter().enumerate() {
        for &m in &methods {
            let reports: Vec<EpisodeReport> = results
                .iter()
                .filter(|(rb, rm, _)| *rb == b && *rm == m)
                .map(|(_, _, r)| r.clone())
                .collect();
            for (difficulty, summary) in MetricsSummary::by_difficulty(&reports) {
                rows.push(Row {
                    backend: backend.name().to_owned(),
                    method: m,
                    label: m.label(),
                    difficulty,
                    summary,
                });
            }
        }
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let episodes: Vec<&EpisodeReport> = results.iter().map(|r| &r.2).collect();
    let json = serde_json::json!({
        "embodiment": spec.name(),
        "policy": policy.to_string(),
        "seeds": args.seeds,
        "pushes": !args.no_pushes,
        "randomization": args.randomize,
        "sentences": &SENTENCES[..count],
        "rows": rows,
        "episodes": episodes,
    });
    files::write_atomically(
        &args.out.join("results.json"),
        &serde_json::to_string_pretty(&json).expect("serializes"),
    )?;
    let table = markdown(&spec, &rows, args, count);
    files::write_atomically(&args.out.join("table.md"), &table)?;
    if args.json {
        stdoutln!(
            "{}",
            serde_json::to_string_pretty(&json["rows"]).expect("serializes")
        );
    } else {
        stdout!("{table}");
        stdoutln!(
            "\nwrote {} and {}",
            args.out.join("table.md").display(),
            args.out.join("results.json").display()
        );
    }
    Ok(())
}

fn markdown(spec: &EmbodimentSpec, rows: &[Row], args: &EvalArgs, sentences: usize) -> String {
    let pm = |m: &signbot::control::episode::MeanStd| {
        let decimals = significant_decimals(m.mean, 3);
        format!("{:.*} ± {:.*}", decimals, m.mean, decimals, m.std)
    };
    let mut out = format!(
        "# Table I on {} — {} sentence(s), seeds {:?}, pushes {}, domain randomization {}\n\nMean squared errors (mean ± std over episodes): DoF position [rad²], yaw [rad²], linear velocity [(m/s)²], roll & pitch [rad²]; cumulative reward (SignBot's weights); survival. Errors average over the ticks an episode lasted: one that falls is scored up to its fall.\n\n",
        spec.name(),
        sentences,
        args.seeds,
        if args.no_pushes { "off" } else { "SignBot's (every 8 s, ±0.3 m/s)" },
        if args.randomize { "SignBot's" } else { "off" }
    );
    let mut by_backend: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
    for r in rows {
        by_backend.entry(r.backend.as_str()).or_default().push(r);
    }
    for (backend, rows) in by_backend {
        out.push_str(&format!("## {backend}\n\n| method | difficulty | E_dof | E_yaw | E_vel | E_rp | reward | survival |\n|---|---|---|---|---|---|---|---|\n"));
        for r in rows {
            let s = &r.summary;
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {:.2} ± {:.2} | {:.0} % ({} ep.) |\n",
                r.label,
                r.difficulty,
                pm(&s.dof_position_mse),
                pm(&s.yaw_mse),
                pm(&s.linear_velocity_mse),
                pm(&s.roll_pitch_mse),
                s.cumulative_reward.mean,
                s.cumulative_reward.std,
                100.0 * s.survival_rate,
                s.episodes
            ));
        }
        out.push('\n');
    }
    out
}

/// Decimals that show `x` with `digits` significant digits (at least 1, at most 9): the errors
/// span 1e-5 to 1e-1 rad², so a fixed 4 decimals would print the small ones as 0.0000.
fn significant_decimals(x: f64, digits: i32) -> usize {
    if x == 0.0 || !x.is_finite() {
        return 4;
    }
    (digits - 1 - x.abs().log10().floor() as i32).clamp(1, 9) as usize
}

#[cfg(test)]
mod tests {
    use super::significant_decimals;

    #[test]
    fn small_errors_keep_three_significant_digits_in_the_table() {
        assert_eq!(
            format!("{:.*}", significant_decimals(0.0711, 3), 0.0711),
            "0.0711"
        );
        assert_eq!(
            format!("{:.*}", significant_decimals(8.34e-5, 3), 8.34e-5),
            "0.0000834"
        );
        assert_eq!(
            format!("{:.*}", significant_decimals(106.17, 3), 106.17),
            "106.2"
        );
        assert_eq!(significant_decimals(0.0, 3), 4);
    }
}
