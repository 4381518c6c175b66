//! The droplet generator of `[[body]] droplets = {...}`: random sequential placement of
//! discs with log-normal diameters, seeded.

use super::{Circle, Droplets, SceneError};
use rand::{RngExt, SeedableRng};

/// Tries per droplet before the generator gives up.
const TRIES: usize = 20_000;

/// The discs of `spec`, largest first. `key` names the table in errors (`body.2.droplets`).
pub fn place(spec: &Droplets, file: &str, key: &str) -> Result<Vec<Circle>, SceneError> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let r = &spec.region;
    let (w, h) = (r.max[0] - r.min[0], r.max[1] - r.min[1]);
    let target = spec.volume_fraction * w * h;
    // Log-normal with mean `mean_diameter` and coefficient of variation `spread`.
    let s2 = (1.0 + spec.spread * spec.spread).ln();
    let mu = spec.mean_diameter.ln() - 0.5 * s2;
    let mut diameters = Vec::new();
    let mut area = 0.0;
    while area < target {
        let d = if s2 > 0.0 {
            (mu + s2.sqrt() * standard_normal(&mut rng)).exp()
        } else {
            spec.mean_diameter
        };
        area += std::f64::consts::PI * 0.25 * d * d;
        diameters.push(d);
    }
    diameters.sort_by(|a, b| b.total_cmp(a));
    let mut placed: Vec<Circle> = Vec::with_capacity(diameters.len());
    for (k, &d) in diameters.iter().enumerate() {
        let radius = 0.5 * d;
        let fits = w >= d && h >= d;
        let spot = fits.then(|| {
            (0..TRIES).find_map(|_| {
                let c = [
                    r.min[0] + radius + rng.random_range(0.0..=1.0) * (w - d),
                    r.min[1] + radius + rng.random_range(0.0..=1.0) * (h - d),
                ];
                let clear = placed.iter().all(|o| {
                    let (dx, dy) = (c[0] - o.center[0], c[1] - o.center[1]);
                    (dx * dx + dy * dy).sqrt() >= radius + o.radius + spec.min_gap
                });
                clear.then_some(c)
            })
        });
        let Some(center) = spot.flatten() else {
            let covered: f64 = placed
                .iter()
                .map(|c| std::f64::consts::PI * c.radius * c.radius)
                .sum();
            return Err(SceneError::Invalid {
                file: file.to_string(),
                key: key.to_string(),
                value: format!(
                    "volume_fraction = {}, min_gap = {}",
                    spec.volume_fraction, spec.min_gap
                ),
                allowed: format!(
                    "cannot place droplet {} of {} (diameter {d:.4}) with that gap after {TRIES} \
                     tries; the {k} placed cover {:.3} of the region: lower the volume fraction or \
                     the gap, or enlarge the region",
                    k + 1,
                    diameters.len(),
                    covered / (w * h)
                ),
            });
        };
        placed.push(Circle { center, radius });
    }
    Ok(placed)
}

/// A standard normal deviate (Box–Muller).
fn standard_normal(rng: &mut impl RngExt) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Rectangle;

    fn spec(fraction: f64, gap: f64, spread: f64) -> Droplets {
        Droplets {
            region: Rectangle {
                min: [0.0, 0.0],
                max: [1.0, 1.0],
            },
            mean_diameter: 0.05,
            spread,
            volume_fraction: fraction,
            min_gap: gap,
            seed: 7,
        }
    }

    #[test]
    fn droplets_cover_their_fraction_apart_and_inside() {
        let s = spec(0.2, 0.01, 0.3);
        let placed = place(&s, "f", "body.0.droplets").unwrap();
        let area: f64 = placed
            .iter()
            .map(|c| std::f64::consts::PI * c.radius * c.radius)
            .sum();
        // The last droplet overshoots the target by at most its own area.
        assert!((0.2..0.21).contains(&area), "covered {area}");
        for (k, a) in placed.iter().enumerate() {
            for c in 0..2 {
                assert!(a.center[c] - a.radius >= 0.0 && a.center[c] + a.radius <= 1.0);
            }
            for b in &placed[k + 1..] {
                let d = ((a.center[0] - b.center[0]).powi(2) + (a.center[1] - b.center[1]).powi(2))
                    .sqrt();
                assert!(d >= a.radius + b.radius + 0.01 - 1e-12);
            }
        }
        // Log-normal sizes: the mean diameter comes back, sizes differ, the seed repeats them.
        let mean = placed.iter().map(|c| 2.0 * c.radius).sum::<f64>() / placed.len() as f64;
        assert!((mean / 0.05 - 1.0).abs() < 0.1, "mean diameter {mean}");
        assert!(placed[0].radius > 1.2 * placed[placed.len() - 1].radius);
        let again = place(&s, "f", "body.0.droplets").unwrap();
        assert_eq!(again.len(), placed.len());
        assert!(again.iter().zip(&placed).all(|(a, b)| a.center == b.center));
    }

    #[test]
    fn a_fraction_that_cannot_be_placed_is_an_error_naming_the_key() {
        let e = place(&spec(0.7, 0.02, 0.0), "f", "body.3.droplets")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("body.3.droplets") && e.contains("cannot place"),
            "{e}"
        );
    }
}
