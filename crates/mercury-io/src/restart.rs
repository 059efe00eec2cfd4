//! `.restart` files: the complete state of a run.
//!
//! A restart file is MercuryDPM 1.0's restart file, which MercuryDPM's own reader
//! (`DPMBase::read`, `MercuryBase::read`) accepts as it is, followed by a *trailing block* with
//! what only mercury has:
//!
//! ```text
//! MercuryDPM 1.0 name NAME revision mercury-X repository mercury
//! dataFile    fileType ONE_FILE saveCount 500 counter 3 lastSavedTimeStep 1000
//! fStatFile   ...   eneFile ...   restartFile ...
//! statFile    fileType NO_FILE saveCount 500 counter 0
//! interactionFile fileType NO_FILE saveCount 0 counter 0
//! xMin .. xMax .. yMin .. yMax .. zMin .. zMax ..
//! timeStep dt time t ntimeSteps n timeMax T
//! systemDimensions 3 particleDimensions 3 gravity gx gy gz backgroundDrag 0
//! Species N            (each species, then its mixed species with every lower one)
//! Walls N              (position + orientation layout, see `wall_io`)
//! Boundaries N         (PeriodicBoundary per periodic axis, or a LeesEdwardsBoundary)
//! Particles N          (BaseParticle ... radius r invMass m timeStamp 0; fixed: invMass 0)
//! Interactions N       (typed interactions, see `interaction_io`)
//! mercury restart 2    (the trailing block: MercuryDPM stops reading before it)
//! [settings]           integrator, random generator state, skin, escape policy, overlap
//!                      limit, fileLengths
//! [species]            the species with mercury's exact keys (Hertz `noTension`, JKR reach)
//! [walls]              the walls exactly (n . r = p planes, motion, activity window, clock)
//! [particles]          what a particle line cannot say: invInertia, xi, fixed (exceptions)
//! [interactions]       per interaction: the normal/tangential force split, image, history
//! [NAME]               sections added by other code ([`RestartSection`]) and the hooks'
//!                      state (`[run]`, `[scene.toml]`, `[scene.actions]`, `[chute]`, ...;
//!                      see `state_io`)
//! ```
//!
//! Every number is written with the fewest digits that read back to the identical `f64`
//! (MercuryDPM writes 15 digits; its `operator>>` reads the longer numbers to the same
//! doubles), so a run continued from a restart file is bit-identical to an uninterrupted one.
//! MercuryDPM reads the first line after the interactions and parses it only when it starts
//! with `hGrid`, then stops: the trailing block is never seen by it.
//!
//! A restart written by MercuryDPM has no trailing block; mercury reads it with MercuryDPM's
//! meaning (masses from the species density, `invMass 0` fixed, the force split from the
//! contact geometry, particles outside the domain left alone) and keeps what it does not model
//! (the statFile and interactionFile lines, the VTK, random and xballs settings, boundaries
//! other than periodic ones, the hGrid and driver lines) to write it back unchanged
//! ([`MercuryDpmExtras`]).

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use mercury_core::contact::PairLaw;
use mercury_core::{
    Dimension, EscapePolicy, Integrator, PairContact, ParticleState, Pcg64, Simulation, WallContactRecord,
    particle_inertia, particle_mass,
};

use crate::interaction_io::{self, BodyInteraction, BodyPartner, Exact};
use crate::num::fmt_exact as x;
use crate::output::{FileKind, FileSpec, OutputSettings};
use crate::parse::{Lines, Tokens};
use crate::species_io::{self, SpeciesLine};
use crate::wall_io;
use crate::{IoError, read_text};

/// Version tag written after `revision` on the first line.
pub const WRITER: &str = concat!("mercury-", env!("CARGO_PKG_VERSION"));

/// Layout of mercury's restart files: 2 is MercuryDPM's layout plus the trailing block. Layout
/// 1 (mercury before MercuryDPM-compatible restarts: four file lines, `integrator` on the
/// dimension line, a `periodic` line) is refused with a message naming it.
pub const RESTART_LAYOUT: u32 = 2;

/// The first line of the trailing block.
const MARKER_WORDS: [&str; 2] = ["mercury", "restart"];

/// The trailing block's sections that this crate writes and reads itself; other code cannot
/// use these names.
pub const RESERVED_SECTIONS: [&str; 5] = mercury_core::RESERVED_SECTION_NAMES;

fn v3(v: DVec3) -> String {
    format!("{} {} {}", x(v.x), x(v.y), x(v.z))
}

/// Lengths in bytes of the `.data`, `.fstat` and `.ene` files when a restart file was written
/// (after flushing them), stored in the trailing block as `fileLengths D F E`, followed by
/// `EXT L` for each trajectory or binary file written with them (`xyz`, `dump`, `mbin`:
/// `fileLengths D F E xyz L1 mbin L2`). A resumed run cuts the files back to these lengths, so
/// records written after the restart point by a run that was then killed do not appear twice.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FileLengths {
    /// `NAME.data`.
    pub data: u64,
    /// `NAME.fstat`.
    pub fstat: u64,
    /// `NAME.ene`.
    pub ene: u64,
    /// Other files by extension (`xyz`, `dump`, `mbin`), in the order written.
    pub others: Vec<(String, u64)>,
}

/// One line of a [`RestartSection`]: its text and, when it was read from a file, its line
/// number (0 otherwise), for error messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SectionLine {
    /// Line number in the file (1-based; 0 when not read from a file).
    pub line: usize,
    /// The text, without the newline.
    pub text: String,
}

/// A named section of the restart's trailing block, `[name]` followed by its lines, for state
/// other code (drivers, the scene runtime) keeps across a restart. Names are letters, digits,
/// `_`, `-` and `.`, other than [`RESERVED_SECTIONS`]; lines are single, non-empty lines that do
/// not start with `[`. The content is free: each section's owner writes and parses it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RestartSection {
    name: String,
    lines: Vec<SectionLine>,
}

fn section_error(section: &str, message: impl Into<String>) -> IoError {
    IoError::Section { section: section.to_string(), message: message.into() }
}

impl RestartSection {
    /// An empty section called `name` (see the type for the rules).
    pub fn new(name: impl Into<String>) -> Result<Self, IoError> {
        let name = name.into();
        let valid = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
        if !valid {
            return Err(section_error(&name, "a section name is letters, digits, '_', '-' and '.'"));
        }
        if RESERVED_SECTIONS.contains(&name.as_str()) {
            return Err(section_error(&name, format!("the names {} are mercury's own", RESERVED_SECTIONS.join(", "))));
        }
        Ok(Self { name, lines: Vec::new() })
    }

    /// Appends a line.
    pub fn push(&mut self, text: impl Into<String>) -> Result<(), IoError> {
        let text = text.into();
        let t = text.trim();
        if t.is_empty() || t.starts_with('[') || text.contains(['\n', '\r']) {
            return Err(section_error(
                &self.name,
                format!("a line must be one non-empty line not starting with '[', found {text:?}"),
            ));
        }
        self.lines.push(SectionLine { line: 0, text: t.to_string() });
        Ok(())
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The lines, in order.
    pub fn lines(&self) -> &[SectionLine] {
        &self.lines
    }

    /// A format error at `line` of this section in the file `path`, naming `field` (for the
    /// section's owner, when it parses the lines).
    pub fn error(&self, path: &Path, line: &SectionLine, field: &str, message: impl Into<String>) -> IoError {
        IoError::Format { path: path.to_path_buf(), line: line.line, field: field.to_string(), message: message.into() }
    }
}

/// MercuryDPM content mercury does not model, kept from a restart file to be written back
/// unchanged (so MercuryDPM continuing mercury's file finds its own settings again). Empty for
/// runs that mercury started.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MercuryDpmExtras {
    /// The `statFile` line, where it differs from mercury's (`NO_FILE`).
    pub stat_file: Option<String>,
    /// The `interactionFile` line, where it differs from mercury's (`NO_FILE`) or is absent
    /// (`Some("")`).
    pub interaction_file: Option<String>,
    /// The dimension line after `backgroundDrag b`: MercuryDPM's `writeVTK`, `random`,
    /// `xBallsArguments` groups.
    pub dimension_tail: Option<String>,
    /// Boundary lines other than periodic and Lees-Edwards ones (insertion boundaries, ...),
    /// written after mercury's own.
    pub boundaries: Vec<String>,
    /// Lines after the interactions: the `hGrid` line, a driver's own line (`Chute::write`).
    pub tail: Vec<String>,
    /// Species given in MercuryDPM's full friction class (`...FrictionSpecies`) with zero
    /// rolling and torsion parts, which mercury holds as sliding laws: written back in that
    /// class (with zero parts, and rolling and torsion springs in their interactions).
    pub full_friction: Vec<usize>,
}

impl MercuryDpmExtras {
    /// Whether there is nothing to keep.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// What a restart file holds beyond the simulation and the output settings.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RestartExtras {
    /// Sections of the trailing block added by other code, in the order they are written.
    pub sections: Vec<RestartSection>,
    /// MercuryDPM content kept from the file the run was read from.
    pub mercurydpm: MercuryDpmExtras,
}

impl RestartExtras {
    /// The section called `name`, if any.
    pub fn section(&self, name: &str) -> Option<&RestartSection> {
        self.sections.iter().find(|s| s.name == name)
    }

    /// Sets a section: replaces the one of the same name, or appends it.
    pub fn set_section(&mut self, section: RestartSection) {
        match self.sections.iter_mut().find(|s| s.name == section.name) {
            Some(s) => *s = section,
            None => self.sections.push(section),
        }
    }
}

/// Who wrote a restart file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RestartSource {
    /// Mercury (the file has the trailing block).
    Mercury,
    /// MercuryDPM (no trailing block): read with MercuryDPM's meaning.
    MercuryDpm,
}

/// A run read back from a restart file.
#[derive(Debug)]
pub struct Restart {
    /// The simulation, marked as restarted.
    pub sim: Simulation,
    /// The output settings it was written with.
    pub settings: OutputSettings,
    /// The lengths of the other output files when it was written (absent in MercuryDPM's
    /// restart files).
    pub file_lengths: Option<FileLengths>,
    /// Other code's sections and the MercuryDPM content kept for writing back.
    pub extras: RestartExtras,
    /// Who wrote the file.
    pub source: RestartSource,
    /// What was read but is not modelled (a MercuryDPM boundary mercury does not run, ...),
    /// one sentence each, for the user.
    pub notes: Vec<String>,
}

// ----- writing -----

/// Serialises the complete state of `sim` and the output settings.
pub fn write_restart(sim: &Simulation, settings: &OutputSettings) -> String {
    write_restart_with(sim, settings, None, &RestartExtras::default())
}

/// Serialises the complete state of `sim`, the output settings and (if given) the lengths of
/// the other output files at this point.
pub fn write_restart_with_lengths(sim: &Simulation, settings: &OutputSettings, lengths: Option<FileLengths>) -> String {
    write_restart_with(sim, settings, lengths, &RestartExtras::default())
}

fn file_line(out: &mut String, key: &str, spec: &FileSpec) {
    let _ =
        write!(out, "{key:<11} fileType {} saveCount {} counter {}", spec.kind.name(), spec.save_count, spec.counter);
    if let Some(s) = spec.last_saved {
        let _ = write!(out, " lastSavedTimeStep {s}");
    }
    out.push('\n');
}

/// Mercury's own `statFile` and `interactionFile` lines (it writes neither file).
fn default_stat_line(save_count: u64) -> String {
    format!("statFile    fileType NO_FILE saveCount {save_count} counter 0")
}

const DEFAULT_INTERACTION_LINE: &str = "interactionFile fileType NO_FILE saveCount 0 counter 0";

/// Inverse mass and inertia a particle of `species` and `radius` gets from its species (as
/// `Simulation::add_particle` computes them; both 0 when fixed).
fn default_inverse_mass(sim: &Simulation, species: usize, radius: f64, fixed: bool) -> (f64, f64) {
    if fixed {
        return (0.0, 0.0);
    }
    let rho = sim.species().get(species).map_or(0.0, |s| s.density);
    let m = particle_mass(rho, radius, sim.particle_dimension());
    (1.0 / m, 1.0 / particle_inertia(m, radius, sim.particle_dimension()))
}

/// The shift of periodic image `s` (as the core's `Periodicity::shift`).
fn image_shift(sim: &Simulation, s: [i8; 3]) -> DVec3 {
    let per = sim.periodicity();
    let l = per.lengths();
    let mut d = DVec3::new(f64::from(s[0]) * l.x, f64::from(s[1]) * l.y, f64::from(s[2]) * l.z);
    if let Some(le) = &per.lees_edwards {
        d.x += f64::from(s[1]) * le.shift;
    }
    d
}

fn unit_or_zero(d: DVec3) -> (DVec3, f64) {
    let dist = d.length();
    if dist > 0.0 { (d / dist, dist) } else { (DVec3::ZERO, 0.0) }
}

/// Serialises the complete state of `sim`, the output settings, the lengths of the other
/// output files (if given) and `extras` (other code's sections, MercuryDPM content kept).
pub fn write_restart_with(
    sim: &Simulation,
    settings: &OutputSettings,
    lengths: Option<FileLengths>,
    extras: &RestartExtras,
) -> String {
    let p = sim.particles();
    let mdpm = &extras.mercurydpm;
    let mut o = String::with_capacity(1024 + 400 * p.len());
    let _ = writeln!(o, "MercuryDPM 1.0 name {} revision {WRITER} repository mercury", sim.name());
    file_line(&mut o, "dataFile", &settings.data);
    file_line(&mut o, "fStatFile", &settings.fstat);
    file_line(&mut o, "eneFile", &settings.ene);
    file_line(&mut o, "restartFile", &settings.restart);
    let _ = writeln!(o, "{}", mdpm.stat_file.clone().unwrap_or_else(|| default_stat_line(settings.data.save_count)));
    match mdpm.interaction_file.as_deref() {
        None => {
            let _ = writeln!(o, "{DEFAULT_INTERACTION_LINE}");
        }
        Some("") => {}
        Some(line) => {
            let _ = writeln!(o, "{line}");
        }
    }
    let (lo, hi) = (sim.domain_min(), sim.domain_max());
    let _ = writeln!(
        o,
        "xMin {} xMax {} yMin {} yMax {} zMin {} zMax {}",
        x(lo.x),
        x(hi.x),
        x(lo.y),
        x(hi.y),
        x(lo.z),
        x(hi.z)
    );
    let _ = writeln!(
        o,
        "timeStep {} time {} ntimeSteps {} timeMax {}",
        x(sim.time_step()),
        x(sim.time()),
        sim.steps(),
        x(sim.time_max())
    );
    let _ = write!(
        o,
        "systemDimensions {} particleDimensions {} gravity {} backgroundDrag 0",
        sim.dimension().as_u8(),
        sim.particle_dimension().as_u8(),
        v3(sim.gravity())
    );
    if let Some(tail) = &mdpm.dimension_tail {
        let _ = write!(o, " {tail}");
    }
    o.push('\n');

    // A JKR law's MercuryDPM stiffness is given at the effective radius of two particles of
    // the mean radius.
    let mean_radius = if p.is_empty() { 1.0 } else { p.radius().iter().sum::<f64>() / p.len() as f64 };
    species_io::write_species_mdpm(&mut o, sim.species(), 0.5 * mean_radius, &mdpm.full_friction);

    let _ = writeln!(o, "Walls {}", sim.walls().len());
    for (i, w) in sim.walls().iter().enumerate() {
        wall_io::write_wall_mdpm(&mut o, i, w, sim.wall_forces()[i]);
    }

    let boundaries = boundary_lines(sim);
    let _ = writeln!(o, "Boundaries {}", boundaries.len() + mdpm.boundaries.len());
    for line in boundaries.iter().chain(&mdpm.boundaries) {
        let _ = writeln!(o, "{line}");
    }

    let _ = writeln!(o, "Particles {}", p.len());
    let mut particle_extras = String::new();
    for i in 0..p.len() {
        let s = p.state(i);
        let q = s.orientation;
        let _ = writeln!(
            o,
            "BaseParticle id {} indSpecies {} position {} orientation {} {} {} {} velocity {} angularVelocity {} force {} torque {} radius {} invMass {} timeStamp 0",
            s.id,
            s.species,
            v3(s.position),
            x(q.w),
            x(q.x),
            x(q.y),
            x(q.z),
            v3(s.velocity),
            v3(s.angular_velocity),
            v3(s.force),
            v3(s.torque),
            x(s.radius),
            x(s.inv_mass),
        );
        // What the body line does not say exactly: the inverse inertia where it is not the
        // species' (a hook changed the density), the user value, a fixed flag other than
        // invMass 0.
        let (_, ii) = default_inverse_mass(sim, s.species as usize, s.radius, s.fixed);
        let mut e = String::new();
        if s.inv_inertia.to_bits() != ii.to_bits() {
            let _ = write!(e, " invInertia {}", x(s.inv_inertia));
        }
        if let Some(xi) = s.xi {
            let _ = write!(e, " xi {}", x(xi));
        }
        if s.fixed != (s.inv_mass == 0.0) {
            let _ = write!(e, " fixed {}", u8::from(s.fixed));
        }
        if !e.is_empty() {
            let _ = writeln!(particle_extras, "id {}{e}", s.id);
        }
    }

    let exact_interactions = write_interactions(&mut o, sim, &mdpm.full_friction);
    for line in &mdpm.tail {
        let _ = writeln!(o, "{line}");
    }

    // The trailing block.
    let _ = writeln!(o, "{} {} {RESTART_LAYOUT}", MARKER_WORDS[0], MARKER_WORDS[1]);
    o.push_str("[settings]\n");
    let rng = serde_json::to_string(sim.rng_state()).expect("PCG state serialises");
    let _ = writeln!(o, "integrator {}", sim.integrator().name());
    let _ = writeln!(o, "random pcg64 {rng}");
    let _ = writeln!(o, "skin {}", x(sim.skin()));
    if sim.escape_policy() != EscapePolicy::Error {
        let _ = writeln!(o, "escape {}", sim.escape_policy().name());
    }
    // Written only when not the default; `off` is the check switched off (infinity).
    let limit = sim.overlap_limit();
    if limit.to_bits() != mercury_core::OVERLAP_LIMIT.to_bits() {
        let value = if limit.is_finite() { x(limit) } else { "off".to_string() };
        let _ = writeln!(o, "overlapLimit {value}");
    }
    if let Some(l) = lengths {
        let _ = write!(o, "fileLengths {} {} {}", l.data, l.fstat, l.ene);
        for (ext, len) in &l.others {
            let _ = write!(o, " {ext} {len}");
        }
        o.push('\n');
    }
    o.push_str("[species]\n");
    species_io::write_species(&mut o, sim.species());
    o.push_str("[walls]\n");
    for (i, w) in sim.walls().iter().enumerate() {
        wall_io::write_wall(&mut o, i, w, sim.wall_forces()[i], sim.wall_torques()[i], sim.time());
    }
    o.push_str("[particles]\n");
    o.push_str(&particle_extras);
    o.push_str("[interactions]\n");
    o.push_str(&exact_interactions);
    // Other code's sections, then the hooks' state (scene actions, accumulators, writer; see
    // `state_io`). A hook section set since the file was read replaces the extras' section of
    // that name (drivers pass a restart's extras on, so both hold it); one only read is
    // written only when the extras do not have it.
    let hooks = sim.hook_state();
    let write_hook = |o: &mut String, name: &str, s: &mercury_core::Section| {
        let _ = writeln!(o, "[{name}]");
        for l in &s.lines {
            let _ = writeln!(o, "{}", crate::state_io::encode_line(l));
        }
    };
    for s in &extras.sections {
        match hooks.section(&s.name).filter(|h| h.origin.is_none()) {
            Some(h) => write_hook(&mut o, &s.name, h),
            None => {
                let _ = writeln!(o, "[{}]", s.name);
                for l in &s.lines {
                    let _ = writeln!(o, "{}", l.text);
                }
            }
        }
    }
    for (name, h) in hooks.iter() {
        if extras.section(name).is_none() {
            write_hook(&mut o, name, h);
        }
    }
    o
}

/// MercuryDPM's boundary lines of the periodic cell: a `PeriodicBoundary` per periodic axis,
/// or a `LeesEdwardsBoundary` (x and y) and a `PeriodicBoundary` for z.
fn boundary_lines(sim: &Simulation) -> Vec<String> {
    let per = sim.periodicity();
    let (lo, hi) = (per.min, per.max);
    let mut lines = Vec::new();
    let mut axes: Vec<usize> = (0..3).filter(|&a| per.periodic[a]).collect();
    if let Some(le) = &per.lees_edwards {
        lines.push(format!(
            "LeesEdwardsBoundary id 0 left {} right {} down {} up {} shift {} vel {}",
            x(lo.x),
            x(hi.x),
            x(lo.y),
            x(hi.y),
            x(le.shift),
            x(le.velocity)
        ));
        axes.retain(|&a| a == 2);
    }
    for a in axes {
        let mut n = DVec3::ZERO;
        n[a] = 1.0;
        let id = lines.len();
        lines.push(format!(
            "PeriodicBoundary id {id} normal {} scaleFactor 1 distanceLeft {} distanceRight {} shift {}",
            v3(n),
            x(lo[a]),
            x(hi[a]),
            v3(n * (hi[a] - lo[a]))
        ));
    }
    lines
}

/// Writes the `Interactions` block and returns the trailing block's lines for it. Each pair
/// is written from the side of the particle with the lower id (MercuryDPM's `P`).
fn write_interactions(o: &mut String, sim: &Simulation, full_friction: &[usize]) -> String {
    // The class of a pair is that of its mixed species: the higher species index's.
    let spin = |a: u32, b: usize| full_friction.contains(&(a as usize).max(b));
    let p = sim.particles();
    let (ids, x_, r, sp) = (p.id(), p.position(), p.radius(), p.species());
    let (pairs, walls) = (sim.pair_contacts(), sim.wall_contacts());
    let _ = writeln!(o, "Interactions {}", pairs.len() + walls.len());
    let mut exact = String::new();
    for c in &pairs {
        let (i, j) = (c.i as usize, c.j as usize);
        let law = sim.species().pair(sp[i] as usize, sp[j] as usize);
        let spin = spin(sp[i], sp[j] as usize);
        let (n, dist) = unit_or_zero(x_[i] - (x_[j] + image_shift(sim, c.image)));
        let half = 0.5 * (r[i] + r[j] - dist);
        let f = n * c.normal_force + c.tangential_force;
        let (body, e, history) = if ids[i] < ids[j] {
            let body = BodyInteraction {
                p: ids[i],
                partner: BodyPartner::Particle(ids[j]),
                contact_point: Some(x_[i] - n * (r[i] - half)),
                force: f,
                torque: DVec3::ZERO,
                history: c.history,
            };
            (
                body,
                Exact {
                    normal_force: c.normal_force,
                    tangential_force: c.tangential_force,
                    image: c.image,
                    contact_normal: None,
                },
                c.history,
            )
        } else {
            // Seen from j: the normal and the force change sign, i is at the opposite image.
            let h = c.history.reversed();
            let body = BodyInteraction {
                p: ids[j],
                partner: BodyPartner::Particle(ids[i]),
                contact_point: Some(x_[j] + n * (r[j] - half)),
                force: -f,
                torque: DVec3::ZERO,
                history: h,
            };
            let image = c.image.map(|s| -s);
            (
                body,
                Exact {
                    normal_force: c.normal_force,
                    tangential_force: -c.tangential_force,
                    image,
                    contact_normal: None,
                },
                h,
            )
        };
        interaction_io::write_body(o, law, spin, sim.steps(), &body);
        interaction_io::write_exact(&mut exact, law, spin, &e, &history);
    }
    for c in &walls {
        let i = c.particle as usize;
        let wall = &sim.walls()[c.wall as usize];
        let law = sim.species().pair(sp[i] as usize, wall.species);
        let spin = spin(sp[i], wall.species);
        // The normal from the wall to the particle, at any distance (as `contact_details`).
        let (n, overlap) = match wall.contact_matching(x_[i], r[i], c.normal) {
            Some(wc) => (-wc.normal, r[i] - wc.distance),
            None => (DVec3::ZERO, 0.0),
        };
        let body = BodyInteraction {
            p: ids[i],
            partner: BodyPartner::Wall(u64::from(c.wall)),
            contact_point: Some(x_[i] - n * (r[i] - 0.5 * overlap)),
            force: n * c.normal_force + c.tangential_force,
            torque: DVec3::ZERO,
            history: c.history,
        };
        interaction_io::write_body(o, law, spin, sim.steps(), &body);
        // Which of a mesh's contacts with the particle this is.
        let contact_normal = wall.mesh().map(|_| c.normal);
        let e =
            Exact { normal_force: c.normal_force, tangential_force: c.tangential_force, image: [0; 3], contact_normal };
        interaction_io::write_exact(&mut exact, law, spin, &e, &c.history);
    }
    exact
}

// ----- reading -----

/// The trailing block: its own sections and the others.
#[derive(Default)]
struct Trailing<'a> {
    own: HashMap<&'static str, Vec<(usize, &'a str)>>,
    foreign: Vec<RestartSection>,
}

impl<'a> Trailing<'a> {
    fn get(&self, name: &str) -> Option<&Vec<(usize, &'a str)>> {
        self.own.get(name)
    }
}

/// A section being read: its name, the line of its header and its lines.
type OpenSection<'a> = (String, usize, Vec<(usize, &'a str)>);

/// Splits the trailing block (starting with its marker line at 1-based line `first`).
fn parse_trailing<'a>(path: &Path, text: &'a str, first: usize) -> Result<Trailing<'a>, IoError> {
    let err = |line: usize, field: &str, message: String| IoError::Format {
        path: path.to_path_buf(),
        line,
        field: field.to_string(),
        message,
    };
    let mut t = Trailing::default();
    let mut current: Option<OpenSection<'a>> = None;
    let mut seen = HashSet::new();
    let finish = |t: &mut Trailing<'a>, c: Option<OpenSection<'a>>| {
        if let Some((name, _, lines)) = c {
            match RESERVED_SECTIONS.iter().find(|r| **r == name) {
                Some(r) => {
                    t.own.insert(r, lines);
                }
                None => t.foreign.push(RestartSection {
                    name,
                    lines: lines.into_iter().map(|(line, s)| SectionLine { line, text: s.to_string() }).collect(),
                }),
            }
        }
    };
    for (k, raw) in text.lines().enumerate().skip(1) {
        let n = first + k;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(name) = line.strip_prefix('[') {
            let name =
                name.strip_suffix(']').ok_or_else(|| err(n, "section", format!("expected [name], found '{line}'")))?;
            let valid = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
            if !valid {
                return Err(err(n, "section", format!("invalid section name '{name}'")));
            }
            if !seen.insert(name.to_string()) {
                return Err(err(n, "section", format!("section [{name}] appears twice")));
            }
            finish(&mut t, current.take());
            current = Some((name.to_string(), n, Vec::new()));
        } else {
            match current.as_mut() {
                Some((_, _, lines)) => lines.push((n, line)),
                None => return Err(err(n, "section", format!("expected a [section] line, found '{line}'"))),
            }
        }
    }
    finish(&mut t, current.take());
    Ok(t)
}

/// The `[settings]` section.
#[derive(Default)]
struct Settings {
    integrator: Option<Integrator>,
    rng: Option<Pcg64>,
    skin: Option<f64>,
    escape: Option<EscapePolicy>,
    overlap_limit: Option<f64>,
    file_lengths: Option<FileLengths>,
}

fn parse_settings(path: &Path, lines: &[(usize, &str)]) -> Result<Settings, IoError> {
    let mut s = Settings::default();
    let mut seen = HashSet::new();
    for &(n, line) in lines {
        let mut t = Tokens::new(path, n, line);
        let key = t.word("settings")?;
        if !seen.insert(key) {
            return Err(t.err(key, "given twice"));
        }
        match key {
            "integrator" => {
                let name = t.word(key)?;
                s.integrator = Some(Integrator::from_name(name).ok_or_else(|| {
                    t.err(
                        key,
                        format!(
                            "unknown integrator '{name}' (VelocityVerlet, VelocityVerletHalfStep, SymplecticEuler, ForestRuth)"
                        ),
                    )
                })?);
            }
            "random" => {
                t.key("pcg64")?;
                let json = t.word(key)?;
                s.rng = Some(serde_json::from_str(json).map_err(|e| t.err(key, format!("invalid PCG64 state: {e}")))?);
            }
            "skin" => s.skin = Some(t.f64(key)?),
            "escape" => {
                let w = t.word(key)?;
                s.escape = Some(
                    EscapePolicy::from_name(w)
                        .ok_or_else(|| t.err(key, format!("expected error, delete or ignore, found '{w}'")))?,
                );
            }
            "overlapLimit" => {
                s.overlap_limit = Some(if t.peek() == Some("off") {
                    t.word(key)?;
                    f64::INFINITY
                } else {
                    t.f64(key)?
                });
            }
            "fileLengths" => {
                let (data, fstat, ene) = (t.u64(key)?, t.u64(key)?, t.u64(key)?);
                let mut others: Vec<(String, u64)> = Vec::new();
                while t.peek().is_some() {
                    let ext = t.word(key)?;
                    if !matches!(ext, "xyz" | "dump" | "mbin") || others.iter().any(|(e, _)| e == ext) {
                        return Err(t.err(key, format!("expected xyz, dump or mbin once each, found '{ext}'")));
                    }
                    others.push((ext.to_string(), t.u64(key)?));
                }
                s.file_lengths = Some(FileLengths { data, fstat, ene, others });
            }
            other => {
                return Err(t.err(
                    "settings",
                    format!("unknown setting '{other}' (integrator, random, skin, escape, overlapLimit, fileLengths)"),
                ));
            }
        }
        t.expect_end()?;
    }
    Ok(s)
}

/// Per-particle exceptions of `[particles]`: id -> (invInertia, xi, fixed).
type ParticleExtras = HashMap<u64, (Option<f64>, Option<f64>, Option<bool>)>;

fn parse_particle_extras(path: &Path, lines: &[(usize, &str)]) -> Result<ParticleExtras, IoError> {
    let mut m = ParticleExtras::new();
    for &(n, line) in lines {
        let mut t = Tokens::new(path, n, line);
        let id = t.kv_u64("id")?;
        let mut e = (None, None, None);
        while let Some(key) = t.peek() {
            match key {
                "invInertia" => e.0 = Some(t.kv_f64(key)?),
                "xi" => e.1 = Some(t.kv_f64(key)?),
                "fixed" => {
                    e.2 = Some(match t.kv_u64(key)? {
                        0 => false,
                        1 => true,
                        f => return Err(t.err(key, format!("expected 0 or 1, found {f}"))),
                    })
                }
                other => {
                    return Err(t.err("particles", format!("unexpected '{other}' (expected invInertia, xi or fixed)")));
                }
            }
        }
        if m.insert(id, e).is_some() {
            return Err(t.err("id", format!("particle id {id} listed twice")));
        }
    }
    Ok(m)
}

fn read_file_line(t: &mut Tokens, key: &str, revision: &str) -> Result<FileSpec, IoError> {
    t.key(key)?;
    if t.peek() == Some("name") {
        t.kv_word("name")?;
    }
    t.key("fileType")?;
    let kind_word = t.word("fileType")?;
    let kind = match kind_word {
        "MULTIPLE_FILES" | "MULTIPLE_FILES_PADDED" => {
            return Err(t.err("fileType", format!("{kind_word} is not supported: expected NO_FILE or ONE_FILE")));
        }
        w => FileKind::from_name(w)
            .ok_or_else(|| t.err("fileType", format!("expected NO_FILE or ONE_FILE, found '{kind_word}'")))?,
    };
    let save_count = t.kv_u64("saveCount")?;
    if save_count == 0 {
        return Err(t.err("saveCount", "expected an integer >= 1, found 0"));
    }
    // MercuryDPM always writes the counter; mercury's layout 1 did not.
    if t.peek() != Some("counter") && revision.starts_with("mercury") {
        return Err(layout_one(t, "counter", revision));
    }
    let counter = t.kv_u64("counter")?;
    let last_saved = if t.peek() == Some("lastSavedTimeStep") { Some(t.kv_u64("lastSavedTimeStep")?) } else { None };
    t.expect_end()?;
    Ok(FileSpec { kind, save_count, last_saved, counter })
}

/// Checks a file line mercury does not write itself (`statFile`, `interactionFile`) against
/// MercuryDPM's grammar (`File::read`).
fn check_other_file_line(t: &mut Tokens, key: &str) -> Result<(), IoError> {
    t.key(key)?;
    if t.peek() == Some("name") {
        t.kv_word("name")?;
    }
    t.key("fileType")?;
    let w = t.word("fileType")?;
    if !["NO_FILE", "ONE_FILE", "MULTIPLE_FILES", "MULTIPLE_FILES_PADDED"].contains(&w) {
        return Err(t.err("fileType", format!("expected a MercuryDPM file type, found '{w}'")));
    }
    t.kv_u64("saveCount")?;
    let counter = t.kv_u64("counter")?;
    if counter != 0 {
        t.kv_u64("lastSavedTimeStep")?;
    }
    t.expect_end()
}

fn count(t: &mut Tokens, key: &str) -> Result<usize, IoError> {
    let n = t.kv_u64(key)?;
    t.expect_end()?;
    usize::try_from(n).map_err(|_| t.err(key, "count too large"))
}

fn layout_one(t: &Tokens, field: &str, revision: &str) -> IoError {
    let revision = if revision.is_empty() { "an earlier mercury" } else { revision };
    t.err(
        field,
        format!(
            "this is a restart file of mercury's layout 1 (written by {revision}, before mercury wrote \
             MercuryDPM-compatible restarts); {WRITER} reads layout {RESTART_LAYOUT} and MercuryDPM's files: \
             finish the run with the version that wrote it"
        ),
    )
}

/// The periodicity read from the `Boundaries` block.
#[derive(Default)]
struct Boundaries {
    axes: [bool; 3],
    lees_edwards: Option<(f64, f64)>,
}

/// Reads a `PeriodicBoundary` or `LeesEdwardsBoundary` line into `b`; returns `false` for
/// other boundary types.
fn parse_boundary(t: &mut Tokens, sim: &Simulation, b: &mut Boundaries) -> Result<bool, IoError> {
    let kind = t.word("boundary type")?;
    if kind != "PeriodicBoundary" && kind != "LeesEdwardsBoundary" {
        return Ok(false);
    }
    t.kv_u64("id")?;
    if t.peek() == Some("groupID") {
        t.kv_u64("groupID")?;
    }
    let (lo, hi) = (sim.domain_min(), sim.domain_max());
    // The periodic cell is the domain in mercury.
    let matches = |a: usize, left: f64, right: f64| {
        let tol = 1e-9 * (hi[a] - lo[a]).abs().max(f64::MIN_POSITIVE);
        (left - lo[a]).abs() <= tol && (right - hi[a]).abs() <= tol
    };
    let axis_name = ["x", "y", "z"];
    if kind == "LeesEdwardsBoundary" {
        let (left, right) = (t.kv_f64("left")?, t.kv_f64("right")?);
        let (down, up) = (t.kv_f64("down")?, t.kv_f64("up")?);
        let shift = t.kv_f64("shift")?;
        let vel = t.kv_f64("vel")?;
        t.expect_end()?;
        if !matches(0, left, right) || !matches(1, down, up) {
            return Err(t.err(
                "left",
                format!(
                    "the Lees-Edwards cell [{left}, {right}] x [{down}, {up}] is not the domain's x and y range: \
                     mercury's periodic cell is the domain"
                ),
            ));
        }
        b.axes[0] = true;
        b.axes[1] = true;
        b.lees_edwards = Some((vel, shift));
        return Ok(true);
    }
    let n = t.kv_vec3("normal")?;
    let scale = t.kv_f64("scaleFactor")?;
    let (left, right) = (t.kv_f64("distanceLeft")?, t.kv_f64("distanceRight")?);
    t.kv_vec3("shift")?;
    t.expect_end()?;
    let axis = (0..3).find(|&a| n[a].abs() > 0.0 && (0..3).all(|c| c == a || n[c] == 0.0));
    let Some(a) = axis else {
        return Err(
            t.err("normal", format!("({}, {}, {}): mercury's periodic boundaries are along x, y or z", n.x, n.y, n.z))
        );
    };
    // The planes are n . x = distance with n scaled to unit length (scaleFactor = 1/|n|).
    let unit = n[a] * scale;
    if (unit.abs() - 1.0).abs().is_nan() || (unit.abs() - 1.0).abs() >= 1e-9 {
        return Err(t.err("scaleFactor", format!("{scale}: expected 1/|normal|")));
    }
    let (l, r) = if unit > 0.0 { (left, right) } else { (-right, -left) };
    if !matches(a, l, r) {
        return Err(t.err(
            "distanceLeft",
            format!(
                "the periodic interval [{l}, {r}] in {} is not the domain's [{}, {}]: mercury's periodic cell is the domain",
                axis_name[a], lo[a], hi[a]
            ),
        ));
    }
    b.axes[a] = true;
    Ok(true)
}

/// Parses restart text (`path` is used in error messages only).
pub fn parse_restart(path: &Path, text: &str) -> Result<Restart, IoError> {
    let invalid = |source| IoError::Invalid { path: path.to_path_buf(), source };
    // The trailing block starts at its marker line.
    let mut body_text = text;
    let mut trailing = None;
    let mut offset = 0;
    for (k, line) in text.split_inclusive('\n').enumerate() {
        let mut w = line.split_whitespace();
        if w.next() == Some(MARKER_WORDS[0]) && w.next() == Some(MARKER_WORDS[1]) {
            let layout = w.next().unwrap_or("");
            if layout != RESTART_LAYOUT.to_string() || w.next().is_some() {
                return Err(IoError::Format {
                    path: path.to_path_buf(),
                    line: k + 1,
                    field: "layout".into(),
                    message: format!(
                        "unknown restart layout '{}' ({WRITER} reads layout {RESTART_LAYOUT})",
                        line.trim()
                    ),
                });
            }
            body_text = &text[..offset];
            trailing = Some(parse_trailing(path, &text[offset..], k + 1)?);
            break;
        }
        offset += line.len();
    }
    let source = if trailing.is_some() { RestartSource::Mercury } else { RestartSource::MercuryDpm };
    let trailing = trailing.unwrap_or_default();
    let settings_block = match trailing.get("settings") {
        Some(lines) => parse_settings(path, lines)?,
        None => Settings::default(),
    };
    let mut notes = Vec::new();
    let mut mdpm = MercuryDpmExtras::default();

    let mut lines = Lines::new(path, body_text);
    let mut t = lines.next_tokens("header")?;
    match t.peek() {
        Some("restart_version") => t.key("restart_version")?,
        _ => t.key("MercuryDPM")?,
    }
    let version = t.word("version")?;
    if version != "1.0" && version != "0.14" {
        return Err(t.err("version", format!("expected MercuryDPM's restart version 1.0 or 0.14, found '{version}'")));
    }
    if t.peek() == Some("runNumber") {
        t.kv_u64("runNumber")?;
    }
    let name = t.kv_word("name")?.to_string();
    let mut revision = "";
    while let Some(w) = t.peek() {
        t.word("header")?;
        if w == "revision" {
            revision = t.word("revision")?;
        }
    }
    let mut sim = Simulation::new(name);

    let data = read_file_line(&mut lines.next_tokens("dataFile")?, "dataFile", revision)?;
    let fstat = read_file_line(&mut lines.next_tokens("fStatFile")?, "fStatFile", revision)?;
    let ene = read_file_line(&mut lines.next_tokens("eneFile")?, "eneFile", revision)?;
    let restart = read_file_line(&mut lines.next_tokens("restartFile")?, "restartFile", revision)?;
    let settings = OutputSettings { data, fstat, ene, restart };
    let mut t = lines.next_tokens("statFile")?;
    if t.peek() == Some("xMin") {
        return Err(layout_one(&t, "statFile", revision));
    }
    check_other_file_line(&mut t, "statFile")?;
    let stat_text = t.text().to_string();
    if stat_text != default_stat_line(settings.data.save_count) {
        mdpm.stat_file = Some(stat_text);
    }
    match lines.peek_line() {
        Some((n, l)) if l.split_whitespace().next() == Some("interactionFile") => {
            lines.skip_line();
            let mut t = Tokens::new(path, n, l);
            check_other_file_line(&mut t, "interactionFile")?;
            let text = t.text().to_string();
            if text != DEFAULT_INTERACTION_LINE {
                mdpm.interaction_file = Some(text);
            }
        }
        _ => mdpm.interaction_file = Some(String::new()),
    }

    let mut t = lines.next_tokens("domain")?;
    let (x0, x1) = (t.kv_f64("xMin")?, t.kv_f64("xMax")?);
    let (y0, y1) = (t.kv_f64("yMin")?, t.kv_f64("yMax")?);
    let (z0, z1) = (t.kv_f64("zMin")?, t.kv_f64("zMax")?);
    t.expect_end()?;
    sim.set_domain(DVec3::new(x0, y0, z0), DVec3::new(x1, y1, z1)).map_err(|e| t.err("xMin..zMax", e.to_string()))?;

    let mut t = lines.next_tokens("timeStep")?;
    let dt = t.kv_f64("timeStep")?;
    sim.set_time_step(dt).map_err(|e| t.err("timeStep", e.to_string()))?;
    let time = t.kv_f64("time")?;
    let nsteps = t.kv_u64("ntimeSteps")?;
    let tmax = t.kv_f64("timeMax")?;
    t.expect_end()?;
    sim.set_time_max(tmax).map_err(|e| t.err("timeMax", e.to_string()))?;
    sim.restore_clock(time, nsteps).map_err(|e| t.err("time", e.to_string()))?;

    let mut t = lines.next_tokens("systemDimensions")?;
    let dim = |t: &mut Tokens, key: &str| -> Result<Dimension, IoError> {
        let d = t.kv_u64(key)?;
        u8::try_from(d)
            .ok()
            .and_then(Dimension::from_u8)
            .ok_or_else(|| t.err(key, format!("expected 2 or 3, found {d}")))
    };
    let sd = dim(&mut t, "systemDimensions")?;
    let pd = dim(&mut t, "particleDimensions")?;
    sim.set_dimension(sd);
    sim.set_particle_dimension(pd);
    let g = t.kv_vec3("gravity")?;
    sim.set_gravity(g).map_err(|e| t.err("gravity", e.to_string()))?;
    if t.peek() == Some("integrator") {
        return Err(layout_one(&t, "integrator", revision));
    }
    if t.peek() == Some("backgroundDrag") {
        let drag = t.kv_f64("backgroundDrag")?;
        if drag != 0.0 {
            return Err(t.err("backgroundDrag", format!("{drag}: mercury has no background drag (expected 0)")));
        }
    }
    if let Some(rest) = t.rest_raw() {
        mdpm.dimension_tail = Some(rest.to_string());
        // MercuryDPM's generator state is its seed: it seeds mercury's generator for files
        // without mercury's own state.
        let words = t.remaining();
        if let Some(k) = words.iter().position(|w| *w == "random")
            && let Some(seed) = words.get(k + 7).and_then(|w| w.parse::<u64>().ok())
        {
            sim.seed_rng(seed);
        }
        t.skip_rest();
    }

    // Settings of the trailing block (the escape policy decides which particles may lie
    // outside the domain).
    if let Some(i) = settings_block.integrator {
        sim.set_integrator(i);
    }
    if let Some(rng) = settings_block.rng {
        sim.set_rng(rng);
    }
    let settings_err = |key: &str, e: mercury_core::CoreError| {
        let line = trailing.get("settings").and_then(|l| l.iter().find(|(_, s)| s.starts_with(key))).map_or(0, |l| l.0);
        IoError::Format { path: path.to_path_buf(), line, field: key.to_string(), message: e.to_string() }
    };
    if let Some(skin) = settings_block.skin {
        sim.set_skin(skin).map_err(|e| settings_err("skin", e))?;
    }
    // MercuryDPM leaves particles outside the domain alone.
    let escape = match source {
        RestartSource::Mercury => settings_block.escape.unwrap_or(EscapePolicy::Error),
        RestartSource::MercuryDpm => EscapePolicy::Ignore,
    };
    sim.set_escape_policy(escape);
    if let Some(limit) = settings_block.overlap_limit {
        sim.set_overlap_limit(limit).map_err(|e| settings_err("overlapLimit", e))?;
    }

    // Species. For mercury's files the body's species and wall lines must be what mercury's
    // exact sections give (checked at the end): an edit in one place only is refused, not
    // ignored.
    let mut body_species = Vec::new();
    let mut body_walls = Vec::new();
    let mut t = lines.next_tokens("Species")?;
    let n_species = count(&mut t, "Species")?;
    match trailing.get("species") {
        Some(exact) => {
            // The body's species lines (MercuryDPM's view) are checked for their shape; the
            // exact section is what mercury reads.
            let mut words = Vec::new();
            for k in 0..n_species {
                let t = lines.next_tokens("species")?;
                let w = t.peek().unwrap_or("");
                if !w.ends_with("Species") || w.ends_with("MixedSpecies") {
                    return Err(t.err("species", format!("expected species {k}, found '{w}'")));
                }
                words.push(w);
                body_species.push((t.line(), t.text()));
                for _ in 0..k {
                    let t = lines.next_tokens("mixed species")?;
                    if !t.peek().unwrap_or("").ends_with("MixedSpecies") {
                        return Err(t.err("species", format!("expected a mixed species of species {k}")));
                    }
                    body_species.push((t.line(), t.text()));
                }
            }
            read_exact_species(path, exact, n_species, &mut sim)?;
            for (k, w) in words.iter().enumerate() {
                if sim.species().get(k).is_some_and(|s| species_io::is_full_friction_without_spin(w, s)) {
                    mdpm.full_friction.push(k);
                }
            }
        }
        None => {
            let (table, full) = species_io::parse_species_mdpm(&mut lines, n_species)?;
            *sim.species_mut() = table;
            sim.compute_all_masses();
            mdpm.full_friction = full;
        }
    }

    // Walls.
    let mut t = lines.next_tokens("Walls")?;
    let n_walls = count(&mut t, "Walls")?;
    let mut wall_forces = Vec::with_capacity(n_walls.min(1 << 12));
    let mut wall_torques = Vec::with_capacity(n_walls.min(1 << 12));
    let exact_walls = trailing.get("walls");
    if let Some(exact) = exact_walls
        && exact.len() != n_walls
    {
        return Err(t.err("Walls", format!("{n_walls} walls, but {} in the [walls] section", exact.len())));
    }
    for i in 0..n_walls {
        let mut t = lines.next_tokens("wall")?;
        let (wall, force, torque) = match exact_walls {
            Some(exact) => {
                let (n, line) = exact[i];
                body_walls.push((t.line(), t.text()));
                let mut e = Tokens::new(path, n, line);
                wall_io::parse_wall(&mut e, i, time)?
            }
            None => {
                let (w, f) = wall_io::parse_wall_mdpm(&mut t, i)?;
                (w.with_time(time).map_err(|e| t.err("wall", e.to_string()))?, f, DVec3::ZERO)
            }
        };
        sim.add_wall(wall).map_err(|e| t.err("indSpecies", e.to_string()))?;
        wall_forces.push(force);
        wall_torques.push(torque);
    }

    // Boundaries.
    let mut t = lines.next_tokens("Boundaries")?;
    let n_boundaries = count(&mut t, "Boundaries")?;
    let mut periodic = Boundaries::default();
    for _ in 0..n_boundaries {
        let mut t = lines.next_tokens("boundary")?;
        if !parse_boundary(&mut t, &sim, &mut periodic)? {
            let line = t.text().to_string();
            let kind = line.split_whitespace().next().unwrap_or("").to_string();
            if !kind.ends_with("Boundary") {
                return Err(t.err("boundary type", format!("expected a boundary line (…Boundary), found '{kind}'")));
            }
            notes.push(format!(
                "{kind} (line {}) is MercuryDPM's; mercury does not run it (it is kept in the restart files it writes)",
                t.line()
            ));
            mdpm.boundaries.push(line);
        }
    }
    if periodic.axes.iter().any(|&a| a) {
        sim.set_periodic(periodic.axes).map_err(invalid)?;
    }
    if let Some((velocity, shift)) = periodic.lees_edwards {
        sim.set_lees_edwards(velocity).map_err(invalid)?;
        // MercuryDPM's shift may lie outside [0, Lx): the same images.
        let lx = sim.periodicity().lengths().x;
        let s = shift.rem_euclid(lx);
        sim.restore_lees_edwards_shift(if s < lx { s } else { 0.0 }).map_err(invalid)?;
    }

    // Particles.
    let particle_extras = match trailing.get("particles") {
        Some(l) => parse_particle_extras(path, l)?,
        None => ParticleExtras::new(),
    };
    let mut t = lines.next_tokens("Particles")?;
    let n_particles = count(&mut t, "Particles")?;
    let mut index_of_id = HashMap::with_capacity(n_particles.min(1 << 16));
    for k in 0..n_particles {
        // A count that does not match the lines is named as such, not as a stray keyword.
        let short = |found: &str| {
            format!(
                "the Particles line says {n_particles} particles, but the file holds {k}: expected particle {} \
                 (a 'BaseParticle' line), found {found}",
                k + 1
            )
        };
        let mut t = lines.next_tokens("particle").map_err(|e| match e {
            IoError::Format { path, line, .. } => {
                IoError::Format { path, line, field: "Particles".into(), message: short("the end of the file") }
            }
            e => e,
        })?;
        if let Some(w) = t.peek().filter(|w| *w != "BaseParticle" && *w != "SphericalParticle") {
            return Err(t.err("Particles", short(&format!("'{w}'"))));
        }
        let state = parse_particle(&mut t, &sim, source, &particle_extras)?;
        let (id, position, fixed) = (state.id, state.position, state.fixed);
        let strict = !fixed && sim.escape_policy() == EscapePolicy::Error;
        if sim.is_outside_periodic_cell(position) || (strict && sim.is_outside_domain(position)) {
            let (lo, hi) = (sim.domain_min(), sim.domain_max());
            return Err(t.err(
                "position",
                format!(
                    "particle id {id} at ({}, {}, {}) is outside the domain [{}, {}] x [{}, {}] x [{}, {}] (periodic or escape policy error): expected a position inside it",
                    position.x, position.y, position.z, lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
                ),
            ));
        }
        if let Some(&first) = index_of_id.get(&id) {
            return Err(t.err(
                "id",
                format!("particle id {id} appears twice (particles {} and {}): ids must be unique", first + 1, k + 1),
            ));
        }
        let idx = sim.restore_particle(state).map_err(|e| t.err("particle", e.to_string()))?;
        index_of_id.insert(id, idx as u32);
    }
    if let Some(id) = particle_extras.keys().find(|id| !index_of_id.contains_key(id)) {
        let line = trailing.get("particles").and_then(|l| l.first()).map_or(0, |l| l.0);
        return Err(IoError::Format {
            path: path.to_path_buf(),
            line,
            field: "id".into(),
            message: format!("[particles] names particle id {id}, which the body does not have"),
        });
    }

    // Interactions.
    let mut t = lines.next_tokens("Interactions")?;
    if t.peek() == Some("BaseParticle") {
        return Err(t.err(
            "Particles",
            format!("the Particles line says {n_particles} particles, but more 'BaseParticle' lines follow"),
        ));
    }
    let n_int = count(&mut t, "Interactions")?;
    let exact_int = trailing.get("interactions");
    let count_line = t.line();
    let mut pairs = Vec::new();
    let mut walls = Vec::new();
    let (mut seen_pairs, mut seen_walls) = (HashSet::new(), HashSet::new());
    for k in 0..n_int {
        let mut t = lines.next_tokens("interaction")?;
        let exact = match exact_int {
            Some(e) => Some(*e.get(k).ok_or_else(|| {
                t.err("Interactions", format!("interaction {k} has no line in the [interactions] section"))
            })?),
            None => None,
        };
        match read_interaction(&mut t, path, &sim, &index_of_id, exact, &mdpm.full_friction)? {
            Contact::Pair(c) => {
                if !seen_pairs.insert((c.i, c.j, c.image)) {
                    return Err(t.err("particleIds", "this interaction is listed twice"));
                }
                pairs.push(c);
            }
            Contact::Wall(c) => {
                // A mesh may touch a particle at several points: each has its own normal.
                if !seen_walls.insert((c.particle, c.wall, c.normal.to_array().map(f64::to_bits))) {
                    return Err(t.err("particleWallIds", "this interaction is listed twice"));
                }
                walls.push(c);
            }
        }
    }
    if let Some(e) = exact_int
        && e.len() != n_int
    {
        return Err(IoError::Format {
            path: path.to_path_buf(),
            line: count_line,
            field: "Interactions".into(),
            message: format!("{n_int} interactions, but {} in the [interactions] section", e.len()),
        });
    }
    // What follows the interactions (MercuryDPM's hGrid line, a driver's line) is kept; an
    // object line there means a count above is too small.
    while let Some((n, l)) = lines.peek_line() {
        let w = l.split_whitespace().next().unwrap_or("");
        let object = ["BaseParticle", "SphericalParticle", "Particles", "Interactions", "Walls", "Boundaries"]
            .contains(&w)
            || ["Interaction", "Species", "Wall", "Walls", "Boundary"].iter().any(|s| w.ends_with(s));
        if object {
            return Err(Tokens::new(path, n, l).err(
                "end of file",
                format!("unexpected content after the interactions ('{w}'): is a count above too small?"),
            ));
        }
        mdpm.tail.push(l.trim_end().to_string());
        lines.skip_line();
    }
    sim.restore_contacts(pairs, walls, wall_forces).map_err(invalid)?;
    sim.restore_wall_torques(wall_torques).map_err(invalid)?;
    if source == RestartSource::Mercury {
        // The body must be what the exact sections give.
        let p = sim.particles();
        let mean_radius = if p.is_empty() { 1.0 } else { p.radius().iter().sum::<f64>() / p.len() as f64 };
        if trailing.get("species").is_some() {
            let mut expected = String::new();
            species_io::write_species_mdpm(&mut expected, sim.species(), 0.5 * mean_radius, &mdpm.full_friction);
            same_lines(path, &body_species, expected.lines().skip(1), "[species]")?;
        }
        if trailing.get("walls").is_some() {
            let mut expected = String::new();
            for (i, w) in sim.walls().iter().enumerate() {
                wall_io::write_wall_mdpm(&mut expected, i, w, sim.wall_forces()[i]);
            }
            same_lines(path, &body_walls, expected.lines(), "[walls]")?;
        }
    }
    // The sections of other code are also the hooks' state (read by `Hooks::restore_state`).
    sim.set_hook_state(crate::state_io::hook_state_from(path, &trailing.foreign)?);
    let extras = RestartExtras { sections: trailing.foreign, mercurydpm: mdpm };
    Ok(Restart { sim, settings, file_lengths: settings_block.file_lengths, extras, source, notes })
}

/// Checks that the body lines `body` are the lines `expected` (written from the exact
/// section `section`); names the first token that differs.
fn same_lines<'a>(
    path: &Path,
    body: &[(usize, &str)],
    expected: impl Iterator<Item = &'a str>,
    section: &str,
) -> Result<(), IoError> {
    for (&(n, line), want) in body.iter().zip(expected) {
        let (a, b): (Vec<&str>, Vec<&str>) = (line.split_whitespace().collect(), want.split_whitespace().collect());
        if a == b {
            continue;
        }
        let k = a.iter().zip(&b).position(|(x, y)| x != y).unwrap_or(a.len().min(b.len()));
        let field = a[..k.min(a.len())].iter().rev().find(|w| w.parse::<f64>().is_err()).copied().unwrap_or("line");
        return Err(IoError::Format {
            path: path.to_path_buf(),
            line: n,
            field: field.to_string(),
            message: format!(
                "the body says '{}' where the {section} section gives '{}': the file was edited in one place only \
                 (edit both, or delete the trailing block from 'mercury restart' on to read the body alone)",
                a.get(k).copied().unwrap_or("(end of line)"),
                b.get(k).copied().unwrap_or("(end of line)")
            ),
        });
    }
    Ok(())
}

fn read_exact_species(path: &Path, exact: &[(usize, &str)], n: usize, sim: &mut Simulation) -> Result<(), IoError> {
    let mut seen = 0;
    let mut mixed = Vec::new();
    for &(line, text) in exact {
        let mut t = Tokens::new(path, line, text);
        match species_io::parse_species_line(&mut t)? {
            SpeciesLine::Mixed(a, b, law) => mixed.push((line, a, b, law)),
            SpeciesLine::Species(id, s) => {
                if id != seen {
                    return Err(t.err("id", format!("expected species id {seen}, found {id}")));
                }
                sim.add_species(s);
                seen += 1;
            }
        }
    }
    if seen != n {
        let line = exact.last().map_or(0, |l| l.0);
        return Err(IoError::Format {
            path: path.to_path_buf(),
            line,
            field: "species".into(),
            message: format!("{seen} species in [species], but the body has {n}"),
        });
    }
    for (line, a, b, law) in mixed {
        sim.species_mut().set_mixed(a, b, law).map_err(|e| IoError::Format {
            path: path.to_path_buf(),
            line,
            field: "idA/idB".into(),
            message: e.to_string(),
        })?;
    }
    Ok(())
}

fn parse_particle(
    t: &mut Tokens,
    sim: &Simulation,
    source: RestartSource,
    extras: &ParticleExtras,
) -> Result<ParticleState, IoError> {
    let kind = t.word("particle type")?;
    if kind != "BaseParticle" && kind != "SphericalParticle" {
        return Err(t.err("particle type", format!("expected BaseParticle or SphericalParticle, found '{kind}'")));
    }
    let id = t.kv_u64("id")?;
    if t.peek() == Some("groupID") {
        t.kv_u64("groupID")?;
    }
    let species = t.kv_u64("indSpecies")?;
    let position = t.kv_vec3("position")?;
    if t.peek() == Some("positionAbsolute") {
        t.kv_vec3("positionAbsolute")?;
    }
    let orientation = t.kv_quat("orientation")?;
    let velocity = t.kv_vec3("velocity")?;
    let angular_velocity = t.kv_vec3("angularVelocity")?;
    let force = t.kv_vec3("force")?;
    let torque = t.kv_vec3("torque")?;
    let radius = t.kv_f64("radius")?;
    let inv_mass = t.kv_f64("invMass")?;
    if t.peek() == Some("timeStamp") {
        t.key("timeStamp")?;
        t.step_count("timeStamp")?;
    }
    if t.peek() == Some("invInertia") {
        return Err(layout_one(t, "invInertia", ""));
    }
    t.expect_end()?;
    let species = u32::try_from(species).map_err(|_| t.err("indSpecies", "index too large"))?;
    if sim.species().get(species as usize).is_none() {
        return Err(t.err("indSpecies", format!("no species {species} (there are {})", sim.species().len())));
    }
    let (inv_inertia_x, xi, fixed_x) = extras.get(&id).copied().unwrap_or_default();
    let fixed = fixed_x.unwrap_or(inv_mass == 0.0);
    let (default_mass, default_inertia) = default_inverse_mass(sim, species as usize, radius.abs(), fixed);
    let inv_mass = match source {
        RestartSource::Mercury => inv_mass,
        // MercuryDPM recomputes the mass from the species unless the particle is fixed.
        RestartSource::MercuryDpm => default_mass,
    };
    let inv_inertia = inv_inertia_x.unwrap_or(default_inertia);
    Ok(ParticleState {
        id,
        species,
        position,
        orientation,
        velocity,
        angular_velocity,
        force,
        torque,
        radius,
        inv_mass,
        inv_inertia,
        fixed,
        xi,
    })
}

enum Contact {
    Pair(PairContact),
    Wall(WallContactRecord),
}

/// Reads one interaction: the body line `t` and, for mercury's files, its trailing line
/// `exact`; returns it in mercury's convention (`i < j` by index, forces and springs of `i`).
fn read_interaction(
    t: &mut Tokens,
    path: &Path,
    sim: &Simulation,
    index_of_id: &HashMap<u64, u32>,
    exact: Option<(usize, &str)>,
    full_friction: &[usize],
) -> Result<Contact, IoError> {
    let (p_id, partner) = interaction_io::parse_head(t)?;
    let lookup = |t: &Tokens, id: u64| {
        index_of_id.get(&id).copied().ok_or_else(|| t.err("particleIds", format!("no particle has id {id}")))
    };
    let pi = lookup(t, p_id)?;
    let particles = sim.particles();
    let sp = particles.species();
    let (law, partner_index, other): (&PairLaw, Result<u32, u32>, usize) = match partner {
        BodyPartner::Particle(id) => {
            let j = lookup(t, id)?;
            if j == pi {
                return Err(t.err("particleIds", format!("particle id {id} cannot be in contact with itself")));
            }
            let sj = sp[j as usize] as usize;
            (sim.species().pair(sp[pi as usize] as usize, sj), Ok(j), sj)
        }
        BodyPartner::Wall(w) => {
            let wall = usize::try_from(w).ok().and_then(|w| sim.walls().get(w)).ok_or_else(|| {
                t.err("particleWallIds", format!("no wall has id {w} (there are {})", sim.walls().len()))
            })?;
            (sim.species().pair(sp[pi as usize] as usize, wall.species), Err(w as u32), wall.species)
        }
    };
    let spin = full_friction.contains(&(sp[pi as usize] as usize).max(other));
    let body = interaction_io::parse_tail(t, p_id, partner, law, spin)?;
    let mut history = body.history;
    let x_ = particles.position();
    // Exact values from the trailing block, or MercuryDPM's force split by the geometry.
    let e = match exact {
        Some((n, line)) => {
            let mut et = Tokens::new(path, n, line);
            let e = interaction_io::parse_exact(&mut et, &mut history)?;
            if e.image != [0; 3] && partner_index.is_err() {
                return Err(et.err("image", "a wall contact has no periodic image"));
            }
            e
        }
        None => {
            let (normal, image) = match partner_index {
                Ok(j) => {
                    let image = nearest_image(sim, x_[pi as usize], x_[j as usize]);
                    (unit_or_zero(x_[pi as usize] - (x_[j as usize] + image_shift(sim, image))).0, image)
                }
                Err(w) => {
                    let wall = &sim.walls()[w as usize];
                    let n = wall.shape.contact(x_[pi as usize], f64::INFINITY).map_or(DVec3::ZERO, |wc| -wc.normal);
                    (n, [0; 3])
                }
            };
            let fnorm = body.force.dot(normal);
            Exact { normal_force: fnorm, tangential_force: body.force - normal * fnorm, image, contact_normal: None }
        }
    };
    Ok(match partner_index {
        Ok(j) if pi < j => Contact::Pair(PairContact {
            i: pi,
            j,
            image: e.image,
            normal_force: e.normal_force,
            tangential_force: e.tangential_force,
            history,
        }),
        Ok(j) => Contact::Pair(PairContact {
            i: j,
            j: pi,
            image: e.image.map(|s| -s),
            normal_force: e.normal_force,
            tangential_force: -e.tangential_force,
            history: history.reversed(),
        }),
        Err(w) => Contact::Wall(WallContactRecord {
            particle: pi,
            wall: w,
            normal_force: e.normal_force,
            tangential_force: e.tangential_force,
            history,
            // Only a mesh's contacts need it (to tell several apart); any other wall's is its
            // one contact's.
            normal: e.contact_normal.unwrap_or_else(|| {
                sim.walls()[w as usize].shape.contact(x_[pi as usize], f64::INFINITY).map_or(DVec3::ZERO, |c| c.normal)
            }),
        }),
    })
}

/// The periodic image of `b` nearest to `a` (`[0; 3]` without periodicity).
fn nearest_image(sim: &Simulation, a: DVec3, b: DVec3) -> [i8; 3] {
    let per = sim.periodicity();
    let range = |axis: usize| if per.periodic[axis] { -1..=1 } else { 0..=0 };
    let mut best = ([0i8; 3], f64::INFINITY);
    for sx in range(0) {
        for sy in range(1) {
            for sz in range(2) {
                let s = [sx, sy, sz];
                let d = (a - (b + image_shift(sim, s))).length_squared();
                if d < best.1 {
                    best = (s, d);
                }
            }
        }
    }
    best.0
}

/// Reads a restart file.
pub fn read_restart(path: &Path) -> Result<Restart, IoError> {
    let text = read_text(path)?;
    parse_restart(path, &text)
}
