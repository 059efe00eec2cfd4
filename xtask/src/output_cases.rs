//! "No outputs that were not asked for": every driver and every example scene, run briefly
//! (a few steps) with all its files switched off (`--files none`), writes nothing into its
//! output folder, and run with its defaults writes exactly the files the README's output
//! table documents for it.

use std::path::Path;

use crate::cases::Case;
use crate::report::Check;
use crate::util::{run_binary, workspace_root};

/// The output-selection cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case { name: "outputs_off", gold: false, long: false, run: outputs_off },
        Case { name: "outputs_default", gold: false, long: false, run: outputs_default },
    ]
}

/// A driver and the arguments that keep its run to a few steps.
struct Run {
    bin: &'static str,
    args: &'static [&'static str],
    /// The files a default run writes (README, "Which files a run writes").
    default_files: &'static [&'static str],
}

const DRIVERS: &[Run] = &[
    Run {
        bin: "free_fall",
        args: &["--tmax", "0.002"],
        default_files: &["free_fall.data", "free_fall.fstat", "free_fall.ene", "free_fall.restart"],
    },
    Run {
        bin: "free_fall_fixed_particle",
        args: &["--tmax", "0.002"],
        default_files: &[
            "free_fall_fixed_particle.data",
            "free_fall_fixed_particle.fstat",
            "free_fall_fixed_particle.ene",
            "free_fall_fixed_particle.restart",
        ],
    },
    Run {
        bin: "elastic_collision",
        args: &["--tmax", "1e-5"],
        default_files: &[
            "elastic_collision.data",
            "elastic_collision.fstat",
            "elastic_collision.ene",
            "elastic_collision.restart",
        ],
    },
    Run {
        bin: "free_cooling",
        args: &["--tmax", "0.01", "--particles", "100"],
        default_files: &["free_cooling_2d.data", "free_cooling_2d.ene", "free_cooling_2d.restart"],
    },
    Run {
        bin: "chute",
        // --average-from 0: the profile takes samples, so the default run writes it.
        args: &["--tmax", "0.02", "--average-from", "0", "--sample-interval", "0.01"],
        default_files: &["chute.data", "chute.ene", "chute.restart", "chute.profile"],
    },
    Run {
        bin: "hourglass",
        args: &["--tmax", "0.001"],
        default_files: &["hourglass_2d.data", "hourglass_2d.fstat", "hourglass_2d.ene", "hourglass_2d.restart"],
    },
    Run {
        bin: "hopper",
        args: &["--tmax", "0.01", "--particles", "200"],
        default_files: &["hopper.data", "hopper.ene", "hopper.restart", "hopper.discharge"],
    },
];

/// Example scenes and what their `[output]` (and `[profile]`, `discharge`) write.
const SCENES: &[(&str, &[&str], &[&str])] = &[
    ("free_fall", &["--tmax", "0.002"], &["free_fall.data", "free_fall.fstat", "free_fall.ene", "free_fall.restart"]),
    ("free_cooling", &["--tmax", "0.01"], &["free_cooling_2d.data", "free_cooling_2d.ene", "free_cooling_2d.restart"]),
    ("chute", &["--tmax", "0.02"], &["chute.data", "chute.ene", "chute.restart"]),
    ("hopper", &["--tmax", "0.01"], &["hopper.data", "hopper.ene", "hopper.restart", "hopper.discharge"]),
    (
        "hourglass",
        &["--tmax", "0.001"],
        &["hourglass_2d.data", "hourglass_2d.fstat", "hourglass_2d.ene", "hourglass_2d.restart"],
    ),
];

/// The names of the files in `dir`, sorted (hidden files included: nothing may be left).
fn listing(dir: &Path) -> anyhow::Result<Vec<String>> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        names.push(entry?.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    Ok(names)
}

fn show(names: &[String]) -> String {
    if names.is_empty() { "no files".into() } else { names.join(" ") }
}

/// One check: the folder holds exactly `expected`.
fn exactly(group: &str, what: &str, dir: &Path, expected: &[&str]) -> anyhow::Result<Check> {
    let found = listing(dir)?;
    let mut want: Vec<String> = expected.iter().map(|s| s.to_string()).collect();
    want.sort();
    let (measured, reference) = (show(&found), show(&want));
    Ok(Check::new(group, what, measured, reference, found == want))
}

fn run_into(bin: &str, dir: &Path, pre: &[&str], args: &[&str], files: Option<&str>) -> anyhow::Result<()> {
    let mut all: Vec<&str> = pre.to_vec();
    all.extend_from_slice(&["--quiet", "--out", "."]);
    all.extend_from_slice(args);
    if let Some(f) = files {
        all.extend_from_slice(&["--files", f]);
    }
    run_binary(bin, &all, dir)?;
    Ok(())
}

/// `--files none`: an empty output folder, for every driver and example scene.
fn outputs_off(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "outputs_off";
    let mut checks = Vec::new();
    for r in DRIVERS {
        let d = dir.join(r.bin);
        run_into(r.bin, &d, &[], r.args, Some("none"))?;
        checks.push(exactly(g, &format!("{} --files none writes", r.bin), &d, &[])?);
    }
    for (scene, args, _) in SCENES {
        let d = dir.join(format!("scene_{scene}"));
        let path = workspace_root().join("examples").join(format!("{scene}.toml"));
        let path = path.to_string_lossy().into_owned();
        run_into("mercury", &d, &["run", &path], args, Some("none"))?;
        checks.push(exactly(g, &format!("mercury run {scene}.toml --files none writes"), &d, &[])?);
    }
    Ok(checks)
}

/// Default runs write the documented files, no more, no fewer.
fn outputs_default(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "outputs_default";
    let mut checks = Vec::new();
    for r in DRIVERS {
        let d = dir.join(r.bin);
        run_into(r.bin, &d, &[], r.args, None)?;
        checks.push(exactly(g, &format!("{} writes", r.bin), &d, r.default_files)?);
    }
    for (scene, args, files) in SCENES {
        let d = dir.join(format!("scene_{scene}"));
        let path = workspace_root().join("examples").join(format!("{scene}.toml"));
        let path = path.to_string_lossy().into_owned();
        run_into("mercury", &d, &["run", &path], args, None)?;
        checks.push(exactly(g, &format!("mercury run {scene}.toml writes"), &d, files)?);
    }
    Ok(checks)
}
