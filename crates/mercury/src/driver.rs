//! Glue shared by driver binaries: common options and the run sequence.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mercury_core::{BoxError, EscapePolicy, HookState, Hooks, Integrator, Outputs, Simulation};
use mercury_fmt::Num;

use crate::faults;
use mercury_io::{
    FileKind, FileOutput, FileSpec, OutputSettings, RestartExtras, TrackOutput, TrajectoryFormat, TrajectoryOutput,
    VtkFormat, VtkOutput, read_restart,
};

/// Parses a finite number `>= 0` (for `--tmax`).
pub fn non_negative_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(x) => Err(format!("must be zero or positive (expected a finite number >= 0), got {}", Num(x))),
        Err(_) => Err(format!("expected a number, got '{s}'")),
    }
}

/// Parses a finite number `> 0`.
pub fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(x) => Err(format!("must be positive (expected a finite number > 0), got {}", Num(x))),
        Err(_) => Err(format!("expected a number, got '{s}'")),
    }
}

/// Parses a whole number `>= 1` (a save interval, a thread count).
pub fn positive_count(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(_) => Err("must be at least 1".into()),
        Err(_) => Err(format!("expected a whole number >= 1, got '{s}'")),
    }
}

/// Parses a number in `(0, 1]` (a restitution coefficient, a fraction of the particles).
pub fn unit_fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 1.0 => Ok(x),
        Ok(x) => Err(format!("expected a number in (0, 1], got {}", Num(x))),
        Err(_) => Err(format!("expected a number, got '{s}'")),
    }
}

/// Parses an angle in degrees in `[0, 90)` (an inclination).
pub fn angle_below_90(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if a.is_finite() && (0.0..90.0).contains(&a) => Ok(a),
        Ok(a) => Err(format!("expected an angle in [0, 90) degrees, got {}", Num(a))),
        Err(_) => Err(format!("expected a number, got '{s}'")),
    }
}

/// A time step on the command line: a number, or `auto` (chosen from the contact times).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DtArg {
    /// `auto`: the shortest contact time over 50, reported when the run starts.
    Auto,
    /// A fixed time step.
    Value(f64),
}

/// Parses `auto` or a finite number `> 0` (for `--dt`).
pub fn dt_arg(s: &str) -> Result<DtArg, String> {
    if s == "auto" {
        return Ok(DtArg::Auto);
    }
    positive_f64(s).map(DtArg::Value).map_err(|e| format!("{e} (or 'auto')"))
}

/// The options that change what is simulated (the time axis, the integrator, what happens to
/// escaping particles): every driver, `mercury run` and `mercury check` flatten this one
/// definition. [`SimArgs::apply`] sets them on a simulation.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SimArgs {
    /// Final simulated time, overriding the scene's
    #[arg(long, value_name = "T", value_parser = non_negative_f64, allow_negative_numbers = true)]
    pub tmax: Option<f64>,
    /// Time integrator [default: the scene's, normally velocity-verlet]
    #[arg(long, value_enum, value_name = "NAME")]
    pub integrator: Option<IntegratorArg>,
    /// Time step, overriding the scene's: a number, or `auto` (the shortest contact time of
    /// any species pair over 50; printed when the run starts)
    #[arg(long, value_name = "DT|auto", value_parser = dt_arg, allow_negative_numbers = true)]
    pub dt: Option<DtArg>,
    /// What happens to a particle leaving the domain with no wall to hold it [default: the
    /// scene's, normally error]
    #[arg(long, value_enum, value_name = "POLICY")]
    pub escape: Option<EscapeArg>,
}

impl SimArgs {
    /// Sets the options given on `sim`; an error names the option.
    pub fn apply(&self, sim: &mut Simulation) -> Result<(), BoxError> {
        if let Some(t) = self.tmax {
            sim.set_time_max(t).map_err(|e| format!("--tmax {}: {e}", Num(t)))?;
        }
        if let Some(i) = self.integrator {
            sim.set_integrator(i.into());
        }
        if let Some(e) = self.escape {
            sim.set_escape_policy(e.into());
        }
        match self.dt {
            Some(DtArg::Auto) => sim.set_time_step_auto(),
            Some(DtArg::Value(dt)) => sim.set_time_step(dt).map_err(|e| format!("--dt {}: {e}", Num(dt)))?,
            None => {}
        }
        Ok(())
    }
}

/// ParaView output: `--vtk` and `--vtk-format`, one definition for the drivers, `mercury run`
/// and `mercury resume`.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct VtkArgs {
    /// Also write ParaView files (NAME_N.vtu, NAME.pvd) at the .data file's interval
    #[arg(long)]
    pub vtk: bool,
    /// Encoding of the ParaView files' arrays (implies --vtk when given)
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub vtk_format: Option<VtkFormatArg>,
}

impl VtkArgs {
    /// The ParaView format asked for on the command line, if any (`--vtk-format` alone
    /// implies `--vtk`).
    pub fn format(&self) -> Option<VtkFormat> {
        match (self.vtk, self.vtk_format) {
            (_, Some(f)) => Some(f.into()),
            (true, None) => Some(VtkFormat::Ascii),
            (false, None) => None,
        }
    }
}

/// `--threads N`: the size of the thread pool (default: rayon's, `RAYON_NUM_THREADS` or one
/// per CPU). Results are bit-identical for any thread count.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct ThreadsArg {
    /// Worker threads [default: RAYON_NUM_THREADS, or one per CPU]; results do not depend on it
    #[arg(long, value_name = "N", value_parser = positive_count)]
    pub threads: Option<u64>,
}

impl ThreadsArg {
    /// Sizes the global thread pool when `--threads` is given (once per process; a second
    /// call, or a pool already in use, is an error naming the option).
    pub fn apply(&self) -> Result<(), BoxError> {
        if let Some(n) = self.threads {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n as usize)
                .build_global()
                .map_err(|e| format!("--threads {n}: cannot set up the thread pool: {e}"))?;
        }
        Ok(())
    }
}

/// Options every driver accepts (and `mercury run`, which flattens this same struct).
/// Flatten it into the driver's own `clap::Parser`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct DriverArgs {
    /// Folder for the output files (created if missing) [default: out/NAME]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Final time, time step, integrator, escape policy.
    #[command(flatten)]
    pub sim: SimArgs,
    /// Continue the run stored in this restart file (written by an earlier run, or after a
    /// fault or a signal)
    #[arg(long, value_name = "FILE")]
    pub restart: Option<PathBuf>,
    /// Save every N steps (all files), overriding the scene's intervals
    #[arg(long, value_name = "N", value_parser = positive_count, allow_negative_numbers = true)]
    pub save_count: Option<u64>,
    /// Write only these files, a comma-separated list of `data`, `fstat`, `ene`, `restart`
    /// and the run's own (`profile`: chute and scenes with `[profile]`, `discharge`: hopper
    /// and scenes with a `discharge`), the trajectories `xyz`, `dump`, `mbin` (at the `.data`
    /// interval), or `none` [default: the run's set, printed when it starts]
    #[arg(long, value_enum, value_delimiter = ',', value_name = "LIST")]
    pub files: Option<Vec<OutputFile>>,
    /// ParaView files.
    #[command(flatten)]
    pub vtk: VtkArgs,
    /// Record these particles (ids, comma-separated: `0,17`) every --track-every steps to
    /// NAME.track: time, position, velocity, angular velocity, force
    #[arg(long, value_delimiter = ',', value_name = "IDS")]
    pub track: Option<Vec<u64>>,
    /// Steps between records of NAME.track [default: the scene's `[track] every`, else the
    /// .data file's interval]
    #[arg(long, value_name = "N", value_parser = positive_count, allow_negative_numbers = true)]
    pub track_every: Option<u64>,
    /// Thread count.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Print nothing but errors
    #[arg(long, short)]
    pub quiet: bool,
}

impl DriverArgs {
    /// The track asked for: `--track` ids (or `scene`'s, a scene file's `[track]`) and the
    /// steps between records (`--track-every`, else the scene's, else `data_every`); `None`
    /// without ids or when `--files` leaves out `track`.
    pub fn track_request(&self, scene: Option<(Vec<u64>, u64)>, data_every: u64) -> Option<(Vec<u64>, u64)> {
        let (ids, every) = match (&self.track, scene) {
            (Some(ids), scene) => (ids.clone(), scene.map_or(data_every, |s| s.1)),
            (None, Some(s)) => s,
            (None, None) => return None,
        };
        let every = self.track_every.unwrap_or(every);
        (self.writes(OutputFile::Track) && !ids.is_empty()).then_some((ids, every))
    }

    /// Whether `--files` leaves `file` on: true without `--files`, otherwise whether the list
    /// names it. For a driver's own files (`profile`, `discharge`), which are on by default;
    /// the four MercuryDPM files follow the driver's settings ([`select_files`]).
    pub fn writes(&self, file: OutputFile) -> bool {
        self.files.as_ref().is_none_or(|list| list.contains(&file))
    }

    /// Applies the options to a built (or restored) run: [`SimArgs::apply`], then
    /// `--save-count` and `--files` (with `extras`, the run's own files, see
    /// [`select_files`]) on its output settings. The same for every driver and `mercury run`.
    pub fn apply(
        &self,
        sim: &mut Simulation,
        settings: &mut OutputSettings,
        extras: &[OutputFile],
    ) -> Result<(), BoxError> {
        self.sim.apply(sim)?;
        if let Some(n) = self.save_count {
            for f in [&mut settings.data, &mut settings.fstat, &mut settings.ene, &mut settings.restart] {
                f.save_count = n;
            }
        }
        if let Some(list) = &self.files {
            select_files(list, extras, settings)?;
        }
        Ok(())
    }
}

/// An output file on the command line (`--files`).
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFile {
    /// `NAME.data` (particle positions and velocities)
    Data,
    /// `NAME.fstat` (contact forces)
    Fstat,
    /// `NAME.ene` (energies)
    Ene,
    /// `NAME.restart` (the complete state)
    Restart,
    /// `NAME.profile` (a time-averaged depth profile: chute, scenes with `[profile]`)
    Profile,
    /// `NAME.discharge` (mass against time through an outlet: hopper, scenes with a
    /// `discharge`)
    Discharge,
    /// `NAME.xyz`: extended XYZ trajectory (OVITO, ASE, VMD), at the `.data` interval
    Xyz,
    /// `NAME.dump`: LAMMPS text dump (VMD, OVITO), at the `.data` interval
    Dump,
    /// `NAME.mbin`: mercury's binary particle and contact records, at the `.data` interval
    Mbin,
    /// `NAME.track` (chosen particles every N steps: `--track`, scenes with `[track]`)
    Track,
    /// No file
    None,
}

impl OutputFile {
    /// The file's extension (`data`, ...; `none` for [`OutputFile::None`]).
    pub fn extension(self) -> &'static str {
        match self {
            Self::Data => "data",
            Self::Fstat => "fstat",
            Self::Ene => "ene",
            Self::Restart => "restart",
            Self::Profile => "profile",
            Self::Discharge => "discharge",
            Self::Xyz => "xyz",
            Self::Dump => "dump",
            Self::Mbin => "mbin",
            Self::Track => "track",
            Self::None => "none",
        }
    }
}

/// Applies a `--files` list to the four MercuryDPM files: a file in the list is written (at
/// its own interval, or, if it was off, at the interval of the first file that was on, 500
/// steps when none was), a file not in the list is not. `extras` are the other files the
/// run can write (`profile`, `discharge`); a list naming another file, or `none` together
/// with a file, is an error naming it.
pub fn select_files(list: &[OutputFile], extras: &[OutputFile], settings: &mut OutputSettings) -> Result<(), String> {
    if list.contains(&OutputFile::None) && list.len() > 1 {
        return Err("--files: `none` cannot be combined with other files".into());
    }
    let core = [OutputFile::Data, OutputFile::Fstat, OutputFile::Ene, OutputFile::Restart];
    if let Some(f) = list
        .iter()
        .find(|f| **f != OutputFile::None && !core.contains(f) && !extras.contains(f) && !TRAJECTORIES.contains(f))
    {
        let mut known: Vec<&str> = core.iter().chain(extras).chain(&TRAJECTORIES).map(|f| f.extension()).collect();
        known.push("none");
        return Err(format!(
            "--files: this run writes no {} file; expected some of {}",
            f.extension(),
            known.join(", ")
        ));
    }
    let fallback = [settings.data, settings.fstat, settings.ene, settings.restart]
        .iter()
        .find(|f| f.kind == FileKind::OneFile)
        .map_or(500, |f| f.save_count);
    for (file, spec) in
        core.into_iter().zip([&mut settings.data, &mut settings.fstat, &mut settings.ene, &mut settings.restart])
    {
        let on = list.contains(&file);
        if on && spec.kind == FileKind::NoFile {
            spec.kind = FileKind::OneFile;
            spec.save_count = fallback;
        } else if !on {
            spec.kind = FileKind::NoFile;
        }
    }
    Ok(())
}

/// The per-record particle files any run can write besides MercuryDPM's (`--files xyz,dump,mbin`).
pub const TRAJECTORIES: [OutputFile; 3] = [OutputFile::Xyz, OutputFile::Dump, OutputFile::Mbin];

/// The sinks of the trajectory files a `--files` list names (extended XYZ, LAMMPS dump,
/// binary), each at the `.data` file's interval (also when `.data` itself is off).
pub fn trajectory_outputs(
    list: Option<&[OutputFile]>,
    dir: &std::path::Path,
    name: &str,
    settings: &OutputSettings,
) -> Vec<TrajectoryOutput> {
    let spec = FileSpec::every(settings.data.save_count);
    let formats = [
        (OutputFile::Xyz, TrajectoryFormat::ExtXyz),
        (OutputFile::Dump, TrajectoryFormat::LammpsDump),
        (OutputFile::Mbin, TrajectoryFormat::Binary),
    ];
    formats
        .iter()
        .filter(|(f, _)| list.is_some_and(|l| l.contains(f)))
        .map(|&(_, format)| TrajectoryOutput::new(dir, name, format, spec))
        .collect()
}

/// `files` (the line printed when a run starts) with the trajectory files appended.
pub fn describe_trajectories(mut files: String, outputs: &[TrajectoryOutput], settings: &OutputSettings) -> String {
    for t in outputs {
        files = if files == "no files" { String::new() } else { files + ", " };
        let ext = t.path().extension().and_then(|e| e.to_str()).unwrap_or("");
        files.push_str(&format!(".{ext} every {} steps", settings.data.save_count));
    }
    files
}

/// Escape policies on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum EscapeArg {
    /// Stop the run with an error naming the particle (and write a restart file)
    Error,
    /// Delete the particle
    Delete,
    /// Let it go (the domain only bounds output)
    Ignore,
}

impl From<EscapeArg> for EscapePolicy {
    fn from(a: EscapeArg) -> Self {
        match a {
            EscapeArg::Error => EscapePolicy::Error,
            EscapeArg::Delete => EscapePolicy::Delete,
            EscapeArg::Ignore => EscapePolicy::Ignore,
        }
    }
}

/// ParaView array encodings on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VtkFormatArg {
    /// Text
    #[default]
    Ascii,
    /// Base64-encoded binary (exact, smaller for full-precision numbers)
    Binary,
}

impl From<VtkFormatArg> for VtkFormat {
    fn from(a: VtkFormatArg) -> Self {
        match a {
            VtkFormatArg::Ascii => VtkFormat::Ascii,
            VtkFormatArg::Binary => VtkFormat::Binary,
        }
    }
}

impl std::fmt::Display for VtkFormatArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Ascii => "ascii",
            Self::Binary => "binary",
        })
    }
}

/// Integrator names on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorArg {
    /// Velocity Verlet with predicted velocity in dissipative forces and contact boundaries
    /// resolved within the step (mercury's default)
    VelocityVerlet,
    /// Velocity Verlet with half-step velocity in dissipative forces (MercuryDPM, LAMMPS)
    VelocityVerletHalfStep,
    /// Symplectic Euler (first order, one force evaluation per step)
    SymplecticEuler,
    /// Forest-Ruth fourth-order symplectic scheme (three force evaluations per step)
    ForestRuth,
}

impl From<IntegratorArg> for Integrator {
    fn from(a: IntegratorArg) -> Self {
        match a {
            IntegratorArg::VelocityVerlet => Integrator::VelocityVerlet,
            IntegratorArg::VelocityVerletHalfStep => Integrator::VelocityVerletHalfStep,
            IntegratorArg::SymplecticEuler => Integrator::SymplecticEuler,
            IntegratorArg::ForestRuth => Integrator::ForestRuth,
        }
    }
}

/// The folder a driver writes into: `--out`, or `out/NAME`.
pub fn output_dir(name: &str, args: &DriverArgs) -> PathBuf {
    args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(name))
}

/// Runs a driver: builds the scene with `build` (or reads `--restart`), applies `--tmax`,
/// writes output files into `--out` (default `out/NAME`) and prints a one-line summary.
/// `build` returns the simulation and its output settings; `hooks` add the scene's
/// behaviour (initial conditions, moving walls, ...). Errors are printed as one clear
/// message; the exit code is then non-zero: [`faults::EXIT_ERROR`] for bad input,
/// [`faults::EXIT_FAULT`] for a fault during the run (with a restart file and the command
/// that resumes), [`faults::EXIT_SIGINT`] / [`faults::EXIT_SIGTERM`] after a signal (the
/// step in progress is finished and a restart written; see [`crate::faults`]).
pub fn run(
    name: &str,
    args: &DriverArgs,
    build: impl FnOnce() -> Result<(Simulation, OutputSettings), BoxError>,
    hooks: &mut dyn Hooks,
) -> ExitCode {
    run_scene(name, args, &[], &[], build, hooks)
}

/// [`run`] for a driver that writes files of its own besides the four MercuryDPM files
/// (`extras`: the chute's `profile`, the hopper's `discharge`): `--files` may name them, and
/// the line printed when the run starts lists those that are on ([`DriverArgs::writes`]).
/// The driver itself writes them, and computes them only when they are on.
pub fn run_with_extras(
    name: &str,
    args: &DriverArgs,
    extras: &[OutputFile],
    build: impl FnOnce() -> Result<(Simulation, OutputSettings), BoxError>,
    hooks: &mut dyn Hooks,
) -> ExitCode {
    run_scene(name, args, &[], extras, build, hooks)
}

/// [`run_with_extras`] for a driver whose own options define its scene (`options`, from
/// [`scene_options`]): the restart files record the driver and these options
/// ([`RunWriter`]), and a `--restart` written by another driver, another scene or with other
/// options is refused with a message saying how to continue it.
pub fn run_scene(
    name: &str,
    args: &DriverArgs,
    options: &[(String, String)],
    extras: &[OutputFile],
    build: impl FnOnce() -> Result<(Simulation, OutputSettings), BoxError>,
    hooks: &mut dyn Hooks,
) -> ExitCode {
    match try_run(name, args, options, extras, build, hooks) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(faults::EXIT_ERROR)
        }
    }
}

fn try_run(
    name: &str,
    args: &DriverArgs,
    options: &[(String, String)],
    extras: &[OutputFile],
    build: impl FnOnce() -> Result<(Simulation, OutputSettings), BoxError>,
    hooks: &mut dyn Hooks,
) -> Result<ExitCode, BoxError> {
    args.threads.apply()?;
    // The binary (`hourglass`), which may differ from the run's name (`hourglass_2d`).
    let program = faults::program_name().unwrap_or_else(|| name.to_string());
    let writer = RunWriter::Driver { name: program.clone(), options: options.to_vec() };
    let (mut sim, mut settings, lengths, restart_extras) = match &args.restart {
        Some(path) => {
            let r = read_restart(path)?;
            if !args.quiet {
                for note in &r.notes {
                    eprintln!("{name}: {}: {note}", path.display());
                }
            }
            check_restart_writer(&writer, path, &r.sim, args.quiet)?;
            (r.sim, r.settings, r.file_lengths, r.extras)
        }
        None => {
            let (sim, settings) = build()?;
            // The particles the driver will create in `setup_initial_conditions`
            // (`Simulation::plan_particles`), against what the machine has.
            crate::memory::guard(
                name,
                &sim,
                "make the scene smaller (fewer particles), or run it where more memory is free",
            )?;
            (sim, settings, None, RestartExtras::default())
        }
    };
    writer.record(sim.hook_state_mut());
    if let Some(t) = args.sim.tmax {
        check_continued_tmax(&sim, t, args.restart.as_deref())?;
    }
    let mut extras = extras.to_vec();
    if args.track.is_some() {
        extras.push(OutputFile::Track);
    }
    args.apply(&mut sim, &mut settings, &extras)?;
    let dir = output_dir(name, args);
    let file_name = sim.name().to_string();
    let vtk_spec = FileSpec::every(settings.data.save_count);
    let trajectories = trajectory_outputs(args.files.as_deref(), &dir, &file_name, &settings);
    let mut out = FileOutput::new(&dir, &file_name, settings)?
        .with_resume_lengths(lengths)?
        .with_restart_extras(restart_extras)
        .with_trajectories(trajectories)?;
    let settings = *out.settings();
    let mut vtk = match args.vtk.format() {
        Some(format) => Some(VtkOutput::new(&dir, &file_name, vtk_spec)?.with_format(format)),
        None => None,
    };
    let mut track = match args.track_request(None, settings.data.save_count) {
        Some((ids, every)) => Some(TrackOutput::new(&dir, &file_name, ids, every)?),
        None => None,
    };
    let interrupt = faults::Interrupt::install()?;
    if !args.quiet {
        eprintln!("{name}: {}", start_line(&sim));
        let mut files = describe_trajectories(settings.describe(vtk.is_some()), out.trajectories(), &settings);
        for e in extras.iter().filter(|e| args.writes(**e) && **e != OutputFile::Track) {
            add_file(&mut files, &format!(".{} at the end", e.extension()));
        }
        if let Some(t) = &track {
            add_file(&mut files, &track_line(t));
        }
        eprintln!("{name}: output: {files}");
    }
    let mut announce = Announce { name, quiet: args.quiet, inner: hooks };
    let result = {
        let mut guarded = faults::StopOnSignal { hooks: &mut announce, interrupt: &interrupt };
        let mut sinks: Vec<&mut dyn mercury_core::Output> = vec![&mut out];
        if let Some(v) = vtk.as_mut() {
            sinks.push(v);
        }
        if let Some(t) = track.as_mut() {
            sinks.push(t);
        }
        let mut all = Outputs(sinks);
        sim.solve(&mut guarded, &mut faults::SkipFinalOnSignal { inner: &mut all, interrupt: &interrupt })
    };
    // The hooks' state after the last finished step, for the restart a fault or a signal
    // leaves (the restart points inside the loop saved theirs).
    save_hook_state(&mut sim, hooks);
    let restart_path = out.path("restart");
    let resume = [
        faults::driver_resume_command(&program, &restart_path),
        format!(
            "{} --without-hooks   (the particles alone, without this driver's actions and files)",
            faults::mercury_resume_command(&restart_path, &dir, vtk.is_some())
        ),
    ];
    let summary = match faults::finish_run(name, result, &interrupt, &sim, &mut out, &resume)? {
        faults::RunEnd::Completed(s) => s,
        faults::RunEnd::Stopped(code) => return Ok(ExitCode::from(code)),
    };
    if !args.quiet {
        eprintln!("{name}: {}", summary_line(&summary, sim.particles().len()));
        eprintln!("{name}: {}", wrote_line(&dir, &file_name, out.settings(), vtk.is_some()));
        if let Some(t) = &track {
            eprintln!("{name}: wrote {}", t.path().display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `starting, running to t = 1 with dt = 1e-6` or `continuing from t = 0.5 (step 500000),
/// running to t = 1 with dt = 1e-6` (`dt = auto` before the analysis has chosen it).
pub fn start_line(sim: &Simulation) -> String {
    let what = if sim.is_restarted() {
        format!("continuing from t = {} (step {})", Num(sim.time()), sim.steps())
    } else {
        "starting".into()
    };
    let dt = if sim.time_step_is_auto() { "auto".to_string() } else { Num(sim.time_step()).to_string() };
    format!("{what}, running to t = {} with dt = {dt}", Num(sim.time_max()))
}

/// `10000 steps, t = 0.01, 1 particle, 0.11 s (9.19e4 particle-steps/s)`: the line printed
/// when a run ends (`particles`: how many there are at the end).
pub fn summary_line(summary: &mercury_core::RunSummary, particles: usize) -> String {
    format!(
        "{} steps, t = {}, {}, {} ({} particle-steps/s)",
        summary.steps,
        Num(summary.time),
        mercury_fmt::count(particles, "particle"),
        mercury_fmt::seconds(summary.wall_seconds),
        Num(summary.particle_steps_per_second)
    )
}

/// Appends `part` to the list of files a run writes (`no files` is replaced).
pub fn add_file(files: &mut String, part: &str) {
    if files == "no files" {
        files.clear();
    } else {
        files.push_str(", ");
    }
    files.push_str(part);
}

/// `.track every 100 steps (particles id 0, 5)`: a track's part of the line printed when a
/// run starts.
pub fn track_line(t: &TrackOutput) -> String {
    let ids: Vec<String> = t.ids().iter().map(u64::to_string).collect();
    format!(".track every {} steps (particles id {})", t.every(), ids.join(", "))
}

/// Replaces the hooks' sections of the simulation's [`HookState`] with their state now (the
/// other sections stay): called after `solve` returns, before the restart a fault or a signal
/// leaves is written.
pub fn save_hook_state(sim: &mut Simulation, hooks: &dyn Hooks) {
    let mut state = std::mem::take(sim.hook_state_mut());
    hooks.save_state(sim, &mut state);
    sim.set_hook_state(state);
}

/// Refuses a `--tmax` at or before the time of the run read from a restart file (`restart`:
/// its path; nothing is refused for a new run): it would run no step.
pub fn check_continued_tmax(sim: &Simulation, tmax: f64, restart: Option<&Path>) -> Result<(), String> {
    match restart {
        Some(path) if sim.is_restarted() && tmax <= sim.time() => Err(format!(
            "--tmax {} is not after the time of {}, t = {} (step {}): nothing would run; give a --tmax above {}",
            mercury_fmt::exact(tmax),
            path.display(),
            Num(sim.time()),
            sim.steps(),
            mercury_fmt::exact(sim.time())
        )),
        _ => Ok(()),
    }
}

/// The restart section naming who wrote a run ([`RunWriter`]).
pub const RUN_SECTION: &str = "run";

/// The restart section holding the scene file of a `mercury run` (its text, as read).
pub const SCENE_TEXT_SECTION: &str = "scene.toml";

/// Who wrote a run, recorded in its restart files (section [`RUN_SECTION`]), so that a
/// continued run is refused by the wrong driver or scene.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunWriter {
    /// A driver binary, with the options that define its scene (`--outlet 5`, ...).
    Driver {
        /// The driver's name (`hopper`).
        name: String,
        /// Its scene's options: long name (without `--`) and value, in the driver's order.
        options: Vec<(String, String)>,
    },
    /// `mercury run SCENE.toml`: the scene file's path (its text is in the section
    /// [`SCENE_TEXT_SECTION`]).
    Scene {
        /// The scene file, as given on the command line.
        path: String,
    },
}

impl RunWriter {
    /// Stores this writer in `state`.
    pub fn record(&self, state: &mut HookState) {
        let lines = match self {
            Self::Driver { name, options } => {
                let mut l = vec![format!("writer driver {name}")];
                l.extend(options.iter().map(|(k, v)| format!("option {k} {v}")));
                l
            }
            Self::Scene { path } => vec!["writer scene".to_string(), format!("path {path}")],
        };
        state.set(RUN_SECTION, lines);
    }

    /// The writer recorded in `state` (`None`: a restart written by MercuryDPM, or by a
    /// program that records none).
    pub fn read(state: &HookState) -> Result<Option<Self>, mercury_io::IoError> {
        let Some(r) = mercury_io::StateReader::open(state, RUN_SECTION) else { return Ok(None) };
        let lines = state.get(RUN_SECTION).unwrap_or_default();
        let rest = |key: &str| lines.iter().find_map(|l| l.strip_prefix(key).map(str::to_string));
        match r.words("writer")?.as_slice() {
            ["driver", name] => {
                let options = lines
                    .iter()
                    .filter_map(|l| l.strip_prefix("option "))
                    .map(|o| match o.split_once(' ') {
                        Some((k, v)) => (k.to_string(), v.to_string()),
                        None => (o.to_string(), String::new()),
                    })
                    .collect();
                Ok(Some(Self::Driver { name: name.to_string(), options }))
            }
            ["scene"] => Ok(Some(Self::Scene { path: rest("path ").unwrap_or_default() })),
            w => Err(r.error(None, "writer", format!("expected `driver NAME` or `scene`, found '{}'", w.join(" ")))),
        }
    }

    /// The command that starts this run (`hopper --outlet 5`, `mercury run SCENE`).
    pub fn command(&self) -> String {
        match self {
            Self::Driver { name, options } => {
                let mut s = name.clone();
                for (k, v) in options.iter().filter(|(_, v)| !v.is_empty() && v != "false") {
                    if v == "true" {
                        s.push_str(&format!(" --{k}"));
                    } else {
                        s.push_str(&format!(" --{k} {v}"));
                    }
                }
                s
            }
            Self::Scene { path } => format!("mercury run {path}"),
        }
    }
}

/// Whether two option values mean the same: equal text, or equal numbers (`5` and `5.0`).
fn same_value(a: &str, b: &str) -> bool {
    a == b || matches!((a.parse::<f64>(), b.parse::<f64>()), (Ok(x), Ok(y)) if x == y)
}

/// Refuses a restart file written by another driver, a scene file, or this driver with
/// other scene options, saying how to continue it; a restart that records no writer (one of
/// MercuryDPM's, say) is continued with a note (unless `quiet`).
pub fn check_restart_writer(this: &RunWriter, path: &Path, sim: &Simulation, quiet: bool) -> Result<(), String> {
    let file = path.display();
    let found = RunWriter::read(sim.hook_state()).map_err(|e| e.to_string())?;
    let (RunWriter::Driver { name, options }, Some(w)) = (this, &found) else {
        if found.is_none() && !quiet {
            eprintln!(
                "{}: note: {file} does not say which driver or scene wrote it (a MercuryDPM file, or an older \
                 mercury's); continuing it with this driver's actions",
                match this {
                    RunWriter::Driver { name, .. } => name.as_str(),
                    RunWriter::Scene { .. } => "mercury",
                }
            );
        }
        return Ok(());
    };
    match w {
        RunWriter::Driver { name: n, options: o } if n == name => {
            let differ: Vec<String> = o
                .iter()
                .filter_map(|(k, v)| {
                    let now = options.iter().find(|(k2, _)| k2 == k).map_or("", |(_, v2)| v2.as_str());
                    (!same_value(v, now))
                        .then(|| format!("--{k} {v} (this run: {})", if now.is_empty() { "unset" } else { now }))
                })
                .collect();
            if differ.is_empty() {
                return Ok(());
            }
            Err(format!(
                "{file} was written by `{}`, with other scene options than this run: {}; continue it with the options \
                 it was written with: {} --restart {file}",
                w.command(),
                differ.join(", "),
                w.command()
            ))
        }
        RunWriter::Driver { .. } => Err(format!(
            "{file} was written by the {} driver, not by {name}: continue it with `{} --restart {file}`",
            match w {
                RunWriter::Driver { name, .. } => name.as_str(),
                RunWriter::Scene { .. } => "",
            },
            w.command()
        )),
        RunWriter::Scene { path: scene } => Err(format!(
            "{file} was written by `mercury run {scene}`, not by the {name} driver: continue it with `mercury resume \
             {file}` (which runs the scene's actions from the copy of the scene file stored in it)"
        )),
    }
}

/// A driver's scene options, for [`run_scene`]: every option of its command line `A` that is
/// not one of the [`DriverArgs`] (which only say how the run is carried out), with its value
/// (given or default; `true`/`false` for a switch, empty when unset), in declaration order.
pub fn scene_options<A: clap::CommandFactory>() -> Vec<(String, String)> {
    let cmd = A::command();
    let common: Vec<String> = <DriverArgs as clap::Args>::augment_args(clap::Command::new("common"))
        .get_arguments()
        .map(|a| a.get_id().to_string())
        .collect();
    let Ok(matches) = cmd.clone().try_get_matches_from(std::env::args_os()) else { return Vec::new() };
    cmd.get_arguments()
        .filter(|a| {
            let id = a.get_id().as_str();
            !common.iter().any(|c| c == id) && id != "help" && id != "version" && a.get_long().is_some()
        })
        .map(|a| {
            let value = matches
                .get_raw(a.get_id().as_str())
                .map(|v| v.map(|x| x.to_string_lossy().into_owned()).collect::<Vec<_>>().join(" "))
                .unwrap_or_default();
            (a.get_long().unwrap_or_default().to_string(), value)
        })
        .collect()
}

/// `wrote DIR/NAME.data, .ene, .restart and NAME.pvd (ParaView)`, the files a finished run
/// wrote (its driver's own files are reported by the driver), or `wrote no files`.
pub fn wrote_line(dir: &std::path::Path, name: &str, settings: &OutputSettings, vtk: bool) -> String {
    let written = settings.written();
    let pvd = if vtk { format!("{name}.pvd (ParaView)") } else { String::new() };
    match (written.split_first(), vtk) {
        (None, false) => "wrote no files".into(),
        (None, true) => format!("wrote {}/{pvd}", dir.display()),
        (Some((first, rest)), _) => {
            let mut s = format!("wrote {}/{name}.{first}", dir.display());
            for r in rest {
                s.push_str(&format!(", .{r}"));
            }
            if vtk {
                s.push_str(&format!(" and {pvd}"));
            }
            s
        }
    }
}

/// Forwards every hook and prints the engine's run notes (time step, warnings, model) when
/// the time loop starts, and the warnings of re-checks during the run (particles inserted
/// smaller than any analysed) after the step that made them.
pub struct Announce<'a> {
    /// Run name, the prefix of every line.
    pub name: &'a str,
    /// Print nothing (`--quiet`).
    pub quiet: bool,
    /// The scene's hooks.
    pub inner: &'a mut dyn Hooks,
}

impl Hooks for Announce<'_> {
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        self.inner.setup_initial_conditions(sim)
    }
    fn actions_on_restart(&mut self, sim: &mut Simulation) {
        self.inner.actions_on_restart(sim);
    }
    fn actions_before_time_loop(&mut self, sim: &mut Simulation) {
        // `--quiet` prints nothing but errors (scripts and tests rely on it); the notes stay
        // available to them as `Simulation::run_notes`.
        if !self.quiet {
            for note in sim.run_notes() {
                eprintln!("{}: {note}", self.name);
            }
        }
        self.inner.actions_before_time_loop(sim);
    }
    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        self.inner.actions_before_time_step(sim);
    }
    fn actions_after_time_step(&mut self, sim: &mut Simulation) {
        self.inner.actions_after_time_step(sim);
        for note in sim.take_late_notes() {
            if !self.quiet {
                eprintln!("{}: {note}", self.name);
            }
        }
    }
    fn custom_output(&mut self, sim: &Simulation) {
        self.inner.custom_output(sim);
    }
    fn continue_solve(&mut self, sim: &Simulation) -> bool {
        self.inner.continue_solve(sim)
    }
    fn actions_after_solve(&mut self, sim: &mut Simulation) {
        self.inner.actions_after_solve(sim);
    }
    fn save_state(&self, sim: &Simulation, state: &mut HookState) {
        self.inner.save_state(sim, state);
    }
    fn restore_state(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        self.inner.restore_state(sim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_files_keeps_the_listed_files_at_their_intervals() {
        // free_cooling's settings: fstat off, the others every 4000 steps.
        let mut s = OutputSettings::every(4000);
        s.fstat = FileSpec::none();
        select_files(&[OutputFile::Fstat, OutputFile::Ene], &[], &mut s).unwrap();
        assert_eq!(s.written(), ["fstat", "ene"]);
        // A file switched on takes the interval of the first one that was on.
        assert_eq!((s.fstat.save_count, s.ene.save_count), (4000, 4000));
        assert_eq!(s.describe(false), ".fstat every 4000 steps, .ene every 4000 steps");
        select_files(&[OutputFile::None], &[], &mut s).unwrap();
        assert!(s.written().is_empty());
        assert_eq!(s.describe(false), "no files");
        // Nothing on before: 500 steps.
        select_files(&[OutputFile::Data], &[], &mut s).unwrap();
        assert_eq!((s.written(), s.data.save_count), (vec!["data"], 500));
        // A driver's own file: accepted when declared, leaving the four files off.
        select_files(&[OutputFile::Profile], &[OutputFile::Profile], &mut s).unwrap();
        assert!(s.written().is_empty());
    }

    #[test]
    fn select_files_names_what_it_rejects() {
        let mut s = OutputSettings::default();
        let e = select_files(&[OutputFile::Discharge], &[OutputFile::Profile], &mut s).unwrap_err();
        assert_eq!(
            e,
            "--files: this run writes no discharge file; expected some of data, fstat, ene, restart, profile, xyz, dump, mbin, none"
        );
        let e = select_files(&[OutputFile::None, OutputFile::Ene], &[], &mut s).unwrap_err();
        assert_eq!(e, "--files: `none` cannot be combined with other files");
        // Nothing was changed by a rejected list.
        assert_eq!(s, OutputSettings::default());
    }

    #[test]
    fn wrote_line_lists_the_files_written() {
        let dir = std::path::Path::new("out");
        let mut s = OutputSettings::every(10);
        s.fstat = FileSpec::none();
        assert_eq!(wrote_line(dir, "x", &s, false), "wrote out/x.data, .ene, .restart");
        assert_eq!(wrote_line(dir, "x", &s, true), "wrote out/x.data, .ene, .restart and x.pvd (ParaView)");
        assert_eq!(wrote_line(dir, "x", &OutputSettings::none(), true), "wrote out/x.pvd (ParaView)");
        assert_eq!(wrote_line(dir, "x", &OutputSettings::none(), false), "wrote no files");
    }
}
