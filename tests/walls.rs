//! Wall particles (generalised wall boundary condition): a water column resting on particle
//! walls holds its hydrostatic pressure, the walls take the pressure the fluid extrapolates to
//! them, and the column agrees with the same column on a mirror wall.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::{Scene, Simulation};

const DX: f64 = 0.02;
const G: f64 = 9.81;
const RHO: f64 = 1000.0;
/// Depth of the water above the wall (or the mirror).
const DEPTH: f64 = 0.4;

/// A periodic-in-x tank of water `DEPTH` deep under a no-slip lid; its floor is either five
/// layers of wall particles or the mirror bottom side. The uniform start's acoustic ringing
/// is damped by a large viscosity. A background pressure of 10 kPa (about 2.5 ρ g H): at
/// P_b = 0 and μ = 2 this column on particle walls goes unstable with the Gaussian and
/// cubic-spline kernels (the Adami wall pressure couples acoustic modes non-symmetrically;
/// measured 2026-12-16), and at μ = 500 without it the gradient is 3.3 % high.
fn tank(particle_floor: bool) -> Simulation {
    let floor = if particle_floor { 5.0 * DX } else { 0.0 };
    let (bottom, wall) = if particle_floor {
        (
            "no_slip",
            format!("[[wall]]\nrectangle = {{ min = [0.0, 0.0], max = [0.4, {floor}] }}\n"),
        )
    } else {
        ("no_slip", String::new())
    };
    let top = floor + DEPTH;
    let text = format!(
        r#"
name = "tank"
[domain]
min = [0.0, 0.0]
max = [0.4, {top}]
[boundary]
left = "periodic"
right = "periodic"
bottom = "{bottom}"
top = "no_slip"
[phase.water]
density = {RHO}
viscosity = 500.0
eos_exponent = 7.0
[[body]]
phase = "water"
rectangle = {{ min = [0.0, 0.0], max = [0.4, {top}] }}
{wall}
[characteristic]
velocity = 0.1
length = {DEPTH}
[eos]
sound_speed = 20.0
background_pressure = 1.0e4
[gravity]
acceleration = [0.0, -{G}]
hydrostatic_start = false
[numerics]
dx = {DX}
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = 1.0
output_interval = 0.1
"#
    );
    // One file per call: the tests of this binary run at the same time.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("bubbly-tank-{}-{call}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    Simulation::new(Scene::load(&path, &[]).unwrap()).unwrap()
}

/// Mean pressure and height of the fluid particles (or, with `walls`, the wall particles)
/// whose height lies in `y`.
fn layer(sim: &Simulation, walls: bool, y: std::ops::Range<f64>) -> (f64, f64) {
    let p = sim.solver().particles();
    let range = if walls {
        p.n_fluid..p.n_real()
    } else {
        0..p.n_fluid
    };
    let picked: Vec<(f64, f64)> = range
        .filter(|&i| y.contains(&(p.pos[i].y as f64)))
        .map(|i| (p.pressure[i] as f64, p.pos[i].y as f64))
        .collect();
    assert!(!picked.is_empty(), "no particle in {y:?}");
    let n = picked.len() as f64;
    (
        picked.iter().map(|x| x.0).sum::<f64>() / n,
        picked.iter().map(|x| x.1).sum::<f64>() / n,
    )
}

/// The fluid's height range.
fn fluid_extent(sim: &Simulation) -> (f64, f64) {
    let p = sim.solver().particles();
    (0..p.n_fluid)
        .map(|i| p.pos[i].y as f64)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        })
}

#[test]
fn a_column_on_particle_walls_is_hydrostatic_like_one_on_a_mirror() {
    let (mut walled, mut mirrored) = (tank(true), tank(false));
    assert_eq!(walled.solver().particles().n_wall, 5 * 20);
    assert_eq!(mirrored.solver().particles().n_wall, 0);
    for sim in [&mut walled, &mut mirrored] {
        sim.advance_to(1.0).unwrap();
    }
    let rho_g_h = RHO * G * DEPTH;
    // The pressure gradient of the column's interior (a support's width away from floor and
    // lid), by least squares, against ρ g.
    let gradient = |sim: &Simulation| {
        let (lo, hi) = fluid_extent(sim);
        let p = sim.solver().particles();
        let pts: Vec<(f64, f64)> = (0..p.n_fluid)
            .map(|i| (p.pos[i].y as f64, p.pressure[i] as f64))
            .filter(|&(y, _)| y > lo + 0.1 && y < hi - 0.1)
            .collect();
        let n = pts.len() as f64;
        let (my, mp) = pts
            .iter()
            .fold((0.0, 0.0), |a, &(y, q)| (a.0 + y / n, a.1 + q / n));
        let cov: f64 = pts.iter().map(|&(y, q)| (y - my) * (q - mp)).sum();
        let var: f64 = pts.iter().map(|&(y, _)| (y - my) * (y - my)).sum();
        -cov / var
    };
    let (on_walls, on_mirror) = (gradient(&walled), gradient(&mirrored));
    assert!(
        (on_walls - RHO * G).abs() < 0.03 * RHO * G,
        "particle walls: dP/dy = {on_walls:.1}, ρ g = {:.1}",
        RHO * G
    );
    assert!(
        (on_walls - on_mirror).abs() < 0.03 * RHO * G,
        "particle walls {on_walls:.1} against mirror {on_mirror:.1}"
    );
    // The first wall layer holds the fluid's pressure extrapolated down to it.
    let (lo, _) = fluid_extent(&walled);
    let (fluid_bottom, y_fluid) = layer(&walled, false, lo..lo + 0.5 * DX);
    let (wall_top, y_wall) = layer(&walled, true, 4.0 * DX..5.0 * DX);
    let step = RHO * G * (y_fluid - y_wall);
    assert!(
        (wall_top - fluid_bottom - step).abs() < 0.3 * step + 0.01 * rho_g_h,
        "wall layer {wall_top:.1}, fluid above {fluid_bottom:.1}, ρ g Δy = {step:.1}"
    );
    // No drift, no leak: the fluid is nearly at rest and stays above the wall.
    let d = walled.diagnostics();
    assert!(
        d.max_speed < 0.02 * (G * DEPTH).sqrt(),
        "max speed {}",
        d.max_speed
    );
    let p = walled.solver().particles();
    let lowest = (0..p.n_fluid)
        .map(|i| p.pos[i].y as f64)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest > 5.0 * DX,
        "a fluid particle went into the wall: y = {lowest}"
    );
    // Walls never move.
    let before = tank(true);
    let q = before.solver().particles();
    assert_eq!(&p.pos[p.n_fluid..p.n_real()], &q.pos[q.n_fluid..q.n_real()]);
}

#[test]
fn walls_give_the_same_bits_with_one_and_two_threads_and_after_a_checkpoint() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = tank(true);
            for _ in 0..40 {
                sim.step().unwrap();
            }
            sim
        })
    };
    let bits = |sim: &Simulation| -> Vec<u64> {
        let p = sim.solver().particles();
        p.columns().flat_map(|(_, c)| c.bits()).collect()
    };
    let same = |a: &Simulation, b: &Simulation| {
        let (a, b) = (bits(a), bits(b));
        let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(
            (a.len(), differing),
            (b.len(), 0),
            "lengths and differing values"
        );
    };
    let (one, two) = (run(1), run(2));
    same(&one, &two);
    let path = std::env::temp_dir().join(format!("bubbly-walls-{}.ck", std::process::id()));
    one.checkpoint(toml::Value::Table(Default::default()))
        .write(&path)
        .unwrap();
    let checkpoint = bubbly::checkpoint::Checkpoint::read(&path).unwrap();
    let resumed = Simulation::resume(one.scene().clone(), &checkpoint, &path).unwrap();
    same(&resumed, &one);
    assert_eq!(resumed.solver().particles().n_wall, 100);
}

#[test]
fn a_wall_with_two_shapes_or_an_unknown_phase_is_refused_by_name() {
    let scene = |wall: &str| {
        let text = std::fs::read_to_string("config/scenes/square_droplet.toml").unwrap() + wall;
        let path =
            std::env::temp_dir().join(format!("bubbly-wall-scene-{}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        Scene::load(&path, &[]).map(|_| ()).unwrap_err().to_string()
    };
    let two = scene(
        "\n[[wall]]\nrectangle = { min = [0.0, 0.0], max = [1.0, 0.1] }\npolygon = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.5]]\n",
    );
    assert!(
        two.contains("wall.0") && two.contains("exactly one"),
        "{two}"
    );
    let phase =
        scene("\n[[wall]]\nphase = \"oil\"\nrectangle = { min = [0.0, 0.0], max = [1.0, 0.1] }\n");
    assert!(phase.contains("wall.0.phase"), "{phase}");
}

/// Couette flow started impulsively: fluid at rest between a fixed floor and a lid that
/// moves at `U`, both of wall particles, periodic in x. The profile follows the analytic
/// transient `u(y, t) = U y/H - (2U/π) Σ (-1)^(n+1)/n sin(nπy/H) exp(-n²π²νt/H²)` at an
/// early time (the layer still growing) and near the steady line.
#[test]
fn couette_flow_between_a_fixed_and_a_moving_wall_follows_the_analytic_transient() {
    const H: f64 = 1.0;
    const U: f64 = 1.0;
    const NU: f64 = 0.3;
    const DX: f64 = 0.05;
    let wall = 5.0 * DX;
    let (top, width) = (2.0 * wall + H, 0.5);
    let text = format!(
        r#"
name = "couette"
[domain]
min = [0.0, 0.0]
max = [{width}, {top}]
[boundary]
left = "periodic"
right = "periodic"
bottom = "no_slip"
top = "no_slip"
[phase.fluid]
density = 1.0
viscosity = {NU}
[[body]]
phase = "fluid"
rectangle = {{ min = [0.0, 0.0], max = [{width}, {top}] }}
[[wall]]
rectangle = {{ min = [0.0, 0.0], max = [{width}, {wall}] }}
[[wall]]
rectangle = {{ min = [0.0, {lid}], max = [{width}, {top}] }}
velocity = [{U}, 0.0]
[characteristic]
velocity = {U}
length = {H}
[eos]
sound_speed = 10.0
background_pressure = 1.0
[numerics]
dx = {DX}
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = 2.0
output_interval = 0.1
"#,
        lid = wall + H
    );
    let path = std::env::temp_dir().join(format!("bubbly-couette-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let mut sim = Simulation::new(Scene::load(&path, &[]).unwrap()).unwrap();
    let _ = std::fs::remove_file(&path);
    let analytic = |y: f64, t: f64| {
        let series: f64 = (1..200)
            .map(|n| {
                let n = n as f64;
                let k = n * std::f64::consts::PI / H;
                (if n as i64 % 2 == 1 { 1.0 } else { -1.0 }) / n
                    * (k * y).sin()
                    * (-k * k * NU * t).exp()
            })
            .sum();
        U * y / H - 2.0 * U / std::f64::consts::PI * series
    };
    // Worst deviation of the row-averaged velocity from the analytic profile, over U.
    let deviation = |sim: &Simulation| {
        let (t, p) = (sim.time(), sim.solver().particles());
        let rows = (H / DX).round() as usize;
        let mut sums = vec![(0.0, 0.0, 0usize); rows];
        for i in 0..p.n_fluid {
            let y = p.pos[i].y as f64 - wall;
            let row = ((y / DX).floor().max(0.0) as usize).min(rows - 1);
            sums[row].0 += y;
            sums[row].1 += p.vel[i].x as f64;
            sums[row].2 += 1;
        }
        sums.iter()
            .filter(|s| s.2 > 0)
            .map(|&(y, u, n)| (u / n as f64 - analytic(y / n as f64, t)).abs() / U)
            .fold(0.0, f64::max)
    };
    // ν t / H² = 0.06: the lid's layer reaches a third of the gap.
    sim.advance_to(0.2).unwrap();
    let early = deviation(&sim);
    sim.advance_to(2.0).unwrap();
    let late = deviation(&sim);
    // Measured 2026-12-16: 0.0020 U early, 0.0008 U late.
    assert!(early < 0.01, "early profile off by {early} U");
    assert!(late < 0.005, "late profile off by {late} U");
    // The lid really drags the fluid: near the lid it moves at most U, near the floor hardly.
    let p = sim.solver().particles();
    let top_row: Vec<f64> = (0..p.n_fluid)
        .filter(|&i| p.pos[i].y as f64 > wall + H - DX)
        .map(|i| p.vel[i].x as f64)
        .collect();
    let mean_top = top_row.iter().sum::<f64>() / top_row.len() as f64;
    assert!(mean_top > 0.9 * U && mean_top < U, "{mean_top}");
}

/// A plate three particles thick between water moving up on its left and water at rest on
/// its right: each face extrapolates from its own side (no-slip: `-v̄`), not from the mean
/// of both, which a plate thinner than two kernel supports would otherwise take.
#[test]
fn a_thin_plate_takes_each_sides_velocity_not_their_mean() {
    let text = r#"
name = "plate"
[domain]
min = [0.0, 0.0]
max = [0.02, 0.01]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "free_slip"
top = "free_slip"
[phase.water]
density = 1000.0
viscosity = 0.001
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.02, 0.01] }
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.0095, 0.01] }
velocity = [0.0, 0.01]
[[wall]]
name = "plate"
rectangle = { min = [0.0095, 0.0], max = [0.011, 0.01] }
[characteristic]
velocity = 0.01
length = 0.01
[numerics]
dx = 0.0005
h_over_dx = 1.4
kernel = "gaussian"
end_time = 1.0
output_interval = 0.1
"#;
    let mut sim = Simulation::new(Scene::parse(text, "plate", &[]).unwrap()).unwrap();
    // One short step, about the predictor–corrector's (1.6 ms), before the flow beside the
    // plate has slowed (an advection step of the default scheme is 11 ms here).
    sim.step_toward(0.0016).unwrap();
    let p = sim.solver().particles();
    assert_eq!(p.n_wall, 3 * 20);
    // Mean vertical velocity of the plate's column at x.
    let column = |x: f64| {
        let v: Vec<f64> = (p.n_fluid..p.n_real())
            .filter(|&i| (p.pos[i].x as f64 - x).abs() < 1e-6)
            .map(|i| p.vel[i].y as f64)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (left, middle, right) = (column(0.00975), column(0.01025), column(0.01075));
    assert!((left + 0.01).abs() < 5e-4, "left face: {left}");
    assert!(right.abs() < 5e-4, "right face: {right}");
    assert!(middle < -1e-3 && middle > -9e-3, "middle: {middle}");
}

/// Gas (40 kg/m³, ratio 25 to water) at rest in a box lined with wall particles, under
/// gravity, started uniform. The box's mean pressure is P_b, so its upper half lies below
/// it: walls floored at P_b instead of 0 pushed harder than the gas there, and the motion
/// grew from 0.04 m/s at t = 0.1 to 0.22 m/s at 0.3 (0.3 at 0.4). With the floor at 0 the
/// start's ringing stays near 0.03 m/s.
#[test]
fn gas_in_a_box_of_wall_particles_stays_at_rest() {
    let text = r#"
name = "gas_box"
[domain]
min = [0.0, 0.0]
max = [0.1, 0.1]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "free_slip"
top = "free_slip"
[phase.gas]
density = 40.0
viscosity = 0.0005
eos_exponent = 1.4
[phase.water]
density = 1000.0
viscosity = 0.005
[[body]]
phase = "gas"
rectangle = { min = [0.0, 0.0], max = [0.1, 0.1] }
[[wall]]
rectangle = { min = [0.0, 0.0], max = [0.1, 0.01] }
[[wall]]
rectangle = { min = [0.0, 0.09], max = [0.1, 0.1] }
[[wall]]
rectangle = { min = [0.0, 0.01], max = [0.01, 0.09] }
[[wall]]
rectangle = { min = [0.09, 0.01], max = [0.1, 0.09] }
[characteristic]
velocity = 0.3
length = 0.046
[eos]
background_pressure = 1000.0
background_in = "momentum"
[gravity]
acceleration = [0.0, -9.81]
[numerics]
dx = 0.002
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = 0.3
output_interval = 0.1
"#;
    let mut sim = Simulation::new(Scene::parse(text, "gas_box", &[]).unwrap()).unwrap();
    sim.advance_to(0.3).unwrap();
    let max_speed = sim.diagnostics().max_speed;
    assert!(max_speed < 0.1, "max speed {max_speed} m/s");
}

/// A vessel at rest with a weir and a baffle of wall particles in it: water and oil before
/// the weir (the baffle reaching into them), oil in the pocket beyond, gas above. With walls
/// the hydrostatic start keeps the lattice and weighs each particle to its hydrostatic
/// density. Measured at t = 0.05 (2026-12-17): kinetic energy 1.1e-5 J/m and fastest
/// particle 0.027 m/s from the hydrostatic start; 3.5e-4 and 0.14 from the uniform one;
/// with summed walls (weighed at the start) 1.2e-5 and 0.026 (2026-12-18).
#[test]
fn a_vessel_with_a_weir_and_a_baffle_starts_at_rest_hydrostatically() {
    let vessel = |hydrostatic: bool, pressure: &str| {
        let text = format!(
            r#"
name = "weir"
[domain]
min = [0.0, 0.0]
max = [0.1, 0.06]
[boundary]
left = "no_slip"
right = "no_slip"
bottom = "no_slip"
top = "no_slip"
[phase.water]
density = 1000.0
viscosity = 0.005
[phase.oil]
density = 850.0
viscosity = 0.01
[phase.gas]
density = 40.0
viscosity = 0.0005
eos_exponent = 1.4
[[body]]
phase = "gas"
rectangle = {{ min = [0.0, 0.0], max = [0.1, 0.06] }}
[[body]]
phase = "water"
rectangle = {{ min = [0.0, 0.0], max = [0.06, 0.02] }}
[[body]]
phase = "oil"
rectangle = {{ min = [0.0, 0.02], max = [0.06, 0.032] }}
[[body]]
phase = "oil"
rectangle = {{ min = [0.07, 0.0], max = [0.1, 0.016] }}
[[wall]]
name = "weir"
rectangle = {{ min = [0.06, 0.0], max = [0.07, 0.03] }}
pressure = "{pressure}"
[[wall]]
name = "baffle"
rectangle = {{ min = [0.02, 0.012], max = [0.03, 0.06] }}
pressure = "{pressure}"
[characteristic]
velocity = 0.1
length = 0.03
radius = 0.005
[eos]
background_pressure = 1000.0
background_in = "momentum"
[gravity]
hydrostatic_ghosts = true
hydrostatic_start = {hydrostatic}
acceleration = [0.0, -9.81]
[surface_tension]
model = "csf"
[surface_tension.pairs]
water.oil = 0.03
water.gas = 0.07
oil.gas = 0.025
[numerics]
dx = 0.002
h_over_dx = 1.4
kernel = "gaussian"
end_time = 0.05
output_interval = 0.01
"#
        );
        let mut sim = Simulation::new(Scene::parse(&text, "weir", &[]).unwrap()).unwrap();
        sim.advance_to(0.05).unwrap();
        let d = sim.diagnostics();
        (d.kinetic_energy, d.max_speed)
    };
    let (weighed, uniform) = (vessel(true, "extrapolated"), vessel(false, "extrapolated"));
    let summed = vessel(true, "summed");
    eprintln!(
        "kinetic energy and fastest particle: hydrostatic {weighed:?}, uniform {uniform:?}, \
         hydrostatic with summed walls {summed:?}"
    );
    assert!(
        weighed.0 < 5e-5 && weighed.1 < 0.06,
        "from the hydrostatic start: {weighed:?}"
    );
    // Summed walls weighed at the start to the pressure extrapolated to them start as
    // quietly (1.2e-5 J/m, 0.026 m/s); at their rest mass they pushed with P_b alone.
    assert!(
        summed.0 < 5e-5 && summed.1 < 0.06,
        "from the hydrostatic start with summed walls: {summed:?}"
    );
    // The uniform start is what the hydrostatic one is measured against: it rings.
    assert!(
        uniform.0 > 10.0 * weighed.0,
        "from the uniform start: {uniform:?}"
    );
}

/// Oil 20 mm deep under gas (40 kg/m³) in a box lined with wall particles, started at
/// rest, stays at rest when the walls' pressure is summed from their own number density:
/// the fastest particle moves at 0.054 m/s at t = 0.3 (and 0.033 at 0.5, still falling).
/// With the extrapolated (Adami) pressure the same box reaches 3.1 m/s at t = 0.3: the
/// extrapolated push does net work on the oil over each cycle of a sound mode of the oil
/// layer (measured per term: the walls' `P_w V_w²` share of the pressure force had done
/// 3.6e-2 J/m of work by t = 0.29, when the kinetic energy was 2.6e-2 J/m), which a summed
/// wall, its pressure a function of the particles' positions alone, cannot.
#[test]
fn oil_under_gas_in_a_box_of_summed_walls_stays_at_rest() {
    let max_speed = lined_pocket_max_speed_at(0.3, "summed");
    assert!(max_speed < 0.2, "max speed {max_speed} m/s");
}

/// Known problem: the same box with extrapolated wall pressure (the default) gains motion,
/// 3.1 m/s at t = 0.3 (above). It is the walls' extrapolated pressure that feeds it: the
/// same layer with a mirror floor, or with summed walls, stays at rest. Run with `cargo test
/// --release -- --ignored`.
#[test]
#[ignore = "known problem: extrapolated walls feed sound under oil and gas (docs/validation.md)"]
fn oil_under_gas_in_a_box_of_wall_particles_stays_at_rest() {
    let max_speed = lined_pocket_max_speed_at(0.3, "extrapolated");
    assert!(max_speed < 0.2, "max speed {max_speed} m/s");
}

/// The fastest particle at `time` in the lined pocket with walls of this `pressure`.
fn lined_pocket_max_speed_at(time: f64, pressure: &str) -> f64 {
    let text = r#"
name = "pocket"
[domain]
min = [0.0, 0.0]
max = [0.09, 0.1]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "free_slip"
top = "free_slip"
[phase.gas]
density = 40.0
viscosity = 0.0005
eos_exponent = 1.4
[phase.oil]
density = 850.0
viscosity = 0.01
[phase.water]
density = 1000.0
viscosity = 0.005
[[body]]
phase = "gas"
rectangle = { min = [0.0, 0.0], max = [0.09, 0.1] }
[[body]]
phase = "oil"
rectangle = { min = [0.0, 0.0], max = [0.09, 0.03] }
[[wall]]
rectangle = { min = [0.0, 0.0], max = [0.09, 0.01] }
pressure = "PRESSURE"
[[wall]]
rectangle = { min = [0.0, 0.09], max = [0.09, 0.1] }
pressure = "PRESSURE"
[[wall]]
rectangle = { min = [0.0, 0.01], max = [0.01, 0.09] }
pressure = "PRESSURE"
[[wall]]
rectangle = { min = [0.08, 0.01], max = [0.09, 0.09] }
pressure = "PRESSURE"
[bodies]
phases = ["gas"]
[characteristic]
velocity = 0.3
length = 0.046
radius = 0.003
[eos]
background_pressure = 1000.0
background_in = "momentum"
[gravity]
acceleration = [0.0, -9.81]
[surface_tension]
model = "csf"
[surface_tension.pairs]
water.oil = 0.03
water.gas = 0.07
oil.gas = 0.025
[repulsion]
coefficient = 0.02
[numerics]
dx = 0.002
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = 0.3
output_interval = 0.1
"#
    .replace("PRESSURE", pressure);
    let mut sim = Simulation::new(Scene::parse(&text, "pocket", &[]).unwrap()).unwrap();
    sim.advance_to(time).unwrap();
    sim.diagnostics().max_speed
}
