//! A strict JSON reader into [`serde_json::Value`] whose numbers are exact.
//!
//! serde_json without its `float_roundtrip` feature (not enabled in this workspace) may read a
//! 17-digit number 1 ulp off; here every number is parsed by `f64::from_str`, which rounds
//! correctly, so a file written with shortest round-trip formatting reads back bit for bit.

use serde_json::{Map, Number, Value};

/// Where and why the text is not JSON.
#[derive(Debug)]
pub(crate) struct JsonError {
    pub(crate) line: usize,
    pub(crate) column: usize,
    pub(crate) message: String,
    /// The text ended early (truncated).
    pub(crate) eof: bool,
}

const MAX_DEPTH: usize = 128;

/// Parses one JSON value (surrounding whitespace allowed).
pub(crate) fn parse(text: &str) -> Result<Value, JsonError> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    let v = p.value(0)?;
    p.ws();
    if p.i < p.s.len() {
        return Err(p.err("trailing characters after the JSON value"));
    }
    Ok(v)
}

/// The value of member `key` of the object `text` holds, read without parsing what follows the
/// member (a large file whose key comes first is not parsed whole); `None` when the object has no
/// such member. An error when the text up to there is not JSON or does not hold an object.
pub(crate) fn top_level_member(text: &str, key: &str) -> Result<Option<Value>, JsonError> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    p.expect(b'{')?;
    let mut found = None;
    p.members(0, |k, v| {
        let hit = k == key;
        if hit {
            found = Some(v);
        }
        hit
    })?;
    Ok(found)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn err(&self, message: impl Into<String>) -> JsonError {
        let at = self.i.min(self.s.len());
        let before = &self.s[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        JsonError {
            line,
            column: String::from_utf8_lossy(&before[start..]).chars().count() + 1,
            message: message.into(),
            eof: self.i >= self.s.len(),
        }
    }

    fn ws(&mut self) {
        while matches!(self.s.get(self.i), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.i += 1;
        }
    }

    fn expect(&mut self, b: u8) -> Result<(), JsonError> {
        self.ws();
        if self.s.get(self.i) == Some(&b) {
            self.i += 1;
            Ok(())
        } else {
            Err(self.err(format!("expected `{}`", b as char)))
        }
    }

    fn value(&mut self, depth: usize) -> Result<Value, JsonError> {
        if depth > MAX_DEPTH {
            return Err(self.err("nested too deeply"));
        }
        self.ws();
        let Some(&b) = self.s.get(self.i) else {
            return Err(self.err("expected a value"));
        };
        match b {
            b'{' => {
                self.i += 1;
                let mut map = Map::new();
                self.members(depth, |k, v| {
                    map.insert(k, v);
                    false
                })?;
                Ok(Value::Object(map))
            }
            b'[' => {
                self.i += 1;
                let mut items = Vec::new();
                self.ws();
                if self.s.get(self.i) == Some(&b']') {
                    self.i += 1;
                    return Ok(Value::Array(items));
                }
                loop {
                    items.push(self.value(depth + 1)?);
                    self.ws();
                    match self.s.get(self.i) {
                        Some(b',') => self.i += 1,
                        Some(b']') => {
                            self.i += 1;
                            return Ok(Value::Array(items));
                        }
                        _ => return Err(self.err("expected `,` or `]`")),
                    }
                }
            }
            b'"' => self.string().map(Value::String),
            b'-' | b'0'..=b'9' => self.number(),
            _ => {
                for (word, v) in [
                    ("true", Value::Bool(true)),
                    ("false", Value::Bool(false)),
                    ("null", Value::Null),
                ] {
                    if self.s[self.i..].starts_with(word.as_bytes()) {
                        self.i += word.len();
                        return Ok(v);
                    }
                }
                let rest = &self.s[self.i..];
                if [&b"NaN"[..], b"Infinity", b"-Infinity"]
                    .iter()
                    .any(|w| rest.starts_with(w))
                {
                    return Err(self
                        .err("NaN/Infinity is not JSON (signbot files hold only finite numbers)"));
                }
                Err(self.err("expected a value"))
            }
        }
    }

    /// The members of an object whose `{` has been read, each handed to `member` as it is
    /// parsed, up to the closing `}`, or until `member` returns true (the rest is not read).
    fn members(
        &mut self,
        depth: usize,
        mut member: impl FnMut(String, Value) -> bool,
    ) -> Result<(), JsonError> {
        self.ws();
        if self.s.get(self.i) == Some(&b'}') {
            self.i += 1;
            return Ok(());
        }
        loop {
            self.ws();
            if self.s.get(self.i) != Some(&b'"') {
                return Err(self.err("expected a string key"));
            }
            let k = self.string()?;
            self.expect(b':')?;
            let v = self.value(depth + 1)?;
            if member(k, v) {
                return Ok(());
            }
            self.ws();
            match self.s.get(self.i) {
                Some(b',') => self.i += 1,
                Some(b'}') => {
                    self.i += 1;
                    return Ok(());
                }
                _ => return Err(self.err("expected `,` or `}`")),
            }
        }
    }

    fn number(&mut self) -> Result<Value, JsonError> {
        let start = self.i;
        let digits = |p: &mut Self| {
            let s = p.i;
            while matches!(p.s.get(p.i), Some(b'0'..=b'9')) {
                p.i += 1;
            }
            p.i - s
        };
        if self.s.get(self.i) == Some(&b'-') {
            self.i += 1;
            if self.s[self.i..].starts_with(b"Infinity") {
                return Err(
                    self.err("NaN/Infinity is not JSON (signbot files hold only finite numbers)")
                );
            }
        }
        let int_start = self.i;
        if digits(self) == 0 {
            return Err(self.err("expected digits"));
        }
        if self.s[int_start] == b'0' && self.i - int_start > 1 {
            return Err(self.err("leading zero"));
        }
        let mut integer = true;
        if self.s.get(self.i) == Some(&b'.') {
            self.i += 1;
            integer = false;
            if digits(self) == 0 {
                return Err(self.err("expected digits after `.`"));
            }
        }
        if matches!(self.s.get(self.i), Some(b'e' | b'E')) {
            self.i += 1;
            integer = false;
            if matches!(self.s.get(self.i), Some(b'+' | b'-')) {
                self.i += 1;
            }
            if digits(self) == 0 {
                return Err(self.err("expected exponent digits"));
            }
        }
        // ASCII by construction.
        let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
        if integer {
            if let Ok(u) = text.parse::<u64>() {
                return Ok(Value::Number(u.into()));
            }
            if let Ok(i) = text.parse::<i64>() {
                return Ok(Value::Number(i.into()));
            }
        }
        let x: f64 = text.parse().map_err(|_| self.err("bad number"))?;
        Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| self.err(format!("number {text} is out of the f64 range")))
    }

    fn hex4(&mut self) -> Result<u32, JsonError> {
        let h = self
            .s
            .get(self.i..self.i + 4)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .ok_or_else(|| self.err("bad \\u escape"))?;
        self.i += 4;
        Ok(h)
    }

    fn string(&mut self) -> Result<String, JsonError> {
        self.i += 1; // the opening quote
        let mut out = Vec::new();
        loop {
            let Some(&b) = self.s.get(self.i) else {
                return Err(self.err("unterminated string"));
            };
            self.i += 1;
            match b {
                b'"' => break,
                b'\\' => {
                    let Some(&e) = self.s.get(self.i) else {
                        return Err(self.err("unterminated string"));
                    };
                    self.i += 1;
                    let c = match e {
                        b'"' => '"',
                        b'\\' => '\\',
                        b'/' => '/',
                        b'b' => '\u{8}',
                        b'f' => '\u{c}',
                        b'n' => '\n',
                        b'r' => '\r',
                        b't' => '\t',
                        b'u' => {
                            let hi = self.hex4()?;
                            let code = if (0xD800..0xDC00).contains(&hi)
                                && self.s[self.i..].starts_with(b"\\u")
                            {
                                self.i += 2;
                                let lo = self.hex4()?;
                                if !(0xDC00..0xE000).contains(&lo) {
                                    return Err(self.err("bad surrogate pair"));
                                }
                                0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00)
                            } else {
                                hi
                            };
                            char::from_u32(code).unwrap_or(char::REPLACEMENT_CHARACTER)
                        }
                        _ => return Err(self.err("bad escape")),
                    };
                    let mut buf = [0; 4];
                    out.extend_from_slice(c.encode_utf8(&mut buf).as_bytes());
                }
                0..=0x1F => return Err(self.err("control character in a string")),
                b => out.push(b),
            }
        }
        // The input is a &str and escapes add whole characters: always UTF-8.
        String::from_utf8(out).map_err(|_| self.err("invalid UTF-8 in a string"))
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
        assert_eq!(top_level_member("{}", "a").unwrap(), None);
    }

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
        assert!(e.message.contains("NaN"));
        assert!(parse("[1, 2").unwrap_err().eof);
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
        assert!(parse(&"[".repeat(10_000)).is_err());
    }
}
