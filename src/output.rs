//! The diagnostics CSV of `bubbly run` (beside its MCAP recording, which holds the particles):
//! `time,dt,step,kinetic_energy,max_speed,max_density_error,total_mass`, one row at the first
//! step at or after each `numerics.output_interval`.

use crate::sph::solver::Diagnostics;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Appends diagnostics rows to a CSV file.
pub struct DiagnosticsCsv {
    out: BufWriter<File>,
}

impl DiagnosticsCsv {
    /// Creates the file and writes its header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(
            out,
            "time,dt,step,kinetic_energy,max_speed,max_density_error,total_mass"
        )?;
        Ok(DiagnosticsCsv { out })
    }

    /// Writes one row and flushes, so a killed run keeps every row written so far.
    pub fn write(&mut self, d: &Diagnostics) -> std::io::Result<()> {
        writeln!(
            self.out,
            "{},{:e},{},{:e},{:e},{:e},{:e}",
            d.time, d.dt, d.step, d.kinetic_energy, d.max_speed, d.max_density_error, d.total_mass
        )?;
        self.out.flush()
    }
}
