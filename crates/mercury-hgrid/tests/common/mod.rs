//! Scene generators shared by the integration tests.
#![allow(dead_code)]

use glam::DVec3;
use mercury_hgrid::{BroadPhase, BruteForce, CrossLevel, HGrid, Levels, LinkedCells};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// How radii are drawn in `[r_min, ratio r_min]`.
#[derive(Debug, Clone, Copy)]
pub enum Psd {
    /// Uniform in radius.
    Uniform,
    /// Uniform in log radius.
    LogUniform,
    /// Half smallest, half largest.
    Bimodal,
    /// Mostly small, a few large (1 in 20).
    FewLarge,
}

/// A random scene.
#[derive(Debug, Clone)]
pub struct Scene {
    pub positions: Vec<DVec3>,
    pub radii: Vec<f64>,
}

/// Draws a radius.
pub fn radius(rng: &mut Pcg64, psd: Psd, ratio: f64) -> f64 {
    let u: f64 = rng.random();
    match psd {
        Psd::Uniform => 1.0 + (ratio - 1.0) * u,
        Psd::LogUniform => ratio.powf(u),
        Psd::Bimodal => {
            if u < 0.5 {
                1.0
            } else {
                ratio
            }
        }
        Psd::FewLarge => {
            if u < 0.05 {
                ratio
            } else {
                1.0 + 0.2 * u
            }
        }
    }
}

/// `n` spheres (or disks in the plane z = 0 when `flat`) with random positions in a cube (or
/// square) sized for solid fraction `phi` (overlaps allowed), plus `far` particles placed
/// far away (up to `far_scale` box lengths).
pub fn scene(seed: u64, n: usize, psd: Psd, ratio: f64, phi: f64, far: usize, far_scale: f64, flat: bool) -> Scene {
    let mut rng = Pcg64::seed_from_u64(seed);
    let radii: Vec<f64> = (0..n).map(|_| radius(&mut rng, psd, ratio)).collect();
    let side = box_side(&radii, phi, flat);
    let mut positions: Vec<DVec3> = (0..n)
        .map(|_| {
            let z = if flat { 0.0 } else { rng.random::<f64>() * side };
            DVec3::new(rng.random::<f64>() * side, rng.random::<f64>() * side, z)
        })
        .collect();
    for _ in 0..far.min(n) {
        let i = rng.random_range(0..n);
        let dir = DVec3::new(
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
            if flat { 0.0 } else { rng.random::<f64>() - 0.5 },
        );
        let d = far_scale * side * rng.random::<f64>();
        positions[i] += dir * d;
    }
    Scene { positions, radii }
}

/// Side of the cube (square) holding `radii` at solid fraction `phi`.
pub fn box_side(radii: &[f64], phi: f64, flat: bool) -> f64 {
    if flat {
        let area: f64 = radii.iter().map(|r| std::f64::consts::PI * r * r).sum();
        (area / phi).sqrt()
    } else {
        let vol: f64 = radii.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r).sum();
        (vol / phi).cbrt()
    }
}

/// Periodic scene: particles in `[0, side)^3` and their ghost images: for every particle and
/// every one of the 26 image shifts, the image is appended if it lies within `cutoff` of the
/// box (so every contact through a face, edge or corner appears as a pair with a ghost).
/// Returns the scene and, for each entry, the index of the particle it is an image of.
pub fn periodic_scene(seed: u64, n: usize, psd: Psd, ratio: f64, phi: f64, margin: f64) -> (Scene, Vec<usize>, f64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let radii: Vec<f64> = (0..n).map(|_| radius(&mut rng, psd, ratio)).collect();
    let side = box_side(&radii, phi, false);
    let positions: Vec<DVec3> =
        (0..n).map(|_| DVec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side).collect();
    let r_max = mercury_check::max_from(0.0, radii.iter().copied());
    let cutoff = 2.0 * r_max + margin;
    let mut scene = Scene { positions, radii };
    let owner = add_ghosts(&mut scene, side, cutoff);
    (scene, owner, side)
}

/// Appends the ghost images within `cutoff` of the periodic box `[0, side)^3`; returns the
/// owner of each entry.
pub fn add_ghosts(scene: &mut Scene, side: f64, cutoff: f64) -> Vec<usize> {
    let n = scene.positions.len();
    let mut owner: Vec<usize> = (0..n).collect();
    for i in 0..n {
        let p = scene.positions[i];
        for sx in -1..=1 {
            for sy in -1..=1 {
                for sz in -1..=1 {
                    if (sx, sy, sz) == (0, 0, 0) {
                        continue;
                    }
                    let q = p + DVec3::new(sx as f64, sy as f64, sz as f64) * side;
                    let inside = (0..3).all(|a| q[a] >= -cutoff && q[a] < side + cutoff);
                    if inside {
                        scene.positions.push(q);
                        scene.radii.push(scene.radii[i]);
                        owner.push(i);
                    }
                }
            }
        }
    }
    owner
}

/// Every strategy under test, with a label.
pub fn strategies() -> Vec<(String, Box<dyn BroadPhase>)> {
    let mut v: Vec<(String, Box<dyn BroadPhase>)> = vec![
        ("linked cells".into(), Box::new(LinkedCells::new())),
        ("linked cells reach 2".into(), Box::new(LinkedCells::with_reach(2))),
        ("linked cells reach 3".into(), Box::new(LinkedCells::with_reach(3))),
        ("hgrid auto".into(), Box::new(HGrid::new())),
        (
            "hgrid auto topdown".into(),
            Box::new(HGrid::with_config(Levels::Auto { max_levels: 6 }, CrossLevel::TopDown)),
        ),
        (
            "hgrid auto bottomup".into(),
            Box::new(HGrid::with_config(Levels::Auto { max_levels: 6 }, CrossLevel::BottomUp)),
        ),
    ];
    for k in [2, 3, 5] {
        for c in [CrossLevel::TopDown, CrossLevel::BottomUp] {
            v.push((format!("hgrid geometric {k} {c:?}"), Box::new(HGrid::with_config(Levels::Geometric(k), c))));
        }
    }
    v.push((
        "hgrid splits".into(),
        Box::new(HGrid::with_config(Levels::Splits(vec![0.5, 1.1, 2.0, 7.0, 1e9]), CrossLevel::Auto)),
    ));
    v.push(("auto".into(), mercury_hgrid::auto(&[1.0, 5.0])));
    v
}

/// Checks that every strategy returns exactly BruteForce's list; panics with a message
/// naming the strategy and the first difference otherwise.
pub fn check_all(scene: &Scene, margin: f64) -> usize {
    let mut expect = Vec::new();
    BruteForce.find_pairs(&scene.positions, &scene.radii, margin, &mut expect);
    assert!(expect.windows(2).all(|w| w[0] < w[1]), "brute force is sorted");
    let mut got = vec![[7, 7]];
    for (name, mut s) in strategies() {
        for _call in 0..2 {
            s.find_pairs(&scene.positions, &scene.radii, margin, &mut got);
            if got != expect {
                let missing: Vec<_> = expect.iter().filter(|p| !got.contains(p)).take(5).collect();
                let extra: Vec<_> = got.iter().filter(|p| !expect.contains(p)).take(5).collect();
                panic!(
                    "{name}: {} pairs, brute force {}; missing {missing:?}, extra {extra:?} (margin {margin}, n {})",
                    got.len(),
                    expect.len(),
                    scene.positions.len()
                );
            }
        }
    }
    expect.len()
}
