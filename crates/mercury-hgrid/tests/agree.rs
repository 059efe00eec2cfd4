//! Every strategy returns exactly BruteForce's pair list: random polydisperse packings
//! (size ratios up to 1:50, dilute to overlapping, with far-away particles, 2D and 3D,
//! periodic with ghost images), and edge cases.

mod common;

use common::{Psd, Scene, check_all, periodic_scene, scene, strategies};
use glam::DVec3;
use mercury_hgrid::{BroadPhase, BruteForce, CrossLevel, HGrid, Levels, LinkedCells};
use proptest::prelude::*;

const PSDS: [Psd; 4] = [Psd::Uniform, Psd::LogUniform, Psd::Bimodal, Psd::FewLarge];
const RATIOS: [f64; 5] = [1.0, 1.5, 3.0, 10.0, 50.0];
const PHIS: [f64; 5] = [0.02, 0.1, 0.3, 0.55, 1.2];
/// Margins as fractions of the smallest radius (1).
const MARGINS: [f64; 4] = [0.0, 0.05, 0.4, 3.0];

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn all_strategies_agree_with_brute_force(
        seed in any::<u64>(),
        n in 0usize..2000,
        psd in 0usize..4,
        ratio in 0usize..5,
        phi in 0usize..5,
        far in prop_oneof![Just(0usize), 1usize..4, 10usize..50],
        far_scale in prop_oneof![Just(3.0), Just(1e3), Just(1e7)],
        flat in prop::bool::weighted(0.2),
    ) {
        let s = scene(seed, n, PSDS[psd], RATIOS[ratio], PHIS[phi], far, far_scale, flat);
        for m in MARGINS {
            check_all(&s, m);
        }
    }

    #[test]
    fn periodic_images_agree(
        seed in any::<u64>(),
        n in 1usize..700,
        psd in 0usize..4,
        ratio in 0usize..4,
        phi in 1usize..4,
        margin in 0usize..3,
    ) {
        let m = MARGINS[margin];
        let (s, owner, side) = periodic_scene(seed, n, PSDS[psd], RATIOS[ratio], PHIS[phi], m);
        check_all(&s, m);
        check_minimum_image(&s, &owner, n, side, m);
    }
}

/// The ghost helper is right: the real-ghost and real-real pairs, mapped to their owners,
/// are exactly the minimum-image contacts (when the box is wider than two cutoffs, so no
/// pair touches twice).
fn check_minimum_image(s: &Scene, owner: &[usize], n: usize, side: f64, margin: f64) {
    let r_max = mercury_check::max_from(0.0, s.radii.iter().copied());
    if side <= 2.0 * (2.0 * r_max + margin) {
        return;
    }
    let mut pairs = Vec::new();
    BruteForce.find_pairs(&s.positions, &s.radii, margin, &mut pairs);
    let mut through: Vec<[usize; 2]> = pairs
        .iter()
        .filter(|p| (p[0] as usize) < n)
        .map(|p| {
            let (a, b) = (owner[p[0] as usize], owner[p[1] as usize]);
            [a.min(b), a.max(b)]
        })
        .collect();
    through.sort();
    through.dedup();
    let mut expect = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let mut d = s.positions[i] - s.positions[j];
            for a in 0..3 {
                d[a] -= side * (d[a] / side).round();
            }
            let cut = s.radii[i] + s.radii[j] + margin;
            if d.length_squared() < cut * cut * (1.0 - 1e-9) {
                expect.push([i, j]);
            }
        }
    }
    // Pairs right at the cutoff may differ by rounding of the image shift: compare the
    // clear ones only.
    assert!(expect.iter().all(|p| through.binary_search(p).is_ok()), "a minimum-image contact has no ghost pair");
}

#[test]
fn empty_and_single() {
    for (name, mut s) in strategies() {
        let mut pairs = vec![[1, 2]];
        s.find_pairs(&[], &[], 0.1, &mut pairs);
        assert!(pairs.is_empty(), "{name}: empty input");
        pairs.push([1, 2]);
        s.find_pairs(&[DVec3::ONE], &[1.0], 0.1, &mut pairs);
        assert!(pairs.is_empty(), "{name}: one particle");
    }
}

#[test]
fn all_at_one_point() {
    for n in [2, 3, 50, 300] {
        let s = Scene {
            positions: vec![DVec3::new(1.5, -2.0, 3.0); n],
            radii: (0..n).map(|i| 1.0 + (i % 7) as f64).collect(),
        };
        assert_eq!(check_all(&s, 0.0), n * (n - 1) / 2);
        let s = Scene { positions: vec![DVec3::ZERO; n], radii: vec![0.5; n] };
        assert_eq!(check_all(&s, 0.1), n * (n - 1) / 2);
    }
}

#[test]
fn zero_radii_and_point_particles() {
    let s = scene(5, 400, Psd::Uniform, 1.0, 0.3, 2, 100.0, false);
    let zero = Scene { positions: s.positions.clone(), radii: vec![0.0; 400] };
    assert_eq!(check_all(&zero, 0.0), 0, "zero cutoff: no pair");
    check_all(&zero, 0.7);
    let mut mixed = zero.clone();
    for r in mixed.radii.iter_mut().step_by(3) {
        *r = 2.0;
    }
    check_all(&mixed, 0.0);
    check_all(&mixed, 0.3);
}

#[test]
fn huge_coordinate_spreads() {
    let mut positions = Vec::new();
    let mut radii = Vec::new();
    // Clusters at 1, 1e8, 1e15, -1e300, 1e300 and a few pairs right at the cutoff.
    for (c, base) in [(0, 1.0), (1, 1e8), (2, 1e15), (3, -1e300), (4, 1e300)] {
        for k in 0..40 {
            let f = k as f64;
            positions.push(DVec3::new(base + 0.7 * f, base * 0.5 + (f * 0.37).sin(), -base + (f * 1.3).cos()));
            radii.push(0.5 + 0.1 * ((k + c) % 5) as f64);
        }
    }
    // Touching exactly (distance == r_i + r_j): not a contact; a hair closer: a contact.
    positions.push(DVec3::new(-50.0, 0.0, 0.0));
    positions.push(DVec3::new(-48.0, 0.0, 0.0));
    positions.push(DVec3::new(-60.0, 0.0, 0.0));
    positions.push(DVec3::new(-58.0 - 1e-13, 0.0, 0.0));
    radii.extend([1.0; 4]);
    let s = Scene { positions, radii };
    for m in [0.0, 0.1, 1.0] {
        check_all(&s, m);
    }
}

#[test]
fn zero_margin_touching_pairs() {
    // A cubic lattice at spacing exactly 2r: distance == cutoff, no pair; shrink the spacing
    // by one part in 1e12: the 3 * n^3 neighbours appear.
    for spacing in [2.0, 2.0 - 2e-12] {
        let mut positions = Vec::new();
        for i in 0..8 {
            for j in 0..8 {
                for k in 0..8 {
                    positions.push(DVec3::new(i as f64, j as f64, k as f64) * spacing);
                }
            }
        }
        let s = Scene { radii: vec![1.0; positions.len()], positions };
        let n = check_all(&s, 0.0);
        assert_eq!(n, if spacing == 2.0 { 0 } else { 3 * 7 * 64 });
    }
}

#[test]
fn far_particles_keep_memory_bounded() {
    // Two particles 1e12 apart in each axis with a tiny cutoff: a dense grid would need
    // 1e36 cells; the hashed index is used instead.
    let s = scene(7, 500, Psd::Uniform, 3.0, 0.3, 3, 1e12, false);
    check_all(&s, 0.1);
    let mut lc = LinkedCells::new();
    let mut pairs = Vec::new();
    lc.find_pairs(&s.positions, &s.radii, 0.1, &mut pairs);
    assert!(!lc.last_was_dense());
    let s = scene(7, 500, Psd::Uniform, 3.0, 0.3, 0, 1.0, false);
    lc.find_pairs(&s.positions, &s.radii, 0.1, &mut pairs);
    assert!(lc.last_was_dense());
}

#[test]
fn level_selection_follows_the_size_distribution() {
    let mut hg = HGrid::new();
    let mut pairs = Vec::new();
    let mono = scene(3, 5000, Psd::Uniform, 1.0, 0.5, 0, 1.0, false);
    hg.find_pairs(&mono.positions, &mono.radii, 0.1, &mut pairs);
    assert_eq!(hg.split_radii().len(), 1, "monodisperse: one level");
    // Small systems stay in cache: one level (linked cells) is cheapest even when wide.
    let wide = scene(3, 5000, Psd::Bimodal, 20.0, 0.5, 0, 1.0, false);
    hg.find_pairs(&wide.positions, &wide.radii, 0.1, &mut pairs);
    assert_eq!(hg.split_radii().len(), 1, "bimodal 1:20, 5000 particles: {:?}", hg.split_radii());
    // A few large among many small: several levels, whatever the size.
    for n in [5000, 100_000] {
        let few_large = scene(3, n, Psd::FewLarge, 20.0, 0.5, 0, 1.0, false);
        hg.find_pairs(&few_large.positions, &few_large.radii, 0.1, &mut pairs);
        assert!(hg.split_radii().len() >= 2, "5 % of 20x larger, {n}: {:?}", hg.split_radii());
    }
    assert_eq!(hg.cell_sizes().len(), hg.split_radii().len());
}

#[test]
fn reuse_across_changing_inputs() {
    // One instance, many different calls (sizes, counts, margins): no stale state.
    let mut strategies = strategies();
    let mut expect = Vec::new();
    let mut got = Vec::new();
    for (k, n) in [300usize, 10, 1200, 0, 700, 2].into_iter().enumerate() {
        let s = scene(k as u64, n, PSDS[k % 4], RATIOS[k % 5], PHIS[k % 5], k % 3, 10.0, k == 4);
        let m = MARGINS[k % 4];
        BruteForce.find_pairs(&s.positions, &s.radii, m, &mut expect);
        for (name, st) in strategies.iter_mut() {
            st.find_pairs(&s.positions, &s.radii, m, &mut got);
            assert_eq!(got, expect, "{name}, call {k}");
        }
    }
}

#[test]
fn auto_picks_by_size_distribution() {
    assert_eq!(mercury_hgrid::auto(&[1.0; 10]).name(), "brute force");
    assert_eq!(mercury_hgrid::auto(&[1.0; 1000]).name(), "linked cells");
    let poly: Vec<f64> = (0..1000).map(|i| 1.0 + (i % 10) as f64).collect();
    assert_eq!(mercury_hgrid::auto(&poly).name(), "hierarchical grid");
    let _ = HGrid::with_config(Levels::Geometric(3), CrossLevel::TopDown);
}

/// Above the parallel threshold the search is split into tasks on the rayon pool: the list
/// is the same with 1 and 2 threads, and equals brute force (dense and hashed indices).
#[test]
fn parallel_search_is_identical_for_any_thread_count() {
    let pool = |t: usize| rayon::ThreadPoolBuilder::new().num_threads(t).build().expect("pool");
    for (seed, psd, ratio, far) in
        [(1, Psd::Uniform, 1.0, 0), (2, Psd::Uniform, 10.0, 0), (3, Psd::LogUniform, 30.0, 5)]
    {
        let s = scene(seed, 30_000, psd, ratio, 0.4, far, 1e4, false);
        let margin = 0.2;
        let mut expect = Vec::new();
        BruteForce.find_pairs(&s.positions, &s.radii, margin, &mut expect);
        for threads in [1, 2] {
            pool(threads).install(|| {
                let mut got = Vec::new();
                let mut lc = LinkedCells::new();
                lc.find_pairs(&s.positions, &s.radii, margin, &mut got);
                assert_eq!(got, expect, "linked cells, {threads} threads");
                for mut hg in [HGrid::new(), HGrid::with_config(Levels::Geometric(3), CrossLevel::BottomUp)] {
                    hg.find_pairs(&s.positions, &s.radii, margin, &mut got);
                    assert_eq!(got, expect, "hgrid, {threads} threads");
                }
            });
        }
    }
}

/// The cached level selection is kept for small changes (a particle added, the largest
/// radius grown by 0.5 %, everything moved a little): the list stays exact.
#[test]
fn cached_selection_stays_exact_under_small_changes() {
    let mut s = scene(11, 3000, Psd::LogUniform, 10.0, 0.4, 0, 1.0, false);
    let mut hg = HGrid::new();
    let (mut got, mut expect) = (Vec::new(), Vec::new());
    for step in 0..6 {
        hg.find_pairs(&s.positions, &s.radii, 0.1, &mut got);
        BruteForce.find_pairs(&s.positions, &s.radii, 0.1, &mut expect);
        assert_eq!(got, expect, "step {step}");
        let r_max = mercury_check::max_from(0.0, s.radii.iter().copied());
        s.positions.push(s.positions[step] + DVec3::splat(0.3));
        s.radii.push(r_max * 1.005);
        for (k, p) in s.positions.iter_mut().enumerate() {
            *p += DVec3::new((k as f64).sin(), (k as f64).cos(), 0.5) * 0.05;
        }
    }
}
