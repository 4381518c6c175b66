//! # bubbly
//!
//! A multiphase weakly-compressible SPH solver (Sun et al. 2025) for oil–water–gas bubbly
//! flows, built to run as a co-simulation component.
//!
//! The library is the product; the `bubbly` binary is a thin CLI over it. Layers, top down:
//! - [`cosim`]: the co-simulation node (command schedule, outputs, conversion to messages) and
//!   its runtime loop (pacing, dispatch), over [`transport`] adapters (ROS 2, Zenoh, iceoryx2,
//!   Foxglove) and [`record`] (MCAP); below them [`contract`] (the topic table, node settings)
//!   and [`msgs`] (the wire layer: message types, CDR, hashes, frame layout).
//! - [`Simulation`]: the embedding API — build from a scene, step, advance to a time, apply a
//!   [`Command`], read state.
//! - [`scene`]: TOML scene files, overrides, validation, building a solver.
//! - [`analysis`]: bubble and droplet measurements (area, centroid, circularity, pressure jump).
//! - [`render`]: a recorded moment as a PNG picture (`bubbly render`), over [`record`]'s
//!   reader and [`msgs`].
//! - [`cases`]: reference cases for `bubbly validate` (they drive a `Simulation` like any user).
//! - [`sph`]: the numerics, with no I/O.
//!
//! ```no_run
//! use bubbly::{Scene, Simulation};
//! let scene = Scene::load("config/scenes/square_droplet.toml".as_ref(), &[]).unwrap();
//! let mut sim = Simulation::new(scene).unwrap();
//! sim.advance_to(0.1).unwrap();
//! println!("{:?}", sim.diagnostics());
//! ```

// `as f64` marks where the solver's float type (src/real.rs) meets f64 interfaces.
#![allow(clippy::unnecessary_cast)]

/// The README's Rust blocks, compiled (and, unless `no_run`, run) as doc tests, so that the
/// guide's code keeps to the API (tests/scenes.rs checks its scenes and commands).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

pub mod analysis;
pub mod bench;
pub mod cases;
pub mod checkpoint;
pub mod command;
pub mod contract;
pub mod cosim;
pub mod export;
pub mod extremes;
pub mod msgs;
pub mod output;
pub mod paraview;
pub mod plot;
pub mod real;
pub mod record;
pub mod render;
pub mod scene;
mod simulation;
pub mod sph;
pub mod study;
pub mod transport;

/// The version and the git commit the binary was built from, as `bubbly --version` prints it
/// and every recording's metadata holds it.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("BUBBLY_GIT_COMMIT"),
    ")"
);

pub use command::{Command, CommandError, Controls};
pub use scene::{Scene, SceneError};
pub use simulation::{Simulation, SimulationError};
pub use sph::health::SimError;
pub use sph::solver::{Diagnostics, StepReport};
