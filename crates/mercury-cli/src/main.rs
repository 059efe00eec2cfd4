//! `mercury`: the command-line front door to mercury's runs and files.
//!
//! - `mercury plot FILE [--x COLUMN] [--y COLUMNS] [--out FILE.svg|.png]`: energies,
//!   profiles, discharge curves, a `.data` record or particle tracks.
//! - `mercury info FILE`: a summary of any output file (`.data`, `.ene`, `.fstat`,
//!   `.restart`, `.profile`, `.discharge`, `.track`, `.vtu`, `.pvd`).
//! - `mercury convert NAME.data --to vtk [--out DIR] [--binary]`: ParaView files from a
//!   `.data` file.
//! - `mercury cg NAME.data|NAME.mbin --grid NX,NY,NZ --width W`: coarse-grained fields
//!   (MercuryCG's `.stat`, ParaView `.vti`).
//! - `mercury resume FILE.restart [--tmax T] [--out DIR]`: continue a run, with a progress
//!   bar on stderr.
//!
//! - `mercury run SCENE.toml [--set KEY=VALUE]... [options]`: run a scene file, with a
//!   progress bar on stderr; every option of the drivers (`--tmax`, `--dt`, `--integrator`,
//!   `--escape`, `--vtk-format`, ...: one definition, `mercury::driver::DriverArgs`).
//! - `mercury check SCENE.toml [--set KEY=VALUE]... [--tmax T] [--dt DT] [--integrator NAME]`:
//!   validate a scene file and print what will be simulated.
//!
//! Every error is one line `error: ...` naming the file, with exit code 1.

mod cg;
mod cg_plot;
mod convert;
mod fstat;
mod info;
mod memory;
mod plot;
mod progress;
mod resume;
mod scene;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand, ValueEnum};
use mercury::io::vtk::write_data_series;
use mercury::io::{VtkFormat, read_data};

/// mercury: discrete particle simulation of granular materials (MercuryDPM in Rust).
#[derive(Parser, Debug)]
#[command(name = "mercury", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene file (TOML): build the simulation, run it, write its files
    Run(scene::RunArgs),
    /// Validate a scene file and print what will be simulated
    Check(scene::CheckArgs),
    /// Plot a run's file as SVG or PNG: energies (.ene), a depth profile (.profile), a
    /// discharge curve (.discharge), a record's particles (.data) or particle tracks (.track);
    /// --x and --y pick any columns
    #[command(long_about = PLOT_HELP)]
    Plot(plot::PlotArgs),
    /// Summarise an output file: .data, .ene, .fstat, .restart, .profile, .discharge, .track,
    /// .vtu, .pvd, .mbin or .stat
    Info {
        /// The file
        file: PathBuf,
    },
    /// Convert a .data or .mbin file: to ParaView files (NAME_N.vtu per record and
    /// NAME.pvd), MercuryDPM's .data and .fstat, VMD/OVITO trajectories or mercury's binary
    Convert {
        /// The data file (.data, or .mbin)
        data: PathBuf,
        /// Target format
        #[arg(long, value_enum)]
        to: Target,
        /// Output folder [default: a folder `vtk` beside the .data file]
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Encoding of the arrays (the drivers' --vtk-format)
        #[arg(long, value_enum, value_name = "FORMAT", default_value_t)]
        vtk_format: mercury::driver::VtkFormatArg,
        /// The same as --vtk-format binary
        #[arg(long, hide = true)]
        binary: bool,
    },
    /// Continue a run from its restart file, writing its files on (with a progress bar)
    Resume(resume::ResumeArgs),
    /// Coarse-grained fields (MercuryCG) from NAME.data + NAME.fstat or NAME.mbin: NAME.stat
    Cg(cg::CgArgs),
}

/// `mercury plot --help`: the columns and defaults of each kind of file.
const PLOT_HELP: &str = "Plot a run's file as SVG or PNG. --x and --y pick columns (--y a,b draws several).

Defaults and columns:
  .ene        the five energies against time; time gravitational kinetic rotational elastic total comx comy comz
  .profile    vx against z (depth up); z solidFraction density vx vy vz sxx syy szz sxy sxz syz kxx kyy kzz kxz
  .discharge  mass against time; time mass count
  .data       one record's particles, z against x (2D: y against x); --record N (negative: from the end) or
              --time T [default: the last]; x y z vx vy vz r alpha beta gamma wx wy wz info index
              (2D: x y vx vy r theta neg_wz info index)
  .track      z against time, a curve per particle (--id to choose); time id x y z vx vy vz wx wy wz fx fy fz
  .stat       a 1D coarse-grained profile: density and velocity against its coordinate; with a .ene,
              --cg NAME.stat draws it beside the energies

Examples:
  mercury plot out/chute/chute.profile --x solidFraction
  mercury plot out/hopper/hopper.discharge --y count
  mercury plot out/free_fall/free_fall.data --x vx --y y --time 0.5";

/// Conversion targets.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    /// ParaView: VTK XML unstructured grids and a .pvd collection
    Vtk,
    /// MercuryDPM's .data (from .mbin: byte for byte what the run's .data holds)
    Data,
    /// MercuryDPM's .fstat (from .mbin)
    Fstat,
    /// Extended XYZ (OVITO, ASE, VMD)
    Xyz,
    /// LAMMPS text dump (VMD, OVITO)
    Dump,
    /// mercury's binary particle and contact records (.mbin)
    Mbin,
}

/// Checks that `path` ends in `.ext`.
pub(crate) fn expect_extension(path: &Path, ext: &str, what: &str) -> anyhow::Result<()> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e == ext => Ok(()),
        Some(e) => bail!("{}: expected {what} (.{ext}), found a .{e} file", path.display()),
        None => bail!("{}: expected {what} (.{ext}), the name has no extension", path.display()),
    }
}

/// The file name without folder and extension (`out/run.data` -> `run`).
pub(crate) fn stem(path: &Path) -> anyhow::Result<String> {
    path.file_stem()
        .and_then(|s| s.to_str())
        .map(str::to_string)
        .with_context(|| format!("{}: cannot take a run name from this file name", path.display()))
}

fn convert(data: &Path, out: Option<PathBuf>, format: VtkFormat) -> anyhow::Result<()> {
    expect_extension(data, "data", "a data file")?;
    let name = stem(data)?;
    let records = read_data(data)?;
    let dir = out.unwrap_or_else(|| data.parent().unwrap_or(Path::new(".")).join("vtk"));
    let pvd = write_data_series(&records, data, &dir, &name, format)?;
    let n = records.len();
    let files = match n {
        1 => format!("{name}_0.vtu"),
        _ => format!("{name}_0.vtu .. {name}_{}.vtu", n - 1),
    };
    println!(
        "{}: {} -> {} ({files}) in {}",
        data.display(),
        mercury::fmt::count(n, "record"),
        pvd.display(),
        dir.display()
    );
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<Option<u8>> {
    match cli.command {
        Command::Run(args) => scene::run_command(&args),
        Command::Check(args) => scene::check_command(&args).map(|()| None),
        Command::Plot(args) => plot::plot_command(&args).map(|()| None),
        Command::Info { file } => info::info_command(&file).map(|()| None),
        Command::Convert { data, to: Target::Vtk, out, vtk_format, binary } => {
            let format = if binary { VtkFormat::Binary } else { vtk_format.into() };
            convert(&data, out, format).map(|()| None)
        }
        Command::Convert { data, to, out, .. } => {
            use convert::SnapshotTarget as S;
            use mercury::io::TrajectoryFormat as F;
            let t = match to {
                Target::Data => S::Data,
                Target::Fstat => S::Fstat,
                Target::Xyz => S::Trajectory(F::ExtXyz),
                Target::Dump => S::Trajectory(F::LammpsDump),
                _ => S::Trajectory(F::Binary),
            };
            convert::convert_snapshots(&data, t, out).map(|()| None)
        }
        Command::Cg(args) => cg::cg_command(&args).map(|()| None),
        Command::Resume(args) => resume::resume_command(&args),
    }
}

/// The error and its causes, each cause only when the text so far does not already say it
/// (an OS error is part of the message of the error that wraps it; printing the chain would
/// repeat it).
fn message(e: &anyhow::Error) -> String {
    let mut s = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !s.contains(&c) {
            s.push_str(": ");
            s.push_str(&c);
        }
    }
    s
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(None) => ExitCode::SUCCESS,
        Ok(Some(code)) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}
