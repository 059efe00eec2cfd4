//! Fault injection through the drivers: SIGKILL at random moments and resume (the kill
//! test), SIGINT and SIGTERM, a full disk (`/dev/full`), unwritable output folders, and a
//! particle leaving the domain. The reference of every check is an uninterrupted run of the
//! same scene (bit for bit) or the documented exit code and message.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use rand::{RngExt, SeedableRng};

use crate::cases::Case;
use crate::fpdiff::compare_files_exact;
use crate::report::Check;
use crate::util::{release_binary, run_binary};

/// The fault cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case { name: "fault_kill", gold: false, long: false, run: kill_short },
        Case { name: "fault_kill_long", gold: false, long: true, run: kill_long },
        Case { name: "fault_resume", gold: false, long: false, run: resume_all },
        Case { name: "restart_mismatch", gold: false, long: false, run: restart_mismatch },
        Case { name: "memory_guard", gold: false, long: false, run: memory_guard },
        Case { name: "fault_signals", gold: false, long: false, run: signals },
        Case { name: "fault_disk", gold: false, long: false, run: disk },
        Case { name: "fault_escape", gold: false, long: false, run: escape },
        Case { name: "bad_inputs", gold: false, long: false, run: bad_inputs },
    ]
}

/// The kill-test scene: a periodic 2D granular gas of 300 inelastic disks (collisions
/// through the periodic images from the first step), every file every 50 steps.
const NAME: &str = "free_cooling_2d";
fn scene(tmax: &str) -> Vec<String> {
    [
        "--particles",
        "300",
        "--restitution",
        "0.8",
        "--switch-time",
        "0",
        "--save-count",
        "50",
        "--tmax",
        tmax,
        "--out",
        ".",
        "--quiet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn spawn(bin: &str, args: &[String], dir: &Path) -> anyhow::Result<Child> {
    std::fs::create_dir_all(dir)?;
    Command::new(release_binary(bin))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {bin}"))
}

/// A scene for the kill test.
struct Scene {
    bin: &'static str,
    /// The case's folder (under the case's own).
    dir: &'static str,
    name: &'static str,
    args: fn(&str) -> Vec<String>,
    /// The files compared bit for bit.
    files: &'static [&'static str],
}

/// The periodic granular gas (no `.fstat`).
const COOLING: Scene =
    Scene { bin: "free_cooling", dir: "free_cooling", name: NAME, args: scene, files: &["restart", "data", "ene"] };

/// The seed's free fall (walls, wall contacts, all four files every 500 steps).
const FREE_FALL: Scene = Scene {
    bin: "free_fall",
    dir: "free_fall",
    name: "free_fall",
    args: |tmax| ["--tmax", tmax, "--out", ".", "--quiet"].iter().map(|s| s.to_string()).collect(),
    files: &["restart", "data", "fstat", "ene"],
};

/// The free fall with the trajectory and binary files besides the four (their lengths are in
/// the restart's `fileLengths`: a resumed run cuts them back to the restart point).
const FREE_FALL_TRAJECTORIES: Scene = Scene {
    bin: "free_fall",
    dir: "free_fall_trajectories",
    name: "free_fall",
    args: |tmax| {
        ["--tmax", tmax, "--out", ".", "--quiet", "--files", "data,fstat,ene,restart,xyz,dump,mbin"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    },
    files: &["restart", "data", "fstat", "ene", "xyz", "dump", "mbin"],
};

fn compare_runs(group: &str, what: &str, a: &Path, b: &Path) -> anyhow::Result<Vec<Check>> {
    compare_scene_runs(&COOLING, group, what, a, b)
}

fn compare_scene_runs(sc: &Scene, group: &str, what: &str, a: &Path, b: &Path) -> anyhow::Result<Vec<Check>> {
    let mut checks = Vec::new();
    for ext in sc.files {
        let name = sc.name;
        let (fa, fb) = (a.join(format!("{name}.{ext}")), b.join(format!("{name}.{ext}")));
        let mismatch = compare_files_exact(&fa, &fb)?;
        let same = mismatch.is_none();
        let size = std::fs::metadata(&fb).map(|m| m.len()).unwrap_or(0);
        checks.push(Check::new(
            group,
            format!("{what}: .{ext} = uninterrupted run's"),
            match &mismatch {
                None => format!("identical ({size} bytes)"),
                Some(m) => format!("differs: {m:?}"),
            },
            "identical bytes",
            same,
        ));
    }
    Ok(checks)
}

/// How an interrupted run is stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    /// SIGKILL: no message; continued with the documented command ([`Interruptible::after_kill`]).
    Kill,
    /// SIGTERM: the run finishes its step, writes a restart and prints how to continue;
    /// continued with exactly the command it printed.
    Term,
}

/// A run that is stopped and continued: the command line of the uninterrupted run (run in
/// its folder), the name of its files, and the documented command that continues it after a
/// SIGKILL (which prints nothing).
struct Interruptible {
    /// What the checks call it.
    label: String,
    /// Program and arguments.
    argv: Vec<String>,
    /// `NAME` of `NAME.restart`.
    name: String,
    /// Program and arguments that continue it from `NAME.restart`.
    after_kill: Vec<String>,
}

/// What [`interrupted_run`] did.
struct Interruption {
    /// Each stop: the signal, when it was sent, and the command that continued the run.
    stops: Vec<String>,
    /// Stops that happened (a run can finish before its stop is due).
    done: usize,
    /// Words of a stopped command line missing from the command it printed (every option
    /// that changes the run must carry over).
    dropped: Vec<String>,
}

/// `program args...` in `dir`, stdout discarded, stderr captured.
fn spawn_argv(argv: &[String], dir: &Path) -> anyhow::Result<Child> {
    std::fs::create_dir_all(dir)?;
    Command::new(release_binary(&argv[0]))
        .args(&argv[1..])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {}", argv.join(" ")))
}

/// The first command after `to continue, run` in a stopped run's message, as program and
/// arguments (single-quoted words unquoted).
fn printed_command(stderr: &str) -> Option<Vec<String>> {
    let mut lines = stderr.lines();
    lines.find(|l| l.ends_with("to continue, run"))?;
    let cmd = lines.next()?.trim();
    let mut words: Vec<String> = cmd.split_whitespace().map(|w| w.trim_matches('\'').to_string()).collect();
    // The program as a name (the release binary of that name runs it).
    if let Some(p) = words.first_mut() {
        *p = Path::new(p.as_str()).file_name()?.to_string_lossy().into_owned();
    }
    (!words.is_empty()).then_some(words)
}

/// Runs `run` in `dir`, stopping it by the signals of `plan` at random moments (seeded) within
/// the uninterrupted run's wall time `wall` and continuing it each time (after SIGTERM with the
/// command it printed, after SIGKILL with the documented one, or from scratch when it was
/// stopped before its first restart); the last attempt runs to the end.
fn interrupted_run(
    run: &Interruptible,
    dir: &Path,
    plan: &[Stop],
    wall: Duration,
    rng: &mut rand_pcg::Pcg64,
) -> anyhow::Result<Interruption> {
    let restart = dir.join(format!("{}.restart", run.name));
    let mut argv = run.argv.clone();
    let mut out = Interruption { stops: Vec::new(), done: 0, dropped: Vec::new() };
    let mut attempts = 0;
    loop {
        attempts += 1;
        if attempts > 3 * plan.len() + 3 {
            bail!("{}: no end after {attempts} attempts ({})", run.label, out.stops.join("; "));
        }
        let mut child = spawn_argv(&argv, dir)?;
        let Some(&stop) = plan.get(out.done) else {
            let o = child.wait_with_output()?;
            if !o.status.success() {
                bail!("{}: `{}` failed: {}", run.label, argv.join(" "), String::from_utf8_lossy(&o.stderr));
            }
            return Ok(out);
        };
        // Each stop lands within 0.15/n .. 0.6/n of the run's wall time, so the stopped
        // segments together cover less than the whole run.
        let n = plan.len() as f64;
        let at = wall.mul_f64(rng.random_range(0.15 / n..0.6 / n));
        let t0 = Instant::now();
        while t0.elapsed() < at && child.try_wait()?.is_none() {
            std::thread::sleep(Duration::from_millis(1));
        }
        if child.try_wait()?.is_some() {
            let o = child.wait_with_output()?;
            if !o.status.success() {
                bail!("{}: `{}` failed: {}", run.label, argv.join(" "), String::from_utf8_lossy(&o.stderr));
            }
            return Ok(out); // finished before the stop: the run is complete
        }
        match stop {
            Stop::Kill => child.kill()?,
            Stop::Term => send_signal(&child, "TERM")?,
        }
        let o = child.wait_with_output()?;
        let stderr = String::from_utf8_lossy(&o.stderr).to_string();
        out.done += 1;
        let next = match (stop, o.status.code()) {
            (Stop::Term, Some(143)) => {
                let printed = printed_command(&stderr).with_context(|| {
                    format!("{}: SIGTERM: no command after 'to continue, run' in: {stderr}", run.label)
                })?;
                // Every word of the stopped command but its restart file is in the printed one.
                out.dropped.extend(
                    argv.iter()
                        .filter(|w| *w != "--restart" && !w.ends_with(".restart") && !printed.contains(w))
                        .cloned(),
                );
                printed
            }
            (Stop::Term, Some(code)) => {
                bail!("{}: SIGTERM: exit {code} (expected 143): {stderr}", run.label)
            }
            // SIGKILL, or SIGTERM before the handler was installed: nothing printed.
            _ if restart.is_file() => run.after_kill.clone(),
            _ => run.argv.clone(),
        };
        out.stops.push(format!(
            "{} at {:.0} ms, then `{}`",
            if stop == Stop::Kill { "SIGKILL" } else { "SIGTERM" },
            at.as_secs_f64() * 1e3,
            next.join(" ")
        ));
        argv = next;
    }
}

/// The files of a run's folder (without temporary files), sorted.
fn run_files(dir: &Path) -> anyhow::Result<Vec<String>> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("listing {}", dir.display()))?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    Ok(names)
}

/// Every file of `interrupted` (and no other) equals the file of `straight` byte for byte;
/// no temporary file is left.
fn same_files(group: &str, label: &str, straight: &Path, interrupted: &Path) -> anyhow::Result<Vec<Check>> {
    let (a, b) = (run_files(straight)?, run_files(interrupted)?);
    let tmp: Vec<&String> = b.iter().filter(|n| n.ends_with(".tmp")).collect();
    let mut differ = Vec::new();
    let mut bytes = 0;
    for f in &a {
        let (fa, fb) = (straight.join(f), interrupted.join(f));
        if !fb.is_file() {
            differ.push(format!("{f}: missing"));
        } else if let Some(m) = compare_files_exact(&fa, &fb)? {
            differ.push(format!("{f}: {m:?}"));
        } else {
            bytes += std::fs::metadata(&fa)?.len();
        }
    }
    differ.extend(b.iter().filter(|f| !a.contains(f) && !f.ends_with(".tmp")).map(|f| format!("{f}: extra")));
    Ok(vec![
        Check::new(
            group,
            format!("{label}: every file = the uninterrupted run's ({})", a.join(" ")),
            if differ.is_empty() { format!("{} files identical ({bytes} bytes)", a.len()) } else { differ.join("; ") },
            "identical bytes",
            differ.is_empty() && !a.is_empty(),
        ),
        Check::new(
            group,
            format!("{label}: no temporary file left"),
            if tmp.is_empty() { "none".to_string() } else { format!("{tmp:?}") },
            "none",
            tmp.is_empty(),
        ),
    ])
}

/// Runs `run` straight into `dir/straight` and stopped by `plan` into `dir/interrupted` (with
/// up to 4 sequences, the window halved each time, when a sequence finished before all its
/// stops were due), and compares every file.
fn interrupt_and_compare(
    group: &str,
    run: &Interruptible,
    dir: &Path,
    plan: &[Stop],
    seed: u64,
) -> anyhow::Result<Vec<Check>> {
    let straight = dir.join("straight");
    let t0 = Instant::now();
    let o = spawn_argv(&run.argv, &straight)?.wait_with_output()?;
    if !o.status.success() {
        bail!("{}: `{}` failed: {}", run.label, run.argv.join(" "), String::from_utf8_lossy(&o.stderr));
    }
    let wall = t0.elapsed();
    let interrupted = dir.join("interrupted");
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let (mut result, mut tries, mut window) =
        (Interruption { stops: Vec::new(), done: 0, dropped: Vec::new() }, 0, wall);
    while tries < 4 {
        tries += 1;
        if interrupted.exists() {
            std::fs::remove_dir_all(&interrupted).with_context(|| format!("clearing {}", interrupted.display()))?;
        }
        result = interrupted_run(run, &interrupted, plan, window, &mut rng)?;
        if result.done == plan.len() {
            break;
        }
        window = window.mul_f64(0.5);
    }
    let want: Vec<&str> = plan.iter().map(|s| if *s == Stop::Kill { "SIGKILL" } else { "SIGTERM" }).collect();
    let mut checks = vec![Check::new(
        group,
        format!(
            "{}: stopped by {} (seed {seed}, uninterrupted run {:.2} s, {tries} sequence(s))",
            run.label,
            want.join(", "),
            wall.as_secs_f64()
        ),
        format!("{} of {} stops: {}", result.done, plan.len(), result.stops.join("; ")),
        format!("{} stops", plan.len()),
        result.done == plan.len(),
    )];
    checks.push(Check::new(
        group,
        format!("{}: the printed continue command carries every option of the stopped one", run.label),
        if result.dropped.is_empty() { "all".to_string() } else { format!("dropped {:?}", result.dropped) },
        "all",
        result.dropped.is_empty(),
    ));
    checks.extend(same_files(group, &run.label, &straight, &interrupted)?);
    Ok(checks)
}

fn kill_case(sc: &Scene, dir: &Path, kills: usize, tmax: &str, seed: u64) -> anyhow::Result<Vec<Check>> {
    let g = if kills > 5 { "fault_kill_long" } else { "fault_kill" };
    let mut argv = vec![sc.bin.to_string()];
    argv.extend((sc.args)(tmax));
    let mut after_kill = argv.clone();
    after_kill.extend(["--restart".to_string(), format!("{}.restart", sc.name)]);
    let run = Interruptible { label: format!("{} killed and resumed", sc.dir), argv, name: sc.name.into(), after_kill };
    interrupt_and_compare(g, &run, &dir.join(sc.dir), &vec![Stop::Kill; kills], seed)
}

fn kill_short(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let mut checks = kill_case(&COOLING, dir, 3, "1.5", 8)?;
    checks.extend(kill_case(&FREE_FALL, dir, 2, "1", 9)?);
    checks.extend(kill_case(&FREE_FALL_TRAJECTORIES, dir, 2, "1", 10)?);
    Ok(checks)
}

fn kill_long(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let mut checks = kill_case(&COOLING, dir, 12, "4", 88)?;
    checks.extend(kill_case(&FREE_FALL, dir, 10, "1", 99)?);
    Ok(checks)
}

/// The seed of `fault_resume`: `MERCURY_FULLTEST_SEED`, or 15.
fn resume_seed() -> u64 {
    std::env::var("MERCURY_FULLTEST_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(15)
}

/// An example scene for `fault_resume`: its file, `(from, to)` edits that bring its actions
/// into a short run (each `from` must occur), and the options of `mercury run`.
struct ExampleRun {
    file: &'static str,
    edits: &'static [(&'static str, &'static str)],
    args: &'static [&'static str],
}

/// Every example scene, shortened: the times of their actions (species and wall changes,
/// the outlet's opening, the profile's start) moved inside the short run.
const EXAMPLE_RUNS: &[ExampleRun] = &[
    ExampleRun { file: "free_fall", edits: &[], args: &["--tmax", "0.25"] },
    ExampleRun { file: "free_fall_fixed_particle", edits: &[], args: &["--tmax", "0.25"] },
    ExampleRun { file: "elastic_collision", edits: &[], args: &["--tmax", "0.008"] },
    ExampleRun { file: "free_cooling", edits: &[("time = 20.0", "time = 0.05")], args: &["--tmax", "0.15"] },
    ExampleRun {
        file: "chute",
        edits: &[("from = 200.0", "from = 0.5")],
        args: &["--tmax", "4", "--save-count", "200"],
    },
    ExampleRun {
        file: "hopper",
        edits: &[("active_until = 25.0", "active_until = 1.5"), ("active_from = 25.0", "active_from = 1.5")],
        args: &["--tmax", "3.5", "--save-count", "200"],
    },
    ExampleRun { file: "hourglass", edits: &[("time = 0.9", "time = 0.1")], args: &["--tmax", "0.25"] },
    ExampleRun { file: "hourglass_3d", edits: &[("time = 0.9", "time = 0.03")], args: &["--tmax", "0.07"] },
];

/// Every driver, shortened likewise.
const DRIVER_RUNS: &[(&str, &str, &[&str])] = &[
    ("free_fall", "free_fall", &["--tmax", "0.25"]),
    ("free_fall_fixed_particle", "free_fall_fixed_particle", &["--tmax", "0.25"]),
    ("elastic_collision", "elastic_collision", &["--tmax", "0.008"]),
    ("free_cooling", "free_cooling_2d", &["--particles", "500", "--switch-time", "0.05", "--tmax", "0.3"]),
    ("chute", "chute", &["--average-from", "0.5", "--tmax", "4", "--save-count", "200"]),
    ("hopper", "hopper", &["--particles", "1000", "--open-time", "1.5", "--tmax", "3.5", "--save-count", "200"]),
    ("hourglass", "hourglass_2d", &["--dim", "2", "--open-time", "0.1", "--tmax", "0.25"]),
];

/// Every example scene (`mercury run`) and every driver, run straight and stopped at random
/// moments by SIGKILL and SIGTERM, each time continued with the command the run printed
/// (after SIGTERM) or the documented one (after SIGKILL: `mercury resume NAME.restart`, the
/// driver's command with `--restart NAME.restart`): every file they write (profiles and
/// discharge tables included) equals the uninterrupted run's byte for byte.
fn resume_all(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "fault_resume";
    let seed = resume_seed();
    let mut checks = Vec::new();
    let plan = [Stop::Kill, Stop::Term];
    for (k, ex) in EXAMPLE_RUNS.iter().enumerate() {
        let d = dir.join(format!("scene_{}", ex.file));
        std::fs::create_dir_all(&d)?;
        let mut text =
            std::fs::read_to_string(crate::util::workspace_root().join("examples").join(format!("{}.toml", ex.file)))?;
        for (from, to) in ex.edits {
            if !text.contains(from) {
                bail!("examples/{}.toml: '{from}' not found (fault_resume's edit)", ex.file);
            }
            text = text.replacen(from, to, 1);
        }
        let scene = format!("{}.toml", ex.file);
        std::fs::write(d.join(&scene), &text)?;
        let name = mercury::io::parse_scene(&text, Path::new(&scene))?.file.name;
        // Run in d/straight and d/interrupted: the same relative scene path in both.
        let mut argv: Vec<String> =
            ["mercury", "run", &format!("../{scene}"), "--out", ".", "--quiet"].map(String::from).to_vec();
        argv.extend(ex.args.iter().map(|a| a.to_string()));
        let after_kill = ["mercury", "resume", &format!("{name}.restart"), "--quiet"].map(String::from).to_vec();
        let run = Interruptible { label: format!("mercury run {scene}"), argv, name, after_kill };
        checks.extend(or_failure(g, &run.label, interrupt_and_compare(g, &run, &d, &plan, seed + k as u64)));
    }
    for (k, (bin, name, args)) in DRIVER_RUNS.iter().enumerate() {
        let d = dir.join(format!("driver_{bin}"));
        let mut argv: Vec<String> = [bin, "--out", ".", "--quiet"].map(|s| s.to_string()).to_vec();
        argv.extend(args.iter().map(|a| a.to_string()));
        let mut after_kill = argv.clone();
        after_kill.extend(["--restart".to_string(), format!("{name}.restart")]);
        let run = Interruptible { label: bin.to_string(), argv, name: name.to_string(), after_kill };
        checks.extend(or_failure(g, &run.label, interrupt_and_compare(g, &run, &d, &plan, seed + 100 + k as u64)));
    }
    Ok(checks)
}

/// The checks, or one failing check with the error (the other runs still run).
fn or_failure(group: &str, label: &str, r: anyhow::Result<Vec<Check>>) -> Vec<Check> {
    r.unwrap_or_else(|e| {
        vec![Check::fail(group, format!("{label}: interrupted and continued"), format!("{e:#}"), "no error")]
    })
}

/// Restart files continued by the wrong command, or with a `--tmax` that runs nothing: each
/// refused (exit 1, nothing run) with a message saying who wrote the file and how to
/// continue it.
fn restart_mismatch(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "restart_mismatch";
    let example =
        |n: &str| crate::util::workspace_root().join("examples").join(format!("{n}.toml")).display().to_string();
    run_binary("free_fall", &["--tmax", "0.001", "--out", "ff", "--quiet"], dir)?;
    run_binary(
        "hopper",
        &["--particles", "400", "--open-time", "0.005", "--tmax", "0.01", "--out", "hop", "--quiet"],
        dir,
    )?;
    let ff_scene = example("free_fall");
    run_binary("mercury", &["run", &ff_scene, "--tmax", "0.001", "--out", "sc", "--quiet"], dir)?;
    let fixed_scene = example("free_fall_fixed_particle");
    let cases: Vec<(&str, &str, Vec<&str>, Vec<&str>)> = vec![
        (
            "free_fall given the hopper's restart",
            "free_fall",
            vec!["--restart", "hop/hopper.restart", "--out", "x"],
            vec![
                "hop/hopper.restart was written by the hopper driver, not by free_fall",
                "hopper --outlet 5",
                "--particles 400",
                "--restart hop/hopper.restart",
            ],
        ),
        (
            "hopper given its restart with other options",
            "hopper",
            vec!["--particles", "60", "--open-time", "0.005", "--restart", "hop/hopper.restart", "--out", "x"],
            vec!["with other scene options", "--particles 400 (this run: 60)"],
        ),
        (
            "free_fall given a scene's restart",
            "free_fall",
            vec!["--restart", "sc/free_fall.restart", "--out", "x"],
            vec!["was written by `mercury run", "mercury resume sc/free_fall.restart"],
        ),
        (
            "mercury run SCENE given a driver's restart",
            "mercury",
            vec!["run", &ff_scene, "--restart", "ff/free_fall.restart", "--out", "x"],
            vec!["was written by the driver `free_fall", "free_fall --restart ff/free_fall.restart"],
        ),
        (
            "mercury run given another scene's restart",
            "mercury",
            vec!["run", &fixed_scene, "--restart", "sc/free_fall.restart", "--out", "x"],
            vec!["differs from the scene sc/free_fall.restart was written from", "name", "wall", "mercury resume"],
        ),
        (
            "mercury resume given a driver's restart",
            "mercury",
            vec!["resume", "hop/hopper.restart", "--out", "x"],
            vec!["was written by the driver `hopper", "--without-hooks", "hopper --outlet 5"],
        ),
        (
            "mercury resume --tmax before the restart's time",
            "mercury",
            vec!["resume", "sc/free_fall.restart", "--tmax", "0.0005"],
            vec!["--tmax 0.0005 is not after the time of sc/free_fall.restart, t = 0.001", "nothing would run"],
        ),
        (
            "mercury resume --tmax at the restart's time",
            "mercury",
            vec!["resume", "sc/free_fall.restart", "--tmax", "0.001"],
            vec!["--tmax 0.001 is not after the time of"],
        ),
        (
            "a driver's --tmax before the restart's time",
            "free_fall",
            vec!["--restart", "ff/free_fall.restart", "--tmax", "0.0005"],
            vec!["--tmax 0.0005 is not after the time of ff/free_fall.restart"],
        ),
        (
            "mercury run --restart --tmax before the restart's time",
            "mercury",
            vec!["run", &ff_scene, "--restart", "sc/free_fall.restart", "--tmax", "0.0002"],
            vec!["--tmax 0.0002 is not after the time of sc/free_fall.restart"],
        ),
    ];
    let mut checks = Vec::new();
    for (what, bin, args, fragments) in cases {
        checks.push(expect_exit(g, what, bin, &args, dir, 1, &fragments)?.0);
    }
    // Nothing was written by a refused run.
    let x = dir.join("x");
    checks.push(Check::new(g, "refused runs wrote nothing", format!("{}", x.exists()), "false", !x.exists()));
    // The refused driver restart still continues with --without-hooks, particles alone.
    run_binary("mercury", &["resume", "hop/hopper.restart", "--without-hooks", "--tmax", "0.02", "--quiet"], dir)?;
    let r = mercury::io::read_restart(&dir.join("hop/hopper.restart"))?;
    checks.push(Check::new(
        g,
        "mercury resume --without-hooks: continued, the restart no longer names the driver",
        format!("t = {}, sections {}", r.sim.time(), r.sim.hook_state().len()),
        "t = 0.02, no section",
        (r.sim.time() - 0.02).abs() < 1e-9 && r.sim.hook_state().is_empty(),
    ));
    Ok(checks)
}

/// The memory guard: runs whose particles need more memory than the machine has are refused
/// before they are allocated, with the estimate and the limit (`MERCURY_MEMORY_LIMIT`, and
/// the machine's own `MemAvailable` for a count no machine holds).
fn memory_guard(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "memory_guard";
    let mut checks = Vec::new();
    let limit = [("MERCURY_MEMORY_LIMIT", "1G")];
    checks.push(
        expect_exit_env(
            g,
            "free_cooling --particles 1e8 with MERCURY_MEMORY_LIMIT=1G",
            "free_cooling",
            &["--particles", "100000000", "--out", "big"],
            &limit,
            dir,
            1,
            &[
                "free_cooling: 100000000 particles need about",
                "1.074 GB this machine has (MERCURY_MEMORY_LIMIT=1G)",
                "refused before allocating",
            ],
        )?
        .0,
    );
    // u32::MAX particles need terabytes: refused on any machine, by what it reports.
    let (c, stderr) = expect_exit(
        g,
        "free_cooling --particles 4294967295 against the machine's memory",
        "free_cooling",
        &["--particles", "4294967295", "--out", "huge"],
        dir,
        1,
        &["4294967295 particles need about", " TB of memory", "refused before allocating"],
    )?;
    let source_named = stderr.contains("MemAvailable in /proc/meminfo") || stderr.contains("cgroup");
    checks.push(c);
    checks.push(Check::new(
        g,
        "the message names where the machine's figure comes from",
        format!("{source_named}"),
        "true",
        source_named,
    ));
    // A scene file: counted from its fills before any is placed (`check` and `run`).
    let scene = "name = \"big\"\ndimension = 3\ntime_step = 1e-6\ntmax = 1e-5\n[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n\
                 [[species]]\nname = \"s\"\ndensity = 1\nnormal = { law = \"linear\", stiffness = 1 }\n\
                 [[random_fill]]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\ncount = 50000000\nradius = 1e-4\n";
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("big.toml"), scene)?;
    for cmd in ["check", "run"] {
        checks.push(
            expect_exit_env(
                g,
                &format!("mercury {cmd} on a random fill of 5e7 with MERCURY_MEMORY_LIMIT=1G"),
                "mercury",
                &[cmd, "big.toml"],
                &limit,
                dir,
                1,
                &["big.toml: 50000000 particles need about", "refused before allocating"],
            )?
            .0,
        );
    }
    let nothing = !dir.join("big").exists() && !dir.join("huge").exists() && !dir.join("out").exists();
    checks.push(Check::new(g, "refused runs wrote nothing", format!("{nothing}"), "true", nothing));
    Ok(checks)
}

/// Sends `signal` (INT or TERM) to a child through `kill(1)` (std has SIGKILL only).
fn send_signal(child: &Child, signal: &str) -> anyhow::Result<()> {
    let st = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status()?;
    if !st.success() {
        bail!("kill -{signal} failed");
    }
    Ok(())
}

/// SIGINT (resumed by the driver) and SIGTERM (resumed by `mercury resume`): exit code,
/// message, restart file, and a continued run identical to an uninterrupted one.
fn signals(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "fault_signals";
    let tmax = "1.5";
    let reference = dir.join("uninterrupted");
    let t0 = Instant::now();
    run_binary("free_cooling", &scene(tmax), &reference)?;
    let wall = t0.elapsed();
    let mut checks = Vec::new();
    for (sig, code, resume_with) in [("INT", 130, "driver"), ("TERM", 143, "mercury resume --without-hooks")] {
        let d = dir.join(format!("sig{sig}"));
        let child = spawn("free_cooling", &scene(tmax), &d)?;
        std::thread::sleep(wall.mul_f64(0.4).max(Duration::from_millis(150)));
        send_signal(&child, sig)?;
        let out = child.wait_with_output()?;
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        let restart = d.join(format!("{NAME}.restart"));
        let hint = format!("--restart {}", Path::new(".").join(format!("{NAME}.restart")).display());
        let ok = out.status.code() == Some(code)
            && stderr.contains(&format!("stopped by SIG{sig}"))
            && stderr.contains(&hint)
            && stderr.contains("mercury resume")
            && restart.is_file();
        let first = stderr.lines().next().unwrap_or("").to_string();
        checks.push(
            Check::new(
                g,
                format!("SIG{sig}: exit code, message, restart file"),
                format!("exit {:?}: {}", out.status.code(), first.chars().take(90).collect::<String>()),
                format!("exit {code}, 'stopped by SIG{sig}', '{hint}', 'mercury resume', restart exists"),
                ok,
            )
            .with_detail(stderr),
        );
        if resume_with == "driver" {
            let mut args = scene(tmax);
            args.extend(["--restart".to_string(), format!("{NAME}.restart")]);
            run_binary("free_cooling", &args, &d)?;
        } else {
            // A driver's restart: `mercury resume` continues the particles alone when asked.
            run_binary("mercury", &["resume", &format!("{NAME}.restart"), "--without-hooks", "--quiet"], &d)?;
        }
        let what = format!("SIG{sig}, resumed by {resume_with}");
        if resume_with == "driver" {
            checks.extend(compare_runs(g, &what, &d, &reference)?);
        } else {
            checks.extend(compare_without_hooks(g, &what, &d, &reference)?);
        }
    }
    Ok(checks)
}

/// [`compare_runs`] for a driver's run continued by `mercury resume --without-hooks`: the
/// restart's MercuryDPM content and mercury's own sections equal the uninterrupted run's
/// byte for byte, and it holds none of the hooks' sections (which the uninterrupted run's
/// has: the run is no longer the driver's); the other files are identical.
fn compare_without_hooks(g: &str, what: &str, a: &Path, b: &Path) -> anyhow::Result<Vec<Check>> {
    let other = Scene { files: &["data", "ene"], ..COOLING };
    let mut checks = compare_scene_runs(&other, g, what, a, b)?;
    let (fa, fb) = (a.join(format!("{NAME}.restart")), b.join(format!("{NAME}.restart")));
    let mismatch =
        compare_files_exact(&crate::scene_cases::mercury_part(&fa)?, &crate::scene_cases::mercury_part(&fb)?)?;
    checks.push(Check::new(
        g,
        format!("{what}: .restart without the hooks' sections = uninterrupted run's"),
        match &mismatch {
            None => "identical".to_string(),
            Some(m) => format!("differs: {m:?}"),
        },
        "identical bytes",
        mismatch.is_none(),
    ));
    let sections = |f: &Path| -> anyhow::Result<Vec<String>> {
        let r = mercury::io::read_restart(f)?;
        Ok(r.extras.sections.iter().map(|s| s.name().to_string()).collect())
    };
    let (sa, sb) = (sections(&fa)?, sections(&fb)?);
    checks.push(Check::new(
        g,
        format!("{what}: the restart holds no hook section (the uninterrupted run's: {})", sb.join(", ")),
        format!("[{}]", sa.join(", ")),
        "none, and the uninterrupted run's has [run]",
        sa.is_empty() && sb.iter().any(|s| s == "run"),
    ));
    Ok(checks)
}

fn expect_exit(
    g: &str,
    what: &str,
    bin: &str,
    args: &[&str],
    dir: &Path,
    code: i32,
    fragments: &[&str],
) -> anyhow::Result<(Check, String)> {
    expect_exit_env(g, what, bin, args, &[], dir, code, fragments)
}

/// [`expect_exit`] with environment variables set.
fn expect_exit_env(
    g: &str,
    what: &str,
    bin: &str,
    args: &[&str],
    env: &[(&str, &str)],
    dir: &Path,
    code: i32,
    fragments: &[&str],
) -> anyhow::Result<(Check, String)> {
    std::fs::create_dir_all(dir)?;
    let mut cmd = Command::new(release_binary(bin));
    cmd.args(args).current_dir(dir);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output()?;
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let missing: Vec<&&str> = fragments.iter().filter(|f| !stderr.contains(**f)).collect();
    let ok = out.status.code() == Some(code) && missing.is_empty() && !stderr.contains("panicked");
    let first = stderr.lines().find(|l| l.starts_with("error")).unwrap_or("").to_string();
    Ok((
        Check::new(
            g,
            what,
            format!("exit {:?}: {}", out.status.code(), first.chars().take(100).collect::<String>()),
            format!("exit {code}, message with {fragments:?}"),
            ok,
        )
        .with_detail(stderr.clone()),
        stderr,
    ))
}

#[cfg(unix)]
fn symlink(target: &Path, link: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(target, link)
}

/// A full disk (`/dev/full` in place of an output file) and output folders that cannot be
/// created or written.
fn disk(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "fault_disk";
    let mut checks = Vec::new();
    let full = Path::new("/dev/full");
    if !full.exists() {
        bail!("/dev/full is missing on this system");
    }
    // 1. The .data file on a full disk: the first flush fails.
    let d = dir.join("data_full");
    std::fs::create_dir_all(&d)?;
    symlink(full, &d.join("free_fall.data"))?;
    let (c, _) = expect_exit(
        g,
        "free_fall.data on a full disk",
        "free_fall",
        &["--out", ".", "--tmax", "0.01"],
        &d,
        3,
        &["free_fall.data", "No space left on device"],
    )?;
    checks.push(c);
    let tmp = d.join("free_fall.restart.tmp");
    checks.push(Check::new(
        g,
        "data_full: no temporary restart left",
        format!("{}", tmp.exists()),
        "false",
        !tmp.exists(),
    ));
    // 2. The restart's temporary file on a full disk: the write fails, the temporary file is
    // removed, and the fault handler writes the restart once the disk has room again.
    let d = dir.join("restart_full");
    std::fs::create_dir_all(&d)?;
    symlink(full, &d.join("free_fall.restart.tmp"))?;
    let (c, _) = expect_exit(
        g,
        "free_fall.restart.tmp on a full disk",
        "free_fall",
        &["--out", ".", "--tmax", "0.01"],
        &d,
        3,
        &["free_fall.restart.tmp", "No space left on device", "--restart"],
    )?;
    checks.push(c);
    let tmp = d.join("free_fall.restart.tmp");
    let tmp_left = tmp.symlink_metadata().is_ok();
    checks.push(Check::new(g, "restart_full: temporary file removed", format!("{tmp_left}"), "false", !tmp_left));
    let readable = mercury::io::read_restart(&d.join("free_fall.restart")).map(|r| r.sim.time());
    checks.push(Check::new(
        g,
        "restart_full: the restart written after the fault reads back",
        format!("{readable:?}"),
        "Ok(t = 0)",
        matches!(readable, Ok(t) if t == 0.0),
    ));
    // 3. The .ene file on a full disk while resuming.
    let d = dir.join("resume_full");
    run_binary("free_fall", &["--out", ".", "--tmax", "0.01", "--quiet"], &d)?;
    std::fs::remove_file(d.join("free_fall.ene"))?;
    symlink(full, &d.join("free_fall.ene"))?;
    let (c, _) = expect_exit(
        g,
        "mercury resume with free_fall.ene on a full disk",
        "mercury",
        &["resume", "free_fall.restart", "--tmax", "0.02", "--without-hooks", "--quiet"],
        &d,
        3,
        &["free_fall.ene", "No space left on device", "mercury resume"],
    )?;
    checks.push(c);
    // 4. Output folders that cannot be used (as root, permissions do not stop writes: a
    // file in the way and /proc do).
    let d = dir.join("unwritable");
    std::fs::create_dir_all(&d)?;
    std::fs::write(d.join("a_file"), "not a folder")?;
    checks.push(
        expect_exit(
            g,
            "--out names a file",
            "free_fall",
            &["--out", "a_file/run", "--tmax", "0.01"],
            &d,
            1,
            &["cannot create output folder", "a_file/run"],
        )?
        .0,
    );
    checks.push(
        expect_exit(
            g,
            "--out in /proc",
            "free_fall",
            &["--out", "/proc/mercury_out", "--tmax", "0.01"],
            &d,
            1,
            &["cannot create output folder", "/proc/mercury_out"],
        )?
        .0,
    );
    checks.push(
        expect_exit(
            g,
            "mercury resume --out in /sys",
            "mercury",
            &["resume", "../resume_full/free_fall.restart", "--out", "/sys/mercury_out", "--without-hooks"],
            &d,
            1,
            &["/sys/mercury_out"],
        )?
        .0,
    );
    Ok(checks)
}

/// Two spheres separating after their collision leave the domain (no walls): stopped with
/// the particle, its position and the domain named, or deleted with `--escape delete`.
fn escape(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "fault_escape";
    let mut checks = Vec::new();
    let d = dir.join("error");
    let (c, stderr) = expect_exit(
        g,
        "elastic_collision past the domain: stopped",
        "elastic_collision",
        &["--out", ".", "--tmax", "0.02", "--save-count", "1000"],
        &d,
        3,
        &["left the domain", "particle id", "outside [-0.002, 0.002]", "last good state", "--restart"],
    )?;
    checks.push(c);
    // The restart left is the last restart point, with both particles inside the domain.
    let r = mercury::io::read_restart(&d.join("elastic_collision.restart"));
    let ok = r.as_ref().is_ok_and(|r| r.sim.particles().len() == 2);
    checks.push(
        Check::new(
            g,
            "restart after the escape: the last good state, reads back",
            match &r {
                Ok(r) => format!("t = {}, {} particles", r.sim.time(), r.sim.particles().len()),
                Err(e) => format!("{e}"),
            },
            "readable, 2 particles",
            ok,
        )
        .with_detail(stderr),
    );
    let d = dir.join("delete");
    run_binary(
        "elastic_collision",
        &["--out", ".", "--tmax", "0.02", "--save-count", "1000", "--escape", "delete", "--quiet"],
        &d,
    )?;
    let data = mercury::io::read_data(&d.join("elastic_collision.data"))?;
    let last = data.last().map(|r| r.rows.len());
    checks.push(Check::new(
        g,
        "--escape delete: particles removed, run completes",
        format!("{} records, last has {last:?} particles", data.len()),
        "last record 0 particles",
        last == Some(0),
    ));
    Ok(checks)
}

// ----- bad input -----

/// One bad input: a file written from a good one (or none) and a command line, with a
/// fragment the error message must contain.
struct Bad {
    what: String,
    file: Option<(String, String)>,
    bin: &'static str,
    args: Vec<String>,
    expect: &'static str,
}

fn bad(what: &str, bin: &'static str, args: &[&str], expect: &'static str) -> anyhow::Result<Bad> {
    Ok(Bad { what: what.into(), file: None, bin, args: args.iter().map(|s| s.to_string()).collect(), expect })
}

/// A mutated copy of a good file, read by `bin args` (`{}` in `args` is the file's name).
fn bad_file(
    what: &str,
    good: &str,
    from: &str,
    to: &str,
    name: &str,
    bin: &'static str,
    args: &[&str],
    expect: &'static str,
) -> anyhow::Result<Bad> {
    if !from.is_empty() && !good.contains(from) {
        bail!("bad input '{what}': '{from}' is not in the good file");
    }
    let text = if from.is_empty() { to.to_string() } else { good.replacen(from, to, 1) };
    Ok(Bad {
        what: what.into(),
        file: Some((name.to_string(), text)),
        bin,
        args: args.iter().map(|a| a.replace("{}", name)).collect(),
        expect,
    })
}

fn bad_inputs_list(good_restart: &str, good_data: &str, good_ene: &str) -> anyhow::Result<Vec<Bad>> {
    let r = good_restart;
    let first_lines = |n: usize| -> String { r.lines().take(n).map(|l| format!("{l}\n")).collect() };
    let particle_line = r.lines().find(|l| l.starts_with("BaseParticle")).unwrap_or("").to_string();
    let missing_from = r.find("Interactions 0\n").map_or_else(|| "Interactions 0\n".into(), |k| r[k..].to_string());
    let missing_to = missing_from
        .replacen(
            "Interactions 0\n",
            "Interactions 1\nLinearViscoelasticInteraction particleIds 0 5 timeStamp 0 contactPoint 0 0 0 force 0 0 0 torque 0 0 0\n",
            1,
        )
        .replacen("[interactions]\n", "[interactions]\nnormalForce 0 tangentialForce 0 0 0\n", 1);
    let rs = |what: &str, from: &str, to: &str, expect: &'static str| -> anyhow::Result<Bad> {
        let name = format!("{}.restart", what.replace(|c: char| !c.is_ascii_alphanumeric(), "_"));
        bad_file(what, r, from, to, &name, "free_fall", &["--restart", "{}", "--out", "out_bad", "--quiet"], expect)
    };
    let data = |what: &str, from: &str, to: &str, expect: &'static str| -> anyhow::Result<Bad> {
        let name = format!("{}.data", what.replace(|c: char| !c.is_ascii_alphanumeric(), "_"));
        bad_file(
            what,
            good_data,
            from,
            to,
            &name,
            "mercury",
            &["convert", "{}", "--to", "vtk", "--out", "vtk_bad"],
            expect,
        )
    };
    let ene = |what: &str, from: &str, to: &str, expect: &'static str| -> anyhow::Result<Bad> {
        let name = format!("{}.ene", what.replace(|c: char| !c.is_ascii_alphanumeric(), "_"));
        bad_file(what, good_ene, from, to, &name, "mercury", &["info", "{}"], expect)
    };
    let data_first = good_data.lines().nth(1).unwrap_or("").to_string();
    let mut v = vec![
        // Restart files.
        bad_file(
            "restart: empty file",
            r,
            "",
            "",
            "empty.restart",
            "free_fall",
            &["--restart", "{}"],
            "unexpected end of file",
        )?,
        bad_file(
            "restart: truncated after 9 lines",
            r,
            "",
            &first_lines(9),
            "trunc.restart",
            "free_fall",
            &["--restart", "{}"],
            "unexpected end of file",
        )?,
        rs("restart: header keyword", "MercuryDPM 1.0", "Mercury 1.0", "expected keyword 'MercuryDPM'")?,
        rs("restart: fileType unknown", "fileType ONE_FILE", "fileType TWO_FILES", "expected NO_FILE or ONE_FILE")?,
        rs("restart: saveCount 0", "saveCount 500", "saveCount 0", "saveCount: expected an integer >= 1")?,
        rs("restart: saveCount negative", "saveCount 500", "saveCount -5", "expected a non-negative integer")?,
        rs("restart: domain min > max", "xMax 0.01", "xMax -1", "domain x range")?,
        rs("restart: domain NaN", "yMax 0.1", "yMax NaN", "expected a finite number, found 'NaN'")?,
        rs("restart: time step not a number", "timeStep 1e-6", "timeStep 1e-6x", "timeStep: expected a number")?,
        rs("restart: time step negative", "timeStep 1e-6", "timeStep -1e-6", "timeStep")?,
        rs("restart: time step zero", "timeStep 1e-6", "timeStep 0", "timeStep")?,
        rs("restart: time step infinite", "timeStep 1e-6", "timeStep inf", "expected a finite number")?,
        rs("restart: timeMax negative", "timeMax 0.001", "timeMax -1", "timeMax")?,
        rs(
            "restart: ntimeSteps fraction",
            "ntimeSteps 1000",
            "ntimeSteps 10.5",
            "ntimeSteps: expected a non-negative integer",
        )?,
        rs("restart: dimension 4", "systemDimensions 2", "systemDimensions 4", "expected 2 or 3, found 4")?,
        rs("restart: gravity NaN", "gravity 0 -9.8 0", "gravity 0 nan 0", "gravity")?,
        rs(
            "restart: unknown integrator",
            "integrator VelocityVerlet",
            "integrator Leapfrog",
            "unknown integrator 'Leapfrog'",
        )?,
        rs(
            "restart: bad random state",
            "random pcg64 {\"state\":",
            "random pcg64 {\"state\":x",
            "invalid PCG64 state",
        )?,
        rs(
            "restart: periodic boundary not along an axis",
            "Boundaries 0",
            "Boundaries 1\nPeriodicBoundary id 0 normal 1 1 0 scaleFactor 1 distanceLeft 0 distanceRight 0.01 shift 0.01 0 0",
            "periodic boundaries are along x, y or z",
        )?,
        rs("restart: skin negative", "skin 0.0001", "skin -1", "skin")?,
        rs(
            "restart: escape policy unknown",
            "skin 0.0001",
            "skin 0.0001\nescape maybe",
            "expected error, delete or ignore",
        )?,
        rs("restart: species count too high", "Species 1", "Species 2", "expected species 1, found 'Walls'")?,
        // The [species] section is what mercury reads (the body must agree with it).
        rs(
            "restart: density negative",
            "[species]\nLinearViscoelasticSpecies id 0 density 2000",
            "[species]\nLinearViscoelasticSpecies id 0 density -2000",
            "density = -2000 is out of range",
        )?,
        rs(
            "restart: stiffness negative",
            "density 2000 stiffness 10000 dissipation 0\n[walls]",
            "density 2000 stiffness -1 dissipation 0\n[walls]",
            "stiffness = -1 is out of range",
        )?,
        rs(
            "restart: dissipation negative",
            "stiffness 10000 dissipation 0\n[walls]",
            "stiffness 10000 dissipation -5\n[walls]",
            "dissipation = -5 is out of range",
        )?,
        rs(
            "restart: unknown species kind",
            "[species]\nLinearViscoelasticSpecies",
            "[species]\nGooSpecies",
            "unknown species 'GooSpecies'",
        )?,
        rs(
            "restart: unknown species kind in the body",
            "LinearViscoelasticSpecies",
            "GooSpecies",
            "the body says 'GooSpecies'",
        )?,
        rs("restart: wall normal zero", "normal -1 0 0", "normal 0 0 0", "normal")?,
        rs(
            "restart: wall species missing",
            "[walls]\nInfiniteWall id 0 indSpecies 0",
            "[walls]\nInfiniteWall id 0 indSpecies 5",
            "species 5",
        )?,
        rs(
            "restart: body wall edited, not the [walls] section",
            "InfiniteWall id 0 indSpecies 0",
            "InfiniteWall id 0 indSpecies 5",
            "indSpecies: the body says '5' where the [walls] section gives '0'",
        )?,
        rs("restart: wall count too high", "Walls 4", "Walls 5", "wall")?,
        rs(
            "restart: boundaries",
            "Boundaries 0",
            "Boundaries 1",
            "expected a boundary line (…Boundary), found 'Particles'",
        )?,
        rs(
            "restart: particle count too high",
            "Particles 1",
            "Particles 2",
            "the Particles line says 2 particles, but the file holds 1: expected particle 2",
        )?,
        rs(
            "restart: particle species missing",
            "BaseParticle id 0 indSpecies 0",
            "BaseParticle id 0 indSpecies 7",
            "species 7",
        )?,
        rs(
            "restart: radius negative",
            "radius 0.0005",
            "radius -0.0005",
            "radius = -0.0005 is out of range: expected a finite number > 0",
        )?,
        rs("restart: radius zero", "radius 0.0005", "radius 0", "expected a finite number > 0")?,
        rs("restart: radius NaN", "radius 0.0005", "radius NaN", "radius: expected a finite number, found 'NaN'")?,
        rs("restart: position outside the domain", "position 0.005 ", "position 0.5 ", "outside the domain")?,
        rs(
            "restart: wall velocity infinite",
            "velocity 0 0 0 force",
            "velocity inf 0 0 force",
            "velocity: expected a finite number",
        )?,
        rs(
            "restart: wall velocity huge",
            "velocity 0 0 0 force",
            "velocity 1e999 0 0 force",
            "velocity: expected a finite number",
        )?,
        rs(
            "restart: particle angular velocity NaN",
            "angularVelocity 0 0 0 force 0 -",
            "angularVelocity 0 NaN 0 force 0 -",
            "angularVelocity: expected a finite number",
        )?,
        rs(
            "restart: particle id negative",
            "BaseParticle id 0",
            "BaseParticle id -1",
            "id: expected a non-negative integer",
        )?,
        rs("restart: orientation not unit", "orientation 1 0 0 0", "orientation 2 0 0 0", "unit quaternion")?,
        rs("restart: invMass negative", "invMass 6", "invMass -6", "invMass")?,
        rs("restart: fixed 2", "[particles]\n", "[particles]\nid 0 fixed 2\n", "fixed: expected 0 or 1, found 2")?,
        rs("restart: extra token", "timeStamp 0\n", "timeStamp 0 extra\n", "unexpected extra token 'extra'")?,
        rs(
            "restart: duplicate particle",
            &format!("Particles 1\n{particle_line}"),
            &format!("Particles 2\n{particle_line}\n{particle_line}"),
            "particle id 0 appears twice (particles 1 and 2): ids must be unique",
        )?,
        // A typed interaction in the body and its line in the [interactions] section, so the
        // file is consistent but for the id.
        rs(
            "restart: interaction with a missing particle",
            &missing_from,
            &missing_to,
            "particleIds: no particle has id 5",
        )?,
        rs(
            "restart: content after the end",
            "Interactions 0",
            "Interactions 0\nBaseParticle",
            "unexpected content after the interactions",
        )?,
        rs(
            "restart: file lengths not numbers",
            "\nfileLengths ",
            "\nfileLengths a ",
            "fileLengths: expected a non-negative integer",
        )?,
        rs(
            "restart: statFile type unknown",
            "statFile    fileType NO_FILE",
            "statFile    fileType TWO",
            "expected a MercuryDPM file type",
        )?,
        rs(
            "restart: four file lines (mercury's layout 1)",
            "statFile    fileType NO_FILE saveCount 500 counter 0\ninteractionFile fileType NO_FILE saveCount 0 counter 0\n",
            "",
            "restart file of mercury's layout 1",
        )?,
        rs("restart: background drag", "backgroundDrag 0", "backgroundDrag 0.5", "mercury has no background drag")?,
        rs("restart: trailing layout unknown", "mercury restart 2", "mercury restart 9", "unknown restart layout")?,
        rs(
            "restart: body species edited, not the [species] section",
            "dissipation 0\nWalls",
            "dissipation 0.5\nWalls",
            "dissipation: the body says '0.5' where the [species] section gives '0'",
        )?,
        bad("restart: missing file", "free_fall", &["--restart", "missing.restart"], "cannot read missing.restart")?,
        bad("restart: a folder", "free_fall", &["--restart", "."], "cannot read")?,
        bad("mercury resume: not a .restart", "mercury", &["resume", "x.data"], "expected a restart file (.restart)")?,
        // .data and .ene files read back.
        data(
            "data: header with 5 values",
            "1 0 0 0 0.01 0.1\n",
            "1 0 0 0 0.01\n",
            "expected 6 (2D) or 8 (3D) values, found 5",
        )?,
        data("data: fewer particle lines than announced", "1 0 0 0 0.01 0.1\n", "2 0 0 0 0.01 0.1\n", "particle line")?,
        data("data: huge particle count", "1 0 0 0 0.01 0.1\n", "99999999999999999 0 0 0 0.01 0.1\n", "particle line")?,
        data("data: 7 columns", &data_first, "0.005 0.05 0 0 0.0005 0 -0", "expected 8 columns, found 7")?,
        data(
            "data: NaN position",
            &data_first,
            &data_first.replacen("0.005", "NaN", 1),
            "column 1: expected a finite number",
        )?,
        data("data: negative radius", &data_first, &data_first.replacen("0.0005", "-0.0005", 1), "radius")?,
        data("data: time not a number", "1 0 0 0 0.01 0.1\n", "1 zero 0 0 0.01 0.1\n", "time: expected a number")?,
        ene("ene: 7 columns", "               0  0.0007696902001", "0.0007696902001", "expected 8 columns, found 7")?,
        ene("ene: energy not a number", "0.0007696902001", "x0.0007696902001", "gravitEnergy")?,
        bad("info: unknown extension", "mercury", &["info", "notes.txt"], "notes.txt")?,
        bad("info: missing file", "mercury", &["info", "nothing.data"], "nothing.data")?,
        // Command-line options.
        bad("--tmax not a number", "free_fall", &["--tmax", "abc"], "expected a number, got 'abc'")?,
        bad("--tmax negative", "free_fall", &["--tmax=-1"], "expected a finite number >= 0")?,
        bad("--tmax infinite", "free_fall", &["--tmax", "inf"], "expected a finite number >= 0")?,
        bad("--save-count 0", "free_fall", &["--save-count", "0"], "'--save-count <N>': must be at least 1")?,
        bad("--integrator unknown", "free_fall", &["--integrator", "euler"], "invalid value 'euler'")?,
        bad("--escape unknown", "free_fall", &["--escape", "sometimes"], "invalid value 'sometimes'")?,
        bad("unknown option", "free_fall", &["--no-such-option"], "unexpected argument")?,
        bad("--restitution above 1", "elastic_collision", &["--restitution", "1.5"], "(0, 1]")?,
        bad("--restitution 0", "elastic_collision", &["--restitution", "0"], "(0, 1]")?,
        bad(
            "--collision-time negative",
            "elastic_collision",
            &["--collision-time=-1"],
            "expected a finite number > 0",
        )?,
        bad(
            "--steps-per-collision NaN",
            "elastic_collision",
            &["--steps-per-collision", "NaN"],
            "expected a finite number > 0",
        )?,
        bad("--dim 4", "free_cooling", &["--dim", "4"], "4 is not in 2..=3")?,
        bad("--particles 1", "free_cooling", &["--particles", "1"], "1 is not in 2..")?,
        bad("--switch-time negative", "free_cooling", &["--switch-time=-1"], "expected a finite number >= 0")?,
        bad(
            "mercury resume --tmax NaN",
            "mercury",
            &["resume", "good.restart", "--tmax", "NaN"],
            "expected a finite number >= 0",
        )?,
    ];
    // A file that lost records since its restart was written.
    v.push(bad_file(
        "resume: .data shorter than at the restart point",
        r,
        "",
        r,
        "short/free_fall.restart",
        "free_fall",
        &["--restart", "{}", "--out", "short", "--tmax", "0.002", "--quiet"],
        "fewer than the",
    )?);
    Ok(v)
}

/// The bad inputs: each must exit non-zero with a message containing the expected fragment,
/// and never panic. Writes `bad_inputs.md` (input, expected fragment, observed message).
fn bad_inputs(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "bad_inputs";
    run_binary("free_fall", &["--tmax", "0.001", "--out", ".", "--quiet"], dir)?;
    let restart = std::fs::read_to_string(dir.join("free_fall.restart"))?;
    let data = std::fs::read_to_string(dir.join("free_fall.data"))?;
    let ene = std::fs::read_to_string(dir.join("free_fall.ene"))?;
    std::fs::copy(dir.join("free_fall.restart"), dir.join("good.restart"))?;
    std::fs::write(dir.join("notes.txt"), "not a mercury file")?;
    std::fs::create_dir_all(dir.join("short"))?;
    std::fs::write(dir.join("short/free_fall.data"), &data[..data.len() / 2])?;
    let list = bad_inputs_list(&restart, &data, &ene)?;
    let mut checks = Vec::new();
    let mut md = String::from(
        "| # | bad input | command | expected in message | observed (exit code: first line) |\n|---|---|---|---|---|\n",
    );
    let mut passed = 0;
    for (k, b) in list.iter().enumerate() {
        if let Some((name, text)) = &b.file {
            std::fs::write(dir.join(name), text)?;
        }
        let out = Command::new(release_binary(b.bin)).args(&b.args).current_dir(dir).output()?;
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        let ok = !out.status.success() && stderr.contains(b.expect) && !stderr.contains("panicked");
        passed += usize::from(ok);
        let line = stderr.lines().find(|l| !l.trim().is_empty()).unwrap_or("").trim().to_string();
        let observed = format!("exit {}: {}", out.status.code().map_or("signal".into(), |c| c.to_string()), line);
        md.push_str(&format!(
            "| {} | {} | `{} {}` | `{}` | {} |\n",
            k + 1,
            b.what,
            b.bin,
            b.args.join(" "),
            b.expect,
            observed.replace('|', "\\|")
        ));
        if !ok {
            checks.push(
                Check::new(g, b.what.clone(), observed, format!("non-zero exit, message with '{}'", b.expect), false)
                    .with_detail(stderr),
            );
        }
    }
    std::fs::write(dir.join("bad_inputs.md"), &md)?;
    checks.push(Check::new(
        g,
        "bad inputs rejected with the expected message, no panic",
        format!("{passed} of {} (table: {})", list.len(), dir.join("bad_inputs.md").display()),
        format!("{} of {}", list.len(), list.len()),
        passed == list.len(),
    ));
    Ok(checks)
}
