//! Broad-phase scaling benchmark: time per particle per build for linked cells and the HGrid,
//! for N from 1e3 to 1e6 and radii uniform in `[r, k r]`, k = 1, 3, 10, at solid fraction
//! ~0.5 (random positions relaxed to small overlaps).
//!
//! ```text
//! cargo run --release -p mercury-hgrid --example scaling -- [--n 1000,10000,100000,1000000]
//!     [--ratios 1,3,10] [--phi 0.5] [--skin 0.1] [--relax 30] [--order random|sorted]
//!     [--strategies lc,lc2,hg,hgtd,hgbu,hg3]
//! ```
//!
//! `--skin` is the margin as a fraction of the smallest diameter. `--order sorted` renumbers
//! the particles along a space-filling order first (as an engine that sorts its particles
//! would present them); `random` keeps them in random order (the worst case for locality).
//!
//! Run with `RAYON_NUM_THREADS=1` for single-threaded numbers (above 16384 particles the
//! search is otherwise split over the rayon pool).

use std::time::Instant;

use glam::DVec3;
use mercury_hgrid::{BroadPhase, CrossLevel, HGrid, Levels, LinkedCells};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

struct Args {
    n: Vec<usize>,
    ratios: Vec<f64>,
    phi: f64,
    skin: f64,
    relax: usize,
    sorted: bool,
    strategies: Vec<String>,
}

fn parse() -> Args {
    let mut a = Args {
        n: vec![1000, 10_000, 100_000, 1_000_000],
        ratios: vec![1.0, 3.0, 10.0],
        phi: 0.5,
        skin: 0.1,
        relax: 30,
        sorted: false,
        strategies: vec!["lc".into(), "lc2".into(), "hg".into()],
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let v = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--n" => a.n = v.split(',').map(|s| s.parse::<f64>().expect("--n") as usize).collect(),
            "--ratios" => a.ratios = v.split(',').map(|s| s.parse().expect("--ratios")).collect(),
            "--phi" => a.phi = v.parse().expect("--phi"),
            "--skin" => a.skin = v.parse().expect("--skin"),
            "--relax" => a.relax = v.parse().expect("--relax"),
            "--order" => a.sorted = v == "sorted",
            "--strategies" => a.strategies = v.split(',').map(String::from).collect(),
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }
    a
}

fn strategy(name: &str) -> Box<dyn BroadPhase> {
    match name {
        "bf" => Box::new(mercury_hgrid::BruteForce),
        "lc" => Box::new(LinkedCells::new()),
        "lc2" => Box::new(LinkedCells::with_reach(2)),
        "hg" => Box::new(HGrid::new()),
        "hgtd" => Box::new(HGrid::with_config(Levels::Auto { max_levels: 6 }, CrossLevel::TopDown)),
        "hgbu" => Box::new(HGrid::with_config(Levels::Auto { max_levels: 6 }, CrossLevel::BottomUp)),
        "hg2" => Box::new(HGrid::with_config(Levels::Geometric(2), CrossLevel::Auto)),
        "hg3" => Box::new(HGrid::with_config(Levels::Geometric(3), CrossLevel::Auto)),
        "hg3td" => Box::new(HGrid::with_config(Levels::Geometric(3), CrossLevel::TopDown)),
        "hg3bu" => Box::new(HGrid::with_config(Levels::Geometric(3), CrossLevel::BottomUp)),
        other => panic!("unknown strategy {other}"),
    }
}

/// Random positions in a cube sized for `phi`, relaxed by pushing overlapping pairs apart.
fn packing(n: usize, ratio: f64, phi: f64, relax: usize, seed: u64) -> (Vec<DVec3>, Vec<f64>, f64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let radii: Vec<f64> = (0..n).map(|_| 1.0 + (ratio - 1.0) * rng.random::<f64>()).collect();
    let vol: f64 = radii.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r).sum();
    let side = (vol / phi).cbrt();
    let mut pos: Vec<DVec3> =
        (0..n).map(|_| DVec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side).collect();
    let mut hg = HGrid::new();
    let mut pairs = Vec::new();
    let mut shift = vec![DVec3::ZERO; n];
    for _ in 0..relax {
        hg.find_pairs(&pos, &radii, 0.0, &mut pairs);
        shift.fill(DVec3::ZERO);
        for &[i, j] in &pairs {
            let (i, j) = (i as usize, j as usize);
            let d = pos[i] - pos[j];
            let dist = d.length().max(1e-12);
            let overlap = radii[i] + radii[j] - dist;
            let dir = if dist > 1e-12 { d / dist } else { DVec3::X };
            // Move each by a share of the overlap inversely proportional to its volume.
            let (wi, wj) = (radii[j].powi(3), radii[i].powi(3));
            let s = 0.6 * overlap / (wi + wj);
            shift[i] += dir * (s * wi);
            shift[j] -= dir * (s * wj);
        }
        for (p, s) in pos.iter_mut().zip(&shift) {
            *p = (*p + *s).clamp(DVec3::ZERO, DVec3::splat(side));
        }
    }
    (pos, radii, side)
}

/// Renumbers the particles in cell order of a grid of ~1 particle per cell (z, y, x).
fn sort_spatially(pos: &mut Vec<DVec3>, radii: &mut Vec<f64>, side: f64) {
    let n = pos.len();
    let cells = (n as f64).cbrt().ceil().max(1.0);
    let key = |p: &DVec3| {
        let c = (*p / side * cells).floor().clamp(DVec3::ZERO, DVec3::splat(cells - 1.0));
        ((c.z * cells + c.y) * cells + c.x) as u64
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| key(&pos[i]));
    *pos = order.iter().map(|&i| pos[i]).collect();
    *radii = order.iter().map(|&i| radii[i]).collect();
}

fn main() {
    let args = parse();
    println!(
        "phi {} (nominal), skin {} x d_min, relax {}, order {}, {} rayon thread(s) (RAYON_NUM_THREADS); ns per particle per build (min of reps)",
        args.phi,
        args.skin,
        args.relax,
        if args.sorted { "sorted" } else { "random" },
        rayon::current_num_threads()
    );
    println!("| N | k | pairs/particle | strategy | ns/particle | levels | cells |");
    println!("|---|---|---|---|---|---|---|");
    for &n in &args.n {
        for &ratio in &args.ratios {
            let (mut pos, mut radii, side) = packing(n, ratio, args.phi, args.relax, 42 + n as u64);
            if args.sorted {
                sort_spatially(&mut pos, &mut radii, side);
            }
            let margin = args.skin * 2.0;
            let reps = (3e6 / n as f64).clamp(3.0, 200.0) as usize;
            let mut reference: Option<Vec<[u32; 2]>> = None;
            for name in &args.strategies {
                let mut s = strategy(name);
                let mut pairs = Vec::new();
                s.find_pairs(&pos, &radii, margin, &mut pairs);
                let mut best = f64::INFINITY;
                for _ in 0..reps {
                    let t = Instant::now();
                    s.find_pairs(&pos, &radii, margin, &mut pairs);
                    best = best.min(t.elapsed().as_secs_f64());
                }
                match &reference {
                    None => reference = Some(pairs.clone()),
                    Some(r) => assert_eq!(r, &pairs, "{name} disagrees"),
                }
                let (levels, cells) = describe(name, &pos, &radii, margin);
                println!(
                    "| {n} | {ratio} | {:.2} | {name} | {:.1} | {levels} | {cells} |",
                    pairs.len() as f64 / n as f64,
                    best * 1e9 / n as f64
                );
            }
        }
    }
}

fn describe(name: &str, pos: &[DVec3], radii: &[f64], margin: f64) -> (String, String) {
    if !name.starts_with("hg") {
        return ("1".into(), String::new());
    }
    let mut hg = match name {
        "hgtd" => HGrid::with_config(Levels::Auto { max_levels: 6 }, CrossLevel::TopDown),
        "hgbu" => HGrid::with_config(Levels::Auto { max_levels: 6 }, CrossLevel::BottomUp),
        "hg2" => HGrid::with_config(Levels::Geometric(2), CrossLevel::Auto),
        "hg3" => HGrid::with_config(Levels::Geometric(3), CrossLevel::Auto),
        "hg3td" => HGrid::with_config(Levels::Geometric(3), CrossLevel::TopDown),
        "hg3bu" => HGrid::with_config(Levels::Geometric(3), CrossLevel::BottomUp),
        _ => HGrid::new(),
    };
    let mut pairs = Vec::new();
    hg.find_pairs(pos, radii, margin, &mut pairs);
    let cells: Vec<String> = hg.cell_sizes().iter().map(|h| format!("{h:.2}")).collect();
    (format!("{} {:?}", cells.len(), hg.cross_level()), cells.join("/"))
}
