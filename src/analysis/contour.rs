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
    let nx = ((hi.x - lo.x) / spacing).ceil() as usize + 1;
    let ny = ((hi.y - lo.y) / spacing).ceil() as usize + 1;
    let mut num = vec![0.0; nx * ny];
    let mut den = vec![0.0; nx * ny];
    let reach = (kernel.support() / spacing).ceil() as i64;
    for j in 0..p.len() {
        let x = p.pos[j];
        if x.x < lo.x - kernel.support()
            || x.x > hi.x + kernel.support()
            || x.y < lo.y - kernel.support()
            || x.y > hi.y + kernel.support()
        {
            continue;
        }
        let vol = 1.0 / p.number_density[j];
        let inside = if p.phase[j] == phase { vol } else { 0.0 };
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
    let f: Vec<Real> = num
        .iter()
        .zip(&den)
        .map(|(n, d)| if *d > 0.0 { n / d - 0.5 } else { -0.5 })
        .collect();
    marching_squares(&f, nx, ny, lo, spacing)
}

/// Perimeter and area of `{f > 0}` from node values `f` on an `nx × ny` grid.
fn marching_squares(f: &[Real], nx: usize, ny: usize, lo: Vec2, h: Real) -> ContourMeasure {
    let mut perimeter = 0.0;
    let mut twice_area = 0.0;
    let node = |x: usize, y: usize| lo + Vec2::new(x as Real, y as Real) * h;
    for y in 0..ny - 1 {
        for x in 0..nx - 1 {
            // Corners counter-clockwise: (x,y), (x+1,y), (x+1,y+1), (x,y+1).
            let v = [
                f[y * nx + x],
                f[y * nx + x + 1],
                f[(y + 1) * nx + x + 1],
                f[(y + 1) * nx + x],
            ];
            let c = [
                node(x, y),
                node(x + 1, y),
                node(x + 1, y + 1),
                node(x, y + 1),
            ];
            let mut crossings = [Vec2::ZERO; 4];
            let mut count = 0;
            for e in 0..4 {
                let (a, b) = (v[e], v[(e + 1) % 4]);
                if (a > 0.0) != (b > 0.0) {
                    let t = a / (a - b);
                    crossings[count] = c[e] + (c[(e + 1) % 4] - c[e]) * t;
                    count += 1;
                }
            }
            let segments: &[(usize, usize)] = match count {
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
            for &(s, t) in segments {
                let (mut p1, mut p2) = (crossings[s], crossings[t]);
                // Orient with the inside ({f > 0}) on the left, by the bilinear gradient.
                let m = (0.5 * (p1 + p2) - c[0]) / h;
                let gx = (v[1] - v[0]) * (1.0 - m.y) + (v[2] - v[3]) * m.y;
                let gy = (v[3] - v[0]) * (1.0 - m.x) + (v[2] - v[1]) * m.x;
                let d = p2 - p1;
                if -d.y * gx + d.x * gy < 0.0 {
                    std::mem::swap(&mut p1, &mut p2);
                }
                perimeter += d.length();
                twice_area += p1.x * p2.y - p2.x * p1.y;
            }
        }
    }
    ContourMeasure {
        perimeter,
        area: 0.5 * twice_area,
    }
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
        let m = marching_squares(&f, n, n, lo, h);
        let pi = crate::real::PI;
        assert!((m.perimeter / (2.0 * pi * r0) - 1.0).abs() < 2e-3, "{m:?}");
        assert!((m.area / (pi * r0 * r0) - 1.0).abs() < 2e-3, "{m:?}");
        assert!((m.circularity() - 1.0).abs() < 2e-3);
    }
}
