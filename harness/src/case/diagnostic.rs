//! What is wrong with a case file, and where: each problem with its file,
//! line, column and dotted field, located in the TOML text.

use std::fmt::{self, Write as _};

/// One problem found in a case file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// File name (or `profile NAME`).
    pub file: String,
    /// Line, 1-based (0 if unknown).
    pub line: usize,
    /// Column, 1-based (0 if unknown).
    pub column: usize,
    /// Dotted field path, e.g. `contact.normal.stiffness`.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            // Not from a file's text (a CLI flag, a case built in code).
            write!(f, "{}: ", self.file)?;
        } else {
            write!(f, "{}:{}:{}: ", self.file, self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, "field `{}`: ", self.field)?;
        }
        write!(f, "{}", self.message)
    }
}

/// A case file that could not be read or is invalid.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("cannot read case file {file}: {source}")]
    Io {
        /// Path.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// One or more problems in the file.
    #[error("{}", .0.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Diagnostic>),
}

impl CaseError {
    /// The diagnostics (empty for I/O errors).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            CaseError::Invalid(d) => d,
            CaseError::Io { .. } => &[],
        }
    }
}

/// A path segment into the TOML document.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Seg {
    Key(String),
    Index(usize),
}

pub(super) fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => {
                let _ = write!(s, "[{i}]");
            }
        }
    }
    s
}

/// Locates fields of the source text for diagnostics.
pub(super) struct Locator<'a> {
    pub(super) file: &'a str,
    text: &'a str,
    doc: Option<toml_edit::ImDocument<&'a str>>,
}

impl<'a> Locator<'a> {
    pub(super) fn new(file: &'a str, text: &'a str) -> Self {
        Locator {
            file,
            text,
            doc: toml_edit::ImDocument::parse(text).ok(),
        }
    }

    pub(super) fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rfind('\n').map(|p| offset - p).unwrap_or(offset + 1);
        (line, col)
    }

    /// Span of the deepest existing item along `path`: the value itself when
    /// the whole path exists, else the key of the deepest table found.
    pub(super) fn span(&self, path: &[Seg]) -> Option<std::ops::Range<usize>> {
        let doc = self.doc.as_ref()?;
        walk(doc.as_item(), path, None)
    }

    pub(super) fn diag(&self, path: &[Seg], message: impl Into<String>) -> Diagnostic {
        let (line, column) = self
            .span(path)
            .map(|s| self.line_col(s.start))
            .unwrap_or((0, 0));
        Diagnostic {
            file: self.file.to_string(),
            line,
            column,
            field: path_string(path),
            message: message.into(),
        }
    }
}

fn walk(
    item: &toml_edit::Item,
    path: &[Seg],
    best: Option<std::ops::Range<usize>>,
) -> Option<std::ops::Range<usize>> {
    let Some((seg, rest)) = path.split_first() else {
        return item.span().filter(|_| item.is_value()).or(best);
    };
    match seg {
        Seg::Key(k) => {
            let Some((key, it)) = item.as_table_like().and_then(|t| t.get_key_value(k)) else {
                return best;
            };
            walk(it, rest, key.span().or(best))
        }
        Seg::Index(i) => match item {
            toml_edit::Item::ArrayOfTables(a) => match a.get(*i) {
                Some(t) => walk(&toml_edit::Item::Table(t.clone()), rest, t.span().or(best)),
                None => best,
            },
            toml_edit::Item::Value(toml_edit::Value::Array(a)) => match a.get(*i) {
                Some(v) => walk(&toml_edit::Item::Value(v.clone()), rest, v.span().or(best)),
                None => best,
            },
            _ => best,
        },
    }
}

/// Make serde's messages name what a case file expects.
pub(super) fn explain_serde(msg: &str) -> String {
    msg.replace("expected f64", "expected a number")
        .replace("expected u64", "expected a non-negative integer")
}

pub(super) fn key(k: &str) -> Seg {
    Seg::Key(k.to_string())
}

pub(super) fn p(parts: &[&str]) -> Vec<Seg> {
    parts.iter().map(|s| key(s)).collect()
}
