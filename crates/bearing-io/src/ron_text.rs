//! RON texts of the workspace's small files (geometry, case records, claims, table sidecars,
//! sidecar strings): bounded reading, a check that refuses a text that is not RON without
//! quoting it, parse errors with their file, line and column and a sanitised message, and the
//! encoding. The one place where the crates above call `ron` for a file of their own, so the
//! command line depends on no format crate but this one.
//!
//! ```
//! use bearing_io::ron_text::{from_ron_str, to_ron};
//! #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
//! struct Claim { digest: String, cases: usize }
//! let c = Claim { digest: "ab12".into(), cases: 8 };
//! let text = to_ron(&c)?;
//! assert_eq!(text, r#"(digest:"ab12",cases:8)"#);
//! assert_eq!(from_ron_str::<Claim>(&text, "claim.ron".as_ref())?, c);
//! let e = from_ron_str::<Claim>("(digest: 3)", "claim.ron".as_ref()).unwrap_err();
//! assert_eq!(e.to_string(), "claim.ron: line 1, column 9: Expected string");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::input::{read_text_bounded, strip_bom, ReadError, MAX_EXCERPT_CHARS, MAX_TEXT_BYTES};

/// What can go wrong while reading a RON file.
#[derive(Debug, thiserror::Error)]
pub enum RonFileError {
    /// The file cannot be read (missing, not a regular file, too large, not UTF-8).
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The text is not RON or does not have the expected fields and types.
    #[error(transparent)]
    Parse(#[from] RonParseError),
}

/// A RON text that does not parse as the expected value, at a position of a file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: line {line}, column {column}: {message}", .path.display())]
pub struct RonParseError {
    /// The file (or the name the text was read under).
    pub path: PathBuf,
    /// Line, 1-based.
    pub line: usize,
    /// Column, 1-based.
    pub column: usize,
    /// The parser's message, sanitised ([`sanitize_message`]).
    pub message: String,
}

/// A value that cannot be encoded as RON (a map with non-string keys, say).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot encode {what} as RON: {message}")]
pub struct RonEncodeError {
    /// What was encoded (the type's name).
    pub what: &'static str,
    /// The encoder's message.
    pub message: String,
}

/// The position of the first character of a text that is not RON, when it cannot be a RON
/// value: after whitespace and comments it must open with `(`, `#![enable(...)]` or a struct
/// name followed by `(`. `None` when it can. Nothing of the text is quoted (a file given by
/// mistake, say `/etc/shadow`, is not echoed by the caller's error).
pub fn not_ron_at(text: &str) -> Option<(usize, usize)> {
    let mut rest = text.trim_start_matches('\u{feff}');
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.split_once('\n').map_or("", |(_, after)| after);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = r.split_once("*/").map_or("", |(_, after)| after);
        } else {
            break;
        }
    }
    let ident_len = rest
        .char_indices()
        .find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_'))
        .map_or(rest.len(), |(i, _)| i);
    let after = rest[ident_len..].trim_start();
    let ok = rest.starts_with('(')
        || rest.starts_with("#!")
        || (ident_len > 0 && after.starts_with('('));
    if ok {
        return None;
    }
    let consumed = &text[..text.len() - rest.len()];
    let line = consumed.matches('\n').count() + 1;
    let column = consumed
        .rsplit('\n')
        .next()
        .map_or(0, |l| l.chars().count())
        + 1;
    Some((line, column))
}

/// The message of a text [`not_ron_at`] refuses.
pub const NOT_RON_MESSAGE: &str =
    "this is not a RON value: expected `(` (a scenario reads `(name: \"...\", ...)`)";

/// A parser message made safe to print: control characters escaped, every excerpt between
/// backticks or double quotes cut to [`MAX_EXCERPT_CHARS`] characters, the whole message to 240.
pub fn sanitize_message(message: &str) -> String {
    let mut out = String::new();
    let mut quote: Option<char> = None;
    let mut run = 0usize;
    for c in message.chars() {
        if out.chars().count() >= 240 {
            out.push_str("...");
            break;
        }
        match quote {
            Some(q) if c == q => {
                quote = None;
                out.push(c);
            }
            Some(_) => {
                run += 1;
                if run <= MAX_EXCERPT_CHARS {
                    out.extend(c.escape_debug());
                } else if run == MAX_EXCERPT_CHARS + 1 {
                    out.push_str("...");
                }
            }
            None => {
                if c == '`' || c == '"' {
                    quote = Some(c);
                    run = 0;
                    out.push(c);
                } else if c.is_control() {
                    out.extend(c.escape_debug());
                } else {
                    out.push(c);
                }
            }
        }
    }
    out
}

/// A `ron` parse error as a [`RonParseError`] of `path`.
pub fn parse_error(path: &Path, e: &ron::error::SpannedError) -> RonParseError {
    RonParseError {
        path: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: sanitize_message(&e.code.to_string()),
    }
}

/// Parses a RON text read from `path` (a leading byte-order mark is skipped; a text that is not
/// RON is refused without quoting it, see [`not_ron_at`]).
pub fn from_ron_str<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, RonParseError> {
    let text = strip_bom(text);
    if let Some((line, column)) = not_ron_at(text) {
        return Err(RonParseError {
            path: path.to_path_buf(),
            line,
            column,
            message: NOT_RON_MESSAGE.into(),
        });
    }
    ron::from_str(text).map_err(|e| parse_error(path, &e))
}

/// Reads and parses a RON file of at most [`MAX_TEXT_BYTES`] ([`read_text_bounded`], then
/// [`from_ron_str`]).
pub fn read_ron_file<T: DeserializeOwned>(path: &Path) -> Result<T, RonFileError> {
    let text = read_text_bounded(path, MAX_TEXT_BYTES)?;
    Ok(from_ron_str(&text, path)?)
}

/// The compact RON text of a value (what case records and claims hold).
pub fn to_ron<T: Serialize + ?Sized>(value: &T) -> Result<String, RonEncodeError> {
    ron::to_string(value).map_err(|e| encode_error::<T>(&e))
}

/// The pretty RON text of a value (ron's default pretty configuration: what table sidecars
/// hold).
pub fn to_ron_pretty<T: Serialize + ?Sized>(value: &T) -> Result<String, RonEncodeError> {
    ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default())
        .map_err(|e| encode_error::<T>(&e))
}

fn encode_error<T: ?Sized>(e: &ron::Error) -> RonEncodeError {
    RonEncodeError {
        what: std::any::type_name::<T>(),
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts_that_are_not_ron_are_located_not_quoted() {
        assert_eq!(not_ron_at("(a: 1)"), None);
        assert_eq!(not_ron_at("// c\n  Geometry (a: 1)"), None);
        assert_eq!(not_ron_at("#![enable(implicit_some)]\n(a: 1)"), None);
        assert_eq!(not_ron_at("root:x:0:0"), Some((1, 1)));
        assert_eq!(not_ron_at("/* c */\n  [1, 2]"), Some((2, 3)));
        let e = from_ron_str::<(f64,)>("secret:hash", Path::new("f.ron")).unwrap_err();
        assert!(!e.to_string().contains("secret"), "{e}");
        assert_eq!((e.line, e.column), (1, 1));
    }

    #[test]
    fn parser_messages_are_cut_and_escaped() {
        let long = format!("unknown `{}\u{1b}`", "x".repeat(500));
        let s = sanitize_message(&long);
        assert!(
            s.len() < 120 && s.contains("...") && !s.contains('\u{1b}'),
            "{s}"
        );
        assert_eq!(sanitize_message("plain"), "plain");
    }

    #[test]
    fn values_round_trip_through_both_encodings() {
        let v = (1.5f64, "a\"b".to_owned(), vec![1usize, 2]);
        for text in [to_ron(&v).unwrap(), to_ron_pretty(&v).unwrap()] {
            let back: (f64, String, Vec<usize>) = from_ron_str(&text, Path::new("x")).unwrap();
            assert_eq!(back, v);
        }
        assert_eq!(to_ron("a").unwrap(), "\"a\"");
        assert_eq!(to_ron(&0.1f64).unwrap(), "0.1");
    }
}
