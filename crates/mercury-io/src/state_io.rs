//! The hooks' state ([`HookState`]) in a restart file: each of its sections is a `[name]`
//! section of the restart's trailing block (after `mercury restart 2`, see
//! [`crate::RestartSection`]; MercuryDPM's reader stops before that block), beside the sections
//! mercury-io writes itself ([`crate::RESERVED_SECTIONS`], which no hook may use).
//!
//! ```text
//! mercury restart 2
//! [settings]
//! ...
//! [interactions]
//! ...
//! [chute]
//! profile 1
//! next_sample 200.5
//! [run]
//! writer driver chute
//! option angle 24
//! [scene.toml]
//! "[domain]"
//! min = [0, 0, 0]
//! ""
//! ```
//!
//! A section line is written as it is when the layout holds it (one non-empty line without
//! surrounding whitespace that starts with neither `[` nor `"`), else as a JSON string (the
//! blank lines and `[table]` lines of a stored scene file), so any text reads back exactly.
//! [`StateWriter`] and [`StateReader`] give the hooks a key-value layout for their lines,
//! with numbers written exactly ([`fmt_exact`]) and errors naming the restart file, the line,
//! the section and the key.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use mercury_core::{HookState, Section};

use crate::IoError;
use crate::num::fmt_exact;
use crate::restart::RestartSection;

/// Whether `line` can stand in a `[name]` section as it is (see the module documentation).
fn plain(line: &str) -> bool {
    !line.is_empty() && line.trim() == line && !line.starts_with(['[', '"']) && !line.contains(['\n', '\r'])
}

/// `line` as a line of a `[name]` section: itself, or its JSON string.
pub(crate) fn encode_line(line: &str) -> String {
    if plain(line) { line.to_string() } else { serde_json::to_string(line).expect("a string serialises") }
}

/// The hooks' state held by the sections `sections` of a restart file `path` (the lines
/// decoded, each with its line number).
pub(crate) fn hook_state_from(path: &Path, sections: &[RestartSection]) -> Result<HookState, IoError> {
    let file = path.display().to_string();
    let mut state = HookState::new();
    for s in sections {
        let mut lines = Vec::with_capacity(s.lines().len());
        for l in s.lines() {
            lines.push(if l.text.starts_with('"') {
                serde_json::from_str::<String>(&l.text).map_err(|e| {
                    s.error(path, l, &format!("[{}]", s.name()), format!("invalid quoted line ({e}): {}", l.text))
                })?
            } else {
                l.text.clone()
            });
        }
        state.insert_read(s.name(), lines, &file, s.lines().iter().map(|l| l.line).collect());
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
        let (path, line) = match &self.section.origin {
            Some((f, numbers)) => {
                (f.clone(), numbers.get(index.unwrap_or(0)).or(numbers.first()).copied().unwrap_or(0))
            }
            None => ("(hook state)".to_string(), 1 + index.unwrap_or(0)),
        };
        IoError::Format {
            path: path.into(),
            line,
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
    use crate::restart::{parse_restart, write_restart_with};
    use crate::{OutputSettings, write_restart};
    use mercury_core::contact::Species;
    use mercury_core::{Particle, Simulation};

    fn sim() -> Simulation {
        let mut sim = Simulation::new("s");
        sim.set_domain(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap();
        sim.set_time_step(1e-4).unwrap();
        sim.set_time_max(1.0).unwrap();
        sim.add_species(Species::linear(2000.0, 1e3, 0.0).unwrap());
        sim.add_particle(Particle::new(DVec3::ZERO, 0.1)).unwrap();
        sim
    }

    #[test]
    fn hook_sections_read_back_exactly_from_a_restart() {
        let mut st = HookState::new();
        let mut w = StateWriter::new();
        w.f64("t", 0.1 + 0.2).f64s("xs", &[f64::NAN, -0.0, 1e-300]).u64("n", 7).bool("on", true);
        st.set("hooks", w.into_lines());
        let toml = "[domain]\n  a = 1\n\n\"q\" = '\\x' # comment  \n[[b]]\n";
        st.set_text("scene.toml", toml);
        let mut sim = sim();
        sim.set_hook_state(st);
        let text = write_restart(&sim, &OutputSettings::every(10));
        // 25's layout: `[name]` sections after the marker, lines the layout cannot hold quoted.
        let tail = &text[text.find("\nmercury restart 2\n").unwrap()..];
        assert!(tail.contains("\n[hooks]\nt 0.30000000000000004\n"), "{tail}");
        assert!(tail.contains("\n[scene.toml]\n\"[domain]\"\n\"  a = 1\"\n\"\"\n"), "{tail}");
        let path = Path::new("x.restart");
        let back = parse_restart(path, &text).unwrap();
        let state = back.sim.hook_state();
        assert_eq!(state.text("scene.toml").unwrap(), toml);
        let r = StateReader::open(state, "hooks").unwrap();
        assert_eq!(r.f64("t").unwrap().to_bits(), (0.1f64 + 0.2).to_bits());
        let xs = r.f64s("xs", Some(3)).unwrap();
        assert!(xs[0].is_nan() && xs[1].to_bits() == (-0.0f64).to_bits() && xs[2] == 1e-300);
        assert_eq!((r.u64("n").unwrap(), r.bool("on").unwrap()), (7, true));
        // Errors name the file, the line and the section's key.
        let xs_line = text.lines().position(|l| l.starts_with("xs ")).unwrap() + 1;
        let e = r.f64s("xs", Some(2)).unwrap_err().to_string();
        assert!(e.starts_with(&format!("x.restart:{xs_line}: section hooks: xs: expected 2 numbers, found 3")), "{e}");
        assert!(r.finite("xs").is_err());
        let e = r.f64("missing").unwrap_err().to_string();
        assert!(e.contains("section hooks: missing: missing line"), "{e}");
        // The same sections reach 25's API as the file's lines, and writing the read run back
        // (extras passed on) gives the same file: each section once.
        assert_eq!(back.extras.section("scene.toml").unwrap().lines()[0].text, "\"[domain]\"");
        assert_eq!(write_restart_with(&back.sim, &back.settings, None, &back.extras), text);
        // A bad quoted line is refused naming its line.
        let bad = text.replace("\"[domain]\"", "\"[domain]");
        let e = parse_restart(path, &bad).unwrap_err().to_string();
        let n = text.lines().position(|l| l == "\"[domain]\"").unwrap() + 1;
        assert!(e.starts_with(&format!("x.restart:{n}: [scene.toml]: invalid quoted line")), "{e}");
    }

    /// The hooks' fresh sections replace the ones of a restart that are passed on as extras
    /// (no section twice); sections as read do not override what other code set in the extras.
    #[test]
    fn fresh_hook_sections_replace_stale_ones() {
        let mut st = HookState::new();
        st.set("chute", ["next 1"]);
        st.set("run", ["writer scene"]);
        let mut sim = sim();
        sim.set_hook_state(st);
        let path = Path::new("x.restart");
        let first = parse_restart(path, &write_restart(&sim, &OutputSettings::every(10))).unwrap();
        let (mut sim, mut extras) = (first.sim, first.extras);
        let mut other = RestartSection::new("other").unwrap();
        other.push("kept 1").unwrap();
        extras.set_section(other);
        let mut run = RestartSection::new("run").unwrap();
        run.push("writer driver x").unwrap();
        extras.set_section(run);
        sim.hook_state_mut().set("chute", ["next 2"]);
        let text = write_restart_with(&sim, &OutputSettings::every(10), None, &extras);
        let tail = &text[text.find("\nmercury restart 2\n").unwrap()..];
        assert_eq!(tail.matches("[chute]").count(), 1, "{tail}");
        assert!(tail.contains("[chute]\nnext 2\n") && !tail.contains("next 1"), "{tail}");
        assert!(tail.contains("[run]\nwriter driver x\n") && tail.contains("[other]\nkept 1\n"), "{tail}");
        let back = parse_restart(path, &text).unwrap();
        let names: Vec<&str> = back.extras.sections.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["chute", "run", "other"]);
    }

    #[test]
    fn only_layout_breaking_lines_are_quoted() {
        for l in ["a 1", "x\"y", "a[0]"] {
            assert_eq!(encode_line(l), l);
        }
        for (l, q) in
            [("", "\"\""), ("[t]", "\"[t]\""), ("\"s\"", "\"\\\"s\\\"\""), (" a", "\" a\""), ("a\t", "\"a\\t\"")]
        {
            assert_eq!(encode_line(l), q);
        }
    }
}
