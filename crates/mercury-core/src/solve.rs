//! The solve loop and the two traits it calls: user [`Hooks`] and the [`Output`] sink.

use crate::Simulation;
use crate::error::{BoxError, CoreError, SolveError};
use crate::integrate::Integrator;
use crate::state::HookState;
use mercury_fmt::{Num, sig};

/// Default overlap blow-up criterion: a contact whose overlap exceeds this fraction of the
/// smaller radius stops the run ([`Simulation::set_overlap_limit`]). Soft-sphere DEM keeps
/// overlaps near 1 % of the radius (0.1-1 % is the usual target); at the smaller radius the
/// smaller particle's centre has reached the other's surface, far outside any contact law's
/// range (Hertz assumes `delta << R`) and half way to passing through it, so a sane scene
/// never gets there. Half the radius would have been tighter, but the seed's own teaching
/// scene (`free_fall`: a disk on a spring of k = 1e4 bouncing from 5 cm) reaches 0.78 of
/// the radius, and it is a reference scene with gold files.
pub const OVERLAP_LIMIT: f64 = 1.0;

/// Steps between two overlap checks: at the recommended `dt = t_c/50` a contact lasts about
/// 50 steps, so a check every 10 sees each contact about five times, and the pass over the
/// neighbour list costs a tenth of what an every-step check would (measured with `cargo
/// xtask bench fcc`, see the README's *Speed against accuracy*).
pub const OVERLAP_CHECK_INTERVAL: u64 = 10;

/// User hooks into the solve loop (MercuryDPM's virtual functions). Every method has a
/// default that does nothing, so a driver implements only what it needs.
///
/// Moving a wall at t = 0.9, the seed's example, is a few lines:
///
/// ```
/// use mercury_core::{Hooks, Simulation};
/// use glam::DVec3;
/// struct OpenBottom;
/// impl Hooks for OpenBottom {
///     fn actions_after_time_step(&mut self, sim: &mut Simulation) {
///         let (t, dt) = (sim.time(), sim.time_step());
///         if t < 0.9 && t + dt > 0.9 {
///             let zmin = sim.domain_min().z;
///             sim.walls_mut()[0].set_infinite(DVec3::NEG_Z, -zmin).unwrap();
///         }
///     }
/// }
/// ```
pub trait Hooks {
    /// Builds the scene: species, walls, particles. Called by the first `solve` only, and
    /// not when continuing from a restart file.
    fn setup_initial_conditions(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        let _ = sim;
        Ok(())
    }

    /// Called instead of `setup_initial_conditions` when continuing from a restart file.
    fn actions_on_restart(&mut self, sim: &mut Simulation) {
        let _ = sim;
    }

    /// Called once before the time loop of every `solve`.
    fn actions_before_time_loop(&mut self, sim: &mut Simulation) {
        let _ = sim;
    }

    /// Called every step after the drift, before forces are computed.
    fn actions_before_time_step(&mut self, sim: &mut Simulation) {
        let _ = sim;
    }

    /// Called every step after forces are computed, before the final half kick.
    fn actions_after_time_step(&mut self, sim: &mut Simulation) {
        let _ = sim;
    }

    /// Called at every output opportunity (start of each step and once at the end), after
    /// the output sink: write custom output here.
    fn custom_output(&mut self, sim: &Simulation) {
        let _ = sim;
    }

    /// Return false to stop the run early.
    fn continue_solve(&mut self, sim: &Simulation) -> bool {
        let _ = sim;
        true
    }

    /// Called once after the time loop.
    fn actions_after_solve(&mut self, sim: &mut Simulation) {
        let _ = sim;
    }

    /// Puts what the hooks must carry across a restart (actions still to come, counters,
    /// accumulators of averaged outputs) into sections of `state` named after the hooks
    /// (sections of others are left alone). Called whenever the output sink is about to
    /// write a restart file ([`Output::wants_hook_state`]), and by the drivers before the
    /// restart written after a fault or a signal; the sections are stored after the restart
    /// file's MercuryDPM content and read back with [`Self::restore_state`].
    fn save_state(&self, sim: &Simulation, state: &mut HookState) {
        let _ = (sim, state);
    }

    /// Reads back what [`Self::save_state`] wrote, from [`Simulation::hook_state`]: called by
    /// `solve` for a simulation read from a restart file, before
    /// [`Self::actions_on_restart`]. An error (sections that do not fit these hooks) stops
    /// the run before its first step.
    fn restore_state(&mut self, sim: &mut Simulation) -> Result<(), BoxError> {
        let _ = sim;
        Ok(())
    }
}

/// Hooks that do nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoHooks;
impl Hooks for NoHooks {}

/// When an output call happens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputEvent {
    /// Start of a time step (before the first half kick): the state is that of time `t`.
    Step,
    /// After the last step: the final state; a sink should write everything it holds.
    Final,
}

/// An output sink. The core calls it; it decides what to write and when (the file writers
/// live in `mercury-io`; the core itself performs no I/O).
pub trait Output {
    /// Called at the start of every step and once after the loop.
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError>;

    /// Whether the next [`Output::write`] with these arguments writes a restart file: the
    /// loop then asks the hooks for their state first ([`Hooks::save_state`]), so that the
    /// restart holds it. A sink that wraps others must forward this.
    fn wants_hook_state(&self, sim: &Simulation, event: OutputEvent) -> bool {
        let _ = (sim, event);
        false
    }

    /// Whether this sink may write particle orientations (the default: yes). `solve`
    /// refuses a run whose orientations are not updated
    /// ([`Simulation::set_orientation_tracking`]) with a sink that says yes. A sink that
    /// wraps others must forward this.
    fn writes_orientation(&self) -> bool {
        true
    }
}

/// An output sink that writes nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoOutput;
impl Output for NoOutput {
    fn write(&mut self, _: &Simulation, _: OutputEvent) -> Result<(), BoxError> {
        Ok(())
    }
    fn writes_orientation(&self) -> bool {
        false
    }
}

/// Several output sinks called in order (for example MercuryDPM's files and ParaView files).
pub struct Outputs<'a>(pub Vec<&'a mut dyn Output>);

impl Output for Outputs<'_> {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        for o in &mut self.0 {
            o.write(sim, event)?;
        }
        Ok(())
    }
    fn wants_hook_state(&self, sim: &Simulation, event: OutputEvent) -> bool {
        self.0.iter().any(|o| o.wants_hook_state(sim, event))
    }
    fn writes_orientation(&self) -> bool {
        self.0.iter().any(|o| o.writes_orientation())
    }
}

/// What a finished run reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// Steps taken in this call.
    pub steps: u64,
    /// Final simulated time.
    pub time: f64,
    /// Wall-clock seconds spent in the time loop.
    pub wall_seconds: f64,
    /// Particle-steps taken in this call: the sum over the steps of the particles each step
    /// integrated (a draining silo counts what was still there at each step).
    pub particle_steps: u64,
    /// [`Self::particle_steps`] per wall-clock second.
    pub particle_steps_per_second: f64,
}

impl Simulation {
    /// Runs the simulation until `t >= tmax` (MercuryDPM's `solve`), in this order:
    ///
    /// 1. [`Self::check_before_run`]: `setup_initial_conditions` on the first call
    ///    (`restore_state` and `actions_on_restart` instead for a run read from a restart
    ///    file; nothing on later calls, which continue the run), the pre-run checks,
    ///    `actions_before_time_loop`, first force computation (skipped when forces are
    ///    current, e.g. after a restart: the stored forces are exact);
    /// 2. each step: output (the state at time t), half kick and drift,
    ///    `actions_before_time_step`, forces, `actions_after_time_step`, half kick,
    ///    `t += dt`;
    /// 3. final output, `actions_after_solve`.
    pub fn solve(&mut self, hooks: &mut dyn Hooks, output: &mut dyn Output) -> Result<RunSummary, SolveError> {
        if !self.orientation_tracking && output.writes_orientation() {
            return Err(CoreError::Incomplete(
                "orientation tracking is off (set_orientation_tracking(false)) but the output writes orientations \
                 (restart, .data, ParaView or trajectory files): switch it on, or write no such file"
                    .into(),
            )
            .into());
        }
        self.check_before_run(hooks)?;
        let start = std::time::Instant::now();
        let first_step = self.nsteps;
        let first_particle_steps = self.particle_steps;
        while self.time < self.time_max && hooks.continue_solve(self) {
            self.emit(hooks, output, OutputEvent::Step)?;
            self.step(hooks)?;
            if self.nsteps.is_multiple_of(OVERLAP_CHECK_INTERVAL) {
                self.check_overlap()?;
            }
            if self.reanalyse {
                self.recheck_time_step()?;
            }
            self.handle_escapes()?;
        }
        self.analysed_radius.clear();
        let wall_seconds = start.elapsed().as_secs_f64();
        self.emit(hooks, output, OutputEvent::Final)?;
        hooks.actions_after_solve(self);
        let steps = self.nsteps - first_step;
        let particle_steps = self.particle_steps - first_particle_steps;
        Ok(RunSummary {
            steps,
            time: self.time,
            wall_seconds,
            particle_steps,
            particle_steps_per_second: if wall_seconds > 0.0 { particle_steps as f64 / wall_seconds } else { f64::NAN },
        })
    }

    /// Everything [`Self::solve`] does before its first step, and every test it makes there
    /// (`mercury check` runs exactly this): the initial conditions
    /// (`setup_initial_conditions`, or for a run read from a restart file
    /// [`Hooks::restore_state`] and `actions_on_restart`), `dt auto`, the settings, the
    /// time-step stability limit, a time step that advances the clock to `tmax`,
    /// `actions_before_time_loop`, particles inside the domain, the 2D plane, the first force
    /// computation and the overlap blow-up criterion on the initial contacts (particles at
    /// the same point or inside a wall). A later `solve` does not repeat the set-up.
    pub fn check_before_run(&mut self, hooks: &mut dyn Hooks) -> Result<(), SolveError> {
        if !self.initialized {
            self.time = 0.0;
            self.nsteps = 0;
            hooks.setup_initial_conditions(self).map_err(SolveError::Setup)?;
            self.compute_all_masses();
            self.initialized = true;
        } else if self.restart_hook_pending {
            self.restart_hook_pending = false;
            hooks.restore_state(self).map_err(SolveError::Setup)?;
            hooks.actions_on_restart(self);
        }
        self.prepare_time_step()?;
        self.check_settings()?;
        self.check_stability()?;
        self.analysed_radius = self.analysed_radii();
        self.reanalyse = false;
        self.run_notes.push(self.model_summary());
        self.blow_up_travel = {
            let (rmin, _) = self.radius_range();
            if rmin.is_finite() { rmin } else { f64::INFINITY }
        };
        if self.time < self.time_max && self.time_max + self.dt <= self.time_max {
            // t += dt would stop advancing before tmax: the loop would never end.
            return Err(CoreError::OutOfRange {
                field: "time step".into(),
                value: format!("{} at tmax = {}", mercury_fmt::exact(self.dt), mercury_fmt::exact(self.time_max)),
                expected: "a step large enough to advance the time up to tmax".into(),
            }
            .into());
        }
        hooks.actions_before_time_loop(self);
        self.check_inside_domain()?;
        self.check_planar()?;
        self.rotation_active = self.rotation_needed();
        self.any_fixed = self.particles.fixed.iter().any(|&f| f);
        self.rotation_dirty = false;
        if !self.forces_valid {
            self.compute_forces();
            // The overlap criterion of the loop, on the initial contacts: a scene that would
            // stop at its first check is refused before it starts (as bad input).
            if let Err(SolveError::BlowUp { cause, .. }) = self.check_overlap() {
                return Err(CoreError::InitialOverlap(cause).into());
            }
        }
        Ok(())
    }

    fn emit(&mut self, hooks: &mut dyn Hooks, output: &mut dyn Output, event: OutputEvent) -> Result<(), SolveError> {
        if output.wants_hook_state(self, event) {
            let mut state = std::mem::take(&mut self.hook_state);
            hooks.save_state(self, &mut state);
            self.hook_state = state;
        }
        output.write(self, event).map_err(|source| SolveError::Output { time: self.time, source })?;
        hooks.custom_output(self);
        Ok(())
    }

    /// Applies `dt auto` and records the time-step notes of this run.
    fn prepare_time_step(&mut self) -> Result<(), CoreError> {
        self.run_notes.clear();
        let a = self.time_step_analysis();
        if self.dt_auto {
            let (Some(dt), Some(p)) = (a.recommended(), a.shortest()) else {
                return Err(CoreError::Incomplete(
                    "dt auto needs a species pair with a contact time (particles with a species, and an impact \
                     speed for Hertz)"
                        .into(),
                ));
            };
            self.dt = dt;
            self.run_notes.push(format!(
                "dt auto: dt = {} (t_c/{} of {}, {} contact, t_c = {})",
                Num(dt),
                crate::timestep::AUTO_STEPS_PER_CONTACT,
                p.pair,
                p.law,
                Num(p.contact_time)
            ));
        }
        let a = crate::timestep::TimeStepAnalysis { dt: self.dt, ..a };
        self.run_notes.extend(a.warnings());
        Ok(())
    }

    /// The time-step analysis again, after a hook added particles smaller than any the
    /// analysis at the start saw (an insertion boundary): new warnings go to the run notes
    /// and [`Simulation::take_late_notes`]; a time step now above the stability limit stops
    /// the run with the same `TimeStepTooLarge`, naming the time.
    fn recheck_time_step(&mut self) -> Result<(), SolveError> {
        self.reanalyse = false;
        self.analysed_radius = self.analysed_radii();
        let a = self.time_step_analysis();
        for w in a.warnings() {
            if !self.run_notes.contains(&w) {
                self.late_notes.push(format!("at t = {}, after inserting smaller particles: {w}", Num(self.time)));
                self.run_notes.push(w);
            }
        }
        self.check_stability().map_err(|e| match e {
            CoreError::TimeStepTooLarge { dt, limit, pair, detail } => CoreError::TimeStepTooLarge {
                dt,
                limit,
                pair,
                detail: format!(
                    "{detail}; particles inserted at t = {}, smaller than any the analysis at the start saw \
                     (Simulation::expect_particles declares them before the run)",
                    Num(self.time)
                ),
            },
            e => e,
        })?;
        Ok(())
    }

    /// Refuses a time step above the stability limit of the stiffest pair.
    fn check_stability(&self) -> Result<(), CoreError> {
        if !self.stability_check {
            return Ok(());
        }
        let a = self.time_step_analysis();
        match a.stiffest() {
            Some(p) if self.dt > p.limit => Err(CoreError::TimeStepTooLarge {
                dt: self.dt,
                limit: p.limit,
                pair: p.pair.clone(),
                detail: format!(
                    "{}, set by the {}; dt is {} times the limit (safety factor {} included)",
                    self.integrator.option_name(),
                    p.binding,
                    Num(self.dt / p.limit),
                    crate::integrate::STABILITY_SAFETY
                ),
            }),
            _ => Ok(()),
        }
    }

    /// Blow-up detection on the maxima the drift pass just measured: a non-finite velocity
    /// or position, or a particle that moved more than the smallest radius in one step (it
    /// can pass through a contact; forces then explode).
    fn check_blow_up(&self) -> Result<(), SolveError> {
        let Some(p) = &self.prepared else { return Ok(()) };
        let dt = self.dt.abs();
        let non_finite = p.non_finite;
        if non_finite.is_none() && p.vmax * dt <= self.blow_up_travel {
            return Ok(());
        }
        let hint = self.blow_up_hint(false);
        let (particles, what) = match non_finite {
            Some(i) => (vec![i], format!("particle {i} has a non-finite velocity or position")),
            None => {
                let v = &self.contact_velocity;
                let mut fast: Vec<usize> = (0..v.len()).filter(|&i| v[i].length() * dt > self.blow_up_travel).collect();
                fast.sort_by(|&a, &b| v[b].length_squared().total_cmp(&v[a].length_squared()));
                fast.truncate(10);
                let what = format!(
                    "speed {} moves a particle {} per step, more than the smallest radius {}",
                    Num(p.vmax),
                    Num(p.vmax * dt),
                    Num(self.blow_up_travel)
                );
                (fast, what)
            }
        };
        Err(SolveError::BlowUp { time: self.time, step: self.nsteps, particles, cause: format!("{what}; {hint}") })
    }

    /// The likely cause of a blow-up: the stiffest pair's `dt/t_c` against its limit. With
    /// `overlap` (the overlap criterion fired) a time step within the isolated pair's limit
    /// points at particles in several contacts at once (above the dense-packing ratio) or
    /// else at a law too soft for the impact speed.
    fn blow_up_hint(&self, overlap: bool) -> String {
        let dense = crate::timestep::DENSE_PACKING_RATIO;
        match self.time_step_analysis().stiffest() {
            Some(s) if overlap && self.dt <= s.limit && self.dt > dense * s.stiffness_time => format!(
                "likely cause: time step too large for particles in several contacts at once ({}, {} contact: \
                 dt = {} t_c; dense packings become unstable near {dense} t_c, an isolated pair at {} t_c)",
                s.pair,
                s.law,
                sig(self.dt / s.stiffness_time, 3),
                sig(s.limit / s.stiffness_time, 3)
            ),
            Some(s) if overlap && self.dt <= s.limit => format!(
                "likely cause: a contact law too soft for the impact speed {} (or particles placed overlapping); \
                 the time step is within the stability limit of the stiffest pair ({}, {} contact: dt = {} t_c, \
                 limit {} t_c)",
                Num(self.impact_speed()),
                s.pair,
                s.law,
                sig(self.dt / s.stiffness_time, 3),
                sig(s.limit / s.stiffness_time, 3)
            ),
            Some(s) => format!(
                "likely cause: time step too large for the stiffest pair ({}, {} contact: dt = {} t_c, limit {} t_c)",
                s.pair,
                s.law,
                sig(self.dt / s.stiffness_time, 3),
                sig(s.limit / s.stiffness_time, 3)
            ),
            None => "likely cause: time step too large or an unbounded force".into(),
        }
    }

    /// The largest overlap of the contacts of the last force computation, evaluated at the
    /// current positions, as a fraction of the smaller radius of the pair (of the particle's
    /// radius for a wall contact): `(fraction, particle index, partner)`, or `None` when
    /// nothing overlaps. One pass over the neighbour list (every entry: no branch on the
    /// contact flag) and the wall contacts; the run's overlap blow-up criterion
    /// ([`Simulation::set_overlap_limit`]) calls it every [`OVERLAP_CHECK_INTERVAL`] steps.
    pub fn largest_overlap(&self) -> Option<(f64, usize, crate::Partner)> {
        let p = &self.particles;
        let n = p.len();
        let mut worst: Option<(f64, usize, crate::Partner)> = None;
        if self.list.valid {
            let l = &self.list;
            let (mut best, mut at) = (0.0f64, usize::MAX);
            for k in 0..l.len() {
                let (i, j) = (l.i[k] as usize, l.j[k] as usize);
                if i >= n || j >= n {
                    continue;
                }
                let d = p.position[i] - (p.position[j] + self.periodicity.shift(l.image[k]));
                let (ri, rj) = (p.radius[i], p.radius[j]);
                // Overlap over the smaller radius, compared without a square root or a
                // division: f > best  <=>  (ri + rj - best m)^2 > |d|^2 (ri + rj - best m >= 0
                // while best <= 2: the pair's centres are at most ri + rj apart then).
                let m = ri.min(rj);
                let reach = ri + rj - best * m;
                if reach > 0.0 && d.length_squared() < reach * reach {
                    best = (ri + rj - d.length()) / m;
                    at = k;
                }
            }
            if at != usize::MAX && best > 0.0 {
                worst = Some((best, l.i[at] as usize, crate::Partner::Particle(l.j[at])));
            }
        }
        for c in &self.wall_states {
            let (i, w) = (c.particle as usize, c.wall as usize);
            let (Some(&x), Some(wall)) = (p.position.get(i), self.walls.get(w)) else { continue };
            if let Some(wc) = wall.contact_matching(x, p.radius[i], c.normal) {
                let f = (p.radius[i] - wc.distance) / p.radius[i];
                if f > worst.map_or(0.0, |w| w.0) {
                    worst = Some((f, i, crate::Partner::Wall(c.wall)));
                }
            }
        }
        worst
    }

    /// The overlap blow-up criterion ([`Simulation::set_overlap_limit`]).
    fn check_overlap(&self) -> Result<(), SolveError> {
        if !self.overlap_limit.is_finite() {
            return Ok(());
        }
        let Some((f, i, partner)) = self.largest_overlap() else { return Ok(()) };
        if f <= self.overlap_limit {
            return Ok(());
        }
        let p = &self.particles;
        let (particles, what) = match partner {
            crate::Partner::Particle(j) => (
                vec![i, j as usize],
                format!(
                    "particles id {} and id {} (indices {i}, {j}) overlap by {} of the smaller radius {}",
                    p.id[i],
                    p.id[j as usize],
                    sig(f, 3),
                    Num(p.radius[i].min(p.radius[j as usize]))
                ),
            ),
            crate::Partner::Wall(w) => (
                vec![i],
                format!(
                    "particle id {} (index {i}) overlaps wall {w} by {} of its radius {}",
                    p.id[i],
                    sig(f, 3),
                    Num(p.radius[i])
                ),
            ),
        };
        Err(SolveError::BlowUp {
            time: self.time,
            step: self.nsteps,
            particles,
            cause: format!(
                "{what}, above the overlap limit {} (soft-sphere overlaps stay near 0.01); {}",
                self.overlap_limit,
                self.blow_up_hint(true)
            ),
        })
    }

    /// One time step without output.
    fn step(&mut self, hooks: &mut dyn Hooks) -> Result<(), SolveError> {
        if self.integrator == Integrator::ForestRuth {
            return self.forest_ruth_step(hooks);
        }
        self.integrate_before_force();
        self.check_blow_up()?;
        hooks.actions_before_time_step(self);
        self.after_hook_refresh();
        self.compute_forces();
        hooks.actions_after_time_step(self);
        self.integrate_after_force();
        self.time += self.dt;
        self.nsteps += 1;
        self.particle_steps += self.particles.len() as u64;
        Ok(())
    }

    /// Refreshes the rotation flags a hook may have invalidated.
    fn after_hook_refresh(&mut self) {
        if self.rotation_dirty {
            let was = self.rotation_active;
            self.rotation_active = self.rotation_needed();
            self.any_fixed = self.particles.fixed.iter().any(|&f| f);
            self.rotation_dirty = false;
            if was != self.rotation_active {
                // The drift pass prepared for the other rotation setting.
                self.prepared = None;
            }
        }
    }

    /// One Forest-Ruth step: three velocity Verlet sub-steps (`w1 dt, w0 dt, w1 dt`). Hooks
    /// see the full time step: `actions_before_time_step` after the first drift,
    /// `actions_after_time_step` after the last force computation.
    fn forest_ruth_step(&mut self, hooks: &mut dyn Hooks) -> Result<(), SolveError> {
        let dt = self.dt;
        let weights = crate::integrate::forest_ruth_weights();
        let mut result = Ok(());
        for (s, w) in weights.into_iter().enumerate() {
            self.dt = w * dt;
            self.integrate_before_force();
            result = self.check_blow_up();
            if result.is_err() {
                break;
            }
            if s == 0 {
                self.dt = dt;
                hooks.actions_before_time_step(self);
                self.after_hook_refresh();
                self.dt = w * dt;
            }
            self.compute_forces();
            if s == 2 {
                self.dt = dt;
                hooks.actions_after_time_step(self);
                self.dt = w * dt;
            }
            self.integrate_after_force();
        }
        self.dt = dt;
        result?;
        self.time += self.dt;
        self.nsteps += 1;
        self.particle_steps += self.particles.len() as u64;
        Ok(())
    }
}
