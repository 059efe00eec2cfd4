//! Writers (and simple readers) for `.data`, `.ene` and `.fstat` records.
//!
//! Layouts follow MercuryDPM 1.0 (`DPMBase::outputXBallsData`, `writeEneHeader` /
//! `writeEneTimeStep`, `writeFstatHeader` / `BaseInteraction::writeToFStat`); see the README
//! for the column lists.

use std::fmt::Write as _;

use glam::{DQuat, DVec3};
use mercury_core::contact::TangentialModel;
use mercury_core::{Dimension, Partner, Simulation};

use crate::num::fmt_g;

/// Stream precision MercuryDPM uses for most values.
pub const PRECISION: usize = 10;
/// Precision MercuryDPM uses for positions in `.data` (and everything in `.restart`).
pub const POSITION_PRECISION: usize = 15;

/// Euler angles (roll, pitch, yaw) of a unit quaternion, as MercuryDPM's
/// `Quaternion::getEuler` (rotation about x, then y, then z; `q0` is the scalar part).
pub fn euler_angles(q: DQuat) -> DVec3 {
    let (q0, q1, q2, q3) = (q.w, q.x, q.y, q.z);
    let roll = (2.0 * (q0 * q1 + q2 * q3)).atan2(1.0 - 2.0 * (q1 * q1 + q2 * q2));
    let sinp = (2.0 * (q0 * q2 - q3 * q1)).clamp(-1.0, 1.0);
    let pitch = sinp.asin();
    let yaw = (2.0 * (q0 * q3 + q1 * q2)).atan2(1.0 - 2.0 * (q2 * q2 + q3 * q3));
    DVec3::new(roll, pitch, yaw)
}

fn g(x: f64) -> String {
    fmt_g(x, PRECISION)
}

fn gp(x: f64) -> String {
    fmt_g(x, POSITION_PRECISION)
}

/// Appends one `.data` record (header line plus one line per particle) for the current state.
///
/// - 3D: header `N t xmin ymin zmin xmax ymax zmax`; lines
///   `x y z vx vy vz r alpha beta gamma wx wy wz info` (14 columns, Euler angles).
/// - 2D: header `N t xmin ymin xmax ymax`; lines `x y vx vy r theta_z -w_z info` (8 columns).
///
/// `info` is MercuryDPM's `BaseParticle::getInfo`: the particle's user value where a driver or
/// scene set one ([`mercury_core::Particle::with_xi`]), otherwise its species index (so
/// `data2pvd`'s `Species` array tells the species apart).
pub fn write_data_record(out: &mut String, sim: &Simulation) {
    let p = sim.particles();
    let (lo, hi) = (sim.domain_min(), sim.domain_max());
    let t = g(sim.time());
    match sim.dimension() {
        Dimension::Three => {
            let _ = writeln!(
                out,
                "{} {t} {} {} {} {} {} {}",
                p.len(),
                g(lo.x),
                g(lo.y),
                g(lo.z),
                g(hi.x),
                g(hi.y),
                g(hi.z)
            );
            for i in 0..p.len() {
                let (x, v, w) = (p.position()[i], p.velocity()[i], p.angular_velocity()[i]);
                let e = euler_angles(p.orientation()[i]);
                let _ = writeln!(
                    out,
                    "{} {} {} {} {} {} {} {} {} {} {} {} {} {}",
                    gp(x.x),
                    gp(x.y),
                    gp(x.z),
                    g(v.x),
                    g(v.y),
                    g(v.z),
                    g(p.radius()[i]),
                    g(e.x),
                    g(e.y),
                    g(e.z),
                    g(w.x),
                    g(w.y),
                    g(w.z),
                    g(p.info(i))
                );
            }
        }
        Dimension::Two => {
            let _ = writeln!(out, "{} {t} {} {} {} {}", p.len(), g(lo.x), g(lo.y), g(hi.x), g(hi.y));
            for i in 0..p.len() {
                let (x, v, w) = (p.position()[i], p.velocity()[i], p.angular_velocity()[i]);
                let theta = euler_angles(p.orientation()[i]).z;
                let _ = writeln!(
                    out,
                    "{} {} {} {} {} {} {} {}",
                    gp(x.x),
                    gp(x.y),
                    g(v.x),
                    g(v.y),
                    g(p.radius()[i]),
                    g(theta),
                    g(-w.z),
                    g(p.info(i))
                );
            }
        }
    }
}

/// Column names of `.ene`, in order (MercuryDPM 1.0 header).
pub const ENE_COLUMNS: [&str; 8] = [
    "time",
    "gravitEnergy",
    "traKineticEnergy",
    "rotKineticEnergy",
    "elasticEnergy",
    "centerOfMassX",
    "centerOfMassY",
    "centerOfMassZ",
];

const ENE_WIDTH: usize = PRECISION + 6;

/// Appends the `.ene` header line (right-aligned columns of width 16).
pub fn write_ene_header(out: &mut String) {
    let cols: Vec<String> = ENE_COLUMNS.iter().map(|c| format!("{c:>ENE_WIDTH$}")).collect();
    out.push_str(&cols.join(" "));
    out.push('\n');
}

/// Appends one `.ene` line: time, gravitational, translational kinetic, rotational kinetic and
/// elastic energy, centre of mass.
pub fn write_ene_record(out: &mut String, sim: &Simulation) {
    let e = sim.energies();
    let c = e.center_of_mass;
    let vals = [sim.time(), e.gravitational, e.kinetic, e.rotational, e.elastic, c.x, c.y, c.z];
    let cols: Vec<String> = vals.iter().map(|&v| format!("{:>ENE_WIDTH$}", g(v))).collect();
    out.push_str(&cols.join(" "));
    out.push('\n');
}

/// Appends one `.fstat` record: three header lines
/// (`# t 1`, `# xmin ymin zmin xmax ymax zmax`, `# rmin rmax 0 0 0 0`) and one line per
/// contact side `t i j cx cy cz delta deltat fn ft nx ny nz tx ty tz`. `deltat` is the length
/// of the tangential spring, negative for spring-dashpot sliding friction as MercuryDPM writes
/// it.
///
/// A particle pair gives two lines, `(i, j, n)` and `(j, i, -n)`, with `n` pointing from the
/// second index to the first; a side whose first particle is fixed is skipped. A wall contact
/// gives one line with `j = -(wall + 1)` and, as MercuryDPM writes it, normal and tangent
/// pointing from the particle into the wall.
pub fn write_fstat_record(out: &mut String, sim: &Simulation) {
    let t = g(sim.time());
    let (lo, hi) = (sim.domain_min(), sim.domain_max());
    let (rmin, rmax) = sim.radius_range();
    let _ = writeln!(out, "# {t} 1");
    let _ = writeln!(out, "# {} {} {} {} {} {}", g(lo.x), g(lo.y), g(lo.z), g(hi.x), g(hi.y), g(hi.z));
    let _ = writeln!(out, "# {} {} 0 0 0 0", g(rmin), g(rmax));
    let fixed = sim.particles().fixed();
    let species = sim.particles().species();
    // MercuryDPM's `SlidingFrictionInteraction::getTangentialOverlap` is minus the spring's
    // length ("should be positive", a todo there); the other laws write their value as it is.
    let deltat = |i: u32, partner: Partner, length: f64| {
        let other = match partner {
            Partner::Particle(j) => species[j as usize] as usize,
            Partner::Wall(w) => sim.walls()[w as usize].species,
        };
        match sim.species().pair(species[i as usize] as usize, other).friction.tangential {
            TangentialModel::Sliding(_) => -length,
            _ => length,
        }
    };
    let mut line = |i: i64, j: i64, c: DVec3, delta: f64, dt: f64, fnorm: f64, ft: f64, n: DVec3, tdir: DVec3| {
        let _ = writeln!(
            out,
            "{t} {i} {j} {} {} {} {} {} {} {} {} {} {} {} {} {}",
            g(c.x),
            g(c.y),
            g(c.z),
            g(delta),
            g(dt),
            g(fnorm),
            g(ft),
            g(n.x),
            g(n.y),
            g(n.z),
            g(tdir.x),
            g(tdir.y),
            g(tdir.z)
        );
    };
    for d in sim.contact_details() {
        let dt = deltat(d.i, d.partner, d.tangential_overlap);
        let fnorm = d.normal_force;
        let ftv = d.tangential_force;
        let ft = ftv.length();
        let tdir = if ft > 0.0 { ftv / ft } else { DVec3::ZERO };
        match d.partner {
            Partner::Particle(j) => {
                if !fixed[d.i as usize] {
                    line(d.i as i64, j as i64, d.contact_point, d.overlap, dt, fnorm, ft, d.normal, tdir);
                }
                if !fixed[j as usize] {
                    line(j as i64, d.i as i64, d.contact_point, d.overlap, dt, fnorm, ft, -d.normal, -tdir);
                }
            }
            Partner::Wall(w) => {
                line(d.i as i64, -(w as i64) - 1, d.contact_point, d.overlap, dt, fnorm, ft, -d.normal, -tdir);
            }
        }
    }
}

/// One record of a `.data` file.
#[derive(Debug, Clone, PartialEq)]
pub struct DataRecord {
    /// Simulated time.
    pub time: f64,
    /// Domain minimum (z = 0 for 2D files).
    pub domain_min: DVec3,
    /// Domain maximum.
    pub domain_max: DVec3,
    /// One row per particle: 8 columns (2D) or 14 (3D).
    pub rows: Vec<Vec<f64>>,
}

/// Column names of a 3D `.data` particle line (README "Output files"): position, velocity,
/// radius, orientation (Euler angles), angular velocity and the user value.
pub const DATA_COLUMNS_3D: [&str; 14] =
    ["x", "y", "z", "vx", "vy", "vz", "r", "alpha", "beta", "gamma", "wx", "wy", "wz", "info"];

/// Column names of a 2D `.data` particle line: `neg_wz` is `-w_z`, as MercuryDPM writes it.
pub const DATA_COLUMNS_2D: [&str; 8] = ["x", "y", "vx", "vy", "r", "theta", "neg_wz", "info"];

impl DataRecord {
    /// The column names of this record's particle lines ([`DATA_COLUMNS_3D`] or
    /// [`DATA_COLUMNS_2D`], by the number of columns).
    pub fn columns(&self) -> &'static [&'static str] {
        match self.rows.first().map(Vec::len) {
            Some(8) => &DATA_COLUMNS_2D,
            _ => &DATA_COLUMNS_3D,
        }
    }
}

/// One line of a `.ene` file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EneRecord {
    /// Time.
    pub time: f64,
    /// Gravitational energy.
    pub gravitational: f64,
    /// Translational kinetic energy.
    pub kinetic: f64,
    /// Rotational kinetic energy.
    pub rotational: f64,
    /// Elastic energy.
    pub elastic: f64,
    /// Centre of mass.
    pub center_of_mass: DVec3,
}

impl EneRecord {
    /// Total energy.
    pub fn total(&self) -> f64 {
        self.gravitational + self.kinetic + self.rotational + self.elastic
    }
}
