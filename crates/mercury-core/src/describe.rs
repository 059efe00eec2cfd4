//! What a simulation will compute, in words (for `mercury check`).

use crate::Simulation;
use crate::pairs::KernelKind;

impl Simulation {
    /// The particle-pair kernel the current species table selects: `"linear (blocked,
    /// vectorised)"`, `"linear + sliding friction (blocked, vectorised)"` or `"general
    /// composition"` (with `" [reference]"` when the scalar reference kernels are forced).
    pub fn kernel_name(&self) -> String {
        let name = match KernelKind::classify(self.species()) {
            KernelKind::General => "general composition",
            KernelKind::Linear(_) => "linear (blocked, vectorised)",
            KernelKind::LinearSliding(..) => "linear + sliding friction (blocked, vectorised)",
        };
        if self.reference_kernels && !matches!(KernelKind::classify(self.species()), KernelKind::General) {
            format!("{name} [reference]")
        } else {
            name.to_string()
        }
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
