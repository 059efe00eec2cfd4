//! Splitting a search into tasks, run serially or on the rayon pool.
//!
//! The output never depends on the split: every pair is emitted by exactly one task, and the
//! pair sorter puts the union into the unique `(i, j)` order, so 1 or many threads give the
//! same list.

use rayon::prelude::*;

use crate::grid::{Emitter, Grid, pad};
use crate::sort::PairSorter;

/// Below this many particles the search stays on the calling thread.
pub(crate) const PARALLEL_MIN_PARTICLES: usize = 16_384;

/// One piece of work.
#[derive(Debug, Clone, Copy)]
enum Task {
    /// Self search of grid `g`, work units `u0..u1`, stencil reach `reach`.
    SelfPart { g: usize, u0: usize, u1: usize, reach: i64 },
    /// Particles `b0..b1` of grid `q` query grid `t`.
    Query { q: usize, t: usize, b0: usize, b1: usize },
}

/// Task list, per-task emitters and the pair sorter, reused between calls.
#[derive(Debug, Clone, Default)]
pub(crate) struct Executor {
    tasks: Vec<Task>,
    emitters: Vec<Emitter>,
    sorter: PairSorter,
    chunk: usize,
}

impl Executor {
    /// Starts a new search over `n` particles; decides whether to split it.
    pub fn begin(&mut self, n: usize) {
        self.tasks.clear();
        let threads = rayon::current_num_threads();
        self.chunk =
            if threads > 1 && n >= PARALLEL_MIN_PARTICLES { (n / (8 * threads)).max(2048) } else { usize::MAX };
    }

    /// Plans the self search of grid `g`.
    pub fn plan_self(&mut self, g: usize, grid: &Grid, reach: i64) {
        let units = grid.work_units();
        if grid.len() == 0 {
            return;
        }
        let mut u0 = 0;
        while u0 < units {
            let start = grid.particles_before(u0);
            // Largest u1 (at least u0 + 1) with at most `chunk` particles in u0..u1.
            let (mut lo, mut hi) = (u0 + 1, units);
            if self.chunk != usize::MAX {
                while lo < hi {
                    let mid = lo + (hi - lo).div_ceil(2);
                    if grid.particles_before(mid) - start <= self.chunk { lo = mid } else { hi = mid - 1 }
                }
            } else {
                lo = units;
            }
            self.tasks.push(Task::SelfPart { g, u0, u1: lo, reach });
            u0 = lo;
        }
    }

    /// Plans the queries of the particles of grid `q` (of `nq` particles) into grid `t`.
    pub fn plan_query(&mut self, q: usize, t: usize, nq: usize) {
        let step = self.chunk.min(nq.max(1));
        let mut b0 = 0;
        while b0 < nq {
            let b1 = (b0 + step).min(nq);
            self.tasks.push(Task::Query { q, t, b0, b1 });
            b0 = b1;
        }
    }

    /// Runs the planned tasks and writes the sorted pairs into `out`.
    pub fn finish(&mut self, grids: &[Grid], n: usize, margin: f64, scale: f64, out: &mut Vec<[u32; 2]>) {
        if self.emitters.len() < self.tasks.len() {
            self.emitters.resize_with(self.tasks.len(), Emitter::default);
        }
        let emitters = &mut self.emitters[..self.tasks.len()];
        let run = |task: &Task, e: &mut Emitter| {
            e.reset();
            match *task {
                Task::SelfPart { g, u0, u1, reach } => grids[g].self_pairs_part(u0, u1, margin, reach, e),
                Task::Query { q, t, b0, b1 } => {
                    let (gq, gt) = (&grids[q], &grids[t]);
                    let r_t = gt.r_max + margin;
                    for (b, &id) in gq.bodies[b0..b1].iter().zip(&gq.ids[b0..b1]) {
                        gt.query(b, id, pad(b.r + r_t, scale), margin, scale, e);
                    }
                }
            }
        };
        if self.chunk == usize::MAX {
            self.tasks.iter().zip(emitters.iter_mut()).for_each(|(t, e)| run(t, e));
        } else {
            self.tasks.par_iter().zip(emitters.par_iter_mut()).for_each(|(t, e)| run(t, e));
        }
        self.sorter.sort_into(n, &self.emitters[..self.tasks.len()], out);
    }
}
