//! Checkpoints: everything a run evolves, in one file, so that a long run can stop and go on
//! bit-identically (the R/Δx = 50 validations take hours on two cores).
//!
//! What is saved is what the run carries from step to step: every state column of the
//! particle-field registry (real particles only), the next particle id, the clock, the step
//! count and the controls. Everything else (ghosts, neighbour lists, scratch fields such as
//! pressure) is recomputed on restore from these, exactly as the run that saved it had it.
//!
//! File layout, little-endian: `BUBBLYCK`, a `u64` header length, the header as TOML (format,
//! float width, scene as run, clock, counts, the columns' names and types, controls, the
//! caller's own state; TOML because its floats read back bit-exactly and it has NaN and
//! infinities), then each column's values in header order (floats of the solver's width,
//! vectors as x, y pairs, kinds as their codes).

use crate::command::Controls;
use crate::real::Real;
use crate::sph::fields::{ColumnData, FieldType};
use crate::sph::particles::{Particles, SavedState};
use crate::sph::physics::openings::OpeningsState;
use crate::sph::solver::Clock;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

const MAGIC: &[u8; 8] = b"BUBBLYCK";
/// 3: an inlet's running state is per column (its buffer slows by its ends).
const FORMAT: u32 = 3;

/// Why a checkpoint cannot be written or used.
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// Reading or writing the file failed.
    #[error("checkpoint {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (in the message, so not a `source`: a chain would print it twice).
        cause: std::io::Error,
    },
    /// Not a checkpoint, or a damaged one.
    #[error("checkpoint {path} is not usable: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Written for another scene (or other overrides) than the one asked for.
    #[error(
        "checkpoint {path} was written for another scene: {difference}; \
         remove it or run the scene it was written for"
    )]
    SceneMismatch {
        /// The file.
        path: PathBuf,
        /// The first line that differs, both ways.
        difference: String,
    },
}

/// The clock and control state saved beside the particles.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Header {
    format: u32,
    real_bytes: u32,
    /// The scene as run (TOML) with its end time set to 0: a run may be continued further.
    scene: String,
    time: f64,
    step: u64,
    last_dt: f64,
    /// Acoustic sub-steps so far (absent before 2026-12-24: 0). A counter, not state: the
    /// hash leaves it out.
    #[serde(default)]
    substeps: u64,
    /// Real particles (fluid, then walls).
    particles: usize,
    /// How many of them are walls.
    #[serde(default)]
    walls: usize,
    next_id: u32,
    /// `(name, type)` of each saved column, in body order.
    columns: Vec<(String, String)>,
    controls: Controls,
    /// The inlets' and outlets' running state (absent in a closed box).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    openings: Option<OpeningsState>,
    /// The caller's own state (e.g. a validation case's samples so far).
    extra: toml::Value,
}

/// A run's state at the end of a step.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    header: Header,
    /// The state columns of the real particles.
    pub(crate) state: SavedState,
}

impl Checkpoint {
    /// A checkpoint of the given state; `scene` is the scene as run, as TOML, end time 0.
    pub(crate) fn new(
        scene: String,
        clock: Clock,
        controls: &Controls,
        particles: &Particles,
        openings: Option<&OpeningsState>,
        extra: toml::Value,
    ) -> Self {
        let Clock {
            time,
            step,
            last_dt,
            substeps,
        } = clock;
        let state = particles.saved_state();
        Checkpoint {
            header: Header {
                format: FORMAT,
                real_bytes: size_of::<Real>() as u32,
                scene,
                time,
                step,
                last_dt,
                substeps,
                particles: state.n,
                walls: state.walls,
                next_id: state.next_id,
                columns: state
                    .columns
                    .iter()
                    .map(|(name, data)| (name.clone(), data.ty().name().to_string()))
                    .collect(),
                controls: controls.clone(),
                openings: openings.cloned(),
                extra,
            },
            state,
        }
    }

    /// Simulation time of the saved state.
    pub fn time(&self) -> f64 {
        self.header.time
    }

    /// Steps taken up to the saved state.
    pub fn step(&self) -> u64 {
        self.header.step
    }

    /// Where the saved run stood.
    pub(crate) fn clock(&self) -> Clock {
        let h = &self.header;
        Clock {
            time: h.time,
            step: h.step,
            last_dt: h.last_dt,
            substeps: h.substeps,
        }
    }

    /// The saved controls.
    pub(crate) fn controls(&self) -> &Controls {
        &self.header.controls
    }

    /// The saved inlet and outlet state.
    pub(crate) fn openings(&self) -> Option<&OpeningsState> {
        self.header.openings.as_ref()
    }

    /// The caller's own state.
    pub fn extra(&self) -> &toml::Value {
        &self.header.extra
    }

    /// Errors unless the checkpoint was written for `scene` (as `Scene::checkpoint_text`
    /// writes it). The saved scene is read back and written again as this version writes
    /// scenes first, so that a checkpoint from before a scene key was added still matches
    /// (a new key's default must keep the physics it had), and one saved under another
    /// density-error bound too.
    pub(crate) fn check_scene(&self, asked: &str, path: &Path) -> Result<(), CheckpointError> {
        let rewritten = toml::from_str::<crate::scene::Scene>(&self.header.scene)
            .ok()
            .map(|scene| scene.checkpoint_text());
        let saved = rewritten.as_deref().unwrap_or(&self.header.scene);
        if asked == saved {
            return Ok(());
        }
        let (mut saved_lines, mut asked_lines) = (saved.lines(), asked.lines());
        let difference = loop {
            match (saved_lines.next(), asked_lines.next()) {
                (Some(a), Some(b)) if a == b => continue,
                (a, b) => {
                    break format!(
                        "saved `{}`, asked `{}`",
                        a.unwrap_or("(end)"),
                        b.unwrap_or("(end)")
                    );
                }
            }
        };
        Err(CheckpointError::SceneMismatch {
            path: path.to_path_buf(),
            difference,
        })
    }

    /// Writes the checkpoint to `path` (through `path` + `.tmp`, so a stop mid-write keeps
    /// the previous checkpoint).
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let io = |cause| CheckpointError::Io {
            path: path.to_path_buf(),
            cause,
        };
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp).map_err(io)?);
        let header = toml::to_string(&self.header)
            .expect("the header serialises")
            .into_bytes();
        let mut body = Vec::new();
        for (_, data) in &self.state.columns {
            data.write_le(&mut body);
        }
        f.write_all(MAGIC).map_err(io)?;
        f.write_all(&(header.len() as u64).to_le_bytes())
            .map_err(io)?;
        f.write_all(&header).map_err(io)?;
        f.write_all(&body).map_err(io)?;
        f.into_inner()
            .map_err(|e| io(e.into_error()))?
            .sync_all()
            .map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// SHA-256 (hex) of the evolving state: the clock, the particle counts, every state
    /// column's bits, the controls and the openings. Two runs with the same hash are
    /// bit-identical; the scene text and the caller's own state are left out, so that
    /// checkpoints of the same state written by two builds or at two paths hash alike.
    pub fn state_hash(&self) -> String {
        use sha2::{Digest, Sha256};
        let h = &self.header;
        let mut hasher = Sha256::new();
        hasher.update(h.time.to_le_bytes());
        hasher.update(h.step.to_le_bytes());
        hasher.update(h.last_dt.to_le_bytes());
        for count in [self.state.n, self.state.walls, self.state.next_id as usize] {
            hasher.update((count as u64).to_le_bytes());
        }
        let mut body = Vec::new();
        for (name, data) in &self.state.columns {
            hasher.update(name.as_bytes());
            body.clear();
            data.write_le(&mut body);
            hasher.update(&body);
        }
        let controls = toml::to_string(&h.controls).expect("the controls serialise");
        hasher.update(controls.as_bytes());
        if let Some(openings) = &h.openings {
            let text = toml::to_string(openings).expect("the openings serialise");
            hasher.update(text.as_bytes());
        }
        hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    /// Reads a checkpoint written by [`Checkpoint::write`] with the same float width.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let invalid = |reason: String| CheckpointError::Invalid {
            path: path.to_path_buf(),
            reason,
        };
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|cause| CheckpointError::Io {
                path: path.to_path_buf(),
                cause,
            })?;
        let mut r = ByteReader(&bytes);
        if r.take(8) != Some(MAGIC.as_slice()) {
            return Err(invalid("it does not start with BUBBLYCK".into()));
        }
        let truncated = || invalid("it is truncated".into());
        let header_len = r.u64().ok_or_else(truncated)? as usize;
        let header = std::str::from_utf8(r.take(header_len).ok_or_else(truncated)?)
            .map_err(|e| invalid(format!("bad header: {e}")))?;
        // The format first: another format's header may not parse as this one's.
        #[derive(Deserialize)]
        struct Format {
            format: u32,
        }
        let format: Format =
            toml::from_str(header).map_err(|e| invalid(format!("bad header: {e}")))?;
        if format.format != FORMAT {
            return Err(invalid(format!(
                "format {} (this build reads {FORMAT})",
                format.format
            )));
        }
        let header: Header =
            toml::from_str(header).map_err(|e| invalid(format!("bad header: {e}")))?;
        if header.real_bytes as usize != size_of::<Real>() {
            return Err(invalid(format!(
                "written with {}-bit floats, this build uses {}-bit ones",
                8 * header.real_bytes,
                8 * size_of::<Real>()
            )));
        }
        let mut rest = r.0;
        let mut columns = Vec::new();
        for (name, ty) in &header.columns {
            let ty = [
                FieldType::U8,
                FieldType::U32,
                FieldType::Kind,
                FieldType::Real,
                FieldType::Vec2,
            ]
            .into_iter()
            .find(|t| t.name() == ty)
            .ok_or_else(|| invalid(format!("field {name} has unknown type {ty}")))?;
            let data = ColumnData::read_le(ty, header.particles, &mut rest)
                .ok_or_else(|| invalid(format!("it is truncated or damaged in field {name}")))?;
            columns.push((name.clone(), data));
        }
        if !rest.is_empty() {
            return Err(invalid(format!("{} bytes after the fields", rest.len())));
        }
        let state = SavedState {
            n: header.particles,
            walls: header.walls,
            next_id: header.next_id,
            columns,
        };
        Ok(Checkpoint { header, state })
    }
}

/// Reads little-endian values off the front of a byte slice.
struct ByteReader<'a>(&'a [u8]);

impl<'a> ByteReader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if self.0.len() < n {
            return None;
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Some(head)
    }

    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn scene_text(overrides: &[&str]) -> String {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let path = Path::new("config/scenes/square_droplet.toml");
        Scene::load(path, &overrides).unwrap().checkpoint_text()
    }

    fn checkpoint_of(scene: String) -> Checkpoint {
        let particles = Particles::new(Vec::new(), Vec::new(), &[]);
        let extra = toml::Value::Table(Default::default());
        Checkpoint::new(
            scene,
            Clock::default(),
            &Controls::default(),
            &particles,
            None,
            extra,
        )
    }

    /// Regressions: `eos.background_in` was added with its default written out, and the
    /// R/Δx 50 checkpoints of the version before no longer matched their own scene; then its
    /// default changed from `momentum` to `transport_velocity`, and a checkpoint saved under
    /// the old default must not resume under the new one unasked.
    #[test]
    fn a_checkpoint_matches_its_placement_of_the_background_pressure() {
        let now = scene_text(&[]);
        assert!(
            !now.contains("background_in"),
            "the default is not written: {now}"
        );
        let path = Path::new("old.ck");
        checkpoint_of(now.clone()).check_scene(&now, path).unwrap();
        let momentum = scene_text(&["eos.background_in=momentum"]);
        let old_default = checkpoint_of(momentum.clone());
        let e = old_default.check_scene(&now, path).unwrap_err().to_string();
        assert!(e.contains("momentum"), "{e}");
        old_default.check_scene(&momentum, path).unwrap();
    }
}
