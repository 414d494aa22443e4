//! The default cerebral stack, built from a JSON configuration (what the plugin in `plugin/`
//! exports under the name `"signbot"`, and what `signbot chat` uses without a plugin): translator = [`LexiconTranslator`], generator = [`LexiconGenerator`] (or a
//! [`DictionaryGenerator`]), responder = the offline supermarket cashier
//! ([`ScriptedResponder::cashier`]) unless configured otherwise.
//!
//! # Configuration (JSON, every key optional)
//!
//! | key | values | default |
//! |---|---|---|
//! | `responder` | `"cashier"` (offline, scripted), `"chat"` (OpenAI-compatible chat completions configured by the `SIGNBOT_LLM_*` environment variables, replies kept inside the lexicon's vocabulary), `"env"` (chosen by `SIGNBOT_RESPONDER`, see `crate::responder::responder_from_env`), `"fixed"` (always `reply`) | `"cashier"` |
//! | `reply` | the fixed responder's reply | `"hello"` |
//! | `dominant` | `"right"` or `"left"`: the signing hand | `"right"` |
//! | `dictionary` | a folder with an `index.csv` of word clips: the generator stitches those instead of synthesizing the lexicon (unknown words are fingerspelled with the lexicon's alphabet) | none |
//!
//! Unknown keys and wrong types are errors, not silently ignored.
//!
//! [`LexiconTranslator`]: crate::translate::LexiconTranslator
//! [`LexiconGenerator`]: crate::generate::LexiconGenerator
//! [`DictionaryGenerator`]: crate::generate::DictionaryGenerator
//! [`ScriptedResponder::cashier`]: crate::responder::ScriptedResponder::cashier

use std::sync::Arc;

use crate::generate::{DictionaryGenerator, LexiconGenerator, SignBank};
use crate::lexicon::Lexicon;
use crate::responder::{
    responder_from_env, ChatCompletionsResponder, ChatConfig, ScriptedResponder, Vocabulary,
};
use crate::synth::{SynthOptions, Synthesizer};
use crate::translate::LexiconTranslator;
use signbot::cerebral::{Cerebral, CerebralError, FixedResponder, Generator, Responder};
use signbot::side::Side;

fn invalid(detail: impl Into<String>) -> CerebralError {
    CerebralError::InvalidInput {
        detail: detail.into(),
    }
}

fn string<'a>(config: &'a serde_json::Value, key: &str) -> Result<Option<&'a str>, CerebralError> {
    match config.get(key) {
        None | Some(serde_json::Value::Null) => Ok(None),
        Some(serde_json::Value::String(s)) => Ok(Some(s)),
        Some(other) => Err(invalid(format!(
            "config key {key:?} must be a string, got {other}"
        ))),
    }
}

/// Builds the default stack from `config` (see the table above; `null` = all defaults).
pub fn default_cerebral(config: &serde_json::Value) -> Result<Cerebral, CerebralError> {
    let empty = serde_json::Map::new();
    let map = match config {
        serde_json::Value::Null => &empty,
        serde_json::Value::Object(m) => m,
        other => {
            return Err(invalid(format!(
                "the config must be a JSON object, got {other}"
            )))
        }
    };
    const KEYS: [&str; 4] = ["responder", "reply", "dominant", "dictionary"];
    if let Some(k) = map.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(invalid(format!(
            "unknown config key {k:?} (known: {})",
            KEYS.join(", ")
        )));
    }
    let dominant = match string(config, "dominant")?.unwrap_or("right") {
        "right" => Side::Right,
        "left" => Side::Left,
        other => {
            return Err(invalid(format!(
                "dominant must be \"right\" or \"left\", got {other:?}"
            )))
        }
    };
    let lexicon = Lexicon::builtin();
    // The cheap choices first, so a bad configuration fails before the signs are synthesized.
    let vocabulary = || Vocabulary::from_words(lexicon.vocabulary());
    let responder: Box<dyn Responder> = match string(config, "responder")?.unwrap_or("cashier") {
        "cashier" => Box::new(ScriptedResponder::cashier()),
        "fixed" => Box::new(FixedResponder(
            string(config, "reply")?.unwrap_or("hello").to_owned(),
        )),
        "chat" => Box::new(ChatCompletionsResponder::new(
            ChatConfig::from_env()?,
            vocabulary(),
        )?),
        "env" => responder_from_env(vocabulary())?,
        other => {
            return Err(invalid(format!(
                "responder must be \"cashier\", \"chat\", \"env\" or \"fixed\", got {other:?}"
            )))
        }
    };
    let dictionary = string(config, "dictionary")?
        .map(DictionaryGenerator::open)
        .transpose()?;
    let synth = Synthesizer::new(
        lexicon.clone(),
        Default::default(),
        SynthOptions {
            dominant,
            ..SynthOptions::default()
        },
    )?;
    let bank = Arc::new(SignBank::new(synth));
    let translator = LexiconTranslator::new(bank.clone())?;
    let generator: Box<dyn Generator> = match dictionary {
        Some(d) => Box::new(d.with_fingerspelling(Some(bank.clone()))),
        None => Box::new(LexiconGenerator::new(bank.clone())),
    };
    Ok(Cerebral {
        translator: Box::new(translator),
        responder,
        generator,
    })
}
