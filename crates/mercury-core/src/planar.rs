//! 2D scenes (`set_dimension(Dimension::Two)`): what the planar integration path requires of
//! a scene. The drift pass and the after-force kick of a 2D scene integrate x and y and the
//! spin about z only (`integrate.rs`); the pair kernel is the 3D one, whose z terms stay zero
//! on a planar scene. A z component the planar passes would leave untouched must therefore
//! be zero.

use glam::DVec3;

use crate::{CoreError, Dimension, Simulation};

impl Simulation {
    /// Whether the planar (2D) integration path is active: the system dimension is two.
    pub fn is_planar(&self) -> bool {
        self.system_dim == Dimension::Two
    }

    /// In a 2D scene, refuses what the planar path cannot integrate: gravity with a z
    /// component, a particle with a position z, a velocity z, or a spin about x or y
    /// that is not zero (the first such particle, by index, is named), or a wall that would
    /// push or carry particles out of the plane ([`mercury_geometry::Wall::out_of_plane`]).
    /// Nothing to check in 3D. Called before the time loop of every [`Simulation::solve`];
    /// particles added to a 2D scene later are checked by [`Simulation::add_particle`].
    pub fn check_planar(&self) -> Result<(), CoreError> {
        if !self.is_planar() {
            return Ok(());
        }
        if self.gravity.z != 0.0 {
            return Err(CoreError::range("gravity z", self.gravity.z, EXPECTED_IN_PLANE));
        }
        let p = &self.particles;
        for i in 0..p.len() {
            if let Some((name, value)) = off_plane(p.position[i], p.velocity[i], p.angular_velocity[i]) {
                return Err(CoreError::range(
                    format!("particle id {} (index {i}) {name}", p.id[i]),
                    value,
                    EXPECTED_IN_PLANE,
                ));
            }
        }
        for (i, w) in self.walls.iter().enumerate() {
            if let Some((name, value)) = w.out_of_plane() {
                return Err(CoreError::range(format!("wall {i} {name}"), value, EXPECTED_IN_PLANE));
            }
        }
        Ok(())
    }
}

/// What a 2D scene refuses of a particle: the first non-zero of position z, velocity z, spin
/// about x, spin about y, as (field, value).
pub(crate) fn off_plane(position: DVec3, velocity: DVec3, spin: DVec3) -> Option<(&'static str, f64)> {
    if position.z != 0.0 {
        Some(("position z", position.z))
    } else if velocity.z != 0.0 {
        Some(("velocity z", velocity.z))
    } else if spin.x != 0.0 {
        Some(("angular velocity x", spin.x))
    } else if spin.y != 0.0 {
        Some(("angular velocity y", spin.y))
    } else {
        None
    }
}

/// The expected value in a 2D scene's refusals.
pub(crate) const EXPECTED_IN_PLANE: &str =
    "0 in a 2D scene (motion in the x-y plane: set_dimension(Dimension::Three) for 3D)";
