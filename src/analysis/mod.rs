//! Measurements on the particle state: shapes of dispersed bodies and the pressure jump.
//! Reads `sph` state; writes nothing back.

pub mod bodies;
pub mod contour;
pub mod laplace;
pub mod phase_body;
