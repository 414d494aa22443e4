//! signbot's default cerebral stack behind the plugin ABI (`signbot::export_cerebral!`, name
//! `"signbot"`): translator = [`LexiconTranslator`], generator = [`LexiconGenerator`] (or a
//! [`DictionaryGenerator`]), responder = the offline supermarket cashier
//! ([`ScriptedResponder::cashier`]) unless configured otherwise.
//!
//! # Configuration (JSON, every key optional)
//!
//! | key | values | default |
//! |---|---|---|
//! | `responder` | `"cashier"` (offline, scripted), `"chat"` (OpenAI-compatible chat completions configured by the `SIGNBOT_LLM_*` environment variables, replies kept inside the lexicon's vocabulary), `"env"` (chosen by `SIGNBOT_RESPONDER`, see `signbot_cerebral::responder::responder_from_env`), `"fixed"` (always `reply`) | `"cashier"` |
//! | `reply` | the fixed responder's reply | `"hello"` |
//! | `dominant` | `"right"` or `"left"`: the signing hand | `"right"` |
//! | `dictionary` | a folder with an `index.csv` of word clips: the generator stitches those instead of synthesizing the lexicon (unknown words are fingerspelled with the lexicon's alphabet) | none |
//!
//! Unknown keys and wrong types are errors, not silently ignored.
//!
//! [`LexiconTranslator`]: signbot_cerebral::translate::LexiconTranslator
//! [`LexiconGenerator`]: signbot_cerebral::generate::LexiconGenerator
//! [`DictionaryGenerator`]: signbot_cerebral::generate::DictionaryGenerator
//! [`ScriptedResponder::cashier`]: signbot_cerebral::responder::ScriptedResponder::cashier

#![warn(missing_docs)]

use signbot_cerebral::stack::default_cerebral;

signbot::export_cerebral!("signbot", env!("CARGO_PKG_VERSION"), default_cerebral);
