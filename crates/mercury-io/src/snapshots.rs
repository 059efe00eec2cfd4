//! Snapshots (particles and contacts, `mercury_cg::Snapshot`) from MercuryDPM's files: a
//! `.data` record paired with the `.fstat` record of the same time, masses from the run's
//! `.restart` (species densities and fixed flags by particle index, as MercuryCG's
//! `fstatistics` does) or from one given density; and the `.data` / `.fstat` text of a
//! snapshot (`mercury convert`).
//!
//! Unlike `fstatistics`, which pairs records blindly in order, the reader checks that the
//! two files belong together: the same number of records, equal times (to the 10 digits
//! they are printed with) and contact lines naming existing particles; anything else is an
//! error naming both files and the record.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use glam::{DQuat, DVec3, EulerRot};
use mercury_cg::{SnapContact, SnapParticle, Snapshot};
use mercury_core::{Dimension, Partner, Simulation, particle_mass};

use crate::formats::{DataRecord, POSITION_PRECISION, PRECISION, euler_angles};
use crate::num::fmt_g;
use crate::parse::Lines;
use crate::{IoError, read_text};

/// One contact line of a `.fstat` file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FstatLine {
    /// 1-based line number in the file.
    pub line: usize,
    /// Particle index `i`.
    pub i: i64,
    /// Partner: a particle index `>= 0`, or `-(wall + 1)`.
    pub j: i64,
    /// Contact point.
    pub contact_point: DVec3,
    /// Overlap.
    pub overlap: f64,
    /// Tangential overlap.
    pub tangential_overlap: f64,
    /// Normal force.
    pub normal_force: f64,
    /// Magnitude of the tangential force.
    pub tangential_force: f64,
    /// Normal (from `j` to `i` for a pair; into the wall for a wall line).
    pub normal: DVec3,
    /// Direction of the tangential force (on `i` for a pair; flipped for a wall line).
    pub tangent: DVec3,
}

/// One record of a `.fstat` file.
#[derive(Debug, Clone, PartialEq)]
pub struct FstatRecord {
    /// 1-based line number of its `# t 1` line.
    pub line: usize,
    /// Time.
    pub time: f64,
    /// Domain minimum and maximum (second header line).
    pub domain: (DVec3, DVec3),
    /// Contact lines.
    pub contacts: Vec<FstatLine>,
}

/// Reads a `.fstat` file.
pub fn read_fstat(path: &Path) -> Result<Vec<FstatRecord>, IoError> {
    parse_fstat(path, &read_text(path)?)
}

/// Parses `.fstat` text (layout in the README, *Output files*).
pub fn parse_fstat(path: &Path, text: &str) -> Result<Vec<FstatRecord>, IoError> {
    let mut lines = Lines::new(path, text);
    let mut out: Vec<FstatRecord> = Vec::new();
    while !lines.is_done() {
        let mut t = lines.next_tokens("fstat line")?;
        if t.peek() == Some("#") {
            t.word("#")?;
            let line = t.line();
            let time = t.f64("time")?;
            let _ = t.word("1")?;
            let mut t2 = lines.next_tokens("second record header '# xmin ymin zmin xmax ymax zmax'")?;
            t2.key("#")?;
            let lo = t2.vec3("domain min")?;
            let hi = t2.vec3("domain max")?;
            let mut t3 = lines.next_tokens("third record header '# rmin rmax 0 0 0 0'")?;
            t3.key("#")?;
            out.push(FstatRecord { line, time, domain: (lo, hi), contacts: Vec::new() });
            continue;
        }
        let Some(rec) = out.last_mut() else {
            return Err(t.err("contact line", "found before the first record header '# t 1'"));
        };
        if t.len() != 16 {
            return Err(t.err("contact line", format!("expected 16 columns, found {}", t.len())));
        }
        let line = t.line();
        let _time = t.f64("time")?;
        let int = |t: &mut crate::parse::Tokens, f: &str| -> Result<i64, IoError> {
            let w = t.word(f)?;
            w.parse::<i64>().map_err(|_| t.err(f, format!("expected an integer, found '{w}'")))
        };
        let i = int(&mut t, "i")?;
        let j = int(&mut t, "j")?;
        if i < 0 {
            return Err(t.err("i", format!("expected a particle index >= 0, found {i}")));
        }
        let contact_point = t.vec3("contact point")?;
        let overlap = t.f64("overlap")?;
        let tangential_overlap = t.f64("tangential overlap")?;
        let normal_force = t.f64("normal force")?;
        let tangential_force = t.f64("tangential force")?;
        let normal = t.vec3("normal")?;
        let tangent = t.vec3("tangent")?;
        rec.contacts.push(FstatLine {
            line,
            i,
            j,
            contact_point,
            overlap,
            tangential_overlap,
            normal_force,
            tangential_force,
            normal,
            tangent,
        });
    }
    Ok(out)
}

/// Where particle masses (and fixed flags) come from.
#[derive(Debug)]
pub enum Masses<'a> {
    /// One density for every particle (per volume for spheres, per area for disks); no
    /// particle is fixed.
    Density {
        /// The density.
        density: f64,
        /// Spheres or disks.
        particle_dimension: Dimension,
    },
    /// The run's restart file: species and fixed flag by particle index (the counts must
    /// match), or, when they do not and every species has the same density, that density.
    Restart {
        /// The restart file (for messages).
        path: &'a Path,
        /// Its simulation.
        sim: &'a Simulation,
    },
}

fn format_err(path: &Path, line: usize, field: &str, message: impl Into<String>) -> IoError {
    IoError::Format { path: path.to_path_buf(), line, field: field.into(), message: message.into() }
}

fn particle_from_row(row: &[f64], k: usize) -> SnapParticle {
    if row.len() == 8 {
        SnapParticle {
            id: k as u64,
            species: 0,
            fixed: false,
            position: DVec3::new(row[0], row[1], 0.0),
            velocity: DVec3::new(row[2], row[3], 0.0),
            angular_velocity: DVec3::new(0.0, 0.0, -row[6]),
            orientation: DQuat::from_rotation_z(row[5]),
            radius: row[4],
            mass: 0.0,
            xi: row[7],
        }
    } else {
        SnapParticle {
            id: k as u64,
            species: 0,
            fixed: false,
            position: DVec3::new(row[0], row[1], row[2]),
            velocity: DVec3::new(row[3], row[4], row[5]),
            angular_velocity: DVec3::new(row[10], row[11], row[12]),
            orientation: DQuat::from_euler(EulerRot::ZYX, row[9], row[8], row[7]),
            radius: row[6],
            mass: 0.0,
            xi: row[13],
        }
    }
}

/// Pairs the records of a `.data` file with those of its `.fstat` file (if any) into
/// snapshots, masses from `masses`. Errors name both files and the record when they do not
/// belong together.
pub fn snapshots_from_records(
    data_path: &Path,
    data: &[DataRecord],
    fstat: Option<(&Path, &[FstatRecord])>,
    masses: &Masses,
) -> Result<Vec<Snapshot>, IoError> {
    let dp = data_path.display();
    if let Some((fp, f)) = fstat
        && f.len() != data.len()
    {
        return Err(format_err(
            fp,
            0,
            "records",
            format!(
                "{} has {} records and {} has {}: they do not belong together (different save intervals, or files of different runs)",
                fp.display(),
                f.len(),
                dp,
                data.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(data.len());
    for (k, rec) in data.iter().enumerate() {
        let two_d = rec.rows.first().is_some_and(|r| r.len() == 8)
            || (rec.domain_min.z == 0.0 && rec.domain_max.z == 0.0 && rec.rows.is_empty());
        let dimension = if two_d { Dimension::Two } else { Dimension::Three };
        let mut particles: Vec<SnapParticle> =
            rec.rows.iter().enumerate().map(|(i, r)| particle_from_row(r, i)).collect();
        let (periodic, particle_dimension) = match masses {
            Masses::Density { density, particle_dimension } => {
                for p in &mut particles {
                    p.mass = particle_mass(*density, p.radius, *particle_dimension);
                }
                ([false; 3], *particle_dimension)
            }
            Masses::Restart { path, sim } => {
                let pd = sim.particle_dimension();
                let sp = sim.particles();
                if sp.len() == particles.len() {
                    for (i, p) in particles.iter_mut().enumerate() {
                        p.species = sp.species()[i];
                        p.fixed = sp.fixed()[i];
                        p.id = sp.id()[i];
                        let rho = sim.species().get(p.species as usize).map_or(0.0, |s| s.density);
                        p.mass = particle_mass(rho, p.radius, pd);
                    }
                } else {
                    let rhos: Vec<f64> =
                        (0..sim.species().len()).filter_map(|s| sim.species().get(s).map(|s| s.density)).collect();
                    let first = rhos.first().copied().unwrap_or(0.0);
                    if rhos.is_empty() || rhos.iter().any(|&r| r != first) {
                        return Err(format_err(
                            data_path,
                            0,
                            "particles",
                            format!(
                                "the record at t = {} has {} particles but {} has {}, and its species have different densities, so masses cannot be assigned by index: give --density",
                                rec.time,
                                particles.len(),
                                path.display(),
                                sp.len()
                            ),
                        ));
                    }
                    for p in &mut particles {
                        p.mass = particle_mass(first, p.radius, pd);
                    }
                }
                (sim.periodicity().periodic, pd)
            }
        };
        let n = particles.len() as i64;
        let mut contacts = Vec::new();
        if let Some((fp, frecs)) = fstat {
            let f = &frecs[k];
            let scale = rec.time.abs().max(f.time.abs());
            if (f.time - rec.time).abs() > 1e-9 * scale {
                return Err(format_err(
                    fp,
                    f.line,
                    "time",
                    format!(
                        "record {} is at t = {} but record {} of {} is at t = {}: the files do not belong together",
                        k + 1,
                        f.time,
                        k + 1,
                        dp,
                        rec.time
                    ),
                ));
            }
            // A pair appears twice, (i, j) and (j, i), unless one side is fixed: keep one.
            let mut seen: HashMap<(i64, i64, [u64; 3]), ()> = HashMap::new();
            for l in &f.contacts {
                if l.i >= n || l.j >= n {
                    return Err(format_err(
                        fp,
                        l.line,
                        if l.i >= n { "i" } else { "j" },
                        format!(
                            "expected a particle index below {n} (the particles of {dp} at t = {}), found {}",
                            rec.time,
                            l.i.max(l.j)
                        ),
                    ));
                }
                let tf = l.tangential_force * l.tangent;
                if l.j < 0 {
                    contacts.push(SnapContact {
                        i: l.i as u32,
                        partner: Partner::Wall((-l.j - 1) as u32),
                        contact_point: l.contact_point,
                        normal: -l.normal,
                        overlap: l.overlap,
                        tangential_overlap: l.tangential_overlap,
                        normal_force: l.normal_force,
                        tangential_force: -tf,
                    });
                    continue;
                }
                let c = l.contact_point;
                let key = (l.i.min(l.j), l.i.max(l.j), [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()]);
                if seen.insert(key, ()).is_some() {
                    continue;
                }
                contacts.push(SnapContact {
                    i: l.i as u32,
                    partner: Partner::Particle(l.j as u32),
                    contact_point: c,
                    normal: l.normal,
                    overlap: l.overlap,
                    tangential_overlap: l.tangential_overlap,
                    normal_force: l.normal_force,
                    tangential_force: tf,
                });
            }
        }
        out.push(Snapshot {
            time: rec.time,
            step: 0,
            dimension,
            particle_dimension,
            domain_min: rec.domain_min,
            domain_max: rec.domain_max,
            periodic,
            particles,
            contacts,
        });
    }
    Ok(out)
}

fn g(x: f64) -> String {
    fmt_g(x, PRECISION)
}

fn gp(x: f64) -> String {
    fmt_g(x, POSITION_PRECISION)
}

/// Appends the `.data` record of a snapshot: the same text `formats::write_data_record`
/// writes for the simulation state it was taken from.
pub fn write_data_snapshot(out: &mut String, s: &Snapshot) {
    let (lo, hi) = (s.domain_min, s.domain_max);
    let t = g(s.time);
    match s.dimension {
        Dimension::Three => {
            let _ = writeln!(
                out,
                "{} {t} {} {} {} {} {} {}",
                s.particles.len(),
                g(lo.x),
                g(lo.y),
                g(lo.z),
                g(hi.x),
                g(hi.y),
                g(hi.z)
            );
            for p in &s.particles {
                let (x, v, w) = (p.position, p.velocity, p.angular_velocity);
                let e = euler_angles(p.orientation);
                let _ = writeln!(
                    out,
                    "{} {} {} {} {} {} {} {} {} {} {} {} {} {}",
                    gp(x.x),
                    gp(x.y),
                    gp(x.z),
                    g(v.x),
                    g(v.y),
                    g(v.z),
                    g(p.radius),
                    g(e.x),
                    g(e.y),
                    g(e.z),
                    g(w.x),
                    g(w.y),
                    g(w.z),
                    g(p.xi)
                );
            }
        }
        Dimension::Two => {
            let _ = writeln!(out, "{} {t} {} {} {} {}", s.particles.len(), g(lo.x), g(lo.y), g(hi.x), g(hi.y));
            for p in &s.particles {
                let (x, v, w) = (p.position, p.velocity, p.angular_velocity);
                let theta = euler_angles(p.orientation).z;
                let _ = writeln!(
                    out,
                    "{} {} {} {} {} {} {} {}",
                    gp(x.x),
                    gp(x.y),
                    g(v.x),
                    g(v.y),
                    g(p.radius),
                    g(theta),
                    g(-w.z),
                    g(p.xi)
                );
            }
        }
    }
}

/// Appends the `.fstat` record of a snapshot: the same text `formats::write_fstat_record`
/// writes for the simulation state it was taken from.
pub fn write_fstat_snapshot(out: &mut String, s: &Snapshot) {
    let t = g(s.time);
    let (lo, hi) = (s.domain_min, s.domain_max);
    let (rmin, rmax) = s.radius_range();
    let _ = writeln!(out, "# {t} 1");
    let _ = writeln!(out, "# {} {} {} {} {} {}", g(lo.x), g(lo.y), g(lo.z), g(hi.x), g(hi.y), g(hi.z));
    let _ = writeln!(out, "# {} {} 0 0 0 0", g(rmin), g(rmax));
    let mut line = |i: i64, j: i64, c: &SnapContact, n: DVec3, tdir: DVec3, ft: f64| {
        let p = c.contact_point;
        let _ = writeln!(
            out,
            "{t} {i} {j} {} {} {} {} {} {} {} {} {} {} {} {} {}",
            g(p.x),
            g(p.y),
            g(p.z),
            g(c.overlap),
            g(c.tangential_overlap),
            g(c.normal_force),
            g(ft),
            g(n.x),
            g(n.y),
            g(n.z),
            g(tdir.x),
            g(tdir.y),
            g(tdir.z)
        );
    };
    for c in &s.contacts {
        let ft = c.tangential_force.length();
        let tdir = if ft > 0.0 { c.tangential_force / ft } else { DVec3::ZERO };
        match c.partner {
            Partner::Particle(j) => {
                if !s.particles[c.i as usize].fixed {
                    line(c.i as i64, j as i64, c, c.normal, tdir, ft);
                }
                if !s.particles[j as usize].fixed {
                    line(j as i64, c.i as i64, c, -c.normal, -tdir, ft);
                }
            }
            Partner::Wall(w) => line(c.i as i64, -(w as i64) - 1, c, -c.normal, -tdir, ft),
        }
    }
}
