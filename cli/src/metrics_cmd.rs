//! `signbot metrics`: BLEU/ROUGE-L of translations under a named convention, DTW-JPE and
//! DTW-PA-JPE of generated motion.

use std::path::{Path, PathBuf};

use clap::Subcommand;
use serde_json::{json, Value};

use signbot::limits;
use signbot::metrics::motion::{
    jpe_metrics, reference_metrics, smplx_part_metrics, Dtw, JpeMetrics, KeypointSeq,
    SmplxKeypointOptions, SmplxPart,
};
use signbot::metrics::text::{
    text_metrics, text_metrics_with, BleuConvention, RougeConvention, TextConvention, TextLevel,
    TextScores,
};
use signbot::motion::io::{detect, read_motion, read_reference, read_soke_dir};
use signbot::motion::keypoints::BodyPoint;
use signbot::motion::skeleton::HAND_KEYPOINT_COUNT;
use signbot::motion::skeleton::{HumanSkeleton, HAND_POSE_VALUES};
use signbot::motion::{HumanMotion, KeypointClip, RobotReference, SmplxClip};
use signbot::side::Side;

/// The `metrics` subcommands.
#[derive(Debug, Subcommand)]
pub(crate) enum MetricsCommand {
    /// BLEU-1..4 and ROUGE-L of translations against references, under a named convention.
    ///
    /// Both files are UTF-8 text, one sentence per line, the same number of lines in both.
    /// Conventions: sacrebleu
    /// (sacrebleu 2.6, 13a, exp smoothing + rouge-score F1), soke (sacrebleu 1.4.2
    /// raw_corpus_bleu + tf_seq2seq ROUGE-L, beta = P/R), signjoey (the same BLEU + coco ROUGE-L,
    /// beta = 1.2), slrt (sacrebleu 1.4.2 corpus_bleu, 13a, exp + PyPI rouge 1.0.1). Numbers from
    /// different conventions are not comparable.
    Text(TextArgs),
    /// DTW-JPE and DTW-PA-JPE of a generated motion against a reference motion.
    ///
    /// SOKE's definitions (per-frame translation or Procrustes alignment, DTW path cost
    /// accumulated in metres) between a predicted and a reference motion: two SMPL-X clips (any format `signbot retarget` reads; body on SOKE's joints neck,
    /// shoulders, elbows, wrists; each hand on its 21 keypoints) or two robot references of the
    /// same embodiment (all keypoints).
    Motion(MotionArgs),
    /// List the text conventions (sacrebleu, soke, signjoey, slrt) and what each computes.
    Conventions(ConventionsArgs),
}

/// What `metrics text` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct TextArgs {
    /// Text file of hypotheses (system output), one sentence per line.
    #[arg(long)]
    pub(crate) hyp: PathBuf,
    /// Text file of references, one sentence per line.
    #[arg(long = "ref", value_name = "REF")]
    pub(crate) reference: PathBuf,
    /// The convention: sacrebleu, soke, signjoey or slrt.
    #[arg(long, default_value = "sacrebleu")]
    pub(crate) convention: TextConvention,
    /// Override the convention's BLEU: sacrebleu, sacrebleu-zh, signjoey, slrt.
    #[arg(long)]
    pub(crate) bleu: Option<BleuConvention>,
    /// Override the convention's ROUGE-L: rouge-score, tf-seq2seq, coco, pltrdy,
    /// f1-whitespace.
    #[arg(long)]
    pub(crate) rouge: Option<RougeConvention>,
    /// Character level: score the non-space characters, joined by single spaces (Chinese).
    #[arg(long)]
    pub(crate) char_level: bool,
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What `metrics motion` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct MotionArgs {
    /// The predicted (generated) motion: an SMPL-X clip or a robot reference.
    #[arg(long)]
    pub(crate) pred: PathBuf,
    /// The reference (ground-truth) motion, of the same kind as --pred.
    #[arg(long = "ref", value_name = "REF")]
    pub(crate) reference: PathBuf,
    /// Frame rate of a SOKE folder of per-frame pickles (they carry none).
    #[arg(long)]
    pub(crate) soke_fps: Option<f64>,
    /// The SMPL-X mean hand poses, a JSON file {"hands_meanl": [45 numbers], "hands_meanr":
    /// [45 numbers]} taken from your SMPL-X model file; needed for the hands of clips whose
    /// hand poses are offsets from the mean hand (SignAvatars, SOKE).
    #[arg(long, value_name = "JSON", conflicts_with = "path")]
    pub(crate) hands_mean: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) smplx_model: crate::run_cmd::SmplxModelArg,
    /// Use the clips' root orientation, translation and lower body as given (default: zeroed
    /// as SOKE's decoder does, so only the upper body enters).
    #[arg(long)]
    pub(crate) full_body: bool,
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What `metrics conventions` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct ConventionsArgs {
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
}

/// `writeln!` into a `String` (which cannot fail).
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}

pub(crate) fn run(command: &MetricsCommand) -> Result<(), String> {
    match command {
        MetricsCommand::Text(args) => text(args),
        MetricsCommand::Motion(args) => motion(args),
        MetricsCommand::Conventions(args) => conventions(args.json),
    }
}

/// Writes the report to stdout (a closed pipe, `| head`, is no error: see `write_stdout`).
fn emit(text: &str) -> Result<(), String> {
    stdout!("{text}");
    Ok(())
}

fn json_text(value: &Value) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("JSON always serializes");
    s.push('\n');
    s
}

// ---------------------------------------------------------------------------------------------
// Text

/// The lines of a UTF-8 text file; an empty file is an error.
fn read_lines(path: &Path, flag: &str) -> Result<Vec<String>, String> {
    // A regular file of at most MAX_TEXT_BYTES: `/dev/zero` or a FIFO is refused unread.
    let text = limits::read_to_string_bounded(path, limits::MAX_TEXT_BYTES)
        .map_err(|e| format!("{flag} {e}"))?;
    let lines: Vec<String> = text.lines().map(str::to_owned).collect();
    if lines.is_empty() {
        return Err(format!(
            "{flag} {} is empty: expected one sentence per line",
            path.display()
        ));
    }
    Ok(lines)
}

fn text(args: &TextArgs) -> Result<(), String> {
    let (hyp_path, ref_path, convention) = (&args.hyp, &args.reference, args.convention);
    let hyps = read_lines(hyp_path, "--hyp")?;
    let refs = read_lines(ref_path, "--ref")?;
    if hyps.len() != refs.len() {
        return Err(format!(
            "--hyp {} has {} lines but --ref {} has {}: give one sentence per line and the same number of lines in both",
            hyp_path.display(),
            hyps.len(),
            ref_path.display(),
            refs.len()
        ));
    }
    let level = if args.char_level {
        TextLevel::Char
    } else {
        TextLevel::Word
    };
    let bleu_convention = args.bleu.unwrap_or(convention.bleu());
    let rouge_convention = args.rouge.unwrap_or(convention.rouge());
    let scores =
        if bleu_convention == convention.bleu() && rouge_convention == convention.rouge() {
            text_metrics(&hyps, &refs, convention, level)
        } else {
            text_metrics_with(&hyps, &refs, bleu_convention, rouge_convention, level)
        }
        .map_err(|e| e.to_string())?;
    if args.json {
        emit(&json_text(&text_json(&scores)))
    } else {
        emit(&text_table(&scores))
    }
}

fn text_json(s: &TextScores) -> Value {
    let b = &s.bleu;
    json!({
        "convention": s.convention.map_or("custom", TextConvention::name),
        "level": s.level.name(),
        "sentences": s.sentences,
        "bleu": {
            "convention": b.convention.name(),
            "bleu1": b.bleu[0],
            "bleu2": b.bleu[1],
            "bleu3": b.bleu[2],
            "bleu4": b.bleu[3],
            "precisions": b.precisions,
            "bp": b.bp,
            "sys_len": b.stats.sys_len,
            "ref_len": b.stats.ref_len,
            "counts": b.stats.correct,
            "totals": b.stats.total,
            "signature": b.signature(),
        },
        "rouge_l": {
            "convention": s.rouge_l.convention.name(),
            "f": s.rouge_l.f,
            "p": s.rouge_l.p,
            "r": s.rouge_l.r,
            "signature": s.rouge_l.signature(),
        },
        "signature": s.signature(),
    })
}

fn text_table(s: &TextScores) -> String {
    let mut out = String::new();
    match s.convention {
        Some(c) => outln!(out, "convention {} — {}", c.name(), c.description()),
        None => outln!(
            out,
            "custom convention — BLEU {}, ROUGE-L {}",
            s.bleu.convention.name(),
            s.rouge_l.convention.name()
        ),
    }
    outln!(
        out,
        "{} sentence pairs, {} level (scores 0-100)",
        s.sentences,
        s.level.name()
    );
    let b = &s.bleu.bleu;
    outln!(
        out,
        "BLEU-1 {:8.4}   BLEU-2 {:8.4}   BLEU-3 {:8.4}   BLEU-4 {:8.4}",
        b[0],
        b[1],
        b[2],
        b[3]
    );
    outln!(
        out,
        "ROUGE-L {:7.4}   (P {:.4}, R {:.4})",
        s.rouge_l.f,
        s.rouge_l.p,
        s.rouge_l.r
    );
    outln!(out, "signature: {}", s.signature());
    out
}

fn conventions(json: bool) -> Result<(), String> {
    let rows: Vec<Value> = TextConvention::ALL
        .iter()
        .map(|c| {
            json!({
                "name": c.name(),
                "bleu": c.bleu().name(),
                "rouge_l": c.rouge().name(),
                "description": c.description(),
            })
        })
        .collect();
    let mut out = String::new();
    if json {
        out = json_text(&json!({
            "text_conventions": rows,
            "bleu": BleuConvention::ALL.iter().map(|c| json!({"name": c.name(), "signature": c.signature()})).collect::<Vec<_>>(),
            "rouge_l": RougeConvention::ALL.iter().map(|c| json!({"name": c.name(), "signature": c.signature()})).collect::<Vec<_>>(),
        }));
    } else {
        outln!(
            out,
            "{:<10} {:<10} {:<12} description",
            "name",
            "bleu",
            "rouge-l"
        );
        for c in TextConvention::ALL {
            outln!(
                out,
                "{:<10} {:<10} {:<12} {}",
                c.name(),
                c.bleu().name(),
                c.rouge().name(),
                c.description()
            );
        }
        outln!(
            out,
            "\n--bleu also takes: {}",
            BleuConvention::ALL.map(BleuConvention::name).join(", ")
        );
        outln!(
            out,
            "--rouge also takes: {}",
            RougeConvention::ALL.map(RougeConvention::name).join(", ")
        );
    }
    emit(&out)
}

// ---------------------------------------------------------------------------------------------
// Motion

/// A motion file as read: an SMPL-X clip or a robot reference.
#[derive(Debug)]
enum Motion {
    Clip(SmplxClip),
    Reference(RobotReference),
    Keypoints(KeypointClip),
}

fn load_motion(path: &Path, flag: &str, soke_fps: Option<f64>) -> Result<Motion, String> {
    if path.is_dir() {
        let fps = soke_fps.ok_or_else(|| {
            format!(
                "{flag} {} is a folder of per-frame SOKE pickles; give its frame rate with --soke-fps (How2Sign 24, Phoenix-2014T 25)",
                path.display()
            )
        })?;
        return read_soke_dir(path, fps)
            .map(Motion::Clip)
            .map_err(|e| format!("{flag} {e}"));
    }
    if detect(path).is_ok_and(|k| k.is_reference()) {
        return read_reference(path)
            .map(Motion::Reference)
            .map_err(|e| format!("{flag} {e}"));
    }
    match read_motion(path) {
        Ok(HumanMotion::Smplx(clip)) => Ok(Motion::Clip(clip)),
        Ok(HumanMotion::Keypoints(keypoints)) => Ok(Motion::Keypoints(keypoints)),
        Err(e) => Err(format!("{flag} {e}")),
    }
}

/// `{"hands_meanl": [45], "hands_meanr": [45]}`.
fn load_hands_mean(path: &Path, skeleton: HumanSkeleton) -> Result<HumanSkeleton, String> {
    let text = limits::read_to_string_bounded(path, limits::MAX_TEXT_BYTES)
        .map_err(|e| format!("--hands-mean {e}"))?;
    let root: Value = serde_json::from_str(&text)
        .map_err(|e| format!("--hands-mean {}: not JSON: {e}", path.display()))?;
    let array = |key: &str| -> Result<Vec<f64>, String> {
        let values = root.get(key).and_then(Value::as_array).ok_or_else(|| {
            format!(
                "--hands-mean {}: missing array `{key}` (expected {{\"hands_meanl\": [{HAND_POSE_VALUES} numbers], \"hands_meanr\": [{HAND_POSE_VALUES} numbers]}})",
                path.display()
            )
        })?;
        values
            .iter()
            .map(|v| {
                v.as_f64().ok_or_else(|| {
                    format!(
                        "--hands-mean {}: `{key}` holds {v}, not a number",
                        path.display()
                    )
                })
            })
            .collect()
    };
    let (left, right) = (array("hands_meanl")?, array("hands_meanr")?);
    skeleton
        .with_hands_mean(&left, &right)
        .map_err(|e| format!("--hands-mean {}: {e}", path.display()))
}

fn dtw_json(d: &Dtw) -> Value {
    json!({
        "accumulated_cost": d.accumulated_cost,
        "path_len": d.path_len(),
        "mean_over_path": d.mean_over_path(),
        "per_ref_frame": d.per_ref_frame(),
        "per_pred_frame": d.per_pred_frame(),
    })
}

fn metrics_json(m: &JpeMetrics) -> Value {
    json!({ "dtw_jpe": dtw_json(&m.dtw_jpe), "dtw_pa_jpe": dtw_json(&m.dtw_pa_jpe) })
}

/// The skeleton both clips are evaluated on, and how to describe it: an SMPL-X model's mean
/// shape with its mean hands, the built-in skeleton with `--hands-mean`, or the built-in one.
fn metrics_skeleton(args: &MotionArgs) -> Result<(HumanSkeleton, String), String> {
    if let Some(model) = args.smplx_model.load()? {
        let skeleton = model
            .skeleton(&[])
            .map_err(|e| format!("--smplx-model {}: {e}", model.file().display()))?;
        return Ok((
            skeleton,
            format!(
                "the SMPL-X model {} (mean shape, its mean hands) for both clips",
                model.file().display()
            ),
        ));
    }
    let mut skeleton = HumanSkeleton::default();
    if let Some(path) = &args.hands_mean {
        skeleton = load_hands_mean(path, skeleton)?;
    }
    let text = format!(
        "signbot built-in adult skeleton, {:.2} m, for both clips (joints only; clip betas not used)",
        skeleton
            .stature()
            .unwrap_or(signbot::motion::skeleton::DEFAULT_STATURE)
    );
    Ok((skeleton, text))
}

fn motion(args: &MotionArgs) -> Result<(), String> {
    let (pred_path, ref_path) = (&args.pred, &args.reference);
    if let Some(fps) = args.soke_fps {
        limits::check_fps("--soke-fps", fps)?;
    }
    let (skeleton, skeleton_text) = metrics_skeleton(args)?;
    let pred = load_motion(pred_path, "--pred", args.soke_fps)?;
    let reference = load_motion(ref_path, "--ref", args.soke_fps)?;
    let report = match (&pred, &reference) {
        (Motion::Clip(p), Motion::Clip(r)) => {
            clip_report(p, r, &skeleton, &skeleton_text, args.full_body)?
        }
        (Motion::Reference(p), Motion::Reference(r)) => {
            let m = reference_metrics(p, r)
                .map_err(|e| format!("{} vs {}: {e}", pred_path.display(), ref_path.display()))?;
            let row = json!({
                "keypoints": p.keypoint_names,
                "alignment_keypoint": p.keypoint_names[0],
                "metrics": metrics_json(&m),
            });
            json!({
                "kind": "robot_reference",
                "embodiment": p.embodiment,
                "pred": {"frames": p.frames(), "fps": p.fps},
                "ref": {"frames": r.frames(), "fps": r.fps},
                "parts": {"keypoints": row},
            })
        }
        (Motion::Keypoints(p), Motion::Keypoints(r)) => keypoint_report(p, r, None)?,
        (Motion::Keypoints(p), Motion::Clip(r)) => {
            keypoint_report(p, &clip_keypoints(r, &skeleton, "--ref")?, Some("ref"))?
        }
        (Motion::Clip(p), Motion::Keypoints(r)) => {
            keypoint_report(&clip_keypoints(p, &skeleton, "--pred")?, r, Some("pred"))?
        }
        _ => {
            let kind = |m: &Motion| match m {
                Motion::Clip(_) => "an SMPL-X clip",
                Motion::Reference(_) => "a robot reference",
                Motion::Keypoints(_) => "a keypoint clip",
            };
            return Err(format!(
                "--pred {} is {} but --ref {} is {}: compare two human motions (SMPL-X clips or \
                 keypoints) or two robot references",
                pred_path.display(),
                kind(&pred),
                ref_path.display(),
                kind(&reference)
            ));
        }
    };
    let mut report = report;
    report["pred"]["path"] = json!(pred_path.display().to_string());
    report["ref"]["path"] = json!(ref_path.display().to_string());
    if args.json {
        emit(&json_text(&report))
    } else {
        emit(&motion_table(&report))
    }
}

/// An SMPL-X clip as keypoints on the metrics' skeleton.
fn clip_keypoints(
    clip: &SmplxClip,
    skeleton: &HumanSkeleton,
    flag: &str,
) -> Result<KeypointClip, String> {
    KeypointClip::from_smplx(clip, skeleton).map_err(|e| format!("{flag}: {e}"))
}

/// DTW-JPE / DTW-PA-JPE of two keypoint clips: the body (its nine points, aligned at the
/// shoulders' midpoint), and each hand (21 landmarks aligned at the wrist) over the frames in
/// which the clip shows it. `converted` names the side that was an SMPL-X clip.
fn keypoint_report(
    pred: &KeypointClip,
    reference: &KeypointClip,
    converted: Option<&str>,
) -> Result<Value, String> {
    let body = |c: &KeypointClip| -> Result<KeypointSeq, String> {
        let frames: Vec<Vec<[f64; 3]>> = (0..c.frames())
            .map(|f| {
                let mut points: Vec<[f64; 3]> = BodyPoint::ALL
                    .iter()
                    .map(|&p| c.body_point(f, p).into())
                    .collect();
                let l = c.body_point(f, BodyPoint::LeftShoulder);
                let r = c.body_point(f, BodyPoint::RightShoulder);
                points.push((0.5 * (l + r)).into());
                points
            })
            .collect();
        KeypointSeq::from_frames(&frames).map_err(|e| e.to_string())
    };
    let hand = |c: &KeypointClip, side: Side| -> Option<KeypointSeq> {
        let frames: Vec<Vec<[f64; 3]>> = (0..c.frames())
            .filter_map(|f| c.hand(f, side).map(|h| h.to_vec()))
            .collect();
        (frames.len() >= 2)
            .then(|| KeypointSeq::from_frames(&frames).ok())
            .flatten()
    };
    let mut parts = serde_json::Map::new();
    let mut skipped = serde_json::Map::new();
    let names: Vec<&str> = BodyPoint::ALL.iter().map(|p| p.name()).collect();
    let subset: Vec<usize> = (0..BodyPoint::ALL.len()).collect();
    let m = jpe_metrics(
        &body(pred)?,
        &body(reference)?,
        BodyPoint::ALL.len(),
        Some(&subset),
    )
    .map_err(|e| format!("body: {e}"))?;
    parts.insert(
        "body".into(),
        json!({"keypoints": names, "alignment_keypoint": "shoulder_centre", "metrics": metrics_json(&m)}),
    );
    for (side, name) in [(Side::Left, "left_hand"), (Side::Right, "right_hand")] {
        match (hand(pred, side), hand(reference, side)) {
            (Some(p), Some(r)) => {
                let m = jpe_metrics(&p, &r, 0, None).map_err(|e| format!("{name}: {e}"))?;
                parts.insert(
                    name.into(),
                    json!({
                        "keypoints": (0..HAND_KEYPOINT_COUNT).map(|k| format!("landmark_{k}")).collect::<Vec<_>>(),
                        "alignment_keypoint": "landmark_0 (wrist)",
                        "metrics": metrics_json(&m),
                    }),
                );
            }
            _ => {
                skipped.insert(
                    name.into(),
                    json!("the hand is present in fewer than 2 frames of one of the clips"),
                );
            }
        }
    }
    let clip = |c: &KeypointClip| {
        json!({
            "frames": c.frames(),
            "fps": c.fps,
            "hand_frames": {"left": c.hand_frames(Side::Left), "right": c.hand_frames(Side::Right)},
        })
    };
    Ok(json!({
        "kind": "keypoints",
        "pred": clip(pred),
        "ref": clip(reference),
        "skeleton": converted.map(|side| format!(
            "the {side} SMPL-X clip as keypoints by the built-in adult skeleton's forward kinematics"
        )),
        "parts": parts,
        "skipped": skipped,
    }))
}

fn clip_report(
    pred: &SmplxClip,
    reference: &SmplxClip,
    skeleton: &HumanSkeleton,
    skeleton_text: &str,
    full_body: bool,
) -> Result<Value, String> {
    let mut options = SmplxKeypointOptions::default();
    options.soke_decoding = !full_body;
    let hands_ok = |c: &SmplxClip| c.flat_hand_mean || skeleton.hands_mean().is_some();
    let mut parts = serde_json::Map::new();
    let mut skipped = serde_json::Map::new();
    let mut hand_costs = Vec::new();
    for part in SmplxPart::ALL {
        if part != SmplxPart::Body && !(hands_ok(pred) && hands_ok(reference)) {
            continue;
        }
        let m = smplx_part_metrics(pred, reference, skeleton, part, options)
            .map_err(|e| format!("{}: {e}", part.name()))?;
        if part != SmplxPart::Body {
            hand_costs.push((m.dtw_jpe.accumulated_cost, m.dtw_pa_jpe.accumulated_cost));
        }
        parts.insert(
            part.name().into(),
            json!({
                "keypoints": part.evaluated_names(),
                "alignment_keypoint": part.root_name(),
                "metrics": metrics_json(&m),
            }),
        );
    }
    if hand_costs.is_empty() {
        skipped.insert(
            "hands".into(),
            json!("the hand poses are offsets from the SMPL-X mean hand (flat_hand_mean = false) and no mean was given: pass --smplx-model with your SMPL-X model file (or --hands-mean with its hands_meanl/hands_meanr)"),
        );
    }
    let hand_mean = (hand_costs.len() == 2).then(|| {
        json!({
            "dtw_jpe": 0.5 * (hand_costs[0].0 + hand_costs[1].0),
            "dtw_pa_jpe": 0.5 * (hand_costs[0].1 + hand_costs[1].1),
        })
    });
    let clip = |c: &SmplxClip| json!({"frames": c.frames(), "fps": c.fps, "flat_hand_mean": c.flat_hand_mean});
    Ok(json!({
        "kind": "smplx",
        "pred": clip(pred),
        "ref": clip(reference),
        "skeleton": skeleton_text,
        "soke_decoding": options.soke_decoding,
        "parts": parts,
        "hands_mean_of_left_right": hand_mean,
        "skipped": skipped,
    }))
}

fn motion_table(report: &Value) -> String {
    let mut out = String::new();
    outln!(
        out,
        "DTW-JPE / DTW-PA-JPE (SOKE): DTW path cost accumulated over frames [m],"
    );
    outln!(out, "per-frame translation / Procrustes alignment");
    outln!(
        out,
        "pred {} frames, ref {} frames; {}",
        report["pred"]["frames"],
        report["ref"]["frames"],
        report["kind"].as_str().unwrap_or_default()
    );
    if let Some(s) = report["skeleton"].as_str() {
        outln!(out, "{s}");
    }
    if report["soke_decoding"] == json!(true) {
        outln!(
            out,
            "root, translation and joints 1-11 zeroed as SOKE decodes (--full-body to keep them)"
        );
    }
    outln!(
        out,
        "{:<12} {:>6} {:>12} {:>12} {:>6}",
        "part",
        "points",
        "DTW-JPE",
        "DTW-PA-JPE",
        "path"
    );
    if let Some(parts) = report["parts"].as_object() {
        for (name, p) in parts {
            let m = &p["metrics"];
            outln!(
                out,
                "{:<12} {:>6} {:>12.6} {:>12.6} {:>6}",
                name,
                p["keypoints"].as_array().map_or(0, Vec::len),
                m["dtw_jpe"]["accumulated_cost"]
                    .as_f64()
                    .unwrap_or(f64::NAN),
                m["dtw_pa_jpe"]["accumulated_cost"]
                    .as_f64()
                    .unwrap_or(f64::NAN),
                m["dtw_pa_jpe"]["path_len"]
            );
        }
    }
    if let Some(h) = report
        .get("hands_mean_of_left_right")
        .filter(|h| !h.is_null())
    {
        outln!(
            out,
            "{:<12} {:>6} {:>12.6} {:>12.6}",
            "hand (mean)",
            "",
            h["dtw_jpe"].as_f64().unwrap_or(f64::NAN),
            h["dtw_pa_jpe"].as_f64().unwrap_or(f64::NAN)
        );
    }
    if let Some(skipped) = report.get("skipped").and_then(Value::as_object) {
        for (what, why) in skipped {
            outln!(out, "{what} skipped: {}", why.as_str().unwrap_or_default());
        }
    }
    out
}
