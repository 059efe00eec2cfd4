//! Number formatting as C++ streams do it, and exact (round-trip) formatting.

/// Formats `x` as a C++ `std::ostream` in its default float mode with precision `p` does
/// (the same as C's `%.{p}g`): `p` significant digits, trailing zeros removed, scientific
/// notation with a two-digit signed exponent (`1e-06`) when the exponent is below -4 or at
/// least `p`. MercuryDPM writes `.data`, `.fstat` and `.ene` this way (p = 10, positions 15).
pub fn fmt_g(x: f64, p: usize) -> String {
    let p = p.max(1);
    if x.is_nan() {
        return if x.is_sign_negative() { "-nan".into() } else { "nan".into() };
    }
    if x.is_infinite() {
        return if x < 0.0 { "-inf".into() } else { "inf".into() };
    }
    let sci = format!("{:.*e}", p - 1, x);
    let (mantissa, exp) = sci.split_once('e').expect("Rust's {:e} always has an exponent");
    let exp: i32 = exp.parse().expect("exponent is an integer");
    if exp < -4 || exp >= p as i32 {
        let m = strip_zeros(mantissa);
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{m}e{sign}{:02}", exp.abs())
    } else {
        let decimals = (p as i32 - 1 - exp).max(0) as usize;
        strip_zeros(&format!("{x:.decimals$}")).to_string()
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { s }
}

/// Formats `x` with the fewest digits that parse back to exactly the same `f64` (restart
/// files): `0.1`, `1e-6`, `2`, `-0`.
pub fn fmt_exact(x: f64) -> String {
    let s = format!("{x:?}");
    match s.strip_suffix(".0") {
        Some(t) => t.to_string(),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_cpp_default_float_output() {
        // Values as printed by MercuryDPM (seed and FreeFallSelfTest gold files).
        assert_eq!(fmt_g(0.0009749409202, 10), "0.0009749409202");
        assert_eq!(fmt_g(1.25716066e-08, 10), "1.25716066e-08");
        assert_eq!(fmt_g(0.005, 10), "0.005");
        assert_eq!(fmt_g(0.0, 10), "0");
        assert_eq!(fmt_g(-0.0, 10), "-0");
        assert_eq!(fmt_g(1e-6, 10), "1e-06");
        assert_eq!(fmt_g(-2.710505431214e-20, 13), "-2.710505431214e-20");
        assert_eq!(fmt_g(3.704634180495, 13), "3.704634180495");
        assert_eq!(fmt_g(0.10100000000001, 14), "0.10100000000001");
        assert_eq!(fmt_g(123456.0, 5), "1.2346e+05");
        assert_eq!(fmt_g(12345.0, 5), "12345");
        assert_eq!(fmt_g(0.0001, 10), "0.0001");
        assert_eq!(fmt_g(0.00001, 10), "1e-05");
        assert_eq!(fmt_g(1.00000000000792, 15), "1.00000000000792");
        assert_eq!(fmt_g(f64::NAN, 10), "nan");
        assert_eq!(fmt_g(f64::NEG_INFINITY, 10), "-inf");
        assert_eq!(fmt_g(9.9999999999, 10), "10");
    }

    #[test]
    fn exact_round_trips() {
        for x in [0.1, 1e-6, 2.0, -0.0, 1.00000000000792, 6.02e23, 5e-324, f64::MAX, 1.0 / 3.0] {
            let s = fmt_exact(x);
            let y: f64 = s.parse().unwrap();
            assert_eq!(x.to_bits(), y.to_bits(), "{x} -> {s}");
        }
        assert_eq!(fmt_exact(2.0), "2");
        assert_eq!(fmt_exact(1e-6), "1e-6");
    }
}
