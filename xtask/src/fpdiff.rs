//! Tolerant comparison of text output against gold files.
//!
//! This re-implements the semantics of MercuryDPM's `fpdiff.py` (inherited
//! from oomph-lib):
//!
//! * Both files are compared line by line; identical lines pass.
//! * Differing lines are split on whitespace. A different number of lines, or
//!   of tokens on a line, is a failure.
//! * Identical tokens pass. Otherwise, if both tokens parse as `f64` they pass
//!   when both satisfy `|x| <= zero_tol`, or when the relative difference
//!   `|a - b| / max(|a|, |b|) <= rel_tol`. Non-numeric tokens must match
//!   exactly.
//! * Optionally the first line is skipped (MercuryDPM does this for
//!   `.restart` files, whose first line carries a revision string).
//!
//! [`compare_exact`] / [`compare_files_exact`] provide exact byte equality for
//! determinism checks.

use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use mercury::check::nan_max;

use crate::report::Check;

/// Maximum number of mismatches kept in [`FpdiffReport::failures`].
pub const MAX_REPORTED_FAILURES: usize = 5;

/// Tolerances and switches of the tolerant comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Maximum accepted relative difference `|a-b|/max(|a|,|b|)`
    /// (default `1e-3`, i.e. 0.1 %, as in fpdiff.py).
    pub rel_tol: f64,
    /// Numbers with `|x| <= zero_tol` on both sides are considered equal
    /// (default `1e-14`).
    pub zero_tol: f64,
    /// Ignore the first line of both files (default `false`).
    pub skip_first_line: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self { rel_tol: 1e-3, zero_tol: 1e-14, skip_first_line: false }
    }
}

impl Options {
    /// Default options for comparing the given file: like MercuryDPM, the
    /// first line of `.restart` files is skipped.
    pub fn for_file(path: &Path) -> Self {
        Self { skip_first_line: path.extension().is_some_and(|e| e == "restart"), ..Self::default() }
    }

    /// Builder: sets [`Options::rel_tol`].
    pub fn rel_tol(mut self, rel_tol: f64) -> Self {
        self.rel_tol = rel_tol;
        self
    }

    /// Builder: sets [`Options::zero_tol`].
    pub fn zero_tol(mut self, zero_tol: f64) -> Self {
        self.zero_tol = zero_tol;
        self
    }

    /// Builder: sets [`Options::skip_first_line`].
    pub fn skip_first_line(mut self, skip: bool) -> Self {
        self.skip_first_line = skip;
        self
    }
}

/// One reason why two files differ. Line and column numbers are 1-based and
/// refer to the original files (a skipped first line still counts as line 1).
#[derive(Debug, Clone, PartialEq)]
pub enum Mismatch {
    /// The files have a different number of lines.
    LineCount {
        /// Lines in the left (gold) file.
        left: usize,
        /// Lines in the right (new) file.
        right: usize,
    },
    /// A line has a different number of whitespace-separated tokens.
    TokenCount {
        /// Line number.
        line: usize,
        /// Tokens on the left line.
        left: usize,
        /// Tokens on the right line.
        right: usize,
    },
    /// Two tokens differ and at least one of them is not a number.
    Text {
        /// Line number.
        line: usize,
        /// Token index on the line.
        column: usize,
        /// Left token.
        left: String,
        /// Right token.
        right: String,
    },
    /// Two numeric tokens differ by more than the tolerance.
    Numeric {
        /// Line number.
        line: usize,
        /// Token index on the line.
        column: usize,
        /// Left token.
        left: String,
        /// Right token.
        right: String,
        /// Relative difference `|a-b|/max(|a|,|b|)`.
        rel_diff: f64,
    },
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mismatch::LineCount { left, right } => {
                write!(f, "different number of lines: {left} vs {right}")
            }
            Mismatch::TokenCount { line, left, right } => {
                write!(f, "line {line}: different number of tokens: {left} vs {right}")
            }
            Mismatch::Text { line, column, left, right } => {
                write!(f, "line {line}, token {column}: '{left}' vs '{right}' (text)")
            }
            Mismatch::Numeric { line, column, left, right, rel_diff } => {
                write!(f, "line {line}, token {column}: {left} vs {right} (rel diff {rel_diff:.3e})")
            }
        }
    }
}

/// Result of a tolerant comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct FpdiffReport {
    /// `true` if no mismatch was found.
    pub passed: bool,
    /// Number of line pairs compared (excluding a skipped first line and
    /// excess lines of the longer file).
    pub lines_compared: usize,
    /// Largest relative difference among numeric token pairs that were not
    /// both ~zero (0 if there were none), including failing pairs.
    pub max_rel_diff: f64,
    /// Total number of mismatches found.
    pub n_failures: usize,
    /// The first (at most [`MAX_REPORTED_FAILURES`]) mismatches.
    pub failures: Vec<Mismatch>,
    /// The options used.
    pub options: Options,
}

impl FpdiffReport {
    /// Converts the report into a [`Check`]: measured is the maximum
    /// relative difference (or the number of mismatches if there were
    /// structural ones), limit is the relative tolerance, and on failure the
    /// detail lists the first mismatches.
    pub fn to_check(&self, group: impl Into<String>, name: impl Into<String>) -> Check {
        let structural = self.failures.iter().any(|m| !matches!(m, Mismatch::Numeric { .. }));
        let measured = if structural {
            format!("{} mismatches", self.n_failures)
        } else {
            format!("{:.2e} rel", self.max_rel_diff)
        };
        let check = Check::new(group, name, measured, format!("<= {:e} rel", self.options.rel_tol), self.passed);
        if self.passed { check } else { check.with_detail(self.to_string()) }
    }
}

impl fmt::Display for FpdiffReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} lines compared, max rel diff {:.3e} (tol {:e}, zero {:e})",
            if self.passed { "PASS" } else { "FAIL" },
            self.lines_compared,
            self.max_rel_diff,
            self.options.rel_tol,
            self.options.zero_tol,
        )?;
        if !self.passed {
            write!(f, ", {} mismatches", self.n_failures)?;
            for m in &self.failures {
                write!(f, "\n  {m}")?;
            }
            if self.n_failures > self.failures.len() {
                write!(f, "\n  ... and {} more", self.n_failures - self.failures.len())?;
            }
        }
        Ok(())
    }
}

/// Accumulates mismatches while comparing.
struct Collector {
    n_failures: usize,
    failures: Vec<Mismatch>,
}

impl Collector {
    fn add(&mut self, m: Mismatch) {
        self.n_failures += 1;
        if self.failures.len() < MAX_REPORTED_FAILURES {
            self.failures.push(m);
        }
    }
}

/// Compares two texts (`left` is the gold/reference, `right` the new output).
pub fn compare_str(left: &str, right: &str, options: &Options) -> FpdiffReport {
    let skip = usize::from(options.skip_first_line);
    let left_lines: Vec<&str> = left.lines().collect();
    let right_lines: Vec<&str> = right.lines().collect();

    let mut col = Collector { n_failures: 0, failures: Vec::new() };
    let mut max_rel_diff = 0.0_f64;
    let mut lines_compared = 0;

    if left_lines.len() != right_lines.len() {
        col.add(Mismatch::LineCount { left: left_lines.len(), right: right_lines.len() });
    }

    for (idx, (l, r)) in left_lines.iter().zip(&right_lines).enumerate().skip(skip) {
        let line = idx + 1;
        lines_compared += 1;
        if l == r {
            continue;
        }
        let lt: Vec<&str> = l.split_whitespace().collect();
        let rt: Vec<&str> = r.split_whitespace().collect();
        if lt.len() != rt.len() {
            col.add(Mismatch::TokenCount { line, left: lt.len(), right: rt.len() });
            continue;
        }
        for (cidx, (a, b)) in lt.iter().zip(&rt).enumerate() {
            let column = cidx + 1;
            match compare_tokens(a, b, options) {
                TokenOutcome::Equal => {}
                TokenOutcome::Numeric { rel_diff, ok } => {
                    // A NaN makes the reported maximum NaN, and fails below.
                    max_rel_diff = nan_max(max_rel_diff, rel_diff);
                    if !ok {
                        col.add(Mismatch::Numeric {
                            line,
                            column,
                            left: (*a).to_owned(),
                            right: (*b).to_owned(),
                            rel_diff,
                        });
                    }
                }
                TokenOutcome::TextDiffers => {
                    col.add(Mismatch::Text { line, column, left: (*a).to_owned(), right: (*b).to_owned() })
                }
            }
        }
    }

    FpdiffReport {
        passed: col.n_failures == 0,
        lines_compared,
        max_rel_diff,
        n_failures: col.n_failures,
        failures: col.failures,
        options: *options,
    }
}

/// Outcome of comparing two tokens.
enum TokenOutcome {
    /// Identical, or both numeric and ~zero.
    Equal,
    /// Both numeric, not both ~zero.
    Numeric { rel_diff: f64, ok: bool },
    /// Different and at least one is not numeric.
    TextDiffers,
}

fn compare_tokens(a: &str, b: &str, options: &Options) -> TokenOutcome {
    if a == b {
        return TokenOutcome::Equal;
    }
    let (Ok(x), Ok(y)) = (a.parse::<f64>(), b.parse::<f64>()) else {
        return TokenOutcome::TextDiffers;
    };
    if x.abs() <= options.zero_tol && y.abs() <= options.zero_tol {
        return TokenOutcome::Equal;
    }
    let rel_diff = relative_difference(x, y);
    TokenOutcome::Numeric { rel_diff, ok: rel_diff <= options.rel_tol }
}

/// Relative difference `|a-b| / max(|a|,|b|)` as used by fpdiff.py
/// (0 if both are exactly zero; NaN if either is NaN or both are infinite).
pub fn relative_difference(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        return f64::NAN;
    }
    let scale = a.abs().max(b.abs());
    if scale == 0.0 { 0.0 } else { (a - b).abs() / scale }
}

fn read_text(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// Compares two files (`gold` is the reference, `new` the fresh output).
pub fn compare_files(gold: &Path, new: &Path, options: &Options) -> anyhow::Result<FpdiffReport> {
    Ok(compare_str(&read_text(gold)?, &read_text(new)?, options))
}

/// Where two byte sequences first differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExactMismatch {
    /// Byte offset of the first difference (= length of the shorter input if
    /// one is a prefix of the other).
    pub offset: usize,
    /// 1-based line number containing the first difference.
    pub line: usize,
    /// Length of the left input in bytes.
    pub left_len: usize,
    /// Length of the right input in bytes.
    pub right_len: usize,
}

impl fmt::Display for ExactMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "first difference at byte {} (line {}); sizes {} vs {} bytes",
            self.offset, self.line, self.left_len, self.right_len
        )
    }
}

/// Exact byte comparison; `None` if identical.
pub fn compare_exact(left: &[u8], right: &[u8]) -> Option<ExactMismatch> {
    let common = left.iter().zip(right).position(|(a, b)| a != b).unwrap_or(left.len().min(right.len()));
    if common == left.len() && common == right.len() {
        return None;
    }
    let line = 1 + left[..common].iter().filter(|&&c| c == b'\n').count();
    Some(ExactMismatch { offset: common, line, left_len: left.len(), right_len: right.len() })
}

/// Exact byte comparison of two files; `None` if identical.
pub fn compare_files_exact(left: &Path, right: &Path) -> anyhow::Result<Option<ExactMismatch>> {
    let a = std::fs::read(left).with_context(|| format!("reading {}", left.display()))?;
    let b = std::fs::read(right).with_context(|| format!("reading {}", right.display()))?;
    Ok(compare_exact(&a, &b))
}

/// Compares every regular file below `gold_dir` (recursively) with the file
/// at the same relative path below `out_dir`, using [`Options::for_file`]
/// adjusted by `adjust` (pass `|o| o` for the defaults).
///
/// Returns one [`Check`] per gold file, named by its relative path (with `/`
/// separators), in sorted order. A missing output file is a failing check.
/// Files present only in `out_dir` are ignored. Errors only if `gold_dir`
/// cannot be listed.
pub fn compare_dirs(
    group: &str,
    gold_dir: &Path,
    out_dir: &Path,
    adjust: impl Fn(Options) -> Options,
) -> anyhow::Result<Vec<Check>> {
    let mut files = Vec::new();
    list_files(gold_dir, Path::new(""), &mut files)?;
    files.sort();
    let checks = files
        .into_iter()
        .map(|rel| {
            let name = rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/");
            let gold = gold_dir.join(&rel);
            let new = out_dir.join(&rel);
            if !new.is_file() {
                return Check::fail(group, name, "missing", "present")
                    .with_detail(format!("expected output file {}", new.display()));
            }
            let options = adjust(Options::for_file(&rel));
            match compare_files(&gold, &new, &options) {
                Ok(report) => report.to_check(group, name),
                Err(err) => Check::from_error(group, name, &err),
            }
        })
        .collect();
    Ok(checks)
}

fn list_files(root: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let dir = root.join(rel);
    for entry in std::fs::read_dir(&dir).with_context(|| format!("listing {}", dir.display()))? {
        let entry = entry.with_context(|| format!("listing {}", dir.display()))?;
        let child = rel.join(entry.file_name());
        let ty = entry.file_type()?;
        if ty.is_dir() {
            list_files(root, &child, out)?;
        } else if root.join(&child).is_file() {
            out.push(child);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmp(a: &str, b: &str) -> FpdiffReport {
        compare_str(a, b, &Options::default())
    }

    #[test]
    fn identical_lines_pass() {
        let r = cmp("a 1 2\nb 3\n", "a 1 2\nb 3\n");
        assert!(r.passed);
        assert_eq!(r.lines_compared, 2);
        assert_eq!(r.max_rel_diff, 0.0);
        assert!(r.failures.is_empty());
    }

    #[test]
    fn tiny_numbers_pass_as_zero() {
        let r = cmp("x 1e-15\n", "x -3e-15\n");
        assert!(r.passed, "{r}");
        // Both ~zero: does not contribute to the maximum.
        assert_eq!(r.max_rel_diff, 0.0);
    }

    #[test]
    fn zero_vs_nonzero_fails() {
        let r = cmp("0\n", "1e-10\n");
        assert!(!r.passed);
    }

    #[test]
    fn small_relative_difference_passes() {
        let r = cmp("1.0 2\n", "1.0005 2\n");
        assert!(r.passed, "{r}");
        assert!((r.max_rel_diff - 0.0005 / 1.0005).abs() < 1e-12);
    }

    #[test]
    fn large_relative_difference_fails() {
        let r = cmp("t 1.0\n", "t 1.002\n");
        assert!(!r.passed);
        assert_eq!(r.n_failures, 1);
        match &r.failures[0] {
            Mismatch::Numeric { line, column, left, right, rel_diff } => {
                assert_eq!((*line, *column), (1, 2));
                assert_eq!((left.as_str(), right.as_str()), ("1.0", "1.002"));
                assert!((rel_diff - 0.002 / 1.002).abs() < 1e-12);
            }
            other => panic!("unexpected {other:?}"),
        }
        let text = r.to_string();
        assert!(text.contains("line 1, token 2: 1.0 vs 1.002"), "{text}");
    }

    #[test]
    fn text_must_match_exactly() {
        let r = cmp("abc 1\n", "abd 1\n");
        assert!(!r.passed);
        assert!(matches!(r.failures[0], Mismatch::Text { line: 1, column: 1, .. }));
        // Number vs text also fails.
        assert!(!cmp("1.0\n", "one\n").passed);
    }

    #[test]
    fn whitespace_differences_are_ignored() {
        assert!(cmp("1  2\t3\n", " 1 2 3\n").passed);
    }

    #[test]
    fn line_count_mismatch_fails() {
        let r = cmp("1\n2\n", "1\n");
        assert!(!r.passed);
        assert_eq!(r.failures[0], Mismatch::LineCount { left: 2, right: 1 });
        assert_eq!(r.lines_compared, 1);
    }

    #[test]
    fn token_count_mismatch_fails() {
        let r = cmp("1 2\n", "1 2 3\n");
        assert!(!r.passed);
        assert_eq!(r.failures[0], Mismatch::TokenCount { line: 1, left: 2, right: 3 });
    }

    #[test]
    fn skip_first_line() {
        let a = "restart_version 1.0 rev abc\n1 2 3\n";
        let b = "restart_version 1.0 rev xyz\n1 2 3\n";
        assert!(!cmp(a, b).passed);
        let r = compare_str(a, b, &Options::default().skip_first_line(true));
        assert!(r.passed, "{r}");
        assert_eq!(r.lines_compared, 1);
        // Line numbers still refer to the original file.
        let r = compare_str(a, "x\n1 2 4\n", &Options::default().skip_first_line(true));
        assert!(matches!(r.failures[0], Mismatch::Numeric { line: 2, .. }));
        assert!(Options::for_file(Path::new("a/b.restart")).skip_first_line);
        assert!(!Options::for_file(Path::new("a/b.data")).skip_first_line);
    }

    #[test]
    fn at_most_five_failures_reported() {
        let a = "1\n".repeat(10);
        let b = "2\n".repeat(10);
        let r = cmp(&a, &b);
        assert_eq!(r.n_failures, 10);
        assert_eq!(r.failures.len(), MAX_REPORTED_FAILURES);
        assert!(r.to_string().contains("and 5 more"));
        assert!((r.max_rel_diff - 0.5).abs() < 1e-15);
    }

    #[test]
    fn nan_handling() {
        assert!(cmp("nan\n", "nan\n").passed);
        assert!(!cmp("nan\n", "1\n").passed);
        assert!(!cmp("inf\n", "1e300\n").passed);
    }

    #[test]
    fn to_check_fields() {
        let c = cmp("1.0\n", "1.0005\n").to_check("case", "out.data");
        assert!(c.passed);
        assert_eq!(c.limit, "<= 1e-3 rel");
        assert!(c.measured.ends_with(" rel"));
        let c = cmp("1\n", "1\n2\n").to_check("case", "out.data");
        assert!(!c.passed);
        assert_eq!(c.measured, "1 mismatches");
        assert!(c.detail.unwrap().contains("different number of lines"));
    }

    #[test]
    fn exact_comparison() {
        assert_eq!(compare_exact(b"abc\n", b"abc\n"), None);
        let m = compare_exact(b"a\nbc\n", b"a\nbd\n").unwrap();
        assert_eq!((m.offset, m.line), (3, 2));
        let m = compare_exact(b"abc", b"abcd").unwrap();
        assert_eq!((m.offset, m.left_len, m.right_len), (3, 3, 4));
        // Numerically equal but textually different is NOT exact.
        assert!(compare_exact(b"1.0", b"1.00").is_some());
    }

    #[test]
    fn directory_comparison() {
        let base = std::env::temp_dir().join(format!("xtask-fpdiff-{}", std::process::id()));
        let gold = base.join("gold");
        let out = base.join("out");
        std::fs::create_dir_all(gold.join("sub")).unwrap();
        std::fs::create_dir_all(out.join("sub")).unwrap();
        std::fs::write(gold.join("a.data"), "1 2\n").unwrap();
        std::fs::write(out.join("a.data"), "1 2.0000001\n").unwrap();
        std::fs::write(gold.join("sub/b.restart"), "rev 1\nx 3\n").unwrap();
        std::fs::write(out.join("sub/b.restart"), "rev 2\nx 3\n").unwrap();
        std::fs::write(gold.join("c.ene"), "5\n").unwrap();
        let checks = compare_dirs("case", &gold, &out, |o| o).unwrap();
        std::fs::remove_dir_all(&base).unwrap();
        let summary: Vec<(&str, bool)> = checks.iter().map(|c| (c.name.as_str(), c.passed)).collect();
        assert_eq!(summary, [("a.data", true), ("c.ene", false), ("sub/b.restart", true)]);
        assert_eq!(checks[1].measured, "missing");
    }

    #[test]
    fn exact_files() {
        let base = std::env::temp_dir().join(format!("xtask-exact-{}", std::process::id()));
        std::fs::create_dir_all(&base).unwrap();
        std::fs::write(base.join("a"), "x\n").unwrap();
        std::fs::write(base.join("b"), "x\n").unwrap();
        std::fs::write(base.join("c"), "y\n").unwrap();
        let same = compare_files_exact(&base.join("a"), &base.join("b")).unwrap();
        let diff = compare_files_exact(&base.join("a"), &base.join("c")).unwrap();
        let missing = compare_files_exact(&base.join("a"), &base.join("zzz"));
        std::fs::remove_dir_all(&base).unwrap();
        assert_eq!(same, None);
        assert!(diff.is_some());
        assert!(missing.is_err());
    }
}
