//! `mercury cg FILE`: coarse-grained fields (MercuryCG) from a run's `.data` + `.fstat`
//! (masses from its `.restart`) or from its binary `.mbin`, written as `NAME.stat` (and
//! with `--vtk` ParaView image data `NAME_K.vti` + `NAME.pvd`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::ValueEnum;
use mercury::cg::{CgSettings, Coarse, DEFAULT_MAX_BYTES, FixedMode, Grid, KernelKind, Snapshot};
use mercury::io::binary::read_binary;
use mercury::io::cg::write_cg_files;
use mercury::io::snapshots::{Masses, read_fstat, snapshots_from_records};
use mercury::io::{read_data, read_restart};
use mercury::{DVec3, Dimension};

use crate::stem;

/// Kernels on the command line.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum KernelArg {
    /// Gaussian, width = standard deviation, cut off at 3 widths
    Gauss,
    /// Lucy's quartic, width = cut-off radius
    Lucy,
    /// Uniform in a ball, width = its radius (in 1D with width = half the spacing: bins)
    Heaviside,
}

/// How fixed particles count, on the command line.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FixedArg {
    /// As a boundary like walls (Weinhart et al. 2012)
    Boundary,
    /// As particles
    Particles,
    /// Out of the particle sums, full branch vectors (as `chute.profile`)
    StressOnly,
}

fn triple<T: std::str::FromStr>(s: &str, what: &str) -> Result<[T; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("expected three comma-separated {what}, got '{s}'"));
    }
    let mut out = Vec::with_capacity(3);
    for p in parts {
        out.push(p.trim().parse::<T>().map_err(|_| format!("expected {what}, got '{p}'"))?);
    }
    out.try_into().map_err(|_| format!("expected three {what}"))
}

fn counts(s: &str) -> Result<[usize; 3], String> {
    triple::<usize>(s, "integers >= 0 (points along x, y, z; 0 averages over the axis)")
}

fn corner(s: &str) -> Result<[f64; 3], String> {
    let v = triple::<f64>(s, "numbers")?;
    if v.iter().all(|x| x.is_finite()) { Ok(v) } else { Err(format!("expected finite numbers, got '{s}'")) }
}

/// `mercury cg` options.
#[derive(clap::Args, Debug)]
pub(crate) struct CgArgs {
    /// The run's NAME.data (with NAME.fstat beside it for contact stresses) or NAME.mbin
    pub file: PathBuf,
    /// Points along x, y, z; 0 averages over that axis (e.g. 0,0,50 for a depth profile)
    #[arg(long, value_name = "NX,NY,NZ", value_parser = counts)]
    pub grid: [usize; 3],
    /// Kernel width (Gauss: standard deviation; Lucy, Heaviside: cut-off radius)
    #[arg(long, value_name = "W", value_parser = mercury::driver::positive_f64)]
    pub width: f64,
    /// Kernel
    #[arg(long, value_enum, default_value = "gauss")]
    pub kernel: KernelArg,
    /// Lower corner of the grid [default: the domain's]
    #[arg(long, value_name = "X,Y,Z", value_parser = corner)]
    pub min: Option<[f64; 3]>,
    /// Upper corner of the grid [default: the domain's]
    #[arg(long, value_name = "X,Y,Z", value_parser = corner)]
    pub max: Option<[f64; 3]>,
    /// Use records from this time on
    #[arg(long, value_name = "T")]
    pub tmin: Option<f64>,
    /// Use records up to this time
    #[arg(long, value_name = "T")]
    pub tmax: Option<f64>,
    /// Average over the records in time (one block) instead of one block per record
    #[arg(long)]
    pub average: bool,
    /// The contact file [default: NAME.fstat beside a .data file, if it exists]
    #[arg(long, value_name = "FILE")]
    pub fstat: Option<PathBuf>,
    /// The restart file giving masses and fixed particles [default: NAME.restart beside it]
    #[arg(long, value_name = "FILE")]
    pub restart: Option<PathBuf>,
    /// One density for all particles instead of the restart file's species
    #[arg(long, value_name = "RHO", value_parser = mercury::driver::positive_f64)]
    pub density: Option<f64>,
    /// How fixed particles count
    #[arg(long, value_enum, default_value = "boundary")]
    pub fixed: FixedArg,
    /// Output file [default: NAME.stat beside the input]
    #[arg(long, value_name = "FILE.stat")]
    pub out: Option<PathBuf>,
    /// Also write ParaView image data (NAME_K.vti per block, NAME.pvd)
    #[arg(long)]
    pub vtk: bool,
}

/// Half the memory the system reports available (`/proc/meminfo`), or the library's default.
fn memory_limit() -> u64 {
    let avail = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<u64>().ok())
    });
    avail.map_or(DEFAULT_MAX_BYTES, |kb| kb.saturating_mul(1024) / 2)
}

/// Reads the snapshots of `file` (`.data` + `.fstat` + masses, or `.mbin`).
pub(crate) fn load_snapshots(
    file: &Path,
    fstat: Option<&Path>,
    restart: Option<&Path>,
    density: Option<f64>,
) -> anyhow::Result<(Vec<Snapshot>, String)> {
    match file.extension().and_then(|e| e.to_str()) {
        Some("mbin") => Ok((read_binary(file)?, file.display().to_string())),
        Some("data") => {
            let data = read_data(file)?;
            let beside = |ext: &str| file.with_extension(ext);
            let fstat_path = fstat.map(Path::to_path_buf).or_else(|| Some(beside("fstat")).filter(|p| p.exists()));
            if let Some(p) = fstat
                && !p.exists()
            {
                bail!("{}: no such file (--fstat)", p.display());
            }
            let frecs = match &fstat_path {
                Some(p) => Some(read_fstat(p)?),
                None => None,
            };
            let restart_path =
                restart.map(Path::to_path_buf).or_else(|| Some(beside("restart")).filter(|p| p.exists()));
            let sim;
            let masses = match (density, &restart_path) {
                (Some(rho), _) => {
                    let two_d = data.iter().find_map(|r| r.rows.first()).is_some_and(|r| r.len() == 8);
                    Masses::Density {
                        density: rho,
                        particle_dimension: if two_d { Dimension::Two } else { Dimension::Three },
                    }
                }
                (None, Some(p)) => {
                    sim = read_restart(p).with_context(|| format!("reading masses from {}", p.display()))?.sim;
                    Masses::Restart { path: p, sim: &sim }
                }
                (None, None) => bail!(
                    "{}: the particles' masses are not in a .data file: put the run's {} beside it, or give --restart FILE or --density RHO",
                    file.display(),
                    beside("restart").display()
                ),
            };
            let snaps = snapshots_from_records(file, &data, fstat_path.as_deref().zip(frecs.as_deref()), &masses)?;
            let what = match &fstat_path {
                Some(p) => format!("{} + {}", file.display(), p.display()),
                None => format!("{} (no .fstat: no contact stress)", file.display()),
            };
            Ok((snaps, what))
        }
        _ => bail!("{}: expected a .data or .mbin file", file.display()),
    }
}

/// `mercury cg`.
pub(crate) fn cg_command(a: &CgArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    if !a.file.exists() {
        bail!("{}: no such file", a.file.display());
    }
    let name = stem(&a.file)?;
    let (snaps, what) = load_snapshots(&a.file, a.fstat.as_deref(), a.restart.as_deref(), a.density)?;
    let t_read = t0.elapsed().as_secs_f64();
    let chosen: Vec<&Snapshot> =
        snaps.iter().filter(|s| a.tmin.is_none_or(|t| s.time >= t) && a.tmax.is_none_or(|t| s.time <= t)).collect();
    let Some(first) = chosen.first() else {
        bail!("{}: no record in the time window (the file has {} records)", a.file.display(), snaps.len());
    };
    let mut min = a.min.map(DVec3::from_array).unwrap_or(first.domain_min);
    let mut max = a.max.map(DVec3::from_array).unwrap_or(first.domain_max);
    if first.dimension == Dimension::Two && a.grid[2] == 0 && a.min.is_none() {
        (min.z, max.z) = (0.0, 0.0);
    }
    let kernel = match a.kernel {
        KernelArg::Gauss => KernelKind::Gauss,
        KernelArg::Lucy => KernelKind::Lucy,
        KernelArg::Heaviside => KernelKind::Heaviside,
    };
    let grid = Grid::new(min, max, a.grid).context("--grid/--min/--max")?;
    let mut settings = CgSettings::new(grid, kernel, a.width);
    settings.fixed = match a.fixed {
        FixedArg::Boundary => FixedMode::Boundary,
        FixedArg::Particles => FixedMode::Particles,
        FixedArg::StressOnly => FixedMode::StressOnly,
    };
    settings.max_bytes = memory_limit();
    let mut acc = Coarse::new(settings)?;
    let mut blocks = Vec::new();
    for s in &chosen {
        if !a.average {
            acc.reset();
        }
        acc.add(s).with_context(|| format!("{}", a.file.display()))?;
        if !a.average {
            blocks.push(acc.fields());
        }
    }
    if a.average {
        blocks.push(acc.fields());
    }
    let out = a.out.clone().unwrap_or_else(|| a.file.with_extension("stat"));
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
    let out_name = stem(&out)?;
    let files = write_cg_files(&dir, &out_name, &blocks, a.vtk)?;
    let (t_first, t_last) = (chosen[0].time, chosen[chosen.len() - 1].time);
    println!(
        "{what}: {} records (t = {t_first} .. {t_last}), {} particles, {} contacts at t = {t_first}; CG<{}> {} x {} x {} points, {} width {} ({}) -> {}",
        chosen.len(),
        first.particles.len(),
        first.contacts.len(),
        grid.coordinates_name(),
        grid.n[0],
        grid.n[1],
        grid.n[2],
        kernel.name(),
        a.width,
        if a.average { "time-averaged".to_string() } else { format!("{} blocks", blocks.len()) },
        files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    eprintln!("{name}: read {t_read:.2} s, coarse-grained and wrote {:.2} s", t0.elapsed().as_secs_f64() - t_read);
    Ok(())
}
