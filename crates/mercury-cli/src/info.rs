//! `mercury info FILE`: a short summary of any file mercury writes.

use std::path::Path;

use anyhow::bail;
use mercury::Dimension;
use mercury::fmt::{count, sig};
use mercury::io::flows::{read_discharge, read_profile};
use mercury::io::vtk::{read_pvd, read_vtu_summary};
use mercury::io::{EneRecord, read_data, read_ene, read_restart, read_text, read_track};

use crate::fstat::summarize_fstat;

/// Six significant digits: a summary that a physicist can compare between runs.
fn g(x: f64) -> String {
    sig(x, 6)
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
    let n_int = sim.pair_contacts().len() + sim.wall_contacts().len();
    let mut lines = vec![
        format!("{}: {writer} restart file", path.display()),
        format!("name: {}", sim.name()),
        format!("time: {} of {} (step {}, dt = {})", g(sim.time()), g(sim.time_max()), sim.steps(), g(sim.time_step())),
        format!("dimension: {dim}"),
        format!("particles: {}", sim.particles().len()),
        format!("species: {}", sim.species().len()),
        format!("walls: {}", sim.walls().len()),
    ];
    for (i, w) in sim.walls().iter().enumerate() {
        lines.push(format!("  wall {i}: {}", w.shape.describe()));
    }
    lines.push(format!("interactions: {n_int}"));
    Ok(lines)
}

fn profile_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let rows = read_profile(path)?;
    let mut out = vec![format!("{}: time-averaged depth profile", path.display())];
    // The comment line: `# samples N axis A area S`.
    if let Some(head) = read_text(path)?.lines().find(|l| l.starts_with('#')) {
        let t: Vec<&str> = head.trim_start_matches('#').split_whitespace().collect();
        let get = |k: &str| t.iter().position(|w| *w == k).and_then(|i| t.get(i + 1)).copied().unwrap_or("?");
        let axis = match get("axis") {
            "0" => "x",
            "1" => "y",
            "2" => "z",
            a => a,
        };
        out.push(format!("samples: {}, depth axis {axis}, cross-section {}", get("samples"), get("area")));
    }
    out.push(format!("bins: {}", rows.len()));
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else { return Ok(out) };
    out.push(format!("depth: {} (bin centres)", range(first.z, last.z)));
    let dense = rows.iter().max_by(|a, b| a.solid_fraction.total_cmp(&b.solid_fraction)).unwrap_or(first);
    out.push(format!("largest solid fraction: {} at {}", g(dense.solid_fraction), g(dense.z)));
    let fast = rows.iter().max_by(|a, b| a.velocity[0].abs().total_cmp(&b.velocity[0].abs())).unwrap_or(first);
    out.push(format!("largest |vx|: {} at {}", g(fast.velocity[0]), g(fast.z)));
    // Where the bed ends: the highest bin above half the largest solid fraction.
    if let Some(top) =
        rows.iter().filter(|r| r.solid_fraction > 0.5 * dense.solid_fraction).map(|r| r.z).reduce(f64::max)
    {
        out.push(format!("flow height (solid fraction above half its largest): {}", g(top)));
    }
    Ok(out)
}

fn discharge_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let d = read_discharge(path)?;
    let mut out = vec![format!("{}: discharge curve (mass through the outlet against time)", path.display())];
    for (k, v) in &d.meta {
        out.push(format!("{k}: {}", g(*v)));
    }
    out.push(format!("records: {}", d.records.len()));
    let (Some(first), Some(last)) = (d.records.first(), d.records.last()) else {
        out.push("no particle left through the outlet".into());
        return Ok(out);
    };
    out.push(format!("time: {}", range(first.time, last.time)));
    out.push(format!("discharged: {}, mass {}", count(last.count, "particle"), g(last.mass)));
    if last.time > first.time {
        out.push(format!(
            "mean rate over the records: {} mass per unit time",
            g((last.mass - first.mass) / (last.time - first.time))
        ));
    }
    Ok(out)
}

fn track_info(path: &Path) -> anyhow::Result<Vec<String>> {
    let rows = read_track(path)?;
    let mut out = vec![format!("{}: particle track", path.display())];
    let mut ids: Vec<u64> = rows.iter().map(|r| r.id).collect();
    ids.sort_unstable();
    ids.dedup();
    let list: Vec<String> = ids.iter().map(u64::to_string).collect();
    out.push(format!("particles: {} (id {})", ids.len(), list.join(", ")));
    out.push(format!("lines: {}", rows.len()));
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else { return Ok(out) };
    out.push(format!("time: {}", range(first.time, last.time)));
    for id in &ids {
        let mine: Vec<_> = rows.iter().filter(|r| r.id == *id).collect();
        if let (Some(a), Some(b)) = (mine.first(), mine.last()) {
            let v = |x: mercury::DVec3| format!("({}, {}, {})", g(x.x), g(x.y), g(x.z));
            out.push(format!(
                "id {id}: {}, from {} at t = {} to {} at t = {}",
                count(mine.len(), "record"),
                v(a.position),
                g(a.time),
                v(b.position),
                g(b.time)
            ));
        }
    }
    Ok(out)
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
        Some("profile") => profile_info(path)?,
        Some("discharge") => discharge_info(path)?,
        Some("track") => track_info(path)?,
        Some("mbin") => mbin_info(path)?,
        Some("stat") => stat_info(path)?,
        other => bail!(
            "{}: unknown kind of file{}; expected .data, .ene, .fstat, .restart, .profile, .discharge, .track, .vtu, .pvd, .mbin or .stat",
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
