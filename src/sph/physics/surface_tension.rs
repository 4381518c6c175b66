//! Two-phase CSF surface tension (Eqs 20–28): density-weighted colour gradient with the
//! corrected kernel gradient, reproducing-divergence curvature, force `-σ κ n |∇c|`.

use crate::real::{Mat2, Real, Vec2};
use crate::sph::fields::GhostMap;
use crate::sph::fields::{FieldId, FieldSpec, FieldType, GhostRule, Role};
use crate::sph::physics::correction::{SINGULAR_DET, invert_or_identity, outer};
use crate::sph::{neighbours::NeighbourList, particles::Particles};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Space dimension `d` in the curvature formula.
const DIM: Real = 2.0;

/// How the curvature `κ = ∇·n` is estimated from the normals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurvatureScheme {
    /// The paper's Eq 26: divergence with the corrected gradient, renormalised by
    /// `Σ |r| |∇W| V` over the neighbours that have a normal. Biased (+10 % or more) on the
    /// concave side where that neighbourhood is a thin curved band.
    Renormalised,
    /// Divergence corrected by the inverse moment matrix of the neighbours that have a normal:
    /// exact for a linearly varying normal field whatever the neighbourhood's shape.
    CorrectedDivergence,
}

/// The module's settings from the scene.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceTensionParams {
    /// Coefficient σ.
    pub sigma: Real,
    /// Curvature estimate.
    pub curvature: CurvatureScheme,
}

/// Colour-gradient magnitude `|∇c_i|` (real particles).
pub const COLOUR_GRADIENT: FieldSpec = FieldSpec {
    name: "colour_gradient",
    ty: FieldType::Real,
    role: Role::Scratch,
    ghosts: GhostRule::None,
    export: &[],
};

/// Unit normal out of the particle's phase, zero where none; ghosts hold their source's,
/// mirrored.
pub const INTERFACE_NORMAL: FieldSpec = FieldSpec {
    name: "interface_normal",
    ty: FieldType::Vec2,
    role: Role::Scratch,
    ghosts: GhostRule::Vector,
    export: &[],
};

/// Curvature κ_i (real particles): `+1/R` inside a circle of radius R, `-1/R` outside.
pub const CURVATURE: FieldSpec = FieldSpec {
    name: "curvature",
    ty: FieldType::Real,
    role: Role::Scratch,
    ghosts: GhostRule::None,
    export: &[],
};

/// The surface-tension module: exists only when the scene switches it on, and then adds its
/// three fields to the particles.
#[derive(Clone, Debug)]
pub struct SurfaceTension {
    /// Surface tension coefficient σ.
    pub sigma: Real,
    /// `|∇c|` below which a particle has no normal (`0.01/h`).
    threshold: Real,
    grad_c: FieldId<Real>,
    normal: FieldId<Vec2>,
    curvature: FieldId<Real>,
    /// Kernel-gradient correction `L_i` (work array of the normal pass, read by the
    /// curvature pass of the same evaluation).
    correction: Vec<Mat2>,
    scheme: CurvatureScheme,
}

/// What the momentum pass reads of the module: `a_i = -σ κ_i |∇c_i| n_i / ρ_i`.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceForce<'a> {
    sigma: Real,
    grad_c: &'a [Real],
    normal: &'a [Vec2],
    curvature: &'a [Real],
}

impl SurfaceForce<'_> {
    /// Acceleration of real particle `i` of density `rho`: `-σ κ n |∇c| / ρ`.
    #[inline]
    pub fn acceleration(&self, i: usize, rho: Real) -> Vec2 {
        -self.sigma * self.curvature[i] * self.grad_c[i] / rho * self.normal[i]
    }
}

impl SurfaceTension {
    /// Module with coefficient `sigma` for kernels of smoothing length `h`; adds its fields
    /// to `p`.
    pub fn new(sigma: Real, h: Real, scheme: CurvatureScheme, p: &mut Particles) -> Self {
        let (n, len) = (p.n_real(), p.len());
        SurfaceTension {
            scheme,
            sigma,
            threshold: 0.01 / h,
            grad_c: p.extra.add(COLOUR_GRADIENT, n),
            normal: p.extra.add(INTERFACE_NORMAL, len),
            curvature: p.extra.add(CURVATURE, n),
            correction: Vec::new(),
        }
    }

    /// The normals (real particles, then ghosts).
    pub fn normal<'a>(&self, p: &'a Particles) -> &'a [Vec2] {
        p.extra.get(self.normal)
    }

    /// The curvatures (real particles).
    pub fn curvature<'a>(&self, p: &'a Particles) -> &'a [Real] {
        p.extra.get(self.curvature)
    }

    /// The force's inputs, for the momentum pass.
    pub fn force<'a>(&self, p: &'a Particles) -> SurfaceForce<'a> {
        SurfaceForce {
            sigma: self.sigma,
            grad_c: p.extra.get(self.grad_c),
            normal: p.extra.get(self.normal),
            curvature: p.extra.get(self.curvature),
        }
    }

    /// Colour gradient, normals and correction matrices of the fluid particles, then ghost
    /// normals by their mirror maps.
    pub fn compute_normals(&mut self, p: &mut Particles, nl: &NeighbourList, maps: &[GhostMap]) {
        let n = p.n_fluid;
        self.correction.resize(n, Mat2::IDENTITY);
        let threshold = self.threshold;
        let (mut grad_c, mut normal) = (p.extra.take(self.grad_c), p.extra.take(self.normal));
        let q = &*p;
        (&mut grad_c[..n], &mut self.correction[..], &mut normal[..n])
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (grad_c, corr, normal))| {
                let p = q;
                let ph = p.phase[i];
                let nbrs = nl.of(i);
                let other = |j: usize| p.phase[j] != ph && p.kind[j].participation().interface;
                if !nbrs.iter().any(|&j| other(j as usize)) {
                    *grad_c = 0.0;
                    *normal = Vec2::ZERO;
                    return;
                }
                let pi = p.pos[i];
                let vol_i = 1.0 / p.number_density[i];
                let rho_i = p.density(i);
                let mut m = Mat2::ZERO;
                let mut g = Vec2::ZERO;
                for (&j, &factor) in nbrs.iter().zip(nl.factors(i)) {
                    if factor == 0.0 {
                        continue;
                    }
                    let j = j as usize;
                    let rij = pi - p.pos[j];
                    let grad = rij * factor;
                    let vol_j = 1.0 / p.number_density[j];
                    // M = Σ V_j ∇W ⊗ (r_j - r_i): the corrected gradient L ∇W with L = M⁻¹
                    // makes Σ V_j (f_j - f_i) L ∇W exact for linear f.
                    m += outer(grad * vol_j, -rij);
                    if other(j) {
                        let rho_j = p.density(j);
                        // (c_ij / 2) with Adami's density-weighted colour c_ij = 2ρ_i/(ρ_i+ρ_j).
                        let half_c = rho_i / (rho_i + rho_j);
                        g += (vol_i * vol_i + vol_j * vol_j) * half_c * grad;
                    }
                }
                *corr = invert_or_identity(m);
                let gc = *corr * g / vol_i;
                let len = gc.length();
                *grad_c = len;
                *normal = if len > threshold {
                    gc / len
                } else {
                    Vec2::ZERO
                };
            });
        p.extra.put(self.grad_c, grad_c);
        p.extra.put(self.normal, normal);
        p.extra.refresh_ghosts(self.normal, p.n_real(), maps);
    }

    /// Curvature of every fluid particle that has a normal, over the neighbours that have one
    /// (`+1/R` inside a circle, `-1/R` outside).
    pub fn compute_curvature(&self, p: &mut Particles, nl: &NeighbourList) {
        let (correction, scheme) = (&self.correction, self.scheme);
        let mut curvature = p.extra.take(self.curvature);
        let q = &*p;
        let normal = q.extra.get(self.normal);
        curvature[..q.n_fluid]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, kappa)| {
                let p = q;
                let ni = normal[i];
                if ni == Vec2::ZERO {
                    *kappa = 0.0;
                    return;
                }
                let pi = p.pos[i];
                let ph = p.phase[i];
                let l = correction[i];
                // Renormalised (Eq 26): d Σ (φ n_j - n_i)·∇ᶜW V_j / Σ |r| |∇ᶜW| V_j.
                let (mut num, mut den) = (0.0, 0.0);
                // Corrected divergence: tr(D M⁻¹), D = Σ V_j (φ n_j - n_i) ⊗ ∇W, M = Σ V_j (r_j - r_i) ⊗ ∇W.
                let (mut d, mut m) = (Mat2::ZERO, Mat2::ZERO);
                for (&j, &factor) in nl.of(i).iter().zip(nl.factors(i)) {
                    let j = j as usize;
                    let nj = normal[j];
                    if nj == Vec2::ZERO || factor == 0.0 {
                        continue;
                    }
                    let rij = pi - p.pos[j];
                    let grad = rij * factor;
                    let vol_j = 1.0 / p.number_density[j];
                    let phi = if p.phase[j] == ph { 1.0 } else { -1.0 };
                    let dn = phi * nj - ni;
                    match scheme {
                        CurvatureScheme::Renormalised => {
                            let g = l * grad;
                            num += dn.dot(g) * vol_j;
                            den += rij.length() * g.length() * vol_j;
                        }
                        CurvatureScheme::CorrectedDivergence => {
                            d += outer(dn * vol_j, grad);
                            m += outer(-rij * vol_j, grad);
                        }
                    }
                }
                *kappa = match scheme {
                    CurvatureScheme::Renormalised => {
                        if den > 0.0 {
                            DIM * num / den
                        } else {
                            0.0
                        }
                    }
                    CurvatureScheme::CorrectedDivergence => {
                        let det = m.determinant();
                        if det.is_finite() && det.abs() > SINGULAR_DET {
                            let g = d * m.inverse();
                            g.x_axis.x + g.y_axis.y
                        } else {
                            0.0
                        }
                    }
                };
            });
        p.extra.put(self.curvature, curvature);
    }

    /// Bytes held by the module's work array (its fields are counted with the particles).
    pub fn heap_bytes(&self) -> usize {
        self.correction.capacity() * size_of::<Mat2>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::PI;
    use crate::sph::kernel::{Kernel, KernelKind};

    /// Square lattice of spacing `dx` over `[-half, half]²`, jittered deterministically.
    fn lattice(dx: Real, half: Real, jitter: Real) -> Vec<Vec2> {
        let n = (2.0 * half / dx).round() as i64;
        let mut out = Vec::new();
        for a in 0..n {
            for b in 0..n {
                let wobble = Vec2::new(
                    ((a * 7 + b * 13) % 11) as Real / 11.0 - 0.5,
                    ((a * 5 + b * 3) % 7) as Real / 7.0 - 0.5,
                );
                out.push(
                    Vec2::new(
                        -half + (a as Real + 0.5) * dx,
                        -half + (b as Real + 0.5) * dx,
                    ) + jitter * dx * wobble,
                );
            }
        }
        out
    }

    /// Concentric rings of spacing `dx` out to `r_max`: a smooth circular interface.
    fn rings(dx: Real, r_max: Real) -> Vec<Vec2> {
        let mut out = Vec::new();
        let mut k = 0;
        loop {
            let r = (k as Real + 0.5) * dx;
            if r > r_max {
                return out;
            }
            let n = ((2.0 * PI * r / dx).round() as usize).max(1);
            for m in 0..n {
                let a = 2.0 * PI * (m as Real + 0.5 * (k % 2) as Real) / n as Real;
                out.push(r * Vec2::new(a.cos(), a.sin()));
            }
            k += 1;
        }
    }

    fn setup(pos: Vec<Vec2>, phase: Vec<u8>, kernel: &Kernel) -> (Particles, NeighbourList) {
        let mut p = Particles::new(pos, phase, &[1.0, 1.0]);
        let mut nl = NeighbourList::default();
        let lo = Vec2::splat(-10.0);
        nl.build(&p.pos, p.n_fluid, kernel.support(), lo, -lo);
        let mut sigma = vec![0.0; p.n_fluid];
        crate::sph::physics::density::number_density(&p.pos, &mut nl, kernel, &mut sigma);
        p.number_density = sigma;
        (p, nl)
    }

    /// A static droplet, off the lattice's centre on jittered particles: the production
    /// force pulls each half inwards by `2σ` per unit depth (`σ ∫ κ n ds` over a half
    /// circle), and the net force on the whole droplet is zero, as `∮ κ n ds = 0`.
    #[test]
    fn a_static_droplet_feels_no_net_surface_tension_force() {
        let (dx, radius, sigma) = (0.02, 0.25, 1.0);
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * dx);
        let centre = Vec2::new(0.013, -0.021);
        let pos = lattice(dx, 0.6, 0.3);
        let phase: Vec<u8> = pos
            .iter()
            .map(|x| u8::from((*x - centre).length() < radius))
            .collect();
        let (mut p, nl) = setup(pos, phase, &kernel);
        let mut st = SurfaceTension::new(
            sigma,
            kernel.h(),
            CurvatureScheme::CorrectedDivergence,
            &mut p,
        );
        st.compute_normals(&mut p, &nl, &[]);
        st.compute_curvature(&mut p, &nl);
        let force = st.force(&p);
        let (mut net, mut upper) = (Vec2::ZERO, Vec2::ZERO);
        for i in 0..p.n_fluid {
            let rho = p.density(i);
            // m a = ρ V a.
            let f = force.acceleration(i, rho) * rho / p.number_density[i];
            net += f;
            if p.pos[i].y > centre.y {
                upper += f;
            }
        }
        // Measured 2026-12-16: upper half -1.995 (against -2σ), net 1.6 % of 2σ (the CSF force is not
        // pairwise antisymmetric, so it is zero only to the discretisation error).
        let half = 2.0 * sigma;
        assert!((upper.y + half).abs() < 0.02 * half, "upper half: {upper}");
        assert!(net.length() < 0.025 * half, "net: {net} against {half}");
    }

    /// Mean curvature (times R) of the first rows inside and outside a circle of rings.
    fn circle_curvature(scheme: CurvatureScheme, dx: Real, radius: Real) -> (Real, Real) {
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * dx);
        let pos = rings(dx, 2.0 * radius);
        let phase: Vec<u8> = pos.iter().map(|x| u8::from(x.length() < radius)).collect();
        let (mut p, nl) = setup(pos, phase, &kernel);
        let mut st = SurfaceTension::new(1.0, kernel.h(), scheme, &mut p);
        st.compute_normals(&mut p, &nl, &[]);
        st.compute_curvature(&mut p, &nl);
        let (normal, curvature) = (st.normal(&p), st.curvature(&p));
        let (mut inside, mut outside) = (Vec::new(), Vec::new());
        for i in 0..p.n_fluid {
            let d = p.pos[i].length();
            if (d - radius).abs() < 1.5 * dx && normal[i] != Vec2::ZERO {
                if p.phase[i] == 1 {
                    inside.push(curvature[i])
                } else {
                    outside.push(curvature[i])
                }
                // Normals point out of the particle's phase.
                let radial = p.pos[i] / d;
                let expect = if p.phase[i] == 1 { radial } else { -radial };
                assert!(normal[i].dot(expect) > 0.95, "normal at {}", p.pos[i]);
            }
        }
        let mean = |v: &[Real]| v.iter().sum::<Real>() / v.len() as Real;
        (mean(&inside) * radius, mean(&outside) * radius)
    }

    #[test]
    fn curvature_of_a_circle_is_plus_and_minus_one_over_r() {
        // R/Δx = 15. The first rows sit at r = R ∓ Δx/2 or so, where 1/r differs from 1/R by
        // a few per cent: hence 8 % per side, and 2 % on the two sides' average.
        let (inside, outside) = circle_curvature(CurvatureScheme::CorrectedDivergence, 0.02, 0.3);
        assert!((inside - 1.0).abs() < 0.08, "inside κR = {inside}");
        assert!((outside + 1.0).abs() < 0.08, "outside κR = {outside}");
        assert!(
            (0.5 * (inside - outside) - 1.0).abs() < 0.02,
            "mean κR = {}",
            0.5 * (inside - outside)
        );
        // The paper's renormalised form: right sign, biased high inside (measured +13 %).
        let (inside, outside) = circle_curvature(CurvatureScheme::Renormalised, 0.02, 0.3);
        assert!(
            (inside - 1.0).abs() < 0.2,
            "renormalised inside κR = {inside}"
        );
        assert!(
            (outside + 1.0).abs() < 0.08,
            "renormalised outside κR = {outside}"
        );
    }
}
