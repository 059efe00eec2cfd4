//! # Brief overview
//!
//! Numbers as a physicist writes them, for every message and summary mercury prints (never
//! for files: those keep MercuryDPM's formats or exact round-trip digits).
//!
//! - [`num`] / [`Num`]: four significant digits, plain notation from 1e-4 to 1e6 and
//!   scientific notation outside (`5.98e-6`, `1e-300`, `2.5e7`), trailing zeros dropped,
//!   never `-0`, `NaN` spelled as such (callers say "not measured" where a NaN means that).
//! - [`sig`]: the same with another number of significant digits.
//! - [`qty`]: a number and its unit (`0.11 s`), where the unit is known; mercury imposes no
//!   unit system on simulated quantities, so these are wall times, rates, angles, percentages.
//! - [`vector`]: `(0, 0, -9.81)`, each component as [`num`].
//! - [`count`]: `1 particle`, `2 particles`.
//! - [`seconds`]: a wall-clock duration (`0.11 s`, `3 min 20 s`, `1 h 5 min`).
//! - [`exact`] / [`Echo`]: a value echoed back in an error message, as the user gave it: the
//!   shortest digits that read back to the same number (`1.0000001` stays `1.0000001`, so an
//!   error about a bound is never hidden by rounding), scientific notation when long
//!   (`1e-300`, not 300 digits).
//!
//! ```
//! use mercury_fmt::{Num, count, num, qty, sig};
//! assert_eq!(num(5.9798366367547794e-6), "5.98e-6");
//! assert_eq!(num(4.0000000000000003e-7), "4e-7");
//! assert_eq!(num(1.5), "1.5");
//! assert_eq!(num(-0.0), "0");
//! assert_eq!(num(1e-300), "1e-300");
//! assert_eq!(num(0.010000999999999104), "0.01");
//! assert_eq!(sig(0.010000999999999104, 6), "0.010001");
//! assert_eq!(format!("t = {}", Num(300.0)), "t = 300");
//! assert_eq!(format!("{:.2}", Num(3.14159)), "3.1");
//! assert_eq!(qty(0.114, "s"), "0.114 s");
//! assert_eq!(count(1, "particle"), "1 particle");
//! ```

#![deny(missing_docs)]

use std::fmt;

/// Significant digits of [`num`] and of [`Num`] without a precision.
pub const DIGITS: usize = 4;

/// `x` with [`DIGITS`] significant digits (see the crate documentation).
pub fn num(x: f64) -> String {
    sig(x, DIGITS)
}

/// `x` with `digits` significant digits (at least 1): plain notation for `1e-4 <= |x| <
/// 1e6` (an integer part longer than `digits` is kept whole, rounded), scientific notation
/// `m e E` otherwise; trailing zeros removed; `0` for both zeros; `NaN`, `inf`, `-inf`.
pub fn sig(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    // Round to the digits first: the exponent is the rounded number's (9.99995 -> 1.000e1).
    let sci = format!("{:.*e}", digits - 1, x);
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if (-4..6).contains(&exp) {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        let s = format!("{x:.decimals$}");
        let s = strip_zeros(&s);
        if s == "-0" { "0".into() } else { s.to_string() }
    } else {
        format!("{}e{exp}", strip_zeros(mantissa))
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { s }
}

/// A number that displays as [`num`]; a precision sets the significant digits
/// (`format!("{:.6}", Num(x))` is `sig(x, 6)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = sig(self.0, f.precision().unwrap_or(DIGITS));
        // `Formatter::pad` would read the precision as a maximum length; pad by hand, right
        // aligned by default as numbers are.
        let fill = f.width().unwrap_or(0).saturating_sub(s.chars().count());
        let (before, after) = match f.align() {
            Some(fmt::Alignment::Left) => (0, fill),
            Some(fmt::Alignment::Center) => (fill / 2, fill - fill / 2),
            _ => (fill, 0),
        };
        let c = f.fill();
        for _ in 0..before {
            write!(f, "{c}")?;
        }
        f.write_str(&s)?;
        for _ in 0..after {
            write!(f, "{c}")?;
        }
        Ok(())
    }
}

/// `x` and its unit: `0.114 s`, `24 deg`, `1.2 %`.
pub fn qty(x: f64, unit: &str) -> String {
    format!("{} {unit}", num(x))
}

/// A vector `(x, y, z)` (or `(x, y)`: as many components as given), each as [`num`].
pub fn vector(components: &[f64]) -> String {
    let parts: Vec<String> = components.iter().map(|&c| num(c)).collect();
    format!("({})", parts.join(", "))
}

/// A vector with `digits` significant digits per component (for positions that must show
/// how far past a bound they are).
pub fn vector_sig(components: &[f64], digits: usize) -> String {
    let parts: Vec<String> = components.iter().map(|&c| sig(c, digits)).collect();
    format!("({})", parts.join(", "))
}

/// `n` and a noun, plural when `n != 1` (adds `s`; [`count_with`] for other plurals).
pub fn count<N: fmt::Display + PartialEq + From<u8>>(n: N, noun: &str) -> String {
    if n == N::from(1) { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

/// `n` and a noun with an irregular plural: `count_with(2, "axis", "axes")`.
pub fn count_with<N: fmt::Display + PartialEq + From<u8>>(n: N, singular: &str, plural: &str) -> String {
    let noun = if n == N::from(1) { singular } else { plural };
    format!("{n} {noun}")
}

/// A wall-clock duration: `0.114 s` below a minute, `3 min 20 s` below an hour, `1 h 5 min`
/// above.
pub fn seconds(s: f64) -> String {
    if !s.is_finite() || s < 60.0 {
        return qty(s, "s");
    }
    let whole = s.round() as u64;
    if whole < 3600 {
        format!("{} min {} s", whole / 60, whole % 60)
    } else {
        format!("{} h {} min", whole / 3600, (whole % 3600) / 60)
    }
}

/// `x` with the shortest digits that read back to the same `f64`: plain in [`num`]'s range
/// (`1e-4 <= |x| < 1e6`) when that takes at most 12 characters (`-0.0005`, `1.0000001`,
/// `300`), scientific otherwise (`1.5e-5`, `1e-300`, `5.9798366367547794e-6`); `0` for both
/// zeros, `NaN`, `inf`, `-inf`.
pub fn exact(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let plain = format!("{x}");
    if (1e-4..1e6).contains(&x.abs()) && plain.len() <= 12 { plain } else { format!("{x:e}") }
}

/// A value echoed back in an error message ([`exact`] for numbers).
pub trait Echo {
    /// The value as text.
    fn echo(&self) -> String;
}

impl Echo for f64 {
    fn echo(&self) -> String {
        exact(*self)
    }
}

impl Echo for f32 {
    fn echo(&self) -> String {
        exact(f64::from(*self))
    }
}

macro_rules! echo_display {
    ($($t:ty),*) => {$(
        impl Echo for $t {
            fn echo(&self) -> String {
                self.to_string()
            }
        }
    )*};
}

echo_display!(u8, u16, u32, u64, usize, i8, i16, i32, i64, isize, String, &str, bool);

impl<const N: usize> Echo for [f64; N] {
    fn echo(&self) -> String {
        exact_vector(self)
    }
}

/// A vector echoed back: `(x, y, z)`, each component as [`exact`].
pub fn exact_vector(components: &[f64]) -> String {
    let parts: Vec<String> = components.iter().map(|&c| exact(c)).collect();
    format!("({})", parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_from_the_issue() {
        // The numbers the front-door review found, as they print now.
        assert_eq!(num(0.0000059798366367547794), "5.98e-6");
        assert_eq!(num(0.00000040000000000000003), "4e-7");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(1e-300), "1e-300");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn plain_in_the_middle_scientific_outside() {
        assert_eq!(num(0.0001), "0.0001");
        assert_eq!(num(0.00009999), "9.999e-5");
        assert_eq!(num(0.000099999), "0.0001", "rounded into the plain range");
        assert_eq!(num(123.456), "123.5");
        assert_eq!(num(123456.7), "123457");
        assert_eq!(num(999999.0), "1e6", "rounded to four digits first");
        assert_eq!(num(99999.0), "99999", "an integer part is kept whole");
        assert_eq!(num(1e6), "1e6");
        assert_eq!(num(2.5e7), "2.5e7");
        assert_eq!(num(-3.14159e-12), "-3.142e-12");
        assert_eq!(num(9.99995), "10");
        assert_eq!(num(0.3), "0.3");
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(300.0), "300");
        assert_eq!(num(-1.0), "-1");
        assert_eq!(num(f64::MIN_POSITIVE), "2.225e-308");
        assert_eq!(num(5e-324), "4.941e-324");
        assert_eq!(num(f64::MAX), "1.798e308");
    }

    #[test]
    fn never_negative_zero() {
        for x in [-0.0, -1e-300, -4e-5, -0.00004] {
            let s = num(x);
            assert_ne!(s, "-0", "{x}");
            assert!(!s.starts_with("-0e") && s != "-0.0", "{x} -> {s}");
        }
        assert_eq!(sig(-0.00001234, 2), "-1.2e-5");
    }

    #[test]
    fn digits_and_display() {
        assert_eq!(sig(2.0 / 3.0, 1), "0.7");
        assert_eq!(sig(2.0 / 3.0, 0), "0.7", "at least one digit");
        assert_eq!(sig(2.0 / 3.0, 8), "0.66666667");
        assert_eq!(format!("{}", Num(2.0 / 3.0)), "0.6667");
        assert_eq!(format!("{:.3}", Num(2.0 / 3.0)), "0.667");
        assert_eq!(format!("[{:6}]", Num(1.5)), "[   1.5]");
        assert_eq!(format!("[{:<6.2}]", Num(1.25)), "[1.2   ]", "round half to even, then left aligned");
    }

    #[test]
    fn exact_values_read_back() {
        for x in [-0.0005, 1.0000001, 300.0, 1e-300, 5.9798366367547794e-6, 0.1, f64::MAX, 5e-324] {
            let s = exact(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x} -> {s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(exact(-0.0005), "-0.0005");
        assert_eq!(exact(1e-300), "1e-300");
        assert_eq!(exact(1.5e-5), "1.5e-5");
        assert_eq!(exact(2e6), "2e6");
        assert_eq!(exact(-0.0), "0");
        assert_eq!(exact(f64::NAN), "NaN");
        assert_eq!(1.5f64.echo(), "1.5");
        assert_eq!(7usize.echo(), "7");
        assert_eq!(exact_vector(&[0.0, 1e-20, 2.5]), "(0, 1e-20, 2.5)");
    }

    #[test]
    fn helpers() {
        assert_eq!(qty(24.0, "deg"), "24 deg");
        assert_eq!(vector(&[0.0, -0.0, -9.81]), "(0, 0, -9.81)");
        assert_eq!(vector(&[0.5, 1e-7]), "(0.5, 1e-7)");
        assert_eq!(count(0u32, "wall"), "0 walls");
        assert_eq!(count(1u64, "wall"), "1 wall");
        assert_eq!(count_with(2u8, "axis", "axes"), "2 axes");
        assert_eq!(seconds(0.1136), "0.1136 s");
        assert_eq!(seconds(200.4), "3 min 20 s");
        assert_eq!(seconds(3900.0), "1 h 5 min");
        assert_eq!(seconds(f64::NAN), "NaN s");
    }
}
