//! Integral measures of all particles of one phase taken as one body (a single bubble):
//! area, centroid, mean velocity (Hysing et al. 2009 definitions) and contour circularity.

use super::contour::{ContourMeasure, measure_phase};
use crate::real::{Real, Vec2};
use crate::sph::solver::Solver;

/// Measures of a phase body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseBody {
    /// `Σ V_i` over the phase's particles.
    pub area: Real,
    /// Volume-weighted centroid.
    pub centroid: Vec2,
    /// Volume-weighted mean velocity (the rise velocity is its y component).
    pub velocity: Vec2,
    /// The 0.5 contour of the phase indicator.
    pub contour: ContourMeasure,
}

/// Measures phase `phase` of the solver's current state. `None` if the phase has no particles.
pub fn measure(solver: &Solver, phase: u8) -> Option<PhaseBody> {
    let p = solver.particles();
    let (mut area, mut moment, mut momentum) = (0.0, Vec2::ZERO, Vec2::ZERO);
    let (mut lo, mut hi) = (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY));
    for i in (0..p.n_fluid).filter(|&i| p.phase[i] == phase) {
        let vol = 1.0 / p.number_density[i];
        area += vol;
        moment += vol * p.pos[i];
        momentum += vol * p.vel[i];
        lo = lo.min(p.pos[i]);
        hi = hi.max(p.pos[i]);
    }
    if area == 0.0 {
        return None;
    }
    let kernel = solver.config().kernel;
    let margin = Vec2::splat(2.0 * kernel.support());
    let spacing = 0.5 * solver.config().dx;
    let contour = measure_phase(p, phase, &kernel, lo - margin, hi + margin, spacing);
    Some(PhaseBody {
        area,
        centroid: moment / area,
        velocity: momentum / area,
        contour,
    })
}
