//! The `.npy` format (versions 1.0, 2.0, 3.0): magic, header length, a Python-literal dict with
//! `descr`, `fortran_order` and `shape`, then the raw items.

use std::path::Path;

use super::array::{numel, Dtype, RawArray};
use super::bytes::Cursor;
use super::MotionError;

const MAGIC: &[u8] = b"\x93NUMPY";

/// Parses one `.npy` file (`key` names it in errors). Object arrays (pickled items) and
/// structured dtypes are refused; byte order and Fortran order are kept in the [`RawArray`].
pub(crate) fn parse(bytes: &[u8], file: &Path, key: &str) -> Result<RawArray, MotionError> {
    let what = |s: &str| format!("`{key}` (npy {s})");
    let mut c = Cursor::new(bytes, file);
    if c.take(6, &what("magic"))? != MAGIC {
        return Err(MotionError::malformed(
            file,
            what("magic"),
            "not an .npy array",
        ));
    }
    let major = c.u8(&what("version"))?;
    let minor = c.u8(&what("version"))?;
    let header_len = match major {
        1 => c.u16(&what("header length"))? as usize,
        2 | 3 => c.u32(&what("header length"))? as usize,
        _ => {
            return Err(MotionError::UnsupportedVersion {
                file: file.to_path_buf(),
                format: format!("npy (`{key}`)"),
                version: format!("{major}.{minor}"),
            })
        }
    };
    let header = c.take(header_len, &what("header"))?;
    let bad = |detail: String| MotionError::malformed(file, what("header"), detail);
    // Versions 1 and 2 are latin-1, version 3 UTF-8; the keys we read are ASCII either way.
    let text: String = if major == 3 {
        String::from_utf8_lossy(header).into_owned()
    } else {
        header.iter().map(|&b| b as char).collect()
    };
    let dict = match literal(&text).map_err(bad)? {
        Lit::Dict(d) => d,
        _ => return Err(bad("the header is not a dict".into())),
    };
    let get = |k: &str| {
        dict.iter()
            .find(|(key, _)| matches!(key, Lit::Str(s) if s == k))
            .map(|(_, v)| v)
    };
    let descr = match get("descr") {
        Some(Lit::Str(s)) => s.clone(),
        Some(Lit::Seq(_)) => {
            return Err(MotionError::dtype(
                file,
                key,
                "a plain numeric dtype",
                "a structured dtype",
            ))
        }
        _ => return Err(bad("no `descr` string".into())),
    };
    let fortran = match get("fortran_order") {
        Some(Lit::Bool(b)) => *b,
        _ => return Err(bad("no `fortran_order` bool".into())),
    };
    let shape: Vec<usize> = match get("shape") {
        Some(Lit::Seq(items)) => items
            .iter()
            .map(|i| match i {
                Lit::Int(n) => usize::try_from(*n).ok(),
                _ => None,
            })
            .collect::<Option<_>>()
            .ok_or_else(|| bad("`shape` is not a tuple of non-negative ints".into()))?,
        _ => return Err(bad("no `shape` tuple".into())),
    };
    let dtype = Dtype::parse(&descr)
        .ok_or_else(|| MotionError::dtype(file, key, "a numpy dtype", descr.clone()))?;
    if dtype.is_object() {
        return Err(MotionError::dtype(
            file,
            key,
            "a numeric dtype",
            "object (pickled Python objects)",
        ));
    }
    let n = numel(&shape)
        .and_then(|n| n.checked_mul(dtype.size))
        .ok_or_else(|| bad(format!("shape {shape:?} overflows")))?;
    let data = c.take(n, &format!("`{key}` data ({shape:?} of {descr})"))?;
    if c.remaining() != 0 {
        return Err(MotionError::malformed(
            file,
            format!("`{key}`"),
            format!("{} bytes after the {shape:?} array", c.remaining()),
        ));
    }
    RawArray::new(dtype, shape, fortran, data.to_vec()).map_err(bad)
}

/// A Python literal, as far as npy headers use them.
#[derive(Debug, Clone, PartialEq)]
enum Lit {
    Str(String),
    Int(i128),
    Bool(bool),
    None,
    Seq(Vec<Lit>),
    Dict(Vec<(Lit, Lit)>),
}

/// Parses a Python literal (dict, tuple, list, str, int, True/False/None).
fn literal(text: &str) -> Result<Lit, String> {
    let mut p = LitParser {
        s: text.as_bytes(),
        i: 0,
    };
    let v = p.value(0)?;
    p.ws();
    if p.i != p.s.len() && p.s[p.i..].iter().any(|&b| b != b'\n' && b != b' ') {
        return Err(format!("unexpected text at byte {}", p.i));
    }
    Ok(v)
}

struct LitParser<'a> {
    s: &'a [u8],
    i: usize,
}

impl LitParser<'_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn value(&mut self, depth: usize) -> Result<Lit, String> {
        if depth > 32 {
            return Err("nested too deeply".into());
        }
        self.ws();
        let at = self.i;
        match self.peek().ok_or("unexpected end")? {
            b'{' => {
                self.i += 1;
                let mut items = Vec::new();
                loop {
                    self.ws();
                    if self.peek() == Some(b'}') {
                        self.i += 1;
                        return Ok(Lit::Dict(items));
                    }
                    let k = self.value(depth + 1)?;
                    self.ws();
                    if self.peek() != Some(b':') {
                        return Err(format!("expected `:` at byte {}", self.i));
                    }
                    self.i += 1;
                    let v = self.value(depth + 1)?;
                    items.push((k, v));
                    self.sep(b'}')?;
                }
            }
            open @ (b'(' | b'[') => {
                let close = if open == b'(' { b')' } else { b']' };
                self.i += 1;
                let mut items = Vec::new();
                loop {
                    self.ws();
                    if self.peek() == Some(close) {
                        self.i += 1;
                        return Ok(Lit::Seq(items));
                    }
                    items.push(self.value(depth + 1)?);
                    self.sep(close)?;
                }
            }
            q @ (b'\'' | b'"') => {
                self.i += 1;
                let mut out = Vec::new();
                loop {
                    let b = self.peek().ok_or("unterminated string")?;
                    self.i += 1;
                    match b {
                        b'\\' => {
                            let e = self.peek().ok_or("unterminated string")?;
                            self.i += 1;
                            out.push(match e {
                                b'n' => b'\n',
                                b't' => b'\t',
                                other => other,
                            });
                        }
                        b if b == q => break,
                        b => out.push(b),
                    }
                }
                Ok(Lit::Str(String::from_utf8_lossy(&out).into_owned()))
            }
            b'-' | b'0'..=b'9' => {
                self.i += 1;
                while matches!(self.peek(), Some(b'0'..=b'9')) {
                    self.i += 1;
                }
                let digits = std::str::from_utf8(&self.s[at..self.i]).unwrap_or("");
                // Python 2 wrote longs as `3L`.
                if matches!(self.peek(), Some(b'L' | b'l')) {
                    self.i += 1;
                }
                digits
                    .parse()
                    .map(Lit::Int)
                    .map_err(|_| format!("bad integer at byte {at}"))
            }
            _ => {
                for (word, v) in [
                    ("True", Lit::Bool(true)),
                    ("False", Lit::Bool(false)),
                    ("None", Lit::None),
                ] {
                    if self.s[self.i..].starts_with(word.as_bytes()) {
                        self.i += word.len();
                        return Ok(v);
                    }
                }
                Err(format!("unexpected character at byte {at}"))
            }
        }
    }

    /// After an item: a comma, or the closing bracket (left for the caller).
    fn sep(&mut self, close: u8) -> Result<(), String> {
        self.ws();
        match self.peek() {
            Some(b',') => {
                self.i += 1;
                Ok(())
            }
            Some(c) if c == close => Ok(()),
            _ => Err(format!(
                "expected `,` or `{}` at byte {}",
                close as char, self.i
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(header: &str, data: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn headers_parse() {
        let f = Path::new("t.npy");
        let data: Vec<u8> = [1.5f64, -2.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let a = parse(
            &npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }\n",
                &data,
            ),
            f,
            "x",
        )
        .unwrap();
        assert_eq!(a.to_f64().unwrap(), vec![1.5, -2.0]);
        let a = parse(
            &npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (1L, 2L)}",
                &data,
            ),
            f,
            "x",
        )
        .unwrap();
        assert_eq!(a.shape, vec![1, 2]);
        let scalar = parse(
            &npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': ()}",
                &data[..8],
            ),
            f,
            "x",
        )
        .unwrap();
        assert_eq!(scalar.to_f64().unwrap(), vec![1.5]);
    }

    #[test]
    fn bad_headers_are_errors() {
        let f = Path::new("t.npy");
        let h = "{'descr': '<f8', 'fortran_order': False, 'shape': (3,)}";
        assert!(matches!(
            parse(&npy(h, &[0; 16]), f, "x"),
            Err(MotionError::Truncated { .. })
        ));
        assert!(matches!(
            parse(&npy(h, &[0; 32]), f, "x"),
            Err(MotionError::Malformed { .. })
        ));
        let obj = "{'descr': '|O', 'fortran_order': False, 'shape': (3,)}";
        assert!(matches!(
            parse(&npy(obj, &[0; 24]), f, "x"),
            Err(MotionError::Dtype { .. })
        ));
        for h in [
            "{'descr': '<f8', 'shape': (3,)}",
            "{'descr': '<f8', 'fortran_order': False, 'shape': (-3,)}",
            "{'descr': '<f8', 'fortran_order': False, 'shape': (3,)",
            "{'descr' '<f8'}",
            "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
            "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999999,)}",
        ] {
            assert!(parse(&npy(h, &[0; 24]), f, "x").is_err(), "{h}");
        }
    }

    #[test]
    fn mutated_headers_never_panic() {
        let f = Path::new("t.npy");
        let h = "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }";
        let good = npy(h, &[0; 24]);
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..20_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let mut m = good.clone();
            let at = (seed as usize) % m.len();
            m[at] = (seed >> 32) as u8;
            if seed & 0x100 != 0 {
                m.truncate((seed >> 40) as usize % (m.len() + 1));
            }
            let _ = parse(&m, f, "x");
        }
    }
}
