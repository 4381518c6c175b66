//! Numerical stability at the density-ratio extremes: a light disc rising in a heavy liquid
//! at ratios 1.25 (oil–water), 10, 100 and 1000 (gas–water) runs through its initial
//! transient (the acoustic waves of the start and the first rise) without NaN, with bounded
//! kinetic energy, with each phase's mass and volume kept, and with no particle stranded in
//! the other fluid.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::{Scene, Simulation};

const GRAVITY: f64 = 0.98;
const RADIUS: f64 = 0.2;
const DX: f64 = 0.025; // R/Δx = 8: 1600 particles
const END_TIME: f64 = 0.15; // four acoustic crossings of the liquid (L/c = 0.036 s)

/// The heavy phase is Hysing's liquid (1000 kg/m³, μ 10); the light one is `ratio` times
/// lighter and, as in Hysing's cases, ten times less viscous but never below μ 0.1.
fn scene(ratio: f64) -> Scene {
    let light_density = 1000.0 / ratio;
    let light_viscosity = (10.0 / ratio).max(0.1);
    let text = format!(
        r#"
name = "ratio_{ratio}"
[domain]
min = [0.0, 0.0]
max = [1.0, 1.0]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "no_slip"
top = "no_slip"
[phase.heavy]
density = 1000.0
viscosity = 10.0
eos_exponent = 7.0
[phase.light]
density = {light_density}
viscosity = {light_viscosity}
eos_exponent = 1.4
[[body]]
phase = "heavy"
rectangle = {{ min = [0.0, 0.0], max = [1.0, 1.0] }}
[[body]]
phase = "light"
circle = {{ center = [0.5, 0.4], radius = {RADIUS} }}
[characteristic]
velocity = 0.25
length = 1.0
radius = {RADIUS}
[eos]
sound_speed = 28.0
[gravity]
acceleration = [0.0, -{GRAVITY}]
[surface_tension]
model = "csf"
coefficient = 1.96
[repulsion]
coefficient = 0.02
[numerics]
dx = {DX}
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = {END_TIME}
output_interval = 0.01
"#
    );
    Scene::parse(&text, "extremes", &[]).unwrap()
}

/// What one phase holds at an instant.
#[derive(Debug, Clone, Copy, Default)]
struct PhaseState {
    particles: usize,
    mass: f64,
    /// `Σ m/ρ`: the phase's volume, which the weakly compressible scheme keeps to its
    /// density error.
    volume: f64,
    /// `Σ ½ m v²`.
    kinetic_energy: f64,
}

fn phase_states(sim: &Simulation) -> [PhaseState; 2] {
    let p = sim.solver().particles();
    let mut out = [PhaseState::default(); 2];
    for i in 0..p.n_fluid {
        let s = &mut out[p.phase[i] as usize];
        let m = p.mass[i] as f64;
        s.particles += 1;
        s.mass += m;
        s.volume += m / p.density(i) as f64;
        s.kinetic_energy += 0.5 * m * (p.vel[i].length_squared() as f64);
    }
    out
}

/// Share of fluid particles stranded in the other phase: fewer than a quarter of the
/// particles within 2Δx are of their own phase (a particle on a planar interface has half,
/// one carried across it has none).
fn stranded_share(sim: &Simulation) -> f64 {
    let p = sim.solver().particles();
    let r2 = (2.0 * DX) * (2.0 * DX);
    let stranded = (0..p.n_fluid)
        .filter(|&i| {
            let (mut same, mut all) = (0usize, 0usize);
            for j in 0..p.n_fluid {
                if j != i && (p.pos[j] - p.pos[i]).length_squared() as f64 <= r2 {
                    all += 1;
                    same += usize::from(p.phase[j] == p.phase[i]);
                }
            }
            4 * same < all
        })
        .count();
    stranded as f64 / p.n_fluid as f64
}

/// Stated bounds, for every ratio:
/// - no NaN or infinite position or velocity, every sample;
/// - each phase's kinetic energy per unit mass below ½ g D, the free fall over the disc's
///   diameter (the disc's phase has at most 0.007 J/kg, a twenty-seventh of it, by
///   t = 0.15; with the viscous transpose term shared evenly, as before the density-ratio
///   fix, ratio 1000's gas had 1.32 J/kg at t = 0.05 and this test failed);
/// - each phase's particle count and mass exactly kept, its volume within 1 %;
/// - at most 0.5 % of the particles stranded in the other fluid.
fn runs_stably(ratio: f64) {
    let mut sim = Simulation::new(scene(ratio)).unwrap();
    let heavy = sim.phase_index("heavy").unwrap() as usize;
    let start = phase_states(&sim);
    let energy_bound = 0.5 * GRAVITY * 2.0 * RADIUS;
    let mut worst_stranded: f64 = 0.0;
    let (mut worst_energy, mut worst_volume) = ([0.0f64; 2], [0.0f64; 2]);
    for t in Simulation::output_times(END_TIME, 0.01) {
        sim.advance_to(t)
            .unwrap_or_else(|e| panic!("ratio {ratio}: stopped before t = {t}: {e}"));
        let p = sim.solver().particles();
        for i in 0..p.n_fluid {
            assert!(
                p.pos[i].is_finite() && p.vel[i].is_finite(),
                "ratio {ratio}: particle {} not finite at t = {t}",
                p.id[i]
            );
        }
        let now = phase_states(&sim);
        for (phase, (s, s0)) in now.iter().zip(&start).enumerate() {
            let name = if phase == heavy { "heavy" } else { "light" };
            assert_eq!(s.particles, s0.particles, "ratio {ratio}: {name} count");
            assert!(
                (s.mass - s0.mass).abs() <= 1e-12 * s0.mass,
                "ratio {ratio}: {name} mass {} against {} at t = {t}",
                s.mass,
                s0.mass
            );
            let specific = s.kinetic_energy / s.mass;
            worst_energy[phase] = worst_energy[phase].max(specific);
            worst_volume[phase] = worst_volume[phase].max((s.volume / s0.volume - 1.0).abs());
            assert!(
                specific < energy_bound,
                "ratio {ratio}: {name} kinetic energy {specific} J/kg at t = {t} (bound {energy_bound})"
            );
            assert!(
                (s.volume / s0.volume - 1.0).abs() < 0.01,
                "ratio {ratio}: {name} volume {} against {} at t = {t}",
                s.volume,
                s0.volume
            );
        }
        worst_stranded = worst_stranded.max(stranded_share(&sim));
    }
    eprintln!(
        "ratio {ratio}: steps {}, worst kinetic energy {worst_energy:?} J/kg (bound {energy_bound}), \
         volume change {worst_volume:?}, stranded {worst_stranded}",
        sim.diagnostics().step
    );
    assert!(
        worst_stranded <= 0.005,
        "ratio {ratio}: {:.2} % of the particles stranded in the other fluid",
        100.0 * worst_stranded
    );
    // The light disc has begun to rise: its mean velocity points up.
    let p = sim.solver().particles();
    let (mut momentum, mut mass) = (0.0, 0.0);
    for i in (0..p.n_fluid).filter(|&i| p.phase[i] as usize != heavy) {
        momentum += (p.mass[i] * p.vel[i].y) as f64;
        mass += p.mass[i] as f64;
    }
    assert!(
        momentum / mass > 0.0,
        "ratio {ratio}: light disc velocity {}",
        momentum / mass
    );
}

#[test]
fn oil_water_ratio_1_25_runs_stably() {
    runs_stably(1.25);
}

#[test]
fn ratio_10_runs_stably() {
    runs_stably(10.0);
}

#[test]
fn ratio_100_runs_stably() {
    runs_stably(100.0);
}

#[test]
fn gas_water_ratio_1000_runs_stably() {
    runs_stably(1000.0);
}
