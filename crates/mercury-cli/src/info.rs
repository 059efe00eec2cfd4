//! `mercury info FILE`: a short summary of any file mercury writes.

use std::path::Path;

use anyhow::bail;
use mercury::io::vtk::{read_pvd, read_vtu_summary};
use mercury::io::{EneRecord, fmt_g, read_data, read_ene, read_restart, read_text};
use mercury::{Dimension, WallShape};

use crate::fstat::summarize_fstat;

fn g(x: f64) -> String {
    fmt_g(x, 6)
}

fn range(a: f64, b: f64) -> String {
    format!("{} .. {}", g(a), g(b))
}

fn data_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let records = read_data(path)?;
    let mut out = vec![format!("{}: MercuryDPM data file (particle states, xballs format)", path.display())];
    out.push(format!("records: {}", records.len()));
    let (Some(first), Some(last)) = (records.first(), records.last()) else {
        return Ok(out);
    };
    let dim = records.iter().find_map(|r| r.rows.first()).map(|row| if row.len() == 8 { "2D" } else { "3D" });
    out.push(format!("dimension: {}", dim.unwrap_or("unknown (no particles)")));
    let counts: Vec<usize> = records.iter().map(|r| r.rows.len()).collect();
    let (min, max) = (counts.iter().min().copied().unwrap_or(0), counts.iter().max().copied().unwrap_or(0));
    if min == max {
        out.push(format!("particles: {max}"));
    } else {
        out.push(format!(
            "particles: {} at first, {} at last (min {min}, max {max})",
            counts[0],
            counts[counts.len() - 1]
        ));
    }
    out.push(format!("time: {}", range(first.time, last.time)));
    let (lo, hi) = (first.domain_min, first.domain_max);
    out.push(format!("domain: ({}, {}, {}) .. ({}, {}, {})", g(lo.x), g(lo.y), g(lo.z), g(hi.x), g(hi.y), g(hi.z)));
    Ok(out)
}

fn energies(label: &str, r: &EneRecord) -> String {
    format!(
        "{label} (t = {}): gravitational {}, kinetic {}, rotational {}, elastic {}, total {}",
        g(r.time),
        g(r.gravitational),
        g(r.kinetic),
        g(r.rotational),
        g(r.elastic),
        g(r.total())
    )
}

fn ene_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let records = read_ene(path)?;
    let mut out = vec![format!("{}: MercuryDPM energy file", path.display())];
    out.push(format!("records: {}", records.len()));
    if let (Some(first), Some(last)) = (records.first(), records.last()) {
        out.push(format!("time: {}", range(first.time, last.time)));
        out.push(energies("initial", first));
        out.push(energies("final", last));
        let (e0, e1) = (first.total(), last.total());
        if e0 != 0.0 {
            out.push(format!("total energy change: {} (relative {})", g(e1 - e0), g((e1 - e0) / e0.abs())));
        } else {
            out.push(format!("total energy change: {}", g(e1 - e0)));
        }
    }
    Ok(out)
}

fn fstat_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let s = summarize_fstat(path, &read_text(path)?)?;
    let mut out = vec![format!("{}: MercuryDPM contact force file", path.display())];
    out.push(format!("records: {}", s.records));
    if let Some((a, b)) = s.time_range {
        out.push(format!("time: {}", range(a, b)));
    }
    let at = s.max_contacts_time.map(|t| format!(" (t = {})", g(t))).unwrap_or_default();
    out.push(format!("max contacts: {}{at}", s.max_contacts));
    out.push(format!("contact lines: {}", s.lines));
    Ok(out)
}

fn restart_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let r = read_restart(path)?;
    let writer = match r.source {
        mercury::io::RestartSource::Mercury => "mercury",
        mercury::io::RestartSource::MercuryDpm => "MercuryDPM",
    };
    let sim = r.sim;
    let dim = match sim.dimension() {
        Dimension::Two => "2D",
        Dimension::Three => "3D",
    };
    let walls: Vec<&str> = sim
        .walls()
        .iter()
        .map(|w| match w.shape {
            WallShape::Infinite(_) => "infinite",
            WallShape::Intersection(_) => "intersection",
            WallShape::Axisymmetric(_) => "axisymmetric",
        })
        .collect();
    let n_int = sim.pair_contacts().len() + sim.wall_contacts().len();
    Ok(vec![
        format!("{}: {writer} restart file", path.display()),
        format!("name: {}", sim.name()),
        format!("time: {} of {} (step {}, dt = {})", g(sim.time()), g(sim.time_max()), sim.steps(), g(sim.time_step())),
        format!("dimension: {dim}"),
        format!("particles: {}", sim.particles().len()),
        format!("species: {}", sim.species().len()),
        format!(
            "walls: {}{}",
            walls.len(),
            if walls.is_empty() { String::new() } else { format!(" ({})", walls.join(", ")) }
        ),
        format!("interactions: {n_int}"),
    ])
}

fn vtu_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let s = read_vtu_summary(path)?;
    let mut out = vec![format!("{}: VTK unstructured grid", path.display())];
    if let Some(t) = s.time {
        out.push(format!("time: {}", g(t)));
    }
    out.push(format!("points: {}", s.points));
    out.push(format!("cells: {}", s.cells));
    if !s.point_arrays.is_empty() {
        out.push(format!("point arrays: {}", s.point_arrays.join(", ")));
    }
    if !s.cell_arrays.is_empty() {
        out.push(format!("cell arrays: {}", s.cell_arrays.join(", ")));
    }
    Ok(out)
}

fn pvd_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let entries = read_pvd(path)?;
    let mut out = vec![format!("{}: ParaView collection", path.display())];
    out.push(format!("data sets: {}", entries.len()));
    let (Some(first), Some(last)) = (entries.first(), entries.last()) else {
        return Ok(out);
    };
    out.push(format!("time: {}", range(first.time, last.time)));
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut points = Vec::with_capacity(entries.len());
    for e in &entries {
        let file = dir.join(&e.file);
        match read_vtu_summary(&file) {
            Ok(s) => points.push(s.points),
            Err(err) => bail!("{} lists {} at t = {}, which cannot be read: {err}", path.display(), e.file, g(e.time)),
        }
    }
    let (min, max) = (points.iter().min().copied().unwrap_or(0), points.iter().max().copied().unwrap_or(0));
    out.push(if min == max {
        format!("points per data set: {max}")
    } else {
        format!("points per data set: {min} .. {max}")
    });
    out.push(format!("files: {} .. {}", first.file, last.file));
    Ok(out)
}

fn mbin_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let snaps = mercury::io::binary::read_binary(path)?;
    let mut out =
        vec![format!("{}: mercury binary particle file (exact particle and contact records)", path.display())];
    out.push(format!("records: {}", snaps.len()));
    let (Some(first), Some(last)) = (snaps.first(), snaps.last()) else {
        return Ok(out);
    };
    out.push(format!("dimension: {}", if first.dimension == Dimension::Two { "2D" } else { "3D" }));
    out.push(format!("time: {} (step {} .. {})", range(first.time, last.time), first.step, last.step));
    let counts: Vec<usize> = snaps.iter().map(|s| s.particles.len()).collect();
    let contacts: Vec<usize> = snaps.iter().map(|s| s.contacts.len()).collect();
    let mm = |v: &[usize]| (v.iter().min().copied().unwrap_or(0), v.iter().max().copied().unwrap_or(0));
    let (pmin, pmax) = mm(&counts);
    out.push(if pmin == pmax { format!("particles: {pmax}") } else { format!("particles: {pmin} .. {pmax}") });
    let (cmin, cmax) = mm(&contacts);
    out.push(format!("contacts per record: {cmin} .. {cmax}"));
    let mass: f64 = last.particles.iter().filter(|p| !p.fixed).map(|p| p.mass).sum();
    out.push(format!("mass of the free particles (last record): {}", g(mass)));
    let (lo, hi) = (first.domain_min, first.domain_max);
    out.push(format!("domain: ({}, {}, {}) .. ({}, {}, {})", g(lo.x), g(lo.y), g(lo.z), g(hi.x), g(hi.y), g(hi.z)));
    Ok(out)
}

fn stat_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let s = mercury::io::cg::read_stat(path)?;
    let blocks = {
        let mut t: Vec<u64> = s.rows.iter().map(|r| r[0].to_bits()).collect();
        t.dedup();
        t.len()
    };
    Ok(vec![
        format!("{}: coarse-grained fields (MercuryCG .stat)", path.display()),
        format!("settings: {}", s.header),
        format!("columns: {}", s.names.len()),
        format!("rows: {} in {blocks} blocks", s.rows.len()),
    ])
}

/// `mercury info FILE`.
pub(crate) fn info_command(path: &Path) -> anyhow::Result<()> {
    if !path.exists() {
        bail!("{}: no such file", path.display());
    }
    let lines = match path.extension().and_then(|e| e.to_str()) {
        Some("data") => data_info(path)?,
        Some("ene") => ene_info(path)?,
        Some("fstat") => fstat_info(path)?,
        Some("restart") => restart_info(path)?,
        Some("vtu") => vtu_info(path)?,
        Some("pvd") => pvd_info(path)?,
        Some("mbin") => mbin_info(path)?,
        Some("stat") => stat_info(path)?,
        other => bail!(
            "{}: unknown kind of file{}; expected .data, .ene, .fstat, .restart, .vtu, .pvd, .mbin or .stat",
            path.display(),
            other.map(|e| format!(" '.{e}'")).unwrap_or_default()
        ),
    };
    let mut lines = lines.into_iter();
    if let Some(head) = lines.next() {
        println!("{head}");
    }
    for l in lines {
        println!("  {l}");
    }
    Ok(())
}
