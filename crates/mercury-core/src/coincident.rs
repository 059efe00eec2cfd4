//! Coincident wall contacts: two walls that touch a particle at the same point with the same
//! normal (two surfaces in one plane, such as a lid in the plane of a plate, or two walls
//! sharing a face or an edge) are one surface touched twice. Counting both would double the
//! normal stiffness and force there, so the wall pass keeps one contact per such group: the
//! first in wall order (the lowest index), whose law and history it uses.
//!
//! MercuryDPM merges contacts only within a wall *group* (`groupId > 0`, the triangles of a
//! mesh: `BaseWall::getInteractionWith` with `MERCURYDPM_TRIANGLE_WALL_CORRECTION` keeps the
//! deepest of a particle's contacts with the group unless both are face contacts); two
//! `InfiniteWall`s (group 0) in one plane each push, so it doubles the force. mercury has no
//! wall groups: it merges only contacts that coincide (normals and distances equal within
//! [`COINCIDENT_TOLERANCE`]), which is exact for any walls (the merged contacts would give
//! the same force) and never merges two distinct surfaces (a concave corner has two
//! normals). Among coinciding contacts the depths differ by rounding only, so the lowest
//! index is kept rather than the deepest: the choice cannot flip from step to step and reset
//! the kept contact's history.
//!
//! The pass is serial and in wall order, so the choice is the same for any thread count.
//! In the common case (no particle touches two walls) it costs a comparison loop over an
//! empty list per contact.

use glam::DVec3;

/// Two contacts of one particle coincide when their unit normals differ by at most this (in
/// length) and their distances by at most this times the particle's radius: rounding of the
/// same plane computed two ways is ~1e-16, a real offset between two surfaces that small
/// would change the overlap by 1e-9 r (soft-sphere overlaps are 1e-3 to 1e-2 r).
pub const COINCIDENT_TOLERANCE: f64 = 1e-9;

/// The wall contacts the pass has kept for the particle it is processing, and the
/// coincidences found in the pass (one scratch value, so the hot loop carries one pointer).
#[derive(Debug, Clone, Default)]
pub(crate) struct SeenContacts {
    /// `(wall, unit normal into the wall, distance)`.
    kept: Vec<(u32, DVec3, f64)>,
    /// Contacts skipped because they coincide with one kept: `(kept wall, skipped wall,
    /// particle index)`.
    found: Vec<(u32, u32, usize)>,
}

impl SeenContacts {
    /// Starts a new particle.
    #[inline]
    pub(crate) fn clear(&mut self) {
        self.kept.clear();
    }

    /// Whether the contact of particle `i` with `wall` coincides with one already kept (then
    /// recorded in the coincidences found); otherwise keeps it.
    #[inline]
    pub(crate) fn coincides(&mut self, wall: u32, normal: DVec3, distance: f64, radius: f64, i: usize) -> bool {
        if !self.kept.is_empty()
            && let Some(kept) = self.coincident_with(normal, distance, radius)
        {
            self.found.push((kept, wall, i));
            return true;
        }
        self.kept.push((wall, normal, distance));
        false
    }

    /// The kept contact (its wall) that `(normal, distance)` coincides with.
    #[cold]
    #[inline(never)]
    fn coincident_with(&self, normal: DVec3, distance: f64, radius: f64) -> Option<u32> {
        let tol_d = COINCIDENT_TOLERANCE * radius;
        const TOL_N2: f64 = COINCIDENT_TOLERANCE * COINCIDENT_TOLERANCE;
        self.kept
            .iter()
            .find(|&&(_, n, d)| (d - distance).abs() <= tol_d && (n - normal).length_squared() <= TOL_N2)
            .map(|&(w, _, _)| w)
    }

    /// Whether the pass found a coincidence.
    #[inline]
    pub(crate) fn found_any(&self) -> bool {
        !self.found.is_empty()
    }
}

/// Which of the stored states of one particle and one wall (`old`, in the order they were
/// made) each of the wall's new contacts (`found`) continues: one old and one new always
/// match, so a particle crossing from one triangle of a mesh to the next, or over an edge,
/// keeps its friction history; otherwise old states and new contacts are paired closest
/// normals first (a particle on a floor that slides into a corner keeps the floor's history on
/// the floor's contact, and the side face starts fresh). At most
/// [`MAX_MATCHED`] contacts of one particle and wall are matched; more start fresh.
#[inline]
pub(crate) fn match_histories(old: &[crate::neighbors::WallState], found: &[mercury_geometry::WallContact]) -> Matched {
    let mut out = Matched::default();
    let n = found.len().min(MAX_MATCHED);
    out.len = n as u8;
    match (old.len(), n) {
        (0, _) | (_, 0) => {}
        (1, 1) => out.slot[0] = Some(0),
        _ => {
            // Greedy by closeness: the closest (old, new) pair of normals first, then the
            // closest of the rest, ... (ties to the lower indices: a fixed order).
            let n_old = old.len().min(MAX_MATCHED);
            let mut old_used = [false; MAX_MATCHED];
            for _ in 0..n_old.min(n) {
                let mut best: Option<(f64, usize, usize)> = None;
                for (o, s) in old.iter().enumerate().take(n_old) {
                    if old_used[o] {
                        continue;
                    }
                    for (j, c) in found.iter().enumerate().take(n) {
                        if out.slot[j].is_some() {
                            continue;
                        }
                        let d = c.normal.dot(s.normal);
                        if best.is_none_or(|(b, _, _)| d > b) {
                            best = Some((d, o, j));
                        }
                    }
                }
                let Some((_, o, j)) = best else { break };
                old_used[o] = true;
                out.slot[j] = Some(o as u8);
            }
        }
    }
    out
}

/// Contacts of one particle and one wall whose histories are matched.
pub(crate) const MAX_MATCHED: usize = 16;

/// The old state (index into the run) each new contact continues.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Matched {
    slot: [Option<u8>; MAX_MATCHED],
    len: u8,
}

impl Matched {
    /// The old state of new contact `k` (`Some(None)` for a fresh one, `None` beyond the end).
    #[inline]
    pub(crate) fn get(&self, k: usize) -> Option<&Option<u8>> {
        if k < self.len as usize { self.slot.get(k) } else { None }
    }
}

impl crate::Simulation {
    /// Notes the first coincidence of each wall pair found by the pass (a warning the drivers
    /// print after the step, [`crate::Simulation::take_late_notes`]) and clears the list.
    pub(crate) fn note_coincident_walls(&mut self) {
        let found = std::mem::take(&mut self.seen_wall_contacts.found);
        for &(kept, skipped, i) in &found {
            if self.coincident_walls.contains(&(kept, skipped)) {
                continue;
            }
            self.coincident_walls.push((kept, skipped));
            let id = self.particles.id.get(i).copied().unwrap_or(u64::MAX);
            self.late_notes.push(format!(
                "warning: at t = {}, walls {kept} and {skipped} touch particle id {id} at the same point with the \
                 same normal (coincident surfaces): counted once, as wall {kept}'s contact (further coincidences of \
                 these walls are not reported)",
                mercury_fmt::Num(self.time)
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histories_follow_the_closest_normal_and_one_to_one_always_matches() {
        use mercury_geometry::WallContact;
        let state = |n: DVec3| crate::neighbors::WallState {
            particle: 0,
            wall: 0,
            normal_force: 1.0,
            tangential_force: DVec3::ZERO,
            history: Default::default(),
            normal: n,
        };
        let c = |n: DVec3| WallContact { distance: 0.4, normal: n };
        // From the floor into a corner: the floor's history stays on the floor's contact.
        let m = match_histories(&[state(DVec3::NEG_Z)], &[c(DVec3::NEG_X), c(DVec3::NEG_Z)]);
        assert_eq!((m.get(0), m.get(1), m.get(2)), (Some(&None), Some(&Some(0)), None));
        // Out of the corner onto the side face: the side's history.
        let m = match_histories(&[state(DVec3::NEG_Z), state(DVec3::NEG_X)], &[c(DVec3::NEG_X)]);
        assert_eq!(m.get(0), Some(&Some(1)));
        // Over a convex edge the normal turns a lot, but one contact keeps its history.
        let m = match_histories(&[state(DVec3::NEG_Z)], &[c(DVec3::X)]);
        assert_eq!(m.get(0), Some(&Some(0)));
        assert_eq!(match_histories(&[], &[c(DVec3::X)]).get(0), Some(&None));
    }

    #[test]
    fn only_equal_normals_and_distances_coincide() {
        let mut s = SeenContacts::default();
        assert!(!s.coincides(0, DVec3::NEG_Z, 0.499, 0.5, 7));
        // The same plane computed another way.
        assert!(s.coincides(3, DVec3::new(1e-17, 0.0, -1.0), 0.499 + 1e-16, 0.5, 7));
        // A concave corner: the other normal.
        assert!(!s.coincides(1, DVec3::X, 0.499, 0.5, 7));
        // A parallel surface 1e-6 r further: a distinct surface.
        assert!(!s.coincides(2, DVec3::NEG_Z, 0.499 + 5e-7, 0.5, 7));
        assert!(s.coincides(4, DVec3::X, 0.499, 0.5, 7));
        assert_eq!(s.found, vec![(0, 3, 7), (1, 4, 7)]);
        s.clear();
        assert!(!s.coincides(3, DVec3::NEG_Z, 0.499, 0.5, 8));
        assert!(s.found_any());
    }
}
