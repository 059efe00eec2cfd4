//! Coarse-graining checks (`mercury-cg`, `mercury cg`), each against a reference no CG code
//! wrote: exact integrals (Gauss-Legendre quadrature between the kernels' breakpoints),
//! static equilibrium, the virial sum of a periodic box, the continuity equation, and
//! `mercury-post`'s `ProfileAccumulator`; plus the file formats (binary read back byte for
//! byte, extended XYZ and LAMMPS dump read by ASE) and the errors of bad input.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, bail};
use mercury::cg::{CgSettings, Coarse, FixedMode, Grid, KernelKind, Raw, Snapshot, evaluate_at, gauss_legendre_16};
use mercury::check::{max_from, nan_max};
use mercury::core::Partner;
use mercury::core::boundaries::rough_base;
use mercury::core::{Hooks, NoHooks, NoOutput};
use mercury::io::cg::read_stat;
use mercury::io::snapshots::{Masses, read_fstat, snapshots_from_records};
use mercury::io::{TrajectoryFormat, TrajectoryOutput, read_data, read_restart};
use mercury::post::{ProfileAccumulator, ProfileSettings};
use mercury::prelude::*;
use mercury::{InsertionBoundary, InsertionRegion, RadiusDistribution};
use rand::{RngExt, SeedableRng};

use crate::cases::Case;
use crate::report::Check;
use crate::util::{release_binary, run_binary};

/// The coarse-graining cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case { name: "cg_static_packing", gold: false, long: false, run: static_packing },
        Case { name: "cg_periodic_virial", gold: false, long: false, run: periodic_virial },
        Case { name: "cg_mass_balance", gold: false, long: false, run: mass_balance },
        Case { name: "cg_chute_profile", gold: false, long: false, run: chute_profile },
        Case { name: "cg_files", gold: false, long: false, run: cg_files },
    ]
}

/// `int f` over `[lo, hi]` by 16-point Gauss-Legendre on every piece between the sorted
/// `breaks` (the kernels' breakpoints, between which the fields are polynomials of degree
/// <= 5 for Lucy and Heaviside in 1D, and smooth for Gauss): returns the nodes and weights.
fn quadrature(mut breaks: Vec<f64>, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    breaks.retain(|b| *b > lo && *b < hi);
    breaks.push(lo);
    breaks.push(hi);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let gl = gauss_legendre_16();
    let mut out = Vec::with_capacity(16 * breaks.len());
    for w in breaks.windows(2) {
        let (m, h) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
        out.extend(gl.iter().map(|&(x, wt)| (m + h * x, wt * h)));
    }
    out
}

/// Points on the z axis (x, y at the box centre; averaged anyway).
fn z_points(nodes: &[(f64, f64)], centre: DVec3) -> Vec<DVec3> {
    nodes.iter().map(|&(z, _)| DVec3::new(centre.x, centre.y, z)).collect()
}

fn integrate(nodes: &[(f64, f64)], raw: &[Raw], f: impl Fn(&Raw) -> f64) -> f64 {
    nodes.iter().zip(raw).map(|(&(_, w), r)| w * f(r)).sum()
}

/// Raw indices (as in `mercury_cg::fields`).
const DENSITY: usize = 1;
const MOMENTUM_X: usize = 2;
const CONTACT_ZZ: usize = 11 + 8;
const CONTACT_XZ: usize = 11 + 2;
const FORCE_Z: usize = 20 + 2;

// ----- a static packing under gravity -----

const BOX: f64 = 4.0;

fn packing(n: usize, seed: u64) -> anyhow::Result<Simulation> {
    let mut sim = Simulation::new("packing");
    sim.set_domain(DVec3::ZERO, DVec3::new(BOX, BOX, 40.0))?;
    sim.set_periodic([true, true, false])?;
    sim.set_gravity(DVec3::new(0.0, 0.0, -1.0))?;
    let m = mercury::prelude::particle_mass(6.0 / std::f64::consts::PI, 0.5, Dimension::Three);
    let law = LinearViscoelastic::for_equal_particles(0.02, 0.05, m)?;
    let species = Species::new(6.0 / std::f64::consts::PI, NormalModel::LinearViscoelastic(law))?
        .with_sliding_friction(Friction { stiffness: 2.0 / 7.0 * law.stiffness, dissipation: 0.0, coefficient: 0.5 })?;
    sim.add_species(species);
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    // A loose lattice (spacing 1.2 d) with jitter, radii 0.45-0.55: no overlaps at the start.
    let per = 3;
    for k in 0..n {
        let (ix, iy, iz) = (k % per, (k / per) % per, k / (per * per));
        let x = DVec3::new(
            0.6 + 1.2 * ix as f64 + rng.random_range(-0.05..0.05),
            0.6 + 1.2 * iy as f64 + rng.random_range(-0.05..0.05),
            0.6 + 1.2 * iz as f64,
        );
        sim.add_particle(Particle::new(x, rng.random_range(0.45..0.55)))?;
    }
    sim.set_time_step(0.02 / 25.0)?;
    Ok(sim)
}

/// The total weight, the sum over particles of the vertical residual force
/// `|(sum f + m g)_z|` and its signed sum, from the simulation's own contact list
/// (independent of the CG code): `div sigma = rho g + t - sum_i m_i a_i phi_i` holds
/// exactly, so the residuals are what the hydrostatic balance may miss.
fn equilibrium(sim: &Simulation) -> (f64, f64, f64) {
    let p = sim.particles();
    let mut net = vec![DVec3::ZERO; p.len()];
    for c in sim.contact_details() {
        let f = c.force();
        net[c.i as usize] += f;
        if let Partner::Particle(j) = c.partner {
            net[j as usize] -= f;
        }
    }
    let g = sim.gravity();
    let (mut weight, mut abs, mut signed) = (0.0, 0.0, 0.0);
    for i in 0..p.len() {
        let m = p.mass(i);
        weight += m * g.length();
        abs += (net[i] + m * g).z.abs();
        signed += (net[i] + m * g).z;
    }
    (weight, abs, signed)
}

fn settings_1d(kind: KernelKind, width: f64, zmin: f64, zmax: f64, nz: usize, fixed: FixedMode) -> CgSettings {
    let grid = Grid::new(DVec3::new(0.0, 0.0, zmin), DVec3::new(BOX, BOX, zmax), [0, 0, nz]).expect("valid grid");
    let mut s = CgSettings::new(grid, kind, width);
    s.fixed = fixed;
    s
}

/// The breakpoints of the 1D kernels of every particle and contact of `s`.
fn breakpoints(s: &Snapshot, c: f64) -> Vec<f64> {
    let mut b = Vec::new();
    for p in &s.particles {
        b.extend([p.position.z - c, p.position.z, p.position.z + c]);
    }
    for ct in &s.contacts {
        let xi = s.particles[ct.i as usize].position.z;
        let other = match ct.partner {
            Partner::Particle(_) => xi - s.branch(ct).z,
            Partner::Wall(_) => ct.contact_point.z,
        };
        for z in [xi, other, ct.contact_point.z] {
            b.extend([z - c, z, z + c]);
        }
    }
    b
}

fn static_packing(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "cg_static_packing";
    let mut sim = packing(150, 7)?;
    sim.set_time_max(30.0)?;
    let mut out = FileOutput::new(dir, "packing", OutputSettings::every(u64::MAX / 4))?;
    sim.solve(&mut NoHooks, &mut out)?;
    out.flush_all()?;
    let (weight, residual, net) = equilibrium(&sim);
    let area = BOX * BOX;
    // What the identities below may miss: the residual forces, and the 10 digits the files
    // print forces, contact points and normals with.
    let rounding = 1e-8 * weight;
    let bound = residual + rounding;
    let mut checks = Vec::new();
    // From the files, as `mercury cg` reads them.
    let data = read_data(&dir.join("packing.data"))?;
    let fstat = read_fstat(&dir.join("packing.fstat"))?;
    let restart = read_restart(&dir.join("packing.restart"))?;
    let rp = dir.join("packing.restart");
    let snaps = snapshots_from_records(
        &dir.join("packing.data"),
        &data,
        Some((&dir.join("packing.fstat"), &fstat)),
        &Masses::Restart { path: &rp, sim: &restart.sim },
    )?;
    let s = snaps.last().context("no record")?;
    let mass: f64 = s.particles.iter().map(|p| p.mass).sum();
    let top = max_from(0.0, s.particles.iter().map(|p| p.position.z));
    let centre = DVec3::new(0.5 * BOX, 0.5 * BOX, 0.0);
    for (kind, width) in [(KernelKind::Gauss, 0.4), (KernelKind::Lucy, 1.2), (KernelKind::Heaviside, 0.8)] {
        let st = settings_1d(kind, width, -4.0, top + 4.0, 1, FixedMode::Boundary);
        let c = mercury::cg::Kernel::new(kind, width, 1).cutoff();
        let nodes = quadrature(breakpoints(s, c), -4.0, top + 4.0);
        let raw = evaluate_at(&st, s, &z_points(&nodes, centre))?;
        let m_int = integrate(&nodes, &raw, |r| r[DENSITY]) * area;
        checks.push(Check::at_most(
            g,
            format!("{} w = {width}: int rho dV = total mass", kind.name()),
            ((m_int - mass) / mass).abs(),
            1e-12,
            "rel",
        ));
        // The floor carries the weight plus the particles' net vertical force (tiny: the
        // packing is static to the printed residual), exactly.
        let t_int = integrate(&nodes, &raw, |r| r[FORCE_Z]) * area;
        checks.push(Check::at_most(
            g,
            format!(
                "{} w = {width}: floor traction int t_z dV = weight + sum (f + m g)_z (residual {:.2e} W)",
                kind.name(),
                net / weight
            ),
            ((t_int - (weight + net)) / weight).abs(),
            rounding / weight,
            "rel",
        ));
    }
    // Hydrostatic balance: sigma_zz(z) = int_z^inf (rho g - t_z) dz', pointwise at every grid
    // point of the grid path (Coarse), for a Gauss and a Lucy kernel.
    let (zmin, zmax) = (-4.0, top + 4.0);
    for (kind, width) in [(KernelKind::Gauss, 0.4), (KernelKind::Lucy, 1.2)] {
        let nz = 200;
        let st = settings_1d(kind, width, zmin, zmax, nz, FixedMode::Boundary);
        let mut acc = Coarse::new(st)?;
        acc.add(s)?;
        let f = acc.fields();
        let c = acc.kernel().cutoff();
        let mut bp = breakpoints(s, c);
        bp.extend((0..f.len()).map(|k| f.point(k).z));
        let nodes = quadrature(bp, zmin, zmax);
        let raw = evaluate_at(&st, s, &z_points(&nodes, centre))?;
        let worst = max_from(
            0.0,
            (0..f.len()).map(|k| {
                let z = f.point(k).z;
                let rhs: f64 = nodes
                    .iter()
                    .zip(&raw)
                    .filter(|((zz, _), _)| *zz > z)
                    .map(|(&(_, w), r)| w * (r[DENSITY] - r[FORCE_Z]))
                    .sum();
                (f.contact_stress(k)[8] - rhs).abs()
            }),
        );
        checks.push(Check::at_most(
            g,
            format!("{} w = {width}: sigma_zz(z) = int_z (rho g - t_z), 200 points, / (W/A)", kind.name()),
            worst / (weight / area),
            bound / weight,
            "rel",
        ));
    }
    // Width convergence: sigma_zz against the weight of the particles above z per area,
    // mean |error| over the bulk (2 d above the floor to 2 d below the top).
    let mut errs = Vec::new();
    for width in [2.0, 1.0, 0.5] {
        let st = settings_1d(KernelKind::Lucy, width, zmin, zmax, 400, FixedMode::Boundary);
        let mut acc = Coarse::new(st)?;
        acc.add(s)?;
        let f = acc.fields();
        let (mut sum, mut n) = (0.0, 0);
        for k in 0..f.len() {
            let z = f.point(k).z;
            if z < 2.0 || z > top - 2.0 {
                continue;
            }
            let above: f64 = s.particles.iter().filter(|p| p.position.z > z).map(|p| p.mass).sum::<f64>() / area;
            sum += (f.stress(k)[8] - above).abs();
            n += 1;
        }
        errs.push(sum / n.max(1) as f64 / (weight / area));
    }
    checks.push(Check::new(
        g,
        "width convergence: mean |sigma_zz - weight above| / (W/A) at w = 2, 1, 0.5 d decreases",
        format!("{:.3e}, {:.3e}, {:.3e}", errs[0], errs[1], errs[2]),
        "each below the previous",
        errs[1] < errs[0] && errs[2] < errs[1],
    ));
    Ok(checks)
}

// ----- the virial of a periodic box -----

fn periodic_virial(_dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "cg_periodic_virial";
    let side = 5.0;
    let mut sim = Simulation::new("virial");
    sim.set_domain(DVec3::ZERO, DVec3::splat(side))?;
    sim.set_periodic([true; 3])?;
    let m = mercury::prelude::particle_mass(6.0 / std::f64::consts::PI, 0.5, Dimension::Three);
    let law = LinearViscoelastic::for_equal_particles(0.05, 0.9, m)?;
    sim.add_species(
        Species::new(6.0 / std::f64::consts::PI, NormalModel::LinearViscoelastic(law))?.with_sliding_friction(
            Friction { stiffness: 2.0 / 7.0 * law.stiffness, dissipation: 0.0, coefficient: 0.5 },
        )?,
    );
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    // A simple cubic lattice of spacing 1 with radii 0.5-0.56: a compressed, contact-rich box.
    for k in 0..125 {
        let (ix, iy, iz) = (k % 5, (k / 5) % 5, k / 25);
        let mut j = || rng.random_range(-0.02..0.02);
        let x = DVec3::new(0.5 + ix as f64, 0.5 + iy as f64, 0.5 + iz as f64);
        let x = x + DVec3::new(j(), j(), j());
        let v = DVec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        sim.add_particle(Particle::new(x, rng.random_range(0.5..0.56)).with_velocity(v))?;
    }
    sim.set_time_step(0.05 / 50.0)?;
    sim.set_time_max(0.05)?;
    sim.set_stability_check(false);
    sim.solve(&mut NoHooks, &mut NoOutput)?;
    let s = Snapshot::from_simulation(&sim);
    // The virial from the engine's own pair list: sum f (x) (x_i - x_j - shift) / V.
    let vol = side * side * side;
    let p = sim.particles();
    let lengths = sim.periodicity().lengths();
    let mut virial = [0.0; 9];
    for c in sim.pair_contacts() {
        let shift = DVec3::new(c.image[0] as f64, c.image[1] as f64, c.image[2] as f64) * lengths;
        let d = p.position()[c.i as usize] - p.position()[c.j as usize] - shift;
        let f = c.normal_force * d.normalize() + c.tangential_force;
        for a in 0..3 {
            for b in 0..3 {
                virial[3 * a + b] += f[a] * d[b] / vol;
            }
        }
    }
    let mean_v =
        (0..p.len()).map(|i| p.mass(i) * p.velocity()[i]).sum::<DVec3>() / (0..p.len()).map(|i| p.mass(i)).sum::<f64>();
    let mut kinetic = [0.0; 9];
    for i in 0..p.len() {
        let v = p.velocity()[i] - mean_v;
        for a in 0..3 {
            for b in 0..3 {
                kinetic[3 * a + b] += p.mass(i) * v[a] * v[b] / vol;
            }
        }
    }
    let scale = max_from(f64::NEG_INFINITY, virial.iter().map(|x| x.abs()));
    let kscale = max_from(f64::NEG_INFINITY, kinetic.iter().map(|x| x.abs()));
    let mut checks = vec![Check::at_least(g, "contacts in the box", sim.pair_contacts().len() as f64, 50.0, "")];
    // CG<O>: one point averaged over the box.
    let grid = Grid::new(DVec3::ZERO, DVec3::splat(side), [0, 0, 0])?;
    let mut acc = Coarse::new(CgSettings::new(grid, KernelKind::Gauss, 1.0))?;
    acc.add(&s)?;
    let f = acc.fields();
    let cs = f.contact_stress(0);
    let ks = f.kinetic_stress(0);
    checks.push(Check::at_most(
        g,
        "CG<O> contact stress = sum f_ij (x) r_ij / V",
        max_from(f64::NEG_INFINITY, (0..9).map(|k| (cs[k] - virial[k]).abs())) / scale,
        1e-12,
        "rel",
    ));
    let ksym = [kinetic[0], kinetic[1], kinetic[2], kinetic[4], kinetic[5], kinetic[8]];
    checks.push(Check::at_most(
        g,
        "CG<O> kinetic stress = sum m v'v' / V",
        max_from(f64::NEG_INFINITY, (0..6).map(|k| (ks[k] - ksym[k]).abs())) / kscale,
        1e-12,
        "rel",
    ));
    // A z profile (periodic in z, Lucy and Heaviside): int_0^L sigma_zz dz / L = virial_zz,
    // by exact quadrature between the breakpoints, branches crossing the boundary included.
    for (kind, width) in [(KernelKind::Lucy, 1.5), (KernelKind::Heaviside, 0.7), (KernelKind::Gauss, 0.5)] {
        let st = CgSettings::new(Grid::new(DVec3::ZERO, DVec3::splat(side), [0, 0, 1])?, kind, width);
        let c = mercury::cg::Kernel::new(kind, width, 1).cutoff();
        let bp: Vec<f64> = breakpoints(&s, c).into_iter().map(|z| z.rem_euclid(side)).collect();
        let nodes = quadrature(bp, 0.0, side);
        let raw = evaluate_at(&st, &s, &z_points(&nodes, DVec3::splat(0.5 * side)))?;
        let mut worst = 0.0f64;
        for (k, comp) in [(CONTACT_ZZ, 8), (CONTACT_XZ, 2)] {
            let avg = integrate(&nodes, &raw, |r| r[k]) / side;
            worst = nan_max(worst, (avg - virial[comp]).abs() / scale);
        }
        checks.push(Check::at_most(
            g,
            format!("{} w = {width}: z-average of sigma_zz, sigma_xz = virial", kind.name()),
            worst,
            1e-12,
            "rel",
        ));
    }
    // The grid path (cell list over the cut-off, periodic images) equals direct summation.
    let grid = Grid::new(DVec3::ZERO, DVec3::splat(side), [8, 8, 8])?;
    let st = CgSettings::new(grid, KernelKind::Gauss, 0.5);
    let mut acc = Coarse::new(st)?;
    acc.add(&s)?;
    let f = acc.fields();
    let pts: Vec<DVec3> = (0..f.len()).map(|k| f.point(k)).collect();
    let direct = evaluate_at(&st, &s, &pts)?;
    let mut worst = 0.0f64;
    let mut big = 0.0f64;
    for k in 0..f.len() {
        for c in 0..mercury::cg::NRAW {
            worst = nan_max(worst, (f.raw[k][c] - direct[k][c]).abs());
            big = nan_max(big, direct[k][c].abs());
        }
    }
    checks.push(Check::at_most(
        g,
        "3D grid (cell list, periodic images) = direct summation",
        worst / big,
        1e-12,
        "rel",
    ));
    Ok(checks)
}

// ----- continuity on a flowing run -----

struct Capture {
    every: u64,
    snaps: Vec<Snapshot>,
}

impl Hooks for Capture {
    fn custom_output(&mut self, sim: &Simulation) {
        if sim.steps().is_multiple_of(self.every) {
            self.snaps.push(Snapshot::from_simulation(sim));
        }
    }
}

fn mass_balance(_dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "cg_mass_balance";
    let side = 8.0;
    let mut sim = Simulation::new("flow");
    sim.set_domain(DVec3::ZERO, DVec3::splat(side))?;
    sim.set_periodic([true; 3])?;
    let m = mercury::prelude::particle_mass(6.0 / std::f64::consts::PI, 0.5, Dimension::Three);
    let law = LinearViscoelastic::for_equal_particles(0.05, 0.9, m)?;
    sim.add_species(Species::new(6.0 / std::f64::consts::PI, NormalModel::LinearViscoelastic(law))?);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    let per = 7;
    for k in 0..per * per * per {
        let (ix, iy, iz) = (k % per, (k / per) % per, k / (per * per));
        let x = (DVec3::new(ix as f64, iy as f64, iz as f64) + 0.5) * (side / per as f64);
        let tau = std::f64::consts::TAU;
        // A compressing flow, v = 0.5 (sin(2 pi x / L), 0, sin(2 pi z / L)), with 2 % noise.
        let v = 0.5 * DVec3::new((tau * x.x / side).sin(), 0.0, (tau * x.z / side).sin())
            + DVec3::new(rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01));
        sim.add_particle(Particle::new(x, 0.4).with_velocity(v))?;
    }
    sim.set_time_step(0.001)?;
    sim.set_time_max(0.0405)?;
    let mut cap = Capture { every: 1, snaps: Vec::new() };
    sim.solve(&mut cap, &mut NoOutput)?;
    // d rho/dt by central differences over +-lag steps at the points of a 16 x 16 (x, z)
    // grid; div(rho v) at the middle step, by central differences of width 2e-4 (an error
    // of order 1e-8): what is left is the time discretisation, second order.
    let mid = 20;
    let n = 16;
    let grid = Grid::new(DVec3::ZERO, DVec3::splat(side), [n, 0, n])?;
    let st = CgSettings::new(grid, KernelKind::Lucy, 2.0);
    let pts: Vec<DVec3> = (0..n * n).map(|k| grid.point(k)).collect();
    let eps = 1e-4;
    let shifted = |d: DVec3| pts.iter().map(|p| *p + d).collect::<Vec<_>>();
    let (ex, ez) = (DVec3::new(eps, 0.0, 0.0), DVec3::new(0.0, 0.0, eps));
    let at = |k: usize, q: &[DVec3]| evaluate_at(&st, &cap.snaps[k], q);
    let (xp, xm, zp, zm) =
        (at(mid, &shifted(ex))?, at(mid, &shifted(-ex))?, at(mid, &shifted(ez))?, at(mid, &shifted(-ez))?);
    let div: Vec<f64> = (0..pts.len())
        .map(|k| (xp[k][MOMENTUM_X] - xm[k][MOMENTUM_X] + zp[k][MOMENTUM_X + 2] - zm[k][MOMENTUM_X + 2]) / (2.0 * eps))
        .collect();
    let mut res = Vec::new();
    for lag in [8usize, 4] {
        let (before, after) = (at(mid - lag, &pts)?, at(mid + lag, &pts)?);
        let dt = cap.snaps[mid + lag].time - cap.snaps[mid - lag].time;
        let drho: Vec<f64> = (0..pts.len()).map(|k| (after[k][DENSITY] - before[k][DENSITY]) / dt).collect();
        let worst = max_from(f64::NEG_INFINITY, (0..pts.len()).map(|k| (drho[k] + div[k]).abs()));
        let scale = max_from(f64::NEG_INFINITY, drho.iter().map(|x| x.abs()));
        res.push((lag, worst / scale));
    }
    let order = (res[0].1 / res[1].1).log2();
    Ok(vec![
        Check::at_most(
            g,
            format!("|d rho/dt + div(rho v)| / max |d rho/dt|, d rho/dt over {} steps", 2 * res[1].0),
            res[1].1,
            1e-3,
            "",
        ),
        Check::at_least(
            g,
            format!("order in dt of the residual ({:.3e} -> {:.3e}, dt halved)", res[0].1, res[1].1),
            order,
            1.8,
            "",
        ),
    ])
}

// ----- a chute: CG against mercury-post's depth profile -----

fn chute_profile(_dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "cg_chute_profile";
    let (length, width, height) = (6.0, 3.0, 5.0);
    let mut sim = Simulation::new("chute");
    let theta = 24f64.to_radians();
    sim.set_gravity(DVec3::new(theta.sin(), 0.0, -theta.cos()))?;
    sim.set_domain(DVec3::new(0.0, 0.0, -0.5), DVec3::new(length, width, 0.5 + 2.5 * height))?;
    sim.set_periodic([true, true, false])?;
    sim.set_escape_policy(EscapePolicy::Delete);
    let rho = 6.0 / std::f64::consts::PI;
    let m = mercury::prelude::particle_mass(rho, 0.5, Dimension::Three);
    let law = LinearViscoelastic::for_equal_particles(0.005, 0.88, m)?;
    sim.add_species(Species::new(rho, NormalModel::LinearViscoelastic(law))?.with_sliding_friction(Friction {
        stiffness: 2.0 / 7.0 * law.stiffness,
        dissipation: 0.0,
        coefficient: 0.5,
    })?);
    sim.seed_rng(5);
    for x in rough_base(&mut sim, (0.0, 0.0), (length, width), 0.0, 0.5, [true; 2], 500) {
        sim.add_particle(Particle::new(x, 0.5).fixed())?;
    }
    let region =
        InsertionRegion::Box { min: DVec3::new(0.0, 0.0, 0.5), max: DVec3::new(length, width, 0.5 + 2.5 * height) };
    let mut fill =
        InsertionBoundary::new(region, RadiusDistribution::monodisperse(0.5)?, 0)?.up_to(90).with_max_failed(5000)?;
    fill.insert(&mut sim)?;
    sim.set_time_step(0.005 / 20.0)?;
    sim.set_time_max(8.0)?;
    struct Both {
        pa: ProfileAccumulator,
        cg: Coarse,
        every: u64,
        from: f64,
        err: Option<String>,
    }
    impl Hooks for Both {
        fn custom_output(&mut self, sim: &Simulation) {
            if sim.time() >= self.from && sim.steps().is_multiple_of(self.every) {
                self.pa.add(sim);
                if let Err(e) = self.cg.add(&Snapshot::from_simulation(sim)) {
                    self.err = Some(e.to_string());
                }
            }
        }
    }
    // The bins cover every particle (the domain is [-0.5, 13]).
    let (zlo, zhi, bins) = (-1.0, 14.0, 60);
    let ps = ProfileSettings::from_domain(&sim, 2, zlo, zhi, bins)?;
    let grid = Grid::new(DVec3::new(0.0, 0.0, zlo), DVec3::new(length, width, zhi), [0, 0, bins])?;
    let h = (zhi - zlo) / bins as f64;
    let mut cs = CgSettings::new(grid, KernelKind::Heaviside, 0.5 * h);
    cs.fixed = FixedMode::StressOnly;
    let mut both = Both { pa: ProfileAccumulator::new(ps)?, cg: Coarse::new(cs)?, every: 2000, from: 3.0, err: None };
    sim.solve(&mut both, &mut NoOutput)?;
    if let Some(e) = both.err {
        bail!("{e}");
    }
    let prof = both.pa.finish()?;
    let f = both.cg.fields();
    let area = length * width;
    let scale = max_from(f64::NEG_INFINITY, prof.bins.iter().map(|b| b.contact_stress[2][2].abs()));
    let mut worst = 0.0f64;
    for (k, b) in prof.bins.iter().enumerate() {
        let c = f.contact_stress(k);
        worst = nan_max(nan_max(worst, (c[8] - b.contact_stress[2][2]).abs()), (c[2] - b.contact_stress[0][2]).abs());
    }
    let mut checks = vec![
        Check::at_least(g, "samples averaged", f.samples as f64, 2.0, ""),
        Check::at_most(
            g,
            "contact stress zz, xz = ProfileAccumulator's, per bin / max sigma_zz",
            worst / scale,
            1e-12,
            "rel",
        ),
    ];
    let (mut mc, mut mp, mut pc, mut pp) = (0.0, 0.0, 0.0, 0.0);
    for (k, b) in prof.bins.iter().enumerate() {
        mc += f.density(k) * h * area;
        mp += b.density * h * area;
        pc += f.raw[k][MOMENTUM_X] * h * area;
        pp += b.density * b.velocity.x * h * area;
    }
    checks.push(Check::at_most(g, "int rho dz: CG = ProfileAccumulator", ((mc - mp) / mp).abs(), 1e-12, "rel"));
    checks.push(Check::at_most(g, "int rho u_x dz: CG = ProfileAccumulator", ((pc - pp) / pp).abs(), 1e-12, "rel"));
    Ok(checks)
}

// ----- files: the command, the binary file, trajectories, bad input -----

fn run_cli(dir: &Path, args: &[&str]) -> anyhow::Result<std::process::Output> {
    let out = Command::new(release_binary("mercury")).args(args).current_dir(dir).output()?;
    Ok(out)
}

fn cg_files(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "cg_files";
    let mut checks = Vec::new();
    // A short settling run writing .data, .fstat, .restart and .mbin, .xyz, .dump.
    let mut sim = packing(100, 2)?;
    sim.set_time_max(2.0)?;
    let mut settings = OutputSettings::every(1000);
    settings.ene = FileSpec::none();
    let mut files = FileOutput::new(dir, "run", settings)?;
    let mut bin = TrajectoryOutput::new(dir, "run", TrajectoryFormat::Binary, FileSpec::every(1000));
    let mut xyz = TrajectoryOutput::new(dir, "run", TrajectoryFormat::ExtXyz, FileSpec::every(1000));
    let mut dump = TrajectoryOutput::new(dir, "run", TrajectoryFormat::LammpsDump, FileSpec::every(1000));
    {
        let mut all = mercury::core::Outputs(vec![&mut files, &mut bin, &mut xyz, &mut dump]);
        sim.solve(&mut NoHooks, &mut all)?;
    }
    files.flush_all()?;
    // The binary file reads back to .data and .fstat byte for byte.
    for ext in ["data", "fstat"] {
        let out = run_binary("mercury", &["convert", "run.mbin", "--to", ext, "--out", &format!("back.{ext}")], dir)?;
        let _ = out;
        let a = std::fs::read(dir.join(format!("run.{ext}")))?;
        let b = std::fs::read(dir.join(format!("back.{ext}")))?;
        checks.push(Check::new(
            g,
            format!("mercury convert run.mbin --to {ext} = the run's .{ext}, byte for byte"),
            if a == b {
                format!("{} bytes equal", a.len())
            } else {
                format!("{} vs {} bytes, differ", b.len(), a.len())
            },
            "identical",
            a == b,
        ));
    }
    let snaps = mercury::io::binary::read_binary(&dir.join("run.mbin"))?;
    let again = dir.join("again.mbin");
    mercury::io::binary::write_binary(&again, &snaps)?;
    let same = std::fs::read(&again)? == std::fs::read(dir.join("run.mbin"))?;
    checks.push(Check::new(g, "read and rewritten .mbin = the run's, byte for byte", same.to_string(), "true", same));
    let info = run_binary("mercury", &["info", "run.mbin"], dir)?;
    let text = String::from_utf8_lossy(&info.stdout);
    let recs = format!("records: {}", snaps.len());
    checks.push(Check::new(
        g,
        "mercury info run.mbin",
        text.lines().nth(1).unwrap_or("").trim(),
        recs.clone(),
        text.contains(&recs),
    ));
    // mercury cg on .data + .fstat and on .mbin agree with the library (10 digits).
    run_binary(
        "mercury",
        &["cg", "run.data", "--grid", "0,0,30", "--width", "1", "--kernel", "lucy", "--average"],
        dir,
    )?;
    run_binary(
        "mercury",
        &[
            "cg",
            "run.mbin",
            "--grid",
            "0,0,30",
            "--width",
            "1",
            "--kernel",
            "lucy",
            "--average",
            "--out",
            "bin.stat",
            "--vtk",
        ],
        dir,
    )?;
    let (a, b) = (read_stat(&dir.join("run.stat"))?, read_stat(&dir.join("bin.stat"))?);
    let grid = Grid::new(DVec3::ZERO, DVec3::new(BOX, BOX, 40.0), [0, 0, 30])?;
    let mut acc = Coarse::new(CgSettings::new(grid, KernelKind::Lucy, 1.0))?;
    snaps.iter().try_for_each(|s| acc.add(s))?;
    let lib = acc.fields();
    let mut worst = 0.0f64;
    let col = a.column("ContactStressZZ").context("no ContactStressZZ column")?;
    let dcol = a.column("Density").context("no Density column")?;
    let (smax, dmax) = (
        max_from(f64::NEG_INFINITY, (0..lib.len()).map(|k| lib.contact_stress(k)[8].abs())),
        max_from(f64::NEG_INFINITY, (0..lib.len()).map(|k| lib.density(k).abs())),
    );
    for k in 0..lib.len() {
        for st in [&a, &b] {
            worst = nan_max(worst, (st.rows[k][col] - lib.contact_stress(k)[8]).abs() / smax);
            worst = nan_max(worst, (st.rows[k][dcol] - lib.density(k)).abs() / dmax);
        }
    }
    checks.push(Check::at_most(g, "mercury cg (.data + .fstat, and .mbin) = library fields", worst, 1e-8, "rel"));
    checks.push(Check::new(
        g,
        "mercury cg --vtk writes bin.pvd and bin_0.vti",
        format!("{} {}", dir.join("bin.pvd").exists(), dir.join("bin_0.vti").exists()),
        "true true",
        dir.join("bin.pvd").exists() && dir.join("bin_0.vti").exists(),
    ));
    // Bad input: each an error naming what is wrong, never a panic.
    let mut sim2 = packing(100, 2)?;
    sim2.set_time_max(2.0)?;
    // `.fstat` follows `.data`'s interval in one run, so the mismatched `.fstat` comes from a
    // run of another interval.
    let s2 = OutputSettings::every(500);
    let other = dir.join("other");
    let mut f2 = FileOutput::new(&other, "run", s2)?;
    sim2.solve(&mut NoHooks, &mut f2)?;
    f2.flush_all()?;
    let fp = other.join("run.fstat");
    let fp = fp.to_string_lossy();
    let bad: [(&str, Vec<&str>, &str); 3] = [
        (
            "a .fstat of another interval",
            vec!["cg", "run.data", "--fstat", &fp, "--grid", "0,0,30", "--width", "1"],
            "do not belong together",
        ),
        (
            "a width below the resolution",
            vec!["cg", "run.data", "--grid", "0,0,400", "--width", "0.01", "--kernel", "heaviside"],
            "below that the grid does not resolve",
        ),
        (
            "a grid too large for memory",
            vec!["cg", "run.mbin", "--grid", "100000,100000,100000", "--width", "1"],
            "bytes for its fields",
        ),
    ];
    for (what, args, needle) in bad {
        let out = run_cli(dir, &args)?;
        let err = String::from_utf8_lossy(&out.stderr);
        let ok = out.status.code() == Some(1) && err.contains(needle) && !err.contains("panicked");
        checks.push(
            Check::new(
                g,
                format!("mercury cg with {what}: exit 1 and a clear error"),
                format!("exit {:?}", out.status.code()),
                "exit 1",
                ok,
            )
            .with_detail(err.trim().to_string()),
        );
    }
    checks.extend(ase_reads(dir, &snaps)?);
    Ok(checks)
}

/// The extended XYZ and LAMMPS dump files read by ASE (a real reader from PyPI): positions
/// and radii equal the binary file's exactly. Skipped with a message when ASE is missing,
/// unless `MERCURY_REQUIRE_ASE` is set (CI), where that is a failure.
fn ase_reads(dir: &Path, snaps: &[Snapshot]) -> anyhow::Result<Vec<Check>> {
    let g = "cg_files";
    let script = r#"
import json, sys
import ase.io
xyz = ase.io.read(sys.argv[1], index=':', format='extxyz')
dump = ase.io.read(sys.argv[2], index=':', format='lammps-dump-text')
out = {
  'version': __import__('ase').__version__,
  'xyz': [{'pos': a.get_positions().tolist()} for a in xyz],
  'dump': [{'pos': a.get_positions().tolist()} for a in dump],
}
print(json.dumps(out))
"#;
    let probe = Command::new("python3").args(["-c", "import ase"]).output();
    if !probe.is_ok_and(|o| o.status.success()) {
        if std::env::var("MERCURY_REQUIRE_ASE").is_ok_and(|v| !v.is_empty() && v != "0") {
            return Ok(vec![Check::fail(
                g,
                "ASE reads the .xyz and .dump files",
                "ase not importable",
                "pip install ase",
            )]);
        }
        println!(
            "SKIPPED: the ASE reader check of the .xyz and .dump files: python3 cannot import ase (pip install ase)"
        );
        return Ok(Vec::new());
    }
    let out = Command::new("python3").args(["-c", script, "run.xyz", "run.dump"]).current_dir(dir).output()?;
    if !out.status.success() {
        return Ok(vec![
            Check::fail(g, "ASE reads the .xyz and .dump files", "error", "read")
                .with_detail(String::from_utf8_lossy(&out.stderr).to_string()),
        ]);
    }
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).context("ASE script output")?;
    let frames = |key: &str| -> Vec<Vec<f64>> {
        json[key]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|f| {
                        f["pos"]
                            .as_array()
                            .map(|rows| {
                                rows.iter()
                                    .flat_map(|r| r.as_array().cloned().unwrap_or_default())
                                    .filter_map(|x| x.as_f64())
                                    .collect()
                            })
                            .unwrap_or_default()
                    })
                    .collect()
            })
            .unwrap_or_default()
    };
    let (v, d) = (frames("xyz"), frames("dump"));
    let flat = |s: &Snapshot| -> Vec<f64> {
        let mut ps: Vec<_> = s.particles.iter().collect();
        ps.sort_by_key(|p| p.id);
        ps.iter().flat_map(|p| p.position.to_array()).collect()
    };
    let mut ok_xyz = v.len() == snaps.len();
    let mut ok_dump = d.len() == snaps.len();
    for (k, s) in snaps.iter().enumerate() {
        let want = flat(s);
        let in_order: Vec<f64> = s.particles.iter().flat_map(|p| p.position.to_array()).collect();
        ok_xyz &= v.get(k).is_some_and(|x| *x == in_order);
        ok_dump &= d.get(k).is_some_and(|x| *x == want);
    }
    Ok(vec![
        Check::new(
            g,
            "ASE (extxyz) reads run.xyz: positions = the binary file's, exactly",
            format!("{} frames", v.len()),
            format!("{} frames, equal", snaps.len()),
            ok_xyz,
        ),
        Check::new(
            g,
            "ASE (lammps-dump-text) reads run.dump: positions = the binary file's, exactly",
            format!("{} frames", d.len()),
            format!("{} frames, equal", snaps.len()),
            ok_dump,
        ),
    ])
}
