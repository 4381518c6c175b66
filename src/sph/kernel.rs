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
        let q = r * self.inv_h;
        match self.kind {
            KernelKind::Gaussian => {
                if q >= 3.0 {
                    0.0
                } else {
                    self.norm * ((-q * q).exp() - GAUSS_C0)
                }
            }
            KernelKind::WendlandC2 => {
                if q >= 2.0 {
                    0.0
                } else {
                    let t = 1.0 - 0.5 * q;
                    let t2 = t * t;
                    self.norm * t2 * t2 * (2.0 * q + 1.0)
                }
            }
            KernelKind::CubicSpline => {
                if q >= 2.0 {
                    0.0
                } else if q >= 1.0 {
                    let t = 2.0 - q;
                    self.norm * 0.25 * t * t * t
                } else {
                    self.norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
                }
            }
        }
    }

    /// `dW/dr` (negative inside the support). `∇_i W_ij = dw(r) r_ij / r`.
    #[inline]
    pub fn dw(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        let scale = self.norm * self.inv_h;
        match self.kind {
            KernelKind::Gaussian => {
                if q >= 3.0 {
                    0.0
                } else {
                    -2.0 * q * (-q * q).exp() * scale
                }
            }
            KernelKind::WendlandC2 => {
                if q >= 2.0 {
                    0.0
                } else {
                    let t = 1.0 - 0.5 * q;
                    -5.0 * q * t * t * t * scale
                }
            }
            KernelKind::CubicSpline => {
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
    }

    /// `W` and the gradient factor `W'(r)/r` (so that `∇_i W_ij = factor · r_ij`) from the
    /// squared distance: the Gaussian needs neither a square root nor a division.
    #[inline]
    pub fn w_and_factor(&self, r2: Real) -> (Real, Real) {
        if let KernelKind::Gaussian = self.kind {
            let q2 = r2 * self.inv_h * self.inv_h;
            if q2 >= 9.0 {
                return (0.0, 0.0);
            }
            let e = (-q2).exp();
            return (
                self.norm * (e - GAUSS_C0),
                -2.0 * e * self.norm * self.inv_h * self.inv_h,
            );
        }
        let r = r2.sqrt();
        if r == 0.0 {
            return (self.w(0.0), 0.0);
        }
        let (w, dw) = self.w_dw(r);
        (w, dw / r)
    }

    /// Both `W(r)` and `dW/dr`, sharing the expensive part.
    #[inline]
    pub fn w_dw(&self, r: Real) -> (Real, Real) {
        if let KernelKind::Gaussian = self.kind {
            let q = r * self.inv_h;
            if q >= 3.0 {
                return (0.0, 0.0);
            }
            let e = (-q * q).exp();
            return (
                self.norm * (e - GAUSS_C0),
                -2.0 * q * e * self.norm * self.inv_h,
            );
        }
        (self.w(r), self.dw(r))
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
