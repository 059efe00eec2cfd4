//! Scene files against the drivers: each `examples/*.toml` run with `mercury run` must write
//! the same files as its driver (bit for bit, or fpdiff at zero tolerance where a driver
//! writes `-0` for a wall at `-xmin`), and the free-fall scene file follows the exact
//! bouncing-ball solution.
//!
//! The runs are shortened with `--tmax` (both sides alike) to stay cheap.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mercury::check::nan_max;
use mercury::io::{read_data, read_ene, read_restart};

use crate::cases::Case;
use crate::fpdiff::{self, Options};
use crate::physics::bouncing_ball;
use crate::report::Check;
use crate::util::{run_binary, workspace_root};

/// The scene-file cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case { name: "scene_free_fall", gold: false, long: false, run: scene_free_fall },
        Case { name: "scene_free_fall_fixed_particle", gold: false, long: false, run: scene_free_fall_fixed_particle },
        Case { name: "scene_elastic_collision", gold: false, long: false, run: scene_elastic_collision },
        Case { name: "scene_free_cooling", gold: false, long: false, run: scene_free_cooling },
        Case { name: "scene_chute", gold: false, long: false, run: scene_chute },
        Case { name: "scene_hopper", gold: false, long: false, run: scene_hopper },
        Case { name: "hopper_floor", gold: false, long: false, run: hopper_floor },
        Case { name: "scene_hourglass", gold: false, long: false, run: scene_hourglass },
    ]
}

fn example(name: &str) -> PathBuf {
    workspace_root().join("examples").join(format!("{name}.toml"))
}

/// Runs `driver args` into `dir/driver` and `mercury run scene args` into `dir/scene`.
fn run_both(dir: &Path, driver: &str, driver_args: &[&str], scene: &Path, scene_args: &[&str]) -> anyhow::Result<()> {
    let mut a = vec!["--quiet", "--out", "."];
    a.extend_from_slice(driver_args);
    run_binary(driver, &a, &dir.join("driver"))?;
    let scene = scene.to_str().context("scene path is not UTF-8")?;
    let mut b = vec!["run", scene, "--quiet", "--out", "."];
    b.extend_from_slice(scene_args);
    run_binary("mercury", &b, &dir.join("scene"))?;
    Ok(())
}

/// One check per file: the scene run's file is byte-identical to the driver's, or differs only
/// in how equal numbers are written (fpdiff at zero tolerance: `-0` and `0`).
fn identical(group: &str, dir: &Path, stem: &str, exts: &[&str]) -> anyhow::Result<Vec<Check>> {
    let mut checks = Vec::new();
    for ext in exts {
        let file = format!("{stem}.{ext}");
        let (mut a, mut b) = (dir.join("driver").join(&file), dir.join("scene").join(&file));
        if *ext == "restart" {
            // Without the hooks' sections: they say who wrote the run (the driver and its
            // options, or the scene file and its text), which differs by design.
            (a, b) = (mercury_part(&a)?, mercury_part(&b)?);
        }
        let check = match fpdiff::compare_files_exact(&a, &b)? {
            None => {
                let lines = std::fs::read_to_string(&a)?.lines().count();
                Check::pass(
                    group,
                    format!("driver = scene file: {file}"),
                    format!("identical, {lines} lines"),
                    "bit-identical",
                )
            }
            Some(m) => {
                // The text differs: the numbers must still be equal (fpdiff at zero tolerance),
                // as for a wall position written -0 by a driver that computes -xmin and 0 by
                // the scene file.
                let rep = fpdiff::compare_files(&a, &b, &Options::default().rel_tol(0.0).zero_tol(0.0))?;
                Check::new(
                    group,
                    format!("driver = scene file: {file}"),
                    format!(
                        "text differs from line {}; fpdiff: {} lines, max rel diff {:.1e}",
                        m.line, rep.lines_compared, rep.max_rel_diff
                    ),
                    "bit-identical, or fpdiff at tolerance 0",
                    rep.passed,
                )
                .with_detail(rep.to_string())
            }
        };
        checks.push(check);
    }
    Ok(checks)
}

const ALL: [&str; 4] = ["data", "fstat", "ene", "restart"];

/// A copy of restart file `path` without the hooks' sections of its trailing block (beside
/// it, as `NAME.restart.mercurydpm`): the MercuryDPM content and mercury's own sections
/// (`RESERVED_SECTIONS`, written before any other section), for comparing two restarts.
pub(crate) fn mercury_part(path: &Path) -> anyhow::Result<PathBuf> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut end = text.len();
    if let Some(marker) = text.find("\nmercury restart ") {
        let mut at = marker + 1;
        for line in text[marker + 1..].split_inclusive('\n') {
            let name = line.trim().strip_prefix('[').and_then(|l| l.strip_suffix(']'));
            if name.is_some_and(|n| !mercury::io::RESERVED_SECTIONS.contains(&n)) {
                end = at;
                break;
            }
            at += line.len();
        }
    }
    let copy = path.with_extension("restart.mercurydpm");
    std::fs::write(&copy, &text[..end])?;
    Ok(copy)
}

/// The seed's free fall to t = 0.2 (first bounce at t = 0.1005): driver and scene file agree,
/// and the scene file's run follows the exact solution.
fn scene_free_fall(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "scene_free_fall";
    run_both(dir, "free_fall", &["--tmax", "0.2"], &example("free_fall"), &["--tmax", "0.2"])?;
    let mut checks = identical(g, dir, "free_fall", &ALL)?;
    // Independent reference: the exact bouncing ball (y0 = 0.05, r = 5e-4, k = 1e4,
    // m = rho pi r^2, g = 9.8). Before contact velocity Verlet is exact for a constant force:
    // only rounding separates y from y0 - g t^2/2.
    let (y0, r, k, gr, dt) = (0.05, 5e-4, 1e4, 9.8, 1e-6);
    let m = 2000.0 * std::f64::consts::PI * r * r;
    let t_contact = (2.0 * (y0 - r) / gr).sqrt();
    let data = read_data(&dir.join("scene").join("free_fall.data"))?;
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for rec in data.iter().filter(|d| d.time < t_contact) {
        let t = (rec.time / dt).round() * dt;
        worst = nan_max(worst, (rec.rows[0][1] - (y0 - 0.5 * gr * t * t)).abs() / y0);
        n += 1;
    }
    checks.push(
        Check::at_most(g, "scene run: y(t) = y0 - g t^2/2 before contact", worst, 1e-11, "of y0")
            .with_detail(format!("{n} records")),
    );
    let restart = read_restart(&dir.join("scene").join("free_fall.restart"))?;
    let (t, p) = (restart.sim.time(), restart.sim.particles());
    let (y, v) = (p.position()[0].y, p.velocity()[0].y);
    let (ye, ve) = bouncing_ball(y0, r, k, m, gr, t);
    checks.push(Check::at_most(
        g,
        "scene run: final y vs exact solution (1 bounce)",
        ((y - ye) / ye).abs(),
        5e-8,
        "rel",
    ));
    checks.push(Check::at_most(
        g,
        "scene run: final v vs exact solution (1 bounce)",
        ((v - ve) / ve).abs(),
        5e-6,
        "rel",
    ));
    Ok(checks)
}

fn scene_free_fall_fixed_particle(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let args = ["--tmax", "0.2"];
    run_both(dir, "free_fall_fixed_particle", &args, &example("free_fall_fixed_particle"), &args)?;
    identical("scene_free_fall_fixed_particle", dir, "free_fall_fixed_particle", &ALL)
}

/// The whole collision, elastic and (with the restitution changed in a copy of the scene
/// file, as a user would) at e = 0.8.
fn scene_elastic_collision(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "scene_elastic_collision";
    run_both(dir, "elastic_collision", &[], &example("elastic_collision"), &[])?;
    let mut checks = identical(g, dir, "elastic_collision", &ALL)?;
    let text = std::fs::read_to_string(example("elastic_collision"))?;
    let changed = text.replace("restitution = 1.0", "restitution = 0.8");
    anyhow::ensure!(changed != text, "examples/elastic_collision.toml has no 'restitution = 1.0'");
    let sub = dir.join("e0.8");
    std::fs::create_dir_all(&sub)?;
    let scene = sub.join("elastic_collision_e08.toml");
    std::fs::write(&scene, changed)?;
    run_both(&sub, "elastic_collision", &["--restitution", "0.8"], &scene, &[])?;
    checks.extend(identical(g, &sub, "elastic_collision", &ALL)?.into_iter().map(|mut c| {
        c.name = format!("e = 0.8: {}", c.name);
        c
    }));
    Ok(checks)
}

/// The 2D free-cooling demo for 5000 steps, as shipped (elastic) and with the dashpot switched
/// on at t = 0.1 instead of 20 (driver `--switch-time 0.1`, scene file edited).
fn scene_free_cooling(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "scene_free_cooling";
    let exts = ["data", "ene", "restart"];
    let tmax = ["--tmax", "0.25", "--save-count", "500"];
    run_both(dir, "free_cooling", &tmax, &example("free_cooling"), &tmax)?;
    let mut checks = identical(g, dir, "free_cooling_2d", &exts)?;
    let text = std::fs::read_to_string(example("free_cooling"))?;
    let changed = text.replace("time = 20.0", "time = 0.1");
    anyhow::ensure!(changed != text, "examples/free_cooling.toml has no 'time = 20.0'");
    let sub = dir.join("switch0.1");
    std::fs::create_dir_all(&sub)?;
    let scene = sub.join("free_cooling_switch.toml");
    std::fs::write(&scene, changed)?;
    let driver_args = ["--tmax", "0.25", "--save-count", "500", "--switch-time", "0.1"];
    run_both(&sub, "free_cooling", &driver_args, &scene, &tmax)?;
    checks.extend(identical(g, &sub, "free_cooling_2d", &exts)?.into_iter().map(|mut c| {
        c.name = format!("switch at 0.1: {}", c.name);
        c
    }));
    // The switch acted: the elastic gas keeps its energy (to Verlet's bounded error), the
    // switched one loses some.
    let last = |d: &Path| -> anyhow::Result<f64> {
        let ene = read_ene(&d.join("scene").join("free_cooling_2d.ene"))?;
        let (a, b) = (ene.first().context("empty .ene")?, ene.last().context("empty .ene")?);
        Ok((b.kinetic + b.elastic) / (a.kinetic + a.elastic))
    };
    let (kept, cooled) = (last(dir)?, last(&sub)?);
    checks.push(Check::new(
        g,
        "dashpot switched on: energy falls, elastic gas keeps it",
        format!("E/E0 = {cooled:.6} (switched), {kept:.6} (elastic)"),
        "switched < 0.999 < elastic",
        cooled < 0.999 && kept > 0.999,
    ));
    Ok(checks)
}

/// A copy of an example with `from` replaced by `to` (each must occur), in `dir`.
fn edited(dir: &Path, name: &str, edits: &[(&str, &str)]) -> anyhow::Result<PathBuf> {
    let mut text = std::fs::read_to_string(example(name))?;
    for (from, to) in edits {
        anyhow::ensure!(text.contains(from), "examples/{name}.toml has no '{from}'");
        text = text.replace(from, to);
    }
    std::fs::create_dir_all(dir)?;
    let path = dir.join(format!("{name}_edited.toml"));
    std::fs::write(&path, text)?;
    Ok(path)
}

/// The chute to t = 0.5 (200 steps): the rough base (random, fixed), the fill by insertion
/// and the tilted gravity agree with the driver's, and the base is fixed and in place; and
/// with the depth profile averaged from t = 0.2 (driver `--average-from 0.2
/// --sample-interval 0.1`, the scene file edited alike), `chute.profile` agrees.
fn scene_chute(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "scene_chute";
    let args = ["--tmax", "0.5", "--save-count", "50"];
    run_both(dir, "chute", &args, &example("chute"), &args)?;
    let mut checks = identical(g, dir, "chute", &["data", "ene", "restart"])?;
    // The depth profile averaged from t = 0.2 every 0.1 instead of from 200 every 0.5.
    let sub = dir.join("profile");
    let scene =
        edited(&sub.join("edited"), "chute", &[("from = 200.0", "from = 0.2"), ("interval = 0.5", "interval = 0.1")])?;
    let mut driver_args = vec!["--average-from", "0.2", "--sample-interval", "0.1"];
    driver_args.extend_from_slice(&args);
    run_both(&sub, "chute", &driver_args, &scene, &args)?;
    checks.extend(identical(g, &sub, "chute", &["profile"])?.into_iter().map(|mut c| {
        c.name = format!("profile from 0.2: {}", c.name);
        c
    }));
    let r = read_restart(&dir.join("scene").join("chute.restart"))?;
    let p = r.sim.particles();
    let fixed: Vec<usize> = (0..p.len()).filter(|&i| p.fixed()[i]).collect();
    let on_base = fixed.iter().all(|&i| p.position()[i].z == 0.0);
    // Independent reference: a random sequential monolayer of unit disks in a 10 x 5 box
    // jams near coverage 0.547 (Feder 1980); with 500 failures in a row it ends below that.
    let coverage = fixed.len() as f64 * std::f64::consts::PI * 0.25 / 50.0;
    checks.push(Check::new(
        g,
        "rough base: fixed particles at z = 0, coverage below the RSA jamming limit 0.547",
        format!("{} fixed, coverage {coverage:.3}, all at z = 0: {on_base}", fixed.len()),
        "0.3 < coverage < 0.547, all at z = 0",
        on_base && coverage > 0.3 && coverage < 0.547,
    ));
    checks.push(Check::new(
        g,
        "fill: 688 flowing particles",
        format!("{}", p.len() - fixed.len()),
        "688 = round(0.6 * 10 * 5 * 12 / (pi/6))",
        p.len() - fixed.len() == 688,
    ));
    Ok(checks)
}

/// The hopper opened at t = 0.5 instead of 25 (driver `--open-time 0.5`, the scene file
/// edited alike) and run to t = 4: insertion, the gate, the deletion boundary and
/// `hopper.discharge` agree with the driver's.
fn scene_hopper(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "scene_hopper";
    let scene = edited(
        &dir.join("edited"),
        "hopper",
        &[
            ("active_until = 25.0", "active_until = 0.5"),
            ("until = 25.0", "until = 0.5"),
            ("active_from = 25.0", "active_from = 0.5"),
        ],
    )?;
    let args = ["--tmax", "4", "--save-count", "200"];
    let mut driver_args = vec!["--open-time", "0.5"];
    driver_args.extend_from_slice(&args);
    run_both(dir, "hopper", &driver_args, &scene, &args)?;
    let mut checks = identical(g, dir, "hopper", &["data", "ene", "restart", "discharge"])?;
    let d = mercury::io::flows::read_discharge(&dir.join("scene").join("hopper.discharge"))?;
    let removed = d.records.last().map_or(0, |r| r.count);
    let r = read_restart(&dir.join("scene").join("hopper.restart"))?;
    // Conservation: particles left + removed = 2000 inserted.
    let left = r.sim.particles().len() as u64;
    checks.push(Check::new(
        g,
        "scene run: inserted = present + removed",
        format!("{left} present + {removed} removed"),
        "= 2000, with some removed",
        left + removed == 2000 && removed > 0,
    ));
    Ok(checks)
}

/// The 2D hourglass as shipped to t = 0.01, and with the bottom opening at t = 0.01 instead
/// of 0.9 (driver `--open-time 0.01`, the scene file edited alike) to t = 0.03: the row fill,
/// the wall change and the escape policy agree with the driver's; and the 3D hourglass
/// (`--dim 3`, examples/hourglass_3d.toml, ring fill) to t = 0.003.
fn scene_hourglass(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "scene_hourglass";
    let args = ["--tmax", "0.01", "--save-count", "200"];
    run_both(dir, "hourglass", &args, &example("hourglass"), &args)?;
    let mut checks = identical(g, dir, "hourglass_2d", &ALL)?;
    let sub = dir.join("open0.01");
    let scene = edited(&sub.join("edited"), "hourglass", &[("time = 0.9", "time = 0.01")])?;
    let args = ["--tmax", "0.03", "--save-count", "200"];
    let mut driver_args = vec!["--open-time", "0.01"];
    driver_args.extend_from_slice(&args);
    run_both(&sub, "hourglass", &driver_args, &scene, &args)?;
    checks.extend(identical(g, &sub, "hourglass_2d", &ALL)?.into_iter().map(|mut c| {
        c.name = format!("open at 0.01: {}", c.name);
        c
    }));
    // The 3D hourglass (ring fill with random initial velocities) for 500 steps.
    let sub3 = dir.join("3d");
    let args = ["--tmax", "0.003", "--save-count", "100"];
    let mut driver_args = vec!["--dim", "3"];
    driver_args.extend_from_slice(&args);
    run_both(&sub3, "hourglass", &driver_args, &example("hourglass_3d"), &args)?;
    checks.extend(identical(g, &sub3, "hourglass_3d", &ALL)?.into_iter().map(|mut c| {
        c.name = format!("3D: {}", c.name);
        c
    }));
    // The bottom moved from the neck to the floor (the restart's last wall).
    let r = read_restart(&sub.join("scene").join("hourglass_2d.restart"))?;
    let bottom = r.sim.walls().last().map(|w| w.shape.distance(mercury::DVec3::new(0.05, 0.05, 0.1)));
    checks.push(Check::new(
        g,
        "open at 0.01: the bottom is the floor z = 0",
        format!("distance of (0.05, 0.05, 0.1) from it: {bottom:?}"),
        "0.1",
        bottom.is_some_and(|d| (d - 0.1).abs() < 1e-12),
    ));
    Ok(checks)
}

/// How far the floor contact of a particle of the settled fill may be from its weight share,
/// in units of its own weight: the residual motion of the fill at t = 24 leaves 0.019 (the
/// largest over the 93 particles on the floor); two coplanar walls give 0.5 or more (each of
/// two contacts carries W_i / 2, W_i >= m_i g).
const FLOOR_TOL: f64 = 0.1;

/// The settled fill of the hopper before the opening (400 particles, driver `--particles 400`
/// and the scene file edited alike, to t = 24, the opening being at 25): every particle resting on the floor (the
/// plate, or the gate under the outlet) has exactly one floor contact, and that contact alone
/// carries the particle's weight share: its normal force equals `W_i = m_i g` minus the
/// vertical forces of the particle's other contacts, and its overlap is `W_i / k` (the static
/// deflection of the linear spring). With two walls in the floor's plane (the old lid) every
/// particle on the plate had two floor contacts, each of `W_i / 2`. The residual `|f_n - W_i|`
/// is the particle's `m a_z`, its motion left from the settling.
fn hopper_floor(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "hopper_floor";
    let scene = edited(
        &dir.join("edited"),
        "hopper",
        &[
            ("31.864197530864196", "7.172839506172839"),
            ("30.864197530864196", "6.172839506172839"),
            ("radius_max = 0.55\ncount = 2000", "radius_max = 0.55\ncount = 400"),
        ],
    )?;
    let args = ["--tmax", "24", "--files", "restart"];
    let mut driver_args = vec!["--particles", "400"];
    driver_args.extend_from_slice(&args);
    run_both(dir, "hopper", &driver_args, &scene, &args)?;
    let mut checks = identical(g, dir, "hopper", &["restart"])?;
    for side in ["driver", "scene"] {
        let r = read_restart(&dir.join(side).join("hopper.restart"))?;
        let sim = &r.sim;
        let mercury::NormalModel::LinearViscoelastic(law) = sim.species().pair(0, 0).normal else {
            anyhow::bail!("{side}: the hopper's law is not linear");
        };
        let p = sim.particles();
        let n = p.len();
        // Per particle: floor contacts (normal force, overlap), the vertical force of the others.
        let mut floor: Vec<Vec<(f64, f64)>> = vec![Vec::new(); n];
        let mut others = vec![0.0f64; n];
        for c in sim.contact_details() {
            let (i, f) = (c.i as usize, c.force());
            match c.partner {
                mercury::core::Partner::Wall(w) if (w == 1 || w == 2) && c.normal.z > 0.999 => {
                    floor[i].push((c.normal_force, c.overlap));
                }
                mercury::core::Partner::Wall(_) => others[i] += f.z,
                mercury::core::Partner::Particle(j) => {
                    others[i] += f.z;
                    others[j as usize] -= f.z;
                }
            }
        }
        let (mut bottom, mut doubled, mut worst_force, mut worst_overlap) = (0, 0, 0.0f64, 0.0f64);
        let mut worst_at = String::new();
        for i in 0..n {
            if floor[i].is_empty() {
                continue;
            }
            bottom += 1;
            if floor[i].len() > 1 {
                doubled += 1;
            }
            let r = p.radius()[i];
            let weight = 8.0 * r * r * r; // density 6/pi, g = 1
            let share = weight - others[i];
            let (f, delta) = floor[i].iter().fold((0.0f64, 0.0f64), |a, b| (a.0 + b.0, nan_max(a.1, b.1)));
            // The single contact's force and overlap against the share, in units of m_i g.
            let force_err = (floor[i][0].0 - share).abs() / weight;
            let overlap_err = (law.stiffness * delta - share).abs() / weight;
            if force_err > worst_force || force_err.is_nan() {
                worst_at = format!(
                    "worst: particle {i} at {:.4}, r {r:.4}, |v| {:.2e}: floor f_n {:.5} m g, share {:.5} m g",
                    p.position()[i],
                    p.velocity()[i].length(),
                    floor[i][0].0 / weight,
                    share / weight
                );
            }
            worst_force = nan_max(worst_force, nan_max(force_err, (f - share).abs() / weight));
            worst_overlap = nan_max(worst_overlap, overlap_err);
        }
        checks.push(Check::new(
            g,
            format!("{side}: one floor contact per particle resting on the floor"),
            format!("{bottom} particles on the floor, {doubled} with two or more floor contacts"),
            "none with more than one, at least 40 on the floor",
            doubled == 0 && bottom >= 40,
        ));
        checks.push(
            Check::at_most(
                g,
                format!("{side}: floor contact force = weight share W_i"),
                worst_force,
                FLOOR_TOL,
                "of m_i g",
            )
            .with_detail(format!(
                "two coplanar walls would give W_i / 2 per contact (0.5 W_i off, W_i >= m_i g); {worst_at}"
            )),
        );
        checks.push(
            Check::at_most(g, format!("{side}: floor overlap = W_i / k"), worst_overlap, FLOOR_TOL, "of m_i g")
                .with_detail(format!("k = {:.6e}; two coplanar walls would halve the overlap", law.stiffness)),
        );
    }
    Ok(checks)
}
