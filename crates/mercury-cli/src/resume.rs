//! `mercury resume FILE.restart`: continue a run from its restart file.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mercury::core::Outputs;
use mercury::driver::{Announce, VtkFormatArg, describe_trajectories, non_negative_f64};
use mercury::faults::{self, Interrupt, SkipFinalOnSignal, StopOnSignal};
use mercury::io::{FileOutput, FileSpec, VtkOutput, read_restart};
use mercury::{NoHooks, Output};

use crate::expect_extension;
use crate::progress::Progress;

/// Options of `mercury resume`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct ResumeArgs {
    /// The restart file (NAME.restart) of an earlier run
    pub restart: PathBuf,
    /// Final simulated time [default: the one stored in the restart file]
    #[arg(long, value_name = "T", value_parser = non_negative_f64)]
    pub tmax: Option<f64>,
    /// Folder for the output files; the run's files there are continued [default: the
    /// restart file's folder]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write ParaView files (NAME_N.vtu, NAME.pvd) at the .data file's interval
    #[arg(long)]
    pub vtk: bool,
    /// Encoding of the ParaView files' arrays
    #[arg(long, value_enum, value_name = "FORMAT", default_value_t)]
    pub vtk_format: VtkFormatArg,
    /// Print nothing but errors (no progress bar)
    #[arg(long, short)]
    pub quiet: bool,
}

/// `mercury resume FILE.restart [--tmax T] [--out DIR] [--vtk] [--quiet]`. Returns the exit
/// code of a run that stopped early (a signal or a fault, after writing a restart file and
/// printing how to resume).
pub(crate) fn resume_command(args: &ResumeArgs) -> anyhow::Result<Option<u8>> {
    let path = &args.restart;
    expect_extension(path, "restart", "a restart file")?;
    let restart = read_restart(path)?;
    let (mut sim, settings, lengths) = (restart.sim, restart.settings, restart.file_lengths);
    if !args.quiet {
        for note in &restart.notes {
            eprintln!("{}: {note}", path.display());
        }
    }
    if let Some(t) = args.tmax {
        sim.set_time_max(t).with_context(|| format!("--tmax {t}"))?;
    }
    let dir = args.out.clone().unwrap_or_else(|| path.parent().unwrap_or(Path::new(".")).to_path_buf());
    let dir = if dir.as_os_str().is_empty() { PathBuf::from(".") } else { dir };
    let name = sim.name().to_string();
    let vtk_spec = FileSpec::every(settings.data.save_count);
    let mut files = FileOutput::new(&dir, &name, settings)?
        .with_resume_lengths(lengths)?
        .with_restart_extras(restart.extras)
        .with_resumed_trajectories()?;
    let mut vtk =
        if args.vtk { Some(VtkOutput::new(&dir, &name, vtk_spec)?.with_format(args.vtk_format.into())) } else { None };
    if !args.quiet {
        eprintln!(
            "{name}: continuing from t = {} (step {}) to t = {} with dt = {}, {} particles",
            sim.time(),
            sim.steps(),
            sim.time_max(),
            sim.time_step(),
            sim.particles().len()
        );
        let described = files.settings().describe(vtk.is_some());
        eprintln!("{name}: output: {}", describe_trajectories(described, files.trajectories(), files.settings()));
    }
    let interrupt = Interrupt::install()?;
    let result = {
        let mut outputs: Vec<&mut dyn Output> = vec![&mut files];
        if let Some(v) = vtk.as_mut() {
            outputs.push(v);
        }
        let mut sinks = Outputs(outputs);
        let mut progress = Progress::new(&mut sinks, &sim, args.quiet);
        let mut hooks = NoHooks;
        let mut announce = Announce { name: &name, quiet: args.quiet, inner: &mut hooks };
        let mut guarded = StopOnSignal { hooks: &mut announce, interrupt: &interrupt };
        sim.solve(&mut guarded, &mut SkipFinalOnSignal { inner: &mut progress, interrupt: &interrupt })
    };
    let restart_path = files.path("restart");
    let resume = || vec![faults::mercury_resume_command(&restart_path, &dir, args.vtk)];
    let summary = match faults::finish_run(&name, result, &interrupt, &sim, &mut files, &resume())
        .map_err(anyhow::Error::from_boxed)?
    {
        faults::RunEnd::Completed(s) => s,
        faults::RunEnd::Stopped(code) => return Ok(Some(code)),
    };
    if !args.quiet {
        eprintln!(
            "{name}: {} steps, t = {}, {:.2} s ({:.3e} particle-steps/s)",
            summary.steps, summary.time, summary.wall_seconds, summary.particle_steps_per_second
        );
        eprintln!("{name}: {}", mercury::driver::wrote_line(&dir, &name, files.settings(), vtk.is_some()));
    }
    Ok(None)
}
