//! Contact-law verification through the engine: the Chung & Ooi (2011) benchmark tests 1-8
//! (contact-verification.md section 1) and one closed-form or conservation check per law,
//! each scene built with the `mercury` API and run by [`Simulation::solve`] (velocity Verlet,
//! neighbour list, walls, rotation), measured with a `Hooks::custom_output` recorder or from
//! the final state, and compared with closed forms (`crate::physics`) and the digitised curves
//! in `testdata/chung_ooi/` (copied from the project's shared reference data).
//!
//! **Set-up of the Chung & Ooi tests.** Hertz without tensile force (the rigid-body theory of
//! the oblique tests assumes compressive normal force; contact-verification.md 1.3) with the
//! dissipation that gives the requested restitution ([`hertz_dissipation_without_tension`]),
//! Hertz-Mindlin no-slip friction `k_t = 8 G* sqrt(R* delta)` with tangential dissipation
//! `sqrt(2/3) d`. Species moduli are those of two bodies of the material (`E/(2(1 - nu^2))`,
//! `G/(2(2 - nu))`), so the engine's harmonic-mean mixing gives the exact two-material `E*`
//! and `G*`. The "rigid" plane is an [`InfiniteWall`] at z = 0 (normal `-z`, into the wall)
//! whose species is the sphere's material with `E_wall = 1000 E` (as Yade does); the closed
//! forms use the same pair (`E* = [(1-nu^2)/E + (1-nu^2)/(1000 E)]^-1`, which shifts the
//! Hertz values by less than 0.05 % from the rigid plane's). Test 8's large sphere is
//! Kratos' (E and rho times 1000). Gravity off, dt = t_c/200 (t_c: the elastic closed-form
//! contact time at the normal approach speed), contact onset 3.37 steps after the start (an
//! arbitrary phase). Post-impact values are read after the contact has ended.
//!
//! **Soft checks** ([`Check::soft`], never failing): the stick / micro-slip parts of the
//! digitised curves (test 5 for `x < 6`, test 6 for `chi > 1`, test 8 case A) depend on the
//! tangential model of the code that produced them, which the paper's figures do not pin
//! down; the law-level tests (crates/mercury-contact/tests/chung_ooi.rs) found them mutually
//! irreconcilable with any one no-slip Mindlin law. Also soft, each next to a hard check of the
//! same quantity: a closed form that assumes the lever arm `R` where the engine's torque uses
//! `R - delta/2` (test 5 `y2`; hard: the closed form with the engine's lever), the raw time axis
//! of the digitised F(t) (tests 1, 2; hard: registered within 1 % of t_c), and test 4's omega'
//! at 5 deg, where the digitised curves contradict each other (see [`chung_ooi_t4`]).
//!
//! **Run time.** Every scene is one or two spheres: all cases together take about a second in
//! release (dt = t_c/200 for the impacts, 1e-6 s and up to 214k steps for the plane scenes).

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail, ensure};
use mercury::contact::{HertzViscoelastic, hertz_dissipation_without_tension};
use mercury::core::{Hooks, Integrator, NoOutput};
use mercury::io::{FileSpec, read_ene};
use mercury::prelude::*;

use mercury::check::{min_from, nan_max, worst};

use crate::cases::Case;
use crate::physics::{
    HertzImpact, effective_modulus, hertz_impact, linear_collision, luding_restitution, oblique_sliding,
    walton_braun_restitution,
};
use crate::report::Check;
use crate::stability::{AdhesiveLaw, adhesive_worst_over_phases};
use crate::util::workspace_root;

/// The cases of this module, in the order they run.
pub fn cases() -> Vec<Case> {
    vec![
        Case { name: "chung_ooi_t1", gold: false, long: false, run: chung_ooi_t1 },
        Case { name: "chung_ooi_t2", gold: false, long: false, run: chung_ooi_t2 },
        Case { name: "chung_ooi_t3", gold: false, long: false, run: chung_ooi_t3 },
        Case { name: "chung_ooi_t4", gold: false, long: false, run: chung_ooi_t4 },
        Case { name: "chung_ooi_t5", gold: false, long: false, run: chung_ooi_t5 },
        Case { name: "chung_ooi_t6", gold: false, long: false, run: chung_ooi_t6 },
        Case { name: "chung_ooi_t7", gold: false, long: false, run: chung_ooi_t7 },
        Case { name: "chung_ooi_t8", gold: false, long: false, run: chung_ooi_t8 },
        Case { name: "law_linear", gold: false, long: false, run: law_linear },
        Case { name: "law_sliding_to_rolling", gold: false, long: false, run: law_sliding_to_rolling },
        Case { name: "law_rolling_friction", gold: false, long: false, run: law_rolling_friction },
        Case { name: "law_torsion_friction", gold: false, long: false, run: law_torsion_friction },
        Case { name: "law_adhesion", gold: false, long: false, run: law_adhesion },
        Case { name: "law_jkr", gold: false, long: false, run: law_jkr },
        Case { name: "law_plastic", gold: false, long: false, run: law_plastic },
        Case { name: "law_hertz_tsuji", gold: false, long: false, run: law_hertz_tsuji },
        Case { name: "ene_tangential_spring", gold: false, long: false, run: ene_tangential_spring },
    ]
}

// ===== reference data =====

/// `testdata/chung_ooi` in the workspace.
pub fn validation_dir() -> PathBuf {
    workspace_root().join("testdata").join("chung_ooi")
}

/// Reads the block of a digitised file whose `#Name` line contains `block` (the first block
/// for `""`): `#` header lines, `#Name` block starts, points separated by commas or blanks.
pub(crate) fn curve(file: &str, block: &str) -> anyhow::Result<Vec<(f64, f64)>> {
    let path = validation_dir().join(file);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "reading the digitised Chung & Ooi curve {} (the reference data of contact-verification.md \
             section 6 are kept in testdata/chung_ooi)",
            path.display()
        )
    })?;
    let mut blocks: Vec<(String, Vec<(f64, f64)>)> = vec![(String::new(), Vec::new())];
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        if let Some(rest) = l.strip_prefix('#') {
            if !rest.is_empty() && !rest.starts_with(' ') {
                blocks.push((rest.trim().to_string(), Vec::new()));
            }
            continue;
        }
        let v: Vec<f64> = l
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}:{}: not a number pair: {l}", path.display(), n + 1))?;
        ensure!(v.len() == 2, "{}:{}: expected two numbers, got {l}", path.display(), n + 1);
        blocks.last_mut().expect("at least one block").1.push((v[0], v[1]));
    }
    blocks
        .into_iter()
        .filter(|(_, p)| !p.is_empty())
        .find(|(name, _)| name.contains(block))
        .map(|(_, p)| p)
        .with_context(|| format!("{}: no block '{block}'", path.display()))
}

/// Linear interpolation of `points` at `x`; `None` outside their range.
pub(crate) fn interpolate(points: &[(f64, f64)], x: f64) -> Option<f64> {
    points.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        ((x0 <= x && x <= x1) || (x1 <= x && x <= x0))
            .then(|| if x1 == x0 { y0 } else { y0 + (y1 - y0) * (x - x0) / (x1 - x0) })
    })
}

/// Mass of a solid sphere.
fn sphere_mass(rho: f64, r: f64) -> f64 {
    rho * 4.0 / 3.0 * PI * r.powi(3)
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn write_table(dir: &Path, file: &str, text: &str) -> anyhow::Result<()> {
    let path = dir.join(file);
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
}

// ===== materials and species =====

/// A material of contact-verification.md table 1.1: Young's modulus (Pa), Poisson ratio,
/// density (kg/m^3).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Material {
    /// Name in tables.
    pub(crate) name: &'static str,
    /// Young's modulus (Pa).
    pub(crate) e: f64,
    /// Poisson ratio.
    pub(crate) nu: f64,
    /// Density (kg/m^3).
    pub(crate) rho: f64,
}

const GLASS: Material = Material { name: "glass", e: 4.8e10, nu: 0.20, rho: 2800.0 };
const LIMESTONE: Material = Material { name: "limestone", e: 2.0e10, nu: 0.25, rho: 2500.0 };
const AL_ALLOY_T2: Material = Material { name: "Al alloy", e: 7.0e10, nu: 0.30, rho: 2699.0 };
const MG_ALLOY: Material = Material { name: "Mg alloy", e: 4.0e10, nu: 0.35, rho: 1800.0 };
const AL_OXIDE: Material = Material { name: "Al oxide", e: 3.8e11, nu: 0.23, rho: 4000.0 };
const CAST_IRON: Material = Material { name: "cast iron", e: 1.0e11, nu: 0.25, rho: 7000.0 };
pub(crate) const AL_ALLOY: Material = Material { name: "Al alloy", e: 7.0e10, nu: 0.33, rho: 2700.0 };
pub(crate) const STEEL: Material = Material { name: "steel", e: 2.08e11, nu: 0.30, rho: 7850.0 };
pub(crate) const POLYETHYLENE: Material = Material { name: "polyethylene", e: 1.0e9, nu: 0.40, rho: 1400.0 };
const NYLON: Material = Material { name: "nylon", e: 2.5e9, nu: 0.40, rho: 1000.0 };
const COPPER: Material = Material { name: "copper", e: 1.2e11, nu: 0.35, rho: 8900.0 };

/// Yade's "rigid" wall: the sphere's material, 1000 times stiffer.
pub(crate) const WALL_STIFFNESS_FACTOR: f64 = 1000.0;

impl Material {
    /// Mass of a sphere of radius `r`.
    pub(crate) fn mass(&self, r: f64) -> f64 {
        self.rho * 4.0 / 3.0 * PI * r.powi(3)
    }

    /// The same material `factor` times stiffer (and `density_factor` times denser).
    pub(crate) fn scaled(self, factor: f64, density_factor: f64) -> Self {
        Self { e: self.e * factor, rho: self.rho * density_factor, ..self }
    }

    /// The engine's species: Hertz without tension with dissipation `d`, Mindlin friction
    /// `mu` (none for `mu = 0`) with tangential dissipation `sqrt(2/3) d`.
    fn species(&self, d: f64, mu: f64) -> anyhow::Result<Species> {
        let e_species = self.e / (2.0 * (1.0 - self.nu * self.nu));
        let normal = HertzViscoelastic::new(e_species, d)?.with_no_tension(true);
        let s = Species::new(self.rho, normal.into())?;
        if mu == 0.0 {
            return Ok(s);
        }
        let g_species = self.e / (2.0 * (1.0 + self.nu)) / (2.0 * (2.0 - self.nu));
        Ok(s.with_mindlin_friction(Mindlin {
            shear_modulus: g_species,
            dissipation: (2.0f64 / 3.0).sqrt() * d,
            coefficient: mu,
        })?)
    }
}

/// E* of a sphere of `m` against the wall of [`WALL_STIFFNESS_FACTOR`].
pub(crate) fn wall_e_star(m: Material) -> f64 {
    effective_modulus(m.e, m.nu, WALL_STIFFNESS_FACTOR * m.e, m.nu)
}

/// The closed-form elastic impact of a sphere of `m` on the wall at normal speed `v`.
pub(crate) fn wall_hertz(m: Material, r: f64, v: f64) -> HertzImpact {
    hertz_impact(wall_e_star(m), r, m.mass(r), v)
}

// ===== running impacts through the engine =====

/// Contact onset after this many steps (an arbitrary phase within a step).
pub(crate) const ONSET_STEPS: f64 = 3.37;
/// Time steps per elastic contact time in the Chung & Ooi tests (contact-verification.md:
/// dt <= t_c/100, <= t_c/200 for the contact-time check).
pub(crate) const STEPS_PER_TC: f64 = 200.0;

/// One sample of a binary contact, taken at every output (the start of every step: the
/// state at time t with the forces computed for it).
#[derive(Debug, Clone, Copy)]
struct Sample {
    t: f64,
    overlap: f64,
    normal_force: f64,
}

/// The two bodies of a binary contact: particle 0 and the wall `z = 0`, or particles 0, 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pair {
    Wall,
    Spheres,
}

/// Records [`Sample`]s and stops the run once the contact has begun and ended.
struct Recorder {
    pair: Pair,
    samples: Vec<Sample>,
    started: bool,
    ended: bool,
}

impl Recorder {
    fn new(pair: Pair) -> Self {
        Self { pair, samples: Vec::new(), started: false, ended: false }
    }
}

impl Hooks for Recorder {
    fn custom_output(&mut self, sim: &Simulation) {
        let p = sim.particles();
        let (overlap, contact) = match self.pair {
            Pair::Wall => (p.radius()[0] - p.position()[0].z, sim.wall_contacts().first().map(|c| c.normal_force)),
            Pair::Spheres => (
                p.radius()[0] + p.radius()[1] - (p.position()[1] - p.position()[0]).length(),
                sim.pair_contacts().first().map(|c| c.normal_force),
            ),
        };
        self.samples.push(Sample { t: sim.time(), overlap, normal_force: contact.unwrap_or(0.0) });
        self.started |= contact.is_some();
        if self.started && contact.is_none() {
            self.ended = true;
        }
    }

    fn continue_solve(&mut self, _: &Simulation) -> bool {
        !self.ended
    }
}

/// Runs `sim` until its binary contact has ended; returns the samples.
fn run_contact(sim: &mut Simulation, pair: Pair) -> anyhow::Result<Vec<Sample>> {
    let mut rec = Recorder::new(pair);
    sim.solve(&mut rec, &mut NoOutput)?;
    ensure!(rec.ended, "the contact did not end before t = {:e}", sim.time_max());
    Ok(rec.samples)
}

/// A sphere of radius `r` and species `sphere` above the wall `z = 0` of species `wall`,
/// with velocity `v` (v.z < 0) and spin `w`, touching after [`ONSET_STEPS`]; run through the
/// contact. Returns the simulation (final state) and the samples.
fn wall_impact(
    sphere: Species,
    wall: Species,
    r: f64,
    v: DVec3,
    w: DVec3,
    dt: f64,
) -> anyhow::Result<(Simulation, Vec<Sample>)> {
    let mut sim = Simulation::new("impact");
    sim.set_domain(DVec3::splat(-2.0 * r), DVec3::splat(2.0 * r))?;
    sim.set_time_step(dt)?;
    let s = sim.add_species(sphere);
    let sw = sim.add_species(wall);
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?.with_species(sw))?;
    let z0 = r + ONSET_STEPS * dt * -v.z;
    sim.add_particle(
        Particle::new(DVec3::new(0.0, 0.0, z0), r).with_species(s).with_velocity(v).with_angular_velocity(w),
    )?;
    // The contact lasts about STEPS_PER_TC steps (t_c/dt at worst 2x for the damped laws).
    sim.set_time_max((ONSET_STEPS + 20.0 * STEPS_PER_TC) * dt)?;
    let samples = run_contact(&mut sim, Pair::Wall)?;
    Ok((sim, samples))
}

/// Two spheres (radius, species, velocity, spin) approaching along x, touching after
/// [`ONSET_STEPS`]: sphere 0 at the origin side (-x), sphere 1 on +x.
fn pair_impact(
    a: (f64, Species, DVec3, DVec3),
    b: (f64, Species, DVec3, DVec3),
    dt: f64,
    centre_a: DVec3,
) -> anyhow::Result<(Simulation, Vec<Sample>)> {
    let mut sim = Simulation::new("impact");
    let span = 4.0 * (a.0 + b.0);
    sim.set_domain(centre_a - DVec3::splat(span), centre_a + DVec3::splat(span))?;
    sim.set_time_step(dt)?;
    let sa = sim.add_species(a.1);
    let sb = sim.add_species(b.1);
    let v_approach = a.2.x - b.2.x;
    let gap = ONSET_STEPS * dt * v_approach;
    let xb = centre_a + DVec3::new(a.0 + b.0 + gap, 0.0, 0.0);
    sim.add_particle(Particle::new(centre_a, a.0).with_species(sa).with_velocity(a.2).with_angular_velocity(a.3))?;
    sim.add_particle(Particle::new(xb, b.0).with_species(sb).with_velocity(b.2).with_angular_velocity(b.3))?;
    sim.set_time_max((ONSET_STEPS + 20.0 * STEPS_PER_TC) * dt)?;
    let samples = run_contact(&mut sim, Pair::Spheres)?;
    Ok((sim, samples))
}

/// Contact duration: from the first upward to the last downward zero crossing of the
/// overlap, interpolated linearly between samples.
fn contact_time(s: &[Sample]) -> anyhow::Result<f64> {
    let cross = |p: &Sample, q: &Sample| p.t + (q.t - p.t) * p.overlap / (p.overlap - q.overlap);
    let start = s.windows(2).find(|w| w[0].overlap <= 0.0 && w[1].overlap > 0.0).map(|w| cross(&w[0], &w[1]));
    let end = s.windows(2).rev().find(|w| w[0].overlap > 0.0 && w[1].overlap <= 0.0).map(|w| cross(&w[0], &w[1]));
    match (start, end) {
        (Some(a), Some(b)) => Ok(b - a),
        _ => bail!("no complete contact in the samples"),
    }
}

/// Largest sample of `f`, refined by the parabola through it and its neighbours.
fn peak(s: &[Sample], f: impl Fn(&Sample) -> f64) -> f64 {
    let k = (0..s.len()).max_by(|&a, &b| f(&s[a]).total_cmp(&f(&s[b]))).unwrap_or(0);
    if k == 0 || k + 1 >= s.len() {
        return f(&s[k]);
    }
    let (a, b, c) = (f(&s[k - 1]), f(&s[k]), f(&s[k + 1]));
    let curv = a - 2.0 * b + c;
    if curv >= 0.0 { b } else { b - (a - c).powi(2) / (8.0 * curv) }
}

/// Velocity of the contact point of a sphere (centre velocity `v`, spin `w`, lever `a`)
/// touching along `-n` (n: unit normal from the partner to the sphere).
pub(crate) fn contact_point_velocity(v: DVec3, w: DVec3, a: f64, n: DVec3) -> DVec3 {
    v - (w * a).cross(n)
}

// ===== Chung & Ooi tests 1 and 2: elastic normal impact =====

/// The checks of contact-verification.md 1.2 for one elastic impact: closed forms (delta_max,
/// F_max 0.5 %, t_c 1 %, |v_out|/|v_in| 1e-4, hysteresis 0.1 % of the peak energy) and the
/// digitised F(t) and F(delta) (3 % of F_max).
fn elastic_impact_checks(
    g: &str,
    label: &str,
    s: &[Sample],
    cf: &HertzImpact,
    speed_ratio: f64,
    f_of_t: &[(f64, f64)],
    f_of_d: &[(f64, f64)],
) -> anyhow::Result<Vec<Check>> {
    let d_max = peak(s, |p| p.overlap);
    let f_max = peak(s, |p| p.normal_force);
    let tc = contact_time(s)?;
    let mut c = vec![
        Check::at_most(
            g,
            format!("{label}: delta_max vs closed form {:.2} um", cf.max_overlap * 1e6),
            rel(d_max, cf.max_overlap),
            5e-3,
            "rel",
        ),
        Check::at_most(
            g,
            format!("{label}: F_max vs closed form {:.0} N", cf.max_force),
            rel(f_max, cf.max_force),
            5e-3,
            "rel",
        ),
        Check::at_most(
            g,
            format!("{label}: t_c vs closed form {:.2} us", cf.contact_time * 1e6),
            rel(tc, cf.contact_time),
            1e-2,
            "rel",
        ),
        Check::at_most(g, format!("{label}: |v_out|/|v_in| - 1"), (speed_ratio - 1.0).abs(), 1e-4, ""),
    ];
    // Hysteresis: the work of the contact force over the closed loop (trapezoids in delta).
    let loop_work: f64 =
        s.windows(2).map(|w| 0.5 * (w[0].normal_force + w[1].normal_force) * (w[1].overlap - w[0].overlap)).sum();
    let peak_energy = 0.4 * cf.max_force * cf.max_overlap;
    c.push(Check::at_most(
        g,
        format!("{label}: hysteresis / peak elastic energy"),
        (loop_work / peak_energy).abs(),
        1e-3,
        "",
    ));
    // Digitised F(t) (us, kN) from the start of the contact.
    let t0 = s
        .windows(2)
        .find(|w| w[0].overlap <= 0.0 && w[1].overlap > 0.0)
        .map(|w| w[0].t + (w[1].t - w[0].t) * w[0].overlap / (w[0].overlap - w[1].overlap))
        .context("no contact start")?;
    let sim_t: Vec<(f64, f64)> = s.iter().map(|p| ((p.t - t0) * 1e6, nan_max(p.normal_force, 0.0) * 1e-3)).collect();
    let worst_at = |shift: f64| {
        worst(f_of_t.iter().filter_map(|&(t, f)| interpolate(&sim_t, t + shift).map(|fs| (fs - f).abs()))) * 1e3
            / cf.max_force
    };
    // The digitised time axes may be offset by a fraction of a microsecond (the PySPH limestone
    // curve lags the exact solution by about 0.55 us, 1 % of t_c, also against the closed
    // form): the hard check registers the axis within +-1 % of t_c, the raw comparison is soft.
    let span = 0.01 * cf.contact_time * 1e6;
    let registered = min_from(f64::INFINITY, (-50..=50).map(|k| worst_at(span * k as f64 / 50.0)));
    c.push(Check::soft(g, format!("{label}: digitised F(t), raw time axis: max |dF|/F_max"), worst_at(0.0), 0.03, ""));
    c.push(Check::at_most(
        g,
        format!("{label}: digitised F(t), axis registered +-1% t_c: max |dF|/F_max"),
        registered,
        0.03,
        "",
    ));
    if !f_of_d.is_empty() {
        let imax = (0..s.len()).max_by(|&a, &b| s[a].overlap.total_cmp(&s[b].overlap)).unwrap_or(0);
        let loading: Vec<(f64, f64)> = s[..=imax].iter().map(|p| (p.overlap * 1e6, p.normal_force * 1e-3)).collect();
        let worst = worst(f_of_d.iter().filter_map(|&(d, f)| interpolate(&loading, d).map(|fs| (fs - f).abs())));
        c.push(Check::at_most(
            g,
            format!("{label}: digitised F(delta): max |dF|/F_max"),
            worst * 1e3 / cf.max_force,
            0.03,
            "",
        ));
    }
    Ok(c)
}

fn samples_table(s: &[Sample]) -> String {
    let mut t = String::from("# t overlap normal_force\n");
    for p in s {
        let _ = writeln!(t, "{:e} {:e} {:e}", p.t, p.overlap, p.normal_force);
    }
    t
}

/// Test 1: two identical spheres (R = 10 mm) head on at 20 m/s relative speed, elastic.
fn chung_ooi_t1(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t1";
    let mut checks = Vec::new();
    for (m, f_t, f_d) in [
        (GLASS, curve("co_t1_glass_F_kN_vs_t_us.dat", "")?, curve("co_t1_glass_F_kN_vs_delta_um.dat", "")?),
        (LIMESTONE, curve("co_t1_limestone_F_kN_vs_t_us.csv", "")?, Vec::new()),
    ] {
        let r = 0.01;
        let cf = hertz_impact(effective_modulus(m.e, m.nu, m.e, m.nu), 0.5 * r, 0.5 * m.mass(r), 20.0);
        let dt = cf.contact_time / STEPS_PER_TC;
        let s = m.species(0.0, 0.0)?;
        let a = (r, s.clone(), DVec3::new(10.0, 0.0, 0.0), DVec3::ZERO);
        let b = (r, s, DVec3::new(-10.0, 0.0, 0.0), DVec3::ZERO);
        let (sim, samples) = pair_impact(a, b, dt, DVec3::ZERO)?;
        let v = sim.particles().velocity();
        let ratio = (v[1].x - v[0].x) / 20.0;
        write_table(dir, &format!("samples_{}.txt", m.name.replace(' ', "_")), &samples_table(&samples))?;
        checks.extend(elastic_impact_checks(g, m.name, &samples, &cf, ratio, &f_t, &f_d)?);
    }
    Ok(checks)
}

/// Test 2: a sphere (R = 0.1 m) hits the wall normally at 0.2 m/s, elastic.
fn chung_ooi_t2(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t2";
    let mut checks = Vec::new();
    for (m, f_t, f_d) in [
        (AL_ALLOY_T2, curve("co_t2_al_F_kN_vs_t_us.dat", "")?, curve("co_t2_al_F_kN_vs_delta_um.dat", "")?),
        (MG_ALLOY, curve("co_t2_mg_F_kN_vs_t_us.csv", "")?, Vec::new()),
    ] {
        let r = 0.1;
        let cf = wall_hertz(m, r, 0.2);
        let dt = cf.contact_time / STEPS_PER_TC;
        let wall = m.scaled(WALL_STIFFNESS_FACTOR, 1.0).species(0.0, 0.0)?;
        let (sim, samples) = wall_impact(m.species(0.0, 0.0)?, wall, r, DVec3::new(0.0, 0.0, -0.2), DVec3::ZERO, dt)?;
        let ratio = sim.particles().velocity()[0].z / 0.2;
        write_table(dir, &format!("samples_{}.txt", m.name.replace(' ', "_")), &samples_table(&samples))?;
        checks.extend(elastic_impact_checks(g, m.name, &samples, &cf, ratio, &f_t, &f_d)?);
    }
    Ok(checks)
}

// ===== Chung & Ooi test 3: normal restitution =====

/// Test 3: a sphere (R = 2.5 mm) hits the wall normally at 3.9 m/s with e = 0.2 ... 1.0:
/// `|e_out - e_in| <= 0.01` (contact-verification.md 1.3).
fn chung_ooi_t3(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t3";
    let (r, v) = (0.0025, 3.9);
    let restitutions = [0.2, 0.4, 0.6, 0.8, 1.0];
    let d: Vec<f64> = restitutions.iter().map(|&e| hertz_dissipation_without_tension(e)).collect::<Result<_, _>>()?;
    let mut table = String::from("# material e_in e_out\n");
    let mut checks = Vec::new();
    for m in [AL_OXIDE, CAST_IRON] {
        let dt = wall_hertz(m, r, v).contact_time / STEPS_PER_TC;
        let mut worst = 0.0f64;
        for (&e, &d) in restitutions.iter().zip(&d) {
            let wall = m.scaled(WALL_STIFFNESS_FACTOR, 1.0).species(d, 0.0)?;
            let (sim, _) = wall_impact(m.species(d, 0.0)?, wall, r, DVec3::new(0.0, 0.0, -v), DVec3::ZERO, dt)?;
            let e_out = sim.particles().velocity()[0].z / v;
            let _ = writeln!(table, "{} {e} {e_out:.6}", m.name);
            worst = nan_max(worst, (e_out - e).abs());
        }
        checks.push(Check::at_most(g, format!("{}: max |e_out - e_in| over e = 0.2..1", m.name), worst, 0.01, ""));
    }
    write_table(dir, "points.txt", &table)?;
    Ok(checks)
}

// ===== Chung & Ooi tests 4-6 and 8: oblique impacts =====

/// Outcome of a sphere-wall impact: centre-of-mass velocity and spin after the contact, and
/// the contact-point velocities before and after (surface lever arm R).
struct WallOutcome {
    v: DVec3,
    w: DVec3,
    vc_in: DVec3,
    vc_out: DVec3,
}

fn oblique_wall_impact(
    m: Material,
    r: f64,
    d: f64,
    mu: f64,
    v: DVec3,
    w: DVec3,
    dt: f64,
) -> anyhow::Result<WallOutcome> {
    let wall = m.scaled(WALL_STIFFNESS_FACTOR, 1.0).species(d, mu)?;
    let (sim, _) = wall_impact(m.species(d, mu)?, wall, r, v, w, dt)?;
    let p = sim.particles();
    let (v1, w1) = (p.velocity()[0], p.angular_velocity()[0]);
    Ok(WallOutcome {
        v: v1,
        w: w1,
        vc_in: contact_point_velocity(v, w, r, DVec3::Z),
        vc_out: contact_point_velocity(v1, w1, r, DVec3::Z),
    })
}

/// Test 4: a sphere (R = 2.5 mm) hits the wall at |v| = 3.9 m/s, 5..85 deg from the normal,
/// mu = 0.092, e = 0.98 (contact-verification.md 1.4). Gross sliding (theta >= 40 deg, every
/// 5 deg) against the rigid-body closed forms: |e_t - cf| <= 0.01, |omega'| within 2 %, rebound
/// angle within 1 deg. Stick / micro-slip (theta <= 35 deg) against the digitised curves:
/// |de_t| <= 0.04, |d omega'| <= 6 %, |d theta_r| <= 2.5 deg, each simulated **at the
/// digitised abscissae**: below 10 deg omega'(theta) rises by 38 rad/s per degree, so
/// interpolating the reference onto other angles would compare the digitisation of the
/// abscissa (a 0.05 deg offset is 10 % of omega' at 5 deg), not the model. Even so the 5 deg
/// point of omega' is soft: the exact impulse identity `omega' = 2.5 (1 - e_t) v sin(theta)/R`
/// ties it to the digitised e_t, and the two digitised curves agree to 0.6 % at 10-20 deg but
/// not at 5 deg (e_t(5.17 deg) = 0.948 implies 18.2 rad/s, the omega' curve gives 27 rad/s
/// there), so 6 % of its 19 rad/s (1.2 rad/s, 0.2 % of full scale) is below the reference's
/// own consistency.
fn chung_ooi_t4(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t4";
    let (r, speed, mu, e) = (0.0025, 3.9, 0.092, 0.98);
    let d = hertz_dissipation_without_tension(e)?;
    let et_oxide = curve("co_t4_et_vs_angle_aloxide.dat", "")?;
    let et_alloy = curve("co_t4_et_vs_angle_alalloy.csv", "")?;
    let om_oxide = curve("co_t4_omega_vs_angle_aloxide.dat", "")?;
    let rebound = curve("co_t4_rebound_angle_vs_angle.dat", "Al. oxide")?;
    let mut table = String::from("# material theta_deg e_t omega_rad_s rebound_deg\n");
    // (e_t, |omega'|, rebound angle in degrees) at incidence `theta` (degrees).
    let mut impact = |m: Material, theta: f64| -> anyhow::Result<(f64, f64, f64)> {
        let th = theta.to_radians();
        let v = DVec3::new(speed * th.sin(), 0.0, -speed * th.cos());
        let dt = wall_hertz(m, r, -v.z).contact_time / STEPS_PER_TC;
        let o = oblique_wall_impact(m, r, d, mu, v, DVec3::ZERO, dt)?;
        let out = (o.v.x / v.x, o.w.length(), (o.vc_out.x / o.vc_out.z).atan().to_degrees());
        let _ = writeln!(table, "{} {theta:.4} {:.5} {:.3} {:.3}", m.name, out.0, out.1, out.2);
        Ok(out)
    };
    let mut checks = Vec::new();
    for (m, et_ref) in [(AL_OXIDE, &et_oxide), (AL_ALLOY, &et_alloy)] {
        let n = m.name;
        let (mut w_et, mut w_om, mut w_th) = (0.0f64, 0.0f64, 0.0f64);
        for theta in (8..=17).map(|i| 5.0 * i as f64) {
            let (e_t, omega, theta_r) = impact(m, theta)?;
            let (et_cf, om_cf, th_cf) = oblique_sliding(theta.to_radians(), speed, r, mu, e, 1.0);
            w_et = nan_max(w_et, (e_t - et_cf).abs());
            w_om = nan_max(w_om, rel(omega, om_cf));
            w_th = nan_max(w_th, (theta_r - th_cf).abs());
        }
        checks.push(Check::at_most(g, format!("{n}: theta >= 40: max |e_t - closed form|"), w_et, 0.01, ""));
        checks.push(Check::at_most(
            g,
            format!("{n}: theta >= 40: max |omega'| error vs closed form"),
            w_om,
            0.02,
            "rel",
        ));
        checks.push(Check::at_most(
            g,
            format!("{n}: theta >= 40: max |rebound angle - closed form|"),
            w_th,
            1.0,
            "deg",
        ));
        let stick = |c: &[(f64, f64)]| c.iter().copied().filter(|p| p.0 <= 35.5).collect::<Vec<_>>();
        let mut d_et = 0.0f64;
        for (theta, et_d) in stick(et_ref) {
            d_et = nan_max(d_et, (impact(m, theta)?.0 - et_d).abs());
        }
        checks.push(Check::at_most(g, format!("{n}: theta <= 35: max |e_t - digitised|"), d_et, 0.04, ""));
        if m.name == "Al oxide" {
            let (mut d_om, mut d_om5, mut d_th) = (0.0f64, 0.0f64, 0.0f64);
            for (theta, om_d) in stick(&om_oxide) {
                let err = rel(impact(m, theta)?.1, om_d.abs());
                if theta < 7.5 { d_om5 = nan_max(d_om5, err) } else { d_om = nan_max(d_om, err) }
            }
            for (theta, th_d) in stick(&rebound) {
                d_th = nan_max(d_th, (impact(m, theta)?.2 - th_d).abs());
            }
            checks.push(Check::at_most(
                g,
                format!("{n}: 10 <= theta <= 35: max |omega' - digitised|"),
                d_om,
                0.06,
                "rel",
            ));
            checks.push(Check::soft(
                g,
                format!("{n}: theta = 5: |omega' - digitised| (reference inconsistent)"),
                d_om5,
                0.06,
                "rel",
            ));
            checks.push(Check::at_most(
                g,
                format!("{n}: theta <= 35: max |rebound angle - digitised|"),
                d_th,
                2.5,
                "deg",
            ));
        }
    }
    write_table(dir, "points.txt", &table)?;
    Ok(checks)
}

/// Test 5: a sphere (R = 10 um) hits the wall with v_n = 5 m/s and v_t = 5 tan(5 i deg),
/// mu = 0.3, e = 1 (contact-verification.md 1.5), in Maw-Barber-Fawcett's variables
/// `x = v_t/(mu v_n)`, `y1 = V_ct'/(mu V_cn')`, `y2 = R omega'/(mu v_n)` (Chung & Ooi's sign).
///
/// Sliding (`x >= 6`): `|y1 - (x - 7)| <= 0.1` and `|y2 + 5| <= 0.05`. The closed form `y2 =
/// -2.5 (1 + e)` takes the lever arm of the friction torque as R; the engine's lever arm is
/// `R - delta/2` (the contact point halfway into the overlap, as MercuryDPM), so the spin is
/// smaller by the force-weighted mean `<delta>_F/(2R) = 0.8176 delta_max/(2R)`
/// ([`hertz_impact`]), 1.1 % for polyethylene (delta_max/R = 0.027): the hard check uses that
/// closed form, the raw one is soft. `y1` is checked raw (the lever shifts it by the same 0.05).
/// Stick / micro-slip (`x < 6`): against the digitised curves, soft (see the module docs).
fn chung_ooi_t5(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t5";
    let mut table = String::from("# material x y1 y2\n");
    let mut checks = Vec::new();
    for m in [STEEL, POLYETHYLENE] {
        let series = t5_series(m)?;
        for p in &series {
            let _ = writeln!(table, "{} {:.4} {:.5} {:.5}", m.name, p.0, p.1, p.2);
        }
        let cf = wall_hertz(m, T5.0, T5.1);
        let lever = 1.0 - cf.mean_overlap / (2.0 * T5.0);
        let t = t5_metrics(m, &series, lever)?;
        let n = m.name;
        checks.push(Check::at_most(g, format!("{n}: x >= 6: max |y1 - (x - 7)|"), t.slide_y1, 0.1, ""));
        checks.push(Check::at_most(
            g,
            format!("{n}: x >= 6: max |y2 + 5 (1 - <delta>_F/2R)| (engine lever R - delta/2)"),
            t.slide_y2_lever,
            0.05,
            "",
        ));
        checks.push(Check::soft(g, format!("{n}: x >= 6: max |y2 + 5| (lever R assumed)"), t.slide_y2, 0.05, ""));
        checks.push(Check::soft(g, format!("{n}: x < 6 (stick): max |y1 - digitised|"), t.stick_y1, 0.3, ""));
        checks.push(Check::soft(g, format!("{n}: x < 6 (stick): max |y2 - digitised|"), t.stick_y2, 0.3, ""));
    }
    write_table(dir, "points.txt", &table)?;
    Ok(checks)
}

/// Test 5's sphere radius, normal speed, friction coefficient and restitution.
pub(crate) const T5: (f64, f64, f64, f64) = (1e-5, 5.0, 0.3, 1.0);

/// Test 5's tangential speeds `v_t = 5 tan(5 i deg)`, i = 1..17.
pub(crate) fn t5_tangential_speeds() -> Vec<f64> {
    (1..=17).map(|i| T5.1 * (5.0 * i as f64).to_radians().tan()).collect()
}

/// Test 5 through the engine for a sphere of `m`: `(x, y1, y2)` per tangential speed.
pub(crate) fn t5_series(m: Material) -> anyhow::Result<Vec<(f64, f64, f64)>> {
    let (r, v_n, mu, _) = T5;
    let dt = wall_hertz(m, r, v_n).contact_time / STEPS_PER_TC;
    t5_tangential_speeds()
        .into_iter()
        .map(|v_t| {
            let o = oblique_wall_impact(m, r, 0.0, mu, DVec3::new(v_t, 0.0, -v_n), DVec3::ZERO, dt)?;
            Ok(t5_point(v_t, o.vc_out, o.w))
        })
        .collect()
}

/// Test 5's `(x, y1, y2)` from the tangential speed, the contact-point velocity after the
/// impact and the spin after it (Chung & Ooi's sign).
pub(crate) fn t5_point(v_t: f64, vc_out: DVec3, w: DVec3) -> (f64, f64, f64) {
    let (r, v_n, mu, _) = T5;
    (v_t / (mu * v_n), vc_out.x / (mu * vc_out.z), r * -w.y / (mu * v_n))
}

/// The measures of test 5 (contact-verification.md 1.5) of one series `(x, y1, y2)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct T5Metrics {
    /// Sliding (`x >= 6`): max `|y1 - (x - 3.5 (1 + e))|`.
    pub(crate) slide_y1: f64,
    /// Sliding: max `|y2 + 2.5 (1 + e)|` (the closed form's lever R).
    pub(crate) slide_y2: f64,
    /// Sliding: max `|y2 + 2.5 (1 + e) lever|` (the lever `R - delta/2` of the contact point).
    pub(crate) slide_y2_lever: f64,
    /// Stick (`x < 6`): max `|y1 - digitised|`.
    pub(crate) stick_y1: f64,
    /// Stick: max `|y2 - digitised|`.
    pub(crate) stick_y2: f64,
}

/// [`T5Metrics`] of `series` for material `m` (the digitised block of its name), with the
/// sliding spin's lever factor `lever` (`1 - <delta>_F/2R`).
pub(crate) fn t5_metrics(m: Material, series: &[(f64, f64, f64)], lever: f64) -> anyhow::Result<T5Metrics> {
    let block = if m.name == "steel" { "Steel" } else { "Polyethylene" };
    let recoil = curve("co_t5_recoil_vs_incident.dat", block)?;
    let omega = curve("co_t5_omega_vs_incident.dat", block)?;
    let e = T5.3;
    let (mut w1, mut w2, mut w2_raw, mut d1, mut d2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for &(x, y1, y2) in series {
        if x >= 6.0 {
            w1 = nan_max(w1, (y1 - (x - 3.5 * (1.0 + e))).abs());
            w2_raw = nan_max(w2_raw, (y2 + 2.5 * (1.0 + e)).abs());
            w2 = nan_max(w2, (y2 + 2.5 * (1.0 + e) * lever).abs());
        } else {
            if let Some(y) = interpolate(&recoil, x) {
                d1 = nan_max(d1, (y1 - y).abs());
            }
            if let Some(y) = interpolate(&omega, x) {
                d2 = nan_max(d2, (y2 - y).abs());
            }
        }
    }
    Ok(T5Metrics { slide_y1: w1, slide_y2: w2_raw, slide_y2_lever: w2, stick_y1: d1, stick_y2: d2 })
}

/// Spins of tests 6-8: `omega0 = (v_n/R) tan(5 i deg)`, i = 1..17, for v_n = 0.2, R = 0.1.
pub(crate) fn spins() -> Vec<f64> {
    (1..=17).map(|i| 2.0 * (5.0 * i as f64).to_radians().tan()).collect()
}

/// (chi, beta, |recoil tangent|) from the contact-point velocities before and after.
pub(crate) fn spin_outcome(vc_in: DVec3, vc_out: DVec3, n: DVec3, v_n: f64, mu: f64, e: f64) -> (f64, f64, f64) {
    let t0 = vc_in - n * vc_in.dot(n);
    let t1 = vc_out - n * vc_out.dot(n);
    let chi = 3.5 * mu * (1.0 + e) * v_n / t0.length();
    let beta = -t1.dot(t0) / t0.length_squared();
    (chi, beta, t1.length() / vc_out.dot(n).abs())
}

/// Test 6 (and 8): radius, normal speed, friction coefficient, restitution.
pub(crate) const T6: (f64, f64, f64, f64) = (0.1, 0.2, 0.4, 0.5);

/// Test 6 set-up: a sphere of `m` (R = 0.1) with spin `omega0` about y hits the wall at
/// v_n = 0.2 m/s; mu = 0.4, e = 0.5. Returns (chi, beta, recoil tangent).
pub(crate) fn test6_case(m: Material, d: f64, omega0: f64) -> anyhow::Result<(f64, f64, f64)> {
    let (r, v_n, mu, e) = T6;
    let dt = wall_hertz(m, r, v_n).contact_time / STEPS_PER_TC;
    let o = oblique_wall_impact(m, r, d, mu, DVec3::new(0.0, 0.0, -v_n), DVec3::new(0.0, omega0, 0.0), dt)?;
    Ok(spin_outcome(o.vc_in, o.vc_out, DVec3::Z, v_n, mu, e))
}

/// Test 6 (contact-verification.md 1.6): sliding (chi < 0.95): |beta - (chi - 1)| <= 0.02 and
/// the recoil tangent `(tan theta_in - 3.5 mu (1 + e))/e` within 2 %; stick (chi > 1) against
/// the digitised curve, soft.
fn chung_ooi_t6(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t6";
    let d = hertz_dissipation_without_tension(T6.3)?;
    let mut table = String::from("# material omega0 chi beta recoil_tangent\n");
    let mut checks = Vec::new();
    for m in [AL_ALLOY, NYLON] {
        let series: Vec<SpinPoint> = spins()
            .into_iter()
            .map(|w0| test6_case(m, d, w0).map(|o| (w0, o.0, o.1, o.2)))
            .collect::<anyhow::Result<_>>()?;
        for p in &series {
            let _ = writeln!(table, "{} {:.4} {:.4} {:.5} {:.5}", m.name, p.0, p.1, p.2, p.3);
        }
        let t = spin_metrics(&series, "Test 6")?;
        let n = m.name;
        checks.push(Check::at_most(g, format!("{n}: chi < 0.95: max |beta - (chi - 1)|"), t.slide_beta, 0.02, ""));
        checks.push(Check::at_most(
            g,
            format!("{n}: chi < 0.95: max recoil-tangent error"),
            t.slide_recoil,
            0.02,
            "rel",
        ));
        if m.name == "Al alloy" {
            checks.push(Check::soft(
                g,
                format!("{n}: chi > 1 (stick): max |beta - digitised|"),
                t.stick_beta,
                0.05,
                "",
            ));
        }
    }
    write_table(dir, "points.txt", &table)?;
    Ok(checks)
}

/// One impact of tests 6 and 8: (omega0, chi, beta, recoil tangent).
pub(crate) type SpinPoint = (f64, f64, f64, f64);

/// The measures of tests 6 and 8 (contact-verification.md 1.6, 1.8) of one series.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpinMetrics {
    /// Sliding (`chi < 0.95`): max `|beta - (chi - 1)|`.
    pub(crate) slide_beta: f64,
    /// Sliding: max relative error of the recoil tangent `(tan theta_in - 3.5 mu (1 + e))/e`.
    pub(crate) slide_recoil: f64,
    /// Stick (`chi > 1`): max `|beta - digitised|` against the digitised block `block`.
    pub(crate) stick_beta: f64,
}

/// [`SpinMetrics`] of `series` against the digitised block of `co_t6_t8_beta_vs_chi.dat`
/// whose name contains `block` ("Test 6", "case A"); the recoil tangent of test 6's wall
/// geometry (`tan theta_in = R omega0 / v_n`), NaN-free only where the series has it.
pub(crate) fn spin_metrics(series: &[SpinPoint], block: &str) -> anyhow::Result<SpinMetrics> {
    let (r, v_n, mu, e) = T6;
    let stick = curve("co_t6_t8_beta_vs_chi.dat", block)?;
    let (mut w_beta, mut w_recoil, mut d_beta) = (0.0f64, 0.0f64, 0.0f64);
    for &(w0, chi, beta, recoil) in series {
        if chi < 0.95 {
            w_beta = nan_max(w_beta, (beta - (chi - 1.0)).abs());
            let tan_in = r * w0 / v_n;
            w_recoil = nan_max(w_recoil, rel(recoil, (tan_in - 3.5 * mu * (1.0 + e)) / e));
        } else if chi > 1.0
            && let Some(b) = interpolate(&stick, chi)
        {
            d_beta = nan_max(d_beta, (beta - b).abs());
        }
    }
    Ok(SpinMetrics { slide_beta: w_beta, slide_recoil: w_recoil, stick_beta: d_beta })
}

/// Test 7 (contact-verification.md 1.7): two identical spheres (R = 0.1) at +-0.2 m/s with
/// opposite spins +-omega0 about y: the contact surfaces move together, nothing tangential
/// happens: |omega'/omega0 - 1| < 1e-6, |v_t'| < 1e-8 m/s, |e - 0.5| <= 0.01.
fn chung_ooi_t7(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t7";
    let (r, v, mu, e) = T6;
    let d = hertz_dissipation_without_tension(e)?;
    let mut table = String::from("# material omega0 omega_a' omega_b' v_t' e\n");
    let mut checks = Vec::new();
    for m in [AL_ALLOY, COPPER] {
        let cf = hertz_impact(effective_modulus(m.e, m.nu, m.e, m.nu), 0.5 * r, 0.5 * m.mass(r), 2.0 * v);
        let dt = cf.contact_time / STEPS_PER_TC;
        let (mut w_om, mut w_vt, mut w_e) = (0.0f64, 0.0f64, 0.0f64);
        for w0 in spins() {
            let s = m.species(d, mu)?;
            let a = (r, s.clone(), DVec3::new(v, 0.0, 0.0), DVec3::new(0.0, w0, 0.0));
            let b = (r, s, DVec3::new(-v, 0.0, 0.0), DVec3::new(0.0, -w0, 0.0));
            let (sim, _) = pair_impact(a, b, dt, DVec3::new(-r, 0.0, 0.0))?;
            let p = sim.particles();
            let (wa, wb) = (p.angular_velocity()[0], p.angular_velocity()[1]);
            let (va, vb) = (p.velocity()[0], p.velocity()[1]);
            let vt = worst([va.y.abs(), va.z.abs(), vb.y.abs(), vb.z.abs()]);
            let e_out = (vb.x - va.x) / (2.0 * v);
            let _ = writeln!(table, "{} {w0:.4} {:.12} {:.12} {vt:e} {e_out:.6}", m.name, wa.y, wb.y);
            w_om = worst([w_om, (wa.y / w0 - 1.0).abs(), (wb.y / -w0 - 1.0).abs(), wa.x.abs() / w0, wa.z.abs() / w0]);
            w_vt = nan_max(w_vt, vt);
            w_e = nan_max(w_e, (e_out - e).abs());
        }
        let n = m.name;
        checks.push(Check::at_most(g, format!("{n}: max |omega'/omega0 - 1|"), w_om, 1e-6, ""));
        checks.push(Check::at_most(g, format!("{n}: max |v_t'|"), w_vt, 1e-8, "m/s"));
        checks.push(Check::at_most(g, format!("{n}: max |e - 0.5|"), w_e, 0.01, ""));
    }
    write_table(dir, "points.txt", &table)?;
    Ok(checks)
}

/// Test 8 (contact-verification.md 1.8), Kratos' set-up: the Al alloy sphere (R = 0.1) of
/// test 6 hits a free sphere of R = 0.5 with E and rho times 1000. Sliding (chi < 0.95):
/// |beta - (chi - 1)| <= 0.02; |beta_T8 - beta_T6| <= 0.03 for chi <= 6; digitised case A,
/// soft (what separates the paper's cases A and B is unverified).
fn chung_ooi_t8(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "chung_ooi_t8";
    let d = hertz_dissipation_without_tension(T6.3)?;
    let series = t8_series()?;
    let mut table = String::from("# omega0 chi beta beta_T6\n");
    let mut w_t6 = 0.0f64;
    for &(w0, chi, beta) in &series {
        let (chi6, beta6, _) = test6_case(AL_ALLOY, d, w0)?;
        ensure!((chi - chi6).abs() < 1e-9 * chi6, "test 8 and test 6 have the same chi");
        let _ = writeln!(table, "{w0:.4} {chi:.4} {beta:.5} {beta6:.5}");
        if chi <= 6.0 {
            w_t6 = nan_max(w_t6, (beta - beta6).abs());
        }
    }
    let (w_beta, d_a) = t8_metrics(&series)?;
    write_table(dir, "points.txt", &table)?;
    Ok(vec![
        Check::at_most(g, "chi < 0.95: max |beta - (chi - 1)|", w_beta, 0.02, ""),
        Check::at_most(g, "chi <= 6: max |beta_T8 - beta_T6|", w_t6, 0.03, ""),
        Check::soft(g, "max |beta - digitised case A| (case A/B distinction unverified)", d_a, 0.05, ""),
    ])
}

/// Test 8's large sphere: radius, and its material (Kratos' set-up: the Al alloy with E and
/// rho times 1000).
pub(crate) fn t8_big() -> (f64, Material) {
    (0.5, AL_ALLOY.scaled(1000.0, 1000.0))
}

/// The elastic closed-form impact of test 8's pair at its normal speed (for the time step).
pub(crate) fn t8_hertz() -> HertzImpact {
    let (r, v_n, _, _) = T6;
    let (big, heavy) = t8_big();
    let m = AL_ALLOY;
    let (m_small, m_big) = (m.mass(r), heavy.mass(big));
    hertz_impact(
        effective_modulus(m.e, m.nu, heavy.e, heavy.nu),
        r * big / (r + big),
        m_small * m_big / (m_small + m_big),
        v_n,
    )
}

/// Test 8's (chi, beta) from the final velocities and spins of the small (`v`, `w`) and the
/// large sphere (`vb`, `wb`), the small one having come in at `v_n` along +x with spin
/// `omega0` about y.
pub(crate) fn t8_point(omega0: f64, v: DVec3, w: DVec3, vb: DVec3, wb: DVec3) -> (f64, f64) {
    let (r, v_n, mu, e) = T6;
    let big = t8_big().0;
    // Normal from the large sphere (j) to the small one (i): -x.
    let n = DVec3::NEG_X;
    let vc = |v: DVec3, w: DVec3, vb: DVec3, wb: DVec3| v - vb - (w * r + wb * big).cross(n);
    let vc_in = vc(DVec3::new(v_n, 0.0, 0.0), DVec3::new(0.0, omega0, 0.0), DVec3::ZERO, DVec3::ZERO);
    let (chi, beta, _) = spin_outcome(vc_in, vc(v, w, vb, wb), n, v_n, mu, e);
    (chi, beta)
}

/// Test 8 through the engine: (omega0, chi, beta) per spin.
pub(crate) fn t8_series() -> anyhow::Result<Vec<(f64, f64, f64)>> {
    let (r, v_n, mu, e) = T6;
    let d = hertz_dissipation_without_tension(e)?;
    let (big, heavy) = t8_big();
    let dt = t8_hertz().contact_time / STEPS_PER_TC;
    spins()
        .into_iter()
        .map(|w0| {
            let a = (r, AL_ALLOY.species(d, mu)?, DVec3::new(v_n, 0.0, 0.0), DVec3::new(0.0, w0, 0.0));
            let b = (big, heavy.species(d, mu)?, DVec3::ZERO, DVec3::ZERO);
            let (sim, _) = pair_impact(a, b, dt, DVec3::ZERO)?;
            let p = sim.particles();
            let (chi, beta) =
                t8_point(w0, p.velocity()[0], p.angular_velocity()[0], p.velocity()[1], p.angular_velocity()[1]);
            Ok((w0, chi, beta))
        })
        .collect()
}

/// Test 8's measures of a series (omega0, chi, beta): sliding max `|beta - (chi - 1)|`
/// (`chi < 0.95`) and max `|beta - digitised case A|` over the digitised range.
pub(crate) fn t8_metrics(series: &[(f64, f64, f64)]) -> anyhow::Result<(f64, f64)> {
    let case_a = curve("co_t6_t8_beta_vs_chi.dat", "case A")?;
    let (mut w_beta, mut d_a) = (0.0f64, 0.0f64);
    for &(_, chi, beta) in series {
        if chi < 0.95 {
            w_beta = nan_max(w_beta, (beta - (chi - 1.0)).abs());
        }
        if let Some(b) = interpolate(&case_a, chi) {
            d_a = nan_max(d_a, (beta - b).abs());
        }
    }
    Ok((w_beta, d_a))
}

// ===== linear spring-dashpot =====

/// Linear spring-dashpot (contact-verification.md 2.1): two equal spheres (r = 1 mm, rho =
/// 2500) head on at 0.2 m/s, law set from (t_c = 1e-4 s, e), dt = t_c/50, 16 contact-onset
/// phases per e: contact time, restitution and maximum overlap within 0.2 % of Luding's closed
/// forms (the force is not clipped: the dashpot is tensile at the end of the contact, which the
/// closed forms assume). Complements crates/mercury-core/tests/collision.rs (t_c and e only,
/// `cargo test`) with the maximum overlap and e = 0.5, as named rows.
fn law_linear(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_linear";
    let (r, rho, v, tc0) = (1e-3, 2500.0, 0.2, 1e-4);
    let m_star = 0.5 * sphere_mass(rho, r);
    let mut table = String::from("# e phase t_c e_out delta_max\n");
    let mut checks = Vec::new();
    for e in [1.0, 0.8, 0.5] {
        let ln_e = f64::ln(e);
        let gamma = -2.0 * m_star * ln_e / tc0;
        let k = m_star * ((PI / tc0).powi(2) + (ln_e / tc0).powi(2));
        let (tc, e_cf, dmax_cf) = linear_collision(k, gamma, m_star, v);
        let dt = tc / 50.0;
        let (mut w_tc, mut w_e, mut w_d) = (0.0f64, 0.0f64, 0.0f64);
        for phase in 0..16 {
            let onset = 2.0 + (phase as f64 + 0.37) / 16.0;
            let s = Species::linear(rho, k, gamma)?;
            let mut sim = Simulation::new("linear");
            sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01))?;
            sim.set_time_step(dt)?;
            sim.add_species(s);
            let gap = onset * dt * v;
            sim.add_particle(Particle::new(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r).with_velocity(DVec3::new(
                0.5 * v,
                0.0,
                0.0,
            )))?;
            sim.add_particle(Particle::new(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r).with_velocity(DVec3::new(
                -0.5 * v,
                0.0,
                0.0,
            )))?;
            sim.set_time_max(100.0 * tc)?;
            let samples = run_contact(&mut sim, Pair::Spheres)?;
            let p = sim.particles();
            let e_out = (p.velocity()[1].x - p.velocity()[0].x) / v;
            let (t_meas, d_meas) = (contact_time(&samples)?, peak(&samples, |s| s.overlap));
            let _ = writeln!(table, "{e} {onset:.4} {t_meas:e} {e_out:.7} {d_meas:e}");
            w_tc = nan_max(w_tc, rel(t_meas, tc));
            w_e = nan_max(w_e, rel(e_out, e_cf));
            w_d = nan_max(w_d, rel(d_meas, dmax_cf));
        }
        checks.push(Check::at_most(
            g,
            format!("e = {e}: t_c vs closed form (16 onset phases, dt = t_c/50)"),
            w_tc,
            2e-3,
            "rel",
        ));
        checks.push(Check::at_most(g, format!("e = {e}: restitution vs closed form"), w_e, 2e-3, "rel"));
        checks.push(Check::at_most(g, format!("e = {e}: delta_max vs closed form"), w_d, 2e-3, "rel"));
    }
    write_table(dir, "points.txt", &table)?;
    Ok(checks)
}

// ===== Hertz + Tsuji damping against LAMMPS =====

/// Hertz-Mindlin with Tsuji damping (`Species::hertz_mindlin_tsuji`) on the two-sphere impact
/// of `testdata/lammps/tsuji_impact.in` (diameter 1, mass 1, E = 2.5e6, nu = 0.3, approach
/// speed 1, dt = 1e-5): the restitution against LAMMPS' `damping tsuji` (the committed numbers
/// of `tsuji_impact.csv`, written by `tsuji_impact.sh` with the Debian LAMMPS 29 Sep 2021) within
/// 0.5 %, and against the restitution Tsuji's fit realises (`tsuji_restitution`: the exact
/// restitution of the Hertz dashpot with `d = alpha(e)`) within 0.5 %. The restitution each
/// row was set for is shown beside it: Tsuji's polynomial misses it by the fit error.
fn law_hertz_tsuji(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_hertz_tsuji";
    let csv = std::fs::read_to_string(workspace_root().join("testdata/lammps/tsuji_impact.csv"))?;
    let mut rows = Vec::new();
    for line in csv.lines().filter(|l| !l.starts_with('#') && !l.starts_with("e_set")) {
        let mut it = line.split(',').map(|x| x.trim().parse::<f64>());
        match (it.next(), it.next()) {
            (Some(Ok(a)), Some(Ok(b))) => rows.push((a, b)),
            _ => anyhow::bail!("testdata/lammps/tsuji_impact.csv: bad line {line:?} (expected e_set,e_lammps)"),
        }
    }
    anyhow::ensure!(rows.len() >= 3, "testdata/lammps/tsuji_impact.csv: {} rows, expected at least 3", rows.len());
    let mut table = String::from("# e_set e_lammps e_mercury e_fit\n");
    let mut checks = Vec::new();
    for (e_set, e_lammps) in rows {
        let s = Species::hertz_mindlin_tsuji(1.909859, 2.5e6, 0.3, e_set, 1.0, 0.5)?;
        let mut sim = Simulation::new("tsuji");
        sim.set_domain(DVec3::splat(-5.0), DVec3::splat(5.0))?;
        sim.set_time_step(1e-5)?;
        sim.add_species(s);
        sim.add_particle(Particle::new(DVec3::new(-0.51, 0.0, 0.0), 0.5).with_velocity(DVec3::new(0.5, 0.0, 0.0)))?;
        sim.add_particle(Particle::new(DVec3::new(0.51, 0.0, 0.0), 0.5).with_velocity(DVec3::new(-0.5, 0.0, 0.0)))?;
        sim.set_time_max(0.05)?;
        sim.solve(&mut mercury::core::NoHooks, &mut mercury::core::NoOutput)?;
        let p = sim.particles();
        anyhow::ensure!(sim.pair_contacts().is_empty(), "the spheres are still in contact at t = 0.05");
        let e_out = (p.velocity()[1].x - p.velocity()[0].x) / 1.0;
        let e_fit = mercury::contact::tsuji_restitution(e_set)?;
        let _ = writeln!(table, "{e_set} {e_lammps:.10} {e_out:.10} {e_fit:.10}");
        checks.push(Check::at_most(
            g,
            format!("e = {e_set}: restitution vs LAMMPS damping tsuji"),
            rel(e_out, e_lammps),
            5e-3,
            "rel",
        ));
        checks.push(
            Check::at_most(g, format!("e = {e_set}: restitution vs Tsuji's fit"), rel(e_out, e_fit), 5e-3, "rel")
                .with_detail(format!(
                    "set for e = {e_set}: Tsuji's polynomial realises {e_fit:.4} ({:+.1} %)",
                    100.0 * (e_fit / e_set - 1.0)
                )),
        );
    }
    write_table(dir, "restitution.txt", &table)?;
    Ok(checks)
}

// ===== friction on a plane =====

const G: f64 = 9.81;
const RHO: f64 = 2500.0;

/// Calls a closure at every output (the start of every step).
struct Watch<F: FnMut(&Simulation)>(F);

impl<F: FnMut(&Simulation)> Hooks for Watch<F> {
    fn custom_output(&mut self, sim: &Simulation) {
        (self.0)(sim);
    }
}

/// A sphere (radius r, species 0) resting on the wall z = 0 (species 0) under gravity, at its
/// equilibrium overlap `m g / k`, with velocity `v` and spin `w`.
fn resting_sphere(
    species: Species,
    r: f64,
    k: f64,
    v: DVec3,
    w: DVec3,
    dt: f64,
    tmax: f64,
) -> anyhow::Result<Simulation> {
    let mut sim = Simulation::new("plane");
    sim.set_domain(DVec3::new(-1.0, -1.0, -0.1), DVec3::new(1.0, 1.0, 0.1))?;
    sim.set_time_step(dt)?;
    sim.set_time_max(tmax)?;
    sim.set_gravity(DVec3::new(0.0, 0.0, -G))?;
    sim.add_species(species);
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
    let m = sphere_mass(RHO, r);
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, r - m * G / k), r).with_velocity(v).with_angular_velocity(w))?;
    Ok(sim)
}

/// A sphere sliding on a plane (v0 = 0.5 m/s, no spin, mu = 0.3) decelerates at mu g until
/// it rolls, at `v0/(1 + I/(m a^2))` (angular momentum about the contact point is conserved),
/// 5/7 v0 for the lever a = r; the engine's lever is `a = r - delta/2` with the static overlap
/// `delta = m g/k` (a 1e-5 effect). Linear normal law (k = 1e5, damping ratio 0.3), sliding
/// spring `2/7 k` (damping ratio 0.2), r = 5 mm, dt = 1e-6, run to 4 t_roll (195k steps).
///
/// Tolerance 1e-4 of v0 for all three: velocity Verlet is exact for the constant friction
/// force `mu m g` while sliding (the normal force is exactly `m g`: the sphere starts in
/// equilibrium); the spring reaches the cap within one step (`mu m g/(k_t v0)` = 3e-7 s), and
/// the stick transition is resolved to one step, `mu g dt` = 3e-6 m/s (1e-5 of v); the
/// tangential spring's oscillation after sticking (period 0.7 ms, damping ratio 0.2) has died
/// out 200 periods later.
fn law_sliding_to_rolling(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_sliding_to_rolling";
    let (r, k, mu, v0, dt) = (5e-3, 1e5, 0.3, 0.5, 1e-6);
    let m = sphere_mass(RHO, r);
    let species = Species::linear(RHO, k, 2.0 * 0.3 * (k * m).sqrt())?.with_sliding_friction(Friction {
        stiffness: 2.0 / 7.0 * k,
        dissipation: 2.0 * 0.2 * (2.0 / 7.0 * k * m / 3.5).sqrt(),
        coefficient: mu,
    })?;
    let t_roll = 2.0 * v0 / (7.0 * mu * G);
    let mut sim = resting_sphere(species, r, k, DVec3::new(v0, 0.0, 0.0), DVec3::ZERO, dt, 4.0 * t_roll)?;
    let t_half = 0.5 * t_roll;
    let mut at_half = None;
    sim.solve(
        &mut Watch(|s: &Simulation| {
            if at_half.is_none() && s.time() >= t_half {
                at_half = Some((s.time(), s.particles().velocity()[0].x));
            }
        }),
        &mut NoOutput,
    )?;
    let (t1, v1) = at_half.context("the run did not reach t_roll/2")?;
    let p = sim.particles();
    let (x, v, w) = (p.position()[0], p.velocity()[0], p.angular_velocity()[0]);
    let a = r - 0.5 * (r - x.z);
    let inertia = 0.4 * m * r * r;
    let v_roll = v0 / (1.0 + inertia / (m * a * a));
    let slip = contact_point_velocity(v, w, a, DVec3::Z).x;
    Ok(vec![
        Check::at_most(g, "sliding: v(t_roll/2) vs v0 - mu g t", (v1 - (v0 - mu * G * t1)).abs() / v0, 1e-4, "of v0"),
        Check::at_most(
            g,
            "rolling: v_final vs v0/(1 + I/(m a^2)) (5/7 v0 for a = r)",
            (v.x - v_roll).abs() / v0,
            1e-4,
            "of v0",
        ),
        Check::at_most(g, "rolling: contact-point slip", slip.abs() / v0, 1e-4, "of v0"),
    ])
}

/// Linear normal law with sliding friction (k_t = 2/7 k), both with damping ratio 0.3, for
/// the rolling and torsion scenes (r = 5 mm, k = 1e5).
fn plane_species(r: f64, k: f64, mu: f64) -> anyhow::Result<(Species, f64)> {
    let m = sphere_mass(RHO, r);
    let s = Species::linear(RHO, k, 2.0 * 0.3 * (k * m).sqrt())?;
    let s = if mu > 0.0 {
        s.with_sliding_friction(Friction {
            stiffness: 2.0 / 7.0 * k,
            dissipation: 2.0 * 0.3 * (2.0 / 7.0 * k * m / 3.5).sqrt(),
            coefficient: mu,
        })?
    } else {
        s
    };
    Ok((s, m))
}

/// The first time `f` crosses zero downwards among samples `(t, f)`, interpolated linearly.
fn first_zero(trace: &[(f64, f64)]) -> Option<f64> {
    trace
        .windows(2)
        .find(|w| w[0].1 > 0.0 && w[1].1 <= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
}

/// A sphere rolling without slip on a plane (v0 = 0.1 m/s) with rolling friction mu_r = 0.05:
/// the torque cap `mu_r 2R* m g` (lever 2R* = 2r against a wall, MercuryDPM's convention)
/// decelerates the spin at `M/(I + m a^2)` (rolling without slip, lever a = r - delta/2), so it
/// stops at `t_stop = (v0/a)(I + m a^2)/M` = 0.1427 s; afterwards the rolling spring holds it at
/// rest. dt = 1e-6, run to 1.5 t_stop (214k steps).
///
/// Tolerance 1e-3 on t_stop: the rolling spring reaches its cap in `mu_r f_n/(k_r 2 r w0)` =
/// 1e-7 s, delaying the stop by half that (4e-7 relative); the zero crossing of the spin is
/// interpolated within a step (dt/t_stop = 7e-6). After the stop the residual oscillation of the
/// rolling spring (initial amplitude below 3e-3 v0, damping ratio 0.3, period 0.4 ms) decays over
/// more than 100 periods: |v| <= 1e-6 v0.
fn law_rolling_friction(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_rolling_friction";
    let (r, k, mu, mu_r, v0, dt) = (5e-3, 1e5, 0.5, 0.05, 0.1, 1e-6);
    let (s, m) = plane_species(r, k, mu)?;
    let s = s.with_rolling_friction(Friction {
        stiffness: 2.0 / 7.0 * k,
        dissipation: 2.0 * 0.3 * (2.0 / 7.0 * k * m / 10.0).sqrt(),
        coefficient: mu_r,
    })?;
    let a = r - 0.5 * m * G / k;
    let inertia = 0.4 * m * r * r;
    let t_stop = (v0 / a) * (inertia + m * a * a) / (mu_r * 2.0 * r * m * G);
    let mut sim = resting_sphere(s, r, k, DVec3::new(v0, 0.0, 0.0), DVec3::new(0.0, v0 / a, 0.0), dt, 1.5 * t_stop)?;
    let mut trace = Vec::new();
    sim.solve(
        &mut Watch(|s: &Simulation| trace.push((s.time(), s.particles().angular_velocity()[0].y))),
        &mut NoOutput,
    )?;
    let t = first_zero(&trace).context("the sphere did not stop rolling")?;
    let v_end = sim.particles().velocity()[0].length();
    Ok(vec![
        Check::at_most(
            g,
            format!("stopping time vs (v0/a)(I + m a^2)/(2 mu_r r m g) = {t_stop:.5} s"),
            rel(t, t_stop),
            1e-3,
            "rel",
        ),
        Check::at_most(g, "at rest after the stop: |v|/v0 at 1.5 t_stop", v_end / v0, 1e-6, ""),
    ])
}

/// A sphere spinning about the normal (w0 = 20 rad/s) on a plane with torsion friction
/// mu_o = 0.05: the torque cap `mu_o 2R* m g` (2R* = 2r) stops it at `t_stop = I w0/(2 r mu_o m
/// g)` = 0.0408 s. dt = 1e-6, run to 1.2 t_stop. Tolerance 1e-3, as for rolling friction (the
/// torsion spring reaches its cap in 1e-7 s; the zero crossing is interpolated).
fn law_torsion_friction(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_torsion_friction";
    let (r, k, mu_o, w0, dt) = (5e-3, 1e5, 0.05, 20.0, 1e-6);
    let (s, m) = plane_species(r, k, 0.0)?;
    let s = s.with_torsion_friction(Friction {
        stiffness: 2.0 / 7.0 * k,
        dissipation: 2.0 * 0.3 * (2.0 / 7.0 * k * m / 10.0).sqrt(),
        coefficient: mu_o,
    })?;
    let t_stop = 0.4 * m * r * r * w0 / (2.0 * r * mu_o * m * G);
    let mut sim = resting_sphere(s, r, k, DVec3::ZERO, DVec3::new(0.0, 0.0, w0), dt, 1.2 * t_stop)?;
    let mut trace = Vec::new();
    sim.solve(
        &mut Watch(|s: &Simulation| trace.push((s.time(), s.particles().angular_velocity()[0].z))),
        &mut NoOutput,
    )?;
    let t = first_zero(&trace).context("the sphere did not stop spinning")?;
    let w_end = sim.particles().angular_velocity()[0].length();
    Ok(vec![
        Check::at_most(g, format!("stopping time vs I w0/(2 mu_o r m g) = {t_stop:.5} s"), rel(t, t_stop), 1e-3, "rel"),
        Check::at_most(g, "at rest after the stop: |w|/w0 at 1.2 t_stop", w_end / w0, 1e-6, ""),
    ])
}

// ===== adhesion =====

/// Linear elastic spheres (r = 1 mm, k = 1e3) with linear adhesion (f_max = 1e-3 N, k_a = 50
/// N/m, reach 2e-5 m) head on at 0.2 m/s from beyond the reach, dt = t_c/100: the reversible
/// law conserves the kinetic energy (the adhesive potential is zero outside the reach), the
/// irreversible one loses exactly the bond energy `f_max^2/(2 k_a)` (its tail acts only after
/// the first contact: MercuryDPM's AdhesiveForceUnitTest). Also: the total energy
/// `Simulation::energies` reports (kinetic + elastic, which includes the adhesive potential)
/// during the reversible collision.
///
/// Tolerance 1e-3 of the bond energy (1e-4 of KE0), 15 times the error budget: a complete
/// elastic contact with the window treatment leaves about `(w dt)^3/150` of KE0 (measured in
/// the collision cases), 2e-6 of the bond energy here; the adhesive tail's kink at the reach is
/// softer (k_a = k/20); the irreversible bond's force jump of f_max at first touch is charged
/// for the in-contact fraction of the window, which is exact but for the path's curvature over
/// the step, `f_max (f_max/m*) dt^2/2` = 5e-5 of the bond energy.
///
/// **Onset order** (issue 16): the exit-speed error of the adhesive collision
/// ([`crate::stability::adhesive_collision`]; reversible, irreversible, JKR on Hertz), the
/// worst over 16 contact onsets within a step, must fall by more than 3 (order > 1.58) at
/// each halving of dt from t_c/50 to t_c/200. The adhesive force's window treatment makes it
/// second order or better (measured ratios 14-18 reversible, 4.1-6 irreversible, 5-7 JKR,
/// whose elastic Hertz part alone falls as dt^2.5); without it the irreversible bond's force
/// jump at first touch was first order (ratio 2.0-2.1) and the reversible law's kinks gave
/// errors irregular in dt (ratio 1.0 from t_c/100 to t_c/200). The energy reported during
/// the contact may differ from the initial one by velocity Verlet's bounded `(w dt)^2/4` of the
/// largest spring energy (w dt = pi/100 for the normal spring; that energy is at most KE0 +
/// bond): limit 1.05 times that, as in the collision cases.
fn law_adhesion(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_adhesion";
    let (r, k, v, fa, ka) = (1e-3, 1e3, 0.2, 1e-3, 50.0);
    let m_star = 0.5 * sphere_mass(RHO, r);
    let tc = PI * (m_star / k).sqrt();
    let dt = tc / 100.0;
    let bond = fa * fa / (2.0 * ka);
    let ke0 = 0.5 * m_star * v * v;
    let mut checks = Vec::new();
    for irreversible in [false, true] {
        let s = Species::linear(RHO, k, 0.0)?;
        let s = if irreversible {
            s.with_irreversible_adhesion(Adhesion { max_force: fa, stiffness: ka })?
        } else {
            s.with_reversible_adhesion(Adhesion { max_force: fa, stiffness: ka })?
        };
        let mut sim = Simulation::new("adhesion");
        sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01))?;
        sim.set_time_step(dt)?;
        sim.add_species(s);
        let gap = 2.0 * fa / ka + 2.37 * dt * v;
        sim.add_particle(Particle::new(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r).with_velocity(DVec3::new(
            0.5 * v,
            0.0,
            0.0,
        )))?;
        sim.add_particle(Particle::new(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r).with_velocity(DVec3::new(
            -0.5 * v,
            0.0,
            0.0,
        )))?;
        sim.set_time_max(100.0 * tc)?;
        let mut energy = Vec::new();
        let mut rec = Recorder::new(Pair::Spheres);
        {
            struct Both<'a>(&'a mut Recorder, &'a mut Vec<f64>);
            impl Hooks for Both<'_> {
                fn custom_output(&mut self, sim: &Simulation) {
                    self.0.custom_output(sim);
                    let e = sim.energies();
                    self.1.push(e.kinetic + e.rotational + e.elastic);
                }
                fn continue_solve(&mut self, sim: &Simulation) -> bool {
                    self.0.continue_solve(sim)
                }
            }
            sim.solve(&mut Both(&mut rec, &mut energy), &mut NoOutput)?;
        }
        ensure!(rec.ended, "the adhesive contact did not end");
        let p = sim.particles();
        let v_out = p.velocity()[1].x - p.velocity()[0].x;
        let ke1 = 0.5 * m_star * v_out * v_out;
        if irreversible {
            checks.push(Check::at_most(
                g,
                "irreversible: |(KE0 - KE1) - f_max^2/(2 k_a)| / bond energy",
                ((ke0 - ke1) - bond).abs() / bond,
                1e-3,
                "",
            ));
        } else {
            checks.push(Check::at_most(g, "reversible: |KE1 - KE0| / bond energy", (ke1 - ke0).abs() / bond, 1e-3, ""));
            let e0 = energy[0];
            let drift = worst(energy.iter().map(|e| (e - e0).abs())) / (ke0 + bond);
            let w_dt = PI / 100.0;
            checks.push(Check::at_most(
                g,
                "reversible: max |E(t) - E0| / (KE0 + bond), Simulation::energies",
                drift,
                1.05 * w_dt * w_dt / 4.0,
                "",
            ));
        }
    }
    for law in AdhesiveLaw::ALL {
        let errors: Vec<f64> = [0.02, 0.01, 0.005]
            .into_iter()
            .map(|r| adhesive_worst_over_phases(law, Integrator::VelocityVerlet, r, 16).map(|e| e.0))
            .collect::<anyhow::Result<_>>()?;
        let ratios = [errors[0] / errors[1], errors[1] / errors[2]];
        checks.push(
            Check::at_least(
                g,
                format!("{}: exit-speed error ratio per halving of dt (t_c/50..t_c/200, 16 onsets)", law.name()),
                min_from(f64::INFINITY, ratios),
                3.0,
                "",
            )
            .with_detail(format!("worst errors {:.3e}, {:.3e}, {:.3e}", errors[0], errors[1], errors[2])),
        );
    }
    Ok(checks)
}

/// JKR: the largest tensile force a Hertz + JKR contact sustains is the pull-off force
/// `(3/2) pi w R*` (R* = r against a wall), reached at zero overlap; beyond it the contact is
/// unstable. A sphere (r = 1 mm, Hertz E = 1e8, nu = 0.3, e = 0.5) adheres to the wall z = 0 of
/// the same material (w = 0.05 J/m^2, reach 1e-7 m), starting at rest at its zero-gravity
/// equilibrium overlap; a gravity pulling it off (+z) approaches `g_target` as `1 - exp(-t/tau)`
/// (tau = 20 ms, 40 contact periods, so the sphere follows quasi-statically; run to 10 tau).
/// With `m g_target = (1 - eps) f_po` the sphere must stay attached, with `(1 + eps) f_po` it
/// must detach, at an `m g` within `[f_po, (1 + eps) f_po]`: this brackets the pull-off force
/// within eps = 1e-3.
fn law_jkr(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_jkr";
    let (r, e_mod, nu, w, reach, eps) = (1e-3, 1e8, 0.3, 0.05, 1e-7, 1e-3);
    let f_po = 1.5 * PI * w * r;
    let m = sphere_mass(RHO, r);
    let kh = 4.0 / 3.0 * effective_modulus(e_mod, nu, e_mod, nu) * r.sqrt();
    let delta0 = (f_po / kh).powf(2.0 / 3.0);
    // Contact stiffness at the equilibrium, 1.5 K sqrt(delta0).
    let period = 2.0 * PI * (m / (1.5 * kh * delta0.sqrt())).sqrt();
    let tau = 40.0 * period;
    struct Pull {
        g_target: f64,
        tau: f64,
        detached_at: Option<f64>,
        final_overlap: f64,
    }
    impl Hooks for Pull {
        fn actions_before_time_step(&mut self, sim: &mut Simulation) {
            let gz = self.g_target * (1.0 - (-sim.time() / self.tau).exp());
            sim.set_gravity(DVec3::new(0.0, 0.0, gz)).expect("finite gravity");
        }
        fn custom_output(&mut self, sim: &Simulation) {
            let p = sim.particles();
            self.final_overlap = p.radius()[0] - p.position()[0].z;
            if sim.wall_contacts().is_empty() && self.detached_at.is_none() {
                self.detached_at = Some(sim.gravity().z);
            }
        }
        fn continue_solve(&mut self, _: &Simulation) -> bool {
            self.detached_at.is_none()
        }
    }
    let pull = |factor: f64| -> anyhow::Result<Pull> {
        let s = Species::hertz(RHO, e_mod, nu, 0.5)?.with_jkr_adhesion(Jkr { surface_energy: w, reach })?;
        let mut sim = Simulation::new("jkr");
        sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01))?;
        sim.set_time_step(period / 100.0)?;
        sim.set_time_max(10.0 * tau)?;
        sim.add_species(s);
        sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
        sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, r - delta0), r))?;
        let mut hooks = Pull { g_target: factor * f_po / m, tau, detached_at: None, final_overlap: f64::NAN };
        sim.solve(&mut hooks, &mut NoOutput)?;
        Ok(hooks)
    };
    let below = pull(1.0 - eps)?;
    let above = pull(1.0 + eps)?;
    let g_det = above.detached_at.context("the sphere pulled at (1 + 1e-3) f_po did not detach")?;
    Ok(vec![
        Check::new(
            g,
            "pulled at (1 - 1e-3) (3/2) pi w R*: stays attached",
            match below.detached_at {
                None => format!("attached, overlap {:.2e} m", below.final_overlap),
                Some(gz) => format!("detached at m g = {:.6} f_po", m * gz / f_po),
            },
            "attached, overlap > 0",
            below.detached_at.is_none() && below.final_overlap > 0.0,
        ),
        Check::at_most(
            g,
            format!("pulled at (1 + 1e-3) f_po: m g at detachment vs f_po = {f_po:.4e} N"),
            rel(m * g_det, f_po),
            eps,
            "rel",
        ),
    ])
}

// ===== plastic laws =====

/// Luding's elasto-plastic law and Walton-Braun (no dissipation): two spheres (r = 1 mm) head
/// on, dt = t_c(k2)/100. Luding (k1 = 1e3, k2 = 5e3, phi = 0.05, kc = 0) below and beyond
/// delta*: `e = sqrt(k1/k2(delta_max))` and the fluid-branch closed form
/// ([`luding_restitution`]); Walton-Braun `e = sqrt(k1/k2)`, and with cohesion kc = 200 the
/// energy balance of [`walton_braun_restitution`]; kc = 1e3 captures the pair.
///
/// Tolerance 5e-3 (relative), within contact-verification.md's "closed form: <= 1 %"
/// (section 0): the errors come from the kinks of the force law (touching, the switch to the
/// unloading branch at zero relative velocity, the force-free overlap, the cohesive kink), at
/// each of which velocity Verlet's energy error is bounded by `(w dt)^2/4` of the elastic
/// energy there, `(w2 dt)^2/4` = 2.5e-4 of the impact energy for the stiffest branch; relative
/// to the rebound energy that is 3e-3 for kc = 200 (which returns 7.7 % of the impact energy),
/// 1.6e-3 in e, and less for the others.
fn law_plastic(_: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "law_plastic";
    let (r, k1, k2) = (1e-3, 1e3, 5e3);
    let m_star = 0.5 * sphere_mass(RHO, r);
    let dt = PI * (m_star / k2).sqrt() / 100.0;
    let collide = |s: Species, v: f64| -> anyhow::Result<Option<f64>> {
        let mut sim = Simulation::new("plastic");
        sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01))?;
        sim.set_time_step(dt)?;
        sim.add_species(s);
        let gap = 2.37 * dt * v;
        sim.add_particle(Particle::new(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r).with_velocity(DVec3::new(
            0.5 * v,
            0.0,
            0.0,
        )))?;
        sim.add_particle(Particle::new(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r).with_velocity(DVec3::new(
            -0.5 * v,
            0.0,
            0.0,
        )))?;
        sim.set_time_max(2000.0 * dt)?;
        let mut rec = Recorder::new(Pair::Spheres);
        sim.solve(&mut rec, &mut NoOutput)?;
        let p = sim.particles();
        Ok(rec.ended.then(|| (p.velocity()[1].x - p.velocity()[0].x) / v))
    };
    let phi = 0.05;
    let ds = k2 / (k2 - k1) * phi * 2.0 * (0.5 * r);
    let v_star = ds * (k1 / m_star).sqrt();
    let mut checks = Vec::new();
    for (name, v) in [("below delta*", 0.5 * v_star), ("fluid branch", 2.0 * v_star)] {
        let e = collide(Species::linear_plastic(RHO, k1, k2, 0.0, phi, 0.0)?, v)?
            .context("Luding pair did not separate")?;
        let cf = luding_restitution(k1, k2, phi, m_star, 0.5 * r, v);
        checks.push(Check::at_most(
            g,
            format!("Luding {name}: restitution vs closed form {cf:.5}"),
            rel(e, cf),
            5e-3,
            "rel",
        ));
    }
    let v = 0.05;
    let e = collide(Species::walton_braun(RHO, k1, k2, 0.0, 1.0, 0.0)?, v)?
        .context("Walton-Braun pair did not separate")?;
    checks.push(Check::at_most(g, "Walton-Braun: restitution vs sqrt(k1/k2)", rel(e, (k1 / k2).sqrt()), 5e-3, "rel"));
    for kc in [200.0, 1e3] {
        let out = collide(Species::walton_braun(RHO, k1, k2, kc, 1.0, 0.0)?, v)?;
        match walton_braun_restitution(k1, k2, kc, m_star, v) {
            Some(cf) => {
                let e = out.context("the cohesive pair did not separate")?;
                checks.push(Check::at_most(
                    g,
                    format!("Walton-Braun kc = {kc}: restitution vs energy balance {cf:.5}"),
                    rel(e, cf),
                    5e-3,
                    "rel",
                ));
            }
            None => checks.push(Check::new(
                g,
                format!("Walton-Braun kc = {kc}: captured (E_out < 0)"),
                if out.is_some() { "separated" } else { "captured" },
                "captured",
                out.is_none(),
            )),
        }
    }
    Ok(checks)
}

// ===== energy of a sticking contact in .ene =====

/// `.ene` elastic energy includes the tangential spring: a sphere (r = 5 mm, linear k = 1e5,
/// sliding spring k_t = 2/7 k, no dissipation, mu = 0.8) rests on a wall, or on a fixed sphere
/// of the same size (a pair contact: the engine's blocked linear + sliding kernel), placed so
/// that the free sphere's centre is at z = 0 (the gravitational energy is then small and the
/// file's 10 digits resolve the total), and gets a tangential kick of 1e-3 m/s that static
/// friction holds (peak spring force 0.32 of the cap). The contact point oscillates with the
/// effective mass `m_eff = (1/m + a^2/I)^-1` (2m/7 for the lever a = r; here a = r - delta/2),
/// so the spring stores `m_eff/m` of the kick energy at its peaks. The run writes `.ene`
/// through `FileOutput` every 10 steps for one period of the oscillation (0.72 ms, 3600 steps
/// of dt = 2e-7 s). Checks:
///
/// - every record's elasticEnergy equals `k delta^2/2 + k_t |xi|^2/2` of the engine's state
///   (overlap, spring of the contact) at that step, to the file's 10 significant digits
///   (relative rounding at most 5e-10; limit 1e-9);
/// - the peak spring energy (sampled every step) is `m_eff/m` of the kick energy: limit 1e-4
///   (the sampled peak of `sin^2` is low by at most `(pi/3600)^2` = 8e-7, velocity Verlet's
///   amplitude error is `(w dt)^2` = 3e-6; on the sphere, gravity's rolling-over stiffness
///   `-m g/(2r)` is 4e-5 of k_t);
/// - the total energy of the file (gravitational + kinetic + rotational + elastic) stays within
///   velocity Verlet's bounded error of its initial value: `(w dt)^2/4` of the largest elastic
///   (spring) energy, +5 % (without the spring term it would swing by `m_eff/m` = 0.29 of the
///   kick energy; a spring advanced with the predicted instead of the half-step velocity loses
///   `pi w dt` = 5e-3 of its energy per period).
fn ene_tangential_spring(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let mut checks = sticking_spring(dir, false)?;
    checks.extend(sticking_spring(dir, true)?);
    Ok(checks)
}

/// One run of [`ene_tangential_spring`]: on the wall (`pair = false`) or on a fixed sphere.
fn sticking_spring(dir: &Path, pair: bool) -> anyhow::Result<Vec<Check>> {
    let g = "ene_tangential_spring";
    let label = if pair { "on a fixed sphere (blocked pair kernel)" } else { "on a wall" };
    let name = if pair { "sticking_pair" } else { "sticking_wall" };
    let (r, k, kick, dt) = (5e-3, 1e5, 1e-3, 2e-7);
    let kt = 2.0 / 7.0 * k;
    let m = sphere_mass(RHO, r);
    let species = Species::linear(RHO, k, 0.0)?.with_sliding_friction(Friction {
        stiffness: kt,
        dissipation: 0.0,
        coefficient: 0.8,
    })?;
    let delta = m * G / k;
    let a = r - 0.5 * delta;
    let m_eff = 1.0 / (1.0 / m + a * a / (0.4 * m * r * r));
    let w_t = (kt / m_eff).sqrt();
    let period = 2.0 * PI / w_t;
    let mut sim = Simulation::new(name);
    sim.set_domain(DVec3::new(-0.1, -0.1, -4.0 * r), DVec3::new(0.1, 0.1, 2.0 * r))?;
    sim.set_time_step(dt)?;
    sim.set_time_max(period)?;
    sim.set_gravity(DVec3::new(0.0, 0.0, -G))?;
    sim.add_species(species);
    if pair {
        sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, -2.0 * r), r).fixed())?;
    } else {
        sim.add_wall(Wall::infinite(DVec3::NEG_Z, r)?)?;
    }
    let free =
        sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, -delta), r).with_velocity(DVec3::new(kick, 0.0, 0.0)))?;
    let mut settings = OutputSettings::every(10);
    settings.data = FileSpec::none();
    settings.fstat = FileSpec::none();
    settings.restart = FileSpec::none();
    let mut out = FileOutput::new(dir, name, settings)?;
    let mut expected = Vec::new();
    let mut spring_peak = 0.0f64;
    sim.solve(
        &mut Watch(|s: &Simulation| {
            let p = s.particles();
            let x = p.position()[free];
            let (overlap, xi) = if pair {
                let c = s.pair_contacts();
                (2.0 * r - (x - p.position()[0]).length(), c.first().map_or(DVec3::ZERO, |c| c.history.sliding))
            } else {
                (-x.z, s.wall_contacts().first().map_or(DVec3::ZERO, |c| c.history.sliding))
            };
            let spring = 0.5 * kt * xi.length_squared();
            spring_peak = nan_max(spring_peak, spring);
            expected.push((s.time(), 0.5 * k * nan_max(overlap, 0.0).powi(2) + spring));
        }),
        &mut out,
    )?;
    drop(out);
    let ene = read_ene(&dir.join(format!("{name}.ene")))?;
    ensure!(ene.len() > 300, "expected a record every 10 steps, got {} records", ene.len());
    let mut worst_energy = 0.0f64;
    for rec in &ene {
        let (_, e) = expected
            .iter()
            .min_by(|a, b| (a.0 - rec.time).abs().total_cmp(&(b.0 - rec.time).abs()))
            .context("no samples")?;
        worst_energy = nan_max(worst_energy, rel(rec.elastic, *e));
    }
    let kick_energy = 0.5 * m * kick * kick;
    let e0 = ene[0].total();
    let drift = worst(ene.iter().map(|r| (r.total() - e0).abs())) / kick_energy;
    let bound = 1.05 * (w_t * dt).powi(2) / 4.0 * (m_eff / m);
    Ok(vec![
        Check::at_most(
            g,
            format!("{label}: .ene elasticEnergy vs k delta^2/2 + k_t |xi|^2/2"),
            worst_energy,
            1e-9,
            "rel",
        ),
        Check::at_most(
            g,
            format!("{label}: peak spring energy vs m_eff/m (2/7) of the kick energy"),
            rel(spring_peak / kick_energy, m_eff / m),
            1e-4,
            "rel",
        ),
        Check::at_most(g, format!("{label}: .ene total energy, max |E - E0| over one period"), drift, bound, "of kick"),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_reference_data_names_the_place_it_must_be() {
        let e = curve("no_such_file.dat", "").unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("no_such_file.dat") && msg.contains("testdata/chung_ooi"), "{msg}");
    }

    #[test]
    fn helpers() {
        let p = [(0.0, 0.0), (1.0, 2.0), (3.0, 0.0)];
        assert_eq!(interpolate(&p, 0.5), Some(1.0));
        assert_eq!(interpolate(&p, 2.0), Some(1.0));
        assert_eq!(interpolate(&p, 3.5), None);
        // The parabola through samples of -(t - 0.3)^2 peaks at 0.
        let s: Vec<Sample> =
            (0..5).map(|k| Sample { t: k as f64, overlap: -(k as f64 - 2.3).powi(2), normal_force: 0.0 }).collect();
        assert!(peak(&s, |p| p.overlap).abs() < 1e-12);
        let trace = [(0.0, 1.0), (1.0, 0.5), (2.0, -0.5)];
        assert_eq!(first_zero(&trace), Some(1.5));
        // Contact time from interpolated zero crossings.
        let s: Vec<Sample> = [(0.0, -1.0), (1.0, 1.0), (2.0, 1.0), (3.0, -1.0)]
            .iter()
            .map(|&(t, d)| Sample { t, overlap: d, normal_force: 0.0 })
            .collect();
        assert_eq!(contact_time(&s).unwrap(), 2.0);
    }
}
