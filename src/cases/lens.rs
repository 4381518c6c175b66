//! A liquid lens at a fluid interface (three phases): its angles at the triple points from
//! the contours, against Neumann's triangle of the scene's σ matrix.

use super::{CaseError, CaseOptions, CaseResult, EmbeddedScene, Progress, result};
use crate::analysis::lens::{LensAngles, lens_angles, neumann_angles};
use crate::real::vec2;

/// The shipped lens scene.
pub(crate) const LENS: EmbeddedScene = EmbeddedScene {
    file: "config/scenes/lens.toml",
    text: include_str!("../../config/scenes/lens.toml"),
};

/// Target: each angle within 3° of Neumann's (as a relative tolerance, 3° over the angle).
const TOLERANCE_DEGREES: f64 = 3.0;
/// The angles are averaged over the last part of the run, where the lens has settled.
const AVERAGE_FRACTION: f64 = 0.25;

/// `(time, angles)` at every output time the contours gave a lens.
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Track {
    samples: Vec<(f64, LensAngles)>,
}

/// Runs the lens to the scene's end and averages its angles over the last quarter.
pub(crate) fn run(opts: &CaseOptions, progress: Progress) -> Result<Vec<CaseResult>, CaseError> {
    let scene = LENS.load_scaled(super::Scale::Radius, opts)?;
    let names = scene.phase_names();
    let index = |name: &str| {
        names
            .iter()
            .position(|n| n == name)
            .map(|k| k as u8)
            .ok_or_else(|| CaseError::Measurement(format!("the lens case needs a phase `{name}`")))
    };
    let (lens, lower, upper) = (index("lens")?, index("lower")?, index("upper")?);
    let sigma = scene
        .sigma_matrix(LENS.file)
        .map_err(crate::SimulationError::from)?
        .ok_or_else(|| CaseError::Measurement("the lens case needs surface tension".into()))?;
    let pair = |a: u8, b: u8| sigma.get(a, b) as f64;
    let reference = neumann_angles(pair(lower, upper), pair(lens, upper), pair(lens, lower));
    let end = scene.numerics.end_time;
    let domain = (vec2(scene.domain.min), vec2(scene.domain.max));
    let (_, track, stats) = super::drive(scene, opts, progress, |sim, t, track: &mut Track| {
        let solver = sim.solver();
        let cfg = solver.config();
        let angles = lens_angles(solver.particles(), &cfg.kernel, cfg.dx, lens, lower, domain);
        if let Some(angles) = angles {
            track.samples.push((t, angles));
        }
        Ok(())
    })?;
    if let Some(path) = &opts.series {
        let rows = track.samples.iter().map(|(t, a)| {
            let [ru, rl] = a.radii;
            vec![*t, a.lens, a.upper, a.lower, ru, rl]
        });
        let header = "time,lens_angle,upper_angle,lower_angle,upper_radius,lower_radius";
        super::write_series(path, header, rows)?;
    }
    let window: Vec<&LensAngles> = track
        .samples
        .iter()
        .filter(|(t, _)| *t >= (1.0 - AVERAGE_FRACTION) * end - 1e-12)
        .map(|(_, a)| a)
        .collect();
    if window.is_empty() {
        return Err(CaseError::Measurement(
            "the contours gave no lens with two caps over the last quarter of the run".into(),
        ));
    }
    let mean =
        |f: fn(&LensAngles) -> f64| window.iter().map(|a| f(a)).sum::<f64>() / window.len() as f64;
    let measured = [mean(|a| a.lens), mean(|a| a.upper), mean(|a| a.lower)];
    let metrics = ["lens_angle", "upper_angle", "lower_angle"];
    Ok((0..3)
        .map(|k| {
            result(
                "lens",
                metrics[k],
                measured[k],
                reference[k],
                TOLERANCE_DEGREES / reference[k] * opts.tolerance_scale,
                &stats,
            )
        })
        .collect())
}
