//! The 0.5 level of a phase's SPH-interpolated indicator on a fine grid, by marching squares:
//! its perimeter and enclosed area (Green's theorem over consistently oriented segments).

use crate::real::{Real, Vec2};
use crate::sph::kernel::Kernel;
use crate::sph::particles::Particles;

/// Perimeter and area of the region where a phase's indicator exceeds one half.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContourMeasure {
    /// Total length of the contour.
    pub perimeter: Real,
    /// Enclosed area.
    pub area: Real,
}

impl ContourMeasure {
    /// Circularity: perimeter of the equal-area circle over the contour perimeter.
    pub fn circularity(&self) -> Real {
        2.0 * (crate::real::PI * self.area).sqrt() / self.perimeter
    }
}

/// A phase's indicator minus one half, on a regular grid of nodes.
pub struct IndicatorGrid {
    /// Node values, row-major (`y * nx + x`); the contour is `f = 0`.
    pub f: Vec<Real>,
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Position of node (0, 0).
    pub lo: Vec2,
    /// Node spacing.
    pub spacing: Real,
}

/// One oriented piece of the contour inside a grid cell, inside (`f > 0`) on its left.
/// `from`/`to` name the grid edges its ends lie on, so pieces chain into closed loops.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    /// Grid edge of the start point.
    pub from: usize,
    /// Grid edge of the end point.
    pub to: usize,
    /// Start point.
    pub a: Vec2,
    /// End point.
    pub b: Vec2,
}

/// Samples phase `phase`'s SPH-interpolated indicator over the box `[lo, hi]` every
/// `spacing`. The box must enclose the body with a kernel support to spare so contours close.
pub fn indicator_grid(
    p: &Particles,
    phase: u8,
    kernel: &Kernel,
    lo: Vec2,
    hi: Vec2,
    spacing: Real,
) -> IndicatorGrid {
    let nx = ((hi.x - lo.x) / spacing).ceil() as usize + 1;
    let ny = ((hi.y - lo.y) / spacing).ceil() as usize + 1;
    let support = kernel.support();
    let samples = (0..p.len())
        .filter(|&j| {
            let x = p.pos[j];
            x.cmpge(lo - support).all() && x.cmple(hi + support).all()
        })
        .map(|j| (p.pos[j], 1.0 / p.number_density[j], p.phase[j] == phase));
    let (num, den) = spread(kernel, lo, nx, ny, spacing, samples);
    let f = num
        .iter()
        .zip(&den)
        .map(|(n, d)| if *d > 0.0 { n / d - 0.5 } else { -0.5 })
        .collect();
    IndicatorGrid {
        f,
        nx,
        ny,
        lo,
        spacing,
    }
}

/// The two sums of an indicator on the `nx × ny` nodes from `lo` every `spacing`: over the
/// samples `(position, volume, inside)`, `Σ V W` of those inside and `Σ V W` of all.
pub(crate) fn spread(
    kernel: &Kernel,
    lo: Vec2,
    nx: usize,
    ny: usize,
    spacing: Real,
    samples: impl IntoIterator<Item = (Vec2, Real, bool)>,
) -> (Vec<Real>, Vec<Real>) {
    let mut num = vec![0.0; nx * ny];
    let mut den = vec![0.0; nx * ny];
    let reach = (kernel.support() / spacing).ceil() as i64;
    for (x, vol, inside) in samples {
        let inside = if inside { vol } else { 0.0 };
        let cx = ((x.x - lo.x) / spacing).round() as i64;
        let cy = ((x.y - lo.y) / spacing).round() as i64;
        for gy in (cy - reach).max(0)..=(cy + reach).min(ny as i64 - 1) {
            for gx in (cx - reach).max(0)..=(cx + reach).min(nx as i64 - 1) {
                let node = lo + Vec2::new(gx as Real, gy as Real) * spacing;
                let w = kernel.w((node - x).length());
                if w > 0.0 {
                    let k = gy as usize * nx + gx as usize;
                    num[k] += inside * w;
                    den[k] += vol * w;
                }
            }
        }
    }
    (num, den)
}

/// Measures the contour of phase `phase` over the box `[lo, hi]`, sampled every `spacing`.
/// The box must enclose the body with a margin of a kernel support so that the contour closes.
pub fn measure_phase(
    p: &Particles,
    phase: u8,
    kernel: &Kernel,
    lo: Vec2,
    hi: Vec2,
    spacing: Real,
) -> ContourMeasure {
    let grid = indicator_grid(p, phase, kernel, lo, hi, spacing);
    measure_segments(&segments(&grid))
}

/// Perimeter and (Green's theorem) area of closed oriented segments.
pub fn measure_segments(segments: &[Segment]) -> ContourMeasure {
    let (mut perimeter, mut twice_area) = (0.0, 0.0);
    for s in segments {
        perimeter += (s.b - s.a).length();
        twice_area += s.a.x * s.b.y - s.b.x * s.a.y;
    }
    ContourMeasure {
        perimeter,
        area: 0.5 * twice_area,
    }
}

/// The oriented pieces of `{f > 0}`'s boundary, by marching squares.
pub fn segments(grid: &IndicatorGrid) -> Vec<Segment> {
    let IndicatorGrid {
        f,
        nx,
        ny,
        lo,
        spacing: h,
    } = grid;
    let (nx, ny, lo, h) = (*nx, *ny, *lo, *h);
    let node = |x: usize, y: usize| lo + Vec2::new(x as Real, y as Real) * h;
    // Horizontal edge from node k: 2k; vertical edge from node k: 2k + 1.
    let mut out = Vec::new();
    for y in 0..ny - 1 {
        for x in 0..nx - 1 {
            let k = y * nx + x;
            // Corners counter-clockwise: (x,y), (x+1,y), (x+1,y+1), (x,y+1).
            let v = [f[k], f[k + 1], f[k + nx + 1], f[k + nx]];
            let c = [
                node(x, y),
                node(x + 1, y),
                node(x + 1, y + 1),
                node(x, y + 1),
            ];
            let edge_ids = [2 * k, 2 * (k + 1) + 1, 2 * (k + nx), 2 * k + 1];
            // (edge, point, whether the edge runs from inside to outside going round the cell)
            let mut crossings = [(0, Vec2::ZERO, false); 4];
            let mut count = 0;
            for e in 0..4 {
                let (a, b) = (v[e], v[(e + 1) % 4]);
                if (a > 0.0) != (b > 0.0) {
                    let t = a / (a - b);
                    crossings[count] = (edge_ids[e], c[e] + (c[(e + 1) % 4] - c[e]) * t, a > 0.0);
                    count += 1;
                }
            }
            let pairs: &[(usize, usize)] = match count {
                2 => &[(0, 1)],
                // Saddle: when the centre has corner 0's sign, corners 1 and 3 are cut off alone.
                4 => {
                    let centre = v.iter().sum::<Real>() / 4.0;
                    if (centre > 0.0) == (v[0] > 0.0) {
                        &[(0, 1), (2, 3)]
                    } else {
                        &[(0, 3), (1, 2)]
                    }
                }
                _ => &[],
            };
            for &(s, t) in pairs {
                // Inside on the left: a piece leaves the cell's inside through the edge that
                // runs inside → outside counter-clockwise. (Exact, also where f = 0 at a node.)
                let (p1, p2) = if crossings[s].2 {
                    (crossings[s], crossings[t])
                } else {
                    (crossings[t], crossings[s])
                };
                out.push(Segment {
                    from: p1.0,
                    to: p2.0,
                    a: p1.1,
                    b: p2.1,
                });
            }
        }
    }
    out
}

/// Chains segments into closed polygons (counter-clockwise around insides, clockwise around
/// holes). Pieces that do not close (a body cut by the grid's edge) are dropped.
pub fn closed_loops(segments: &[Segment]) -> Vec<Vec<Vec2>> {
    let next: std::collections::HashMap<usize, usize> = segments
        .iter()
        .enumerate()
        .map(|(k, s)| (s.from, k))
        .collect();
    let mut used = vec![false; segments.len()];
    let mut loops = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        let mut polygon = Vec::new();
        let mut k = start;
        let closed = loop {
            used[k] = true;
            polygon.push(segments[k].a);
            match next.get(&segments[k].to) {
                Some(&n) if n == start => break true,
                Some(&n) if !used[n] => k = n,
                _ => break false,
            }
        };
        if closed && polygon.len() >= 3 {
            loops.push(polygon);
        }
    }
    loops
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_level_set_has_circle_measures() {
        let (n, h) = (101, 0.02);
        let lo = Vec2::splat(-1.0);
        let r0 = 0.6;
        let f: Vec<Real> = (0..n * n)
            .map(|k| r0 - (lo + Vec2::new((k % n) as Real, (k / n) as Real) * h).length())
            .collect();
        let grid = IndicatorGrid {
            f,
            nx: n,
            ny: n,
            lo,
            spacing: h,
        };
        let pieces = segments(&grid);
        let m = measure_segments(&pieces);
        let loops = closed_loops(&pieces);
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), pieces.len());
        let pi = crate::real::PI;
        assert!((m.perimeter / (2.0 * pi * r0) - 1.0).abs() < 2e-3, "{m:?}");
        assert!((m.area / (pi * r0 * r0) - 1.0).abs() < 2e-3, "{m:?}");
        assert!((m.circularity() - 1.0).abs() < 2e-3);
    }
}
