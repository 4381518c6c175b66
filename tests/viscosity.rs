//! Viscous decay of a Taylor–Green vortex in a periodic box: each viscous form must damp it at
//! the rate of the fluid's own viscosity, `KE(t) = KE(0) exp(-16 π² ν t)` (box side 1).

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::Scene;
use bubbly::real::{PI, Real, Vec2};
use bubbly::sph::solver::Solver;

const NU: f64 = 0.01;
const U0: f64 = 0.1;

/// The effective kinematic viscosity the solver shows on the vortex up to `end`.
fn effective_viscosity(form: &str, jitter: f64) -> f64 {
    let text = format!(
        r#"
name = "taylor_green"
[domain]
min = [0.0, 0.0]
max = [1.0, 1.0]
[boundary]
left = "periodic"
right = "periodic"
bottom = "periodic"
top = "periodic"
[phase.fluid]
density = 1.0
viscosity = {NU}
[[body]]
phase = "fluid"
rectangle = {{ min = [0.0, 0.0], max = [1.0, 1.0] }}
[characteristic]
velocity = {U0}
[eos]
sound_speed = 2.0
background_pressure = 0.5
[viscosity]
form = "{form}"
[numerics]
dx = 0.025
h_over_dx = 1.4
kernel = "gaussian"
jitter = {jitter}
seed = 3
end_time = 1.0
output_interval = 0.1
"#
    );
    let scene = Scene::parse(&text, "taylor_green.toml", &[]).unwrap();
    let mut built = scene.build().unwrap();
    let k = 2.0 * PI;
    let p = &mut built.particles;
    for (v, x) in p.vel.iter_mut().zip(&p.pos) {
        let u = U0 as Real;
        *v = Vec2::new(
            u * (k * x.x).sin() * (k * x.y).cos(),
            -u * (k * x.x).cos() * (k * x.y).sin(),
        );
    }
    let mut solver = Solver::new(built.config, built.particles);
    let ke0 = solver.diagnostics().kinetic_energy;
    let end = 0.5;
    while solver.time() < end {
        solver.step(Some(end - solver.time())).unwrap();
    }
    let ke = solver.diagnostics().kinetic_energy;
    -(ke / ke0).ln() / (16.0 * (PI as f64).powi(2) * solver.time())
}

/// Measured (jitter 0 / 0.2): type 2 −0.4 % / −1.7 %, type 1 +6.0 % / +3.3 %. Type 1's excess
/// is its lattice error (its summand is not smooth at r = 0): it over-damps the bulk.
#[test]
fn the_viscous_forms_damp_a_taylor_green_vortex_at_the_fluids_viscosity() {
    for jitter in [0.0, 0.2] {
        for (form, tolerance) in [("laplacian", 0.03), ("stress", 0.08)] {
            let nu = effective_viscosity(form, jitter);
            eprintln!("{form}, jitter {jitter}: ν_eff = {nu:.5} (ν = {NU})");
            assert!((nu / NU - 1.0).abs() < tolerance, "{form}: {nu}");
        }
        // One viscosity everywhere: the transpose term is zero and the run is type 2's.
        assert_eq!(
            effective_viscosity("laplacian_with_transpose", jitter).to_bits(),
            effective_viscosity("laplacian", jitter).to_bits()
        );
    }
}
