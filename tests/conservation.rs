//! Momentum is conserved in a periodic box without walls or gravity: pressure, pairwise
//! viscosity and repulsion forces are antisymmetric.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::{Scene, Simulation};

const SCENE: &str = r#"
name = "periodic_box"
[domain]
min = [0.0, 0.0]
max = [1.0, 1.0]
[boundary]
left = "periodic"
right = "periodic"
bottom = "periodic"
top = "periodic"
[phase.heavy]
density = 1000.0
viscosity = 1.0
[phase.light]
density = 100.0
viscosity = 0.5
eos_exponent = 1.4
[[body]]
phase = "heavy"
rectangle = { min = [0.0, 0.0], max = [1.0, 1.0] }
[[body]]
phase = "light"
circle = { center = [0.4, 0.55], radius = 0.2 }
[eos]
sound_speed = 20.0
background_pressure = 100.0
[repulsion]
coefficient = 0.05
[numerics]
dx = 0.025
end_time = 1.0
output_interval = 0.1
jitter = 0.3
# A rough start by design: with the default kernel (Wendland C2, 38 pairs a particle) its
# density error reaches 0.21 in 19 steps, past the health check's default 0.2.
max_density_error = 0.3
seed = 5
"#;

/// Σ m v and Σ m |v| after 200 steps of the default scheme with the given viscous form.
fn momentum_after_200_steps(form: &str) -> (bubbly::real::Vec2, f64) {
    momentum_of(form, &[], |sim| {
        for _ in 0..200 {
            sim.step().unwrap();
        }
    })
}

/// Σ m v and Σ m |v| after `run` with the given viscous form and more overrides.
fn momentum_of(
    form: &str,
    more: &[&str],
    run: impl FnOnce(&mut Simulation),
) -> (bubbly::real::Vec2, f64) {
    let mut overrides = vec![format!("viscosity.form={form}")];
    overrides.extend(more.iter().map(|o| o.to_string()));
    let scene = Scene::parse(SCENE, "periodic_box", &overrides).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    run(&mut sim);
    let s = sim.solver();
    let p = s.particles();
    let (mut total, mut scale) = (bubbly::real::Vec2::ZERO, 0.0);
    for i in 0..p.n_fluid {
        let m = s.config().phases[p.phase[i] as usize].mass;
        total += m * p.vel[i];
        scale += m * p.vel[i].length();
    }
    (total, scale as f64)
}

#[test]
fn periodic_box_conserves_momentum() {
    for form in ["laplacian", "stress"] {
        let (total, scale) = momentum_after_200_steps(form);
        assert!(
            scale > 1e-6,
            "the jittered box should be moving (Σ m|v| = {scale})"
        );
        assert!(
            total.length() as f64 <= 1e-10 * scale,
            "{form}: Σ m v = {total} against Σ m |v| = {scale}"
        );
    }
}

/// The default here (viscosities differ) adds `∇μ·(∇v)ᵀ` as a force on each interface
/// particle, not as pair forces: its sum over the box vanishes only as the discretisation
/// converges, and the drift grows with the time run. Measured: 8.4e-6 of Σ m|v| after 200
/// predictor–corrector steps (t = 0.077), 8.3e-6 under the default scheme to the same time
/// (its own 200 advection steps run much further and drifted 1.6e-3).
#[test]
fn the_transpose_term_keeps_momentum_to_discretisation_error() {
    let form = "laplacian_with_transpose";
    let mut until = 0.0;
    let pc = momentum_of(form, &["numerics.scheme=predictor_corrector"], |sim| {
        for _ in 0..200 {
            sim.step().unwrap();
        }
        until = sim.time();
    });
    let default = momentum_of(form, &[], |sim| sim.advance_to(until).unwrap());
    for (scheme, (total, scale)) in [("predictor-corrector", pc), ("default", default)] {
        let drift = total.length() as f64 / scale;
        assert!(drift > 1e-12 && drift < 1e-4, "{scheme}: drift {drift}");
    }
}
