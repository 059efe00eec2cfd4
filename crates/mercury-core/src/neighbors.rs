//! The Verlet neighbour list: candidate pairs within a skin, rebuilt only when particles
//! have moved far enough that a contact could be missed, and the per-pair contact state
//! (forces, history) stored in flat arrays aligned with it.

use glam::DVec3;
use mercury_contact::{ContactHistory, HistoryLayout};
use mercury_hgrid::BroadPhase;

use crate::periodic::{NO_IMAGE, Periodicity, decode_image, encode_image, negate_image};

/// Sort key of a pair: `(i, j, image)` with `i < j`.
pub(crate) type PairKey = (u32, u32, u8);

/// A candidate pair list, sorted by `(i, j, image)`, with row (by `i`) and column (by `j`)
/// indices, and the state of every entry.
#[derive(Debug, Default, Clone)]
pub(crate) struct PairList {
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    pub image: Vec<u8>,
    /// Entries `row_start[p]..row_start[p+1]` have `i == p`.
    pub row_start: Vec<u32>,
    /// `col_idx[col_start[p]..col_start[p+1]]` are the entries with `j == p`, ascending.
    pub col_start: Vec<u32>,
    pub col_idx: Vec<u32>,
    /// Positions at the last build (moved with their particle when it wraps).
    pub ref_pos: Vec<DVec3>,
    /// Extra distance beyond touching the list was built with.
    pub margin: f64,
    pub valid: bool,
    // Per-entry state of the last force computation.
    /// Whether the entry exerted a force (or overlapped) in the last force computation.
    pub active: Vec<bool>,
    pub normal_force: Vec<f64>,
    pub tangential_force: Vec<DVec3>,
    pub history: HistoryStore,
    /// Per-entry force and torques (only filled by the parallel kernel).
    pub slot_force: Vec<DVec3>,
    pub slot_torque_i: Vec<DVec3>,
    pub slot_torque_j: Vec<DVec3>,
}

/// The state of one active contact, used to carry it across rebuilds, removals and restarts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CarriedContact {
    pub key: PairKey,
    pub normal_force: f64,
    pub tangential_force: DVec3,
    pub history: ContactHistory,
}

/// The history of the same contact seen from the other particle.
pub(crate) fn reverse_history(h: &ContactHistory) -> ContactHistory {
    h.reversed()
}

impl PairList {
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// Active contacts with their state, sorted by key.
    pub fn carried(&self) -> Vec<CarriedContact> {
        let mut out: Vec<CarriedContact> = (0..self.len())
            .filter(|&k| self.active[k])
            .map(|k| CarriedContact {
                key: (self.i[k], self.j[k], self.image[k]),
                normal_force: self.normal_force[k],
                tangential_force: self.tangential_force.get(k).copied().unwrap_or(DVec3::ZERO),
                history: self.history.load(k),
            })
            .collect();
        out.sort_by_key(|c| c.key);
        out
    }

    /// Builds the list for the given particles: every pair (including periodic images)
    /// closer than `r_i + r_j + margin`, then carries over the state of `carried` contacts
    /// with equal keys (`carried` must be sorted by key).
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        pos: &[DVec3],
        radius: &[f64],
        margin: f64,
        periodicity: &Periodicity,
        broad_phase: &mut dyn BroadPhase,
        scratch: &mut BuildScratch,
        carried: &[CarriedContact],
        history: HistoryLayout,
        keep_tangential: bool,
    ) {
        let n = pos.len();
        scratch.pos.clear();
        scratch.radius.clear();
        scratch.owner.clear();
        scratch.code.clear();
        scratch.pos.extend_from_slice(pos);
        scratch.radius.extend_from_slice(radius);
        if periodicity.any() && n > 0 {
            let rmax = radius.iter().fold(0.0f64, |a, &b| a.max(b));
            let reach = 2.0 * rmax + margin;
            let (lo, hi) = (periodicity.min - DVec3::splat(reach), periodicity.max + DVec3::splat(reach));
            let axes = |a: usize| if periodicity.periodic[a] { -1i8..=1 } else { 0i8..=0 };
            for p in 0..n {
                for sx in axes(0) {
                    for sy in axes(1) {
                        for sz in axes(2) {
                            let code = encode_image([sx, sy, sz]);
                            if code == NO_IMAGE {
                                continue;
                            }
                            let x = pos[p] + periodicity.shift(code);
                            if x.cmpge(lo).all() && x.cmplt(hi).all() {
                                scratch.pos.push(x);
                                scratch.radius.push(radius[p]);
                                scratch.owner.push(p as u32);
                                scratch.code.push(code);
                            }
                        }
                    }
                }
            }
        }
        broad_phase.find_pairs(&scratch.pos, &scratch.radius, margin, &mut scratch.pairs);
        let nu = n as u32;
        let mut keys: Vec<PairKey> = Vec::with_capacity(scratch.pairs.len());
        for &[a, b] in &scratch.pairs {
            if b < nu {
                keys.push((a, b, NO_IMAGE));
            } else if a < nu {
                let g = (b - nu) as usize;
                let (o, c) = (scratch.owner[g], scratch.code[g]);
                if o == a {
                    continue; // a particle touching its own image: box too small, ignored
                }
                keys.push(if a < o { (a, o, c) } else { (o, a, negate_image(c)) });
            }
        }
        keys.sort_unstable();
        keys.dedup();

        let m = keys.len();
        self.i.clear();
        self.j.clear();
        self.image.clear();
        self.i.extend(keys.iter().map(|k| k.0));
        self.j.extend(keys.iter().map(|k| k.1));
        self.image.extend(keys.iter().map(|k| k.2));
        self.row_start.clear();
        self.row_start.resize(n + 1, 0);
        self.col_start.clear();
        self.col_start.resize(n + 1, 0);
        for k in 0..m {
            self.row_start[self.i[k] as usize + 1] += 1;
            self.col_start[self.j[k] as usize + 1] += 1;
        }
        for p in 0..n {
            self.row_start[p + 1] += self.row_start[p];
            self.col_start[p + 1] += self.col_start[p];
        }
        self.col_idx.clear();
        self.col_idx.resize(m, 0);
        let mut fill: Vec<u32> = self.col_start[..n].to_vec();
        for k in 0..m {
            let j = self.j[k] as usize;
            self.col_idx[fill[j] as usize] = k as u32;
            fill[j] += 1;
        }

        self.active.clear();
        self.active.resize(m, false);
        self.normal_force.clear();
        self.normal_force.resize(m, 0.0);
        self.tangential_force.clear();
        if keep_tangential {
            self.tangential_force.resize(m, DVec3::ZERO);
        }
        self.history.reset(m, history);
        // Carry state over (both sorted by key).
        let mut c = 0;
        for (k, key) in keys.iter().enumerate() {
            while c < carried.len() && carried[c].key < *key {
                c += 1;
            }
            if c < carried.len() && carried[c].key == *key {
                self.active[k] = true;
                self.normal_force[k] = carried[c].normal_force;
                if keep_tangential {
                    self.tangential_force[k] = carried[c].tangential_force;
                }
                self.history.store(k, &carried[c].history);
            }
        }
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(pos);
        self.margin = margin;
        self.valid = true;
    }

    /// Largest displacement of a particle since the last build.
    pub fn max_displacement(&self, pos: &[DVec3]) -> f64 {
        pos.iter().zip(&self.ref_pos).fold(0.0f64, |m, (a, b)| m.max(a.distance_squared(*b))).sqrt()
    }

    /// Updates the image codes of particle `p`'s pairs after it was wrapped by `w` (its
    /// position moved by `-shift(w)`). Marks the list invalid if a code leaves {-1, 0, 1}.
    pub fn on_wrap(&mut self, p: usize, w: [i8; 3], shift: DVec3) {
        if let Some(r) = self.ref_pos.get_mut(p) {
            *r -= shift;
        }
        if self.row_start.len() <= p + 1 {
            return;
        }
        let apply = |code: &mut u8, sign: i8, valid: &mut bool| {
            let s = decode_image(*code);
            let t = [s[0] + sign * w[0], s[1] + sign * w[1], s[2] + sign * w[2]];
            if t.iter().any(|&x| !(-1..=1).contains(&x)) {
                *valid = false;
            } else {
                *code = encode_image(t);
            }
        };
        for k in self.row_start[p] as usize..self.row_start[p + 1] as usize {
            apply(&mut self.image[k], -1, &mut self.valid);
        }
        for idx in self.col_start[p] as usize..self.col_start[p + 1] as usize {
            let k = self.col_idx[idx] as usize;
            apply(&mut self.image[k], 1, &mut self.valid);
        }
    }

    /// Updates codes after the Lees-Edwards offset changed by `-sign` box lengths (reduced
    /// into `[0, Lx)`): `sx += sign sy` keeps every image where it was.
    pub fn on_lees_edwards_wrap(&mut self, sign: i8) {
        for code in &mut self.image {
            let s = decode_image(*code);
            if s[1] != 0 {
                let sx = s[0] + sign * s[1];
                if (-1..=1).contains(&sx) {
                    *code = encode_image([sx, s[1], s[2]]);
                } else {
                    self.valid = false;
                }
            }
        }
    }
}

/// Buffers reused between builds.
#[derive(Debug, Default, Clone)]
pub(crate) struct BuildScratch {
    pos: Vec<DVec3>,
    radius: Vec<f64>,
    owner: Vec<u32>,
    code: Vec<u8>,
    pairs: Vec<[u32; 2]>,
}

/// A particle-wall contact's state, carried from step to step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WallState {
    pub particle: u32,
    pub wall: u32,
    pub normal_force: f64,
    pub tangential_force: DVec3,
    pub history: ContactHistory,
    /// Unit normal from the particle into the wall (which of a mesh's contacts this is).
    pub normal: DVec3,
}

/// Contact history in flat arrays, one per part, aligned with the pair list; parts no law
/// keeps ([`HistoryLayout`]) stay empty.
#[derive(Debug, Default, Clone)]
pub(crate) struct HistoryStore {
    pub layout: HistoryLayout,
    pub sliding: Vec<DVec3>,
    pub rolling: Vec<DVec3>,
    pub torsion: Vec<DVec3>,
    pub max_overlap: Vec<f64>,
    pub bonded: Vec<bool>,
}

impl HistoryStore {
    pub fn reset(&mut self, m: usize, layout: HistoryLayout) {
        fn set<T: Clone + Default>(v: &mut Vec<T>, m: usize, on: bool) {
            v.clear();
            if on {
                v.resize(m, T::default());
            }
        }
        self.layout = layout;
        set(&mut self.sliding, m, layout.sliding);
        set(&mut self.rolling, m, layout.rolling);
        set(&mut self.torsion, m, layout.torsion);
        set(&mut self.max_overlap, m, layout.max_overlap);
        set(&mut self.bonded, m, layout.bonded);
    }

    #[inline(always)]
    pub fn load(&self, k: usize) -> ContactHistory {
        ContactHistory {
            sliding: self.sliding.get(k).copied().unwrap_or(DVec3::ZERO),
            rolling: self.rolling.get(k).copied().unwrap_or(DVec3::ZERO),
            torsion: self.torsion.get(k).copied().unwrap_or(DVec3::ZERO),
            max_overlap: self.max_overlap.get(k).copied().unwrap_or(0.0),
            bonded: self.bonded.get(k).copied().unwrap_or(false),
        }
    }

    #[inline(always)]
    pub fn store(&mut self, k: usize, h: &ContactHistory) {
        if let Some(s) = self.sliding.get_mut(k) {
            *s = h.sliding;
        }
        if let Some(s) = self.rolling.get_mut(k) {
            *s = h.rolling;
        }
        if let Some(s) = self.torsion.get_mut(k) {
            *s = h.torsion;
        }
        if let Some(s) = self.max_overlap.get_mut(k) {
            *s = h.max_overlap;
        }
        if let Some(s) = self.bonded.get_mut(k) {
            *s = h.bonded;
        }
    }
}
