//! The cerebral stack: understanding signs, answering, and signing back.
//!
//! Three parts, each replaceable on its own ([`Translator`] signs → text, [`Responder`] text →
//! text, [`Generator`] text → signs). The default set ships as the cerebral plugin; the trivial
//! implementations here ([`FixedResponder`], [`EchoTranslator`]) are for tests and as models.

use std::fmt;

use crate::motion::{HumanMotion, KeypointClip, SmplxClip};

/// A failure in a cerebral component.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CerebralError {
    /// The input cannot be handled (empty text, an invalid clip, ...).
    #[error("invalid input: {detail}")]
    InvalidInput {
        /// What is wrong.
        detail: String,
    },
    /// The component cannot do this (e.g. a word it has no sign for and cannot spell).
    #[error("unsupported: {detail}")]
    Unsupported {
        /// What was asked.
        detail: String,
    },
    /// Any other failure (a service that did not answer, a plugin that panicked, ...).
    #[error("{component}: {message}")]
    Failed {
        /// The component.
        component: String,
        /// Its message.
        message: String,
    },
}

/// Who said something in a conversation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Speaker {
    /// The deaf or hard-of-hearing person (their signs, translated).
    User,
    /// The robot.
    Robot,
}

/// One turn of a conversation.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Utterance {
    /// Who.
    pub speaker: Speaker,
    /// What, as text.
    pub text: String,
}

/// Text → SMPL-X sign motion.
pub trait Generator: Send + fmt::Debug {
    /// Signs `text`.
    fn generate(&mut self, text: &str) -> Result<SmplxClip, CerebralError>;
}

/// Conversation → the robot's reply (text).
pub trait Responder: Send + fmt::Debug {
    /// The reply to the conversation so far (its last turn is the user's).
    fn respond(&mut self, conversation: &[Utterance]) -> Result<String, CerebralError>;

    /// What a person should know about the last reply that its text does not say (e.g. that it
    /// was cut to the length a robot signs), or `None`. The default has nothing to say.
    fn last_reply_notice(&self) -> Option<String> {
        None
    }
}

/// Sign motion → text.
pub trait Translator: Send + fmt::Debug {
    /// What an SMPL-X clip signs.
    fn translate(&mut self, clip: &SmplxClip) -> Result<String, CerebralError>;

    /// What a keypoint clip (a real signer seen by a pose estimator) signs. The default refuses:
    /// a translator that reads only SMPL-X says so instead of guessing.
    fn translate_keypoints(&mut self, clip: &KeypointClip) -> Result<String, CerebralError> {
        let _ = clip;
        Err(CerebralError::Unsupported {
            detail: "this translator reads SMPL-X clips only, not keypoint clips".into(),
        })
    }

    /// What either kind of motion signs ([`Self::translate`] or [`Self::translate_keypoints`]).
    fn translate_motion(&mut self, motion: &HumanMotion) -> Result<String, CerebralError> {
        match motion {
            HumanMotion::Smplx(clip) => self.translate(clip),
            HumanMotion::Keypoints(clip) => self.translate_keypoints(clip),
        }
    }
}

/// A complete cerebral stack: the three parts together, as a plugin provides them.
#[derive(Debug)]
pub struct Cerebral {
    /// Signs → text.
    pub translator: Box<dyn Translator>,
    /// Text → text.
    pub responder: Box<dyn Responder>,
    /// Text → signs.
    pub generator: Box<dyn Generator>,
}

/// A responder that always says the same thing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FixedResponder(pub String);

impl Responder for FixedResponder {
    fn respond(&mut self, _conversation: &[Utterance]) -> Result<String, CerebralError> {
        Ok(self.0.clone())
    }
}

/// A translator that reads the clip's own text label (for clips that carry one).
#[derive(Debug, Clone, Copy, Default)]
pub struct EchoTranslator;

impl Translator for EchoTranslator {
    fn translate(&mut self, clip: &SmplxClip) -> Result<String, CerebralError> {
        clip.text.clone().ok_or_else(|| CerebralError::Unsupported {
            detail: "the clip has no text label and EchoTranslator cannot read signs".into(),
        })
    }

    fn translate_keypoints(&mut self, clip: &KeypointClip) -> Result<String, CerebralError> {
        clip.text.clone().ok_or_else(|| CerebralError::Unsupported {
            detail: "the clip has no text label and EchoTranslator cannot read signs".into(),
        })
    }
}
