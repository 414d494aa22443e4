//! An offline, deterministic [`Responder`]: keyword rules over the user's last turn.

use std::fmt;
use std::path::Path;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use signbot::cerebral::{CerebralError, Responder, Speaker, Utterance};

use super::{check_conversation, words, ResponderError};

/// The built-in supermarket-cashier rules ([`ScriptedResponder::cashier`]), which also document
/// the rule-file format in their comments: start your own scenario from a copy.
pub const CASHIER_RULES_TOML: &str = include_str!("cashier.toml");

const DEFAULT_FALLBACK: &str = "Sorry, please sign again.";
const DEFAULT_CURRENCY: &str = "dollars";
const DEFAULT_CURRENCY_SINGULAR: &str = "dollar";
/// The largest price or total, in cents (ten million units: far above any basket).
const MAX_CENTS: u64 = 1_000_000_000;
/// The largest quantity read before an item ("99 milk").
const MAX_QUANTITY: u32 = 99;

/// A responder driven by keyword rules, offline and deterministic.
///
/// Each rule has conditions on the user's last turn (words or phrases present or absent, whether
/// it names an item, whether the basket is empty, what the robot said before) and a reply,
/// possibly with placeholders (`{items}`, `{total}`, `{currency}`, ...); the first rule that
/// matches replies, else the fallback does. A basket of the named items is kept, and a reply is a
/// function of the conversation alone: the basket and the turn-taking of reply lists are replayed
/// from the conversation's user turns, so the same conversation always gets the same reply, and
/// one responder can serve many conversations.
///
/// The rule format (TOML or JSON) is documented in [`CASHIER_RULES_TOML`], the built-in cashier.
///
/// # Example
///
/// ```
/// use signbot::cerebral::{Responder, Speaker, Utterance};
/// use signbot_cerebral::responder::ScriptedResponder;
///
/// let mut cashier = ScriptedResponder::cashier();
/// let mut conversation = Vec::new();
/// let mut say = |text: &str, conversation: &mut Vec<Utterance>| {
///     conversation.push(Utterance { speaker: Speaker::User, text: text.into() });
///     let reply = cashier.respond(conversation).unwrap();
///     conversation.push(Utterance { speaker: Speaker::Robot, text: reply.clone() });
///     reply
/// };
/// assert_eq!(say("hello", &mut conversation), "Hello! What do you want to buy?");
/// assert_eq!(say("I want two milk and bread", &mut conversation),
///            "2 milk and bread, yes. That is 7 dollars. Anything more?");
///
/// // Your own rules:
/// let mut kiosk = ScriptedResponder::from_toml_str(r#"
///     fallback = "Please sign again."
///     [[rules]]
///     any = ["train", "ticket"]
///     reply = "The train is at 5."
/// "#)?;
/// let turn = [Utterance { speaker: Speaker::User, text: "when is the train?".into() }];
/// assert_eq!(kiosk.reply(&turn)?, "The train is at 5.");
/// # Ok::<(), signbot_cerebral::responder::ResponderError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptedResponder {
    script: Script,
    last_match: Option<String>,
    last_basket: Vec<(String, u32)>,
}

impl ScriptedResponder {
    /// The paper's supermarket cashier ([`CASHIER_RULES_TOML`]): greets, asks what you want to
    /// buy, adds milk, bread, water and apples to the basket, answers prices and the total,
    /// offers a bag, takes card or cash, thanks and says goodbye.
    pub fn cashier() -> Self {
        match Self::from_toml_str_named(CASHIER_RULES_TOML, "<cashier>") {
            Ok(cashier) => cashier,
            // The crate's tests parse the built-in rules, so this is unreachable in a release;
            // it still never panics a robot mid-conversation.
            Err(_) => Self::fallback_only(),
        }
    }

    fn fallback_only() -> Self {
        Self {
            script: Script {
                currency: DEFAULT_CURRENCY.into(),
                currency_singular: DEFAULT_CURRENCY_SINGULAR.into(),
                items: Vec::new(),
                rules: Vec::new(),
                fallback: vec![Template(vec![Segment::Text(DEFAULT_FALLBACK.into())])],
            },
            last_match: None,
            last_basket: Vec::new(),
        }
    }

    /// A responder from rules in TOML (format: [`CASHIER_RULES_TOML`]).
    pub fn from_toml_str(text: &str) -> Result<Self, ResponderError> {
        Self::from_toml_str_named(text, "<toml>")
    }

    /// A responder from rules in JSON (the fields of the TOML format).
    pub fn from_json_str(text: &str) -> Result<Self, ResponderError> {
        Self::from_json_str_named(text, "<json>")
    }

    /// A responder from a rule file, TOML (`.toml`) or JSON (`.json`).
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, ResponderError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let format_error = || ResponderError::InvalidRules {
            source_name: name.clone(),
            line: None,
            column: None,
            field: None,
            detail: "unknown format: the file name must end in .toml or .json".into(),
        };
        let json = match extension.as_deref() {
            Some("toml") => false,
            Some("json") => true,
            _ => return Err(format_error()),
        };
        let text = std::fs::read_to_string(path).map_err(|e| ResponderError::ReadRules {
            path: name.clone(),
            detail: e.to_string(),
        })?;
        if json {
            Self::from_json_str_named(&text, &name)
        } else {
            Self::from_toml_str_named(&text, &name)
        }
    }

    fn from_toml_str_named(text: &str, source_name: &str) -> Result<Self, ResponderError> {
        let file: ScriptFile = toml::from_str(text).map_err(|e| {
            let position = e.span().map(|span| {
                let before = text.get(..span.start).unwrap_or(text);
                let line_start = before.rfind('\n').map_or(0, |i| i + 1);
                (
                    before.matches('\n').count() + 1,
                    before[line_start..].chars().count() + 1,
                )
            });
            ResponderError::InvalidRules {
                source_name: source_name.into(),
                line: position.map(|p| p.0),
                column: position.map(|p| p.1),
                field: None,
                detail: e.message().trim().to_string(),
            }
        })?;
        Self::from_file(file, source_name)
    }

    fn from_json_str_named(text: &str, source_name: &str) -> Result<Self, ResponderError> {
        let file: ScriptFile =
            serde_json::from_str(text).map_err(|e| ResponderError::InvalidRules {
                source_name: source_name.into(),
                line: Some(e.line()),
                column: Some(e.column()),
                field: None,
                detail: {
                    let message = e.to_string();
                    let suffix = format!(" at line {} column {}", e.line(), e.column());
                    message
                        .strip_suffix(&suffix)
                        .map_or(message.clone(), str::to_string)
                },
            })?;
        Self::from_file(file, source_name)
    }

    fn from_file(file: ScriptFile, source_name: &str) -> Result<Self, ResponderError> {
        let script =
            Script::compile(file).map_err(|(field, detail)| ResponderError::InvalidRules {
                source_name: source_name.into(),
                line: None,
                column: None,
                field: Some(field),
                detail,
            })?;
        Ok(Self {
            script,
            last_match: None,
            last_basket: Vec::new(),
        })
    }

    /// The rule that made the last reply (its `name`, or `rules[i]`), `fallback` when none did;
    /// `None` before the first reply.
    pub fn last_match(&self) -> Option<&str> {
        self.last_match.as_deref()
    }

    /// The basket after the last reply: item names and quantities, in the order added.
    pub fn basket(&self) -> &[(String, u32)] {
        &self.last_basket
    }

    /// The reply to `conversation` (its last turn the user's), with the typed error.
    pub fn reply(&mut self, conversation: &[Utterance]) -> Result<String, ResponderError> {
        check_conversation(conversation)?;
        let script = &self.script;
        let mut basket = Basket::default();
        let mut times_matched = vec![0usize; script.rules.len()];
        let mut times_fallback = 0usize;
        let mut previous_robot: Option<&str> = None;
        let mut outcome = None;
        for utterance in conversation {
            if utterance.speaker == Speaker::Robot {
                previous_robot = Some(&utterance.text);
                continue;
            }
            let turn = Turn::new(&utterance.text, previous_robot, script);
            let (reply, matched) = match script.first_match(&turn, &basket) {
                Some(index) => {
                    let rule = &script.rules[index];
                    let template = &rule.replies[times_matched[index] % rule.replies.len()];
                    times_matched[index] += 1;
                    if rule.action == Some(Action::AddItems) {
                        for &(item, quantity) in &turn.items {
                            basket.add(item, quantity);
                        }
                    }
                    for &item in &rule.add {
                        basket.add(item, 1);
                    }
                    let reply = script.render(template, &turn, &basket);
                    if rule.action == Some(Action::ClearBasket) {
                        basket = Basket::default();
                    }
                    (reply, rule.name.clone())
                }
                None => {
                    let template = &script.fallback[times_fallback % script.fallback.len()];
                    times_fallback += 1;
                    (
                        script.render(template, &turn, &basket),
                        "fallback".to_string(),
                    )
                }
            };
            outcome = Some((reply, matched));
            previous_robot = None;
        }
        // check_conversation guarantees a user turn, so the loop set an outcome.
        let (reply, matched) = outcome.unwrap_or_else(|| (String::new(), "fallback".into()));
        self.last_match = Some(matched);
        self.last_basket = basket
            .entries
            .iter()
            .map(|&(item, quantity)| (script.items[item].name.clone(), quantity))
            .collect();
        Ok(reply)
    }
}

impl Default for ScriptedResponder {
    /// The cashier.
    fn default() -> Self {
        Self::cashier()
    }
}

impl Responder for ScriptedResponder {
    fn respond(&mut self, conversation: &[Utterance]) -> Result<String, CerebralError> {
        Ok(self.reply(conversation)?)
    }
}

// ---- the file format ----

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScriptFile {
    #[serde(default)]
    currency: Option<String>,
    #[serde(default)]
    currency_singular: Option<String>,
    #[serde(default)]
    fallback: Option<Replies>,
    #[serde(default)]
    items: Vec<ItemSpec>,
    #[serde(default)]
    rules: Vec<RuleSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ItemSpec {
    name: String,
    price: f64,
    #[serde(default)]
    aliases: Vec<String>,
    #[serde(default = "yes")]
    listed: bool,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RuleSpec {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    any: Vec<String>,
    #[serde(default)]
    all: Vec<String>,
    #[serde(default)]
    not: Vec<String>,
    #[serde(default)]
    after_any: Vec<String>,
    #[serde(default)]
    item: Option<bool>,
    #[serde(default)]
    basket: Option<BasketCondition>,
    #[serde(default)]
    action: Option<Action>,
    #[serde(default)]
    add: Vec<String>,
    reply: Replies,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum BasketCondition {
    Empty,
    NotEmpty,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Action {
    AddItems,
    ClearBasket,
}

/// A string or a list of strings.
struct Replies(Vec<String>);

impl<'de> Deserialize<'de> for Replies {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RepliesVisitor;
        impl<'de> Visitor<'de> for RepliesVisitor {
            type Value = Replies;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a string or a list of strings")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Replies, E> {
                Ok(Replies(vec![v.to_string()]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Replies, A::Error> {
                let mut out = Vec::new();
                while let Some(s) = seq.next_element::<String>()? {
                    out.push(s);
                }
                Ok(Replies(out))
            }
        }
        deserializer.deserialize_any(RepliesVisitor)
    }
}

// ---- the compiled script ----

/// A word sequence to find in a turn.
type Phrase = Vec<String>;

#[derive(Debug, Clone, PartialEq)]
struct Script {
    currency: String,
    currency_singular: String,
    items: Vec<Item>,
    rules: Vec<Rule>,
    fallback: Vec<Template>,
}

#[derive(Debug, Clone, PartialEq)]
struct Item {
    name: String,
    /// The name and the aliases.
    phrases: Vec<Phrase>,
    cents: u64,
    listed: bool,
}

#[derive(Debug, Clone, PartialEq)]
struct Rule {
    name: String,
    any: Vec<Phrase>,
    all: Vec<Phrase>,
    not: Vec<Phrase>,
    after_any: Vec<Phrase>,
    item: Option<bool>,
    basket: Option<BasketCondition>,
    action: Option<Action>,
    add: Vec<usize>,
    replies: Vec<Template>,
}

#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Text(String),
    Items,
    Prices,
    Basket,
    Total,
    Currency,
    Stock,
}

#[derive(Debug, Clone, PartialEq)]
struct Template(Vec<Segment>);

impl Template {
    fn parse(text: &str) -> Result<Self, String> {
        let mut segments = Vec::new();
        let mut literal = String::new();
        let mut chars = text.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '{' if chars.peek() == Some(&'{') => {
                    chars.next();
                    literal.push('{');
                }
                '}' if chars.peek() == Some(&'}') => {
                    chars.next();
                    literal.push('}');
                }
                '{' => {
                    let mut name = String::new();
                    loop {
                        match chars.next() {
                            Some('}') => break,
                            Some(c) => name.push(c),
                            None => return Err(format!("unclosed {{ in {text:?}")),
                        }
                    }
                    let segment = match name.trim() {
                        "items" => Segment::Items,
                        "prices" => Segment::Prices,
                        "basket" => Segment::Basket,
                        "total" => Segment::Total,
                        "currency" => Segment::Currency,
                        "stock" => Segment::Stock,
                        other => {
                            return Err(format!(
                                "unknown placeholder {{{other}}} (known: items, prices, basket, \
                                 total, currency, stock; {{{{ and }}}} for braces)"
                            ))
                        }
                    };
                    if !literal.is_empty() {
                        segments.push(Segment::Text(std::mem::take(&mut literal)));
                    }
                    segments.push(segment);
                }
                '}' => return Err(format!("a lone }} in {text:?} (write }}}} for a brace)")),
                c => literal.push(c),
            }
        }
        if !literal.is_empty() {
            segments.push(Segment::Text(literal));
        }
        Ok(Self(segments))
    }

    fn uses_turn_items(&self) -> bool {
        self.0
            .iter()
            .any(|s| matches!(s, Segment::Items | Segment::Prices))
    }
}

impl Script {
    /// Checks and compiles a rule file; errors name the field.
    // One check per section of the rule file in turn (currency, items, rules, fallback).
    #[allow(clippy::too_many_lines)]
    fn compile(file: ScriptFile) -> Result<Self, (String, String)> {
        let currency =
            nonblank(file.currency, "currency")?.unwrap_or_else(|| DEFAULT_CURRENCY.to_string());
        let currency_singular = nonblank(file.currency_singular, "currency_singular")?
            .unwrap_or_else(|| {
                if currency == DEFAULT_CURRENCY {
                    DEFAULT_CURRENCY_SINGULAR.to_string()
                } else {
                    currency.clone()
                }
            });

        let mut items: Vec<Item> = Vec::new();
        for (i, spec) in file.items.into_iter().enumerate() {
            let field = format!("items[{i}]");
            let name = words(&spec.name).join(" ");
            if name.is_empty() {
                return Err((format!("{field}.name"), "is empty".into()));
            }
            let mut phrases = vec![words(&spec.name)];
            for (j, alias) in spec.aliases.iter().enumerate() {
                let phrase = words(alias);
                if phrase.is_empty() {
                    return Err((format!("{field}.aliases[{j}]"), "is empty".into()));
                }
                phrases.push(phrase);
            }
            for phrase in &phrases {
                if let Some(other) = items.iter().find(|it| it.phrases.contains(phrase)) {
                    return Err((
                        field.clone(),
                        format!(
                            "{:?} also names the item {:?}",
                            phrase.join(" "),
                            other.name
                        ),
                    ));
                }
            }
            let cents = spec.price * 100.0;
            if !cents.is_finite() || cents < 0.0 || cents > MAX_CENTS as f64 {
                return Err((
                    format!("{field}.price"),
                    format!(
                        "{} is not a price from 0 to {}",
                        spec.price,
                        MAX_CENTS / 100
                    ),
                ));
            }
            if (cents - cents.round()).abs() > 1e-6 {
                return Err((
                    format!("{field}.price"),
                    format!("{} has more than 2 decimals", spec.price),
                ));
            }
            items.push(Item {
                name,
                phrases,
                cents: cents.round() as u64,
                listed: spec.listed,
            });
        }

        let mut rules = Vec::new();
        for (i, spec) in file.rules.into_iter().enumerate() {
            let field = format!("rules[{i}]");
            let name = match spec.name {
                Some(n) if !n.trim().is_empty() => n.trim().to_string(),
                Some(_) => return Err((format!("{field}.name"), "is empty".into())),
                None => field.clone(),
            };
            let label = if name == field {
                field.clone()
            } else {
                format!("{field} ({name:?})")
            };
            let phrases = |list: Vec<String>, key: &str| {
                list.iter()
                    .enumerate()
                    .map(|(j, s)| {
                        let phrase = words(s);
                        if phrase.is_empty() {
                            Err((format!("{label}.{key}[{j}]"), "has no word".to_string()))
                        } else {
                            Ok(phrase)
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()
            };
            let any = phrases(spec.any, "any")?;
            let all = phrases(spec.all, "all")?;
            let not = phrases(spec.not, "not")?;
            let after_any = phrases(spec.after_any, "after_any")?;
            if any.is_empty()
                && all.is_empty()
                && not.is_empty()
                && after_any.is_empty()
                && spec.item.is_none()
                && spec.basket.is_none()
            {
                return Err((
                    label,
                    "has no condition (any, all, not, after_any, item or basket); a reply for \
                     every turn is the top-level `fallback`"
                        .into(),
                ));
            }
            if spec.action == Some(Action::AddItems) && spec.item != Some(true) {
                return Err((
                    format!("{label}.action"),
                    "\"add_items\" needs `item = true` (the turn must name an item)".into(),
                ));
            }
            let mut add = Vec::new();
            for (j, wanted) in spec.add.iter().enumerate() {
                let phrase = words(wanted);
                let index = items
                    .iter()
                    .position(|it| it.phrases.contains(&phrase))
                    .ok_or_else(|| {
                        (
                            format!("{label}.add[{j}]"),
                            format!("{wanted:?} is not an item"),
                        )
                    })?;
                add.push(index);
            }
            let replies = templates(spec.reply, &format!("{label}.reply"))?;
            if spec.item != Some(true) && replies.iter().any(Template::uses_turn_items) {
                return Err((
                    format!("{label}.reply"),
                    "uses {items} or {prices}, which need `item = true`".into(),
                ));
            }
            rules.push(Rule {
                name,
                any,
                all,
                not,
                after_any,
                item: spec.item,
                basket: spec.basket,
                action: spec.action,
                add,
                replies,
            });
        }

        let fallback = match file.fallback {
            Some(replies) => templates(replies, "fallback")?,
            None => vec![Template(vec![Segment::Text(DEFAULT_FALLBACK.into())])],
        };
        if fallback.iter().any(Template::uses_turn_items) {
            return Err((
                "fallback".into(),
                "uses {items} or {prices}, which only a rule with `item = true` can".into(),
            ));
        }
        Ok(Self {
            currency,
            currency_singular,
            items,
            rules,
            fallback,
        })
    }

    fn first_match(&self, turn: &Turn, basket: &Basket) -> Option<usize> {
        self.rules.iter().position(|rule| {
            (rule.any.is_empty() || rule.any.iter().any(|p| turn.has(p)))
                && rule.all.iter().all(|p| turn.has(p))
                && !rule.not.iter().any(|p| turn.has(p))
                && (rule.after_any.is_empty()
                    || rule
                        .after_any
                        .iter()
                        .any(|p| has_phrase(&turn.previous_robot, p)))
                && rule
                    .item
                    .is_none_or(|wanted| wanted != turn.items.is_empty())
                && rule.basket.is_none_or(|b| match b {
                    BasketCondition::Empty => basket.entries.is_empty(),
                    BasketCondition::NotEmpty => !basket.entries.is_empty(),
                })
        })
    }

    fn render(&self, template: &Template, turn: &Turn, basket: &Basket) -> String {
        let mut out = String::new();
        let total = basket.total(self);
        for segment in &template.0 {
            match segment {
                Segment::Text(text) => out.push_str(text),
                Segment::Items => out.push_str(&join_and(
                    turn.items
                        .iter()
                        .map(|&(item, q)| self.quantity_name(item, q))
                        .collect(),
                )),
                Segment::Prices => out.push_str(&join_and(
                    turn.items
                        .iter()
                        .map(|&(item, _)| {
                            let cents = self.items[item].cents;
                            format!(
                                "{} is {} {}",
                                self.items[item].name,
                                amount(cents),
                                self.unit(cents)
                            )
                        })
                        .collect(),
                )),
                Segment::Basket => {
                    if basket.entries.is_empty() {
                        out.push_str("nothing");
                    } else {
                        out.push_str(&join_and(
                            basket
                                .entries
                                .iter()
                                .map(|&(item, q)| self.quantity_name(item, q))
                                .collect(),
                        ));
                    }
                }
                Segment::Total => out.push_str(&amount(total)),
                Segment::Currency => out.push_str(self.unit(total)),
                Segment::Stock => out.push_str(&join_and(
                    self.items
                        .iter()
                        .filter(|it| it.listed)
                        .map(|it| it.name.clone())
                        .collect(),
                )),
            }
        }
        let out = out.trim();
        let mut chars = out.chars();
        match chars.next() {
            Some(first) => first.to_uppercase().chain(chars).collect(),
            None => String::new(),
        }
    }

    fn quantity_name(&self, item: usize, quantity: u32) -> String {
        if quantity == 1 {
            self.items[item].name.clone()
        } else {
            format!("{quantity} {}", self.items[item].name)
        }
    }

    fn unit(&self, cents: u64) -> &str {
        if cents == 100 {
            &self.currency_singular
        } else {
            &self.currency
        }
    }
}

fn nonblank(value: Option<String>, field: &str) -> Result<Option<String>, (String, String)> {
    match value {
        Some(v) if v.trim().is_empty() => Err((field.into(), "is empty".into())),
        Some(v) => Ok(Some(v.trim().to_string())),
        None => Ok(None),
    }
}

fn templates(replies: Replies, field: &str) -> Result<Vec<Template>, (String, String)> {
    if replies.0.is_empty() {
        return Err((field.into(), "has no reply".into()));
    }
    replies
        .0
        .iter()
        .enumerate()
        .map(|(j, text)| {
            let at = if replies.0.len() == 1 {
                field.to_string()
            } else {
                format!("{field}[{j}]")
            };
            if text.trim().is_empty() {
                return Err((at, "is empty".into()));
            }
            Template::parse(text).map_err(|detail| (at, detail))
        })
        .collect()
}

/// An amount in cents as the robot says it: `5`, `2.50`.
fn amount(cents: u64) -> String {
    if cents.is_multiple_of(100) {
        (cents / 100).to_string()
    } else {
        format!("{}.{:02}", cents / 100, cents % 100)
    }
}

/// `a`, `a and b`, `a, b and c`.
fn join_and(parts: Vec<String>) -> String {
    match parts.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// Whether a turn's word matches a rule's word: equal, or (for words of three letters or more)
/// its plural in -s or -es.
fn word_matches(token: &str, word: &str) -> bool {
    token == word
        || (word.chars().count() >= 3
            && token
                .strip_prefix(word)
                .is_some_and(|rest| rest == "s" || rest == "es"))
}

/// Whether `phrase` starts at position `at` of `tokens`.
fn phrase_at(tokens: &[String], at: usize, phrase: &[String]) -> bool {
    !phrase.is_empty()
        && tokens.len() >= at + phrase.len()
        && phrase
            .iter()
            .zip(&tokens[at..])
            .all(|(w, t)| word_matches(t, w))
}

/// Whether `phrase` occurs in `tokens`.
fn has_phrase(tokens: &[String], phrase: &[String]) -> bool {
    (0..tokens.len()).any(|at| phrase_at(tokens, at, phrase))
}

/// A quantity word: a number 1–99 in digits or a number word up to twelve.
fn quantity(token: &str) -> Option<u32> {
    const NUMBER_WORDS: [&str; 12] = [
        "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven",
        "twelve",
    ];
    if let Ok(n) = token.parse::<u32>() {
        return (1..=MAX_QUANTITY).contains(&n).then_some(n);
    }
    NUMBER_WORDS
        .iter()
        .position(|w| *w == token)
        .map(|i| i as u32 + 1)
}

/// The user's turn as the rules see it.
struct Turn {
    tokens: Vec<String>,
    previous_robot: Vec<String>,
    /// The items named (index, quantity), in order of first mention.
    items: Vec<(usize, u32)>,
}

impl Turn {
    fn new(text: &str, previous_robot: Option<&str>, script: &Script) -> Self {
        let tokens = words(text);
        let mut items: Vec<(usize, u32)> = Vec::new();
        let mut i = 0;
        while i < tokens.len() {
            // The longest item phrase starting here.
            let found = script
                .items
                .iter()
                .enumerate()
                .flat_map(|(index, item)| item.phrases.iter().map(move |p| (index, p)))
                .filter(|(_, p)| phrase_at(&tokens, i, p))
                .max_by_key(|(_, p)| p.len());
            match found {
                Some((index, phrase)) => {
                    let q = i
                        .checked_sub(1)
                        .and_then(|j| quantity(&tokens[j]))
                        .unwrap_or(1);
                    match items.iter_mut().find(|(it, _)| *it == index) {
                        Some((_, total)) => *total = (*total + q).min(MAX_QUANTITY),
                        None => items.push((index, q)),
                    }
                    i += phrase.len();
                }
                None => i += 1,
            }
        }
        Self {
            tokens,
            previous_robot: previous_robot.map(words).unwrap_or_default(),
            items,
        }
    }

    fn has(&self, phrase: &[String]) -> bool {
        has_phrase(&self.tokens, phrase)
    }
}

#[derive(Debug, Default)]
struct Basket {
    entries: Vec<(usize, u32)>,
}

impl Basket {
    fn add(&mut self, item: usize, quantity: u32) {
        match self.entries.iter_mut().find(|(it, _)| *it == item) {
            Some((_, q)) => *q = (*q + quantity).min(MAX_QUANTITY),
            None => self.entries.push((item, quantity)),
        }
    }

    fn total(&self, script: &Script) -> u64 {
        self.entries
            .iter()
            .map(|&(item, q)| script.items[item].cents.saturating_mul(u64::from(q)))
            .fold(0u64, u64::saturating_add)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plays a dialogue: each user line, the reply expected and the rule that should make it.
    fn play(responder: &mut ScriptedResponder, turns: &[(&str, &str, &str)]) -> Vec<Utterance> {
        let mut conversation = Vec::new();
        for (user, expected, rule) in turns {
            conversation.push(Utterance {
                speaker: Speaker::User,
                text: user.to_string(),
            });
            let reply = responder.reply(&conversation).unwrap();
            assert_eq!(reply, *expected, "after {user:?}");
            assert_eq!(responder.last_match(), Some(*rule), "after {user:?}");
            conversation.push(Utterance {
                speaker: Speaker::Robot,
                text: reply,
            });
        }
        conversation
    }

    #[test]
    fn built_in_cashier_rules_parse() {
        let parsed = ScriptedResponder::from_toml_str_named(CASHIER_RULES_TOML, "<cashier>")
            .expect("the built-in cashier rules parse");
        assert_eq!(parsed.script.items.len(), 5);
        assert!(parsed.script.rules.len() >= 15);
        assert_eq!(ScriptedResponder::cashier(), parsed);
        assert_ne!(
            ScriptedResponder::cashier(),
            ScriptedResponder::fallback_only()
        );
    }

    #[test]
    fn cashier_full_purchase_by_card() {
        let mut cashier = ScriptedResponder::cashier();
        play(
            &mut cashier,
            &[
                ("HELLO", "Hello! What do you want to buy?", "greeting"),
                ("milk price?", "Milk is 2 dollars.", "price-of-items"),
                (
                    "I want 2 milk and an apple",
                    "2 milk and apple, yes. That is 5 dollars. Anything more?",
                    "buy-items",
                ),
                ("yes", "OK. What do you want?", "more-yes"),
                (
                    "bread please",
                    "Bread, yes. That is 8 dollars. Anything more?",
                    "buy-items",
                ),
                ("no", "Do you want a bag?", "done-shopping"),
                (
                    "yes please",
                    "Here is your bag. That is 9 dollars. Card or cash?",
                    "bag-yes",
                ),
                (
                    "card",
                    "Yes, card. You pay 9 dollars. Thank you!",
                    "pay-card",
                ),
                ("thank you", "You are welcome. Goodbye!", "thanks"),
            ],
        );
        assert!(cashier.basket().is_empty(), "paid: the basket is empty");
    }

    #[test]
    fn cashier_cash_no_bag_and_totals() {
        let mut cashier = ScriptedResponder::cashier();
        play(
            &mut cashier,
            &[
                ("hi", "Hello! What do you want to buy?", "greeting"),
                (
                    "how much?",
                    "You have nothing yet. What do you want to buy?",
                    "total-nothing-yet",
                ),
                (
                    "I pay cash",
                    "What do you want to buy first?",
                    "pay-before-buying",
                ),
                (
                    "three waters",
                    "3 water, yes. That is 3 dollars. Anything more?",
                    "buy-items",
                ),
                ("that is all", "Do you want a bag?", "done-shopping"),
                (
                    "no thank you",
                    "OK. That is 3 dollars. Card or cash?",
                    "bag-no",
                ),
                (
                    "how much money",
                    "That is 3 dollars. Card or cash?",
                    "total",
                ),
                (
                    "cash",
                    "Yes, cash. You pay 3 dollars. Thank you!",
                    "pay-cash",
                ),
                ("bye", "Thank you. Goodbye!", "goodbye"),
            ],
        );
        assert!(cashier.basket().is_empty());
    }

    #[test]
    fn cashier_unknown_items_help_and_fallbacks_cycle() {
        let mut cashier = ScriptedResponder::cashier();
        let conversation = play(
            &mut cashier,
            &[
                (
                    "I want fish",
                    "Sorry, we have milk, bread, water and apple.",
                    "not-in-stock",
                ),
                ("help", "Yes, I help you. What do you want to buy?", "help"),
                ("purple elephant", "Sorry, please sign again.", "fallback"),
                (
                    "zzz",
                    "Sorry, I do not understand. Please sign again.",
                    "fallback",
                ),
                ("qqq", "Sorry, please sign again.", "fallback"),
                (
                    "one bread",
                    "Bread, yes. That is 3 dollars. Anything more?",
                    "buy-items",
                ),
            ],
        );
        assert_eq!(cashier.basket(), [("bread".to_string(), 1)]);
        // The same conversation gets the same reply, from any responder.
        let mut again = conversation[..conversation.len() - 1].to_vec();
        let mut other = ScriptedResponder::cashier();
        assert_eq!(
            other.reply(&again).unwrap(),
            "Bread, yes. That is 3 dollars. Anything more?"
        );
        again.truncate(1);
        assert_eq!(
            other.reply(&again).unwrap(),
            "Sorry, we have milk, bread, water and apple."
        );
        assert!(other.basket().is_empty());
    }

    #[test]
    fn cashier_rejects_conversations_it_cannot_answer() {
        let mut cashier = ScriptedResponder::cashier();
        assert!(matches!(
            cashier.respond(&[]),
            Err(CerebralError::InvalidInput { .. })
        ));
        let robot_last = [Utterance {
            speaker: Speaker::Robot,
            text: "Hello".into(),
        }];
        assert!(matches!(
            cashier.reply(&robot_last),
            Err(ResponderError::InvalidConversation { .. })
        ));
        assert_eq!(cashier.last_match(), None);
    }

    #[test]
    fn words_plurals_phrases_and_quantities() {
        assert!(word_matches("apples", "apple"));
        assert!(word_matches("glasses", "glass"));
        assert!(!word_matches("his", "hi"), "short words match exactly");
        let tokens = words("how much is it");
        assert!(has_phrase(&tokens, &words("how much")));
        assert!(phrase_at(&tokens, 2, &words("is it")));
        assert!(!phrase_at(&tokens, 3, &words("is it")));
        assert!(!has_phrase(&tokens, &words("much how")));
        assert_eq!(quantity("twelve"), Some(12));
        assert_eq!(quantity("100"), None);
        assert_eq!(quantity("0"), None);
        assert_eq!(amount(250), "2.50");
        assert_eq!(amount(205), "2.05");
        assert_eq!(amount(300), "3");
        assert_eq!(
            join_and(vec!["a".into(), "b".into(), "c".into()]),
            "a, b and c"
        );
    }

    const SHOP: &str = r#"
currency = "euros"
currency_singular = "euro"
fallback = "Pardon?"

[[items]]
name = "orange juice"
aliases = ["juice", "oj"]
price = 2.5

[[items]]
name = "bread"
price = 1

[[rules]]
name = "buy"
any = ["want", "take"]
item = true
action = "add_items"
reply = ["{items}: {total} {currency}.", "And {items}. Now {basket}, {total} {currency}."]

[[rules]]
name = "price"
all = ["how", "much"]
not = ["total"]
item = true
reply = "{prices}."

[[rules]]
name = "stock"
any = ["have"]
reply = "We have {stock}. {{sic}}"
"#;

    #[test]
    fn user_rules_in_toml_and_json_agree() {
        let mut shop = ScriptedResponder::from_toml_str(SHOP).unwrap();
        play(
            &mut shop,
            &[
                ("I want 2 orange juices", "2 orange juice: 5 euros.", "buy"),
                (
                    "take bread",
                    "And bread. Now 2 orange juice and bread, 6 euros.",
                    "buy",
                ),
                (
                    "how much juice and bread",
                    "Orange juice is 2.50 euros and bread is 1 euro.",
                    "price",
                ),
                (
                    "what do you have",
                    "We have orange juice and bread. {sic}",
                    "stock",
                ),
                ("juice total how much", "Pardon?", "fallback"),
            ],
        );
        let json = r#"{"currency": "euros", "currency_singular": "euro", "fallback": "Pardon?",
            "items": [{"name": "orange juice", "aliases": ["juice", "oj"], "price": 2.5},
                      {"name": "bread", "price": 1}],
            "rules": [
              {"name": "buy", "any": ["want", "take"], "item": true, "action": "add_items",
               "reply": ["{items}: {total} {currency}.",
                         "And {items}. Now {basket}, {total} {currency}."]},
              {"name": "price", "all": ["how", "much"], "not": ["total"], "item": true,
               "reply": "{prices}."},
              {"name": "stock", "any": ["have"], "reply": "We have {stock}. {{sic}}"}]}"#;
        let from_json = ScriptedResponder::from_json_str(json).unwrap();
        assert_eq!(
            from_json.script,
            ScriptedResponder::from_toml_str(SHOP).unwrap().script
        );
    }

    fn rules_error(text: &str) -> (Option<usize>, Option<String>, String) {
        match ScriptedResponder::from_toml_str(text) {
            Err(ResponderError::InvalidRules {
                line,
                column,
                field,
                detail,
                ..
            }) => {
                assert_eq!(line.is_some(), column.is_some(), "{text}");
                (line, field, detail)
            }
            other => panic!("{text}: {other:?}"),
        }
    }

    #[test]
    fn malformed_rule_files_name_the_line_or_field() {
        // A typo in a key: the line, and serde's list of the fields.
        let (line, _, detail) =
            rules_error("fallback = \"x\"\n\n[[rules]]\nanny = [\"hi\"]\nreply = \"Hello\"\n");
        assert_eq!(line, Some(4));
        assert!(detail.contains("anny"), "{detail}");
        match ScriptedResponder::from_toml_str("[[items]]\nname = \"é\"\nprice =  \"two\"\n") {
            Err(e) => assert!(
                e.to_string()
                    .starts_with("invalid rule file <toml>, line 3, column 10: "),
                "{e}"
            ),
            other => panic!("{other:?}"),
        }
        // A wrong type.
        let (line, _, detail) = rules_error("[[items]]\nname = \"milk\"\nprice = \"two\"\n");
        assert_eq!(line, Some(3));
        assert!(
            detail.contains("f64") || detail.contains("float"),
            "{detail}"
        );
        // Broken syntax.
        let (line, _, _) = rules_error("fallback = \"x\"\n[[rules]\n");
        assert_eq!(line, Some(2));
        // Semantic errors name the field.
        let cases = [
            (
                "[[rules]]\nreply = \"Hi\"\n",
                "rules[0]",
                "no condition",
            ),
            (
                "[[rules]]\nname = \"greet\"\nany = [\"hi\"]\nreply = \"Hi {name}\"\n",
                "rules[0] (\"greet\").reply",
                "unknown placeholder {name}",
            ),
            (
                "[[rules]]\nany = [\"hi\"]\nreply = [\"Hi\", \" \"]\n",
                "rules[0].reply[1]",
                "is empty",
            ),
            ("[[rules]]\nany = [\"hi\"]\nreply = []\n", "rules[0].reply", "no reply"),
            (
                "[[rules]]\nany = [\"hi\"]\nreply = \"{items}\"\n",
                "rules[0].reply",
                "item = true",
            ),
            (
                "[[rules]]\nany = [\"buy\"]\naction = \"add_items\"\nreply = \"ok\"\n",
                "rules[0].action",
                "item = true",
            ),
            (
                "[[rules]]\nany = [\"bag\"]\nadd = [\"bag\"]\nreply = \"ok\"\n",
                "rules[0].add[0]",
                "not an item",
            ),
            (
                "[[rules]]\nany = [\"?\"]\nreply = \"ok\"\n",
                "rules[0].any[0]",
                "no word",
            ),
            ("[[items]]\nname = \"milk\"\nprice = -1\n", "items[0].price", "not a price"),
            (
                "[[items]]\nname = \"milk\"\nprice = 1.999\n",
                "items[0].price",
                "2 decimals",
            ),
            (
                "[[items]]\nname = \"milk\"\nprice = 1\n[[items]]\nname = \"oat\"\naliases = [\"Milk\"]\nprice = 1\n",
                "items[1]",
                "also names",
            ),
            ("fallback = \"Hi {\"\n", "fallback", "unclosed"),
            ("fallback = \"}\"\n", "fallback", "lone"),
            ("currency = \" \"\n", "currency", "is empty"),
        ];
        for (text, field, detail) in cases {
            let (line, got_field, got_detail) = rules_error(text);
            assert_eq!(line, None, "{text}");
            assert_eq!(got_field.as_deref(), Some(field), "{text}: {got_detail}");
            assert!(got_detail.contains(detail), "{text}: {got_detail}");
        }
        // JSON errors carry the line, without repeating it in the message.
        match ScriptedResponder::from_json_str("{\n  \"rules\": [\n    {\"any\": 3}\n  ]\n}") {
            Err(ResponderError::InvalidRules {
                line,
                column,
                detail,
                ..
            }) => {
                assert_eq!((line, column), (Some(3), Some(13)));
                assert!(!detail.contains("at line"), "{detail}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn rule_files_from_paths() {
        let dir = std::env::temp_dir().join(format!("signbot-rules-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let toml_path = dir.join("shop.toml");
        std::fs::write(&toml_path, SHOP).unwrap();
        let shop = ScriptedResponder::from_path(&toml_path).unwrap();
        assert_eq!(shop.script.items.len(), 2);
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{\"rules\": [}").unwrap();
        match ScriptedResponder::from_path(&bad) {
            Err(e @ ResponderError::InvalidRules { .. }) => {
                assert!(e.to_string().contains("bad.json, line 1"), "{e}")
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            ScriptedResponder::from_path(dir.join("missing.toml")),
            Err(ResponderError::ReadRules { .. })
        ));
        assert!(matches!(
            ScriptedResponder::from_path(dir.join("rules.yaml")),
            Err(ResponderError::InvalidRules { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
