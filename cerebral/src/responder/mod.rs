//! Responders: conversation text → reply text (the [`signbot::cerebral::Responder`] trait).
//!
//! - [`ChatCompletionsResponder`]: a client of an OpenAI-compatible `/v1/chat/completions` API
//!   (the paper uses DeepSeek-Chat). Its system prompt sets the scene (by default a supermarket
//!   cashier, [`CASHIER_SCENARIO`]) and keeps replies to one short sentence inside the sign
//!   [`Vocabulary`]; a reply with unknown words is sent back once to be rephrased, and what is
//!   still unknown is reported by [`ChatCompletionsResponder::last_check`] (the generator
//!   fingerspells it). Configured from `SIGNBOT_LLM_*` environment variables
//!   ([`ChatConfig::from_env`]).
//! - [`ScriptedResponder`]: offline and deterministic keyword rules over the user's last turn,
//!   with a shopping basket; [`ScriptedResponder::cashier`] is the paper's supermarket-cashier
//!   scenario, and users write their own rules in TOML or JSON ([`CASHIER_RULES_TOML`] documents
//!   the format).
//!
//! Both return a typed [`ResponderError`] from their own methods and convert it to
//! [`CerebralError`] at the trait boundary. [`responder_from_env`] picks one by
//! `SIGNBOT_RESPONDER` ([`ENV_RESPONDER`]).

mod chat;
mod http;
mod scripted;
mod vocabulary;

use std::time::Duration;

use signbot::cerebral::{CerebralError, Responder};

pub use chat::{
    ChatCompletionsResponder, ChatConfig, ReplyCheck, CASHIER_SCENARIO, DEFAULT_BASE_URL,
    DEFAULT_MAX_HISTORY, DEFAULT_MAX_REPLY_WORDS, DEFAULT_MAX_TOKENS, DEFAULT_MODEL,
    DEFAULT_TEMPERATURE, DEFAULT_TIMEOUT, ENV_API_KEY, ENV_BASE_URL, ENV_MODEL, ENV_TEMPERATURE,
    ENV_TIMEOUT, MAX_SIGNED_REPLY_WORDS,
};
pub use scripted::{ScriptedResponder, CASHIER_RULES_TOML};
pub use vocabulary::{words, Vocabulary, WordPredicate, PREDICATE_MAX_PHRASE_WORDS};

/// A failure of a responder.
///
/// Converted to [`CerebralError`] at the [`signbot::cerebral::Responder`] boundary:
/// [`ResponderError::InvalidConversation`] becomes [`CerebralError::InvalidInput`], everything else
/// [`CerebralError::Failed`] with component `"responder"` and this error's message.
///
/// # Example
///
/// ```
/// use signbot::cerebral::{CerebralError, Responder};
/// use signbot_cerebral::responder::ResponderError;
///
/// let e = ResponderError::Status {
///     url: "https://api.deepseek.com/v1/chat/completions".into(),
///     status: 401,
///     message: "Authentication Fails".into(),
/// };
/// assert_eq!(
///     e.to_string(),
///     "https://api.deepseek.com/v1/chat/completions answered HTTP 401: Authentication Fails"
/// );
/// assert!(matches!(CerebralError::from(e), CerebralError::Failed { .. }));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ResponderError {
    /// The server could not be reached (connection refused, unknown host, TLS failure, the
    /// connection dropped, ...).
    #[error("cannot reach {url}: {detail}")]
    Network {
        /// The request's URL.
        url: String,
        /// What went wrong.
        detail: String,
    },
    /// The server did not answer in time.
    #[error("{url} did not answer within {} ms", timeout.as_millis())]
    Timeout {
        /// The request's URL.
        url: String,
        /// The configured timeout (for the whole request).
        timeout: Duration,
    },
    /// The server answered with an HTTP error status.
    #[error("{url} answered HTTP {status}: {message}")]
    Status {
        /// The request's URL.
        url: String,
        /// The HTTP status code.
        status: u16,
        /// The server's message (its JSON `error.message`, or the start of the body).
        message: String,
    },
    /// The server's answer is not a chat completion.
    #[error("malformed response from {url}: {detail}")]
    MalformedResponse {
        /// The request's URL.
        url: String,
        /// What is wrong with it.
        detail: String,
    },
    /// No API key is configured for a server that needs one.
    #[error(
        "no API key for {base_url}: set the environment variable {variable}{}",
        also_read_note(also_read)
    )]
    MissingApiKey {
        /// The server.
        base_url: String,
        /// The environment variable to set.
        variable: String,
        /// Fallback variables that are read for this server too (none found set).
        also_read: Vec<String>,
    },
    /// A configuration value is invalid.
    #[error("invalid responder configuration: {field}: {detail}")]
    InvalidConfig {
        /// The setting (a field name or an environment variable).
        field: String,
        /// What is wrong.
        detail: String,
    },
    /// A rule file of the [`ScriptedResponder`] cannot be read.
    #[error("cannot read rule file {path}: {detail}")]
    ReadRules {
        /// The file.
        path: String,
        /// The I/O error.
        detail: String,
    },
    /// A rule file of the [`ScriptedResponder`] is malformed.
    #[error("invalid rule file {source_name}{}{}{}: {detail}",
        line.map(|l| format!(", line {l}")).unwrap_or_default(),
        column.map(|c| format!(", column {c}")).unwrap_or_default(),
        field.as_ref().map(|f| format!(", {f}")).unwrap_or_default())]
    InvalidRules {
        /// The file (or `<toml>`/`<json>` for a string).
        source_name: String,
        /// The 1-based line of a syntax or type error, when known.
        line: Option<usize>,
        /// The 1-based column (in characters) of a syntax or type error, when known.
        column: Option<usize>,
        /// The field at fault (e.g. `rules[2].reply`), when known.
        field: Option<String>,
        /// What is wrong.
        detail: String,
    },
    /// This build left out what the responder needs (a cargo feature of `signbot-cerebral`).
    #[error("{component} is not in this build: rebuild with the cargo feature `{feature}` (e.g. `cargo build --release -p signbot-cli --features {feature}`)")]
    NotBuilt {
        /// What is missing.
        component: &'static str,
        /// The feature that brings it.
        feature: &'static str,
    },
    /// The conversation cannot be answered (empty, or its last turn is not the user's).
    #[error("cannot respond to this conversation: {detail}")]
    InvalidConversation {
        /// What is wrong.
        detail: String,
    },
}

/// Environment variable choosing the responder of [`responder_from_env`]: `chat`, `cashier`, or
/// the path of a rule file (`.toml` or `.json`) for a [`ScriptedResponder`].
pub const ENV_RESPONDER: &str = "SIGNBOT_RESPONDER";

/// The responder the environment asks for ([`ENV_RESPONDER`]).
///
/// `chat` is the [`ChatCompletionsResponder`] configured by [`ChatConfig::from_env`] (an error if
/// it has no API key for a remote server), `cashier` the built-in [`ScriptedResponder::cashier`],
/// a path a [`ScriptedResponder`] from that rule file. Unset (or empty): `chat` when it can run
/// (a key for its server, or a loopback server, in a build with the feature `http`), else
/// `cashier`, so the stack works offline.
///
/// # Example
///
/// ```
/// use signbot_cerebral::responder::{responder_from_lookup, Vocabulary, ENV_RESPONDER};
///
/// let vocabulary = Vocabulary::from_words(["hello", "milk"]);
/// // No key anywhere: the offline cashier.
/// let responder = responder_from_lookup(vocabulary.clone(), |_| None)?;
/// assert!(format!("{responder:?}").starts_with("ScriptedResponder"));
/// // Asked for the chat client explicitly, a missing key is an error.
/// let chat = responder_from_lookup(vocabulary, |name| {
///     (name == ENV_RESPONDER).then(|| "chat".to_string())
/// });
/// assert!(chat.unwrap_err().to_string().contains("SIGNBOT_LLM_API_KEY"));
/// # Ok::<(), signbot_cerebral::responder::ResponderError>(())
/// ```
pub fn responder_from_env(vocabulary: Vocabulary) -> Result<Box<dyn Responder>, ResponderError> {
    responder_from_lookup(vocabulary, |name| std::env::var(name).ok())
}

/// [`responder_from_env`] reading variables through `lookup`.
pub fn responder_from_lookup<F>(
    vocabulary: Vocabulary,
    lookup: F,
) -> Result<Box<dyn Responder>, ResponderError>
where
    F: Fn(&str) -> Option<String>,
{
    let choice = lookup(ENV_RESPONDER)
        .map(|v| v.trim().to_string())
        .unwrap_or_default();
    match choice.to_ascii_lowercase().as_str() {
        "" => {
            let config = ChatConfig::from_lookup(&lookup)?;
            match config.validate() {
                // "When it can run": not without a key, nor in a build without the HTTP stack.
                Err(ResponderError::MissingApiKey { .. }) => {
                    Ok(Box::new(ScriptedResponder::cashier()))
                }
                _ if !cfg!(feature = "http") => Ok(Box::new(ScriptedResponder::cashier())),
                _ => Ok(Box::new(ChatCompletionsResponder::new(config, vocabulary)?)),
            }
        }
        "chat" => Ok(Box::new(ChatCompletionsResponder::new(
            ChatConfig::from_lookup(&lookup)?,
            vocabulary,
        )?)),
        "cashier" => Ok(Box::new(ScriptedResponder::cashier())),
        lower if lower.ends_with(".toml") || lower.ends_with(".json") => {
            Ok(Box::new(ScriptedResponder::from_path(&choice)?))
        }
        _ => Err(ResponderError::InvalidConfig {
            field: ENV_RESPONDER.into(),
            detail: format!(
                "{choice:?}: use chat, cashier, or the path of a .toml or .json rule file"
            ),
        }),
    }
}

fn also_read_note(also_read: &[String]) -> String {
    if also_read.is_empty() {
        String::new()
    } else {
        format!(" (also read: {})", also_read.join(", "))
    }
}

impl From<ResponderError> for CerebralError {
    fn from(e: ResponderError) -> Self {
        match e {
            ResponderError::InvalidConversation { detail } => {
                CerebralError::InvalidInput { detail }
            }
            other => CerebralError::Failed {
                component: "responder".into(),
                message: other.to_string(),
            },
        }
    }
}

/// Checks that a conversation can be answered: not empty, its last turn the user's and not blank.
fn check_conversation(
    conversation: &[signbot::cerebral::Utterance],
) -> Result<&signbot::cerebral::Utterance, ResponderError> {
    let last = conversation
        .last()
        .ok_or_else(|| ResponderError::InvalidConversation {
            detail: "the conversation is empty".into(),
        })?;
    if last.speaker != signbot::cerebral::Speaker::User {
        return Err(ResponderError::InvalidConversation {
            detail: "its last turn is the robot's, not the user's".into(),
        });
    }
    if last.text.trim().is_empty() {
        return Err(ResponderError::InvalidConversation {
            detail: "the user's last turn is empty".into(),
        });
    }
    Ok(last)
}

#[cfg(test)]
mod tests {
    use super::*;
    use signbot::cerebral::{Speaker, Utterance};

    #[test]
    fn conversion_keeps_the_kind_and_message() {
        let e = ResponderError::MissingApiKey {
            base_url: "https://api.deepseek.com".into(),
            variable: ENV_API_KEY.into(),
            also_read: vec!["DEEPSEEK_API_KEY".into()],
        };
        assert_eq!(
            e.to_string(),
            "no API key for https://api.deepseek.com: set the environment variable \
             SIGNBOT_LLM_API_KEY (also read: DEEPSEEK_API_KEY)"
        );
        match CerebralError::from(e) {
            CerebralError::Failed { component, message } => {
                assert_eq!(component, "responder");
                assert!(message.contains("SIGNBOT_LLM_API_KEY"));
            }
            other => panic!("{other:?}"),
        }
        let e = check_conversation(&[]).unwrap_err();
        assert!(matches!(
            CerebralError::from(e),
            CerebralError::InvalidInput { .. }
        ));
    }

    #[test]
    fn responder_choice_from_the_environment() {
        let pick = |vars: &[(&str, &str)]| {
            let vars: Vec<(String, String)> = vars
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            responder_from_lookup(Vocabulary::unrestricted(), move |name| {
                vars.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone())
            })
            .map(|r| format!("{r:?}"))
        };
        let kind = |r: Result<String, ResponderError>| {
            r.unwrap().split([' ', '{']).next().unwrap().to_string()
        };
        assert_eq!(kind(pick(&[])), "ScriptedResponder");
        let can_chat = if cfg!(feature = "http") {
            "ChatCompletionsResponder"
        } else {
            "ScriptedResponder"
        };
        assert_eq!(kind(pick(&[("DEEPSEEK_API_KEY", "sk-x")])), can_chat);
        assert_eq!(
            kind(pick(&[(ENV_BASE_URL, "http://localhost:11434/v1")])),
            can_chat
        );
        assert_eq!(
            kind(pick(&[(ENV_RESPONDER, " Cashier "), (ENV_API_KEY, "sk-x")])),
            "ScriptedResponder"
        );
        assert!(matches!(
            pick(&[(ENV_RESPONDER, "chat")]),
            Err(ResponderError::MissingApiKey { .. })
        ));
        assert!(matches!(
            pick(&[(ENV_TIMEOUT, "-1")]),
            Err(ResponderError::InvalidConfig { .. })
        ));
        match pick(&[(ENV_RESPONDER, "chatt")]) {
            Err(ResponderError::InvalidConfig { field, detail }) => {
                assert_eq!(field, ENV_RESPONDER);
                assert!(detail.contains("\"chatt\""), "{detail}");
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            pick(&[(ENV_RESPONDER, "/nonexistent/shop.toml")]),
            Err(ResponderError::ReadRules { .. })
        ));
    }

    #[test]
    fn conversation_checks() {
        let robot = Utterance {
            speaker: Speaker::Robot,
            text: "Hello".into(),
        };
        let blank = Utterance {
            speaker: Speaker::User,
            text: " ".into(),
        };
        assert!(check_conversation(std::slice::from_ref(&robot)).is_err());
        assert!(check_conversation(&[robot, blank]).is_err());
        let e = ResponderError::InvalidRules {
            source_name: "shop.toml".into(),
            line: Some(3),
            column: None,
            field: Some("rules[0].reply".into()),
            detail: "empty".into(),
        };
        assert_eq!(
            e.to_string(),
            "invalid rule file shop.toml, line 3, rules[0].reply: empty"
        );
    }
}
