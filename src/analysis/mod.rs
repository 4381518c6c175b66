//! Measurements on the particle state: shapes of dispersed bodies, the pressure jump and
//! the angles of a lens.
//! Reads `sph` state; writes nothing back.

pub mod bodies;
pub mod contour;
pub mod laplace;
pub mod lens;
pub mod phase_body;
pub mod tracking;
