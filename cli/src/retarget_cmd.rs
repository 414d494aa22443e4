//! `signbot retarget`: human motion (SMPL-X clips, real signers' `.pose` keypoints) → robot
//! reference files for an embodiment.
//!
//! One input (a clip file or a SOKE folder of per-frame pickles) gives one `--out` file, as
//! always. Several `--motion`, or a folder of clips, is a batch: `--out` is a directory, each
//! clip becomes `<stem>.sbm` (or `.json` with `--format json`), the clips are retargeted in
//! parallel under a progress bar, and a clip that fails is reported by name while the others
//! are still written (each file is written atomically: a failed clip leaves nothing behind).

use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde_json::{json, Value};

use signbot::embodiment::EmbodimentSpec;
use signbot::motion::io::{read_motion, read_soke_dir, write_reference, NativeFormat, SmplxModel};
use signbot::motion::{HumanMotion, KeypointClip, RobotReference};
use signbot::retarget::body::{BodyRetargetOptions, BodyRetargetReport, RootMode};
use signbot::retarget::keypoints::{retarget_keypoints, ErrorStats, KeypointRetargetOptions};
use signbot::retarget::{position, retarget_clip_full};
use signbot::side::Side;

use crate::embodiment_cmd;

/// The file format of the written references.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum FormatChoice {
    /// signbot's JSON (human-readable), `.json`.
    Json,
    /// signbot's compact binary layout, `.sbm`.
    Binary,
}

/// What `retarget` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct RetargetArgs {
    /// Embodiment: a built-in name (h1, w1, linker_hand, ...) or a manifest file.
    #[arg(long)]
    pub(crate) embodiment: String,
    /// A clip file, a SOKE folder (one clip) or a folder of clips (a batch); repeatable
    /// (several clips are a batch).
    #[arg(long = "motion", value_name = "PATH", required = true)]
    pub(crate) motions: Vec<PathBuf>,
    /// The reference file to write (one clip: `.json` is JSON, anything else binary), or
    /// the directory to write `<stem>.sbm`/`.json` into (a batch).
    #[arg(long, value_name = "PATH")]
    pub(crate) out: PathBuf,
    /// Format of the written references (default: binary in a batch; for one clip, from
    /// the --out extension).
    #[arg(long, value_enum)]
    pub(crate) format: Option<FormatChoice>,
    /// Frame rate of SOKE folders, which carry none (How2Sign 24, Phoenix-2014T 25).
    #[arg(long, value_name = "FPS")]
    pub(crate) soke_fps: Option<f64>,
    /// Let the root follow the human pelvis (default: a fixed stance, as SignBot).
    #[arg(long)]
    pub(crate) follow_root: bool,
    #[command(flatten)]
    pub(crate) smplx_model: crate::run_cmd::SmplxModelArg,
    /// Retarget the body only (for clips whose hands are relative to the mean hand when no
    /// --smplx-model is given).
    #[arg(long)]
    pub(crate) no_hands: bool,
    /// Skip the IK refinement (pure rotation transfer; faster, less accurate).
    #[arg(long)]
    pub(crate) no_ik: bool,
    /// Print a JSON summary on stdout (one document, a batch included) instead of text: per
    /// clip its files, frames and rates, `motion_kind` (`smplx` or `keypoints`) and the
    /// retargeting's errors (`report` for SMPL-X clips: frames, clamps, residuals, IK).
    #[arg(long)]
    pub(crate) json: bool,
}

/// The extensions of the files a batch folder contributes (what [`read_motion`] reads).
const CLIP_EXTENSIONS: &[&str] = &["npz", "pkl", "json", "sbm", "pose"];

/// A key every SOKE frame pickle holds (and a SignAvatars clip does not).
const SOKE_KEY: &[u8] = b"smplx_root_pose";

/// One clip to retarget.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Source {
    /// A clip file (AMASS .npz, SignAvatars .pkl, signbot .json/.sbm).
    File(PathBuf),
    /// A SOKE folder of per-frame pickles (one clip).
    Soke(PathBuf),
}

impl Source {
    fn path(&self) -> &Path {
        match self {
            Self::File(p) | Self::Soke(p) => p,
        }
    }

    /// The output file's name without extension: the file's stem, or the SOKE folder's name.
    fn stem(&self) -> String {
        let name = match self {
            Self::File(p) => p.file_stem(),
            Self::Soke(p) => p.file_name(),
        };
        name.map_or_else(|| "clip".to_owned(), |n| n.to_string_lossy().into_owned())
    }
}

/// Whether `dir` is a SOKE clip: its clip files are all `.pkl` and the first one is a SOKE
/// frame (holds the `smplx_root_pose` key).
fn is_soke_folder(dir: &Path) -> Result<bool, String> {
    let (files, _) = list_dir(dir)?;
    let clips: Vec<&PathBuf> = files.iter().filter(|p| has_clip_extension(p)).collect();
    if clips.is_empty() || clips.iter().any(|p| !has_extension(p, "pkl")) {
        return Ok(false);
    }
    Ok(looks_like_soke_frame(clips[0]))
}

fn looks_like_soke_frame(path: &Path) -> bool {
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(1 << 16).read_to_end(&mut head));
    read.is_ok() && head.windows(SOKE_KEY.len()).any(|w| w == SOKE_KEY)
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn has_clip_extension(path: &Path) -> bool {
    CLIP_EXTENSIONS.iter().any(|e| has_extension(path, e))
}

/// The visible files and folders of `dir`, sorted.
fn list_dir(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>), String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let (mut files, mut dirs) = (Vec::new(), Vec::new());
    for entry in entries {
        let path = entry
            .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
            .path();
        if path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        {
            continue;
        }
        if path.is_dir() {
            dirs.push(path);
        } else if path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    dirs.sort();
    Ok((files, dirs))
}

/// The clips of a folder that is not itself a SOKE clip: its clip files and its SOKE
/// sub-folders (not recursive otherwise).
fn folder_clips(dir: &Path) -> Result<Vec<Source>, String> {
    let (files, dirs) = list_dir(dir)?;
    let mut out: Vec<Source> = files
        .into_iter()
        .filter(|p| has_clip_extension(p))
        .map(Source::File)
        .collect();
    for d in dirs {
        if is_soke_folder(&d)? {
            out.push(Source::Soke(d));
        }
    }
    if out.is_empty() {
        return Err(format!(
            "{} holds no motion clips (.{} files, or SOKE folders of per-frame .pkl)",
            dir.display(),
            CLIP_EXTENSIONS.join(", .")
        ));
    }
    Ok(out)
}

/// The clips to retarget and whether this is a batch (`--out` a directory).
fn plan(motions: &[PathBuf]) -> Result<(Vec<Source>, bool), String> {
    let mut batch = motions.len() > 1;
    let mut sources = Vec::new();
    for m in motions {
        if !m.is_dir() {
            sources.push(Source::File(m.clone()));
        } else if is_soke_folder(m)? {
            sources.push(Source::Soke(m.clone()));
        } else {
            batch = true;
            sources.extend(folder_clips(m)?);
        }
    }
    if sources.is_empty() {
        return Err("no motion given: pass --motion <clip file or folder>".into());
    }
    Ok((sources, batch))
}

/// How every clip is retargeted.
struct Retargeting<'a> {
    spec: &'a EmbodimentSpec,
    model: Option<SmplxModel>,
    options: BodyRetargetOptions,
    want_hands: bool,
    soke_fps: Option<f64>,
}

/// One written reference: its JSON summary and its line of the text report.
struct Written {
    summary: Value,
    line: String,
}

fn format_name(format: NativeFormat) -> &'static str {
    if format == NativeFormat::Json {
        "json"
    } else {
        "binary"
    }
}

fn native(choice: FormatChoice) -> NativeFormat {
    match choice {
        FormatChoice::Json => NativeFormat::Json,
        FormatChoice::Binary => NativeFormat::Binary,
    }
}

impl Retargeting<'_> {
    fn one(&self, source: &Source, out: &Path, format: NativeFormat) -> Result<Written, String> {
        let motion = source.path();
        let clip = match source {
            Source::Soke(dir) => {
                let fps = self.soke_fps.ok_or_else(|| {
                    format!(
                        "{} is a folder of per-frame SOKE pickles; give its frame rate with --soke-fps (How2Sign 24, Phoenix-2014T 25)",
                        dir.display()
                    )
                })?;
                read_soke_dir(dir, fps).map_err(|e| e.to_string())?
            }
            Source::File(path) => match read_motion(path).map_err(|e| e.to_string())? {
                HumanMotion::Smplx(clip) => clip,
                HumanMotion::Keypoints(keypoints) => {
                    return self.one_keypoints(&keypoints, motion, out, format)
                }
            },
        };
        let skeleton = crate::run_cmd::skeleton_for(self.model.as_ref(), &clip)?;
        if self.want_hands && !clip.flat_hand_mean && skeleton.hands_mean().is_none() {
            return Err(crate::run_cmd::mean_hand_advice(motion));
        }
        let (reference, report) =
            retarget_clip_full(self.spec, &skeleton, &clip, &self.options, self.want_hands)
                .map_err(|e| format!("{}: {e}", motion.display()))?;
        write_reference(out, &reference, format).map_err(|e| e.to_string())?;
        let mut summary = self.summary(motion, out, format, (clip.frames(), clip.fps), &reference);
        summary["motion_kind"] = json!("smplx");
        summary["report"] = report_json(&report);
        let line = format!(
            "wrote {} ({} frames at {} Hz, {} DoF{}) from {} ({} frames at {} fps)",
            out.display(),
            reference.frames(),
            reference.fps,
            reference.dof(),
            if self.want_hands {
                ", hands retargeted"
            } else {
                ", body only"
            },
            motion.display(),
            clip.frames(),
            clip.fps
        );
        Ok(Written { summary, line })
    }

    /// The JSON summary of one written reference (what both motion kinds report).
    fn summary(
        &self,
        motion: &Path,
        out: &Path,
        format: NativeFormat,
        (clip_frames, clip_fps): (usize, f64),
        reference: &RobotReference,
    ) -> Value {
        json!({
            "embodiment": self.spec.name(),
            "motion": motion.display().to_string(),
            "out": out.display().to_string(),
            "format": format_name(format),
            "clip_frames": clip_frames,
            "clip_fps": clip_fps,
            "frames": reference.frames(),
            "fps": reference.fps,
            "dof": reference.dof(),
            "hands": self.want_hands,
        })
    }

    /// A real signer's keypoints (a `.pose` file): the arms by IK on the body keypoints, the
    /// hands by the vector method on their landmarks, with the errors that say how well.
    fn one_keypoints(
        &self,
        clip: &KeypointClip,
        motion: &Path,
        out: &Path,
        format: NativeFormat,
    ) -> Result<Written, String> {
        let stats = |s: Option<ErrorStats>| {
            s.map_or(Value::Null, |s| json!({ "mean": s.mean, "max": s.max }))
        };
        // No body map (an embodiment inferred by `embodiment new`): the arms by IK on their
        // keypoints, as `run` does (signbot_retarget::position).
        let mapless = self.spec.body_retarget().is_none() && position::can_retarget(self.spec);
        let (reference, hand_error, arm_error, held) = if mapless {
            let mut options = position::PositionRetargetOptions::default();
            options.hands = self.want_hands;
            let (reference, report) =
                position::retarget_keypoint_positions(self.spec, clip, &options)
                    .map_err(|e| format!("{}: {e}", motion.display()))?;
            (reference, report.hand_error_mm, report.arm_error_mm, None)
        } else {
            let mut options = KeypointRetargetOptions::default();
            options.hands = self.want_hands;
            options.ik = self.options.ik;
            let (reference, report) = retarget_keypoints(self.spec, clip, &options)
                .map_err(|e| format!("{}: {e}", motion.display()))?;
            let held = json!({
                "left": report.held_frames(Side::Left),
                "right": report.held_frames(Side::Right),
            });
            (
                reference,
                report.hand_error_mm,
                report.arm_error_mm,
                Some(held),
            )
        };
        write_reference(out, &reference, format).map_err(|e| e.to_string())?;
        let mut summary = self.summary(motion, out, format, (clip.frames(), clip.fps), &reference);
        summary["motion_kind"] = json!("keypoints");
        summary["hand_error_mm"] = stats(hand_error);
        summary["arm_error_mm"] = stats(arm_error);
        summary["hand_frames_held"] = held.unwrap_or(Value::Null);
        let error = |name: &str, s: Option<ErrorStats>| {
            s.map_or(String::new(), |s| {
                format!(", {name} error {:.1} mm mean / {:.1} mm max", s.mean, s.max)
            })
        };
        let line = format!(
            "wrote {} ({} frames at {} Hz, {} DoF) from the keypoints of {} ({} frames at {} fps){}{}",
            out.display(),
            reference.frames(),
            reference.fps,
            reference.dof(),
            motion.display(),
            clip.frames(),
            clip.fps,
            error("hand", hand_error),
            error("arm", arm_error),
        );
        Ok(Written { summary, line })
    }
}

/// The body retargeter's report in `--json` (a clip's `report`), in a stable shape:
/// `{"frames": n, "clamps": [{"dof", "name", "frames", "max_excess"}], "residuals":
/// [{"smplx_joint", "name", "max", "mean"}], "ik": [{"side": "left" | "right",
/// "arm_length_ratio", "mean_before", "max_before", "mean_after", "max_after"}]}`; excesses and
/// residuals in rad, IK distances in m. (It used to be the Rust `Debug` text of the report, which
/// no program could read and which changed with the code.)
fn report_json(report: &BodyRetargetReport) -> Value {
    let side = |s: Side| match s {
        Side::Left => "left",
        Side::Right => "right",
    };
    json!({
        "frames": report.frames,
        "clamps": report.clamps.iter().map(|c| json!({
            "dof": c.dof,
            "name": c.name,
            "frames": c.frames,
            "max_excess": c.max_excess,
        })).collect::<Vec<_>>(),
        "residuals": report.residuals.iter().map(|r| json!({
            "smplx_joint": r.smplx_joint,
            "name": r.name,
            "max": r.max,
            "mean": r.mean,
        })).collect::<Vec<_>>(),
        "ik": report.ik.iter().map(|a| json!({
            "side": side(a.side),
            "arm_length_ratio": a.arm_length_ratio,
            "mean_before": a.mean_before,
            "max_before": a.max_before,
            "mean_after": a.mean_after,
            "max_after": a.max_after,
        })).collect::<Vec<_>>(),
    })
}

fn pretty(value: &Value) -> String {
    serde_json::to_string_pretty(value).expect("JSON always serializes")
}

/// The inputs an output must not be: the clips (each file, or each SOKE folder's frames are
/// not outputs anyway), the SMPL-X model and the manifest.
fn inputs<'a>(sources: &'a [Source], args: &'a RetargetArgs) -> Vec<&'a Path> {
    let mut inputs: Vec<&Path> = sources.iter().map(Source::path).collect();
    inputs.extend(args.smplx_model.path.as_deref());
    inputs.push(Path::new(&args.embodiment));
    inputs
}

pub(crate) fn run(args: &RetargetArgs, plugins: &[PathBuf]) -> Result<(), String> {
    let (sources, batch) = plan(&args.motions)?;
    // The outputs are checked before anything is read or retargeted.
    let batch_plan = if batch {
        Some(batch_targets(&sources, args)?)
    } else {
        crate::files::check_output_file("--out", &args.out, &inputs(&sources, args))?;
        None
    };
    let spec = embodiment_cmd::load(plugins, &args.embodiment)?;
    let mut options = BodyRetargetOptions::default();
    if args.follow_root {
        options.root = RootMode::Follow;
    }
    if args.no_ik {
        options.ik = None;
    }
    let job = Retargeting {
        spec: &spec,
        model: args.smplx_model.load()?,
        options,
        want_hands: !args.no_hands && !spec.hand_retarget().is_empty(),
        soke_fps: args.soke_fps,
    };
    if let Some((format, targets)) = batch_plan {
        return run_batch(&job, &sources, args, format, &targets);
    }
    // One clip, one file: the format follows the extension unless --format says otherwise.
    let format = args.format.map_or_else(
        || {
            if args.out.extension().and_then(|e| e.to_str()) == Some("json") {
                NativeFormat::Json
            } else {
                NativeFormat::Binary
            }
        },
        native,
    );
    let written = job.one(&sources[0], &args.out, format)?;
    if args.json {
        stdoutln!("{}", pretty(&written.summary));
    } else {
        stdoutln!("{}", written.line);
    }
    Ok(())
}

/// A batch's format and output files, after the checks that refuse it before any work: `--out`
/// a file, two clips of one stem, an output that is a device, a FIFO or one of the clips.
fn batch_targets(
    sources: &[Source],
    args: &RetargetArgs,
) -> Result<(NativeFormat, Vec<PathBuf>), String> {
    let format = native(args.format.unwrap_or(FormatChoice::Binary));
    let extension = if format == NativeFormat::Json {
        "json"
    } else {
        "sbm"
    };
    if args.out.exists() && !args.out.is_dir() {
        return Err(format!(
            "--out {} is a file; with several clips (or a folder of clips) --out is the directory the references are written into",
            args.out.display()
        ));
    }
    // Two clips with the same stem would overwrite each other: refuse before writing anything.
    let mut by_name: BTreeMap<String, Vec<&Path>> = BTreeMap::new();
    for s in sources {
        by_name.entry(s.stem()).or_default().push(s.path());
    }
    if let Some((name, paths)) = by_name.iter().find(|(_, p)| p.len() > 1) {
        return Err(format!(
            "{} would all be written to {}: each clip becomes <stem>.{extension}, so give clips distinct names (or retarget them separately)",
            paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            args.out.join(format!("{name}.{extension}")).display()
        ));
    }
    let names: Vec<String> = sources
        .iter()
        .map(|s| format!("{}.{extension}", s.stem()))
        .collect();
    // Never overwrite an input (e.g. `--out` is the input folder and the clips are .json).
    let inputs = inputs(sources, args);
    for (s, name) in sources.iter().zip(&names) {
        if signbot::fs::check_output_file(&args.out.join(name), &[s.path()])
            .is_err_and(|e| matches!(e, signbot::fs::OutputError::IsAnInput { .. }))
        {
            return Err(format!(
                "the reference of {} would overwrite the clip itself; choose another --out directory or --format",
                s.path().display()
            ));
        }
    }
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    crate::files::check_output_dir("--out", &args.out, &names, &inputs)?;
    let targets = names.iter().map(|n| args.out.join(n)).collect();
    Ok((format, targets))
}

fn run_batch(
    job: &Retargeting<'_>,
    sources: &[Source],
    args: &RetargetArgs,
    format: NativeFormat,
    targets: &[PathBuf],
) -> Result<(), String> {
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let bar = crate::progress_bar(
        sources.len() as u64,
        "{elapsed_precise} [{bar:30}] {pos}/{len} clips  {msg}",
        args.json,
    );
    let results: Vec<Result<Written, String>> = sources
        .par_iter()
        .zip(targets)
        .map(|(s, t)| {
            let r = job.one(s, t, format);
            bar.set_message(s.stem());
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let failed: Vec<String> = sources
        .iter()
        .zip(&results)
        .filter(|(_, r)| r.is_err())
        .map(|(s, _)| s.path().display().to_string())
        .collect();
    let written = sources.len() - failed.len();
    if args.json {
        let clips: Vec<Value> = sources
            .iter()
            .zip(targets)
            .zip(&results)
            .map(|((s, t), r)| match r {
                Ok(w) => {
                    let mut v = w.summary.clone();
                    v["ok"] = json!(true);
                    v
                }
                Err(e) => json!({
                    "ok": false,
                    "motion": s.path().display().to_string(),
                    "out": t.display().to_string(),
                    "error": e,
                }),
            })
            .collect();
        stdoutln!(
            "{}",
            pretty(&json!({
                "embodiment": job.spec.name(),
                "out": args.out.display().to_string(),
                "format": format_name(format),
                "hands": job.want_hands,
                "clips": sources.len(),
                "written": written,
                "failed": failed,
                "results": clips,
            }))
        );
    } else {
        for (s, r) in sources.iter().zip(&results) {
            match r {
                Ok(w) => stdoutln!("{}", w.line),
                Err(e) => {
                    let path = s.path().display().to_string();
                    if e.contains(&path) {
                        eprintln!("failed: {e}");
                    } else {
                        eprintln!("failed {path}: {e}");
                    }
                }
            }
        }
        stdoutln!(
            "retargeted {written} of {} clips to {} for {} ({}{})",
            sources.len(),
            args.out.display(),
            job.spec.name(),
            format_name(format),
            if job.want_hands {
                ", hands retargeted"
            } else {
                ", body only"
            }
        );
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} of {} clips failed: {}{}",
            failed.len(),
            sources.len(),
            failed.join(", "),
            match written {
                0 => String::new(),
                1 => " (the other clip was written)".to_owned(),
                n => format!(" (the other {n} were written)"),
            }
        ))
    }
}
