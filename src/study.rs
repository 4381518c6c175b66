//! `bubbly study CASE`: a validation case run over a grid of choices (resolution and any
//! scene value `--set` takes: kernel, h/Δx, scheme, CFL, shifting, ...), each run's error
//! per metric beside its cost, in one CSV, and per metric a plot of error against cost with
//! the Pareto front marked.
//!
//! A grid is TOML:
//!
//! ```toml
//! resolution = [6.25, 12.5]     # R/Δx (L/Δx for the heat cases); absent: the scene's own
//! end_time = 1.0                # optional: every run stops here
//! preset = ["fast", "balanced"] # optional: presets by name or file, before the [set] keys
//! [set]                         # each key a list of values, as `--set KEY=VALUE` takes them
//! "numerics.scheme" = ["dual_time", "predictor_corrector"]
//! ```
//!
//! Every combination is a choice. Before any run, every choice's scene is built, so that a
//! key the scene lacks or a value it refuses fails at once, naming the entry. Each finished
//! choice appends its rows to `study.csv`; a study started again in the same directory
//! skips the choices the file holds (a wider grid adds only its new ones), and a run cut off
//! mid-way resumes from its checkpoint (`run_N.ck`, saved every 5 minutes).

use crate::cases::{self, CaseError, CaseOptions, CaseResult};
use crate::scene::preset;
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The grid entry that takes presets by name (`preset = ["fast", "balanced"]`).
const PRESET: &str = "preset";

/// The file a study writes its rows to, in its directory.
pub const CSV_NAME: &str = "study.csv";

/// Why a study could not run.
#[derive(Debug, Error)]
pub enum StudyError {
    /// The grid file does not parse or holds an entry the study does not know.
    #[error("grid {file}: {what}")]
    Grid {
        /// The grid file (or `default`).
        file: String,
        /// What is wrong.
        what: String,
    },
    /// A choice's scene cannot be built: the entry that makes it so.
    #[error("grid {file}: choice `{choice}` cannot run: {cause}")]
    Choice {
        /// The grid file.
        file: String,
        /// The choice.
        choice: String,
        /// Cause (boxed: a case's error is large).
        cause: Box<CaseError>,
    },
    /// The directory holds a study of another case (or a file that is not a study's).
    #[error("{0} holds another case's study, or is not a study's; give another --out")]
    Other(PathBuf),
    /// A run failed.
    #[error("choice `{choice}`: {cause}")]
    Run {
        /// The choice.
        choice: String,
        /// Cause (boxed: a case's error is large).
        cause: Box<CaseError>,
    },
    /// Reading or writing the study's files.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
}

/// The choices to run: each resolution with each combination of the `set` values.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Where it came from, for messages.
    pub file: String,
    /// Resolutions (R/Δx or L/Δx); empty: the scene's own.
    pub resolution: Vec<f64>,
    /// Every run stops here when given.
    pub end_time: Option<f64>,
    /// Scene keys (in alphabetical order, as TOML tables read) and the values each takes.
    pub set: Vec<(String, Vec<String>)>,
}

/// One point of a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    /// R/Δx or L/Δx; `None`: the scene's own.
    pub resolution: Option<f64>,
    /// `KEY=VALUE` overrides.
    pub set: Vec<(String, String)>,
}

impl Choice {
    /// `resolution=12.5 numerics.scheme=dual_time` (what the CSV's `choice` column holds).
    pub fn label(&self) -> String {
        let mut parts = Vec::new();
        if let Some(r) = self.resolution {
            parts.push(format!("resolution={r}"));
        }
        parts.extend(self.set.iter().map(|(k, v)| format!("{k}={v}")));
        if parts.is_empty() {
            "shipped".into()
        } else {
            parts.join(" ")
        }
    }

    fn options(&self, end_time: Option<f64>) -> CaseOptions {
        CaseOptions {
            resolution: self.resolution,
            end_time,
            overrides: self
                .set
                .iter()
                .flat_map(|(k, v)| match k.as_str() {
                    PRESET => preset::overrides(v).expect("checked when the grid was read"),
                    _ => vec![format!("{k}={v}")],
                })
                .collect(),
            ..CaseOptions::default()
        }
    }
}

/// A grid value as `--set` takes it: a string bare (`dual_time`) unless bare it would read
/// as another type (`"1.5"`, `"true"`), everything else as TOML writes it.
fn override_text(value: &toml::Value) -> String {
    match value.as_str() {
        Some(s) if format!("x = {s}").parse::<toml::Table>().is_err() => s.to_string(),
        _ => value.to_string(),
    }
}

impl Grid {
    /// Parses a grid file's text.
    pub fn parse(text: &str, file: &str) -> Result<Grid, StudyError> {
        let err = |what: String| StudyError::Grid {
            file: file.to_string(),
            what,
        };
        let table: toml::Table = text.parse().map_err(|e| err(format!("{e}")))?;
        let mut grid = Grid {
            file: file.to_string(),
            resolution: Vec::new(),
            end_time: None,
            set: Vec::new(),
        };
        let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
        for (key, value) in &table {
            match key.as_str() {
                "resolution" => {
                    let list = value
                        .as_array()
                        .ok_or_else(|| err("`resolution` must be a list of numbers".into()))?;
                    for v in list {
                        match number(v) {
                            Some(r) if r > 0.0 && r.is_finite() => grid.resolution.push(r),
                            _ => {
                                return Err(err(format!(
                                    "resolution {v} is not a positive number"
                                )));
                            }
                        }
                    }
                }
                PRESET => {
                    let names = value
                        .as_array()
                        .filter(|a| !a.is_empty())
                        .ok_or_else(|| err("`preset` must be a non-empty list of names".into()))?;
                    let mut list = Vec::new();
                    for name in names {
                        let name = name
                            .as_str()
                            .ok_or_else(|| err(format!("preset {name} is not a name")))?;
                        preset::overrides(name).map_err(|e| err(e.to_string()))?;
                        list.push(name.to_string());
                    }
                    // The presets vary slowest of the set, and come before its keys.
                    grid.set.insert(0, (PRESET.to_string(), list));
                }
                "end_time" => match number(value) {
                    Some(t) if t > 0.0 => grid.end_time = Some(t),
                    _ => return Err(err(format!("end_time {value} is not a positive number"))),
                },
                "set" => {
                    let set = value
                        .as_table()
                        .ok_or_else(|| err("`set` must be a table of KEY = [values]".into()))?;
                    for (k, values) in set {
                        let values =
                            values.as_array().filter(|a| !a.is_empty()).ok_or_else(|| {
                                err(format!("set.\"{k}\" must be a non-empty list of values"))
                            })?;
                        grid.set
                            .push((k.clone(), values.iter().map(override_text).collect()));
                    }
                }
                other => {
                    return Err(err(format!(
                        "unknown entry `{other}` (a grid holds resolution, end_time, preset and [set])"
                    )));
                }
            }
        }
        Ok(grid)
    }

    /// Reads a grid file.
    pub fn read(path: &Path) -> Result<Grid, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|cause| StudyError::Io {
            path: path.to_path_buf(),
            cause,
        })?;
        Grid::parse(&text, &path.display().to_string())
    }

    /// Without a grid file: the case at its shipped resolution under both time-stepping
    /// schemes.
    pub fn default_grid() -> Grid {
        Grid::parse(
            "[set]\n\"numerics.scheme\" = [\"dual_time\", \"predictor_corrector\"]\n",
            "(default)",
        )
        .expect("the default grid parses")
    }

    /// Every combination: the resolution outermost, the last `set` key varying fastest.
    pub fn choices(&self) -> Vec<Choice> {
        let resolutions: Vec<Option<f64>> = if self.resolution.is_empty() {
            vec![None]
        } else {
            self.resolution.iter().copied().map(Some).collect()
        };
        let mut sets: Vec<Vec<(String, String)>> = vec![Vec::new()];
        for (key, values) in &self.set {
            sets = sets
                .into_iter()
                .flat_map(|prefix| {
                    values.iter().map(move |v| {
                        let mut s = prefix.clone();
                        s.push((key.clone(), v.clone()));
                        s
                    })
                })
                .collect();
        }
        resolutions
            .into_iter()
            .flat_map(|resolution| {
                sets.iter().map(move |set| Choice {
                    resolution,
                    set: set.clone(),
                })
            })
            .collect()
    }
}

/// What a study did.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct StudyReport {
    /// The CSV.
    pub csv: PathBuf,
    /// Choices in the grid.
    pub choices: usize,
    /// Choices run now.
    pub ran: usize,
    /// Choices found done in the CSV and skipped.
    pub skipped: usize,
    /// The error-against-cost plots, one per metric.
    pub plots: Vec<PathBuf>,
}

/// What a study tells its caller as it goes.
pub enum StudyEvent<'a> {
    /// Choice `index` (0-based) of `total` starts.
    Start {
        /// Its index.
        index: usize,
        /// Choices in all.
        total: usize,
        /// Its label.
        label: &'a str,
    },
    /// The run's simulated time and end.
    Progress(f64, f64),
}

const HEADER: &str = "case,choice,metric,value,reference,rel_error,pass,particles,steps,wall_s,\
                      simulated_s,wall_s_per_simulated_s,particle_steps_per_s,bytes_per_particle";

/// Runs `case` over `grid` into `dir`.
pub fn run(
    case: &str,
    grid: &Grid,
    dir: &Path,
    events: &mut dyn FnMut(StudyEvent),
) -> Result<StudyReport, StudyError> {
    let choices = grid.choices();
    // Every choice's scene first: a bad entry stops the study before it costs anything.
    let mut ends = Vec::new();
    for choice in &choices {
        let scene = cases::scene_of(case, &choice.options(grid.end_time)).map_err(|cause| {
            StudyError::Choice {
                file: grid.file.clone(),
                choice: choice.label(),
                cause: Box::new(cause),
            }
        })?;
        ends.push(scene.numerics.end_time);
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |cause| StudyError::Io { path, cause }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let csv = dir.join(CSV_NAME);
    let done = done_choices(&csv, case)?;
    if !csv.exists() {
        std::fs::write(&csv, format!("{HEADER}\n")).map_err(io(&csv))?;
    }
    let mut report = StudyReport {
        csv: csv.clone(),
        choices: choices.len(),
        ..StudyReport::default()
    };
    for (index, (choice, end)) in choices.iter().zip(ends).enumerate() {
        let label = choice.label();
        if done.contains(&label) {
            report.skipped += 1;
            continue;
        }
        events(StudyEvent::Start {
            index,
            total: choices.len(),
            label: &label,
        });
        let checkpoint = dir.join(format!("run_{index}.ck"));
        let opts = CaseOptions {
            checkpoint: Some(checkpoint.clone()),
            ..choice.options(grid.end_time)
        };
        let results = cases::run(case, &opts, &mut |t, e| events(StudyEvent::Progress(t, e)))
            .map_err(|cause| StudyError::Run {
                choice: label.clone(),
                cause: Box::new(cause),
            })?;
        append_rows(&csv, case, &label, end, &results)?;
        std::fs::remove_file(&checkpoint).ok();
        report.ran += 1;
    }
    report.plots = crate::plot::pareto::draw_study(&csv, dir).map_err(|e| StudyError::Io {
        path: dir.to_path_buf(),
        cause: std::io::Error::other(e.to_string()),
    })?;
    Ok(report)
}

/// The choices `csv` already holds (none when it does not exist).
fn done_choices(csv: &Path, case: &str) -> Result<BTreeSet<String>, StudyError> {
    let Ok(text) = std::fs::read_to_string(csv) else {
        return Ok(BTreeSet::new());
    };
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        return Err(StudyError::Other(csv.to_path_buf()));
    }
    let mut done = BTreeSet::new();
    for line in lines {
        let mut cells = line.splitn(3, ',');
        if cells.next() != Some(case) {
            return Err(StudyError::Other(csv.to_path_buf()));
        }
        if let Some(choice) = cells.next() {
            done.insert(choice.to_string());
        }
    }
    Ok(done)
}

fn append_rows(
    csv: &Path,
    case: &str,
    label: &str,
    simulated: f64,
    results: &[CaseResult],
) -> Result<(), StudyError> {
    let io = |cause| StudyError::Io {
        path: csv.to_path_buf(),
        cause,
    };
    let mut rows = String::new();
    for r in results {
        let per_sim = r.wall_s / simulated;
        let rate = r.particles as f64 * r.steps as f64 / r.wall_s.max(1e-9);
        rows.push_str(&format!(
            "{case},{label},{},{},{},{},{},{},{},{},{},{per_sim},{rate},{}\n",
            r.metric,
            r.value,
            r.reference,
            r.rel_error,
            r.pass,
            r.particles,
            r.steps,
            r.wall_s,
            simulated,
            r.bytes_per_particle.round()
        ));
    }
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(csv)
        .map_err(io)?;
    f.write_all(rows.as_bytes()).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_is_every_combination_and_bad_entries_are_named() {
        let grid = Grid::parse(
            "resolution = [5, 10]\n[set]\n\"a.b\" = [1, 2]\n\"c\" = [\"x\"]\n",
            "g.toml",
        )
        .unwrap();
        let labels: Vec<String> = grid.choices().iter().map(Choice::label).collect();
        assert_eq!(
            labels,
            [
                "resolution=5 a.b=1 c=x",
                "resolution=5 a.b=2 c=x",
                "resolution=10 a.b=1 c=x",
                "resolution=10 a.b=2 c=x",
            ]
        );
        let err = |text: &str| Grid::parse(text, "g.toml").unwrap_err().to_string();
        assert!(err("resolutions = [1]").contains("unknown entry `resolutions`"));
        assert!(err("resolution = [0]").contains("resolution 0 is not a positive number"));
        assert!(err("[set]\nk = []").contains("set.\"k\" must be a non-empty list"));
        assert_eq!(Grid::default_grid().choices().len(), 2);
    }

    #[test]
    fn a_grid_takes_presets_by_name_and_runs_their_keys_before_its_own() {
        let grid = Grid::parse(
            "preset = [\"fast\", \"accurate\"]\n[set]\n\"numerics.cfl\" = [0.2]\n",
            "g.toml",
        )
        .unwrap();
        let choices = grid.choices();
        let labels: Vec<String> = choices.iter().map(Choice::label).collect();
        assert_eq!(
            labels,
            [
                "preset=fast numerics.cfl=0.2",
                "preset=accurate numerics.cfl=0.2"
            ]
        );
        let fast = choices[0].options(None).overrides;
        assert_eq!(
            fast[..fast.len() - 1],
            preset::overrides("fast").unwrap()[..]
        );
        assert_eq!(fast.last().unwrap(), "numerics.cfl=0.2");
        let err = Grid::parse("preset = [\"fastest\"]", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("--preset fastest"), "{err}");
    }
}
