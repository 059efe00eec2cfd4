//! Fuzzing the scene parser and builder with mutated valid scene files: whatever the bytes,
//! `parse_scene` + `build` return a scene or an error naming the file; they never panic.
//!
//! `MERCURY_SCENE_FUZZ_CASES=100000 cargo test --release -p mercury-io --test scene_fuzz`
//! runs 1e5 cases (default 300).

use std::path::Path;

use mercury_io::{IoError, parse_scene};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// Valid scenes: the shipped examples plus one using every table.
fn bases() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut v: Vec<String> = [
        "free_fall",
        "free_fall_fixed_particle",
        "elastic_collision",
        "free_cooling",
        "chute",
        "hopper",
        "hourglass",
        "hourglass_3d",
    ]
    .iter()
    .map(|n| std::fs::read_to_string(root.join(format!("{n}.toml"))).unwrap())
    .collect();
    v.push(EVERYTHING.to_string());
    v
}

/// A scene with every kind of table (small: builds in well under a millisecond).
pub const EVERYTHING: &str = r#"
name = "everything"
dimension = 3
gravity = [0, 0, -9.81]
time_step = 1e-5
tmax = 0.01
integrator = "velocity-verlet-half-step"
seed = 7

[domain]
min = [-0.05, -0.05, 0]
max = [0.05, 0.05, 0.1]
periodic = ["x"]

[[species]]
name = "glass"
density = 2500
normal = { law = "linear", collision_time = 1e-3, restitution = 0.8, radius = 0.004 }
friction = { law = "sliding", stiffness = 1e3, dissipation = 0.1, coefficient = 0.5, static_coefficient = 0.6 }
rolling = { stiffness = 1e3, coefficient = 0.1 }
torsion = { dissipation = 0.01, coefficient = 0.1 }

[[species]]
name = "rubber"
density = 1200
normal = { law = "hertz", youngs_modulus = 1e7, poisson_ratio = 0.4, restitution = 0.9 }
friction = { law = "mindlin", coefficient = 0.4 }

[[species]]
name = "clay"
density = 1800
normal = { law = "linear-plastic", loading_stiffness = 1e3, unloading_stiffness = 5e3, cohesion_stiffness = 100, max_penetration = 0.05 }
adhesion = { law = "reversible", max_force = 1e-3, stiffness = 10 }

# Laws of different kinds do not mix: each such pair gets its own law.
[[pair]]
species = ["glass", "rubber"]
normal = { law = "linear", stiffness = 1e3 }
friction = { law = "none" }

[[pair]]
species = ["glass", "clay"]
normal = { law = "linear", collision_time = 1e-3, restitution = 0.5, radius = 0.003 }
friction = { law = "viscous", dissipation = 0.1, coefficient = 0.3 }

[[pair]]
species = ["clay", "rubber"]
normal = { law = "walton-braun", loading_stiffness = 1e3, unloading_stiffness = 2e3, max_penetration = 0.1 }
adhesion = { law = "jkr", surface_energy = 0.1, reach = 1e-4 }

[[wall]]
kind = "infinite"
normal = [0, 0, -1]
position = 0
species = "glass"

[[wall]]
kind = "cylinder"
origin = [0, 0, 0]
axis = [0, 0, 1]
radius = 0.045
motion = { kind = "oscillation", amplitude = [0, 0, 0.001], angular_frequency = 30 }

[[wall]]
kind = "cuboid"
min = [-0.01, -0.01, 0.02]
max = [0.01, 0.01, 0.03]
active_until = 0.005

[[wall]]
kind = "funnel"
origin = [0, 0, 0.05]
axis = [0, 0, 1]
outlet = [0.01, 0]
rim = [0.04, 0.03]
angular_velocity = [0, 0, 1]

[[particle]]
position = [0, 0, 0.09]
radius = 0.004
species = "rubber"
velocity = [0, 0, -1]
angular_velocity = [1, 0, 0]
xi = 3

[[lattice]]
min = [-0.02, -0.02, 0.035]
max = [0.02, 0.02, 0.045]
counts = [3, 3, 1]
radius = 0.003
species = "clay"
random_velocity = 0.1
seed = 3
subtract_mean_velocity = true

[[random_fill]]
min = [-0.03, -0.03, 0.06]
max = [0.03, 0.03, 0.085]
count = 20
radius_min = 0.002
radius_max = 0.003
seed = 11

[[species_change]]
time = 0.005
species = "glass"
dissipation = 0.01

[output]
save_count = 10
files = ["data", "ene"]
ene_save_count = 5
vtk = true
vtk_format = "binary"
"#;

/// Pieces a mutation may insert: TOML syntax, odd numbers, known keys and names.
const TOKENS: &[&str] = &[
    "=",
    "[",
    "]",
    "{",
    "}",
    ",",
    "\"",
    "'",
    ".",
    "#",
    "\n",
    " ",
    "-",
    "0",
    "1",
    "2",
    "-1",
    "0.0",
    "-0.0",
    "1e-300",
    "1e300",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "true",
    "false",
    "\"x\"",
    "[[wall]]",
    "[[particle]]",
    "[[species]]",
    "[domain]",
    "[output]",
    "kind",
    "law",
    "species",
    "radius",
    "normal",
    "position",
    "counts",
    "min",
    "max",
    "density",
    "stiffness",
    "restitution",
    "periodic",
    "\"linear\"",
    "\"hertz\"",
    "\"z\"",
    "[0, 0]",
    "[1, 2, 3, 4]",
    "{ }",
    "18446744073709551616",
    "\u{e9}",
    "\u{0}",
];

#[derive(Debug, Clone)]
enum Mutation {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    ReplaceNumber { nth: usize, token: usize },
    DuplicateLine { nth: usize },
    DropLine { nth: usize },
    SwapLines { a: usize, b: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..12).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, token)| Mutation::Insert { at, token }),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(nth, token)| Mutation::ReplaceNumber { nth, token }),
        any::<usize>().prop_map(|nth| Mutation::DuplicateLine { nth }),
        any::<usize>().prop_map(|nth| Mutation::DropLine { nth }),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines { a, b }),
    ]
}

fn floor_char(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &mut String, m: &Mutation) {
    if text.is_empty() {
        return;
    }
    match *m {
        Mutation::Delete { at, len } => {
            let a = floor_char(text, at % text.len());
            let b = floor_char(text, a + len);
            text.replace_range(a..b, "");
        }
        Mutation::Insert { at, token } => {
            let a = floor_char(text, at % (text.len() + 1));
            text.insert_str(a, TOKENS[token]);
        }
        Mutation::ReplaceNumber { nth, token } => {
            // The nth maximal run of digits (with sign, dot and exponent).
            let bytes = text.as_bytes();
            let mut runs = Vec::new();
            let mut i = 0;
            while i < bytes.len() {
                if bytes[i].is_ascii_digit() {
                    let s = i;
                    while i < bytes.len() && (bytes[i].is_ascii_digit() || b".eE-+".contains(&bytes[i])) {
                        i += 1;
                    }
                    runs.push(s..i);
                } else {
                    i += 1;
                }
            }
            if !runs.is_empty() {
                let r = runs[nth % runs.len()].clone();
                text.replace_range(r, TOKENS[token]);
            }
        }
        Mutation::DuplicateLine { nth } | Mutation::DropLine { nth } => {
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            if lines.is_empty() {
                return;
            }
            let k = nth % lines.len();
            if matches!(m, Mutation::DuplicateLine { .. }) {
                let l = lines[k].clone();
                lines.insert(k, l);
            } else {
                lines.remove(k);
            }
            *text = lines.join("\n");
        }
        Mutation::SwapLines { a, b } => {
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            if lines.is_empty() {
                return;
            }
            let n = lines.len();
            lines.swap(a % n, b % n);
            *text = lines.join("\n");
        }
    }
}

fn cases() -> u32 {
    std::env::var("MERCURY_SCENE_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(300)
}

#[test]
fn mutated_scene_files_never_panic_and_errors_name_the_file() {
    let bases = bases();
    let n = cases();
    let mut runner = TestRunner::new(Config { cases: n, failure_persistence: None, ..Config::default() });
    let path = Path::new("fuzz.toml");
    let start = std::time::Instant::now();
    let counts = std::cell::Cell::new((0u64, 0u64, 0u64));
    let strategy = (0..bases.len(), proptest::collection::vec(mutation(), 1..4));
    runner
        .run(&strategy, |(base, muts)| {
            let mut text = bases[base].clone();
            for m in &muts {
                apply(&mut text, m);
            }
            let (mut built, mut parse_err, mut build_err) = counts.get();
            match parse_scene(&text, path) {
                Err(e) => {
                    parse_err += 1;
                    prop_assert!(matches!(e, IoError::Format { .. }), "{e}");
                    prop_assert!(e.to_string().starts_with("fuzz.toml:"), "{e}");
                }
                Ok(scene) => match scene.build() {
                    Ok(_) => built += 1,
                    Err(e) => {
                        build_err += 1;
                        prop_assert!(matches!(e, IoError::Format { .. }), "{e}");
                        prop_assert!(e.to_string().starts_with("fuzz.toml:"), "{e}");
                    }
                },
            }
            counts.set((built, parse_err, build_err));
            Ok(())
        })
        .unwrap();
    let (built, parse_err, build_err) = counts.get();
    println!(
        "scene fuzz: {n} cases in {:.1} s: {built} built, {parse_err} parse errors, {build_err} build errors",
        start.elapsed().as_secs_f64()
    );
    // The mutations must exercise both the parser's and the builder's error paths.
    assert!(parse_err > 0 && built + build_err > 0, "{built} {parse_err} {build_err}");
}

#[test]
fn every_base_scene_builds() {
    for (i, b) in bases().iter().enumerate() {
        let scene = parse_scene(b, Path::new("base.toml")).unwrap_or_else(|e| panic!("base {i}: {e}"));
        scene.build().unwrap_or_else(|e| panic!("base {i}: {e}"));
    }
}
