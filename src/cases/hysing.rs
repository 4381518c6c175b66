//! Hysing et al. (2009) test cases 1 and 2: a rising bubble's rise velocity, circularity and
//! centroid against the benchmark's reference values.

use super::{CaseError, CaseOptions, CaseResult, EmbeddedScene, Progress, result};
use crate::analysis::phase_body;

const RADIUS: f64 = 0.25;

/// A test case: its scene, its reference values and how close a run must come.
pub(crate) struct Benchmark {
    name: &'static str,
    scene: EmbeddedScene,
    /// The (first) maximum of the rise velocity and its time.
    max_velocity: (f64, f64),
    /// The second maximum and its time, searched after `after` (test case 2 only); with it,
    /// the dip between the two maxima against the reference series' own.
    second_max_velocity: Option<(f64, f64, f64)>,
    /// The minimum circularity and its time.
    min_circularity: (f64, f64),
    /// The centroid height at t = 3.
    centroid_at_3: f64,
    /// Allowed relative errors: velocity extremes, circularity minimum, centroid, times.
    tolerance: Tolerances,
    /// TP2D's time series (`time,circularity,centroid_y,rise_velocity`), written beside the
    /// run's by `--series` for `bubbly plot` (src/cases/reference/README.md).
    reference_series: &'static str,
}

struct Tolerances {
    velocity: f64,
    circularity: f64,
    centroid: f64,
    time: f64,
}

/// Test case 1: ρ 1000/100, μ 10/1, σ 24.5 (the paper's reference values). Targets 3 % on
/// the extremes, 1.5 % on the centroid, 10 % on the times.
pub(crate) const CASE_1: Benchmark = Benchmark {
    name: "hysing1",
    scene: EmbeddedScene {
        file: "config/scenes/hysing1.toml",
        text: include_str!("../../config/scenes/hysing1.toml"),
    },
    max_velocity: (0.2417, 0.921),
    second_max_velocity: None,
    min_circularity: (0.9013, 1.90),
    centroid_at_3: 1.0813,
    tolerance: Tolerances {
        velocity: 0.03,
        circularity: 0.03,
        centroid: 0.015,
        time: 0.10,
    },
    reference_series: include_str!("reference/hysing1_tp2d.csv"),
};

/// Test case 2: ρ 1000/1, μ 10/0.1, σ 1.96. The references are TP2D's finest level (the
/// FeatFlow data, `c2g1l8`); the three groups agree on the first velocity maximum
/// (0.2502–0.2524 at t = 0.728–0.733), the second (0.2393–0.2440 at 1.98–2.07) and the
/// centroid at t = 3 (1.1249–1.1380), not on the circularity minimum (0.4647–0.5869, at 2.4
/// to 3), which comes after the skirts thin and break. Between the maxima TP2D's rise
/// velocity dips to 0.2249 at t = 1.44. Targets 5 % on the velocities (the dip's included),
/// the centroid and the first maximum's time, 20 % on the circularity and the other times.
pub(crate) const CASE_2: Benchmark = Benchmark {
    name: "hysing2",
    scene: EmbeddedScene {
        file: "config/scenes/hysing2.toml",
        text: include_str!("../../config/scenes/hysing2.toml"),
    },
    max_velocity: (0.2524, 0.7332),
    second_max_velocity: Some((0.2434, 2.0705, 1.2)),
    min_circularity: (0.5869, 2.4004),
    centroid_at_3: 1.1380,
    tolerance: Tolerances {
        velocity: 0.05,
        circularity: 0.20,
        centroid: 0.05,
        time: 0.05,
    },
    reference_series: include_str!("reference/hysing2_tp2d.csv"),
};

/// Width of the moving mean for the smoothed velocity maximum. The weakly compressible bubble
/// rings (an acoustic mode near 40 Hz, rms about 1.5 % of the rise velocity), and the raw
/// maximum of a noisy series sits on a noise spike; the reference curve is smooth.
const SMOOTHING_WINDOW: f64 = 0.05;

/// Time, rise velocity, circularity, centroid height and area at every output time.
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Track {
    series: Vec<[f64; 5]>,
}

/// Runs the bubble, sampling every output interval, and compares the numbers: those of the
/// reference table, plus the velocity maximum of the smoothed series and its time.
pub(crate) fn run(
    case: &Benchmark,
    opts: &CaseOptions,
    progress: Progress,
) -> Result<Vec<CaseResult>, CaseError> {
    let name = case.name;
    let scene = case.scene.load(RADIUS, opts)?;
    let (end, interval) = (scene.numerics.end_time, scene.numerics.output_interval);
    let (_, track, stats) = super::drive(scene, opts, progress, |sim, t, track: &mut Track| {
        let gas = sim
            .phase_index("gas")
            .ok_or_else(|| CaseError::Measurement(format!("{name} needs a phase named gas")))?;
        let body = phase_body::measure(sim.solver(), gas)
            .ok_or_else(|| CaseError::Measurement("the bubble vanished".into()))?;
        let (v, c) = (body.velocity.y as f64, body.contour.circularity() as f64);
        let centroid = body.centroid.y as f64;
        track.series.push([t, v, c, centroid, body.area as f64]);
        Ok(())
    })?;
    let reference = ReferenceSeries::parse(case.reference_series);
    if let Some(path) = &opts.series {
        let rows = track.series.iter().map(|&[t, v, c, y, a]| {
            let [c_ref, y_ref, v_ref] = reference.at(t).unwrap_or([f64::NAN; 3]);
            vec![t, v, v_ref, c, c_ref, y, y_ref, a]
        });
        let header = "time,rise_velocity,rise_velocity_reference,circularity,\
                      circularity_reference,centroid_y,centroid_y_reference,area";
        super::write_series(path, header, rows)?;
    }
    // The extreme of a column over the samples with `from < t <= until`, and its time.
    let extremum = |column: usize, from: f64, until: f64, better: fn(f64, f64) -> bool| {
        track
            .series
            .iter()
            .filter(|row| row[0] > from && row[0] <= until)
            .fold((f64::NAN, 0.0), |(best, at), row| {
                if best.is_nan() || better(row[column], best) {
                    (row[column], row[0])
                } else {
                    (best, at)
                }
            })
    };
    type Better = fn(f64, f64) -> bool;
    let (larger, smaller): (Better, Better) = (|a, b| a > b, |a, b| a < b);
    // The first maximum comes before the second's window opens.
    let first_until = case
        .second_max_velocity
        .map_or(f64::INFINITY, |(.., after)| after);
    let (vmax, t_vmax) = extremum(1, f64::NEG_INFINITY, first_until, larger);
    let early: Vec<[f64; 5]> = track
        .series
        .iter()
        .copied()
        .filter(|row| row[0] <= first_until)
        .collect();
    let (vmax_smooth, t_vmax_smooth) = smoothed_maximum(&early, interval);
    let (cmin, t_cmin) = extremum(2, f64::NEG_INFINITY, f64::INFINITY, smaller);
    let centroid = track.series.last().map_or(f64::NAN, |row| row[3]);
    let s = opts.tolerance_scale;
    let tol = &case.tolerance;
    let (v_ref, t_ref) = case.max_velocity;
    let mut out = vec![
        result(
            name,
            "max_rise_velocity",
            vmax,
            v_ref,
            tol.velocity * s,
            &stats,
        ),
        result(
            name,
            "max_rise_velocity_time",
            t_vmax,
            t_ref,
            tol.time * s,
            &stats,
        ),
        result(
            name,
            "max_rise_velocity_smoothed",
            vmax_smooth,
            v_ref,
            tol.velocity * s,
            &stats,
        ),
        result(
            name,
            "max_rise_velocity_smoothed_time",
            t_vmax_smooth,
            t_ref,
            tol.time * s,
            &stats,
        ),
    ];
    if let Some((v2_ref, t2_ref, after)) = case.second_max_velocity
        && end >= t2_ref + 0.2
    {
        let (v2, t2) = extremum(1, after, f64::INFINITY, larger);
        // The dip between the two maxima, the reference's between its own.
        let (dip, t_dip) = extremum(1, t_vmax, t2, smaller);
        let (dip_ref, t_dip_ref) = reference.velocity_minimum(t_ref, t2_ref);
        out.push(result(
            name,
            "dip_rise_velocity",
            dip,
            dip_ref,
            tol.velocity * s,
            &stats,
        ));
        out.push(result(
            name,
            "dip_rise_velocity_time",
            t_dip,
            t_dip_ref,
            tol.circularity.max(tol.time) * s,
            &stats,
        ));
        out.push(result(
            name,
            "second_max_rise_velocity",
            v2,
            v2_ref,
            tol.velocity * s,
            &stats,
        ));
        // The groups' second-maximum times differ by 4 %: held to the circularity's 20 %.
        out.push(result(
            name,
            "second_max_rise_velocity_time",
            t2,
            t2_ref,
            tol.circularity.max(tol.time) * s,
            &stats,
        ));
    }
    // The circularity minimum and the centroid at t = 3 only exist for runs that get there.
    let (c_ref, tc_ref) = case.min_circularity;
    if end >= tc_ref + 0.3 {
        out.push(result(
            name,
            "min_circularity",
            cmin,
            c_ref,
            tol.circularity * s,
            &stats,
        ));
        let time_tolerance = if case.second_max_velocity.is_some() {
            tol.circularity
        } else {
            tol.time
        };
        out.push(result(
            name,
            "min_circularity_time",
            t_cmin,
            tc_ref,
            time_tolerance * s,
            &stats,
        ));
    }
    if (end - 3.0).abs() < 1e-9 {
        out.push(result(
            name,
            "centroid_height_t3",
            centroid,
            case.centroid_at_3,
            tol.centroid * s,
            &stats,
        ));
    }
    Ok(out)
}

impl Benchmark {
    /// The case's scene.
    pub(crate) fn scene(&self) -> EmbeddedScene {
        self.scene
    }
}

/// A reference time series: rows of (time, circularity, centroid height, rise velocity).
struct ReferenceSeries {
    rows: Vec<[f64; 4]>,
}

impl ReferenceSeries {
    /// The embedded CSV (a header, then rows in time order).
    fn parse(text: &str) -> ReferenceSeries {
        let rows = text
            .lines()
            .skip(1)
            .map(|line| {
                let mut cells = line
                    .split(',')
                    .map(|c| c.trim().parse::<f64>().expect("a number"));
                std::array::from_fn(|_| cells.next().expect("four columns"))
            })
            .collect();
        ReferenceSeries { rows }
    }

    /// The smallest rise velocity of the rows with `from < t < until`, and its time.
    fn velocity_minimum(&self, from: f64, until: f64) -> (f64, f64) {
        self.rows
            .iter()
            .filter(|r| r[0] > from && r[0] < until)
            .fold((f64::INFINITY, f64::NAN), |best, r| {
                if r[3] < best.0 { (r[3], r[0]) } else { best }
            })
    }

    /// Circularity, centroid height and rise velocity at `t`, linear between the rows;
    /// `None` outside their span.
    fn at(&self, t: f64) -> Option<[f64; 3]> {
        let after = self.rows.iter().position(|r| r[0] >= t)?;
        let b = self.rows[after];
        if after == 0 {
            return (b[0] == t).then(|| [b[1], b[2], b[3]]);
        }
        let a = self.rows[after - 1];
        let f = (t - a[0]) / (b[0] - a[0]);
        Some(std::array::from_fn(|k| {
            a[k + 1] + f * (b[k + 1] - a[k + 1])
        }))
    }
}

/// The maximum of the rise velocity's centred moving mean over [`SMOOTHING_WINDOW`], and its
/// time. Near the ends of the series the window is cut to what exists on both sides.
fn smoothed_maximum(series: &[[f64; 5]], interval: f64) -> (f64, f64) {
    let half = (SMOOTHING_WINDOW / interval).round() as usize / 2;
    let mut best = (f64::NAN, 0.0);
    for i in 0..series.len() {
        let reach = half.min(i).min(series.len() - 1 - i);
        let window = &series[i - reach..=i + reach];
        let mean = window.iter().map(|row| row[1]).sum::<f64>() / window.len() as f64;
        if best.0.is_nan() || mean > best.0 {
            best = (mean, series[i][0]);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded TP2D series hold the reference table's numbers (the velocity maximum
    /// to the series' 0.005 s sampling), and read between their rows linearly.
    #[test]
    fn the_reference_series_agree_with_the_reference_values() {
        for case in [&CASE_1, &CASE_2] {
            let reference = ReferenceSeries::parse(case.reference_series);
            let (v, t) = case.max_velocity;
            let [_, _, v_at] = reference.at(t).unwrap();
            assert!(
                (v_at / v - 1.0).abs() < 1e-3,
                "{}: {v_at} against {v}",
                case.name
            );
            let [_, y3, _] = reference.at(3.0).unwrap();
            assert!(
                (y3 / case.centroid_at_3 - 1.0).abs() < 1e-4,
                "{}: {y3}",
                case.name
            );
            let (c, tc) = case.min_circularity;
            let [c_at, ..] = reference.at(tc).unwrap();
            assert!(
                (c_at / c - 1.0).abs() < 1e-3,
                "{}: {c_at} against {c}",
                case.name
            );
        }
        // Test case 2's dip between its maxima: TP2D's 0.2249 at t = 1.44.
        let reference = ReferenceSeries::parse(CASE_2.reference_series);
        let (v, t) = reference.velocity_minimum(CASE_2.max_velocity.1, 2.0705);
        assert!(
            (v - 0.224948).abs() < 1e-6 && (t - 1.44004).abs() < 1e-5,
            "{v} at {t}"
        );
        let reference = ReferenceSeries::parse("time,c,y,v\n0,1,0.5,0\n1,0.5,1.5,2\n");
        assert_eq!(reference.at(0.25), Some([0.875, 0.75, 0.5]));
        assert_eq!(reference.at(1.5), None);
    }

    #[test]
    fn smoothing_removes_a_single_spike_and_keeps_a_smooth_peak() {
        // A parabola peaking at t = 0.5 with one spike at t = 0.2 (the raw maximum), sampled
        // every 0.01.
        let series: Vec<[f64; 5]> = (0..=100)
            .map(|k| {
                let t = k as f64 * 0.01;
                let spike = if k == 20 { 0.3 } else { 0.0 };
                [t, 1.0 - (t - 0.5).powi(2) + spike, 1.0, 0.0, 0.0]
            })
            .collect();
        let (v, t) = smoothed_maximum(&series, 0.01);
        assert!((t - 0.5).abs() < 1e-12, "peak at {t}");
        // The 5-point mean of the parabola lies 2e-4 below its peak.
        assert!((v - (1.0 - 2e-4)).abs() < 1e-12, "{v}");
    }
}
