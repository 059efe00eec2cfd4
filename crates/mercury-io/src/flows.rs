//! Files of the flow drivers: the discharge curve (`NAME.discharge`) of a deletion boundary
//! and time-averaged depth profiles (`NAME.profile`).
//!
//! `NAME.discharge`: comment lines `# KEY VALUE` (scene values such as the outlet size),
//! a header line `time mass count`, then one line per record: the
//! simulated time, the cumulative mass removed and the cumulative number of particles
//! removed (exact round-trip numbers).
//!
//! `NAME.profile`: a comment line `# samples N axis A area S`, a header line
//! `z solidFraction density vx vy vz sxx syy szz sxy sxz syz kxx kyy kzz kxz`, then one line
//! per bin: the bin centre, solid fraction, mass density, mean velocity, the total stress
//! (kinetic + contact, compressive positive: `sxx ... syz`) and the kinetic part's
//! diagonal and xz component (`kxx kyy kzz kxz`).

use std::path::Path;

use mercury_core::{DeletionBoundary, DischargeRecord, OpeningSnapshot};
use mercury_post::{DepthProfile, ProfileAccumulator};

use crate::error::IoError;
use crate::num::fmt_exact;
use crate::output::write_atomic;
use crate::state_io::{StateReader, StateWriter};

/// Header line of a discharge file.
pub const DISCHARGE_HEADER: &str = "time mass count";

/// Header line of a profile file (after the comment line).
pub const PROFILE_HEADER: &str = "z solidFraction density vx vy vz sxx syy szz sxy sxz syz kxx kyy kzz kxz";

/// A discharge file's content.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Discharge {
    /// The `# KEY VALUE` lines.
    pub meta: Vec<(String, f64)>,
    /// The records.
    pub records: Vec<DischargeRecord>,
}

impl Discharge {
    /// The value of a `# KEY VALUE` line.
    pub fn meta(&self, key: &str) -> Option<f64> {
        self.meta.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }
}

/// Writes a discharge curve (replacing the file, atomically), preceded by `# KEY VALUE`
/// lines for the finite values of `meta` (keys without spaces).
pub fn write_discharge(path: &Path, meta: &[(&str, f64)], records: &[DischargeRecord]) -> Result<(), IoError> {
    let mut s = String::with_capacity(32 * (records.len() + 1));
    for (k, v) in meta.iter().filter(|(_, v)| v.is_finite()) {
        s.push_str(&format!("# {} {}\n", k.replace(' ', "_"), fmt_exact(*v)));
    }
    s.push_str(DISCHARGE_HEADER);
    s.push('\n');
    for r in records {
        s.push_str(&format!("{} {} {}\n", fmt_exact(r.time), fmt_exact(r.mass), r.count));
    }
    write_atomic(path, s.as_bytes())
}

fn format_error(path: &Path, line: usize, field: &str, message: String) -> IoError {
    IoError::Format { path: path.to_path_buf(), line, field: field.into(), message }
}

fn parse_f64(path: &Path, line: usize, field: &str, tok: Option<&str>) -> Result<f64, IoError> {
    let tok = tok.ok_or_else(|| format_error(path, line, field, "missing value".into()))?;
    tok.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format_error(path, line, field, format!("expected a finite number, got '{tok}'")))
}

/// Reads a discharge file written by [`write_discharge`].
pub fn read_discharge(path: &Path) -> Result<Discharge, IoError> {
    let text = crate::read_text(path)?;
    let mut lines = text.lines().enumerate().peekable();
    let mut meta = Vec::new();
    while let Some((k, line)) = lines.next_if(|(_, l)| l.starts_with('#')) {
        let mut t = line[1..].split_whitespace();
        let key = t.next().ok_or_else(|| format_error(path, k + 1, "meta", "expected '# KEY VALUE'".into()))?;
        meta.push((key.to_string(), parse_f64(path, k + 1, key, t.next())?));
    }
    match lines.next() {
        Some((_, h)) if h.trim() == DISCHARGE_HEADER => {}
        other => {
            return Err(format_error(
                path,
                other.map_or(1, |(k, _)| k + 1),
                "header",
                format!("expected '{DISCHARGE_HEADER}', got '{}'", other.map_or("", |(_, h)| h)),
            ));
        }
    }
    let mut out = Vec::new();
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let n = k + 1;
        let mut t = line.split_whitespace();
        let time = parse_f64(path, n, "time", t.next())?;
        let mass = parse_f64(path, n, "mass", t.next())?;
        let tok = t.next().ok_or_else(|| format_error(path, n, "count", "missing value".into()))?;
        let count = tok
            .parse::<u64>()
            .map_err(|_| format_error(path, n, "count", format!("expected an integer >= 0, got '{tok}'")))?;
        out.push(DischargeRecord { time, mass, count });
    }
    Ok(Discharge { meta, records: out })
}

/// One line of a profile file, as read back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileRow {
    /// Bin centre.
    pub z: f64,
    /// Solid fraction.
    pub solid_fraction: f64,
    /// Mass density.
    pub density: f64,
    /// Mean velocity.
    pub velocity: [f64; 3],
    /// Total stress `[sxx, syy, szz, sxy, sxz, syz]`.
    pub stress: [f64; 6],
    /// Kinetic stress `[kxx, kyy, kzz, kxz]`.
    pub kinetic: [f64; 4],
}

/// Writes a depth profile (replacing the file, atomically).
pub fn write_profile(path: &Path, profile: &DepthProfile) -> Result<(), IoError> {
    let s = &profile.settings;
    let mut out =
        format!("# samples {} axis {} area {}\n{PROFILE_HEADER}\n", profile.samples, s.axis, fmt_exact(s.area));
    for b in &profile.bins {
        let t = b.stress();
        let k = b.kinetic_stress;
        let vals = [
            b.z,
            b.solid_fraction,
            b.density,
            b.velocity.x,
            b.velocity.y,
            b.velocity.z,
            t[0][0],
            t[1][1],
            t[2][2],
            t[0][1],
            t[0][2],
            t[1][2],
            k[0][0],
            k[1][1],
            k[2][2],
            k[0][2],
        ];
        let line: Vec<String> = vals.iter().map(|&v| fmt_exact(v)).collect();
        out.push_str(&line.join(" "));
        out.push('\n');
    }
    write_atomic(path, out.as_bytes())
}

/// Reads a profile file written by [`write_profile`].
pub fn read_profile(path: &Path) -> Result<Vec<ProfileRow>, IoError> {
    let text = crate::read_text(path)?;
    let mut rows = Vec::new();
    let mut header_seen = false;
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        if !header_seen {
            if line.trim() != PROFILE_HEADER {
                return Err(format_error(path, n, "header", format!("expected '{PROFILE_HEADER}', got '{line}'")));
            }
            header_seen = true;
            continue;
        }
        let names: Vec<&str> = PROFILE_HEADER.split(' ').collect();
        let mut t = line.split_whitespace();
        let mut v = [0.0; 16];
        for (slot, name) in v.iter_mut().zip(&names) {
            *slot = parse_f64(path, n, name, t.next())?;
        }
        rows.push(ProfileRow {
            z: v[0],
            solid_fraction: v[1],
            density: v[2],
            velocity: [v[3], v[4], v[5]],
            stress: [v[6], v[7], v[8], v[9], v[10], v[11]],
            kinetic: [v[12], v[13], v[14], v[15]],
        });
    }
    if !header_seen {
        return Err(format_error(path, 1, "header", format!("missing '{PROFILE_HEADER}'")));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discharge_round_trips_and_errors_name_line_and_field() {
        let dir = std::env::temp_dir().join(format!("mercury-discharge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("h.discharge");
        let recs = vec![
            DischargeRecord { time: 0.1, mass: 1.0 / 3.0, count: 1 },
            DischargeRecord { time: 0.25, mass: 2.5e-7, count: 7 },
        ];
        write_discharge(&path, &[("outlet", 5.0), ("skipped", f64::NAN)], &recs).unwrap();
        let d = read_discharge(&path).unwrap();
        assert_eq!(d.records, recs);
        assert_eq!(d.meta("outlet"), Some(5.0));
        assert_eq!(d.meta("skipped"), None);
        std::fs::write(&path, "time mass count\n0.1 x 3\n").unwrap();
        let e = read_discharge(&path).unwrap_err().to_string();
        assert!(e.contains(":2: mass"), "{e}");
        std::fs::write(&path, "t m\n").unwrap();
        assert!(read_discharge(&path).unwrap_err().to_string().contains("header"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

// ----- state carried in restart files (see `crate::state_io`) -----

/// Writes a profile accumulator's running sums as lines `KEY_samples`, `KEY_volume`, ... of a
/// restart section (every number exact), so that a continued run's `NAME.profile` equals an
/// uninterrupted run's.
pub fn save_profile_sums(w: &mut StateWriter, key: &str, acc: &ProfileAccumulator) {
    let s = acc.sums();
    let flat = |ts: &[mercury_post::Tensor]| -> Vec<f64> { ts.iter().flatten().flatten().copied().collect() };
    w.u64(&format!("{key}_samples"), s.samples as u64)
        .f64s(&format!("{key}_volume"), &s.volume)
        .f64s(&format!("{key}_mass"), &s.mass)
        .vec3s(&format!("{key}_momentum"), &s.momentum)
        .f64s(&format!("{key}_mvv"), &flat(&s.mvv))
        .f64s(&format!("{key}_contact"), &flat(&s.contact));
}

/// Reads back [`save_profile_sums`] into `acc` (an accumulator with the run's settings).
pub fn load_profile_sums(r: &StateReader, key: &str, acc: ProfileAccumulator) -> Result<ProfileAccumulator, IoError> {
    let n = acc.settings().bins;
    let tensors = |name: &str| -> Result<Vec<mercury_post::Tensor>, IoError> {
        let flat = r.f64s(&format!("{key}_{name}"), Some(9 * n))?;
        Ok(flat.chunks_exact(9).map(|c| [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]]).collect())
    };
    let samples = r.u64(&format!("{key}_samples"))?;
    let sums = mercury_post::ProfileSums {
        samples: usize::try_from(samples).map_err(|_| r.error(None, &format!("{key}_samples"), "too large"))?,
        volume: r.f64s(&format!("{key}_volume"), Some(n))?,
        mass: r.f64s(&format!("{key}_mass"), Some(n))?,
        momentum: r.vec3s(&format!("{key}_momentum"), Some(n))?,
        mvv: tensors("mvv")?,
        contact: tensors("contact")?,
    };
    acc.with_sums(sums).map_err(|e| r.error(None, key, e.to_string()))
}

/// Writes a deletion boundary's totals and discharge curve as lines `KEY_removed` (mass,
/// count) and `KEY_time`, `KEY_mass`, `KEY_count` (the records).
pub fn save_deletion(w: &mut StateWriter, key: &str, d: &DeletionBoundary) {
    let h = d.history();
    w.f64(&format!("{key}_removed_mass"), d.removed_mass())
        .u64(&format!("{key}_removed_count"), d.removed_count())
        .f64s(&format!("{key}_time"), &h.iter().map(|r| r.time).collect::<Vec<_>>())
        .f64s(&format!("{key}_mass"), &h.iter().map(|r| r.mass).collect::<Vec<_>>())
        .u64s(&format!("{key}_count"), &h.iter().map(|r| r.count).collect::<Vec<_>>());
}

/// Reads back [`save_deletion`] into `d` (the boundary as the run built it).
pub fn load_deletion(r: &StateReader, key: &str, d: DeletionBoundary) -> Result<DeletionBoundary, IoError> {
    let time = r.f64s(&format!("{key}_time"), None)?;
    let mass = r.f64s(&format!("{key}_mass"), Some(time.len()))?;
    let count = r.u64s(&format!("{key}_count"), Some(time.len()))?;
    let history = (0..time.len()).map(|k| DischargeRecord { time: time[k], mass: mass[k], count: count[k] }).collect();
    Ok(d.with_removed(r.f64(&format!("{key}_removed_mass"))?, r.u64(&format!("{key}_removed_count"))?)
        .with_history(history))
}

/// Writes what a discharge file records at the opening (`None`: not opened yet) as the line
/// `KEY mass count kinetic_energy top` (or `KEY none`).
pub fn save_opening(w: &mut StateWriter, key: &str, o: Option<OpeningSnapshot>) {
    match o {
        Some(o) => w.f64s(key, &[o.mass, o.count, o.kinetic_energy, o.top]),
        None => w.words(key, &["none"]),
    };
}

/// Reads back [`save_opening`].
pub fn load_opening(r: &StateReader, key: &str) -> Result<Option<OpeningSnapshot>, IoError> {
    if r.words(key)? == ["none"] {
        return Ok(None);
    }
    let v = r.f64s(key, Some(4))?;
    Ok(Some(OpeningSnapshot { mass: v[0], count: v[1], kinetic_energy: v[2], top: v[3] }))
}

#[cfg(test)]
mod state_tests {
    use super::*;
    use mercury_core::HookState;

    #[test]
    fn profile_deletion_and_opening_state_read_back_exactly() {
        let settings =
            mercury_post::ProfileSettings { axis: 2, lo: 0.0, hi: 2.0, bins: 2, area: 1.0, include_fixed: false };
        let mut acc = ProfileAccumulator::new(settings).unwrap();
        let mut sim = mercury_core::Simulation::new("p");
        sim.add_species(mercury_core::contact::Species::linear(1.0, 1.0, 0.0).unwrap());
        sim.add_particle(
            mercury_core::Particle::new(glam::DVec3::new(0.3, 0.1, 0.7), 0.3).with_velocity(glam::DVec3::new(
                0.1,
                0.2,
                1.0 / 3.0,
            )),
        )
        .unwrap();
        acc.add(&sim);
        let mut d = DeletionBoundary::plane(glam::DVec3::Z, 0.5).unwrap();
        d.apply(&mut sim);
        let opening = OpeningSnapshot { mass: 1.0 / 7.0, count: 3.0, kinetic_energy: f64::NAN, top: -0.0 };
        let mut w = StateWriter::new();
        save_profile_sums(&mut w, "p", &acc);
        save_deletion(&mut w, "d", &d);
        save_opening(&mut w, "o", Some(opening));
        save_opening(&mut w, "none", None);
        let mut st = HookState::new();
        st.set("x", w.into_lines());
        let r = StateReader::open(&st, "x").unwrap();
        let back = load_profile_sums(&r, "p", ProfileAccumulator::new(settings).unwrap()).unwrap();
        assert_eq!(back.sums(), acc.sums());
        assert_eq!(back.samples(), 1);
        let dd = load_deletion(&r, "d", DeletionBoundary::plane(glam::DVec3::Z, 0.5).unwrap()).unwrap();
        assert_eq!(dd, d);
        assert_eq!(dd.removed_count(), 1);
        let o = load_opening(&r, "o").unwrap().unwrap();
        assert_eq!((o.mass, o.count, o.top.to_bits()), (1.0 / 7.0, 3.0, (-0.0f64).to_bits()));
        assert!(o.kinetic_energy.is_nan());
        assert!(load_opening(&r, "none").unwrap().is_none());
        // A profile with other settings does not take these sums.
        let other = mercury_post::ProfileSettings { bins: 3, ..settings };
        assert!(load_profile_sums(&r, "p", ProfileAccumulator::new(other).unwrap()).is_err());
    }
}
