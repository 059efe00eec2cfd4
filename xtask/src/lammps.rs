//! LAMMPS as a peer: running the installed `lmp` (Debian's 20220106 build has the GRANULAR
//! package, `pair_style granular` and `fix wall/gran granular`) on the inputs committed in
//! `xtask/lammps/`, and reading back what they print.
//!
//! Used by `cargo xtask peers chung-ooi` (Chung & Ooi's tests 5, 6 and 8 through each of
//! LAMMPS' Mindlin variants) and by `cargo xtask chart` (LAMMPS' collisions beside mercury's
//! integrators). Neither is part of `cargo xtask fulltest`; where `lmp` is missing they say
//! so (the chart skips LAMMPS with a note, `peers` fails with the install command).
//!
//! The inputs print their results as lines `RESULT step ...` (and `TRACE step ...`, one per
//! step, for the collision's contact time); LAMMPS' `Loop time of T on 1 procs` gives the
//! wall time of each run's time loop.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};

use crate::util::{target_dir, workspace_root};

/// The tangential variants of `pair granular`'s Mindlin family that `peers chung-ooi` runs
/// (LAMMPS' names; the issue's `mindlin/rescale` is spelt `mindlin_rescale` there).
pub const MINDLIN_VARIANTS: [&str; 4] = ["mindlin", "mindlin_rescale", "mindlin/force", "mindlin_rescale/force"];

/// The `lmp` binary: `$MERCURY_LMP`, or `lmp` on the `PATH`; `None` if neither runs.
pub fn binary() -> Option<PathBuf> {
    let candidate = std::env::var_os("MERCURY_LMP").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("lmp"));
    let ok = Command::new(&candidate).arg("-h").output().is_ok_and(|o| o.status.success());
    ok.then_some(candidate)
}

/// The message for a missing `lmp`.
pub const MISSING: &str =
    "LAMMPS (`lmp`) is not installed: `apt-get update && apt-get install -y lammps` (or set MERCURY_LMP)";

/// The version line of `lmp -h` (e.g. "Large-scale Atomic/Molecular Massively Parallel
/// Simulator - 7 Jan 2022"), or "unknown".
pub fn version(lmp: &Path) -> String {
    Command::new(lmp)
        .arg("-h")
        .output()
        .ok()
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout).lines().find(|l| l.contains("Large-scale")).map(|l| l.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// A committed input, `xtask/lammps/NAME`.
pub fn input(name: &str) -> PathBuf {
    workspace_root().join("xtask").join("lammps").join(name)
}

/// What one `lmp` run printed.
#[derive(Debug, Clone, Default)]
pub struct LmpRun {
    /// The numbers of every `RESULT` line, step first.
    pub results: Vec<Vec<f64>>,
    /// The numbers of every `TRACE` line, step first.
    pub traces: Vec<Vec<f64>>,
    /// The wall time of each `run` command's time loop (LAMMPS' "Loop time"), seconds.
    pub loop_seconds: Vec<f64>,
}

impl LmpRun {
    /// The `RESULT` lines printed at step `step` (the end of each run), without the step.
    pub fn results_at(&self, step: f64) -> Vec<Vec<f64>> {
        self.results.iter().filter(|r| r.first() == Some(&step)).map(|r| r[1..].to_vec()).collect()
    }
}

fn numbers(line: &str) -> anyhow::Result<Vec<f64>> {
    line.split_whitespace()
        .skip(1)
        .map(|t| t.parse::<f64>().with_context(|| format!("LAMMPS printed a non-number '{t}' in: {line}")))
        .collect()
}

/// Runs `lmp -in INPUT` with the variables `vars` (`-var NAME VALUE...`; several values make
/// an index variable) in `target/lammps/`, and parses its output. A LAMMPS error fails with
/// LAMMPS' message.
pub fn run(lmp: &Path, input_name: &str, vars: &[(&str, Vec<String>)]) -> anyhow::Result<LmpRun> {
    let dir = target_dir().join("lammps");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut cmd = Command::new(lmp);
    cmd.current_dir(&dir).arg("-nocite").arg("-log").arg("none").arg("-in").arg(input(input_name));
    for (name, values) in vars {
        cmd.arg("-var").arg(name);
        for v in values {
            if v.starts_with('-') && values.len() > 1 {
                bail!("LAMMPS index variable {name}: value {v} would be read as an option (give it without the sign)");
            }
            cmd.arg(v);
        }
    }
    let out = cmd.output().with_context(|| format!("running {}", lmp.display()))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if let Some(err) =
        stdout.lines().chain(String::from_utf8_lossy(&out.stderr).lines()).find(|l| l.starts_with("ERROR"))
    {
        bail!("LAMMPS on {input_name}: {err}");
    }
    if !out.status.success() {
        bail!("LAMMPS on {input_name} exited with {}: {}", out.status, crate::util::tail(&stdout, 5));
    }
    let mut run = LmpRun::default();
    for line in stdout.lines() {
        if line.starts_with("RESULT ") {
            run.results.push(numbers(line)?);
        } else if line.starts_with("TRACE ") {
            run.traces.push(numbers(line)?);
        } else if let Some(rest) = line.strip_prefix("Loop time of ") {
            let t = rest.split_whitespace().next().unwrap_or("");
            run.loop_seconds.push(t.parse().with_context(|| format!("LAMMPS loop time '{line}'"))?);
        }
    }
    Ok(run)
}

/// Whether the installed LAMMPS accepts tangential model `variant` in `fix wall/gran
/// granular` (one short impact; "tangential model not recognized" means no).
pub fn accepts_tangential(lmp: &Path, variant: &str) -> anyhow::Result<bool> {
    let v = |x: &str| vec![x.to_string()];
    let vars = [
        ("R", v("0.1")),
        ("rho", v("2700")),
        ("kn", v("1e11")),
        ("damp", v("0")),
        ("dmodel", v("velocity")),
        ("kt", v("1e11")),
        ("xgt", v("0")),
        ("mu", v("0.4")),
        ("tmodel", v(variant)),
        ("dt", v("1e-6")),
        ("nsteps", v("2")),
        ("onset", v("1")),
        ("vx", v("0")),
        ("vn", v("0.2")),
        ("wy", v("1")),
    ];
    match run(lmp, "impact_wall.in", &vars) {
        Ok(_) => Ok(true),
        Err(e) if format!("{e}").contains("tangential model not recognized") => Ok(false),
        Err(e) => Err(e),
    }
}

/// LAMMPS' `damping tsuji` turns the coefficient it is given, `c`, into the dashpot factor
/// `alpha(c) = 1.2728 - 4.2783 c + 11.087 c^2 - 22.348 c^3 + 27.467 c^4 - 18.022 c^5 +
/// 4.8218 c^6` of `F = -alpha sqrt(m* k_n) v_n` (pair_granular.cpp, `coeff`), which is
/// mercury's Hertz dashpot with `d = alpha`. Returns the `c` in [0, 1] with `alpha(c) = d`
/// (bisection; alpha falls from 1.2728 at 0 to 3e-4 at 1).
pub fn tsuji_coefficient(d: f64) -> anyhow::Result<f64> {
    let alpha = |c: f64| {
        1.2728 - 4.2783 * c + 11.087 * c * c - 22.348 * c.powi(3) + 27.467 * c.powi(4) - 18.022 * c.powi(5)
            + 4.8218 * c.powi(6)
    };
    if !(alpha(1.0)..=alpha(0.0)).contains(&d) {
        bail!(
            "Hertz dissipation {d} is outside what LAMMPS' damping tsuji can express ({} .. {})",
            alpha(1.0),
            alpha(0.0)
        );
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if alpha(mid) > d {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// A number as LAMMPS reads it back exactly (Rust's shortest round-trip form).
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tsuji_inverse() {
        for d in [0.01, 0.4818, 0.5708, 1.2] {
            let c = tsuji_coefficient(d).unwrap();
            let a = 1.2728 - 4.2783 * c + 11.087 * c * c - 22.348 * c.powi(3) + 27.467 * c.powi(4) - 18.022 * c.powi(5)
                + 4.8218 * c.powi(6);
            assert!((a - d).abs() < 1e-12, "{d}: {a}");
        }
        assert!(tsuji_coefficient(2.0).is_err());
        assert_eq!(num(0.1), "1e-1");
    }
}
