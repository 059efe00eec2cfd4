//! Coarse-graining functions (MercuryCG's `CGFunctions`): Gauss, Lucy and Heaviside, radial in
//! the resolved (not averaged) dimensions and normalised to a unit integral there.
//!
//! Width conventions follow MercuryCG: for `Gauss` the width is the standard deviation `w`
//! and the function is cut off at `c = 3 w` (and normalised over the cut-off ball, in closed
//! form, so it still integrates to one); for `Lucy` and `Heaviside` the width is the cut-off
//! radius `c`.

use std::f64::consts::PI;

/// The three kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelKind {
    /// `exp(-r^2 / 2 w^2)` cut off at `3 w`.
    Gauss,
    /// Lucy's quartic `1 - 6 q^2 + 8 q^3 - 3 q^4`, `q = r / c < 1` (C2 at the cut-off).
    Lucy,
    /// Constant inside the ball of radius `c`.
    Heaviside,
}

impl KernelKind {
    /// The name written into file headers (`Gauss`, `Lucy`, `Heaviside`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gauss => "Gauss",
            Self::Lucy => "Lucy",
            Self::Heaviside => "Heaviside",
        }
    }

    /// Parses [`KernelKind::name`] (case-insensitive).
    pub fn from_name(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "gauss" => Some(Self::Gauss),
            "lucy" => Some(Self::Lucy),
            "heaviside" => Some(Self::Heaviside),
            _ => None,
        }
    }
}

/// Cut-off of a Gaussian in standard deviations.
pub const GAUSS_CUTOFF: f64 = 3.0;

/// Nodes and weights of 16-point Gauss-Legendre quadrature on [-1, 1] (positive half).
const GL_NODES: [f64; 8] = [
    0.095_012_509_837_637_44,
    0.281_603_550_779_258_9,
    0.458_016_777_657_227_4,
    0.617_876_244_402_643_8,
    0.755_404_408_355_003,
    0.865_631_202_387_831_8,
    0.944_575_023_073_232_6,
    0.989_400_934_991_649_9,
];
const GL_WEIGHTS: [f64; 8] = [
    0.189_450_610_455_068_5,
    0.182_603_415_044_923_6,
    0.169_156_519_395_002_5,
    0.149_595_988_816_576_7,
    0.124_628_971_255_533_9,
    0.095_158_511_682_492_78,
    0.062_253_523_938_647_89,
    0.027_152_459_411_754_09,
];

/// The 16 nodes and weights of Gauss-Legendre quadrature on [-1, 1] (exact for
/// polynomials up to degree 31).
pub fn gauss_legendre_16() -> [(f64, f64); 16] {
    let mut out = [(0.0, 0.0); 16];
    for k in 0..8 {
        out[2 * k] = (-GL_NODES[k], GL_WEIGHTS[k]);
        out[2 * k + 1] = (GL_NODES[k], GL_WEIGHTS[k]);
    }
    out
}

/// A kernel of one kind and width in `dim` resolved dimensions (0 to 3), with its
/// normalisation precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kernel {
    kind: KernelKind,
    width: f64,
    cutoff: f64,
    dim: usize,
    /// Value at r = 0 divided by the shape (the normalisation prefactor).
    prefactor: f64,
    /// 1 / (2 w^2) for Gauss.
    inv_two_w2: f64,
}

impl Kernel {
    /// A kernel of `kind` with `width` (see the module docs) in `dim` resolved dimensions.
    /// `width` must be finite and positive; `dim <= 3`.
    pub fn new(kind: KernelKind, width: f64, dim: usize) -> Self {
        let dim = dim.min(3);
        let cutoff = match kind {
            KernelKind::Gauss => GAUSS_CUTOFF * width,
            _ => width,
        };
        let c = cutoff;
        let prefactor = match (kind, dim) {
            (_, 0) => 1.0,
            (KernelKind::Heaviside, 1) => 1.0 / (2.0 * c),
            (KernelKind::Heaviside, 2) => 1.0 / (PI * c * c),
            (KernelKind::Heaviside, _) => 3.0 / (4.0 * PI * c * c * c),
            // Integrals of 1 - 6q^2 + 8q^3 - 3q^4 over the unit segment, disk, ball: 2/5,
            // pi/5, 16 pi/105.
            (KernelKind::Lucy, 1) => 5.0 / (4.0 * c),
            (KernelKind::Lucy, 2) => 5.0 / (PI * c * c),
            (KernelKind::Lucy, _) => 105.0 / (16.0 * PI * c * c * c),
            // The Gaussian's mass inside its cut-off ball, in closed form.
            (KernelKind::Gauss, 1) => {
                let n = libm::erf(GAUSS_CUTOFF / 2f64.sqrt());
                1.0 / ((2.0 * PI).sqrt() * width * n)
            }
            (KernelKind::Gauss, 2) => {
                let n = 1.0 - (-0.5 * GAUSS_CUTOFF * GAUSS_CUTOFF).exp();
                1.0 / (2.0 * PI * width * width * n)
            }
            (KernelKind::Gauss, _) => {
                let k = GAUSS_CUTOFF;
                let n = libm::erf(k / 2f64.sqrt()) - (2.0 / PI).sqrt() * k * (-0.5 * k * k).exp();
                1.0 / ((2.0 * PI).powf(1.5) * width * width * width * n)
            }
        };
        Self { kind, width, cutoff, dim, prefactor, inv_two_w2: 0.5 / (width * width) }
    }

    /// The kind.
    pub fn kind(&self) -> KernelKind {
        self.kind
    }

    /// The width (Gauss: standard deviation; Lucy, Heaviside: cut-off).
    pub fn width(&self) -> f64 {
        self.width
    }

    /// The cut-off radius: the kernel vanishes at and beyond it.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// Number of resolved dimensions.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The kernel at squared distance `r2` (in the resolved dimensions).
    #[inline]
    pub fn value(&self, r2: f64) -> f64 {
        if self.dim == 0 {
            return 1.0;
        }
        if r2 >= self.cutoff * self.cutoff {
            return 0.0;
        }
        match self.kind {
            KernelKind::Heaviside => self.prefactor,
            KernelKind::Gauss => self.prefactor * (-r2 * self.inv_two_w2).exp(),
            KernelKind::Lucy => {
                let q2 = r2 / (self.cutoff * self.cutoff);
                let q = q2.sqrt();
                self.prefactor * (1.0 + q2 * (-6.0 + q * (8.0 - 3.0 * q)))
            }
        }
    }

    /// The 1D antiderivative `int_{-inf}^{u} phi`, for `dim == 1`: 0 below `-c`, 1 above `c`.
    pub fn cumulative_1d(&self, u: f64) -> f64 {
        let c = self.cutoff;
        let uc = u.clamp(-c, c);
        match self.kind {
            KernelKind::Heaviside => 0.5 + uc / (2.0 * c),
            KernelKind::Lucy => {
                let x = uc / c;
                // 5/4 (x - 2 x^3 + 2 x^3 |x| - 3/5 x^5) + 1/2
                let x2 = x * x;
                0.5 + 1.25 * x * (1.0 + x2 * (-2.0 + 2.0 * x.abs() - 0.6 * x2))
            }
            KernelKind::Gauss => {
                let n = libm::erf(GAUSS_CUTOFF / 2f64.sqrt());
                0.5 + 0.5 * libm::erf(uc / (2f64.sqrt() * self.width)) / n
            }
        }
    }

    /// The line integral `int_0^1 phi(e - s d) ds`: the kernel at the resolved displacement
    /// `e` from a segment's start, averaged along the segment `d` (start to end). Exact in 1D
    /// (through the antiderivative) and for Heaviside; 16-point Gauss-Legendre quadrature over
    /// the part of the segment inside the cut-off ball for Gauss and Lucy in 2D and 3D.
    pub fn line_integral(&self, e: [f64; 3], d: [f64; 3]) -> f64 {
        let n = self.dim;
        if n == 0 {
            return 1.0;
        }
        let c = self.cutoff;
        let dd: f64 = (0..n).map(|a| d[a] * d[a]).sum();
        if n == 1 {
            let len = d[0];
            if len.abs() <= 1e-6 * c {
                // A segment (almost) normal to the resolved axis: the kernel at its midpoint,
                // with an error of order (len / c)^2 / 24.
                let m = e[0] - 0.5 * len;
                return self.value(m * m);
            }
            return (self.cumulative_1d(e[0]) - self.cumulative_1d(e[0] - len)) / len;
        }
        if dd <= 1e-12 * c * c {
            let m2: f64 = (0..n).map(|a| (e[a] - 0.5 * d[a]).powi(2)).sum();
            return self.value(m2);
        }
        // |e - s d|^2 < c^2  <=>  dd s^2 - 2 (e.d) s + |e|^2 - c^2 < 0.
        let ed: f64 = (0..n).map(|a| e[a] * d[a]).sum();
        let ee: f64 = (0..n).map(|a| e[a] * e[a]).sum();
        let disc = ed * ed - dd * (ee - c * c);
        if disc <= 0.0 {
            return 0.0;
        }
        let root = disc.sqrt();
        let s0 = ((ed - root) / dd).max(0.0);
        let s1 = ((ed + root) / dd).min(1.0);
        if s1 <= s0 {
            return 0.0;
        }
        if self.kind == KernelKind::Heaviside {
            return (s1 - s0) * self.prefactor;
        }
        let (mid, half) = (0.5 * (s0 + s1), 0.5 * (s1 - s0));
        let mut sum = 0.0;
        for k in 0..GL_NODES.len() {
            for s in [mid - half * GL_NODES[k], mid + half * GL_NODES[k]] {
                let r2: f64 = (0..n).map(|a| (e[a] - s * d[a]).powi(2)).sum();
                sum += GL_WEIGHTS[k] * self.value(r2);
            }
        }
        sum * half
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Radial integral of the kernel over its support by composite Simpson on r (independent
    /// of the closed-form normalisations).
    fn radial_integral(k: &Kernel) -> f64 {
        let c = k.cutoff();
        let n = 20000;
        let h = c / n as f64;
        let shell = |r: f64| match k.dim() {
            1 => 2.0,
            2 => 2.0 * PI * r,
            _ => 4.0 * PI * r * r,
        };
        let f = |r: f64| k.value(r * r * (1.0 - 1e-15)) * shell(r);
        let mut s = f(0.0) + f(c);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    #[test]
    fn every_kernel_integrates_to_one() {
        for kind in [KernelKind::Gauss, KernelKind::Lucy] {
            for dim in 1..=3 {
                let k = Kernel::new(kind, 0.7, dim);
                let i = radial_integral(&k);
                assert!((i - 1.0).abs() < 1e-9, "{kind:?} {dim}D: {i}");
            }
        }
        // Heaviside: the constant times the ball's volume.
        for (dim, vol) in [(1, 2.0), (2, PI), (3, 4.0 / 3.0 * PI)] {
            let k = Kernel::new(KernelKind::Heaviside, 1.0, dim);
            assert!((k.value(0.5) * vol - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn the_1d_antiderivative_matches_the_kernel() {
        for kind in [KernelKind::Gauss, KernelKind::Lucy, KernelKind::Heaviside] {
            let k = Kernel::new(kind, 0.4, 1);
            assert_eq!(k.cumulative_1d(-10.0), 0.0);
            assert!((k.cumulative_1d(10.0) - 1.0).abs() < 1e-15);
            for u in [-0.9, -0.3, 0.0, 0.2, 0.77] {
                let h = 1e-6;
                let fd = (k.cumulative_1d(u + h) - k.cumulative_1d(u - h)) / (2.0 * h);
                assert!((fd - k.value(u * u)).abs() < 1e-5 * k.value(0.0), "{kind:?} at {u}");
            }
        }
    }

    /// The 2D/3D line integral against a fine midpoint sum along the segment.
    #[test]
    fn line_integrals_match_a_fine_sum() {
        for kind in [KernelKind::Gauss, KernelKind::Lucy, KernelKind::Heaviside] {
            for dim in 1..=3 {
                let k = Kernel::new(kind, 0.5, dim);
                let e = [0.3, -0.2, 0.25];
                let d = [0.9, 0.35, -0.4];
                let n = 200_000;
                let fine: f64 = (0..n)
                    .map(|i| {
                        let s = (i as f64 + 0.5) / n as f64;
                        let r2: f64 = (0..dim).map(|a| (e[a] - s * d[a]).powi(2)).sum();
                        k.value(r2)
                    })
                    .sum::<f64>()
                    / n as f64;
                let got = k.line_integral(e, d);
                let tol = if kind == KernelKind::Heaviside { 1e-4 } else { 1e-7 };
                assert!((got - fine).abs() <= tol * k.value(0.0), "{kind:?} {dim}D: {got} vs {fine}");
            }
        }
    }
}
