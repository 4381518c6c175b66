//! Heat cases: conduction against the erf solution, the one-phase Stefan problem, the
//! differentially heated cavity, and energy conservation in closed adiabatic boxes.
//!
//! Their `resolution` is `L/Δx`, particles across the domain's width.

use super::{CaseError, CaseOptions, CaseResult, EmbeddedScene, Progress, RunStats, result};
use crate::real::Real;
use crate::{Scene, Simulation, SimulationError};

macro_rules! embedded {
    ($name:ident, $file:literal) => {
        pub(crate) const $name: EmbeddedScene = EmbeddedScene {
            file: concat!("config/scenes/", $file),
            text: include_str!(concat!("../../config/scenes/", $file)),
        };
    };
}
embedded!(CONDUCTION, "conduction.toml");
embedded!(STEFAN, "stefan.toml");
embedded!(CAVITY, "cavity.toml");
embedded!(ADIABATIC_BOX, "adiabatic_box.toml");
embedded!(MELTING_BOX, "melting_box.toml");

/// Where `--series` probes the conduction case's temperature: this share of the width from
/// the held wall (0.1 m, inside the heated layer by t = 20 s: erf = 0.35 there).
const CONDUCTION_PROBE: f64 = 0.1;

/// Rows sampled at each output for `--series` (kept in a checkpoint with the run).
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Samples {
    rows: Vec<Vec<f64>>,
}

/// Conduction target: max error 1 % of the temperature range.
const CONDUCTION_TOLERANCE: f64 = 0.01;
/// Stefan target: front within 2 %.
const STEFAN_TOLERANCE: f64 = 0.02;
/// Cavity target: mean Nusselt number within 5 %.
const CAVITY_TOLERANCE: f64 = 0.05;
/// de Vahl Davis (1983), Ra = 1e4.
const CAVITY_NUSSELT: f64 = 2.243;
/// The Nusselt number is averaged over this last part of the run.
const CAVITY_AVERAGE_FRACTION: f64 = 0.25;
/// Energy targets: relative drift of Σ m h.
const ENERGY_TOLERANCE: f64 = 1e-6;

/// The case's scene at `L/Δx = resolution`, with the options' overrides.
fn load(scene: EmbeddedScene, opts: &CaseOptions) -> Result<Scene, CaseError> {
    scene.load_scaled(super::Scale::Width, opts)
}

/// A row for a quantity that must stay below `limit` (an error; its reference is 0 and its
/// `rel_error` is the value itself).
fn bound(case: &str, metric: &str, value: f64, limit: f64, run: &RunStats) -> CaseResult {
    CaseResult {
        rel_error: value,
        pass: value <= limit,
        ..result(case, metric, value, 0.0, limit, run)
    }
}

/// `(k, ρ c)` of the scene's first phase (the fluid of these cases).
fn diffusivity(scene: &Scene) -> Result<f64, CaseError> {
    let p = scene
        .phase
        .values()
        .next()
        .expect("validated scene has phases");
    match (p.conductivity, p.heat_capacity) {
        (Some(k), Some(c)) => Ok(k / (p.density * c)),
        _ => Err(CaseError::Measurement(
            "the scene has no heat properties".into(),
        )),
    }
}

/// The temperature a zone holds now.
fn zone_temperature(sim: &Simulation, zone: &str) -> Result<f64, CaseError> {
    sim.controls()
        .heaters
        .get(zone)
        .map(|h| h.temperature)
        .ok_or_else(|| CaseError::Measurement(format!("the scene has no heater zone {zone}")))
}

/// Error function, `1 - erfc`, by the Abramowitz–Stegun 7.1.26 rational form (|error| <
/// 1.5e-7, far below the tolerances it serves).
pub fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.3275911 * x.abs());
    let poly = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    let y = 1.0 - poly * (-x * x).exp();
    if x < 0.0 { -y } else { y }
}

/// The root `λ` of `λ e^{λ²} erf(λ) = St/√π` (one-phase Stefan problem), by bisection.
pub fn stefan_lambda(stefan_number: f64) -> f64 {
    let target = stefan_number / std::f64::consts::PI.sqrt();
    let f = |l: f64| l * (l * l).exp() * erf(l) - target;
    let (mut a, mut b) = (0.0, 5.0);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if f(m) > 0.0 { b = m } else { a = m }
    }
    0.5 * (a + b)
}

/// `conduction`: every particle's temperature at the end against the erf solution.
pub(crate) fn conduction(
    opts: &CaseOptions,
    progress: Progress,
) -> Result<Vec<CaseResult>, CaseError> {
    let scene = load(CONDUCTION, opts)?;
    let alpha = diffusivity(&scene)?;
    let t0 = scene.heat_on().expect("a heat scene").initial_temperature;
    let x_wall = scene.domain.min[0];
    let probe = x_wall + CONDUCTION_PROBE * (scene.domain.max[0] - x_wall);
    let dx = scene.numerics.dx;
    // At each output: the mean temperature of the column of particles at the probe, and
    // the erf solution's mean over the same particles.
    let sample = |sim: &Simulation, t: f64, samples: &mut Samples| {
        let t_wall = zone_temperature(sim, "left_wall")?;
        let p = sim.solver().particles();
        let thermal = sim.solver().thermal().expect("a heat scene");
        let temperature = thermal.temperatures(p);
        let (mut sum, mut exact, mut n) = (0.0, 0.0, 0.0);
        for i in (0..p.n_fluid).filter(|&i| (p.pos[i].x as f64 - probe).abs() <= 0.5 * dx) {
            let x = p.pos[i].x as f64 - x_wall;
            sum += temperature[i] as f64;
            exact += t_wall + (t0 - t_wall) * erf(x / (2.0 * (alpha * t.max(1e-300)).sqrt()));
            n += 1.0;
        }
        samples.rows.push(vec![t, sum / n, exact / n]);
        Ok(())
    };
    let (sim, samples, stats) = super::drive(scene, opts, progress, sample)?;
    if let Some(path) = &opts.series {
        let header = "time,probe_temperature,probe_temperature_reference";
        super::write_series(path, header, samples.rows)?;
    }
    let t_wall = zone_temperature(&sim, "left_wall")?;
    let time = sim.time();
    let p = sim.solver().particles();
    let thermal = sim.solver().thermal().expect("a heat scene");
    let temperature = thermal.temperatures(p);
    let worst = (0..p.n_fluid)
        .map(|i| {
            let x = p.pos[i].x as f64 - x_wall;
            let exact = t_wall + (t0 - t_wall) * erf(x / (2.0 * (alpha * time).sqrt()));
            (temperature[i] as f64 - exact).abs()
        })
        .fold(0.0, f64::max);
    Ok(vec![bound(
        "conduction",
        "max_error_over_range",
        worst / (t_wall - t0).abs(),
        CONDUCTION_TOLERANCE * opts.tolerance_scale,
        &stats,
    )])
}

/// `stefan`: the melt front at the end against `2 λ sqrt(α t)`.
pub(crate) fn stefan(opts: &CaseOptions, progress: Progress) -> Result<Vec<CaseResult>, CaseError> {
    let scene = load(STEFAN, opts)?;
    let alpha = diffusivity(&scene)?;
    let phase = scene.phase.values().next().expect("phases");
    let melting = phase
        .melting
        .as_ref()
        .ok_or_else(|| CaseError::Measurement("the phase does not melt".into()))?;
    let (c, t_m, latent) = (
        phase.heat_capacity.expect("validated"),
        melting.solidus,
        melting.latent_heat,
    );
    let length = scene.domain.max[0] - scene.domain.min[0];
    let sample = |sim: &Simulation, t: f64, samples: &mut Samples| {
        samples.rows.push(vec![t, melted_fraction(sim) * length]);
        Ok(())
    };
    let (sim, samples, stats) = super::drive(scene, opts, progress, sample)?;
    let t_wall = zone_temperature(&sim, "left_wall")?;
    let lambda = stefan_lambda(c * (t_wall - t_m) / latent);
    let front_at = |t: f64| 2.0 * lambda * (alpha * t).sqrt();
    let exact = front_at(sim.time());
    let front = melted_fraction(&sim) * length;
    if let Some(path) = &opts.series {
        let rows = samples
            .rows
            .iter()
            .map(|r| vec![r[0], r[1], front_at(r[0])]);
        super::write_series(path, "time,melt_front,melt_front_reference", rows)?;
    }
    Ok(vec![result(
        "stefan",
        "melt_front",
        front,
        exact,
        STEFAN_TOLERANCE * opts.tolerance_scale,
        &stats,
    )])
}

/// `Σ f m / Σ m` over the real particles (walls hold none): the melted share of the bar.
/// A share, not `Σ f m / ρ`: a particle's mass is the rest density over the kernel's
/// lattice number density, so the masses sum to `ρ` times the bar's area only up to the
/// kernel's lattice error (Wendland C2 at h = 1.6 Δx: 0.4 %, which the front read as its
/// own error).
fn melted_fraction(sim: &Simulation) -> f64 {
    let p = sim.solver().particles();
    let thermal = sim.solver().thermal().expect("a heat scene");
    let laws = &thermal.config().laws;
    let h = thermal.enthalpies(p);
    let (melted, total) = (0..p.n_real())
        .filter(|&i| p.kind[i] != crate::sph::fields::ParticleKind::Wall)
        .map(|i| {
            let (_, f) = laws[p.phase[i] as usize].state(h[i]);
            ((f * p.mass[i]) as f64, p.mass[i] as f64)
        })
        .fold((0.0, 0.0), |(a, b), (f, m)| (a + f, b + m));
    melted / total
}

/// Nusselt numbers of the hot and cold walls at each output time.
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Nusselt {
    samples: Vec<[f64; 3]>,
}

/// `cavity`: the mean Nusselt number of each wall, averaged over the last quarter.
pub(crate) fn cavity(opts: &CaseOptions, progress: Progress) -> Result<Vec<CaseResult>, CaseError> {
    let scene = load(CAVITY, opts)?;
    let k = scene
        .phase
        .values()
        .next()
        .and_then(|p| p.conductivity)
        .expect("validated");
    let end = scene.numerics.end_time;
    let zones: Vec<String> = scene.heater.keys().cloned().collect();
    let (hot, cold) = (
        zones.iter().position(|z| z == "hot_wall"),
        zones.iter().position(|z| z == "cold_wall"),
    );
    let (Some(hot), Some(cold)) = (hot, cold) else {
        return Err(CaseError::Measurement(
            "the cavity needs heater zones hot_wall and cold_wall".into(),
        ));
    };
    let (_, nusselt, stats) = super::drive(scene, opts, progress, |sim, t, n: &mut Nusselt| {
        let flows = sim.solver().zone_heat_flows();
        let dt = zone_temperature(sim, "hot_wall")? - zone_temperature(sim, "cold_wall")?;
        n.samples
            .push([t, flows[hot] / (k * dt), -flows[cold] / (k * dt)]);
        Ok(())
    })?;
    let window: Vec<&[f64; 3]> = nusselt
        .samples
        .iter()
        .filter(|s| s[0] >= (1.0 - CAVITY_AVERAGE_FRACTION) * end - 1e-12)
        .collect();
    let mean = |k: usize| window.iter().map(|s| s[k]).sum::<f64>() / window.len() as f64;
    let tolerance = CAVITY_TOLERANCE * opts.tolerance_scale;
    Ok(vec![
        result(
            "cavity",
            "nusselt_hot_wall",
            mean(1),
            CAVITY_NUSSELT,
            tolerance,
            &stats,
        ),
        result(
            "cavity",
            "nusselt_cold_wall",
            mean(2),
            CAVITY_NUSSELT,
            tolerance,
            &stats,
        ),
    ])
}

/// `Σ m h` at each output time.
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Energies {
    start: Option<f64>,
    worst_drift: f64,
}

/// `adiabatic_box` and `melting_box`: the largest relative change of `Σ m h` over the run.
pub(crate) fn energy_box(
    case: &str,
    opts: &CaseOptions,
    progress: Progress,
) -> Result<Vec<CaseResult>, CaseError> {
    let scene = load(
        if case == "melting_box" {
            MELTING_BOX
        } else {
            ADIABATIC_BOX
        },
        opts,
    )?;
    let energy = |sim: &Simulation| -> Result<f64, CaseError> {
        sim.heat_diagnostics()
            .map(|h| h.thermal_energy)
            .ok_or_else(|| CaseError::Measurement("the scene has no heat".into()))
    };
    let start = {
        let sim = Simulation::new(scene.clone()).map_err(SimulationError::from)?;
        energy(&sim)?
    };
    let (sim, e, stats) = super::drive(scene, opts, progress, |sim, _, e: &mut Energies| {
        let start = *e.start.get_or_insert(start);
        let drift = ((energy(sim)? - start) / start).abs();
        e.worst_drift = e.worst_drift.max(drift);
        Ok(())
    })?;
    let mut rows = vec![bound(
        case,
        "thermal_energy_drift",
        e.worst_drift,
        ENERGY_TOLERANCE * opts.tolerance_scale.max(1.0),
        &stats,
    )];
    if case == "melting_box" {
        // Not a pass/fail figure: how much of the wax melted, so the record shows the
        // conservation held through the change.
        let melted = 1.0
            - sim
                .heat_diagnostics()
                .map_or(Real::NAN, |h| h.solid_fraction);
        rows.push(CaseResult {
            pass: true,
            ..bound(case, "melted_fraction", melted, f64::INFINITY, &stats)
        });
    }
    Ok(rows)
}
