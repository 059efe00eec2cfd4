//! `.restart` files: the complete state of a run, in MercuryDPM 1.0's key-value layout.
//!
//! Every number is written with the fewest digits that read back to the identical `f64`, so a
//! run continued from a restart file is bit-identical to an uninterrupted one.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use mercury_core::contact::ContactHistory;
use mercury_core::{
    Dimension, EscapePolicy, Integrator, PairContact, ParticleState, Pcg64, Simulation, WallContactRecord,
};

use crate::num::fmt_exact as x;
use crate::output::{FileKind, FileSpec, OutputSettings};
use crate::parse::{Lines, Tokens};
use crate::species_io::{self, SpeciesLine};
use crate::wall_io;
use crate::{IoError, read_text};

/// Version tag written after `revision` on the first line.
pub const WRITER: &str = concat!("mercury-", env!("CARGO_PKG_VERSION"));

fn v3(v: DVec3) -> String {
    format!("{} {} {}", x(v.x), x(v.y), x(v.z))
}

fn file_line(out: &mut String, key: &str, spec: &FileSpec) {
    let _ = write!(out, "{key:<11} fileType {} saveCount {}", spec.kind.name(), spec.save_count);
    if let Some(s) = spec.last_saved {
        let _ = write!(out, " lastSavedTimeStep {s}");
    }
    out.push('\n');
}

/// Lengths in bytes of the `.data`, `.fstat` and `.ene` files when a restart file was written
/// (after flushing them), stored on the restart file's first line as `fileLengths D F E`. A
/// resumed run cuts the files back to these lengths, so records written after the restart
/// point by a run that was then killed do not appear twice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FileLengths {
    /// `NAME.data`.
    pub data: u64,
    /// `NAME.fstat`.
    pub fstat: u64,
    /// `NAME.ene`.
    pub ene: u64,
}

/// Serialises the complete state of `sim` and the output settings.
pub fn write_restart(sim: &Simulation, settings: &OutputSettings) -> String {
    write_restart_with_lengths(sim, settings, None)
}

/// Serialises the complete state of `sim`, the output settings and (if given) the lengths of
/// the other output files at this point.
pub fn write_restart_with_lengths(sim: &Simulation, settings: &OutputSettings, lengths: Option<FileLengths>) -> String {
    let mut o = String::new();
    let _ = write!(o, "MercuryDPM 1.0 name {} revision {WRITER} repository mercury", sim.name());
    if let Some(l) = lengths {
        let _ = write!(o, " fileLengths {} {} {}", l.data, l.fstat, l.ene);
    }
    o.push('\n');
    file_line(&mut o, "dataFile", &settings.data);
    file_line(&mut o, "fStatFile", &settings.fstat);
    file_line(&mut o, "eneFile", &settings.ene);
    file_line(&mut o, "restartFile", &settings.restart);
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
    let rng = serde_json::to_string(sim.rng_state()).expect("PCG state serialises");
    let _ = writeln!(
        o,
        "systemDimensions {} particleDimensions {} gravity {} integrator {} random pcg64 {rng}",
        sim.dimension().as_u8(),
        sim.particle_dimension().as_u8(),
        v3(sim.gravity()),
        sim.integrator().name()
    );
    let per = sim.periodicity();
    let flag = |a: usize| u8::from(per.periodic[a]);
    let _ = write!(o, "periodic {} {} {} skin {}", flag(0), flag(1), flag(2), x(sim.skin()));
    if let Some(le) = &per.lees_edwards {
        let _ = write!(o, " leesEdwardsVelocity {} leesEdwardsShift {}", x(le.velocity), x(le.shift));
    }
    if sim.escape_policy() != EscapePolicy::Error {
        let _ = write!(o, " escape {}", sim.escape_policy().name());
    }
    // Written only when not the default, so restart files of runs that never set it keep
    // their layout; `off` is the check switched off (infinity).
    let limit = sim.overlap_limit();
    if limit.to_bits() != mercury_core::OVERLAP_LIMIT.to_bits() {
        let value = if limit.is_finite() { x(limit) } else { "off".to_string() };
        let _ = write!(o, " overlapLimit {value}");
    }
    o.push('\n');
    species_io::write_species(&mut o, sim.species());
    let _ = writeln!(o, "Walls {}", sim.walls().len());
    for (i, w) in sim.walls().iter().enumerate() {
        wall_io::write_wall(&mut o, i, w, sim.wall_forces()[i], sim.time());
    }
    let _ = writeln!(o, "Boundaries 0");
    let p = sim.particles();
    let _ = writeln!(o, "Particles {}", p.len());
    for i in 0..p.len() {
        let s = p.state(i);
        let q = s.orientation;
        let _ = writeln!(
            o,
            "BaseParticle id {} indSpecies {} position {} orientation {} {} {} {} velocity {} angularVelocity {} force {} torque {} radius {} invMass {} invInertia {} fixed {} xi {}",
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
            x(s.inv_inertia),
            u8::from(s.fixed),
            x(s.xi)
        );
    }
    let ids = p.id();
    let (pairs, walls) = (sim.pair_contacts(), sim.wall_contacts());
    let _ = writeln!(o, "Interactions {}", pairs.len() + walls.len());
    for c in &pairs {
        let s = c.image;
        let _ = writeln!(
            o,
            "Interaction particleIds {} {} image {} {} {} normalForce {} tangentialForce {} {}",
            ids[c.i as usize],
            ids[c.j as usize],
            s[0],
            s[1],
            s[2],
            x(c.normal_force),
            v3(c.tangential_force),
            history_text(&c.history)
        );
    }
    for c in &walls {
        let _ = writeln!(
            o,
            "Interaction particleWallIds {} {} normalForce {} tangentialForce {} {}",
            ids[c.particle as usize],
            c.wall,
            x(c.normal_force),
            v3(c.tangential_force),
            history_text(&c.history)
        );
    }
    // After MercuryDPM's content: the hooks' state (scene actions, accumulators, writer).
    crate::state_io::write_state(&mut o, sim.hook_state());
    o
}

fn history_text(h: &ContactHistory) -> String {
    format!(
        "slidingSpring {} rollingSpring {} torsionSpring {} maxOverlap {} bonded {}",
        v3(h.sliding),
        v3(h.rolling),
        v3(h.torsion),
        x(h.max_overlap),
        u8::from(h.bonded)
    )
}

fn read_history(t: &mut Tokens) -> Result<ContactHistory, IoError> {
    let sliding = t.kv_vec3("slidingSpring")?;
    let rolling = t.kv_vec3("rollingSpring")?;
    let torsion = t.kv_vec3("torsionSpring")?;
    let max_overlap = t.kv_f64("maxOverlap")?;
    let bonded = match t.kv_u64("bonded")? {
        0 => false,
        1 => true,
        b => return Err(t.err("bonded", format!("expected 0 or 1, found {b}"))),
    };
    Ok(ContactHistory { sliding, rolling, torsion, max_overlap, bonded })
}

/// A run read back from a restart file.
#[derive(Debug)]
pub struct Restart {
    /// The simulation, marked as restarted.
    pub sim: Simulation,
    /// The output settings it was written with.
    pub settings: OutputSettings,
    /// The lengths of the other output files when it was written (absent in MercuryDPM's
    /// restart files and older mercury ones).
    pub file_lengths: Option<FileLengths>,
}

fn read_file_line(t: &mut Tokens, key: &str) -> Result<FileSpec, IoError> {
    t.key(key)?;
    t.key("fileType")?;
    let kind_word = t.word("fileType")?;
    let kind = FileKind::from_name(kind_word)
        .ok_or_else(|| t.err("fileType", format!("expected NO_FILE or ONE_FILE, found '{kind_word}'")))?;
    let save_count = t.kv_u64("saveCount")?;
    if save_count == 0 {
        return Err(t.err("saveCount", "expected an integer >= 1, found 0"));
    }
    let last_saved = if t.peek() == Some("lastSavedTimeStep") { Some(t.kv_u64("lastSavedTimeStep")?) } else { None };
    t.expect_end()?;
    Ok(FileSpec { kind, save_count, last_saved })
}

fn count(t: &mut Tokens, key: &str) -> Result<usize, IoError> {
    let n = t.kv_u64(key)?;
    t.expect_end()?;
    usize::try_from(n).map_err(|_| t.err(key, "count too large"))
}

/// Parses restart text (`path` is used in error messages only).
pub fn parse_restart(path: &Path, text: &str) -> Result<Restart, IoError> {
    let invalid = |source| IoError::Invalid { path: path.to_path_buf(), source };
    let mut lines = Lines::new(path, text);
    let mut t = lines.next_tokens("header")?;
    t.key("MercuryDPM")?;
    t.word("version")?;
    let name = t.kv_word("name")?.to_string();
    let mut file_lengths = None;
    while let Some(w) = t.peek() {
        t.word("header")?;
        if w == "fileLengths" {
            let l =
                FileLengths { data: t.u64("fileLengths")?, fstat: t.u64("fileLengths")?, ene: t.u64("fileLengths")? };
            file_lengths = Some(l);
        }
    }
    let mut sim = Simulation::new(name);

    let data = read_file_line(&mut lines.next_tokens("dataFile")?, "dataFile")?;
    let fstat = read_file_line(&mut lines.next_tokens("fStatFile")?, "fStatFile")?;
    let ene = read_file_line(&mut lines.next_tokens("eneFile")?, "eneFile")?;
    let restart = read_file_line(&mut lines.next_tokens("restartFile")?, "restartFile")?;
    let settings = OutputSettings { data, fstat, ene, restart };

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
    let iname = t.kv_word("integrator")?;
    let integrator = Integrator::from_name(iname).ok_or_else(|| {
        t.err(
            "integrator",
            format!(
                "unknown integrator '{iname}' (VelocityVerlet, VelocityVerletHalfStep, SymplecticEuler, ForestRuth)"
            ),
        )
    })?;
    sim.set_integrator(integrator);
    t.key("random")?;
    t.key("pcg64")?;
    let json = t.word("random")?;
    let rng: Pcg64 = serde_json::from_str(json).map_err(|e| t.err("random", format!("invalid PCG64 state: {e}")))?;
    sim.set_rng(rng);
    t.expect_end()?;

    let mut t = lines.next_tokens("periodic")?;
    t.key("periodic")?;
    let mut axes = [false; 3];
    for a in &mut axes {
        *a = match t.u64("periodic")? {
            0 => false,
            1 => true,
            v => return Err(t.err("periodic", format!("expected 0 or 1, found {v}"))),
        };
    }
    let skin = t.kv_f64("skin")?;
    sim.set_skin(skin).map_err(|e| t.err("skin", e.to_string()))?;
    if t.peek() == Some("leesEdwardsVelocity") {
        let v = t.kv_f64("leesEdwardsVelocity")?;
        let s = t.kv_f64("leesEdwardsShift")?;
        sim.set_periodic(axes).map_err(|e| t.err("periodic", e.to_string()))?;
        sim.set_lees_edwards(v).map_err(|e| t.err("leesEdwardsVelocity", e.to_string()))?;
        sim.restore_lees_edwards_shift(s).map_err(|e| t.err("leesEdwardsShift", e.to_string()))?;
    } else if axes.iter().any(|&a| a) {
        sim.set_periodic(axes).map_err(|e| t.err("periodic", e.to_string()))?;
    }
    if t.peek() == Some("escape") {
        let w = t.kv_word("escape")?;
        let policy = EscapePolicy::from_name(w)
            .ok_or_else(|| t.err("escape", format!("expected error, delete or ignore, found '{w}'")))?;
        sim.set_escape_policy(policy);
    }
    if t.peek() == Some("overlapLimit") {
        t.key("overlapLimit")?;
        let limit = if t.peek() == Some("off") {
            t.word("overlapLimit")?;
            f64::INFINITY
        } else {
            t.f64("overlapLimit")?
        };
        sim.set_overlap_limit(limit).map_err(|e| t.err("overlapLimit", e.to_string()))?;
    }
    t.expect_end()?;

    let mut t = lines.next_tokens("Species")?;
    let n_species = count(&mut t, "Species")?;
    let mut mixed = Vec::new();
    let mut seen = 0;
    while seen < n_species {
        let mut t = lines.next_tokens("species")?;
        match species_io::parse_species_line(&mut t)? {
            SpeciesLine::Mixed(a, b, law) => mixed.push((t.line(), a, b, law)),
            SpeciesLine::Species(id, s) => {
                if id != seen {
                    return Err(t.err("id", format!("expected species id {seen}, found {id}")));
                }
                sim.add_species(s);
                seen += 1;
            }
        }
    }
    // Mixed lines written after the last species.
    let mut t = lines.next_tokens("Walls")?;
    while t.peek().is_some_and(species_io::is_species_word) {
        match species_io::parse_species_line(&mut t)? {
            SpeciesLine::Mixed(a, b, law) => mixed.push((t.line(), a, b, law)),
            SpeciesLine::Species(..) => {
                return Err(t.err("species", format!("more than the {n_species} species announced")));
            }
        }
        t = lines.next_tokens("Walls")?;
    }
    for (line, a, b, law) in mixed {
        sim.species_mut().set_mixed(a, b, law).map_err(|e| IoError::Format {
            path: path.to_path_buf(),
            line,
            field: "idA/idB".into(),
            message: e.to_string(),
        })?;
    }

    let n_walls = count(&mut t, "Walls")?;
    let mut wall_forces = Vec::with_capacity(n_walls.min(1 << 12));
    for i in 0..n_walls {
        let mut t = lines.next_tokens("wall")?;
        let (wall, force) = wall_io::parse_wall(&mut t, i, time)?;
        sim.add_wall(wall).map_err(|e| t.err("indSpecies", e.to_string()))?;
        wall_forces.push(force);
    }

    let mut t = lines.next_tokens("Boundaries")?;
    let nb = count(&mut t, "Boundaries")?;
    if nb != 0 {
        return Err(t.err("Boundaries", format!("this version reads no boundaries, found {nb}")));
    }

    let mut t = lines.next_tokens("Particles")?;
    let n_particles = count(&mut t, "Particles")?;
    let mut index_of_id = std::collections::HashMap::with_capacity(n_particles.min(1 << 16));
    for _ in 0..n_particles {
        let mut t = lines.next_tokens("particle")?;
        t.key("BaseParticle")?;
        let id = t.kv_u64("id")?;
        let species = t.kv_u64("indSpecies")?;
        let position = t.kv_vec3("position")?;
        let orientation = t.kv_quat("orientation")?;
        let velocity = t.kv_vec3("velocity")?;
        let angular_velocity = t.kv_vec3("angularVelocity")?;
        let force = t.kv_vec3("force")?;
        let torque = t.kv_vec3("torque")?;
        let radius = t.kv_f64("radius")?;
        let inv_mass = t.kv_f64("invMass")?;
        let inv_inertia = t.kv_f64("invInertia")?;
        let fixed = match t.kv_u64("fixed")? {
            0 => false,
            1 => true,
            f => return Err(t.err("fixed", format!("expected 0 or 1, found {f}"))),
        };
        let xi = t.kv_f64("xi")?;
        t.expect_end()?;
        let species = u32::try_from(species).map_err(|_| t.err("indSpecies", "index too large"))?;
        let state = ParticleState {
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
        };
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
        let idx = sim.restore_particle(state).map_err(|e| t.err("particle", e.to_string()))?;
        index_of_id.insert(id, idx as u32);
    }

    let mut t = lines.next_tokens("Interactions")?;
    let n_int = count(&mut t, "Interactions")?;
    let mut pairs = Vec::new();
    let mut walls = Vec::new();
    for _ in 0..n_int {
        let mut t = lines.next_tokens("interaction")?;
        let head = t.word("interaction")?;
        if !head.ends_with("Interaction") {
            return Err(t.err("interaction", format!("expected an interaction line, found '{head}'")));
        }
        let lookup = |t: &Tokens, id: u64| {
            index_of_id.get(&id).copied().ok_or_else(|| t.err("particleIds", format!("no particle has id {id}")))
        };
        match t.word("particleIds or particleWallIds")? {
            "particleIds" => {
                let a = t.u64("particleIds")?;
                let b = t.u64("particleIds")?;
                t.key("image")?;
                let mut image = [0i8; 3];
                for s in &mut image {
                    let w = t.word("image")?;
                    *s = match w {
                        "-1" => -1,
                        "0" => 0,
                        "1" => 1,
                        _ => return Err(t.err("image", format!("expected -1, 0 or 1, found '{w}'"))),
                    };
                }
                let normal_force = t.kv_f64("normalForce")?;
                let tangential_force = t.kv_vec3("tangentialForce")?;
                let history = read_history(&mut t)?;
                t.expect_end()?;
                let (i, j) = (lookup(&t, a)?, lookup(&t, b)?);
                if i >= j {
                    return Err(t.err("particleIds", "expected the particle written first to be written first"));
                }
                pairs.push(PairContact { i, j, image, normal_force, tangential_force, history });
            }
            "particleWallIds" => {
                let a = t.u64("particleWallIds")?;
                let w = t.u64("particleWallIds")?;
                let normal_force = t.kv_f64("normalForce")?;
                let tangential_force = t.kv_vec3("tangentialForce")?;
                let history = read_history(&mut t)?;
                t.expect_end()?;
                let particle = lookup(&t, a)?;
                let wall = u32::try_from(w).map_err(|_| t.err("particleWallIds", "wall index too large"))?;
                walls.push(WallContactRecord { particle, wall, normal_force, tangential_force, history });
            }
            other => {
                return Err(t.err("interaction", format!("expected particleIds or particleWallIds, found '{other}'")));
            }
        }
    }
    if !lines.is_done() {
        let t = lines.next_tokens("end")?;
        sim.set_hook_state(crate::state_io::read_state(path, text, t.line())?);
    }
    sim.restore_contacts(pairs, walls, wall_forces).map_err(invalid)?;
    Ok(Restart { sim, settings, file_lengths })
}

/// Reads a restart file.
pub fn read_restart(path: &Path) -> Result<Restart, IoError> {
    let text = read_text(path)?;
    parse_restart(path, &text)
}
