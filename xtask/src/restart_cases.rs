//! Restart files against MercuryDPM 1.0's reader, with the independent checker of
//! [`crate::restart_grammar`]: mercury's restarts of a free fall (in wall contact), a chute
//! (periodic, fixed bottom particles, friction) and both hourglasses (intersection and
//! axisymmetric walls, rolling friction) must give no finding, and what MercuryDPM would read
//! from them must be mercury's state (checked through physics, not through mercury's parser:
//! every particle's stored force is gravity plus the forces of its interaction lines, every
//! wall's force the reaction to them). MercuryDPM's own restarts are read by mercury, written
//! back (checked the same way) and resumed for a few steps. The `.fstat` records of a run
//! that writes both coincide with its `.data` records (MercuryCG's `fstatistics` pairs them by
//! order).

use std::collections::HashMap;
use std::path::Path;

use anyhow::Context;
use mercury::DVec3;
use mercury::check::{exceeds, nan_max};
use mercury::core::Simulation;
use mercury::geometry::WallShape;
use mercury::io::{RestartSource, parse_restart, write_restart_with};

use crate::cases::Case;
use crate::report::Check;
use crate::restart_grammar::{View, check, quaternion_axis};
use crate::util::{run_binary, testdata_dir};

/// The restart cases.
pub fn cases() -> Vec<Case> {
    vec![Case { name: "restart_mercurydpm", gold: false, long: false, run: restart_mercurydpm }]
}

const G: &str = "restart_mercurydpm";

fn run(bin: &str, dir: &Path, args: &[&str]) -> anyhow::Result<()> {
    let mut all = vec!["--quiet", "--out", "."];
    all.extend_from_slice(args);
    run_binary(bin, &all, dir)?;
    Ok(())
}

/// The checker's findings on `text` as a check (none expected).
pub(crate) fn grammar_check(what: &str, text: &str) -> (View, Check) {
    let (view, findings) = check(text);
    let detail = findings.iter().map(|f| f.to_string()).collect::<Vec<_>>().join("\n");
    let c = Check::new(
        G,
        format!("{what}: MercuryDPM's reader rules, line by line"),
        format!("{} findings", findings.len()),
        "0 findings",
        findings.is_empty(),
    );
    (view, if findings.is_empty() { c } else { c.with_detail(detail) })
}

fn rel(a: DVec3, b: DVec3) -> f64 {
    (a - b).length() / b.length().max(a.length()).max(f64::MIN_POSITIVE)
}

/// What MercuryDPM reads (`view`) against the simulation mercury reads from the same file:
/// the mismatches, each a sentence. Positions, velocities and radii must be identical (the
/// same decimal digits), walls the same planes, periodicity the same boundaries, fixed
/// particles `invMass 0`; every particle's force must be `m g` plus the forces of its
/// interaction lines (`+F` on `P`, `-F` on `I`), every wall's force minus those on it, and
/// every contact point on the line of centres at the right distance.
pub(crate) fn compare(view: &View, sim: &Simulation) -> Vec<String> {
    let mut bad = Vec::new();
    let p = sim.particles();
    if view.steps != sim.steps() || view.time[1] != sim.time() || view.time[0] != sim.time_step() {
        bad.push(format!(
            "clock: {} steps t = {}, mercury {} t = {}",
            view.steps,
            view.time[1],
            sim.steps(),
            sim.time()
        ));
    }
    if view.species.len() != sim.species().len()
        || view.mixed.len() != sim.species().len() * (sim.species().len().saturating_sub(1)) / 2
    {
        bad.push(format!(
            "{} species and {} mixed for {} species",
            view.species.len(),
            view.mixed.len(),
            sim.species().len()
        ));
    }
    for (k, s) in view.species.iter().enumerate() {
        if s.density != sim.species().get(k).map(|x| x.density) {
            bad.push(format!("species {k}: density {:?}", s.density));
        }
    }
    // Walls: the planes MercuryDPM's orientation convention encodes.
    if view.walls.len() != sim.walls().len() {
        bad.push(format!("{} walls, mercury {}", view.walls.len(), sim.walls().len()));
    }
    for (k, (w, m)) in view.walls.iter().zip(sim.walls()).enumerate() {
        let plane = |point: DVec3, q: [f64; 4], n: DVec3, pos: f64| -> Option<String> {
            let a = quaternion_axis(q);
            let off = (a.dot(point) - pos).abs();
            (exceeds(rel(a, n), 1e-12) || exceeds(off, 1e-12 * pos.abs().max(1.0)))
                .then(|| format!("wall {k}: plane n {a} . x = {} against n {n} . x = {pos}", a.dot(point)))
        };
        // A mesh is an IntersectionOfWalls without planes for MercuryDPM (wall_io).
        let expected_type = if m.mesh().is_some() { "IntersectionOfWalls" } else { m.shape.name() };
        if w.type_name != expected_type || w.species != m.species as u64 {
            bad.push(format!("wall {k}: {} species {} against {}", w.type_name, w.species, expected_type));
            continue;
        }
        match &m.shape {
            WallShape::Infinite(i) => bad.extend(plane(w.position, w.orientation, i.normal(), i.position())),
            WallShape::Intersection(i) => {
                if w.planes.len() != i.planes().len()
                    || w.position != DVec3::ZERO
                    || w.orientation != [1.0, 0.0, 0.0, 0.0]
                {
                    bad.push(format!("wall {k}: {} planes at {}", w.planes.len(), w.position));
                }
                for ((pt, q), pl) in w.planes.iter().zip(i.planes()) {
                    bad.extend(plane(*pt, *q, pl.normal(), pl.position()));
                }
            }
            WallShape::Axisymmetric(a) => {
                if exceeds(rel(quaternion_axis(w.orientation), a.axis()), 1e-12) || w.position != a.origin() {
                    bad.push(format!("wall {k}: axis {} through {}", quaternion_axis(w.orientation), w.position));
                }
                let halves = a.profile().half_planes();
                if w.planes.len() != halves.len() {
                    bad.push(format!("wall {k}: {} profile planes, mercury {}", w.planes.len(), halves.len()));
                }
                for ((pt, q), h) in w.planes.iter().zip(halves) {
                    let n = DVec3::new(h.normal().x, 0.0, h.normal().y);
                    bad.extend(plane(*pt, *q, n, h.position()));
                }
            }
            WallShape::Mesh(_) => {
                if !w.planes.is_empty() {
                    bad.push(format!("wall {k}: a mesh written with {} planes, expected none", w.planes.len()));
                }
            }
        }
    }
    // Periodicity: one PeriodicBoundary per periodic axis, the domain's interval.
    let per = sim.periodicity();
    let mut axes = [false; 3];
    for b in &view.boundaries {
        if b.type_name == "PeriodicBoundary" {
            let n = &b.values[1].1;
            let a = (0..3).find(|&a| n[a] == 1.0).unwrap_or(3);
            if a < 3 {
                axes[a] = true;
                let (l, r) = (b.values[3].1[0], b.values[4].1[0]);
                if l != per.min[a] || r != per.max[a] {
                    bad.push(format!("periodic axis {a}: [{l}, {r}]"));
                }
            } else {
                bad.push(format!("periodic normal {n:?}"));
            }
        }
    }
    if axes != per.periodic {
        bad.push(format!("periodic axes {axes:?}, mercury {:?}", per.periodic));
    }
    // Particles.
    if view.particles.len() != p.len() {
        bad.push(format!("{} particles, mercury {}", view.particles.len(), p.len()));
        return bad;
    }
    let mut index = HashMap::new();
    for (i, v) in view.particles.iter().enumerate() {
        index.insert(v.id, i);
        let same = v.id == p.id()[i]
            && v.position == p.position()[i]
            && v.velocity == p.velocity()[i]
            && v.radius == p.radius()[i]
            && v.species == u64::from(p.species()[i])
            && (v.inv_mass == 0.0) == p.fixed()[i];
        if !same {
            bad.push(format!("particle {i} (id {}): not mercury's", v.id));
        }
    }
    // Interactions: forces on particles and walls, contact points.
    if view.interactions.len() != sim.pair_contacts().len() + sim.wall_contacts().len() {
        bad.push(format!(
            "{} interactions, mercury {}",
            view.interactions.len(),
            sim.pair_contacts().len() + sim.wall_contacts().len()
        ));
    }
    let mut sum = vec![DVec3::ZERO; p.len()];
    let mut on_wall = vec![DVec3::ZERO; sim.walls().len()];
    let mut scale = 0.0_f64;
    for (k, it) in view.interactions.iter().enumerate() {
        let Some(&ip) = index.get(&it.p) else { continue };
        sum[ip] += it.force;
        scale = nan_max(scale, it.force.length());
        let (xp, rp) = (p.position()[ip], p.radius()[ip]);
        if it.wall {
            on_wall[it.i as usize] -= it.force;
            continue;
        }
        let Some(&ii) = index.get(&it.i) else { continue };
        sum[ii] -= it.force;
        if it.p >= it.i {
            bad.push(format!("interaction {k}: P id {} not below I id {}", it.p, it.i));
        }
        // The contact point lies on the line of centres, r_P - delta/2 from P (nearest image).
        let xi = nearest(sim, xp, p.position()[ii]);
        let dist = (xp - xi).length();
        let half = 0.5 * (rp + p.radius()[ii] - dist);
        if let Some(cp) = it.contact_point {
            let expected = xp + (xi - xp) / dist * (rp - half);
            if exceeds((cp - expected).length(), 1e-9 * rp) {
                bad.push(format!("interaction {k}: contact point {cp}, expected {expected}"));
            }
        }
    }
    for i in 0..p.len() {
        if p.fixed()[i] {
            continue;
        }
        let expected = sim.gravity() / p.inv_mass()[i] + sum[i];
        let f = view.particles[i].force;
        if exceeds((f - expected).length(), 1e-9 * nan_max(scale, f.length()).max(f64::MIN_POSITIVE)) {
            bad.push(format!("particle id {}: force {f}, gravity + interactions {expected}", view.particles[i].id));
        }
    }
    for (k, (w, f)) in view.walls.iter().zip(&on_wall).enumerate() {
        if exceeds((w.force - *f).length(), 1e-9 * scale.max(f64::MIN_POSITIVE)) {
            bad.push(format!("wall {k}: force {}, minus its interactions {f}", w.force));
        }
    }
    bad
}

/// The periodic image of `b` nearest to `a`.
fn nearest(sim: &Simulation, a: DVec3, b: DVec3) -> DVec3 {
    let per = sim.periodicity();
    let l = per.lengths();
    let mut best = b;
    for sx in -1..=1 {
        for sy in -1..=1 {
            for sz in -1..=1 {
                let s = [sx, sy, sz];
                if (0..3).any(|k| s[k] != 0 && !per.periodic[k]) {
                    continue;
                }
                let mut c = b + DVec3::new(sx as f64 * l.x, sy as f64 * l.y, sz as f64 * l.z);
                if let Some(le) = &per.lees_edwards {
                    c.x += sy as f64 * le.shift;
                }
                if (a - c).length_squared() < (a - best).length_squared() {
                    best = c;
                }
            }
        }
    }
    best
}

/// Checks one restart file: the grammar, and MercuryDPM's view against mercury's reading.
/// `contacts`: whether the file must hold interactions (mercury's runs do, so that the force
/// check means something).
fn restart_checks(what: &str, path: &Path, contacts: bool) -> anyhow::Result<Vec<Check>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let (view, grammar) = grammar_check(what, &text);
    let r = parse_restart(path, &text)?;
    let bad = compare(&view, &r.sim);
    let n = view.interactions.len();
    let state = Check::new(
        G,
        format!(
            "{what}: MercuryDPM's reading is mercury's state ({} particles, {n} interactions)",
            view.particles.len()
        ),
        format!("{} mismatches", bad.len()),
        "0 (forces = m g + interaction lines, planes, images, invMass 0)",
        bad.is_empty() && (n > 0 || !contacts),
    )
    .with_detail(bad.iter().take(20).cloned().collect::<Vec<_>>().join("\n"));
    Ok(vec![grammar, state])
}

/// The times of a `.data` file's records and of an `.fstat` file's.
fn record_times(data: &Path, fstat: &Path) -> anyhow::Result<(Vec<String>, Vec<String>)> {
    let d = std::fs::read_to_string(data)?;
    let f = std::fs::read_to_string(fstat)?;
    let mut dt = Vec::new();
    let mut lines = d.lines();
    while let Some(h) = lines.next() {
        let mut w = h.split_whitespace();
        let n: usize = w.next().context("empty .data header")?.parse()?;
        dt.push(w.next().context("no time")?.to_string());
        for _ in 0..n {
            lines.next();
        }
    }
    // Every record opens with `# t 1`, `# xmin ...`, `# rmin ...`.
    let ft = f
        .lines()
        .filter(|l| l.starts_with('#'))
        .step_by(3)
        .filter_map(|l| l.split_whitespace().nth(1).map(str::to_string))
        .collect();
    Ok((dt, ft))
}

fn restart_mercurydpm(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let mut checks = Vec::new();
    // mercury's own restarts.
    let runs: [(&str, &str, &[&str], &str); 4] = [
        ("free fall (in wall contact)", "free_fall", &["--tmax", "0.101"], "free_fall"),
        ("chute", "chute", &["--tmax", "3"], "chute"),
        ("hourglass 2D", "hourglass", &["--dim", "2", "--tmax", "0.3"], "hourglass_2d"),
        ("hourglass 3D", "hourglass", &["--dim", "3", "--tmax", "0.005"], "hourglass_3d"),
    ];
    for (what, bin, args, name) in runs {
        let d = dir.join(name);
        run(bin, &d, args)?;
        checks.extend(restart_checks(what, &d.join(format!("{name}.restart")), true)?);
    }
    // .fstat records at the .data records' times (the hourglass wrote .fstat every 5000 steps
    // and .data every 500 before).
    for name in ["free_fall", "hourglass_2d"] {
        let d = dir.join(name);
        let (dt, ft) = record_times(&d.join(format!("{name}.data")), &d.join(format!("{name}.fstat")))?;
        let first_diff = dt.iter().zip(&ft).position(|(a, b)| a != b);
        checks.push(Check::new(
            G,
            format!("{name}: .fstat record times = .data record times"),
            format!("{} and {} records, first difference {first_diff:?}", dt.len(), ft.len()),
            "the same times in the same order",
            dt == ft && dt.len() > 2,
        ));
    }
    // MercuryDPM's own restarts: read, written back, checked, resumed.
    let samples = testdata_dir("mercurydpm").join("samples");
    for (file, more) in [
        ("ChutePeriodicDemo.restart", "8.001"),
        ("FreeFallSelfTest.restart", "1.0001"),
        ("HourGlass2D.restart", "0.3001"),
        ("HourGlass3DDemo.restart", "0.0201"),
    ] {
        let path = samples.join(file);
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        let (_, grammar) = grammar_check(&format!("MercuryDPM's {file}"), &text);
        checks.push(grammar);
        let r = parse_restart(&path, &text)?;
        let source_ok = r.source == RestartSource::MercuryDpm;
        let back = write_restart_with(&r.sim, &r.settings, None, &r.extras);
        let out = dir.join("written_back").join(file);
        std::fs::create_dir_all(out.parent().unwrap_or(dir))?;
        std::fs::write(&out, &back)?;
        let mut c = restart_checks(&format!("{file} read and written by mercury"), &out, false)?;
        if !source_ok {
            c.push(Check::fail(G, format!("{file}: read as MercuryDPM's"), format!("{:?}", r.source), "MercuryDpm"));
        }
        checks.extend(c);
        // mercury continues MercuryDPM's run for a few steps.
        let d = dir.join("resumed").join(file.trim_end_matches(".restart"));
        std::fs::create_dir_all(&d)?;
        let resumed = run_binary(
            "mercury",
            &["resume", path.to_str().context("path")?, "--tmax", more, "--out", ".", "--quiet"],
            &d,
        );
        let restart = d.join(format!("{}.restart", r.sim.name()));
        let after = resumed.as_ref().ok().and_then(|_| mercury::io::read_restart(&restart).ok());
        let ok = after
            .as_ref()
            .is_some_and(|a| a.sim.steps() > r.sim.steps() && a.sim.particles().len() == r.sim.particles().len());
        checks.push(Check::new(
            G,
            format!("mercury resume {file} --tmax {more}"),
            match (&resumed, &after) {
                (Err(e), _) => format!("failed: {}", e.to_string().lines().next().unwrap_or("")),
                (_, Some(a)) => format!("{} -> {} steps", r.sim.steps(), a.sim.steps()),
                _ => "no restart".into(),
            },
            "runs, same particles",
            ok,
        ));
    }
    Ok(checks)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The comparison sees a pair written from the wrong side and a wall turned around.
    #[test]
    fn the_comparison_finds_swapped_ids_and_a_turned_wall() {
        let path = testdata_dir("mercurydpm").join("samples/HourGlass2D.restart");
        let text = std::fs::read_to_string(&path).unwrap();
        let r = parse_restart(&path, &text).unwrap();
        let back = write_restart_with(&r.sim, &r.settings, None, &r.extras);
        assert!(compare(&check(&back).0, &r.sim).is_empty());
        let line = back.lines().find(|l| l.contains("Interaction particleIds")).unwrap();
        let t: Vec<&str> = line.split_whitespace().collect();
        let swapped =
            line.replacen(&format!("particleIds {} {}", t[2], t[3]), &format!("particleIds {} {}", t[3], t[2]), 1);
        let bad = compare(&check(&back.replacen(line, &swapped, 1)).0, &r.sim);
        assert!(
            bad.iter().any(|b| b.contains("not below")) && bad.iter().any(|b| b.contains("gravity + interactions")),
            "{bad:?}"
        );
        let wall = back.lines().find(|l| l.starts_with("InfiniteWall id 1 ")).unwrap();
        let turned = wall.replacen("orientation 1 0 -0 0", "orientation 0 0 1 0", 1);
        assert_ne!(turned, wall);
        let bad = compare(&check(&back.replacen(wall, &turned, 1)).0, &r.sim);
        assert!(bad.iter().any(|b| b.starts_with("wall 1: plane")), "{bad:?}");
    }
}
