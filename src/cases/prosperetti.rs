//! Prosperetti's (1981) exact small-amplitude solution for a standing capillary wave on the
//! interface of two fluids of the same kinematic viscosity, released from rest ("Motion of
//! two superposed viscous fluids", Phys. Fluids 24, 1217, as used by Popinet 2009 to test
//! surface-tension solvers):
//!
//! `a(t)/a0 = 4(1−4β)ν²k⁴ / (8(1−4β)ν²k⁴ + ω0²) · erfc(√(νk²t))
//!          + Σ_i z_i ω0² / (Z_i (z_i² − νk²)) · exp((z_i² − νk²) t) erfc(z_i √t)`,
//!
//! with `ω0² = σk³/(ρ1 + ρ2)`, `β = ρ1ρ2/(ρ1 + ρ2)²`, `z_i` the four roots of
//! `z⁴ − 4β√(νk²) z³ + 2(1 − 6β) νk² z² + 4(1 − 3β)(νk²)^{3/2} z + (1 − 4β)ν²k⁴ + ω0² = 0`
//! and `Z_i = Π_{j≠i} (z_j − z_i)`. The complementary error function of a complex argument
//! is taken through the Faddeeva function, `exp(z²t) erfc(z√t) = w(i z √t)`.

use std::f64::consts::PI;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A complex number: only what the solution needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Complex {
    pub re: f64,
    pub im: f64,
}

const fn c(re: f64, im: f64) -> Complex {
    Complex { re, im }
}

const I: Complex = c(0.0, 1.0);

impl Complex {
    fn real(re: f64) -> Complex {
        c(re, 0.0)
    }

    fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    fn exp(self) -> Complex {
        let r = self.re.exp();
        c(r * self.im.cos(), r * self.im.sin())
    }

    fn powi(self, n: u32) -> Complex {
        (0..n).fold(Complex::real(1.0), |p, _| p * self)
    }
}

impl Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        c(self.re + o.re, self.im + o.im)
    }
}

impl Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        c(self.re - o.re, self.im - o.im)
    }
}

impl Neg for Complex {
    type Output = Complex;
    fn neg(self) -> Complex {
        c(-self.re, -self.im)
    }
}

impl Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        c(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

impl Mul<f64> for Complex {
    type Output = Complex;
    fn mul(self, s: f64) -> Complex {
        c(self.re * s, self.im * s)
    }
}

impl Div for Complex {
    type Output = Complex;
    fn div(self, o: Complex) -> Complex {
        let d = o.re * o.re + o.im * o.im;
        c(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}

/// Terms of Weideman's rational series for the Faddeeva function.
const FADDEEVA_TERMS: usize = 32;

/// The Faddeeva function `w(z) = exp(−z²) erfc(−iz)` by Weideman's rational series
/// (Weideman 1994, SIAM J. Numer. Anal. 31, 1497) in the upper half plane, and
/// `w(z) = 2 exp(−z²) − w(−z)` below it, 32 terms (the tests hold it to 1e-10 of Dawson's
/// integral and `erfc` on the axes, and to its differential equation off them).
pub(crate) fn faddeeva(z: Complex) -> Complex {
    if z.im < 0.0 {
        return (-(z * z)).exp() * 2.0 - faddeeva(-z);
    }
    let &(l, ref a) = weideman_coefficients();
    let lz = Complex::real(l) - I * z;
    let ratio = (Complex::real(l) + I * z) / lz;
    // p = Σ_{k=1}^{N} a_k ratio^{k−1}, by Horner from the highest power.
    let p = a
        .iter()
        .rev()
        .fold(Complex::real(0.0), |p, &a| p * ratio + Complex::real(a));
    p * 2.0 / (lz * lz) + Complex::real(1.0 / PI.sqrt()) / lz
}

/// Weideman's `L = √(N/√2)` and `a_1 … a_N`, computed once:
/// `a_k = (1/2M) Σ_{j=−M+1}^{M−1} f(t_j) cos(π j k / M)`, `M = 2N`, `t_j = L tan(πj/2M)`,
/// `f(t) = exp(−t²)(L² + t²)`, the cosine transform of `f` on the mapped grid.
fn weideman_coefficients() -> &'static (f64, [f64; FADDEEVA_TERMS]) {
    static COEFFICIENTS: std::sync::OnceLock<(f64, [f64; FADDEEVA_TERMS])> =
        std::sync::OnceLock::new();
    COEFFICIENTS.get_or_init(|| {
        let n = FADDEEVA_TERMS;
        let m = 2 * n;
        let l = (n as f64 / 2f64.sqrt()).sqrt();
        let f = |j: usize| {
            let t = l * (PI * j as f64 / (2 * m) as f64).tan();
            (-t * t).exp() * (l * l + t * t)
        };
        let a = std::array::from_fn(|index| {
            let k = (index + 1) as f64;
            let sum: f64 = (1..m)
                .map(|j| 2.0 * f(j) * (PI * j as f64 * k / m as f64).cos())
                .sum();
            (f(0) + sum) / (2 * m) as f64
        });
        (l, a)
    })
}

/// The roots of the monic polynomial `z⁴ + c[0] z³ + c[1] z² + c[2] z + c[3]`
/// (Durand–Kerner's simultaneous iteration, which converges for distinct roots).
fn quartic_roots(coefficients: [Complex; 4]) -> [Complex; 4] {
    let poly = |z: Complex| {
        coefficients
            .iter()
            .fold(Complex::real(1.0), |p, &a| p * z + a)
    };
    // Start on a circle the size of the roots (Fujiwara's bound), off any symmetry axis.
    let bound = coefficients
        .iter()
        .enumerate()
        .map(|(k, a)| 2.0 * a.abs().powf(1.0 / (k + 1) as f64))
        .fold(1e-3, f64::max);
    let seed = c(0.4, 0.9);
    let mut roots = [0, 1, 2, 3].map(|k| seed.powi(k) * bound);
    for _ in 0..500 {
        let mut change: f64 = 0.0;
        for i in 0..4 {
            let mut denominator = Complex::real(1.0);
            for j in (0..4).filter(|&j| j != i) {
                denominator = denominator * (roots[i] - roots[j]);
            }
            let step = poly(roots[i]) / denominator;
            roots[i] = roots[i] - step;
            change = change.max(step.abs() / bound);
        }
        if change < 1e-15 {
            break;
        }
    }
    debug_assert!(
        roots.iter().all(|&z| poly(z).abs() <= 1e-9 * bound.powi(4)),
        "Durand–Kerner did not converge: {roots:?}"
    );
    roots
}

/// The standing capillary wave of wavenumber `k` between two fluids of densities `rho`
/// and one kinematic viscosity `nu`, under surface tension `sigma`, no gravity.
#[derive(Clone, Debug)]
pub(crate) struct CapillaryWave {
    /// Inviscid angular frequency `ω0`, 1/s.
    pub omega0: f64,
    nu_k2: f64,
    /// The weight of the `erfc(√(νk²t))` term.
    erfc_weight: f64,
    roots: [Complex; 4],
    /// `z_i ω0² / (Z_i (z_i² − νk²))`.
    weights: [Complex; 4],
}

impl CapillaryWave {
    pub(crate) fn new(sigma: f64, k: f64, rho: [f64; 2], nu: f64) -> Self {
        let omega0_sq = sigma * k.powi(3) / (rho[0] + rho[1]);
        let beta = rho[0] * rho[1] / (rho[0] + rho[1]).powi(2);
        let nu_k2 = nu * k * k;
        let s = nu_k2.sqrt();
        let roots = quartic_roots([
            Complex::real(-4.0 * beta * s),
            Complex::real(2.0 * (1.0 - 6.0 * beta) * nu_k2),
            Complex::real(4.0 * (1.0 - 3.0 * beta) * nu_k2 * s),
            Complex::real((1.0 - 4.0 * beta) * nu_k2 * nu_k2 + omega0_sq),
        ]);
        let weights = [0, 1, 2, 3].map(|i| {
            let z = roots[i];
            let root_product = (0..4)
                .filter(|&j| j != i)
                .fold(Complex::real(1.0), |p, j| p * (roots[j] - z));
            z * omega0_sq / (root_product * (z * z - Complex::real(nu_k2)))
        });
        let viscous = 4.0 * (1.0 - 4.0 * beta) * nu_k2 * nu_k2;
        CapillaryWave {
            omega0: omega0_sq.sqrt(),
            nu_k2,
            erfc_weight: viscous / (2.0 * viscous + omega0_sq),
            roots,
            weights,
        }
    }

    /// The amplitude at time `t ≥ 0` over the initial one.
    pub(crate) fn amplitude(&self, t: f64) -> f64 {
        let root_t = t.sqrt();
        // erfc(x) = exp(−x²) w(ix) for real x ≥ 0.
        let x = (self.nu_k2 * t).sqrt();
        let erfc = (-x * x).exp() * faddeeva(c(0.0, x)).re;
        let decay = (-self.nu_k2 * t).exp();
        let modes = (0..4).fold(Complex::real(0.0), |sum, i| {
            sum + self.weights[i] * faddeeva(I * self.roots[i] * root_t) * decay
        });
        self.erfc_weight * erfc + modes.re
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tolerance: f64) -> bool {
        (a - b).abs() <= tolerance * b.abs().max(1e-300)
    }

    /// On the real axis `w(x) = exp(−x²) + 2i/√π D(x)` (Dawson's integral D), on the
    /// imaginary axis `w(iy) = exp(y²) erfc(y)`; in the lower half plane the reflection;
    /// and everywhere `w′ = −2z w + 2i/√π` (checked by central differences).
    #[test]
    fn faddeeva_matches_dawson_erfc_and_its_equation() {
        let dawson = [
            (1.0, 0.538_079_506_912_768_4),
            (2.0, 0.301_340_388_923_791_96),
        ];
        for (x, d) in dawson {
            let w = faddeeva(c(x, 0.0));
            assert!(close(w.re, (-x * x).exp(), 1e-10), "{x}: {w:?}");
            assert!(close(w.im, 2.0 / PI.sqrt() * d, 1e-10), "{x}: {w:?}");
        }
        // e·erfc(1) and e⁴·erfc(2).
        assert!(close(
            faddeeva(c(0.0, 1.0)).re,
            0.427_583_576_155_807,
            1e-10
        ));
        assert!(close(
            faddeeva(c(0.0, 2.0)).re,
            0.255_395_676_310_505_7,
            1e-10
        ));
        assert!(close(faddeeva(c(0.0, 0.0)).re, 1.0, 1e-12));
        for z in [
            c(1.0, 1.0),
            c(-0.7, 0.3),
            c(0.5, -0.8),
            c(-2.0, -1.5),
            c(3.0, 0.2),
        ] {
            let h = 1e-5;
            let dw = (faddeeva(z + c(h, 0.0)) - faddeeva(z - c(h, 0.0))) * (0.5 / h);
            let rhs = -(z * faddeeva(z)) * 2.0 + c(0.0, 2.0 / PI.sqrt());
            assert!(
                (dw - rhs).abs() < 1e-7 * rhs.abs().max(1.0),
                "{z:?}: {dw:?} {rhs:?}"
            );
        }
    }

    #[test]
    fn quartic_roots_are_roots() {
        let coefficients = [c(-1.0, 0.0), c(2.0, 0.0), c(0.5, 0.0), c(230.0, 0.0)];
        for z in quartic_roots(coefficients) {
            let p = coefficients.iter().fold(c(1.0, 0.0), |p, &a| p * z + a);
            assert!(p.abs() < 1e-9 * 230.0, "{z:?}: {p:?}");
        }
    }

    /// The solution starts at the initial amplitude, at rest; with little viscosity it is
    /// `cos ω0 t` damped at about the free surface's `2νk²`.
    #[test]
    fn the_wave_starts_at_its_amplitude_and_is_lambs_when_nearly_inviscid() {
        let k = 2.0 * PI;
        for rho in [[1.0, 1.0], [1.0, 0.1]] {
            let wave = CapillaryWave::new(1.0, k, rho, 0.01);
            assert!(
                close(wave.amplitude(0.0), 1.0, 1e-9),
                "{}",
                wave.amplitude(0.0)
            );
            let dt = 1e-6;
            let slope = (wave.amplitude(dt) - wave.amplitude(0.0)) / dt;
            assert!(
                slope.abs() < 1e-2 * wave.omega0,
                "released from rest: {slope}"
            );
        }
        let nu = 1e-6;
        let wave = CapillaryWave::new(1.0, k, [1.0, 0.001], nu);
        for t in [0.1, 0.37, 1.0, 2.5] {
            let lamb = (wave.omega0 * t).cos() * (-2.0 * nu * k * k * t).exp();
            assert!(
                (wave.amplitude(t) - lamb).abs() < 2e-3,
                "{t}: {} {lamb}",
                wave.amplitude(t)
            );
        }
    }

    /// The oscillating root (`Re z < 0`, whose `erfc` tends to 2) is a weakly damped mode,
    /// `exp(s t)` with `s = z² − νk²`: its frequency within 3 % of ω0 (2.4 % below it: the
    /// viscous boundary layers shift it by a fraction of `√(νk²/ω0)` = 0.16) and its decay
    /// within 1 % of the free surface's 2νk². The case's estimator reads the mode's period off the solution from its
    /// start, to t = 2 at the case's sampling, and a damping rate within 3 % of the mode's,
    /// and those are the numbers the case reports as its references.
    #[test]
    fn the_wave_decays_as_its_normal_mode_and_gives_the_cases_reference() {
        use crate::cases::period::period_and_damping;
        let (k, nu) = (2.0 * PI, 0.01);
        let wave = CapillaryWave::new(1.0, k, [1.0, 0.1], nu);
        let z = wave
            .roots
            .iter()
            .copied()
            .find(|z| z.re < 0.0 && (*z * *z).im > 0.0)
            .expect("an oscillating root");
        let s = z * z - Complex::real(wave.nu_k2);
        assert!(
            close(s.im, wave.omega0, 0.03),
            "{s:?} against {}",
            wave.omega0
        );
        assert!(close(-s.re, 2.0 * nu * k * k, 0.01), "{s:?}");
        let samples: Vec<[f64; 2]> = (1..=400)
            .map(|n| n as f64 * 0.005)
            .map(|t| [t, wave.amplitude(t)])
            .collect();
        let (period, damping) = period_and_damping(&samples, "it").unwrap();
        assert!(
            close(period, 2.0 * PI / s.im, 2e-3),
            "{period} against {}",
            2.0 * PI / s.im
        );
        assert!(close(damping, -s.re, 0.03), "{damping} against {}", -s.re);
        assert!(close(period, 0.4286, 1e-3), "{period}");
        assert!(close(damping, 0.790, 5e-3), "{damping}");
    }
}
