//! Bubbles and droplets: the connected bodies of the dispersed phases, each a closed contour
//! of its phase indicator, with area, centroid, velocity, equivalent diameter, circularity.

use super::contour::{closed_loops, indicator_grid, segments};
use crate::real::{Real, Vec2};
use crate::sph::solver::Solver;

/// One bubble or droplet.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Phase index.
    pub phase: u8,
    /// Closed polygon, counter-clockwise.
    pub polygon: Vec<Vec2>,
    /// Enclosed area.
    pub area: Real,
    /// Area centroid of the polygon.
    pub centroid: Vec2,
    /// Volume-weighted mean velocity of the phase's particles inside the polygon.
    pub velocity: Vec2,
    /// Polygon perimeter.
    pub perimeter: Real,
    /// Stable ids of the phase's particles inside the polygon, ascending: what the tracker
    /// follows from frame to frame.
    pub particles: Vec<u32>,
}

impl Body {
    /// Diameter of the circle of the same area.
    pub fn equivalent_diameter(&self) -> Real {
        2.0 * (self.area / crate::real::PI).sqrt()
    }

    /// Perimeter of the equal-area circle over the perimeter (1 for a circle).
    pub fn circularity(&self) -> Real {
        2.0 * (crate::real::PI * self.area).sqrt() / self.perimeter
    }
}

/// The dispersed phases: every phase but the one with the most particles (the continuous one).
pub fn dispersed_phases(solver: &Solver, phase_count: usize) -> Vec<u8> {
    let p = solver.particles();
    let mut counts = vec![0usize; phase_count];
    for &ph in &p.phase[..p.n_fluid] {
        counts[ph as usize] += 1;
    }
    let continuous = (0..phase_count)
        .max_by_key(|&k| (counts[k], usize::MAX - k))
        .unwrap_or(0);
    (0..phase_count as u8)
        .filter(|&k| k as usize != continuous && counts[k as usize] > 0)
        .collect()
}

/// The bodies of `phases`, largest first; loops under two particle areas are indicator noise
/// and dropped. [`Simulation::bodies`](crate::Simulation::bodies) picks the phases.
pub fn bodies_of_phases(solver: &Solver, phases: &[u8]) -> Vec<Body> {
    let dx = solver.config().dx;
    let mut all: Vec<Body> = phases
        .iter()
        .flat_map(|&ph| bodies_of_phase(solver, ph, 2.0 * dx * dx))
        .collect();
    all.sort_by(|a, b| b.area.total_cmp(&a.area));
    all
}

/// The bodies of phase `phase`, largest first. Loops enclosing less than `min_area` are
/// indicator noise and dropped; so are holes (clockwise loops).
pub fn bodies_of_phase(solver: &Solver, phase: u8, min_area: Real) -> Vec<Body> {
    let p = solver.particles();
    let (mut lo, mut hi) = (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY));
    let members: Vec<usize> = (0..p.n_fluid).filter(|&i| p.phase[i] == phase).collect();
    for &i in &members {
        lo = lo.min(p.pos[i]);
        hi = hi.max(p.pos[i]);
    }
    if members.is_empty() {
        return Vec::new();
    }
    let kernel = solver.config().kernel;
    let margin = Vec2::splat(2.0 * kernel.support());
    let grid = indicator_grid(
        p,
        phase,
        &kernel,
        lo - margin,
        hi + margin,
        0.5 * solver.config().dx,
    );
    let mut bodies: Vec<Body> = closed_loops(&segments(&grid))
        .into_iter()
        .filter_map(|polygon| {
            let (area, centroid, perimeter) = polygon_measures(&polygon);
            (area >= min_area).then_some((polygon, area, centroid, perimeter))
        })
        .map(|(polygon, area, centroid, perimeter)| {
            let (lo, hi) = bounds(&polygon);
            let (mut volume, mut momentum) = (0.0, Vec2::ZERO);
            let mut particles = Vec::new();
            for &i in &members {
                let x = p.pos[i];
                if x.cmpge(lo).all() && x.cmple(hi).all() && contains(&polygon, x) {
                    let v = 1.0 / p.number_density[i];
                    volume += v;
                    momentum += v * p.vel[i];
                    particles.push(p.id[i]);
                }
            }
            particles.sort_unstable();
            let velocity = if volume > 0.0 {
                momentum / volume
            } else {
                Vec2::ZERO
            };
            Body {
                phase,
                polygon,
                area,
                centroid,
                velocity,
                perimeter,
                particles,
            }
        })
        .collect();
    bodies.sort_by(|a, b| b.area.total_cmp(&a.area));
    bodies
}

/// Signed area, area centroid and perimeter of a closed polygon.
pub(crate) fn polygon_measures(polygon: &[Vec2]) -> (Real, Vec2, Real) {
    let (mut twice_area, mut moment, mut perimeter) = (0.0, Vec2::ZERO, 0.0);
    for (k, &a) in polygon.iter().enumerate() {
        let b = polygon[(k + 1) % polygon.len()];
        let cross = a.x * b.y - b.x * a.y;
        twice_area += cross;
        moment += (a + b) * cross;
        perimeter += (b - a).length();
    }
    let area = 0.5 * twice_area;
    let centroid = if area != 0.0 {
        moment / (6.0 * area)
    } else {
        Vec2::ZERO
    };
    (area, centroid, perimeter)
}

fn bounds(polygon: &[Vec2]) -> (Vec2, Vec2) {
    polygon.iter().fold(
        (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY)),
        |(lo, hi), &q| (lo.min(q), hi.max(q)),
    )
}

/// Even-odd point-in-polygon test.
fn contains(polygon: &[Vec2], x: Vec2) -> bool {
    let mut inside = false;
    for (k, &a) in polygon.iter().enumerate() {
        let b = polygon[(k + 1) % polygon.len()];
        if (a.y > x.y) != (b.y > x.y) && x.x < a.x + (x.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_measures_and_containment() {
        let square = [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 2.0),
            Vec2::new(0.0, 2.0),
        ];
        let (area, centroid, perimeter) = polygon_measures(&square);
        assert_eq!(area, 4.0);
        assert_eq!(centroid, Vec2::new(1.0, 1.0));
        assert_eq!(perimeter, 8.0);
        assert!(contains(&square, Vec2::new(0.5, 1.5)));
        assert!(!contains(&square, Vec2::new(2.5, 1.0)));
    }
}
