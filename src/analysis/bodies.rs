//! Bubbles and droplets: the connected bodies of the dispersed phases, each a closed contour
//! of its phase indicator, with area, centroid, velocity, equivalent diameter, circularity.

use super::contour::{IndicatorGrid, closed_loops, segments, spread};
use crate::real::{Real, Vec2};
use crate::sph::fields::ParticleKind;
use crate::sph::kernel::Kernel;
use crate::sph::particles::Particles;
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
///
/// A body is made of the phase's fluid (and solid) particles only: buffer particles of the
/// openings, walls and ghosts never are. The indicator is summed over the real particles
/// (Shepard-normalised, so it needs no ghosts to be 1 inside a phase up to a side) and is
/// outside beyond a non-periodic side, which closes a body that touches a side along the
/// side instead of joining it to its mirror image. Across a periodic side a body is one body: the
/// search covers half a domain more on each end, a body is kept in the copy whose centroid
/// lies in the domain, and its polygon is the unwrapped shape.
pub fn bodies_of_phase(solver: &Solver, phase: u8, min_area: Real) -> Vec<Body> {
    let p = solver.particles();
    let cfg = solver.config();
    let members: Vec<usize> = (0..p.n_fluid)
        .filter(|&i| p.phase[i] == phase && p.kind[i] != ParticleKind::Buffer)
        .collect();
    if members.is_empty() {
        return Vec::new();
    }
    let window = SearchWindow::new(solver, &members);
    let grid = window.indicator(p, phase, &cfg.kernel);
    let mut bodies: Vec<Body> = closed_loops(&segments(&grid))
        .into_iter()
        .filter_map(|polygon| {
            let (area, centroid, perimeter) = polygon_measures(&polygon);
            (area >= min_area && window.keeps(centroid))
                .then_some((polygon, area, centroid, perimeter))
        })
        .map(|(polygon, area, centroid, perimeter)| {
            let (lo, hi) = bounds(&polygon);
            let (mut volume, mut momentum) = (0.0, Vec2::ZERO);
            let mut particles = Vec::new();
            for &i in &members {
                let inside = window
                    .images(p.pos[i])
                    .any(|x| x.cmpge(lo).all() && x.cmple(hi).all() && contains(&polygon, x));
                if inside {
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

/// The box a body search samples the indicator over, on nodes aligned with the domain's
/// corner, and what the domain's sides make of it.
struct SearchWindow {
    lo: Vec2,
    hi: Vec2,
    spacing: Real,
    domain_lo: Vec2,
    domain_hi: Vec2,
    /// The domain's length along each periodic axis.
    period: [Option<Real>; 2],
    /// Along a periodic axis searched beyond its sides: a body is kept only in the copy
    /// whose centroid lies in the domain.
    wrapped: [bool; 2],
    support: Real,
}

impl SearchWindow {
    fn new(solver: &Solver, members: &[usize]) -> SearchWindow {
        let cfg = solver.config();
        let p = solver.particles();
        let b = &cfg.boundaries;
        let spacing = 0.5 * cfg.dx;
        let support = cfg.kernel.support();
        let margin = 2.0 * support;
        let (mut first, mut last) = (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY));
        for &i in members {
            first = first.min(p.pos[i]);
            last = last.max(p.pos[i]);
        }
        let (mut lo, mut hi) = (first - margin, last + margin);
        let mut period = [None; 2];
        let mut wrapped = [false; 2];
        for axis in 0..2 {
            let (a, z) = (b.lo[axis], b.hi[axis]);
            if b.periodic(axis) {
                let len = z - a;
                period[axis] = Some(len);
                // Clear of both sides, no body crosses one.
                if first[axis] - a < margin || z - last[axis] < margin {
                    wrapped[axis] = true;
                    lo[axis] = a - 0.5 * len;
                    hi[axis] = z + 0.5 * len;
                }
            } else {
                // One node beyond a side, where the indicator is outside.
                lo[axis] = lo[axis].max(a - spacing);
                hi[axis] = hi[axis].min(z + spacing);
            }
            // Nodes on the lattice `a + k spacing`, so that one sits on each side.
            lo[axis] = a + ((lo[axis] - a) / spacing).floor() * spacing;
            hi[axis] = a + ((hi[axis] - a) / spacing).ceil() * spacing;
        }
        SearchWindow {
            lo,
            hi,
            spacing,
            domain_lo: b.lo,
            domain_hi: b.hi,
            period,
            wrapped,
            support,
        }
    }

    /// `x` and its periodic images, those within a kernel support of the window.
    fn images(&self, x: Vec2) -> impl Iterator<Item = Vec2> + '_ {
        let shifts = |axis: usize| -> &'static [Real] {
            if self.period[axis].is_some() {
                &[0.0, -1.0, 1.0]
            } else {
                &[0.0]
            }
        };
        let (sx, sy) = (shifts(0), shifts(1));
        sx.iter()
            .flat_map(move |&kx| sy.iter().map(move |&ky| (kx, ky)))
            .map(move |(kx, ky)| {
                x + Vec2::new(
                    kx * self.period[0].unwrap_or(0.0),
                    ky * self.period[1].unwrap_or(0.0),
                )
            })
            .filter(move |q| {
                q.cmpge(self.lo - self.support).all() && q.cmple(self.hi + self.support).all()
            })
    }

    /// The copy of a body to keep: its centroid in the domain along each axis searched
    /// beyond its periodic sides.
    fn keeps(&self, centroid: Vec2) -> bool {
        (0..2).all(|axis| {
            !self.wrapped[axis]
                || (centroid[axis] >= self.domain_lo[axis] && centroid[axis] < self.domain_hi[axis])
        })
    }

    /// Phase `phase`'s indicator minus one half over the window, from the real particles and
    /// their periodic images: fluid and solid particles of the phase inside, everything else
    /// (other phases, walls, buffers) outside; beyond a non-periodic side, outside.
    fn indicator(&self, p: &Particles, phase: u8, kernel: &Kernel) -> IndicatorGrid {
        let h = self.spacing;
        let nx = ((self.hi.x - self.lo.x) / h).round() as usize + 1;
        let ny = ((self.hi.y - self.lo.y) / h).round() as usize + 1;
        let samples = (0..p.n_real()).flat_map(|j| {
            let member = p.phase[j] == phase
                && matches!(p.kind[j], ParticleKind::Fluid | ParticleKind::Solid);
            let vol = 1.0 / p.number_density[j];
            self.images(p.pos[j]).map(move |x| (x, vol, member))
        });
        let (num, den) = spread(kernel, self.lo, nx, ny, h, samples);
        // A node beyond a non-periodic side by more than round-off is outside, so far that
        // the contour between it and the node on the side crosses at the side.
        const BEYOND: Real = -1e9;
        let tol = 1e-9 * h;
        let f = (0..nx * ny)
            .map(|k| {
                let node = self.lo + Vec2::new((k % nx) as Real, (k / nx) as Real) * h;
                let beyond = (0..2).any(|axis| {
                    self.period[axis].is_none()
                        && (node[axis] < self.domain_lo[axis] - tol
                            || node[axis] > self.domain_hi[axis] + tol)
                });
                if beyond {
                    BEYOND
                } else if den[k] <= 0.0 {
                    -0.5
                } else {
                    num[k] / den[k] - 0.5
                }
            })
            .collect();
        IndicatorGrid {
            f,
            nx,
            ny,
            lo: self.lo,
            spacing: h,
        }
    }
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
