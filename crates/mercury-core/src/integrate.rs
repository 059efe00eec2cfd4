//! Time integration.

use glam::{DQuat, DVec3};

use rayon::prelude::*;

use crate::Simulation;
use crate::forces::PARTICLE_CHUNK;
use crate::periodic::encode_image;

/// Whether a per-particle pass over `n` particles is worth running on several threads.
/// (Results never depend on it: every per-particle pass is element-wise.)
#[inline]
pub(crate) fn parallel(n: usize) -> bool {
    n >= 2 * PARTICLE_CHUNK && rayon::current_num_threads() > 1
}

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
        let drift = |(x, (v, (f, im))): (&mut DVec3, (&mut DVec3, (&DVec3, &f64)))| {
            let vn = *v + *f * (*im * half);
            *v = vn;
            *x += vn * dt;
        };
        if parallel(p.len()) {
            p.position
                .par_iter_mut()
                .zip(p.velocity.par_iter_mut().zip(p.force.par_iter().zip(p.inv_mass.par_iter())))
                .with_min_len(PARTICLE_CHUNK)
                .for_each(drift);
        } else {
            p.position.iter_mut().zip(p.velocity.iter_mut().zip(p.force.iter().zip(p.inv_mass.iter()))).for_each(drift);
        }
        if self.rotation_active {
            let spin = |(q, (w, (t, ii))): (&mut DQuat, (&mut DVec3, (&DVec3, &f64)))| {
                let wn = *w + *t * (*ii * half);
                *w = wn;
                if wn != DVec3::ZERO {
                    *q = (rotation(wn * dt) * *q).normalize();
                }
            };
            if parallel(p.len()) {
                p.orientation
                    .par_iter_mut()
                    .zip(p.angular_velocity.par_iter_mut().zip(p.torque.par_iter().zip(p.inv_inertia.par_iter())))
                    .with_min_len(PARTICLE_CHUNK)
                    .for_each(spin);
            } else {
                p.orientation
                    .iter_mut()
                    .zip(p.angular_velocity.iter_mut().zip(p.torque.iter().zip(p.inv_inertia.iter())))
                    .for_each(spin);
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
        let kick = |(v, (f, im)): (&mut DVec3, (&DVec3, &f64))| *v += *f * (*im * half);
        if parallel(p.len()) {
            p.velocity
                .par_iter_mut()
                .zip(p.force.par_iter().zip(p.inv_mass.par_iter()))
                .with_min_len(PARTICLE_CHUNK)
                .for_each(kick);
            if self.rotation_active {
                p.angular_velocity
                    .par_iter_mut()
                    .zip(p.torque.par_iter().zip(p.inv_inertia.par_iter()))
                    .with_min_len(PARTICLE_CHUNK)
                    .for_each(kick);
            }
        } else {
            p.velocity.iter_mut().zip(p.force.iter().zip(p.inv_mass.iter())).for_each(kick);
            if self.rotation_active {
                p.angular_velocity.iter_mut().zip(p.torque.iter().zip(p.inv_inertia.iter())).for_each(kick);
            }
        }
    }
}

/// The unit quaternion of a rotation by the vector `theta` (angle `|theta|` about its
/// direction): `(sin(h) theta/|theta|, cos(h))` with `h = |theta|/2`. For the small angles of
/// a time step the series of `sin(h)/h` and `cos(h)` are exact to rounding (the first
/// omitted terms are below 1e-16 for h < 0.01) and avoid calling sin and cos.
#[inline]
pub(crate) fn rotation(theta: DVec3) -> DQuat {
    let h2 = 0.25 * theta.length_squared();
    if h2 < 1e-4 {
        let sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0));
        let cos = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0));
        let v = theta * (0.5 * sinc);
        DQuat::from_xyzw(v.x, v.y, v.z, cos)
    } else {
        DQuat::from_scaled_axis(theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_rotation_matches_the_exact_one() {
        for &a in &[1e-12, 1e-8, 1e-5, 1e-3, 0.019, 0.021, 0.5] {
            let theta = DVec3::new(0.3, -0.5, 0.8).normalize() * a;
            let q = rotation(theta);
            let exact = DQuat::from_scaled_axis(theta);
            assert!((q.x - exact.x).abs() < 1e-17 && (q.w - exact.w).abs() < 2e-16, "angle {a}: {q} vs {exact}");
        }
    }
}
