//! The memory guard for scene files: the memory the scene's particles need against what the
//! machine has (`mercury::memory`), before any particle is created.

use mercury::io::Scene;

/// Refuses a scene whose particles ([`Scene::planned_particles`]) would need more memory
/// than the machine has, for the scene's dimension and laws (built without walls or
/// particles for the estimate).
pub(crate) fn guard_scene(scene: &Scene) -> anyhow::Result<()> {
    let n = scene.planned_particles();
    if n == 0 {
        return Ok(());
    }
    let sim = scene.settings_and_species().map_err(|e| anyhow::anyhow!("{e}"))?;
    let estimate = sim.memory_estimate(n);
    mercury::memory::check(
        &scene.path().display().to_string(),
        &estimate,
        mercury::memory::available().as_ref(),
        "lower the particle counts (`count`, `counts`, `limit`), or run it where more memory is free",
    )
    .map_err(anyhow::Error::msg)
}
