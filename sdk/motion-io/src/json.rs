//! JSON text into [`serde_json::Value`], with errors that say where.
//!
//! serde_json parses; the workspace turns on its `float_roundtrip` feature, so every number is
//! rounded correctly and a file written with shortest round-trip formatting reads back bit for
//! bit. Nesting deeper than serde_json's recursion limit (128) is an error, not a stack overflow.

use std::fmt;

use serde::de::{self, Deserializer as _, MapAccess, Visitor};
use serde_json::error::Category;
use serde_json::Value;

/// serde_json's recursion limit: nesting deeper is refused (well within
/// [`signbot_core::limits::MAX_NESTING_DEPTH`]).
const JSON_DEPTH: usize = 128;

/// Where and why the text is not JSON.
#[derive(Debug)]
pub(crate) struct JsonError {
    pub(crate) line: usize,
    /// In characters, from 1.
    pub(crate) column: usize,
    pub(crate) message: String,
    /// The text ended early (truncated).
    pub(crate) eof: bool,
}

impl JsonError {
    fn new(text: &str, e: &serde_json::Error) -> Self {
        let full = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let mut message = full.strip_suffix(&suffix).unwrap_or(&full).to_owned();
        // serde_json counts columns in bytes: the byte it stopped at is column c of line l
        // (column 0: just after the newline ending line l − 1, reported here as that newline
        // unless the text ends there).
        let bytes = text.as_bytes();
        let line_start = |line: usize| match line {
            0 | 1 => 0,
            _ => bytes
                .iter()
                .enumerate()
                .filter(|&(_, &b)| b == b'\n')
                .nth(line - 2)
                .map_or(bytes.len(), |(i, _)| i + 1),
        };
        let (line, start, at) = match (e.line(), e.column()) {
            (l, 0) if l > 1 && line_start(l) < bytes.len() => {
                (l - 1, line_start(l - 1), line_start(l) - 1)
            }
            (l, c) => (l, line_start(l), line_start(l) + c.saturating_sub(1)),
        };
        let at = at.min(bytes.len());
        let column = bytes[start.min(at)..at]
            .iter()
            .filter(|&&b| b & 0xC0 != 0x80)
            .count()
            + 1;
        if [&b"NaN"[..], b"Infinity", b"-Infinity"]
            .iter()
            .any(|w| bytes[at..].starts_with(w))
        {
            message = "NaN/Infinity is not JSON (signbot files hold only finite numbers)".into();
        }
        if message == "recursion limit exceeded" {
            message = format!(
                "arrays and objects nested more than {JSON_DEPTH} deep (the JSON reader's limit; \
                 signbot's files nest at most 3 deep)"
            );
        }
        Self {
            line,
            column,
            message,
            eof: e.classify() == Category::Eof,
        }
    }
}

/// Parses one JSON value (surrounding whitespace allowed).
pub(crate) fn parse(text: &str) -> Result<Value, JsonError> {
    serde_json::from_str(text).map_err(|e| JsonError::new(text, &e))
}

/// The value of member `key` of the object `text` holds, read without parsing what follows the
/// member (a large file whose key comes first is not parsed whole); `None` when the object has no
/// such member. An error when the text up to there is not JSON or does not hold an object.
pub(crate) fn top_level_member(text: &str, key: &str) -> Result<Option<Value>, JsonError> {
    let mut found = None;
    let member = Member {
        key,
        found: &mut found,
    };
    match serde_json::Deserializer::from_str(text).deserialize_map(member) {
        Ok(()) => Ok(None),
        // The visitor stops serde_json at the member by failing.
        Err(_) if found.is_some() => Ok(found),
        Err(e) => Err(JsonError::new(text, &e)),
    }
}

/// Reads an object's members up to `key`, whose value it keeps.
struct Member<'a> {
    key: &'a str,
    found: &'a mut Option<Value>,
}

impl<'de> Visitor<'de> for Member<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON object")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(k) = map.next_key::<String>()? {
            // Parsed whole, as `parse` would, so that the same texts are refused.
            let v = map.next_value::<Value>()?;
            if k == self.key {
                *self.found = Some(v);
                return Err(de::Error::custom("found"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_like_serde_json() {
        let text = r#" {"a": [1, -2, 3.5e-3, 0.0, 1E2, true, null], "b\u00e9\ud83d\ude00": "x\"\n", "c": {}} "#;
        let ours = parse(text).unwrap();
        let theirs: Value = serde_json::from_str(text).unwrap();
        assert_eq!(ours, theirs);
    }

    #[test]
    fn one_member_is_read_without_the_rest() {
        let text = r#" {"format": "x", "q": [1, NaN, "#;
        assert_eq!(
            top_level_member(text, "format").unwrap(),
            Some(Value::from("x"))
        );
        assert!(top_level_member(text, "q").is_err(), "NaN is no JSON");
        let text = r#"{"a": {"format": 1}, "b": [2]}"#;
        assert_eq!(
            top_level_member(text, "format").unwrap(),
            None,
            "top level only"
        );
        assert_eq!(
            top_level_member(text, "b").unwrap(),
            Some(serde_json::json!([2]))
        );
        assert!(top_level_member("[1]", "a").is_err());
        assert!(top_level_member("", "a").unwrap_err().eof);
        assert_eq!(top_level_member("{}", "a").unwrap(), None);
    }

    /// Guards the workspace's `float_roundtrip` feature of serde_json: without it a 17-digit
    /// number may read 1 ulp off.
    #[test]
    fn floats_round_trip_exactly() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..20_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let x = f64::from_bits(seed);
            if !x.is_finite() {
                continue;
            }
            let text = serde_json::to_string(&x).unwrap();
            let back = parse(&text).unwrap().as_f64().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{text}");
        }
    }

    #[test]
    fn errors_have_positions() {
        let e = parse("{\n  \"a\": [1, NaN]\n}").unwrap_err();
        assert_eq!((e.line, e.column), (2, 12));
        assert!(e.message.contains("NaN"), "{}", e.message);
        // Columns count characters.
        let e = parse("{\"é\": -Infinity}").unwrap_err();
        assert_eq!((e.line, e.column), (1, 8), "at the `I`");
        assert!(e.message.contains("NaN/Infinity"), "{}", e.message);
        let e = parse("[1, 2").unwrap_err();
        assert!(e.eof && !e.message.contains(" at line "), "{}", e.message);
        for bad in [
            "",
            "01",
            "1.",
            "-",
            "[1,]",
            "{\"a\" 1}",
            "\"\\x\"",
            "1e999",
            "[] []",
            "{1: 2}",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        // A number cut by a newline: at the end of its line.
        let e = parse("[1,\n-\n2]").unwrap_err();
        assert_eq!((e.line, e.column), (2, 2));
        assert!(parse(&"[".repeat(10_000)).is_err());
        assert!(top_level_member(&format!("{{\"a\": {}", "[".repeat(10_000)), "b").is_err());
    }
}
