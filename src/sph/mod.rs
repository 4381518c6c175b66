//! Numerics only, no I/O: particles, kernels, neighbour search, EOS, physics modules,
//! boundaries and the solver that chains them into a predictor–corrector step.

pub mod boundary;
pub mod eos;
pub mod fields;
pub mod health;
pub mod kernel;
pub mod neighbours;
pub mod particles;
pub mod phase_matrix;
pub mod physics;
pub mod solver;
