//! 2D scenes (`set_dimension(Dimension::Two)`): what the planar integration path requires of
//! a scene. The drift pass and the after-force kick of a 2D scene integrate x and y and the
//! spin about z only (`integrate.rs`), and the blocked pair kernels skip the z lanes
//! (`block.rs`); a z component they would leave untouched must therefore be zero.

use crate::{CoreError, Dimension, Simulation};

impl Simulation {
    /// Whether the planar (2D) integration path is active: the system dimension is two.
    pub fn is_planar(&self) -> bool {
        self.system_dim == Dimension::Two
    }

    /// In a 2D scene, refuses what the planar path cannot integrate: gravity with a z
    /// component, or a particle with a position z, a velocity z, or a spin about x or y
    /// that is not zero (the first such particle, by index, is named). Nothing to check in
    /// 3D. Called before the time loop of every [`Simulation::solve`].
    pub fn check_planar(&self) -> Result<(), CoreError> {
        if !self.is_planar() {
            return Ok(());
        }
        const EXPECTED: &str = "0 in a 2D scene (motion in the x-y plane: set_dimension(Dimension::Three) for 3D)";
        if self.gravity.z != 0.0 {
            return Err(CoreError::range("gravity z", self.gravity.z, EXPECTED));
        }
        let p = &self.particles;
        for i in 0..p.len() {
            let field = if p.position[i].z != 0.0 {
                Some(("position z", p.position[i].z))
            } else if p.velocity[i].z != 0.0 {
                Some(("velocity z", p.velocity[i].z))
            } else if p.angular_velocity[i].x != 0.0 {
                Some(("angular velocity x", p.angular_velocity[i].x))
            } else if p.angular_velocity[i].y != 0.0 {
                Some(("angular velocity y", p.angular_velocity[i].y))
            } else {
                None
            };
            if let Some((name, value)) = field {
                return Err(CoreError::range(format!("particle id {} (index {i}) {name}", p.id[i]), value, EXPECTED));
            }
        }
        Ok(())
    }
}
