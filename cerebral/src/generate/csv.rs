//! One line of the dictionaries' `index.csv` (RFC 4180 quoting).

/// The fields of one CSV line (quoted fields may hold commas, `""` inside quotes is a quote),
/// untrimmed, and whether every quote was closed.
pub(crate) fn split_fields(line: &str) -> (Vec<String>, bool) {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    (out, !quoted)
}

/// The fields of one CSV line; `None` for an unterminated quote.
pub(crate) fn split_csv(line: &str) -> Option<Vec<String>> {
    let (fields, closed) = split_fields(line);
    closed.then_some(fields)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_and_quotes() {
        assert_eq!(
            split_csv(r#"a,"b, c",,"say ""hi""""#).unwrap(),
            ["a", "b, c", "", r#"say "hi""#]
        );
        assert!(split_csv(r#"a,"b"#).is_none());
        assert_eq!(
            split_fields(r#"a,"b"#),
            (vec!["a".into(), "b".into()], false)
        );
    }
}
