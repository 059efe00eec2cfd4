//! Running `cargo test` and turning libtest's output into [`Check`]s.
//!
//! The command's output is streamed to the terminal while it runs and parsed
//! afterwards:
//!
//! * `     Running unittests src/lib.rs (target/release/deps/foo-0123…)` and
//!   `   Doc-tests foo` lines tell which test binary the following lines
//!   belong to;
//! * `test some::name ... FAILED` lines name failed tests;
//! * `---- some::name stdout ----` blocks hold their captured output;
//! * `test result: ok. 12 passed; 0 failed; 1 ignored; …` (or `FAILED.`)
//!   lines carry the counts.
//!
//! [`run_tool`] (re-exported here from [`crate::util`]) covers simple
//! pass/fail steps such as `cargo fmt --check` and `cargo clippy`.

use std::ffi::OsStr;
use std::process::Command;

use crate::report::Check;
use crate::util::{TAIL_LINES, describe_status, run_streaming_some, tail, workspace_root};

pub use crate::util::run_tool;

/// Name of the aggregate check produced by [`checks_from_output`].
pub const AGGREGATE_NAME: &str = "all unit/integration tests";

/// Maximum number of lines of a failed test's captured output kept as detail.
const FAILED_TEST_DETAIL_LINES: usize = 40;

/// A test reported as `FAILED` by libtest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FailedTest {
    /// The test binary it belongs to (e.g. `"mercury_core"` or
    /// `"mercury_core (doc)"`), if a `Running`/`Doc-tests` line preceded it.
    pub binary: Option<String>,
    /// The test's name as printed by libtest, e.g. `"tests::energy"`.
    pub name: String,
    /// The test's captured output (`---- name stdout ----` block), if any.
    pub output: Option<String>,
}

impl FailedTest {
    /// `binary: name`, or just `name` if the binary is unknown.
    pub fn full_name(&self) -> String {
        match &self.binary {
            Some(bin) => format!("{bin}: {}", self.name),
            None => self.name.clone(),
        }
    }
}

/// Totals parsed from libtest output.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TestSummary {
    /// Number of `test result:` lines seen (one per test binary run).
    pub result_lines: usize,
    /// Sum of `N passed`.
    pub passed: usize,
    /// Sum of `N failed`.
    pub failed: usize,
    /// Sum of `N ignored`.
    pub ignored: usize,
    /// The failed tests, in output order.
    pub failed_tests: Vec<FailedTest>,
}

/// Parses the (combined stdout+stderr) output of `cargo test`.
pub fn parse_test_output(text: &str) -> TestSummary {
    let mut summary = TestSummary::default();
    let mut binary: Option<String> = None;
    // Captured output blocks, keyed by (binary, test name).
    let mut outputs: Vec<(Option<String>, String, Vec<&str>)> = Vec::new();
    let mut in_block = false;

    for raw in text.lines() {
        let line = raw.trim_end();
        let trimmed = line.trim_start();

        if let Some(rest) = trimmed.strip_prefix("Running ") {
            in_block = false;
            binary = Some(binary_from_running_line(rest));
            continue;
        }
        if let Some(rest) = trimmed.strip_prefix("Doc-tests ") {
            in_block = false;
            binary = Some(format!("{} (doc)", rest.trim()));
            continue;
        }
        if let Some(rest) = trimmed.strip_prefix("test result: ") {
            in_block = false;
            summary.result_lines += 1;
            let (p, f, i) = parse_counts(rest);
            summary.passed += p;
            summary.failed += f;
            summary.ignored += i;
            continue;
        }
        if let Some(name) = line.strip_prefix("---- ").and_then(|l| l.strip_suffix(" stdout ----")) {
            in_block = true;
            outputs.push((binary.clone(), name.to_owned(), Vec::new()));
            continue;
        }
        if in_block {
            if line == "failures:" || line == "successes:" {
                in_block = false;
            } else if let Some((_, _, lines)) = outputs.last_mut() {
                lines.push(raw);
            }
            continue;
        }
        if let Some(name) = line.strip_prefix("test ").and_then(|l| l.strip_suffix(" ... FAILED")) {
            summary.failed_tests.push(FailedTest { binary: binary.clone(), name: name.to_owned(), output: None });
        }
    }

    for test in &mut summary.failed_tests {
        if let Some((_, _, lines)) = outputs.iter().find(|(bin, name, _)| *bin == test.binary && *name == test.name) {
            let text = lines.join("\n");
            let text = text.trim();
            if !text.is_empty() {
                test.output = Some(tail(text, FAILED_TEST_DETAIL_LINES));
            }
        }
    }
    summary
}

/// Extracts a readable binary name from the text after `Running `, e.g.
/// `unittests src/lib.rs (target/release/deps/mercury_core-0123456789abcdef)`
/// becomes `mercury_core`.
fn binary_from_running_line(rest: &str) -> String {
    let path = match (rest.rfind('('), rest.rfind(')')) {
        (Some(open), Some(close)) if open < close => &rest[open + 1..close],
        _ => rest.trim(),
    };
    let file = path.rsplit(['/', '\\']).next().unwrap_or(path);
    let file = file.strip_suffix(".exe").unwrap_or(file);
    match file.rsplit_once('-') {
        Some((stem, hash)) if !stem.is_empty() && hash.len() == 16 && hash.chars().all(|c| c.is_ascii_hexdigit()) => {
            stem.to_owned()
        }
        _ => file.to_owned(),
    }
}

/// Parses `ok. 12 passed; 0 failed; 1 ignored; …` into (passed, failed, ignored).
fn parse_counts(rest: &str) -> (usize, usize, usize) {
    let (mut passed, mut failed, mut ignored) = (0, 0, 0);
    let words: Vec<&str> = rest.split_whitespace().collect();
    for pair in words.windows(2) {
        let Ok(n) = pair[0].parse::<usize>() else {
            continue;
        };
        match pair[1].trim_end_matches([';', ',', '.']) {
            "passed" => passed += n,
            "failed" => failed += n,
            "ignored" => ignored += n,
            _ => {}
        }
    }
    (passed, failed, ignored)
}

/// Turns parsed output plus the process outcome into checks (group `group`):
///
/// * if the process failed and no `test result:` line was seen (typically a
///   compile error), a single failing `"build"` check with the output tail;
/// * otherwise one failing check per failed test, then the aggregate check
///   [`AGGREGATE_NAME`] with measured `"N passed, M failed"`; it passes iff
///   nothing failed, the process succeeded and at least one result line was
///   seen. If the process failed although no test failed (e.g. a test binary
///   crashed), an extra failing `"exit status"` check is added.
pub fn checks_from_output(group: &str, summary: &TestSummary, success: bool, status: &str, output: &str) -> Vec<Check> {
    if !success && summary.result_lines == 0 {
        return vec![Check::fail(group, "build", status, "exit 0").with_detail(tail(output, TAIL_LINES))];
    }
    let mut checks: Vec<Check> = summary
        .failed_tests
        .iter()
        .map(|t| {
            let check = Check::fail(group, t.full_name(), "FAILED", "ok");
            match &t.output {
                Some(out) => check.with_detail(out.clone()),
                None => check,
            }
        })
        .collect();

    let measured = format!("{} passed, {} failed", summary.passed, summary.failed);
    let mut aggregate = Check::new(
        group,
        AGGREGATE_NAME,
        measured,
        "0 failed",
        success && summary.failed == 0 && summary.result_lines > 0,
    );
    if summary.result_lines == 0 {
        aggregate = aggregate.with_detail("no `test result:` lines found in the output");
    } else if summary.ignored > 0 {
        aggregate = aggregate.with_detail(format!("{} ignored", summary.ignored));
    }
    checks.push(aggregate);

    if !success && summary.failed == 0 {
        checks.push(Check::fail(group, "exit status", status, "exit 0").with_detail(tail(output, TAIL_LINES)));
    }
    checks
}

/// Runs `cmd args...` (e.g. `cargo test --workspace --release --no-fail-fast`)
/// in the workspace root, streaming its output, and returns the checks
/// described in [`checks_from_output`].
///
/// Pass `--no-fail-fast` if all test binaries should run even when one fails.
pub fn run_tests<S: AsRef<OsStr>>(group: &str, cmd: &str, args: &[S]) -> Vec<Check> {
    let mut command = Command::new(cmd);
    command.args(args).current_dir(workspace_root());
    // One line per passing test would be hundreds of lines: the terminal gets the binaries,
    // their totals and whatever fails (the log file and the report get everything).
    match run_streaming_some(command, show_test_line) {
        Ok(cap) => {
            let summary = parse_test_output(&cap.output);
            checks_from_output(group, &summary, cap.status.success(), &describe_status(&cap.status), &cap.output)
        }
        Err(err) => vec![Check::from_error(group, "run", &err)],
    }
}

/// Whether a line of `cargo test`'s output is echoed: not a passing or ignored test, not
/// `running N tests`, not blank.
pub fn show_test_line(line: &str) -> bool {
    let t = line.trim();
    !(t.is_empty()
        || t.starts_with("running ")
        || t.starts_with("test ") && (t.ends_with(" ... ok") || t.ends_with(" ... ignored")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passing_tests_are_not_echoed() {
        assert!(!show_test_line("test a::ok ... ok"));
        assert!(!show_test_line("test crates/x/src/lib.rs - (line 16) ... ok"));
        assert!(!show_test_line("running 3 tests"));
        assert!(show_test_line("test a::bad ... FAILED"));
        assert!(show_test_line("test result: ok. 3 passed; 0 failed; 0 ignored"));
        assert!(show_test_line("     Running unittests src/lib.rs (target/release/deps/x-0123)"));
    }

    const SAMPLE: &str = "\
   Compiling mercury-core v0.0.0 (/work/main/crates/mercury-core)
    Finished `release` profile [optimized + debuginfo] target(s) in 3.2s
     Running unittests src/lib.rs (target/release/deps/mercury_core-0123456789abcdef)

running 3 tests
test a::ok ... ok
test a::bad ... FAILED
test a::slow ... ignored

failures:

---- a::bad stdout ----

thread 'a::bad' panicked at crates/mercury-core/src/a.rs:10:5:
assertion `left == right` failed
note: run with `RUST_BACKTRACE=1` environment variable to display a backtrace


failures:
    a::bad

test result: FAILED. 1 passed; 1 failed; 1 ignored; 0 measured; 0 filtered out; finished in 0.01s

     Running tests/energy.rs (target/release/deps/energy-fedcba9876543210)

running 12 tests
test result: ok. 12 passed; 0 failed; 0 ignored; 0 measured; 0 filtered out; finished in 0.50s

   Doc-tests mercury_core

running 2 tests
test crates/mercury-core/src/lib.rs - Foo (line 3) ... FAILED
test crates/mercury-core/src/lib.rs - Bar (line 9) ... ok

test result: FAILED. 1 passed; 1 failed; 0 ignored; 0 measured; 0 filtered out; finished in 0.1s

error: 2 targets failed:
";

    #[test]
    fn parses_counts_and_failures() {
        let s = parse_test_output(SAMPLE);
        assert_eq!(s.result_lines, 3);
        assert_eq!((s.passed, s.failed, s.ignored), (14, 2, 1));
        assert_eq!(s.failed_tests.len(), 2);
        assert_eq!(s.failed_tests[0].full_name(), "mercury_core: a::bad");
        let out = s.failed_tests[0].output.as_deref().unwrap();
        assert!(out.contains("panicked at"), "{out}");
        assert!(!out.contains("failures:"));
        assert_eq!(s.failed_tests[1].full_name(), "mercury_core (doc): crates/mercury-core/src/lib.rs - Foo (line 3)");
        assert_eq!(s.failed_tests[1].output, None);
    }

    #[test]
    fn checks_for_failures() {
        let s = parse_test_output(SAMPLE);
        let checks = checks_from_output("cargo test", &s, false, "exit 101", SAMPLE);
        assert_eq!(checks.len(), 3);
        assert!(checks.iter().all(|c| !c.passed));
        let agg = checks.last().unwrap();
        assert_eq!(agg.name, AGGREGATE_NAME);
        assert_eq!(agg.measured, "14 passed, 2 failed");
    }

    #[test]
    fn all_ok() {
        let text = "test result: ok. 5 passed; 0 failed; 0 ignored; 0 measured; 0 filtered out\n";
        let s = parse_test_output(text);
        let checks = checks_from_output("cargo test", &s, true, "exit 0", text);
        assert_eq!(checks.len(), 1);
        assert!(checks[0].passed);
        assert_eq!(checks[0].measured, "5 passed, 0 failed");
    }

    #[test]
    fn compile_error() {
        let text = "error[E0425]: cannot find value `x`\nerror: could not compile `foo`\n";
        let s = parse_test_output(text);
        let checks = checks_from_output("cargo test", &s, false, "exit 101", text);
        assert_eq!(checks.len(), 1);
        assert_eq!(checks[0].name, "build");
        assert!(!checks[0].passed);
        assert!(checks[0].detail.as_deref().unwrap().contains("could not compile"));
    }

    #[test]
    fn crash_without_failed_tests() {
        let text = "test result: ok. 5 passed; 0 failed; 0 ignored\n\
                    error: test failed, to rerun pass `-p foo --lib`\n";
        let s = parse_test_output(text);
        let checks = checks_from_output("cargo test", &s, false, "exit 101", text);
        assert_eq!(checks.len(), 2);
        assert!(!checks[0].passed);
        assert_eq!(checks[1].name, "exit status");
    }

    #[test]
    fn no_result_lines_is_a_failure() {
        let s = parse_test_output("");
        let checks = checks_from_output("cargo test", &s, true, "exit 0", "");
        assert_eq!(checks.len(), 1);
        assert!(!checks[0].passed);
    }

    #[test]
    fn binary_names() {
        assert_eq!(
            binary_from_running_line("unittests src/main.rs (target/release/deps/xtask-0a1b2c3d4e5f6789)"),
            "xtask"
        );
        assert_eq!(binary_from_running_line(r"tests\it.rs (target\release\deps\it-00ff00ff00ff00ff.exe)"), "it");
        assert_eq!(binary_from_running_line("something odd"), "something odd");
    }

    #[cfg(unix)]
    #[test]
    fn run_tests_with_fake_command() {
        let script = "echo 'test x ... FAILED'; \
                      echo 'test result: FAILED. 0 passed; 1 failed; 0 ignored' >&2; exit 101";
        let checks = run_tests("g", "sh", &["-c", script]);
        assert_eq!(checks.len(), 2);
        assert_eq!(checks[0].name, "x");
        assert_eq!(checks[1].measured, "0 passed, 1 failed");
    }
}
