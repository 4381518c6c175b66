//! The float type of the solver: f64.
//!
//! Everything numeric in `sph/` and `analysis/` uses [`Real`], [`Vec2`] and [`Mat2`] and
//! converts at its edges with [`real`] / `as f64`, so that making the solver generic over its
//! float type (for the speed/accuracy study) is a change of these aliases into a type
//! parameter, not a hunt through the code. A build-time `f32` switch existed until
//! 2026-12-16; it was removed because it changed public types and was never built in CI,
//! though it measured up to 1.36× faster at 10⁵ particles (docs/validation.md): f32 should
//! come back as a type parameter with both instantiations tested.

/// Scalar float type of the solver state.
pub type Real = f64;
/// 2D vector of [`Real`].
pub type Vec2 = glam::DVec2;
/// 2x2 matrix of [`Real`].
pub type Mat2 = glam::DMat2;
pub use std::f64::consts::PI;

/// Converts a scene value (f64) to the solver's float type.
#[inline]
pub fn real(x: f64) -> Real {
    x as Real
}

/// Converts a scene vector to the solver's vector type.
#[inline]
pub fn vec2(v: [f64; 2]) -> Vec2 {
    Vec2::new(real(v[0]), real(v[1]))
}
