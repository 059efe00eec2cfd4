//! Calibration of the HGrid cost model: times one build for many level configurations and
//! prints the model's terms next to it (CSV), for a least-squares fit of the constants.
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release -p mercury-hgrid --example calibrate > terms.csv
//! ```

use std::time::Instant;

use glam::DVec3;
use mercury_hgrid::{BroadPhase, CrossLevel, HGrid, Levels};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

fn main() {
    println!("n,ratio,levels,method,ns_per_build,particles,queries,rows,pairs,dense_cells,hashed");
    for &n in &[2_000usize, 20_000, 200_000] {
        for &ratio in &[1.0, 2.0, 3.0, 10.0, 30.0] {
            let mut rng = Pcg64::seed_from_u64(n as u64 + ratio as u64);
            let radii: Vec<f64> = (0..n).map(|_| 1.0 + (ratio - 1.0) * rng.random::<f64>()).collect();
            let vol: f64 = radii.iter().map(|r| 4.19 * r * r * r).sum();
            let side = (vol / 0.5).cbrt();
            let mut pos: Vec<DVec3> = (0..n)
                .map(|_| DVec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side)
                .collect();
            // Spatial order (as an engine that sorts its particles).
            let cells = (n as f64).cbrt().ceil();
            let key = |p: &DVec3| {
                let c = (*p / side * cells).floor();
                ((c.z * cells + c.y) * cells + c.x) as i64
            };
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by_key(|&i| key(&pos[i]));
            pos = order.iter().map(|&i| pos[i]).collect();
            let radii: Vec<f64> = order.iter().map(|&i| radii[i]).collect();
            let margin = 0.2;
            let reps = (2e6 / n as f64).clamp(3.0, 100.0) as usize;
            for levels in 1..=4 {
                for method in [CrossLevel::TopDown, CrossLevel::BottomUp] {
                    if levels == 1 && method == CrossLevel::BottomUp {
                        continue;
                    }
                    let mut hg = HGrid::with_config(Levels::Geometric(levels), method);
                    let mut pairs = Vec::new();
                    hg.find_pairs(&pos, &radii, margin, &mut pairs);
                    let mut best = f64::INFINITY;
                    for _ in 0..reps {
                        let t = Instant::now();
                        hg.find_pairs(&pos, &radii, margin, &mut pairs);
                        best = best.min(t.elapsed().as_secs_f64());
                    }
                    let t = hg.model_terms(&pos, &radii, margin);
                    println!(
                        "{n},{ratio},{levels},{method:?},{:.0},{},{},{},{},{},{}",
                        best * 1e9,
                        t[0],
                        t[1],
                        t[2],
                        t[3],
                        t[4],
                        t[5]
                    );
                }
            }
        }
    }
}
