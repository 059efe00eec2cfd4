//! The simulation: settings, species, walls, particles and contacts.

use glam::DVec3;
use mercury_contact::{Species, SpeciesTable};
use mercury_geometry::Wall;
use mercury_hgrid::{BroadPhase, BruteForce};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::contacts::{PairContact, WallContactRecord};
use crate::error::CoreError;
use crate::integrate::Integrator;
use crate::neighbors::{BuildScratch, CarriedContact, PairList, WallState, reverse_history};
use crate::particles::{Particle, ParticleState, Particles};
use crate::periodic::{LeesEdwards, Periodicity, decode_image, encode_image, negate_image};

/// Spatial dimension of a scene or of its particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dimension {
    /// Motion in the x-y plane; particles are disks when the particle dimension is 2.
    Two,
    /// Three-dimensional.
    #[default]
    Three,
}

impl Dimension {
    /// 2 or 3.
    pub fn as_u8(self) -> u8 {
        match self {
            Self::Two => 2,
            Self::Three => 3,
        }
    }

    /// From 2 or 3.
    pub fn from_u8(d: u8) -> Option<Self> {
        match d {
            2 => Some(Self::Two),
            3 => Some(Self::Three),
            _ => None,
        }
    }
}

/// Mass of a particle of density `rho` and radius `r`: `rho pi r^2` for disks, `rho 4/3 pi
/// r^3` for spheres (MercuryDPM's `computeMass` per particle dimension).
pub fn particle_mass(density: f64, radius: f64, dim: Dimension) -> f64 {
    use std::f64::consts::PI;
    match dim {
        Dimension::Two => density * PI * radius * radius,
        Dimension::Three => density * 4.0 / 3.0 * PI * radius * radius * radius,
    }
}

/// Moment of inertia of a solid disk (`m r^2 / 2`) or sphere (`2 m r^2 / 5`).
pub fn particle_inertia(mass: f64, radius: f64, dim: Dimension) -> f64 {
    match dim {
        Dimension::Two => 0.5 * mass * radius * radius,
        Dimension::Three => 0.4 * mass * radius * radius,
    }
}

/// A complete DEM simulation (MercuryDPM's `DPMBase`): domain, time control, gravity,
/// species, walls, particles and their contacts. It performs no file I/O; output goes
/// through an [`crate::Output`] sink passed to [`Simulation::solve`].
#[derive(Debug)]
pub struct Simulation {
    pub(crate) name: String,
    pub(crate) domain_min: DVec3,
    pub(crate) domain_max: DVec3,
    pub(crate) system_dim: Dimension,
    pub(crate) particle_dim: Dimension,
    pub(crate) gravity: DVec3,
    pub(crate) dt: f64,
    pub(crate) time: f64,
    pub(crate) time_max: f64,
    pub(crate) nsteps: u64,
    /// Particle-steps taken since this value was built or read: the sum over steps of the
    /// particles each step integrated (throughput figures; not saved in restart files).
    pub(crate) particle_steps: u64,
    /// Wall pairs already reported as coincident at a particle (`crate::coincident`).
    pub(crate) coincident_walls: Vec<(u32, u32)>,
    /// Scratch of the wall-contact pass: the contacts kept for the current particle.
    pub(crate) seen_wall_contacts: crate::coincident::SeenContacts,
    pub(crate) species: SpeciesTable,
    pub(crate) particles: Particles,
    pub(crate) walls: Vec<Wall>,
    pub(crate) wall_force: Vec<DVec3>,
    /// Torque on each wall about its pivot from the last force computation.
    pub(crate) wall_torque: Vec<DVec3>,
    /// Scratch of mesh-wall queries.
    pub(crate) mesh_scratch: mercury_geometry::MeshScratch,
    pub(crate) periodicity: Periodicity,
    pub(crate) list: PairList,
    pub(crate) simd: Option<crate::SimdLevel>,
    pub(crate) reference_kernels: bool,
    pub(crate) build_scratch: BuildScratch,
    pub(crate) list_builds: u64,
    pub(crate) skin: Option<f64>,
    pub(crate) wall_states: Vec<WallState>,
    /// The wall-contact pass's other buffer (empty; swapped with `wall_states` each step).
    pub(crate) wall_states_spare: Vec<WallState>,
    pub(crate) pending_contacts: Vec<CarriedContact>,
    pub(crate) broad_phase: Box<dyn BroadPhase>,
    /// `Some(class)` while the broad phase is chosen automatically: the class
    /// (small system, polydisperse) it was chosen for.
    pub(crate) broad_phase_auto: Option<(bool, bool)>,
    pub(crate) integrator: Integrator,
    pub(crate) rng: Pcg64,
    pub(crate) restarted: bool,
    pub(crate) initialized: bool,
    pub(crate) restart_hook_pending: bool,
    pub(crate) forces_valid: bool,
    pub(crate) rotation_active: bool,
    /// Set by the fused drift pass, consumed by the next force computation; cleared when a
    /// hook may have changed particles.
    pub(crate) prepared: Option<crate::integrate::Prepared>,
    /// Whether any particle is fixed (refreshed with the rotation flag).
    pub(crate) any_fixed: bool,
    pub(crate) rotation_dirty: bool,
    /// Choose the time step from the contact times when the run starts.
    pub(crate) dt_auto: bool,
    /// Refuse time steps above the stability limit.
    pub(crate) stability_check: bool,
    /// Integrate rotation and use the general pair kernel whatever the laws need.
    pub(crate) full_model: bool,
    /// Turn the orientations with the angular velocities ([`Self::set_orientation_tracking`]).
    pub(crate) orientation_tracking: bool,
    /// The species table's summary for the force pass; `None` after a change of the table.
    pub(crate) law_summary: Option<crate::forces::LawSummary>,
    /// What the last `solve` reported when it started (time step, warnings, model).
    pub(crate) run_notes: Vec<String>,
    /// A particle moving farther than this in one step is a blow-up (the smallest radius).
    pub(crate) blow_up_travel: f64,
    /// A contact overlapping more than this fraction of its smaller radius is a blow-up.
    pub(crate) overlap_limit: f64,
    /// Particles expected later in the run (insertion boundaries): `(species, smallest
    /// radius)`, included in the time-step analysis.
    pub(crate) expected_particles: Vec<(usize, f64)>,
    /// Smallest radius per species the running `solve` analysed (empty outside a run).
    pub(crate) analysed_radius: Vec<f64>,
    /// A particle smaller than any analysed of its species was added during the run.
    pub(crate) reanalyse: bool,
    /// Notes of time-step re-checks during the run, not yet taken by [`Self::take_late_notes`].
    pub(crate) late_notes: Vec<String>,
    /// Poisson ratios of species, where known (the Rayleigh time of plain Hertz species).
    pub(crate) poisson_ratios: Vec<(usize, f64)>,
    // Scratch buffers reused between steps.
    pub(crate) contact_velocity: Vec<DVec3>,
    pub(crate) contact_angular_velocity: Vec<DVec3>,
    /// What happens to particles leaving the domain.
    pub(crate) escape_policy: crate::EscapePolicy,
    /// Particles deleted by the escape policy.
    pub(crate) escaped: u64,
    /// Component-wise extent of the positions after the last drift.
    pub(crate) drift_extent: Option<(DVec3, DVec3)>,
    /// Whether `set_domain` was called (the default unit cube confines nothing).
    pub(crate) domain_set: bool,
    /// The hooks' state at the last restart point (see [`crate::HookState`]).
    pub(crate) hook_state: crate::HookState,
    /// Particles the run will hold, declared before they exist (the memory guard).
    pub(crate) planned_particles: u64,
}

impl Default for Simulation {
    fn default() -> Self {
        Self::new("mercury")
    }
}

impl Simulation {
    /// An empty 3D simulation named `name`: no gravity, unit cube domain, no time step set.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            domain_min: DVec3::ZERO,
            domain_max: DVec3::ONE,
            system_dim: Dimension::Three,
            particle_dim: Dimension::Three,
            gravity: DVec3::ZERO,
            dt: 0.0,
            time: 0.0,
            time_max: 0.0,
            nsteps: 0,
            particle_steps: 0,
            coincident_walls: Vec::new(),
            seen_wall_contacts: Default::default(),
            species: SpeciesTable::new(),
            particles: Particles::default(),
            walls: Vec::new(),
            wall_force: Vec::new(),
            wall_torque: Vec::new(),
            mesh_scratch: Default::default(),
            periodicity: Periodicity::default(),
            list: PairList::default(),
            simd: None,
            reference_kernels: false,
            build_scratch: BuildScratch::default(),
            list_builds: 0,
            skin: None,
            wall_states: Vec::new(),
            wall_states_spare: Vec::new(),
            pending_contacts: Vec::new(),
            broad_phase: Box::new(BruteForce),
            broad_phase_auto: Some((true, false)),
            integrator: Integrator::default(),
            rng: Pcg64::seed_from_u64(0),
            restarted: false,
            initialized: false,
            restart_hook_pending: false,
            forces_valid: false,
            rotation_active: false,
            prepared: None,
            any_fixed: true,
            rotation_dirty: true,
            dt_auto: false,
            stability_check: true,
            full_model: false,
            orientation_tracking: true,
            law_summary: None,
            run_notes: Vec::new(),
            blow_up_travel: f64::INFINITY,
            overlap_limit: crate::solve::OVERLAP_LIMIT,
            expected_particles: Vec::new(),
            analysed_radius: Vec::new(),
            reanalyse: false,
            late_notes: Vec::new(),
            poisson_ratios: Vec::new(),
            contact_velocity: Vec::new(),
            contact_angular_velocity: Vec::new(),
            escape_policy: crate::EscapePolicy::default(),
            escaped: 0,
            drift_extent: None,
            domain_set: false,
            hook_state: crate::HookState::default(),
            planned_particles: 0,
        }
    }

    // ----- settings -----

    /// The run's name (output files are called `NAME.data`, ...).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sets the run's name.
    pub fn set_name(&mut self, name: impl Into<String>) {
        self.name = name.into();
    }

    /// Sets the domain box. It bounds output and neighbour search; walls and boundaries, not
    /// the box, confine particles.
    pub fn set_domain(&mut self, min: DVec3, max: DVec3) -> Result<(), CoreError> {
        for (axis, (lo, hi)) in ["x", "y", "z"].iter().zip(min.to_array().into_iter().zip(max.to_array())) {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(CoreError::range(
                    format!("domain {axis} range"),
                    format!("[{lo}, {hi}]"),
                    "finite bounds with min <= max",
                ));
            }
        }
        self.domain_min = min;
        self.domain_max = max;
        self.domain_set = true;
        Ok(())
    }

    /// Domain minimum corner.
    pub fn domain_min(&self) -> DVec3 {
        self.domain_min
    }

    /// Domain maximum corner.
    pub fn domain_max(&self) -> DVec3 {
        self.domain_max
    }

    /// Sets the system dimension. `Two` also sets the particle dimension to `Two` (disks),
    /// as MercuryDPM's `Mercury2D`; call [`Self::set_particle_dimension`] afterwards to use
    /// spheres in a 2D scene.
    pub fn set_dimension(&mut self, dim: Dimension) {
        self.system_dim = dim;
        self.particle_dim = dim;
    }

    /// Sets the particle dimension (disk or sphere mass and inertia). Recomputes masses.
    pub fn set_particle_dimension(&mut self, dim: Dimension) {
        self.particle_dim = dim;
        self.compute_all_masses();
    }

    /// System dimension.
    pub fn dimension(&self) -> Dimension {
        self.system_dim
    }

    /// Particle dimension.
    pub fn particle_dimension(&self) -> Dimension {
        self.particle_dim
    }

    /// Sets gravity (any vector; acceleration units).
    pub fn set_gravity(&mut self, g: DVec3) -> Result<(), CoreError> {
        if !mercury_geometry::is_finite_vec(g) {
            return Err(CoreError::range("gravity", g.to_array(), "a finite vector"));
        }
        self.gravity = g;
        Ok(())
    }

    /// Gravity.
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// Sets the time step (> 0).
    pub fn set_time_step(&mut self, dt: f64) -> Result<(), CoreError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::range("time step", dt, "a finite number > 0"));
        }
        self.dt = dt;
        self.dt_auto = false;
        Ok(())
    }

    /// Chooses the time step when the run starts (after the initial conditions exist): the
    /// shortest contact time of any species pair over 50, never above the stability limit
    /// (see [`Simulation::time_step_analysis`]). [`Simulation::run_notes`] reports the choice.
    pub fn set_time_step_auto(&mut self) {
        self.dt_auto = true;
    }

    /// Whether the time step is chosen when the run starts.
    pub fn time_step_is_auto(&self) -> bool {
        self.dt_auto
    }

    /// Switches the scene-dependent model reduction off: rotation is integrated even when no
    /// law needs it (results are the same; this
    /// exists to measure what the reduction saves, `cargo xtask bench reduced`).
    #[doc(hidden)]
    pub fn set_full_model(&mut self, on: bool) {
        self.full_model = on;
        self.rotation_dirty = true;
        self.prepared = None;
    }

    /// Switches the orientation update off (`false`) or on (the default): no law of mercury
    /// depends on a particle's orientation, only files and observers read it, so a run that
    /// writes none (a benchmark, like LAMMPS' `fix nve/sphere`, which keeps no orientation)
    /// can skip the quaternion update of every spinning particle. The angular velocities are
    /// integrated as before; the orientations keep the values they had. `solve` refuses to
    /// run with tracking off and an output sink that writes orientations
    /// ([`crate::Output::writes_orientation`]: restart, `.data`, ParaView and trajectory
    /// files); hooks that read orientations must leave it on.
    pub fn set_orientation_tracking(&mut self, on: bool) {
        self.orientation_tracking = on;
    }

    /// Whether orientations are updated ([`Self::set_orientation_tracking`]).
    pub fn orientation_tracking(&self) -> bool {
        self.orientation_tracking
    }

    /// Whether `solve` refuses a time step above the integrator's stability limit for the
    /// stiffest species pair (on by default; switch off only to study instability).
    pub fn set_stability_check(&mut self, on: bool) {
        self.stability_check = on;
    }

    /// Sets the overlap blow-up criterion: the run stops with [`crate::SolveError::BlowUp`]
    /// when a contact's overlap exceeds `fraction` times the smaller radius of the pair (the
    /// particle's radius for a wall contact), checked every
    /// [`crate::OVERLAP_CHECK_INTERVAL`] steps. Default [`crate::OVERLAP_LIMIT`] (1);
    /// `f64::INFINITY` switches the check off. Accepted: `fraction > 0` (not NaN).
    pub fn set_overlap_limit(&mut self, fraction: f64) -> Result<(), CoreError> {
        if fraction.is_nan() || fraction <= 0.0 {
            return Err(CoreError::range(
                "overlap limit",
                fraction,
                "a fraction of the smaller radius > 0 (infinity switches the check off)",
            ));
        }
        self.overlap_limit = fraction;
        Ok(())
    }

    /// The overlap blow-up criterion (see [`Self::set_overlap_limit`]).
    pub fn overlap_limit(&self) -> f64 {
        self.overlap_limit
    }

    /// What the last `solve` reported when it started: the automatic time step if any,
    /// accuracy warnings and the model summary (one line each).
    pub fn run_notes(&self) -> &[String] {
        &self.run_notes
    }

    /// Time step.
    pub fn time_step(&self) -> f64 {
        self.dt
    }

    /// Sets the final time (>= 0): the loop runs while `t < tmax`.
    pub fn set_time_max(&mut self, tmax: f64) -> Result<(), CoreError> {
        if !(tmax.is_finite() && tmax >= 0.0) {
            return Err(CoreError::range("tmax", tmax, "a finite number >= 0"));
        }
        self.time_max = tmax;
        Ok(())
    }

    /// Final time.
    pub fn time_max(&self) -> f64 {
        self.time_max
    }

    /// Current simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.nsteps
    }

    /// Particle-steps taken by this value since it was built or read from a restart file:
    /// the sum over the steps of the number of particles each step integrated (insertions
    /// and deletions included as they happen). Throughput figures divide differences of it by
    /// the wall time; it is not saved in restart files.
    pub fn particle_steps(&self) -> u64 {
        self.particle_steps
    }

    /// Sets the integrator.
    pub fn set_integrator(&mut self, integrator: Integrator) {
        self.prepared = None;
        self.integrator = integrator;
    }

    /// The integrator.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Makes the domain box periodic along the given axes (the seed's `PeriodicBoundary`):
    /// particles leaving through a periodic face re-enter through the opposite one, and
    /// contacts act across it. Call after [`Self::set_domain`].
    pub fn set_periodic(&mut self, axes: [bool; 3]) -> Result<(), CoreError> {
        self.prepared = None;
        for (a, &on) in axes.iter().enumerate() {
            if on && self.domain_max[a] <= self.domain_min[a] {
                return Err(CoreError::range(
                    format!("periodic axis {}", ["x", "y", "z"][a]),
                    format!("[{}, {}]", self.domain_min[a], self.domain_max[a]),
                    "a domain of positive length along a periodic axis",
                ));
            }
        }
        self.periodicity.periodic = axes;
        self.periodicity.min = self.domain_min;
        self.periodicity.max = self.domain_max;
        if !(axes[0] && axes[1]) {
            self.periodicity.lees_edwards = None;
        }
        self.list.valid = false;
        self.forces_valid = false;
        Ok(())
    }

    /// Lees-Edwards boundary (sheared periodic, for shear cells): x and y periodic, the
    /// image above (y + Ly) moves in x with `velocity` (shear rate `velocity / Ly`).
    /// Particles crossing the y faces are shifted in x and change x-velocity accordingly.
    pub fn set_lees_edwards(&mut self, velocity: f64) -> Result<(), CoreError> {
        if !velocity.is_finite() {
            return Err(CoreError::range("Lees-Edwards velocity", velocity, "a finite number"));
        }
        let z = self.periodicity.periodic[2];
        self.set_periodic([true, true, z])?;
        self.periodicity.lees_edwards = Some(LeesEdwards { velocity, shift: 0.0 });
        Ok(())
    }

    /// Restores the Lees-Edwards offset (restart files).
    pub fn restore_lees_edwards_shift(&mut self, shift: f64) -> Result<(), CoreError> {
        let lx = self.periodicity.lengths().x;
        match &mut self.periodicity.lees_edwards {
            Some(le) if shift.is_finite() && (0.0..lx).contains(&shift) => {
                le.shift = shift;
                self.list.valid = false;
                Ok(())
            }
            _ => Err(CoreError::range("Lees-Edwards shift", shift, "a number in [0, Lx) with Lees-Edwards set")),
        }
    }

    /// The periodic cell and Lees-Edwards state.
    pub fn periodicity(&self) -> &Periodicity {
        &self.periodicity
    }

    /// Sets the neighbour-list skin (extra distance beyond touching within which pairs are
    /// listed). The list is rebuilt when a particle has moved half the skin; results do
    /// not depend on the skin. Default: a tenth of the smallest particle diameter.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), CoreError> {
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(CoreError::range("skin", skin, "a finite number >= 0"));
        }
        self.skin = Some(skin);
        self.list.valid = false;
        Ok(())
    }

    /// The skin in use.
    pub fn skin(&self) -> f64 {
        self.skin.unwrap_or_else(|| {
            let (rmin, _) = self.radius_range();
            if rmin.is_finite() { 0.2 * rmin } else { 0.0 }
        })
    }

    /// Runs the pair kernel on one contact at a time (`f64`) instead of the widest SIMD
    /// lanes the CPU has. The results are identical; this exists to test exactly that.
    #[doc(hidden)]
    pub fn set_reference_kernels(&mut self, on: bool) {
        self.reference_kernels = on;
    }

    /// Forces the SIMD level of the pair kernel (`None`: the widest the CPU has, see
    /// [`crate::SimdLevel::detect`]); a level the CPU lacks runs the widest available. The
    /// results are the same at every level (tests force each).
    pub fn set_simd_level(&mut self, level: Option<crate::SimdLevel>) {
        self.simd = level;
    }

    /// Number of neighbour-list builds so far.
    pub fn neighbor_list_builds(&self) -> u64 {
        self.list_builds
    }

    /// Replaces the broad phase (results do not depend on the choice: every strategy yields
    /// the same candidate pairs in the same order).
    pub fn set_broad_phase(&mut self, bp: Box<dyn BroadPhase>) {
        self.broad_phase = bp;
        self.broad_phase_auto = None;
    }

    /// Lets mercury choose the broad phase from the particles (the default): brute force for
    /// a handful, linked cells for (nearly) monodisperse, the hierarchical grid for
    /// polydisperse packings; re-chosen when the population changes class.
    pub fn set_broad_phase_auto(&mut self) {
        self.broad_phase_auto = Some((true, false));
        self.broad_phase = Box::new(BruteForce);
    }

    /// Chooses the broad phase again if it is automatic and the population changed class.
    pub(crate) fn choose_broad_phase(&mut self) {
        let Some(current) = self.broad_phase_auto else { return };
        let r = &self.particles.radius;
        let small = r.len() < mercury_hgrid::BRUTE_FORCE_BELOW;
        let (lo, hi) = r.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        let poly = !small && hi > mercury_hgrid::HGRID_ABOVE_RATIO * lo;
        if (small, poly) != current || self.broad_phase.name() == "brute force" && !small {
            self.broad_phase = mercury_hgrid::auto(r);
            self.broad_phase_auto = Some((small, poly));
        }
    }

    /// The broad phase's name.
    pub fn broad_phase_name(&self) -> &'static str {
        self.broad_phase.name()
    }

    /// The seeded random number generator (PCG64). Every random choice of a scene should draw
    /// from it so that runs are reproducible; its state is saved in restart files.
    pub fn rng(&mut self) -> &mut Pcg64 {
        &mut self.rng
    }

    /// Replaces the random number generator (for example to restore it).
    pub fn set_rng(&mut self, rng: Pcg64) {
        self.rng = rng;
    }

    /// Reseeds the random number generator.
    pub fn seed_rng(&mut self, seed: u64) {
        self.rng = Pcg64::seed_from_u64(seed);
    }

    /// Read-only view of the generator (for saving its state).
    pub fn rng_state(&self) -> &Pcg64 {
        &self.rng
    }

    // ----- species -----

    /// Adds a species; returns its index.
    pub fn add_species(&mut self, s: Species) -> usize {
        self.law_summary = None;
        let i = self.species.add(s);
        self.compute_all_masses();
        i
    }

    /// The species table.
    pub fn species(&self) -> &SpeciesTable {
        &self.species
    }

    /// Mutable species table. Call [`Self::compute_all_masses`] after changing densities.
    pub fn species_mut(&mut self) -> &mut SpeciesTable {
        // The caller may change any law: the force pass summarises the table again.
        self.law_summary = None;
        &mut self.species
    }

    // ----- walls -----

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> Result<usize, CoreError> {
        self.check_species("wall", wall.species)?;
        // A wall added during a run starts its prescribed motion clock now.
        let wall = if self.initialized && wall.time() == 0.0 { wall.with_time(self.time)? } else { wall };
        self.walls.push(wall);
        self.wall_force.push(DVec3::ZERO);
        self.wall_torque.push(DVec3::ZERO);
        self.forces_valid = false;
        Ok(self.walls.len() - 1)
    }

    /// The walls.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// Mutable walls (move or replace a wall between steps).
    pub fn walls_mut(&mut self) -> &mut [Wall] {
        &mut self.walls
    }

    /// Total force on each wall from the last force computation.
    pub fn wall_forces(&self) -> &[DVec3] {
        &self.wall_force
    }

    /// Total torque on each wall about its [`pivot`](mercury_geometry::Wall::pivot) from the
    /// last force computation (the moment of the contact forces at their contact points plus
    /// the contacts' couples). A restart stores it with the wall forces.
    pub fn wall_torques(&self) -> &[DVec3] {
        &self.wall_torque
    }

    /// Removes every wall.
    pub fn clear_walls(&mut self) {
        self.walls.clear();
        self.wall_force.clear();
        self.wall_torque.clear();
        self.wall_states.clear();
    }

    // ----- particles -----

    fn check_species(&self, what: &str, index: usize) -> Result<(), CoreError> {
        if index < self.species.len() {
            Ok(())
        } else {
            Err(CoreError::NoSuchSpecies { what: what.into(), index, count: self.species.len() })
        }
    }

    /// Adds a particle, computing its mass and inertia from its species; returns its index.
    pub fn add_particle(&mut self, p: Particle) -> Result<usize, CoreError> {
        self.prepared = None;
        let idx = self.particles.len();
        let what = |f: &str| format!("particle {idx} {f}");
        if !(p.radius.is_finite() && p.radius > 0.0) {
            return Err(CoreError::range(what("radius"), p.radius, "a finite number > 0"));
        }
        for (name, v) in [("position", p.position), ("velocity", p.velocity), ("angular velocity", p.angular_velocity)]
        {
            if !mercury_geometry::is_finite_vec(v) {
                return Err(CoreError::range(what(name), v.to_array(), "a finite vector"));
            }
        }
        if let Some(xi) = p.xi.filter(|x| !x.is_finite()) {
            return Err(CoreError::range(what("xi"), xi, "a finite number"));
        }
        let q = p.orientation;
        if !(q.is_finite() && (q.length() - 1.0).abs() < 1e-9) {
            return Err(CoreError::range(what("orientation"), format!("{q}"), "a unit quaternion"));
        }
        self.check_species(&format!("particle {idx}"), p.species)?;
        if self.system_dim == Dimension::Two {
            // A particle added during a run (a hook, an insertion) is not seen by the check
            // at the start of `solve`.
            if let Some((name, value)) = crate::planar::off_plane(p.position, p.velocity, p.angular_velocity) {
                return Err(CoreError::range(what(name), value, crate::planar::EXPECTED_IN_PLANE));
            }
        }
        let (inv_mass, inv_inertia) = self.inverse_mass_and_inertia(p.species, p.radius, p.fixed);
        let id = self.particles.next_id;
        self.particles.push_state(ParticleState {
            id,
            species: p.species as u32,
            position: p.position,
            orientation: p.orientation,
            velocity: p.velocity,
            angular_velocity: p.angular_velocity,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            radius: p.radius,
            inv_mass,
            inv_inertia,
            fixed: p.fixed,
            xi: p.xi,
        });
        self.forces_valid = false;
        self.list.valid = false;
        if !self.analysed_radius.is_empty() && self.analysed_radius.get(p.species).is_none_or(|&r| p.radius < r) {
            // Inserted during a run, smaller than the time-step analysis saw: re-check.
            self.reanalyse = true;
        }
        Ok(idx)
    }

    /// Declares particles of `species` with radii down to `min_radius` that will be added
    /// during the run (an insertion boundary's, see
    /// [`crate::InsertionBoundary::announce`]): the time-step analysis at the start of
    /// `solve` includes them, so a time step too large for them is refused before the run
    /// rather than when they appear. Particles added during a run that are smaller than any
    /// analysed of their species trigger a re-check anyway (refusal or warning then).
    pub fn expect_particles(&mut self, species: usize, min_radius: f64) -> Result<(), CoreError> {
        self.check_species("expected particles", species)?;
        if !(min_radius.is_finite() && min_radius > 0.0) {
            return Err(CoreError::range("expected particles radius", min_radius, "a finite number > 0"));
        }
        self.expected_particles.push((species, min_radius));
        Ok(())
    }

    /// Records the Poisson ratio `nu` (`-1 < nu < 0.5`) of a species' material, which a plain
    /// Hertz species (holding `E*` only) cannot give: its Rayleigh time is then the
    /// material's own rather than the `nu = 0` lower bound (not stored in restart files).
    pub fn set_poisson_ratio(&mut self, species: usize, nu: f64) -> Result<(), CoreError> {
        self.check_species("Poisson ratio", species)?;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(CoreError::range("Poisson ratio", nu, "a number in (-1, 0.5)"));
        }
        self.poisson_ratios.retain(|&(s, _)| s != species);
        self.poisson_ratios.push((species, nu));
        Ok(())
    }

    /// The Poisson ratio recorded for `species` with [`Self::set_poisson_ratio`].
    pub fn poisson_ratio(&self, species: usize) -> Option<f64> {
        self.poisson_ratios.iter().find(|&&(s, _)| s == species).map(|&(_, nu)| nu)
    }

    /// The particles declared with [`Self::expect_particles`]: `(species, smallest radius)`.
    pub fn expected_particles(&self) -> &[(usize, f64)] {
        &self.expected_particles
    }

    /// Notes (warnings) of the time-step re-checks made during the running `solve` when
    /// particles smaller than any analysed appeared, since the last call.
    pub fn take_late_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.late_notes)
    }

    /// Restores a particle with its full stored state (restart files). Values are validated;
    /// the stored inverse mass and inertia are kept as given so that a restart is exact.
    pub fn restore_particle(&mut self, s: ParticleState) -> Result<usize, CoreError> {
        self.prepared = None;
        let idx = self.particles.len();
        let what = |f: &str| format!("particle id {} {f}", s.id);
        if !(s.radius.is_finite() && s.radius > 0.0) {
            return Err(CoreError::range(what("radius"), s.radius, "a finite number > 0"));
        }
        for (name, v) in [
            ("position", s.position),
            ("velocity", s.velocity),
            ("angular velocity", s.angular_velocity),
            ("force", s.force),
            ("torque", s.torque),
        ] {
            if !mercury_geometry::is_finite_vec(v) {
                return Err(CoreError::range(what(name), v.to_array(), "a finite vector"));
            }
        }
        for (name, v) in [("invMass", s.inv_mass), ("invInertia", s.inv_inertia)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CoreError::range(what(name), v, "a finite number >= 0"));
            }
        }
        if !s.orientation.is_finite() || (s.orientation.length() - 1.0).abs() > 1e-6 {
            return Err(CoreError::range(what("orientation"), format!("{}", s.orientation), "a unit quaternion"));
        }
        // Every id in use is below `next_id`: only a smaller id needs the search (a restart
        // file of n particles reads in O(n), not O(n^2)).
        if s.id < self.particles.next_id && self.particles.id.contains(&s.id) {
            return Err(CoreError::range(what("id"), s.id, "an id not used by another particle"));
        }
        self.check_species(&format!("particle id {}", s.id), s.species as usize)?;
        self.particles.push_state(s);
        self.list.valid = false;
        Ok(idx)
    }

    /// Removes particle `index` (the last particle takes its index). Contacts of the removed
    /// particle are dropped; the others keep their history.
    pub fn remove_particle(&mut self, index: usize) -> Option<ParticleState> {
        self.prepared = None;
        if index >= self.particles.len() {
            return None;
        }
        let last = (self.particles.len() - 1) as u32;
        let carried = self.carried_contacts();
        let s = self.particles.swap_remove(index);
        let index = index as u32;
        let remap = |k: u32| if k == last { index } else { k };
        let mut kept: Vec<CarriedContact> = carried
            .into_iter()
            .filter(|c| c.key.0 != index && c.key.1 != index)
            .map(|mut c| {
                let (a, b) = (remap(c.key.0), remap(c.key.1));
                if a < b {
                    c.key = (a, b, c.key.2);
                } else {
                    c.key = (b, a, negate_image(c.key.2));
                    c.tangential_force = -c.tangential_force;
                    c.history = reverse_history(&c.history);
                }
                c
            })
            .collect();
        kept.sort_by_key(|c| c.key);
        self.pending_contacts = kept;
        self.list.valid = false;
        self.wall_states.retain(|c| c.particle != index);
        for c in &mut self.wall_states {
            c.particle = remap(c.particle);
        }
        self.wall_states.sort_by_key(|c| (c.particle, c.wall));
        Some(s)
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Mutable particles (change positions or velocities between steps).
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.forces_valid = false;
        self.rotation_dirty = true;
        self.prepared = None;
        &mut self.particles
    }

    fn inverse_mass_and_inertia(&self, species: usize, radius: f64, fixed: bool) -> (f64, f64) {
        if fixed {
            return (0.0, 0.0);
        }
        let rho = self.species.get(species).map_or(0.0, |s| s.density);
        let m = particle_mass(rho, radius, self.particle_dim);
        let i = particle_inertia(m, radius, self.particle_dim);
        (1.0 / m, 1.0 / i)
    }

    /// Recomputes every particle's mass and inertia from its species, radius and the particle
    /// dimension (MercuryDPM's `computeAllMasses`).
    pub fn compute_all_masses(&mut self) {
        self.prepared = None;
        for i in 0..self.particles.len() {
            let (im, ii) = self.inverse_mass_and_inertia(
                self.particles.species[i] as usize,
                self.particles.radius[i],
                self.particles.fixed[i],
            );
            self.particles.inv_mass[i] = im;
            self.particles.inv_inertia[i] = ii;
        }
    }

    // ----- contacts -----

    /// Particle-particle contacts of the last force computation, sorted by `(i, j, image)`.
    pub fn pair_contacts(&self) -> Vec<PairContact> {
        self.carried_contacts()
            .into_iter()
            .map(|c| PairContact {
                i: c.key.0,
                j: c.key.1,
                image: decode_image(c.key.2),
                normal_force: c.normal_force,
                tangential_force: c.tangential_force,
                history: c.history,
            })
            .collect()
    }

    /// Particle-wall contacts of the last force computation, sorted by (particle, wall).
    pub fn wall_contacts(&self) -> Vec<WallContactRecord> {
        self.wall_states
            .iter()
            .map(|s| WallContactRecord {
                particle: s.particle,
                wall: s.wall,
                normal_force: s.normal_force,
                tangential_force: s.tangential_force,
                history: s.history,
                normal: s.normal,
            })
            .collect()
    }

    // ----- restart support -----

    /// Sets the clock (restart files).
    pub fn restore_clock(&mut self, time: f64, nsteps: u64) -> Result<(), CoreError> {
        if !time.is_finite() {
            return Err(CoreError::range("time", time, "a finite number"));
        }
        self.time = time;
        self.nsteps = nsteps;
        Ok(())
    }

    /// Restores contacts and the total forces on walls (restart files), and marks the
    /// simulation as restarted: `solve` then skips `setup_initial_conditions` and keeps the
    /// stored forces instead of recomputing them, so a continued run is bit-identical to an
    /// uninterrupted one.
    pub fn restore_contacts(
        &mut self,
        pairs: Vec<PairContact>,
        walls: Vec<WallContactRecord>,
        wall_forces: Vec<DVec3>,
    ) -> Result<(), CoreError> {
        let n = self.particles.len() as u32;
        let finite = |f: f64, t: DVec3| f.is_finite() && mercury_geometry::is_finite_vec(t);
        let mut carried = Vec::with_capacity(pairs.len());
        for c in &pairs {
            let image_ok = c.image.iter().all(|s| (-1..=1).contains(s));
            if !(c.i < c.j && c.j < n && image_ok && finite(c.normal_force, c.tangential_force)) {
                return Err(CoreError::range(
                    "interaction",
                    format!("(particles {}, {}, image {:?})", c.i, c.j, c.image),
                    "two existing particle indices i < j, an image in {-1, 0, 1}^3 and finite forces",
                ));
            }
            carried.push(CarriedContact {
                key: (c.i, c.j, encode_image(c.image)),
                normal_force: c.normal_force,
                tangential_force: c.tangential_force,
                history: c.history,
            });
        }
        let mut states = Vec::with_capacity(walls.len());
        for c in &walls {
            let valid =
                c.particle < n && (c.wall as usize) < self.walls.len() && finite(c.normal_force, c.tangential_force);
            if !valid {
                return Err(CoreError::range(
                    "particle-wall interaction",
                    format!("(particle {}, wall {})", c.particle, c.wall),
                    "an existing particle and wall and finite forces",
                ));
            }
            states.push(WallState {
                particle: c.particle,
                wall: c.wall,
                normal_force: c.normal_force,
                tangential_force: c.tangential_force,
                history: c.history,
                normal: c.normal,
            });
        }
        if wall_forces.len() != self.walls.len() {
            return Err(CoreError::range("wall force count", wall_forces.len(), "one force per wall"));
        }
        carried.sort_by_key(|c| c.key);
        states.sort_by_key(|c| (c.particle, c.wall));
        self.pending_contacts = carried;
        self.wall_states = states;
        self.wall_torque = vec![DVec3::ZERO; wall_forces.len()];
        self.wall_force = wall_forces;
        self.list.valid = false;
        self.restarted = true;
        self.initialized = true;
        self.restart_hook_pending = true;
        self.forces_valid = true;
        Ok(())
    }

    /// Restores the torques on the walls (restart files; after [`Self::restore_contacts`]),
    /// so the first record of a continued run has the torques a straight run has.
    pub fn restore_wall_torques(&mut self, torques: Vec<DVec3>) -> Result<(), CoreError> {
        if torques.len() != self.walls.len() {
            return Err(CoreError::range("wall torque count", torques.len(), "one torque per wall"));
        }
        if !torques.iter().all(|t| mercury_geometry::is_finite_vec(*t)) {
            return Err(CoreError::range("wall torque", "not finite", "finite components"));
        }
        self.wall_torque = torques;
        Ok(())
    }

    /// Whether the initial conditions exist (set up by a first `solve`, or read from a
    /// restart file): a further `solve` then continues from the current state.
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// Whether this simulation continues a run read from a restart file.
    pub fn is_restarted(&self) -> bool {
        self.restarted
    }

    /// The hooks' state ([`crate::HookState`]): as saved at the last restart point of a
    /// running `solve` ([`crate::Hooks::save_state`]), or as read from a restart file (for
    /// [`crate::Hooks::restore_state`]); restart files carry it.
    pub fn hook_state(&self) -> &crate::HookState {
        &self.hook_state
    }

    /// The hooks' state, to change (the drivers record who wrote a run in it).
    pub fn hook_state_mut(&mut self) -> &mut crate::HookState {
        &mut self.hook_state
    }

    /// Replaces the hooks' state (restart files, and after a fault or a signal the state of
    /// the last finished step).
    pub fn set_hook_state(&mut self, state: crate::HookState) {
        self.hook_state = state;
    }

    /// Checks that the simulation can run: a positive time step, species for every
    /// particle and wall.
    pub fn check_settings(&self) -> Result<(), CoreError> {
        if self.dt.is_nan() || self.dt <= 0.0 {
            return Err(CoreError::Incomplete("the time step is not set (set_time_step)".into()));
        }
        if (!self.particles.is_empty() || !self.walls.is_empty()) && self.species.is_empty() {
            return Err(CoreError::Incomplete("particles or walls exist but no species".into()));
        }
        self.species.check()?;
        for (i, w) in self.walls.iter().enumerate() {
            self.check_species(&format!("wall {i}"), w.species)?;
        }
        for (i, &s) in self.particles.species.iter().enumerate() {
            self.check_species(&format!("particle {i}"), s as usize)?;
        }
        Ok(())
    }
}
