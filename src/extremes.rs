//! The extremes matrix (`bubbly study extremes`): scenes at the edges of what the method is
//! meant to take, one axis at a time — density ratio, viscosity, surface tension, Bond number,
//! heater set points far from melting, inflow up to the sound-speed margin, and bodies that
//! start on a wall. Each case must either run to its end stably or stop early with a
//! diagnostic that names the limit it met (the solver's health checks, or the scene's
//! refusal); a case that runs on while one of the checks below fails is a silent wrong
//! answer, and the matrix fails.
//!
//! The checks, at every sample:
//! - every fluid position, velocity and temperature finite;
//! - the kinetic energy within what the case's physics can supply (see [`EnergyBudget`]);
//! - no fluid particle outside the domain or inside a wall;
//! - mass kept: each phase's mass exactly in a closed box; held = start + in − out with
//!   openings;
//! - with heat, every temperature within the range of the initial and imposed temperatures
//!   (the maximum principle of conduction).

use crate::sph::fields::ParticleKind;
use crate::{Scene, SceneError, Simulation};
use std::time::Instant;

/// How large the matrix's scenes are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    /// Coarse and short, for CI: R/Δx 8 to t = 0.15 s for the rising discs.
    Ci,
    /// What `bubbly study extremes` runs: R/Δx 16 to t = 1 s for the rising discs.
    Full,
}

/// One case of the matrix: an axis, its value, and the scene (or why it cannot be built).
pub struct Case {
    /// What is pushed to its extreme (`density_ratio`, `viscosity`, ...).
    pub axis: &'static str,
    /// Its value here, as the table prints it.
    pub value: String,
    /// Where the scene comes from (a shipped file, or `extremes` for one made here), for
    /// messages.
    pub file: &'static str,
    /// The scene text (TOML).
    pub text: String,
    /// `KEY=VALUE` overrides of the text.
    pub overrides: Vec<String>,
    /// Length of the fluid–fluid interfaces at the start, in m (per metre of depth), for
    /// the surface energy the case may release.
    pub interface_length: f64,
    /// The peak speed the inflow can drive (1.5 times the mean inflow: the developed plane
    /// Poiseuille profile), 0 without openings.
    pub flow_speed: f64,
}

impl Case {
    /// The case's scene, or why it cannot be read.
    pub fn scene(&self) -> Result<Scene, SceneError> {
        Scene::parse(&self.text, self.file, &self.overrides)
    }
}

/// The kinetic energy a case may reach, in J per metre of depth, from what its physics can
/// supply: the kinetic energy at the start, the potential energy that gravity can release
/// (the start's against every phase stacked by density at the volume it holds, the lowest
/// that incompressible fluid can reach in the box), the surface energy of every interface
/// (σ times its length: all of it, though a disc cannot shorten), the elastic energy of the
/// start's compression (`Σ m c² (ρ/ρ0 − 1)² / 2`), with openings the held mass at the
/// developed profile's peak speed (`½ M (1.5 U)²`), and with heat the work the Boussinesq
/// buoyancy can do on every particle over the box's height (`M g β ΔT H`). Below all of
/// them lies round-off: pressures known to a relative `ε` push with `ε c² / Δx`, which by a
/// time `t` moves the held mass at up to `ε c² t / Δx` (a fluid at rest moves at 1e-17 m/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyBudget {
    /// Kinetic energy at the start.
    pub kinetic: f64,
    /// Potential energy gravity can release.
    pub potential: f64,
    /// Surface energy of the interfaces at the start.
    pub surface: f64,
    /// Elastic energy of the start's compression.
    pub elastic: f64,
    /// Buoyancy's work with heat.
    pub buoyancy: f64,
    /// The round-off acceleration `ε c² / Δx`, with the fastest sound speed.
    pub round_off: f64,
}

impl EnergyBudget {
    /// The bound at `time` for `held` kg per metre of depth, with an inflow whose developed
    /// profile peaks at `flow_speed`.
    pub fn bound(&self, held: f64, flow_speed: f64, time: f64) -> f64 {
        let noise = self.round_off * time;
        self.kinetic
            + self.potential
            + self.surface
            + self.elastic
            + self.buoyancy
            + 0.5 * held * (flow_speed * flow_speed + noise * noise)
    }
}

/// How a case ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Ran to its end with every check passed.
    Stable,
    /// The solver stopped it with a diagnostic that names the limit.
    Stopped(String),
    /// The scene was refused before any step, naming the key and its limit.
    Refused(String),
    /// A check failed while the solver ran on: a silent wrong answer.
    Failed(String),
}

impl Outcome {
    /// `stable`, `stopped`, `refused` or `FAILED`.
    pub fn label(&self) -> &'static str {
        match self {
            Outcome::Stable => "stable",
            Outcome::Stopped(_) => "stopped",
            Outcome::Refused(_) => "refused",
            Outcome::Failed(_) => "FAILED",
        }
    }

    /// The diagnostic, empty when stable.
    pub fn detail(&self) -> &str {
        match self {
            Outcome::Stable => "",
            Outcome::Stopped(s) | Outcome::Refused(s) | Outcome::Failed(s) => s,
        }
    }
}

/// What one case measured.
#[derive(Clone, Debug)]
pub struct Report {
    /// The case's axis.
    pub axis: &'static str,
    /// Its value.
    pub value: String,
    /// How it ended.
    pub outcome: Outcome,
    /// Fluid particles at the start.
    pub particles: usize,
    /// Steps taken (advection steps under the dual-criteria scheme).
    pub steps: u64,
    /// Acoustic sub-steps taken (the steps under the predictor–corrector).
    pub substeps: u64,
    /// Simulated time reached, s.
    pub time: f64,
    /// End time asked for, s.
    pub end_time: f64,
    /// The largest kinetic energy over its bound at any sample.
    pub energy_share: f64,
    /// The energy bound at the start, J/m.
    pub energy_bound: f64,
    /// The largest relative mass drift at any sample.
    pub mass_drift: f64,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Gravity in the rising-disc scenes (Hysing's).
const GRAVITY: f64 = 0.98;
/// The disc's radius.
const RADIUS: f64 = 0.2;
/// The heavy liquid's density (Hysing's).
const HEAVY: f64 = 1000.0;

/// A light disc rising through a heavy liquid in a closed 1 m box.
struct Disc {
    ratio: f64,
    heavy_viscosity: f64,
    light_viscosity: f64,
    sigma: f64,
    /// Height of the disc's centre above the bottom.
    centre: f64,
    /// A lining of wall particles along the bottom, this many Δx deep (0: the mirror side).
    lining: usize,
}

impl Disc {
    /// Hysing's liquid (1000 kg/m³, μ 10) with a disc `ratio` times lighter and, as in
    /// Hysing's cases, ten times less viscous but never below μ 0.1.
    fn hysing(ratio: f64) -> Disc {
        Disc {
            ratio,
            heavy_viscosity: 10.0,
            light_viscosity: (10.0 / ratio).max(0.1),
            sigma: 1.96,
            centre: 0.4,
            lining: 0,
        }
    }

    fn case(&self, axis: &'static str, value: String, size: Size) -> Case {
        let (dx, end_time) = match size {
            Size::Ci => (RADIUS / 8.0, 0.15),
            Size::Full => (RADIUS / 16.0, 1.0),
        };
        let light = HEAVY / self.ratio;
        let lining = self.lining as f64 * dx;
        // The bottom of the fluid, and where the disc's circle crosses it.
        let centre = lining + self.centre;
        // A lined floor, with the background pressure of a few ρ g H it needs
        // (docs/scenes.md).
        let (walls, background) = if self.lining == 0 {
            (String::new(), String::new())
        } else {
            (
                format!("[[wall]]\nrectangle = {{ min = [0.0, 0.0], max = [1.0, {lining}] }}\n"),
                format!("background_pressure = {}\n", 3.0 * HEAVY * GRAVITY),
            )
        };
        let text = format!(
            r#"name = "extremes_{axis}"
[domain]
min = [0.0, 0.0]
max = [1.0, 1.0]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "no_slip"
top = "no_slip"
[phase.heavy]
density = {HEAVY}
viscosity = {hv}
eos_exponent = 7.0
[phase.light]
density = {light}
viscosity = {lv}
eos_exponent = 1.4
{walls}[[body]]
phase = "heavy"
rectangle = {{ min = [0.0, {lining}], max = [1.0, 1.0] }}
[[body]]
phase = "light"
circle = {{ center = [0.5, {centre}], radius = {RADIUS} }}
[characteristic]
velocity = 0.25
length = 1.0
radius = {RADIUS}
[eos]
sound_speed = 28.0
{background}[gravity]
acceleration = [0.0, -{GRAVITY}]
[surface_tension]
coefficient = {sigma}
[numerics]
dx = {dx}
end_time = {end_time}
output_interval = {interval}
"#,
            hv = self.heavy_viscosity,
            lv = self.light_viscosity,
            sigma = self.sigma,
            interval = end_time / 15.0,
        );
        Case {
            axis,
            value,
            file: "extremes",
            text,
            overrides: Vec::new(),
            interface_length: circle_arc_above(self.centre, RADIUS),
            flow_speed: 0.0,
        }
    }
}

/// Length of a circle of radius `r` centred `c` above a line, on the line's side.
fn circle_arc_above(c: f64, r: f64) -> f64 {
    if c >= r {
        return std::f64::consts::TAU * r;
    }
    // The arc below the line spans 2 acos(c / r).
    r * (std::f64::consts::TAU - 2.0 * (c / r).acos())
}

/// The matrix at `size`, in the order its table lists it.
pub fn matrix(size: Size) -> Vec<Case> {
    let mut cases = Vec::new();
    for ratio in [1.25, 10.0, 100.0, 1000.0] {
        cases.push(Disc::hysing(ratio).case("density_ratio", format!("{ratio}"), size));
    }
    for mu in [1e-4, 1e-2, 1.0, 10.0] {
        let disc = Disc {
            heavy_viscosity: mu,
            light_viscosity: mu / 10.0,
            ..Disc::hysing(10.0)
        };
        cases.push(disc.case("viscosity", format!("{mu:e}"), size));
    }
    for sigma in [1e-4, 1e-2, 1.0, 100.0] {
        let disc = Disc {
            sigma,
            ..Disc::hysing(10.0)
        };
        cases.push(disc.case("surface_tension", format!("{sigma:e}"), size));
    }
    // Bo = Δρ g D² / σ at ratio 1000 (Hysing's case 2 is 125).
    for bond in [10.0, 125.0, 500.0] {
        let dense = HEAVY * (1.0 - 1e-3);
        let disc = Disc {
            sigma: dense * GRAVITY * (2.0 * RADIUS).powi(2) / bond,
            ..Disc::hysing(1000.0)
        };
        cases.push(disc.case("bond_number", format!("{bond}"), size));
    }
    // Bodies that start on a wall: touching the floor, cut by it, and on a lined floor.
    for (value, centre, lining) in [
        ("touching the floor", RADIUS, 0),
        ("cut by the floor", 0.5 * RADIUS, 0),
        ("on a lined floor", RADIUS, 3),
    ] {
        let disc = Disc {
            centre,
            lining,
            ..Disc::hysing(10.0)
        };
        cases.push(disc.case("wall_start", value.into(), size));
    }
    for set_point in [200.0, 600.0] {
        cases.push(heater(set_point, size));
    }
    for share in [0.0, 0.5, 0.999, 1.5] {
        cases.push(inflow(share, size));
    }
    cases
}

/// The overrides that put a shipped scene on the lattice `dx` to `end_time`, sampled ten
/// times.
fn sized(dx: f64, end_time: f64) -> Vec<String> {
    vec![
        format!("numerics.dx={dx}"),
        format!("numerics.end_time={end_time}"),
        format!("numerics.output_interval={}", end_time / 10.0),
    ]
}

/// The paraffin deposit on its heated wall (`config/scenes/paraffin_deposit.toml`, wax
/// melting at 325–335 K) with the heater held at `set_point` from the start.
fn heater(set_point: f64, size: Size) -> Case {
    let (dx, end_time) = match size {
        // The scene's own Δx (0.1 mm) takes 10^5 sub-steps a second: the full matrix keeps
        // the CI lattice and runs five times longer.
        Size::Ci => (0.0002, 0.2),
        Size::Full => (0.0002, 1.0),
    };
    Case {
        axis: "heater",
        value: format!("{set_point} K"),
        file: "config/scenes/paraffin_deposit.toml",
        text: include_str!("../config/scenes/paraffin_deposit.toml").into(),
        overrides: [
            sized(dx, end_time),
            vec![
                format!("heater.pipe_wall.temperature={set_point}"),
                "heater.pipe_wall.min_temperature=100.0".into(),
                "heater.pipe_wall.max_temperature=1000.0".into(),
            ],
        ]
        .concat(),
        // The wax layer's top and its two ends (its foot is on the wall).
        interface_length: 0.004 + 2.0 * 0.0006,
        flow_speed: 0.0,
    }
}

/// The plane channel (`config/scenes/channel.toml`) fed at `share` of the fastest mean
/// inflow its sound speed allows (1.5: beyond it, which the scene refuses).
fn inflow(share: f64, size: Size) -> Case {
    let (dx, end_time) = match size {
        Size::Ci => (0.001, 0.5),
        Size::Full => (0.0005, 2.0),
    };
    let case = |speed: f64, max: f64| Case {
        axis: "inflow",
        value: format!("{share} of the margin ({speed:.4} m/s)"),
        file: "config/scenes/channel.toml",
        text: include_str!("../config/scenes/channel.toml").into(),
        overrides: [
            sized(dx, end_time),
            vec![
                // The water starts as a plug at the inflow speed, as in the scene.
                format!("body.0.velocity=[{speed}, 0.0]"),
                format!("inlet.feed.velocity={speed}"),
                format!("inlet.feed.max_velocity={max}"),
            ],
        ]
        .concat(),
        interface_length: 0.0,
        flow_speed: 1.5 * speed,
    };
    // The limit depends on the built sound speed and the inlet's profile: asked of the
    // scene at rest.
    let limit = case(0.0, 1e-9)
        .scene()
        .ok()
        .and_then(|scene| {
            let sim = Simulation::new(scene.clone()).ok()?;
            scene.inlet_speed_limit("feed", sim.solver().config())
        })
        .map_or(0.0, |(limit, _)| limit);
    // Up to the margin the inlet may be commanded to it; beyond it, its own speed is asked.
    let speed = share * limit;
    let max = if share <= 1.0 { 0.999 * limit } else { speed };
    case(speed, max)
}

/// Each phase's mass, over the fluid, solid and buffer particles (solids are stored with
/// the walls, and move to the fluid when they melt).
fn phase_masses(sim: &Simulation) -> Vec<f64> {
    let p = sim.solver().particles();
    let mut mass = vec![0.0; sim.phase_names().len()];
    for i in (0..p.n_real()).filter(|&i| p.kind[i] != ParticleKind::Wall) {
        mass[p.phase[i] as usize] += p.mass[i] as f64;
    }
    mass
}

/// The energy the case's physics can supply, from its state at the start.
fn budget(sim: &Simulation, case: &Case) -> EnergyBudget {
    let solver = sim.solver();
    let cfg = solver.config();
    let p = solver.particles();
    let scene = sim.scene();
    let fluid = |i: &usize| p.kind[*i] != ParticleKind::Wall;
    let mut b = EnergyBudget {
        kinetic: sim.diagnostics().kinetic_energy,
        surface: scene
            .surface_tension
            .as_ref()
            .filter(|s| s.enabled)
            .and_then(|s| s.coefficient)
            .unwrap_or(0.0)
            * case.interface_length,
        ..EnergyBudget::default()
    };
    let fastest = cfg
        .phases
        .iter()
        .map(|ph| ph.sound_speed as f64)
        .fold(0.0, f64::max);
    b.round_off = f64::EPSILON * fastest * fastest / cfg.dx as f64;
    for i in (0..p.n_real()).filter(fluid) {
        let phase = &cfg.phases[p.phase[i] as usize];
        let strain = (p.density(i) / phase.rest_density - 1.0) as f64;
        b.elastic += 0.5 * p.mass[i] as f64 * (phase.sound_speed as f64).powi(2) * strain * strain;
    }
    let g = scene
        .gravity
        .as_ref()
        .filter(|g| g.enabled)
        .map_or(0.0, |g| -g.acceleration[1]);
    if g > 0.0 {
        let (lo, hi) = (scene.domain.min, scene.domain.max);
        let width = hi[0] - lo[0];
        let mut potential = 0.0;
        // Each phase's mass and the volume it holds, stacked heaviest first from the floor.
        let mut phases: Vec<(f64, f64, f64)> = (0..sim.phase_names().len())
            .map(|k| (cfg.phases[k].rest_density as f64, 0.0, 0.0))
            .collect();
        for i in (0..p.n_real()).filter(fluid) {
            let m = p.mass[i] as f64;
            potential += m * g * (p.pos[i].y as f64 - lo[1]);
            let s = &mut phases[p.phase[i] as usize];
            s.1 += m;
            s.2 += m / p.density(i) as f64;
        }
        phases.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut floor = 0.0;
        for (_, mass, volume) in phases {
            let depth = volume / width;
            potential -= mass * g * (floor + 0.5 * depth);
            floor += depth;
        }
        b.potential = potential.max(0.0);
        if let Some(heat) = scene.heat_on() {
            let reference = heat
                .reference_temperature
                .unwrap_or(heat.initial_temperature);
            let [cold, hot] = temperature_range(sim);
            let swing = (hot - reference).abs().max((reference - cold).abs());
            let height = hi[1] - lo[1];
            // The scene's phases in their index order (the builder's).
            let beta: Vec<f64> = scene.phase.values().map(|s| s.thermal_expansion).collect();
            for i in (0..p.n_real()).filter(fluid) {
                b.buoyancy += p.mass[i] as f64 * g * beta[p.phase[i] as usize] * swing * height;
            }
        }
    }
    b
}

/// The range the maximum principle keeps every temperature in: the initial temperatures
/// and every imposed one (heater zones, side temperatures).
fn temperature_range(sim: &Simulation) -> [f64; 2] {
    let scene = sim.scene();
    let mut range = [f64::INFINITY, f64::NEG_INFINITY];
    let mut take = |t: f64| {
        range[0] = range[0].min(t);
        range[1] = range[1].max(t);
    };
    if let Some(heat) = scene.heat_on() {
        take(heat.initial_temperature);
        for t in heat.side_temperature.as_array().into_iter().flatten() {
            take(t);
        }
    }
    for body in &scene.body {
        if let Some(t) = body.temperature {
            take(t);
        }
    }
    for zone in scene.heater.values() {
        take(zone.temperature);
    }
    range
}

/// Runs one case to its end, with the checks at every sample; `progress` hears the time.
pub fn run(case: &Case, progress: &mut dyn FnMut(f64, f64)) -> Report {
    let started = Instant::now();
    let mut report = Report {
        axis: case.axis,
        value: case.value.clone(),
        outcome: Outcome::Stable,
        particles: 0,
        steps: 0,
        substeps: 0,
        time: 0.0,
        end_time: 0.0,
        energy_share: 0.0,
        energy_bound: 0.0,
        mass_drift: 0.0,
        wall_s: 0.0,
    };
    let built = case.scene().and_then(Simulation::new);
    let mut sim = match built {
        Ok(sim) => sim,
        Err(e) => {
            report.outcome = Outcome::Refused(e.to_string());
            return report;
        }
    };
    let end = sim.scene().numerics.end_time;
    let interval = sim.scene().numerics.output_interval;
    report.end_time = end;
    report.particles = sim.shown_particles().len();
    let budget = budget(&sim, case);
    report.energy_bound = budget.bound(sim.diagnostics().total_mass, case.flow_speed, 0.0);
    let masses = phase_masses(&sim);
    let held0 = sim.diagnostics().total_mass;
    let temperatures = temperature_range(&sim);
    for t in Simulation::output_times(end, interval) {
        let stepped = sim.advance_to(t);
        report.steps = sim.diagnostics().step;
        report.substeps = sim.solver().substep_count();
        report.time = sim.time();
        if let Err(e) = stepped {
            report.outcome = Outcome::Stopped(e.to_string());
            break;
        }
        progress(t, end);
        match check(&sim, case, &budget, &masses, held0, temperatures) {
            Ok((share, drift)) => {
                report.energy_share = report.energy_share.max(share);
                report.mass_drift = report.mass_drift.max(drift);
            }
            Err(what) => {
                report.outcome = Outcome::Failed(format!("t = {:.4}: {what}", sim.time()));
                break;
            }
        }
    }
    report.wall_s = started.elapsed().as_secs_f64();
    report
}

/// The checks at one sample: the kinetic energy over its bound and the mass drift, or what
/// failed.
fn check(
    sim: &Simulation,
    case: &Case,
    budget: &EnergyBudget,
    masses: &[f64],
    held0: f64,
    temperatures: [f64; 2],
) -> Result<(f64, f64), String> {
    let p = sim.solver().particles();
    let scene = sim.scene();
    let (lo, hi) = (scene.domain.min, scene.domain.max);
    // Fluid and solid particles (the openings' buffers are theirs to keep in the zones).
    let moving = |i: &usize| matches!(p.kind[*i], ParticleKind::Fluid | ParticleKind::Solid);
    for i in (0..p.n_real()).filter(moving) {
        let (x, v) = (p.pos[i], p.vel[i]);
        if !(x.is_finite() && v.is_finite()) {
            return Err(format!("particle {} not finite: x {x}, v {v}", p.id[i]));
        }
        let at = [x.x as f64, x.y as f64];
        let inside = (lo[0]..=hi[0]).contains(&at[0]) && (lo[1]..=hi[1]).contains(&at[1]);
        if !inside || scene.wall.iter().any(|w| w.contains(at)) {
            return Err(format!(
                "particle {} escaped to ({:.5}, {:.5})",
                p.id[i], at[0], at[1]
            ));
        }
    }
    if let Some(thermal) = sim.solver().thermal() {
        let t = thermal.temperatures(p);
        // Round-off of the enthalpy's inversion, well under a millikelvin.
        let slack = 1e-6 * temperatures[1].abs();
        for i in 0..p.n_real() {
            if !(t[i] >= temperatures[0] - slack && t[i] <= temperatures[1] + slack) {
                return Err(format!(
                    "particle {} at {} K, outside [{}, {}] K",
                    p.id[i], t[i], temperatures[0], temperatures[1]
                ));
            }
        }
    }
    let d = sim.diagnostics();
    let bound = budget.bound(d.total_mass, case.flow_speed, d.time);
    if !(d.kinetic_energy <= bound) {
        return Err(format!(
            "kinetic energy {:.4e} J/m beyond the {bound:.4e} the physics can supply",
            d.kinetic_energy
        ));
    }
    let drift = match sim.solver().openings() {
        Some(openings) => {
            let sum = |v: Vec<f64>| v.iter().sum::<f64>();
            let expected = held0 + sum(openings.mass_in()) - sum(openings.mass_out());
            (d.total_mass - expected).abs() / held0
        }
        None => phase_masses(sim)
            .iter()
            .zip(masses)
            .map(|(m, m0)| (m - m0).abs() / m0.max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max),
    };
    // Sums of a few thousand masses in another order: round-off only.
    if !(drift <= 1e-12) {
        return Err(format!("mass drifted by {drift:.3e} of itself"));
    }
    let share = if bound > 0.0 {
        d.kinetic_energy / bound
    } else {
        0.0
    };
    Ok((share, drift))
}

/// The matrix's table as Markdown: one row per case.
pub fn table(reports: &[Report]) -> String {
    let mut out = String::from(
        "| axis | value | outcome | particles | steps (sub-steps) | reached | peak kinetic energy / bound | bound at t = 0 (J/m) | wall s | diagnostic |\n\
         | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n",
    );
    for r in reports {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} ({}) | {:.3}/{} s | {:.2e} | {:.3e} | {:.0} | {} |\n",
            r.axis,
            r.value,
            r.outcome.label(),
            r.particles,
            r.steps,
            r.substeps,
            r.time,
            r.end_time,
            r.energy_share,
            r.energy_bound,
            r.wall_s,
            r.outcome.detail().replace('|', "/"),
        ));
    }
    out
}

/// The matrix's rows as CSV.
pub fn csv(reports: &[Report]) -> String {
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let mut out = String::from(
        "axis,value,outcome,particles,steps,substeps,time,end_time,energy_share,energy_bound,mass_drift,wall_s,diagnostic\n",
    );
    for r in reports {
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{:e},{:e},{:e},{},{}\n",
            r.axis,
            quote(&r.value),
            r.outcome.label(),
            r.particles,
            r.steps,
            r.substeps,
            r.time,
            r.end_time,
            r.energy_share,
            r.energy_bound,
            r.mass_drift,
            r.wall_s,
            quote(r.outcome.detail()),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arc_above_a_line_is_the_whole_circle_until_the_line_cuts_it() {
        let tau = std::f64::consts::TAU;
        assert_eq!(circle_arc_above(1.0, 1.0), tau);
        assert!((circle_arc_above(0.0, 1.0) - 0.5 * tau).abs() < 1e-12);
        // Centre half a radius above: the arc below spans 120°.
        assert!((circle_arc_above(0.5, 1.0) - tau * 2.0 / 3.0).abs() < 1e-12);
    }

    /// The checks can fail: a budget of nothing, a phase mass changed, a temperature range
    /// too narrow, each on a run that moves.
    #[test]
    fn each_check_fails_when_its_bound_is_broken() {
        let cases = matrix(Size::Ci);
        let disc = cases.iter().find(|c| c.axis == "density_ratio").unwrap();
        let mut sim = Simulation::new(disc.scene().unwrap()).unwrap();
        let budget0 = budget(&sim, disc);
        let masses = phase_masses(&sim);
        let held = sim.diagnostics().total_mass;
        let none = [f64::NEG_INFINITY, f64::INFINITY];
        sim.advance_to(0.02).unwrap();
        assert!(check(&sim, disc, &budget0, &masses, held, none).is_ok());
        let e = check(&sim, disc, &EnergyBudget::default(), &masses, held, none).unwrap_err();
        assert!(e.contains("kinetic energy"), "{e}");
        let heavier: Vec<f64> = masses.iter().map(|m| m * (1.0 + 1e-9)).collect();
        let e = check(&sim, disc, &budget0, &heavier, held, none).unwrap_err();
        assert!(e.contains("mass drifted"), "{e}");

        let heater = cases.iter().find(|c| c.axis == "heater").unwrap();
        let mut sim = Simulation::new(heater.scene().unwrap()).unwrap();
        let (budget0, masses) = (budget(&sim, heater), phase_masses(&sim));
        let range = temperature_range(&sim);
        assert_eq!(range, [200.0, 320.0]);
        let held = sim.diagnostics().total_mass;
        sim.advance_to(0.01).unwrap();
        assert!(check(&sim, heater, &budget0, &masses, held, range).is_ok());
        let p = sim.solver().particles();
        let coldest = sim.solver().thermal().unwrap().temperatures(p)[..p.n_real()]
            .iter()
            .fold(f64::INFINITY, |a, &t| a.min(t as f64));
        assert!(
            coldest < 320.0 - 1e-3,
            "the heater has cooled nothing: {coldest} K"
        );
        let narrow = [0.5 * (coldest + 320.0), 320.0];
        let e = check(&sim, heater, &budget0, &masses, held, narrow).unwrap_err();
        assert!(e.contains("K, outside"), "{e}");
    }

    #[test]
    fn every_case_of_the_matrix_parses_but_the_inflow_beyond_its_margin() {
        for case in matrix(Size::Ci) {
            let parsed = case.scene();
            if case.value.starts_with("1.5 ") {
                // Refused when built (the sound speed is known then), not when parsed.
                assert!(Simulation::new(parsed.unwrap()).is_err());
            } else {
                assert!(
                    parsed.is_ok(),
                    "{} {}: {:?}",
                    case.axis,
                    case.value,
                    parsed.err()
                );
            }
        }
    }
}
