//! A progress bar on stderr for long runs: an [`Output`] wrapper around the run's sink.
//!
//! The bar shows simulated time, percentage, ETA and particle-steps per second. It is drawn
//! at most about ten times per second; the clock is read only every `stride` steps, with the
//! stride adapted so that it is read roughly every 10 ms, so the step loop pays one integer
//! comparison per step. It is hidden (and costs nothing more) when stderr is not a terminal
//! or the user asked for quiet.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mercury::{BoxError, Output, OutputEvent, Simulation};

/// Bar positions from start to end time.
const TICKS: u64 = 10_000;
/// Least time between two draws.
const DRAW_EVERY: Duration = Duration::from_millis(100);
/// Aimed-for time between two reads of the clock.
const CHECK_EVERY: Duration = Duration::from_millis(10);

/// When to read the clock: every `stride` steps, the stride doubling while reads come too
/// often and halving while they come too rarely.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Throttle {
    /// Steps between two reads of the clock.
    pub stride: u64,
    /// Step of the next read.
    pub next: u64,
}

impl Throttle {
    fn new() -> Self {
        Self { stride: 1, next: 0 }
    }

    /// Whether step `n` reads the clock.
    #[inline]
    fn due(&self, n: u64) -> bool {
        n >= self.next
    }

    /// After a read at step `n`, `since` after the previous one.
    fn adapt(&mut self, n: u64, since: Duration) {
        if since < CHECK_EVERY / 2 {
            self.stride = self.stride.saturating_mul(2);
        } else if since > CHECK_EVERY * 2 && self.stride > 1 {
            self.stride /= 2;
        }
        self.next = n.saturating_add(self.stride);
    }
}

/// Wraps the run's output sink and draws a progress bar.
pub(crate) struct Progress<'a> {
    inner: &'a mut dyn Output,
    bar: ProgressBar,
    /// `bar.is_hidden()` when the run started (it takes a lock: asked once, not every step).
    hidden: bool,
    t_start: f64,
    t_end: f64,
    started: Instant,
    /// Particle-steps taken when the bar started.
    first_particle_steps: Option<u64>,
    throttle: Throttle,
    last_check: Instant,
    last_draw: Option<Instant>,
}

impl<'a> Progress<'a> {
    /// A bar for a run from the simulation's current time to its `time_max`; hidden when
    /// `quiet` or when stderr is not a terminal.
    pub(crate) fn new(inner: &'a mut dyn Output, sim: &Simulation, quiet: bool) -> Self {
        let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let bar = ProgressBar::with_draw_target(Some(TICKS), target);
        let style = ProgressStyle::with_template("{msg} [{wide_bar:.cyan/blue}] {percent:>3}% ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        let now = Instant::now();
        Self {
            inner,
            hidden: bar.is_hidden(),
            bar,
            t_start: sim.time(),
            t_end: sim.time_max(),
            started: now,
            first_particle_steps: None,
            throttle: Throttle::new(),
            last_check: now,
            last_draw: None,
        }
    }

    fn draw(&mut self, sim: &Simulation, now: Instant) {
        let span = self.t_end - self.t_start;
        let fraction = if span > 0.0 { ((sim.time() - self.t_start) / span).clamp(0.0, 1.0) } else { 1.0 };
        // Particles stepped, step by step (a draining silo counts what was there at each step).
        let ps0 = self.first_particle_steps.unwrap_or(sim.particle_steps());
        let secs = now.duration_since(self.started).as_secs_f64();
        let rate = if secs > 0.0 { (sim.particle_steps() - ps0) as f64 / secs } else { 0.0 };
        self.bar.set_message(format!(
            "t = {} / {}, {} particle-steps/s",
            mercury::fmt::sig(sim.time(), 5),
            mercury::fmt::num(self.t_end),
            mercury::fmt::sig(rate, 3)
        ));
        self.bar.set_position((fraction * TICKS as f64) as u64);
        self.last_draw = Some(now);
    }
}

impl Output for Progress<'_> {
    fn wants_hook_state(&self, sim: &Simulation, event: OutputEvent) -> bool {
        self.inner.wants_hook_state(sim, event)
    }
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        self.inner.write(sim, event)?;
        if self.hidden {
            return Ok(());
        }
        let n = sim.steps();
        if self.first_particle_steps.is_none() {
            self.first_particle_steps = Some(sim.particle_steps());
            self.started = Instant::now();
        }
        if event == OutputEvent::Final {
            self.bar.finish_and_clear();
            return Ok(());
        }
        if !self.throttle.due(n) {
            return Ok(());
        }
        let now = Instant::now();
        self.throttle.adapt(n, now.duration_since(self.last_check));
        self.last_check = now;
        if self.last_draw.is_none_or(|t| now.duration_since(t) >= DRAW_EVERY) {
            self.draw(sim, now);
        }
        Ok(())
    }
}

/// Progress of a long set-up (particle fills of a scene file) on stderr: after a second, a
/// bar (a terminal) or a line every 10 s (a log file), naming the fill and the particles
/// placed. Nothing with `quiet` or for set-ups shorter than a second.
pub(crate) struct SetupProgress {
    quiet: bool,
    tty: bool,
    started: Instant,
    last_line: Option<Instant>,
    bar: Option<ProgressBar>,
}

impl SetupProgress {
    /// Starts the clock.
    pub(crate) fn new(quiet: bool) -> Self {
        use std::io::IsTerminal as _;
        Self { quiet, tty: std::io::stderr().is_terminal(), started: Instant::now(), last_line: None, bar: None }
    }

    /// `done` of `total` particles of the fill `what` are placed.
    pub(crate) fn update(&mut self, what: &str, done: u64, total: u64) {
        let now = Instant::now();
        if self.quiet || now.duration_since(self.started) < Duration::from_secs(1) {
            return;
        }
        if self.tty {
            let bar = self.bar.get_or_insert_with(|| {
                let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
                let style =
                    ProgressStyle::with_template("setting up {msg} [{wide_bar:.cyan/blue}] {pos}/{len} ETA {eta}")
                        .unwrap_or_else(|_| ProgressStyle::default_bar())
                        .progress_chars("=> ");
                bar.set_style(style);
                bar
            });
            bar.set_length(total);
            bar.set_message(what.to_string());
            bar.set_position(done);
            if done >= total {
                bar.finish_and_clear();
                self.bar = None;
            }
        } else if self.last_line.is_none_or(|t| now.duration_since(t) >= Duration::from_secs(10)) || done >= total {
            if self.last_line.is_none() && done >= total {
                return;
            }
            let pct = if total > 0 { 100.0 * done as f64 / total as f64 } else { 100.0 };
            eprintln!(
                "setting up {what}: {done} of {total} particles placed ({pct:.0} %, {:.0} s)",
                now.duration_since(self.started).as_secs_f64()
            );
            self.last_line = Some(now);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_is_read_about_every_10_ms_whatever_the_step_cost() {
        // Steps of 100 ns: the stride grows until a read spans at least 5 ms.
        let mut th = Throttle::new();
        let step = Duration::from_nanos(100);
        let mut n = 0;
        let mut reads = 0;
        for _ in 0..200 {
            let stride = th.stride;
            n += stride;
            th.adapt(n, step * stride as u32);
            reads += 1;
        }
        let span = step * th.stride as u32;
        assert!(span >= CHECK_EVERY / 2 && span <= CHECK_EVERY * 4, "stride {} -> {span:?}", th.stride);
        assert_eq!(th.next, n + th.stride);
        assert_eq!(reads, 200);
        // Slow steps (50 ms): every step reads the clock.
        let mut th = Throttle { stride: 64, next: 0 };
        for k in 0..10 {
            th.adapt(k, Duration::from_millis(50) * th.stride as u32);
        }
        assert_eq!(th.stride, 1);
        assert!(th.due(th.next) && !th.due(th.next - 1));
    }

    #[test]
    fn a_quiet_bar_is_hidden_and_passes_everything_on() {
        struct Count(usize);
        impl Output for Count {
            fn write(&mut self, _: &Simulation, _: OutputEvent) -> Result<(), BoxError> {
                self.0 += 1;
                Ok(())
            }
        }
        let sim = Simulation::new("x");
        let mut inner = Count(0);
        let mut p = Progress::new(&mut inner, &sim, true);
        assert!(p.bar.is_hidden());
        p.write(&sim, OutputEvent::Step).unwrap();
        p.write(&sim, OutputEvent::Final).unwrap();
        drop(p);
        assert_eq!(inner.0, 2);
    }
}
