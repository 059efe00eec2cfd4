//! Time-step analysis: the contact time of every species pair a scene can form, the
//! stability limit of the chosen integrator for it, and the model summary printed when a run
//! starts.
//!
//! Contact times (contact-verification.md 1.1-1.2, performance-anchors.md 6.2-6.3):
//!
//! * linear spring-dashpot: `t_c = pi / sqrt(k/m* - (gamma/2m*)^2)`;
//! * Luding's elasto-plastic law: its collision time, and for stability the stiffest branch
//!   `k2`: `pi sqrt(m*/k2)`;
//! * Hertz: the elastic collision time at the scene's largest impact speed `v`,
//!   `t_c = 2.94328 delta_max / v` with `delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)`,
//!   and for stability `pi sqrt(m*/k_t)` with the tangent stiffness
//!   `k_t = 2 E* sqrt(R* delta_max)` at the largest overlap (LIGGGHTS' "Hertz time" check
//!   uses the same `v_max` scaling);
//! * Hertz-Mindlin: also the Rayleigh time `t_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766)`
//!   (LIGGGHTS' `fix check/timestep/gran`, performance-anchors.md 3 and 6), with `nu` and `G`
//!   recovered from the effective moduli of two bodies of one material,
//!   `G*/E* = (1 - nu) / (2 (2 - nu))` and `G = E* (1 - nu)`;
//! * plain Hertz: the species holds `E*` only, so `nu` is unknown. With `G = E* (1 - nu)`,
//!   `t_R(nu) = pi R sqrt(rho / (E* (1 - nu))) / (0.1631 nu + 0.8766)` grows with `nu` over
//!   `[0, 0.5]` (`d ln t_R / d nu = 1/(2(1 - nu)) - 0.1631/(0.1631 nu + 0.8766) > 0.5 - 0.19`),
//!   so its value at `nu = 0`, `pi R sqrt(rho/E*) / 0.8766`, is a lower bound for every
//!   non-auxetic material, reported as such ([`PairTimeStep::rayleigh_lower_bound`]), unless
//!   the material's `nu` was recorded ([`Simulation::set_poisson_ratio`]; scene files do).
//!
//! The impact speed is the largest of: any particle's speed, any wall's speed and the speed
//! of a free fall across the domain along gravity, `sqrt(2 |g| H)`.
//!
//! Besides the normal law, every friction part of a pair is an oscillator of its own degree
//! of freedom, integrated by the same scheme, and is checked the same way (the stiffest of
//! all sets the pair's limit, [`PairTimeStep::binding`]):
//!
//! * sliding: the contact point's tangential motion, effective inverse mass
//!   `(1 + 1/c) / m*` (`c = I / (m r^2)`: 2/5 for spheres, 1/2 for disks; 3.5/m* for spheres),
//!   so `omega^2 = k_t (1 + 1/c)/m*`, damping rate `beta = gamma_t (1 + 1/c)/m*` (Mindlin:
//!   `k_t = 8 G* sqrt(R* delta_max)`, `gamma_t = d_t sqrt(m* k_t)`);
//! * rolling and torsion: the relative rotation, lever `2R*`, so `omega^2 = k (2R*)^2 (1/I_i +
//!   1/I_j)` and `beta = gamma (2R*)^2 (1/I_i + 1/I_j)` (a sphere on a wall: `10 k/m`,
//!   `10 gamma/m`); torsion only in 3D (a planar scene spins about z only).
//!
//! An underdamped oscillator (`omega^2 > beta^2/4`) is limited like a linear contact with the
//! same `t_c` and `e` (the measured [`Integrator::critical_ratio`]); every dashpot, with or
//! without a spring, also by `beta dt <= ` [`dashpot_limit`] (times the safety factor): the
//! stability bound of a damped degree of freedom alone, which is what limits strong damping
//! (e below 0.01, overdamped, or a dashpot without a spring, such as a viscous rolling
//! resistance).

use std::f64::consts::PI;

use mercury_contact::NormalModel;

use mercury_fmt::{Num, sig};

use crate::Simulation;
use crate::integrate::{Integrator, STABILITY_SAFETY};
use crate::simulation::{particle_inertia, particle_mass};

/// Steps per contact time chosen by `dt auto` (MercuryDPM's recommendation, t_c / 50).
pub const AUTO_STEPS_PER_CONTACT: f64 = 50.0;

/// For laws without a measured accuracy bound (the elasto-plastic laws): fewer steps per
/// contact than this draw a warning (MercuryDPM's recommendation, t_c/50).
pub const ACCURACY_STEPS_PER_CONTACT: f64 = 50.0;

/// The accuracy warning's threshold: a time step whose measured bound on the restitution
/// error ([`restitution_error_bound`]) exceeds this relative error (1 %) draws a warning.
pub const RESTITUTION_TOLERANCE: f64 = 0.01;

/// An upper bound on the relative error of the restitution coefficient of one collision at
/// `steps_per_contact = t_c / dt` (the worst over where in a step the contact starts), for a
/// pair with restitution `e` (in (0, 1]) under `law` (`"linear"` or `"Hertz"`, as
/// [`PairTimeStep::law`]); `None` for laws without a measured bound.
///
/// The bound is `(c1 (-ln e) + c0) / N^p` with `N = t_c / dt`: the smallest constants above
/// the worst error over 16 onset phases of a head-on collision of two equal spheres measured
/// at N = 8 .. 100 and e = 1, 0.88, 0.5, 0.3, 0.1 wherever that error is above 1e-3, raised by
/// 1-2 % so that a last-digit change elsewhere does not cross it (`cargo xtask cases
/// stability_accuracy` measures it again and fails if any point exceeds the bound).
/// Velocity Verlet is second order (`p = 2`): linear `c1 = 7.3`, `c0 = 0.07` (the bound is
/// 1.0-1.8 times the measured error), Hertz `c1 = 8.5`, `c0 = 0.3` (1.0-2.0 times); the other
/// schemes are first order with damping (`p = 1`): half-step velocity Verlet and symplectic
/// Euler `c1 = 2.7`, `c0 = 0.05`, Forest-Ruth `c1 = 5.8`, `c0 = 0.1`. For the shipped scenes'
/// defaults (velocity Verlet, linear): the chute's t_c/20 at e = 0.88 gives 0.25 % (measured
/// 0.145 %), the hopper's t_c/17.1 at e = 0.861 0.40 % (measured 0.233 %), free cooling's
/// t_c/49.8 at e = 1 0.003 % (measured 7e-5 %).
pub fn restitution_error_bound(integrator: Integrator, law: &str, e: f64, steps_per_contact: f64) -> Option<f64> {
    if !(e > 0.0 && e <= 1.0 && steps_per_contact > 0.0) {
        return None;
    }
    let (c1, c0, p) = match (integrator, law) {
        (Integrator::VelocityVerlet, "linear") => (7.3, 0.07, 2),
        (Integrator::VelocityVerlet, "Hertz") => (8.5, 0.3, 2),
        (Integrator::VelocityVerletHalfStep | Integrator::SymplecticEuler, "linear" | "Hertz") => (2.7, 0.05, 1),
        (Integrator::ForestRuth, "linear" | "Hertz") => (5.8, 0.1, 1),
        _ => return None,
    };
    Some((c1 * -e.ln() + c0) / steps_per_contact.powi(p))
}

/// The fewest steps per contact at which [`restitution_error_bound`] is at most `tolerance`.
pub fn steps_for_restitution_error(integrator: Integrator, law: &str, e: f64, tolerance: f64) -> Option<f64> {
    let at_one = restitution_error_bound(integrator, law, e, 1.0)?;
    let p = if integrator == Integrator::VelocityVerlet { 2.0 } else { 1.0 };
    Some((at_one / tolerance).powf(1.0 / p))
}

/// LIGGGHTS' and EDEM's rule for Hertz-Mindlin: `dt <= 0.2 t_R` (the Rayleigh time); above it
/// a warning.
pub const RAYLEIGH_FRACTION: f64 = 0.2;

/// How a Rayleigh time that is only the `nu = 0` lower bound is labelled in messages.
pub const RAYLEIGH_BOUND_LABEL: &str = ", a lower bound: nu = 0, the Hertz species holds E* only";

/// Dense packings become unstable well below the isolated-pair limit: LAMMPS' FCC packing
/// with 12 contacts per sphere blows up at `dt ~ 0.26 t_c` (performance-anchors.md 6.3).
pub const DENSE_PACKING_RATIO: f64 = 0.26;

/// Forest-Ruth's [`dashpot_limit`]: the root of `(1 + a (1 - w1)/2)^2 (1 - a w1) = -1`.
const FOREST_RUTH_DASHPOT: f64 = 1.2392574650055397;

/// The largest stable `beta dt` of a degree of freedom damped at rate `beta` (a dashpot, no
/// spring) under `integrator`, derived from its update of the damped velocity and checked
/// on the engine (`tests/dashpot_stability.rs`: a sphere spinning on a floor with a viscous
/// rolling resistance decays at 0.97 times this and grows at 1.03 times it):
///
/// * velocity Verlet, the dashpot seeing the predicted velocity `v + dt F/m`: the state
///   `(v, dt a)` maps by `[[1 - x/2, (1 - x)/2], [-x, -x]]`, `x = beta dt`, whose eigenvalues
///   stay inside the unit circle for `x < 1`;
/// * MercuryDPM's half-step velocity Verlet and symplectic Euler, the dashpot seeing the
///   half-step (or current) velocity: `u -> (1 - x) u`, stable for `x < 2`;
/// * Forest-Ruth (half-step velocities in three sub-steps `w1, w0, w1`): `u -> (1 - x (w1 +
///   w0)/2)^2 (1 - x w1) u` per step, stable for `x < 1.2393`.
pub fn dashpot_limit(integrator: Integrator) -> f64 {
    match integrator {
        Integrator::VelocityVerlet => 1.0,
        Integrator::VelocityVerletHalfStep | Integrator::SymplecticEuler => 2.0,
        Integrator::ForestRuth => FOREST_RUTH_DASHPOT,
    }
}

/// The stability limit of one oscillator `x'' + beta x' + omega^2 x = 0` under `integrator`
/// (see the module documentation), with a description naming `what` it is.
fn oscillator_limit(integrator: Integrator, what: &str, omega2: f64, beta: f64) -> Option<(f64, String)> {
    let mut best: Option<(f64, String)> = None;
    let mut consider = |limit: f64, why: String| {
        if limit.is_finite() && limit > 0.0 && best.as_ref().is_none_or(|b| limit < b.0) {
            best = Some((limit, why));
        }
    };
    let w2d = omega2 - 0.25 * beta * beta;
    if omega2 > 0.0 && w2d > 0.0 {
        let tc = PI / w2d.sqrt();
        let e = (-0.5 * beta * tc).exp();
        let ratio = integrator.critical_ratio(e);
        consider(
            STABILITY_SAFETY * ratio * tc,
            format!("{what} spring: t_c = {}, e = {}, measured critical dt/t_c = {}", Num(tc), Num(e), Num(ratio)),
        );
    }
    if beta > 0.0 {
        let d = dashpot_limit(integrator);
        consider(
            STABILITY_SAFETY * d / beta,
            format!("{what} dashpot: damping rate beta = {}, critical beta dt = {}", Num(beta), Num(d)),
        );
    }
    best
}

/// One species pair's contact time and stability limit.
#[derive(Debug, Clone, PartialEq)]
pub struct PairTimeStep {
    /// The pair, e.g. `species 0 - species 1` or `species 0 - wall (species 2)`.
    pub pair: String,
    /// The pair's species indices (the particle species first) and whether the second is a
    /// wall's.
    pub species: (usize, usize, bool),
    /// Normal law name.
    pub law: &'static str,
    /// Effective (reduced) mass of the lightest particles of the pair.
    pub reduced_mass: f64,
    /// Physical contact time `t_c` (Hertz: at [`TimeStepAnalysis::impact_speed`]).
    pub contact_time: f64,
    /// The time the stability limit scales with: `t_c` for the linear law, `pi sqrt(m*/k)`
    /// with the stiffest (tangent) stiffness for the others.
    pub stiffness_time: f64,
    /// Restitution coefficient of the pair (0 for the elasto-plastic law: the most
    /// conservative limit).
    pub restitution: f64,
    /// Largest time step accepted: `STABILITY_SAFETY * critical_ratio(e) * stiffness_time` of
    /// the normal contact, or less where a dashpot or a friction spring of the pair needs it
    /// (see the module documentation and [`Self::binding`]).
    pub limit: f64,
    /// Rayleigh time `pi R sqrt(rho/G) / (0.1631 nu + 0.8766)` of the pair's smaller
    /// particle, for Hertz-Mindlin laws (whose `E*` and `G*` give `nu` and `G`); `None` for
    /// the other laws. LIGGGHTS and EDEM keep `dt` below a fraction of it (0.1-0.2).
    pub rayleigh_time: Option<f64>,
    /// Whether [`Self::rayleigh_time`] is the `nu = 0` lower bound of a plain Hertz species
    /// (which holds `E*` only, so no Poisson ratio) rather than the material's own value.
    pub rayleigh_lower_bound: bool,
    /// What sets [`Self::limit`]: the normal contact, or a friction spring or dashpot, with
    /// the numbers behind it (e.g. `rolling dashpot: damping rate beta = 400, critical
    /// beta dt = 1`: the limit is `STABILITY_SAFETY` times `1 / beta`).
    pub binding: String,
}

impl Integrator {
    /// The name a user types (`--integrator`, a scene's `integrator`): `velocity-verlet`,
    /// `velocity-verlet-half-step`, `symplectic-euler`, `forest-ruth`.
    pub fn option_name(self) -> &'static str {
        match self {
            Self::VelocityVerlet => "velocity-verlet",
            Self::VelocityVerletHalfStep => "velocity-verlet-half-step",
            Self::SymplecticEuler => "symplectic-euler",
            Self::ForestRuth => "forest-ruth",
        }
    }
}

impl PairTimeStep {
    /// The bound on the relative error of this pair's restitution at time step `dt`
    /// ([`restitution_error_bound`]); `None` for laws without a measured bound.
    pub fn restitution_error(&self, dt: f64, integrator: Integrator) -> Option<f64> {
        restitution_error_bound(integrator, self.law, self.restitution, self.contact_time / dt)
    }
}

/// Contact times of every species pair a scene can form, and what they imply for `dt`.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeStepAnalysis {
    /// Time step analysed.
    pub dt: f64,
    /// Integrator analysed.
    pub integrator: Integrator,
    /// Impact speed assumed for velocity-dependent laws (Hertz).
    pub impact_speed: f64,
    /// One entry per pair (particle species with particle species, particle species with
    /// wall species).
    pub pairs: Vec<PairTimeStep>,
}

impl TimeStepAnalysis {
    /// The pair with the smallest stability limit.
    pub fn stiffest(&self) -> Option<&PairTimeStep> {
        self.pairs.iter().min_by(|a, b| a.limit.total_cmp(&b.limit))
    }

    /// The pair with the shortest contact time.
    pub fn shortest(&self) -> Option<&PairTimeStep> {
        self.pairs.iter().min_by(|a, b| a.contact_time.total_cmp(&b.contact_time))
    }

    /// `dt auto`: the shortest contact time over [`AUTO_STEPS_PER_CONTACT`], never above the
    /// stability limit.
    pub fn recommended(&self) -> Option<f64> {
        let tc = self.shortest()?.contact_time / AUTO_STEPS_PER_CONTACT;
        Some(tc.min(self.stiffest()?.limit))
    }

    /// The pair whose restitution the time step resolves worst, with the bound on its
    /// relative error ([`restitution_error_bound`]); `None` when no pair has a measured bound.
    pub fn worst_restitution_error(&self) -> Option<(&PairTimeStep, f64)> {
        self.pairs
            .iter()
            .filter_map(|p| p.restitution_error(self.dt, self.integrator).map(|b| (p, b)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Accuracy warnings for [`Self::dt`] (empty when none applies).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if let Some((p, bound)) = self.worst_restitution_error()
            && bound > RESTITUTION_TOLERANCE
        {
            let ok = steps_for_restitution_error(self.integrator, p.law, p.restitution, RESTITUTION_TOLERANCE);
            w.push(format!(
                "warning: dt = {} is t_c/{} of {} (t_c = {}, e = {}): its restitution may be off by up to {} % \
                 (measured bound for {}){}",
                Num(self.dt),
                sig(p.contact_time / self.dt, 3),
                p.pair,
                Num(p.contact_time),
                Num(p.restitution),
                Num(100.0 * bound),
                self.integrator.option_name(),
                ok.map_or(String::new(), |n| format!(
                    "; within {} % from dt <= t_c/{}",
                    Num(100.0 * RESTITUTION_TOLERANCE),
                    n.ceil()
                ))
            ));
        }
        // Laws without a measured bound keep MercuryDPM's rule of thumb.
        if let Some(p) = self
            .pairs
            .iter()
            .filter(|p| p.restitution_error(self.dt, self.integrator).is_none())
            .min_by(|a, b| a.contact_time.total_cmp(&b.contact_time))
            && self.dt > p.contact_time / ACCURACY_STEPS_PER_CONTACT
        {
            w.push(format!(
                "warning: dt = {} is t_c/{} of {} (t_c = {}, {} law, no measured accuracy bound); MercuryDPM \
                 recommends dt <= t_c/{}",
                Num(self.dt),
                sig(p.contact_time / self.dt, 3),
                p.pair,
                Num(p.contact_time),
                p.law,
                ACCURACY_STEPS_PER_CONTACT
            ));
        }
        if let Some((p, tr)) =
            self.pairs.iter().filter_map(|p| p.rayleigh_time.map(|t| (p, t))).min_by(|a, b| a.1.total_cmp(&b.1))
            && self.dt > RAYLEIGH_FRACTION * tr
        {
            w.push(format!(
                "warning: dt = {} is {} t_R of {} (Rayleigh time t_R = {}{}); LIGGGHTS and EDEM keep dt <= {} t_R",
                Num(self.dt),
                sig(self.dt / tr, 3),
                p.pair,
                Num(tr),
                if p.rayleigh_lower_bound { RAYLEIGH_BOUND_LABEL } else { "" },
                RAYLEIGH_FRACTION
            ));
        }
        if let Some(p) = self.stiffest()
            && self.dt > DENSE_PACKING_RATIO * p.stiffness_time
        {
            w.push(format!(
                "warning: dt = {} is {} t_c of {}: dense packings (12 contacts per particle) become \
                     unstable near {} t_c",
                Num(self.dt),
                sig(self.dt / p.stiffness_time, 3),
                p.pair,
                DENSE_PACKING_RATIO
            ));
        }
        w
    }
}

/// The two bodies of a pair as the friction oscillators see them: masses and radii (a wall:
/// infinite), the inertia factor `c = I/(m r^2)` and whether torsion can act (3D).
#[derive(Debug, Clone, Copy)]
struct Bodies {
    m_a: f64,
    m_b: f64,
    r_a: f64,
    r_b: f64,
    /// Reduced mass m* and effective radius R* of the pair (as the normal law sees them).
    m: f64,
    r: f64,
    inertia: f64,
    torsion: bool,
}

impl Bodies {
    /// `(2R*)^2 (1/I_a + 1/I_b)`: a rolling or torsion spring's `omega^2` per stiffness.
    fn spin_factor(&self) -> f64 {
        let lever = 2.0 * self.r;
        let inv_i = |m: f64, r: f64| if m.is_finite() { 1.0 / (self.inertia * m * r * r) } else { 0.0 };
        lever * lever * (inv_i(self.m_a, self.r_a) + inv_i(self.m_b, self.r_b))
    }
}

/// The smallest stability limit of the friction parts of `law` (sliding, rolling, torsion)
/// and what sets it; `overlap` is the largest overlap (for Mindlin's stiffness).
fn friction_limit(
    integrator: Integrator,
    law: &mercury_contact::PairLaw,
    b: &Bodies,
    overlap: Option<f64>,
) -> Option<(f64, String)> {
    let f = &law.friction;
    let m = b.m;
    let slide = (1.0 + 1.0 / b.inertia) / m;
    let mut parts: Vec<(&str, f64, f64)> = Vec::new();
    match &f.tangential {
        mercury_contact::TangentialModel::Sliding(s) if f.tangential_active() => {
            parts.push(("sliding", s.stiffness * slide, s.dissipation * slide));
        }
        mercury_contact::TangentialModel::Mindlin(mi) if f.tangential_active() => {
            if let Some(d) = overlap {
                let k = mi.stiffness(d, b.r);
                parts.push(("sliding (Mindlin)", k * slide, mi.dissipation * (m * k).sqrt() * slide));
            }
        }
        _ => {}
    }
    let spin = b.spin_factor();
    if let Some(r) = f.rolling.filter(|r| r.friction_coefficient_static > 0.0) {
        parts.push(("rolling", r.stiffness * spin, r.dissipation * spin));
    }
    if let Some(t) = f.torsion.filter(|t| t.friction_coefficient_static > 0.0 && b.torsion) {
        parts.push(("torsion", t.stiffness * spin, t.dissipation * spin));
    }
    parts
        .into_iter()
        .filter_map(|(what, w2, beta)| oscillator_limit(integrator, what, w2, beta))
        .min_by(|x, y| x.0.total_cmp(&y.0))
}

/// Contact time, stiffness time and restitution of a normal law for reduced mass `m`,
/// effective radius `r` and impact speed `v` (`None` when the law needs a speed and there is
/// none).
fn law_times(normal: &NormalModel, m: f64, r: f64, v: f64) -> Option<(f64, f64, f64)> {
    match normal {
        NormalModel::LinearViscoelastic(l) => {
            let undamped = PI * (m / l.stiffness).sqrt();
            let tc = l.collision_time(m).unwrap_or(undamped);
            Some((tc, tc, l.restitution(m).unwrap_or(0.0)))
        }
        NormalModel::LinearPlasticViscoelastic(_) => {
            let stiff = 0.5 * PI * normal.critical_time_step(m).ok()?;
            let tc = normal.collision_time(m).unwrap_or(stiff);
            Some((tc, stiff, 0.0))
        }
        NormalModel::HertzianViscoelastic(h) => {
            if v <= 0.0 || !v.is_finite() {
                return None;
            }
            let elastic = mercury_contact::HertzViscoelastic { dissipation: 0.0, ..*h };
            let tc = elastic.collision(m, r, v).ok()?.time;
            let stiff = 0.5 * PI * h.critical_time_step(m, r, v).ok()?;
            Some((tc, stiff, h.restitution().unwrap_or(0.0)))
        }
    }
}

/// The largest overlap of a collision at speed `v` (undamped bound for the linear laws; `None`
/// without a speed), for the overlap-dependent Mindlin stiffness.
fn max_overlap(normal: &NormalModel, m: f64, r: f64, v: f64) -> Option<f64> {
    if !(v > 0.0 && v.is_finite()) {
        return None;
    }
    match normal {
        NormalModel::HertzianViscoelastic(h) => h.collision(m, r, v).ok().map(|c| c.max_overlap),
        NormalModel::LinearViscoelastic(l) => Some(v * (m / l.stiffness).sqrt()),
        NormalModel::LinearPlasticViscoelastic(p) => Some(v * (m / p.loading_stiffness).sqrt()),
    }
}

/// Rayleigh time of a particle of radius `r` and density `rho` whose species pairs with
/// itself through `law`, and whether it is only the `nu = 0` lower bound (see the module
/// documentation): Hertz-Mindlin laws give `nu` and `G`, plain Hertz laws with a recorded
/// Poisson ratio (`known_nu`, [`Simulation::set_poisson_ratio`]) use it, others the bound.
fn rayleigh_time(law: &mercury_contact::PairLaw, r: f64, rho: f64, known_nu: Option<f64>) -> Option<(f64, bool)> {
    let NormalModel::HertzianViscoelastic(h) = &law.normal else { return None };
    let (nu, bound) = match (&law.friction.tangential, known_nu) {
        (mercury_contact::TangentialModel::Mindlin(m), _) => {
            let ratio = m.shear_modulus / h.elastic_modulus;
            ((1.0 - 4.0 * ratio) / (1.0 - 2.0 * ratio), false)
        }
        (_, Some(nu)) => (nu, false),
        _ => (0.0, true),
    };
    let t = rayleigh_time_of(r, rho, h.elastic_modulus, nu)?;
    Some((t, bound))
}

/// `t_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766)` with `G = E* (1 - nu)`, the shear modulus
/// of a material whose effective modulus for two of its bodies is `E* = E / (2 (1 - nu^2))`;
/// `None` outside `-1 < nu < 0.5` or for a non-positive result.
pub fn rayleigh_time_of(r: f64, rho: f64, e_star: f64, nu: f64) -> Option<f64> {
    if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
        return None;
    }
    let g = e_star * (1.0 - nu);
    let t = PI * r * (rho / g).sqrt() / (0.1631 * nu + 0.8766);
    (t.is_finite() && t > 0.0).then_some(t)
}

impl Simulation {
    /// Smallest radius per species over the particles and the expected particles
    /// ([`Simulation::expect_particles`]); infinite for a species with neither.
    pub(crate) fn analysed_radii(&self) -> Vec<f64> {
        let mut rmin = vec![f64::INFINITY; self.species.len()];
        let present = self.particles.species.iter().map(|&s| s as usize).zip(self.particles.radius.iter().copied());
        for (s, r) in present.chain(self.expected_particles.iter().copied()) {
            if let Some(x) = rmin.get_mut(s) {
                *x = x.min(r);
            }
        }
        rmin
    }

    /// The largest impact speed the scene can produce (see the module documentation).
    pub fn impact_speed(&self) -> f64 {
        let vp = self.particles.velocity.iter().fold(0.0f64, |m, v| m.max(v.length()));
        let vw = self.walls.iter().fold(0.0f64, |m, w| m.max(w.velocity.length()));
        let g = self.gravity.length();
        let fall = if g > 0.0 {
            let h = (self.domain_max - self.domain_min).dot(self.gravity / g).abs();
            (2.0 * g * h).sqrt()
        } else {
            0.0
        };
        vp.max(vw).max(fall)
    }

    /// Contact times and stability limits of every species pair the particles (and walls)
    /// can form, for the current time step and integrator.
    pub fn time_step_analysis(&self) -> TimeStepAnalysis {
        let ns = self.species.len();
        // Smallest radius per species (the lightest particle sets the shortest time).
        let mut rmin = vec![f64::INFINITY; ns];
        let mut count = vec![0usize; ns];
        for (&s, &r) in self.particles.species.iter().zip(&self.particles.radius) {
            if let Some(x) = rmin.get_mut(s as usize) {
                *x = x.min(r);
                count[s as usize] += 1;
            }
        }
        // Particles an insertion boundary will add (any number: they pair with themselves).
        for &(s, r) in &self.expected_particles {
            if let Some(x) = rmin.get_mut(s) {
                *x = x.min(r);
                count[s] += 2;
            }
        }
        let v = self.impact_speed();
        let mass = |s: usize| particle_mass(self.species.get(s).map_or(0.0, |x| x.density), rmin[s], self.particle_dim);
        let mut pairs = Vec::new();
        let density = |s: usize| self.species.get(s).map_or(0.0, |x| x.density);
        // Rayleigh time of a species' own smallest particle (a material property).
        let rayleigh = |s: usize| rayleigh_time(self.species.pair(s, s), rmin[s], density(s), self.poisson_ratio(s));
        let integrator = self.integrator;
        let inertia = particle_inertia(1.0, 1.0, self.particle_dim);
        let torsion = self.system_dim == crate::Dimension::Three;
        let mut push = |pair: String,
                        species: (usize, usize, bool),
                        law: &mercury_contact::PairLaw,
                        b: Bodies,
                        rayleigh: Option<(f64, bool)>| {
            let (m, r) = (b.m, b.r);
            if !(m.is_finite() && m > 0.0) {
                return;
            }
            let normal = &law.normal;
            if let Some((tc, stiff, e)) = law_times(normal, m, r, v) {
                let ratio = integrator.critical_ratio(e);
                let mut limit = STABILITY_SAFETY * ratio * stiff;
                let mut binding = format!(
                    "normal contact: {} law, t_c = {}, e = {}, measured critical dt/t_c = {}",
                    law_name(normal),
                    Num(stiff),
                    Num(e),
                    Num(ratio)
                );
                // The normal dashpot alone (strong damping), then the friction parts.
                let beta_n = match normal {
                    NormalModel::LinearViscoelastic(l) => l.dissipation / m,
                    NormalModel::LinearPlasticViscoelastic(l) => l.dissipation / m,
                    NormalModel::HertzianViscoelastic(_) => 0.0,
                };
                for other in [
                    oscillator_limit(integrator, "normal", 0.0, beta_n),
                    friction_limit(integrator, law, &b, max_overlap(normal, m, r, v)),
                ]
                .into_iter()
                .flatten()
                {
                    if other.0 < limit {
                        (limit, binding) = other;
                    }
                }
                pairs.push(PairTimeStep {
                    pair,
                    species,
                    law: law_name(normal),
                    reduced_mass: m,
                    contact_time: tc,
                    stiffness_time: stiff,
                    restitution: e,
                    limit,
                    rayleigh_time: rayleigh.map(|x| x.0),
                    rayleigh_lower_bound: rayleigh.is_some_and(|x| x.1),
                    binding,
                });
            }
        };
        for a in 0..ns {
            if !rmin[a].is_finite() {
                continue;
            }
            for b in a..ns {
                // A species pairs with itself only when it has two particles.
                if !rmin[b].is_finite() || a == b && count[a] < 2 {
                    continue;
                }
                let (ma, mb) = (mass(a), mass(b));
                let m = ma * mb / (ma + mb);
                let r = rmin[a] * rmin[b] / (rmin[a] + rmin[b]);
                let tr = match (rayleigh(a), rayleigh(b)) {
                    (Some(x), Some(y)) => Some(if y.0 < x.0 { y } else { x }),
                    (x, y) => x.or(y),
                };
                let bodies = Bodies { m_a: ma, m_b: mb, r_a: rmin[a], r_b: rmin[b], m, r, inertia, torsion };
                push(format!("species {a} - species {b}"), (a, b, false), self.species.pair(a, b), bodies, tr);
            }
            let mut seen = Vec::new();
            for w in &self.walls {
                if w.species < ns && !seen.contains(&w.species) {
                    seen.push(w.species);
                    let ws = w.species;
                    let bodies = Bodies {
                        m_a: mass(a),
                        m_b: f64::INFINITY,
                        r_a: rmin[a],
                        r_b: f64::INFINITY,
                        m: mass(a),
                        r: rmin[a],
                        inertia,
                        torsion,
                    };
                    let label = format!("species {a} - wall (species {ws})");
                    push(label, (a, ws, true), self.species.pair(a, ws), bodies, rayleigh(a));
                }
            }
        }
        TimeStepAnalysis { dt: self.dt, integrator: self.integrator, impact_speed: v, pairs }
    }

    /// The one-line model summary reported when a run starts: what the scene needs and what
    /// the engine integrates and stores for it.
    pub fn model_summary(&self) -> String {
        let f = self.species.features();
        let parts = self.species.history_layout();
        let rotation = if self.rotation_needed() {
            if self.full_model {
                "rotation on (model reduction off)"
            } else if f.needs_rotation() {
                "rotation on (a law produces torque)"
            } else {
                "rotation on (a particle spins)"
            }
        } else {
            "rotation off (no law produces torque)"
        };
        let history = if parts.any() {
            let names = [
                (parts.sliding, "sliding spring"),
                (parts.rolling, "rolling spring"),
                (parts.torsion, "torsion spring"),
                (parts.max_overlap, "maximum overlap"),
                (parts.bonded, "bond"),
            ];
            let kept: Vec<&str> = names.iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect();
            format!("history: {}", kept.join(", "))
        } else {
            "no contact history (no tangential or history law)".to_string()
        };
        let kernel = format!("pair kernel {}", self.kernel_name());
        let dof = match self.system_dim {
            crate::Dimension::Two => "2D: two translational DOF, one rotational",
            crate::Dimension::Three => "3D",
        };
        format!("model: {dof}, {rotation}, {history}, {kernel}, integrator {}", self.integrator.option_name())
    }
}

fn law_name(n: &NormalModel) -> &'static str {
    match n {
        NormalModel::LinearViscoelastic(_) => "linear",
        NormalModel::HertzianViscoelastic(_) => "Hertz",
        NormalModel::LinearPlasticViscoelastic(_) => "linear plastic",
    }
}
