//! `mercury convert FILE --to FORMAT` for the formats besides ParaView's: `.data` or
//! `.mbin` to `data`, `fstat`, `xyz`, `dump` or `mbin`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::bail;
use mercury::io::snapshots::{write_data_snapshot, write_fstat_snapshot};
use mercury::io::trajectory::{TrajectoryFormat, write_snapshots};
use mercury::io::write_atomic;

use crate::cg::load_snapshots;
use crate::stem;

/// What `convert` can write from snapshots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SnapshotTarget {
    /// `NAME.data`
    Data,
    /// `NAME.fstat`
    Fstat,
    /// A trajectory or binary file.
    Trajectory(TrajectoryFormat),
}

/// Converts `file` (`.data` with its `.fstat` and `.restart` beside it when present, or
/// `.mbin`) to `target`, written to `out` [default: beside the input, the new extension].
pub(crate) fn convert_snapshots(file: &Path, target: SnapshotTarget, out: Option<PathBuf>) -> anyhow::Result<()> {
    let name = stem(file)?;
    let density = match file.extension().and_then(|e| e.to_str()) {
        // A .data file without its restart carries no masses: they are written as 0.
        Some("data") if !file.with_extension("restart").exists() => Some(f64::MIN_POSITIVE),
        _ => None,
    };
    let (snaps, what) = load_snapshots(file, None, None, density)?;
    let ext = match target {
        SnapshotTarget::Data => "data",
        SnapshotTarget::Fstat => "fstat",
        SnapshotTarget::Trajectory(f) => f.extension(),
    };
    let out = out.unwrap_or_else(|| file.with_file_name(format!("{name}.{ext}")));
    if out == file {
        bail!("{}: converting a file onto itself; give --out", file.display());
    }
    match target {
        SnapshotTarget::Data | SnapshotTarget::Fstat => {
            let mut text = String::new();
            for s in &snaps {
                if target == SnapshotTarget::Data {
                    write_data_snapshot(&mut text, s);
                } else {
                    write_fstat_snapshot(&mut text, s);
                }
            }
            write_atomic(&out, text.as_bytes())?;
        }
        SnapshotTarget::Trajectory(f) => write_snapshots(&out, f, &snaps)?,
    }
    let mut msg = format!("{what}: {} records -> {}", snaps.len(), out.display());
    if density.is_some() {
        let _ = write!(msg, " (no {name}.restart beside it: masses written as 0)");
    }
    println!("{msg}");
    Ok(())
}
