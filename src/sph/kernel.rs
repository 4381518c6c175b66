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
    /// Multiplies the pair factors the density pass stores: `1/M` of the lattice the kernel
    /// was fitted to ([`Kernel::fitted_to_lattice`]), else 1.
    gradient_scale: Real,
}

/// `e^-9`: the Gaussian's value at the cut-off, subtracted so that `W(3h) = 0`.
const GAUSS_C0: Real = 1.234_098_040_866_796e-4;

/// `e^x` for the Gaussian's arguments (`x` in `[-9, 0]`, and any finite `x ≤ 0` down to
/// -700), inlined in the pair loops instead of a call into the C library. `x = (64k + j)
/// ln2/64 + r` with `|r| ≤ ln2/128` (Cody–Waite: `ln2/64` in two parts, the high one exact
/// in products with integers below 2^21), so `e^x = 2^k 2^(j/64) e^r`: `2^(j/64)` from a
/// table rounded to the nearest double, `e^r` by its Taylor polynomial of degree 5
/// (truncation below `r^6/6! < 4e-17`), `2^k` built in the exponent bits. Relative error at
/// most 6e-16 (a few units in the last place; the test measures it against the library's
/// `exp` over `[-9, 0]`).
#[inline(always)]
pub fn exp_kernel(x: Real) -> Real {
    const PER_LN2: Real = 64.0 * std::f64::consts::LOG2_E;
    // ln2/64 = STEP_HI + STEP_LO; STEP_HI has its low 21 bits zero.
    const STEP_HI: Real = 0.693_147_180_369_123_8 / 64.0;
    const STEP_LO: Real = 1.908_214_929_270_587_7e-10 / 64.0;
    // Adding and subtracting 1.5 · 2^52 rounds to the nearest integer in SSE2 arithmetic.
    const ROUND: Real = 6_755_399_441_055_744.0;
    let nf = (x * PER_LN2 + ROUND) - ROUND;
    let r = (x - nf * STEP_HI) - nf * STEP_LO;
    let n = nf as i64;
    let (k, j) = (n >> 6, (n & 63) as usize);
    let poly = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r / 120.0))));
    let scale = Real::from_bits(((k + 1023) as u64) << 52);
    EXP2_J64[j] * poly * scale
}

/// `2^(j/64)` for `j` in `0..64`, rounded to the nearest double (computed to 50 digits).
const EXP2_J64: [Real; 64] = [
    1.0,
    1.0108892860517005,
    1.0218971486541166,
    1.0330248790212284,
    1.0442737824274138,
    1.0556451783605572,
    1.0671404006768237,
    1.0787607977571199,
    1.0905077326652577,
    1.102382583307841,
    1.1143867425958924,
    1.1265216186082418,
    1.1387886347566916,
    1.1511892299529827,
    1.1637248587775775,
    1.1763969916502812,
    1.189207115002721,
    1.202156731452703,
    1.215247359980469,
    1.22848053610687,
    1.241857812073484,
    1.255380757024691,
    1.2690509571917332,
    1.2828700160787783,
    1.2968395546510096,
    1.3109612115247644,
    1.3252366431597413,
    1.339667524053303,
    1.3542555469368927,
    1.3690024229745905,
    1.383909881963832,
    1.3989796725383112,
    std::f64::consts::SQRT_2,
    1.42961333839197,
    1.4451808069770467,
    1.460917794180647,
    1.4768261459394993,
    1.4929077282912648,
    1.5091644275934228,
    1.5255981507445384,
    1.5422108254079407,
    1.559004400237837,
    1.5759808451078865,
    1.593142151342267,
    1.6104903319492543,
    1.6280274218573478,
    1.645755478153965,
    1.6636765803267364,
    1.681792830507429,
    1.7001063537185235,
    1.718619298122478,
    1.7373338352737062,
    1.7562521603732995,
    1.7753764925265212,
    1.7947090750031072,
    1.8142521755003989,
    1.8340080864093424,
    1.8539791250833855,
    1.8741676341103,
    1.8945759815869656,
    1.9152065613971474,
    1.9360617934922943,
    1.9571441241754002,
    1.978456026387951,
];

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
            gradient_scale: 1.0,
        }
    }

    /// This kernel with its pair gradients scaled by `1/M`, `M` the
    /// [lattice's gradient moment](Self::lattice_gradient_moment) at spacing `dx`: on the
    /// undisturbed lattice the discrete gradient is then exact for a linear field, and the
    /// Laplacians built on it (conduction, viscosity) exact for a quadratic one, as in the
    /// continuum. Without it, Wendland C2 at h = 1.6 Δx conducts heat 0.8 % too slowly at
    /// every resolution.
    pub fn fitted_to_lattice(self, dx: Real) -> Kernel {
        Kernel {
            gradient_scale: 1.0 / self.lattice_gradient_moment(dx),
            ..self
        }
    }

    /// What the density pass multiplies each stored pair factor `W'(r)/r` by.
    pub fn gradient_scale(&self) -> Real {
        self.gradient_scale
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

    /// `σ₀ = Σ_k W(|k| Δx)` over the square lattice of spacing `dx`, the particle's own
    /// point included: the number density summation gives on the undisturbed lattice. It is
    /// `1/Δx²` only up to the kernel's lattice error (Gaussian at h = 1.4 Δx: −3e-5;
    /// Wendland C2: +1.0 % at 1.3 Δx, +0.4 % at 1.6 Δx).
    pub fn lattice_number_density(&self, dx: Real) -> Real {
        let reach = (self.support / dx).ceil() as i64;
        let mut sum = 0.0;
        for i in -reach..=reach {
            for j in -reach..=reach {
                sum += self.w(dx * ((i * i + j * j) as Real).sqrt());
            }
        }
        sum
    }

    /// `M = -(1/σ₀) Σ_k (W'(r_k)/r_k) x_k²` over the square lattice of spacing `dx`
    /// (`r_k = |k| Δx`, `x_k = k_x Δx`, `σ₀` from [`Self::lattice_number_density`]): the
    /// first moment of the discrete gradient, `Σ_j V_j x_ji ⊗ ∇_i W_ij = M I`, and the second
    /// of the Laplacian. The continuum gives 1 (`∫ r W' dA = -2`); the lattice misses it by
    /// the kernel's lattice error (Gaussian at h = 1.4 Δx: 1 + 5e-5; Wendland C2: 0.964 at
    /// 1.3 Δx, 0.992 at 1.6 Δx).
    pub fn lattice_gradient_moment(&self, dx: Real) -> Real {
        let reach = (self.support / dx).ceil() as i64;
        let mut sum = 0.0;
        for i in -reach..=reach {
            for j in -reach..=reach {
                if i == 0 && j == 0 {
                    continue;
                }
                let r = dx * ((i * i + j * j) as Real).sqrt();
                let x = dx * i as Real;
                sum += self.dw(r) / r * x * x;
            }
        }
        -sum / self.lattice_number_density(dx)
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
            k.norm * (exp_kernel(-q * q) - GAUSS_C0)
        }
    }

    #[inline]
    fn dw(k: &Kernel, r: Real) -> Real {
        let q = r * k.inv_h;
        if q >= 3.0 {
            0.0
        } else {
            -2.0 * q * exp_kernel(-q * q) * (k.norm * k.inv_h)
        }
    }

    #[inline]
    fn w_dw(k: &Kernel, r: Real) -> (Real, Real) {
        let q = r * k.inv_h;
        if q >= 3.0 {
            return (0.0, 0.0);
        }
        let e = exp_kernel(-q * q);
        (k.norm * (e - GAUSS_C0), -2.0 * q * e * k.norm * k.inv_h)
    }

    #[inline]
    fn w_and_factor(k: &Kernel, r2: Real) -> (Real, Real) {
        let q2 = r2 * k.inv_h * k.inv_h;
        if q2 >= 9.0 {
            return (0.0, 0.0);
        }
        let e = exp_kernel(-q2);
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

    /// `W'(r)/r = -5 t³ σ/h²` with `t = 1 - q/2`: the `q` of `dW/dr` cancels the `r`, so no
    /// division. Without a branch: beyond the support `t` is clamped to 0, so both are zero
    /// (the factor `-0.0`, which every pass skips as it does `0.0`), and a list's pairs past
    /// the support (its skin) cost no mispredicted jump.
    #[inline]
    fn w_and_factor(k: &Kernel, r2: Real) -> (Real, Real) {
        let q = r2.sqrt() * k.inv_h;
        let t = (1.0 - 0.5 * q).max(0.0);
        let (t2, t3) = (t * t, t * t * t);
        (
            k.norm * t2 * t2 * (2.0 * q + 1.0),
            -5.0 * t3 * (k.norm * k.inv_h * k.inv_h),
        )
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
        assert!(worst < 6e-16, "largest relative error {worst:e}");
        assert_eq!(exp_kernel(0.0), 1.0);
        for x in [-50.0, -300.0, -700.0] {
            let (fast, exact) = (exp_kernel(x), Real::exp(x));
            assert!(((fast - exact) / exact).abs() < 6e-16, "{x}");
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
