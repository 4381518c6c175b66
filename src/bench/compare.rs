//! `bubbly bench --compare OTHER`: two builds timed in turn (other, this, other, this, …) on
//! the same bench arguments, so that a speed claim is a ratio measured under the same load.
//!
//! Each run is a child process that prints its report as JSON; every throughput row in it
//! (an object with `case`, `particles`, `threads` and `particle_steps_per_s`, wherever it sits
//! in the report, so that builds of other versions compare too) is matched by those three
//! keys. A pair is one run of each build; its ratio is this build's figure over the other's.
//! The children's CPU time comes from the kernel's accounting of waited-for children.

use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// What one child run measured.
#[derive(Clone, Debug, Default)]
struct RunFigures {
    /// `case / particles / threads` → particle-steps per second.
    rows: BTreeMap<String, f64>,
    wall_s: f64,
    cpu_s: f64,
}

/// One compared row (or the whole process), over the pairs.
#[derive(Clone, Debug, Serialize)]
pub struct RatioRow {
    /// `case / particles / threads`, or `process` for the children as a whole.
    pub row: String,
    /// What the ratio is of.
    pub quantity: String,
    /// This build's figure in each pair.
    pub this: Vec<f64>,
    /// The other build's figure in each pair.
    pub other: Vec<f64>,
    /// Median of the per-pair ratios this / other.
    pub median_ratio: f64,
    /// Smallest per-pair ratio.
    pub min_ratio: f64,
    /// Largest per-pair ratio.
    pub max_ratio: f64,
}

/// The comparison's report.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// This build's path.
    pub this: PathBuf,
    /// The other build's path.
    pub other: PathBuf,
    /// The bench arguments both ran.
    pub args: Vec<String>,
    /// Pairs run.
    pub pairs: usize,
    /// Throughput ratios per row (higher is faster), then the children's CPU and wall time
    /// ratios (lower is faster).
    pub rows: Vec<RatioRow>,
}

/// Runs `other` and `this` in turn, `pairs` times each, with `bench <args> --json`.
pub fn compare(
    this: &Path,
    other: &Path,
    args: &[String],
    pairs: usize,
    log: &mut dyn FnMut(&str),
) -> anyhow::Result<Comparison> {
    anyhow::ensure!(pairs >= 1, "--pairs must be at least 1");
    anyhow::ensure!(
        other.is_file(),
        "--compare {}: no such binary",
        other.display()
    );
    let (mut runs_this, mut runs_other) = (Vec::new(), Vec::new());
    for pair in 1..=pairs {
        for (name, binary, runs) in [
            ("other", other, &mut runs_other),
            ("this", this, &mut runs_this),
        ] {
            let figures = run_child(binary, args)?;
            log(&format!(
                "pair {pair}/{pairs}, {name} ({}): {:.1} s wall, {:.1} s CPU, {} rows",
                binary.display(),
                figures.wall_s,
                figures.cpu_s,
                figures.rows.len()
            ));
            runs.push(figures);
        }
    }
    let mut rows = Vec::new();
    for key in runs_this[0].rows.keys() {
        let pick = |runs: &[RunFigures]| -> Option<Vec<f64>> {
            runs.iter().map(|r| r.rows.get(key).copied()).collect()
        };
        if let (Some(this), Some(other)) = (pick(&runs_this), pick(&runs_other)) {
            rows.push(ratio_row(key, "particle-steps/s", this, other));
        }
    }
    anyhow::ensure!(
        !rows.is_empty(),
        "the two builds' reports share no throughput row (same case, particles and threads)"
    );
    let field = |runs: &[RunFigures], f: fn(&RunFigures) -> f64| runs.iter().map(f).collect();
    rows.push(ratio_row(
        "process",
        "CPU s",
        field(&runs_this, |r| r.cpu_s),
        field(&runs_other, |r| r.cpu_s),
    ));
    rows.push(ratio_row(
        "process",
        "wall s",
        field(&runs_this, |r| r.wall_s),
        field(&runs_other, |r| r.wall_s),
    ));
    Ok(Comparison {
        this: this.to_path_buf(),
        other: other.to_path_buf(),
        args: args.to_vec(),
        pairs,
        rows,
    })
}

impl Comparison {
    /// The table a person reads: one line per row with the median and the range of the
    /// per-pair ratios.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{} against {} over {} pair(s) of `bench {}`, ratio this / other per pair:\n",
            self.this.display(),
            self.other.display(),
            self.pairs,
            self.args.join(" ")
        );
        for r in &self.rows {
            out.push_str(&format!(
                "  {:<40} {:<17} median {:.3}, min {:.3}, max {:.3}\n",
                r.row, r.quantity, r.median_ratio, r.min_ratio, r.max_ratio
            ));
        }
        out
    }
}

fn ratio_row(row: &str, quantity: &str, this: Vec<f64>, other: Vec<f64>) -> RatioRow {
    let mut ratios: Vec<f64> = this.iter().zip(&other).map(|(a, b)| a / b).collect();
    ratios.sort_by(f64::total_cmp);
    RatioRow {
        row: row.to_string(),
        quantity: quantity.to_string(),
        median_ratio: median(&ratios),
        min_ratio: ratios[0],
        max_ratio: ratios[ratios.len() - 1],
        this,
        other,
    }
}

/// Median of sorted values (the mean of the middle two for an even count).
fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

fn run_child(binary: &Path, args: &[String]) -> anyhow::Result<RunFigures> {
    let cpu_before = children_cpu_s();
    let start = Instant::now();
    let output = Command::new(binary)
        .arg("bench")
        .args(args)
        .arg("--json")
        .output()
        .map_err(|e| anyhow::anyhow!("cannot start {}: {e}", binary.display()))?;
    let wall_s = start.elapsed().as_secs_f64();
    let cpu_s = children_cpu_s() - cpu_before;
    anyhow::ensure!(
        output.status.success(),
        "{} bench {} failed ({}): {}",
        binary.display(),
        args.join(" "),
        output.status,
        String::from_utf8_lossy(&output.stderr).trim_end()
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).map_err(|e| {
        anyhow::anyhow!(
            "{} bench {} --json printed no JSON report: {e}",
            binary.display(),
            args.join(" ")
        )
    })?;
    let mut rows = BTreeMap::new();
    collect_rows(&report, &mut rows);
    Ok(RunFigures {
        rows,
        wall_s,
        cpu_s,
    })
}

/// Every throughput row in a report, wherever it sits.
fn collect_rows(value: &serde_json::Value, rows: &mut BTreeMap<String, f64>) {
    match value {
        serde_json::Value::Object(map) => {
            let field = |k: &str| map.get(k);
            if let (Some(case), Some(n), Some(t), Some(rate)) = (
                field("case").and_then(|v| v.as_str()),
                field("particles").and_then(|v| v.as_u64()),
                field("threads").and_then(|v| v.as_u64()),
                field("particle_steps_per_s").and_then(|v| v.as_f64()),
            ) {
                rows.insert(format!("{case} / {n} / {t} thread(s)"), rate);
            }
            map.values().for_each(|v| collect_rows(v, rows));
        }
        serde_json::Value::Array(items) => items.iter().for_each(|v| collect_rows(v, rows)),
        _ => {}
    }
}

/// User and system CPU seconds of all waited-for children of this process so far.
fn children_cpu_s() -> f64 {
    // SAFETY: getrusage writes into the struct it is given and reads nothing else.
    let usage = unsafe {
        let mut usage = std::mem::zeroed::<libc::rusage>();
        libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage);
        usage
    };
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    secs(usage.ru_utime) + secs(usage.ru_stime)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_found_wherever_they_sit_and_ratios_are_per_pair() {
        let report = serde_json::json!({
            "square_droplet": [
                {"case": "square_droplet", "particles": 10000, "threads": 1,
                 "particle_steps_per_s": 2.0e5},
            ],
            "scene": [{"row": {"case": "hysing2", "particles": 500, "threads": 2,
                               "particle_steps_per_s": 1.0e5}, "mean_dt": 1e-5}],
        });
        let mut rows = BTreeMap::new();
        collect_rows(&report, &mut rows);
        assert_eq!(rows.len(), 2);
        assert_eq!(rows["hysing2 / 500 / 2 thread(s)"], 1.0e5);
        let r = ratio_row("x", "y", vec![2.0, 3.0, 8.0], vec![1.0, 2.0, 2.0]);
        assert_eq!((r.median_ratio, r.min_ratio, r.max_ratio), (2.0, 1.5, 4.0));
        assert_eq!(median(&[1.0, 2.0, 4.0, 5.0]), 3.0);
    }
}
