//! Time integration.

use glam::{DQuat, DVec3};

use crate::Simulation;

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
            let w = p.angular_velocity[i] + p.torque[i] * (p.inv_inertia[i] * half);
            if w != DVec3::ZERO {
                p.angular_velocity[i] = w;
                p.orientation[i] = (DQuat::from_scaled_axis(w * dt) * p.orientation[i]).normalize();
            }
        }
        for wall in &mut self.walls {
            wall.advance(dt);
        }
    }

    /// Second half kick.
    pub(crate) fn integrate_after_force(&mut self) {
        let half = 0.5 * self.dt;
        let p = &mut self.particles;
        for i in 0..p.position.len() {
            p.velocity[i] += p.force[i] * (p.inv_mass[i] * half);
            if p.torque[i] != DVec3::ZERO {
                p.angular_velocity[i] += p.torque[i] * (p.inv_inertia[i] * half);
            }
        }
    }
}
