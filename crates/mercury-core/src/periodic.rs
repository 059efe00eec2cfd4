//! Periodic boundaries (the seed's `PeriodicBoundary`) and Lees-Edwards shear.
//!
//! Contacts through a periodic boundary are contacts with a periodic *image* of a particle:
//! a pair stores an image code `s = (sx, sy, sz)`, each in {-1, 0, 1}, and its separation is
//! `x_i - (x_j + shift(s))`. Particles are wrapped back into the box when they cross a
//! periodic face, and the image codes of their pairs are updated at that moment, so the
//! codes always describe the current wrapped positions.

use glam::DVec3;

/// Lees-Edwards (sliding periodic) images: the y-images move in x with velocity
/// `velocity`; their x offset is `shift` (kept in `[0, Lx)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeesEdwards {
    /// Relative velocity (in x) of the image above (y + Ly) with respect to the box.
    pub velocity: f64,
    /// Current x offset of the image above, in `[0, Lx)`.
    pub shift: f64,
}

/// Which axes are periodic, over which interval, and whether y carries Lees-Edwards shear.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Periodicity {
    /// Periodic in x, y, z.
    pub periodic: [bool; 3],
    /// Lower corner of the periodic cell.
    pub min: DVec3,
    /// Upper corner of the periodic cell.
    pub max: DVec3,
    /// Lees-Edwards shear: y-images shifted in x (requires x and y periodic).
    pub lees_edwards: Option<LeesEdwards>,
}

/// Encodes an image `(sx, sy, sz)` with components in {-1, 0, 1} as 0..27 (13 = no shift).
#[inline(always)]
pub fn encode_image(s: [i8; 3]) -> u8 {
    ((s[0] + 1) * 9 + (s[1] + 1) * 3 + (s[2] + 1)) as u8
}

/// Decodes an image code.
#[inline(always)]
pub fn decode_image(c: u8) -> [i8; 3] {
    let c = c as i8;
    [c / 9 - 1, (c / 3) % 3 - 1, c % 3 - 1]
}

/// The image code of no shift.
pub const NO_IMAGE: u8 = 13;

/// The code of the opposite image.
#[inline(always)]
pub fn negate_image(c: u8) -> u8 {
    26 - c
}

impl Periodicity {
    /// Whether any axis is periodic.
    pub fn any(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// Box lengths.
    pub fn lengths(&self) -> DVec3 {
        self.max - self.min
    }

    /// Position shift of image code `c`.
    #[inline(always)]
    pub fn shift(&self, c: u8) -> DVec3 {
        if c == NO_IMAGE {
            return DVec3::ZERO;
        }
        let s = decode_image(c);
        let l = self.lengths();
        let mut d = DVec3::new(s[0] as f64 * l.x, s[1] as f64 * l.y, s[2] as f64 * l.z);
        if let Some(le) = &self.lees_edwards {
            d.x += s[1] as f64 * le.shift;
        }
        d
    }

    /// Velocity of image code `c` relative to the original (Lees-Edwards only).
    #[inline(always)]
    pub fn velocity_shift(&self, c: u8) -> DVec3 {
        match &self.lees_edwards {
            Some(le) if c != NO_IMAGE => DVec3::new(decode_image(c)[1] as f64 * le.velocity, 0.0, 0.0),
            _ => DVec3::ZERO,
        }
    }

    /// Wraps a position into the cell along periodic axes. Returns the wrap applied, as the
    /// number of cell lengths subtracted per axis (the new position is
    /// `x - w . L` and, with Lees-Edwards, `x - wy shift` in x), and the velocity change.
    pub fn wrap(&self, x: &mut DVec3, v: &mut DVec3) -> [i8; 3] {
        let mut w = [0i8; 3];
        let l = self.lengths();
        // y first: a Lees-Edwards crossing in y moves the particle in x too.
        if self.periodic[1] {
            if x.y >= self.max.y {
                x.y -= l.y;
                w[1] = 1;
            } else if x.y < self.min.y {
                x.y += l.y;
                w[1] = -1;
            }
            if w[1] != 0
                && let Some(le) = &self.lees_edwards
            {
                x.x -= w[1] as f64 * le.shift;
                v.x -= w[1] as f64 * le.velocity;
            }
        }
        if self.periodic[0] {
            // After a Lees-Edwards shift x may be up to one more cell away. At most three
            // cells: a particle further out (or at infinity) has moved more than a cell in
            // one step, which the blow-up check after the drift reports; an unbounded loop
            // here would never end for an infinite coordinate.
            for _ in 0..3 {
                if x.x >= self.max.x {
                    x.x -= l.x;
                    w[0] += 1;
                } else if x.x < self.min.x {
                    x.x += l.x;
                    w[0] -= 1;
                } else {
                    break;
                }
            }
        }
        if self.periodic[2] {
            if x.z >= self.max.z {
                x.z -= l.z;
                w[2] = 1;
            } else if x.z < self.min.z {
                x.z += l.z;
                w[2] = -1;
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_codes_round_trip() {
        for c in 0..27u8 {
            assert_eq!(encode_image(decode_image(c)), c);
            let s = decode_image(c);
            assert_eq!(decode_image(negate_image(c)), [-s[0], -s[1], -s[2]]);
        }
        assert_eq!(decode_image(NO_IMAGE), [0, 0, 0]);
    }

    #[test]
    fn wrap_moves_into_the_cell() {
        let p = Periodicity { periodic: [true, false, true], min: DVec3::ZERO, max: DVec3::ONE, lees_edwards: None };
        let mut x = DVec3::new(1.25, 3.0, -0.5);
        let mut v = DVec3::ONE;
        assert_eq!(p.wrap(&mut x, &mut v), [1, 0, -1]);
        assert_eq!(x, DVec3::new(0.25, 3.0, 0.5));
    }

    #[test]
    fn lees_edwards_crossing_shifts_x_and_velocity() {
        let le = LeesEdwards { velocity: 2.0, shift: 0.3 };
        let p =
            Periodicity { periodic: [true, true, false], min: DVec3::ZERO, max: DVec3::ONE, lees_edwards: Some(le) };
        let mut x = DVec3::new(0.1, 1.05, 0.0);
        let mut v = DVec3::new(1.0, 0.0, 0.0);
        let w = p.wrap(&mut x, &mut v);
        assert!((x - DVec3::new(0.8, 0.05, 0.0)).length() < 1e-12, "{x}");
        assert_eq!(w, [-1, 1, 0]);
        assert_eq!(v.x, -1.0);
        // The wrapped particle plus the shift of the wrap's image is where it was.
        let back = x + p.shift(encode_image(w));
        assert!((back - DVec3::new(0.1, 1.05, 0.0)).length() < 1e-12, "{back}");
    }
}

/// The position and velocity shift of every image code, computed once per force
/// computation (the same values [`Periodicity::shift`] and [`Periodicity::velocity_shift`]
/// return).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ImageTable {
    pub shift: [DVec3; 27],
    pub velocity: [DVec3; 27],
}

impl ImageTable {
    pub fn new(p: &Periodicity) -> Self {
        let mut t = Self { shift: [DVec3::ZERO; 27], velocity: [DVec3::ZERO; 27] };
        for c in 0..27u8 {
            t.shift[c as usize] = p.shift(c);
            t.velocity[c as usize] = p.velocity_shift(c);
        }
        t
    }
}
