//! Species (materials), species pairs and mixing.

use crate::interaction::{ContactHistory, ContactInput, ContactOutput, LawFeatures};
use crate::{ContactError, LinearViscoelastic, positive};

/// The normal contact law of a species or species pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalModel {
    /// Linear spring-dashpot, see [`LinearViscoelastic`].
    LinearViscoelastic(LinearViscoelastic),
}

impl NormalModel {
    /// Mixes two laws of the same kind with MercuryDPM's harmonic means.
    pub fn mix(&self, other: &Self) -> Self {
        match (self, other) {
            (Self::LinearViscoelastic(a), Self::LinearViscoelastic(b)) => {
                Self::LinearViscoelastic(LinearViscoelastic {
                    stiffness: harmonic_mean(a.stiffness, b.stiffness),
                    dissipation: harmonic_mean(a.dissipation, b.dissipation),
                })
            }
        }
    }

    /// Collision time for a pair of reduced mass `m`.
    pub fn collision_time(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        match self {
            Self::LinearViscoelastic(l) => l.collision_time(reduced_mass),
        }
    }

    /// Restitution coefficient for a pair of reduced mass `m`.
    pub fn restitution(&self, reduced_mass: f64) -> Result<f64, ContactError> {
        match self {
            Self::LinearViscoelastic(l) => l.restitution(reduced_mass),
        }
    }

    /// Velocity-Verlet stability limit of an isolated pair of reduced mass `m`.
    pub fn critical_time_step(&self, reduced_mass: f64) -> f64 {
        match self {
            Self::LinearViscoelastic(l) => l.critical_time_step(reduced_mass),
        }
    }
}

/// A material: density and contact law.
#[derive(Debug, Clone, PartialEq)]
pub struct Species {
    /// Mass per volume for spheres, per area for 2D disks.
    pub density: f64,
    /// Normal contact law.
    pub normal: NormalModel,
}

impl Species {
    /// A linear spring-dashpot species (MercuryDPM's `LinearViscoelasticSpecies`).
    pub fn linear(density: f64, stiffness: f64, dissipation: f64) -> Result<Self, ContactError> {
        Ok(Self {
            density: positive("density", density)?,
            normal: NormalModel::LinearViscoelastic(LinearViscoelastic::new(stiffness, dissipation)?),
        })
    }

    /// A species with the given density and normal law.
    pub fn new(density: f64, normal: NormalModel) -> Result<Self, ContactError> {
        Ok(Self { density: positive("density", density)?, normal })
    }
}

/// The law of one species pair: what a contact between those two materials obeys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairLaw {
    /// Normal contact law.
    pub normal: NormalModel,
}

impl PairLaw {
    /// The forces of one contact, updating its history (a pure function of its arguments).
    #[inline]
    pub fn compute(&self, input: &ContactInput, history: &mut ContactHistory) -> ContactOutput {
        let _ = history;
        let (normal_force, elastic_energy) = match &self.normal {
            NormalModel::LinearViscoelastic(l) => {
                let f = if input.window {
                    l.window_force(input.overlap, input.normal_velocity, input.dt)
                } else if input.overlap > 0.0 {
                    l.force(input.overlap, input.normal_velocity)
                } else {
                    0.0
                };
                (f, l.elastic_energy(input.overlap.max(0.0)))
            }
        };
        ContactOutput { normal_force, elastic_energy, ..ContactOutput::default() }
    }

    /// Elastic energy of a contact at `overlap` with `history` (for output).
    pub fn elastic_energy(&self, overlap: f64, history: &ContactHistory) -> f64 {
        let _ = history;
        match &self.normal {
            NormalModel::LinearViscoelastic(l) => l.elastic_energy(overlap.max(0.0)),
        }
    }

    /// How far apart (negative overlap) the law can still produce a force, besides the
    /// window of the integrator: the range of adhesive laws. Zero for non-adhesive laws.
    pub fn range(&self) -> f64 {
        0.0
    }

    /// Which parts of the contact machinery the law uses.
    pub fn features(&self) -> LawFeatures {
        LawFeatures::default()
    }
}

/// MercuryDPM's mixing rule `2/(1/a + 1/b)`, zero when either value is zero.
pub fn harmonic_mean(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 { 0.0 } else { 2.0 / (1.0 / a + 1.0 / b) }
}

/// All species of a simulation and the resolved law of every pair.
///
/// Adding a species creates its mixed pairs with every existing species (harmonic means, as
/// MercuryDPM's `SpeciesHandler::addObject`); [`SpeciesTable::set_mixed`] overrides a pair.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpeciesTable {
    species: Vec<Species>,
    /// Row-major `n x n` table of pair laws, symmetric.
    pairs: Vec<PairLaw>,
    /// Pairs set explicitly by the user (kept when species are added).
    overridden: Vec<(usize, usize)>,
}

impl SpeciesTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a species and returns its index.
    pub fn add(&mut self, species: Species) -> usize {
        let old_n = self.species.len();
        self.species.push(species);
        let n = old_n + 1;
        let mut pairs = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                if a < old_n && b < old_n {
                    pairs.push(self.pairs[a * old_n + b]);
                } else {
                    let normal = self.species[a].normal.mix(&self.species[b].normal);
                    pairs.push(PairLaw { normal });
                }
            }
        }
        self.pairs = pairs;
        old_n
    }

    /// Overrides the law between species `a` and `b` (both orders).
    pub fn set_mixed(&mut self, a: usize, b: usize, law: PairLaw) -> Result<(), ContactError> {
        self.check(a)?;
        self.check(b)?;
        let n = self.species.len();
        self.pairs[a * n + b] = law;
        self.pairs[b * n + a] = law;
        let key = (a.min(b), a.max(b));
        if !self.overridden.contains(&key) {
            self.overridden.push(key);
        }
        Ok(())
    }

    /// Whether the pair `(a, b)` was set explicitly.
    pub fn is_overridden(&self, a: usize, b: usize) -> bool {
        self.overridden.contains(&(a.min(b), a.max(b)))
    }

    fn check(&self, index: usize) -> Result<(), ContactError> {
        if index < self.species.len() {
            Ok(())
        } else {
            Err(ContactError::NoSuchSpecies { index, count: self.species.len() })
        }
    }

    /// Number of species.
    pub fn len(&self) -> usize {
        self.species.len()
    }

    /// True when there are no species.
    pub fn is_empty(&self) -> bool {
        self.species.is_empty()
    }

    /// The species with index `i`.
    pub fn get(&self, i: usize) -> Option<&Species> {
        self.species.get(i)
    }

    /// Mutable access to species `i`; mixed pairs that were not overridden are re-mixed.
    pub fn update(&mut self, i: usize, f: impl FnOnce(&mut Species)) -> Result<(), ContactError> {
        self.check(i)?;
        f(&mut self.species[i]);
        let n = self.species.len();
        for b in 0..n {
            if !self.is_overridden(i, b) {
                let normal = self.species[i].normal.mix(&self.species[b].normal);
                self.pairs[i * n + b] = PairLaw { normal };
                self.pairs[b * n + i] = PairLaw { normal };
            }
        }
        Ok(())
    }

    /// Iterates over the species in index order.
    pub fn iter(&self) -> impl Iterator<Item = &Species> {
        self.species.iter()
    }

    /// The union of the features of every pair law (what the scene needs).
    pub fn features(&self) -> LawFeatures {
        self.pairs.iter().fold(LawFeatures::default(), |f, p| f.union(p.features()))
    }

    /// The largest [`PairLaw::range`] of any pair.
    pub fn max_range(&self) -> f64 {
        self.pairs.iter().fold(0.0, |r, p| r.max(p.range()))
    }

    /// The law between species `a` and `b`. Panics on an out-of-range index (callers
    /// validate species indices when particles and walls are added).
    #[inline(always)]
    pub fn pair(&self, a: usize, b: usize) -> &PairLaw {
        &self.pairs[a * self.species.len() + b]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixing_uses_harmonic_means() {
        let mut t = SpeciesTable::new();
        t.add(Species::linear(2000.0, 100.0, 1.0).unwrap());
        t.add(Species::linear(1000.0, 300.0, 0.0).unwrap());
        let NormalModel::LinearViscoelastic(l) = t.pair(0, 1).normal;
        assert_eq!(l.stiffness, 150.0);
        assert_eq!(l.dissipation, 0.0);
        assert_eq!(t.pair(0, 1), t.pair(1, 0));
        let NormalModel::LinearViscoelastic(own) = t.pair(1, 1).normal;
        assert_eq!(own.stiffness, 300.0);
    }

    #[test]
    fn override_survives_adding_species() {
        let mut t = SpeciesTable::new();
        t.add(Species::linear(1.0, 1.0, 0.0).unwrap());
        t.add(Species::linear(1.0, 3.0, 0.0).unwrap());
        let law = PairLaw { normal: NormalModel::LinearViscoelastic(LinearViscoelastic::new(7.0, 0.5).unwrap()) };
        t.set_mixed(0, 1, law).unwrap();
        t.add(Species::linear(1.0, 5.0, 0.0).unwrap());
        assert_eq!(*t.pair(1, 0), law);
        assert!(t.set_mixed(0, 9, law).is_err());
    }
}
