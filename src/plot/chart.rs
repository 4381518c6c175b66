//! The chart: one panel a series, stacked, each with its own value axis over the shared
//! time range; the series a solid line, its reference dashed, a key in each panel that has
//! a reference. Laid out by plotters on its SVG backend or on [`RasterBackend`] for PNG.

use super::raster_backend::{PLOTTERS_SIZE_PER_SCALE, RasterBackend};
use super::{PlotError, Series, Table};
use crate::render::raster::Image;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Panel height and picture width in pixels.
const PANEL_HEIGHT: u32 = 220;
const WIDTH: u32 = 900;
const TITLE_HEIGHT: u32 = 40;
/// The series' and the reference's colours (a blue and an orange that greyscale apart).
const SERIES_COLOUR: RGBColor = RGBColor(31, 89, 166);
const REFERENCE_COLOUR: RGBColor = RGBColor(230, 120, 20);

/// Text sizes in plotters' units (its layout reads a character as 0.455 of the size wide).
#[derive(Clone, Copy)]
struct TextSizes {
    title: f64,
    caption: f64,
    label: f64,
}

/// SVG: a viewer's own fonts.
const SVG_TEXT: TextSizes = TextSizes {
    title: 24.0,
    caption: 16.0,
    label: 13.0,
};
/// PNG: the bitmap font at 2 and 3 pixels a cell, sized so that plotters' layout reads
/// its 6-cell advance ([`super::raster_backend::PLOTTERS_SIZE_PER_SCALE`]).
const PNG_TEXT: TextSizes = TextSizes {
    title: 3.0 * PLOTTERS_SIZE_PER_SCALE,
    caption: 2.0 * PLOTTERS_SIZE_PER_SCALE,
    label: 2.0 * PLOTTERS_SIZE_PER_SCALE,
};

/// Draws `table` to `out`: SVG when its name ends in `.svg`, PNG when in `.png`.
pub fn draw(table: &Table, out: &Path) -> Result<(), PlotError> {
    let draw_err = |cause: String| PlotError::Draw {
        path: out.to_path_buf(),
        cause,
    };
    if table.series.is_empty() || table.time.is_empty() {
        return Err(PlotError::Empty(format!(
            "{}: nothing to plot",
            table.source
        )));
    }
    let size = (
        WIDTH,
        TITLE_HEIGHT + PANEL_HEIGHT * table.series.len() as u32,
    );
    let extension = out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(out, size).into_drawing_area();
            panels(&root, table, SVG_TEXT).map_err(draw_err)
        }
        Some("png") => {
            let mut image = Image::new(size.0, size.1, crate::render::raster::WHITE);
            let root = RasterBackend { image: &mut image }.into_drawing_area();
            panels(&root, table, PNG_TEXT).map_err(draw_err)?;
            drop(root);
            image.write_png(out).map_err(|e| draw_err(e.to_string()))
        }
        _ => Err(draw_err(
            "the picture's name must end in .png or .svg".into(),
        )),
    }
}

/// The title and one panel a series.
fn panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    table: &Table,
    text: TextSizes,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let body = root
        .titled(&table.source, ("sans-serif", text.title))
        .map_err(e)?;
    let areas = body.split_evenly((table.series.len(), 1));
    let (t0, t1) = range(table.time.iter().copied()).unwrap_or((0.0, 1.0));
    for (area, series) in areas.iter().zip(&table.series) {
        panel(area, &table.time, (t0, t1), series, text)?;
    }
    root.present().map_err(e)
}

/// The finite range of `values`, widened where it is a point.
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = super::finite_span(values)?;
    if hi > lo {
        return Some((lo, hi));
    }
    let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
    Some((lo - pad, hi + pad))
}

/// The points of `values` at `time` where both are finite.
fn points<'a>(time: &'a [f64], values: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + Clone + 'a {
    time.iter()
        .copied()
        .zip(values.iter().copied())
        .filter(|(t, v)| t.is_finite() && v.is_finite())
}

/// The corner for the key that the curves cross least: the fewest points of `curves` in
/// the corner's third of the time and 40 % of the value range (ties in the order below).
fn key_corner(
    time: &[f64],
    curves: &[&[f64]],
    (t0, t1): (f64, f64),
    (lo, hi): (f64, f64),
) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    let (dt, dv) = ((t1 - t0) / 3.0, 0.4 * (hi - lo));
    let crossing = |right: bool, upper: bool| {
        curves
            .iter()
            .flat_map(|values| points(time, values))
            .filter(|&(t, v)| {
                let across = if right { t >= t1 - dt } else { t <= t0 + dt };
                let up = if upper { v >= hi - dv } else { v <= lo + dv };
                across && up
            })
            .count()
    };
    [
        (UpperRight, true, true),
        (LowerRight, true, false),
        (UpperLeft, false, true),
        (LowerLeft, false, false),
    ]
    .into_iter()
    .min_by_key(|&(_, right, upper)| crossing(right, upper))
    .map_or(UpperRight, |(corner, ..)| corner)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    time: &[f64],
    (t0, t1): (f64, f64),
    series: &Series,
    text: TextSizes,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let all = series
        .values
        .iter()
        .chain(series.reference.iter().flatten())
        .copied();
    let Some((lo, hi)) = range(all) else {
        // No finite value: the panel says so instead of drawing an empty frame.
        area.draw_text(
            &format!("{}: no finite value", series.name),
            &("sans-serif", text.caption).into_text_style(area),
            (80, 20),
        )
        .map_err(e)?;
        return Ok(());
    };
    let pad = 0.05 * (hi - lo);
    let mut chart = ChartBuilder::on(area)
        .caption(&series.name, ("sans-serif", text.caption))
        .margin(10)
        .margin_right(30)
        .x_label_area_size(48)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .label_style(("sans-serif", text.label))
        .axis_desc_style(("sans-serif", text.label))
        .light_line_style(RGBColor(235, 235, 235))
        .x_labels(10)
        .y_labels(6)
        .draw()
        .map_err(e)?;
    chart
        .draw_series(LineSeries::new(
            points(time, &series.values),
            SERIES_COLOUR.stroke_width(2),
        ))
        .map_err(e)?
        .label("bubbly")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], SERIES_COLOUR.stroke_width(2)));
    if let Some(reference) = &series.reference {
        chart
            .draw_series(DashedLineSeries::new(
                points(time, reference),
                8,
                5,
                REFERENCE_COLOUR.stroke_width(2),
            ))
            .map_err(e)?
            .label("reference")
            .legend(|(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], REFERENCE_COLOUR.stroke_width(2))
            });
        chart
            .configure_series_labels()
            .position(key_corner(
                time,
                &[&series.values, reference],
                (t0, t1),
                (lo - pad, hi + pad),
            ))
            .label_font(("sans-serif", text.label))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    Ok(())
}
