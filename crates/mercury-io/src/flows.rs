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

use mercury_core::DischargeRecord;
use mercury_post::DepthProfile;

use crate::error::IoError;
use crate::num::fmt_exact;
use crate::output::write_atomic;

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
