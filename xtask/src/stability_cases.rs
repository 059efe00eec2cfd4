//! Fulltest cases of the time-step analysis: the refusal of a too-large time step, `--dt
//! auto`, blow-up detection, the measured stability limits against the closed forms and the
//! reported model reduction.

use std::path::Path;
use std::process::Command;

use mercury::core::{Integrator, STABILITY_SAFETY, SolveError};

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
    ]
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
        Check::at_most(
            g,
            "limit in message vs 0.8 x 0.636 x t_c (rel.)",
            ((limit - expected) / expected).abs(),
            1e-9,
            "",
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
        Check::at_most(g, "dt auto vs t_c/50 (rel.)", ((dt - DRIVER_TC / 50.0) / (DRIVER_TC / 50.0)).abs(), 1e-9, ""),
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
    for integrator in [Integrator::VelocityVerlet, Integrator::SymplecticEuler, Integrator::ForestRuth] {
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
