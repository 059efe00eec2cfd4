//! `cargo xtask` — developer automation for the mercury workspace.
//!
//! * `cargo xtask fulltest [--long] [--skip-lint]` runs `cargo fmt --check`,
//!   clippy, the release test suite and the driver cases, prints a summary
//!   table and exits with code 1 if anything failed.
//! * `cargo xtask cases [FILTER...]` runs only the matching cases (no lints, no test
//!   suite), printing each case's wall time and the summary.
//! * `cargo xtask bless [CASE...]` regenerates gold files in `testdata/`.
//! * `cargo xtask peers chung-ooi` runs Chung & Ooi's tests 5, 6, 8 through LAMMPS beside
//!   mercury (the README's verification table).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use xtask::cargo_test::{run_tests, run_tool};
use xtask::report::{Check, Report};
use xtask::{cases, util};

/// Developer automation for the mercury workspace.
#[derive(Debug, Parser)]
#[command(name = "xtask", bin_name = "cargo xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum BenchCmd {
    /// The fcc scene of shared/peers/README.md (LAMMPS' and LIGGGHTS' benchmark).
    Fcc {
        /// Lattice cells per side (N = 4 cells^3).
        #[arg(long, default_value_t = 16)]
        cells: usize,
        /// Reduced density (1.5027: 12 contacts per sphere; 1.2217: gas).
        #[arg(long, default_value_t = 1.5027)]
        rho: f64,
        /// Timed steps.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Threads.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Normal force only (no tangential friction).
        #[arg(long)]
        frictionless: bool,
        /// Use the scalar reference kernels (for profiling comparisons).
        #[arg(long, hide = true)]
        reference_kernels: bool,
        /// Contact law (`linear`: lammps_bench.in; `hertz-mindlin`: lammps_hertz_mindlin.in).
        #[arg(long, value_enum, default_value_t = xtask::bench::FccLaw::Linear)]
        law: xtask::bench::FccLaw,
    },
    /// The fcc scenes side by side with LAMMPS (`lmp` on the same inputs of shared/peers),
    /// runs alternated, and the ratio of throughputs.
    Versus {
        /// Rounds (each runs LAMMPS and mercury once per scene).
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        /// Steps of each run.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Threads of mercury and MPI ranks of LAMMPS (`mpirun -np`).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// The peers' inputs (default: ../shared/peers beside the workspace).
        #[arg(long)]
        peers: Option<std::path::PathBuf>,
    },
    /// Coarse-graining: one pass over the fcc scene's state, and in-run CG against files.
    Cg {
        /// Lattice cells per side (N = 4 cells^3; 29: 97556 spheres).
        #[arg(long, default_value_t = 29)]
        cells: usize,
        /// Steps of the in-run comparison (records at 0, steps/2 and the last step).
        #[arg(long, default_value_t = 20)]
        steps: u64,
        /// Only the in-run comparison (not the passes over one record).
        #[arg(long)]
        in_run_only: bool,
    },
    /// Cost per particle-step against N and polydispersity (linked cells and HGrid).
    Scaling {
        /// Particle counts.
        #[arg(long, value_delimiter = ',', default_value = "1000,10000,100000,1000000")]
        sizes: Vec<usize>,
        /// Size ratios r_max/r_min.
        #[arg(long, value_delimiter = ',', default_value = "1,3,10")]
        ratios: Vec<f64>,
        /// Timed steps per run.
        #[arg(long, default_value_t = 50)]
        steps: u64,
        /// Threads.
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Cost of a triangle-mesh wall per step: a sphere bed on a meshed floor of 1e2 to 1e5
    /// triangles against the same bed on an infinite wall.
    Mesh {
        /// Triangle counts (rounded to 2 m^2 for an m x m grid).
        #[arg(long, value_delimiter = ',', default_value = "100,1000,10000,100000")]
        triangles: Vec<usize>,
        /// Timed steps per run.
        #[arg(long, default_value_t = 200)]
        steps: u64,
    },
    /// Reduced model against the full model switched on but inert, and 2D against 3D.
    Reduced {
        /// Timed steps per run.
        #[arg(long, default_value_t = 1000)]
        steps: u64,
    },
}

#[derive(Debug, Subcommand)]
enum PeersCmd {
    /// Chung & Ooi's tests 5, 6 and 8 through each of LAMMPS' Mindlin variants beside
    /// mercury, against the digitised curves: writes the README's table, the points and two
    /// charts.
    ChungOoi {
        /// Output folder.
        #[arg(long, default_value = "target/peers")]
        out: std::path::PathBuf,
    },
    /// The chart's collisions through LAMMPS: the reference data of the fulltest case
    /// peer_lammps_collisions.
    Collisions {
        /// Output folder.
        #[arg(long, default_value = "testdata/lammps")]
        out: std::path::PathBuf,
    },
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Run lints, the release test suite and all driver cases, then print a
    /// summary (last line: `N passed, M failed`). Exits 1 on any failure.
    Fulltest {
        /// Also run the long-running cases.
        #[arg(long)]
        long: bool,
        /// Skip `cargo fmt --check` and `cargo clippy`.
        #[arg(long)]
        skip_lint: bool,
    },
    /// Run only the cases whose name contains one of the filters (all cases without a
    /// filter), without lints and the test suite; prints the summary.
    Cases {
        /// Substrings of case names.
        filters: Vec<String>,
        /// Also run the long-running cases.
        #[arg(long)]
        long: bool,
    },
    /// Throughput benchmarks (particle-steps per second).
    Bench {
        #[command(subcommand)]
        which: BenchCmd,
    },
    /// Speed-against-accuracy charts (SVG, PNG) and their CSV tables.
    Chart {
        /// Output folder.
        #[arg(long, default_value = "target/charts")]
        out: std::path::PathBuf,
        /// Only these chart groups (comma-separated: stability, collisions, stiffness,
        /// broad-phase) [default: all]
        #[arg(long, value_delimiter = ',', value_name = "GROUPS")]
        only: Vec<String>,
    },
    /// Peers run side by side with mercury (needs LAMMPS: `apt-get install lammps`).
    Peers {
        #[command(subcommand)]
        which: PeersCmd,
    },
    /// Write the generated mesh files of examples/ (examples/drum.stl).
    MeshExamples,
    /// Regenerate the gold files in testdata/ from fresh runs.
    Bless {
        /// Cases to bless (all cases if none given).
        cases: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(err) = std::env::set_current_dir(util::workspace_root()) {
        eprintln!("error: cannot enter the workspace root: {err}");
        return ExitCode::FAILURE;
    }
    match cli.command {
        Cmd::Fulltest { long, skip_lint } => fulltest(long, skip_lint),
        Cmd::Cases { filters, long } => {
            let mut report = Report::new();
            if let Err(err) = cases::run_selected(&mut report, long, &filters) {
                report.push(Check::from_error("cases", "run_selected", &err));
            }
            report.print();
            if report.all_passed() { ExitCode::SUCCESS } else { ExitCode::FAILURE }
        }
        Cmd::Bench { which: BenchCmd::Fcc { cells, rho, steps, threads, frictionless, reference_kernels, law } } => {
            let o = xtask::bench::FccOptions { cells, rho, steps, threads, frictionless, reference_kernels, law };
            match xtask::bench::fcc(&o) {
                Ok(ps) => {
                    println!("particle-steps/s: {ps:.4e}");
                    ExitCode::SUCCESS
                }
                Err(err) => {
                    eprintln!("error: {err:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Bench { which: BenchCmd::Scaling { sizes, ratios, steps, threads } } => {
            let o = xtask::bench::ScalingOptions { sizes, ratios, steps, threads };
            match xtask::bench::scaling(&o) {
                Ok(rows) => {
                    let mean = rows.iter().map(|r| r.ns_per_particle_step).sum::<f64>() / rows.len().max(1) as f64;
                    println!("particle-steps/s: {:.4e}", 1e9 / mean);
                    ExitCode::SUCCESS
                }
                Err(err) => {
                    eprintln!("error: {err:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Bench { which: BenchCmd::Versus { rounds, steps, threads, peers } } => {
            match xtask::bench::versus(rounds, steps, threads, peers) {
                Ok(()) => ExitCode::SUCCESS,
                Err(err) => {
                    eprintln!("error: {err:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Bench { which: BenchCmd::Cg { cells, steps, in_run_only } } => {
            match xtask::bench::cg(cells, steps, in_run_only) {
                Ok(()) => ExitCode::SUCCESS,
                Err(err) => {
                    eprintln!("error: {err:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Bench { which: BenchCmd::Mesh { triangles, steps } } => {
            match xtask::mesh_cases::bench(&triangles, steps) {
                Ok(()) => ExitCode::SUCCESS,
                Err(err) => {
                    eprintln!("error: {err:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::MeshExamples => match xtask::mesh_cases::write_examples() {
            Ok(()) => ExitCode::SUCCESS,
            Err(err) => {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        },
        Cmd::Bench { which: BenchCmd::Reduced { steps } } => match xtask::bench::reduced(steps) {
            Ok(()) => ExitCode::SUCCESS,
            Err(err) => {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        },
        Cmd::Chart { out, only } => match xtask::chart::run_only(&out, &only) {
            Ok(()) => ExitCode::SUCCESS,
            Err(err) => {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        },
        Cmd::Peers { which: PeersCmd::ChungOoi { out } } => match xtask::peers::chung_ooi(&out) {
            Ok(_) => ExitCode::SUCCESS,
            Err(err) => {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        },
        Cmd::Peers { which: PeersCmd::Collisions { out } } => match xtask::peers::collisions(&out) {
            Ok(()) => ExitCode::SUCCESS,
            Err(err) => {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        },
        Cmd::Bless { cases } => match cases::bless(&cases) {
            Ok(()) => ExitCode::SUCCESS,
            Err(err) => {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        },
    }
}

fn fulltest(long: bool, skip_lint: bool) -> ExitCode {
    let cargo = util::cargo();
    let mut report = Report::new();
    let started = std::time::Instant::now();
    let log = util::fulltest_dir("log.txt");
    if let Err(e) = util::start_log(&log) {
        eprintln!("warning: no log file: {e:#}");
    }
    println!("fulltest: the tools' full output goes to {}", log.display());

    if !skip_lint {
        banner("cargo fmt --all --check");
        report.push(run_tool("lint", "rustfmt", &cargo, &["fmt", "--all", "--check"]));
        banner("cargo clippy");
        report.push(run_tool(
            "lint",
            "clippy",
            &cargo,
            &["clippy", "--workspace", "--all-targets", "--release", "--", "-D", "warnings"],
        ));
    }

    banner("cargo test --workspace --release");
    report.extend(run_tests("cargo test", &cargo, &["test", "--workspace", "--release", "--no-fail-fast"]));

    banner("driver cases");
    if let Err(err) = cases::run_all(&mut report, long) {
        report.push(Check::from_error("cases", "run_all", &err));
    }

    println!();
    println!("fulltest: {}", mercury::fmt::seconds(started.elapsed().as_secs_f64()));
    report.print_short(&util::fulltest_dir("report.txt"));
    if report.all_passed() { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}

/// Prints a section header so the streamed output is easy to navigate.
fn banner(title: &str) {
    println!("\n==> {title}");
}
