//! A cerebral plugin for `sdk/plugin/tests/plugin_cerebral.rs`: the SDK's trivial components behind the
//! cerebral ABI. The translator reads a clip's text label, the responder always answers the
//! configured `reply`, and the generator returns a still clip of `frames` frames labelled with the
//! text (or fails on empty text).

#![warn(missing_docs)]

use signbot_core::cerebral::{Cerebral, CerebralError, EchoTranslator, FixedResponder, Generator};
use signbot_core::motion::{SmplxClip, POSE_VALUES};

/// Generates a still clip labelled with the text.
#[derive(Debug)]
struct StillGenerator {
    frames: usize,
}

impl Generator for StillGenerator {
    fn generate(&mut self, text: &str) -> Result<SmplxClip, CerebralError> {
        if text.trim().is_empty() {
            return Err(CerebralError::InvalidInput {
                detail: "nothing to sign".into(),
            });
        }
        Ok(SmplxClip {
            fps: 30.0,
            poses: (0..self.frames * POSE_VALUES)
                .map(|i| i as f64 * 1e-3)
                .collect(),
            trans: vec![0.0; self.frames * 3],
            betas: vec![0.5; 10],
            flat_hand_mean: true,
            text: Some(text.to_owned()),
        })
    }
}

fn create(config: &serde_json::Value) -> Result<Cerebral, CerebralError> {
    let reply = config["reply"].as_str().unwrap_or("hello").to_owned();
    let frames = config["frames"].as_u64().unwrap_or(3) as usize;
    Ok(Cerebral {
        translator: Box::new(EchoTranslator),
        responder: Box::new(FixedResponder(reply)),
        generator: Box::new(StillGenerator { frames }),
    })
}

signbot_plugin::export_cerebral!("echo", env!("CARGO_PKG_VERSION"), create);
