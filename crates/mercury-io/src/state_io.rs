//! The trailing block of a restart file: the hooks' state ([`HookState`]), after the
//! MercuryDPM content (MercuryDPM's reader stops after its Interactions block and its
//! optional hGrid line, so it ignores this block).
//!
//! ```text
//! mercuryState 2
//! section chute.profile 3
//! next_sample 200.5
//! samples 1
//! volume 0.1 0.2 ...
//! section run 1
//! writer driver chute
//! ```
//!
//! `mercuryState N` announces N sections; each is `section NAME LINES` followed by exactly
//! LINES lines of text (blank ones included), which belong to whoever wrote the section.
//! [`StateWriter`] and [`StateReader`] give the hooks a key-value layout for their lines,
//! with numbers written exactly ([`fmt_exact`]) and errors naming the restart file, the line,
//! the section and the key.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use mercury_core::{HookState, Section};

use crate::IoError;
use crate::num::fmt_exact;

/// The keyword of the block's first line.
pub const STATE_KEYWORD: &str = "mercuryState";

/// Appends the block for `state` to restart text `out` (nothing when `state` is empty).
pub(crate) fn write_state(out: &mut String, state: &HookState) {
    if state.is_empty() {
        return;
    }
    let _ = writeln!(out, "{STATE_KEYWORD} {}", state.len());
    for (name, s) in state.iter() {
        let _ = writeln!(out, "section {name} {}", s.lines.len());
        for l in &s.lines {
            out.push_str(l);
            out.push('\n');
        }
    }
}

/// Reads the block that starts at 1-based line `first` of `text` (the `mercuryState` line);
/// nothing but blank lines may follow it.
pub(crate) fn read_state(path: &Path, text: &str, first: usize) -> Result<HookState, IoError> {
    let err = |line: usize, field: &str, message: String| IoError::Format {
        path: path.to_path_buf(),
        line,
        field: field.to_string(),
        message,
    };
    let raw: Vec<&str> = text.lines().collect();
    let header = raw.get(first - 1).copied().unwrap_or("");
    let mut toks = header.split_whitespace();
    if toks.next() != Some(STATE_KEYWORD) {
        return Err(err(first, "end of file", "unexpected content after the interactions".into()));
    }
    let count: usize = match (toks.next().map(str::parse), toks.next()) {
        (Some(Ok(n)), None) => n,
        _ => {
            return Err(err(
                first,
                STATE_KEYWORD,
                format!("expected `{STATE_KEYWORD} N` (N sections), found '{header}'"),
            ));
        }
    };
    let mut state = HookState::new();
    let file = path.display().to_string();
    let mut at = first; // 0-based index of the next raw line
    for k in 0..count {
        let line_no = at + 1;
        let Some(line) = raw.get(at) else {
            return Err(err(
                line_no,
                "section",
                format!("unexpected end of file: section {} of {count} is missing", k + 1),
            ));
        };
        let t: Vec<&str> = line.split_whitespace().collect();
        let [kw, name, n] = t[..] else {
            return Err(err(line_no, "section", format!("expected `section NAME LINES`, found '{line}'")));
        };
        let n: usize = match (kw, n.parse()) {
            ("section", Ok(n)) => n,
            _ => return Err(err(line_no, "section", format!("expected `section NAME LINES`, found '{line}'"))),
        };
        if state.section(name).is_some() {
            return Err(err(line_no, "section", format!("section {name} appears twice")));
        }
        let start = at + 1;
        if start + n > raw.len() {
            return Err(err(
                raw.len() + 1,
                name,
                format!("unexpected end of file: section {name} announces {n} lines, {} follow", raw.len() - start),
            ));
        }
        let lines = raw[start..start + n].iter().map(|s| s.to_string()).collect();
        state.insert_read(name, lines, &file, start + 1);
        at = start + n;
    }
    if let Some(k) = (at..raw.len()).find(|&k| !raw[k].trim().is_empty()) {
        return Err(err(
            k + 1,
            "end of file",
            format!("unexpected content after the {count} sections of {STATE_KEYWORD}"),
        ));
    }
    Ok(state)
}

/// Builds the lines of one section: `key value value ...`, numbers written exactly.
#[derive(Debug, Clone, Default)]
pub struct StateWriter {
    lines: Vec<String>,
}

impl StateWriter {
    /// No lines yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// `key w1 w2 ...` with words that contain no whitespace.
    pub fn words(&mut self, key: &str, words: &[&str]) -> &mut Self {
        let mut l = key.to_string();
        for w in words {
            l.push(' ');
            l.push_str(w);
        }
        self.lines.push(l);
        self
    }

    /// `key x` (NaN and infinities allowed).
    pub fn f64(&mut self, key: &str, x: f64) -> &mut Self {
        self.f64s(key, &[x])
    }

    /// `key x1 x2 ...`.
    pub fn f64s(&mut self, key: &str, xs: &[f64]) -> &mut Self {
        let mut l = key.to_string();
        for &x in xs {
            l.push(' ');
            l.push_str(&fmt_exact(x));
        }
        self.lines.push(l);
        self
    }

    /// `key x y z` for each vector.
    pub fn vec3s(&mut self, key: &str, vs: &[DVec3]) -> &mut Self {
        let flat: Vec<f64> = vs.iter().flat_map(|v| v.to_array()).collect();
        self.f64s(key, &flat)
    }

    /// `key n`.
    pub fn u64(&mut self, key: &str, n: u64) -> &mut Self {
        self.u64s(key, &[n])
    }

    /// `key n1 n2 ...`.
    pub fn u64s(&mut self, key: &str, ns: &[u64]) -> &mut Self {
        let mut l = key.to_string();
        for n in ns {
            let _ = write!(l, " {n}");
        }
        self.lines.push(l);
        self
    }

    /// `key 0|1`.
    pub fn bool(&mut self, key: &str, b: bool) -> &mut Self {
        self.u64(key, u64::from(b))
    }

    /// The lines, to store with [`HookState::set`].
    pub fn into_lines(self) -> Vec<String> {
        self.lines
    }
}

/// Reads a section written with [`StateWriter`]: values by key, errors naming the file, the
/// line, the section and the key.
#[derive(Debug)]
pub struct StateReader<'a> {
    name: String,
    section: &'a Section,
}

impl<'a> StateReader<'a> {
    /// The section `name` of `state`, or `None` when there is none.
    pub fn open(state: &'a HookState, name: &str) -> Option<Self> {
        state.section(name).map(|section| Self { name: name.to_string(), section })
    }

    /// The section's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// An error about `key` at line `index` of the section (or the section's start).
    pub fn error(&self, index: Option<usize>, key: &str, message: impl Into<String>) -> IoError {
        let (path, first) = match &self.section.origin {
            Some((f, l)) => (f.clone(), *l),
            None => ("(hook state)".to_string(), 1),
        };
        IoError::Format {
            path: path.into(),
            line: first + index.unwrap_or(0),
            field: format!("section {}: {key}", self.name),
            message: message.into(),
        }
    }

    fn find(&self, key: &str) -> Option<(usize, Vec<&'a str>)> {
        self.section.lines.iter().enumerate().find_map(|(i, l)| {
            let mut t = l.split_whitespace();
            (t.next() == Some(key)).then(|| (i, t.collect()))
        })
    }

    /// Whether the section has a line for `key`.
    pub fn has(&self, key: &str) -> bool {
        self.find(key).is_some()
    }

    /// The words after `key`.
    pub fn words(&self, key: &str) -> Result<Vec<&'a str>, IoError> {
        self.find(key).map(|(_, w)| w).ok_or_else(|| self.error(None, key, "missing line"))
    }

    /// The numbers after `key` (NaN and infinities allowed); `count` checks how many.
    pub fn f64s(&self, key: &str, count: Option<usize>) -> Result<Vec<f64>, IoError> {
        let (i, words) = self.find(key).ok_or_else(|| self.error(None, key, "missing line"))?;
        if let Some(n) = count
            && words.len() != n
        {
            return Err(self.error(Some(i), key, format!("expected {n} numbers, found {}", words.len())));
        }
        words
            .iter()
            .map(|w| w.parse::<f64>().map_err(|_| self.error(Some(i), key, format!("expected a number, found '{w}'"))))
            .collect()
    }

    /// The one number after `key`.
    pub fn f64(&self, key: &str) -> Result<f64, IoError> {
        Ok(self.f64s(key, Some(1))?[0])
    }

    /// The one finite number after `key`.
    pub fn finite(&self, key: &str) -> Result<f64, IoError> {
        let x = self.f64(key)?;
        if x.is_finite() {
            Ok(x)
        } else {
            let i = self.find(key).map(|f| f.0);
            Err(self.error(i, key, format!("expected a finite number, found {x}")))
        }
    }

    /// Vectors `x y z ...` after `key`; `count` checks how many vectors.
    pub fn vec3s(&self, key: &str, count: Option<usize>) -> Result<Vec<DVec3>, IoError> {
        let flat = self.f64s(key, count.map(|n| 3 * n))?;
        if flat.len() % 3 != 0 {
            let i = self.find(key).map(|f| f.0);
            return Err(self.error(i, key, format!("expected a multiple of 3 numbers, found {}", flat.len())));
        }
        Ok(flat.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect())
    }

    /// The whole numbers after `key`; `count` checks how many.
    pub fn u64s(&self, key: &str, count: Option<usize>) -> Result<Vec<u64>, IoError> {
        let (i, words) = self.find(key).ok_or_else(|| self.error(None, key, "missing line"))?;
        if let Some(n) = count
            && words.len() != n
        {
            return Err(self.error(Some(i), key, format!("expected {n} whole numbers, found {}", words.len())));
        }
        words
            .iter()
            .map(|w| {
                w.parse::<u64>()
                    .map_err(|_| self.error(Some(i), key, format!("expected a whole number >= 0, found '{w}'")))
            })
            .collect()
    }

    /// The one whole number after `key`.
    pub fn u64(&self, key: &str) -> Result<u64, IoError> {
        Ok(self.u64s(key, Some(1))?[0])
    }

    /// `0` or `1` after `key`.
    pub fn bool(&self, key: &str) -> Result<bool, IoError> {
        match self.u64(key)? {
            0 => Ok(false),
            1 => Ok(true),
            b => {
                let i = self.find(key).map(|f| f.0);
                Err(self.error(i, key, format!("expected 0 or 1, found {b}")))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_reads_back_exactly_with_blank_lines() {
        let mut st = HookState::new();
        let mut w = StateWriter::new();
        w.f64("t", 0.1 + 0.2).f64s("xs", &[f64::NAN, -0.0, 1e-300]).u64("n", 7).bool("on", true);
        st.set("hooks", w.into_lines());
        st.set_text("scene.toml", "a = 1\n\n# comment\n");
        let mut text = String::from("Interactions 0\n");
        write_state(&mut text, &st);
        let path = Path::new("x.restart");
        let back = read_state(path, &text, 2).unwrap();
        assert_eq!(back.get("scene.toml").unwrap(), ["a = 1", "", "# comment"]);
        let r = StateReader::open(&back, "hooks").unwrap();
        assert_eq!(r.f64("t").unwrap().to_bits(), (0.1f64 + 0.2).to_bits());
        let xs = r.f64s("xs", Some(3)).unwrap();
        assert!(xs[0].is_nan() && xs[1].to_bits() == (-0.0f64).to_bits() && xs[2] == 1e-300);
        assert_eq!((r.u64("n").unwrap(), r.bool("on").unwrap()), (7, true));
        // Errors name the file, the line and the section's key.
        let e = r.f64s("xs", Some(2)).unwrap_err().to_string();
        assert!(e.starts_with("x.restart:5: section hooks: xs: expected 2 numbers, found 3"), "{e}");
        assert!(r.finite("xs").is_err());
        let e = r.f64("missing").unwrap_err().to_string();
        assert!(e.contains("section hooks: missing: missing line"), "{e}");
    }

    #[test]
    fn bad_blocks_are_refused_with_the_line() {
        let path = Path::new("x.restart");
        let e = |text: &str| read_state(path, text, 1).unwrap_err().to_string();
        assert!(e("BaseParticle\n").contains("unexpected content after the interactions"));
        assert!(e("mercuryState two\n").contains("expected `mercuryState N`"));
        assert!(e("mercuryState 1\n").contains("section 1 of 1 is missing"));
        assert!(e("mercuryState 1\nsection a 3\nx\n").contains("announces 3 lines, 1 follow"));
        assert!(e("mercuryState 1\nsection a\n").contains("expected `section NAME LINES`"));
        assert!(e("mercuryState 2\nsection a 0\nsection a 0\n").contains("appears twice"));
        assert!(e("mercuryState 1\nsection a 0\nmore\n").starts_with("x.restart:3:"));
    }
}
