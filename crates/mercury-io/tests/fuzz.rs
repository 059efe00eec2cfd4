//! Fuzzing the readers: mutated valid restart, `.data` and `.ene` files (byte flips,
//! truncation, token swaps, huge, negative, NaN and infinite numbers, lines dropped or
//! repeated) must give `Ok` or a typed error, never a panic.
//!
//! `MERCURY_FUZZ_CASES=N` sets the number of cases per property (default 200, so the
//! self-test stays fast; `MERCURY_FUZZ_CASES=100000 cargo test --release -p mercury-io --test
//! fuzz` is the long run).

use std::path::Path;

use glam::{DQuat, DVec3};
use mercury_core::contact::Species;
use mercury_core::geometry::Wall;
use mercury_core::{Dimension, NoHooks, NoOutput, Particle, Simulation};
use mercury_io::formats::{write_data_record, write_ene_header, write_ene_record};
use mercury_io::{FileLengths, OutputSettings, parse_data, parse_ene, parse_restart, write_restart_with_lengths};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("MERCURY_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(200)
}

/// A 3D scene with friction (history in the restart), a wall and contacts.
fn scene_3d() -> Simulation {
    let mut sim = Simulation::new("fuzz3d");
    sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01)).unwrap();
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    sim.set_time_step(1e-6).unwrap();
    sim.set_time_max(2e-5).unwrap();
    sim.add_species(
        Species::linear(2500.0, 1e3, 0.01)
            .unwrap()
            .with_sliding_friction(mercury_core::contact::Friction {
                stiffness: 500.0,
                dissipation: 0.0,
                coefficient: 0.5,
            })
            .unwrap(),
    );
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0).unwrap()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.00099), 0.001).with_velocity(DVec3::new(0.1, 0.0, -0.2)))
        .unwrap();
    let mut p = Particle::new(DVec3::new(0.00199, 0.0, 0.001), 0.001).with_xi(7.0);
    p.orientation = DQuat::from_rotation_z(0.3);
    p.angular_velocity = DVec3::new(0.0, 0.0, 2.0);
    sim.add_particle(p).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    sim
}

/// A periodic 2D scene with contacts through the periodic images.
fn scene_2d() -> Simulation {
    let mut sim = Simulation::new("fuzz2d");
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::ZERO, DVec3::new(0.01, 0.01, 0.0)).unwrap();
    sim.set_periodic([true, true, false]).unwrap();
    sim.set_time_step(1e-5).unwrap();
    sim.set_time_max(1e-4).unwrap();
    sim.add_species(Species::linear(1000.0, 100.0, 0.01).unwrap());
    for k in 0..4 {
        let x = DVec3::new(0.0011 + 0.0019 * k as f64, 0.0011 * (k % 2) as f64 + 0.0001, 0.0);
        sim.add_particle(Particle::new(x, 0.001).with_velocity(DVec3::new(-0.01, 0.02, 0.0))).unwrap();
    }
    sim.add_particle(Particle::new(DVec3::new(0.0095, 0.005, 0.0), 0.001)).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    sim
}

struct Samples {
    restarts: Vec<String>,
    data: Vec<String>,
    ene: Vec<String>,
}

fn samples() -> &'static Samples {
    static S: std::sync::OnceLock<Samples> = std::sync::OnceLock::new();
    S.get_or_init(make_samples)
}

fn make_samples() -> Samples {
    let mut s = Samples { restarts: Vec::new(), data: Vec::new(), ene: Vec::new() };
    for sim in [scene_3d(), scene_2d()] {
        let lengths = FileLengths { data: 1234, fstat: 0, ene: 567, others: vec![("mbin".into(), 89)] };
        s.restarts.push(write_restart_with_lengths(&sim, &OutputSettings::every(7), Some(lengths)));
        let mut d = String::new();
        write_data_record(&mut d, &sim);
        write_data_record(&mut d, &sim);
        s.data.push(d);
        let mut e = String::new();
        write_ene_header(&mut e);
        write_ene_record(&mut e, &sim);
        write_ene_record(&mut e, &sim);
        s.ene.push(e);
    }
    s
}

/// Replacement tokens: numbers out of every range and non-numbers.
const SPECIAL: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e999",
    "-1e308",
    "-1",
    "0",
    "-0",
    "1e-320",
    "18446744073709551615",
    "18446744073709551616",
    "4294967296",
    "99999999999999",
    "2",
    "3",
    "x",
    "",
    "ONE_FILE",
    "BaseParticle",
    "{}",
    "{\"state\":1}",
];

#[derive(Debug, Clone)]
enum Mutation {
    FlipByte(usize, u8),
    Truncate(usize),
    SwapTokens(usize, usize),
    ReplaceToken(usize, usize),
    DropLine(usize),
    RepeatLine(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::FlipByte(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::SwapTokens(i, j)),
        (any::<usize>(), 0..SPECIAL.len()).prop_map(|(i, k)| Mutation::ReplaceToken(i, k)),
        any::<usize>().prop_map(Mutation::DropLine),
        any::<usize>().prop_map(Mutation::RepeatLine),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let tokens = || -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        let mut start = None;
        for (i, c) in text.char_indices() {
            match (c.is_whitespace(), start) {
                (true, Some(s)) => {
                    v.push((s, i));
                    start = None;
                }
                (false, None) => start = Some(i),
                _ => {}
            }
        }
        if let Some(s) = start {
            v.push((s, text.len()));
        }
        v
    };
    match *m {
        Mutation::FlipByte(i, b) => {
            let mut bytes = text.as_bytes().to_vec();
            if !bytes.is_empty() {
                let i = i % bytes.len();
                bytes[i] = b;
            }
            String::from_utf8_lossy(&bytes).into_owned()
        }
        Mutation::Truncate(i) => {
            let mut i = i % (text.len() + 1);
            while !text.is_char_boundary(i) {
                i -= 1;
            }
            text[..i].to_string()
        }
        Mutation::SwapTokens(a, b) => {
            let t = tokens();
            if t.len() < 2 {
                return text.to_string();
            }
            let (mut a, mut b) = (t[a % t.len()], t[b % t.len()]);
            if a.0 > b.0 {
                std::mem::swap(&mut a, &mut b);
            }
            if a == b {
                return text.to_string();
            }
            format!("{}{}{}{}{}", &text[..a.0], &text[b.0..b.1], &text[a.1..b.0], &text[a.0..a.1], &text[b.1..])
        }
        Mutation::ReplaceToken(i, k) => {
            let t = tokens();
            if t.is_empty() {
                return text.to_string();
            }
            let (s, e) = t[i % t.len()];
            format!("{}{}{}", &text[..s], SPECIAL[k], &text[e..])
        }
        Mutation::DropLine(i) | Mutation::RepeatLine(i) => {
            let lines: Vec<&str> = text.lines().collect();
            if lines.is_empty() {
                return text.to_string();
            }
            let i = i % lines.len();
            let mut out = String::new();
            for (k, l) in lines.iter().enumerate() {
                let times = match (m, k == i) {
                    (Mutation::DropLine(_), true) => 0,
                    (_, true) => 2,
                    _ => 1,
                };
                for _ in 0..times {
                    out.push_str(l);
                    out.push('\n');
                }
            }
            out
        }
    }
}

fn mutate(text: &str, ms: &[Mutation]) -> String {
    ms.iter().fold(text.to_string(), |t, m| apply(&t, m))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_restart_files_never_panic(which in 0usize..2, ms in prop::collection::vec(mutation(), 1..4)) {
        let s = samples();
        let text = mutate(&s.restarts[which], &ms);
        if let Ok(trace) = std::env::var("MERCURY_FUZZ_TRACE") {
            std::fs::write(trace, &text).unwrap();
        }
        // Ok or a typed error; a state that parses is not run here (a stored force of 1e19
        // is valid input whose first step blows up: the run-time checks' business).
        let _ = parse_restart(Path::new("fuzz.restart"), &text);
    }

    #[test]
    fn mutated_data_and_ene_files_never_panic(which in 0usize..2, ms in prop::collection::vec(mutation(), 1..4)) {
        let s = samples();
        let _ = parse_data(Path::new("fuzz.data"), &mutate(&s.data[which], &ms));
        let _ = parse_ene(Path::new("fuzz.ene"), &mutate(&s.ene[which], &ms));
    }
}

#[test]
fn mutations_change_the_text() {
    let s = samples();
    let text = &s.restarts[0];
    assert_ne!(&apply(text, &Mutation::ReplaceToken(3, 0)), text);
    assert_ne!(&apply(text, &Mutation::Truncate(100)), text);
    assert!(parse_restart(Path::new("a.restart"), text).is_ok(), "the unmutated sample parses");
    assert!(parse_restart(Path::new("a.restart"), &apply(text, &Mutation::Truncate(100))).is_err());
}
