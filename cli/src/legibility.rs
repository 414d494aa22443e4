//! `signbot eval --legibility`: does the robot sign readably? Each embodiment performs lexicon
//! sentences and fingerspelled words on each backend; the robot's own arm and hand keypoints
//! ([`SignerView`]) go to the translator that reads real people, and what it reads is scored
//! against what was meant: the share of signs and of letters read back, and BLEU.
//!
//! Spelled words are read in the translator's fingerspelling mode (a reader who sees the robot
//! spell reads letters), sentences with the whole lexicon.
//!
//! The retargeted reference itself (the joint positions the tracker is asked to reach, no
//! physics) is read too, as the `reference` row: the gap between it and a backend is what the
//! tracking loses; the gap between it and a perfect score is what the retargeting and the
//! robot's hands lose.

use std::path::PathBuf;
use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use signbot::cerebral::Generator;
use signbot::control::episode::{EpisodeConfig, EpisodeRunner, StartPose};
use signbot::control::{DecoupledController, ReferenceSampler};
use signbot::embodiment::signer::SignerView;
use signbot::embodiment::EmbodimentSpec;
use signbot::metrics::text::{bleu, BleuConvention};
use signbot::retarget::retarget_clip;
use signbot::sim::{PhysicsBackend, WorldSpec};
use signbot_cerebral::generate::{LexiconGenerator, SignBank};
use signbot_cerebral::translate::{LexiconTranslator, TranslateOptions};

use crate::{backends, embodiment_cmd, files, run_cmd};

/// Fingerspelled words: not in the lexicon, so the generator spells them letter by letter.
pub(crate) const SPELLED_WORDS: &[&str] = &["cab", "fig", "jump", "quiz", "vex", "kid"];

/// The sentences read back: the two easy evaluation sentences (the longer ones are Table I's).
const LEGIBILITY_SENTENCES: &[&str] = &["hello, what do you want to buy?", "thank you, goodbye"];

/// One thing performed.
#[derive(Debug, Clone, Serialize)]
struct Item {
    text: String,
    /// Whether it is a fingerspelled word (scored by letters) or a sentence (by signs).
    spelled: bool,
}

/// What the translator read of one performance.
#[derive(Debug, Clone, Serialize)]
struct ReadBack {
    embodiment: String,
    /// A backend's name, or `reference` (the retargeted reference, no physics).
    source: String,
    text: String,
    spelled: bool,
    read: String,
    /// Units (signs or letters) meant, and read back in order (longest common subsequence).
    units: usize,
    units_read: usize,
    survived: bool,
}

/// A row of the table: one embodiment on one source.
#[derive(Debug, Clone, Serialize)]
struct Row {
    embodiment: String,
    source: String,
    signs: usize,
    signs_read: usize,
    letters: usize,
    letters_read: usize,
    /// Corpus BLEU-4 of the read texts against the meant ones (sacrebleu convention), in %.
    bleu: f64,
}

/// The words of a text, lower case, without punctuation (what the translator prints).
fn words(text: &str) -> Vec<String> {
    text.split(|c: char| !c.is_alphanumeric() && c != '\'')
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// Length of the longest common subsequence.
fn lcs<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    let mut row = vec![0usize; b.len() + 1];
    for x in a {
        let mut diagonal = 0;
        for (j, y) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = if x == y {
                diagonal + 1
            } else {
                row[j + 1].max(row[j])
            };
            diagonal = up;
        }
    }
    row[b.len()]
}

/// The units meant and read back: letters for a spelled word, words for a sentence.
fn score(text: &str, read: &str, spelled: bool) -> (usize, usize) {
    if spelled {
        let meant: Vec<char> = text.chars().filter(|c| c.is_alphanumeric()).collect();
        let got: Vec<char> = read
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric())
            .collect();
        (meant.len(), lcs(&meant, &got))
    } else {
        let (meant, got) = (words(text), words(read));
        (meant.len(), lcs(&meant, &got))
    }
}

/// Whether an embodiment can sign sentences (it has shoulders to place signs by): a hand alone
/// fingerspells only.
fn has_arms(spec: &EmbodimentSpec) -> bool {
    ["left_shoulder", "right_shoulder"]
        .iter()
        .all(|n| spec.keypoints().iter().any(|k| k.name == *n))
}

/// Runs the legibility evaluation (see the module docs) and writes `legibility.md` and
/// `legibility.json` into `out`.
pub(crate) fn run(
    embodiments: &[String],
    backend_names: &[String],
    policy: Option<&std::path::Path>,
    seed: u64,
    out: &std::path::Path,
    json_out: bool,
    plugins: &[PathBuf],
) -> Result<(), String> {
    // A bad --out fails now, not after the episodes.
    let inputs: Vec<&std::path::Path> = embodiments.iter().map(std::path::Path::new).collect();
    files::check_output_dir("--out", out, &["legibility.json", "legibility.md"], &inputs)?;
    let bank = Arc::new(SignBank::builtin().map_err(|e| e.to_string())?);
    let translator = LexiconTranslator::new(bank.clone()).map_err(|e| e.to_string())?;
    // Spelled words are read as a reader who sees the robot spell reads them: the manual
    // alphabet only (letters and lexical signs share handshapes, ASL's W and 6).
    let speller = translator.clone().with_options(TranslateOptions {
        fingerspelling_only: true,
        ..TranslateOptions::default()
    });
    let reader = |item: &Item| if item.spelled { &speller } else { &translator };
    let backends: Vec<Box<dyn PhysicsBackend>> = backend_names
        .iter()
        .map(|b| backends::resolve(b, plugins))
        .collect::<Result<_, _>>()?;
    // Check the output folder before the long part.
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut reads = Vec::new();
    for name in embodiments {
        let spec = embodiment_cmd::load(plugins, name)?;
        let view = SignerView::new(&spec).map_err(|e| format!("{}: {e}", spec.name()))?;
        let mut items: Vec<Item> = SPELLED_WORDS
            .iter()
            .map(|w| Item {
                text: (*w).to_owned(),
                spelled: true,
            })
            .collect();
        if has_arms(&spec) {
            items.extend(LEGIBILITY_SENTENCES.iter().map(|s| Item {
                text: (*s).to_owned(),
                spelled: false,
            }));
        }
        let mut generator = LexiconGenerator::new(bank.clone());
        let references = items
            .iter()
            .map(|item| {
                let clip = generator
                    .generate(&item.text)
                    .map_err(|e| format!("signing '{}': {e}", item.text))?;
                retarget_clip(&spec, &clip)
                    .map_err(|e| format!("retargeting '{}' onto {}: {e}", item.text, spec.name()))
            })
            .collect::<Result<Vec<_>, String>>()?;
        // The reference: what the retargeting asks of the robot.
        for (item, reference) in items.iter().zip(&references) {
            let clip = view
                .keypoints(&spec, &reference.q, reference.fps)
                .map_err(|e| e.to_string())?;
            let read = reader(item)
                .read(&clip)
                .map_or_else(|e| format!("({e})"), |r| r.text);
            reads.push(read_back(&spec, "reference", item, read, true));
        }
        // Each backend: what the robot does.
        let jobs: Vec<(usize, usize)> = (0..backends.len())
            .flat_map(|b| (0..items.len()).map(move |i| (b, i)))
            .collect();
        let performed = jobs
            .par_iter()
            .map(|&(b, i)| {
                let backend = backends[b].as_ref();
                let sampler = ReferenceSampler::for_embodiment(references[i].clone(), &spec)
                    .map_err(|e| e.to_string())?;
                let lower = run_cmd::lower_body(None, &spec, policy)?;
                let mut controller = DecoupledController::with_reference_tracker(&spec, lower)
                    .map_err(|e| e.to_string())?;
                let mut config = EpisodeConfig::for_embodiment(&spec).map_err(|e| e.to_string())?;
                config.seed = seed;
                config.record_trajectory = true;
                // From the reference's first pose, as Table I's episodes start.
                config.start = StartPose::Reference;
                let mut world = backend
                    .create_world(&WorldSpec::for_embodiment(&spec).with_seed(seed))
                    .map_err(|e| e.to_string())?;
                let episode = EpisodeRunner::new(&spec, backend.name())
                    .run(world.as_mut(), &mut controller, &sampler, &config)
                    .map_err(|e| e.to_string())?;
                let trajectory = episode
                    .trajectory
                    .ok_or("the episode recorded no trajectory")?;
                let ticks = trajectory.time.len();
                let span = trajectory.time.last().copied().unwrap_or(0.0)
                    - trajectory.time.first().copied().unwrap_or(0.0);
                if ticks < 2 || span <= 0.0 {
                    return Err(format!(
                        "{} on {}: the episode of '{}' lasted {ticks} tick(s)",
                        spec.name(),
                        backend.name(),
                        items[i].text
                    ));
                }
                let clip = view
                    .keypoints(&spec, &trajectory.q, (ticks - 1) as f64 / span)
                    .map_err(|e| e.to_string())?;
                let read = reader(&items[i])
                    .read(&clip)
                    .map_or_else(|e| format!("({e})"), |r| r.text);
                Ok(read_back(
                    &spec,
                    backend.name(),
                    &items[i],
                    read,
                    episode.report.metrics.survived,
                ))
            })
            .collect::<Result<Vec<_>, String>>()?;
        reads.extend(performed);
    }
    let rows = rows(&reads)?;
    let table = markdown(&rows, &reads);
    let doc = serde_json::json!({ "rows": rows, "reads": reads, "seed": seed });
    files::write_atomically(
        &out.join("legibility.json"),
        &serde_json::to_string_pretty(&doc).expect("serializes"),
    )?;
    files::write_atomically(&out.join("legibility.md"), &table)?;
    if json_out {
        stdoutln!(
            "{}",
            serde_json::to_string_pretty(&doc["rows"]).expect("serializes")
        );
    } else {
        stdout!("{table}");
        stdoutln!(
            "\nwrote {} and {}",
            out.join("legibility.md").display(),
            out.join("legibility.json").display()
        );
    }
    Ok(())
}

fn read_back(
    spec: &EmbodimentSpec,
    source: &str,
    item: &Item,
    read: String,
    survived: bool,
) -> ReadBack {
    let (units, units_read) = score(&item.text, &read, item.spelled);
    ReadBack {
        embodiment: spec.name().to_owned(),
        source: source.to_owned(),
        text: item.text.clone(),
        spelled: item.spelled,
        read,
        units,
        units_read,
        survived,
    }
}

fn rows(reads: &[ReadBack]) -> Result<Vec<Row>, String> {
    let mut keys: Vec<(String, String)> = reads
        .iter()
        .map(|r| (r.embodiment.clone(), r.source.clone()))
        .collect();
    keys.dedup();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .map(|(embodiment, source)| {
            let mine: Vec<&ReadBack> = reads
                .iter()
                .filter(|r| r.embodiment == embodiment && r.source == source)
                .collect();
            let sum = |spelled: bool, f: fn(&ReadBack) -> usize| {
                mine.iter()
                    .filter(|r| r.spelled == spelled)
                    .map(|r| f(r))
                    .sum()
            };
            // BLEU over words; a spelled word is one word, its letters joined.
            let hypotheses: Vec<String> = mine.iter().map(|r| r.read.to_lowercase()).collect();
            let references: Vec<String> = mine.iter().map(|r| words(&r.text).join(" ")).collect();
            let b = bleu(&hypotheses, &references, BleuConvention::Sacrebleu)
                .map_err(|e| e.to_string())?;
            Ok(Row {
                embodiment,
                source,
                signs: sum(false, |r| r.units),
                signs_read: sum(false, |r| r.units_read),
                letters: sum(true, |r| r.units),
                letters_read: sum(true, |r| r.units_read),
                bleu: b.bleu[3],
            })
        })
        .collect()
}

fn markdown(rows: &[Row], reads: &[ReadBack]) -> String {
    let pct = |a: usize, n: usize| {
        if n == 0 {
            "—".to_owned()
        } else {
            format!("{:.0} % ({a}/{n})", 100.0 * a as f64 / n as f64)
        }
    };
    let mut out = String::from(
        "# Legibility: the translator reads the robot's own keypoints\n\n\
         Signs read: the meant words read back in order (longest common subsequence); letters \
         the same for fingerspelled words. BLEU-4 (sacrebleu) of the read texts. `reference`: the \
         retargeted reference, no physics.\n\n\
         | embodiment | source | signs read | letters read | BLEU-4 |\n|---|---|---|---|---|\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {:.1} |\n",
            r.embodiment,
            r.source,
            pct(r.signs_read, r.signs),
            pct(r.letters_read, r.letters),
            r.bleu
        ));
    }
    out.push_str(
        "\n## What was read\n\n| embodiment | source | meant | read |\n|---|---|---|---|\n",
    );
    for r in reads {
        out.push_str(&format!(
            "| {} | {} | {} | {}{} |\n",
            r.embodiment,
            r.source,
            r.text,
            r.read,
            if r.survived { "" } else { " (fell)" }
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letters_and_signs_are_scored_in_order() {
        assert_eq!(score("cab", "CAB", true), (3, 3));
        assert_eq!(score("cab", "bac", true), (3, 1));
        assert_eq!(score("jump", "jmp", true), (4, 3));
        assert_eq!(
            score(
                "hello, what do you want to buy?",
                "hello you want buy",
                false
            ),
            (7, 4)
        );
        assert_eq!(score("thank you, goodbye", "", false), (3, 0));
    }
}
