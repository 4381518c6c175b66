//! Momentum is conserved in a periodic box without walls or gravity: pressure, viscosity
//! and repulsion forces are pairwise antisymmetric.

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
seed = 5
"#;

#[test]
fn periodic_box_conserves_momentum() {
    let scene = Scene::parse(SCENE, "periodic_box", &[]).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let momentum = |sim: &Simulation| {
        let s = sim.solver();
        let p = s.particles();
        let (mut total, mut scale) = (bubbly::real::Vec2::ZERO, 0.0);
        for i in 0..p.n_fluid {
            let m = s.config().phases[p.phase[i] as usize].mass;
            total += m * p.vel[i];
            scale += m * p.vel[i].length();
        }
        (total, scale)
    };
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let (total, scale) = momentum(&sim);
    assert!(
        scale > 1e-6,
        "the jittered box should be moving (Σ m|v| = {scale})"
    );
    assert!(
        total.length() < 1e-10 * scale,
        "Σ m v = {total} against Σ m |v| = {scale}"
    );
}
