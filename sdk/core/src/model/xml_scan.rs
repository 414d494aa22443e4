//! A bounded, iterative pre-scan of URDF text before `urdf-rs` parses it.
//!
//! `urdf-rs` walks the element tree recursively (and its XML tree drops recursively), so a file
//! nesting elements thousands of levels deep overflows the stack and aborts the process. Its XML
//! parser also reports badly nested elements without a position. This scan runs first, in one
//! pass with a stack bounded by [`MAX_NESTING_DEPTH`]: it refuses nesting past the limit with the
//! line and column where it happens, and notes where the first badly nested element is so a
//! parser error can say where.

use crate::limits::MAX_NESTING_DEPTH;

/// A line and column (both from 1; columns count characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Position {
    pub(super) line: usize,
    pub(super) column: usize,
}

impl std::fmt::Display for Position {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

/// The position of byte `offset` of `text`.
pub(super) fn position(text: &str, offset: usize) -> Position {
    let before = &text.as_bytes()[..offset.min(text.len())];
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    // Characters, not bytes: skip UTF-8 continuation bytes.
    let column = 1 + before[line_start..]
        .iter()
        .filter(|&&b| b & 0xC0 != 0x80)
        .count();
    Position { line, column }
}

/// What the scan found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Scan {
    /// Nothing the scan checks is wrong (the parser still checks everything else).
    Fine,
    /// An element opens at `at` more than [`MAX_NESTING_DEPTH`] levels deep.
    TooDeep {
        /// Where the element that goes past the limit starts.
        at: Position,
    },
    /// The first nesting problem (a close tag that does not match, an element never closed, an
    /// unterminated tag or comment), with its position, in words.
    Nesting(String),
}

fn find(bytes: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    bytes
        .get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| from + p)
}

/// The end (index of `>`) of a tag starting at `from`, skipping quoted attribute values.
fn tag_end(bytes: &[u8], from: usize) -> Option<usize> {
    let mut quote = None;
    for (i, &b) in bytes.iter().enumerate().skip(from) {
        match (quote, b) {
            (None, b'"' | b'\'') => quote = Some(b),
            (Some(q), _) if b == q => quote = None,
            (None, b'>') => return Some(i),
            _ => {}
        }
    }
    None
}

/// The end (index of `>`) of a `<!DOCTYPE …>` declaration, skipping its internal subset.
fn declaration_end(bytes: &[u8], from: usize) -> Option<usize> {
    let (mut quote, mut brackets) = (None, 0usize);
    for (i, &b) in bytes.iter().enumerate().skip(from) {
        match (quote, b) {
            (None, b'"' | b'\'') => quote = Some(b),
            (Some(q), _) if b == q => quote = None,
            (None, b'[') => brackets += 1,
            (None, b']') => brackets = brackets.saturating_sub(1),
            (None, b'>') if brackets == 0 => return Some(i),
            _ => {}
        }
    }
    None
}

fn name_at(bytes: &[u8], from: usize) -> &[u8] {
    let end = bytes[from..]
        .iter()
        .position(|&b| b.is_ascii_whitespace() || b == b'>' || b == b'/')
        .map_or(bytes.len(), |p| from + p);
    &bytes[from..end]
}

/// Scans `xml` once: element depth against [`MAX_NESTING_DEPTH`], and where nesting first goes
/// wrong. Memory is bounded by the depth limit; time is linear in the text.
pub(super) fn scan(xml: &str) -> Scan {
    scan_with_limit(xml, MAX_NESTING_DEPTH)
}

fn scan_with_limit(xml: &str, max_depth: usize) -> Scan {
    let bytes = xml.as_bytes();
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    // Open elements: (name, offset of its `<`); never longer than `max_depth`.
    let mut open: Vec<(&[u8], usize)> = Vec::new();
    let mut i = 0;
    while let Some(p) = bytes[i..].iter().position(|&b| b == b'<') {
        let start = i + p;
        let rest = &bytes[start..];
        let unterminated = |what: &str| {
            Scan::Nesting(format!(
                "{what} at {} is never terminated",
                position(xml, start)
            ))
        };
        let end = if rest.starts_with(b"<!--") {
            match find(bytes, start + 4, b"-->") {
                Some(e) => e + 2,
                None => return unterminated("the comment"),
            }
        } else if rest.starts_with(b"<![CDATA[") {
            match find(bytes, start + 9, b"]]>") {
                Some(e) => e + 2,
                None => return unterminated("the CDATA section"),
            }
        } else if rest.starts_with(b"<?") {
            match find(bytes, start + 2, b"?>") {
                Some(e) => e + 1,
                None => return unterminated("the processing instruction"),
            }
        } else if rest.starts_with(b"<!") {
            match declaration_end(bytes, start + 2) {
                Some(e) => e,
                None => return unterminated("the declaration"),
            }
        } else if rest.starts_with(b"</") {
            let name = name_at(bytes, start + 2);
            let Some(e) = tag_end(bytes, start + 2) else {
                return unterminated(&format!("the close tag </{}", text(name)));
            };
            match open.pop() {
                Some((opened, _)) if opened == name => {}
                Some((opened, at)) => {
                    return Scan::Nesting(format!(
                        "</{}> at {} closes <{}> opened at {}",
                        text(name),
                        position(xml, start),
                        text(opened),
                        position(xml, at)
                    ))
                }
                None => {
                    return Scan::Nesting(format!(
                        "</{}> at {} closes no open element",
                        text(name),
                        position(xml, start)
                    ))
                }
            }
            e
        } else {
            let name = name_at(bytes, start + 1);
            let Some(e) = tag_end(bytes, start + 1) else {
                return unterminated(&format!("the tag <{}", text(name)));
            };
            if bytes[e - 1] != b'/' {
                if open.len() >= max_depth {
                    return Scan::TooDeep {
                        at: position(xml, start),
                    };
                }
                open.push((name, start));
            }
            e
        };
        i = end + 1;
    }
    match open.last() {
        Some((name, at)) => Scan::Nesting(format!(
            "<{}> opened at {} is never closed",
            text(name),
            position(xml, *at)
        )),
        None => Scan::Fine,
    }
}

/// `xml` without its `<texture>` elements that have no `filename` attribute (`<texture/>`,
/// `<texture></texture>`), and where each one was. `urdf-rs` refuses them ("missing field
/// `filename`"); the ROS parser ignores them. Borrows `xml` when there is none.
pub(super) fn drop_empty_textures(xml: &str) -> (std::borrow::Cow<'_, str>, Vec<Position>) {
    const OPEN: &[u8] = b"<texture";
    const CLOSE: &[u8] = b"</texture>";
    let bytes = xml.as_bytes();
    let mut cuts: Vec<(usize, usize)> = Vec::new();
    let mut from = 0;
    while let Some(start) = find(bytes, from, OPEN) {
        // Not inside a comment (a comment may well mention `<texture/>`).
        let mut in_comment = None;
        let mut at = from;
        while let Some(comment) = find(&bytes[..start], at, b"<!--") {
            match find(bytes, comment + 4, b"-->") {
                Some(end) if end < start => at = end + 3,
                end => {
                    in_comment = Some(end);
                    break;
                }
            }
        }
        match in_comment {
            Some(Some(end)) => {
                from = end + 3;
                continue;
            }
            Some(None) => break,
            None => {}
        }
        from = start + OPEN.len();
        // The whole name: `<texture` followed by whitespace, `/` or `>`.
        let after = bytes.get(from).copied();
        if !matches!(
            after,
            Some(b'/' | b'>') | Some(b' ' | b'\t' | b'\n' | b'\r')
        ) {
            continue;
        }
        let Some(end) = tag_end(bytes, from) else {
            break;
        };
        let tag = &bytes[from..end];
        let has_filename = tag.windows(b"filename".len()).any(|w| w == b"filename");
        if has_filename {
            continue;
        }
        let stop = if bytes[end - 1] == b'/' {
            end + 1
        } else {
            // `<texture>` … `</texture>` with nothing but whitespace between.
            let body_end = find(bytes, end + 1, CLOSE);
            match body_end {
                Some(c) if bytes[end + 1..c].iter().all(u8::is_ascii_whitespace) => c + CLOSE.len(),
                _ => continue,
            }
        };
        cuts.push((start, stop));
        from = stop;
    }
    if cuts.is_empty() {
        return (std::borrow::Cow::Borrowed(xml), Vec::new());
    }
    let mut out = String::with_capacity(xml.len());
    let mut kept = 0;
    for &(start, stop) in &cuts {
        out.push_str(&xml[kept..start]);
        kept = stop;
    }
    out.push_str(&xml[kept..]);
    let at = cuts
        .iter()
        .map(|&(start, _)| position(xml, start))
        .collect();
    (std::borrow::Cow::Owned(out), at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_count_lines_and_characters() {
        let text = "ab\ncé<x";
        assert_eq!(position(text, 0), Position { line: 1, column: 1 });
        assert_eq!(
            position(text, text.find('<').unwrap()),
            Position { line: 2, column: 3 }
        );
    }

    #[test]
    fn depth_past_the_limit_is_found_where_it_happens() {
        let xml = "<robot>\n<a><a><a></a></a></a></robot>";
        assert_eq!(scan_with_limit(xml, 4), Scan::Fine);
        assert_eq!(
            scan_with_limit(xml, 3),
            Scan::TooDeep {
                at: Position { line: 2, column: 7 }
            }
        );
    }

    #[test]
    fn comments_declarations_and_quoted_brackets_do_not_count_as_elements() {
        let xml = r#"<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY a "b">]>
            <!-- <a><a><a> --><robot name="a>b"><link name='l'/><![CDATA[<a><a>]]></robot>"#;
        assert_eq!(scan_with_limit(xml, 1), Scan::Fine);
    }

    #[test]
    fn empty_textures_are_dropped_and_located() {
        let xml = "<material name=\"m\">\n  <texture/><texture filename=\"a.png\"/><texture>\n  </texture><textures/></material>";
        let (out, at) = drop_empty_textures(xml);
        assert_eq!(
            out,
            "<material name=\"m\">\n  <texture filename=\"a.png\"/><textures/></material>"
        );
        assert_eq!(
            at,
            [
                Position { line: 2, column: 3 },
                Position {
                    line: 2,
                    column: 40
                }
            ]
        );
        let (same, none) = drop_empty_textures("<robot name=\"r\"/>");
        assert!(matches!(same, std::borrow::Cow::Borrowed(_)) && none.is_empty());
        let (same, none) = drop_empty_textures(
            "<!-- a <texture/> --><robot name=\"r\"><!-- <texture/> --></robot>",
        );
        assert!(matches!(same, std::borrow::Cow::Borrowed(_)) && none.is_empty());
    }

    #[test]
    fn badly_nested_elements_are_located() {
        let Scan::Nesting(m) = scan("<robot>\n  <link name=\"arm\">\n</robot>") else {
            panic!()
        };
        assert_eq!(
            m,
            "</robot> at line 3, column 1 closes <link> opened at line 2, column 3"
        );
        let Scan::Nesting(m) = scan("<robot><link name=\"arm\"") else {
            panic!()
        };
        assert!(m.contains("<link") && m.contains("line 1, column 8"), "{m}");
    }
}
