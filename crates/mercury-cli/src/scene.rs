//! `mercury run SCENE.toml` and `mercury check SCENE.toml`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use mercury::contact::reduced_mass;
use mercury::core::Outputs;
use mercury::driver::{
    Announce, DriverArgs, OutputFile, RunWriter, SCENE_TEXT_SECTION, SimArgs, add_file, check_continued_tmax,
    describe_trajectories, save_hook_state, start_line, summary_line, track_line, trajectory_outputs, wrote_line,
};
use mercury::faults::{self, Interrupt, SkipFinalOnSignal, StopOnSignal};
use mercury::fmt::{Num, count, num, sig, vector};
use mercury::io::scene::{BuiltScene, SceneHooks, read_scene_with};
use mercury::io::{
    FileLengths, FileOutput, FileSpec, OutputSettings, RestartExtras, Scene, TrackOutput, TrajectoryOutput, VtkFormat,
    VtkOutput, WallLoadOutput, parse_scene, read_restart,
};
use mercury::{Dimension, Hooks, NoHooks, Output, Simulation};

use crate::expect_extension;
use crate::progress::Progress;

/// `--set KEY=VALUE`, shared by `mercury run` and `mercury check`.
#[derive(clap::Args, Debug, Clone, Default)]
pub(crate) struct SetArgs {
    /// Override a scene key, checked as if the file said so (repeatable): a dotted path
    /// (`species.grain.friction.coefficient`, `wall[2].position`; a [[table]] entry by name
    /// or index) and a TOML value (`0.3`, `[0, 0, -9.81]`, `auto`)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Options of `mercury run`: the scene, every option the drivers take (one definition,
/// `mercury::driver::DriverArgs`) and `--set`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct RunArgs {
    /// The scene file (TOML, see the README's "Scene files")
    pub scene: PathBuf,
    #[command(flatten)]
    pub common: DriverArgs,
    #[command(flatten)]
    pub set: SetArgs,
}

/// Options of `mercury check`: the scene, what changes the analysis (`--tmax`, `--dt`,
/// `--integrator`, `--escape`: the drivers' definitions) and `--set`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct CheckArgs {
    /// The scene file
    pub scene: PathBuf,
    #[command(flatten)]
    pub sim: SimArgs,
    #[command(flatten)]
    pub set: SetArgs,
}

fn read(path: &Path, set: &SetArgs) -> anyhow::Result<Scene> {
    expect_extension(path, "toml", "a scene file")?;
    // The messages are complete: no error chain (it would repeat the OS error).
    read_scene_with(path, &set.set).map_err(|e| anyhow::anyhow!("{e}"))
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
    /// `NAME.track`: particle ids and steps between records.
    pub track: Option<(Vec<u64>, u64)>,
    /// The `--set` overrides applied (printed when the run starts).
    pub sets: Vec<String>,
    /// The output folder.
    pub dir: PathBuf,
    /// Print nothing but errors.
    pub quiet: bool,
    /// The commands that continue the run after a fault or a signal, given the restart file.
    pub resume: Box<ResumeCommands>,
}

/// `mercury run SCENE.toml [--set KEY=VALUE]... [driver options]`: every option of the
/// drivers ([`DriverArgs`]), applied in the same way. Faults are handled as the drivers
/// handle them: SIGINT/SIGTERM finish the step and write a restart; a run-time error
/// (blow-up, escaping particle, full disk) leaves a restart of the last good state and says
/// how to continue. Returns the exit code of a stopped run.
pub(crate) fn run_command(args: &RunArgs) -> anyhow::Result<Option<u8>> {
    let common = &args.common;
    common.threads.apply().map_err(anyhow::Error::from_boxed)?;
    let scene = read(&args.scene, &args.set)?;
    // `--restart`: the state comes from the restart file, the scene's actions still to come
    // (and their state at the restart point, from the restart's sections) from the scene.
    let (mut sim, mut settings, lengths, mut hooks, vtk, restart_extras, scene_track) = match &common.restart {
        Some(path) => {
            let mut r = read_restart(path)?;
            if !common.quiet {
                for note in &r.notes {
                    eprintln!("{}: {note}", path.display());
                }
            }
            check_scene_restart(&scene, &args.scene, path, &r.sim)?;
            let (hooks, vtk) = scene.hooks_for_restart(&mut r.sim).map_err(|e| anyhow::anyhow!("{e}"))?;
            // The scene's tmax applies to a continued run too (the restart holds the tmax of
            // the run that wrote it, which a `--tmax` may have shortened).
            let scene_tmax = scene.file.tmax;
            r.sim.set_time_max(scene_tmax).with_context(|| format!("tmax {}", Num(scene_tmax)))?;
            let track =
                scene.file.track.as_ref().map(|t| (t.ids.clone(), t.every.unwrap_or(r.settings.data.save_count)));
            (r.sim, r.settings, r.file_lengths, hooks, vtk, r.extras, track)
        }
        None => {
            let b = build(&scene, common.quiet)?;
            (b.sim, b.settings, None, b.hooks, b.vtk, RestartExtras::default(), b.track)
        }
    };
    RunWriter::Scene { path: args.scene.display().to_string() }.record(sim.hook_state_mut());
    sim.hook_state_mut().set_text(SCENE_TEXT_SECTION, scene.text());
    if let Some(t) = common.sim.tmax {
        check_continued_tmax(&sim, t, common.restart.as_deref()).map_err(anyhow::Error::msg)?;
    }
    let mut extras = Vec::new();
    if hooks.has_profile() {
        extras.push(OutputFile::Profile);
    }
    if hooks.has_discharge() {
        extras.push(OutputFile::Discharge);
    }
    if scene_track.is_some() || common.track.is_some() {
        extras.push(OutputFile::Track);
    }
    common.apply(&mut sim, &mut settings, &extras).map_err(anyhow::Error::from_boxed)?;
    // Not written, not computed: no profile samples, no bulk density at the opening.
    if !common.writes(OutputFile::Profile) {
        hooks.without_profile();
    }
    if !common.writes(OutputFile::Discharge) {
        hooks.without_discharge();
    }
    let name = sim.name().to_string();
    let dir = match (&common.out, &common.restart) {
        (Some(d), _) => d.clone(),
        (None, Some(r)) => r.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf(),
        (None, None) => PathBuf::from("out").join(&name),
    };
    let trajectories = Some(trajectory_outputs(common.files.as_deref(), &dir, &name, &settings));
    // The command line's `--vtk` / `--vtk-format` win over the scene's `[output]`.
    let vtk = common.vtk.format().or(vtk);
    let track = common.track_request(scene_track, settings.data.save_count);
    let run = SceneRun {
        name,
        sim,
        settings,
        lengths,
        extras: restart_extras,
        hooks: Some(hooks),
        trajectories,
        vtk,
        track,
        sets: args.set.set.clone(),
        dir,
        quiet: common.quiet,
        // The command line as given, with `--restart` the file just written: every option
        // that changes the run (`--tmax`, `--files`, `--set`, ...) carries over.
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
    let SceneRun {
        name,
        mut sim,
        settings,
        lengths,
        extras,
        mut hooks,
        trajectories,
        vtk,
        track,
        sets,
        dir,
        quiet,
        resume,
    } = run;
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
    let mut track = match track {
        Some((ids, every)) => Some(TrackOutput::new(&dir, &name, ids, every)?),
        None => None,
    };
    // Mesh walls' forces and torques (NAME.walls), every .data interval.
    let mut wall_loads = match WallLoadOutput::mesh_walls(&sim) {
        Some(walls) => Some(WallLoadOutput::new(&dir, &name, walls, vtk_spec.save_count)?),
        None => None,
    };
    let (has_profile, has_discharge) = hooks.as_ref().map_or((false, false), |h| (h.has_profile(), h.has_discharge()));
    if !quiet {
        let (n, w) = (count(sim.particles().len(), "particle"), count(sim.walls().len(), "wall"));
        if sim.is_restarted() {
            eprintln!("{name}: {}; {n}, {w}", start_line(&sim));
        } else {
            eprintln!("{name}: {n}, {w}, {}", start_line(&sim));
        }
        for o in &sets {
            eprintln!("{name}: --set {o}");
        }
        let mut files =
            describe_trajectories(files.settings().describe(vtk_out.is_some()), files.trajectories(), files.settings());
        for (on, ext) in [(has_profile, "profile"), (has_discharge, "discharge")] {
            if on {
                add_file(&mut files, &format!(".{ext} at the end"));
            }
        }
        if let Some(t) = &track {
            add_file(&mut files, &track_line(t));
        }
        if let Some(w) = &wall_loads {
            add_file(&mut files, &format!(".walls (mesh forces and torques) every {} steps", w.every()));
        }
        eprintln!("{name}: output: {files}");
        if sim.is_restarted() && sim.time() >= sim.time_max() {
            eprintln!(
                "{name}: t = {} has reached tmax = {}: no step to run (give --tmax to run further)",
                Num(sim.time()),
                Num(sim.time_max())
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
        if let Some(t) = track.as_mut() {
            outputs.push(t);
        }
        if let Some(w) = wall_loads.as_mut() {
            outputs.push(w);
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
    let report = |files: &FileOutput, track: &Option<TrackOutput>| {
        eprintln!("{name}: {}", summary_line(&summary, sim.particles().len()));
        eprintln!("{name}: {}", wrote_line(&dir, &name, files.settings(), vtk_out.is_some()));
        if let Some(t) = track {
            eprintln!("{name}: wrote {}", t.path().display());
        }
        if let Some(w) = &wall_loads {
            eprintln!("{name}: wrote {}", w.path().display());
        }
    };
    let Some(hooks) = hooks else {
        if !quiet {
            report(&files, &track);
        }
        return Ok(None);
    };
    let discharge = hooks.write_discharge(&dir, &name)?;
    let profile = hooks.write_profile(&dir, &name)?;
    if !quiet {
        let (inserted, removed, mass) = hooks.boundary_totals();
        if inserted > 0 || removed > 0 {
            eprintln!("{name}: boundaries: {inserted} inserted, {removed} removed (mass {})", Num(mass));
        }
        if let Some(p) = &discharge {
            eprintln!("{name}: wrote {}", p.display());
        }
        match &profile {
            Some((p, n)) => eprintln!("{name}: wrote {} ({})", p.display(), count(*n, "sample")),
            None if hooks.has_profile() => {
                eprintln!("{name}: the run ended before the profile's `from`: no profile written")
            }
            None => {}
        }
        report(&files, &track);
    }
    Ok(None)
}

/// `mercury check SCENE.toml [--set KEY=VALUE]... [--tmax T] [--dt DT] [--integrator NAME]
/// [--escape POLICY]`: validates the scene (with the options applied as `mercury run` would),
/// prints what will be simulated, and runs every test `mercury run` makes before its first
/// step ([`Simulation::check_before_run`]: time step, particles inside the domain and not
/// inside walls or each other, ...), failing where `mercury run` would refuse.
pub(crate) fn check_command(args: &CheckArgs) -> anyhow::Result<()> {
    let path = &args.scene;
    let scene = read(path, &args.set)?;
    let mut built = build(&scene, false)?;
    args.sim.apply(&mut built.sim).map_err(anyhow::Error::from_boxed)?;
    print!("{}", describe(path, &args.set.set, &built));
    let BuiltScene { sim, hooks, .. } = &mut built;
    sim.check_before_run(hooks)
        .map_err(|e| anyhow::anyhow!("{}: `mercury run` would refuse this scene: {e}", path.display()))?;
    println!("  pre-run checks: passed (the checks `mercury run` makes before its first step)");
    Ok(())
}

/// `; sliding mu = 0.5, rolling mu_r = 0.2 (lever arm 2R*)`: the friction coefficients of a
/// species, the values a sweep changes.
fn coefficients(f: &mercury::contact::FrictionModel) -> String {
    use mercury::contact::TangentialModel;
    let mut parts = Vec::new();
    let mu = |d: f64, s: f64| if s == d { num(d) } else { format!("{} (static {})", num(d), num(s)) };
    match &f.tangential {
        TangentialModel::Sliding(t) => {
            parts.push(format!("sliding mu = {}", mu(t.friction_coefficient, t.friction_coefficient_static)))
        }
        TangentialModel::Mindlin(t) => {
            parts.push(format!("Mindlin mu = {}", mu(t.friction_coefficient, t.friction_coefficient_static)))
        }
        TangentialModel::None => {}
    }
    if let Some(r) = &f.rolling {
        parts.push(format!("rolling mu_r = {}", mu(r.friction_coefficient, r.friction_coefficient_static)));
    }
    if let Some(t) = &f.torsion {
        parts.push(format!("torsion mu_o = {}", mu(t.friction_coefficient, t.friction_coefficient_static)));
    }
    let lever = if f.rolling.is_some() || f.torsion.is_some() { " (lever arm 2R*)" } else { "" };
    if parts.is_empty() { String::new() } else { format!("; {}{lever}", parts.join(", ")) }
}

fn fmt_vec(v: mercury::DVec3, dim: Dimension) -> String {
    match dim {
        Dimension::Two => vector(&[v.x, v.y]),
        Dimension::Three => vector(&[v.x, v.y, v.z]),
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

fn describe(path: &Path, sets: &[String], b: &BuiltScene) -> String {
    let sim = &b.sim;
    let dim = sim.dimension();
    let mut s = String::new();
    let _ = writeln!(s, "{}: valid scene \"{}\"", path.display(), sim.name());
    for o in sets {
        let _ = writeln!(s, "  --set {o}");
    }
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
    // Steps to tmax (a ratio a rounding away from a whole number is that number).
    let ratio = sim.time_max() / dt;
    let steps = if (ratio - ratio.round()).abs() <= 1e-9 * ratio { ratio.round() } else { ratio.ceil() } as u64;
    let _ = writeln!(
        s,
        "  gravity {}; dt = {}{}; tmax = {} ({steps} steps); integrator {}",
        fmt_vec(sim.gravity(), dim),
        num(dt),
        if auto { " (auto: t_c/50 of the shortest contact)" } else { "" },
        num(sim.time_max()),
        sim.integrator().option_name()
    );
    let p = sim.particles();
    let n_fixed = p.fixed().iter().filter(|&&f| f).count();
    let (rmin, rmax) = p.radius().iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    if p.is_empty() {
        let _ = writeln!(s, "  particles: 0");
    } else {
        let radius = if rmin == rmax { num(rmin) } else { format!("{} .. {}", num(rmin), num(rmax)) };
        let _ = writeln!(s, "  particles: {} ({n_fixed} fixed), radius {radius}", p.len());
    }
    let _ = writeln!(s, "  walls: {}", sim.walls().len());
    let name = |i: usize| b.species_names.get(i).map_or("?", String::as_str);
    for (i, w) in sim.walls().iter().enumerate() {
        let _ = writeln!(s, "    wall {i}: {}; species \"{}\"", w.shape.describe(), name(w.species));
    }
    let _ = writeln!(s, "  species: {}", sim.species().len());
    for (i, sp) in sim.species().iter().enumerate() {
        let n = p.species().iter().filter(|&&x| x as usize == i).count();
        let _ = writeln!(
            s,
            "    {i} \"{}\": {}, density {}, {}{}",
            name(i),
            sp.label(),
            num(sp.density),
            count(n, "particle"),
            coefficients(&sp.friction)
        );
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
        "  contacts (species pairs, for the smallest free particles; impact speed {} where it matters):",
        num(v)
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
            Ok(x) => num(*x),
            Err(e) => format!("n/a ({e})"),
        };
        let ratio = tc.as_ref().map_or(String::from("n/a"), |tc| sig(tc / dt, 3));
        let _ = writeln!(
            s,
            "    {label}: {}; t_c = {}, e = {}, t_c/dt = {ratio}; stability limit {}",
            law.label(),
            show(&tc),
            e.as_ref().map_or_else(|e| format!("n/a ({e})"), |e| num(*e)),
            crit.map_or_else(|| "n/a".to_string(), |p| format!("{} (set by the {})", num(p.limit), p.binding))
        );
        if let Ok(tc) = tc {
            tc_min = tc_min.min(tc);
        }
        if let Some(p) = crit {
            crit_min = crit_min.min(p.limit);
        }
    }
    // Accuracy: the same bound and threshold as the warning a run prints.
    let mut analysis = sim.time_step_analysis();
    analysis.dt = dt;
    if tc_min.is_finite() {
        let _ = writeln!(s, "  time step: shortest t_c / dt = {}", sig(tc_min / dt, 3));
    }
    // The core labels pairs by species index (`species 0 - wall (species 0)`); this summary
    // names them as the contact lines above do (`grain-wall(grain)`). Longest labels first, so
    // that `species 1 - species 1` never rewrites part of `species 1 - species 10`.
    let mut labels: Vec<(String, String)> = analysis
        .pairs
        .iter()
        .filter_map(|p| {
            let (a, rest) = p.pair.strip_prefix("species ")?.split_once(" - ")?;
            let a: usize = a.parse().ok()?;
            let named = if let Some(w) = rest.strip_prefix("wall (species ").and_then(|w| w.strip_suffix(')')) {
                format!("{}-wall({})", name(a), name(w.parse().ok()?))
            } else {
                format!("{}-{}", name(a), name(rest.strip_prefix("species ")?.parse().ok()?))
            };
            Some((p.pair.clone(), named))
        })
        .collect();
    labels.sort_by_key(|(core, _)| std::cmp::Reverse(core.len()));
    let named = |text: &str| labels.iter().fold(text.to_string(), |t, (core, named)| t.replace(core.as_str(), named));
    if let Some((p, bound)) = analysis.worst_restitution_error() {
        let tol = mercury::core::RESTITUTION_TOLERANCE;
        let verdict = if bound > tol { "WARNING: above the tolerance" } else { "ok" };
        let _ = writeln!(
            s,
            "  time step: restitution error at most {} % ({}, t_c/{}; measured bound for {}, tolerance {} %): {verdict}",
            num(100.0 * bound),
            named(&p.pair),
            sig(p.contact_time / dt, 3),
            sim.integrator().option_name(),
            num(100.0 * tol)
        );
    }
    for w in analysis.warnings() {
        let _ = writeln!(s, "  {}", named(&w));
    }
    if crit_min.is_finite() {
        let verdict = if dt >= crit_min { "UNSTABLE: dt exceeds the limit" } else { "stable" };
        let _ = writeln!(s, "  time step: dt / stability limit = {}: {verdict}", sig(dt / crit_min, 3));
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
                "  time step: {}: Rayleigh time t_R = {}{}, dt / t_R = {}: {verdict}",
                named(&p.pair),
                num(tr),
                if p.rayleigh_lower_bound { " (lower bound: nu = 0, the Hertz species holds E* only)" } else { "" },
                sig(dt / tr, 3)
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
    if let Some((ids, every)) = &b.track {
        let ids: Vec<String> = ids.iter().map(u64::to_string).collect();
        let _ = writeln!(s, "  track: particles id {} every {every} steps, written to NAME.track", ids.join(", "));
    }
    let _ = writeln!(s, "  output: {}", b.settings.describe(b.vtk.is_some()));
    s
}
