//! A small self-contained integrator for one contact (two rigid spheres, or a sphere and a
//! flat wall), used only by the tests: rigid bodies with translation and rotation, velocity
//! Verlet (kick-drift-kick) as the engine does it, and the digitised reference curves.
//!
//! It mirrors the engine's contact kinematics (crates/mercury-core/src/forces.rs): normal from
//! `j` to `i`, lever arms `a = r - delta/2`, relative velocity at the contact point including
//! rotation, effective radius and mass, the lever-arm torques `-a n x F_t` on both bodies and
//! the pure torque `+-tau`, a history reset when the law returns nothing at non-positive
//! overlap. In the default scheme (`window = true`) dissipative forces see the predicted
//! end-of-step velocity `v + dt F/m` (`w + dt T/I`), springs advance with the half-step
//! velocities (the displacement over the step), and the law resolves the contact boundary
//! within the step, as `Integrator::VelocityVerlet`; `window = false` is MercuryDPM's scheme.

#![allow(dead_code)]

use glam::DVec3;
use mercury_contact::{ContactHistory, ContactInput, ContactOutput, PairLaw, reduced_mass};

/// A rigid sphere. `mass = inf` is immovable (then inertia is ignored).
#[derive(Debug, Clone, Copy)]
pub struct Body {
    pub x: DVec3,
    pub v: DVec3,
    pub w: DVec3,
    pub radius: f64,
    pub mass: f64,
    pub inertia: f64,
    pub force: DVec3,
    pub torque: DVec3,
}

impl Body {
    /// A solid sphere of `density`.
    pub fn sphere(x: DVec3, radius: f64, density: f64) -> Self {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        Self {
            x,
            v: DVec3::ZERO,
            w: DVec3::ZERO,
            radius,
            mass,
            inertia: 0.4 * mass * radius * radius,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
        }
    }

    pub fn with_velocity(mut self, v: DVec3) -> Self {
        self.v = v;
        self
    }

    pub fn with_spin(mut self, w: DVec3) -> Self {
        self.w = w;
        self
    }

    fn inv_mass(&self) -> f64 {
        if self.mass.is_finite() { 1.0 / self.mass } else { 0.0 }
    }

    fn inv_inertia(&self) -> f64 {
        if self.mass.is_finite() { 1.0 / self.inertia } else { 0.0 }
    }

    pub fn kinetic_energy(&self) -> f64 {
        if self.mass.is_finite() {
            0.5 * self.mass * self.v.length_squared() + 0.5 * self.inertia * self.w.length_squared()
        } else {
            0.0
        }
    }
}

/// The partner of body 0.
#[derive(Debug, Clone, Copy)]
pub enum Partner {
    /// Body 1.
    Sphere(Body),
    /// The plane `z = 0`, body 0 above it (normal +z from the wall to the sphere).
    Wall,
}

/// One sample of the contact, recorded after each force computation.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub overlap: f64,
    pub out: ContactOutput,
}

pub struct Contact {
    pub a: Body,
    pub b: Partner,
    pub law: PairLaw,
    pub dt: f64,
    pub window: bool,
    pub history: ContactHistory,
    pub t: f64,
    pub gravity: DVec3,
    pub samples: Vec<Sample>,
    pub record: bool,
    /// Whether the law produced anything at the last force computation.
    pub touching: bool,
}

impl Contact {
    pub fn new(a: Body, b: Partner, law: PairLaw, dt: f64) -> Self {
        let mut c = Self {
            a,
            b,
            law,
            dt,
            window: true,
            history: ContactHistory::default(),
            t: 0.0,
            gravity: DVec3::ZERO,
            samples: Vec::new(),
            record: true,
            touching: false,
        };
        c.forces();
        c
    }

    /// MercuryDPM's scheme instead: half-step velocities, sharp contact boundary.
    pub fn mercurydpm_scheme(mut self) -> Self {
        self.window = false;
        self.history = ContactHistory::default();
        self.samples.clear();
        self.forces();
        self
    }

    pub fn with_gravity(mut self, g: DVec3) -> Self {
        self.gravity = g;
        self.history = ContactHistory::default();
        self.samples.clear();
        self.forces();
        self
    }

    /// Gravitational potential energy (gravity uniform, zero at the origin).
    pub fn potential_energy(&self) -> f64 {
        let p = |b: &Body| if b.mass.is_finite() { -b.mass * self.gravity.dot(b.x) } else { 0.0 };
        p(&self.a) + if let Partner::Sphere(b) = &self.b { p(b) } else { 0.0 }
    }

    /// Geometry: (overlap, normal from partner to body 0).
    pub fn geometry(&self) -> (f64, DVec3) {
        match &self.b {
            Partner::Sphere(b) => {
                let d = self.a.x - b.x;
                let dist = d.length();
                (self.a.radius + b.radius - dist, d / dist)
            }
            Partner::Wall => (self.a.radius - self.a.x.z, DVec3::Z),
        }
    }

    /// Velocity of the contact point of body 0 relative to its partner, and its normal part.
    pub fn contact_point_velocity(&self) -> DVec3 {
        let (overlap, n) = self.geometry();
        let a_i = self.a.radius - 0.5 * overlap;
        match &self.b {
            Partner::Sphere(b) => {
                let a_j = b.radius - 0.5 * overlap;
                self.a.v - b.v - (self.a.w * a_i + b.w * a_j).cross(n)
            }
            Partner::Wall => self.a.v - (self.a.w * a_i).cross(n),
        }
    }

    fn forces(&mut self) {
        let (overlap, n) = self.geometry();
        let a_i = self.a.radius - 0.5 * overlap;
        let half = 0.5 * self.dt;
        // Velocities seen by the law.
        let pred = |b: &Body, window: bool| {
            if window {
                (b.v + b.force * (b.inv_mass() * half), b.w + b.torque * (b.inv_inertia() * half))
            } else {
                (b.v, b.w)
            }
        };
        let (va, wa) = pred(&self.a, self.window);
        // The half-step velocities advance the springs (as the engine does).
        let (ha, hwa) = (self.a.v, self.a.w);
        let (v_rel, w_rel, v_spring, w_spring, radius, mass, a_j) = match &self.b {
            Partner::Sphere(b) => {
                let (vb, wb) = pred(b, self.window);
                let a_j = b.radius - 0.5 * overlap;
                (
                    va - vb - (wa * a_i + wb * a_j).cross(n),
                    wa - wb,
                    ha - b.v - (hwa * a_i + b.w * a_j).cross(n),
                    hwa - b.w,
                    self.a.radius * b.radius / (self.a.radius + b.radius),
                    reduced_mass(self.a.mass, b.mass),
                    a_j,
                )
            }
            Partner::Wall => {
                (va - (wa * a_i).cross(n), wa, ha - (hwa * a_i).cross(n), hwa, self.a.radius, self.a.mass, 0.0)
            }
        };
        let v_n = v_rel.dot(n);
        let input = ContactInput {
            overlap,
            normal: n,
            normal_velocity: v_n,
            tangential_velocity: v_rel - n * v_n,
            angular_velocity: w_rel,
            spring_velocity: v_spring - n * v_spring.dot(n),
            spring_angular_velocity: w_spring,
            radius,
            mass,
            dt: self.dt,
            window: self.window,
        };
        let out = self.law.compute(&input, &mut self.history);
        let nothing = out.normal_force == 0.0 && out.tangential_force == DVec3::ZERO && out.torque == DVec3::ZERO;
        self.a.force = self.gravity * self.a.mass;
        self.a.torque = DVec3::ZERO;
        if let Partner::Sphere(b) = &mut self.b {
            b.force = if b.mass.is_finite() { self.gravity * b.mass } else { DVec3::ZERO };
            b.torque = DVec3::ZERO;
        }
        if self.record {
            self.samples.push(Sample { t: self.t, overlap, out });
        }
        if nothing && overlap <= 0.0 {
            self.history = ContactHistory::default();
            self.touching = false;
            return;
        }
        self.touching = true;
        let f = n * out.normal_force + out.tangential_force;
        let nxt = n.cross(out.tangential_force);
        self.a.force += f;
        self.a.torque += out.torque - nxt * a_i;
        if let Partner::Sphere(b) = &mut self.b {
            b.force -= f;
            b.torque += -out.torque - nxt * a_j;
        }
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) {
        let dt = self.dt;
        let kick = |b: &mut Body| {
            b.v += b.force * (b.inv_mass() * 0.5 * dt);
            b.w += b.torque * (b.inv_inertia() * 0.5 * dt);
        };
        kick(&mut self.a);
        self.a.x += self.a.v * dt;
        if let Partner::Sphere(b) = &mut self.b {
            kick(b);
            b.x += b.v * dt;
        }
        self.t += dt;
        self.forces();
        kick(&mut self.a);
        if let Partner::Sphere(b) = &mut self.b {
            kick(b);
        }
    }

    /// Runs until the bodies have touched and separated again (law silent at non-positive
    /// overlap) or `max_steps` elapsed; returns whether the contact ended.
    pub fn collide(&mut self, max_steps: usize) -> bool {
        let mut started = self.touching;
        for _ in 0..max_steps {
            self.step();
            started |= self.touching;
            if started && !self.touching && self.geometry().0 < 0.0 {
                return true;
            }
        }
        false
    }

    pub fn kinetic_energy(&self) -> f64 {
        self.a.kinetic_energy() + if let Partner::Sphere(b) = &self.b { b.kinetic_energy() } else { 0.0 }
    }

    /// Total angular momentum about the origin.
    pub fn angular_momentum(&self) -> DVec3 {
        let l = |b: &Body| if b.mass.is_finite() { b.x.cross(b.v) * b.mass + b.w * b.inertia } else { DVec3::ZERO };
        l(&self.a) + if let Partner::Sphere(b) = &self.b { l(b) } else { DVec3::ZERO }
    }

    /// Contact duration: from the first to the last zero crossing of the overlap, linearly
    /// interpolated between samples.
    pub fn contact_time(&self) -> f64 {
        let s = &self.samples;
        let mut t0 = None;
        let mut t1 = None;
        for w in s.windows(2) {
            let (p, q) = (w[0], w[1]);
            if p.overlap <= 0.0 && q.overlap > 0.0 && t0.is_none() {
                t0 = Some(p.t + (q.t - p.t) * (-p.overlap) / (q.overlap - p.overlap));
            }
            if p.overlap > 0.0 && q.overlap <= 0.0 {
                t1 = Some(p.t + (q.t - p.t) * p.overlap / (p.overlap - q.overlap));
            }
        }
        t1.expect("contact ended") - t0.expect("contact started")
    }

    /// Time of the first zero crossing of the overlap.
    pub fn contact_start(&self) -> f64 {
        let s = &self.samples;
        for w in s.windows(2) {
            let (p, q) = (w[0], w[1]);
            if p.overlap <= 0.0 && q.overlap > 0.0 {
                return p.t + (q.t - p.t) * (-p.overlap) / (q.overlap - p.overlap);
            }
        }
        s.first().map_or(0.0, |p| p.t)
    }

    pub fn max_overlap(&self) -> f64 {
        mercury_check::max_from(f64::NEG_INFINITY, self.samples.iter().map(|s| s.overlap))
    }

    pub fn max_normal_force(&self) -> f64 {
        mercury_check::max_from(f64::NEG_INFINITY, self.samples.iter().map(|s| s.out.normal_force))
    }
}

// ----- reference data -----

/// A named block of (x, y) points from a digitised file.
#[derive(Debug, Clone)]
pub struct Curve {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// Reads `tests/data/chung_ooi/<file>`: `#` header lines, `#Name` block starts, points
/// separated by commas or blanks.
pub fn read_curves(file: &str) -> Vec<Curve> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/chung_ooi").join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut curves = vec![Curve { name: String::new(), points: Vec::new() }];
    for line in text.lines() {
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        if let Some(rest) = l.strip_prefix('#') {
            if !rest.starts_with(' ') && !rest.is_empty() {
                curves.push(Curve { name: rest.trim().to_string(), points: Vec::new() });
            }
            continue;
        }
        let v: Vec<f64> = l
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(v.len(), 2, "{file}: {l}");
        curves.last_mut().unwrap().points.push((v[0], v[1]));
    }
    curves.retain(|c| !c.points.is_empty());
    curves
}

pub fn curve(file: &str, name: &str) -> Vec<(f64, f64)> {
    read_curves(file)
        .into_iter()
        .find(|c| c.name.contains(name))
        .unwrap_or_else(|| panic!("{file}: no block {name}"))
        .points
}

/// Linear interpolation of `points` (sorted by x) at `x`; None outside the range.
pub fn interpolate(points: &[(f64, f64)], x: f64) -> Option<f64> {
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if (x0 <= x && x <= x1) || (x1 <= x && x <= x0) {
            return Some(if x1 == x0 { y0 } else { y0 + (y1 - y0) * (x - x0) / (x1 - x0) });
        }
    }
    None
}

/// Prints one line of the measured-error table (shown with `--nocapture`).
pub fn report(test: &str, expected: f64, measured: f64, error: f64, tolerance: f64) {
    println!("| {test} | {expected:.6} | {measured:.6} | {error:.3e} | {tolerance:.3e} |");
    assert!(
        error <= tolerance,
        "{test}: expected {expected}, measured {measured}, error {error:e} > tolerance {tolerance:e}"
    );
}

/// A comparison reported against its tolerance but not asserted (stick-regime curves whose
/// reference tangential model is not the one implemented; see chung_ooi.rs).
pub fn soft_report(test: &str, error: f64, tolerance: f64) {
    let verdict = if error <= tolerance { "soft: within" } else { "soft: NOT within" };
    println!("| {test} | - | - | {error:.3e} | {tolerance:.3e} ({verdict}) |");
}

pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}
