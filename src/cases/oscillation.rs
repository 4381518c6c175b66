//! An oscillating drop: an elliptical drop relaxes towards a circle under surface tension and
//! overshoots, oscillating in its second mode. Its period is compared with Lamb's for a
//! cylindrical drop in another fluid (Lamb 1932, §275, in two dimensions):
//!
//! `ω0² = n (n² − 1) σ / ((ρ_in + ρ_out) R³)`, `n = 2`,
//!
//! with the viscous damping `γ` of the irrotational flow inside and outside the drop
//! (`γ = 2n ((n − 1) μ_in + (n + 1) μ_out) / ((ρ_in + ρ_out) R²)`, the energy it dissipates
//! over twice the energy it holds), so the period is `2π / √(ω0² − γ²)`. The estimate of `γ`
//! leaves out the boundary layer at the interface, where the inner and outer potential flows
//! slide past each other; with a light, nearly inviscid outer fluid that is small, but it is
//! not the reference of a target: the damping is measured and written beside the estimate,
//! the period is checked.
//!
//! The deformation is the drop's second moment, `D = Σ (x² − y²) / Σ (x² + y²)` about its
//! centroid over its particles (`(a² − b²) / (a² + b²)` for an ellipse); the period is
//! twice the mean time between its zero crossings, the damping the slope of `ln |D|` at its
//! extrema.

use super::period::period_and_damping;
use super::{CaseError, CaseOptions, CaseResult, EmbeddedScene, Progress, result};
use std::f64::consts::PI;

/// The shipped scene.
pub(crate) const OSCILLATING_DROP: EmbeddedScene = EmbeddedScene {
    file: "config/scenes/oscillating_drop.toml",
    text: include_str!("../../config/scenes/oscillating_drop.toml"),
};

/// Target: the period within 2 % of Lamb's.
const TOLERANCE: f64 = 0.02;
/// The mode.
const MODE: f64 = 2.0;

/// `(time, deformation)` at every output time, with the energies the series shows.
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Track {
    samples: Vec<[f64; 2]>,
    /// Kinetic energy of the liquid and of the gas, and σ times the drop's perimeter, J/m.
    energies: Vec<[f64; 3]>,
}

/// Lamb's angular frequency and the irrotational damping rate of mode [`MODE`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lamb {
    /// Inviscid angular frequency `ω0`, 1/s.
    pub omega0: f64,
    /// Amplitude damping rate `γ`, 1/s.
    pub damping: f64,
}

impl Lamb {
    /// For a drop of radius `radius` and σ `sigma`, `(density, viscosity)` inside and out.
    pub(crate) fn new(sigma: f64, radius: f64, inner: (f64, f64), outer: (f64, f64)) -> Self {
        let n = MODE;
        let rho = inner.0 + outer.0;
        Lamb {
            omega0: (n * (n * n - 1.0) * sigma / (rho * radius.powi(3))).sqrt(),
            damping: 2.0 * n * ((n - 1.0) * inner.1 + (n + 1.0) * outer.1)
                / (rho * radius * radius),
        }
    }

    /// The damped oscillation's period.
    pub(crate) fn period(&self) -> f64 {
        2.0 * PI / (self.omega0 * self.omega0 - self.damping * self.damping).sqrt()
    }
}

/// The drop's deformation `Σ (x² − y²) / Σ (x² + y²)` about its centroid.
fn deformation(points: impl Iterator<Item = [f64; 2]> + Clone) -> f64 {
    let n = points.clone().count().max(1) as f64;
    let (sx, sy) = points
        .clone()
        .fold((0.0, 0.0), |(sx, sy), [x, y]| (sx + x, sy + y));
    let (cx, cy) = (sx / n, sy / n);
    let (mut xx, mut yy) = (0.0, 0.0);
    for [x, y] in points {
        xx += (x - cx) * (x - cx);
        yy += (y - cy) * (y - cy);
    }
    (xx - yy) / (xx + yy)
}

/// Runs the drop to the scene's end and measures its period and damping.
pub(crate) fn run(opts: &CaseOptions, progress: Progress) -> Result<Vec<CaseResult>, CaseError> {
    let scene = OSCILLATING_DROP.load_scaled(super::Scale::Radius, opts)?;
    let radius = scene.characteristic.radius;
    let sigma = scene
        .surface_tension_coefficient()
        .ok_or_else(|| CaseError::Measurement("the drop needs surface tension".into()))?;
    let lamb = Lamb::new(
        sigma,
        radius,
        super::phase_properties(&scene, "oscillating_drop", "liquid")?,
        super::phase_properties(&scene, "oscillating_drop", "gas")?,
    );
    let (_, track, stats) = super::drive(scene, opts, progress, |sim, t, track: &mut Track| {
        let liquid = sim.phase_index("liquid").expect("the phase exists");
        let p = sim.solver().particles();
        let points = (0..p.n_fluid)
            .filter(move |&i| p.phase[i] == liquid)
            .map(move |i| [p.pos[i].x as f64, p.pos[i].y as f64]);
        track.samples.push([t, deformation(points)]);
        let kinetic = super::kinetic_energies(p, liquid);
        let perimeter = sim
            .bodies()
            .first()
            .map_or(f64::NAN, |b| b.perimeter as f64);
        track
            .energies
            .push([kinetic[0], kinetic[1], sigma * perimeter]);
        Ok(())
    })?;
    let (period, damping) = period_and_damping(&track.samples, "the drop's deformation")?;
    if let Some(path) = &opts.series {
        let d0 = track.samples.first().map_or(f64::NAN, |s| s[1]);
        let omega = 2.0 * PI / lamb.period();
        let rows = track
            .samples
            .iter()
            .zip(&track.energies)
            .map(|(&[t, d], e)| {
                // Lamb's oscillation from the first sample's deformation, damped at the estimate.
                let reference = d0 * (-lamb.damping * t).exp() * (omega * t).cos();
                vec![t, d, reference, e[0], e[1], e[2]]
            });
        let header = "time,deformation,deformation_reference,kinetic_energy_liquid,\
                      kinetic_energy_gas,surface_energy";
        super::write_series(path, header, rows)?;
    }
    tracing::info!(
        "damping rate {damping:.4} 1/s against the irrotational estimate {:.4} 1/s",
        lamb.damping
    );
    Ok(vec![
        result(
            "oscillating_drop",
            "period",
            period,
            lamb.period(),
            TOLERANCE * opts.tolerance_scale,
            &stats,
        ),
        damping_row(damping, lamb.damping, &stats),
    ])
}

/// The damping rate beside its irrotational estimate: a measurement, not a target (the
/// estimate leaves out the interface's boundary layer), so no tolerance bounds it.
fn damping_row(measured: f64, estimate: f64, stats: &super::RunStats) -> CaseResult {
    let unbounded = f64::INFINITY;
    result(
        "oscillating_drop",
        "damping_rate",
        measured,
        estimate,
        unbounded,
        stats,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ellipse's deformation is `(a² − b²) / (a² + b²)`.
    #[test]
    fn an_ellipse_of_points_has_its_deformation() {
        let (a, b) = (0.6, 0.4);
        let points: Vec<[f64; 2]> = (0..1000)
            .flat_map(|i| (0..1000).map(move |j| (i, j)))
            .map(|(i, j)| {
                [
                    -a + 2.0 * a * i as f64 / 999.0,
                    -b + 2.0 * b * j as f64 / 999.0,
                ]
            })
            .filter(|[x, y]| (x / a).powi(2) + (y / b).powi(2) <= 1.0)
            .collect();
        let d = deformation(points.iter().copied());
        let expected = (a * a - b * b) / (a * a + b * b);
        assert!((d / expected - 1.0).abs() < 1e-3, "{d} against {expected}");
    }

    /// Lamb's frequency of a drop in vacuum, and the damping rate 2 n (n − 1) ν / R².
    #[test]
    fn lambs_numbers() {
        let lamb = Lamb::new(2.0, 0.5, (1.0, 0.01), (0.0, 0.0));
        assert!((lamb.omega0 - (6.0 * 2.0 / 0.125f64).sqrt()).abs() < 1e-12);
        assert!((lamb.damping - 4.0 * 0.01 / 0.25).abs() < 1e-12);
    }
}
