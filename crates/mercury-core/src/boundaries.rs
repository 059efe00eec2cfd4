//! Boundaries (MercuryDPM's `InsertionBoundary` and `DeletionBoundary`): particles created in a
//! region and particles removed when they leave through a plane or enter a region.
//!
//! A boundary is a plain value owned by the driver's [`Hooks`](crate::Hooks); the driver calls
//! [`InsertionBoundary::insert`] / [`DeletionBoundary::apply`] from
//! `actions_before_time_step` (MercuryDPM checks its boundaries at the same point of the
//! step). Random draws come from the simulation's own generator ([`Simulation::rng`]), which is
//! saved in restart files, so a run with insertion is reproducible and a continued run draws
//! the same numbers as an uninterrupted one. The counters a boundary keeps
//! ([`InsertionBoundary::inserted`], [`DeletionBoundary::removed_mass`], ...) are the driver's to
//! carry across a restart (`with_inserted`, `with_removed`).
//!
//! The core writes no files: the discharge curve ([`DeletionBoundary::history`]) is written by
//! `mercury-io`.

use std::collections::HashMap;

use glam::DVec3;
use rand::RngExt;

use crate::error::CoreError;
use crate::particles::Particle;
use crate::simulation::{Dimension, Simulation};

/// A particle size distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RadiusDistribution {
    /// Every particle has this radius.
    Monodisperse(f64),
    /// Radii uniform in `[min, max]` (the seed's `random.get_RN(r0, r1)`).
    Uniform {
        /// Smallest radius `r0`.
        min: f64,
        /// Largest radius `r1`.
        max: f64,
    },
}

impl RadiusDistribution {
    /// Radii uniform in `[r0, r1]`; `0 < r0 <= r1`, both finite.
    pub fn uniform(r0: f64, r1: f64) -> Result<Self, CoreError> {
        if !(r0.is_finite() && r0 > 0.0) {
            return Err(CoreError::range("radius distribution r0", r0, "a finite number > 0"));
        }
        if !(r1.is_finite() && r1 >= r0) {
            return Err(CoreError::range("radius distribution r1", r1, "a finite number >= r0"));
        }
        Ok(Self::Uniform { min: r0, max: r1 })
    }

    /// One radius `r`; `r > 0` finite.
    pub fn monodisperse(r: f64) -> Result<Self, CoreError> {
        if !(r.is_finite() && r > 0.0) {
            return Err(CoreError::range("radius", r, "a finite number > 0"));
        }
        Ok(Self::Monodisperse(r))
    }

    /// The largest radius the distribution produces.
    pub fn max_radius(&self) -> f64 {
        match *self {
            Self::Monodisperse(r) => r,
            Self::Uniform { max, .. } => max,
        }
    }

    /// The smallest radius the distribution produces.
    pub fn min_radius(&self) -> f64 {
        match *self {
            Self::Monodisperse(r) => r,
            Self::Uniform { min, .. } => min,
        }
    }

    /// The mean radius.
    pub fn mean_radius(&self) -> f64 {
        match *self {
            Self::Monodisperse(r) => r,
            Self::Uniform { min, max } => 0.5 * (min + max),
        }
    }

    /// Draws a radius from the generator.
    pub fn sample(&self, rng: &mut impl rand::Rng) -> f64 {
        match *self {
            Self::Monodisperse(r) => r,
            Self::Uniform { min, max } => {
                if max > min {
                    min + (max - min) * rng.random::<f64>()
                } else {
                    min
                }
            }
        }
    }
}

/// Where an [`InsertionBoundary`] places particles. A particle is placed only where it lies
/// entirely inside the region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InsertionRegion {
    /// An axis-aligned box (in 2D give `min.z = max.z = 0`).
    Box {
        /// Lower corner.
        min: DVec3,
        /// Upper corner.
        max: DVec3,
    },
    /// A hopper-shaped region: a truncated cone about the z axis through `(centre.x,
    /// centre.y)`, from `z = centre.z` (radius `bottom_radius`) to `z = centre.z + height`
    /// (radius `top_radius`). A cylinder when both radii are equal.
    Hopper {
        /// Centre of the bottom face.
        centre: DVec3,
        /// Radius at the bottom.
        bottom_radius: f64,
        /// Radius at the top.
        top_radius: f64,
        /// Height.
        height: f64,
    },
}

impl InsertionRegion {
    fn validate(&self) -> Result<(), CoreError> {
        match *self {
            Self::Box { min, max } => {
                if !(min.is_finite() && max.is_finite() && min.cmple(max).all()) {
                    return Err(CoreError::range(
                        "insertion box",
                        format!("{min} .. {max}"),
                        "finite corners with min <= max",
                    ));
                }
            }
            Self::Hopper { centre, bottom_radius, top_radius, height } => {
                if !centre.is_finite() {
                    return Err(CoreError::range("hopper region centre", centre.to_array(), "a finite vector"));
                }
                for (name, v) in [("bottom_radius", bottom_radius), ("top_radius", top_radius), ("height", height)] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(CoreError::range(format!("hopper region {name}"), v, "a finite number > 0"));
                    }
                }
            }
        }
        Ok(())
    }

    /// Draws a position where a particle of radius `r` lies inside the region, or `None`
    /// when the draw misses (the caller retries).
    fn sample(&self, r: f64, rng: &mut impl rand::Rng) -> Option<DVec3> {
        let mut u = || rng.random::<f64>();
        match *self {
            Self::Box { min, max } => {
                let lo = min + DVec3::splat(r);
                let hi = max - DVec3::splat(r);
                // Flat axes (a 2D box) keep their coordinate.
                let pick = |l: f64, h: f64, a: f64, b: f64, u: f64| {
                    if a == b {
                        Some(a)
                    } else if l <= h {
                        Some(l + (h - l) * u)
                    } else {
                        None
                    }
                };
                Some(DVec3::new(
                    pick(lo.x, hi.x, min.x, max.x, u())?,
                    pick(lo.y, hi.y, min.y, max.y, u())?,
                    pick(lo.z, hi.z, min.z, max.z, u())?,
                ))
            }
            Self::Hopper { centre, bottom_radius, top_radius, height } => {
                if height < 2.0 * r {
                    return None;
                }
                // Uniform in the frustum: z with density proportional to the cross-section
                // (by rejection), then uniform in the disc shrunk by the particle's reach.
                let rmax = bottom_radius.max(top_radius);
                let slope = (top_radius - bottom_radius) / height;
                let z = r + (height - 2.0 * r) * u();
                let radius_at = bottom_radius + slope * z;
                if u() * rmax * rmax > radius_at * radius_at {
                    return None;
                }
                // Distance from the lateral surface, measured normal to it, at least r.
                let reach = radius_at - r * (1.0 + slope * slope).sqrt();
                if reach < 0.0 {
                    return None;
                }
                let (rho, phi) = (reach * u().sqrt(), std::f64::consts::TAU * u());
                Some(centre + DVec3::new(rho * phi.cos(), rho * phi.sin(), z))
            }
        }
    }
}

/// Inserts particles into a region without overlaps (MercuryDPM's `InsertionBoundary`): up to
/// a total count, or at a rate (particles per unit time from a start time), or both.
///
/// Each call of [`insert`](Self::insert) places the particles due by the current time; a
/// particle is drawn (radius, then position) up to `max_failed` times until it overlaps
/// neither a particle (periodic images included) nor a wall; when all draws fail the call
/// stops and the remaining particles are tried again at the next call.
#[derive(Debug, Clone, PartialEq)]
pub struct InsertionBoundary {
    region: InsertionRegion,
    radii: RadiusDistribution,
    species: usize,
    velocity: DVec3,
    max_count: Option<u64>,
    rate: Option<f64>,
    start: f64,
    max_failed: u32,
    inserted: u64,
}

impl InsertionBoundary {
    /// Inserts particles of `radii` and species `species` into `region` (at rest, all at once
    /// up to the count set with [`up_to`](Self::up_to) or at the rate set with
    /// [`at_rate`](Self::at_rate); 100 draws per particle).
    pub fn new(region: InsertionRegion, radii: RadiusDistribution, species: usize) -> Result<Self, CoreError> {
        region.validate()?;
        Ok(Self {
            region,
            radii,
            species,
            velocity: DVec3::ZERO,
            max_count: None,
            rate: None,
            start: 0.0,
            max_failed: 100,
            inserted: 0,
        })
    }

    /// Stops after `count` particles in total.
    pub fn up_to(mut self, count: u64) -> Self {
        self.max_count = Some(count);
        self
    }

    /// Inserts `rate` particles per unit time from time `start` (`rate > 0`, `start` finite).
    pub fn at_rate(mut self, rate: f64, start: f64) -> Result<Self, CoreError> {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(CoreError::range("insertion rate", rate, "a finite number > 0"));
        }
        if !start.is_finite() {
            return Err(CoreError::range("insertion start", start, "a finite number"));
        }
        self.rate = Some(rate);
        self.start = start;
        Ok(self)
    }

    /// Initial velocity of inserted particles (finite).
    pub fn with_velocity(mut self, velocity: DVec3) -> Result<Self, CoreError> {
        if !velocity.is_finite() {
            return Err(CoreError::range("insertion velocity", velocity.to_array(), "a finite vector"));
        }
        self.velocity = velocity;
        Ok(self)
    }

    /// Draws per particle before a call gives up (`>= 1`).
    pub fn with_max_failed(mut self, max_failed: u32) -> Result<Self, CoreError> {
        if max_failed == 0 {
            return Err(CoreError::range("insertion max_failed", max_failed, "an integer >= 1"));
        }
        self.max_failed = max_failed;
        Ok(self)
    }

    /// Sets the number already inserted (to continue from a restart).
    pub fn with_inserted(mut self, inserted: u64) -> Self {
        self.inserted = inserted;
        self
    }

    /// Particles inserted so far.
    pub fn inserted(&self) -> u64 {
        self.inserted
    }

    /// Whether the count set with [`up_to`](Self::up_to) is reached.
    pub fn is_done(&self) -> bool {
        self.max_count.is_some_and(|n| self.inserted >= n)
    }

    /// The size distribution.
    pub fn radii(&self) -> &RadiusDistribution {
        &self.radii
    }

    /// Declares the particles this boundary will insert to the simulation's time-step
    /// analysis ([`Simulation::expect_particles`]: its species and smallest radius), so that
    /// a time step too large for them is refused when the run starts.
    pub fn announce(&self, sim: &mut Simulation) -> Result<(), CoreError> {
        sim.expect_particles(self.species, self.radii.min_radius())
    }

    /// How many particles are due at time `t` in total.
    fn due(&self, t: f64) -> u64 {
        let by_rate = match self.rate {
            Some(_) if t < self.start => 0,
            Some(rate) => ((t - self.start) * rate).floor() as u64 + 1,
            None => u64::MAX,
        };
        by_rate.min(self.max_count.unwrap_or(u64::MAX))
    }

    /// Inserts the particles due at the simulation's current time; returns how many were
    /// inserted. Errors only for an invalid species.
    pub fn insert(&mut self, sim: &mut Simulation) -> Result<usize, CoreError> {
        let due = self.due(sim.time());
        if due <= self.inserted {
            return Ok(0);
        }
        if self.max_count.is_none() && self.rate.is_none() {
            return Err(CoreError::range(
                "insertion boundary",
                "neither a count nor a rate",
                "a count (up_to) or a rate (at_rate)",
            ));
        }
        let mut grid = OverlapGrid::new(sim, self.radii.max_radius());
        let flat_z = sim.particle_dimension() == Dimension::Two;
        let mut placed = 0;
        while self.inserted < due {
            let mut found = None;
            for _ in 0..self.max_failed {
                let r = self.radii.sample(sim.rng());
                let Some(mut x) = self.region.sample(r, sim.rng()) else { continue };
                if flat_z {
                    x.z = 0.0;
                }
                if grid.free(x, r) && sim.walls().iter().all(|w| !w.is_active() || w.contact(x, r).is_none()) {
                    found = Some((x, r));
                    break;
                }
            }
            let Some((x, r)) = found else { break };
            sim.add_particle(Particle::new(x, r).with_species(self.species).with_velocity(self.velocity))?;
            grid.add(x, r);
            self.inserted += 1;
            placed += 1;
        }
        Ok(placed)
    }
}

/// A hashed grid of the particles, for overlap tests during insertion (periodic images by
/// the minimum image convention).
struct OverlapGrid {
    cell: f64,
    cells: HashMap<(i64, i64, i64), Vec<(DVec3, f64)>>,
    periodic: [bool; 3],
    lengths: DVec3,
    reach: i64,
}

impl OverlapGrid {
    fn new(sim: &Simulation, r_new: f64) -> Self {
        let (_, r_old) = sim.radius_range();
        let r_old = if r_old.is_finite() { r_old } else { r_new };
        let p = sim.periodicity();
        let mut g = Self {
            cell: 2.0 * r_old.max(r_new),
            cells: HashMap::new(),
            periodic: p.periodic,
            lengths: p.lengths(),
            reach: 1,
        };
        for (x, r) in sim.particles().position().iter().zip(sim.particles().radius()) {
            g.add(*x, *r);
        }
        g
    }

    fn key(&self, x: DVec3) -> (i64, i64, i64) {
        let c = (x / self.cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    }

    fn add(&mut self, x: DVec3, r: f64) {
        if 2.0 * r > self.cell {
            // A larger particle than the cells were made for: widen the search.
            self.reach = self.reach.max((2.0 * r / self.cell).ceil() as i64);
        }
        let k = self.key(x);
        self.cells.entry(k).or_default().push((x, r));
    }

    fn free(&self, x: DVec3, r: f64) -> bool {
        let mut images = vec![x];
        for axis in 0..3 {
            if self.periodic[axis] {
                let n = images.len();
                for k in 0..n {
                    for s in [-1.0, 1.0] {
                        let mut y = images[k];
                        y[axis] += s * self.lengths[axis];
                        images.push(y);
                    }
                }
            }
        }
        images.iter().all(|&y| self.free_at(y, r))
    }

    fn free_at(&self, x: DVec3, r: f64) -> bool {
        let (cx, cy, cz) = self.key(x);
        let n = self.reach;
        for i in cx - n..=cx + n {
            for j in cy - n..=cy + n {
                for k in cz - n..=cz + n {
                    if let Some(list) = self.cells.get(&(i, j, k))
                        && list.iter().any(|(y, s)| (x - *y).length_squared() < (r + s) * (r + s))
                    {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// Where a [`DeletionBoundary`] removes particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeletionRegion {
    /// Beyond a plane: particles with `normal . x > position` (MercuryDPM's
    /// `DeletionBoundary`).
    Plane {
        /// Outward normal (non-zero; normalised).
        normal: DVec3,
        /// The plane's position `n . x = p`.
        position: f64,
    },
    /// Inside an axis-aligned box (MercuryDPM's `CubeDeletionBoundary`).
    Box {
        /// Lower corner.
        min: DVec3,
        /// Upper corner.
        max: DVec3,
    },
}

impl DeletionRegion {
    fn contains(&self, x: DVec3) -> bool {
        match *self {
            Self::Plane { normal, position } => normal.dot(x) > position,
            Self::Box { min, max } => x.cmpge(min).all() && x.cmple(max).all(),
        }
    }
}

/// One point of a discharge curve: cumulative mass and count removed by time `time`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DischargeRecord {
    /// Simulated time.
    pub time: f64,
    /// Mass removed up to `time`.
    pub mass: f64,
    /// Particles removed up to `time`.
    pub count: u64,
}

/// Removes (non-fixed) particles that leave through a plane or enter a region, accumulating the
/// mass removed against time: the discharge curve of a hopper.
#[derive(Debug, Clone, PartialEq)]
pub struct DeletionBoundary {
    region: DeletionRegion,
    removed_mass: f64,
    removed_count: u64,
    history: Vec<DischargeRecord>,
}

impl DeletionBoundary {
    /// Removes particles beyond the plane `normal . x = position` (on the side `normal`
    /// points to).
    pub fn plane(normal: DVec3, position: f64) -> Result<Self, CoreError> {
        let len = normal.length();
        if !(normal.is_finite() && len > 0.0) {
            return Err(CoreError::range("deletion plane normal", normal.to_array(), "a finite non-zero vector"));
        }
        if !position.is_finite() {
            return Err(CoreError::range("deletion plane position", position, "a finite number"));
        }
        Ok(Self::new(DeletionRegion::Plane { normal: normal / len, position: position / len }))
    }

    /// Removes particles inside the box `[min, max]`.
    pub fn cuboid(min: DVec3, max: DVec3) -> Result<Self, CoreError> {
        if !(min.is_finite() && max.is_finite() && min.cmple(max).all()) {
            return Err(CoreError::range("deletion box", format!("{min} .. {max}"), "finite corners with min <= max"));
        }
        Ok(Self::new(DeletionRegion::Box { min, max }))
    }

    fn new(region: DeletionRegion) -> Self {
        Self { region, removed_mass: 0.0, removed_count: 0, history: Vec::new() }
    }

    /// Sets the totals removed so far (to continue from a restart).
    pub fn with_removed(mut self, mass: f64, count: u64) -> Self {
        self.removed_mass = mass;
        self.removed_count = count;
        self
    }

    /// Sets the discharge curve recorded so far (to continue from a restart, with
    /// [`Self::with_removed`]): the continued run's [`Self::history`] then equals an
    /// uninterrupted run's.
    pub fn with_history(mut self, history: Vec<DischargeRecord>) -> Self {
        self.history = history;
        self
    }

    /// The region.
    pub fn region(&self) -> &DeletionRegion {
        &self.region
    }

    /// Mass removed so far.
    pub fn removed_mass(&self) -> f64 {
        self.removed_mass
    }

    /// Particles removed so far.
    pub fn removed_count(&self) -> u64 {
        self.removed_count
    }

    /// The discharge curve: one record per call that removed particles.
    pub fn history(&self) -> &[DischargeRecord] {
        &self.history
    }

    /// Takes the records collected so far (for writing them out incrementally).
    pub fn take_history(&mut self) -> Vec<DischargeRecord> {
        std::mem::take(&mut self.history)
    }

    /// Removes the particles in the region; returns how many.
    pub fn apply(&mut self, sim: &mut Simulation) -> usize {
        let mut removed = 0;
        // Descending indices: removal moves the last particle (already visited) into the hole.
        for i in (0..sim.particles().len()).rev() {
            let p = sim.particles();
            if p.fixed()[i] || !self.region.contains(p.position()[i]) {
                continue;
            }
            let m = p.mass(i);
            if sim.remove_particle(i).is_some() {
                self.removed_mass += m;
                self.removed_count += 1;
                removed += 1;
            }
        }
        if removed > 0 {
            self.history.push(DischargeRecord { time: sim.time(), mass: self.removed_mass, count: self.removed_count });
        }
        removed
    }
}

/// A disordered monolayer of sphere centres at height `z` in the rectangle from `lo` to
/// `lo + len` (x, y), as MercuryDPM's chute `MONOLAYER_DISORDERED` bottom: centres drawn
/// uniformly from the simulation's generator, kept when no earlier centre lies closer than
/// `2 radius` (across the rectangle's sides along the axes flagged in `periodic`), until
/// `max_failed` draws in a row fail. Returns the centres in the order drawn (the caller adds
/// them, usually as fixed particles). Used by the `chute` driver and the scene file's
/// `[[rough_base]]`, which must draw the same base.
pub fn rough_base(
    sim: &mut Simulation,
    lo: (f64, f64),
    len: (f64, f64),
    z: f64,
    radius: f64,
    periodic: [bool; 2],
    max_failed: u32,
) -> Vec<DVec3> {
    let reach = (2.0 * radius) * (2.0 * radius);
    let apart = |x: DVec3, b: DVec3| {
        let mut d = x - b;
        if periodic[0] {
            d.x -= len.0 * (d.x / len.0).round();
        }
        if periodic[1] {
            d.y -= len.1 * (d.y / len.1).round();
        }
        d.length_squared() >= reach
    };
    // Cells wider than 2 radius (by a margin above rounding) that tile the rectangle
    // exactly: a centre closer than
    // 2 radius lies in the same or an adjacent cell (across a periodic side: the cell at the
    // other end), so testing those cells decides as testing every earlier centre did (the
    // same test on the same close pairs; far pairs always pass), in O(1) per draw.
    let cells = |l: f64| {
        let n = (l / (2.0 * radius * (1.0 + 1e-9))).floor();
        if n.is_finite() && n >= 1.0 { (n as usize).min(1 << 12) } else { 1 }
    };
    let (nx, ny) = (cells(len.0), cells(len.1));
    let cell_of = |x: DVec3| {
        let cx = (((x.x - lo.0) / len.0 * nx as f64).floor().max(0.0) as usize).min(nx - 1);
        let cy = (((x.y - lo.1) / len.1 * ny as f64).floor().max(0.0) as usize).min(ny - 1);
        (cx, cy)
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    // Neighbour cells of cell c along an axis of n cells: c - 1, c, c + 1 (wrapped when
    // periodic), each once.
    let near = |c: usize, n: usize, wrap: bool| -> Vec<usize> {
        let mut v = vec![c];
        if c > 0 {
            v.push(c - 1);
        } else if wrap {
            v.push(n - 1);
        }
        if c + 1 < n {
            v.push(c + 1);
        } else if wrap {
            v.push(0);
        }
        v.sort_unstable();
        v.dedup();
        v
    };
    let mut fails = 0;
    let mut base: Vec<DVec3> = Vec::new();
    while fails < max_failed {
        let (u, v) = (sim.rng().random::<f64>(), sim.rng().random::<f64>());
        let x = DVec3::new(lo.0 + u * len.0, lo.1 + v * len.1, z);
        let (cx, cy) = cell_of(x);
        let free = near(cx, nx, periodic[0]).into_iter().all(|i| {
            near(cy, ny, periodic[1]).into_iter().all(|j| grid[i * ny + j].iter().all(|&k| apart(x, base[k as usize])))
        });
        if free {
            grid[cx * ny + cy].push(base.len() as u32);
            base.push(x);
            fails = 0;
        } else {
            fails += 1;
        }
    }
    base
}

/// The state of a silo when its outlet opens (what a discharge file records at the opening):
/// taken once, when a deletion boundary becomes active.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpeningSnapshot {
    /// Mass of the non-fixed particles.
    pub mass: f64,
    /// Number of particles.
    pub count: f64,
    /// Kinetic energy (translational and rotational) per particle: how much the packing still
    /// moves.
    pub kinetic_energy: f64,
    /// Highest particle centre (z).
    pub top: f64,
}

impl OpeningSnapshot {
    /// Every field NaN: the opening was before a restart, its state is not known again.
    pub const UNKNOWN: Self = Self { mass: f64::NAN, count: f64::NAN, kinetic_energy: f64::NAN, top: f64::NAN };

    /// The snapshot of `sim` now.
    pub fn take(sim: &Simulation) -> Self {
        let p = sim.particles();
        let mass = (0..p.len()).filter(|&i| !p.fixed()[i]).map(|i| p.mass(i)).sum();
        let e = sim.energies();
        let n = p.len();
        Self {
            mass,
            count: n as f64,
            kinetic_energy: (e.kinetic + e.rotational) / n.max(1) as f64,
            top: top_of_packing(sim),
        }
    }
}

/// Highest particle centre (z); `-inf` without particles.
pub fn top_of_packing(sim: &Simulation) -> f64 {
    sim.particles().position().iter().map(|x| x.z).fold(f64::NEG_INFINITY, f64::max)
}

/// Mass per volume of a settled packing in a silo's core: particles (by centres) within
/// `radius` of the z axis and with `z_min < z < top - top_margin`, `top` the highest centre.
/// `None` when that region is empty (`radius <= 0` or the packing too low).
pub fn core_bulk_density(sim: &Simulation, z_min: f64, top_margin: f64, radius: f64) -> Option<f64> {
    let p = sim.particles();
    let (z0, z1, rc) = (z_min, top_of_packing(sim) - top_margin, radius);
    if z1 <= z0 || rc <= 0.0 {
        return None;
    }
    let mass: f64 = (0..p.len())
        .filter(|&i| {
            let x = p.position()[i];
            x.z > z0 && x.z < z1 && x.x.hypot(x.y) < rc
        })
        .map(|i| p.mass(i))
        .sum();
    Some(mass / (std::f64::consts::PI * rc * rc * (z1 - z0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::particle_mass;
    use mercury_contact::Species;
    use mercury_geometry::Wall;

    /// The brute-force base the grid replaced: every draw tested against every centre.
    fn rough_base_brute(
        sim: &mut Simulation,
        lo: (f64, f64),
        len: (f64, f64),
        radius: f64,
        periodic: [bool; 2],
        max_failed: u32,
    ) -> Vec<DVec3> {
        let reach = (2.0 * radius) * (2.0 * radius);
        let (mut fails, mut base) = (0, Vec::<DVec3>::new());
        while fails < max_failed {
            let (u, v) = (sim.rng().random::<f64>(), sim.rng().random::<f64>());
            let x = DVec3::new(lo.0 + u * len.0, lo.1 + v * len.1, 0.0);
            let free = base.iter().all(|b| {
                let mut d = x - *b;
                if periodic[0] {
                    d.x -= len.0 * (d.x / len.0).round();
                }
                if periodic[1] {
                    d.y -= len.1 * (d.y / len.1).round();
                }
                d.length_squared() >= reach
            });
            if free {
                base.push(x);
                fails = 0;
            } else {
                fails += 1;
            }
        }
        base
    }

    #[test]
    fn rough_base_draws_the_brute_force_base() {
        // Lengths that are, and are not, multiples of the diameter; periodic or not; a strip
        // narrower than two cells.
        for (len, periodic, r) in [
            ((10.0, 5.0), [true, true], 0.5),
            ((7.3, 4.1), [true, false], 0.5),
            ((6.0, 6.0), [false, false], 0.37),
            ((20.0, 1.5), [true, true], 0.5),
        ] {
            let mut a = Simulation::new("a");
            let mut b = Simulation::new("b");
            a.seed_rng(3);
            b.seed_rng(3);
            let grid = rough_base(&mut a, (-1.0, 2.0), len, 0.0, r, periodic, 200);
            let brute = rough_base_brute(&mut b, (-1.0, 2.0), len, r, periodic, 200);
            assert!(grid.len() > 10, "{len:?}: {}", grid.len());
            assert_eq!(grid, brute, "{len:?} {periodic:?}");
            assert_eq!(a.rng().random::<u64>(), b.rng().random::<u64>(), "the same draws");
        }
    }

    #[test]
    fn rough_base_keeps_centres_two_radii_apart_across_periodic_sides() {
        let mut sim = scene();
        let (len, r) = ((5.0, 3.0), 0.5);
        let base = rough_base(&mut sim, (1.0, 2.0), len, 0.25, r, [true, true], 200);
        // Jamming limit of random sequential addition of disks: 0.547 of the area; a few
        // hundred failures in a row leave it at least half filled.
        let covered = base.len() as f64 * std::f64::consts::PI * r * r / (len.0 * len.1);
        assert!(covered > 0.4 && covered < 0.547, "coverage {covered}");
        for (k, a) in base.iter().enumerate() {
            assert!(a.x >= 1.0 && a.x < 6.0 && a.y >= 2.0 && a.y < 5.0 && a.z == 0.25, "{a}");
            for b in &base[..k] {
                let mut d = *a - *b;
                d.x -= len.0 * (d.x / len.0).round();
                d.y -= len.1 * (d.y / len.1).round();
                assert!(d.length() >= 2.0 * r, "{a} and {b} overlap (periodic distance {})", d.length());
            }
        }
    }

    fn scene() -> Simulation {
        let mut sim = Simulation::new("b");
        sim.set_domain(DVec3::ZERO, DVec3::splat(1.0)).unwrap();
        sim.set_time_step(1e-3).unwrap();
        sim.set_time_max(1.0).unwrap();
        sim.add_species(Species::linear(1000.0, 1e3, 0.0).unwrap());
        sim.seed_rng(7);
        sim
    }

    fn no_overlaps(sim: &Simulation) -> bool {
        let p = sim.particles();
        (0..p.len()).all(|i| {
            (i + 1..p.len()).all(|j| (p.position()[i] - p.position()[j]).length() >= p.radius()[i] + p.radius()[j])
        })
    }

    #[test]
    fn uniform_radii_stay_in_range_and_fill_it() {
        let d = RadiusDistribution::uniform(0.5, 1.0).unwrap();
        let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(1);
        let r: Vec<f64> = (0..10000).map(|_| d.sample(&mut rng)).collect();
        assert!(r.iter().all(|&x| (0.5..=1.0).contains(&x)));
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        // Mean of U(0.5, 1): 0.75; standard error 0.144 / 100.
        assert!((mean - 0.75).abs() < 0.005, "mean {mean}");
        assert!(RadiusDistribution::uniform(1.0, 0.5).is_err());
        assert!(RadiusDistribution::uniform(0.0, 0.5).is_err());
    }

    #[test]
    fn box_fill_up_to_a_count_without_overlaps_inside_the_box() {
        let mut sim = scene();
        let region = InsertionRegion::Box { min: DVec3::ZERO, max: DVec3::splat(1.0) };
        let mut b =
            InsertionBoundary::new(region, RadiusDistribution::uniform(0.03, 0.05).unwrap(), 0).unwrap().up_to(500);
        let n = b.insert(&mut sim).unwrap();
        assert_eq!(n, 500);
        assert!(b.is_done());
        assert_eq!(b.insert(&mut sim).unwrap(), 0);
        assert!(no_overlaps(&sim));
        let p = sim.particles();
        for i in 0..p.len() {
            let (x, r) = (p.position()[i], p.radius()[i]);
            assert!(x.cmpge(DVec3::splat(r)).all() && x.cmple(DVec3::splat(1.0 - r)).all());
            assert!((0.03..=0.05).contains(&r));
        }
    }

    #[test]
    fn insertion_is_reproducible_from_the_seed() {
        let run = |seed| {
            let mut sim = scene();
            sim.seed_rng(seed);
            let region = InsertionRegion::Box { min: DVec3::ZERO, max: DVec3::splat(1.0) };
            let mut b =
                InsertionBoundary::new(region, RadiusDistribution::uniform(0.03, 0.05).unwrap(), 0).unwrap().up_to(50);
            b.insert(&mut sim).unwrap();
            sim.particles().position().to_vec()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }

    #[test]
    fn hopper_region_respects_the_cone_and_the_walls() {
        let mut sim = scene();
        // A wall at z = 0.5 (solid above): nothing may be placed touching or above it.
        sim.add_wall(Wall::infinite(DVec3::Z, 0.5).unwrap()).unwrap();
        let region = InsertionRegion::Hopper {
            centre: DVec3::new(0.5, 0.5, 0.0),
            bottom_radius: 0.1,
            top_radius: 0.4,
            height: 1.0,
        };
        let mut b = InsertionBoundary::new(region, RadiusDistribution::monodisperse(0.02).unwrap(), 0)
            .unwrap()
            .up_to(200)
            .with_max_failed(1000)
            .unwrap();
        assert_eq!(b.insert(&mut sim).unwrap(), 200);
        assert!(no_overlaps(&sim));
        let slope: f64 = 0.3;
        for x in sim.particles().position() {
            let rho = ((x.x - 0.5).powi(2) + (x.y - 0.5).powi(2)).sqrt();
            let radius_at = 0.1 + slope * x.z;
            assert!((radius_at - rho) / (1.0 + slope * slope).sqrt() >= 0.02 - 1e-12);
            assert!(x.z + 0.02 <= 0.5 + 1e-12 && x.z >= 0.02);
        }
    }

    #[test]
    fn rate_insertion_counts_with_time_and_respects_periodic_images() {
        let mut sim = scene();
        sim.set_periodic([true, false, false]).unwrap();
        let region = InsertionRegion::Box { min: DVec3::ZERO, max: DVec3::new(1.0, 0.2, 0.2) };
        let mut b = InsertionBoundary::new(region, RadiusDistribution::monodisperse(0.05).unwrap(), 0)
            .unwrap()
            .at_rate(10.0, 0.0)
            .unwrap()
            .up_to(8);
        // At t = 0 one particle is due (floor(0) + 1).
        assert_eq!(b.insert(&mut sim).unwrap(), 1);
        sim.restore_clock(0.35, 350).unwrap();
        assert_eq!(b.insert(&mut sim).unwrap(), 3);
        sim.restore_clock(5.0, 5000).unwrap();
        let n = b.insert(&mut sim).unwrap();
        assert_eq!(b.inserted(), 4 + n as u64);
        assert!(b.inserted() <= 8);
        // No overlap with periodic images in x either.
        let p = sim.particles();
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let mut d = p.position()[i] - p.position()[j];
                d.x -= d.x.round();
                assert!(d.length() >= 0.1 - 1e-12);
            }
        }
    }

    #[test]
    fn deletion_below_a_plane_counts_mass_and_keeps_the_rest() {
        let mut sim = scene();
        let rho = 1000.0;
        for k in 0..10 {
            sim.add_particle(Particle::new(DVec3::new(0.5, 0.5, 0.1 * k as f64 + 0.05), 0.01 * (k + 1) as f64))
                .unwrap();
        }
        sim.add_particle(Particle::new(DVec3::new(0.5, 0.5, 0.01), 0.01).fixed()).unwrap();
        // Remove below z = 0.32: particles k = 0, 1, 2 (z = 0.05, 0.15, 0.25); not the fixed one.
        let mut d = DeletionBoundary::plane(DVec3::NEG_Z, -0.32).unwrap();
        sim.restore_clock(0.5, 500).unwrap();
        assert_eq!(d.apply(&mut sim), 3);
        let expected: f64 = (1..=3).map(|k| particle_mass(rho, 0.01 * k as f64, Dimension::Three)).sum();
        assert!((d.removed_mass() - expected).abs() <= 1e-12 * expected);
        assert_eq!(d.removed_count(), 3);
        assert_eq!(sim.particles().len(), 8);
        assert!(sim.particles().position().iter().all(|x| x.z > 0.32 || x.z < 0.02));
        assert_eq!(d.history(), &[DischargeRecord { time: 0.5, mass: d.removed_mass(), count: 3 }]);
        // Nothing more to remove: no new record.
        assert_eq!(d.apply(&mut sim), 0);
        assert_eq!(d.history().len(), 1);
        let mut c = DeletionBoundary::cuboid(DVec3::new(0.0, 0.0, 0.6), DVec3::splat(1.0)).unwrap();
        assert_eq!(c.apply(&mut sim), 4);
        assert!(DeletionBoundary::plane(DVec3::ZERO, 0.0).is_err());
    }
}
