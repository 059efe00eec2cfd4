//! Cost of one `PairLaw::compute` call per law composition (not a timed test):
//! `cargo run --release -p mercury-contact --example law_cost`.
//!
//! Each law is evaluated on the same 4096 contact states (overlaps, normals and velocities of a
//! dense bed), in a loop the optimiser cannot remove; the time per call is the median of 15
//! repetitions.

use std::hint::black_box;
use std::time::Instant;

use glam::DVec3;
use mercury_contact::{ContactHistory, ContactInput, PairLaw, Species};

fn inputs() -> Vec<ContactInput> {
    // A deterministic pseudo-random sequence (no dependency needed).
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..4096)
        .map(|_| {
            let n = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let v = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 0.2;
            let v_n = v.dot(n);
            let overlap = 1e-5 * (next() - 0.05);
            let w = DVec3::new(next(), next(), next()) * 10.0;
            ContactInput {
                overlap,
                normal: n,
                normal_velocity: v_n,
                tangential_velocity: v - n * v_n,
                angular_velocity: w,
                spring_velocity: v - n * v_n,
                spring_angular_velocity: w,
                radius: 5e-4,
                mass: 5e-6,
                dt: 1e-6,
                window: true,
            }
        })
        .collect()
}

fn time_law(name: &str, law: PairLaw, inputs: &[ContactInput]) {
    let mut hist = vec![ContactHistory::default(); inputs.len()];
    let mut samples = Vec::new();
    for _ in 0..15 {
        let start = Instant::now();
        let reps = 200;
        let mut acc = 0.0;
        for _ in 0..reps {
            for (inp, h) in inputs.iter().zip(hist.iter_mut()) {
                let out = black_box(&law).compute(black_box(inp), h);
                acc += out.normal_force + out.tangential_force.x + out.torque.y;
            }
        }
        black_box(acc);
        samples.push(start.elapsed().as_secs_f64() / (reps * inputs.len()) as f64 * 1e9);
    }
    samples.sort_by(f64::total_cmp);
    println!("| {name} | {:.2} ns |", samples[samples.len() / 2]);
}

fn main() {
    let inputs = inputs();
    let lin = Species::linear(2000.0, 1e3, 0.01).unwrap();
    let hertz = Species::hertz(2000.0, 1e8, 0.3, 0.8).unwrap();
    println!("| law | time per compute |");
    println!("|---|---|");
    time_law("linear, frictionless", lin.pair_law(), &inputs);
    time_law(
        "linear + sliding friction",
        lin.clone()
            .with_sliding_friction(mercury_contact::Friction { stiffness: 300.0, dissipation: 0.01, coefficient: 0.5 })
            .unwrap()
            .pair_law(),
        &inputs,
    );
    time_law(
        "linear + sliding + rolling + torsion",
        lin.clone()
            .with_sliding_friction(mercury_contact::Friction { stiffness: 300.0, dissipation: 0.01, coefficient: 0.5 })
            .unwrap()
            .with_rolling_friction(mercury_contact::Friction { stiffness: 300.0, dissipation: 0.0, coefficient: 0.1 })
            .unwrap()
            .with_torsion_friction(mercury_contact::Friction { stiffness: 300.0, dissipation: 0.0, coefficient: 0.1 })
            .unwrap()
            .pair_law(),
        &inputs,
    );
    time_law(
        "linear + reversible adhesion",
        lin.with_reversible_adhesion(mercury_contact::Adhesion { max_force: 1e-4, stiffness: 10.0 })
            .unwrap()
            .pair_law(),
        &inputs,
    );
    time_law("Hertz, frictionless", hertz.pair_law(), &inputs);
    time_law("Hertz-Mindlin", Species::hertz_mindlin(2000.0, 1e8, 0.3, 0.8, 0.5).unwrap().pair_law(), &inputs);
    time_law(
        "Luding plastic",
        Species::linear_plastic(2000.0, 1e3, 5e3, 100.0, 0.05, 0.01).unwrap().pair_law(),
        &inputs,
    );
}
