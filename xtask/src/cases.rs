//! Physics and regression cases run by `cargo xtask fulltest` and blessed by
//! `cargo xtask bless`.
//!
//! Each [`Case`] runs one or more driver binaries in `target/fulltest/<case>/` and returns
//! its physics checks, each an independent reference (closed forms, the exact solution, the
//! seed's and MercuryDPM's published numbers). Cases with `gold: true` also compare every
//! file in `testdata/<case>/` with the fresh output (MercuryDPM's fpdiff semantics); `bless`
//! regenerates those gold files.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};
use mercury::check::{nan_max, worst};
use mercury::io::{read_data, read_ene, read_restart};

use crate::fpdiff::{self, Options};
use crate::physics::{bouncing_ball, enskog_collision_frequency, fit_line, haff_rate, linear_collision};
use crate::report::{Check, Report};
use crate::util::{build_release_bins, fulltest_dir, release_binary, run_binary, testdata_dir};

/// A fulltest case.
pub struct Case {
    /// Name: report group and folder name.
    pub name: &'static str,
    /// Whether `testdata/<name>/` holds gold files to compare with.
    pub gold: bool,
    /// Only run with `--long`.
    pub long: bool,
    /// Runs the case in the given (empty) folder and returns its checks.
    pub run: fn(&Path) -> anyhow::Result<Vec<Check>>,
}

/// All cases, in the order they run: the driver cases, then the contact-law verification
/// through the engine ([`crate::contact_cases`]).
pub fn cases() -> Vec<Case> {
    let mut all = vec![
        Case { name: "free_fall", gold: true, long: false, run: free_fall },
        Case { name: "free_fall_half_step", gold: false, long: false, run: free_fall_half_step },
        Case { name: "free_fall_mercurydpm", gold: false, long: false, run: free_fall_mercurydpm },
        Case { name: "free_fall_fixed_particle", gold: true, long: false, run: free_fall_fixed_particle },
        Case { name: "elastic_collision", gold: true, long: false, run: elastic_collision },
        Case { name: "inelastic_collision", gold: true, long: false, run: inelastic_collision },
        Case { name: "restart_free_fall", gold: false, long: false, run: restart_free_fall },
        Case { name: "driver_options", gold: false, long: false, run: driver_options },
        Case { name: "restart_collision", gold: false, long: false, run: restart_collision },
        Case { name: "cli_errors", gold: false, long: false, run: cli_errors },
        Case { name: "free_cooling", gold: false, long: false, run: free_cooling },
        Case { name: "threads_identical_files", gold: false, long: false, run: threads_identical_files },
    ];
    all.extend(crate::contact_cases::cases());
    all.extend(crate::fault_cases::cases());
    all.extend(crate::scene_cases::cases());
    all.extend(crate::stability_cases::cases());
    all.extend(crate::flow_cases::cases());
    all.extend(crate::output_cases::cases());
    all.extend(crate::cg_cases::cases());
    all.extend(crate::restart_cases::cases());
    all.extend(crate::mesh_cases::cases());
    all
}

/// Runs all driver cases, adding their checks to `report`; `long` also enables the long
/// cases.
pub fn run_all(report: &mut Report, long: bool) -> anyhow::Result<()> {
    run_selected(report, long, &[])
}

/// Runs the cases whose name contains one of `filters` (all cases if `filters` is empty),
/// printing each case's wall time; `long` also enables the long cases.
pub fn run_selected(report: &mut Report, long: bool, filters: &[String]) -> anyhow::Result<()> {
    let build = build_release_bins();
    let built = build.passed;
    report.push(build);
    if !built {
        return Ok(());
    }
    let start = std::time::Instant::now();
    for case in cases() {
        if case.long && !long || !(filters.is_empty() || filters.iter().any(|f| case.name.contains(f.as_str()))) {
            continue;
        }
        let dir = fresh_dir(case.name)?;
        let t0 = std::time::Instant::now();
        let result = (case.run)(&dir);
        println!("case {:<28} {:>7.2} s", case.name, t0.elapsed().as_secs_f64());
        match result {
            Ok(checks) => report.extend(checks),
            Err(e) => report.push(Check::from_error(case.name, "run", &e)),
        }
        if case.gold {
            match fpdiff::compare_dirs(case.name, &testdata_dir(case.name), &dir, |o| o) {
                Ok(checks) if checks.is_empty() => {
                    report.push(Check::fail(case.name, "gold files", "none found", "testdata/ has gold files"))
                }
                Ok(checks) => report.extend(checks.into_iter().map(|mut c| {
                    c.name = format!("gold {}", c.name);
                    c
                })),
                Err(e) => report.push(Check::from_error(case.name, "gold files", &e)),
            }
        }
    }
    println!("cases: {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

/// Regenerates the gold files of the named cases (all gold cases if `names` is empty).
pub fn bless(names: &[String]) -> anyhow::Result<()> {
    let build = build_release_bins();
    if !build.passed {
        bail!("build failed: {}", build.detail.unwrap_or_default());
    }
    let all = cases();
    for n in names {
        if !all.iter().any(|c| c.name == n && c.gold) {
            bail!("no gold case named '{n}'");
        }
    }
    for case in all.iter().filter(|c| c.gold && (names.is_empty() || names.iter().any(|n| n == c.name))) {
        let dir = fresh_dir(case.name)?;
        (case.run)(&dir)?;
        let gold = testdata_dir(case.name);
        if gold.exists() {
            std::fs::remove_dir_all(&gold)?;
        }
        std::fs::create_dir_all(&gold)?;
        for entry in std::fs::read_dir(&dir)? {
            let path = entry?.path();
            let keep = path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| ["data", "fstat", "ene", "restart"].contains(&e));
            if keep {
                std::fs::copy(&path, gold.join(path.file_name().unwrap()))?;
            }
        }
        println!("blessed {} -> {}", case.name, gold.display());
    }
    Ok(())
}

fn fresh_dir(case: &str) -> anyhow::Result<PathBuf> {
    let dir = fulltest_dir(case);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("cleaning {}", dir.display()))?;
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

fn run(bin: &str, dir: &Path, args: &[&str]) -> anyhow::Result<()> {
    let mut all = vec!["--quiet", "--out", "."];
    all.extend_from_slice(args);
    run_binary(bin, &all, dir)?;
    Ok(())
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

// ----- free fall -----

const G: f64 = 9.8;

/// Mass of the seed's disk: rho pi r^2.
fn seed_disk_mass() -> f64 {
    2000.0 * std::f64::consts::PI * 0.0005f64.powi(2)
}

/// Final height and velocity of particle `index` in a restart file.
fn final_state(path: &Path, index: usize) -> anyhow::Result<(f64, f64, f64)> {
    let r = read_restart(path)?;
    let p = r.sim.particles();
    Ok((r.sim.time(), p.position()[index].y, p.velocity()[index].y))
}

/// Energy conservation of an undamped run, from its `.ene`:
///
/// - while no contact is active (`in_flight(t)`), the total energy must equal the initial
///   one: the error a complete elastic contact leaves is of third order in `w dt`, measured
///   at about `(w dt)^3 / 150`; we allow `(w dt)^3 / 20` (1e-9 in the seed's free fall,
///   where MercuryDPM's half-step scheme loses 2e-6);
/// - during a contact, velocity Verlet conserves `m v^2/2 + k x^2 (1 - (w dt)^2/4)/2`
///   exactly for a linear spring, so the energy may differ from the initial one by
///   `(w dt)^2/4` of the elastic energy; we allow 5 % above that.
fn energy_checks(g: &str, path: &Path, w_dt: f64, in_flight: impl Fn(f64) -> bool) -> anyhow::Result<Vec<Check>> {
    energy_checks_of(g, &read_ene(path)?, w_dt, in_flight)
}

/// [`energy_checks`] of records already read.
fn energy_checks_of(
    g: &str,
    ene: &[mercury::io::EneRecord],
    w_dt: f64,
    in_flight: impl Fn(f64) -> bool,
) -> anyhow::Result<Vec<Check>> {
    let e0 = ene.first().context("empty .ene")?.total();
    let dev = |r: &mercury::io::EneRecord| ((r.total() - e0) / e0).abs();
    let flight = worst(ene.iter().filter(|r| in_flight(r.time)).map(dev));
    let all = worst(ene.iter().map(dev));
    Ok(vec![
        Check::at_most(g, "energy conserved between contacts", flight, w_dt.powi(3) / 20.0, "rel"),
        Check::at_most(g, "energy within Verlet's (w dt)^2/4 during contact", all, 1.05 * w_dt * w_dt / 4.0, "rel"),
    ])
}

/// The seed's free-fall scene: trajectory, energy, first contact and final state.
fn free_fall(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "free_fall";
    run("free_fall", dir, &[])?;
    let mut checks = Vec::new();
    let (y0, r, k, m, dt) = (0.05, 0.0005, 1e4, seed_disk_mass(), 1e-6);

    // 1. Until the first contact the disk falls freely: velocity Verlet is exact for a
    //    constant force, so only rounding (about 1e-13 m after 1e5 steps) separates y from
    //    y0 - g t^2/2 (t = n dt). Measured relative to the fall height y0.
    let t_contact = (2.0 * (y0 - r) / G).sqrt();
    let data = read_data(&dir.join("free_fall.data"))?;
    let mut worst: f64 = 0.0;
    let mut n_rec = 0;
    for rec in data.iter().filter(|d| d.time < t_contact) {
        let n = (rec.time / dt).round();
        let t = n * dt;
        worst = nan_max(worst, (rec.rows[0][1] - (y0 - 0.5 * G * t * t)).abs() / y0);
        n_rec += 1;
    }
    checks.push(
        Check::at_most(g, "free fall y(t) = y0 - g t^2/2 before contact", worst, 1e-11, "of y0")
            .with_detail(format!("{n_rec} records")),
    );

    // 2. No dissipation: energy is conserved.
    checks.extend(energy_checks(g, &dir.join("free_fall.ene"), (k / m).sqrt() * dt, |t| {
        bouncing_ball(y0, r, k, m, G, t).0 > r + 1e-5
    })?);

    // 3. The seed's .fstat shows the first wall contact in the record of t = 0.101 (the
    //    first save after the exact first touch at t = 0.100504); its overlap follows the
    //    exact solution.
    let fstat = std::fs::read_to_string(dir.join("free_fall.fstat"))?;
    let first = fstat.lines().find(|l| !l.starts_with('#')).context("no contact in .fstat")?;
    let cols: Vec<f64> = first.split_whitespace().map(|t| t.parse().unwrap_or(f64::NAN)).collect();
    let (t_first, j, delta) = (cols[0], cols[2], cols[6]);
    let (y_exact, _) = bouncing_ball(y0, r, k, m, G, t_first);
    checks.push(Check::new(
        g,
        "first contact is with the bottom wall at t = 0.101",
        format!("t = {t_first}, j = {j}"),
        "t = 0.101, j = -3",
        t_first == 0.101 && j == -3.0,
    ));
    checks.push(Check::at_most(g, "overlap at t = 0.101 vs exact solution", rel(delta, r - y_exact), 1e-4, "rel"));

    // 4. Final state against the exact bouncing-ball solution. MercuryDPM's scheme (the
    //    seed's restart: y = 0.049370932, v = 0.11104265) is off by 5.4e-7 and 5.2e-5; we
    //    require ten times better.
    let (t, y, v) = final_state(&dir.join("free_fall.restart"), 0)?;
    let (ye, ve) = bouncing_ball(y0, r, k, m, G, t);
    checks.push(Check::at_most(g, "final y vs exact solution (5 bounces)", rel(y, ye), 5e-8, "rel"));
    checks.push(Check::at_most(g, "final v vs exact solution (5 bounces)", rel(v, ve), 5e-6, "rel"));
    Ok(checks)
}

/// With MercuryDPM's integrator the run reproduces the seed's `free_fall.restart`.
fn free_fall_half_step(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "free_fall_half_step";
    run("free_fall", dir, &["--integrator", "velocity-verlet-half-step"])?;
    let (_, y, v) = final_state(&dir.join("free_fall.restart"), 0)?;
    // The seed prints 8 significant digits: half a unit of the last digit.
    Ok(vec![
        Check::at_most(g, "final y = seed's 0.049370932", (y - 0.049370932).abs(), 5e-10, "abs"),
        Check::at_most(g, "final v = seed's 0.11104265", (v - 0.11104265).abs(), 5e-9, "abs"),
    ])
}

/// Lines of `ours` whose first token (the time) also starts a line of `gold`, in order.
fn matching_lines(gold: &str, ours: &str) -> String {
    let times: std::collections::HashSet<&str> = gold.lines().filter_map(|l| l.split_whitespace().next()).collect();
    let mut out = String::new();
    for l in ours.lines() {
        if l.split_whitespace().next().is_some_and(|t| times.contains(t)) {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

/// The y components of `position` and `velocity` on the `BaseParticle` line of a restart file
/// written by MercuryDPM itself (its layout, not ours).
fn mercurydpm_particle_state(path: &Path) -> anyhow::Result<(f64, f64)> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let line = text.lines().find(|l| l.starts_with("BaseParticle")).context("no BaseParticle line")?;
    let toks: Vec<&str> = line.split_whitespace().collect();
    let after = |key: &str, k: usize| -> anyhow::Result<f64> {
        let i = toks.iter().position(|t| *t == key).with_context(|| format!("no '{key}'"))?;
        Ok(toks.get(i + k).context("short line")?.parse()?)
    };
    Ok((after("position", 2)?, after("velocity", 2)?))
}

/// MercuryDPM's FreeFallSelfTest, against its gold files and the exact solution.
///
/// `--mercurydpm-selftest` alone selects MercuryDPM's integrator (velocity-verlet-half-step)
/// and must reproduce MercuryDPM's `FreeFallSelfTest.ene` and the final state of its restart
/// file to 1e-6 (fpdiff's relative difference; measured 9.1e-7 for the kinetic energy, 3e-7
/// for the height, 4.6e-7 for the final velocity). With `--integrator velocity-verlet`
/// (mercury's scheme) the gold file is not the reference, the exact solution is.
fn free_fall_mercurydpm(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "free_fall_mercurydpm";
    let gold_dir = testdata_dir("mercurydpm");
    let gold_ene = std::fs::read_to_string(gold_dir.join("FreeFallSelfTest.ene"))?;
    let gold_restart = mercurydpm_particle_state(&gold_dir.join("FreeFallSelfTest.restart"))?;
    let m = 2000.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3);
    let tol = 1e-6;
    let mut checks = Vec::new();
    for (sub, args) in [
        ("selftest", vec!["--mercurydpm-selftest"]),
        ("velocity-verlet", vec!["--mercurydpm-selftest", "--integrator", "velocity-verlet"]),
    ] {
        let d = dir.join(sub);
        run("free_fall", &d, &args)?;
        let ours = std::fs::read_to_string(d.join("FreeFallSelfTest.ene"))?;
        let ours = matching_lines(&gold_ene, &ours);
        let (t, y, v) = final_state(&d.join("FreeFallSelfTest.restart"), 0)?;
        if sub == "selftest" {
            let rep = fpdiff::compare_str(&gold_ene, &ours, &Options::default().rel_tol(tol));
            checks.push(rep.to_check(
                g,
                format!("--mercurydpm-selftest alone: .ene vs MercuryDPM gold ({} lines)", rep.lines_compared),
            ));
            checks.push(Check::at_most(
                g,
                "--mercurydpm-selftest: final y vs MercuryDPM gold",
                rel(y, gold_restart.0),
                tol,
                "rel",
            ));
            checks.push(Check::at_most(
                g,
                "--mercurydpm-selftest: final v vs MercuryDPM gold",
                rel(v, gold_restart.1),
                tol,
                "rel",
            ));
        } else {
            // Compare ours and the gold file against the exact solution at the gold file's
            // times (centre of mass y).
            let err = |text: &str| -> f64 {
                worst(text.lines().filter_map(|l| {
                    let c: Vec<f64> = l.split_whitespace().filter_map(|t| t.parse().ok()).collect();
                    (c.len() == 8).then(|| (c[6] - bouncing_ball(0.095, 0.005, 8e6, m, G, c[0]).0).abs())
                }))
            };
            let (e_ours, e_gold) = (err(&ours), err(&gold_ene));
            checks.push(Check::new(
                g,
                "velocity-verlet: max |y - exact| below MercuryDPM's gold",
                format!("{e_ours:.2e} m"),
                format!("< {e_gold:.2e} m (MercuryDPM)"),
                e_ours < e_gold,
            ));
            let (ye, ve) = bouncing_ball(0.095, 0.005, 8e6, m, G, t);
            // MercuryDPM's own error against the exact solution: 4.7e-4 (y), 1.3e-4 (v).
            checks.push(Check::at_most(g, "velocity-verlet: final y vs exact solution", rel(y, ye), 1e-4, "rel"));
            checks.push(Check::at_most(g, "velocity-verlet: final v vs exact solution", rel(v, ve), 1e-4, "rel"));
        }
    }
    Ok(checks)
}

/// The seed's free fall onto a fixed particle.
fn free_fall_fixed_particle(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "free_fall_fixed_particle";
    run("free_fall_fixed_particle", dir, &[])?;
    let mut checks = Vec::new();
    // The contact engages at y = 2r = 0.001 (first touch at t = 0.1 exactly).
    let (m, k) = (seed_disk_mass(), 1e4);
    checks.extend(energy_checks(g, &dir.join("free_fall_fixed_particle.ene"), (k / m).sqrt() * 1e-6, |t| {
        bouncing_ball(0.05, 0.001, k, m, G, t).0 > 0.001 + 1e-5
    })?);
    let (t, y, v) = final_state(&dir.join("free_fall_fixed_particle.restart"), 1)?;
    let (ye, ve) = bouncing_ball(0.05, 0.001, 1e4, seed_disk_mass(), G, t);
    checks.push(Check::at_most(g, "final y vs exact solution", rel(y, ye), 5e-8, "rel"));
    checks.push(Check::at_most(g, "final v vs exact solution", rel(v, ve), 5e-6, "rel"));
    let r = read_restart(&dir.join("free_fall_fixed_particle.restart"))?;
    let p = r.sim.particles();
    checks.push(Check::new(
        g,
        "fixed particle did not move",
        format!("{:?}", p.position()[0]),
        "(0.005, 0, 0)",
        p.position()[0] == mercury::DVec3::new(0.005, 0.0, 0.0),
    ));
    Ok(checks)
}

// ----- collisions -----

/// Contact time, restitution and maximum overlap measured from an every-step `.data` file
/// of two particles approaching along x: contact boundaries are interpolated linearly
/// between records, the peak overlap parabolically.
fn measure_collision(path: &Path, radius: f64) -> anyhow::Result<(f64, f64, f64)> {
    let data = read_data(path)?;
    let gap: Vec<(f64, f64, f64)> = data
        .iter()
        .map(|d| (d.time, d.rows[1][0] - d.rows[0][0] - 2.0 * radius, d.rows[1][3] - d.rows[0][3]))
        .collect();
    let (mut start, mut end) = (None, None);
    for w in gap.windows(2) {
        let ((t0, g0, _), (t1, g1, _)) = (w[0], w[1]);
        if start.is_none() && g0 > 0.0 && g1 <= 0.0 {
            start = Some(t0 + (t1 - t0) * g0 / (g0 - g1));
        }
        if start.is_some() && end.is_none() && g0 <= 0.0 && g1 > 0.0 {
            end = Some(t0 + (t1 - t0) * g0 / (g0 - g1));
        }
    }
    let (Some(s), Some(e)) = (start, end) else { bail!("no complete collision in {}", path.display()) };
    let v_in = gap.first().unwrap().2;
    let v_out = gap.last().unwrap().2;
    let k = (0..gap.len()).min_by(|&a, &b| gap[a].1.total_cmp(&gap[b].1)).unwrap();
    let (a, b, c) = (-gap[k - 1].1, -gap[k].1, -gap[k + 1].1);
    let dmax = b + (a - c).powi(2) / (8.0 * (a - 2.0 * b + c)).abs();
    Ok((e - s, -v_out / v_in, dmax))
}

fn collision_checks(g: &str, dir: &Path, restitution: f64) -> anyhow::Result<Vec<Check>> {
    // The driver's scene: r = 0.5 mm, rho = 2000, approach speed 0.2, t_c = 2e-5 s,
    // dt = t_c / 50. The law is set from (t_c, e); the closed forms recover t_c and e and
    // give the maximum overlap.
    let r = 5e-4;
    let m = 2000.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let m_red = 0.5 * m;
    let (tc0, ln_e) = (2e-5, restitution.ln());
    let gamma = -2.0 * m_red * ln_e / tc0;
    let k = m_red * ((std::f64::consts::PI / tc0).powi(2) + (ln_e / tc0).powi(2));
    let (tc, e, dmax) = linear_collision(k, gamma, m_red, 0.2);
    let (tc_s, e_s, dmax_s) = measure_collision(&dir.join("elastic_collision.data"), r)?;
    Ok(vec![
        Check::at_most(g, "contact time vs closed form (dt = t_c/50)", rel(tc_s, tc), 2e-3, "rel"),
        Check::at_most(g, "restitution vs closed form (dt = t_c/50)", rel(e_s, e), 2e-3, "rel"),
        Check::at_most(g, "max overlap vs closed form (dt = t_c/50)", rel(dmax_s, dmax), 2e-3, "rel"),
    ])
}

fn elastic_collision(dir: &Path) -> anyhow::Result<Vec<Check>> {
    run("elastic_collision", dir, &[])?;
    let mut checks = collision_checks("elastic_collision", dir, 1.0)?;
    // Contact from t = 5e-5 to 7e-5; w dt = pi/50.
    let w_dt = std::f64::consts::PI / 50.0;
    checks.extend(energy_checks("elastic_collision", &dir.join("elastic_collision.ene"), w_dt, |t| {
        !(4.9e-5..7.1e-5).contains(&t)
    })?);
    Ok(checks)
}

fn inelastic_collision(dir: &Path) -> anyhow::Result<Vec<Check>> {
    run("elastic_collision", dir, &["--restitution", "0.8"])?;
    collision_checks("inelastic_collision", dir, 0.8)
}

// ----- restart -----

/// Bit-identical files; for restart files without the `fileLengths` line (the lengths of the
/// other files, longer in a run that stopped off the save interval and wrote an extra final
/// record) and the record counters of the file lines.
fn exact_check(g: &str, name: &str, a: &Path, b: &Path) -> anyhow::Result<Check> {
    let body = |p: &Path| -> anyhow::Result<Vec<u8>> {
        let bytes = std::fs::read(p).with_context(|| format!("reading {}", p.display()))?;
        if p.extension().is_none_or(|e| e != "restart") {
            return Ok(bytes);
        }
        let text = String::from_utf8_lossy(&bytes);
        let mut out = String::new();
        for line in text.lines() {
            if line.starts_with("fileLengths ") {
                continue;
            }
            // `counter N` of a file line counts the records written, one more in the run that
            // stopped (its final record).
            let toks: Vec<&str> = line.split_whitespace().collect();
            if toks.first().is_some_and(|w| w.ends_with("File")) {
                let k = toks.iter().position(|w| *w == "counter").map_or(toks.len(), |k| k + 1);
                let kept: Vec<&str> = toks.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, w)| *w).collect();
                out.push_str(&kept.join(" "));
            } else {
                out.push_str(line);
            }
            out.push('\n');
        }
        Ok(out.into_bytes())
    };
    Ok(match fpdiff::compare_exact(&body(a)?, &body(b)?) {
        None => Check::pass(g, name, "identical", "bit-identical"),
        Some(m) => Check::fail(g, name, format!("differ at line {}", m.line), "bit-identical"),
    })
}

/// A run to t = 1 and a run to t = 0.5 continued from its restart file to t = 1 end in the
/// identical state.
fn restart_free_fall(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let (a, b) = (dir.join("interrupted"), dir.join("uninterrupted"));
    run("free_fall", &a, &["--tmax", "0.5"])?;
    run("free_fall", &a, &["--restart", "free_fall.restart", "--tmax", "1"])?;
    run("free_fall", &b, &[])?;
    Ok(vec![exact_check(
        "restart_free_fall",
        "t=0.5 restart continued to t=1 = uninterrupted run (.restart)",
        &a.join("free_fall.restart"),
        &b.join("free_fall.restart"),
    )?])
}

/// The same for a dissipative collision interrupted in mid-contact.
fn restart_collision(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let (a, b) = (dir.join("interrupted"), dir.join("uninterrupted"));
    run("elastic_collision", &a, &["--restitution", "0.8", "--tmax", "6e-5"])?;
    let r = read_restart(&a.join("elastic_collision.restart"))?;
    let in_contact = !r.sim.pair_contacts().is_empty();
    // The continued run is given the options it was written with (a driver refuses its own
    // restart under other scene options).
    run(
        "elastic_collision",
        &a,
        &["--restitution", "0.8", "--restart", "elastic_collision.restart", "--tmax", "1.5e-4"],
    )?;
    run("elastic_collision", &b, &["--restitution", "0.8", "--tmax", "1.5e-4"])?;
    Ok(vec![
        Check::new("restart_collision", "restart written in mid-contact", format!("{in_contact}"), "true", in_contact),
        exact_check(
            "restart_collision",
            "mid-contact restart continued = uninterrupted run (.restart)",
            &a.join("elastic_collision.restart"),
            &b.join("elastic_collision.restart"),
        )?,
    ])
}

// ----- bad input -----

/// Runs a binary expecting failure: a non-zero exit, a message containing `expect`, no
/// panic.
fn expect_error(bin: &str, dir: &Path, args: &[&str], expect: &str) -> anyhow::Result<Check> {
    let out = Command::new(release_binary(bin)).args(args).current_dir(dir).output()?;
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let ok = !out.status.success() && stderr.contains(expect) && !stderr.contains("panicked");
    let first = stderr.lines().find(|l| !l.trim().is_empty()).unwrap_or("").to_string();
    Ok(Check::new(
        "cli_errors",
        format!("{bin} {}", args.join(" ")),
        format!("exit {:?}: {}", out.status.code(), first.chars().take(70).collect::<String>()),
        format!("non-zero exit, message with '{expect}'"),
        ok,
    )
    .with_detail(stderr))
}

fn cli_errors(dir: &Path) -> anyhow::Result<Vec<Check>> {
    run("free_fall", dir, &["--tmax", "0.001"])?;
    let good = std::fs::read_to_string(dir.join("free_fall.restart"))?;
    let truncated: String = good.lines().take(9).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir.join("truncated.restart"), truncated)?;
    std::fs::write(dir.join("bad_radius.restart"), good.replace("radius 0.0005", "radius -0.0005"))?;
    std::fs::write(dir.join("bad_number.restart"), good.replace("timeStep 1e-6", "timeStep 1e-6x"))?;
    Ok(vec![
        expect_error("free_fall", dir, &["--tmax", "abc"], "invalid value")?,
        expect_error("free_fall", dir, &["--tmax=-1"], "expected a finite number >= 0")?,
        // Without `=` too: a negative number is a value, not an option.
        expect_error("free_fall", dir, &["--tmax", "-1"], "must be zero or positive")?,
        expect_error("chute", dir, &["--friction", "-0.5"], "must be zero or positive")?,
        expect_error("chute", dir, &["--stiffness", "2e3", "--collision-time", "0.05"], "cannot be used with")?,
        expect_error("free_fall", dir, &["--no-such-option"], "unexpected argument")?,
        expect_error("free_fall", dir, &["--restart", "missing.restart"], "missing.restart")?,
        expect_error("free_fall", dir, &["--restart", "truncated.restart"], "truncated.restart:")?,
        expect_error("free_fall", dir, &["--restart", "bad_radius.restart"], "radius")?,
        expect_error("free_fall", dir, &["--restart", "bad_number.restart"], "timeStep")?,
        expect_error("elastic_collision", dir, &["--restitution", "1.5"], "(0, 1]")?,
        expect_error("free_fall", dir, &["--out", "/proc/forbidden"], "/proc/forbidden")?,
    ])
}

// ----- driver options -----

/// The options every driver shares, on the drivers: `--track` writes the chosen particle's
/// state every N steps (the free fall's disk, against the `.data` file's own record at the
/// same step), `--vtk-format binary` alone writes ParaView files, `--threads 1` runs, and the
/// chute's `--stiffness` sets k_n (Silbert's 2e5: t_c = sqrt(m* (pi^2 + ln^2 0.88) / k_n),
/// dt = t_c / 20, as printed).
fn driver_options(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "driver_options";
    run(
        "free_fall",
        dir,
        &["--tmax", "0.01", "--track", "0", "--track-every", "500", "--vtk-format", "binary", "--threads", "1"],
    )?;
    let track = mercury::io::read_track(&dir.join("free_fall.track"))?;
    let data = read_data(&dir.join("free_fall.data"))?;
    // Records at steps 0, 500, ..., 10000 and the final one, as the .data file's.
    let same = track.len() == data.len()
        && track.iter().zip(&data).all(|(t, d)| {
            let row = &d.rows[0];
            // .data writes times with 10 digits, positions with 15; the track exactly.
            (t.time - d.time).abs() <= 1e-9 * t.time.abs().max(1e-300)
                && (t.position.x - row[0]).abs() <= 1e-14
                && (t.position.y - row[1]).abs() <= 1e-14
        });
    let vtu = std::fs::read_to_string(dir.join("free_fall_0.vtu")).unwrap_or_default();
    let out = Command::new(release_binary("chute"))
        .args(["--stiffness", "2e5", "--tmax", "0", "--files", "none", "--out", "chute"])
        .current_dir(dir)
        .output()?;
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    // Every driver at its own defaults (the run notes print before the first step, so
    // `--tmax 0` is enough): no warning about its own time step. A run that must warn (e = 0.1
    // at t_c/10: bound 17 %) shows that the check sees one.
    let mut warned = Vec::new();
    let mut silent_negative = true;
    let defaults: [(&str, &[&str]); 10] = [
        ("free_fall", &[]),
        ("free_fall", &["--mercurydpm-selftest"]),
        ("free_fall_fixed_particle", &[]),
        ("elastic_collision", &[]),
        ("free_cooling", &["--dim", "2"]),
        ("free_cooling", &["--dim", "3"]),
        ("chute", &[]),
        ("hopper", &[]),
        ("hourglass", &["--dim", "2"]),
        ("hourglass", &["--dim", "3"]),
    ];
    let mut notes = String::new();
    for (bin, extra) in defaults
        .iter()
        .map(|(b, a)| (*b, a.to_vec()))
        .chain([("elastic_collision", vec!["--restitution", "0.1", "--steps-per-collision", "10"])])
    {
        let o = Command::new(release_binary(bin))
            .args(&extra)
            .args(["--tmax", "0", "--files", "none", "--out", "defaults"])
            .current_dir(dir)
            .output()?;
        let text = String::from_utf8_lossy(&o.stderr).to_string();
        let warns = !o.status.success() || !text.contains("starting") || text.contains("warning");
        notes.push_str(&format!("$ {bin} {}\n{text}\n", extra.join(" ")));
        if extra.contains(&"--steps-per-collision") {
            silent_negative = !text.contains("warning");
        } else if warns {
            warned.push(format!("{bin} {}", extra.join(" ")).trim().to_string());
        }
    }
    let m_red = 0.5; // unit particle mass
    let e: f64 = 0.88;
    let tc = (m_red * (std::f64::consts::PI.powi(2) + e.ln().powi(2)) / 2e5).sqrt();
    let want = format!("with dt = {}", mercury::fmt::num(tc / 20.0));
    Ok(vec![
        Check::new(
            g,
            "--track 0 every 500 steps = the .data records",
            format!("{} track rows, {} records", track.len(), data.len()),
            "same times and positions",
            same,
        ),
        Check::new(
            g,
            "--vtk-format binary alone writes ParaView files",
            vtu.contains("format=\"binary\"").to_string(),
            "true",
            vtu.contains("format=\"binary\""),
        ),
        Check::new(
            g,
            "chute --stiffness 2e5: dt = t_c/20",
            err.lines().next().unwrap_or("").to_string(),
            want.clone(),
            out.status.success() && err.contains(&want),
        )
        .with_detail(err),
        Check::new(
            g,
            "every driver at its defaults: no accuracy warning",
            if warned.is_empty() { "none warned".to_string() } else { format!("warned: {}", warned.join("; ")) },
            "none warned (e = 0.1 at t_c/10 does)",
            warned.is_empty() && !silent_negative,
        )
        .with_detail(notes),
    ])
}

// ----- free cooling -----

/// MercuryDPM's 2D free-cooling demo (2000 disks, solid fraction 0.245, elastic until t = 20,
/// then dissipative) against Haff's law with the Enskog collision frequency.
///
/// The demo's own restitution (e = 0.61) makes the homogeneous cooling state unstable within
/// a fraction of tau (clusters and vortices form and slow the cooling, seed-dependently by up
/// to 15 %); the check uses e = 0.9 and the first tau/2 after the switch, three seeds. The
/// collision frequency of the elastic phase equals Enskog's to 0.01 % (measured separately);
/// in the cooling state mercury measures 1/tau 2-4 % below Enskog-Haff (velocity
/// correlations beyond molecular chaos). The limit is 5 % on 1/tau.
fn free_cooling(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "free_cooling";
    let e = 0.9;
    let (n, r, rho, side) = (2000.0, 2e-4, 1e4, 0.032);
    let m = rho * std::f64::consts::PI * r * r;
    let nu = n * std::f64::consts::PI * r * r / (side * side);
    let seeds = [0, 1, 2];
    // Run the seeds side by side (each driver is one thread).
    let handles: Vec<_> = seeds
        .iter()
        .map(|&s| {
            let d = dir.join(format!("seed{s}"));
            std::thread::spawn(move || -> anyhow::Result<PathBuf> {
                let seed = s.to_string();
                run(
                    "free_cooling",
                    &d,
                    &["--restitution", "0.9", "--tmax", "24.3", "--save-count", "500", "--seed", &seed],
                )?;
                Ok(d.join("free_cooling_2d.ene"))
            })
        })
        .collect();
    let mut ratios = Vec::new();
    let mut worst_rise: f64 = 0.0;
    for h in handles {
        let path = h.join().map_err(|_| anyhow::anyhow!("free_cooling thread panicked"))??;
        let ene = read_ene(&path)?;
        let after: Vec<_> = ene.iter().filter(|r| r.time >= 20.0).collect();
        let e0 = after.first().context("no record after the switch")?.kinetic;
        let t0 = after[0].time;
        let tau = 1.0 / haff_rate(2, e, enskog_collision_frequency(2, nu, 2.0 * r, m, e0 / n));
        let points: Vec<(f64, f64)> = after
            .iter()
            .filter(|r| r.time - t0 <= 0.5 * tau)
            .map(|r| (r.time - t0, 1.0 / (r.kinetic + r.elastic).sqrt()))
            .collect();
        // 1/sqrt(E) = (1 + t/tau) / sqrt(E0): fitted intercept and slope (robust to the
        // fluctuation of any single record).
        let (a, b) = fit_line(&points);
        let e0_fit = 1.0 / (a * a);
        let theory = haff_rate(2, e, enskog_collision_frequency(2, nu, 2.0 * r, m, e0_fit / n));
        ratios.push((b / a) / theory);
        for w in after.windows(2) {
            let (e1, e2) = (w[0].kinetic + w[0].elastic, w[1].kinetic + w[1].elastic);
            worst_rise = nan_max(worst_rise, (e2 - e1) / e1);
        }
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let detail = format!("per seed: {}", ratios.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", "));
    Ok(vec![
        Check::at_most(g, "Haff 1/tau vs Enskog (e = 0.9, 3 seeds, first tau/2)", (mean - 1.0).abs(), 0.05, "rel")
            .with_detail(detail),
        Check::at_most(g, "energy decays monotonically after the switch", nan_max(worst_rise, 0.0), 0.0, "rel rise"),
    ])
}

// ----- determinism across thread counts -----

/// The 3D free-cooling demo with 4096 spheres (above the size where the pair pass, the
/// particle passes and the broad phase split over the rayon pool), dissipative from the
/// start, run with 1 and with 2 threads: every output file must be byte-identical (the
/// engine's fixed summation order; the independent check is the collision count, which
/// must be non-zero so the comparison covers contacts).
fn threads_identical_files(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "threads_identical_files";
    let mut outputs = Vec::new();
    for threads in [1, 2] {
        let d = dir.join(format!("threads{threads}"));
        std::fs::create_dir_all(&d)?;
        let bin = crate::util::release_binary("free_cooling");
        let out = Command::new(&bin)
            .args([
                "--quiet",
                "--out",
                ".",
                "--dim",
                "3",
                "--particles",
                "6000",
                "--switch-time",
                "0",
                "--tmax",
                "0.25",
            ])
            .args(["--save-count", "50"])
            .env("RAYON_NUM_THREADS", threads.to_string())
            .current_dir(&d)
            .output()
            .with_context(|| format!("starting {}", bin.display()))?;
        if !out.status.success() {
            bail!("free_cooling with {threads} thread(s) failed: {}", String::from_utf8_lossy(&out.stderr));
        }
        outputs.push(d);
    }
    let mut names: Vec<_> = std::fs::read_dir(&outputs[0])?.filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
    names.sort();
    let mut differing = Vec::new();
    for name in &names {
        let a = std::fs::read(outputs[0].join(name))?;
        let b = std::fs::read(outputs[1].join(name)).unwrap_or_default();
        if a != b {
            differing.push(name.to_string_lossy().into_owned());
        }
    }
    let ene = read_ene(&outputs[0].join("free_cooling_3d.ene"))?;
    let (first, last) = (ene.first().context("empty .ene")?, ene.last().context("empty .ene")?);
    let lost = 1.0 - (last.kinetic + last.elastic) / (first.kinetic + first.elastic);
    Ok(vec![
        Check::at_most(g, "files differing between 1 and 2 threads", differing.len() as f64, 0.0, "files")
            .with_detail(format!("{} files compared; differing: {:?}", names.len(), differing)),
        Check::at_least(g, "energy dissipated in the run (contacts happened)", lost, 1e-3, "rel"),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run that blew up to NaN fails its checks: the energy checks of records whose third
    /// one is NaN report NaN and fail (an accumulation with `f64::max` reported the other
    /// records' error, 0, and passed). (`read_ene` itself refuses a NaN in a file.)
    #[test]
    fn a_nan_error_fails_its_check() {
        let rec = |time: f64, gravitational: f64| mercury::io::EneRecord {
            time,
            gravitational,
            kinetic: 0.0,
            rotational: 0.0,
            elastic: 0.0,
            center_of_mass: mercury::DVec3::ZERO,
        };
        let mut ene = vec![rec(0.0, 1.0), rec(0.1, 1.0), rec(0.2, f64::NAN), rec(0.3, 1.0)];
        let checks = energy_checks_of("g", &ene, 0.01, |_| true).unwrap();
        assert_eq!(checks.len(), 2);
        for c in &checks {
            assert!(!c.passed, "{c:?}");
            assert!(c.measured.contains("NaN"), "{c:?}");
        }
        // The same records without the NaN pass both.
        ene[2].gravitational = 1.0;
        assert!(energy_checks_of("g", &ene, 0.01, |_| true).unwrap().iter().all(|c| c.passed));
    }
}
