//! Check results and the summary table printed by `cargo xtask fulltest`.
//!
//! The last line printed by [`Report::print`] (and of [`Report::render`]) is
//! always exactly `N passed, M failed`; CI parses it.

use std::fmt::Write as _;

/// The outcome of one verification step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Check {
    /// Group the check belongs to, e.g. `"cargo test"` or `"free_fall"`.
    pub group: String,
    /// Name of the check within its group.
    pub name: String,
    /// What was measured, human readable, e.g. `"3.1e-15 rel"`.
    pub measured: String,
    /// The acceptance limit, human readable, e.g. `"1e-3 rel"`.
    pub limit: String,
    /// Whether the check passed (a soft check is never failed, and never counted as passed:
    /// see [`Report::n_passed`]).
    pub passed: bool,
    /// A soft check: a comparison reported against its limit that can never fail (for
    /// reference data that the implemented model is not expected to reproduce, see
    /// [`Check::soft`]). Shown as `soft` (within the limit) or `SOFT>` (outside) in the result
    /// column and counted on a line of its own, not among the passed checks.
    pub soft: bool,
    /// For a soft check: whether the value was within the limit.
    pub within: bool,
    /// Optional extra information (printed for failed checks).
    pub detail: Option<String>,
}

impl Check {
    /// Creates a check with the given outcome and no detail.
    pub fn new(
        group: impl Into<String>,
        name: impl Into<String>,
        measured: impl Into<String>,
        limit: impl Into<String>,
        passed: bool,
    ) -> Self {
        Self {
            group: group.into(),
            name: name.into(),
            measured: measured.into(),
            limit: limit.into(),
            passed,
            soft: false,
            within: passed,
            detail: None,
        }
    }

    /// Creates a passing check.
    pub fn pass(
        group: impl Into<String>,
        name: impl Into<String>,
        measured: impl Into<String>,
        limit: impl Into<String>,
    ) -> Self {
        Self::new(group, name, measured, limit, true)
    }

    /// Creates a failing check.
    pub fn fail(
        group: impl Into<String>,
        name: impl Into<String>,
        measured: impl Into<String>,
        limit: impl Into<String>,
    ) -> Self {
        Self::new(group, name, measured, limit, false)
    }

    /// Creates a failing check from an error (e.g. a case that could not be
    /// run at all). The error chain becomes the detail.
    pub fn from_error(group: impl Into<String>, name: impl Into<String>, err: &anyhow::Error) -> Self {
        Self::fail(group, name, "error", "no error").with_detail(format!("{err:#}"))
    }

    /// Creates a check comparing `value <= limit` (a NaN value fails).
    ///
    /// Both numbers are shown in scientific notation followed by `unit`
    /// (e.g. `"rel"`, `"m"`; may be empty).
    pub fn at_most(group: impl Into<String>, name: impl Into<String>, value: f64, limit: f64, unit: &str) -> Self {
        let suffix = if unit.is_empty() { String::new() } else { format!(" {unit}") };
        Self::new(
            group,
            name,
            format!("{}{suffix}", mercury::fmt::sig(value, 3)),
            format!("<= {}{suffix}", short_sci(limit)),
            value <= limit,
        )
    }

    /// Creates a check comparing `value >= limit` (a NaN value fails).
    pub fn at_least(group: impl Into<String>, name: impl Into<String>, value: f64, limit: f64, unit: &str) -> Self {
        let suffix = if unit.is_empty() { String::new() } else { format!(" {unit}") };
        Self::new(
            group,
            name,
            format!("{}{suffix}", mercury::fmt::sig(value, 3)),
            format!(">= {}{suffix}", short_sci(limit)),
            value >= limit,
        )
    }

    /// Creates a soft check of `value <= limit`: it never fails, the result column shows
    /// whether the value is within the limit (`soft`) or not (`SOFT>`). For comparisons with
    /// reference data the implemented model is known not to reproduce (say why in the
    /// detail), so that the numbers stay visible without failing the suite.
    pub fn soft(group: impl Into<String>, name: impl Into<String>, value: f64, limit: f64, unit: &str) -> Self {
        let mut c = Self::at_most(group, name, value, limit, unit);
        c.within = c.passed;
        c.passed = true;
        c.soft = true;
        c
    }

    /// The text of the result column: `PASS`, `FAIL`, `soft` or `SOFT>`.
    pub fn verdict(&self) -> &'static str {
        match (self.soft, self.within, self.passed) {
            (true, true, _) => "soft",
            (true, false, _) => "SOFT>",
            (false, _, true) => "PASS",
            (false, _, false) => "FAIL",
        }
    }

    /// Attaches a detail text (builder style).
    pub fn with_detail(mut self, detail: impl Into<String>) -> Self {
        self.detail = Some(detail.into());
        self
    }
}

/// A collection of [`Check`]s, printed as an aligned summary table.
#[derive(Debug, Clone, Default)]
pub struct Report {
    checks: Vec<Check>,
}

impl Report {
    /// Creates an empty report.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one check.
    pub fn push(&mut self, check: Check) {
        self.checks.push(check);
    }

    /// Adds several checks.
    pub fn extend(&mut self, checks: impl IntoIterator<Item = Check>) {
        self.checks.extend(checks);
    }

    /// All checks in insertion order.
    pub fn checks(&self) -> &[Check] {
        &self.checks
    }

    /// Number of passed checks, among those that can fail (soft checks are not counted).
    pub fn n_passed(&self) -> usize {
        self.checks.iter().filter(|c| !c.soft && c.passed).count()
    }

    /// Number of failed checks.
    pub fn n_failed(&self) -> usize {
        self.checks.iter().filter(|c| !c.soft && !c.passed).count()
    }

    /// Number of soft checks (reported comparisons that cannot fail) and how many of them are
    /// outside their limit.
    pub fn n_soft(&self) -> (usize, usize) {
        let soft = self.checks.iter().filter(|c| c.soft);
        (soft.clone().count(), soft.filter(|c| !c.within).count())
    }

    /// `true` if no check failed (also for an empty report).
    pub fn all_passed(&self) -> bool {
        self.n_failed() == 0
    }

    /// Renders the full summary: details of failed checks, then the aligned
    /// table, the count of soft checks (reported comparisons, not counted as passed), then
    /// the final line `N passed, M failed` of the checks that can fail (no trailing text
    /// after it except a newline).
    pub fn render(&self) -> String {
        let mut out = String::new();

        let failed: Vec<&Check> = self.checks.iter().filter(|c| !c.passed).collect();
        if !failed.is_empty() {
            out.push_str("==================== failure details ====================\n");
            for c in &failed {
                let _ = writeln!(out, "--- [{}] {}: FAIL", c.group, c.name);
                let _ = writeln!(out, "    measured: {}   limit: {}", c.measured, c.limit);
                if let Some(detail) = &c.detail {
                    for line in detail.lines() {
                        let _ = writeln!(out, "    {line}");
                    }
                }
                out.push('\n');
            }
        }

        const HEADERS: [&str; 5] = ["group", "check", "measured", "limit", "result"];
        let rows: Vec<[&str; 5]> = self
            .checks
            .iter()
            .map(|c| [c.group.as_str(), c.name.as_str(), c.measured.as_str(), c.limit.as_str(), c.verdict()])
            .collect();
        let mut widths = HEADERS.map(|h| h.chars().count());
        for row in &rows {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let total_width = widths.iter().sum::<usize>() + 2 * (widths.len() - 1);

        out.push_str("======================== summary ========================\n");
        push_row(&mut out, &HEADERS, &widths);
        let _ = writeln!(out, "{}", "-".repeat(total_width));
        for row in &rows {
            push_row(&mut out, row, &widths);
        }
        let _ = writeln!(out, "{}", "-".repeat(total_width));
        let (soft, outside) = self.n_soft();
        if soft > 0 {
            let _ = writeln!(
                out,
                "{soft} reported comparisons (soft: cannot fail, not counted below): {} within their limit, \
                 {outside} outside (SOFT>)",
                soft - outside,
            );
        }
        let _ = writeln!(out, "{} passed, {} failed", self.n_passed(), self.n_failed());
        out
    }

    /// Prints [`Report::render`] to stdout.
    pub fn print(&self) {
        print!("{}", self.render());
    }

    /// Writes the full table ([`Report::render`]) to `path` and prints the short summary
    /// ([`Report::render_short`]), which fits a terminal of [`WIDTH`] columns.
    pub fn print_short(&self, path: &std::path::Path) {
        let full = self.render();
        let shown = match std::fs::write(path, &full) {
            Ok(()) => path.display().to_string(),
            Err(e) => format!("(not written: {e})"),
        };
        print!("{}", self.render_short(&shown));
    }

    /// The summary for a terminal: every line at most [`WIDTH`] columns. Failed checks with
    /// their measurement and limit (and a few lines of detail), the groups that passed as a
    /// wrapped list with their check counts, where the full table is, and the last line
    /// `N passed, M failed`.
    pub fn render_short(&self, full_table: &str) -> String {
        let mut out = String::new();
        let failed: Vec<&Check> = self.checks.iter().filter(|c| !c.passed).collect();
        if !failed.is_empty() {
            out.push_str(&wrap(&format!("{} failed checks:", failed.len()), ""));
            for c in &failed {
                out.push_str(&wrap(
                    &format!("FAIL [{}] {}: {} (limit {})", c.group, c.name, c.measured, c.limit),
                    "    ",
                ));
                if let Some(d) = &c.detail {
                    for line in d.lines().filter(|l| !l.trim().is_empty()).take(4) {
                        out.push_str(&wrap(line.trim(), "    | "));
                    }
                }
            }
        }
        // Groups in order of first appearance, with their counts.
        let mut groups: Vec<(&str, usize, usize)> = Vec::new();
        for c in &self.checks {
            match groups.iter_mut().find(|g| g.0 == c.group) {
                Some(g) => {
                    g.1 += 1;
                    g.2 += usize::from(!c.passed);
                }
                None => groups.push((c.group.as_str(), 1, usize::from(!c.passed))),
            }
        }
        let list: Vec<String> = groups.iter().filter(|g| g.2 == 0).map(|g| format!("{} ({})", g.0, g.1)).collect();
        if !list.is_empty() {
            out.push_str(&wrap(&format!("passed: {}", list.join(", ")), "  "));
        }
        let soft: Vec<&Check> = self.checks.iter().filter(|c| c.soft).collect();
        if !soft.is_empty() {
            let outside = soft.iter().filter(|c| !c.within).count();
            out.push_str(&wrap(
                &format!(
                    "{} reported comparisons (soft: cannot fail, not counted below): {} within their limit, {} outside",
                    soft.len(),
                    soft.len() - outside,
                    outside
                ),
                "  ",
            ));
        }
        out.push_str(&wrap(&format!("every check with its measurement and limit: {full_table}"), "  "));
        let _ = writeln!(out, "{} passed, {} failed", self.n_passed(), self.n_failed());
        out
    }
}

/// Columns of the terminal summary ([`Report::render_short`]).
pub const WIDTH: usize = 100;

/// `text` wrapped at word boundaries to [`WIDTH`] columns, continuation lines indented by
/// `indent`; a word longer than a line is cut.
fn wrap(text: &str, indent: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let cont = if out.is_empty() && line.is_empty() { "" } else { indent };
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > WIDTH {
            out.push_str(&line);
            out.push('\n');
            line = indent.to_string();
        } else if !line.is_empty() {
            line.push(' ');
        } else {
            line.push_str(cont);
        }
        line.push_str(word);
        while line.chars().count() > WIDTH {
            let head: String = line.chars().take(WIDTH).collect();
            let rest: String = line.chars().skip(WIDTH).collect();
            out.push_str(&head);
            out.push('\n');
            line = format!("{indent}{rest}");
        }
    }
    if !line.trim().is_empty() {
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// Appends one table row, left-aligned, columns separated by two spaces,
/// without trailing whitespace.
fn push_row(out: &mut String, cells: &[&str; 5], widths: &[usize; 5]) {
    let mut line = String::new();
    for (i, (cell, w)) in cells.iter().zip(widths).enumerate() {
        if i > 0 {
            line.push_str("  ");
        }
        let _ = write!(line, "{cell:<w$}");
    }
    out.push_str(line.trim_end());
    out.push('\n');
}

/// `limit` with at most three significant digits (`1e-8`, `1.67e-6`, `0.25`).
fn short_sci(limit: f64) -> String {
    mercury::fmt::sig(limit, 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_last_line() {
        let mut r = Report::new();
        r.push(Check::pass("cargo test", "all", "3 passed, 0 failed", "0 failed"));
        r.push(Check::fail("free_fall", "height", "1e-2 rel", "1e-3 rel").with_detail("boom"));
        r.push(Check::at_most("free_fall", "energy", 1e-16, 1e-12, "rel"));
        assert_eq!(r.n_passed(), 2);
        assert_eq!(r.n_failed(), 1);
        assert!(!r.all_passed());
        let text = r.render();
        assert_eq!(text.lines().last(), Some("2 passed, 1 failed"));
        assert!(text.ends_with("2 passed, 1 failed\n"));
        // Detail appears before the table.
        let detail_pos = text.find("boom").unwrap();
        let table_pos = text.find("summary").unwrap();
        assert!(detail_pos < table_pos);
    }

    #[test]
    fn empty_report() {
        let r = Report::new();
        assert!(r.all_passed());
        assert_eq!(r.render().lines().last(), Some("0 passed, 0 failed"));
    }

    #[test]
    fn table_is_aligned() {
        let mut r = Report::new();
        r.push(Check::pass("a", "short", "1", "2"));
        r.push(Check::fail("longer group", "x", "123456", "7"));
        let text = r.render();
        let rows: Vec<&str> =
            text.lines().filter(|l| !l.starts_with("---") && (l.ends_with("PASS") || l.ends_with("FAIL"))).collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].len(), rows[1].len());
        assert_eq!(rows[0].find("short"), rows[1].find("x "));
    }

    #[test]
    fn soft_checks_never_fail_and_say_so() {
        let mut r = Report::new();
        r.push(Check::soft("t5", "stick regime", 1.5, 0.3, ""));
        r.push(Check::soft("t5", "other", 0.1, 0.3, ""));
        r.push(Check::at_most("t5", "hard", 0.1, 0.3, ""));
        // Only the hard check counts; the soft ones have their own line.
        assert_eq!((r.n_passed(), r.n_failed()), (1, 0));
        assert_eq!(r.n_soft(), (2, 1));
        assert!(r.all_passed());
        assert_eq!(r.checks()[0].verdict(), "SOFT>");
        assert_eq!(r.checks()[1].verdict(), "soft");
        assert_eq!(r.checks()[2].verdict(), "PASS");
        let text = r.render();
        assert!(
            text.contains(
                "2 reported comparisons (soft: cannot fail, not counted below): 1 within their limit, 1 outside"
            ),
            "{text}"
        );
        assert_eq!(text.lines().last(), Some("1 passed, 0 failed"));
        // Soft checks outside their limit are not listed among the failures.
        assert!(!text.contains("failure details"));
    }

    #[test]
    fn the_short_summary_fits_a_terminal() {
        let mut r = Report::new();
        let long = "x".repeat(300);
        for k in 0..40 {
            r.push(Check::pass(format!("case_{k}"), format!("check {k} {long}"), "1.00e-3", "<= 1e-2"));
        }
        r.push(Check::fail("wide", format!("a failing check {long}"), "2", "<= 1").with_detail(long.clone()));
        r.push(Check::soft("t5", "stick", 1.5, 0.3, ""));
        let text = r.render_short("target/fulltest/report.txt");
        for line in text.lines() {
            assert!(line.chars().count() <= WIDTH, "{} columns: {line}", line.chars().count());
        }
        assert!(text.contains("FAIL [wide]"), "{text}");
        assert!(text.contains("case_39 (1)") && text.contains("target/fulltest/report.txt"), "{text}");
        // The soft check is reported apart, not counted (issue 16).
        assert_eq!(text.lines().last(), Some("40 passed, 1 failed"));
        // The full table is as wide as it needs to be.
        assert!(r.render().lines().any(|l| l.chars().count() > WIDTH));
    }

    #[test]
    fn at_most_handles_nan() {
        assert!(!Check::at_most("g", "n", f64::NAN, 1.0, "").passed);
        assert!(Check::at_most("g", "n", 1.0, 1.0, "").passed);
        assert!(!Check::at_most("g", "n", 1.1, 1.0, "").passed);
    }
}
