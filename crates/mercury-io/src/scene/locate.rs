//! Where a key is in a scene file: field paths (`species[1].normal.restitution`), their
//! lines, and the field at a byte offset (for the TOML parser's errors).

use std::fmt;
use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One step of a field path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A key of a table.
    Key(String),
    /// An element of an array.
    Index(usize),
}

/// A field's path from the file's root, written `species[1].normal.restitution`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FieldPath(pub Vec<Seg>);

impl FieldPath {
    /// The root.
    pub fn root() -> Self {
        Self(Vec::new())
    }

    /// This path followed by key `k`.
    pub fn key(&self, k: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }

    /// This path followed by index `i`.
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(file)");
        }
        for (n, s) in self.0.iter().enumerate() {
            match s {
                Seg::Key(k) if n == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

/// 1-based line of byte `offset` in `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() + 1
}

fn root(text: &str) -> Option<Spanned<DeValue<'_>>> {
    let t: Spanned<DeTable<'_>> = DeTable::parse(text).ok()?;
    let span = t.span();
    Some(Spanned::new(span, DeValue::Table(t.into_inner())))
}

/// Span of the value at `path` (or of the deepest existing part of it), if the file parses.
pub fn span_of(text: &str, path: &FieldPath) -> Option<Range<usize>> {
    let root = root(text)?;
    let mut cur = &root;
    let mut best = None;
    for s in &path.0 {
        let next = match s {
            Seg::Key(k) => cur.get_ref().get(k.as_str()),
            Seg::Index(i) => cur.get_ref().get(*i),
        };
        match next {
            Some(v) => {
                cur = v;
                best = Some(v.span());
            }
            None => break,
        }
    }
    best
}

/// 1-based line of the field at `path` (its deepest existing part; line 1 if none).
pub fn line_of_path(text: &str, path: &FieldPath) -> usize {
    span_of(text, path).map_or(1, |s| line_of(text, s.start))
}

/// For a file that is not valid TOML: the key on the line of byte `offset` (`key = ...`),
/// under the nearest table header above it.
pub fn key_on_line(text: &str, offset: usize) -> FieldPath {
    let end = offset.min(text.len());
    let line_start = text[..end].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let bare =
        |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.');
    let mut path = FieldPath::root();
    let header = text[..line_start].lines().rev().map(str::trim).find(|l| l.starts_with('['));
    if let Some(h) = header {
        let name = h.trim_start_matches('[').split(']').next().unwrap_or("").trim();
        if bare(name) {
            for k in name.split('.') {
                path.0.push(Seg::Key(k.to_string()));
            }
        }
    }
    if let Some((k, _)) = line.split_once('=') {
        let k = k.trim();
        if bare(k) {
            path.0.push(Seg::Key(k.to_string()));
        }
    }
    path
}

/// The bytes a value and everything under it cover (a table's own span is its header only).
fn extent(v: &Spanned<DeValue<'_>>) -> Range<usize> {
    let mut r = v.span();
    let mut grow = |s: Range<usize>| {
        r.start = r.start.min(s.start);
        r.end = r.end.max(s.end);
    };
    match v.get_ref() {
        DeValue::Table(t) => {
            for (k, x) in t.iter() {
                grow(k.span());
                grow(extent(x));
            }
        }
        DeValue::Array(a) => {
            for x in a.iter() {
                grow(extent(x));
            }
        }
        _ => {}
    }
    r
}

/// The field whose key or value holds the bytes `start..end` (an empty range: byte
/// `start`): the deepest such path.
pub fn path_at(text: &str, start: usize, end: usize) -> FieldPath {
    let holds = |s: Range<usize>| s.start <= start && end <= s.end && start < s.end;
    let mut path = FieldPath::root();
    let Some(root) = root(text) else { return key_on_line(text, start) };
    let mut cur = root.get_ref();
    loop {
        let mut next = None;
        match cur {
            DeValue::Table(t) => {
                for (k, v) in t.iter() {
                    let ext = extent(v);
                    if holds(k.span()) || holds(ext.clone()) {
                        path.0.push(Seg::Key(k.get_ref().to_string()));
                        if holds(ext) {
                            next = Some(v.get_ref());
                        }
                        break;
                    }
                }
            }
            DeValue::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    if holds(extent(v)) {
                        path.0.push(Seg::Index(i));
                        next = Some(v.get_ref());
                        break;
                    }
                }
            }
            _ => {}
        }
        match next {
            Some(v) => cur = v,
            None => return path,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"a\"\n[domain]\nmin = [0, 0]\n\n[[species]]\nname = \"s\"\nnormal = { law = \"linear\", stiffness = 1 }\n\n[[species]]\nname = \"t\"\ndensity = 2\n";

    #[test]
    fn paths_find_their_lines() {
        let p = FieldPath::root().key("species").index(1).key("density");
        assert_eq!(p.to_string(), "species[1].density");
        assert_eq!(line_of_path(TEXT, &p), 11);
        let p = FieldPath::root().key("species").index(0).key("normal").key("stiffness");
        assert_eq!(line_of_path(TEXT, &p), 7);
        assert_eq!(line_of_path(TEXT, &FieldPath::root().key("domain").key("min")), 3);
    }

    #[test]
    fn the_field_at_an_offset() {
        let at = TEXT.find("linear").unwrap();
        assert_eq!(path_at(TEXT, at, at + 1).to_string(), "species[0].normal.law");
        let at = TEXT.find("density").unwrap();
        assert_eq!(path_at(TEXT, at, at + 7).to_string(), "species[1].density");
        // A table's header (where a missing key is reported).
        let at = TEXT.rfind("[[species]]").unwrap();
        assert_eq!(path_at(TEXT, at, at + 11).to_string(), "species[1]");
        assert_eq!(path_at(TEXT, 0, TEXT.len()).to_string(), "(file)");
    }
}
