//! `bubbly plot`: time series as charts. The series come from a `validate --series` CSV
//! (a `time` column, then one column a measure; a column `X_reference` is the reference
//! for `X` and is drawn dashed beside it) or from a recording (the separator metrics
//! topic: every numeric metric, and each heater zone's, inlet's and outlet's numbers as
//! `heaters.<zone>.temperature` and the like). [`chart`] draws one panel a series, stacked
//! over a shared time axis, as PNG or SVG.

mod chart;
pub mod pareto;
mod raster_backend;

pub use chart::draw;

use crate::msgs::RosMessage;
use crate::msgs::types::SeparatorMetrics;
use crate::record::read::{Messages, ReadError};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The most panels drawn when no series is named.
pub const DEFAULT_PANELS: usize = 8;

/// The suffix of a reference column in a series CSV.
pub const REFERENCE_SUFFIX: &str = "_reference";

/// Why series could not be read or drawn.
#[derive(Debug, Error)]
pub enum PlotError {
    /// Reading a file.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
    /// A CSV that is not a table of numbers with a time column first.
    #[error("{path}, line {line}: {what}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// Its line (1 is the header).
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// Reading a recording.
    #[error(transparent)]
    Recording(#[from] ReadError),
    /// A recording without metrics.
    #[error("{0} holds no metrics (bubbly_msgs/msg/SeparatorMetrics) to plot")]
    NoMetrics(PathBuf),
    /// A series asked for that the input lacks.
    #[error("no series `{name}` in {source_name}; it has: {}", available.join(", "))]
    Unknown {
        /// The name asked for.
        name: String,
        /// The input.
        source_name: String,
        /// What it has.
        available: Vec<String>,
    },
    /// Nothing to draw.
    #[error("{0}")]
    Empty(String),
    /// The output could not be drawn or written.
    #[error("cannot draw {path}: {cause}")]
    Draw {
        /// The picture.
        path: PathBuf,
        /// Cause.
        cause: String,
    },
}

/// One measure over time, with its reference where there is one.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Its name (a CSV column's, or a metric's dotted path).
    pub name: String,
    /// One value a sample (NaN where the sample has none).
    pub values: Vec<f64>,
    /// The reference at the same times, if the input has one.
    pub reference: Option<Vec<f64>>,
}

impl Series {
    /// False when every finite value is the same (or none is finite): nothing to see.
    pub fn varies(&self) -> bool {
        finite_span(self.values.iter().copied()).is_some_and(|(lo, hi)| hi > lo)
    }
}

/// The least and the greatest finite value, if any is finite.
fn finite_span(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |span, v| match span {
            None => Some((v, v)),
            Some((lo, hi)) => Some((f64::min(lo, v), f64::max(hi, v))),
        })
}

/// Samples over time: the input's name, the sample times in s and the series.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// What the series came from (a file name), for the title.
    pub source: String,
    /// Sample times in s.
    pub time: Vec<f64>,
    /// The series, in the input's order.
    pub series: Vec<Series>,
}

impl Table {
    /// Reads a CSV (`validate --series`) or, for `.mcap`, a recording's metrics.
    pub fn read(path: &Path) -> Result<Table, PlotError> {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
        {
            Table::from_recording(path)
        } else {
            let text = std::fs::read_to_string(path).map_err(|cause| PlotError::Io {
                path: path.to_path_buf(),
                cause,
            })?;
            Table::from_csv(&text, path)
        }
    }

    /// A CSV whose first column is the time: every other column a series, `X_reference`
    /// the reference of `X` (a reference without its series is a series of its own). Empty
    /// cells are NaN.
    pub fn from_csv(text: &str, path: &Path) -> Result<Table, PlotError> {
        let csv_err = |line: usize, what: String| PlotError::Csv {
            path: path.to_path_buf(),
            line,
            what,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| csv_err(1, "the file is empty".into()))?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if !matches!(names.first(), Some(&("time" | "t"))) || names.len() < 2 {
            return Err(csv_err(
                1,
                format!(
                    "the header `{header}` must start with a `time` column and name at least one series"
                ),
            ));
        }
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for (k, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(csv_err(
                    k + 1,
                    format!(
                        "{} cells where the header names {}",
                        cells.len(),
                        names.len()
                    ),
                ));
            }
            for (column, (cell, name)) in columns.iter_mut().zip(cells.iter().zip(&names)) {
                let value = match *cell {
                    "" => f64::NAN,
                    c => c.parse().map_err(|_| {
                        csv_err(k + 1, format!("`{c}` in `{name}` is not a number"))
                    })?,
                };
                column.push(value);
            }
        }
        let time = columns.remove(0);
        let names = &names[1..];
        let reference_of = |name: &str| {
            let wanted = format!("{name}{REFERENCE_SUFFIX}");
            names.iter().position(|n| *n == wanted)
        };
        let has_series = |name: &str| {
            name.strip_suffix(REFERENCE_SUFFIX)
                .is_some_and(|base| names.contains(&base))
        };
        let series = names
            .iter()
            .enumerate()
            .filter(|(_, name)| !has_series(name))
            .map(|(k, name)| Series {
                name: name.to_string(),
                values: columns[k].clone(),
                reference: reference_of(name).map(|r| columns[r].clone()),
            })
            .collect();
        Ok(Table {
            source: file_name(path),
            time,
            series,
        })
    }

    /// Every number of the recording's metrics messages, one series each, in the message's
    /// order: the scalars by name, a per-phase list as `<list>.<phase>`, and the heater
    /// zones, inlets and outlets as `<list>.<name>.<field>` (their fields by name, with a
    /// per-phase list inside as `<list>.<name>.<field>.<phase>`). A sample a message lacks
    /// (or holds as NaN) reads NaN.
    pub fn from_recording(path: &Path) -> Result<Table, PlotError> {
        let mut time = Vec::new();
        let mut series: Vec<Series> = Vec::new();
        for message in Messages::open(path)? {
            let message = message?;
            if message.schema.as_deref() != Some(SeparatorMetrics::TYPE_NAME) {
                continue;
            }
            let Ok(metrics) = SeparatorMetrics::from_cdr(&message.data) else {
                tracing::warn!(
                    "{}: undecodable metrics at {} ns passed over",
                    path.display(),
                    message.log_time
                );
                continue;
            };
            let k = time.len();
            time.push(metrics.header.stamp.seconds());
            for (name, value) in metric_numbers(&metrics) {
                let at = match series.iter().position(|s| s.name == name) {
                    Some(at) => at,
                    None => {
                        series.push(Series {
                            name,
                            values: vec![f64::NAN; k],
                            reference: None,
                        });
                        series.len() - 1
                    }
                };
                series[at].values.push(value);
            }
            for s in &mut series {
                s.values.resize(k + 1, f64::NAN);
            }
        }
        if time.is_empty() {
            return Err(PlotError::NoMetrics(path.to_path_buf()));
        }
        Ok(Table {
            source: file_name(path),
            time,
            series,
        })
    }

    /// The series `names` in that order; without names, the first [`DEFAULT_PANELS`] that
    /// vary.
    pub fn select(self, names: &[String]) -> Result<Table, PlotError> {
        if names.is_empty() {
            let series: Vec<Series> = self
                .series
                .iter()
                .filter(|s| s.varies())
                .take(DEFAULT_PANELS)
                .cloned()
                .collect();
            if series.is_empty() {
                return Err(PlotError::Empty(format!(
                    "no series of {} varies over its {} samples",
                    self.source,
                    self.time.len()
                )));
            }
            return Ok(Table { series, ..self });
        }
        let mut chosen = Vec::new();
        for name in names {
            let found = self
                .series
                .iter()
                .find(|s| s.name == *name)
                .ok_or_else(|| PlotError::Unknown {
                    name: name.clone(),
                    source_name: self.source.clone(),
                    available: self.names(),
                })?;
            chosen.push(found.clone());
        }
        Ok(Table {
            series: chosen,
            ..self
        })
    }

    /// The series' names, in order.
    pub fn names(&self) -> Vec<String> {
        self.series.iter().map(|s| s.name.clone()).collect()
    }
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The numbers of a metrics message as (dotted name, value), in the message's order.
fn metric_numbers(metrics: &SeparatorMetrics) -> Vec<(String, f64)> {
    let value = serde_json::to_value(metrics).unwrap_or_default();
    let mut out = Vec::new();
    let phases = phase_names(&value);
    // The message's own field order (a JSON object's keys come sorted).
    for (name, _) in SeparatorMetrics::fields() {
        if name != "header" {
            flatten(name, &value[name], &phases, &mut out);
        }
    }
    out
}

fn phase_names(value: &serde_json::Value) -> Vec<String> {
    value["phases"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|p| p.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

/// `v` under `name`: a number as itself, a list of numbers by phase, a list of named
/// objects (heater zones, inlets, outlets) by their names.
fn flatten(name: &str, v: &serde_json::Value, phases: &[String], out: &mut Vec<(String, f64)>) {
    use serde_json::Value;
    match v {
        Value::Number(n) => out.push((name.to_string(), n.as_f64().unwrap_or(f64::NAN))),
        // A NaN metric (serialised as null) keeps its place in the order.
        Value::Null => out.push((name.to_string(), f64::NAN)),
        Value::Array(items) => {
            for (k, item) in items.iter().enumerate() {
                let label = match item {
                    Value::Object(o) => o.get("name").and_then(Value::as_str).map(String::from),
                    _ => phases.get(k).cloned(),
                };
                let label = label.unwrap_or_else(|| k.to_string());
                match item {
                    Value::Object(fields) => {
                        let inner = phase_names(item);
                        let inner = if inner.is_empty() { phases } else { &inner };
                        for (field, x) in fields {
                            if field != "name" {
                                flatten(&format!("{name}.{label}.{field}"), x, inner, out);
                            }
                        }
                    }
                    other => flatten(&format!("{name}.{label}"), other, phases, out),
                }
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reference_column_goes_with_its_series_and_empty_cells_are_gaps() {
        let csv = "time,jump,jump_reference,other_reference\n0,1,2,3\n0.5,,2,4\n";
        let t = Table::from_csv(csv, Path::new("a.csv")).unwrap();
        assert_eq!(t.time, [0.0, 0.5]);
        assert_eq!(t.names(), ["jump", "other_reference"]);
        assert_eq!(t.series[0].reference.as_deref(), Some(&[2.0, 2.0][..]));
        assert!(t.series[0].values[1].is_nan());
        assert!(t.series[1].reference.is_none());
    }

    #[test]
    fn bad_csv_names_the_line_and_the_cell() {
        let err = |csv: &str| {
            Table::from_csv(csv, Path::new("b.csv"))
                .unwrap_err()
                .to_string()
        };
        assert!(err("x,y\n1,2\n").contains("must start with a `time` column"));
        assert!(err("time,y\n1,2\n2,oops\n").contains("line 3: `oops` in `y`"));
        assert!(err("time,y\n1,2,3\n").contains("line 2: 3 cells"));
    }

    #[test]
    fn an_unknown_series_lists_what_there_is_and_constant_ones_are_left_out() {
        let t = Table::from_csv("time,a,b\n0,1,5\n1,2,5\n", Path::new("c.csv")).unwrap();
        let err = t.clone().select(&["z".into()]).unwrap_err().to_string();
        assert!(
            err.contains("no series `z` in c.csv; it has: a, b"),
            "{err}"
        );
        assert_eq!(t.clone().select(&[]).unwrap().names(), ["a"]);
        assert_eq!(t.select(&["b".into()]).unwrap().names(), ["b"]);
    }

    #[test]
    fn metrics_flatten_by_phase_and_by_name() {
        use crate::msgs::types::{HeaterZone, InletFlow};
        let metrics = SeparatorMetrics {
            water_level: 0.03,
            phases: vec!["gas".into(), "water".into()],
            mass_flow_in: vec![0.1, 0.2],
            heaters: vec![HeaterZone {
                name: "wall".into(),
                temperature: 330.0,
                ..HeaterZone::default()
            }],
            inlets: vec![InletFlow {
                name: "feed".into(),
                mass: vec![1.0, 2.0],
                ..InletFlow::default()
            }],
            ..SeparatorMetrics::default()
        };
        let numbers = metric_numbers(&metrics);
        let get = |name: &str| numbers.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
        assert_eq!(get("water_level"), Some(0.03));
        assert_eq!(get("mass_flow_in.water"), Some(0.2));
        assert_eq!(get("heaters.wall.temperature"), Some(330.0));
        assert_eq!(get("inlets.feed.mass.water"), Some(2.0));
        assert_eq!(get("header"), None);
    }
}
