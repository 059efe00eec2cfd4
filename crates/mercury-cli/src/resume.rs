//! `mercury resume FILE.restart`: continue a run from its restart file.
//!
//! A run of a scene file (`mercury run SCENE.toml`) stores the scene file's text in its
//! restart files, so `mercury resume` rebuilds the scene's actions still to come (wall and
//! species changes, insertions, deletions, the profile and discharge files) from the restart
//! alone, with their state at the restart point. A driver's hooks are Rust code that only the
//! driver runs: such a restart is refused unless `--without-hooks` asks for the particles
//! alone.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mercury::HookState;
use mercury::driver::{RunWriter, SCENE_TEXT_SECTION, ThreadsArg, VtkArgs, check_continued_tmax, non_negative_f64};
use mercury::fmt::Num;
use mercury::io::{parse_scene, read_restart};

use crate::expect_extension;
use crate::scene::{SceneRun, execute};

/// Options of `mercury resume`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct ResumeArgs {
    /// The restart file (NAME.restart) of an earlier run
    pub restart: PathBuf,
    /// Final simulated time, after the restart's time [default: the one stored in the
    /// restart file]
    #[arg(long, value_name = "T", value_parser = non_negative_f64, allow_negative_numbers = true)]
    pub tmax: Option<f64>,
    /// Folder for the output files; the run's files there are continued [default: the
    /// restart file's folder]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub vtk: VtkArgs,
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Continue a driver's run without the driver's actions and files (its hooks are Rust
    /// code that only the driver runs): the particles, walls and species alone
    #[arg(long)]
    pub without_hooks: bool,
    /// Print nothing but errors (no progress bar)
    #[arg(long, short)]
    pub quiet: bool,
}

/// `mercury resume FILE.restart [--tmax T] [--out DIR] [--vtk] [--without-hooks] [--quiet]`.
/// Returns the exit code of a run that stopped early (a signal or a fault, after writing a
/// restart file and printing how to resume).
pub(crate) fn resume_command(args: &ResumeArgs) -> anyhow::Result<Option<u8>> {
    let path = &args.restart;
    expect_extension(path, "restart", "a restart file")?;
    args.threads.apply().map_err(anyhow::Error::from_boxed)?;
    let restart = read_restart(path)?;
    let (mut sim, settings, lengths) = (restart.sim, restart.settings, restart.file_lengths);
    if !args.quiet {
        for note in &restart.notes {
            eprintln!("{}: {note}", path.display());
        }
    }
    let mut extras = restart.extras;
    let file = path.display();
    let (hooks, scene_vtk) = match RunWriter::read(sim.hook_state())? {
        Some(RunWriter::Scene { path: scene_path }) => {
            let text = sim.hook_state().text(SCENE_TEXT_SECTION).with_context(|| {
                format!("{file} says it was written by `mercury run {scene_path}` but holds no copy of the scene file")
            })?;
            let label = PathBuf::from(format!("{file} (its copy of {scene_path})"));
            let scene = parse_scene(&text, &label).map_err(|e| anyhow::anyhow!("{e}"))?;
            let (hooks, vtk) = scene.hooks_for_restart(&mut sim).map_err(|e| anyhow::anyhow!("{e}"))?;
            (Some(hooks), vtk)
        }
        Some(w @ RunWriter::Driver { .. }) if !args.without_hooks => anyhow::bail!(
            "{file} was written by the driver `{}`, whose actions and files (its hooks: moving walls, insertions, \
             averaged outputs, ...) `mercury resume` cannot run: continue it with `{} --restart {file}`, or add \
             --without-hooks to continue the particles, walls and species alone",
            w.command(),
            w.command()
        ),
        Some(RunWriter::Driver { .. }) => {
            // No longer the driver's run: its sections would be stale in later restarts (in
            // the hooks' state and in the extras passed on, which hold the same sections).
            extras.sections.retain(|s| sim.hook_state().section(s.name()).is_none());
            sim.set_hook_state(HookState::new());
            (None, None)
        }
        None => (None, None),
    };
    if let Some(t) = args.tmax {
        check_continued_tmax(&sim, t, Some(path)).map_err(anyhow::Error::msg)?;
        sim.set_time_max(t).with_context(|| format!("--tmax {}", Num(t)))?;
    }
    let dir = args.out.clone().unwrap_or_else(|| path.parent().unwrap_or(Path::new(".")).to_path_buf());
    let dir = if dir.as_os_str().is_empty() { PathBuf::from(".") } else { dir };
    let vtk = args.vtk.format().or(scene_vtk);
    let name = sim.name().to_string();
    let resume_args = args.clone();
    let out = dir.clone();
    let run = SceneRun {
        name,
        sim,
        settings,
        lengths,
        extras,
        hooks,
        // The .xyz, .dump, .mbin files the restart's fileLengths names.
        trajectories: None,
        vtk,
        track: None,
        sets: Vec::new(),
        dir,
        quiet: args.quiet,
        resume: Box::new(move |restart: &Path| vec![resume_command_line(&resume_args, restart, &out)]),
    };
    execute(run)
}

/// `mercury resume RESTART` with every option of `args` that changes the run.
fn resume_command_line(args: &ResumeArgs, restart: &Path, out: &Path) -> String {
    let vtk = args.vtk.format();
    let mut s = mercury::faults::mercury_resume_command(restart, out, vtk.is_some());
    if let Some(f) = args.vtk.vtk_format {
        s.push_str(&format!(" --vtk-format {f}"));
    }
    if let Some(t) = args.tmax {
        s.push_str(&format!(" --tmax {}", mercury::fmt::exact(t)));
    }
    if let Some(n) = args.threads.threads {
        s.push_str(&format!(" --threads {n}"));
    }
    if args.without_hooks {
        s.push_str(" --without-hooks");
    }
    if args.quiet {
        s.push_str(" --quiet");
    }
    s
}
