//! A study's error against its cost, one PNG per metric: every choice a numbered point
//! (log-log: wall seconds per simulated second across, relative error up), the Pareto front
//! (no other choice both cheaper and closer) joined and ringed, the choices keyed below.

use super::raster_backend::{PLOTTERS_SIZE_PER_SCALE, RasterBackend};
use crate::render::raster::{Image, WHITE};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One choice's result on one metric.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The choice's number in the key (1-based, in the CSV's order).
    pub number: usize,
    /// Wall seconds per simulated second.
    pub cost: f64,
    /// Relative error (or the bounded quantity itself, for a metric with no reference).
    pub error: f64,
}

/// The points no other point dominates (at most the cost and the error, one of them less),
/// by rising cost.
pub fn front(points: &[Point]) -> Vec<Point> {
    let dominated = |p: &Point| {
        points.iter().any(|q| {
            q.cost <= p.cost && q.error <= p.error && (q.cost < p.cost || q.error < p.error)
        })
    };
    let mut front: Vec<Point> = points.iter().filter(|p| !dominated(p)).cloned().collect();
    front.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    front
}

/// Reads a study CSV and draws `pareto_<metric>.png` into `dir` for each metric.
pub fn draw_study(csv: &Path, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let text = std::fs::read_to_string(csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("{}: no column {name}", csv.display()))
    };
    let (c_choice, c_metric, c_error, c_cost) = (
        column("choice")?,
        column("metric")?,
        column("rel_error")?,
        column("wall_s_per_simulated_s")?,
    );
    let mut choices: Vec<String> = Vec::new();
    let mut metrics: BTreeMap<String, Vec<Point>> = BTreeMap::new();
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let (Some(choice), Some(metric)) = (cells.get(c_choice), cells.get(c_metric)) else {
            continue;
        };
        let number = match choices.iter().position(|c| c == choice) {
            Some(k) => k + 1,
            None => {
                choices.push(choice.to_string());
                choices.len()
            }
        };
        let value = |k: usize| cells.get(k).and_then(|c| c.parse::<f64>().ok());
        if let (Some(error), Some(cost)) = (value(c_error), value(c_cost))
            && error.is_finite()
            && cost > 0.0
        {
            metrics.entry(metric.to_string()).or_default().push(Point {
                number,
                cost,
                error,
            });
        }
    }
    let mut written = Vec::new();
    for (metric, points) in &metrics {
        let path = dir.join(format!("pareto_{metric}.png"));
        draw(metric, points, &choices, &path)?;
        written.push(path);
    }
    Ok(written)
}

/// A tick label: 3 significant digits, in powers of ten outside 0.01 to 1000.
fn short(v: f64) -> String {
    if v != 0.0 && !(0.01..1000.0).contains(&v.abs()) {
        format!("{v:.1e}")
    } else {
        let text = format!("{v:.3}");
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The plot of one metric.
fn draw(metric: &str, points: &[Point], choices: &[String], out: &Path) -> Result<(), String> {
    let label = 2.0 * PLOTTERS_SIZE_PER_SCALE;
    let line_height = 20;
    // Wide enough for the longest line of the key.
    let key_width = choices
        .iter()
        .map(|c| crate::render::font::text_width(&format!("00 front {c}"), 2))
        .max()
        .unwrap_or(0);
    let (width, chart_height) = ((key_width as u32 + 40).max(900), 520u32);
    let height = chart_height + 20 + line_height * choices.len() as u32;
    let mut image = Image::new(width, height, WHITE);
    {
        let root = RasterBackend { image: &mut image }.into_drawing_area();
        let e = |err: DrawingAreaErrorKind<_>| err.to_string();
        let (chart_area, key_area) = root.split_vertically(chart_height);
        // Log axes: an error of exactly 0 sits at the bottom.
        let floor = points
            .iter()
            .map(|p| p.error)
            .filter(|&v| v > 0.0)
            .fold(f64::INFINITY, f64::min)
            .min(1e-3)
            / 2.0;
        let error = |p: &Point| p.error.max(floor);
        // Costs and floored errors are positive and finite: a span always exists.
        let span = |values: Vec<f64>| {
            let (lo, hi) = super::finite_span(values.into_iter()).unwrap_or((1.0, 1.0));
            (lo / 1.5, hi * 1.5)
        };
        let (c0, c1) = span(points.iter().map(|p| p.cost).collect());
        let (e0, e1) = span(points.iter().map(error).collect());
        let mut chart = ChartBuilder::on(&chart_area)
            .caption(
                format!("{metric}: error against cost"),
                ("sans-serif", 3.0 * PLOTTERS_SIZE_PER_SCALE),
            )
            .margin(12)
            .margin_right(30)
            .x_label_area_size(56)
            .y_label_area_size(110)
            .build_cartesian_2d((c0..c1).log_scale(), (e0..e1).log_scale())
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("wall s per simulated s")
            .y_desc("relative error")
            .x_labels(12)
            .y_labels(12)
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .label_style(("sans-serif", label))
            .axis_desc_style(("sans-serif", label))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        let blue = RGBColor(31, 89, 166);
        let orange = RGBColor(230, 120, 20);
        let best = front(points);
        chart
            .draw_series(LineSeries::new(
                best.iter().map(|p| (p.cost, error(p))),
                orange.stroke_width(2),
            ))
            .map_err(e)?;
        chart
            .draw_series(
                best.iter()
                    .map(|p| Circle::new((p.cost, error(p)), 9, orange.stroke_width(2))),
            )
            .map_err(e)?;
        chart
            .draw_series(points.iter().map(|p| {
                EmptyElement::at((p.cost, error(p)))
                    + Circle::new((0, 0), 4, blue.filled())
                    + Text::new(p.number.to_string(), (10, -18), ("sans-serif", label))
            }))
            .map_err(e)?;
        let style = ("sans-serif", label).into_text_style(&key_area);
        for (k, choice) in choices.iter().enumerate() {
            let on_front = best.iter().any(|p| p.number == k + 1);
            let mark = if on_front { "front" } else { "     " };
            key_area
                .draw_text(
                    &format!("{:>2} {mark} {choice}", k + 1),
                    &style,
                    (20, 10 + line_height as i32 * k as i32),
                )
                .map_err(e)?;
        }
        root.present().map_err(e)?;
    }
    image
        .write_png(out)
        .map_err(|e| format!("{}: {e}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_what_nothing_beats_on_both() {
        let p = |number, cost, error| Point {
            number,
            cost,
            error,
        };
        let points = [
            p(1, 1.0, 0.1),
            p(2, 2.0, 0.05),
            p(3, 3.0, 0.08),
            p(4, 0.5, 0.2),
            p(5, 2.0, 0.05),
        ];
        let numbers: Vec<usize> = front(&points).iter().map(|p| p.number).collect();
        assert_eq!(numbers, [4, 1, 2, 5]);
    }
}
