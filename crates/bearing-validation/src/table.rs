//! Tables of results: Markdown, HTML and CSV renderings of one header + rows.

use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// A table with a header row.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Table {
    /// File stem, e.g. `table2`.
    pub id: String,
    /// Title shown above the table.
    pub title: String,
    /// Column names.
    pub header: Vec<String>,
    /// Rows (each the length of `header`).
    pub rows: Vec<Vec<String>>,
}

/// Escapes `|` for Markdown cells.
fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Escapes text for HTML.
pub fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Table {
    /// A new empty table.
    pub fn new(id: impl Into<String>, title: impl Into<String>, header: &[&str]) -> Self {
        Self {
            id: id.into(),
            title: title.into(),
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }
    /// Appends a row.
    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(row);
    }
    /// GitHub-flavoured Markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "| {} |",
            self.header
                .iter()
                .map(|h| md_cell(h))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(s, "|{}", "---|".repeat(self.header.len()));
        for r in &self.rows {
            let _ = writeln!(
                s,
                "| {} |",
                r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
            );
        }
        s
    }
    /// An HTML `<table>`; cells whose text is "holds"/"does not hold" get a class for colouring.
    pub fn to_html(&self) -> String {
        let mut s = String::from("<table>\n<thead><tr>");
        for h in &self.header {
            let _ = write!(s, "<th>{}</th>", html_escape(h));
        }
        s.push_str("</tr></thead>\n<tbody>\n");
        for r in &self.rows {
            s.push_str("<tr>");
            for c in r {
                let class = if c == "holds" {
                    " class=\"holds\""
                } else if c == "does not hold" {
                    " class=\"fails\""
                } else if c.starts_with("not evaluated") {
                    " class=\"noeval\""
                } else {
                    ""
                };
                let _ = write!(s, "<td{class}>{}</td>", html_escape(c));
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</tbody></table>\n");
        s
    }
    /// CSV.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let line = |v: &[String]| {
            v.iter()
                .map(|c| crate::io::csv_field(c))
                .collect::<Vec<_>>()
                .join(",")
        };
        let _ = writeln!(s, "{}", line(&self.header));
        for r in &self.rows {
            let _ = writeln!(s, "{}", line(r));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn renders_all_formats() {
        let mut t = Table::new("t", "T", &["a", "b|c"]);
        t.push(vec!["1,5".into(), "holds".into()]);
        assert_eq!(
            t.to_markdown(),
            "| a | b\\|c |\n|---|---|\n| 1,5 | holds |\n"
        );
        assert!(t.to_html().contains("<td class=\"holds\">holds</td>"));
        assert_eq!(t.to_csv(), "a,b|c\n\"1,5\",holds\n");
    }
}
