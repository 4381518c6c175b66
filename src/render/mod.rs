//! `bubbly render`: one recorded moment ([`Snapshot`]) as a picture. Particles are filled
//! discs coloured by phase (with a legend) or by a scalar field (with a colour bar), the
//! contours closed black lines, the scene's `[[wall]]`s grey, its inlets and outlets thick
//! lines with their names, in the scene's domain at its true aspect ratio, y up, with a
//! title and the axes' extent in metres.
//!
//! Drawing is self-contained: [`raster`] has the shapes and the PNG output, `font` a 5×7
//! bitmap font, [`colour`] the colour ramp and the phase palette.

pub mod colour;
pub(crate) mod font;
pub mod raster;

use crate::msgs::cloud::CloudError;
use crate::msgs::types::{Contours, PointCloud2};
use crate::record::read::Snapshot;
use colour::{INLET_COLOUR, OUTLET_COLOUR, WALL_COLOUR, phase_colour, ramp};
use font::{draw_text, text_height, text_width};
use raster::{BLACK, Image, Rgb, WHITE};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// What the particles are coloured by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorBy {
    /// The phase index (categorical).
    Phase,
    /// The `temperature` field, in K (scenes with the thermal module).
    Temperature,
    /// The `pressure` field, in Pa.
    Pressure,
    /// |(vx, vy)|, in m/s.
    Speed,
}

impl ColorBy {
    const ALL: [ColorBy; 4] = [
        ColorBy::Phase,
        ColorBy::Temperature,
        ColorBy::Pressure,
        ColorBy::Speed,
    ];

    /// The name on the command line (and, but for `speed`, of the cloud field).
    pub fn name(self) -> &'static str {
        match self {
            ColorBy::Phase => "phase",
            ColorBy::Temperature => "temperature",
            ColorBy::Pressure => "pressure",
            ColorBy::Speed => "speed",
        }
    }

    /// The unit of the colour bar (none for phase).
    pub fn unit(self) -> &'static str {
        match self {
            ColorBy::Phase => "",
            ColorBy::Temperature => "K",
            ColorBy::Pressure => "Pa",
            ColorBy::Speed => "m/s",
        }
    }
}

impl FromStr for ColorBy {
    type Err = String;

    fn from_str(s: &str) -> Result<ColorBy, String> {
        ColorBy::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| format!("`{s}` is not one of phase, temperature, pressure, speed"))
    }
}

impl fmt::Display for ColorBy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How to draw.
#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    /// What the particles are coloured by.
    pub color: ColorBy,
    /// Picture width in pixels; the height follows from the domain's aspect ratio.
    pub width: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            color: ColorBy::Phase,
            width: 800,
        }
    }
}

/// Why a snapshot could not be drawn.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The cloud lacks what the colouring needs.
    #[error("cannot colour by {color}: {cause}")]
    Field {
        /// The colouring asked for.
        color: ColorBy,
        /// The missing or unreadable field.
        cause: CloudError,
    },
    /// `x` or `y` cannot be read.
    #[error("the particle positions cannot be read: {0}")]
    Positions(CloudError),
    /// A cloud with no points.
    #[error("the cloud holds no particles")]
    Empty,
    /// The margins (labels, key) leave too little of the width for the domain.
    #[error("a picture {width} px wide leaves no room for the plot: use at least {min} px")]
    TooNarrow {
        /// The width asked for.
        width: u32,
        /// The least that works.
        min: u32,
    },
}

/// Draws `snapshot` as `options` say.
pub fn render(snapshot: &Snapshot, options: &RenderOptions) -> Result<Image, RenderError> {
    let cloud = &snapshot.cloud;
    let x = cloud.field_values("x").map_err(RenderError::Positions)?;
    let y = cloud.field_values("y").map_err(RenderError::Positions)?;
    if x.is_empty() {
        return Err(RenderError::Empty);
    }
    let scene = SceneInfo::parse(snapshot.scene.as_deref());
    let extent = scene.domain.unwrap_or_else(|| Extent::around(&x, &y));
    let colouring = match options.color {
        ColorBy::Phase => phase_colouring(cloud, &scene, snapshot.contours.as_ref(), &x, &y)?,
        color => scale_colouring(&scalar_values(cloud, color)?, color),
    };
    let layout = Layout::new(options.width, extent, &colouring.key)?;
    let mut image = Image::new(layout.width, layout.height, WHITE);
    draw_particles(&mut image, &layout, &x, &y, &colouring.colours);
    draw_walls(&mut image, &layout, &scene.walls);
    if let Some(contours) = &snapshot.contours {
        draw_contours(&mut image, &layout, contours);
    }
    // Discs at the walls reach past the domain: the margins are cleared before the axes.
    layout.clear_margins(&mut image);
    draw_axes(&mut image, &layout);
    draw_openings(&mut image, &layout, &scene.openings);
    let s = layout.scale;
    let title = title(&scene, snapshot, x.len(), layout.width as i64 - 8 * s, s);
    draw_text(&mut image, 4 * s, 3 * s, &title, s, BLACK);
    draw_key(&mut image, &layout, &colouring.key);
    Ok(image)
}

/// Scene, topic, time and particle count; without the count where that is too wide for
/// `room` pixels at font scale `s`.
fn title(scene: &SceneInfo, snapshot: &Snapshot, particles: usize, room: i64, s: i64) -> String {
    let name = scene
        .name
        .as_ref()
        .map(|n| format!("{n}  "))
        .unwrap_or_default();
    let short = format!(
        "{name}{}  t = {} s",
        snapshot.topic,
        fmt_time(snapshot.time())
    );
    let full = format!("{short}  ({particles} particles)");
    if text_width(&full, s) <= room {
        full
    } else {
        short
    }
}

/// The part of the domain drawn, in m.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Extent {
    min: [f64; 2],
    max: [f64; 2],
}

impl Extent {
    fn size(&self) -> [f64; 2] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }

    /// The particles' bounding box, widened by half a spacing (for a recording without its
    /// scene).
    fn around(x: &[f64], y: &[f64]) -> Extent {
        let range = |v: &[f64]| {
            v.iter()
                .filter(|a| a.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &a| {
                    (lo.min(a), hi.max(a))
                })
        };
        let ((x0, x1), (y0, y1)) = (range(x), range(y));
        let spacing = ((x1 - x0) * (y1 - y0) / x.len() as f64).sqrt();
        // A single point or a line of them has no area: half a metre around it.
        let pad = if spacing > 0.0 { 0.5 * spacing } else { 0.5 };
        Extent {
            min: [x0 - pad, y0 - pad],
            max: [x1 + pad, y1 + pad],
        }
    }
}

/// What the picture takes from the scene attachment.
#[derive(Debug, Default)]
struct SceneInfo {
    name: Option<String>,
    domain: Option<Extent>,
    /// Phase names by index.
    phases: Vec<String>,
    /// Each `[[wall]]` as a polygon in m (a rectangle as its four corners).
    walls: Vec<Vec<[f64; 2]>>,
    /// The inlets and outlets, in name order (inlets first).
    openings: Vec<Opening>,
}

/// An inlet or outlet: its segment in m.
#[derive(Debug, PartialEq)]
struct Opening {
    name: String,
    inlet: bool,
    from: [f64; 2],
    to: [f64; 2],
}

impl SceneInfo {
    /// Reads what it can; a missing or unreadable scene gives nothing.
    fn parse(text: Option<&str>) -> SceneInfo {
        let Some(table) = text.and_then(|t| t.parse::<toml::Table>().ok()) else {
            return SceneInfo::default();
        };
        let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
        let corner = |key: &str| -> Option<[f64; 2]> {
            let a = table.get("domain")?.get(key)?.as_array()?;
            Some([number(a.first()?)?, number(a.get(1)?)?])
        };
        let domain = match (corner("min"), corner("max")) {
            (Some(min), Some(max)) if max[0] > min[0] && max[1] > min[1] => {
                Some(Extent { min, max })
            }
            _ => None,
        };
        let phases = crate::record::read::scene_phase_names(&table);
        let point = |v: &toml::Value| -> Option<[f64; 2]> {
            let a = v.as_array()?;
            Some([number(a.first()?)?, number(a.get(1)?)?])
        };
        let rectangle = |r: &toml::Value| -> Option<([f64; 2], [f64; 2])> {
            Some((point(r.get("min")?)?, point(r.get("max")?)?))
        };
        let walls_table: Vec<&toml::Value> = table
            .get("wall")
            .and_then(|w| w.as_array())
            .map(|w| w.iter().collect())
            .unwrap_or_default();
        let walls = walls_table
            .iter()
            .filter_map(|w| {
                if let Some((a, b)) = w.get("rectangle").and_then(rectangle) {
                    return Some(vec![a, [b[0], a[1]], b, [a[0], b[1]]]);
                }
                let polygon = w.get("polygon")?.as_array()?;
                polygon.iter().map(point).collect()
            })
            .collect();
        // An opening's line: a box side, or (an outlet's `wall`) that wall's face.
        let line = |spec: &toml::Value| -> Option<([f64; 2], [f64; 2])> {
            let side = spec.get("side")?.as_str()?;
            let (lo, hi) = match spec.get("wall").and_then(|w| w.as_str()) {
                None => (domain?.min, domain?.max),
                Some(name) => walls_table
                    .iter()
                    .find(|w| w.get("name").and_then(|n| n.as_str()) == Some(name))
                    .and_then(|w| rectangle(w.get("rectangle")?))?,
            };
            let range = spec.get("range").and_then(point);
            let (from, to) = match side {
                "left" | "right" => {
                    let x = if side == "left" { lo[0] } else { hi[0] };
                    let [a, b] = range.unwrap_or([lo[1], hi[1]]);
                    ([x, a], [x, b])
                }
                "bottom" | "top" => {
                    let y = if side == "bottom" { lo[1] } else { hi[1] };
                    let [a, b] = range.unwrap_or([lo[0], hi[0]]);
                    ([a, y], [b, y])
                }
                _ => return None,
            };
            Some((from, to))
        };
        let openings = [("inlet", true), ("outlet", false)]
            .into_iter()
            .flat_map(|(key, inlet)| {
                let specs = table.get(key).and_then(|t| t.as_table());
                specs.into_iter().flatten().filter_map(move |(name, spec)| {
                    let (from, to) = line(spec)?;
                    Some(Opening {
                        name: name.clone(),
                        inlet,
                        from,
                        to,
                    })
                })
            })
            .collect();
        SceneInfo {
            name: table.get("name").and_then(|v| v.as_str()).map(String::from),
            domain,
            phases,
            walls,
            openings,
        }
    }
}

/// Each particle's colour and the key that explains them.
struct Colouring {
    colours: Vec<Rgb>,
    key: Key,
}

enum Key {
    /// A swatch and a label a phase.
    Phases(Vec<(Rgb, String)>),
    /// A colour bar from `min` to `max`.
    Scale { min: f64, max: f64, title: String },
}

fn phase_colouring(
    cloud: &PointCloud2,
    scene: &SceneInfo,
    contours: Option<&Contours>,
    x: &[f64],
    y: &[f64],
) -> Result<Colouring, RenderError> {
    let phases: Vec<usize> = cloud
        .field_values("phase")
        .map_err(|cause| RenderError::Field {
            color: ColorBy::Phase,
            cause,
        })?
        .iter()
        .map(|&p| p as usize)
        .collect();
    let names = phase_names(scene, contours, &phases, x, y);
    let present: BTreeSet<usize> = phases.iter().copied().collect();
    let key = present
        .into_iter()
        .map(|k| {
            let name = names.get(&k).cloned();
            (
                phase_colour(k),
                name.unwrap_or_else(|| format!("phase {k}")),
            )
        })
        .collect();
    Ok(Colouring {
        colours: phases.iter().map(|&k| phase_colour(k)).collect(),
        key: Key::Phases(key),
    })
}

/// Phase names by index: the scene's, else those of the contours, each given the phase of
/// the particle nearest its centroid (contours name only the dispersed phases).
fn phase_names(
    scene: &SceneInfo,
    contours: Option<&Contours>,
    phases: &[usize],
    x: &[f64],
    y: &[f64],
) -> BTreeMap<usize, String> {
    if !scene.phases.is_empty() {
        return scene.phases.iter().cloned().enumerate().collect();
    }
    let mut names = BTreeMap::new();
    for contour in contours.iter().flat_map(|c| &c.contours) {
        let (cx, cy) = (contour.centroid.x, contour.centroid.y);
        let distance = |i: usize| (x[i] - cx).hypot(y[i] - cy);
        let nearest = (0..phases.len()).min_by(|&i, &j| distance(i).total_cmp(&distance(j)));
        if let Some(i) = nearest {
            names
                .entry(phases[i])
                .or_insert_with(|| contour.phase.clone());
        }
    }
    names
}

/// The values of a scalar colouring, one a particle.
fn scalar_values(cloud: &PointCloud2, color: ColorBy) -> Result<Vec<f64>, RenderError> {
    let field = |name| {
        cloud
            .field_values(name)
            .map_err(|cause| RenderError::Field { color, cause })
    };
    match color {
        ColorBy::Speed => {
            let (vx, vy) = (field("vx")?, field("vy")?);
            Ok(vx.iter().zip(&vy).map(|(a, b)| a.hypot(*b)).collect())
        }
        _ => field(color.name()),
    }
}

/// The ramp over the finite values' range (its middle colour when they are all equal).
fn scale_colouring(values: &[f64], color: ColorBy) -> Colouring {
    let (mut min, mut max) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if min > max {
        (min, max) = (0.0, 0.0);
    }
    Colouring {
        colours: values
            .iter()
            .map(|&v| ramp(fraction(v, min, max)))
            .collect(),
        key: Key::Scale {
            min,
            max,
            title: format!("{} ({})", color.name(), color.unit()),
        },
    }
}

/// Where `v` lies in [min, max], as 0 to 1 (½ for an empty range).
fn fraction(v: f64, min: f64, max: f64) -> f64 {
    if max > min {
        (v - min) / (max - min)
    } else {
        0.5
    }
}

/// Where everything goes, in pixels.
struct Layout {
    /// Pixels per font cell: line widths and gaps scale with it too.
    scale: i64,
    width: u32,
    height: u32,
    /// The domain's rectangle: x0, y0, x1, y1 (x1 and y1 just outside).
    plot: [i64; 4],
    extent: Extent,
    px_per_m: f64,
}

impl Layout {
    fn new(width: u32, extent: Extent, key: &Key) -> Result<Layout, RenderError> {
        // Text and lines grow with the picture: scale 1 up to 599 px wide, 2 from 600, ...
        let s = ((width as i64 + 200) / 400).clamp(1, 4);
        let line = 9 * s;
        // Title line, then the y axis name and the key's title, then a gap.
        let top = 3 * s + 2 * line + 5 * s;
        // Ticks, their labels, the x axis name.
        let bottom = 27 * s;
        let widest = |labels: Vec<f64>| {
            labels
                .into_iter()
                .map(|v| text_width(&fmt_num(v), s))
                .max()
                .unwrap_or(0)
        };
        let y_labels = widest(ticks(extent.min[1], extent.max[1], 0.0));
        let x_ends = widest(vec![extent.min[0], extent.max[0]]) / 2 + 3 * s;
        let left = (y_labels + 8 * s)
            .max(x_ends)
            .max(text_width("y (m)", s) + 8 * s);
        let right = key_width(key, s).max(x_ends);
        let least = 40 * s;
        let plot_w = width as i64 - left - right;
        if plot_w < least {
            return Err(RenderError::TooNarrow {
                width,
                min: (left + right + least) as u32,
            });
        }
        let [w, h] = extent.size();
        let px_per_m = plot_w as f64 / w;
        let plot_h = ((h * px_per_m).round() as i64).max(1);
        let height = top + plot_h.max(key_height(key, s)) + bottom;
        Ok(Layout {
            scale: s,
            width,
            height: height as u32,
            plot: [left, top, left + plot_w, top + plot_h],
            extent,
            px_per_m,
        })
    }

    /// The pixel position of (`x`, `y`) in m; y grows upwards in the domain, down in pixels.
    fn to_px(&self, x: f64, y: f64) -> (f64, f64) {
        let [x0, y0, _, _] = self.plot;
        (
            x0 as f64 + (x - self.extent.min[0]) * self.px_per_m,
            y0 as f64 + (self.extent.max[1] - y) * self.px_per_m,
        )
    }

    fn clear_margins(&self, image: &mut Image) {
        let [x0, y0, x1, y1] = self.plot;
        let (w, h) = (self.width as i64, self.height as i64);
        image.fill_rect(0, 0, w, y0, WHITE);
        image.fill_rect(0, y1, w, h, WHITE);
        image.fill_rect(0, y0, x0, y1, WHITE);
        image.fill_rect(x1, y0, w, y1, WHITE);
    }
}

fn key_width(key: &Key, s: i64) -> i64 {
    match key {
        Key::Phases(entries) => {
            let names = entries.iter().map(|(_, n)| text_width(n, s));
            let widest = names.max().unwrap_or(0);
            (8 * s + 10 * s + widest).max(8 * s + text_width("phase", s)) + 4 * s
        }
        Key::Scale { min, max, title } => {
            let labels = [*min, *max].map(|v| text_width(&fmt_num(v), s));
            let widest = labels.into_iter().max().unwrap_or(0);
            let labels =
                8 * s + 8 * s + 4 * s + widest.max(text_width(&fmt_num(0.5 * (min + max)), s));
            labels.max(8 * s + text_width(title, s)) + 4 * s
        }
    }
}

fn key_height(key: &Key, s: i64) -> i64 {
    match key {
        Key::Phases(entries) => entries.len() as i64 * 10 * s,
        Key::Scale { .. } => 0,
    }
}

/// Discs of the particle spacing (estimated as √(area / particles), which also suits a
/// decimated cloud: its discs grow to cover the gaps).
fn draw_particles(image: &mut Image, layout: &Layout, x: &[f64], y: &[f64], colours: &[Rgb]) {
    let [w, h] = layout.extent.size();
    let spacing = (w * h / x.len() as f64).sqrt();
    let r = 0.5 * spacing * layout.px_per_m;
    for ((&x, &y), &colour) in x.iter().zip(y).zip(colours) {
        let (px, py) = layout.to_px(x, y);
        image.disc(px, py, r, colour);
    }
}

/// The scene's walls, filled (their particles are not in the cloud).
fn draw_walls(image: &mut Image, layout: &Layout, walls: &[Vec<[f64; 2]>]) {
    for wall in walls {
        let points: Vec<(f64, f64)> = wall.iter().map(|p| layout.to_px(p[0], p[1])).collect();
        image.fill_polygon(&points, WALL_COLOUR);
    }
}

/// Each inlet and outlet as a thick line over its segment, its name beside it inside the
/// plot ("in feed", "out oil").
fn draw_openings(image: &mut Image, layout: &Layout, openings: &[Opening]) {
    let s = layout.scale;
    let [x0, y0, x1, y1] = layout.plot;
    for o in openings {
        let colour = if o.inlet { INLET_COLOUR } else { OUTLET_COLOUR };
        let (a, b) = (
            layout.to_px(o.from[0], o.from[1]),
            layout.to_px(o.to[0], o.to[1]),
        );
        image.line(a, b, 1.5 * s as f64, colour);
        let text = format!("{} {}", if o.inlet { "in" } else { "out" }, o.name);
        let (w, h) = (text_width(&text, s), text_height(s));
        let (mx, my) = (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1));
        // Beside the middle of the segment, kept inside the plot.
        let vertical = (a.0 - b.0).abs() < (a.1 - b.1).abs();
        let (x, y) = if vertical {
            (mx.round() as i64 + 3 * s, my.round() as i64 - h / 2)
        } else {
            (mx.round() as i64 - w / 2, my.round() as i64 + 3 * s)
        };
        let x = x.clamp(x0 + 2 * s, (x1 - w - 2 * s).max(x0 + 2 * s));
        let y = y.clamp(y0 + 2 * s, (y1 - h - 2 * s).max(y0 + 2 * s));
        image.fill_rect(x - s, y - s, x + w + s, y + h + s, WHITE);
        draw_text(image, x, y, &text, s, colour);
    }
}

/// Each contour as a closed black line on a white halo, so it shows on any colour, and its
/// id (the tracker's, kept from output to output) at its centroid on a white patch.
fn draw_contours(image: &mut Image, layout: &Layout, contours: &Contours) {
    let black = 0.35 * layout.scale as f64 + 0.4;
    for (r, colour) in [(black + 0.5 * layout.scale as f64, WHITE), (black, BLACK)] {
        for contour in &contours.contours {
            let points: Vec<(f64, f64)> = contour
                .points
                .iter()
                .map(|p| layout.to_px(p.x, p.y))
                .collect();
            let next = points.iter().cycle().skip(1);
            for (&a, &b) in points.iter().zip(next) {
                image.line(a, b, r, colour);
            }
        }
    }
    let s = layout.scale;
    for contour in &contours.contours {
        let (px, py) = layout.to_px(contour.centroid.x, contour.centroid.y);
        let text = contour.id.to_string();
        let (w, h) = (text_width(&text, s), text_height(s));
        let (x, y) = (px.round() as i64 - w / 2, py.round() as i64 - h / 2);
        image.fill_rect(x - s, y - s, x + w + s, y + h + s, WHITE);
        draw_text(image, x, y, &text, s, BLACK);
    }
}

/// The frame, ticks with their values at both ends of each axis and at round values between,
/// and the axis names.
fn draw_axes(image: &mut Image, layout: &Layout) {
    let s = layout.scale;
    let [x0, y0, x1, y1] = layout.plot;
    let t = (s / 2).max(1);
    image.frame(x0 - t, y0 - t, x1 + t, y1 + t, t, BLACK);
    let e = layout.extent;
    let widest = text_width(&fmt_num(e.max[0]), s).max(text_width(&fmt_num(e.min[0]), s));
    let x_gap = (widest + 6 * s) as f64 / layout.px_per_m;
    for v in ticks(e.min[0], e.max[0], x_gap) {
        let px = layout.to_px(v, e.min[1]).0.round() as i64;
        image.fill_rect(px - t / 2, y1 + t, px - t / 2 + t, y1 + t + 3 * s, BLACK);
        label(image, s, (px, y1 + 5 * s), (0.5, 0.0), &fmt_num(v));
    }
    let y_gap = (2 * text_height(s)) as f64 / layout.px_per_m;
    for v in ticks(e.min[1], e.max[1], y_gap) {
        let py = layout.to_px(e.min[0], v).1.round() as i64;
        image.fill_rect(x0 - t - 3 * s, py - t / 2, x0 - t, py - t / 2 + t, BLACK);
        label(image, s, (x0 - 5 * s, py), (1.0, 0.5), &fmt_num(v));
    }
    label(image, s, ((x0 + x1) / 2, y1 + 16 * s), (0.5, 0.0), "x (m)");
    label(image, s, (x0 - 5 * s, 3 * s + 9 * s), (1.0, 0.0), "y (m)");
}

/// The legend or the colour bar, right of the plot, titled in the line above it.
fn draw_key(image: &mut Image, layout: &Layout, key: &Key) {
    let s = layout.scale;
    let [_, y0, x1, y1] = layout.plot;
    let left = x1 + 8 * s;
    let title_y = 3 * s + 9 * s;
    match key {
        Key::Phases(entries) => {
            label(image, s, (left, title_y), (0.0, 0.0), "phase");
            for (k, (colour, name)) in entries.iter().enumerate() {
                let top = y0 + k as i64 * 10 * s;
                image.fill_rect(left, top, left + 7 * s, top + 7 * s, *colour);
                image.frame(left, top, left + 7 * s, top + 7 * s, 1, BLACK);
                label(image, s, (left + 10 * s, top), (0.0, 0.0), name);
            }
        }
        Key::Scale { min, max, title } => {
            label(image, s, (left, title_y), (0.0, 0.0), title);
            let right = left + 8 * s;
            let rows = (y1 - y0 - 1).max(1) as f64;
            for row in y0..y1 {
                let v = max - (row - y0) as f64 / rows * (max - min);
                image.fill_rect(left, row, right, row + 1, ramp(fraction(v, *min, *max)));
            }
            image.frame(left - 1, y0 - 1, right + 1, y1 + 1, 1, BLACK);
            let marks = if max > min {
                vec![(*max, 0.0), (0.5 * (min + max), 0.5), (*min, 1.0)]
            } else {
                vec![(*min, 0.5)]
            };
            for (v, at) in marks {
                let py = y0 + (at * rows).round() as i64;
                image.fill_rect(right, py, right + 2 * s, py + 1, BLACK);
                label(image, s, (right + 4 * s, py), (0.0, 0.5), &fmt_num(v));
            }
        }
    }
}

/// Draws `text` so that the point `anchor` of its box (0 left/top, 1 right/bottom) lies at
/// `at`.
fn label(image: &mut Image, s: i64, at: (i64, i64), anchor: (f64, f64), text: &str) {
    let (w, h) = (text_width(text, s) as f64, text_height(s) as f64);
    let x = at.0 - (anchor.0 * w).round() as i64;
    let y = at.1 - (anchor.1 * h).round() as i64;
    draw_text(image, x, y, text, s, BLACK);
}

/// Tick positions on [lo, hi]: both ends, and the round values between them (about five
/// steps of 1, 2 or 5 × 10^k) that stand at least `gap` from either end.
fn ticks(lo: f64, hi: f64, gap: f64) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![lo, hi];
    }
    let raw = span / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = magnitude
        * match raw / magnitude {
            f if f < 1.5 => 1.0,
            f if f < 3.5 => 2.0,
            f if f < 7.5 => 5.0,
            _ => 10.0,
        };
    let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
    let between = (first..=last)
        .map(|k| k as f64 * step)
        .filter(|v| v - lo >= gap && hi - v >= gap);
    std::iter::once(lo).chain(between).chain([hi]).collect()
}

/// `v` to about four significant digits: plainly from 0.001 to 100000, else as `1.234e5`.
fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return v.to_string();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i64).clamp(0, 6) as usize;
        return trim_zeros(format!("{v:.decimals$}"));
    }
    let text = format!("{v:.3e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) => format!("{}e{exponent}", trim_zeros(mantissa.into())),
        None => text,
    }
}

/// A time in s, to the microsecond at most (stamps are whole nanoseconds).
fn fmt_time(t: f64) -> String {
    trim_zeros(format!("{t:.6}"))
}

fn trim_zeros(text: String) -> String {
    match text.contains('.') {
        true => text.trim_end_matches('0').trim_end_matches('.').to_string(),
        false => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_short() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(0.5), "0.5");
        assert_eq!(fmt_num(2.0), "2");
        assert_eq!(fmt_num(0.0225), "0.0225");
        assert_eq!(fmt_num(-12.3456), "-12.35");
        assert_eq!(fmt_num(101325.0), "1.013e5");
        assert_eq!(fmt_num(0.00012), "1.2e-4");
        assert_eq!(fmt_time(0.45), "0.45");
        assert_eq!(fmt_time(3.0), "3");
    }

    #[test]
    fn ticks_hold_both_ends_and_round_values_between() {
        assert_eq!(ticks(0.0, 2.0, 0.1), vec![0.0, 0.5, 1.0, 1.5, 2.0]);
        let t = ticks(-0.03, 1.0, 0.1);
        assert_eq!((t[0], t[1], *t.last().unwrap()), (-0.03, 0.2, 1.0));
        assert_eq!(ticks(1.0, 1.0, 0.1), vec![1.0, 1.0]);
    }

    #[test]
    fn colourings_parse_from_their_names() {
        for c in ColorBy::ALL {
            assert_eq!(c.name().parse::<ColorBy>(), Ok(c));
        }
        assert!("density".parse::<ColorBy>().unwrap_err().contains("phase"));
    }

    #[test]
    fn the_scene_gives_the_domain_and_phase_names_in_alphabetical_order() {
        let text = "name = \"s\"\n[domain]\nmin = [0.0, 0]\nmax = [2.0, 1.0]\n\
                    [phase.water]\ndensity = 1.0\n[phase.air]\ndensity = 0.1\n";
        let info = SceneInfo::parse(Some(text));
        assert_eq!(info.name.as_deref(), Some("s"));
        assert_eq!(
            info.domain,
            Some(Extent {
                min: [0.0, 0.0],
                max: [2.0, 1.0]
            })
        );
        assert_eq!(info.phases, ["air", "water"]);
        assert!(SceneInfo::parse(Some("not toml [")).domain.is_none());
    }

    #[test]
    fn the_scene_gives_its_walls_and_openings() {
        let text = r#"
[domain]
min = [0.0, 0.0]
max = [2.0, 1.0]
[[wall]]
name = "weir"
rectangle = { min = [1.0, 0.0], max = [1.2, 0.5] }
[[wall]]
polygon = [[0.2, 0.2], [0.4, 0.2], [0.3, 0.4]]
[inlet.feed]
side = "left"
range = [0.1, 0.3]
[outlet.drain]
side = "bottom"
[outlet.over]
side = "left"
wall = "weir"
range = [0.1, 0.2]
"#;
        let info = SceneInfo::parse(Some(text));
        assert_eq!(
            info.walls,
            [
                vec![[1.0, 0.0], [1.2, 0.0], [1.2, 0.5], [1.0, 0.5]],
                vec![[0.2, 0.2], [0.4, 0.2], [0.3, 0.4]]
            ]
        );
        let opening = |name: &str, inlet, from, to| Opening {
            name: name.into(),
            inlet,
            from,
            to,
        };
        assert_eq!(
            info.openings,
            [
                opening("feed", true, [0.0, 0.1], [0.0, 0.3]),
                opening("drain", false, [0.0, 0.0], [2.0, 0.0]),
                // The weir's left face, where the fluid before it leaves.
                opening("over", false, [1.0, 0.1], [1.0, 0.2]),
            ]
        );
    }
}
