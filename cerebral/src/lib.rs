//! signbot's default cerebral stack (the paper's "cerebrum"): a sign lexicon with a synthesizer
//! (text → SMPL-X sign motion), a responder (conversation → reply text) and a translator (sign
//! motion → text). Each part implements one of the SDK's traits in `signbot::cerebral` and can be
//! replaced alone; `plugin/` ships the default set through the plugin ABI.

#![warn(missing_docs)]

pub mod error;
pub mod generate;
pub mod gloss;
pub mod lexicon;
pub mod responder;
pub mod stack;
pub mod synth;
pub mod translate;

pub use error::{Error, LexiconError};
