//! Time integration.

use glam::{DQuat, DVec3};

use crate::Simulation;
use crate::periodic::encode_image;

/// The time integrator.
///
/// Both variants are velocity Verlet in kick-drift-kick form (MercuryDPM's
/// `integrateBeforeForceComputation` / `integrateAfterForceComputation`):
/// `v += F/m dt/2; x += v dt; F = F(x, v*); v += F/m dt/2`. They differ only in the velocity
/// `v*` that velocity-dependent (dissipative) forces see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Dissipative forces see the predicted end-of-step velocity `v* = v(t) + dt F(t)/m`
    /// (Groot & Warren's modified velocity Verlet with lambda = 1). This removes the first
    /// order error the half-step velocity causes in the dashpot: at dt = t_c/50 the
    /// restitution error of a linear spring-dashpot drops from up to 0.5 % to 0.03 %.
    #[default]
    VelocityVerlet,
    /// Dissipative forces see the half-step velocity `v* = v(t + dt/2)`, exactly as
    /// MercuryDPM and LAMMPS do. Use it to reproduce their numbers.
    VelocityVerletHalfStep,
}

impl Integrator {
    /// Name used in files and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::VelocityVerlet => "VelocityVerlet",
            Self::VelocityVerletHalfStep => "VelocityVerletHalfStep",
        }
    }

    /// Parses [`Integrator::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "VelocityVerlet" => Some(Self::VelocityVerlet),
            "VelocityVerletHalfStep" => Some(Self::VelocityVerletHalfStep),
            _ => None,
        }
    }
}

impl Simulation {
    /// First half of a velocity Verlet step: half kick, then drift. Walls with a prescribed
    /// velocity move.
    pub(crate) fn integrate_before_force(&mut self) {
        let dt = self.dt;
        let half = 0.5 * dt;
        let p = &mut self.particles;
        for i in 0..p.position.len() {
            let v = p.velocity[i] + p.force[i] * (p.inv_mass[i] * half);
            p.velocity[i] = v;
            p.position[i] += v * dt;
        }
        if self.rotation_active {
            for i in 0..p.position.len() {
                let w = p.angular_velocity[i] + p.torque[i] * (p.inv_inertia[i] * half);
                p.angular_velocity[i] = w;
                if w != DVec3::ZERO {
                    p.orientation[i] = (DQuat::from_scaled_axis(w * dt) * p.orientation[i]).normalize();
                }
            }
        }
        for wall in &mut self.walls {
            wall.advance(dt);
        }
        self.apply_periodicity();
    }

    /// Advances the Lees-Edwards offset and wraps particles that left the periodic cell,
    /// updating the image codes of their contacts.
    fn apply_periodicity(&mut self) {
        if !self.periodicity.any() {
            return;
        }
        let lx = self.periodicity.lengths().x;
        if let Some(le) = &mut self.periodicity.lees_edwards {
            le.shift += le.velocity * self.dt;
            if le.shift >= lx {
                le.shift -= lx;
                self.list.on_lees_edwards_wrap(1);
            } else if le.shift < 0.0 {
                le.shift += lx;
                self.list.on_lees_edwards_wrap(-1);
            }
        }
        let per = self.periodicity;
        let p = &mut self.particles;
        for i in 0..p.position.len() {
            let x = p.position[i];
            let outside = (0..3).any(|a| per.periodic[a] && (x[a] < per.min[a] || x[a] >= per.max[a]));
            if !outside {
                continue;
            }
            let w = per.wrap(&mut p.position[i], &mut p.velocity[i]);
            if w != [0, 0, 0] {
                // The particle moved by -shift(w) (with the Lees-Edwards offset of now).
                let shift = per.shift(encode_image(w));
                self.list.on_wrap(i, w, shift);
            }
        }
    }

    /// Second half kick.
    pub(crate) fn integrate_after_force(&mut self) {
        let half = 0.5 * self.dt;
        let p = &mut self.particles;
        for i in 0..p.position.len() {
            p.velocity[i] += p.force[i] * (p.inv_mass[i] * half);
        }
        if self.rotation_active {
            for i in 0..p.position.len() {
                p.angular_velocity[i] += p.torque[i] * (p.inv_inertia[i] * half);
            }
        }
    }
}
