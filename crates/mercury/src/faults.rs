//! Faults in a run: SIGINT/SIGTERM, errors of the solve loop, and the restart file and
//! resume hint each leaves behind. Used by [`crate::driver::run`] and `mercury resume`.
//!
//! - A signal (SIGINT, Ctrl-C, or SIGTERM) lets the current step finish; the run then writes
//!   a restart of that state (flushing the other files first, recording their lengths) and
//!   stops with exit code [`EXIT_SIGINT`] or [`EXIT_SIGTERM`]. A second signal ends the
//!   process at once (exit code 1).
//! - A [`SolveError`] in the time loop (an output file that cannot be written, a particle
//!   leaving the domain, a blow-up, ...) writes a restart of the current state if it reads
//!   back as a valid simulation, and otherwise keeps the last restart on disk (the last good
//!   state); the exit code is [`EXIT_FAULT`].
//!
//! Either way the message says how to resume.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use mercury_core::{BoxError, HookState, Hooks, Output, OutputEvent, RunSummary, Simulation, SolveError};
use mercury_io::FileOutput;
use signal_hook::consts::{SIGINT, SIGTERM};

/// Exit code of bad input or settings (nothing was run).
pub const EXIT_ERROR: u8 = 1;
/// Exit code of a fault in the time loop (a restart file and a resume hint were written).
pub const EXIT_FAULT: u8 = 3;
/// Exit code after SIGINT (128 + 2, the shell's convention).
pub const EXIT_SIGINT: u8 = 130;
/// Exit code after SIGTERM (128 + 15).
pub const EXIT_SIGTERM: u8 = 143;

/// SIGINT and SIGTERM, caught: the first one is recorded (see [`Interrupt::signal`]), a
/// second one ends the process.
#[derive(Debug, Clone)]
pub struct Interrupt {
    which: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Installs the handlers (through `signal-hook`, no `unsafe` here).
    pub fn install() -> std::io::Result<Self> {
        let which = Arc::new(AtomicUsize::new(0));
        let caught = Arc::new(AtomicBool::new(false));
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so it sees the flag of an earlier signal: the second signal
            // exits at once.
            signal_hook::flag::register_conditional_shutdown(sig, 1, Arc::clone(&caught))?;
            signal_hook::flag::register(sig, Arc::clone(&caught))?;
            signal_hook::flag::register_usize(sig, Arc::clone(&which), sig as usize)?;
        }
        Ok(Self { which })
    }

    /// An interrupt that never fires (for tests and library use).
    pub fn none() -> Self {
        Self { which: Arc::new(AtomicUsize::new(0)) }
    }

    /// The signal caught, if any (`SIGINT` = 2, `SIGTERM` = 15).
    pub fn signal(&self) -> Option<i32> {
        match self.which.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }

    /// The caught signal's name.
    pub fn signal_name(&self) -> Option<&'static str> {
        self.signal().map(|s| if s == SIGINT { "SIGINT" } else { "SIGTERM" })
    }

    /// The exit code for the caught signal.
    pub fn exit_code(&self) -> u8 {
        if self.signal() == Some(SIGTERM) { EXIT_SIGTERM } else { EXIT_SIGINT }
    }
}

/// Hooks that stop the run (after the current step) once a signal was caught, and
/// otherwise do what the wrapped hooks do.
pub struct StopOnSignal<'a> {
    /// The scene's hooks.
    pub hooks: &'a mut dyn Hooks,
    /// The signals.
    pub interrupt: &'a Interrupt,
}

impl Hooks for StopOnSignal<'_> {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        self.hooks.setup_initial_conditions(sim)
    }
    fn actions_on_restart(&mut self, sim: &mut Simulation) {
        self.hooks.actions_on_restart(sim)
    }
    fn actions_before_time_loop(&mut self, sim: &mut Simulation) {
        self.hooks.actions_before_time_loop(sim)
    }
    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        self.hooks.actions_before_time_step(sim)
    }
    fn actions_after_time_step(&mut self, sim: &mut Simulation) {
        self.hooks.actions_after_time_step(sim)
    }
    fn custom_output(&mut self, sim: &Simulation) {
        self.hooks.custom_output(sim)
    }
    fn continue_solve(&mut self, sim: &Simulation) -> bool {
        self.interrupt.signal().is_none() && self.hooks.continue_solve(sim)
    }
    fn actions_after_solve(&mut self, sim: &mut Simulation) {
        self.hooks.actions_after_solve(sim)
    }
    fn save_state(&self, sim: &Simulation, state: &mut HookState) {
        self.hooks.save_state(sim, state)
    }
    fn restore_state(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        self.hooks.restore_state(sim)
    }
}

/// An output sink that skips the final records when the run stopped on a signal: the
/// interrupted run then writes only a restart file, so the continued run's files equal an
/// uninterrupted run's.
pub struct SkipFinalOnSignal<'a> {
    /// The run's sinks.
    pub inner: &'a mut dyn Output,
    /// The signals.
    pub interrupt: &'a Interrupt,
}

impl Output for SkipFinalOnSignal<'_> {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        if event == OutputEvent::Final && self.interrupt.signal().is_some() {
            return Ok(());
        }
        self.inner.write(sim, event)
    }
    fn wants_hook_state(&self, sim: &Simulation, event: OutputEvent) -> bool {
        self.inner.wants_hook_state(sim, event)
    }
}

/// Whether a solve error happened before the time loop (bad settings, failed setup): then
/// there is no state worth a restart file.
pub fn is_before_run(e: &SolveError) -> bool {
    matches!(e, SolveError::Settings(_) | SolveError::Setup(_))
}

fn quote(a: &str) -> String {
    if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c)) {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', "'\\''"))
    }
}

/// The file name of the running program (`hourglass` for `target/release/hourglass`).
pub fn program_name() -> Option<String> {
    let arg0 = std::env::args_os().next()?;
    Path::new(&arg0).file_name().map(|s| s.to_string_lossy().into_owned())
}

/// The command that continues a driver run from `restart`: the driver's own command line
/// with `--restart FILE` in place of any earlier `--restart`.
pub fn driver_resume_command(driver: &str, restart: &Path) -> String {
    let mut args: Vec<String> = Vec::new();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--restart" {
            it.next();
        } else if !a.starts_with("--restart=") {
            args.push(quote(&a));
        }
    }
    args.push("--restart".into());
    args.push(quote(&restart.display().to_string()));
    format!("{driver} {}", args.join(" "))
}

/// The `mercury resume` command that continues a run from `restart` into `out`.
pub fn mercury_resume_command(restart: &Path, out: &Path, vtk: bool) -> String {
    let mut s = format!("mercury resume {}", quote(&restart.display().to_string()));
    if restart.parent() != Some(out) {
        s.push_str(&format!(" --out {}", quote(&out.display().to_string())));
    }
    if vtk {
        s.push_str(" --vtk");
    }
    s
}

/// What [`after_fault`] did.
#[derive(Debug)]
pub struct FaultRestart {
    /// The restart file to resume from.
    pub path: PathBuf,
    /// Whether it holds the state at the fault (`true`) or the last restart point before it.
    pub current: bool,
    /// Why the state at the fault was not written (it would not read back, or the write
    /// failed).
    pub reason: Option<String>,
}

/// After a fault in the time loop: flushes the files and writes a restart of the current
/// state if it reads back as a valid simulation; otherwise the last restart on disk stays.
pub fn after_fault(sim: &Simulation, files: &mut FileOutput) -> FaultRestart {
    let path = files.path("restart");
    let (current, reason) = match files.write_restart_if_valid(sim) {
        Ok(Ok(())) => (true, None),
        Ok(Err(invalid)) => (false, Some(format!("the state at the fault is not valid ({invalid})"))),
        Err(e) => (false, Some(format!("writing it failed ({e})"))),
    };
    FaultRestart { path, current, reason }
}

/// The lines printed after a fault: the error, where the restart is, how to resume.
pub fn fault_message(name: &str, error: &SolveError, restart: &FaultRestart, resume_commands: &[String]) -> String {
    let mut m = format!("error: {error}\n");
    if restart.current {
        m.push_str(&format!("{name}: wrote the state at the fault to {}\n", restart.path.display()));
    } else {
        let have = restart.path.is_file();
        m.push_str(&format!(
            "{name}: {}; {}\n",
            restart.reason.as_deref().unwrap_or("no restart written"),
            if have {
                format!("the last good state is {} (the last restart point)", restart.path.display())
            } else {
                "no restart file exists yet".to_string()
            }
        ));
        if !have {
            return m;
        }
    }
    m.push_str(&format!("{name}: to continue (after fixing the cause), run\n"));
    for c in resume_commands {
        m.push_str(&format!("    {c}\n"));
    }
    m
}

/// How a run that got past its start ended.
#[derive(Debug)]
pub enum RunEnd {
    /// It reached its end.
    Completed(RunSummary),
    /// A fault or a signal stopped it; the restart and the resume hint were written and
    /// printed. The process exit code.
    Stopped(u8),
}

/// The shared end of a run (drivers, `mercury run`, `mercury resume`): an error before the
/// time loop is returned as it is; a fault in the loop leaves a restart ([`after_fault`]) and
/// prints [`fault_message`]; a signal writes a restart of the finished step and prints how to
/// continue with `resume_commands`.
pub fn finish_run(
    name: &str,
    result: Result<RunSummary, SolveError>,
    interrupt: &Interrupt,
    sim: &Simulation,
    files: &mut FileOutput,
    resume_commands: &[String],
) -> Result<RunEnd, BoxError> {
    let summary = match result {
        Ok(s) => s,
        Err(e) if is_before_run(&e) => return Err(e.into()),
        Err(e) => {
            let restart = after_fault(sim, files);
            eprint!("{}", fault_message(name, &e, &restart, resume_commands));
            return Ok(RunEnd::Stopped(EXIT_FAULT));
        }
    };
    if let Some(sig) = interrupt.signal_name() {
        files.write_restart_now(sim)?;
        eprintln!(
            "{name}: stopped by {sig} at t = {} (step {}) after finishing the step; wrote {}\n{name}: to continue, run\n    {}",
            mercury_fmt::Num(sim.time()),
            sim.steps(),
            files.path("restart").display(),
            resume_commands.join("\n    ")
        );
        return Ok(RunEnd::Stopped(interrupt.exit_code()));
    }
    Ok(RunEnd::Completed(summary))
}
