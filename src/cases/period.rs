//! The period and damping rate of a sampled decaying oscillation, as the dynamic cases (the
//! oscillating drop, the capillary wave) measure them, on the run and on a reference alike.

use super::CaseError;

/// The times at which a sampled series changes sign (linear between samples).
fn zero_crossings(samples: &[[f64; 2]]) -> Vec<f64> {
    samples
        .windows(2)
        .filter(|w| w[0][1] * w[1][1] < 0.0)
        .map(|w| {
            let ([t0, d0], [t1, d1]) = (w[0], w[1]);
            t0 + (t1 - t0) * d0 / (d0 - d1)
        })
        .collect()
}

/// The period (twice the mean spacing of the zero crossings) and the damping rate (the
/// least-squares slope of `ln |D|` at the largest `|D|` of each half period, the start's
/// included); an error naming `what` with fewer than three crossings.
pub(crate) fn period_and_damping(
    samples: &[[f64; 2]],
    what: &str,
) -> Result<(f64, f64), CaseError> {
    let crossings = zero_crossings(samples);
    if crossings.len() < 3 {
        return Err(CaseError::Measurement(format!(
            "{what} changed sign fewer than three times: no period"
        )));
    }
    let span = crossings[crossings.len() - 1] - crossings[0];
    let period = 2.0 * span / (crossings.len() - 1) as f64;
    let mut bounds = vec![f64::NEG_INFINITY];
    bounds.extend(&crossings);
    let extrema: Vec<[f64; 2]> = bounds
        .windows(2)
        .filter_map(|w| {
            samples
                .iter()
                .filter(|[t, _]| *t > w[0] && *t < w[1])
                .max_by(|a, b| a[1].abs().total_cmp(&b[1].abs()))
                .map(|&[t, d]| [t, d.abs().ln()])
        })
        .collect();
    let k = extrema.len() as f64;
    let (mt, ml) = extrema
        .iter()
        .fold((0.0, 0.0), |(a, b), [t, l]| (a + t / k, b + l / k));
    let (cov, var) = extrema.iter().fold((0.0, 0.0), |(c, v), [t, l]| {
        (c + (t - mt) * (l - ml), v + (t - mt) * (t - mt))
    });
    Ok((period, -cov / var))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A damped cosine sampled finely gives back its period and damping rate.
    #[test]
    fn a_damped_cosine_gives_its_period_and_damping() {
        let (omega, gamma) = (2.0 * PI / 0.9, 0.3);
        let samples: Vec<[f64; 2]> = (0..400)
            .map(|k| {
                let t = k as f64 * 0.01;
                [t, 0.1 * (-gamma * t).exp() * (omega * t).cos()]
            })
            .collect();
        let (period, damping) = period_and_damping(&samples, "it").unwrap();
        assert!((period / 0.9 - 1.0).abs() < 1e-3, "{period}");
        assert!((damping / gamma - 1.0).abs() < 0.02, "{damping}");
        assert!(
            period_and_damping(&samples[..60], "it").is_err(),
            "one crossing"
        );
    }
}
