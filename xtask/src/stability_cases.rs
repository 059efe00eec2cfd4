//! Fulltest cases of the time-step analysis: the refusal of a too-large time step, `--dt
//! auto`, blow-up detection, the measured stability limits against the closed forms and the
//! reported model reduction.

use std::path::Path;
use std::process::Command;

use mercury::core::{Integrator, STABILITY_SAFETY, SolveError};

use mercury::check::worst;

use crate::cases::Case;
use crate::report::Check;
use crate::stability::{SweepLaw, critical_ratio, sandwich_scene};
use crate::util::release_binary;

/// The stability cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case { name: "stability_dt_refusal", gold: false, long: false, run: dt_refusal },
        Case { name: "stability_dt_auto", gold: false, long: false, run: dt_auto },
        Case { name: "stability_blow_up", gold: false, long: false, run: blow_up },
        Case { name: "stability_limits", gold: false, long: false, run: limits },
        Case { name: "stability_overlap_fault", gold: false, long: false, run: overlap_fault },
        Case { name: "stability_rayleigh_check", gold: false, long: false, run: rayleigh_check },
        Case { name: "stability_accuracy", gold: false, long: false, run: accuracy },
        Case { name: "peer_lammps_collisions", gold: false, long: false, run: peer_lammps_collisions },
    ]
}

/// MercuryDPM's scheme (`velocity-verlet-half-step`) against LAMMPS' (`fix nve/sphere`, the
/// same half-step velocity Verlet) on the chart's head-on collisions (linear and Hertz,
/// elastic and e = 0.5, dt/t_c = 0.005, 0.02, 0.08), from LAMMPS' results stored in
/// `testdata/lammps/collisions.csv` (`cargo xtask peers collisions` rewrites them; the fulltest
/// does not need LAMMPS). Same force law, same scheme, both in f64: the restitution and the
/// contact time must agree to 1e-10 relative (they agree to about 1e-14: rounding of the
/// operation order, and LAMMPS prints 15 digits), where the two schemes mercury offers differ
/// by 1e-6 to 1e-2 (the chart).
fn peer_lammps_collisions(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "peer_lammps_collisions";
    let path = crate::util::testdata_dir("lammps").join(crate::peers::PEER_COLLISIONS_FILE);
    let rows = crate::peers::read_peer_collisions(&path)?;
    anyhow::ensure!(rows.len() == 12, "{}: expected 12 collisions, found {}", path.display(), rows.len());
    let (mut de, mut dt) = (Vec::new(), Vec::new());
    for (law, e, ratio, e_lmp, t_lmp) in rows {
        let ours = crate::stability::collision(law, e, Integrator::VelocityVerletHalfStep, ratio)?;
        de.push((ours.restitution / e_lmp - 1.0).abs());
        dt.push((ours.contact_time / t_lmp - 1.0).abs());
    }
    Ok(vec![
        Check::at_most(
            g,
            "velocity-verlet-half-step vs LAMMPS nve/sphere: restitution (12 collisions)",
            worst(de),
            1e-10,
            "rel",
        ),
        Check::at_most(g, "velocity-verlet-half-step vs LAMMPS nve/sphere: contact time", worst(dt), 1e-10, "rel"),
    ])
}

/// Collision time of the `elastic_collision` driver (its default).
const DRIVER_TC: f64 = 2e-5;

fn stderr_of(dir: &Path, args: &[&str]) -> anyhow::Result<(bool, String)> {
    let out = Command::new(release_binary("elastic_collision")).args(args).current_dir(dir).output()?;
    Ok((out.status.success(), String::from_utf8_lossy(&out.stderr).to_string()))
}

/// The first number following `key` in `text`.
fn number_after(text: &str, key: &str) -> Option<f64> {
    let rest = &text[text.find(key)? + key.len()..];
    let token: String =
        rest.trim_start().chars().take_while(|c| !c.is_whitespace() && *c != ',' && *c != ')').collect();
    token.parse().ok()
}

/// `elastic_collision --dt 1.5e-5` (0.75 t_c): refused, naming the value, the limit
/// (closed form: safety x critical ratio x t_c) and the species pair.
fn dt_refusal(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "stability_dt_refusal";
    let (ok, err) = stderr_of(dir, &["--quiet", "--out", ".", "--dt", "1.5e-5"])?;
    let limit = number_after(&err, "stability limit").unwrap_or(f64::NAN);
    let expected = STABILITY_SAFETY * Integrator::VelocityVerlet.critical_ratio(1.0) * DRIVER_TC;
    let names = err.contains("time step 1.5e-5") && err.contains("species 0 - species 0");
    Ok(vec![
        Check::new(
            g,
            "refused with value and pair",
            format!("exit ok = {ok}: {}", err.lines().next().unwrap_or("").chars().take(90).collect::<String>()),
            "non-zero exit naming 'time step 1.5e-5' and 'species 0 - species 0'",
            !ok && names && !err.contains("panicked"),
        )
        .with_detail(err.clone()),
        // The message prints four significant digits (mercury::fmt::num): it must be the
        // closed form's, digit for digit.
        Check::new(
            g,
            "limit in message vs 0.8 x 0.636 x t_c",
            mercury::fmt::num(limit),
            format!("{} (4 digits)", mercury::fmt::num(expected)),
            mercury::fmt::num(limit) == mercury::fmt::num(expected),
        ),
    ])
}

/// `elastic_collision --dt auto`: dt = t_c/50 printed, and the model summary reports the
/// reduced model (linear law without friction: no rotation, no history, blocked kernel).
fn dt_auto(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "stability_dt_auto";
    let (ok, err) = stderr_of(dir, &["--out", ".", "--dt", "auto"])?;
    let dt = number_after(&err, "dt auto: dt =").unwrap_or(f64::NAN);
    let model = err.lines().find(|l| l.contains("model:")).unwrap_or("").to_string();
    let expected_model = "model: 3D, rotation off (no law produces torque), no contact history";
    Ok(vec![
        Check::new(g, "run succeeds", format!("exit ok = {ok}"), "success", ok).with_detail(err.clone()),
        Check::new(
            g,
            "dt auto vs t_c/50 (4 digits as printed)",
            mercury::fmt::num(dt),
            mercury::fmt::num(DRIVER_TC / 50.0),
            mercury::fmt::num(dt) == mercury::fmt::num(DRIVER_TC / 50.0),
        ),
        Check::new(g, "reduced model reported", model.clone(), expected_model, model.contains(expected_model)),
    ])
}

/// A sphere squeezed between two walls at dt = 0.7 t_c (above velocity Verlet's limit):
/// refused with the check on; with it off, the run stops with BlowUp naming the time and
/// particle 0.
fn blow_up(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "stability_blow_up";
    let (mut sim, tc) = sandwich_scene(0.7)?;
    sim.set_time_max(1e4 * tc)?;
    sim.set_stability_check(true);
    let refused =
        matches!(sim.solve(&mut mercury::core::NoHooks, &mut mercury::core::NoOutput), Err(SolveError::Settings(_)));
    let (mut sim, tc) = sandwich_scene(0.7)?;
    sim.set_time_max(1e4 * tc)?;
    let r = sim.solve(&mut mercury::core::NoHooks, &mut mercury::core::NoOutput);
    let (ok, measured) = match &r {
        Err(e @ SolveError::BlowUp { time, particles, cause, .. }) => {
            (*time > 0.0 && particles == &vec![0] && cause.contains("time step too large"), e.to_string())
        }
        Err(e) => (false, format!("other error: {e}")),
        Ok(_) => (false, "no blow-up".into()),
    };
    Ok(vec![
        Check::new(g, "refused with the check on", format!("refused = {refused}"), "refused", refused),
        Check::new(
            g,
            "BlowUp names time, particle 0, cause",
            measured.chars().take(110).collect::<String>(),
            "BlowUp",
            ok,
        )
        .with_detail(measured),
    ])
}

/// Closed-form stability limit of a scheme on `x'' = -omega^2 x`: the largest `omega dt`
/// with `|trace M| <= 2` for its one-step matrix `M` (bisection, independent of the engine).
fn closed_form_limit(integrator: Integrator) -> f64 {
    type M = [[f64; 2]; 2];
    let mul = |a: M, b: M| -> M {
        [
            [a[0][0] * b[0][0] + a[0][1] * b[1][0], a[0][0] * b[0][1] + a[0][1] * b[1][1]],
            [a[1][0] * b[0][0] + a[1][1] * b[1][0], a[1][0] * b[0][1] + a[1][1] * b[1][1]],
        ]
    };
    // Velocity Verlet on (x, v) with omega = 1 and step h.
    let vv = |h: f64| -> M { [[1.0 - h * h / 2.0, h], [-h * (1.0 - h * h / 4.0), 1.0 - h * h / 2.0]] };
    let step = |h: f64| -> M {
        match integrator {
            Integrator::SymplecticEuler => [[1.0 - h * h, h], [-h, 1.0]],
            Integrator::ForestRuth => {
                let w1 = 1.0 / (2.0 - 2f64.cbrt());
                let w0 = 1.0 - 2.0 * w1;
                mul(vv(w1 * h), mul(vv(w0 * h), vv(w1 * h)))
            }
            _ => vv(h),
        }
    };
    let stable = |h: f64| (step(h)[0][0] + step(h)[1][1]).abs() <= 2.0;
    let (mut lo, mut hi) = (0.1, 0.1);
    while stable(hi) {
        lo = hi;
        hi += 0.01;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) { lo = mid } else { hi = mid }
    }
    lo
}

/// The measured critical dt/t_c of an undamped linear contact against the closed form
/// `omega dt_crit / pi` (resolution of the sweep 0.0005; the amplitude criterion lowers the
/// measured value by up to 1e-4), and the enforced constants against the measurement.
fn limits(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "stability_limits";
    let mut checks = Vec::new();
    for integrator in [Integrator::VelocityVerlet, Integrator::SymplecticEuler, Integrator::ForestRuth] {
        let measured = critical_ratio(SweepLaw::LINEAR_ELASTIC, integrator)?;
        let closed = closed_form_limit(integrator) / std::f64::consts::PI;
        checks.push(
            Check::at_most(
                g,
                format!("{} linear: |measured - closed form| (dt/t_c)", integrator.name()),
                (measured - closed).abs(),
                1e-3,
                "",
            )
            .with_detail(format!("measured {measured:.4}, closed form {closed:.5}")),
        );
        checks.push(Check::at_most(
            g,
            format!("{}: enforced critical ratio - measured", integrator.name()),
            integrator.critical_ratio(1.0) - measured,
            0.0,
            "",
        ));
    }
    // The enforced table against a fresh sweep of the damped laws (velocity Verlet), and
    // of damped Hertz for every integrator: the table is measured on linear contacts, the
    // engine applies it to Hertz too (with the undamped tangent-stiffness time).
    let mut damped: Vec<(Integrator, SweepLaw)> =
        [SweepLaw::Linear(0.5), SweepLaw::Linear(0.1), SweepLaw::Linear(0.01)]
            .into_iter()
            .map(|l| (Integrator::VelocityVerlet, l))
            .collect();
    for integrator in Integrator::ALL {
        damped.extend([SweepLaw::HertzDamped(0.5), SweepLaw::HertzDamped(0.1)].map(|l| (integrator, l)));
    }
    for (integrator, law) in damped {
        let measured = critical_ratio(law, integrator)?;
        let enforced = integrator.critical_ratio(law.restitution());
        checks.push(
            Check::at_most(
                g,
                format!("{} {}: enforced critical ratio - measured", integrator.name(), law.name()),
                enforced - measured,
                0.0,
                "",
            )
            .with_detail(format!("measured {measured:.4}, enforced table {enforced:.4}")),
        );
    }
    Ok(checks)
}

/// The elastic collision scene (examples/elastic_collision.toml: two spheres of radius 0.5
/// mm, linear spring for t_c = 2e-5, dt = t_c/50) at relative speed `v` with the first touch
/// at t = 1e-5 / v... (centres 2 r + 1e-5 apart).
fn collision_scene(v: f64) -> String {
    let base = std::fs::read_to_string(crate::util::workspace_root().join("examples/elastic_collision.toml"))
        .unwrap_or_default();
    base.replace("velocity = [0.1, 0.0, 0.0]", &format!("velocity = [{}, 0.0, 0.0]", 0.5 * v))
        .replace("velocity = [-0.1, 0.0, 0.0]", &format!("velocity = [{}, 0.0, 0.0]", -0.5 * v))
        .replace("save_count = 1 ", "save_count = 1000 ")
}

/// `mercury run` of the elastic collision at 94.2 m/s: a linear law too soft for that speed
/// (closed form: the overlap peaks at `v t_c / pi` = 1.2 r). The run stops on the overlap
/// criterion (1 r) with exit code 3, naming the pair and the cause, no earlier than the
/// closed-form crossing `t_touch + asin(1/1.2) t_c / pi` and within one check interval of
/// it; the restart written at the fault reads back with the pair overlapping by more than r
/// (from the positions in the file).
fn overlap_fault(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "stability_overlap_fault";
    let (r, tc, dt) = (5e-4, DRIVER_TC, DRIVER_TC / 50.0);
    let v = 1.2 * r * std::f64::consts::PI / tc;
    let scene = dir.join("soft.toml");
    let text = collision_scene(v);
    anyhow::ensure!(text.contains(&format!("{}", 0.5 * v)), "could not edit examples/elastic_collision.toml");
    std::fs::write(&scene, text)?;
    let out = Command::new(release_binary("mercury"))
        .arg("run")
        .arg(&scene)
        .args(["--out", "out"])
        .current_dir(dir)
        .output()?;
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    let time = number_after(&err, "blew up at t =").unwrap_or(f64::NAN);
    let touch = 1e-5 / v;
    let cross = touch + (1.0f64 / 1.2).asin() * tc / std::f64::consts::PI;
    let window = mercury::core::OVERLAP_CHECK_INTERVAL as f64 * dt;
    let names = err.contains("particles id 0 and id 1") && err.contains("too soft for the impact speed");
    let mut checks = vec![
        Check::new(
            g,
            "mercury run: exit 3, pair and cause named",
            format!(
                "exit {:?}: {}",
                out.status.code(),
                err.lines().find(|l| l.contains("blew up")).unwrap_or("").chars().take(80).collect::<String>()
            ),
            "exit 3, 'particles id 0 and id 1', 'too soft for the impact speed'",
            out.status.code() == Some(3) && names && !err.contains("panicked"),
        )
        .with_detail(err.clone()),
        Check::new(
            g,
            "stop time vs closed-form crossing of 1 r",
            format!("t = {time:e}, crossing {cross:e}"),
            format!("in [crossing, crossing + {} dt]", mercury::core::OVERLAP_CHECK_INTERVAL + 1),
            time >= cross && time <= cross + window + dt,
        ),
    ];
    let restart = mercury::io::read_restart(&dir.join("out").join("elastic_collision.restart"));
    let (ok, measured) = match &restart {
        Ok(rs) => {
            let p = rs.sim.particles();
            let overlap = (2.0 * r - (p.position()[1] - p.position()[0]).length()) / r;
            (
                (rs.sim.time() - time).abs() <= 1e-12 * time && overlap > 1.0,
                format!("t = {:e}, overlap {overlap:.3} r", rs.sim.time()),
            )
        }
        Err(e) => (false, e.to_string()),
    };
    checks.push(Check::new(g, "restart at the fault: reads back, overlap > r", measured, "same t, overlap > 1 r", ok));
    Ok(checks)
}

/// The Rayleigh time of a plain Hertz scene (glass: E = 70 GPa, nu = 0.25, rho = 2500,
/// r = 0.5 mm, dt = 9.8e-8). `mercury check` prints the material's own t_R (the scene gives
/// nu): `pi r sqrt(rho/G) / (0.1631 nu + 0.8766)`, `G = E / (2 (1 + nu))`, = 5.1e-7, and
/// `mercury run` draws no Rayleigh warning (dt < 0.2 t_R). Resumed from its restart file,
/// which keeps E* only, the run reports the nu = 0 lower bound `pi r sqrt(rho/E*) / 0.8766`
/// = 4.6e-7, labelled, and warns (dt > 0.2 x the bound).
fn rayleigh_check(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "stability_rayleigh_check";
    let (e, nu, rho, r): (f64, f64, f64, f64) = (70e9, 0.25, 2500.0, 5e-4);
    let pi = std::f64::consts::PI;
    let own = pi * r * (rho / (e / (2.0 * (1.0 + nu)))).sqrt() / (0.1631 * nu + 0.8766);
    let bound = pi * r * (rho / (e / (2.0 * (1.0 - nu * nu)))).sqrt() / 0.8766;
    let scene = format!(
        "name = \"glass\"\ndimension = 3\ntime_step = 9.8e-8\ntmax = 1e-6\n[domain]\nmin = [-2e-3, -2e-3, -2e-3]\n\
         max = [2e-3, 2e-3, 2e-3]\n[[species]]\nname = \"glass\"\ndensity = {rho}\nnormal = {{ law = \"hertz\", \
         youngs_modulus = {e}, poisson_ratio = {nu}, restitution = 0.9 }}\n[[particle]]\nposition = [-6e-4, 0.0, 0.0]\n\
         radius = {r}\nvelocity = [0.5, 0.0, 0.0]\n[[particle]]\nposition = [6e-4, 0.0, 0.0]\nradius = {r}\n\
         [output]\nsave_count = 10\n"
    );
    let path = dir.join("glass.toml");
    std::fs::write(&path, scene)?;
    let mercury = |args: &[&std::ffi::OsStr]| -> anyhow::Result<(bool, String)> {
        let o = Command::new(release_binary("mercury")).args(args).current_dir(dir).output()?;
        Ok((
            o.status.success(),
            format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)),
        ))
    };
    let line = |t: &str| t.lines().find(|l| l.contains("Rayleigh time")).unwrap_or("").to_string();
    let (_, text) = mercury(&["check".as_ref(), path.as_os_str()])?;
    let tr = number_after(&line(&text), "t_R =").unwrap_or(f64::NAN);
    let mut checks = vec![
        Check::at_most(g, "check, scene with nu: t_R vs closed form (rel.)", (tr / own - 1.0).abs(), 1e-3, "")
            .with_detail(format!("{}\nclosed form {own:e}", line(&text))),
        Check::new(
            g,
            "check, scene with nu: not labelled a bound",
            line(&text).chars().take(90).collect::<String>(),
            "no 'lower bound'",
            !line(&text).is_empty() && !line(&text).contains("lower bound"),
        ),
    ];
    let (ok, text) = mercury(&["run".as_ref(), path.as_os_str(), "--out".as_ref(), "run".as_ref()])?;
    checks.push(
        Check::new(
            g,
            "run, scene with nu: no Rayleigh warning (dt < 0.2 t_R)",
            format!("exit ok = {ok}, warning: {}", text.contains("Rayleigh time")),
            "success, no warning",
            ok && !text.contains("Rayleigh time"),
        )
        .with_detail(text),
    );
    let restart = dir.join("run/glass.restart");
    let (ok, text) = mercury(&[
        "resume".as_ref(),
        restart.as_os_str(),
        "--tmax".as_ref(),
        "2e-6".as_ref(),
        "--out".as_ref(),
        "resumed".as_ref(),
    ])?;
    // The message prints four significant digits (mercury::fmt::num): the bound's, digit for
    // digit (the material's own value differs in the second digit).
    let tr = number_after(&line(&text), "Rayleigh time t_R =").unwrap_or(f64::NAN);
    let (shown, want) = (mercury::fmt::num(tr), mercury::fmt::num(bound));
    checks.push(
        Check::new(
            g,
            "resume (E* only): warned, t_R = nu = 0 bound (4 digits)",
            shown.clone(),
            want.clone(),
            shown == want,
        )
        .with_detail(format!("exit ok = {ok}\n{text}\nbound {bound:e}, material's own {own:e}")),
    );
    checks.push(Check::new(
        g,
        "resume: the warning labels it a lower bound",
        line(&text).chars().take(90).collect::<String>(),
        "'a lower bound: nu = 0'",
        ok && line(&text).contains("a lower bound: nu = 0"),
    ));
    Ok(checks)
}

/// The measured accuracy behind the time-step warning (`restitution_error_bound`): the worst
/// restitution error over 16 contact onsets of a head-on collision, at 8 .. 100 steps per
/// collision and e = 1 .. 0.1, for every integrator (linear law; Hertz for the default). The
/// bound must hold at every point where the error exceeds 1e-3 and, for the default
/// integrator, be at most 2.5 times the measured error there (not vacuous); the shipped scenes'
/// steps (chute t_c/20 at e = 0.88, hopper t_c/17.1 at e = 0.861, free cooling t_c/49.8 at
/// e = 1) must be within the warning's tolerance, measured and bounded. Table: accuracy.txt.
fn accuracy(dir: &Path) -> anyhow::Result<Vec<Check>> {
    use crate::stability::{AccuracyLaw, worst_restitution_error};
    use mercury::core::{RESTITUTION_TOLERANCE, restitution_error_bound};
    let g = "stability_accuracy";
    let steps = [8.0, 10.0, 12.0, 15.0, 17.0, 20.0, 25.0, 30.0, 40.0, 50.0, 100.0];
    let restitutions = [1.0, 0.88, 0.5, 0.3, 0.1];
    let runs = [
        (AccuracyLaw::Linear, Integrator::VelocityVerlet, "linear"),
        (AccuracyLaw::Hertz, Integrator::VelocityVerlet, "Hertz"),
        (AccuracyLaw::Linear, Integrator::VelocityVerletHalfStep, "linear"),
        (AccuracyLaw::Linear, Integrator::SymplecticEuler, "linear"),
        (AccuracyLaw::Linear, Integrator::ForestRuth, "linear"),
    ];
    let mut table = String::from("# law integrator e steps_per_collision worst_error bound\n");
    let mut checks = Vec::new();
    for (law, integ, name) in runs {
        let (mut over, mut loose) = (0.0f64, 0.0f64);
        for e in restitutions {
            for n in steps {
                // Off the integers: the collision lasts a non-whole number of steps.
                let n = n + 0.13;
                let w = worst_restitution_error(law, e, n, integ, 16)?;
                let b = restitution_error_bound(integ, name, e, n).unwrap_or(f64::NAN);
                table += &format!("{name} {} {e} {n} {w:.4e} {b:.4e}\n", integ.option_name());
                if w >= 1e-3 || w.is_nan() {
                    // NaN-safe: a NaN error or bound counts as a violation.
                    let ratio = w / b;
                    over = if ratio.is_nan() || over.is_nan() { f64::NAN } else { over.max(ratio) };
                    let slack = b / w;
                    loose = if slack.is_nan() || loose.is_nan() { f64::NAN } else { loose.max(slack) };
                }
            }
        }
        let what = format!("{name}, {}", integ.option_name());
        checks.push(Check::at_most(g, format!("{what}: worst error / bound (error >= 1e-3)"), over, 1.0, ""));
        if integ == Integrator::VelocityVerlet {
            checks.push(Check::at_most(g, format!("{what}: bound / worst error (not vacuous)"), loose, 2.5, ""));
        }
    }
    for (scene, e, n) in [("chute", 0.88, 20.0), ("hopper", 0.861, 17.1), ("free_cooling", 1.0, 49.8)] {
        let w = worst_restitution_error(AccuracyLaw::Linear, e, n, Integrator::VelocityVerlet, 16)?;
        let b = restitution_error_bound(Integrator::VelocityVerlet, "linear", e, n).unwrap_or(f64::NAN);
        table += &format!("# {scene}: e = {e}, t_c/dt = {n}: worst error {w:.4e}, bound {b:.4e}\n");
        checks.push(Check::at_most(
            g,
            format!("{scene} (e = {e}, t_c/{n}): worst error"),
            w,
            RESTITUTION_TOLERANCE,
            "",
        ));
        checks.push(Check::at_most(g, format!("{scene}: bound (no warning)"), b, RESTITUTION_TOLERANCE, ""));
    }
    std::fs::write(dir.join("accuracy.txt"), &table)?;
    Ok(checks)
}
