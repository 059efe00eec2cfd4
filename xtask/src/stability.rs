//! Stability and accuracy measurements behind `cargo xtask chart` and the stability cases:
//! the stability sweep (dt/t_c upward until an isolated contact blows up), integrator error
//! against cost on elastic collisions, and the k-independence helper.

use std::f64::consts::PI;
use std::time::Instant;

use mercury::contact::{Adhesion, HertzViscoelastic, Jkr};
use mercury::core::{Integrator, NoOutput, SolveError};
use mercury::prelude::*;

/// Contact laws of the sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SweepLaw {
    /// Linear spring-dashpot with this restitution (1: undamped).
    Linear(f64),
    /// Undamped Hertz.
    HertzElastic,
    /// Hertz with MercuryDPM's restitution-preserving dashpot at this restitution
    /// (`HertzViscoelastic::from_restitution`).
    HertzDamped(f64),
}

impl SweepLaw {
    /// Undamped linear spring.
    pub const LINEAR_ELASTIC: Self = Self::Linear(1.0);

    /// Every law of the sweep.
    pub const ALL: [Self; 7] = [
        Self::Linear(1.0),
        Self::Linear(0.5),
        Self::Linear(0.1),
        Self::Linear(0.01),
        Self::HertzElastic,
        Self::HertzDamped(0.5),
        Self::HertzDamped(0.1),
    ];

    /// Name in tables.
    pub fn name(self) -> String {
        match self {
            Self::Linear(e) => format!("linear (e = {e})"),
            Self::HertzElastic => "Hertz (e = 1)".into(),
            Self::HertzDamped(e) => format!("Hertz (e = {e})"),
        }
    }

    /// Restitution coefficient.
    pub fn restitution(self) -> f64 {
        match self {
            Self::Linear(e) => e,
            Self::HertzElastic => 1.0,
            Self::HertzDamped(e) => e,
        }
    }
}

/// Radius, mass, gravity and equilibrium overlap of the resting-contact scene.
const R: f64 = 0.5;
const G: f64 = 10.0;
const DELTA_EQ: f64 = 1e-3;

fn unit_density() -> f64 {
    1.0 / (4.0 / 3.0 * PI * R * R * R)
}

/// The resting-contact scene of the sweep: a unit-mass sphere (radius 0.5) resting on the
/// floor under gravity 10 at its equilibrium overlap 1e-3, perturbed by a downward speed
/// giving an oscillation amplitude of 1e-3 of the overlap (it stays in contact while the
/// scheme is stable). Returns the scene and its contact time: linear `pi /
/// sqrt(k/m - (gamma/2m)^2)`; Hertz, damped or not, `pi sqrt(m/k_t)` with the tangent
/// stiffness `k_t = 3/2 m g / delta_eq` at the equilibrium overlap (the undamped time, as the
/// engine's time-step analysis uses for Hertz).
pub fn resting_scene(law: SweepLaw, integrator: Integrator, ratio: f64) -> anyhow::Result<(Simulation, f64)> {
    let mut sim = Simulation::new("resting");
    sim.set_domain(DVec3::splat(-2.0), DVec3::splat(2.0))?;
    let (species, tc, k_t) = match law {
        SweepLaw::Linear(e) => {
            let k = G / DELTA_EQ;
            let tc0 = PI / k.sqrt();
            let l = if e == 1.0 {
                LinearViscoelastic::new(k, 0.0)?
            } else {
                // Stiffness k with restitution e: t_c from k and e.
                let ln = -e.ln();
                let tc = tc0 * (1.0 + (ln / PI).powi(2)).sqrt();
                LinearViscoelastic::for_reduced_mass(tc, e, 1.0)?
            };
            let tc = l.collision_time(1.0)?;
            (Species::linear(unit_density(), l.stiffness, l.dissipation)?, tc, l.stiffness)
        }
        SweepLaw::HertzElastic | SweepLaw::HertzDamped(_) => {
            // m g = 4/3 E* sqrt(R) delta^(3/2).
            let e_star = G / (4.0 / 3.0 * R.sqrt() * DELTA_EQ.powf(1.5));
            let h = match law {
                SweepLaw::HertzDamped(e) => HertzViscoelastic::from_restitution(e_star, e)?,
                _ => HertzViscoelastic::new(e_star, 0.0)?,
            };
            let k_t = 1.5 * G / DELTA_EQ;
            (Species::new(unit_density(), NormalModel::HertzianViscoelastic(h))?, PI / k_t.sqrt(), k_t)
        }
    };
    sim.add_species(species);
    sim.set_gravity(DVec3::new(0.0, 0.0, -G))?;
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
    let omega = k_t.sqrt();
    let amplitude = 1e-3 * DELTA_EQ;
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, R - DELTA_EQ), R).with_velocity(DVec3::new(
        0.0,
        0.0,
        -amplitude * omega,
    )))?;
    sim.set_time_step(ratio * tc)?;
    sim.set_integrator(integrator);
    sim.set_stability_check(false);
    Ok((sim, tc))
}

/// A unit-mass sphere (radius 0.5) squeezed between a floor and a ceiling, overlapping each
/// by 1e-3, on undamped linear springs (k = 1e4, t_c = pi/100 per contact), moving at 0.01:
/// two springs in parallel, so the motion is unstable above `dt/t_c = 2/(pi sqrt 2)` and the
/// particle cannot escape the contacts. At `dt = ratio t_c` with the stability check off.
pub fn sandwich_scene(ratio: f64) -> anyhow::Result<(Simulation, f64)> {
    let mut sim = Simulation::new("sandwich");
    sim.set_domain(DVec3::splat(-2.0), DVec3::splat(2.0))?;
    let k = 1e4;
    sim.add_species(Species::linear(unit_density(), k, 0.0)?);
    let d = 1e-3;
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
    sim.add_wall(Wall::infinite(DVec3::Z, 2.0 * (R - d))?)?;
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, R - d), R).with_velocity(DVec3::new(0.0, 0.0, 0.01)))?;
    let tc = PI / k.sqrt();
    sim.set_time_step(ratio * tc)?;
    sim.set_stability_check(false);
    Ok((sim, tc))
}

/// Watches the amplitude of the resting contact and stops when it has grown 100-fold.
struct Watch {
    amplitude: f64,
    failed: bool,
}

impl Hooks for Watch {
    fn continue_solve(&mut self, sim: &Simulation) -> bool {
        let z = sim.particles().position()[0].z;
        if !z.is_finite() || ((R - DELTA_EQ) - z).abs() > 100.0 * self.amplitude {
            self.failed = true;
        }
        !self.failed
    }
}

/// Whether the resting contact stays bounded for 2000 steps at `dt = ratio t_c`: the
/// oscillation amplitude must stay below 100 times its initial value (0.1 of the overlap),
/// and the engine must not report a blow-up.
pub fn resting_stable(law: SweepLaw, integrator: Integrator, ratio: f64) -> anyhow::Result<bool> {
    let (mut sim, _) = resting_scene(law, integrator, ratio)?;
    sim.set_time_max(2000.0 * sim.time_step())?;
    let mut w = Watch { amplitude: 1e-3 * DELTA_EQ, failed: false };
    match sim.solve(&mut w, &mut NoOutput) {
        Ok(_) => Ok(!w.failed),
        Err(SolveError::BlowUp { .. }) => Ok(false),
        Err(e) => Err(e.into()),
    }
}

/// Sweeps `dt / t_c` upward (steps of 0.01 from 0.05, then of 0.0005 in the failing
/// interval) until the resting contact fails; returns the largest stable ratio.
pub fn critical_ratio(law: SweepLaw, integrator: Integrator) -> anyhow::Result<f64> {
    let mut r = 0.05;
    while resting_stable(law, integrator, r + 0.01)? {
        r += 0.01;
        if r > 5.0 {
            anyhow::bail!("{} with {}: no failure up to dt = 5 t_c", integrator.name(), law.name());
        }
    }
    while resting_stable(law, integrator, r + 0.0005)? {
        r += 0.0005;
    }
    // On the grid of 0.0005 (the sums above carry rounding of a few 1e-16).
    Ok((r * 1e4).round() / 1e4)
}

/// One row of the stability table.
#[derive(Debug, Clone)]
pub struct StabilityRow {
    /// Integrator.
    pub integrator: Integrator,
    /// Law.
    pub law: SweepLaw,
    /// Largest stable dt/t_c (resolution 0.0005).
    pub critical: f64,
}

/// The stability sweep for every integrator and law.
pub fn stability_table() -> anyhow::Result<Vec<StabilityRow>> {
    let mut rows = Vec::new();
    for integrator in Integrator::ALL {
        for law in SweepLaw::ALL {
            let critical = critical_ratio(law, integrator)?;
            let enforced = integrator.critical_ratio(law.restitution());
            println!(
                "stability: {:<24} {:<18} critical dt/t_c = {critical:.4} (enforced table value {enforced:.4})",
                integrator.name(),
                law.name()
            );
            rows.push(StabilityRow { integrator, law, critical });
        }
    }
    Ok(rows)
}

// ----- collisions: error against cost -----

/// Laws of the collision error charts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CollisionLaw {
    /// Linear spring-dashpot.
    Linear,
    /// Hertz with MercuryDPM's dashpot `d sqrt(m* k)`.
    Hertz,
}

/// A measured head-on collision.
#[derive(Debug, Clone, Copy)]
pub struct CollisionRow {
    /// dt / t_c.
    pub ratio: f64,
    /// |e / e_exact - 1|.
    pub restitution_error: f64,
    /// |t_measured / t_c - 1|.
    pub contact_time_error: f64,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
    /// The measured restitution coefficient.
    pub restitution: f64,
    /// The measured contact time.
    pub contact_time: f64,
}

/// Records the gap and the relative speed of particles 0 and 1.
#[derive(Default)]
struct Gap {
    samples: Vec<(f64, f64, f64)>,
}

impl Hooks for Gap {
    fn custom_output(&mut self, sim: &Simulation) {
        let p = sim.particles();
        let gap = p.position()[1].x - p.position()[0].x - p.radius()[0] - p.radius()[1];
        self.samples.push((sim.time(), gap, p.velocity()[1].x - p.velocity()[0].x));
    }
}

/// The collision scene of the charts: two unit-radius spheres (density 1) head on at
/// relative speed 1 with restitution `e`, contact time 1e-2. Linear: the law of that
/// contact time and restitution (closed forms exact: t_c, e). Hertz: E* chosen for the
/// elastic contact time 1e-2 at this speed, MercuryDPM's dashpot for `e` (exact mapping); the
/// damped contact time from `HertzViscoelastic::collision`. Returns what the chart's runs of
/// every code share: (the law's parameters, exact contact time).
#[derive(Debug, Clone, Copy)]
pub struct CollisionScene {
    /// Normal law.
    pub law: CollisionLaw,
    /// Restitution coefficient (1: elastic).
    pub restitution: f64,
    /// Linear: stiffness k (N/m); Hertz: effective modulus E*.
    pub stiffness: f64,
    /// Linear: dashpot gamma (N s/m); Hertz: dissipation parameter d.
    pub dissipation: f64,
    /// Reduced mass m* of the pair.
    pub reduced_mass: f64,
    /// Exact contact time.
    pub contact_time: f64,
}

/// The scene of [`collision`] for `law` and restitution `e`.
pub fn collision_scene(law: CollisionLaw, e: f64) -> anyhow::Result<CollisionScene> {
    let (r, v0, tc) = (1.0, 1.0, 1e-2);
    let m_red = 0.5 * 4.0 / 3.0 * PI * r * r * r;
    Ok(match law {
        CollisionLaw::Linear => {
            let l = LinearViscoelastic::for_reduced_mass(tc, e, m_red)?;
            CollisionScene {
                law,
                restitution: e,
                stiffness: l.stiffness,
                dissipation: l.dissipation,
                reduced_mass: m_red,
                contact_time: tc,
            }
        }
        CollisionLaw::Hertz => {
            // t_c scales as E*^(-2/5): find E* from a reference modulus.
            let h1 = HertzViscoelastic::new(1.0, 0.0)?;
            let t1 = h1.collision(m_red, 0.5 * r, v0)?.time;
            let h = HertzViscoelastic::from_restitution((t1 / tc).powf(2.5), e)?;
            let exact = h.collision(m_red, 0.5 * r, v0)?.time;
            CollisionScene {
                law,
                restitution: e,
                stiffness: h.elastic_modulus,
                dissipation: h.dissipation,
                reduced_mass: m_red,
                contact_time: exact,
            }
        }
    })
}

/// The contact time and the restitution from samples `(t, gap, relative velocity)`: the
/// contact's start and end interpolated between samples.
fn contact_of(s: &[(f64, f64, f64)]) -> Option<(f64, f64)> {
    let cross = |a: &(f64, f64, f64), b: &(f64, f64, f64)| a.0 + (b.0 - a.0) * a.1 / (a.1 - b.1);
    let begin = s.windows(2).find(|w| w[0].1 > 0.0 && w[1].1 <= 0.0).map(|w| cross(&w[0], &w[1]))?;
    let end = s.windows(2).rev().find(|w| w[0].1 <= 0.0 && w[1].1 > 0.0).map(|w| cross(&w[0], &w[1]))?;
    Some((end - begin, -s.last()?.2 / s.first()?.2))
}

/// The start gap (the contact begins a quarter step into a step) and the run length.
fn collision_span(scene: &CollisionScene, dt: f64) -> (f64, f64) {
    let gap0 = dt * 20.25;
    (gap0, gap0 + 2.0 * scene.contact_time + 5.0 * dt)
}

/// Two unit-radius spheres (density 1) colliding head on at relative speed 1 with
/// restitution `e` ([`collision_scene`]), at `dt = ratio t_c`, with `integrator`. Contact
/// start and end are interpolated between samples of every step; the contact onset falls at
/// a quarter step. The wall time is the fastest of three further runs that record nothing
/// (the time loop only, `RunSummary::wall_seconds`, as LAMMPS' "Loop time").
pub fn collision(law: CollisionLaw, e: f64, integrator: Integrator, ratio: f64) -> anyhow::Result<CollisionRow> {
    let scene = collision_scene(law, e)?;
    let build = || -> anyhow::Result<Simulation> {
        let r = 1.0;
        let mut sim = Simulation::new("collision");
        sim.set_domain(DVec3::splat(-4.0), DVec3::splat(4.0))?;
        let species = match law {
            CollisionLaw::Linear => Species::linear(1.0, scene.stiffness, scene.dissipation)?,
            CollisionLaw::Hertz => Species::new(
                1.0,
                NormalModel::HertzianViscoelastic(HertzViscoelastic::new(scene.stiffness, scene.dissipation)?),
            )?,
        };
        sim.add_species(species);
        let dt = ratio * scene.contact_time;
        sim.set_time_step(dt)?;
        sim.set_integrator(integrator);
        sim.set_stability_check(false);
        let (gap0, tmax) = collision_span(&scene, dt);
        let x = r + 0.5 * gap0;
        sim.add_particle(Particle::new(DVec3::new(-x, 0.0, 0.0), r).with_velocity(DVec3::new(0.5, 0.0, 0.0)))?;
        sim.add_particle(Particle::new(DVec3::new(x, 0.0, 0.0), r).with_velocity(DVec3::new(-0.5, 0.0, 0.0)))?;
        sim.set_time_max(tmax)?;
        Ok(sim)
    };
    let mut rec = Gap::default();
    build()?.solve(&mut rec, &mut NoOutput)?;
    let Some((t, e_out)) = contact_of(&rec.samples) else {
        anyhow::bail!("{}: no complete contact at dt/t_c = {ratio}", integrator.name());
    };
    let mut wall_seconds = f64::INFINITY;
    for _ in 0..3 {
        wall_seconds = mercury::check::nan_min(wall_seconds, build()?.solve(&mut NoHooks, &mut NoOutput)?.wall_seconds);
    }
    Ok(CollisionRow {
        ratio,
        restitution_error: (e_out / e - 1.0).abs(),
        contact_time_error: (t / scene.contact_time - 1.0).abs(),
        wall_seconds,
        restitution: e_out,
        contact_time: t,
    })
}

/// The same collision through LAMMPS (`xtask/lammps/collision.in`: `pair granular` hooke or
/// hertz, `fix nve/sphere`): hooke `kn = k` with `damping mass_velocity` (`damp = gamma/m*`),
/// hertz `kn = 4/3 E*` with `damping tsuji` (the coefficient whose polynomial gives mercury's
/// d; the dashpot `d sqrt(m* k_n)` is MercuryDPM's and mercury's), elastic: `damping
/// velocity` with 0. The errors come from a run that prints the gap every step, the wall time
/// (LAMMPS' loop time, the fastest of three) from runs that print nothing per step.
pub fn lammps_collision(lmp: &std::path::Path, law: CollisionLaw, e: f64, ratio: f64) -> anyhow::Result<CollisionRow> {
    use crate::lammps::{num, run, tsuji_coefficient};
    let scene = collision_scene(law, e)?;
    let dt = ratio * scene.contact_time;
    let (gap0, tmax) = collision_span(&scene, dt);
    let nsteps = (tmax / dt).ceil() as u64;
    let (model, kn, damp, dmodel) = match law {
        _ if e == 1.0 => (
            if law == CollisionLaw::Linear { "hooke" } else { "hertz" },
            if law == CollisionLaw::Linear { scene.stiffness } else { 4.0 / 3.0 * scene.stiffness },
            0.0,
            "velocity",
        ),
        CollisionLaw::Linear => ("hooke", scene.stiffness, scene.dissipation / scene.reduced_mass, "mass_velocity"),
        CollisionLaw::Hertz => ("hertz", 4.0 / 3.0 * scene.stiffness, tsuji_coefficient(scene.dissipation)?, "tsuji"),
    };
    let vars = |trace: bool, reps: &[&str]| {
        vec![
            ("model", vec![model.to_string()]),
            ("kn", vec![num(kn)]),
            ("damp", vec![num(damp)]),
            ("dmodel", vec![dmodel.to_string()]),
            ("dt", vec![num(dt)]),
            ("nsteps", vec![nsteps.to_string()]),
            ("gap", vec![num(gap0)]),
            ("trace", vec![if trace { "1" } else { "0" }.to_string()]),
            ("rep", reps.iter().map(|s| s.to_string()).collect()),
        ]
    };
    let traced = run(lmp, "collision.in", &vars(true, &["1"]))?;
    let samples: Vec<(f64, f64, f64)> = traced.traces.iter().map(|t| (t[0] * dt, t[1], t[2])).collect();
    let Some((t, e_out)) = contact_of(&samples) else {
        anyhow::bail!("LAMMPS: no complete contact at dt/t_c = {ratio}");
    };
    let timed = run(lmp, "collision.in", &vars(false, &["1", "2", "3"]))?;
    let wall_seconds = mercury::check::min_from(f64::INFINITY, timed.loop_seconds.iter().copied());
    anyhow::ensure!(wall_seconds.is_finite(), "LAMMPS printed no loop time");
    Ok(CollisionRow {
        ratio,
        restitution_error: (e_out / e - 1.0).abs(),
        contact_time_error: (t / scene.contact_time - 1.0).abs(),
        wall_seconds,
        restitution: e_out,
        contact_time: t,
    })
}

// ----- k-independence -----

/// How an observable changes with the stiffness: the observable at `k, 2k, 4k, ...` and
/// its relative change from each stiffness to the next.
#[derive(Debug, Clone)]
pub struct KIndependence {
    /// (stiffness, observable, wall seconds) per run.
    pub runs: Vec<(f64, f64, f64)>,
}

impl KIndependence {
    /// Relative change of the observable from each stiffness to the next (doubling).
    pub fn changes(&self) -> Vec<f64> {
        self.runs.windows(2).map(|w| (w[1].1 / w[0].1 - 1.0).abs()).collect()
    }

    /// One line per run and the relative changes.
    pub fn report(&self, what: &str) -> String {
        let mut s = String::new();
        for (i, (k, o, w)) in self.runs.iter().enumerate() {
            let change =
                if i == 0 { String::new() } else { format!(", {:.2} % from k/2", 100.0 * self.changes()[i - 1]) };
            s += &format!("k = {k:e}: {what} = {o:.6e} ({w:.2} s){change}\n");
        }
        s
    }
}

/// Runs `observable(k)` at `k, 2k, 4k, ...` (`doublings + 1` stiffnesses), timing each run:
/// the seed's "check for k-independence".
pub fn k_independence(
    k: f64,
    doublings: u32,
    mut observable: impl FnMut(f64) -> anyhow::Result<f64>,
) -> anyhow::Result<KIndependence> {
    let mut runs = Vec::new();
    for i in 0..=doublings {
        let ki = k * 2f64.powi(i as i32);
        let start = Instant::now();
        let o = observable(ki)?;
        runs.push((ki, o, start.elapsed().as_secs_f64()));
    }
    Ok(KIndependence { runs })
}

// ----- accuracy of the restitution against the time step -----

/// The normal law of [`worst_restitution_error`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AccuracyLaw {
    /// Linear spring-dashpot set from `(t_c, e)`; reference: the closed form `e`.
    Linear,
    /// Hertz with MercuryDPM's dashpot (`HertzViscoelastic::from_restitution`), `E*` chosen for
    /// the elastic contact time `t_c` at the approach speed; reference: the same collision at
    /// 2000 steps per collision.
    Hertz,
}

/// One head-on collision of two equal spheres (radius 1, density 1, approach speed 1) at
/// `dt = t_c / steps`, the contact starting `phase` of a step after a step boundary: the
/// measured restitution (relative velocity after over before).
fn collision_restitution(
    law: AccuracyLaw,
    e: f64,
    steps: f64,
    integrator: Integrator,
    phase: f64,
) -> anyhow::Result<f64> {
    let (r, v0, tc) = (1.0, 1.0, 1e-2);
    let m_red = 0.5 * 4.0 / 3.0 * PI * r * r * r;
    let mut sim = Simulation::new("collision");
    sim.set_domain(DVec3::splat(-4.0), DVec3::splat(4.0))?;
    let species = match law {
        AccuracyLaw::Linear => {
            let l = LinearViscoelastic::for_reduced_mass(tc, e, m_red)?;
            Species::linear(1.0, l.stiffness, l.dissipation)?
        }
        AccuracyLaw::Hertz => {
            let t1 = HertzViscoelastic::new(1.0, 0.0)?.collision(m_red, 0.5 * r, v0)?.time;
            let h = HertzViscoelastic::from_restitution((t1 / tc).powf(2.5), e)?;
            Species::new(1.0, NormalModel::HertzianViscoelastic(h))?
        }
    };
    sim.add_species(species);
    let dt = tc / steps;
    sim.set_time_step(dt)?;
    sim.set_integrator(integrator);
    let gap0 = v0 * dt * (3.0 + phase);
    let x = r + 0.5 * gap0;
    sim.add_particle(Particle::new(DVec3::new(-x, 0.0, 0.0), r).with_velocity(DVec3::new(0.5 * v0, 0.0, 0.0)))?;
    sim.add_particle(Particle::new(DVec3::new(x, 0.0, 0.0), r).with_velocity(DVec3::new(-0.5 * v0, 0.0, 0.0)))?;
    sim.set_time_max(gap0 / v0 + 3.0 * tc + 5.0 * dt)?;
    sim.solve(&mut NoHooks, &mut NoOutput)?;
    let p = sim.particles();
    Ok((p.velocity()[1].x - p.velocity()[0].x) / v0)
}

/// The worst relative restitution error `|e(dt) / e_ref - 1|` of the collision of
/// [`collision_restitution`] at `dt = t_c / steps_per_collision`, over `phases` contact
/// onsets spread over one step (in a real scene a collision starts anywhere within a step).
/// A NaN is returned as such, never lost in the maximum.
pub fn worst_restitution_error(
    law: AccuracyLaw,
    e: f64,
    steps_per_collision: f64,
    integrator: Integrator,
    phases: usize,
) -> anyhow::Result<f64> {
    let e_ref = match law {
        AccuracyLaw::Linear => e,
        AccuracyLaw::Hertz => collision_restitution(law, e, 2000.0, Integrator::VelocityVerlet, 0.37)?,
    };
    let mut errors = Vec::with_capacity(phases);
    for k in 0..phases {
        let phase = (k as f64 + 0.37) / phases as f64;
        let e_out = collision_restitution(law, e, steps_per_collision, integrator, phase)?;
        errors.push((e_out / e_ref - 1.0).abs());
    }
    Ok(mercury::check::worst(errors))
}

// ----- adhesive collisions: exit speed against dt -----

/// The adhesive laws of the adhesive collision chart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdhesiveLaw {
    /// Linear spring with reversible linear adhesion (`with_reversible_adhesion`).
    Reversible,
    /// Linear spring with irreversible linear adhesion (`with_irreversible_adhesion`).
    Irreversible,
    /// Elastic Hertz with linear JKR adhesion (`with_jkr_adhesion`).
    Jkr,
}

impl AdhesiveLaw {
    /// Every adhesive law.
    pub const ALL: [Self; 3] = [Self::Reversible, Self::Irreversible, Self::Jkr];

    /// Name in tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            Self::Reversible => "reversible",
            Self::Irreversible => "irreversible",
            Self::Jkr => "JKR (Hertz)",
        }
    }
}

/// Parameters of the adhesive collision (the scene of the `law_adhesion` case): spheres of
/// r = 1 mm, rho = 2500, head on at relative speed 0.2 m/s; linear k = 1e3 N/m; linear
/// adhesion f_max = 1e-3 N, k_a = 50 N/m (reach 2e-5 m, bond energy 1e-8 J, 2.4 % of the
/// kinetic energy in the centre-of-mass frame); JKR: elastic Hertz with the E* that gives
/// the linear law's contact time at this speed, w = f_max / (1.5 pi R*) (the same pull-off
/// force), reach 2e-5 m.
const ADH: (f64, f64, f64, f64, f64, f64) = (1e-3, 2500.0, 0.2, 1e3, 1e-3, 50.0);

/// The adhesive head-on collision at `dt = ratio t_c` (t_c = pi sqrt(m*/k) of the linear
/// spring) with the particles starting `gap` apart (surface to surface; the contact onset's
/// phase within a step follows from it and dt). Returns the relative error of the exit
/// speed against the energy balance: `v_out = v_in` (reversible, JKR: the adhesive
/// potential vanishes outside the reach) or `sqrt(v_in^2 - 2 f_max^2 / (2 k_a m*))`
/// (irreversible: the bond energy is lost, MercuryDPM's AdhesiveForceUnitTest), and the
/// wall time of the time loop.
pub fn adhesive_collision(
    law: AdhesiveLaw,
    integrator: Integrator,
    ratio: f64,
    gap: f64,
) -> anyhow::Result<(f64, f64)> {
    let (r, rho, v, k, fa, ka) = ADH;
    let m_star = 0.5 * rho * 4.0 / 3.0 * PI * r.powi(3);
    let tc = PI * (m_star / k).sqrt();
    let species = match law {
        AdhesiveLaw::Reversible => {
            Species::linear(rho, k, 0.0)?.with_reversible_adhesion(Adhesion { max_force: fa, stiffness: ka })?
        }
        AdhesiveLaw::Irreversible => {
            Species::linear(rho, k, 0.0)?.with_irreversible_adhesion(Adhesion { max_force: fa, stiffness: ka })?
        }
        AdhesiveLaw::Jkr => {
            // t_c scales as E*^(-2/5): the E* with the linear law's t_c at this speed.
            let t1 = HertzViscoelastic::new(1.0, 0.0)?.collision(m_star, 0.5 * r, v)?.time;
            let h = HertzViscoelastic::new((t1 / tc).powf(2.5), 0.0)?;
            let w = fa / (1.5 * PI * 0.5 * r);
            Species::new(rho, NormalModel::HertzianViscoelastic(h))?
                .with_jkr_adhesion(Jkr { surface_energy: w, reach: fa / ka })?
        }
    };
    let mut sim = Simulation::new("adhesive");
    sim.set_domain(DVec3::splat(-0.01), DVec3::splat(0.01))?;
    sim.add_species(species);
    let dt = ratio * tc;
    sim.set_time_step(dt)?;
    sim.set_integrator(integrator);
    sim.set_stability_check(false);
    let x = r + 0.5 * gap;
    sim.add_particle(Particle::new(DVec3::new(-x, 0.0, 0.0), r).with_velocity(DVec3::new(0.5 * v, 0.0, 0.0)))?;
    sim.add_particle(Particle::new(DVec3::new(x, 0.0, 0.0), r).with_velocity(DVec3::new(-0.5 * v, 0.0, 0.0)))?;
    // Approach, contact (about t_c), leaving the reach, and a margin.
    let reach = fa / ka;
    sim.set_time_max(gap / v + 2.0 * tc + 4.0 * reach / v + 10.0 * dt)?;
    let wall = sim.solve(&mut NoHooks, &mut NoOutput)?.wall_seconds;
    let p = sim.particles();
    let gap_end = p.position()[1].x - p.position()[0].x - 2.0 * r;
    anyhow::ensure!(gap_end > reach, "{}: the pair did not separate beyond the reach (gap {gap_end:e})", law.name());
    let v_out = p.velocity()[1].x - p.velocity()[0].x;
    let exact = match law {
        AdhesiveLaw::Irreversible => (v * v - 2.0 * fa * fa / (2.0 * ka) / m_star).sqrt(),
        _ => v,
    };
    Ok(((v_out / exact - 1.0).abs(), wall))
}

/// Contact time `pi sqrt(m*/k)` of the adhesive collision's linear spring (the time unit of
/// [`adhesive_collision`]'s `ratio`).
pub fn adhesive_contact_time() -> f64 {
    let (r, rho, _, k, _, _) = ADH;
    PI * (0.5 * rho * 4.0 / 3.0 * PI * r.powi(3) / k).sqrt()
}

/// The gap at which [`adhesive_collision`] starts: three reaches plus half a reach (the pair
/// approaches for about 1.5 t_c).
pub const ADHESIVE_GAP: f64 = 7e-5;

/// The largest exit-speed error of [`adhesive_collision`] over `phases` contact onsets spread
/// evenly over one step (the start gap `ADHESIVE_GAP + (k + 1/2)/phases v dt`), and the
/// fastest wall time of those runs.
pub fn adhesive_worst_over_phases(
    law: AdhesiveLaw,
    integrator: Integrator,
    ratio: f64,
    phases: usize,
) -> anyhow::Result<(f64, f64)> {
    let step = ADH.2 * ratio * adhesive_contact_time();
    let mut err = Vec::with_capacity(phases);
    let mut wall = f64::INFINITY;
    for k in 0..phases {
        let (e, w) =
            adhesive_collision(law, integrator, ratio, ADHESIVE_GAP + (k as f64 + 0.5) / phases as f64 * step)?;
        err.push(e);
        wall = wall.min(w);
    }
    Ok((mercury::check::worst(err), wall))
}
