//! Particles leaving the domain with no boundary to take them: detected from the extent the
//! fused drift pass measures, then handled as the scene's [`EscapePolicy`] says.

use glam::DVec3;

use crate::error::SolveError;
use crate::{Dimension, Simulation};

/// What the solve loop does when a particle's centre leaves the domain box along an axis
/// that is not periodic (checked at the end of every step, from the positions of the drift;
/// fixed particles are exempt).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EscapePolicy {
    /// Stop the run with [`SolveError::Escape`] naming the particle (the default, for a
    /// simulation whose domain was set): nothing should leave a domain whose walls or
    /// boundaries are meant to hold it.
    #[default]
    Error,
    /// Delete escaped particles (an outflow, like MercuryDPM's `DeletionBoundary` on every
    /// face of the domain); [`Simulation::escaped_count`] counts them.
    Delete,
    /// Do nothing: the domain box only bounds output and neighbour search.
    Ignore,
}

impl EscapePolicy {
    /// Name used in restart files (`error`, `delete`, `ignore`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Error => "error",
            Self::Delete => "delete",
            Self::Ignore => "ignore",
        }
    }

    /// Parses [`EscapePolicy::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "error" => Some(Self::Error),
            "delete" => Some(Self::Delete),
            "ignore" => Some(Self::Ignore),
            _ => None,
        }
    }
}

impl Simulation {
    /// Sets what happens to particles leaving the domain (see [`EscapePolicy`]).
    pub fn set_escape_policy(&mut self, policy: EscapePolicy) {
        self.escape_policy = policy;
    }

    /// What happens to particles leaving the domain: the policy set, except that a
    /// simulation whose domain was never set ([`Simulation::set_domain`]) confines nothing
    /// ([`EscapePolicy::Ignore`]).
    pub fn escape_policy(&self) -> EscapePolicy {
        if self.domain_set { self.escape_policy } else { EscapePolicy::Ignore }
    }

    /// Particles deleted by [`EscapePolicy::Delete`] so far in this process.
    pub fn escaped_count(&self) -> u64 {
        self.escaped
    }

    /// The axes along which the domain confines particles: inside the system's dimension,
    /// not periodic, and of positive length.
    pub fn confining_axes(&self) -> [bool; 3] {
        let dims = if self.system_dim == Dimension::Two { 2 } else { 3 };
        let mut axes = [false; 3];
        for (a, on) in axes.iter_mut().enumerate() {
            *on = a < dims && !self.periodicity.periodic[a] && self.domain_max[a] > self.domain_min[a];
        }
        axes
    }

    /// Whether `x` lies outside the domain along a confining axis.
    pub fn is_outside_domain(&self, x: DVec3) -> bool {
        let axes = self.confining_axes();
        (0..3).any(|a| axes[a] && !(x[a] >= self.domain_min[a] && x[a] <= self.domain_max[a]))
    }

    /// Whether `x` lies outside the periodic cell `[min, max)` along a periodic axis.
    pub fn is_outside_periodic_cell(&self, x: DVec3) -> bool {
        let p = &self.periodicity;
        (0..3).any(|a| p.periodic[a] && !(x[a] >= p.min[a] && x[a] < p.max[a]))
    }

    /// Before the time loop: every particle lies in the periodic cell along periodic axes
    /// (an input error otherwise), and with [`EscapePolicy::Error`] every particle that is
    /// not fixed starts inside the domain.
    pub(crate) fn check_inside_domain(&self) -> Result<(), crate::CoreError> {
        let strict = self.escape_policy() == EscapePolicy::Error;
        for i in 0..self.particles.len() {
            let x = self.particles.position[i];
            let outside = self.is_outside_periodic_cell(x)
                || (strict && self.particles.inv_mass[i] != 0.0 && self.is_outside_domain(x));
            if outside {
                let (lo, hi) = (self.domain_min, self.domain_max);
                return Err(crate::CoreError::OutOfRange {
                    field: format!("particle id {} position", self.particles.id[i]),
                    value: format!("({}, {}, {})", x.x, x.y, x.z),
                    expected: format!(
                        "a position inside the domain [{}, {}] x [{}, {}] x [{}, {}] (or an escape policy other than error)",
                        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
                    ),
                });
            }
        }
        Ok(())
    }

    /// After a step: applies the escape policy to particles the drift took out of the domain.
    pub(crate) fn handle_escapes(&mut self) -> Result<(), SolveError> {
        if self.escape_policy() == EscapePolicy::Ignore {
            return Ok(());
        }
        let Some((lo, hi)) = self.drift_extent.take() else { return Ok(()) };
        let axes = self.confining_axes();
        let inside = (0..3).all(|a| !axes[a] || (lo[a] >= self.domain_min[a] && hi[a] <= self.domain_max[a]));
        if inside {
            return Ok(());
        }
        let escaped: Vec<usize> = (0..self.particles.len())
            .filter(|&i| self.particles.inv_mass[i] != 0.0 && self.is_outside_domain(self.particles.position[i]))
            .collect();
        match self.escape_policy() {
            EscapePolicy::Error => match escaped.first() {
                Some(&i) => Err(SolveError::Escape {
                    time: self.time,
                    id: self.particles.id[i],
                    index: i,
                    position: self.particles.position[i],
                    min: self.domain_min,
                    max: self.domain_max,
                }),
                None => Ok(()),
            },
            EscapePolicy::Delete => {
                for &i in escaped.iter().rev() {
                    self.remove_particle(i);
                    self.escaped += 1;
                }
                Ok(())
            }
            EscapePolicy::Ignore => Ok(()),
        }
    }
}
