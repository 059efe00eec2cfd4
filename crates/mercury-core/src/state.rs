//! What a run's hooks carry across a restart: named sections of text lines.
//!
//! A driver's [`Hooks`](crate::Hooks) (or a scene file's actions) hold state a restart file's
//! MercuryDPM content has no key for: actions still to come (a wall that moves later, an
//! insertion half done), accumulators of averaged outputs (a depth profile, a discharge
//! curve) and who wrote the run. [`Hooks::save_state`](crate::Hooks::save_state) puts it into
//! a [`HookState`] whenever a restart is written, and
//! [`Hooks::restore_state`](crate::Hooks::restore_state) reads it back when the run continues,
//! so a continued run equals an uninterrupted one.
//!
//! The core stores and forwards the sections; it does not format or parse their text (the
//! hooks do, and `mercury-io` writes each section as a `[name]` section of the restart file's
//! trailing block, after MercuryDPM's content).

use std::collections::BTreeMap;

/// Names the restart file's own sections of its trailing block use (`mercury-io`'s
/// `RESERVED_SECTIONS` is this list): no hook can name a section so.
pub const RESERVED_SECTION_NAMES: [&str; 5] = ["settings", "species", "walls", "particles", "interactions"];

/// One named section: its lines, and where it was read from (for error messages).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Section {
    /// The lines (none contains a line break).
    pub lines: Vec<String>,
    /// When the section was read from a restart file (and not set since): the file and the
    /// 1-based line number of each line.
    pub origin: Option<(String, Vec<usize>)>,
}

/// Named sections of text lines, in name order (see the module documentation).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct HookState {
    sections: BTreeMap<String, Section>,
}

/// A section name: non-empty, ASCII letters, digits, `_`, `-` and `.` (other characters are
/// replaced by `_`).
fn clean_name(name: &str) -> String {
    let s: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || "_-.".contains(c) { c } else { '_' }).collect();
    if s.is_empty() { "_".into() } else { s }
}

impl HookState {
    /// No sections.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets section `name` to `lines` (replacing an earlier one). A line holding line breaks
    /// is split at them, so every stored line is one line of the file (any text: the restart
    /// writer quotes lines its layout could not hold as they are); characters of the name
    /// other than ASCII letters, digits, `_`, `-` and `.` become `_`.
    ///
    /// # Panics
    ///
    /// If `name` is one of [`RESERVED_SECTION_NAMES`] (a programming error of the hooks: the
    /// names are the restart file's own).
    pub fn set<I, S>(&mut self, name: &str, lines: I)
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        let name = clean_name(name);
        assert!(
            !RESERVED_SECTION_NAMES.contains(&name.as_str()),
            "hook state section '{name}': the names {} are the restart file's own",
            RESERVED_SECTION_NAMES.join(", ")
        );
        let mut out = Vec::new();
        for l in lines {
            out.extend(l.as_ref().split('\n').map(|s| s.strip_suffix('\r').unwrap_or(s).to_string()));
        }
        self.sections.insert(name, Section { lines: out, origin: None });
    }

    /// Sets section `name` to the lines of `text` (see [`Self::set`]).
    pub fn set_text(&mut self, name: &str, text: &str) {
        self.set(name, text.lines());
    }

    /// Stores a section read from a file, with the file and each line's 1-based number.
    pub fn insert_read(&mut self, name: &str, lines: Vec<String>, file: &str, line_numbers: Vec<usize>) {
        self.sections.insert(clean_name(name), Section { lines, origin: Some((file.to_string(), line_numbers)) });
    }

    /// The lines of section `name`.
    pub fn get(&self, name: &str) -> Option<&[String]> {
        self.sections.get(name).map(|s| s.lines.as_slice())
    }

    /// Section `name` with its origin.
    pub fn section(&self, name: &str) -> Option<&Section> {
        self.sections.get(name)
    }

    /// The lines of section `name` joined with line breaks (each line ends with one).
    pub fn text(&self, name: &str) -> Option<String> {
        self.get(name).map(|lines| lines.iter().map(|l| format!("{l}\n")).collect())
    }

    /// Removes section `name`.
    pub fn remove(&mut self, name: &str) -> Option<Section> {
        self.sections.remove(name)
    }

    /// Removes every section whose name starts with `prefix`.
    pub fn remove_prefix(&mut self, prefix: &str) {
        self.sections.retain(|k, _| !k.starts_with(prefix));
    }

    /// The sections, in name order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Section)> {
        self.sections.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// Number of sections.
    pub fn len(&self) -> usize {
        self.sections.len()
    }

    /// Whether there are no sections.
    pub fn is_empty(&self) -> bool {
        self.sections.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_are_lines_in_name_order() {
        let mut s = HookState::new();
        s.set("b", ["one", "two\nthree\r"]);
        s.set_text("a section", "x\n\ny\n");
        s.set("a[b]", ["z"]);
        assert_eq!(s.get("b").unwrap(), ["one", "two", "three"]);
        // Whitespace in names is replaced; blank lines are kept.
        assert_eq!(s.get("a_section").unwrap(), ["x", "", "y"]);
        assert_eq!(s.text("a_section").unwrap(), "x\n\ny\n");
        let names: Vec<&str> = s.iter().map(|(n, _)| n).collect();
        assert_eq!(names, ["a_b_", "a_section", "b"]);
        s.set("b", ["replaced"]);
        assert_eq!(s.get("b").unwrap(), ["replaced"]);
        s.remove_prefix("a_");
        assert_eq!(s.len(), 1);
        assert!(std::panic::catch_unwind(|| HookState::new().set("walls", ["x"])).is_err());
        assert!(s.remove("b").is_some() && s.is_empty());
    }
}
