//! The angles of a liquid lens at a fluid interface, from the contours: each cap of the lens
//! is fitted with a circle away from the triple points, the two circles meet at the triple
//! points, and the flat interface is fitted with a line beside each of them. The angle inside
//! each phase at a triple point is then the angle between the two interfaces that bound it.

use super::bodies::polygon_measures;
use super::contour::{closed_loops, indicator_grid, segments};
use crate::real::{Real, Vec2};
use crate::sph::kernel::Kernel;
use crate::sph::particles::Particles;

/// The three angles at the triple points, in degrees, averaged over the left and right one.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LensAngles {
    /// Inside the lens, between its two caps.
    pub lens: f64,
    /// Inside the upper phase, between the upper cap and the flat interface.
    pub upper: f64,
    /// Inside the lower phase, between the lower cap and the flat interface.
    pub lower: f64,
    /// Radii of the upper and lower caps' circles.
    pub radii: [f64; 2],
}

/// The angles at the triple points of Neumann's triangle, in degrees: `[lens, upper, lower]`
/// from the tensions of the interfaces lower–upper, lens–upper and lens–lower. The angle in
/// phase `k` is π minus the triangle's angle between the two interfaces that bound `k`.
pub fn neumann_angles(lower_upper: f64, lens_upper: f64, lens_lower: f64) -> [f64; 3] {
    let inside = |a: f64, b: f64, opposite: f64| {
        let cos = (a * a + b * b - opposite * opposite) / (2.0 * a * b);
        180.0 - cos.clamp(-1.0, 1.0).acos().to_degrees()
    };
    [
        inside(lens_upper, lens_lower, lower_upper),
        inside(lens_upper, lower_upper, lens_lower),
        inside(lens_lower, lower_upper, lens_upper),
    ]
}

/// A circle fitted to points (algebraic least squares: `x² + y² + D x + E y + F = 0`).
#[derive(Clone, Copy, Debug)]
struct Circle {
    centre: Vec2,
    radius: Real,
}

fn fit_circle(points: &[Vec2]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    // Normal equations of the linear fit, about the points' mean for conditioning.
    let mean = points.iter().copied().sum::<Vec2>() / points.len() as Real;
    let (mut a, mut b) = ([[0.0; 3]; 3], [0.0; 3]);
    for p in points {
        let d = *p - mean;
        let row = [d.x, d.y, 1.0];
        let rhs = -d.length_squared();
        for r in 0..3 {
            for c in 0..3 {
                a[r][c] += row[r] * row[c];
            }
            b[r] += row[r] * rhs;
        }
    }
    let [d, e, f] = solve3(a, b)?;
    let centre = Vec2::new(-0.5 * d, -0.5 * e);
    let r2 = centre.length_squared() - f;
    (r2 > 0.0).then(|| Circle {
        centre: centre + mean,
        radius: r2.sqrt(),
    })
}

/// Cramer's rule on a 3×3 system.
fn solve3(a: [[Real; 3]; 3], b: [Real; 3]) -> Option<[Real; 3]> {
    let det = |m: [[Real; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-300 {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(m) / d;
    }
    Some(x)
}

/// The two points where circles `a` and `b` meet, left one first.
fn intersections(a: Circle, b: Circle) -> Option<[Vec2; 2]> {
    let ab = b.centre - a.centre;
    let d = ab.length();
    if d == 0.0 || d > a.radius + b.radius || d < (a.radius - b.radius).abs() {
        return None;
    }
    let along = (a.radius * a.radius - b.radius * b.radius + d * d) / (2.0 * d);
    let off = (a.radius * a.radius - along * along).max(0.0).sqrt();
    let (u, n) = (ab / d, Vec2::new(-ab.y, ab.x) / d);
    let mid = a.centre + along * u;
    let (p, q) = (mid + off * n, mid - off * n);
    Some(if p.x <= q.x { [p, q] } else { [q, p] })
}

/// Direction of the least-squares line through `points` (along its larger spread), pointing
/// along `towards`.
fn line_direction(points: &[Vec2], towards: Vec2) -> Option<Vec2> {
    if points.len() < 2 {
        return None;
    }
    let mean = points.iter().copied().sum::<Vec2>() / points.len() as Real;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = *p - mean;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let dir = Vec2::new(angle.cos(), angle.sin());
    Some(if dir.dot(towards) < 0.0 { -dir } else { dir })
}

/// The angle between two directions, in degrees (0 to 180).
fn angle_between(a: Vec2, b: Vec2) -> f64 {
    a.perp_dot(b).atan2(a.dot(b)).abs().to_degrees() as f64
}

/// Measures the lens of phase `lens` lying on the interface between `lower` (below) and the
/// upper phase in the box `domain`. `None` when the contours do not give two caps and two
/// triple points.
pub fn lens_angles(
    p: &Particles,
    kernel: &Kernel,
    dx: Real,
    lens: u8,
    lower: u8,
    domain: (Vec2, Vec2),
) -> Option<LensAngles> {
    let spacing = 0.25 * dx;
    // Ghosts reach a little more than a support beyond the walls, and a support beyond them
    // the indicator is zero: the outline of a phase that touches the walls closes there.
    let margin = Vec2::splat(3.0 * kernel.support());
    let (lo, hi) = (domain.0 - margin, domain.1 + margin);
    let loop_of = |phase: u8| -> Option<Vec<Vec2>> {
        let grid = indicator_grid(p, phase, kernel, lo, hi, spacing);
        let mut loops = closed_loops(&segments(&grid));
        let area = |polygon: &[Vec2]| polygon_measures(polygon).0.abs();
        loops.sort_by(|a, b| area(b).total_cmp(&area(a)));
        loops.into_iter().next()
    };
    let Some(outline) = loop_of(lens) else {
        tracing::debug!("lens: no closed outline of the lens phase");
        return None;
    };
    let (left, right) = outline.iter().fold((outline[0], outline[0]), |(l, r), &q| {
        (if q.x < l.x { q } else { l }, if q.x > r.x { q } else { r })
    });
    // Caps: the outline away from the tips (where the kernel rounds the corners), split by
    // the chord between them.
    let margin = kernel.support();
    let chord = right - left;
    let (mut upper_cap, mut lower_cap) = (Vec::new(), Vec::new());
    for &q in &outline {
        if q.x < left.x + margin || q.x > right.x - margin {
            continue;
        }
        if chord.perp_dot(q - left) > 0.0 {
            upper_cap.push(q);
        } else {
            lower_cap.push(q);
        }
    }
    let (Some(up), Some(down)) = (fit_circle(&upper_cap), fit_circle(&lower_cap)) else {
        tracing::debug!(
            "lens: no circle through the caps ({} and {} points)",
            upper_cap.len(),
            lower_cap.len()
        );
        return None;
    };
    let Some([tl, tr]) = intersections(up, down) else {
        tracing::debug!("lens: the caps' circles {up:?} and {down:?} do not meet");
        return None;
    };
    // The flat interface beside each triple point: the lower phase's outline within one
    // chord's length outside the lens, near the triple point's height.
    let Some(flat) = loop_of(lower) else {
        tracing::debug!("lens: no closed outline of the lower phase");
        return None;
    };
    let half = 0.5 * chord.length();
    let beside = |t: Vec2, side: Real| -> Vec<Vec2> {
        flat.iter()
            .copied()
            .filter(|q| {
                let out = side * (q.x - t.x);
                out > margin && out < margin + half && (q.y - t.y).abs() < half
            })
            .collect()
    };
    let mut sums = [0.0; 3];
    for (t, side) in [(tl, -1.0), (tr, 1.0)] {
        let outward = Vec2::new(side, 0.0);
        let Some(flat_dir) = line_direction(&beside(t, side), outward) else {
            tracing::debug!("lens: no flat interface beside the triple point {t}");
            return None;
        };
        // Along each cap from the triple point: over the top for the upper cap, under the
        // bottom for the lower, i.e. towards the other triple point.
        let along = |c: Circle, upper: bool| {
            let r = t - c.centre;
            let ccw = Vec2::new(-r.y, r.x);
            // From the right point the upper cap runs counter-clockwise; from the left one,
            // clockwise; the lower cap the other way.
            if (side > 0.0) == upper { ccw } else { -ccw }
        };
        let (t_up, t_down) = (along(up, true), along(down, false));
        sums[0] += angle_between(t_up, t_down);
        sums[1] += angle_between(t_up, flat_dir);
        sums[2] += angle_between(t_down, flat_dir);
    }
    Some(LensAngles {
        lens: 0.5 * sums[0],
        upper: 0.5 * sums[1],
        lower: 0.5 * sums[2],
        radii: [up.radius, down.radius].map(|r| r as f64),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_neumann_angles_of_a_right_triangle() {
        let [lens, upper, lower] = neumann_angles(1.0, 0.8, 0.6);
        assert!((lens - 90.0).abs() < 1e-9);
        assert!((upper - 143.130_102).abs() < 1e-5);
        assert!((lower - 126.869_898).abs() < 1e-5);
        assert!((lens + upper + lower - 360.0).abs() < 1e-9);
    }

    /// A lens built on a lattice (R/Δx 40 for its half-chord 0.25 on y = 0.5) from the two
    /// circles of Neumann's right triangle measures those angles.
    #[test]
    fn a_constructed_lens_measures_its_angles() {
        use crate::sph::kernel::KernelKind;
        use crate::sph::physics::test_support::neighbours_and_density;
        let dx = 0.00625;
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * dx);
        let (a, y0) = (0.25, 0.5);
        let (r_up, r_low) = (a / 0.6, a / 0.8);
        let (c_up, c_low) = (
            Vec2::new(0.75, y0 - r_up * 0.8),
            Vec2::new(0.75, y0 + r_low * 0.6),
        );
        let (mut pos, mut phase) = (Vec::new(), Vec::new());
        for i in 0..240 {
            for j in 0..160 {
                let x = Vec2::new((i as Real + 0.5) * dx, (j as Real + 0.5) * dx);
                let in_lens = (x - c_up).length() < r_up && (x - c_low).length() < r_low;
                pos.push(x);
                phase.push(if in_lens { 2 } else { u8::from(x.y > y0) });
            }
        }
        let mut p = Particles::new(pos, phase, &[1.0, 1.0, 1.0]);
        neighbours_and_density(&mut p, &kernel);
        let domain = (Vec2::ZERO, Vec2::new(1.5, 1.0));
        let angles = lens_angles(&p, &kernel, dx, 2, 0, domain).expect("a lens");
        let [lens, upper, lower] = neumann_angles(1.0, 0.8, 0.6);
        // Measured 2026-12-16: +0.40°, -0.29°, -0.11°, radii -1.1 % and -0.5 % (at twice this
        // Δx: +2.0°, -1.5°, -0.6°: the lattice's staircase, not the fit).
        assert!((angles.lens - lens).abs() < 1.0, "{angles:?}");
        assert!((angles.upper - upper).abs() < 1.0, "{angles:?}");
        assert!((angles.lower - lower).abs() < 1.0, "{angles:?}");
        assert!((angles.radii[0] / r_up - 1.0).abs() < 0.02, "{angles:?}");
        assert!((angles.radii[1] / r_low - 1.0).abs() < 0.02, "{angles:?}");
    }

    #[test]
    fn a_circle_is_fitted_and_met() {
        let arc = |c: Vec2, r: Real, from: Real, to: Real| -> Vec<Vec2> {
            (0..=40)
                .map(|k| {
                    let a = from + (to - from) * k as Real / 40.0;
                    c + r * Vec2::new(a.cos(), a.sin())
                })
                .collect()
        };
        let a = fit_circle(&arc(Vec2::new(1.0, -0.2), 0.5, 0.3, 2.5)).unwrap();
        assert!((a.centre - Vec2::new(1.0, -0.2)).length() < 1e-4 && (a.radius - 0.5).abs() < 1e-4);
        let b = Circle {
            centre: Vec2::new(1.0, 0.4),
            radius: 0.5,
        };
        let [l, r] = intersections(a, b).unwrap();
        assert!((l - Vec2::new(0.6, 0.1)).length() < 1e-3, "{l}");
        assert!((r - Vec2::new(1.4, 0.1)).length() < 1e-3, "{r}");
    }
}
