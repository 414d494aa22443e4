//! `signbot translate`: what a sign-motion file says, as the translator reads it (paper §IV-C).

use std::path::PathBuf;
use std::sync::Arc;

use serde_json::json;
use signbot::motion::io::read_motion;
use signbot::motion::keypoints::KeypointClip;
use signbot::motion::HumanMotion;
use signbot_cerebral::generate::SignBank;
use signbot_cerebral::translate::{LexiconTranslator, TranslateOptions};

/// What `translate` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct TranslateArgs {
    /// The signs: an SMPL-X clip (.npz, .pkl, signbot .json/.sbm) or a real signer's keypoints
    /// (pose-format .pose, MediaPipe holistic or OpenPose).
    #[arg(long, value_name = "PATH")]
    pub(crate) motion: PathBuf,
    /// Read the manual alphabet only (the signer is fingerspelling): letters and lexical signs
    /// share handshapes (ASL's W and 6), which a hold alone cannot tell apart.
    #[arg(long)]
    pub(crate) fingerspelling: bool,
    /// Print `{"text": …, "glosses": […], "confidence": …}` instead of the text.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run(args: &TranslateArgs) -> Result<(), String> {
    let bank = Arc::new(SignBank::builtin().map_err(|e| e.to_string())?);
    let translator = LexiconTranslator::new(bank.clone())
        .map_err(|e| e.to_string())?
        .with_options(TranslateOptions {
            fingerspelling_only: args.fingerspelling,
            ..TranslateOptions::default()
        });
    // The translator reads the motion, never a label the file may carry.
    let keypoints: KeypointClip = match read_motion(&args.motion)
        .map_err(|e| e.to_string())?
        .without_text()
    {
        HumanMotion::Keypoints(k) => k,
        HumanMotion::Smplx(clip) => KeypointClip::from_smplx(&clip, bank.synthesizer().skeleton())
            .map_err(|e| format!("{}: {e}", args.motion.display()))?,
    };
    let reading = translator
        .read(&keypoints)
        .map_err(|e| format!("translating {}: {e}", args.motion.display()))?;
    if args.json {
        let doc = json!({
            "motion": args.motion.display().to_string(),
            "fingerspelling": args.fingerspelling,
            "text": reading.text,
            "glosses": reading.glosses,
            "confidence": reading.confidence,
        });
        stdoutln!(
            "{}",
            serde_json::to_string_pretty(&doc).expect("JSON always serializes")
        );
    } else {
        stdoutln!("{}", reading.text);
    }
    Ok(())
}
