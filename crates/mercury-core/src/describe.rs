//! What a simulation will compute, in words (for `mercury check`).

use crate::Simulation;

impl Simulation {
    /// The particle-pair kernel: the laws it composes and the SIMD width it runs at, e.g.
    /// `"linear + sliding friction (vectorised, avx2 x4)"` (`[reference]` when the scalar path
    /// is forced).
    pub fn kernel_name(&self) -> String {
        let (laws, per_pair) = match (self.species().uniform_law(), self.species().uniform_shape()) {
            (Some(l), _) => (l.description(), ""),
            (None, Some(l)) => (l.description(), ", parameters per pair"),
            (None, None) => ("mixed laws".to_string(), ""),
        };
        let level = self.simd_level();
        if level.lanes() == 1 {
            let tag = if self.reference_kernels { " [reference]" } else { "" };
            format!("{laws} (scalar{per_pair}){tag}")
        } else {
            format!("{laws} (vectorised, {}{per_pair})", level.name())
        }
    }

    /// The SIMD level the pair kernel runs at (see [`crate::SimdLevel`]).
    pub fn kernel_simd(&self) -> crate::SimdLevel {
        self.simd_level()
    }

    /// The broad phase the run will use: the chosen one, or for the automatic choice (the
    /// default) the one it picks for the current particles.
    pub fn planned_broad_phase(&self) -> &'static str {
        if self.broad_phase_auto.is_some() {
            mercury_hgrid::auto(&self.particles.radius).name()
        } else {
            self.broad_phase_name()
        }
    }

    /// Whether rotation is integrated (a law produces torques, or a particle spins).
    pub fn integrates_rotation(&self) -> bool {
        self.rotation_needed()
    }
}
