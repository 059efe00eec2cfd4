//! # Brief overview
//!
//! Helpers for the checks of mercury's tests and self-tests: maxima and minima of errors that
//! **propagate NaN**.
//!
//! `f64::max` and `f64::min` return the other operand when one is NaN, so the usual error
//! accumulation `errors.fold(0.0, f64::max)` (or `worst = worst.max(err)`) turns a run that
//! blew up to NaN into an error of 0, and the check passes. Every error accumulation of a
//! check goes through this crate instead: a NaN anywhere makes the result NaN, and a NaN
//! fails every comparison (`NaN <= limit` is false).
//!
//! ```
//! use mercury_check::{exceeds, nan_max, worst};
//! assert_eq!(nan_max(1.0, 2.0), 2.0);
//! assert!(nan_max(f64::NAN, 2.0).is_nan());
//! assert_eq!(worst([0.1, 0.3, 0.2]), 0.3);
//! assert!(!(worst([0.1, f64::NAN, 0.2]) <= 1.0), "a NaN error fails its check");
//! assert!(exceeds(f64::NAN, 1.0), "and a failure test written with exceeds catches it");
//! ```
//!
//! Used by every crate's tests (as a dev-dependency), by `xtask` and by the drivers (through
//! the facade, `mercury::check`).

#![deny(missing_docs)]

/// The larger of `a` and `b`; NaN when either is NaN (unlike `f64::max`).
#[inline]
pub fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

/// The smaller of `a` and `b`; NaN when either is NaN (unlike `f64::min`).
#[inline]
pub fn nan_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.min(b) }
}

/// Whether `err` is outside `limit`: `err > limit`, and also when `err` (or `limit`) is NaN
/// (`err > limit` alone is false for a NaN, so a failure test written that way lets a
/// blown-up run through).
#[inline]
pub fn exceeds(err: f64, limit: f64) -> bool {
    err.is_nan() || limit.is_nan() || err > limit
}

/// The largest of non-negative errors, 0 for none; NaN when any is NaN. The replacement of
/// `errors.fold(0.0, f64::max)`.
pub fn worst(errors: impl IntoIterator<Item = f64>) -> f64 {
    max_from(0.0, errors)
}

/// The largest of `init` and `values`; NaN when any is NaN (`f64::NEG_INFINITY` as `init`
/// gives the plain maximum, `-inf` for none).
pub fn max_from(init: f64, values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(init, nan_max)
}

/// The smallest of `init` and `values`; NaN when any is NaN.
pub fn min_from(init: f64, values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(init, nan_min)
}

/// A running maximum of errors that propagates NaN: `w.add(err)` for each error, `w.get()`
/// at the end (0 when nothing was added). The replacement of `worst = worst.max(err)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Worst(f64);

impl Worst {
    /// An empty maximum (0).
    pub fn new() -> Self {
        Self(0.0)
    }

    /// Takes `err` into the maximum.
    #[inline]
    pub fn add(&mut self, err: f64) {
        self.0 = nan_max(self.0, err);
    }

    /// The maximum so far (NaN if any error was NaN).
    pub fn get(self) -> f64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_propagates_from_either_side_and_anywhere_in_a_sequence() {
        assert!(nan_max(f64::NAN, 0.0).is_nan());
        assert!(nan_max(0.0, f64::NAN).is_nan());
        assert!(nan_min(f64::NAN, 0.0).is_nan());
        assert!(nan_min(0.0, f64::NAN).is_nan());
        for k in 0..4 {
            let mut v = [0.1, 0.2, 0.3, 0.4];
            v[k] = f64::NAN;
            assert!(worst(v.iter().copied()).is_nan(), "NaN at {k}");
            assert!(min_from(f64::INFINITY, v.iter().copied()).is_nan(), "NaN at {k}");
            let mut w = Worst::new();
            v.iter().for_each(|&e| w.add(e));
            assert!(w.get().is_nan());
        }
        // What the helpers replace loses the NaN.
        assert_eq!([0.1, f64::NAN, 0.2].into_iter().fold(0.0, f64::max), 0.2);
    }

    #[test]
    fn exceeds_counts_a_nan_as_outside() {
        assert!(exceeds(2.0, 1.0));
        assert!(!exceeds(1.0, 1.0));
        assert!(exceeds(f64::NAN, 1.0));
        assert!(exceeds(0.0, f64::NAN));
    }

    #[test]
    fn plain_values() {
        assert_eq!(worst([]), 0.0);
        assert_eq!(worst([0.5, 2.0, 1.0]), 2.0);
        assert_eq!(max_from(f64::NEG_INFINITY, [-3.0, -1.0]), -1.0);
        assert_eq!(min_from(f64::INFINITY, [3.0, 1.0, 2.0]), 1.0);
        assert_eq!(nan_max(f64::INFINITY, 1.0), f64::INFINITY);
        let mut w = Worst::default();
        w.add(0.25);
        w.add(0.125);
        assert_eq!(w.get(), 0.25);
    }
}
