//! Smoothing kernels in 2D: the paper's renormalised Gaussian (Eq 16), Wendland C2, cubic spline.

use crate::real::{PI, Real};
use serde::{Deserialize, Serialize};

/// Which kernel a scene uses (`numerics.kernel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// Gaussian truncated at 3h and renormalised to integrate to one (the paper's choice).
    Gaussian,
    /// Wendland C2, support 2h: fewer neighbours, cheaper.
    WendlandC2,
    /// Cubic B-spline, support 2h.
    CubicSpline,
}

impl KernelKind {
    /// Support radius in units of h.
    pub fn support_factor(self) -> Real {
        match self {
            KernelKind::Gaussian => 3.0,
            KernelKind::WendlandC2 | KernelKind::CubicSpline => 2.0,
        }
    }
}

/// A kernel with its smoothing length baked in: `w(r)` and `dw(r) = dW/dr`.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    kind: KernelKind,
    h: Real,
    inv_h: Real,
    /// Normalisation constant (1 / area factor).
    norm: Real,
    support: Real,
}

/// `e^-9`: the Gaussian's value at the cut-off, subtracted so that `W(3h) = 0`.
const GAUSS_C0: Real = 1.234_098_040_866_796e-4;

/// `e^x` for the Gaussian's arguments (`x` in `[-9, 0]`, and any finite `x ≤ 0` down to
/// -700), inlined in the pair loops instead of a call into the C library: `x = k ln 2 + r`
/// with `|r| ≤ ln 2 / 2` (Cody–Waite: `ln 2` in two parts, `k ln2_hi` exact), `e^r` by its
/// Taylor polynomial of degree 13 (truncation below `r^14/14! < 5e-18`), scaled by `2^k` built
/// in the exponent bits. Relative error at most 4e-16 (a few units in the last place; the
/// test measures it against the library's `exp` over `[-9, 0]`). Branch-free, so a loop of
/// it vectorises.
#[inline(always)]
pub fn exp_kernel(x: Real) -> Real {
    const LOG2E: Real = std::f64::consts::LOG2_E;
    // ln 2 = LN2_HI + LN2_LO, LN2_HI with its low 21 bits zero so that k · LN2_HI is exact.
    const LN2_HI: Real = 0.693_147_180_369_123_8;
    const LN2_LO: Real = 1.908_214_929_270_587_7e-10;
    // Adding and subtracting 1.5 · 2^52 rounds to the nearest integer in SSE2 arithmetic.
    const ROUND: Real = 6_755_399_441_055_744.0;
    let k = (x * LOG2E + ROUND) - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    const C: [Real; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let mut poly = C[13];
    for c in C[..13].iter().rev() {
        poly = poly * r + c;
    }
    let scale = Real::from_bits(((k as i64 + 1023) as u64) << 52);
    poly * scale
}

/// Runs `$body` with `$S` standing for the [`Shape`] of `$kernel`'s kind, so that a pair loop
/// in `$body` calls `S::w_and_factor(kernel, r2)` compiled for that one kernel instead of
/// matching the kind at every pair.
macro_rules! with_shape {
    ($kernel:expr, $S:ident => $body:expr) => {
        match $kernel.kind() {
            $crate::sph::kernel::KernelKind::Gaussian => {
                type $S = $crate::sph::kernel::Gaussian;
                $body
            }
            $crate::sph::kernel::KernelKind::WendlandC2 => {
                type $S = $crate::sph::kernel::WendlandC2;
                $body
            }
            $crate::sph::kernel::KernelKind::CubicSpline => {
                type $S = $crate::sph::kernel::CubicSpline;
                $body
            }
        }
    };
}
pub(crate) use with_shape;

impl Kernel {
    /// Kernel of the given kind and smoothing length `h`.
    pub fn new(kind: KernelKind, h: Real) -> Self {
        let norm = match kind {
            KernelKind::Gaussian => 1.0 / (PI * h * h * (1.0 - 10.0 * GAUSS_C0)),
            KernelKind::WendlandC2 => 7.0 / (4.0 * PI * h * h),
            KernelKind::CubicSpline => 10.0 / (7.0 * PI * h * h),
        };
        Kernel {
            kind,
            h,
            inv_h: 1.0 / h,
            norm,
            support: kind.support_factor() * h,
        }
    }

    /// Smoothing length.
    pub fn h(&self) -> Real {
        self.h
    }

    /// Radius beyond which the kernel is zero.
    pub fn support(&self) -> Real {
        self.support
    }

    /// Kernel kind.
    pub fn kind(&self) -> KernelKind {
        self.kind
    }

    /// `W(r)`.
    #[inline]
    pub fn w(&self, r: Real) -> Real {
        with_shape!(self, S => S::w(self, r))
    }

    /// `dW/dr` (negative inside the support). `∇_i W_ij = dw(r) r_ij / r`.
    #[inline]
    pub fn dw(&self, r: Real) -> Real {
        with_shape!(self, S => S::dw(self, r))
    }

    /// `W` and the gradient factor `W'(r)/r` (so that `∇_i W_ij = factor · r_ij`) from the
    /// squared distance: the Gaussian needs neither a square root nor a division.
    #[inline]
    pub fn w_and_factor(&self, r2: Real) -> (Real, Real) {
        with_shape!(self, S => S::w_and_factor(self, r2))
    }

    /// Both `W(r)` and `dW/dr`, sharing the expensive part.
    #[inline]
    pub fn w_dw(&self, r: Real) -> (Real, Real) {
        with_shape!(self, S => S::w_dw(self, r))
    }
}


/// One kernel's formulas, read off a [`Kernel`]'s constants (`h`, `1/h`, normalisation).
pub trait Shape {
    /// `W(r)`.
    fn w(k: &Kernel, r: Real) -> Real;

    /// `dW/dr`.
    fn dw(k: &Kernel, r: Real) -> Real;

    /// `W(r)` and `dW/dr`.
    #[inline]
    fn w_dw(k: &Kernel, r: Real) -> (Real, Real) {
        (Self::w(k, r), Self::dw(k, r))
    }

    /// `W` and `W'(r)/r` from `r²`.
    #[inline]
    fn w_and_factor(k: &Kernel, r2: Real) -> (Real, Real) {
        let r = r2.sqrt();
        if r == 0.0 {
            return (Self::w(k, 0.0), 0.0);
        }
        let (w, dw) = Self::w_dw(k, r);
        (w, dw / r)
    }
}

/// The paper's renormalised Gaussian, support `3h` (Eq 16).
pub enum Gaussian {}

impl Shape for Gaussian {
    #[inline]
    fn w(k: &Kernel, r: Real) -> Real {
        let q = r * k.inv_h;
        if q >= 3.0 {
            0.0
        } else {
            k.norm * ((-q * q).exp() - GAUSS_C0)
        }
    }

    #[inline]
    fn dw(k: &Kernel, r: Real) -> Real {
        let q = r * k.inv_h;
        if q >= 3.0 {
            0.0
        } else {
            -2.0 * q * (-q * q).exp() * (k.norm * k.inv_h)
        }
    }

    #[inline]
    fn w_dw(k: &Kernel, r: Real) -> (Real, Real) {
        let q = r * k.inv_h;
        if q >= 3.0 {
            return (0.0, 0.0);
        }
        let e = (-q * q).exp();
        (k.norm * (e - GAUSS_C0), -2.0 * q * e * k.norm * k.inv_h)
    }

    #[inline]
    fn w_and_factor(k: &Kernel, r2: Real) -> (Real, Real) {
        let q2 = r2 * k.inv_h * k.inv_h;
        if q2 >= 9.0 {
            return (0.0, 0.0);
        }
        let e = (-q2).exp();
        (
            k.norm * (e - GAUSS_C0),
            -2.0 * e * k.norm * k.inv_h * k.inv_h,
        )
    }
}

/// Wendland C2, support `2h`.
pub enum WendlandC2 {}

impl Shape for WendlandC2 {
    #[inline]
    fn w(k: &Kernel, r: Real) -> Real {
        let q = r * k.inv_h;
        if q >= 2.0 {
            0.0
        } else {
            let t = 1.0 - 0.5 * q;
            let t2 = t * t;
            k.norm * t2 * t2 * (2.0 * q + 1.0)
        }
    }

    #[inline]
    fn dw(k: &Kernel, r: Real) -> Real {
        let q = r * k.inv_h;
        if q >= 2.0 {
            0.0
        } else {
            let t = 1.0 - 0.5 * q;
            -5.0 * q * t * t * t * (k.norm * k.inv_h)
        }
    }
}

/// Cubic B-spline, support `2h`.
pub enum CubicSpline {}

impl Shape for CubicSpline {
    #[inline]
    fn w(k: &Kernel, r: Real) -> Real {
        let q = r * k.inv_h;
        if q >= 2.0 {
            0.0
        } else if q >= 1.0 {
            let t = 2.0 - q;
            k.norm * 0.25 * t * t * t
        } else {
            k.norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        }
    }

    #[inline]
    fn dw(k: &Kernel, r: Real) -> Real {
        let q = r * k.inv_h;
        let scale = k.norm * k.inv_h;
        if q >= 2.0 {
            0.0
        } else if q >= 1.0 {
            let t = 2.0 - q;
            -0.75 * t * t * scale
        } else {
            (-3.0 * q + 2.25 * q * q) * scale
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [KernelKind; 3] = [
        KernelKind::Gaussian,
        KernelKind::WendlandC2,
        KernelKind::CubicSpline,
    ];

    /// Radial quadrature of `∫ f(r) 2πr dr` over the support.
    fn radial_integral(k: &Kernel, f: impl Fn(Real) -> Real) -> Real {
        let n = 20_000;
        let dr = k.support() / n as Real;
        (0..n)
            .map(|i| (i as Real + 0.5) * dr)
            .map(|r| f(r) * 2.0 * PI * r * dr)
            .sum()
    }

    #[test]
    fn the_kernel_exp_is_within_a_few_ulp_of_the_library_one() {
        let n = 200_000;
        let mut worst: Real = 0.0;
        for i in 0..=n {
            let x = -9.0 * i as Real / n as Real;
            let (fast, exact) = (exp_kernel(x), x.exp());
            worst = worst.max(((fast - exact) / exact).abs());
        }
        assert!(worst < 4e-16, "largest relative error {worst:e}");
        assert_eq!(exp_kernel(0.0), 1.0);
        for x in [-50.0, -300.0, -700.0] {
            let (fast, exact) = (exp_kernel(x), Real::exp(x));
            assert!(((fast - exact) / exact).abs() < 4e-16, "{x}");
        }
    }

    #[test]
    fn kernels_integrate_to_one() {
        for kind in KINDS {
            let k = Kernel::new(kind, 0.7);
            let total = radial_integral(&k, |r| k.w(r));
            assert!((total - 1.0).abs() < 1e-6, "{kind:?}: {total}");
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        for kind in KINDS {
            let k = Kernel::new(kind, 0.5);
            for i in 1..40 {
                let r = k.support() * i as Real / 41.0;
                let eps = 1e-6;
                let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
                assert!(
                    (fd - k.dw(r)).abs() < 1e-5 * k.w(0.0).max(1.0),
                    "{kind:?} r={r}"
                );
                let (w, dw) = k.w_dw(r);
                assert_eq!((w, dw), (k.w(r), k.dw(r)));
                let (w2, factor) = k.w_and_factor(r * r);
                assert!(
                    (w2 - w).abs() <= 1e-12 * k.w(0.0)
                        && (factor * r - dw).abs() <= 1e-9 * dw.abs().max(1.0)
                );
            }
        }
    }

    #[test]
    fn kernels_vanish_at_support_and_gradient_moment_is_minus_one() {
        for kind in KINDS {
            let k = Kernel::new(kind, 1.0);
            assert!(k.w(k.support()).abs() < 1e-12);
            // ∫ r dW/dr dA = -d (=-2 in 2D): the moment that makes gradients consistent.
            let m = radial_integral(&k, |r| r * k.dw(r));
            assert!((m + 2.0).abs() < 1e-5, "{kind:?}: {m}");
        }
    }
}
