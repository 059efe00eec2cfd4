//! `mercury run SCENE.toml` and `mercury check SCENE.toml`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use mercury::contact::reduced_mass;
use mercury::core::Outputs;
use mercury::driver::{
    Announce, OutputFile, RunWriter, SCENE_TEXT_SECTION, check_continued_tmax, describe_trajectories, non_negative_f64,
    save_hook_state, select_files, trajectory_outputs, wrote_line,
};
use mercury::faults::{self, Interrupt, SkipFinalOnSignal, StopOnSignal};
use mercury::io::scene::{BuiltScene, SceneHooks};
use mercury::io::{
    FileLengths, FileOutput, FileSpec, OutputSettings, RestartExtras, Scene, TrajectoryOutput, VtkFormat, VtkOutput,
    parse_scene, read_restart, read_scene,
};
use mercury::{Dimension, Hooks, NoHooks, Output, Simulation};

use crate::expect_extension;
use crate::progress::Progress;

/// Options of `mercury run`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct RunArgs {
    /// The scene file (TOML, see the README's "Scene files")
    pub scene: PathBuf,
    /// Folder for the output files (created if missing) [default: out/NAME]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Final simulated time, overriding the scene's `tmax`
    #[arg(long, value_name = "T", value_parser = non_negative_f64)]
    pub tmax: Option<f64>,
    /// Save every N steps (all files), overriding the scene's intervals
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub save_count: Option<u64>,
    /// Also write ParaView files (NAME_N.vtu, NAME.pvd), whatever the scene's `[output]` says
    #[arg(long)]
    pub vtk: bool,
    /// Continue from this restart file (written by an earlier run of the same scene, or
    /// after a fault or a signal); the scene file supplies its actions still to come
    #[arg(long, value_name = "FILE")]
    pub restart: Option<PathBuf>,
    /// Write only these files, overriding the scene's `[output] files`: a comma-separated
    /// list of `data`, `fstat`, `ene`, `restart`, `profile`, `discharge` (these two when
    /// the scene has them), `xyz`, `dump`, `mbin` (trajectories, at the `.data` interval), or
    /// `none`
    #[arg(long, value_enum, value_delimiter = ',', value_name = "LIST")]
    pub files: Option<Vec<OutputFile>>,
    /// Print nothing but errors (no progress bar)
    #[arg(long, short)]
    pub quiet: bool,
}

fn read(path: &Path) -> anyhow::Result<Scene> {
    expect_extension(path, "toml", "a scene file")?;
    // The messages are complete: no error chain (it would repeat the OS error).
    read_scene(path).map_err(|e| anyhow::anyhow!("{e}"))
}

fn build(scene: &Scene, quiet: bool) -> anyhow::Result<BuiltScene> {
    crate::memory::guard_scene(scene)?;
    let mut progress = crate::progress::SetupProgress::new(quiet);
    scene.build_with(&mut |what, done, total| progress.update(what, done, total)).map_err(|e| anyhow::anyhow!("{e}"))
}

/// The commands that continue a stopped run, given its restart file.
pub(crate) type ResumeCommands = dyn Fn(&Path) -> Vec<String>;

/// A run of scene actions, new or continued, ready to go (`mercury run`, `mercury resume`).
pub(crate) struct SceneRun {
    /// The run's name (file names, message prefix).
    pub name: String,
    /// The simulation.
    pub sim: Simulation,
    /// The files' settings.
    pub settings: OutputSettings,
    /// The files' lengths at the restart point (a continued run).
    pub lengths: Option<FileLengths>,
    /// What the restart file holds beyond the run (other code's sections, MercuryDPM content),
    /// passed on to the new restart files; the hooks' fresh sections replace theirs.
    pub extras: RestartExtras,
    /// The scene's actions (none: a restart written by no scene, continued as it is).
    pub hooks: Option<SceneHooks>,
    /// The `.xyz`, `.dump`, `.mbin` files (none: those the restart's `fileLengths` names).
    pub trajectories: Option<Vec<TrajectoryOutput>>,
    /// ParaView output.
    pub vtk: Option<VtkFormat>,
    /// The output folder.
    pub dir: PathBuf,
    /// Print nothing but errors.
    pub quiet: bool,
    /// The commands that continue the run after a fault or a signal, given the restart file.
    pub resume: Box<ResumeCommands>,
}

/// `mercury run SCENE.toml [--out DIR] [--tmax T] [--save-count N] [--vtk] [--restart FILE]
/// [--files LIST] [--quiet]`. Faults are handled as the drivers handle them: SIGINT/SIGTERM
/// finish the step and write a restart; a run-time error (blow-up, escaping particle, full
/// disk) leaves a restart of the last good state and says how to continue. Returns the exit
/// code of a stopped run.
pub(crate) fn run_command(args: &RunArgs) -> anyhow::Result<Option<u8>> {
    let scene = read(&args.scene)?;
    // `--restart`: the state comes from the restart file, the scene's actions still to come
    // (and their state at the restart point, from the restart's sections) from the scene.
    let (mut sim, mut settings, lengths, mut hooks, vtk, restart_extras) = match &args.restart {
        Some(path) => {
            let mut r = read_restart(path)?;
            if !args.quiet {
                for note in &r.notes {
                    eprintln!("{}: {note}", path.display());
                }
            }
            check_scene_restart(&scene, &args.scene, path, &r.sim)?;
            let (hooks, vtk) = scene.hooks_for_restart(&mut r.sim).map_err(|e| anyhow::anyhow!("{e}"))?;
            // The scene's tmax applies to a continued run too (the restart holds the tmax of
            // the run that wrote it, which a `--tmax` may have shortened).
            let scene_tmax = scene.file.tmax;
            r.sim.set_time_max(scene_tmax).with_context(|| format!("tmax {scene_tmax}"))?;
            (r.sim, r.settings, r.file_lengths, hooks, vtk, r.extras)
        }
        None => {
            let b = build(&scene, args.quiet)?;
            (b.sim, b.settings, None, b.hooks, b.vtk, RestartExtras::default())
        }
    };
    RunWriter::Scene { path: args.scene.display().to_string() }.record(sim.hook_state_mut());
    sim.hook_state_mut().set_text(SCENE_TEXT_SECTION, scene.text());
    if let Some(t) = args.tmax {
        check_continued_tmax(&sim, t, args.restart.as_deref()).map_err(anyhow::Error::msg)?;
        sim.set_time_max(t).with_context(|| format!("--tmax {t}"))?;
    }
    if let Some(n) = args.save_count {
        for f in [&mut settings.data, &mut settings.fstat, &mut settings.ene, &mut settings.restart] {
            f.save_count = n;
        }
    }
    if let Some(list) = &args.files {
        let mut extras = Vec::new();
        if hooks.has_profile() {
            extras.push(OutputFile::Profile);
        }
        if hooks.has_discharge() {
            extras.push(OutputFile::Discharge);
        }
        select_files(list, &extras, &mut settings).map_err(anyhow::Error::msg)?;
        // Not written, not computed: no profile samples, no bulk density at the opening.
        if !list.contains(&OutputFile::Profile) {
            hooks.without_profile();
        }
        if !list.contains(&OutputFile::Discharge) {
            hooks.without_discharge();
        }
    }
    let name = sim.name().to_string();
    let dir = match (&args.out, &args.restart) {
        (Some(d), _) => d.clone(),
        (None, Some(r)) => r.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf(),
        (None, None) => PathBuf::from("out").join(&name),
    };
    let trajectories = Some(trajectory_outputs(args.files.as_deref(), &dir, &name, &settings));
    let vtk = if args.vtk { Some(vtk.unwrap_or(VtkFormat::Ascii)) } else { vtk };
    let run = SceneRun {
        name,
        sim,
        settings,
        lengths,
        extras: restart_extras,
        hooks: Some(hooks),
        trajectories,
        vtk,
        dir,
        quiet: args.quiet,
        // The command line as given, with `--restart` the file just written: every option
        // that changes the run (`--tmax`, `--files`, ...) carries over.
        resume: Box::new(|restart: &Path| vec![faults::driver_resume_command("mercury", restart)]),
    };
    execute(run)
}

/// Refuses to continue a restart file under `scene` when the file says it was written by a
/// driver, or by a scene that differs from `scene` (its text is stored in the restart).
fn check_scene_restart(scene: &Scene, scene_path: &Path, restart: &Path, sim: &Simulation) -> anyhow::Result<()> {
    let file = restart.display();
    match RunWriter::read(sim.hook_state())? {
        None => Ok(()),
        Some(w @ RunWriter::Driver { .. }) => anyhow::bail!(
            "{file} was written by the driver `{}`, not by a scene file: continue it with `{} --restart {file}`",
            w.command(),
            w.command()
        ),
        Some(RunWriter::Scene { path }) => {
            let Some(text) = sim.hook_state().text(SCENE_TEXT_SECTION) else { return Ok(()) };
            let stored =
                parse_scene(&text, Path::new(&path)).map_err(|e| anyhow::anyhow!("{file}: the stored scene: {e}"))?;
            let differ = stored.differences(scene);
            if differ.is_empty() {
                return Ok(());
            }
            anyhow::bail!(
                "{} differs from the scene {file} was written from ({path}, stored in the restart) in: {}; a \
                 continued run would not be the run that stopped. Continue it with `mercury resume {file}` (the \
                 stored scene), or start {} afresh",
                scene_path.display(),
                differ.join(", "),
                scene_path.display()
            )
        }
    }
}

/// Runs `run` to its end (or a fault or signal), writes the scene's own files and reports.
pub(crate) fn execute(run: SceneRun) -> anyhow::Result<Option<u8>> {
    let SceneRun { name, mut sim, settings, lengths, extras, mut hooks, trajectories, vtk, dir, quiet, resume } = run;
    let vtk_spec = FileSpec::every(settings.data.save_count);
    let files = FileOutput::new(&dir, &name, settings)?.with_resume_lengths(lengths)?.with_restart_extras(extras);
    let mut files = match trajectories {
        Some(t) => files.with_trajectories(t)?,
        None => files.with_resumed_trajectories()?,
    };
    let mut vtk_out = match vtk {
        Some(format) => Some(VtkOutput::new(&dir, &name, vtk_spec)?.with_format(format)),
        None => None,
    };
    let (has_profile, has_discharge) = hooks.as_ref().map_or((false, false), |h| (h.has_profile(), h.has_discharge()));
    if !quiet {
        let dt = if sim.time_step_is_auto() { "auto".to_string() } else { sim.time_step().to_string() };
        let (n, w) = (sim.particles().len(), sim.walls().len());
        if sim.is_restarted() {
            eprintln!(
                "{name}: continuing from t = {} (step {}), running to t = {} with dt = {dt}; {n} particles, {w} walls",
                sim.time(),
                sim.steps(),
                sim.time_max()
            );
        } else {
            eprintln!("{name}: {n} particles, {w} walls, starting, running to t = {} with dt = {dt}", sim.time_max());
        }
        let mut files =
            describe_trajectories(files.settings().describe(vtk_out.is_some()), files.trajectories(), files.settings());
        for (on, ext) in [(has_profile, "profile"), (has_discharge, "discharge")] {
            if on {
                files = if files == "no files" { String::new() } else { files + ", " };
                files.push_str(&format!(".{ext} at the end"));
            }
        }
        eprintln!("{name}: output: {files}");
        if sim.is_restarted() && sim.time() >= sim.time_max() {
            eprintln!(
                "{name}: t = {} has reached tmax = {}: no step to run (give --tmax to run further)",
                sim.time(),
                sim.time_max()
            );
        }
    }
    let interrupt = Interrupt::install()?;
    let mut no_hooks = NoHooks;
    let scene_hooks: &mut dyn Hooks = match hooks.as_mut() {
        Some(h) => h,
        None => &mut no_hooks,
    };
    let result = {
        let mut outputs: Vec<&mut dyn Output> = vec![&mut files];
        if let Some(v) = vtk_out.as_mut() {
            outputs.push(v);
        }
        let mut sinks = Outputs(outputs);
        let mut progress = Progress::new(&mut sinks, &sim, quiet);
        let mut announce = Announce { name: &name, quiet, inner: &mut *scene_hooks };
        let mut guarded = StopOnSignal { hooks: &mut announce, interrupt: &interrupt };
        sim.solve(&mut guarded, &mut SkipFinalOnSignal { inner: &mut progress, interrupt: &interrupt })
    };
    save_hook_state(&mut sim, scene_hooks);
    let restart_path = files.path("restart");
    let summary = match faults::finish_run(&name, result, &interrupt, &sim, &mut files, &resume(&restart_path))
        .map_err(anyhow::Error::from_boxed)?
    {
        faults::RunEnd::Completed(s) => s,
        faults::RunEnd::Stopped(code) => return Ok(Some(code)),
    };
    let Some(hooks) = hooks else {
        if !quiet {
            report_summary(&name, &summary);
            eprintln!("{name}: {}", wrote_line(&dir, &name, files.settings(), vtk_out.is_some()));
        }
        return Ok(None);
    };
    let discharge = hooks.write_discharge(&dir, &name)?;
    let profile = hooks.write_profile(&dir, &name)?;
    if !quiet {
        let (inserted, removed, mass) = hooks.boundary_totals();
        if inserted > 0 || removed > 0 {
            eprintln!("{name}: boundaries: {inserted} inserted, {removed} removed (mass {mass:.6e})");
        }
        if let Some(p) = &discharge {
            eprintln!("{name}: wrote {}", p.display());
        }
        match &profile {
            Some((p, n)) => eprintln!("{name}: wrote {} ({n} samples)", p.display()),
            None if hooks.has_profile() => {
                eprintln!("{name}: the run ended before the profile's `from`: no profile written")
            }
            None => {}
        }
        report_summary(&name, &summary);
        eprintln!("{name}: {}", wrote_line(&dir, &name, files.settings(), vtk_out.is_some()));
    }
    Ok(None)
}

fn report_summary(name: &str, summary: &mercury::RunSummary) {
    eprintln!(
        "{name}: {} steps, t = {}, {:.2} s ({:.3e} particle-steps/s)",
        summary.steps, summary.time, summary.wall_seconds, summary.particle_steps_per_second
    );
}

/// `mercury check SCENE.toml`: validates the scene, prints what will be simulated, and runs
/// every test `mercury run` makes before its first step ([`Simulation::check_before_run`]:
/// time step, particles inside the domain and not inside walls or each other, ...), failing
/// where `mercury run` would refuse.
pub(crate) fn check_command(path: &Path) -> anyhow::Result<()> {
    let scene = read(path)?;
    let mut built = build(&scene, false)?;
    print!("{}", describe(path, &built));
    let BuiltScene { sim, hooks, .. } = &mut built;
    sim.check_before_run(hooks)
        .map_err(|e| anyhow::anyhow!("{}: `mercury run` would refuse this scene: {e}", path.display()))?;
    println!("  pre-run checks: passed (the checks `mercury run` makes before its first step)");
    Ok(())
}

/// `VelocityVerletHalfStep` -> `velocity-verlet-half-step` (the scene file's spelling).
fn kebab(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('-');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

/// A number in plain notation when that is short, otherwise in scientific notation.
fn num(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 8 { plain } else { format!("{x:e}") }
}

fn fmt_vec(v: mercury::DVec3, dim: Dimension) -> String {
    match dim {
        Dimension::Two => format!("({}, {})", v.x, v.y),
        Dimension::Three => format!("({}, {}, {})", v.x, v.y, v.z),
    }
}

/// Smallest free particle of each species: (mass, radius); a species with only fixed
/// particles has infinite mass.
fn smallest_by_species(sim: &Simulation) -> Vec<Option<(f64, f64)>> {
    let p = sim.particles();
    let mut out: Vec<Option<(f64, f64)>> = vec![None; sim.species().len()];
    for i in 0..p.len() {
        let s = p.species()[i] as usize;
        let (m, r) = if p.fixed()[i] { (f64::INFINITY, p.radius()[i]) } else { (p.mass(i), p.radius()[i]) };
        out[s] = Some(match out[s] {
            Some((m0, r0)) if m0 <= m => (m0, r0),
            _ => (m, r),
        });
    }
    out
}

/// A characteristic impact speed for laws whose collision depends on it (Hertz, plastic):
/// the largest initial particle speed, or the speed of a fall across the domain along gravity.
fn impact_speed(sim: &Simulation) -> f64 {
    let vmax = sim.particles().velocity().iter().map(|v| v.length()).fold(0.0, f64::max);
    let g = sim.gravity();
    let extent = (sim.domain_max() - sim.domain_min()).abs();
    let fall =
        if g.length() > 0.0 { (2.0 * g.length() * (extent * g.abs() / g.length()).length()).sqrt() } else { 0.0 };
    (2.0 * vmax).max(fall)
}

fn describe(path: &Path, b: &BuiltScene) -> String {
    let sim = &b.sim;
    let dim = sim.dimension();
    let mut s = String::new();
    let _ = writeln!(s, "{}: valid scene \"{}\"", path.display(), sim.name());
    let (lo, hi) = (sim.domain_min(), sim.domain_max());
    let shape = match (dim, sim.particle_dimension()) {
        (Dimension::Two, Dimension::Two) => "2D, disks",
        (Dimension::Two, Dimension::Three) => "2D, spheres",
        (Dimension::Three, _) => "3D, spheres",
    };
    let periodic: Vec<&str> =
        ["x", "y", "z"].iter().zip(sim.periodicity().periodic).filter(|(_, p)| *p).map(|(a, _)| *a).collect();
    let _ = writeln!(
        s,
        "  {shape}; domain {} .. {}; periodic: {}",
        fmt_vec(lo, dim),
        fmt_vec(hi, dim),
        if periodic.is_empty() { "none".to_string() } else { periodic.join(", ") }
    );
    let auto = sim.time_step_is_auto();
    let dt = if auto { sim.time_step_analysis().recommended().unwrap_or(f64::NAN) } else { sim.time_step() };
    let steps = (sim.time_max() / dt).ceil();
    let _ = writeln!(
        s,
        "  gravity {}; dt = {}{}; tmax = {} ({steps} steps); integrator {}",
        fmt_vec(sim.gravity(), dim),
        num(dt),
        if auto { " (auto: t_c/50 of the shortest contact)" } else { "" },
        num(sim.time_max()),
        kebab(sim.integrator().name())
    );
    let p = sim.particles();
    let n_fixed = p.fixed().iter().filter(|&&f| f).count();
    let (rmin, rmax) = p.radius().iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    if p.is_empty() {
        let _ = writeln!(s, "  particles: 0");
    } else {
        let _ = writeln!(s, "  particles: {} ({} fixed), radius {rmin} .. {rmax}", p.len(), n_fixed);
    }
    let _ = writeln!(s, "  walls: {}", sim.walls().len());
    let name = |i: usize| b.species_names.get(i).map_or("?", String::as_str);
    for (i, w) in sim.walls().iter().enumerate() {
        let _ = writeln!(s, "    wall {i}: {}, species \"{}\"", w.shape.name(), name(w.species));
    }
    let _ = writeln!(s, "  species: {}", sim.species().len());
    for (i, sp) in sim.species().iter().enumerate() {
        let count = p.species().iter().filter(|&&x| x as usize == i).count();
        let _ = writeln!(s, "    {i} \"{}\": {}, density {}, {count} particles", name(i), sp.label(), sp.density);
    }
    // Pairs that can touch: particle species with each other and with wall species.
    let smallest = smallest_by_species(sim);
    let used: Vec<usize> = (0..smallest.len()).filter(|&i| smallest[i].is_some()).collect();
    let mut wall_species: Vec<usize> = sim.walls().iter().map(|w| w.species).collect();
    wall_species.sort_unstable();
    wall_species.dedup();
    let v = impact_speed(sim);
    let mut pairs: Vec<(String, usize, usize, f64, f64, bool)> = Vec::new();
    for (k, &a) in used.iter().enumerate() {
        let (ma, ra) = smallest[a].unwrap_or((f64::INFINITY, 0.0));
        for &bb in &used[k..] {
            let (mb, rb) = smallest[bb].unwrap_or((f64::INFINITY, 0.0));
            if ma.is_infinite() && mb.is_infinite() {
                continue;
            }
            pairs.push((format!("{}-{}", name(a), name(bb)), a, bb, reduced_mass(ma, mb), ra * rb / (ra + rb), false));
        }
        for &w in &wall_species {
            if ma.is_finite() {
                pairs.push((format!("{}-wall({})", name(a), name(w)), a, w, ma, ra, true));
            }
        }
    }
    let _ = writeln!(
        s,
        "  contacts (species pairs, for the smallest free particles; impact speed {v:.3e} where it matters):"
    );
    let mut tc_min = f64::INFINITY;
    let mut crit_min = f64::INFINITY;
    // The limits `mercury run` enforces: every spring and dashpot of the pair's law.
    let engine = sim.time_step_analysis();
    for (label, a, bb, m, r, wall) in &pairs {
        let law = sim.species().pair(*a, *bb);
        let tc = if v > 0.0 { law.collision_time_at(*m, *r, v) } else { law.collision_time(*m) };
        let e = if v > 0.0 { law.restitution_at(*m, *r, v) } else { law.restitution(*m) };
        let crit = engine.pairs.iter().find(|p| p.species == (*a, *bb, *wall));
        let show = |x: &Result<f64, mercury::contact::ContactError>| match x {
            Ok(x) => format!("{x:.4e}"),
            Err(e) => format!("n/a ({e})"),
        };
        let ratio = tc.as_ref().map_or(String::from("n/a"), |tc| format!("{:.1}", tc / dt));
        let _ = writeln!(
            s,
            "    {label}: {}; t_c = {}, e = {}, t_c/dt = {ratio}; stability limit {}",
            law.label(),
            show(&tc),
            e.as_ref().map_or_else(|e| format!("n/a ({e})"), |e| format!("{e:.6}")),
            crit.map_or_else(|| "n/a".to_string(), |p| format!("{:.4e} (set by the {})", p.limit, p.binding))
        );
        if let Ok(tc) = tc {
            tc_min = tc_min.min(tc);
        }
        if let Some(p) = crit {
            crit_min = crit_min.min(p.limit);
        }
    }
    if tc_min.is_finite() {
        let verdict = if tc_min / dt < 10.0 {
            "WARNING: fewer than 10 steps per collision"
        } else if tc_min / dt < 50.0 {
            "below MercuryDPM's recommended 50"
        } else {
            "ok (MercuryDPM recommends >= 50)"
        };
        let _ = writeln!(s, "  time step: shortest t_c / dt = {:.1}: {verdict}", tc_min / dt);
    }
    if crit_min.is_finite() {
        let verdict = if dt >= crit_min { "UNSTABLE: dt exceeds the limit" } else { "stable" };
        let _ = writeln!(s, "  time step: dt / stability limit = {:.3e}: {verdict}", dt / crit_min);
    }
    for p in sim.time_step_analysis().pairs.iter() {
        if let Some(tr) = p.rayleigh_time {
            let verdict = if dt > mercury::core::RAYLEIGH_FRACTION * tr {
                format!("above LIGGGHTS' and EDEM's {} t_R", mercury::core::RAYLEIGH_FRACTION)
            } else {
                "ok".to_string()
            };
            let _ = writeln!(
                s,
                "  time step: {}: Rayleigh time t_R = {:.4e}{}, dt / t_R = {:.3}: {verdict}",
                p.pair,
                tr,
                if p.rayleigh_lower_bound { " (lower bound: nu = 0, the Hertz species holds E* only)" } else { "" },
                dt / tr
            );
        }
    }
    let _ = writeln!(
        s,
        "  kernel: {}; broad phase: {}; rotation integrated: {}",
        sim.kernel_name(),
        sim.planned_broad_phase(),
        if sim.integrates_rotation() { "yes" } else { "no" }
    );
    for c in b.hooks.describe() {
        let _ = writeln!(s, "  {c}");
    }
    let _ = writeln!(s, "  output: {}", b.settings.describe(b.vtk.is_some()));
    s
}
