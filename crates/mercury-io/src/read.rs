//! Readers for `.data` and `.ene` files (post-processing, checks, conversion).

use std::path::Path;

use glam::DVec3;

use crate::formats::{DataRecord, EneRecord};
use crate::parse::Lines;
use crate::{IoError, read_text};

/// Reads every record of a `.data` file (2D files have 6-value headers and 8 columns, 3D
/// files 8-value headers and 14 columns).
pub fn read_data(path: &Path) -> Result<Vec<DataRecord>, IoError> {
    let text = read_text(path)?;
    parse_data(path, &text)
}

/// Parses `.data` text. A file without a record (empty, or only blank lines) is an error:
/// there is nothing to read, and reading nothing as a valid run hides a run that wrote none.
pub fn parse_data(path: &Path, text: &str) -> Result<Vec<DataRecord>, IoError> {
    if text.trim().is_empty() {
        return Err(IoError::Format {
            path: path.to_path_buf(),
            line: 1,
            field: "header".into(),
            message: "the file is empty: no records (expected a header `N t xmin ymin zmin xmax ymax zmax`)".into(),
        });
    }
    let mut lines = Lines::new(path, text);
    let mut out = Vec::new();
    while !lines.is_done() {
        let mut t = lines.next_tokens("header")?;
        let (cols, two_d) = match t.len() {
            6 => (8, true),
            8 => (14, false),
            k => return Err(t.err("header", format!("expected 6 (2D) or 8 (3D) values, found {k}"))),
        };
        let n = t.u64("N")? as usize;
        let time = t.f64("time")?;
        let (lo, hi) = if two_d {
            let (a, b, c, d) = (t.f64("xmin")?, t.f64("ymin")?, t.f64("xmax")?, t.f64("ymax")?);
            (DVec3::new(a, b, 0.0), DVec3::new(c, d, 0.0))
        } else {
            (t.vec3("min")?, t.vec3("max")?)
        };
        if !(lo.cmple(hi).all()) {
            return Err(t.err("min/max", format!("expected the domain's minimum <= maximum, found {lo} and {hi}")));
        }
        // The capacity is capped: the count comes from the file.
        let mut rows = Vec::with_capacity(n.min(1 << 16));
        let radius_col = if two_d { 4 } else { 6 };
        for k in 0..n {
            let mut t = lines.next_tokens("particle line")?;
            if t.len() != cols {
                return Err(t.err("particle line", format!("particle {k}: expected {cols} columns, found {}", t.len())));
            }
            let mut row = Vec::with_capacity(cols);
            for c in 0..cols {
                row.push(t.f64(&format!("column {}", c + 1))?);
            }
            if row[radius_col] <= 0.0 {
                return Err(t.err(
                    &format!("column {} (radius)", radius_col + 1),
                    format!("particle {k}: expected a radius > 0, found {}", row[radius_col]),
                ));
            }
            rows.push(row);
        }
        out.push(DataRecord { time, domain_min: lo, domain_max: hi, rows });
    }
    Ok(out)
}

/// Reads a `.ene` file (the header line is skipped).
pub fn read_ene(path: &Path) -> Result<Vec<EneRecord>, IoError> {
    let text = read_text(path)?;
    parse_ene(path, &text)
}

/// Parses `.ene` text.
pub fn parse_ene(path: &Path, text: &str) -> Result<Vec<EneRecord>, IoError> {
    let mut lines = Lines::new(path, text);
    let mut out = Vec::new();
    while !lines.is_done() {
        let mut t = lines.next_tokens("ene line")?;
        if t.peek().is_some_and(|w| w.parse::<f64>().is_err()) {
            continue; // header
        }
        if t.len() != 8 {
            return Err(t.err("ene line", format!("expected 8 columns, found {}", t.len())));
        }
        let rec = EneRecord {
            time: t.f64("time")?,
            gravitational: t.f64("gravitEnergy")?,
            kinetic: t.f64("traKineticEnergy")?,
            rotational: t.f64("rotKineticEnergy")?,
            elastic: t.f64("elasticEnergy")?,
            center_of_mass: {
                let x = t.word("centerOfMassX")?.parse().unwrap_or(f64::NAN);
                let y = t.word("centerOfMassY")?.parse().unwrap_or(f64::NAN);
                let z = t.word("centerOfMassZ")?.parse().unwrap_or(f64::NAN);
                DVec3::new(x, y, z)
            },
        };
        out.push(rec);
    }
    Ok(out)
}
