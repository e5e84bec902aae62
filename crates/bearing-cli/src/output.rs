//! Report output: aligned text tables, RON, JSON (written from a [`Node`] tree, no JSON crate),
//! CSV fields.

use std::io::Write;

use anyhow::{Context, Result};
use serde::Serialize;

pub use bearing_io::{csv_field, excerpt};
use bearing_sweep::node::{to_node, Node};

/// A progress bar of `len` steps in the command line's style (`template`: indicatif's, e.g.
/// `"{spinner} sweep [{bar:40}] {pos}/{len} cases, {elapsed} elapsed, eta {eta}"`).
pub fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb
}

/// Writes a report to stdout. A closed pipe (`bearing ... | head`) is not an error.
pub fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to stdout"),
    }
}

/// Pretty RON of a serialisable value.
pub fn ron_pretty<T: Serialize>(value: &T) -> Result<String> {
    let node = to_node(value).map_err(|e| anyhow::anyhow!("cannot encode the report: {e}"))?;
    Ok(node.to_ron_pretty() + "\n")
}

/// JSON of a serialisable value (structs and maps as objects, unit variants as strings,
/// variants with data as `{"Variant": ...}`, `None` and non-finite numbers as `null`).
pub fn json<T: Serialize>(value: &T) -> Result<String> {
    let node = to_node(value).map_err(|e| anyhow::anyhow!("cannot encode the report: {e}"))?;
    let mut s = String::new();
    write_json(&node, &mut s, 0);
    s.push('\n');
    Ok(s)
}

fn json_str(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
}

fn indent(out: &mut String, level: usize) {
    out.push('\n');
    for _ in 0..level {
        out.push_str("  ");
    }
}

fn write_json(node: &Node, out: &mut String, level: usize) {
    match node {
        Node::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        Node::I64(v) => out.push_str(&v.to_string()),
        Node::U64(v) => out.push_str(&v.to_string()),
        Node::F64(v) => {
            if v.is_finite() {
                // `{:?}` keeps a decimal point or exponent, both valid JSON.
                out.push_str(&format!("{v:?}"));
            } else {
                out.push_str("null");
            }
        }
        Node::Char(c) => json_str(&c.to_string(), out),
        Node::Str(s) => json_str(s, out),
        Node::Bytes(b) => {
            let items: Vec<Node> = b.iter().map(|&x| Node::U64(x.into())).collect();
            write_json(&Node::Seq(items), out, level);
        }
        Node::None | Node::Unit | Node::UnitStruct(_) => out.push_str("null"),
        Node::Some(x) | Node::NewtypeStruct(_, x) => write_json(x, out, level),
        Node::Seq(items) | Node::Tuple(items) | Node::TupleStruct(_, items) => {
            write_json_array(items, out, level)
        }
        Node::Map(entries) => write_json_map(entries, out, level),
        Node::Struct(_, fields) => write_fields(fields, out, level),
        Node::UnitVariant(v) => json_str(v, out),
        Node::NewtypeVariant(v, x) => write_json_variant(v, out, |out| write_json(x, out, level)),
        Node::TupleVariant(v, items) => write_json_variant(v, out, |out| {
            write_json(&Node::Seq(items.clone()), out, level)
        }),
        Node::StructVariant(v, fields) => {
            write_json_variant(v, out, |out| write_fields(fields, out, level))
        }
    }
}

/// A JSON array, one item per line; `[]` when empty.
fn write_json_array(items: &[Node], out: &mut String, level: usize) {
    if items.is_empty() {
        out.push_str("[]");
        return;
    }
    out.push('[');
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        indent(out, level + 1);
        write_json(item, out, level + 1);
    }
    indent(out, level);
    out.push(']');
}

/// A JSON object from a map; a key that is not a string is written as its RON text.
fn write_json_map(entries: &[(Node, Node)], out: &mut String, level: usize) {
    out.push('{');
    for (i, (k, v)) in entries.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        indent(out, level + 1);
        match k {
            Node::Str(s) => json_str(s, out),
            other => json_str(&other.to_ron(), out),
        }
        out.push_str(": ");
        write_json(v, out, level + 1);
    }
    if !entries.is_empty() {
        indent(out, level);
    }
    out.push('}');
}

/// An enum variant with data, externally tagged: `{"Variant": <body>}`.
fn write_json_variant(variant: &str, out: &mut String, body: impl FnOnce(&mut String)) {
    out.push('{');
    json_str(variant, out);
    out.push_str(": ");
    body(out);
    out.push('}');
}

fn write_fields(fields: &[(&'static str, Node)], out: &mut String, level: usize) {
    out.push('{');
    for (i, (k, v)) in fields.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        indent(out, level + 1);
        json_str(k, out);
        out.push_str(": ");
        write_json(v, out, level + 1);
    }
    if !fields.is_empty() {
        indent(out, level);
    }
    out.push('}');
}

/// An aligned text table; `right[i]` right-aligns column i (numbers).
pub fn text_table(header: &[&str], rows: &[Vec<String>], right: &[bool]) -> String {
    let n = header.len();
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for row in rows {
        for (i, cell) in row.iter().enumerate().take(n) {
            width[i] = width[i].max(cell.chars().count());
        }
    }
    let mut s = String::new();
    let line = |cells: &[String], s: &mut String| {
        let mut l = String::new();
        for (i, cell) in cells.iter().enumerate().take(n) {
            if i > 0 {
                l.push_str("  ");
            }
            let pad = width[i].saturating_sub(cell.chars().count());
            if right.get(i).copied().unwrap_or(false) {
                l.push_str(&" ".repeat(pad));
                l.push_str(cell);
            } else {
                l.push_str(cell);
                l.push_str(&" ".repeat(pad));
            }
        }
        s.push_str(l.trim_end());
        s.push('\n');
    };
    let head: Vec<String> = header.iter().map(|h| (*h).to_owned()).collect();
    line(&head, &mut s);
    let rule: Vec<String> = width.iter().map(|w| "-".repeat(*w)).collect();
    line(&rule, &mut s);
    for row in rows {
        line(row, &mut s);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct R {
        a: f64,
        b: Option<f64>,
        c: Vec<&'static str>,
        d: E,
        e: f64,
    }
    #[derive(Serialize)]
    enum E {
        X,
    }

    #[test]
    fn json_is_well_formed() {
        let s = json(&R {
            a: 1.5,
            b: None,
            c: vec!["x\"y"],
            d: E::X,
            e: f64::NAN,
        })
        .unwrap();
        let compact: String = s.split_whitespace().collect();
        assert_eq!(
            compact,
            r#"{"a":1.5,"b":null,"c":["x\"y"],"d":"X","e":null}"#
        );
    }
}
