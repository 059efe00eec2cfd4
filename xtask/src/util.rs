//! Workspace paths, running driver binaries and streaming child processes.

use std::ffi::OsStr;
use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Output};

use anyhow::{Context as _, bail};

use crate::report::Check;

/// Number of output lines kept in the detail of a failed tool run.
pub const TAIL_LINES: usize = 40;

/// The workspace root (the parent of the `xtask` directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives inside the workspace root").to_path_buf()
}

/// The cargo target directory: `$CARGO_TARGET_DIR` if set (relative paths
/// are taken relative to the workspace root), else `<root>/target`.
pub fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) if !dir.is_empty() => workspace_root().join(dir),
        _ => workspace_root().join("target"),
    }
}

/// Output directory of a fulltest case: `<target>/fulltest/<case>`.
pub fn fulltest_dir(case: &str) -> PathBuf {
    target_dir().join("fulltest").join(case)
}

/// Gold-file directory of a case: `<root>/testdata/<case>`.
pub fn testdata_dir(case: &str) -> PathBuf {
    workspace_root().join("testdata").join(case)
}

/// The cargo executable to use for child invocations: `$CARGO` (set by
/// `cargo run`) or plain `cargo`.
pub fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned())
}

/// Path of a release binary of the workspace: `<target>/release/<bin>`.
pub fn release_binary(bin_name: &str) -> PathBuf {
    target_dir().join("release").join(format!("{bin_name}{}", std::env::consts::EXE_SUFFIX))
}

/// Runs the already built release binary `bin_name` with `args` in `cwd`
/// (created if missing) and captures its output.
///
/// Errors if the binary does not exist (run [`build_release_bins`] first),
/// cannot be started, or exits unsuccessfully; the error then contains the
/// tail of its stderr/stdout.
pub fn run_binary<S: AsRef<OsStr>>(bin_name: &str, args: &[S], cwd: &Path) -> anyhow::Result<Output> {
    let bin = release_binary(bin_name);
    if !bin.is_file() {
        bail!("binary {} not found; build it with `cargo build --release --workspace --bins`", bin.display());
    }
    std::fs::create_dir_all(cwd).with_context(|| format!("creating {}", cwd.display()))?;
    let output = Command::new(&bin)
        .args(args)
        .current_dir(cwd)
        .output()
        .with_context(|| format!("starting {}", bin.display()))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let stdout = String::from_utf8_lossy(&output.stdout);
        bail!(
            "{bin_name} failed ({}) in {}\n--- stderr (tail) ---\n{}\n--- stdout (tail) ---\n{}",
            describe_status(&output.status),
            cwd.display(),
            tail(&stderr, TAIL_LINES),
            tail(&stdout, TAIL_LINES),
        );
    }
    Ok(output)
}

/// Builds all binaries of the workspace in release mode
/// (`cargo build --release --workspace --bins`), as a check in group
/// `"build"`.
pub fn build_release_bins() -> Check {
    run_tool("build", "release binaries", &cargo(), &["build", "--release", "--workspace", "--bins"])
}

/// Runs `cmd args...` in the workspace root (output streamed) and turns the
/// exit status into a check: pass iff the exit code is 0; on failure the
/// detail holds the last [`TAIL_LINES`] lines of the combined output.
///
/// Meant for steps like `cargo fmt --all --check` or
/// `cargo clippy --workspace --all-targets --release -- -D warnings`.
pub fn run_tool<S: AsRef<OsStr>>(group: &str, name: &str, cmd: &str, args: &[S]) -> Check {
    let mut command = Command::new(cmd);
    command.args(args).current_dir(workspace_root());
    let shown = display_command(&command);
    match run_streaming(command) {
        Ok(cap) if cap.status.success() => Check::pass(group, name, "exit 0", "exit 0"),
        Ok(cap) => Check::fail(group, name, describe_status(&cap.status), "exit 0")
            .with_detail(format!("$ {shown}\n{}", tail(&cap.output, TAIL_LINES))),
        Err(err) => Check::fail(group, name, "not run", "exit 0").with_detail(format!("$ {shown}\n{err:#}")),
    }
}

/// Output of a child process run by [`run_streaming`].
#[derive(Debug, Clone)]
pub struct Captured {
    /// Exit status of the child.
    pub status: ExitStatus,
    /// Combined stdout and stderr, in the order the child wrote them
    /// (decoded lossily as UTF-8, terminal escape sequences removed).
    pub output: String,
}

/// Runs `command` with stdout and stderr merged into one pipe, echoing every
/// line to our stdout as it arrives (so the user sees progress) while
/// capturing it. Stdin is inherited.
pub fn run_streaming(command: Command) -> anyhow::Result<Captured> {
    run_streaming_some(command, |_| true)
}

/// [`run_streaming`] echoing only the lines `show` accepts (each cut to [`ECHO_WIDTH`]
/// columns), capturing all of them; every line also goes to the log file
/// `target/fulltest/log.txt` when [`start_log`] opened it.
pub fn run_streaming_some(mut command: Command, show: impl Fn(&str) -> bool) -> anyhow::Result<Captured> {
    let shown = display_command(&command);
    let (reader, writer) = std::io::pipe().context("creating pipe")?;
    let writer_err = writer.try_clone().context("cloning pipe")?;
    command.stdout(writer).stderr(writer_err);
    let mut child = command.spawn().with_context(|| format!("starting `{shown}`"))?;
    // The Command holds the write ends of the pipe; drop it so that reading
    // reaches EOF once the child (and its descendants) close theirs.
    drop(command);

    let mut output = String::new();
    let mut reader = BufReader::new(reader);
    let mut buf = Vec::new();
    loop {
        buf.clear();
        let n = reader.read_until(b'\n', &mut buf).with_context(|| format!("reading output of `{shown}`"))?;
        if n == 0 {
            break;
        }
        let line = strip_ansi(&String::from_utf8_lossy(&buf));
        log(&line);
        if show(line.trim_end()) {
            echo(fit(&line).as_bytes());
        }
        output.push_str(&line);
    }
    let status = child.wait().with_context(|| format!("waiting for `{shown}`"))?;
    Ok(Captured { status, output })
}

/// Terminal width the streamed output is cut to (the full lines are in the log and the
/// captured output).
pub const ECHO_WIDTH: usize = 100;

/// `line` cut to [`ECHO_WIDTH`] characters (with `...`), keeping its newline.
pub fn fit(line: &str) -> String {
    let body = line.trim_end_matches(['\n', '\r']);
    if body.chars().count() <= ECHO_WIDTH {
        return format!("{body}\n");
    }
    let cut: String = body.chars().take(ECHO_WIDTH - 3).collect();
    format!("{cut}...\n")
}

static LOG: std::sync::Mutex<Option<std::fs::File>> = std::sync::Mutex::new(None);

/// Opens (truncating) the log of everything fulltest's tools print, `path`.
pub fn start_log(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let f = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    if let Ok(mut l) = LOG.lock() {
        *l = Some(f);
    }
    Ok(())
}

/// Appends `text` to the log opened by [`start_log`] (nothing without one).
pub fn log(text: &str) {
    use std::io::Write as _;
    if let Ok(mut l) = LOG.lock()
        && let Some(f) = l.as_mut()
    {
        let _ = f.write_all(text.as_bytes());
    }
}

/// Echoes child output to our stdout. Write errors (e.g. a closed pipe) are
/// ignored: they must not abort the run.
#[cfg(not(test))]
fn echo(bytes: &[u8]) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(bytes);
    let _ = out.flush();
}

/// Test variant: goes through `print!` so libtest's output capture applies.
#[cfg(test)]
fn echo(bytes: &[u8]) {
    print!("{}", String::from_utf8_lossy(bytes));
}

/// Removes terminal escape sequences (colours etc.) from `text`: CSI
/// sequences (`ESC [ ... final`), charset selections (`ESC ( B`) and other
/// two-byte `ESC x` sequences.
pub fn strip_ansi(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c != '\u{1b}' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('[') => {
                for c in chars.by_ref() {
                    if ('\u{40}'..='\u{7e}').contains(&c) {
                        break;
                    }
                }
            }
            Some('(' | ')') => {
                chars.next();
            }
            _ => {}
        }
    }
    out
}

/// The last `n` lines of `text`, joined with newlines.
pub fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let start = lines.len().saturating_sub(n);
    let mut out = String::new();
    if start > 0 {
        out.push_str(&format!("[... {start} lines omitted ...]\n"));
    }
    out.push_str(&lines[start..].join("\n"));
    out
}

/// Short human description of an exit status, e.g. `"exit 101"`.
pub fn describe_status(status: &ExitStatus) -> String {
    match status.code() {
        Some(code) => format!("exit {code}"),
        None => format!("{status}"),
    }
}

/// The command line of `command` as a display string (program and args).
fn display_command(command: &Command) -> String {
    std::iter::once(command.get_program())
        .chain(command.get_args())
        .map(|s| s.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_contains_workspace_manifest() {
        let root = workspace_root();
        assert!(root.join("Cargo.toml").is_file());
        assert!(root.join("xtask").is_dir());
        assert!(fulltest_dir("x").ends_with("fulltest/x"));
        assert!(testdata_dir("x").ends_with("testdata/x"));
    }

    #[test]
    fn strips_escape_sequences() {
        assert_eq!(strip_ansi("\u{1b}[31m-fn x\n\u{1b}(B\u{1b}[m\u{1b}[32m+fn y\u{1b}(B\u{1b}[m"), "-fn x\n+fn y");
        assert_eq!(strip_ansi("plain ünïcode"), "plain ünïcode");
    }

    #[test]
    fn tail_keeps_last_lines() {
        assert_eq!(tail("a\nb\nc\n", 2), "[... 1 lines omitted ...]\nb\nc");
        assert_eq!(tail("a\nb", 5), "a\nb");
        assert_eq!(tail("", 5), "");
    }

    #[cfg(unix)]
    #[test]
    fn streaming_captures_both_streams_in_order() {
        let mut cmd = Command::new("sh");
        cmd.args(["-c", "echo one; echo two >&2; echo three; exit 3"]);
        let cap = run_streaming(cmd).unwrap();
        assert_eq!(cap.status.code(), Some(3));
        assert_eq!(cap.output, "one\ntwo\nthree\n");
    }

    #[cfg(unix)]
    #[test]
    fn run_tool_exit_codes() {
        let ok = run_tool("g", "true", "sh", &["-c", "exit 0"]);
        assert!(ok.passed);
        let bad = run_tool("g", "false", "sh", &["-c", "echo oops; exit 2"]);
        assert!(!bad.passed);
        assert_eq!(bad.measured, "exit 2");
        assert!(bad.detail.unwrap().contains("oops"));
        let missing = run_tool("g", "missing", "/nonexistent/tool", &["x"]);
        assert!(!missing.passed);
    }

    #[test]
    fn run_binary_missing() {
        let err = run_binary("definitely-not-a-mercury-binary", &["x"], Path::new(".")).unwrap_err();
        assert!(err.to_string().contains("not found"));
    }
}
