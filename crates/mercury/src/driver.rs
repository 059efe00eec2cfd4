//! Glue shared by driver binaries: common options and the run sequence.

use std::path::PathBuf;
use std::process::ExitCode;

use mercury_core::{BoxError, Hooks, Integrator, Outputs, Simulation};
use mercury_io::{FileOutput, FileSpec, OutputSettings, VtkFormat, VtkOutput, read_restart};

/// Parses a finite number `>= 0` (for `--tmax`).
pub fn non_negative_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(x) => Err(format!("expected a finite number >= 0, got {x}")),
        Err(_) => Err(format!("expected a number, got '{s}'")),
    }
}

/// Parses a finite number `> 0`.
pub fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(x) => Err(format!("expected a finite number > 0, got {x}")),
        Err(_) => Err(format!("expected a number, got '{s}'")),
    }
}

/// Options every driver accepts. Flatten it into the driver's own `clap::Parser`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct DriverArgs {
    /// Folder for the output files (created if missing) [default: out/NAME]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Final simulated time, overriding the scene's
    #[arg(long, value_name = "T", value_parser = non_negative_f64)]
    pub tmax: Option<f64>,
    /// Continue the run stored in this restart file (written by an earlier run)
    #[arg(long, value_name = "FILE")]
    pub restart: Option<PathBuf>,
    /// Time integrator [default: the scene's, normally velocity-verlet]
    #[arg(long, value_enum, value_name = "NAME")]
    pub integrator: Option<IntegratorArg>,
    /// Save every N steps (all files), overriding the scene's intervals
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub save_count: Option<u64>,
    /// Print nothing but errors
    #[arg(long, short)]
    pub quiet: bool,
    /// Also write ParaView files (NAME_N.vtu, NAME.pvd) at the .data file's interval
    #[arg(long)]
    pub vtk: bool,
    /// Encoding of the ParaView files' arrays
    #[arg(long, value_enum, value_name = "FORMAT", default_value_t)]
    pub vtk_format: VtkFormatArg,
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
}

impl From<IntegratorArg> for Integrator {
    fn from(a: IntegratorArg) -> Self {
        match a {
            IntegratorArg::VelocityVerlet => Integrator::VelocityVerlet,
            IntegratorArg::VelocityVerletHalfStep => Integrator::VelocityVerletHalfStep,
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
/// message; the exit code is then non-zero.
pub fn run(
    name: &str,
    args: &DriverArgs,
    build: impl FnOnce() -> Result<(Simulation, OutputSettings), BoxError>,
    hooks: &mut dyn Hooks,
) -> ExitCode {
    match try_run(name, args, build, hooks) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn try_run(
    name: &str,
    args: &DriverArgs,
    build: impl FnOnce() -> Result<(Simulation, OutputSettings), BoxError>,
    hooks: &mut dyn Hooks,
) -> Result<(), BoxError> {
    let (mut sim, mut settings) = match &args.restart {
        Some(path) => {
            let r = read_restart(path)?;
            (r.sim, r.settings)
        }
        None => build()?,
    };
    if let Some(t) = args.tmax {
        sim.set_time_max(t)?;
    }
    if let Some(i) = args.integrator {
        sim.set_integrator(i.into());
    }
    if let Some(n) = args.save_count {
        for f in [&mut settings.data, &mut settings.fstat, &mut settings.ene, &mut settings.restart] {
            f.save_count = n;
        }
    }
    let dir = output_dir(name, args);
    let file_name = sim.name().to_string();
    let vtk_spec = FileSpec::every(settings.data.save_count);
    let mut out = FileOutput::new(&dir, &file_name, settings)?;
    let mut vtk = if args.vtk {
        Some(VtkOutput::new(&dir, &file_name, vtk_spec)?.with_format(args.vtk_format.into()))
    } else {
        None
    };
    if !args.quiet {
        let what = if sim.is_restarted() { format!("continuing from t = {}", sim.time()) } else { "starting".into() };
        eprintln!("{name}: {what}, running to t = {} with dt = {}", sim.time_max(), sim.time_step());
    }
    let summary = match vtk.as_mut() {
        Some(vtk) => sim.solve(hooks, &mut Outputs(vec![&mut out, vtk]))?,
        None => sim.solve(hooks, &mut out)?,
    };
    if !args.quiet {
        eprintln!(
            "{name}: {} steps, t = {}, {} particles, {:.2} s ({:.3e} particle-steps/s)",
            summary.steps,
            sim.time(),
            sim.particles().len(),
            summary.wall_seconds,
            summary.particle_steps_per_second
        );
        let d = dir.display();
        let pvd = if vtk.is_some() { format!(" and {file_name}.pvd (ParaView)") } else { String::new() };
        eprintln!("{name}: wrote {d}/{file_name}.data, .fstat, .ene, .restart{pvd}");
    }
    Ok(())
}
