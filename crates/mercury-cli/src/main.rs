//! `mercury`: the command-line front door to mercury's runs and files.
//!
//! - `mercury plot NAME.ene [--out FILE.svg|.png]`: energies against time.
//! - `mercury info FILE`: a summary of any output file (`.data`, `.ene`, `.fstat`,
//!   `.restart`, `.vtu`, `.pvd`).
//! - `mercury convert NAME.data --to vtk [--out DIR] [--binary]`: ParaView files from a
//!   `.data` file.
//! - `mercury cg NAME.data|NAME.mbin --grid NX,NY,NZ --width W`: coarse-grained fields
//!   (MercuryCG's `.stat`, ParaView `.vti`).
//! - `mercury resume FILE.restart [--tmax T] [--out DIR]`: continue a run, with a progress
//!   bar on stderr.
//!
//! - `mercury run SCENE.toml [--out DIR] [--tmax T] [--quiet]`: run a scene file, with a
//!   progress bar on stderr.
//! - `mercury check SCENE.toml`: validate a scene file and print what will be simulated.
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
    Check {
        /// The scene file
        scene: PathBuf,
    },
    /// Plot the energies of a run (NAME.ene) against time, or a coarse-grained profile
    /// (NAME.stat: density and velocity against depth), as SVG or PNG
    Plot {
        /// The energy file (or a 1D .stat file)
        ene: PathBuf,
        /// Output image (.svg or .png) [default: NAME.png beside the input]
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Also draw this coarse-grained profile (a 1D .stat file) beside the energies
        #[arg(long, value_name = "NAME.stat")]
        cg: Option<PathBuf>,
    },
    /// Summarise an output file: .data, .ene, .fstat, .restart, .vtu or .pvd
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
        /// Write base64 binary arrays instead of ASCII
        #[arg(long)]
        binary: bool,
    },
    /// Continue a run from its restart file, writing its files on (with a progress bar)
    Resume(resume::ResumeArgs),
    /// Coarse-grained fields (MercuryCG) from NAME.data + NAME.fstat or NAME.mbin: NAME.stat
    Cg(cg::CgArgs),
}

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

fn convert(data: &Path, out: Option<PathBuf>, binary: bool) -> anyhow::Result<()> {
    expect_extension(data, "data", "a data file")?;
    let name = stem(data)?;
    let records = read_data(data)?;
    let dir = out.unwrap_or_else(|| data.parent().unwrap_or(Path::new(".")).join("vtk"));
    let format = if binary { VtkFormat::Binary } else { VtkFormat::Ascii };
    let pvd = write_data_series(&records, data, &dir, &name, format)?;
    let n = records.len();
    let files = match n {
        0 => "no records".to_string(),
        1 => format!("{name}_0.vtu"),
        _ => format!("{name}_0.vtu .. {name}_{}.vtu", n - 1),
    };
    println!("{}: {n} records -> {} ({files}) in {}", data.display(), pvd.display(), dir.display());
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<Option<u8>> {
    match cli.command {
        Command::Run(args) => scene::run_command(&args),
        Command::Check { scene } => scene::check_command(&scene).map(|()| None),
        Command::Plot { ene, out, cg } => plot::plot_command(&ene, out, cg.as_deref()).map(|()| None),
        Command::Info { file } => info::info_command(&file).map(|()| None),
        Command::Convert { data, to: Target::Vtk, out, binary } => convert(&data, out, binary).map(|()| None),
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(None) => ExitCode::SUCCESS,
        Ok(Some(code)) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
