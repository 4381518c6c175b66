//! Hysing et al. (2009) test case 1: a rising bubble's rise velocity, circularity and centroid.

use super::{CaseError, CaseOptions, CaseResult, EmbeddedScene, Progress, result};
use crate::analysis::phase_body;
use std::io::Write;

const SCENE: EmbeddedScene = EmbeddedScene {
    file: "config/scenes/hysing1.toml",
    text: include_str!("../../config/scenes/hysing1.toml"),
};
const RADIUS: f64 = 0.25;

/// Reference values (Hysing et al. 2009, test case 1).
const MAX_VELOCITY: f64 = 0.2417;
const MAX_VELOCITY_TIME: f64 = 0.921;
const MIN_CIRCULARITY: f64 = 0.9013;
const MIN_CIRCULARITY_TIME: f64 = 1.90;
const CENTROID_AT_3: f64 = 1.0813;

/// Time, rise velocity, circularity, centroid height and area at every output time.
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Track {
    series: Vec<[f64; 5]>,
}

/// Runs the bubble, sampling every output interval, and compares the five numbers.
/// Tolerances: 3 % on the maxima/minima, 1.5 % on the centroid, 10 % on the times.
pub(crate) fn run(opts: &CaseOptions, progress: Progress) -> Result<Vec<CaseResult>, CaseError> {
    let scene = SCENE.load(RADIUS, opts)?;
    let end = scene.numerics.end_time;
    let (_, track, stats) = super::drive(scene, opts, progress, |sim, t, track: &mut Track| {
        let gas = sim
            .phase_index("gas")
            .ok_or_else(|| CaseError::Measurement("hysing1 needs a phase named gas".into()))?;
        let body = phase_body::measure(sim.solver(), gas)
            .ok_or_else(|| CaseError::Measurement("the bubble vanished".into()))?;
        let (v, c) = (body.velocity.y as f64, body.contour.circularity() as f64);
        let centroid = body.centroid.y as f64;
        track.series.push([t, v, c, centroid, body.area as f64]);
        Ok(())
    })?;
    if let Some(path) = &opts.series {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "time,rise_velocity,circularity,centroid_y,area")?;
        for [t, v, c, y, a] in &track.series {
            writeln!(f, "{t},{v},{c},{y},{a}")?;
        }
    }
    let extremum = |column: usize, better: fn(f64, f64) -> bool| {
        track
            .series
            .iter()
            .fold((f64::NAN, 0.0), |(best, at), row| {
                if best.is_nan() || better(row[column], best) {
                    (row[column], row[0])
                } else {
                    (best, at)
                }
            })
    };
    let (vmax, t_vmax) = extremum(1, |a, b| a > b);
    let (cmin, t_cmin) = extremum(2, |a, b| a < b);
    let centroid = track.series.last().map_or(f64::NAN, |row| row[3]);
    let s = opts.tolerance_scale;
    let mut out = vec![
        result(
            "hysing1",
            "max_rise_velocity",
            vmax,
            MAX_VELOCITY,
            0.03 * s,
            &stats,
        ),
        result(
            "hysing1",
            "max_rise_velocity_time",
            t_vmax,
            MAX_VELOCITY_TIME,
            0.10 * s,
            &stats,
        ),
    ];
    // The circularity minimum and the centroid at t = 3 only exist for runs that get there.
    if end >= 2.2 {
        out.push(result(
            "hysing1",
            "min_circularity",
            cmin,
            MIN_CIRCULARITY,
            0.03 * s,
            &stats,
        ));
        out.push(result(
            "hysing1",
            "min_circularity_time",
            t_cmin,
            MIN_CIRCULARITY_TIME,
            0.10 * s,
            &stats,
        ));
    }
    if (end - 3.0).abs() < 1e-9 {
        out.push(result(
            "hysing1",
            "centroid_height_t3",
            centroid,
            CENTROID_AT_3,
            0.015 * s,
            &stats,
        ));
    }
    Ok(out)
}
