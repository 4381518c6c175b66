//! File outputs of `bubbly run`: the diagnostics CSV and particle frames as CSV.
//! (The MCAP recorder replaces frames once the co-simulation node lands.)
//!
//! - `diagnostics.csv`: `time,dt,step,kinetic_energy,max_speed,max_density_error,total_mass`,
//!   one row per output interval.
//! - `frames/frame_NNNNN.csv`: `id,phase,x,y,vx,vy,density,pressure`, one row per fluid
//!   particle; `phase` is the phase name; frame `N` is at time `N × output_interval`.

use crate::Simulation;
use crate::sph::solver::Diagnostics;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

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

/// Writes particle frames into a folder.
pub struct FrameWriter {
    dir: PathBuf,
}

impl FrameWriter {
    /// Creates the folder.
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        Ok(FrameWriter {
            dir: dir.to_path_buf(),
        })
    }

    /// Writes frame `index` of the simulation's current state.
    pub fn write(&self, index: usize, sim: &Simulation) -> std::io::Result<PathBuf> {
        let path = self.dir.join(format!("frame_{index:05}.csv"));
        let mut out = BufWriter::new(File::create(&path)?);
        writeln!(out, "id,phase,x,y,vx,vy,density,pressure")?;
        let solver = sim.solver();
        let p = solver.particles();
        let names = sim.phase_names();
        for i in 0..p.n_fluid {
            let (x, v) = (p.pos[i], p.vel[i]);
            writeln!(
                out,
                "{},{},{},{},{},{},{},{}",
                p.id[i],
                names[p.phase[i] as usize],
                x.x,
                x.y,
                v.x,
                v.y,
                solver.density(i),
                p.pressure[i]
            )?;
        }
        out.flush()?;
        Ok(path)
    }
}
