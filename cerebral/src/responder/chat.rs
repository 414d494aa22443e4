//! An OpenAI-compatible chat-completions client as a [`Responder`].

use std::fmt;
use std::net::{Ipv4Addr, Ipv6Addr};
use std::time::Duration;

use serde::Deserialize;
use serde_json::json;
use signbot::cerebral::{CerebralError, Responder, Speaker, Utterance};

use super::http::HttpClient;
use super::{check_conversation, words, ResponderError, Vocabulary};

/// Environment variable of the API's base URL ([`DEFAULT_BASE_URL`] when unset).
pub const ENV_BASE_URL: &str = "SIGNBOT_LLM_BASE_URL";
/// Environment variable of the model name ([`DEFAULT_MODEL`] when unset).
pub const ENV_MODEL: &str = "SIGNBOT_LLM_MODEL";
/// Environment variable of the API key. For `api.deepseek.com` `DEEPSEEK_API_KEY` is read when it
/// is unset, for `api.openai.com` `OPENAI_API_KEY` (never a provider's key for another host).
pub const ENV_API_KEY: &str = "SIGNBOT_LLM_API_KEY";
/// Environment variable of the request timeout in seconds, e.g. `20` or `2.5`
/// ([`DEFAULT_TIMEOUT`] when unset).
pub const ENV_TIMEOUT: &str = "SIGNBOT_LLM_TIMEOUT";
/// Environment variable of the sampling temperature, 0 to 2 ([`DEFAULT_TEMPERATURE`] when unset).
pub const ENV_TEMPERATURE: &str = "SIGNBOT_LLM_TEMPERATURE";

/// The default API: DeepSeek, whose chat model the paper uses.
pub const DEFAULT_BASE_URL: &str = "https://api.deepseek.com";
/// The default model (DeepSeek-Chat, as in the paper).
pub const DEFAULT_MODEL: &str = "deepseek-chat";
/// The default timeout of one request (connect, send, wait and read together).
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(20);
/// The default sampling temperature (low: a cashier should be predictable).
pub const DEFAULT_TEMPERATURE: f32 = 0.3;
/// The default limit of a reply's length in words, asked of the model in the system prompt.
pub const DEFAULT_MAX_REPLY_WORDS: usize = 12;
/// The default `max_tokens` of a completion (a short sentence needs far fewer).
pub const DEFAULT_MAX_TOKENS: u32 = 64;
/// The default number of most recent turns of the conversation sent to the model.
pub const DEFAULT_MAX_HISTORY: usize = 20;

/// The paper's scenario: the robot as a supermarket cashier.
pub const CASHIER_SCENARIO: &str = "You are a friendly cashier at the checkout of a supermarket. \
A deaf customer talks with you in sign language: a robot translates their signs into text for you \
and signs your replies back to them. Greet the customer, ask what they want to buy, answer \
questions about items, prices and bags, take payment by card or cash, thank them and say goodbye.";

/// The most words of a reply passed on to be signed: 48 (four times the default
/// [`DEFAULT_MAX_REPLY_WORDS`]). A model that ignores the limit it is asked for would otherwise
/// have the robot sign for minutes (each sign is about a second of motion, simulated and
/// stitched); a longer reply is cut after its 48th word and [`ReplyCheck::truncated_from`] says so.
pub const MAX_SIGNED_REPLY_WORDS: usize = 48;
/// The longest server message kept in an error.
const MAX_MESSAGE_CHARS: usize = 500;

/// How a [`ChatCompletionsResponder`] reaches its model and what it asks of it.
///
/// Requests to a remote server go through the proxy named by `ALL_PROXY`, `HTTPS_PROXY` or
/// `HTTP_PROXY` when one is set (`NO_PROXY` honoured); a loopback server is always reached
/// directly.
///
/// # Example
///
/// ```
/// use std::time::Duration;
/// use signbot_cerebral::responder::{ChatConfig, ENV_API_KEY};
///
/// // From the environment (here a stand-in for it):
/// let config = ChatConfig::from_lookup(|name| {
///     (name == ENV_API_KEY).then(|| "sk-test".to_string())
/// })?;
/// assert_eq!(config.base_url, "https://api.deepseek.com");
/// assert_eq!(config.model, "deepseek-chat");
/// assert_eq!(config.endpoint()?, "https://api.deepseek.com/v1/chat/completions");
///
/// // Or in code, e.g. a local llama.cpp or Ollama server (no key needed on loopback):
/// let mut local = ChatConfig::new("http://127.0.0.1:11434/v1", "llama3.2");
/// local.timeout = Duration::from_secs(60);
/// assert_eq!(local.endpoint()?, "http://127.0.0.1:11434/v1/chat/completions");
/// # Ok::<(), signbot_cerebral::responder::ResponderError>(())
/// ```
#[derive(Clone, PartialEq)]
#[non_exhaustive]
pub struct ChatConfig {
    /// The API's base URL. A bare host (`https://api.deepseek.com`) gets `/v1/chat/completions`
    /// appended, a URL with a path (`https://api.openai.com/v1`, as the OpenAI clients take it)
    /// `/chat/completions`; a URL ending in `/chat/completions` is used as it is.
    pub base_url: String,
    /// The model name.
    pub model: String,
    /// The API key, sent as `Authorization: Bearer <key>`. Required unless the server is on a
    /// loopback address (local servers usually need none). Never printed by `Debug` or errors.
    pub api_key: Option<String>,
    /// The timeout of one request, as a whole.
    pub timeout: Duration,
    /// The sampling temperature, 0 to 2.
    pub temperature: f32,
    /// `max_tokens` of each completion.
    pub max_tokens: u32,
    /// The longest reply asked for, in words (the prompt asks for one sentence of at most this).
    pub max_reply_words: usize,
    /// The scene and the robot's role, the start of the system prompt.
    pub scenario: String,
    /// How many of the most recent turns are sent.
    pub max_history: usize,
    /// Whether a reply with unknown words (or too long) is sent back once to be rephrased.
    pub rephrase: bool,
}

impl ChatConfig {
    /// A configuration for `model` at `base_url`, without an API key, with the defaults for the
    /// rest (the cashier scenario, [`DEFAULT_TIMEOUT`], [`DEFAULT_TEMPERATURE`], ...).
    pub fn new(base_url: impl Into<String>, model: impl Into<String>) -> Self {
        Self {
            base_url: base_url.into(),
            model: model.into(),
            api_key: None,
            timeout: DEFAULT_TIMEOUT,
            temperature: DEFAULT_TEMPERATURE,
            max_tokens: DEFAULT_MAX_TOKENS,
            max_reply_words: DEFAULT_MAX_REPLY_WORDS,
            scenario: CASHIER_SCENARIO.to_string(),
            max_history: DEFAULT_MAX_HISTORY,
            rephrase: true,
        }
    }

    /// The configuration from the process environment: [`ENV_BASE_URL`], [`ENV_MODEL`],
    /// [`ENV_API_KEY`] (with its provider fallbacks), [`ENV_TIMEOUT`], [`ENV_TEMPERATURE`].
    ///
    /// A missing key is reported by [`ChatCompletionsResponder::new`], which needs it.
    pub fn from_env() -> Result<Self, ResponderError> {
        Self::from_lookup(|name| std::env::var(name).ok())
    }

    /// [`ChatConfig::from_env`] reading variables through `lookup` (for tests and for settings
    /// kept elsewhere). Unset, empty and all-blank values count as unset.
    pub fn from_lookup<F>(lookup: F) -> Result<Self, ResponderError>
    where
        F: Fn(&str) -> Option<String>,
    {
        let get = |name: &str| {
            lookup(name)
                .map(|v| v.trim().to_string())
                .filter(|v| !v.is_empty())
        };
        let mut config = Self::new(
            get(ENV_BASE_URL).unwrap_or_else(|| DEFAULT_BASE_URL.to_string()),
            get(ENV_MODEL).unwrap_or_else(|| DEFAULT_MODEL.to_string()),
        );
        config.api_key = get(ENV_API_KEY).or_else(|| {
            fallback_key_variables(&config.base_url)
                .iter()
                .find_map(|name| get(name))
        });
        if let Some(text) = get(ENV_TIMEOUT) {
            let seconds = text
                .parse::<f64>()
                .ok()
                .filter(|s| s.is_finite() && *s > 0.0 && *s < 1e9)
                .ok_or_else(|| ResponderError::InvalidConfig {
                    field: ENV_TIMEOUT.into(),
                    detail: format!("{text:?} is not a positive number of seconds"),
                })?;
            config.timeout = Duration::from_secs_f64(seconds);
        }
        if let Some(text) = get(ENV_TEMPERATURE) {
            config.temperature = text
                .parse::<f32>()
                .ok()
                .filter(|t| (0.0..=2.0).contains(t))
                .ok_or_else(|| ResponderError::InvalidConfig {
                    field: ENV_TEMPERATURE.into(),
                    detail: format!("{text:?} is not a number from 0 to 2"),
                })?;
        }
        Ok(config)
    }

    /// The URL requests go to (see [`ChatConfig::base_url`]).
    pub fn endpoint(&self) -> Result<String, ResponderError> {
        let invalid = |detail: &str| ResponderError::InvalidConfig {
            field: "base_url".into(),
            detail: format!("{:?}: {detail}", self.base_url),
        };
        let url = self.base_url.trim().trim_end_matches('/');
        let rest = url
            .strip_prefix("https://")
            .or_else(|| url.strip_prefix("http://"))
            .ok_or_else(|| invalid("must start with http:// or https://"))?;
        let path_start = rest.find(['/', '?', '#']).unwrap_or(rest.len());
        if rest[..path_start].is_empty() {
            return Err(invalid("has no host"));
        }
        let path = &rest[path_start..];
        if path.contains(['?', '#']) {
            return Err(invalid("must not have a query or fragment"));
        }
        Ok(if path.ends_with("/chat/completions") {
            url.to_string()
        } else if path.is_empty() {
            format!("{url}/v1/chat/completions")
        } else {
            format!("{url}/chat/completions")
        })
    }

    /// Checks every setting (also what [`ChatCompletionsResponder::new`] does).
    pub fn validate(&self) -> Result<(), ResponderError> {
        let invalid = |field: &str, detail: String| {
            Err(ResponderError::InvalidConfig {
                field: field.into(),
                detail,
            })
        };
        self.endpoint()?;
        if self.model.trim().is_empty() {
            return invalid("model", "is empty".into());
        }
        if self.timeout.is_zero() {
            return invalid("timeout", "is zero".into());
        }
        if !(0.0..=2.0).contains(&self.temperature) {
            return invalid(
                "temperature",
                format!("{} is not from 0 to 2", self.temperature),
            );
        }
        if self.max_tokens == 0 {
            return invalid("max_tokens", "is zero".into());
        }
        if self.max_reply_words == 0 {
            return invalid("max_reply_words", "is zero".into());
        }
        if self.max_history == 0 {
            return invalid("max_history", "is zero".into());
        }
        match &self.api_key {
            Some(key) if key.is_empty() || !key.chars().all(|c| c.is_ascii_graphic()) => invalid(
                "api_key",
                "must be printable ASCII without spaces (value not shown)".into(),
            ),
            Some(_) => Ok(()),
            None if is_loopback(&self.base_url) => Ok(()),
            None => Err(ResponderError::MissingApiKey {
                base_url: self.base_url.clone(),
                variable: ENV_API_KEY.into(),
                also_read: fallback_key_variables(&self.base_url)
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
            }),
        }
    }
}

impl fmt::Debug for ChatConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ChatConfig")
            .field("base_url", &self.base_url)
            .field("model", &self.model)
            .field("api_key", &self.api_key.as_ref().map(|_| "<redacted>"))
            .field("timeout", &self.timeout)
            .field("temperature", &self.temperature)
            .field("max_tokens", &self.max_tokens)
            .field("max_reply_words", &self.max_reply_words)
            .field("scenario", &self.scenario)
            .field("max_history", &self.max_history)
            .field("rephrase", &self.rephrase)
            .finish()
    }
}

/// The host of an `http(s)://` URL, lower case, without user info, port or IPv6 brackets.
fn host_of(url: &str) -> String {
    let url = url.trim();
    let rest = url.split_once("://").map_or(url, |(_, rest)| rest);
    let authority = rest.split(['/', '?', '#']).next().unwrap_or("");
    let host_port = authority.rsplit_once('@').map_or(authority, |(_, h)| h);
    let host = if let Some(bracketed) = host_port.strip_prefix('[') {
        bracketed.split(']').next().unwrap_or("")
    } else {
        host_port.split(':').next().unwrap_or("")
    };
    host.to_ascii_lowercase()
}

pub(super) fn is_loopback(url: &str) -> bool {
    let host = host_of(url);
    host == "localhost"
        || host.ends_with(".localhost")
        || host.parse::<Ipv4Addr>().is_ok_and(|ip| ip.is_loopback())
        || host.parse::<Ipv6Addr>().is_ok_and(|ip| ip.is_loopback())
}

/// Provider variables read when [`ENV_API_KEY`] is unset: only the provider's own, for its host.
fn fallback_key_variables(base_url: &str) -> &'static [&'static str] {
    match host_of(base_url).as_str() {
        "api.deepseek.com" => &["DEEPSEEK_API_KEY"],
        "api.openai.com" => &["OPENAI_API_KEY"],
        _ => &[],
    }
}

/// How the last reply fared against the vocabulary (see [`ChatCompletionsResponder::last_check`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ReplyCheck {
    /// The reply returned.
    pub reply: String,
    /// Its words not in the vocabulary, each once: the generator fingerspells them.
    pub unknown_words: Vec<String>,
    /// Its length in words.
    pub words: usize,
    /// The model's first reply, when it was sent back to be rephrased.
    pub first_reply: Option<String>,
    /// The first reply's unknown words, when it was sent back.
    pub first_unknown_words: Vec<String>,
    /// Why the rephrasing request failed, if it did (the first reply was kept).
    pub rephrase_error: Option<ResponderError>,
    /// How many requests the reply took (1, or 2 with a rephrasing).
    pub requests: usize,
    /// The reply's length in words when it was longer than [`MAX_SIGNED_REPLY_WORDS`] and was
    /// cut to that many (`reply`, `words` and `unknown_words` are of the cut reply).
    pub truncated_from: Option<usize>,
}

impl ReplyCheck {
    /// Cuts the reply after [`MAX_SIGNED_REPLY_WORDS`] words (see [`ReplyCheck::truncated_from`]).
    fn cap_length(&mut self, vocabulary: &Vocabulary) {
        if self.words <= MAX_SIGNED_REPLY_WORDS {
            return;
        }
        // The reply is cleaned (single spaces): keep whole tokens up to the word limit.
        let mut kept = 0;
        let mut end = 0;
        for token in self.reply.split(' ') {
            let n = words(token).len();
            if kept + n > MAX_SIGNED_REPLY_WORDS {
                break;
            }
            kept += n;
            end += token.len() + 1;
        }
        let mut cut = self.reply[..end.min(self.reply.len())]
            .trim_end()
            .to_string();
        if kept == 0 {
            // One token of more words than the limit (`a-b-c-…`): keep its first words.
            cut = words(&self.reply)[..MAX_SIGNED_REPLY_WORDS].join(" ");
        }
        self.truncated_from = Some(self.words);
        self.unknown_words = vocabulary.unknown_words(&cut);
        self.words = words(&cut).len();
        self.reply = cut;
    }
}

/// A [`Responder`] backed by an OpenAI-compatible `/v1/chat/completions` API (DeepSeek, OpenAI,
/// vLLM, llama.cpp, Ollama, ...), blocking, one request per reply (two when it rephrases).
///
/// The system prompt ([`ChatCompletionsResponder::system_prompt`]) describes the scenario and asks
/// for one plain sentence of at most [`ChatConfig::max_reply_words`] words, using only the
/// vocabulary's words when the vocabulary is a list. User turns are sent as `user` messages, the
/// robot's as `assistant` messages, the most recent [`ChatConfig::max_history`] of them (turns in
/// a row of one speaker joined into one message, a line each).
///
/// When a reply has words outside the vocabulary (or is too long), the model is asked once to
/// say it again, naming those words; the better of the two replies is kept (fewer unknown words,
/// ties to the rephrased one) and its unknown words are in
/// [`ChatCompletionsResponder::last_check`]: the generator fingerspells them. A failed second
/// request keeps the first reply (the error is in [`ReplyCheck::rephrase_error`]), so a reply can
/// take up to twice [`ChatConfig::timeout`].
///
/// # Example
///
/// ```
/// use signbot_cerebral::responder::{ChatCompletionsResponder, ChatConfig, Vocabulary};
///
/// let mut config = ChatConfig::new("https://api.deepseek.com", "deepseek-chat");
/// config.api_key = Some("sk-...".into());
/// let vocabulary = Vocabulary::from_words(["hello", "what", "want", "buy", "milk", "bread"]);
/// # #[cfg(feature = "http")] {
/// let responder = ChatCompletionsResponder::new(config, vocabulary)?;
/// assert!(responder.system_prompt().contains("at most 12 words"));
/// assert!(responder.system_prompt().contains("bread, buy, hello, milk, want, what"));
/// # }
/// # Ok::<(), signbot_cerebral::responder::ResponderError>(())
/// ```
///
/// Talking to the model (needs the network and a key in `SIGNBOT_LLM_API_KEY`):
///
/// ```no_run
/// use signbot::cerebral::{Responder, Speaker, Utterance};
/// use signbot_cerebral::responder::{ChatCompletionsResponder, Vocabulary};
///
/// let vocabulary = Vocabulary::from_words(["hello", "what", "want", "buy", "milk"]);
/// let mut responder = ChatCompletionsResponder::from_env(vocabulary)?;
/// let conversation = [Utterance { speaker: Speaker::User, text: "hello".into() }];
/// let reply = responder.respond(&conversation)?;
/// let check = responder.last_check().expect("a reply was checked");
/// println!("{reply} (fingerspelled: {:?})", check.unknown_words);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct ChatCompletionsResponder {
    config: ChatConfig,
    vocabulary: Vocabulary,
    endpoint: String,
    system_prompt: String,
    client: HttpClient,
    last_check: Option<ReplyCheck>,
}

impl fmt::Debug for ChatCompletionsResponder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ChatCompletionsResponder")
            .field("config", &self.config)
            .field("vocabulary", &self.vocabulary)
            .field("endpoint", &self.endpoint)
            .field("last_check", &self.last_check)
            .finish_non_exhaustive()
    }
}

/// One message of the chat API.
#[derive(Debug, Clone)]
struct Message {
    role: &'static str,
    content: String,
}

#[derive(Deserialize)]
struct CompletionResponse {
    choices: Vec<CompletionChoice>,
}

#[derive(Deserialize)]
struct CompletionChoice {
    message: CompletionMessage,
    #[serde(default)]
    finish_reason: Option<String>,
}

#[derive(Deserialize)]
struct CompletionMessage {
    #[serde(default)]
    content: Option<String>,
}

impl ChatCompletionsResponder {
    /// A responder with this configuration (checked by [`ChatConfig::validate`]: a missing API
    /// key for a remote server is [`ResponderError::MissingApiKey`]) and vocabulary.
    pub fn new(config: ChatConfig, vocabulary: Vocabulary) -> Result<Self, ResponderError> {
        config.validate()?;
        let endpoint = config.endpoint()?;
        let client = HttpClient::new(&endpoint, config.timeout)?;
        let system_prompt = system_prompt(&config, &vocabulary);
        Ok(Self {
            client,
            config,
            vocabulary,
            endpoint,
            system_prompt,
            last_check: None,
        })
    }

    /// [`ChatCompletionsResponder::new`] with [`ChatConfig::from_env`].
    pub fn from_env(vocabulary: Vocabulary) -> Result<Self, ResponderError> {
        Self::new(ChatConfig::from_env()?, vocabulary)
    }

    /// The configuration.
    pub fn config(&self) -> &ChatConfig {
        &self.config
    }

    /// The vocabulary replies are checked against.
    pub fn vocabulary(&self) -> &Vocabulary {
        &self.vocabulary
    }

    /// The URL requests go to.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// The system message sent first in every request.
    pub fn system_prompt(&self) -> &str {
        &self.system_prompt
    }

    /// The vocabulary check of the last successful reply (`None` before the first): the words
    /// the generator will fingerspell, and whether the reply was rephrased.
    pub fn last_check(&self) -> Option<&ReplyCheck> {
        self.last_check.as_ref()
    }

    /// The reply to `conversation` (its last turn the user's), with the typed error.
    pub fn reply(&mut self, conversation: &[Utterance]) -> Result<String, ResponderError> {
        check_conversation(conversation)?;
        self.last_check = None;
        let mut messages = self.messages(conversation);
        let first = self.complete(&messages)?;
        let first_unknown = self.vocabulary.unknown_words(&first);
        let first_words = words(&first).len();
        let too_long = first_words > self.config.max_reply_words;
        if !self.config.rephrase || (first_unknown.is_empty() && !too_long) {
            let mut check = ReplyCheck {
                reply: first,
                unknown_words: first_unknown,
                words: first_words,
                first_reply: None,
                first_unknown_words: Vec::new(),
                rephrase_error: None,
                requests: 1,
                truncated_from: None,
            };
            check.cap_length(&self.vocabulary);
            let reply = check.reply.clone();
            self.last_check = Some(check);
            return Ok(reply);
        }

        messages.push(Message {
            role: "assistant",
            content: first.clone(),
        });
        messages.push(Message {
            role: "user",
            content: self.rephrase_request(&first_unknown, too_long),
        });
        let mut check = ReplyCheck {
            reply: first.clone(),
            unknown_words: first_unknown.clone(),
            words: first_words,
            first_reply: Some(first),
            first_unknown_words: first_unknown,
            rephrase_error: None,
            requests: 2,
            truncated_from: None,
        };
        match self.complete(&messages) {
            Ok(second) => {
                let second_unknown = self.vocabulary.unknown_words(&second);
                let second_words = words(&second).len();
                let over = |n: usize| n.saturating_sub(self.config.max_reply_words);
                if (second_unknown.len(), over(second_words))
                    <= (check.unknown_words.len(), over(check.words))
                {
                    check.reply = second;
                    check.unknown_words = second_unknown;
                    check.words = second_words;
                }
            }
            Err(e) => check.rephrase_error = Some(e),
        }
        check.cap_length(&self.vocabulary);
        let reply = check.reply.clone();
        self.last_check = Some(check);
        Ok(reply)
    }

    /// The request's messages: the system prompt, then the recent turns, consecutive turns of
    /// one speaker joined into one message (chat templates that insist on alternating roles
    /// accept that).
    fn messages(&self, conversation: &[Utterance]) -> Vec<Message> {
        let start = conversation.len().saturating_sub(self.config.max_history);
        let mut messages = vec![Message {
            role: "system",
            content: self.system_prompt.clone(),
        }];
        for utterance in &conversation[start..] {
            let text = utterance.text.trim();
            if text.is_empty() {
                continue;
            }
            let role = match utterance.speaker {
                Speaker::User => "user",
                Speaker::Robot => "assistant",
            };
            match messages.last_mut() {
                Some(last) if last.role == role => {
                    last.content.push('\n');
                    last.content.push_str(text);
                }
                _ => messages.push(Message {
                    role,
                    content: text.to_string(),
                }),
            }
        }
        messages
    }

    /// The instruction to say the reply again.
    fn rephrase_request(&self, unknown: &[String], too_long: bool) -> String {
        let n = self.config.max_reply_words;
        let mut request = format!(
            "(Note from the signing robot, not from the person you talk with.) Please say that again as one \
             sentence of at most {n} words"
        );
        if !unknown.is_empty() {
            let listed = unknown.join(", ");
            if self.vocabulary.entries().is_some() {
                request.push_str(&format!(
                    ", using only words from the word list. These words are not in it: {listed}."
                ));
            } else {
                request.push_str(&format!(
                    ", using simpler, more common words. These words cannot be signed: {listed}."
                ));
            }
        } else if too_long {
            request.push_str(". It was too long.");
        }
        request.push_str(" Answer with the new sentence only.");
        request
    }

    /// One chat completion: the reply text, cleaned.
    fn complete(&self, messages: &[Message]) -> Result<String, ResponderError> {
        let body = json!({
            "model": self.config.model,
            "messages": messages
                .iter()
                .map(|m| json!({ "role": m.role, "content": m.content }))
                .collect::<Vec<_>>(),
            "temperature": self.config.temperature,
            "max_tokens": self.config.max_tokens,
            "stream": false,
        })
        .to_string();
        let answer = self
            .client
            .post_json(&body, self.config.api_key.as_deref())?;
        if !answer.is_success() {
            return Err(ResponderError::Status {
                url: self.endpoint.clone(),
                status: answer.status,
                message: server_message(&answer.body)
                    .or_else(|| answer.reason.map(str::to_string))
                    .unwrap_or_else(|| "(no message)".into()),
            });
        }
        self.parse_completion(&answer.body)
    }

    fn parse_completion(&self, text: &str) -> Result<String, ResponderError> {
        let malformed = |detail: String| ResponderError::MalformedResponse {
            url: self.endpoint.clone(),
            detail,
        };
        let response: CompletionResponse = serde_json::from_str(text).map_err(|e| {
            malformed(format!(
                "not a chat completion ({e}); the body starts {:?}",
                truncate(text.trim(), 120)
            ))
        })?;
        let choice = response
            .choices
            .into_iter()
            .next()
            .ok_or_else(|| malformed("`choices` is empty".into()))?;
        let content = choice.message.content.unwrap_or_default();
        let reply = clean_reply(&content);
        if reply.is_empty() {
            return Err(malformed(format!(
                "the reply is empty (finish_reason {})",
                choice.finish_reason.as_deref().unwrap_or("not given")
            )));
        }
        Ok(reply)
    }
}

impl Responder for ChatCompletionsResponder {
    fn respond(&mut self, conversation: &[Utterance]) -> Result<String, CerebralError> {
        Ok(self.reply(conversation)?)
    }

    fn last_reply_notice(&self) -> Option<String> {
        let words = self.last_check.as_ref()?.truncated_from?;
        Some(format!(
            "the reply had {words} words; signing the first {MAX_SIGNED_REPLY_WORDS}"
        ))
    }
}

/// The system prompt for `config` and `vocabulary`.
fn system_prompt(config: &ChatConfig, vocabulary: &Vocabulary) -> String {
    let n = config.max_reply_words;
    let mut prompt = format!(
        "{}\n\nHow to reply:\n\
         - Reply with one short sentence of at most {n} words.\n\
         - Use plain, everyday words. No emoji, lists, markdown, quotation marks or stage \
         directions.\n\
         - The other person's words come from a sign-language translator and may be broken or out \
         of order: guess what they mean, and ask a short question if you cannot.\n",
        config.scenario.trim()
    );
    match vocabulary.entries() {
        Some(entries) if !entries.is_empty() => {
            let list: Vec<&str> = entries.iter().map(String::as_str).collect();
            prompt.push_str(&format!(
                "- Use only words from this word list; each is one sign, and any other word must \
                 be spelled letter by letter, which is slow: {}.\n",
                list.join(", ")
            ));
        }
        _ => prompt.push_str(
            "- Prefer the most common words: rare words and names are spelled letter by letter, \
             which is slow.\n",
        ),
    }
    prompt
}

/// The reply text without reasoning blocks, markdown marks, wrapping quotes and extra spaces.
fn clean_reply(content: &str) -> String {
    // One pass (replacing blocks in place was quadratic in their number).
    let mut text = String::with_capacity(content.len());
    let mut rest = content;
    while let Some(start) = rest.find("<think>") {
        text.push_str(&rest[..start]);
        match rest[start..].find("</think>") {
            Some(end) => {
                text.push(' ');
                rest = &rest[start + end + "</think>".len()..];
            }
            None => {
                rest = "";
                break;
            }
        }
    }
    text.push_str(rest);
    let text: String = text
        .chars()
        .filter(|c| !matches!(c, '*' | '`' | '#'))
        .collect();
    let mut text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    const QUOTES: [(&str, &str); 5] =
        [("\"", "\""), ("'", "'"), ("“", "”"), ("‘", "’"), ("«", "»")];
    while let Some(inner) = QUOTES.iter().find_map(|(open, close)| {
        text.strip_prefix(open)
            .and_then(|t| t.strip_suffix(close))
            .map(str::trim)
    }) {
        text = inner.to_string();
    }
    text
}

/// The server's error message from an error body: OpenAI's `{"error": {"message": ...}}`, or
/// `{"error": "..."}`, `{"message": ...}`, `{"detail": ...}`, or the start of a non-JSON body.
fn server_message(body: &str) -> Option<String> {
    let body = body.trim();
    if body.is_empty() {
        return None;
    }
    if let Ok(value) = serde_json::from_str::<serde_json::Value>(body) {
        let pick = |v: &serde_json::Value| match v {
            serde_json::Value::String(s) if !s.trim().is_empty() => Some(s.trim().to_string()),
            serde_json::Value::Null => None,
            serde_json::Value::String(_) => None,
            other => Some(other.to_string()),
        };
        let found = value
            .pointer("/error/message")
            .and_then(pick)
            .or_else(|| value.get("error").filter(|e| e.is_string()).and_then(pick))
            .or_else(|| value.get("message").and_then(pick))
            .or_else(|| value.get("detail").and_then(pick));
        if let Some(message) = found {
            return Some(truncate(&message, MAX_MESSAGE_CHARS));
        }
    }
    Some(truncate(body, MAX_MESSAGE_CHARS))
}

fn truncate(text: &str, max_chars: usize) -> String {
    match text.char_indices().nth(max_chars) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lookup<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn endpoints() {
        let e = |url: &str| ChatConfig::new(url, "m").endpoint();
        assert_eq!(
            e("https://api.deepseek.com/").unwrap(),
            "https://api.deepseek.com/v1/chat/completions"
        );
        assert_eq!(
            e("https://api.openai.com/v1").unwrap(),
            "https://api.openai.com/v1/chat/completions"
        );
        assert_eq!(
            e("http://h:8000/v1/chat/completions").unwrap(),
            "http://h:8000/v1/chat/completions"
        );
        for bad in [
            "api.deepseek.com",
            "ftp://x",
            "https://",
            "https://h/v1?x=1",
        ] {
            match e(bad) {
                Err(ResponderError::InvalidConfig { field, .. }) => assert_eq!(field, "base_url"),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn hosts_and_key_fallbacks() {
        assert_eq!(
            host_of("https://user:pw@API.DeepSeek.com:443/v1"),
            "api.deepseek.com"
        );
        assert_eq!(host_of("http://[::1]:8080"), "::1");
        assert!(is_loopback("http://127.0.0.2:1"));
        assert!(is_loopback("http://[::1]:8080/v1"));
        assert!(is_loopback("http://localhost:11434"));
        assert!(!is_loopback("https://api.deepseek.com"));

        let vars = [("DEEPSEEK_API_KEY", "sk-ds"), ("OPENAI_API_KEY", "sk-oa")];
        let c = ChatConfig::from_lookup(lookup(&vars)).unwrap();
        assert_eq!(c.api_key.as_deref(), Some("sk-ds"));
        let vars = [
            (ENV_BASE_URL, "https://api.openai.com/v1"),
            (ENV_MODEL, "gpt-4o-mini"),
            ("DEEPSEEK_API_KEY", "sk-ds"),
            ("OPENAI_API_KEY", "sk-oa"),
        ];
        let c = ChatConfig::from_lookup(lookup(&vars)).unwrap();
        assert_eq!(c.api_key.as_deref(), Some("sk-oa"));
        assert_eq!(c.model, "gpt-4o-mini");
        // Another host never gets a provider's key.
        let vars = [
            (ENV_BASE_URL, "https://llm.example.org"),
            ("DEEPSEEK_API_KEY", "sk-ds"),
            ("OPENAI_API_KEY", "sk-oa"),
        ];
        let c = ChatConfig::from_lookup(lookup(&vars)).unwrap();
        assert_eq!(c.api_key, None);
        match c.validate() {
            Err(ResponderError::MissingApiKey {
                variable,
                also_read,
                ..
            }) => {
                assert_eq!(variable, ENV_API_KEY);
                assert!(also_read.is_empty());
            }
            other => panic!("{other:?}"),
        }
        // Our own variable wins; blank counts as unset.
        let vars = [(ENV_API_KEY, " sk-own "), ("DEEPSEEK_API_KEY", "sk-ds")];
        let c = ChatConfig::from_lookup(lookup(&vars)).unwrap();
        assert_eq!(c.api_key.as_deref(), Some("sk-own"));
        let vars = [(ENV_API_KEY, "  "), ("DEEPSEEK_API_KEY", "sk-ds")];
        let c = ChatConfig::from_lookup(lookup(&vars)).unwrap();
        assert_eq!(c.api_key.as_deref(), Some("sk-ds"));
        assert!(!format!("{c:?}").contains("sk-ds"));
    }

    #[test]
    fn numeric_settings_from_the_environment() {
        let vars = [(ENV_TIMEOUT, "2.5"), (ENV_TEMPERATURE, "0")];
        let c = ChatConfig::from_lookup(lookup(&vars)).unwrap();
        assert_eq!(c.timeout, Duration::from_millis(2500));
        assert_eq!(c.temperature, 0.0);
        for (var, value) in [
            (ENV_TIMEOUT, "0"),
            (ENV_TIMEOUT, "soon"),
            (ENV_TIMEOUT, "inf"),
            (ENV_TEMPERATURE, "3"),
            (ENV_TEMPERATURE, "NaN"),
        ] {
            match ChatConfig::from_lookup(lookup(&[(var, value)])) {
                Err(ResponderError::InvalidConfig { field, .. }) => assert_eq!(field, var),
                other => panic!("{var}={value}: {other:?}"),
            }
        }
        let mut c = ChatConfig::new("http://127.0.0.1:1", "m");
        assert!(c.validate().is_ok(), "loopback needs no key");
        c.temperature = f32::NAN;
        assert!(c.validate().is_err());
        c.temperature = 0.5;
        for bad in ["a\nb", "sk key", "", "sk-é"] {
            c.api_key = Some(bad.into());
            match c.validate() {
                Err(e @ ResponderError::InvalidConfig { .. }) => {
                    assert!(bad.is_empty() || !e.to_string().contains(bad), "{e}")
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    #[cfg(not(feature = "http"))]
    fn without_the_http_feature_the_client_names_the_feature() {
        let mut config = ChatConfig::new("http://127.0.0.1:1/v1", "m");
        config.api_key = Some("k".into());
        match ChatCompletionsResponder::new(config, Vocabulary::unrestricted()) {
            Err(e @ ResponderError::NotBuilt { .. }) => {
                assert!(e.to_string().contains("--features http"), "{e}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn replies_are_cleaned() {
        assert_eq!(
            clean_reply("<think>The customer wants milk.</think>\n\n\"**Milk** is 2 dollars.\""),
            "Milk is 2 dollars."
        );
        assert_eq!(clean_reply("“Hello!”  "), "Hello!");
        assert_eq!(clean_reply("'\"Yes.\"'"), "Yes.");
        assert_eq!(clean_reply("\"Milk\" is 2."), "\"Milk\" is 2.");
        assert_eq!(clean_reply("Hi <think>unfinished"), "Hi");
        assert_eq!(clean_reply("It's fine"), "It's fine");
        assert_eq!(clean_reply("  \n"), "");
    }

    #[test]
    fn server_messages() {
        assert_eq!(
            server_message(r#"{"error":{"message":"Invalid key","type":"auth"}}"#).as_deref(),
            Some("Invalid key")
        );
        assert_eq!(
            server_message(r#"{"error":"model not found"}"#).as_deref(),
            Some("model not found")
        );
        assert_eq!(
            server_message(r#"{"detail":"Not Found"}"#).as_deref(),
            Some("Not Found")
        );
        assert_eq!(
            server_message("<html>bad gateway</html>").as_deref(),
            Some("<html>bad gateway</html>")
        );
        assert_eq!(server_message(" "), None);
        let long = "x".repeat(2000);
        assert_eq!(
            server_message(&long).unwrap().chars().count(),
            MAX_MESSAGE_CHARS + 1
        );
    }

    #[test]
    fn prompt_names_the_scenario_limit_and_words() {
        let mut c = ChatConfig::new("http://127.0.0.1:1", "m");
        c.max_reply_words = 8;
        c.scenario = "You sell train tickets.".into();
        let p = system_prompt(
            &c,
            &Vocabulary::from_words(["ticket", "train", "thank you"]),
        );
        assert!(p.starts_with("You sell train tickets."));
        assert!(p.contains("at most 8 words"));
        assert!(p.contains(": thank you, ticket, train."));
        let p = system_prompt(&c, &Vocabulary::unrestricted());
        assert!(p.contains("most common words"));
        assert!(!p.contains("word list"));
    }
}
