//! Scene file -> `Simulation`: validation and construction.
//!
//! Every error is an [`IoError::Format`] naming the file, the line, the field
//! (`species[1].normal.restitution`) and what is accepted.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec2, DVec3};
use mercury_core::boundaries::core_bulk_density;
use mercury_core::contact::{
    AdhesionModel, FrictionModel, HertzViscoelastic, JkrAdhesion, LinearAdhesion, LinearPlasticViscoelastic,
    LinearViscoelastic, MindlinFriction, NormalModel, PairLaw, RollingFriction, SlidingFriction, Species,
    TangentialModel, TorsionFriction, reduced_mass,
};
use mercury_core::geometry::HalfPlane;
use mercury_core::geometry::{
    AxisymmetricIntersectionOfWalls, GeometryError, InfiniteWall, IntersectionOfWalls, Profile, Wall, WallMotion,
    WallShape,
};
use mercury_core::{
    DeletionBoundary, Dimension, EscapePolicy, Hooks, InsertionBoundary, InsertionRegion, Integrator, OpeningSnapshot,
    Particle, Pcg64, RadiusDistribution, Simulation, particle_mass,
};
use rand::{RngExt, SeedableRng};

use mercury_fmt::Num;

use super::locate::{FieldPath, line_of, line_of_path, path_at, span_of};
use super::overrides::{self, Override};
use super::schema::*;
use crate::flows::{load_deletion, load_opening, load_profile_sums, save_deletion, save_opening, save_profile_sums};
use crate::state_io::{StateReader, StateWriter};
use crate::{FileSpec, IoError, OutputSettings, VtkFormat};

/// What a 2D scene expects of an out-of-plane component.
const IN_PLANE: &str = "expected 0 in a 2D scene (motion in the x-y plane; dimension = 3 for 3D)";

/// A parsed scene file: its content, where it came from, and its text (for error lines).
#[derive(Debug, Clone)]
pub struct Scene {
    /// The parsed content (overrides applied).
    pub file: SceneFile,
    path: PathBuf,
    /// The file's own text (errors name its lines).
    text: String,
    /// `--set` overrides, in order (errors in their values name them).
    overrides: Vec<Override>,
    /// The text with the overrides applied (`text` when there are none).
    effective: String,
}

/// A scene turned into a simulation, ready to `solve`.
#[derive(Debug)]
pub struct BuiltScene {
    /// The simulation with its species, walls and particles.
    pub sim: Simulation,
    /// Which files are written, how often.
    pub settings: OutputSettings,
    /// ParaView output (at the `.data` interval), if asked for.
    pub vtk: Option<VtkFormat>,
    /// The scene's actions during the run (species changes).
    pub hooks: SceneHooks,
    /// The species' names, by index.
    pub species_names: Vec<String>,
    /// `[track]`: particle ids and steps between records (`NAME.track`, [`crate::TrackOutput`]).
    pub track: Option<(Vec<u64>, u64)>,
}

/// Reads and parses a scene file (see [`parse_scene`]).
pub fn read_scene(path: &Path) -> Result<Scene, IoError> {
    read_scene_with(path, &[])
}

/// Reads and parses a scene file with `--set KEY=VALUE` overrides (see [`parse_scene_with`]).
pub fn read_scene_with(path: &Path, sets: &[String]) -> Result<Scene, IoError> {
    let text = crate::read_text(path)?;
    parse_scene_with(&text, path, sets)
}

/// Parses scene text; `path` names the file in errors. Unknown keys, wrong types and
/// unknown names are errors naming the line, the field and the accepted keys or values.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene, IoError> {
    parse_scene_with(text, path, &[])
}

/// [`parse_scene`] with `--set KEY=VALUE` overrides applied to the text first, in order
/// ([`Override`]): the result is checked exactly as a file saying so; errors in overridden
/// values name the override, errors elsewhere the file's line.
pub fn parse_scene_with(text: &str, path: &Path, sets: &[String]) -> Result<Scene, IoError> {
    // The file's own mistakes first, with their lines.
    let file = deserialize(text, path, text, &[])?;
    if sets.is_empty() {
        return Ok(Scene {
            file,
            path: path.to_path_buf(),
            text: text.to_string(),
            overrides: Vec::new(),
            effective: text.to_string(),
        });
    }
    let malformed = |set: &str, message: String| IoError::Override {
        path: path.to_path_buf(),
        set: set.to_string(),
        field: String::new(),
        message,
    };
    let mut list = Vec::with_capacity(sets.len());
    for s in sets {
        // `Override::parse` names the argument itself: keep only what follows it.
        let o =
            Override::parse(s).map_err(|e| malformed(s, e.trim_start_matches(&format!("--set {s}: ")).to_string()))?;
        list.push(o);
    }
    let changed = overrides::apply(text, &mut list).map_err(|(k, e)| match list.get(k) {
        Some(o) => malformed(&o.text, e),
        None => malformed(sets.join(" ").as_str(), e),
    })?;
    let file = deserialize(&changed, path, text, &list)?;
    Ok(Scene { file, path: path.to_path_buf(), text: text.to_string(), overrides: list, effective: changed })
}

/// Deserialises `parsed` (the file's text `original` with `overrides` applied); an error is
/// placed by [`locate`].
fn deserialize(parsed: &str, path: &Path, original: &str, overrides: &[Override]) -> Result<SceneFile, IoError> {
    toml::from_str::<SceneFile>(parsed).map_err(|e| {
        let field = match e.span() {
            Some(s) => path_at(parsed, s.start, s.end),
            None => FieldPath::root(),
        };
        let message = e.message().trim().replace('\n', " ");
        if overrides.is_empty() {
            let line = e.span().map_or(1, |s| line_of(parsed, s.start));
            return IoError::Format { path: path.to_path_buf(), line, field: field.to_string(), message };
        }
        locate(path, original, overrides, &field, message)
    })
}

/// An error about `field`: naming the override that set it (or one under it), else the line
/// of the field in the file's own text, mentioning an override below it (`species[0].normal`
/// when `species[0].normal.law` was overridden) or beside it (`species[0].normal.stiffness`
/// no longer applies once `species[0].normal.law` changed).
fn locate(path: &Path, text: &str, overrides: &[Override], field: &FieldPath, message: String) -> IoError {
    let starts =
        |long: &FieldPath, short: &FieldPath| long.0.len() >= short.0.len() && long.0[..short.0.len()] == short.0[..];
    if let Some(o) = overrides.iter().rev().find(|o| starts(field, &o.path)) {
        return IoError::Override {
            path: path.to_path_buf(),
            set: o.text.clone(),
            field: format!("{field}: "),
            message,
        };
    }
    // Overrides that can have caused it: below the field (a table whose key was set) or in
    // the same table (a law changed, so that a key of the file no longer applies).
    let parent = FieldPath(field.0[..field.0.len().saturating_sub(1)].to_vec());
    let below: Vec<&str> = overrides
        .iter()
        .filter(|o| starts(&o.path, field) || (!parent.0.is_empty() && starts(&o.path, &parent)))
        .map(|o| o.text.as_str())
        .collect();
    let message = if below.is_empty() { message } else { format!("{message} (with --set {})", below.join(", --set ")) };
    IoError::Format { path: path.to_path_buf(), line: line_of_path(text, field), field: field.to_string(), message }
}

/// A change of a species' linear law at a given time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Change {
    time: f64,
    species: usize,
    stiffness: Option<f64>,
    dissipation: Option<f64>,
}

/// An `[[insertion]]` during the run.
#[derive(Debug, Clone)]
struct RunInsertion {
    boundary: InsertionBoundary,
    during_run: bool,
    until: Option<f64>,
    count: Option<u64>,
}

/// A `[[deletion]]` and its bookkeeping (as the `hopper` driver keeps it).
#[derive(Debug, Clone)]
struct RunDeletion {
    boundary: DeletionBoundary,
    active_from: f64,
    discharge: Option<(Option<f64>, Option<f64>, Option<BulkDensityDef>)>,
    stop_count: Option<u64>,
    stop_idle: Option<f64>,
    activated: bool,
    last_removal: f64,
    bulk_density: f64,
    /// The state at the activation (mass, count, kinetic energy per particle, top).
    opening: Option<OpeningSnapshot>,
}

impl RunDeletion {
    /// Activates the boundary once: measures the bulk density and the opening snapshot (only
    /// the discharge file reads them) and starts the idle clock.
    fn activate(&mut self, sim: &Simulation) {
        if self.activated {
            return;
        }
        self.activated = true;
        if let Some((_, _, Some(b))) = &self.discharge {
            self.bulk_density = core_bulk_density(sim, b.z_min, b.top_margin, b.radius).unwrap_or(f64::NAN);
        }
        if self.discharge.is_some() {
            self.opening = Some(OpeningSnapshot::take(sim));
        }
        self.last_removal = sim.time();
    }
}

/// The `[profile]` during the run.
#[derive(Debug, Clone)]
struct RunProfile {
    acc: mercury_post::ProfileAccumulator,
    from: f64,
    interval: f64,
    next_sample: f64,
}

/// A `[[wall_change]]`.
#[derive(Debug, Clone, Copy)]
struct WallChange {
    time: f64,
    wall: usize,
    normal: DVec3,
    position: f64,
    done: bool,
}

/// The scene's actions during a run. Before each step: every `[[species_change]]` that is
/// due (time >= its time) sets its parameters of the species' linear law; then the
/// `[[insertion]]` boundaries insert what is due, in file order; then the `[[deletion]]`
/// boundaries remove, in file order. After each step: the `[[wall_change]]`s that are due.
/// The run stops early when a deletion's `stop_count` or `stop_idle` is reached.
///
/// Their state (insertion counts, deletion records, the opening snapshot, wall changes done,
/// the profile's sums) is saved in the restart file's section [`SCENE_SECTION`], so a run
/// continued from it (`mercury resume`, `mercury run SCENE --restart`) equals an
/// uninterrupted one.
#[derive(Debug, Clone, Default)]
pub struct SceneHooks {
    changes: Vec<Change>,
    insertions: Vec<RunInsertion>,
    deletions: Vec<RunDeletion>,
    wall_changes: Vec<WallChange>,
    profile: Option<RunProfile>,
    /// The state was read back from a restart file (no approximation on restart).
    restored: bool,
}

/// The restart section holding the scene actions' state.
pub const SCENE_SECTION: &str = "scene.actions";

impl SceneHooks {
    /// One line per species change: `t >= 20: species 0: dissipation 0.25`.
    pub fn describe(&self) -> Vec<String> {
        self.changes
            .iter()
            .map(|c| {
                let mut parts = Vec::new();
                if let Some(k) = c.stiffness {
                    parts.push(format!("stiffness {}", Num(k)));
                }
                if let Some(g) = c.dissipation {
                    parts.push(format!("dissipation {}", Num(g)));
                }
                format!("species change: t >= {}: species {}: {}", Num(c.time), c.species, parts.join(", "))
            })
            .chain(self.insertions.iter().enumerate().map(|(i, b)| {
                format!(
                    "insertion {i}: {} at the start{}",
                    b.boundary.inserted(),
                    if b.during_run {
                        match (b.count, b.until) {
                            (Some(n), Some(u)) => format!(", up to {n} during the run before t = {}", Num(u)),
                            (Some(n), None) => format!(", up to {n} during the run"),
                            (None, Some(u)) => format!(", at its rate during the run before t = {}", Num(u)),
                            (None, None) => ", at its rate during the run".to_string(),
                        }
                    } else {
                        String::new()
                    }
                )
            }))
            .chain(self.deletions.iter().enumerate().map(|(i, d)| {
                let v = |x: DVec3| mercury_fmt::vector(&x.to_array());
                let region = match d.boundary.region() {
                    mercury_core::DeletionRegion::Plane { normal, position } => {
                        format!("particles beyond the plane n . r = {} with n = {}", Num(*position), v(*normal))
                    }
                    mercury_core::DeletionRegion::Box { min, max } => {
                        format!("particles inside the box {} .. {}", v(*min), v(*max))
                    }
                };
                let mut s = format!("deletion {i}: {region} from t = {}", Num(d.active_from));
                if d.discharge.is_some() {
                    s.push_str(", writes NAME.discharge");
                }
                if let Some(n) = d.stop_count {
                    s.push_str(&format!(", stops the run after {n} removed"));
                }
                if let Some(t) = d.stop_idle {
                    s.push_str(&format!(", stops the run after {} without removal", Num(t)));
                }
                s
            }))
            .chain(self.profile.iter().map(|p| {
                format!("profile: from t = {}, every {}, written to NAME.profile", Num(p.from), Num(p.interval))
            }))
            .chain(self.wall_changes.iter().map(|w| {
                format!(
                    "wall change: t = {}: wall {} becomes the plane n . r = {} with n = {}",
                    Num(w.time),
                    w.wall,
                    Num(w.position),
                    mercury_fmt::vector(&w.normal.to_array())
                )
            }))
            .collect()
    }

    /// Writes `NAME.discharge` into `dir` for the deletion boundary that asks for it (as the
    /// `hopper` driver does); returns its path, `None` when no boundary asks.
    pub fn write_discharge(&self, dir: &Path, name: &str) -> Result<Option<PathBuf>, IoError> {
        let Some(d) = self.deletions.iter().find(|d| d.discharge.is_some()) else { return Ok(None) };
        let mut meta = Vec::new();
        if let Some((outlet, radius, bulk)) = &d.discharge {
            if let Some(o) = outlet {
                meta.push(("outlet", *o));
            }
            if let Some(r) = radius {
                meta.push(("radius", *r));
            }
            if bulk.is_some() {
                meta.push(("bulk_density", d.bulk_density));
            }
            let o = d.opening.unwrap_or(OpeningSnapshot::UNKNOWN);
            meta.push(("mass", o.mass));
            meta.push(("count", o.count));
            meta.push(("kinetic_energy", o.kinetic_energy));
            meta.push(("top", o.top));
        }
        let path = dir.join(format!("{name}.discharge"));
        crate::flows::write_discharge(&path, &meta, d.boundary.history())?;
        Ok(Some(path))
    }

    /// Writes `NAME.profile` into `dir` when the scene has a `[profile]` that took samples;
    /// returns its path and the number of samples.
    pub fn write_profile(&self, dir: &Path, name: &str) -> Result<Option<(PathBuf, usize)>, IoError> {
        let Some(p) = &self.profile else { return Ok(None) };
        if p.acc.samples() == 0 {
            return Ok(None);
        }
        let profile = p.acc.finish().map_err(|e| IoError::Format {
            path: dir.join(format!("{name}.profile")),
            line: 0,
            field: "profile".into(),
            message: e.to_string(),
        })?;
        let path = dir.join(format!("{name}.profile"));
        crate::flows::write_profile(&path, &profile)?;
        Ok(Some((path, profile.samples)))
    }

    /// Whether the scene has a `[profile]`.
    pub fn has_profile(&self) -> bool {
        self.profile.is_some()
    }

    /// Whether a deletion boundary writes `NAME.discharge`.
    pub fn has_discharge(&self) -> bool {
        self.deletions.iter().any(|d| d.discharge.is_some())
    }

    /// Drops the `[profile]`: no samples are taken, no `NAME.profile` is written.
    pub fn without_profile(&mut self) {
        self.profile = None;
    }

    /// Drops the deletion boundaries' `discharge`: no bulk density is measured at the
    /// opening, no `NAME.discharge` is written (the boundaries still delete, and their stop
    /// criteria still apply).
    pub fn without_discharge(&mut self) {
        for d in &mut self.deletions {
            d.discharge = None;
        }
    }

    /// Particles inserted and removed by the boundaries so far: (inserted, removed, mass removed).
    pub fn boundary_totals(&self) -> (u64, u64, f64) {
        let inserted = self.insertions.iter().map(|b| b.boundary.inserted()).sum();
        let removed = self.deletions.iter().map(|d| d.boundary.removed_count()).sum();
        let mass = self.deletions.iter().map(|d| d.boundary.removed_mass()).sum();
        (inserted, removed, mass)
    }
}

impl Hooks for SceneHooks {
    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        for c in &self.changes {
            if sim.time() < c.time {
                continue;
            }
            let Some(NormalModel::LinearViscoelastic(l)) = sim.species().get(c.species).map(|s| s.normal) else {
                continue;
            };
            let new = LinearViscoelastic {
                stiffness: c.stiffness.unwrap_or(l.stiffness),
                dissipation: c.dissipation.unwrap_or(l.dissipation),
            };
            if new != l {
                // The values were validated when the scene was built.
                let _ = sim.species_mut().update(c.species, |s| s.normal = NormalModel::LinearViscoelastic(new));
            }
        }
        let t = sim.time();
        for b in &mut self.insertions {
            if b.during_run && !b.boundary.is_done() && b.until.is_none_or(|u| t < u) {
                // Only an invalid species can fail, and the species was checked.
                let _ = b.boundary.insert(sim);
            }
        }
        for d in &mut self.deletions {
            if t < d.active_from {
                continue;
            }
            // Activated (and measured) by `custom_output` at the start of this step; a hook
            // driven without the solve loop activates here.
            d.activate(sim);
            if d.boundary.apply(sim) > 0 {
                d.last_removal = t;
            }
        }
    }

    /// Samples the profile and measures a deletion's opening at the start of a step, where
    /// positions, velocities and contact forces are all those of time t (`actions_after_time_step`
    /// runs before the final half kick and `actions_before_time_step` after the drift: there
    /// the velocities are half a step behind the positions).
    fn custom_output(&mut self, sim: &Simulation) {
        let t = sim.time();
        if let Some(p) = &mut self.profile
            && t + 0.5 * sim.time_step() >= p.next_sample.max(p.from)
        {
            p.next_sample = t.max(p.from) + p.interval;
            p.acc.add(sim);
        }
        for d in &mut self.deletions {
            if t >= d.active_from {
                d.activate(sim);
            }
        }
    }

    fn actions_after_time_step(&mut self, sim: &mut Simulation) {
        for w in &mut self.wall_changes {
            if !w.done && sim.time() + sim.time_step() > w.time {
                if let Some(wall) = sim.walls_mut().get_mut(w.wall) {
                    // Validated when the scene was built.
                    let _ = wall.set_infinite(w.normal, w.position);
                }
                w.done = true;
            }
        }
    }

    fn save_state(&self, _sim: &Simulation, state: &mut mercury_core::HookState) {
        let mut w = StateWriter::new();
        for (i, b) in self.insertions.iter().enumerate() {
            w.u64(&format!("insertion{i}_inserted"), b.boundary.inserted());
        }
        for (i, d) in self.deletions.iter().enumerate() {
            let k = format!("deletion{i}");
            w.bool(&format!("{k}_activated"), d.activated)
                .f64(&format!("{k}_last_removal"), d.last_removal)
                .f64(&format!("{k}_bulk_density"), d.bulk_density)
                .bool(&format!("{k}_discharge"), d.discharge.is_some());
            save_opening(&mut w, &format!("{k}_opening"), d.opening);
            save_deletion(&mut w, &k, &d.boundary);
        }
        for (i, c) in self.wall_changes.iter().enumerate() {
            w.bool(&format!("wall_change{i}_done"), c.done);
        }
        match &self.profile {
            Some(p) => {
                w.f64("profile_next_sample", p.next_sample);
                save_profile_sums(&mut w, "profile", &p.acc);
            }
            None => {
                w.words("profile", &["off"]);
            }
        }
        state.set(SCENE_SECTION, w.into_lines());
    }

    fn restore_state(&mut self, sim: &mut Simulation) -> Result<(), mercury_core::BoxError> {
        let Some(r) = StateReader::open(sim.hook_state(), SCENE_SECTION) else { return Ok(()) };
        let n_ins = (0..).take_while(|i| r.has(&format!("insertion{i}_inserted"))).count();
        let n_del = (0..).take_while(|i| r.has(&format!("deletion{i}_activated"))).count();
        let n_wall = (0..).take_while(|i| r.has(&format!("wall_change{i}_done"))).count();
        for (what, found, have) in [
            ("insertion", n_ins, self.insertions.len()),
            ("deletion", n_del, self.deletions.len()),
            ("wall_change", n_wall, self.wall_changes.len()),
        ] {
            if found != have {
                return Err(Box::new(r.error(
                    None,
                    what,
                    format!("the restart holds the state of {found} [[{what}]] tables, the scene has {have}"),
                )));
            }
        }
        for (i, b) in self.insertions.iter_mut().enumerate() {
            b.boundary = b.boundary.clone().with_inserted(r.u64(&format!("insertion{i}_inserted"))?);
        }
        for (i, d) in self.deletions.iter_mut().enumerate() {
            let k = format!("deletion{i}");
            d.activated = r.bool(&format!("{k}_activated"))?;
            d.last_removal = r.f64(&format!("{k}_last_removal"))?;
            d.bulk_density = r.f64(&format!("{k}_bulk_density"))?;
            if !r.bool(&format!("{k}_discharge"))? {
                d.discharge = None;
            }
            d.opening = load_opening(&r, &format!("{k}_opening"))?;
            d.boundary = load_deletion(&r, &k, d.boundary.clone())?;
        }
        for (i, c) in self.wall_changes.iter_mut().enumerate() {
            c.done = r.bool(&format!("wall_change{i}_done"))?;
        }
        if r.words("profile").is_ok_and(|w| w == ["off"]) {
            self.profile = None;
        } else if let Some(p) = &mut self.profile {
            p.next_sample = r.f64("profile_next_sample")?;
            p.acc = load_profile_sums(&r, "profile", p.acc.clone())?;
        } else {
            return Err(Box::new(r.error(
                None,
                "profile_next_sample",
                "the restart holds a profile, the scene has none",
            )));
        }
        self.restored = true;
        Ok(())
    }

    fn actions_on_restart(&mut self, sim: &mut Simulation) {
        if self.restored {
            return;
        }
        // A restart without the scene's state (an older mercury's): as the `hopper` driver,
        // an insertion with a count is complete, one with a rate only
        // goes on from the particles in the restart; a deletion already active has lost the
        // bulk density and mass measured at its start, and counts idle time from the restart.
        let n = sim.particles().len() as u64;
        let t = sim.time();
        for b in &mut self.insertions {
            b.boundary = b.boundary.clone().with_inserted(b.count.map_or(n, |c| c.max(n)));
        }
        for d in &mut self.deletions {
            if t >= d.active_from {
                d.activated = true;
                d.bulk_density = f64::NAN;
                d.opening = None;
                d.last_removal = t;
            }
        }
        for w in &mut self.wall_changes {
            w.done = t >= w.time;
        }
    }

    fn continue_solve(&mut self, sim: &Simulation) -> bool {
        let t = sim.time();
        !self.deletions.iter().any(|d| {
            let left = d.stop_count.is_some_and(|n| d.boundary.removed_count() >= n);
            let jammed = d.stop_idle.is_some_and(|idle| t > d.active_from + idle && t - d.last_removal > idle);
            left || jammed
        })
    }
}

/// Error construction for one file.
struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
    overrides: &'a [Override],
}

type R<T> = Result<T, IoError>;

impl Ctx<'_> {
    fn err(&self, field: &FieldPath, message: impl Into<String>) -> IoError {
        locate(self.path, self.text, self.overrides, field, message.into())
    }

    fn positive(&self, f: &FieldPath, x: f64) -> R<f64> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(f, format!("expected a finite number > 0, got {x}")))
        }
    }

    fn non_negative(&self, f: &FieldPath, x: f64) -> R<f64> {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(f, format!("expected a finite number >= 0, got {x}")))
        }
    }

    fn finite(&self, f: &FieldPath, x: f64) -> R<f64> {
        if x.is_finite() { Ok(x) } else { Err(self.err(f, format!("expected a finite number, got {x}"))) }
    }

    fn restitution(&self, f: &FieldPath, e: f64) -> R<f64> {
        if e > 0.0 && e <= 1.0 { Ok(e) } else { Err(self.err(f, format!("expected a number in (0, 1], got {e}"))) }
    }

    fn vector(&self, f: &FieldPath, v: Vector) -> R<DVec3> {
        if v.0.is_finite() {
            Ok(v.0)
        } else {
            Err(self.err(f, format!("expected finite components, got [{}, {}, {}]", v.0.x, v.0.y, v.0.z)))
        }
    }

    fn nonzero(&self, f: &FieldPath, v: Vector) -> R<DVec3> {
        let v = self.vector(f, v)?;
        if v == DVec3::ZERO { Err(self.err(f, "expected a non-zero vector, got [0, 0, 0]")) } else { Ok(v) }
    }

    fn save_count(&self, f: &FieldPath, n: u64) -> R<u64> {
        if n >= 1 { Ok(n) } else { Err(self.err(f, "expected a whole number >= 1, got 0")) }
    }

    /// Refuses parameters that `law` does not take; `takes` describes what it does take.
    fn only(&self, base: &FieldPath, given: &[(&str, bool)], allowed: &[&str], what: &str, takes: &str) -> R<()> {
        for (name, set) in given {
            if *set && !allowed.contains(name) {
                return Err(self.err(&base.key(name), format!("does not apply to {what}, which takes {takes}")));
            }
        }
        Ok(())
    }

    fn required(&self, base: &FieldPath, name: &str, v: Option<f64>, what: &str, takes: &str) -> R<f64> {
        v.ok_or_else(|| self.err(base, format!("{what} needs `{name}` (it takes {takes})")))
    }

    fn geometry(&self, base: &FieldPath, keys: &[&str], e: GeometryError) -> IoError {
        let field = match &e {
            GeometryError::NotFinite { field, .. }
            | GeometryError::ZeroVector { field, .. }
            | GeometryError::Invalid { field, .. } => field.clone(),
        };
        let key = field.split('[').next().unwrap_or("");
        let f = if keys.contains(&key) { base.key(key) } else { base.clone() };
        self.err(&f, e.to_string())
    }
}

impl Scene {
    /// The file this scene was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The `--set` overrides applied, in order.
    pub fn overrides(&self) -> &[Override] {
        &self.overrides
    }

    /// The line of a field (for messages about it).
    pub fn line_of(&self, field: &FieldPath) -> Option<usize> {
        span_of(&self.text, field).map(|s| line_of(&self.text, s.start))
    }

    /// Validates the scene and builds the simulation.
    pub fn build(&self) -> Result<BuiltScene, IoError> {
        self.builder(None).build()
    }

    /// [`Self::build`], reporting the progress of long fills: `progress(field, placed,
    /// total)` (`lattice[0]`, `random_fill[1]`, ...) every 16384 particles and at the end
    /// of each fill.
    pub fn build_with(&self, progress: &mut dyn FnMut(&str, u64, u64)) -> Result<BuiltScene, IoError> {
        self.builder(Some(progress)).build()
    }

    fn builder<'a>(&'a self, progress: Option<&'a mut FillProgress<'a>>) -> Builder<'a> {
        Builder {
            cx: Ctx { path: &self.path, text: &self.text, overrides: &self.overrides },
            f: &self.file,
            names: HashMap::new(),
            progress: std::cell::RefCell::new(progress),
        }
    }

    /// The scene's actions for `sim`, a simulation read from a restart file of this scene
    /// (no particle is placed: the restart holds them; insertions during the run are
    /// announced to its time-step analysis), with the scene's ParaView setting. Their state
    /// at the restart point comes from the restart's sections ([`SceneHooks`]'
    /// `restore_state`, called by `solve`).
    pub fn hooks_for_restart(&self, sim: &mut Simulation) -> Result<(SceneHooks, Option<VtkFormat>), IoError> {
        let mut b = self.builder(None);
        for (i, sp) in self.file.species.iter().enumerate() {
            b.names.insert(sp.name.as_str(), i);
        }
        if sim.species().len() != self.file.species.len() {
            return Err(b.cx.err(
                &FieldPath::root().key("species"),
                format!(
                    "the scene has {} species, the restart file {}: it was not written by this scene",
                    self.file.species.len(),
                    sim.species().len()
                ),
            ));
        }
        let hooks = b.hooks(sim, false)?;
        let (_, vtk) = b.output()?;
        Ok((hooks, vtk))
    }

    /// The scene's settings and species, without walls or particles: what the memory guard
    /// needs to estimate the contacts' state for the scene's laws before anything is placed.
    pub fn settings_and_species(&self) -> Result<Simulation, IoError> {
        self.builder(None).base()
    }

    /// The scene's text as run: the file's, with the `--set` overrides applied (what a
    /// restart stores, so that `mercury resume` rebuilds the same actions). Not the field
    /// `text`, which is the file's own text (for error lines).
    #[allow(clippy::misnamed_getters)]
    pub fn text(&self) -> &str {
        &self.effective
    }

    /// About how many particles the scene will hold (for the memory guard, before any is
    /// created): the single particles, each lattice's points (or its `limit`), each fill's
    /// `count` (row and ring fills place whole rows: a tenth more), a rough base's random
    /// monolayer (55 % of its area covered by disks of its radius) and each insertion's
    /// `count` (or its `rate` over the run).
    pub fn planned_particles(&self) -> u64 {
        let f = &self.file;
        let mut n = f.particle.len() as u64;
        for l in &f.lattice {
            let total = l.counts.iter().try_fold(1u64, |a, &c| a.checked_mul(c)).unwrap_or(u64::MAX);
            n = n.saturating_add(l.limit.unwrap_or(u64::MAX).min(total));
        }
        for r in &f.random_fill {
            n = n.saturating_add(r.count);
        }
        for c in f.row_fill.iter().map(|r| r.count).chain(f.ring_fill.iter().map(|r| r.count)) {
            n = n.saturating_add(c.saturating_add(c / 10 + 100));
        }
        for b in &f.rough_base {
            let area = ((b.max[0] - b.min[0]) * (b.max[1] - b.min[1])).abs();
            let disks = 0.55 * area / (std::f64::consts::PI * b.radius * b.radius);
            n = n.saturating_add(if disks.is_finite() { disks.ceil() as u64 } else { 0 });
        }
        for i in &f.insertion {
            let by_rate = i.rate.map(|rate| {
                let t = (f.tmax - i.start.unwrap_or(0.0)).max(0.0);
                let k = (rate * t).ceil() + 1.0;
                if k.is_finite() { k as u64 } else { u64::MAX }
            });
            let k = match (i.count, by_rate) {
                (Some(c), Some(r)) => c.min(r),
                (Some(c), None) => c,
                (None, Some(r)) => r,
                (None, None) => 0,
            };
            n = n.saturating_add(k);
        }
        n
    }

    /// The top-level tables and keys in which this scene differs from `other`, ignoring
    /// `tmax` (which a continued run may change), comments and layout: empty when they
    /// describe the same run.
    pub fn differences(&self, other: &Scene) -> Vec<String> {
        let table = |s: &Scene| s.effective.parse::<toml::Table>().unwrap_or_default();
        let (a, b) = (table(self), table(other));
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).filter(|k| k.as_str() != "tmax").collect();
        keys.sort();
        keys.dedup();
        keys.into_iter().filter(|k| a.get(*k) != b.get(*k)).cloned().collect()
    }
}

/// The law tables of a species or a pair.
#[derive(Clone, Copy)]
struct Laws<'a> {
    normal: Option<&'a NormalDef>,
    friction: Option<&'a FrictionDef>,
    rolling: Option<&'a SpinDef>,
    torsion: Option<&'a SpinDef>,
    adhesion: Option<&'a AdhesionDef>,
}

/// What a `[[pair]]` table starts from: the mixed law of its two species (MercuryDPM's
/// harmonic means), part by part; a part whose laws are of different kinds has no mix
/// (`Err((kind_a, kind_b))`).
struct MixedParts {
    /// The species' names, for messages.
    names: (String, String),
    normal: Result<NormalModel, (&'static str, &'static str)>,
    tangential: Result<TangentialModel, (&'static str, &'static str)>,
    rolling: Option<RollingFriction>,
    torsion: Option<TorsionFriction>,
    adhesion: Result<AdhesionModel, (&'static str, &'static str)>,
}

impl MixedParts {
    fn new(a: &Species, b: &Species, names: (String, String)) -> Self {
        // Rolling and torsion mix whatever the sliding parts are.
        let spin = |f: &FrictionModel| FrictionModel { tangential: TangentialModel::None, ..*f };
        let spin = spin(&a.friction).mix(&spin(&b.friction)).unwrap_or_default();
        Self {
            names,
            normal: a.normal.mix(&b.normal),
            tangential: a.friction.mix(&b.friction).map(|f| f.tangential),
            rolling: spin.rolling,
            torsion: spin.torsion,
            adhesion: a.adhesion.mix(&b.adhesion),
        }
    }
}

/// The scene-file name of a normal law.
fn normal_law_of(m: &NormalModel) -> NormalLaw {
    match m {
        NormalModel::LinearViscoelastic(_) => NormalLaw::Linear,
        NormalModel::HertzianViscoelastic(_) => NormalLaw::Hertz,
        NormalModel::LinearPlasticViscoelastic(l) if l.constant_unloading_stiffness => NormalLaw::WaltonBraun,
        NormalModel::LinearPlasticViscoelastic(_) => NormalLaw::LinearPlastic,
    }
}

/// The particles of a random fill and those before it, by cell, for the overlap test: the
/// cells of the domain and one layer around it in a flat array (a linked list per cell),
/// any other cell hashed. Cells are `h` wide (at least the largest diameter), wider when the
/// domain would need more than about 4 cells per particle; a candidate is tested against the
/// particles of its cell and the adjacent ones, which hold every particle it can touch.
struct FillGrid {
    origin: DVec3,
    h: f64,
    n: [i64; 3],
    head: Vec<u32>,
    next: Vec<u32>,
    outside: HashMap<[i64; 3], Vec<u32>>,
}

impl FillGrid {
    const NONE: u32 = u32::MAX;

    fn new(origin: DVec3, max: DVec3, h: f64, particles: usize) -> Self {
        let budget = 4 * particles as u64 + (1 << 20);
        let mut h = h;
        let cells = |h: f64| -> [i64; 3] {
            // Cells -1 ..= floor(extent / h) + 1 along each axis.
            let e = (max - origin) / h;
            [e.x, e.y, e.z].map(|x| if x.is_finite() { x.floor().clamp(0.0, 1e9) as i64 + 3 } else { 1 << 40 })
        };
        while cells(h).iter().try_fold(1u64, |a, &c| a.checked_mul(c as u64)).is_none_or(|t| t > budget) {
            h *= 1.25;
        }
        let n = cells(h);
        Self {
            origin,
            h,
            n,
            head: vec![Self::NONE; (n[0] * n[1] * n[2]) as usize],
            next: Vec::with_capacity(particles),
            outside: HashMap::new(),
        }
    }

    fn key(&self, x: DVec3) -> [i64; 3] {
        let c = (x - self.origin) / self.h;
        [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64]
    }

    fn slot(&self, c: [i64; 3]) -> Option<usize> {
        let i = [c[0] + 1, c[1] + 1, c[2] + 1];
        (0..3).all(|a| (0..self.n[a]).contains(&i[a])).then(|| ((i[0] * self.n[1] + i[1]) * self.n[2] + i[2]) as usize)
    }

    /// Adds particle `j` (the next index) at `x`.
    fn add(&mut self, x: DVec3, j: u32) {
        let c = self.key(x);
        match self.slot(c) {
            Some(s) => {
                self.next.push(self.head[s]);
                self.head[s] = j;
            }
            None => {
                self.next.push(Self::NONE);
                self.outside.entry(c).or_default().push(j);
            }
        }
    }

    /// Whether `hit` holds for a particle in the cell of `y` or an adjacent one (in z only
    /// with `three`).
    fn any_near(&self, y: DVec3, three: bool, hit: impl Fn(u32) -> bool) -> bool {
        let c = self.key(y);
        let dz = if three { -1..=1 } else { 0..=0 };
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dzz in dz.clone() {
                    let k = [c[0] + dx, c[1] + dy, c[2] + dzz];
                    match self.slot(k) {
                        Some(s) => {
                            let mut j = self.head[s];
                            while j != Self::NONE {
                                if hit(j) {
                                    return true;
                                }
                                j = self.next[j as usize];
                            }
                        }
                        None if !self.outside.is_empty()
                            && self.outside.get(&k).is_some_and(|l| l.iter().any(|&j| hit(j))) =>
                        {
                            return true;
                        }
                        None => {}
                    }
                }
            }
        }
        false
    }
}

/// A fill's progress report: `(field, placed, total)`.
type FillProgress<'a> = dyn FnMut(&str, u64, u64) + 'a;

struct Builder<'a> {
    cx: Ctx<'a>,
    f: &'a SceneFile,
    names: HashMap<&'a str, usize>,
    progress: std::cell::RefCell<Option<&'a mut FillProgress<'a>>>,
}

const LINEAR_TAKES: &str = "`stiffness` and `dissipation` (default 0), or `collision_time`, `restitution` and `radius` \
                            or `reduced_mass`";
const HERTZ_TAKES: &str = "`youngs_modulus`, `poisson_ratio` and `restitution`";
const PLASTIC_TAKES: &str = "`loading_stiffness`, `unloading_stiffness`, `cohesion_stiffness` (default 0), \
                             `max_penetration` and `dissipation` (default 0)";

impl<'a> Builder<'a> {
    fn root(&self) -> FieldPath {
        FieldPath::root()
    }

    /// Reports `done` of `total` particles placed by the fill at `p`, every 16384 and at the
    /// end.
    fn tick(&self, p: &FieldPath, done: u64, total: u64) {
        if (done.is_multiple_of(1 << 14) || done == total)
            && let Some(f) = self.progress.borrow_mut().as_mut()
        {
            f(&p.to_string(), done, total);
        }
    }

    fn dim(&self, f: &FieldPath, d: u8) -> R<Dimension> {
        Dimension::from_u8(d).ok_or_else(|| self.cx.err(f, format!("expected 2 or 3, got {d}")))
    }

    fn build(mut self) -> R<BuiltScene> {
        let sim = self.base()?;
        let f = self.f;
        let root = self.root();
        self.rest(sim, f, &root)
    }

    /// The simulation's settings and species (no wall, no particle).
    fn base(&mut self) -> R<Simulation> {
        let f = self.f;
        let root = self.root();
        let cx = &self.cx;
        let name_ok = !f.name.is_empty() && f.name.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
        if !name_ok {
            return Err(cx.err(
                &root.key("name"),
                format!("expected a non-empty file name of letters, digits, '_', '-' and '.', got '{}'", f.name),
            ));
        }
        let mut sim = Simulation::new(f.name.clone());
        let dim = self.dim(&root.key("dimension"), f.dimension)?;
        sim.set_dimension(dim);
        if let Some(pd) = f.particle_dimension {
            sim.set_particle_dimension(self.dim(&root.key("particle_dimension"), pd)?);
        }
        self.domain(&mut sim)?;
        let cx = &self.cx;
        if let Some(g) = f.gravity {
            let gp = root.key("gravity");
            let g = match g {
                GravityDef::Vector(v) => cx.vector(&gp, v)?,
                GravityDef::Tilted(t) => {
                    let m = cx.non_negative(&gp.key("magnitude"), t.magnitude)?;
                    if !(t.tilt.is_finite() && (0.0..=90.0).contains(&t.tilt)) {
                        return Err(
                            cx.err(&gp.key("tilt"), format!("expected an angle in [0, 90] degrees, got {}", t.tilt))
                        );
                    }
                    let theta = t.tilt.to_radians();
                    // Multiplied component by component: magnitude 1 gives (sin, 0, -cos) exactly.
                    DVec3::new(m * theta.sin(), 0.0, -(m * theta.cos()))
                }
            };
            if sim.dimension() == Dimension::Two && g.z != 0.0 {
                return Err(cx.err(&gp, format!("z component {}: {IN_PLANE}", g.z)));
            }
            sim.set_gravity(g).map_err(|e| cx.err(&gp, e.to_string()))?;
        }
        if let Some(e) = f.escape {
            sim.set_escape_policy(match e {
                EscapeName::Error => EscapePolicy::Error,
                EscapeName::Delete => EscapePolicy::Delete,
                EscapeName::Ignore => EscapePolicy::Ignore,
            });
        }
        match f.time_step {
            TimeStepDef::Value(dt) => {
                let dt = cx.positive(&root.key("time_step"), dt)?;
                sim.set_time_step(dt).map_err(|e| cx.err(&root.key("time_step"), e.to_string()))?;
            }
            TimeStepDef::Auto => sim.set_time_step_auto(),
        }
        let tmax = cx.non_negative(&root.key("tmax"), f.tmax)?;
        sim.set_time_max(tmax).map_err(|e| cx.err(&root.key("tmax"), e.to_string()))?;
        sim.set_integrator(match f.integrator.unwrap_or(IntegratorName::VelocityVerlet) {
            IntegratorName::VelocityVerlet => Integrator::VelocityVerlet,
            IntegratorName::VelocityVerletHalfStep => Integrator::VelocityVerletHalfStep,
            IntegratorName::SymplecticEuler => Integrator::SymplecticEuler,
            IntegratorName::ForestRuth => Integrator::ForestRuth,
        });
        if let Some(s) = f.seed {
            sim.seed_rng(s);
        }
        let pdim = sim.particle_dimension();
        for (i, s) in f.species.iter().enumerate() {
            let p = root.key("species").index(i);
            if self.names.insert(s.name.as_str(), i).is_some() {
                return Err(self.cx.err(&p.key("name"), format!("species \"{}\" is defined twice", s.name)));
            }
            let density = self.cx.positive(&p.key("density"), s.density)?;
            let calibrate = |r: f64| {
                let m = particle_mass(density, r, pdim);
                reduced_mass(m, m)
            };
            let laws = Laws {
                normal: Some(&s.normal),
                friction: s.friction.as_ref(),
                rolling: s.rolling.as_ref(),
                torsion: s.torsion.as_ref(),
                adhesion: s.adhesion.as_ref(),
            };
            let species = self.species(&p, density, laws, &calibrate)?;
            let index = sim.add_species(species);
            if let (Some(NormalLaw::Hertz), Some(nu)) = (s.normal.law, s.normal.poisson_ratio) {
                // The material's own Rayleigh time (the species keeps E* only).
                sim.set_poisson_ratio(index, nu)
                    .map_err(|e| self.cx.err(&p.key("normal").key("poisson_ratio"), e.to_string()))?;
            }
        }
        let mut pairs_set: HashMap<(usize, usize), usize> = HashMap::new();
        for (i, d) in f.pair.iter().enumerate() {
            let p = root.key("pair").index(i);
            let a = self.species_index(&p.key("species"), Some(&d.species[0]))?;
            let b = self.species_index(&p.key("species"), Some(&d.species[1]))?;
            if let Some(first) = pairs_set.insert((a.min(b), a.max(b)), i) {
                return Err(self.cx.err(
                    &p.key("species"),
                    format!("the pair \"{}\" - \"{}\" is already set by pair[{first}]", d.species[0], d.species[1]),
                ));
            }
            let (da, db) = (f.species[a].density, f.species[b].density);
            let calibrate = |r: f64| reduced_mass(particle_mass(da, r, pdim), particle_mass(db, r, pdim));
            let laws = Laws {
                normal: d.normal.as_ref(),
                friction: d.friction.as_ref(),
                rolling: d.rolling.as_ref(),
                torsion: d.torsion.as_ref(),
                adhesion: d.adhesion.as_ref(),
            };
            let (Some(sa), Some(sb)) = (sim.species().get(a), sim.species().get(b)) else {
                return Err(self.cx.err(&p.key("species"), "species index out of range"));
            };
            let mixed = MixedParts::new(sa, sb, (d.species[0].clone(), d.species[1].clone()));
            // Starts from the mixed law and changes what the table names.
            let law = self.law_parts(&p, laws, Some(&mixed), &calibrate)?;
            sim.species_mut().set_mixed(a, b, law).map_err(|e| self.cx.err(&p, e.to_string()))?;
        }
        if let Err(e) = sim.species().check() {
            let message = match e {
                mercury_core::contact::ContactError::Unmixable { a, b, part, law_a, law_b } => {
                    let name = |i: usize| f.species.get(i).map_or("?", |s| s.name.as_str());
                    format!(
                        "species \"{}\" and \"{}\" have {part} laws of different kinds ({law_a} vs {law_b}): add a \
                         [[pair]] table with species = [\"{}\", \"{}\"] and their law",
                        name(a),
                        name(b),
                        name(a),
                        name(b)
                    )
                }
                e => e.to_string(),
            };
            return Err(self.cx.err(&root.key("species"), message));
        }
        Ok(sim)
    }

    /// Walls, particles and the scene's actions, after [`Self::base`].
    fn rest(&mut self, mut sim: Simulation, f: &'a SceneFile, root: &FieldPath) -> R<BuiltScene> {
        for (i, w) in f.wall.iter().enumerate() {
            let p = root.key("wall").index(i);
            let wall = self.wall(&p, w)?;
            sim.add_wall(wall).map_err(|e| self.cx.err(&p, e.to_string()))?;
        }
        for (i, d) in f.particle.iter().enumerate() {
            let p = root.key("particle").index(i);
            let particle = self.particle(&p, d)?;
            self.inside(&sim, &p.key("position"), particle.position)?;
            self.in_plane(&sim, &p, &particle)?;
            sim.add_particle(particle).map_err(|e| self.cx.err(&p, e.to_string()))?;
        }
        for (i, d) in f.lattice.iter().enumerate() {
            self.lattice(&mut sim, &root.key("lattice").index(i), d)?;
        }
        for (i, d) in f.random_fill.iter().enumerate() {
            self.random_fill(&mut sim, &root.key("random_fill").index(i), d)?;
        }
        for (i, d) in f.row_fill.iter().enumerate() {
            self.row_fill(&mut sim, &root.key("row_fill").index(i), d)?;
        }
        for (i, d) in f.ring_fill.iter().enumerate() {
            self.ring_fill(&mut sim, &root.key("ring_fill").index(i), d)?;
        }
        for (i, d) in f.rough_base.iter().enumerate() {
            self.rough_base(&mut sim, &root.key("rough_base").index(i), d)?;
        }
        let hooks = self.hooks(&mut sim, true)?;
        let (settings, vtk) = self.output()?;
        let species_names = f.species.iter().map(|s| s.name.clone()).collect();
        let track = match &f.track {
            Some(t) => Some(self.track(&sim, &root.key("track"), t, settings.data.save_count)?),
            None => None,
        };
        Ok(BuiltScene { sim, settings, vtk, hooks, species_names, track })
    }

    /// The scene's actions during the run (insertions, deletions, wall and species changes,
    /// the profile), for `sim`: the scene's own simulation (`fresh`: insertions place their
    /// particles at the start), or one read from a restart file of this scene.
    fn hooks(&self, sim: &mut Simulation, fresh: bool) -> R<SceneHooks> {
        let f = self.f;
        let root = self.root();
        let mut insertions = Vec::new();
        for (i, d) in f.insertion.iter().enumerate() {
            insertions.push(self.insertion(sim, &root.key("insertion").index(i), d, fresh)?);
        }
        let mut deletions = Vec::new();
        for (i, d) in f.deletion.iter().enumerate() {
            let p = root.key("deletion").index(i);
            if d.discharge.is_some() && deletions.iter().any(|d: &RunDeletion| d.discharge.is_some()) {
                return Err(self.cx.err(&p.key("discharge"), "only one deletion boundary can write NAME.discharge"));
            }
            deletions.push(self.deletion(&p, d)?);
        }
        let mut wall_changes = Vec::new();
        for (i, c) in f.wall_change.iter().enumerate() {
            let p = root.key("wall_change").index(i);
            let cx = &self.cx;
            let time = cx.finite(&p.key("time"), c.time)?;
            if c.wall >= sim.walls().len() {
                return Err(cx.err(
                    &p.key("wall"),
                    format!(
                        "expected a wall index in 0..{} (the [[wall]] tables in order), got {}",
                        sim.walls().len(),
                        c.wall
                    ),
                ));
            }
            let normal = cx.nonzero(&p.key("normal"), c.normal)?;
            let position = cx.finite(&p.key("position"), c.position)?;
            InfiniteWall::new(normal, position).map_err(|e| cx.err(&p, e.to_string()))?;
            wall_changes.push(WallChange { time, wall: c.wall, normal, position, done: false });
        }
        let mut changes = Vec::new();
        for (i, c) in f.species_change.iter().enumerate() {
            changes.push(self.change(&root.key("species_change").index(i), c, sim)?);
        }
        changes.sort_by(|a, b| a.time.total_cmp(&b.time));
        let profile = match &f.profile {
            Some(d) => Some(self.profile(sim, &root.key("profile"), d)?),
            None => None,
        };
        Ok(SceneHooks { changes, insertions, deletions, wall_changes, profile, restored: false })
    }

    fn domain(&self, sim: &mut Simulation) -> R<()> {
        let (cx, d) = (&self.cx, &self.f.domain);
        let p = self.root().key("domain");
        let min = cx.vector(&p.key("min"), d.min)?;
        let max = cx.vector(&p.key("max"), d.max)?;
        for a in 0..3 {
            let flat_ok = a == 2 && sim.dimension() == Dimension::Two;
            if max[a] < min[a] || (max[a] == min[a] && !flat_ok) {
                return Err(cx.err(
                    &p.key("max"),
                    format!(
                        "{} range [{}, {}]: expected max > min{}",
                        ["x", "y", "z"][a],
                        min[a],
                        max[a],
                        if a == 2 { " (in 3D; 2D scenes may have max = min in z)" } else { "" }
                    ),
                ));
            }
        }
        sim.set_domain(min, max).map_err(|e| cx.err(&p, e.to_string()))?;
        if let Some(axes) = &d.periodic {
            let mut on = [false; 3];
            for a in axes {
                on[match a {
                    Axis::X => 0,
                    Axis::Y => 1,
                    Axis::Z => 2,
                }] = true;
            }
            if on[2] && sim.dimension() == Dimension::Two {
                return Err(cx.err(&p.key("periodic"), "a 2D scene can be periodic in \"x\" and \"y\" only"));
            }
            sim.set_periodic(on).map_err(|e| cx.err(&p.key("periodic"), e.to_string()))?;
        }
        if let Some(v) = d.lees_edwards_velocity {
            let f = p.key("lees_edwards_velocity");
            cx.finite(&f, v)?;
            sim.set_lees_edwards(v).map_err(|e| cx.err(&f, e.to_string()))?;
        }
        Ok(())
    }

    /// The laws of a species; `calibrate` gives the reduced mass of a calibration pair of
    /// particles of the given radius.
    fn species(&self, p: &FieldPath, density: f64, s: Laws<'_>, calibrate: &dyn Fn(f64) -> f64) -> R<Species> {
        let law = self.law_parts(p, s, None, calibrate)?;
        let species = Species::new(density, law.normal).map_err(|e| self.cx.err(&p.key("normal"), e.to_string()))?;
        Ok(species.with_friction(law.friction).with_adhesion(law.adhesion))
    }

    /// The law of a species (`base` None: every part as given, `normal` required) or of a
    /// `[[pair]]` table (`base`: the mixed law of its two species, which every part not
    /// given keeps and every part given without `law`, or with the mixed part's own law,
    /// changes only in the keys it lists).
    fn law_parts(
        &self,
        p: &FieldPath,
        s: Laws<'_>,
        base: Option<&MixedParts>,
        calibrate: &dyn Fn(f64) -> f64,
    ) -> R<PairLaw> {
        let normal = self.normal_law(p, s.normal, base, calibrate)?;
        let tangential = self.tangential_law(p, s.friction, base, s.normal, &normal)?;
        // Rolling and torsion as [k, gamma, mu, mu_s] (one code path for both).
        let rolling_base = base.map(|b| {
            b.rolling.map(|r| [r.stiffness, r.dissipation, r.friction_coefficient, r.friction_coefficient_static])
        });
        let torsion_base = base.map(|b| {
            b.torsion.map(|t| [t.stiffness, t.dissipation, t.friction_coefficient, t.friction_coefficient_static])
        });
        let rolling = self.spin_law(p, "rolling", s.rolling, rolling_base)?.map(|[k, g, mu, mu_s]| RollingFriction {
            stiffness: k,
            dissipation: g,
            friction_coefficient: mu,
            friction_coefficient_static: mu_s,
        });
        let torsion = self.spin_law(p, "torsion", s.torsion, torsion_base)?.map(|[k, g, mu, mu_s]| TorsionFriction {
            stiffness: k,
            dissipation: g,
            friction_coefficient: mu,
            friction_coefficient_static: mu_s,
        });
        let adhesion = self.adhesion_law(p, s.adhesion, base)?;
        let mut friction = FrictionModel { tangential, rolling, torsion };
        if base.is_some() {
            // In a pair table `coefficient = 0` removes the part, as mixing with a species
            // without it does.
            let off = |mu_s: f64| mu_s <= 0.0;
            friction.rolling = friction.rolling.filter(|r| !off(r.friction_coefficient_static));
            friction.torsion = friction.torsion.filter(|t| !off(t.friction_coefficient_static));
            friction.tangential = match friction.tangential {
                TangentialModel::Sliding(s) if off(s.friction_coefficient_static) => TangentialModel::None,
                TangentialModel::Mindlin(m) if off(m.friction_coefficient_static) => TangentialModel::None,
                t => t,
            };
        }
        Ok(PairLaw { normal, friction, adhesion })
    }

    /// The error for a part a `[[pair]]` table must give because its species' laws of that
    /// part are of different kinds.
    fn unmixed(&self, f: &FieldPath, base: &MixedParts, part: &str, kinds: (&str, &str), key: &str) -> IoError {
        self.cx.err(
            f,
            format!(
                "species \"{}\" and \"{}\" have {part} laws of different kinds ({} vs {}), which do not mix: give \
                 `{key}` with its `law` and parameters",
                base.names.0, base.names.1, kinds.0, kinds.1
            ),
        )
    }

    fn normal_law(
        &self,
        p: &FieldPath,
        n: Option<&NormalDef>,
        base: Option<&MixedParts>,
        calibrate: &dyn Fn(f64) -> f64,
    ) -> R<NormalModel> {
        let cx = &self.cx;
        let np = p.key("normal");
        let mixed = match base.map(|b| (b, &b.normal)) {
            None => None,
            Some((_, Ok(m))) => Some(*m),
            Some((b, Err(kinds))) => {
                if n.and_then(|n| n.law).is_none() {
                    return Err(self.unmixed(if n.is_some() { &np } else { p }, b, "normal", *kinds, "normal"));
                }
                None
            }
        };
        let Some(n) = n else {
            return match mixed {
                Some(m) => Ok(m),
                None => Err(cx.err(p, "missing field `normal`")),
            };
        };
        let law = match (n.law, &mixed) {
            (Some(l), _) => l,
            (None, Some(m)) => normal_law_of(m),
            (None, None) => {
                return Err(cx.err(
                    &np,
                    "missing field `law`, expected one of `linear`, `hertz`, `linear-plastic`, `walton-braun`",
                ));
            }
        };
        // The mixed law this table changes, if it is of the law given.
        let from = mixed.filter(|m| normal_law_of(m) == law);
        let of_pair = |what: &str| match (&from, base) {
            (Some(_), Some(b)) => format!("{what} (the mixed law of \"{}\" and \"{}\")", b.names.0, b.names.1),
            _ => what.to_string(),
        };
        let given = [
            ("stiffness", n.stiffness.is_some()),
            ("dissipation", n.dissipation.is_some()),
            ("collision_time", n.collision_time.is_some()),
            ("restitution", n.restitution.is_some()),
            ("radius", n.radius.is_some()),
            ("reduced_mass", n.reduced_mass.is_some()),
            ("youngs_modulus", n.youngs_modulus.is_some()),
            ("poisson_ratio", n.poisson_ratio.is_some()),
            ("loading_stiffness", n.loading_stiffness.is_some()),
            ("unloading_stiffness", n.unloading_stiffness.is_some()),
            ("cohesion_stiffness", n.cohesion_stiffness.is_some()),
            ("max_penetration", n.max_penetration.is_some()),
        ];
        let contact = |e: mercury_core::contact::ContactError| cx.err(&np, e.to_string());
        Ok(match law {
            NormalLaw::Linear => {
                let what = of_pair("law \"linear\"");
                let base_law = match from {
                    Some(NormalModel::LinearViscoelastic(l)) => Some(l),
                    _ => None,
                };
                let calibration = n.collision_time.is_some()
                    || n.restitution.is_some()
                    || n.radius.is_some()
                    || n.reduced_mass.is_some();
                // A species (or a pair replacing the part) calibrates with `collision_time`; a
                // pair changing the mixed law may give either of `collision_time` and
                // `restitution`, the other taken from the mixed law for the same pair.
                if n.collision_time.is_some() || (base_law.is_some() && calibration) {
                    let with = if base_law.is_some() {
                        "with `collision_time` or `restitution`"
                    } else {
                        "with `collision_time`"
                    };
                    let what = format!("{what} {with}");
                    cx.only(
                        &np,
                        &given,
                        &["collision_time", "restitution", "radius", "reduced_mass"],
                        &what,
                        LINEAR_TAKES,
                    )?;
                    if n.collision_time.is_none() && n.restitution.is_none() {
                        return Err(cx.err(
                            &np,
                            "`radius` and `reduced_mass` calibrate `collision_time` or `restitution`: give one of them",
                        ));
                    }
                    let tc = n.collision_time.map(|tc| cx.positive(&np.key("collision_time"), tc)).transpose()?;
                    let e = match (n.restitution, base_law) {
                        (Some(e), _) => Some(cx.restitution(&np.key("restitution"), e)?),
                        (None, Some(_)) => None,
                        (None, None) => Some(cx.restitution(
                            &np.key("restitution"),
                            cx.required(&np, "restitution", None, "law \"linear\"", LINEAR_TAKES)?,
                        )?),
                    };
                    let m = match (n.radius, n.reduced_mass) {
                        (Some(r), None) => calibrate(cx.positive(&np.key("radius"), r)?),
                        (None, Some(m)) => cx.positive(&np.key("reduced_mass"), m)?,
                        _ => {
                            let pair = if base.is_some() {
                                "two particles of that radius, one of each species"
                            } else {
                                "two equal particles of this species"
                            };
                            return Err(cx.err(
                                &np,
                                format!("{what} needs exactly one of `radius` ({pair}) and `reduced_mass`"),
                            ));
                        }
                    };
                    // The missing one from the mixed law, for the same pair.
                    let tc = match (tc, base_law) {
                        (Some(tc), _) => tc,
                        (None, Some(l)) => l.collision_time(m).map_err(contact)?,
                        (None, None) => cx.required(&np, "collision_time", None, &what, LINEAR_TAKES)?,
                    };
                    let e = match (e, base_law) {
                        (Some(e), _) => e,
                        (None, Some(l)) => l.restitution(m).map_err(contact)?,
                        (None, None) => cx.required(&np, "restitution", None, &what, LINEAR_TAKES)?,
                    };
                    LinearViscoelastic::for_reduced_mass(tc, e, m).map_err(contact)?.into()
                } else {
                    cx.only(&np, &given, &["stiffness", "dissipation"], &what, LINEAR_TAKES)?;
                    let k = match (n.stiffness, base_law) {
                        (Some(k), _) => k,
                        (None, Some(l)) => l.stiffness,
                        (None, None) => cx.required(&np, "stiffness", None, &what, LINEAR_TAKES)?,
                    };
                    let k = cx.positive(&np.key("stiffness"), k)?;
                    let g = n.dissipation.or(base_law.map(|l| l.dissipation)).unwrap_or(0.0);
                    let g = cx.non_negative(&np.key("dissipation"), g)?;
                    LinearViscoelastic::new(k, g).map_err(contact)?.into()
                }
            }
            NormalLaw::Hertz => {
                let what = of_pair("law \"hertz\"");
                cx.only(&np, &given, &["youngs_modulus", "poisson_ratio", "restitution"], &what, HERTZ_TAKES)?;
                let base_law = match from {
                    Some(NormalModel::HertzianViscoelastic(h)) => Some(h),
                    _ => None,
                };
                let modulus = match (n.youngs_modulus, n.poisson_ratio, base_law) {
                    (None, None, Some(h)) => h.elastic_modulus,
                    (ym, nu, _) => {
                        let ym = cx.required(&np, "youngs_modulus", ym, &what, HERTZ_TAKES)?;
                        let ym = cx.positive(&np.key("youngs_modulus"), ym)?;
                        let nu = cx.required(&np, "poisson_ratio", nu, &what, HERTZ_TAKES)?;
                        let nu = cx.finite(&np.key("poisson_ratio"), nu)?;
                        // E* of two bodies of this material, E / (2 (1 - nu^2)) (checks nu).
                        HertzViscoelastic::from_material(ym, nu, 1.0).map_err(contact)?.elastic_modulus
                    }
                };
                let no_tension = base_law.is_some_and(|h| h.no_tension);
                let e = match (n.restitution, base_law) {
                    (Some(e), _) => Some(cx.restitution(&np.key("restitution"), e)?),
                    (None, Some(_)) => None,
                    (None, None) => {
                        let e = cx.required(&np, "restitution", None, &what, HERTZ_TAKES)?;
                        Some(cx.restitution(&np.key("restitution"), e)?)
                    }
                };
                match (e, base_law) {
                    (Some(e), _) if no_tension => HertzViscoelastic::from_restitution_without_tension(modulus, e),
                    (Some(e), _) => HertzViscoelastic::from_restitution(modulus, e),
                    (None, Some(h)) => {
                        HertzViscoelastic::new(modulus, h.dissipation).map(|l| l.with_no_tension(no_tension))
                    }
                    (None, None) => {
                        return Err(cx.err(&np, format!("{what} needs `restitution` (it takes {HERTZ_TAKES})")));
                    }
                }
                .map_err(contact)?
                .into()
            }
            NormalLaw::LinearPlastic | NormalLaw::WaltonBraun => {
                let what = of_pair(if law == NormalLaw::LinearPlastic {
                    "law \"linear-plastic\""
                } else {
                    "law \"walton-braun\""
                });
                let allowed = [
                    "loading_stiffness",
                    "unloading_stiffness",
                    "cohesion_stiffness",
                    "max_penetration",
                    "dissipation",
                ];
                cx.only(&np, &given, &allowed, &what, PLASTIC_TAKES)?;
                let b = match from {
                    Some(NormalModel::LinearPlasticViscoelastic(l)) => Some(l),
                    _ => None,
                };
                let pick = |key: &str, v: Option<f64>, from_base: Option<f64>| -> R<f64> {
                    match (v, from_base) {
                        (Some(x), _) | (None, Some(x)) => Ok(x),
                        (None, None) => cx.required(&np, key, None, &what, PLASTIC_TAKES),
                    }
                };
                let k1 = cx.positive(
                    &np.key("loading_stiffness"),
                    pick("loading_stiffness", n.loading_stiffness, b.map(|l| l.loading_stiffness))?,
                )?;
                let k2 = cx.positive(
                    &np.key("unloading_stiffness"),
                    pick("unloading_stiffness", n.unloading_stiffness, b.map(|l| l.max_unloading_stiffness))?,
                )?;
                let kc = n.cohesion_stiffness.or(b.map(|l| l.cohesion_stiffness)).unwrap_or(0.0);
                let kc = cx.non_negative(&np.key("cohesion_stiffness"), kc)?;
                let phi = cx.positive(
                    &np.key("max_penetration"),
                    pick("max_penetration", n.max_penetration, b.map(|l| l.max_penetration))?,
                )?;
                let g = n.dissipation.or(b.map(|l| l.dissipation)).unwrap_or(0.0);
                let g = cx.non_negative(&np.key("dissipation"), g)?;
                if law == NormalLaw::LinearPlastic {
                    LinearPlasticViscoelastic::new(k1, k2, kc, phi, g)
                } else {
                    LinearPlasticViscoelastic::walton_braun(k1, k2, kc, phi, g)
                }
                .map_err(contact)?
                .into()
            }
        })
    }

    /// The sliding part: `friction` as given, or the mixed one changed in the keys given.
    fn tangential_law(
        &self,
        p: &FieldPath,
        fr: Option<&FrictionDef>,
        base: Option<&MixedParts>,
        normal_def: Option<&NormalDef>,
        normal: &NormalModel,
    ) -> R<TangentialModel> {
        let cx = &self.cx;
        let fp = p.key("friction");
        let mixed = match base.map(|b| (b, &b.tangential)) {
            None => None,
            Some((_, Ok(m))) => Some(*m),
            Some((b, Err(kinds))) => {
                if fr.and_then(|f| f.law).is_none() {
                    return Err(self.unmixed(
                        if fr.is_some() { &fp } else { p },
                        b,
                        "tangential friction",
                        *kinds,
                        "friction",
                    ));
                }
                None
            }
        };
        let Some(fr) = fr else { return Ok(mixed.unwrap_or(TangentialModel::None)) };
        let mixed_law = match mixed {
            Some(TangentialModel::Sliding(s)) => {
                Some(if s.stiffness > 0.0 { FrictionLaw::Sliding } else { FrictionLaw::Viscous })
            }
            Some(TangentialModel::Mindlin(_)) => Some(FrictionLaw::Mindlin),
            _ => None,
        };
        let law = match (fr.law, mixed_law) {
            (Some(l), _) => l,
            (None, Some(l)) => l,
            (None, None) => {
                let why = match base {
                    Some(b) => format!(
                        "the mixed law of \"{}\" and \"{}\" has no sliding friction (the harmonic mean with a frictionless \
                         species is 0): give `law`",
                        b.names.0, b.names.1
                    ),
                    None => "missing field `law`".to_string(),
                };
                return Err(cx.err(&fp, format!("{why}, expected one of `sliding`, `viscous`, `mindlin`, `none`")));
            }
        };
        // The mixed part this table changes, if it is of the law given (sliding and viscous are
        // one law, with and without a spring).
        let from = mixed.filter(|m| {
            matches!(
                (m, law),
                (TangentialModel::Sliding(_), FrictionLaw::Sliding | FrictionLaw::Viscous)
                    | (TangentialModel::Mindlin(_), FrictionLaw::Mindlin)
            )
        });
        let of_pair = |what: &str| match (&from, base) {
            (Some(_), Some(b)) => format!("{what} (the mixed law of \"{}\" and \"{}\")", b.names.0, b.names.1),
            _ => what.to_string(),
        };
        let given = [
            ("stiffness", fr.stiffness.is_some()),
            ("stiffness_ratio", fr.stiffness_ratio.is_some()),
            ("dissipation", fr.dissipation.is_some()),
            ("shear_modulus", fr.shear_modulus.is_some()),
            ("coefficient", fr.coefficient.is_some()),
            ("static_coefficient", fr.static_coefficient.is_some()),
        ];
        let err = |e: mercury_core::contact::ContactError| cx.err(&fp, e.to_string());
        // The coefficients: given, or the mixed part's (a new dynamic coefficient without a
        // static one makes both equal, as for a species).
        let coefficients = |mixed: Option<(f64, f64)>| -> R<(f64, f64)> {
            let mu = match (fr.coefficient, mixed) {
                (Some(mu), _) => cx.non_negative(&fp.key("coefficient"), mu)?,
                (None, Some((mu, _))) => mu,
                (None, None) => return Err(cx.err(&fp, "missing field `coefficient`")),
            };
            let mu_s = match (fr.static_coefficient, fr.coefficient, mixed) {
                (Some(ms), _, _) => cx.non_negative(&fp.key("static_coefficient"), ms)?,
                (None, None, Some((_, ms))) => ms,
                _ => mu,
            };
            Ok((mu, mu_s))
        };
        Ok(match law {
            FrictionLaw::None => {
                cx.only(&fp, &given, &[], "law \"none\"", "no other key")?;
                TangentialModel::None
            }
            FrictionLaw::Sliding | FrictionLaw::Viscous => {
                let b = match from {
                    Some(TangentialModel::Sliding(s)) => Some(s),
                    _ => None,
                };
                let (what, takes, keys): (_, _, &[&str]) = if law == FrictionLaw::Sliding {
                    (
                        of_pair("law \"sliding\""),
                        "`stiffness` or `stiffness_ratio`, `dissipation` (each default 0, not both 0), `coefficient`, \
                         `static_coefficient`",
                        &["stiffness", "stiffness_ratio", "dissipation", "coefficient", "static_coefficient"],
                    )
                } else {
                    (
                        of_pair("law \"viscous\""),
                        "`dissipation`, `coefficient`, `static_coefficient`",
                        &["dissipation", "coefficient", "static_coefficient"],
                    )
                };
                cx.only(&fp, &given, keys, &what, takes)?;
                let k = match (fr.stiffness, fr.stiffness_ratio) {
                    (Some(_), Some(_)) => {
                        return Err(
                            cx.err(&fp.key("stiffness_ratio"), "`stiffness` and `stiffness_ratio` exclude each other")
                        );
                    }
                    (None, Some(ratio)) => {
                        let ratio = cx.positive(&fp.key("stiffness_ratio"), ratio)?;
                        let NormalModel::LinearViscoelastic(l) = normal else {
                            return Err(cx.err(
                                &fp.key("stiffness_ratio"),
                                "`stiffness_ratio` needs a normal law \"linear\" (use `stiffness`)",
                            ));
                        };
                        ratio * l.stiffness
                    }
                    (Some(k), None) => cx.non_negative(&fp.key("stiffness"), k)?,
                    (None, None) if law == FrictionLaw::Viscous => 0.0,
                    (None, None) => b.map_or(0.0, |s| s.stiffness),
                };
                let g = match (fr.dissipation, b) {
                    (Some(g), _) => cx.non_negative(&fp.key("dissipation"), g)?,
                    (None, Some(s)) => s.dissipation,
                    (None, None) if law == FrictionLaw::Viscous => {
                        cx.required(&fp, "dissipation", None, &what, takes)?
                    }
                    (None, None) => 0.0,
                };
                if law == FrictionLaw::Viscous {
                    cx.positive(&fp.key("dissipation"), g)?;
                }
                let (mu, mu_s) = coefficients(b.map(|s| (s.friction_coefficient, s.friction_coefficient_static)))?;
                let s = if law == FrictionLaw::Viscous {
                    SlidingFriction::viscous(g, mu)
                } else {
                    SlidingFriction::new(k, g, mu)
                };
                TangentialModel::Sliding(s.and_then(|s| s.with_static_coefficient(mu_s)).map_err(err)?)
            }
            FrictionLaw::Mindlin => {
                let what = of_pair("law \"mindlin\"");
                let takes = "`coefficient` (with a \"hertz\" normal law: G* and the dashpot from its material), or \
                             `shear_modulus`, `dissipation` and `coefficient`";
                cx.only(
                    &fp,
                    &given,
                    &["shear_modulus", "dissipation", "coefficient", "static_coefficient"],
                    &what,
                    takes,
                )?;
                let b = match from {
                    Some(TangentialModel::Mindlin(m)) => Some(m),
                    _ => None,
                };
                let (mu, mu_s) = coefficients(b.map(|m| (m.friction_coefficient, m.friction_coefficient_static)))?;
                // G* and d_t from the Hertz material of this table's normal law (a species,
                // or a pair table giving `youngs_modulus` and `poisson_ratio`).
                let material = match (normal_def, normal) {
                    (
                        Some(NormalDef { youngs_modulus: Some(ym), poisson_ratio: Some(nu), .. }),
                        NormalModel::HertzianViscoelastic(h),
                    ) => Some((*ym, *nu, h.dissipation)),
                    _ => None,
                };
                let m = match (fr.shear_modulus, fr.dissipation, b, material) {
                    (None, None, None, Some((ym, nu, d))) => {
                        // As Species::hertz_mindlin: d_t = sqrt(2/3) d.
                        let d_t = (2.0f64 / 3.0).sqrt() * d;
                        MindlinFriction::from_material(ym, nu, d_t, mu).map_err(err)?
                    }
                    (gs, d, Some(b), _) => {
                        let gs = cx.positive(&fp.key("shear_modulus"), gs.unwrap_or(b.shear_modulus))?;
                        let d = cx.non_negative(&fp.key("dissipation"), d.unwrap_or(b.dissipation))?;
                        MindlinFriction::new(gs, d, mu).map_err(err)?
                    }
                    (Some(gs), Some(d), None, _) => {
                        let gs = cx.positive(&fp.key("shear_modulus"), gs)?;
                        let d = cx.non_negative(&fp.key("dissipation"), d)?;
                        MindlinFriction::new(gs, d, mu).map_err(err)?
                    }
                    _ => return Err(cx.err(&fp, format!("{what} takes {takes}"))),
                };
                TangentialModel::Mindlin(m.with_static_coefficient(mu_s).map_err(err)?)
            }
        })
    }

    /// A rolling or torsion part, `[stiffness, dissipation, coefficient, static coefficient]`:
    /// as given, or the mixed one (`base`: `Some(mixed)` for a pair, whose mix may lack the
    /// part) changed in the keys given. `None`: no such part.
    fn spin_law(
        &self,
        p: &FieldPath,
        key: &str,
        sp: Option<&SpinDef>,
        base: Option<Option<[f64; 4]>>,
    ) -> R<Option<[f64; 4]>> {
        let cx = &self.cx;
        let sp_path = p.key(key);
        let mixed = base.flatten();
        let Some(sp) = sp else { return Ok(mixed) };
        let k = cx.non_negative(&sp_path.key("stiffness"), sp.stiffness.or(mixed.map(|m| m[0])).unwrap_or(0.0))?;
        let g = cx.non_negative(&sp_path.key("dissipation"), sp.dissipation.or(mixed.map(|m| m[1])).unwrap_or(0.0))?;
        let (mu, mu_s) = match (sp.coefficient, mixed) {
            (Some(mu), _) => {
                let mu = cx.non_negative(&sp_path.key("coefficient"), mu)?;
                (mu, mu)
            }
            (None, Some(m)) => (m[2], m[3]),
            (None, None) => {
                let why = match base {
                    Some(_) => format!(
                        "the mixed law has no {key} resistance (a species without it mixes to none): give `coefficient`"
                    ),
                    None => "missing field `coefficient`".to_string(),
                };
                return Err(cx.err(&sp_path, why));
            }
        };
        // The checks of Species::with_rolling_friction (torsion has the same ranges).
        RollingFriction::new(k, g, mu).map_err(|e| cx.err(&sp_path, e.to_string()))?;
        Ok(Some([k, g, mu, mu_s]))
    }

    /// The adhesive part: as given, or the mixed one changed in the keys given.
    fn adhesion_law(&self, p: &FieldPath, a: Option<&AdhesionDef>, base: Option<&MixedParts>) -> R<AdhesionModel> {
        let cx = &self.cx;
        let ap = p.key("adhesion");
        let mixed = match base.map(|b| (b, &b.adhesion)) {
            None => None,
            Some((_, Ok(m))) => Some(*m),
            Some((b, Err(kinds))) => {
                if a.and_then(|a| a.law).is_none() {
                    return Err(self.unmixed(if a.is_some() { &ap } else { p }, b, "adhesion", *kinds, "adhesion"));
                }
                None
            }
        };
        let Some(a) = a else { return Ok(mixed.unwrap_or(AdhesionModel::None)) };
        let mixed_law = match mixed {
            Some(AdhesionModel::Reversible(_)) => Some(AdhesionLaw::Reversible),
            Some(AdhesionModel::Irreversible(_)) => Some(AdhesionLaw::Irreversible),
            Some(AdhesionModel::Jkr(_)) => Some(AdhesionLaw::Jkr),
            _ => None,
        };
        let law = match (a.law, mixed_law) {
            (Some(l), _) | (None, Some(l)) => l,
            (None, None) => {
                let why = match base {
                    Some(b) => {
                        format!("the mixed law of \"{}\" and \"{}\" has no adhesion: give `law`", b.names.0, b.names.1)
                    }
                    None => "missing field `law`".to_string(),
                };
                return Err(cx.err(&ap, format!("{why}, expected one of `reversible`, `irreversible`, `jkr`, `none`")));
            }
        };
        let from = mixed.filter(|_| mixed_law == Some(law));
        let what = |w: &str| match (&from, base) {
            (Some(_), Some(b)) => format!("{w} (the mixed law of \"{}\" and \"{}\")", b.names.0, b.names.1),
            _ => w.to_string(),
        };
        let err = |e: mercury_core::contact::ContactError| cx.err(&ap, e.to_string());
        let given = [
            ("max_force", a.max_force.is_some()),
            ("stiffness", a.stiffness.is_some()),
            ("surface_energy", a.surface_energy.is_some()),
            ("reach", a.reach.is_some()),
        ];
        Ok(match law {
            AdhesionLaw::None => {
                cx.only(&ap, &given, &[], "law \"none\"", "no other key")?;
                AdhesionModel::None
            }
            AdhesionLaw::Reversible | AdhesionLaw::Irreversible => {
                let takes = "`max_force` and `stiffness`";
                let what = what("a linear adhesion law");
                cx.only(&ap, &given, &["max_force", "stiffness"], &what, takes)?;
                let b = match from {
                    Some(AdhesionModel::Reversible(l) | AdhesionModel::Irreversible(l)) => Some(l),
                    _ => None,
                };
                let f = cx.required(&ap, "max_force", a.max_force.or(b.map(|l| l.max_force)), &what, takes)?;
                let f = cx.positive(&ap.key("max_force"), f)?;
                let k = cx.required(&ap, "stiffness", a.stiffness.or(b.map(|l| l.stiffness)), &what, takes)?;
                let k = cx.positive(&ap.key("stiffness"), k)?;
                let l = LinearAdhesion::new(f, k).map_err(err)?;
                if law == AdhesionLaw::Reversible {
                    AdhesionModel::Reversible(l)
                } else {
                    AdhesionModel::Irreversible(l)
                }
            }
            AdhesionLaw::Jkr => {
                let takes = "`surface_energy` and `reach`";
                let what = what("law \"jkr\"");
                cx.only(&ap, &given, &["surface_energy", "reach"], &what, takes)?;
                let b = match from {
                    Some(AdhesionModel::Jkr(j)) => Some(j),
                    _ => None,
                };
                let w =
                    cx.required(&ap, "surface_energy", a.surface_energy.or(b.map(|j| j.surface_energy)), &what, takes)?;
                let w = cx.positive(&ap.key("surface_energy"), w)?;
                let d = cx.required(&ap, "reach", a.reach.or(b.map(|j| j.reach)), &what, takes)?;
                let d = cx.positive(&ap.key("reach"), d)?;
                AdhesionModel::Jkr(JkrAdhesion::new(w, d).map_err(err)?)
            }
        })
    }

    fn species_index(&self, f: &FieldPath, name: Option<&str>) -> R<usize> {
        let mut defined: Vec<&str> = self.f.species.iter().map(|s| s.name.as_str()).collect();
        match name {
            None if defined.is_empty() => Err(self.cx.err(f, "no species is defined: add a [[species]] table")),
            None => Ok(0),
            Some(n) => self.names.get(n).copied().ok_or_else(|| {
                defined.sort_unstable();
                let list = if defined.is_empty() {
                    "none (add a [[species]] table)".to_string()
                } else {
                    defined.iter().map(|d| format!("\"{d}\"")).collect::<Vec<_>>().join(", ")
                };
                self.cx.err(f, format!("species \"{n}\" does not exist; defined: {list}"))
            }),
        }
    }

    fn wall(&self, p: &FieldPath, w: &WallDef) -> R<Wall> {
        let cx = &self.cx;
        let given = [
            ("normal", w.normal.is_some()),
            ("position", w.position.is_some()),
            ("point", w.point.is_some()),
            ("min", w.min.is_some()),
            ("max", w.max.is_some()),
            ("planes", w.planes.is_some()),
            ("points", w.points.is_some()),
            ("axis", w.axis.is_some()),
            ("origin", w.origin.is_some()),
            ("radius", w.radius.is_some()),
            ("height", w.height.is_some()),
            ("outlet", w.outlet.is_some()),
            ("rim", w.rim.is_some()),
            ("profile", w.profile.is_some()),
            ("closed", w.closed.is_some()),
            ("half_planes", w.half_planes.is_some()),
            ("file", w.file.is_some()),
            ("scale", w.scale.is_some()),
            ("rotate", w.rotate.is_some()),
            ("translate", w.translate.is_some()),
            ("two_sided", w.two_sided.is_some()),
        ];
        let keys: Vec<&str> = given.iter().map(|g| g.0).collect();
        let geo = |e: GeometryError| cx.geometry(p, &keys, e);
        let (kind, allowed, takes): (&str, &[&str], &str) = match w.kind {
            WallKind::Infinite => {
                ("kind \"infinite\"", &["normal", "position", "point"], "`normal` and `position` or `point`")
            }
            WallKind::Polyhedron => ("kind \"polyhedron\"", &["planes"], "`planes = [{ normal, point }, ...]`"),
            WallKind::Cuboid => ("kind \"cuboid\"", &["min", "max"], "`min` and `max`"),
            WallKind::Prism => ("kind \"prism\"", &["points", "axis"], "`points` and optionally `axis`"),
            WallKind::OpenPrism => ("kind \"open-prism\"", &["points", "axis"], "`points` and optionally `axis`"),
            WallKind::Cylinder => ("kind \"cylinder\"", &["origin", "axis", "radius"], "`origin`, `axis` and `radius`"),
            WallKind::Rod => ("kind \"rod\"", &["origin", "axis", "radius"], "`origin`, `axis` and `radius`"),
            WallKind::Cone => {
                ("kind \"cone\"", &["origin", "axis", "radius", "height"], "`origin`, `axis`, `radius` and `height`")
            }
            WallKind::Funnel => {
                ("kind \"funnel\"", &["origin", "axis", "outlet", "rim"], "`origin`, `axis`, `outlet` and `rim`")
            }
            WallKind::Axisymmetric => (
                "kind \"axisymmetric\"",
                &["origin", "axis", "profile", "closed", "half_planes"],
                "`origin`, `axis`, and `profile = [[r, z], ...]` (optionally `closed`) or `half_planes = [{ normal, \
                 point }, ...]`",
            ),
            WallKind::Mesh => (
                "kind \"mesh\"",
                &["file", "scale", "rotate", "translate", "two_sided"],
                "`file` (.stl or .obj) and optionally `scale`, `rotate = { axis, degrees }`, `translate`, `two_sided`",
            ),
        };
        cx.only(p, &given, allowed, kind, takes)?;
        let need_v = |name: &str, v: Option<Vector>| -> R<DVec3> {
            let v = v.ok_or_else(|| cx.err(p, format!("{kind} needs `{name}` (it takes {takes})")))?;
            cx.vector(&p.key(name), v)
        };
        let need_dir = |name: &str, v: Option<Vector>| -> R<DVec3> {
            let v = v.ok_or_else(|| cx.err(p, format!("{kind} needs `{name}` (it takes {takes})")))?;
            cx.nonzero(&p.key(name), v)
        };
        let need_f = |name: &str, v: Option<f64>| -> R<f64> {
            let v = cx.required(p, name, v, kind, takes)?;
            cx.finite(&p.key(name), v)
        };
        let rz = |name: &str, v: Option<[f64; 2]>| -> R<DVec2> {
            let v = v.ok_or_else(|| cx.err(p, format!("{kind} needs `{name}` (it takes {takes})")))?;
            let v = DVec2::from(v);
            if v.is_finite() { Ok(v) } else { Err(cx.err(&p.key(name), "expected finite [r, z]")) }
        };
        let points = |name: &str| -> R<Vec<DVec3>> {
            let pts =
                w.points.as_ref().ok_or_else(|| cx.err(p, format!("{kind} needs `{name}` (it takes {takes})")))?;
            pts.iter().enumerate().map(|(i, v)| cx.vector(&p.key(name).index(i), *v)).collect()
        };
        let shape: WallShape = match w.kind {
            WallKind::Infinite => {
                let n = need_dir("normal", w.normal)?;
                match (w.position, w.point) {
                    (Some(pos), None) => InfiniteWall::new(n, cx.finite(&p.key("position"), pos)?).map_err(geo)?.into(),
                    (None, Some(pt)) => {
                        InfiniteWall::through_point(n, cx.vector(&p.key("point"), pt)?).map_err(geo)?.into()
                    }
                    _ => return Err(cx.err(p, "kind \"infinite\" needs exactly one of `position` and `point`")),
                }
            }
            WallKind::Polyhedron => {
                let planes =
                    w.planes.as_ref().ok_or_else(|| cx.err(p, format!("{kind} needs `planes` (it takes {takes})")))?;
                let mut list = Vec::with_capacity(planes.len());
                for (i, pl) in planes.iter().enumerate() {
                    let pp = p.key("planes").index(i);
                    let n = cx.nonzero(&pp.key("normal"), pl.normal)?;
                    let pt = cx.vector(&pp.key("point"), pl.point)?;
                    list.push(InfiniteWall::through_point(n, pt).map_err(|e| cx.err(&pp, e.to_string()))?);
                }
                IntersectionOfWalls::from_planes(list).map_err(|e| cx.err(&p.key("planes"), e.to_string()))?.into()
            }
            WallKind::Cuboid => {
                IntersectionOfWalls::cuboid(need_v("min", w.min)?, need_v("max", w.max)?).map_err(geo)?.into()
            }
            WallKind::Prism | WallKind::OpenPrism => {
                let pts = points("points")?;
                let closed = w.kind == WallKind::Prism;
                let shape = match w.axis {
                    Some(a) => {
                        let a = cx.nonzero(&p.key("axis"), a)?;
                        if closed {
                            IntersectionOfWalls::prism_with_axis(&pts, a)
                        } else {
                            IntersectionOfWalls::open_prism_with_axis(&pts, a)
                        }
                    }
                    None if closed => IntersectionOfWalls::prism(&pts),
                    None => IntersectionOfWalls::open_prism(&pts),
                };
                shape.map_err(geo)?.into()
            }
            WallKind::Cylinder | WallKind::Rod | WallKind::Cone => {
                let o = need_v("origin", w.origin)?;
                let a = need_dir("axis", w.axis)?;
                let r = cx.positive(&p.key("radius"), cx.required(p, "radius", w.radius, kind, takes)?)?;
                match w.kind {
                    WallKind::Cylinder => AxisymmetricIntersectionOfWalls::outer_cylinder(o, a, r),
                    WallKind::Rod => AxisymmetricIntersectionOfWalls::inner_cylinder(o, a, r),
                    _ => AxisymmetricIntersectionOfWalls::cone(o, a, r, need_f("height", w.height)?),
                }
                .map_err(geo)?
                .into()
            }
            WallKind::Funnel => {
                let o = need_v("origin", w.origin)?;
                let a = need_dir("axis", w.axis)?;
                AxisymmetricIntersectionOfWalls::funnel(o, a, rz("outlet", w.outlet)?, rz("rim", w.rim)?)
                    .map_err(geo)?
                    .into()
            }
            WallKind::Axisymmetric => {
                let o = need_v("origin", w.origin)?;
                let a = need_dir("axis", w.axis)?;
                if let Some(hp) = &w.half_planes {
                    if w.profile.is_some() || w.closed.is_some() {
                        return Err(cx.err(&p.key("half_planes"), "`half_planes` excludes `profile` and `closed`"));
                    }
                    let mut list = Vec::with_capacity(hp.len());
                    for (i, h) in hp.iter().enumerate() {
                        let hpp = p.key("half_planes").index(i);
                        let (n, q) = (DVec2::from(h.normal), DVec2::from(h.point));
                        if !(n.is_finite() && q.is_finite()) {
                            return Err(cx.err(&hpp, "expected finite `normal` and `point`"));
                        }
                        list.push(HalfPlane::through_point(n, q).map_err(|e| cx.err(&hpp, e.to_string()))?);
                    }
                    let profile =
                        Profile::from_half_planes(list).map_err(|e| cx.err(&p.key("half_planes"), e.to_string()))?;
                    AxisymmetricIntersectionOfWalls::new(o, a, profile).map_err(geo)?.into()
                } else {
                    let prof = w.profile.as_ref().ok_or_else(|| {
                        cx.err(p, format!("{kind} needs `profile` or `half_planes` (it takes {takes})"))
                    })?;
                    let mut pts = Vec::with_capacity(prof.len());
                    for (i, q) in prof.iter().enumerate() {
                        let q = DVec2::from(*q);
                        if !q.is_finite() {
                            return Err(cx.err(&p.key("profile").index(i), "expected finite [r, z]"));
                        }
                        pts.push(q);
                    }
                    let profile =
                        if w.closed.unwrap_or(false) { Profile::prism(&pts) } else { Profile::open_prism(&pts) };
                    let profile = profile.map_err(|e| cx.err(&p.key("profile"), e.to_string()))?;
                    AxisymmetricIntersectionOfWalls::new(o, a, profile).map_err(geo)?.into()
                }
            }
            WallKind::Mesh => {
                let file =
                    w.file.as_ref().ok_or_else(|| cx.err(p, format!("{kind} needs `file` (it takes {takes})")))?;
                let dir = cx.path.parent().unwrap_or(Path::new(""));
                let path = dir.join(file);
                let mut transform = crate::mesh_file::MeshTransform::default();
                if let Some(sc) = w.scale {
                    transform.scale = cx.positive(&p.key("scale"), sc)?;
                }
                if let Some(r) = &w.rotate {
                    let rp = p.key("rotate");
                    let axis = cx.nonzero(&rp.key("axis"), r.axis)?;
                    let deg = cx.finite(&rp.key("degrees"), r.degrees)?;
                    transform.rotate = DQuat::from_axis_angle(axis.normalize(), deg.to_radians());
                }
                if let Some(t) = w.translate {
                    transform.translate = cx.vector(&p.key("translate"), t)?;
                }
                crate::mesh_file::read_mesh(&path, &transform, w.two_sided.unwrap_or(false))
                    .map_err(|e| cx.err(&p.key("file"), e.to_string()))?
                    .into()
            }
        };
        let mut wall = Wall::new(shape).map_err(geo)?;
        wall = wall.with_species(self.species_index(&p.key("species"), w.species.as_deref())?);
        let motion_keys = ["velocity", "motion", "angular_velocity", "pivot", "active_from", "active_until"];
        let mgeo = |e: GeometryError| cx.geometry(p, &motion_keys, e);
        if let Some(v) = w.velocity {
            wall = wall.with_velocity(cx.vector(&p.key("velocity"), v)?).map_err(mgeo)?;
        }
        if let Some(m) = &w.motion {
            let mp = p.key("motion");
            let mkeys = ["velocity", "start", "end", "amplitude", "angular_frequency", "phase"];
            let given = [
                ("velocity", m.velocity.is_some()),
                ("start", m.start.is_some()),
                ("end", m.end.is_some()),
                ("amplitude", m.amplitude.is_some()),
                ("angular_frequency", m.angular_frequency.is_some()),
                ("phase", m.phase.is_some()),
            ];
            let motion = match m.kind {
                MotionKind::Linear => {
                    let takes = "`velocity`, and optionally `start` (default 0) and `end`";
                    cx.only(&mp, &given, &["velocity", "start", "end"], "kind \"linear\"", takes)?;
                    let v = m
                        .velocity
                        .ok_or_else(|| cx.err(&mp, format!("kind \"linear\" needs `velocity` (it takes {takes})")))?;
                    WallMotion::Linear {
                        velocity: cx.vector(&mp.key("velocity"), v)?,
                        start: cx.finite(&mp.key("start"), m.start.unwrap_or(0.0))?,
                        end: m.end.map(|e| cx.finite(&mp.key("end"), e)).transpose()?,
                    }
                }
                MotionKind::Oscillation => {
                    let takes = "`amplitude`, `angular_frequency` and optionally `phase` (default 0)";
                    let what = "kind \"oscillation\"";
                    cx.only(&mp, &given, &["amplitude", "angular_frequency", "phase"], what, takes)?;
                    let a = m
                        .amplitude
                        .ok_or_else(|| cx.err(&mp, format!("{what} needs `amplitude` (it takes {takes})")))?;
                    let w = cx.required(&mp, "angular_frequency", m.angular_frequency, what, takes)?;
                    WallMotion::Oscillation {
                        amplitude: cx.vector(&mp.key("amplitude"), a)?,
                        angular_frequency: cx.finite(&mp.key("angular_frequency"), w)?,
                        phase: cx.finite(&mp.key("phase"), m.phase.unwrap_or(0.0))?,
                    }
                }
            };
            wall = wall.with_motion(motion).map_err(|e| cx.geometry(&mp, &mkeys, e))?;
        }
        if w.pivot.is_some() && w.angular_velocity.is_none() {
            return Err(cx.err(&p.key("pivot"), "a `pivot` needs an `angular_velocity`"));
        }
        if let Some(om) = w.angular_velocity {
            let om = cx.vector(&p.key("angular_velocity"), om)?;
            let pivot = match w.pivot {
                Some(pv) => cx.vector(&p.key("pivot"), pv)?,
                None => DVec3::ZERO,
            };
            wall = wall.with_angular_velocity(om, pivot).map_err(mgeo)?;
        }
        if w.active_from.is_some() || w.active_until.is_some() {
            wall = wall.with_active_window(w.active_from, w.active_until).map_err(mgeo)?;
        }
        Ok(wall)
    }

    fn inside(&self, sim: &Simulation, f: &FieldPath, x: DVec3) -> R<()> {
        let (lo, hi) = (sim.domain_min(), sim.domain_max());
        let axes = if sim.dimension() == Dimension::Two { 2 } else { 3 };
        for a in 0..axes {
            if !(x[a] >= lo[a] && x[a] <= hi[a]) {
                return Err(self.cx.err(
                    f,
                    format!(
                        "position [{}, {}, {}] is outside the domain: {} must lie in [{}, {}]",
                        x.x,
                        x.y,
                        x.z,
                        ["x", "y", "z"][a],
                        lo[a],
                        hi[a]
                    ),
                ));
            }
        }
        if axes == 2 && x.z != 0.0 {
            return Err(self.cx.err(f, format!("a 2D scene needs z = 0, got {}", x.z)));
        }
        Ok(())
    }

    /// In a 2D scene a particle's velocity z and spin about x and y must be zero (the planar
    /// path integrates x, y and the spin about z only; [`Self::inside`] checks position z).
    fn in_plane(&self, sim: &Simulation, p: &FieldPath, q: &Particle) -> R<()> {
        if sim.dimension() != Dimension::Two {
            return Ok(());
        }
        let (v, w) = (q.velocity, q.angular_velocity);
        for (key, axis, value) in
            [("velocity", "z", v.z), ("angular_velocity", "x", w.x), ("angular_velocity", "y", w.y)]
        {
            if value != 0.0 {
                return Err(self.cx.err(&p.key(key), format!("{axis} component {value}: {IN_PLANE}")));
            }
        }
        Ok(())
    }

    fn particle(&self, p: &FieldPath, d: &ParticleDef) -> R<Particle> {
        let cx = &self.cx;
        let x = cx.vector(&p.key("position"), d.position)?;
        let r = cx.positive(&p.key("radius"), d.radius)?;
        let s = self.species_index(&p.key("species"), d.species.as_deref())?;
        let mut q = Particle::new(x, r).with_species(s);
        if let Some(v) = d.velocity {
            q = q.with_velocity(cx.vector(&p.key("velocity"), v)?);
        }
        if let Some(w) = d.angular_velocity {
            q = q.with_angular_velocity(cx.vector(&p.key("angular_velocity"), w)?);
        }
        if d.fixed == Some(true) {
            q = q.fixed();
        }
        if let Some(xi) = d.xi {
            q = q.with_xi(cx.finite(&p.key("xi"), xi)?);
        }
        Ok(q)
    }

    fn region(&self, sim: &Simulation, p: &FieldPath, min: Vector, max: Vector) -> R<(DVec3, DVec3)> {
        let cx = &self.cx;
        let lo = cx.vector(&p.key("min"), min)?;
        let hi = cx.vector(&p.key("max"), max)?;
        for a in 0..3 {
            if hi[a] < lo[a] {
                return Err(cx.err(
                    &p.key("max"),
                    format!("{} range [{}, {}]: expected max >= min", ["x", "y", "z"][a], lo[a], hi[a]),
                ));
            }
        }
        self.inside(sim, &p.key("min"), lo)?;
        self.inside(sim, &p.key("max"), hi)?;
        Ok((lo, hi))
    }

    fn lattice(&self, sim: &mut Simulation, p: &FieldPath, d: &LatticeDef) -> R<()> {
        let cx = &self.cx;
        let (lo, hi) = self.region(sim, p, d.min, d.max)?;
        let r = cx.positive(&p.key("radius"), d.radius)?;
        let s = self.species_index(&p.key("species"), d.species.as_deref())?;
        let counts = match d.counts.as_slice() {
            [x, y] => [*x, *y, 1],
            [x, y, z] => [*x, *y, *z],
            _ => {
                return Err(cx.err(
                    &p.key("counts"),
                    format!("expected [nx, ny] or [nx, ny, nz], got {} numbers", d.counts.len()),
                ));
            }
        };
        if counts.contains(&0) {
            return Err(cx.err(&p.key("counts"), "expected whole numbers >= 1"));
        }
        if sim.dimension() == Dimension::Two && counts[2] != 1 {
            return Err(cx.err(&p.key("counts"), "a 2D scene takes [nx, ny] (or nz = 1)"));
        }
        let total = counts.iter().try_fold(1u64, |a, &c| a.checked_mul(c));
        let limit = d.limit.unwrap_or(u64::MAX).min(total.unwrap_or(u64::MAX));
        if limit > 50_000_000 {
            return Err(cx.err(&p.key("counts"), format!("{limit} particles: expected at most 5e7 (use `limit`)")));
        }
        if d.velocity.is_some() && d.random_velocity.is_some() {
            return Err(cx.err(&p.key("random_velocity"), "`velocity` and `random_velocity` exclude each other"));
        }
        if d.seed.is_some() && d.random_velocity.is_none() {
            return Err(cx.err(&p.key("seed"), "a `seed` needs `random_velocity`"));
        }
        let v0 = match d.velocity {
            Some(v) => cx.vector(&p.key("velocity"), v)?,
            None => DVec3::ZERO,
        };
        let amp = d.random_velocity.map(|a| cx.non_negative(&p.key("random_velocity"), a)).transpose()?;
        let mut rng = Pcg64::seed_from_u64(d.seed.unwrap_or(0));
        let three = sim.dimension() == Dimension::Three;
        let spacing = |a: usize| (hi[a] - lo[a]) / (counts[a] + 1) as f64;
        let (sx, sy, sz) = (spacing(0), spacing(1), spacing(2));
        let first = sim.particles().len();
        sim.reserve_particles(limit as usize);
        let mut placed = 0u64;
        'fill: for ix in 0..counts[0] {
            for iy in 0..counts[1] {
                for iz in 0..counts[2] {
                    if placed == limit {
                        break 'fill;
                    }
                    let x = DVec3::new(
                        lo.x + sx * (ix + 1) as f64,
                        lo.y + sy * (iy + 1) as f64,
                        if three { lo.z + sz * (iz + 1) as f64 } else { 0.0 },
                    );
                    let v = match amp {
                        Some(a) => {
                            let mut u = || a * (2.0 * rng.random::<f64>() - 1.0);
                            if three { DVec3::new(u(), u(), u()) } else { DVec3::new(u(), u(), 0.0) }
                        }
                        None => v0,
                    };
                    let q = Particle::new(x, r).with_species(s).with_velocity(v);
                    sim.add_particle(q).map_err(|e| cx.err(p, e.to_string()))?;
                    placed += 1;
                    self.tick(p, placed, limit);
                }
            }
        }
        if d.subtract_mean_velocity == Some(true) && placed > 0 {
            let vs = &mut sim.particles_mut().velocity_mut()[first..];
            let mean = vs.iter().fold(DVec3::ZERO, |acc, v| acc + *v) / vs.len() as f64;
            for v in vs {
                *v -= mean;
            }
        }
        Ok(())
    }

    fn random_fill(&self, sim: &mut Simulation, p: &FieldPath, d: &RandomFillDef) -> R<()> {
        let cx = &self.cx;
        let (lo, hi) = self.region(sim, p, d.min, d.max)?;
        let s = self.species_index(&p.key("species"), d.species.as_deref())?;
        let (rmin, rmax) = match self.radii(p, d.radius, d.radius_min, d.radius_max, "random_fill")? {
            RadiusDistribution::Monodisperse(r) => (r, r),
            RadiusDistribution::Uniform { min, max } => (min, max),
        };
        let v = match d.velocity {
            Some(v) => cx.vector(&p.key("velocity"), v)?,
            None => DVec3::ZERO,
        };
        let attempts = d.max_attempts.unwrap_or(1000);
        if attempts == 0 {
            return Err(cx.err(&p.key("max_attempts"), "expected a whole number >= 1, got 0"));
        }
        let three = sim.dimension() == Dimension::Three;
        let axes = if three { 3 } else { 2 };
        for a in 0..axes {
            if hi[a] - lo[a] < 2.0 * rmax {
                return Err(cx.err(
                    &p.key("max"),
                    format!(
                        "the region is {} wide in {}: too narrow for particles of radius {rmax}",
                        hi[a] - lo[a],
                        ["x", "y", "z"][a]
                    ),
                ));
            }
        }
        let count = d.count;
        if count > 50_000_000 {
            return Err(cx.err(&p.key("count"), format!("expected at most 5e7 particles, got {count}")));
        }
        // Everything placed so far, in a grid of cells at least 2 r_max wide.
        let existing = sim.particles();
        let mut all: Vec<(DVec3, f64)> = Vec::with_capacity(existing.len() + count as usize);
        all.extend(existing.position().iter().zip(existing.radius()).map(|(x, r)| (*x, *r)));
        let r_big = all.iter().map(|a| a.1).fold(rmax, f64::max);
        let mut grid = FillGrid::new(sim.domain_min(), sim.domain_max(), 2.0 * r_big, all.len() + count as usize);
        for (i, (x, _)) in all.iter().enumerate() {
            grid.add(*x, i as u32);
        }
        let per = sim.periodicity().periodic;
        let len = sim.domain_max() - sim.domain_min();
        let walls = sim.walls().to_vec();
        let mut rng = Pcg64::seed_from_u64(d.seed.unwrap_or(0));
        sim.reserve_particles(count as usize);
        for k in 0..count {
            let mut placed = None;
            for _ in 0..attempts {
                let r = if rmax > rmin { rmin + (rmax - rmin) * rng.random::<f64>() } else { rmin };
                let mut x = DVec3::ZERO;
                for a in 0..axes {
                    x[a] = lo[a] + r + (hi[a] - lo[a] - 2.0 * r) * rng.random::<f64>();
                }
                // A mesh answers within the radius through its grid (its unbounded distance
                // visits every triangle).
                let touches = |w: &&Wall| match w.mesh() {
                    Some(m) => m.contact(x, r).is_some(),
                    None => w.shape.distance(x) < r,
                };
                if walls.iter().any(|w| touches(&w)) {
                    continue;
                }
                // Periodic images of the candidate (across each periodic face).
                let mut images = [DVec3::ZERO; 27];
                images[0] = x;
                let mut n_images = 1;
                for a in 0..axes {
                    if per[a] {
                        let before = n_images;
                        for m in 0..before {
                            for sgn in [-1.0, 1.0] {
                                let mut y = images[m];
                                y[a] += sgn * len[a];
                                images[n_images] = y;
                                n_images += 1;
                            }
                        }
                    }
                }
                let overlaps = images[..n_images].iter().any(|y| {
                    grid.any_near(*y, three, |j| {
                        let (xj, rj) = all[j as usize];
                        (xj - *y).length() < rj + r
                    })
                });
                if !overlaps {
                    placed = Some((x, r));
                    break;
                }
            }
            let Some((x, r)) = placed else {
                return Err(cx.err(
                    p,
                    format!(
                        "placed {k} of {count} particles: no free position found in {attempts} attempts; enlarge \
                         the region, lower `count` or raise `max_attempts`"
                    ),
                ));
            };
            grid.add(x, all.len() as u32);
            all.push((x, r));
            let q = Particle::new(x, r).with_species(s).with_velocity(v);
            sim.add_particle(q).map_err(|e| cx.err(p, e.to_string()))?;
            self.tick(p, k + 1, count);
        }
        Ok(())
    }

    fn row_fill(&self, sim: &mut Simulation, p: &FieldPath, d: &RowFillDef) -> R<()> {
        let cx = &self.cx;
        let start = cx.vector(&p.key("start"), d.start)?;
        let step = cx.vector(&p.key("step"), d.step)?;
        let row_step = cx.nonzero(&p.key("row_step"), d.row_step)?;
        let axes: Vec<usize> = (0..3).filter(|&a| step[a] != 0.0).collect();
        let [axis] = axes[..] else {
            return Err(cx.err(&p.key("step"), "expected a step along one axis, e.g. [0.02, 0, 0]"));
        };
        if step[axis] < 0.0 {
            return Err(cx.err(&p.key("step"), "expected a positive step (the row runs towards `row_end`)"));
        }
        let end = cx.finite(&p.key("row_end"), d.row_end)?;
        if start[axis] >= end {
            return Err(
                cx.err(&p.key("row_end"), format!("expected a value above the start's {}, got {end}", start[axis]))
            );
        }
        let radii = self.layered_fill_radii(p, d.count, d.radius_min, d.radius_max)?;
        let s = self.species_index(&p.key("species"), d.species.as_deref())?;
        let mut placed = 0u64;
        let mut row = start;
        while placed <= d.count {
            let mut x = row;
            while x[axis] < end {
                if sim.escape_policy() == EscapePolicy::Error {
                    self.inside(sim, &p.key("start"), x)?;
                }
                let r = radii.sample(sim.rng());
                sim.add_particle(Particle::new(x, r).with_species(s)).map_err(|e| cx.err(p, e.to_string()))?;
                placed += 1;
                if placed > 50_000_000 {
                    return Err(cx.err(&p.key("step"), "more than 5e7 particles: enlarge `step` or lower `count`"));
                }
                x += step;
            }
            row += row_step;
        }
        Ok(())
    }

    fn ring_fill(&self, sim: &mut Simulation, p: &FieldPath, d: &RingFillDef) -> R<()> {
        let cx = &self.cx;
        let c = DVec2::from(d.centre);
        if !c.is_finite() {
            return Err(cx.err(&p.key("centre"), "expected a finite [x, y]"));
        }
        let mut z = cx.finite(&p.key("z_start"), d.z_start)?;
        let z_step = cx.positive(&p.key("z_step"), d.z_step)?;
        let ring_radius = cx.positive(&p.key("ring_radius"), d.ring_radius)?;
        let ring_step = cx.positive(&p.key("ring_step"), d.ring_step)?;
        let spacing = cx.positive(&p.key("spacing"), d.spacing)?;
        if ring_radius / ring_step > 1e4 || std::f64::consts::TAU * ring_radius / spacing > 1e6 {
            return Err(cx.err(&p.key("spacing"), "more than 1e4 rings or 1e6 particles per ring: enlarge the steps"));
        }
        let radii = self.layered_fill_radii(p, d.count, d.radius_min, d.radius_max)?;
        let vmin = d.velocity_min.map(|v| cx.vector(&p.key("velocity_min"), v)).transpose()?.unwrap_or(DVec3::ZERO);
        let vmax = d.velocity_max.map(|v| cx.vector(&p.key("velocity_max"), v)).transpose()?.unwrap_or(DVec3::ZERO);
        let s = self.species_index(&p.key("species"), d.species.as_deref())?;
        let mut placed = 0u64;
        while placed <= d.count {
            let mut rho = ring_radius;
            while rho > 0.0 {
                let n = ((std::f64::consts::TAU * rho / spacing).floor() as usize).max(1);
                for k in 0..n {
                    let phi = std::f64::consts::TAU * k as f64 / n as f64;
                    let r = radii.sample(sim.rng());
                    let mut v = DVec3::ZERO;
                    for a in 0..3 {
                        if vmax[a] != vmin[a] {
                            v[a] = vmin[a] + (vmax[a] - vmin[a]) * sim.rng().random::<f64>();
                        }
                    }
                    let x = DVec3::new(c.x + rho * phi.cos(), c.y + rho * phi.sin(), z);
                    if sim.escape_policy() == EscapePolicy::Error {
                        self.inside(sim, &p.key("z_start"), x)?;
                    }
                    sim.add_particle(Particle::new(x, r).with_species(s).with_velocity(v))
                        .map_err(|e| cx.err(p, e.to_string()))?;
                    placed += 1;
                }
                rho -= ring_step;
            }
            z += z_step;
        }
        Ok(())
    }

    fn rough_base(&self, sim: &mut Simulation, p: &FieldPath, d: &RoughBaseDef) -> R<()> {
        let cx = &self.cx;
        let (lo, hi) = (DVec2::from(d.min), DVec2::from(d.max));
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(cx.err(&p.key("min"), "expected finite corners"));
        }
        if !(hi.x > lo.x && hi.y > lo.y) {
            return Err(cx.err(&p.key("max"), format!("expected max > min in x and y, got {lo} .. {hi}")));
        }
        let z = cx.finite(&p.key("z"), d.z)?;
        let r = cx.positive(&p.key("radius"), d.radius)?;
        let max_failed = d.max_failed.unwrap_or(500);
        if !(1..=1_000_000).contains(&max_failed) {
            return Err(cx.err(&p.key("max_failed"), format!("expected a whole number in [1, 1e6], got {max_failed}")));
        }
        self.inside(sim, &p.key("min"), DVec3::new(lo.x, lo.y, z))?;
        self.inside(sim, &p.key("max"), DVec3::new(hi.x, hi.y, z))?;
        let s = self.species_index(&p.key("species"), d.species.as_deref())?;
        let per = sim.periodicity().periodic;
        let len = hi - lo;
        // Each particle excludes a disk of area pi (2r)^2 from the others' centres: at most
        // area / (pi r^2) particles.
        let bound = len.x * len.y / (std::f64::consts::PI * r * r);
        if bound > 2e5 {
            return Err(cx.err(
                &p.key("radius"),
                format!(
                    "radius {r} in a {} x {} region: up to {bound:.3e} particles, expected at most 2e5",
                    len.x, len.y
                ),
            ));
        }
        let base =
            mercury_core::boundaries::rough_base(sim, (lo.x, lo.y), (len.x, len.y), z, r, [per[0], per[1]], max_failed);
        for x in base {
            sim.add_particle(Particle::new(x, r).with_species(s).fixed()).map_err(|e| cx.err(p, e.to_string()))?;
        }
        Ok(())
    }

    /// The radii of a `row_fill` or `ring_fill` (uniform in `[radius_min, radius_max]`), after
    /// checking its `count`.
    fn layered_fill_radii(&self, p: &FieldPath, count: u64, rmin: f64, rmax: f64) -> R<RadiusDistribution> {
        let cx = &self.cx;
        if count > 50_000_000 {
            return Err(cx.err(&p.key("count"), format!("expected at most 5e7 particles, got {count}")));
        }
        let rmin = cx.positive(&p.key("radius_min"), rmin)?;
        let rmax = cx.positive(&p.key("radius_max"), rmax)?;
        RadiusDistribution::uniform(rmin, rmax).map_err(|e| cx.err(&p.key("radius_max"), e.to_string()))
    }

    fn radii(
        &self,
        p: &FieldPath,
        r: Option<f64>,
        rmin: Option<f64>,
        rmax: Option<f64>,
        what: &str,
    ) -> R<RadiusDistribution> {
        let cx = &self.cx;
        match (r, rmin, rmax) {
            (Some(r), None, None) => RadiusDistribution::monodisperse(cx.positive(&p.key("radius"), r)?)
                .map_err(|e| cx.err(&p.key("radius"), e.to_string())),
            (None, Some(a), Some(b)) => {
                let a = cx.positive(&p.key("radius_min"), a)?;
                let b = cx.positive(&p.key("radius_max"), b)?;
                if b < a {
                    return Err(
                        cx.err(&p.key("radius_max"), format!("expected radius_max >= radius_min ({a}), got {b}"))
                    );
                }
                RadiusDistribution::uniform(a, b).map_err(|e| cx.err(&p.key("radius_max"), e.to_string()))
            }
            _ => Err(cx.err(p, format!("{what} needs either `radius` or both `radius_min` and `radius_max`"))),
        }
    }

    fn insertion(&self, sim: &mut Simulation, p: &FieldPath, d: &InsertionDef, fresh: bool) -> R<RunInsertion> {
        let cx = &self.cx;
        let given = [
            ("min", d.min.is_some()),
            ("max", d.max.is_some()),
            ("centre", d.centre.is_some()),
            ("bottom_radius", d.bottom_radius.is_some()),
            ("top_radius", d.top_radius.is_some()),
            ("height", d.height.is_some()),
        ];
        let region = match d.kind {
            InsertionKind::Box => {
                let takes = "`min` and `max`";
                cx.only(p, &given, &["min", "max"], "kind \"box\"", takes)?;
                let need = |k: &str, v: Option<Vector>| -> R<Vector> {
                    v.ok_or_else(|| cx.err(p, format!("kind \"box\" needs `{k}` (it takes {takes})")))
                };
                let (min, max) = (need("min", d.min)?, need("max", d.max)?);
                let (min, max) = self.region(sim, p, min, max)?;
                InsertionRegion::Box { min, max }
            }
            InsertionKind::Hopper => {
                let takes = "`centre`, `bottom_radius`, `top_radius` and `height`";
                let what = "kind \"hopper\"";
                cx.only(p, &given, &["centre", "bottom_radius", "top_radius", "height"], what, takes)?;
                let c = d.centre.ok_or_else(|| cx.err(p, format!("{what} needs `centre` (it takes {takes})")))?;
                let centre = cx.vector(&p.key("centre"), c)?;
                let bottom_radius = cx.positive(
                    &p.key("bottom_radius"),
                    cx.required(p, "bottom_radius", d.bottom_radius, what, takes)?,
                )?;
                let top_radius =
                    cx.positive(&p.key("top_radius"), cx.required(p, "top_radius", d.top_radius, what, takes)?)?;
                let height = cx.positive(&p.key("height"), cx.required(p, "height", d.height, what, takes)?)?;
                InsertionRegion::Hopper { centre, bottom_radius, top_radius, height }
            }
        };
        let radii = self.radii(p, d.radius, d.radius_min, d.radius_max, "an insertion")?;
        let species = self.species_index(&p.key("species"), d.species.as_deref())?;
        let core = |k: &'static str| move |e: mercury_core::CoreError| cx.err(&p.key(k), e.to_string());
        let mut b = InsertionBoundary::new(region, radii, species).map_err(core("kind"))?;
        if d.count.is_none() && d.rate.is_none() {
            return Err(cx.err(p, "an insertion needs a `count`, a `rate`, or both"));
        }
        if d.start.is_some() && d.rate.is_none() {
            return Err(cx.err(&p.key("start"), "a `start` needs a `rate`"));
        }
        if let Some(n) = d.count {
            if n > 50_000_000 {
                return Err(cx.err(&p.key("count"), format!("expected at most 5e7 particles, got {n}")));
            }
            b = b.up_to(n);
        }
        if let Some(rate) = d.rate {
            let rate = cx.positive(&p.key("rate"), rate)?;
            let start = cx.finite(&p.key("start"), d.start.unwrap_or(0.0))?;
            b = b.at_rate(rate, start).map_err(core("rate"))?;
        }
        if let Some(v) = d.velocity {
            b = b.with_velocity(cx.vector(&p.key("velocity"), v)?).map_err(core("velocity"))?;
        }
        if let Some(m) = d.max_failed {
            if m > 1_000_000 {
                return Err(cx.err(&p.key("max_failed"), format!("expected a whole number in [1, 1e6], got {m}")));
            }
            b = b.with_max_failed(m).map_err(core("max_failed"))?;
        }
        let until = d.until.map(|u| cx.finite(&p.key("until"), u)).transpose()?;
        let at_start = d.at_start.unwrap_or(true);
        let during_run = d.during_run.unwrap_or(true);
        if !at_start && !during_run {
            return Err(cx.err(&p.key("during_run"), "`at_start` and `during_run` are both false: nothing is inserted"));
        }
        if d.complete_at_start == Some(true) && !(at_start && d.count.is_some()) {
            return Err(cx.err(&p.key("complete_at_start"), "`complete_at_start` needs `at_start` and a `count`"));
        }
        if during_run {
            // The time-step analysis at the start of the run includes what it will insert.
            b.announce(sim).map_err(core("species"))?;
        }
        if at_start && fresh {
            b.insert(sim).map_err(core("species"))?;
            if d.complete_at_start == Some(true) && !b.is_done() {
                return Err(cx.err(
                    p,
                    format!(
                        "could place only {} of {} particles in the region; enlarge the region, lower `count` or raise \
                         `max_failed`",
                        b.inserted(),
                        d.count.unwrap_or(0)
                    ),
                ));
            }
        }
        Ok(RunInsertion { boundary: b, during_run, until, count: d.count })
    }

    fn deletion(&self, p: &FieldPath, d: &DeletionDef) -> R<RunDeletion> {
        let cx = &self.cx;
        let given = [
            ("normal", d.normal.is_some()),
            ("position", d.position.is_some()),
            ("min", d.min.is_some()),
            ("max", d.max.is_some()),
        ];
        let core = |k: &'static str| move |e: mercury_core::CoreError| cx.err(&p.key(k), e.to_string());
        let boundary = match d.kind {
            DeletionKind::Plane => {
                let takes = "`normal` and `position`";
                let what = "kind \"plane\"";
                cx.only(p, &given, &["normal", "position"], what, takes)?;
                let n = d.normal.ok_or_else(|| cx.err(p, format!("{what} needs `normal` (it takes {takes})")))?;
                let n = cx.nonzero(&p.key("normal"), n)?;
                let pos = cx.finite(&p.key("position"), cx.required(p, "position", d.position, what, takes)?)?;
                DeletionBoundary::plane(n, pos).map_err(core("normal"))?
            }
            DeletionKind::Box => {
                let takes = "`min` and `max`";
                let what = "kind \"box\"";
                cx.only(p, &given, &["min", "max"], what, takes)?;
                let need = |k: &str, v: Option<Vector>| -> R<DVec3> {
                    cx.vector(&p.key(k), v.ok_or_else(|| cx.err(p, format!("{what} needs `{k}` (it takes {takes})")))?)
                };
                DeletionBoundary::cuboid(need("min", d.min)?, need("max", d.max)?).map_err(core("max"))?
            }
        };
        let active_from = cx.finite(&p.key("active_from"), d.active_from.unwrap_or(0.0))?;
        let discharge = match &d.discharge {
            None => None,
            Some(dd) => {
                let dp = p.key("discharge");
                let outlet = dd.outlet.map(|o| cx.positive(&dp.key("outlet"), o)).transpose()?;
                let radius = dd.radius.map(|r| cx.positive(&dp.key("radius"), r)).transpose()?;
                if let Some(b) = &dd.bulk_density {
                    let bp = dp.key("bulk_density");
                    cx.positive(&bp.key("radius"), b.radius)?;
                    cx.finite(&bp.key("z_min"), b.z_min)?;
                    cx.non_negative(&bp.key("top_margin"), b.top_margin)?;
                }
                Some((outlet, radius, dd.bulk_density))
            }
        };
        if d.stop_count == Some(0) {
            return Err(cx.err(&p.key("stop_count"), "expected a whole number >= 1, got 0"));
        }
        let stop_idle = d.stop_idle.map(|t| cx.positive(&p.key("stop_idle"), t)).transpose()?;
        Ok(RunDeletion {
            boundary,
            active_from,
            discharge,
            stop_count: d.stop_count,
            stop_idle,
            activated: false,
            last_removal: 0.0,
            bulk_density: f64::NAN,
            opening: None,
        })
    }

    fn profile(&self, sim: &Simulation, p: &FieldPath, d: &ProfileDef) -> R<RunProfile> {
        let cx = &self.cx;
        let axis = match d.axis {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        };
        let lo = cx.finite(&p.key("min"), d.min)?;
        let hi = cx.finite(&p.key("max"), d.max)?;
        if hi <= lo {
            return Err(cx.err(&p.key("max"), format!("expected max > min ({lo}), got {hi}")));
        }
        if d.bins == 0 || d.bins > 1_000_000 {
            return Err(cx.err(&p.key("bins"), format!("expected a whole number in [1, 1e6], got {}", d.bins)));
        }
        let post = |k: &'static str| move |e: mercury_post::PostError| cx.err(&p.key(k), e.to_string());
        let mut settings =
            mercury_post::ProfileSettings::from_domain(sim, axis, lo, hi, d.bins as usize).map_err(post("axis"))?;
        if let Some(a) = d.area {
            settings.area = cx.positive(&p.key("area"), a)?;
        }
        settings.include_fixed = d.include_fixed.unwrap_or(false);
        let acc = mercury_post::ProfileAccumulator::new(settings).map_err(post("bins"))?;
        let from = cx.non_negative(&p.key("from"), d.from.unwrap_or(0.0))?;
        let interval = cx.positive(&p.key("interval"), d.interval)?;
        Ok(RunProfile { acc, from, interval, next_sample: 0.0 })
    }

    fn change(&self, p: &FieldPath, c: &SpeciesChangeDef, sim: &Simulation) -> R<Change> {
        let cx = &self.cx;
        let time = cx.finite(&p.key("time"), c.time)?;
        let species = self.species_index(&p.key("species"), Some(&c.species))?;
        if !matches!(sim.species().get(species).map(|s| s.normal), Some(NormalModel::LinearViscoelastic(_))) {
            return Err(cx.err(&p.key("species"), "a species_change applies to a species with law \"linear\" only"));
        }
        if c.stiffness.is_none() && c.dissipation.is_none() {
            return Err(cx.err(p, "a species_change needs `stiffness` or `dissipation` (or both)"));
        }
        let stiffness = c.stiffness.map(|k| cx.positive(&p.key("stiffness"), k)).transpose()?;
        let dissipation = c.dissipation.map(|g| cx.non_negative(&p.key("dissipation"), g)).transpose()?;
        Ok(Change { time, species, stiffness, dissipation })
    }

    /// `[track]`: ids that name particles present at the start (or, with an `[[insertion]]`,
    /// any id: inserted particles get the next ids), at least one; `every >= 1`.
    fn track(&self, sim: &Simulation, p: &FieldPath, t: &TrackDef, data_every: u64) -> R<(Vec<u64>, u64)> {
        let cx = &self.cx;
        if t.ids.is_empty() {
            return Err(cx.err(&p.key("ids"), "expected at least one particle id"));
        }
        if self.f.insertion.is_empty() {
            let present = sim.particles().id();
            for (k, id) in t.ids.iter().enumerate() {
                if !present.contains(id) {
                    return Err(cx.err(
                        &p.key("ids").index(k),
                        format!(
                            "no particle has id {id}: the scene's {} have ids 0 .. {}",
                            mercury_fmt::count(present.len(), "particle"),
                            present.len().saturating_sub(1)
                        ),
                    ));
                }
            }
        }
        let every = cx.save_count(&p.key("every"), t.every.unwrap_or(data_every))?;
        Ok((t.ids.clone(), every))
    }

    fn output(&self) -> R<(OutputSettings, Option<VtkFormat>)> {
        let cx = &self.cx;
        let o = &self.f.output;
        let p = self.root().key("output");
        let every = cx.save_count(&p.key("save_count"), o.save_count.unwrap_or(500))?;
        let files =
            o.files.clone().unwrap_or_else(|| vec![FileName::Data, FileName::Fstat, FileName::Ene, FileName::Restart]);
        let spec = |file: FileName, key: &str, n: Option<u64>| -> R<FileSpec> {
            let n = match n {
                Some(n) => cx.save_count(&p.key(key), n)?,
                None => every,
            };
            Ok(if files.contains(&file) { FileSpec::every(n) } else { FileSpec::none() })
        };
        let settings = OutputSettings {
            data: spec(FileName::Data, "data_save_count", o.data_save_count)?,
            fstat: spec(FileName::Fstat, "fstat_save_count", o.fstat_save_count)?,
            ene: spec(FileName::Ene, "ene_save_count", o.ene_save_count)?,
            restart: spec(FileName::Restart, "restart_save_count", o.restart_save_count)?,
        };
        if !settings.fstat_matches_data() {
            let key = if o.fstat_save_count.is_some() { "fstat_save_count" } else { "data_save_count" };
            return Err(cx.err(
                &p.key(key),
                format!(
                    "the .fstat interval ({}) differs from the .data interval ({}): MercuryCG's fstatistics pairs \
                     the records of the two files by their order, so .fstat is written with every .data record; \
                     give both the same interval, or leave one file out",
                    settings.fstat.save_count, settings.data.save_count
                ),
            ));
        }
        let vtk = match (o.vtk.unwrap_or(false), o.vtk_format) {
            (true, f) => Some(match f.unwrap_or(VtkFormatName::Ascii) {
                VtkFormatName::Ascii => VtkFormat::Ascii,
                VtkFormatName::Binary => VtkFormat::Binary,
            }),
            (false, Some(_)) => return Err(cx.err(&p.key("vtk_format"), "`vtk_format` needs `vtk = true`")),
            (false, None) => None,
        };
        Ok((settings, vtk))
    }
}
