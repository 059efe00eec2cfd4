//! The number types the contact laws are written over: [`Real`] is implemented by `f64` (one
//! contact: the scalar path) and by [`Lanes<W>`] (W contacts side by side: the vectorised
//! path). Every operation of [`Lanes`] is the IEEE operation of `f64` applied lane by lane
//! (`+ - * /`, `sqrt`, comparisons, selects), and no operation is fused (no FMA), so a law
//! evaluated on lanes gives, in each lane, exactly the bits it gives on `f64`: results never
//! depend on the lane width.
//!
//! Branches of a formula are written as selects ([`Real::select`] with a [`Real::Bool`]
//! mask): both sides are computed and the unused side is discarded, on `f64` as on lanes.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

use glam::DVec3;

/// A lane mask (the result of a comparison): `bool` for `f64`, one `bool` per lane for
/// [`Lanes`].
pub trait Mask:
    Copy + Debug + PartialEq + Send + Sync + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// Every lane `b`.
    fn splat(b: bool) -> Self;
    /// Lane `l`.
    fn lane(self, l: usize) -> bool;
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Whether every lane is set.
    fn all(self) -> bool;
    /// A mask from one value per lane.
    fn from_fn(f: impl FnMut(usize) -> bool) -> Self;
}

/// A number type the laws are written over (see the module documentation).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The mask type of comparisons.
    type Bool: Mask;
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// One value per lane.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `l`.
    fn lane(self, l: usize) -> f64;
    /// Square root (exactly rounded).
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self < o`, lane by lane.
    fn lt(self, o: Self) -> Self::Bool;
    /// `self <= o`.
    fn le(self, o: Self) -> Self::Bool;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Bool;
    /// `self >= o`.
    fn ge(self, o: Self) -> Self::Bool;
    /// `self == o`.
    fn eq_(self, o: Self) -> Self::Bool;
    /// `a` where `m` is set, `b` elsewhere.
    fn select(m: Self::Bool, a: Self, b: Self) -> Self;

    /// Zero.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    /// The larger of the two (`o` when they compare equal or either is NaN).
    #[inline(always)]
    fn max_(self, o: Self) -> Self {
        Self::select(self.gt(o), self, o)
    }
    /// The smaller of the two (`o` when they compare equal or either is NaN).
    #[inline(always)]
    fn min_(self, o: Self) -> Self {
        Self::select(self.lt(o), self, o)
    }
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        f(0)
    }
}

impl Real for f64 {
    type Bool = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn eq_(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
}

/// `W` f64 lanes (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const W: usize>(pub [f64; W]);

/// `W` lane flags, each all ones (set) or zero: the form vector comparisons produce and
/// blends consume, so masks never go through `bool`s inside a formula.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(transparent)]
pub struct LaneMask<const W: usize>(pub [u64; W]);

/// A lane flag from a `bool`.
#[inline(always)]
const fn flag(b: bool) -> u64 {
    if b { u64::MAX } else { 0 }
}

impl<const W: usize> BitAnd for LaneMask<W> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        Self(std::array::from_fn(|l| self.0[l] & o.0[l]))
    }
}

impl<const W: usize> BitOr for LaneMask<W> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        Self(std::array::from_fn(|l| self.0[l] | o.0[l]))
    }
}

impl<const W: usize> Not for LaneMask<W> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(std::array::from_fn(|l| !self.0[l]))
    }
}

impl<const W: usize> Mask for LaneMask<W> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        Self([flag(b); W])
    }
    #[inline(always)]
    fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().fold(u64::MAX, |a, &b| a & b) != 0
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        Self(std::array::from_fn(|l| flag(f(l))))
    }
}

macro_rules! lane_binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl<const W: usize> $tr for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Self(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
        impl<const W: usize> $atr for Lanes<W> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}
lane_binop!(Add, add, AddAssign, add_assign, +);
lane_binop!(Sub, sub, SubAssign, sub_assign, -);
lane_binop!(Mul, mul, MulAssign, mul_assign, *);

impl<const W: usize> Div for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        Self(std::array::from_fn(|l| self.0[l] / o.0[l]))
    }
}

impl<const W: usize> Neg for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(std::array::from_fn(|l| -self.0[l]))
    }
}

impl<const W: usize> Real for Lanes<W> {
    type Bool = LaneMask<W>;
    const LANES: usize = W;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; W])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(std::array::from_fn(|l| self.0[l].sqrt()))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(std::array::from_fn(|l| self.0[l].abs()))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<W> {
        LaneMask(std::array::from_fn(|l| flag(self.0[l] < o.0[l])))
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<W> {
        LaneMask(std::array::from_fn(|l| flag(self.0[l] <= o.0[l])))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask<W> {
        LaneMask(std::array::from_fn(|l| flag(self.0[l] > o.0[l])))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> LaneMask<W> {
        LaneMask(std::array::from_fn(|l| flag(self.0[l] >= o.0[l])))
    }
    #[inline(always)]
    fn eq_(self, o: Self) -> LaneMask<W> {
        LaneMask(std::array::from_fn(|l| flag(self.0[l] == o.0[l])))
    }
    #[inline(always)]
    fn select(m: LaneMask<W>, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(|l| if m.0[l] != 0 { a.0[l] } else { b.0[l] }))
    }
}

/// The widest lane count the kernels use (the length of their per-group buffers).
pub const MAX_LANES: usize = 8;

/// A 3-vector over [`Real`] (glam's `DVec3` for `f64`, with the same operations in the same
/// order, so `V3<f64>` and `DVec3` give the same bits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<R> {
    /// x component.
    pub x: R,
    /// y component.
    pub y: R,
    /// z component.
    pub z: R,
}

impl<R: Real> V3<R> {
    /// The vector `(x, y, z)`.
    #[inline(always)]
    pub fn new(x: R, y: R, z: R) -> Self {
        Self { x, y, z }
    }
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::splat(DVec3::ZERO)
    }
    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(v: DVec3) -> Self {
        Self { x: R::splat(v.x), y: R::splat(v.y), z: R::splat(v.z) }
    }
    /// One vector per lane. `f` is called once per lane and component (it should be a pure
    /// expression of loads: the compiler keeps only the component each call needs, and no
    /// vector goes through memory).
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> DVec3) -> Self {
        Self { x: R::from_fn(|l| f(l).x), y: R::from_fn(|l| f(l).y), z: R::from_fn(|l| f(l).z) }
    }
    /// Lane `l`.
    #[inline(always)]
    pub fn lane(self, l: usize) -> DVec3 {
        DVec3::new(self.x.lane(l), self.y.lane(l), self.z.lane(l))
    }
    /// Dot product (glam's order).
    #[inline(always)]
    pub fn dot(self, o: Self) -> R {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }
    /// Cross product (glam's order).
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(self.y * o.z - o.y * self.z, self.z * o.x - o.z * self.x, self.x * o.y - o.x * self.y)
    }
    /// `|v|^2`.
    #[inline(always)]
    pub fn length_squared(self) -> R {
        self.dot(self)
    }
    /// `v * s`.
    #[inline(always)]
    pub fn scale(self, s: R) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    /// Lane by lane: `a` where `m` is set, `b` elsewhere.
    #[inline(always)]
    pub fn select(m: R::Bool, a: Self, b: Self) -> Self {
        Self::new(R::select(m, a.x, b.x), R::select(m, a.y, b.y), R::select(m, a.z, b.z))
    }
    /// Whether every component is zero (lane by lane).
    #[inline(always)]
    pub fn is_zero(self) -> R::Bool {
        let z = R::zero();
        self.x.eq_(z) & self.y.eq_(z) & self.z.eq_(z)
    }
}

impl<R: Real> Add for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<R: Real> Sub for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<R: Real> Neg for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
}

impl<R: Real> Mul<R> for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: R) -> Self {
        self.scale(s)
    }
}

impl<R: Real> std::ops::Div<R> for V3<R> {
    type Output = Self;
    /// `v / s`, component by component.
    #[inline(always)]
    fn div(self, s: R) -> Self {
        Self::new(self.x / s, self.y / s, self.z / s)
    }
}

impl<R: Real> AddAssign for V3<R> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<R: Real> SubAssign for V3<R> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl From<DVec3> for V3<f64> {
    #[inline(always)]
    fn from(v: DVec3) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

impl From<V3<f64>> for DVec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        DVec3::new(v.x, v.y, v.z)
    }
}

/// Parameters of a law stored per lane: `Self` is the `f64` description of one species
/// pair, `At<R>` the same parameters over [`Real`] (one pair per lane).
pub trait Params: Copy {
    /// The parameters over `R`.
    type At<R: Real>: Copy;
    /// Lane `l` takes the parameters of `get(l)`.
    fn gather<R: Real>(get: impl Fn(usize) -> Self) -> Self::At<R>;
    /// Every lane takes these parameters.
    #[inline(always)]
    fn splat<R: Real>(self) -> Self::At<R> {
        Self::gather(|_| self)
    }
}

/// Declares `$name<R = f64>` with its fields over `R` (and `bool` fields over `R::Bool`), and
/// its [`Params`] impl.
#[macro_export]
#[doc(hidden)]
macro_rules! law_params {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$fmeta:meta])* pub $f:ident : real, )*
            $( ; $(#[$bmeta:meta])* pub $b:ident : flag, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name<R: $crate::Real = f64> {
            $( $(#[$fmeta])* pub $f: R, )*
            $( $(#[$bmeta])* pub $b: R::Bool, )*
        }

        impl $crate::Params for $name<f64> {
            type At<R: $crate::Real> = $name<R>;
            #[inline(always)]
            fn gather<R: $crate::Real>(get: impl Fn(usize) -> Self) -> $name<R> {
                $name {
                    $( $f: R::from_fn(|l| get(l).$f), )*
                    $( $b: <R::Bool as $crate::Mask>::from_fn(|l| get(l).$b), )*
                }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_equal_f64_lane_by_lane() {
        let a = [1.5, -2.0, 0.0, 3.0e-300];
        let b = [0.25, 7.0, -0.0, 1.0e300];
        let (la, lb) = (Lanes(a), Lanes(b));
        let r = (la * lb + la / lb - la.sqrt().abs()) * la;
        for l in 0..4 {
            let s = (a[l] * b[l] + a[l] / b[l] - a[l].sqrt().abs()) * a[l];
            assert_eq!(r.0[l].to_bits(), s.to_bits(), "lane {l}");
        }
        let m = la.gt(lb);
        assert_eq!(m.0, [u64::MAX, 0, 0, 0]);
        assert_eq!(Lanes::select(m, la, lb).0, [1.5, 7.0, -0.0, 1.0e300]);
    }

    #[test]
    fn v3_matches_glam() {
        let (a, b) = (DVec3::new(0.3, -1.7, 2.9), DVec3::new(-4.1, 0.5, 1.3));
        let (va, vb) = (V3::<f64>::from(a), V3::<f64>::from(b));
        assert_eq!(DVec3::from(va.cross(vb)), a.cross(b));
        assert_eq!(va.dot(vb).to_bits(), a.dot(b).to_bits());
    }
}
