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

use std::f64::consts::PI;

use mercury_contact::NormalModel;

use crate::Simulation;
use crate::integrate::{Integrator, STABILITY_SAFETY};
use crate::simulation::particle_mass;

/// Steps per contact time chosen by `dt auto` (MercuryDPM's recommendation, t_c / 50).
pub const AUTO_STEPS_PER_CONTACT: f64 = 50.0;

/// Above this many contact times per step accuracy suffers (restitution errors of a few
/// tenths of a percent at t_c/50 grow to several percent at t_c/10, performance-anchors.md
/// 6.2): `dt > t_c / ACCURACY_STEPS_PER_CONTACT` draws a warning.
pub const ACCURACY_STEPS_PER_CONTACT: f64 = 50.0;

/// LIGGGHTS' and EDEM's rule for Hertz-Mindlin: `dt <= 0.2 t_R` (the Rayleigh time); above it
/// a warning.
pub const RAYLEIGH_FRACTION: f64 = 0.2;

/// How a Rayleigh time that is only the `nu = 0` lower bound is labelled in messages.
pub const RAYLEIGH_BOUND_LABEL: &str = ", a lower bound: nu = 0, the Hertz species holds E* only";

/// Dense packings become unstable well below the isolated-pair limit: LAMMPS' FCC packing
/// with 12 contacts per sphere blows up at `dt ~ 0.26 t_c` (performance-anchors.md 6.3).
pub const DENSE_PACKING_RATIO: f64 = 0.26;

/// One species pair's contact time and stability limit.
#[derive(Debug, Clone, PartialEq)]
pub struct PairTimeStep {
    /// The pair, e.g. `species 0 - species 1` or `species 0 - wall (species 2)`.
    pub pair: String,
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
    /// Largest time step accepted: `STABILITY_SAFETY * critical_ratio(e) * stiffness_time`.
    pub limit: f64,
    /// Rayleigh time `pi R sqrt(rho/G) / (0.1631 nu + 0.8766)` of the pair's smaller
    /// particle, for Hertz-Mindlin laws (whose `E*` and `G*` give `nu` and `G`); `None` for
    /// the other laws. LIGGGHTS and EDEM keep `dt` below a fraction of it (0.1-0.2).
    pub rayleigh_time: Option<f64>,
    /// Whether [`Self::rayleigh_time`] is the `nu = 0` lower bound of a plain Hertz species
    /// (which holds `E*` only, so no Poisson ratio) rather than the material's own value.
    pub rayleigh_lower_bound: bool,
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

    /// Accuracy warnings for [`Self::dt`] (empty when none applies).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if let Some(p) = self.shortest()
            && self.dt > p.contact_time / ACCURACY_STEPS_PER_CONTACT
        {
            w.push(format!(
                "warning: dt = {:e} is t_c/{:.1} of {} (t_c = {:e}); accuracy suffers above t_c/{}",
                self.dt,
                p.contact_time / self.dt,
                p.pair,
                p.contact_time,
                ACCURACY_STEPS_PER_CONTACT
            ));
        }
        if let Some((p, tr)) =
            self.pairs.iter().filter_map(|p| p.rayleigh_time.map(|t| (p, t))).min_by(|a, b| a.1.total_cmp(&b.1))
            && self.dt > RAYLEIGH_FRACTION * tr
        {
            w.push(format!(
                "warning: dt = {:e} is {:.3} t_R of {} (Rayleigh time t_R = {:e}{}); LIGGGHTS and EDEM keep dt <= {} t_R",
                self.dt,
                self.dt / tr,
                p.pair,
                tr,
                if p.rayleigh_lower_bound { RAYLEIGH_BOUND_LABEL } else { "" },
                RAYLEIGH_FRACTION
            ));
        }
        if let Some(p) = self.stiffest()
            && self.dt > DENSE_PACKING_RATIO * p.stiffness_time
        {
            w.push(format!(
                "warning: dt = {:e} is {:.3} t_c of {}: dense packings (12 contacts per particle) become \
                     unstable near {} t_c",
                self.dt,
                self.dt / p.stiffness_time,
                p.pair,
                DENSE_PACKING_RATIO
            ));
        }
        w
    }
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
        let mut push = |pair: String, normal: &NormalModel, m: f64, r: f64, rayleigh: Option<(f64, bool)>| {
            if !(m.is_finite() && m > 0.0) {
                return;
            }
            if let Some((tc, stiff, e)) = law_times(normal, m, r, v) {
                pairs.push(PairTimeStep {
                    pair,
                    law: law_name(normal),
                    reduced_mass: m,
                    contact_time: tc,
                    stiffness_time: stiff,
                    restitution: e,
                    limit: STABILITY_SAFETY * self.integrator.critical_ratio(e) * stiff,
                    rayleigh_time: rayleigh.map(|x| x.0),
                    rayleigh_lower_bound: rayleigh.is_some_and(|x| x.1),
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
                push(format!("species {a} - species {b}"), &self.species.pair(a, b).normal, m, r, tr);
            }
            let mut seen = Vec::new();
            for w in &self.walls {
                if w.species < ns && !seen.contains(&w.species) {
                    seen.push(w.species);
                    let ws = w.species;
                    push(
                        format!("species {a} - wall (species {ws})"),
                        &self.species.pair(a, ws).normal,
                        mass(a),
                        rmin[a],
                        rayleigh(a),
                    );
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
        format!("model: {dof}, {rotation}, {history}, {kernel}, integrator {}", self.integrator.name())
    }
}

fn law_name(n: &NormalModel) -> &'static str {
    match n {
        NormalModel::LinearViscoelastic(_) => "linear",
        NormalModel::HertzianViscoelastic(_) => "Hertz",
        NormalModel::LinearPlasticViscoelastic(_) => "linear plastic",
    }
}
