//! The float type of the solver, chosen at build time (`--features f32` for single precision).
//!
//! Everything numeric in `sph/` and `analysis/` uses [`Real`] and [`Vec2`], so a speed/accuracy
//! study can build the same solver in f32 and f64. Scene files are always parsed as f64.

#[cfg(not(feature = "f32"))]
mod precision {
    /// Scalar float type of the solver state.
    pub type Real = f64;
    /// 2D vector of [`Real`].
    pub type Vec2 = glam::DVec2;
    /// 2x2 matrix of [`Real`].
    pub type Mat2 = glam::DMat2;
    pub use std::f64::consts::PI;
}

#[cfg(feature = "f32")]
mod precision {
    /// Scalar float type of the solver state.
    pub type Real = f32;
    /// 2D vector of [`Real`].
    pub type Vec2 = glam::Vec2;
    /// 2x2 matrix of [`Real`].
    pub type Mat2 = glam::Mat2;
    pub use std::f32::consts::PI;
}

pub use precision::*;

/// Converts a scene value (always f64) to the solver's float type.
#[inline]
pub fn real(x: f64) -> Real {
    x as Real
}

/// Converts a scene vector to the solver's vector type.
#[inline]
pub fn vec2(v: [f64; 2]) -> Vec2 {
    Vec2::new(real(v[0]), real(v[1]))
}
