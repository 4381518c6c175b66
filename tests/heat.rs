//! The heat module: CI-sized versions of the heat cases of `bubbly validate`, heater zones
//! on part of a side and on wall particles, melting through a checkpoint, scene errors, and
//! a scene without heat paying nothing for it.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::cases::{self, CaseOptions};
use bubbly::sph::fields::ParticleKind;
use bubbly::sph::solver::{Pass, Stage};
use bubbly::{Scene, Simulation};

fn case(name: &str, opts: CaseOptions) -> Vec<cases::CaseResult> {
    cases::run(name, &opts, &mut |_, _| {}).unwrap()
}

#[test]
fn coarse_conduction_follows_the_erf_solution() {
    // L/Δx = 50 (250 particles). The stated target holds here too: max error 1 % of the
    // range (measured 0.15 %; 0.038 % at the shipped L/Δx = 100).
    let r = &case(
        "conduction",
        CaseOptions {
            resolution: Some(50.0),
            ..Default::default()
        },
    )[0];
    assert!(r.pass, "{r:?}");
    assert!(r.value > 0.0, "a real comparison: {r:?}");
}

#[test]
fn coarse_stefan_front_follows_the_neumann_solution() {
    // L/Δx = 50. The stated target holds here too: front within 2 % (measured 0.07 %).
    let r = &case(
        "stefan",
        CaseOptions {
            resolution: Some(50.0),
            ..Default::default()
        },
    )[0];
    assert!(r.pass, "{r:?}");
}

#[test]
fn an_adiabatic_box_keeps_its_thermal_energy_over_ten_thousand_steps() {
    // The shipped scene (400 particles) to t = 2625 s, drift below 1e-6 of Σ m h: 10 500
    // predictor–corrector steps, 2 100 advection steps of the default scheme (each of
    // several acoustic sub-steps).
    let r = &case("adiabatic_box", CaseOptions::default())[0];
    assert!(r.steps >= 2_000, "{r:?}");
    assert!(r.pass, "{r:?}");
}

#[test]
fn a_melting_box_keeps_its_enthalpy_while_the_wax_melts() {
    // 2 415 advection steps (10 500 predictor–corrector steps).
    let rows = case("melting_box", CaseOptions::default());
    assert!(rows[0].steps >= 2_000 && rows[0].pass, "{:?}", rows[0]);
    assert_eq!(rows[1].metric, "melted_fraction");
    assert_eq!(rows[1].value, 1.0, "all the wax melted: {:?}", rows[1]);
}

/// The adiabatic box at Δx 0.1, uniform at 300 K, with `extra` TOML (a heater zone) and
/// `--set` overrides.
fn box_with(extra: &str, overrides: &[&str]) -> Simulation {
    let text = std::fs::read_to_string("config/scenes/adiabatic_box.toml")
        .unwrap()
        .replace("temperature = 350.0", "temperature = 300.0")
        + extra;
    let overrides: Vec<String> = ["numerics.dx=0.1"]
        .iter()
        .chain(overrides)
        .map(|s| s.to_string())
        .collect();
    Simulation::new(Scene::parse(&text, "box", &overrides).unwrap()).unwrap()
}

fn temperature_at(sim: &Simulation, pick: impl Fn(f64, f64) -> bool) -> f64 {
    let p = sim.solver().particles();
    let t = sim.solver().thermal().unwrap().temperatures(p);
    let chosen: Vec<f64> = (0..p.n_fluid)
        .filter(|&i| pick(p.pos[i].x as f64, p.pos[i].y as f64))
        .map(|i| t[i] as f64)
        .collect();
    chosen.iter().sum::<f64>() / chosen.len() as f64
}

#[test]
fn a_zone_on_part_of_a_side_heats_only_where_it_covers() {
    // Uniform 300 K; the left third of the bottom is held at 400 K.
    let zone = "\n[heater.patch]\nside = \"bottom\"\nrange = [0.0, 0.3]\ntemperature = 400.0\nmax_temperature = 500.0\n";
    let mut sim = box_with(zone, &[]);
    sim.advance_to(100.0).unwrap();
    let under = temperature_at(&sim, |x, y| x < 0.3 && y < 0.1);
    let beside = temperature_at(&sim, |x, y| x > 0.7 && y < 0.1);
    assert!(under > 310.0, "under the zone: {under}");
    assert!(
        beside < under - 5.0,
        "away from it: {beside} against {under}"
    );
    let flow = sim.solver().zone_heat_flows();
    assert!(flow[0] > 0.0, "{flow:?}");
}

#[test]
fn a_zone_of_wall_particles_heats_the_fluid_around_it() {
    // An internal wall block held by a zone; the box is adiabatic.
    let zone = "\n[[wall]]\nrectangle = { min = [0.4, 0.4], max = [0.6, 0.6] }\n\
                \n[heater.block]\nwalls = { min = [0.35, 0.35], max = [0.65, 0.65] }\n\
                temperature = 400.0\nmax_temperature = 500.0\n";
    let mut sim = box_with(zone, &[]);
    let p = sim.solver().particles();
    assert!(p.n_wall > 0);
    let start = sim.heat_diagnostics().unwrap().thermal_energy;
    sim.advance_to(100.0).unwrap();
    let near = temperature_at(&sim, |x, y| (x - 0.5).abs() < 0.2 && (y - 0.5).abs() < 0.2);
    assert!(near > 310.0, "around the block: {near}");
    let gained = sim.heat_diagnostics().unwrap().thermal_energy - start;
    assert!(gained > 0.0);
    assert!(sim.solver().zone_heat_flows()[0] > 0.0);
    // A zone that covers no wall particle is an error that names it.
    let text = std::fs::read_to_string("config/scenes/adiabatic_box.toml").unwrap()
        + "\n[heater.none]\nwalls = { min = [0.4, 0.4], max = [0.6, 0.6] }\ntemperature = 300.0\nmax_temperature = 400.0\n";
    let scene = Scene::parse(&text, "box", &[]).unwrap();
    let err = Simulation::new(scene).err().unwrap().to_string();
    assert!(err.contains("heater.none.walls"), "{err}");
}

#[test]
fn melted_wax_resumes_bit_identically_from_a_checkpoint() {
    // Part of the wax has melted at the checkpoint: the fixed range has shrunk.
    let scene = || {
        let text = std::fs::read_to_string("config/scenes/melting_box.toml").unwrap();
        Scene::parse(&text, "melting_box", &["numerics.dx=0.1".into()]).unwrap()
    };
    let mut straight = Simulation::new(scene()).unwrap();
    let initial_walls = straight.solver().particles().n_wall;
    // Step until part of the wax, not all, has melted.
    let melting = |sim: &Simulation| {
        let walls = sim.solver().particles().n_wall;
        walls < initial_walls && walls > 0
    };
    while !melting(&straight) {
        assert!(straight.time() < 1000.0, "the wax melts");
        straight.step().unwrap();
    }
    let (at, walls_at) = (straight.time(), straight.solver().particles().n_wall);
    let checkpoint = straight.checkpoint(toml::Value::Integer(0));
    let path = std::env::temp_dir().join("bubbly-heat-melting.ck");
    checkpoint.write(&path).unwrap();
    let saved = bubbly::checkpoint::Checkpoint::read(&path).unwrap();
    let mut resumed = Simulation::resume(scene(), &saved, &path).unwrap();
    straight.advance_to(at + 300.0).unwrap();
    resumed.advance_to(at + 300.0).unwrap();
    assert!(
        resumed.solver().particles().n_wall < walls_at,
        "more wax melted after the checkpoint"
    );
    let bits = |sim: &Simulation| -> Vec<u64> {
        let p = sim.solver().particles();
        p.columns().flat_map(|(_, c)| c.bits()).collect()
    };
    assert_eq!(bits(&straight), bits(&resumed));
    let p = resumed.solver().particles();
    assert!(
        p.kind[..p.n_fluid]
            .iter()
            .all(|&k| k == ParticleKind::Fluid)
    );
}

#[test]
fn a_scene_without_heat_has_no_temperature_and_no_thermal_pass() {
    let mut sim = Simulation::new(
        Scene::load(
            "config/scenes/hysing1.toml".as_ref(),
            &["numerics.dx=0.05".into()],
        )
        .unwrap(),
    )
    .unwrap();
    sim.step().unwrap();
    let solver = sim.solver();
    for pass in [Pass::Temperature, Pass::Buoyancy, Pass::Conduction] {
        assert!(!solver.passes().contains(&pass), "{}", pass.name());
    }
    assert!(solver.counters().time(Stage::Melting).is_zero());
    assert!(solver.thermal().is_none());
    let p = solver.particles();
    assert!(p.columns().all(|(spec, _)| spec.name != "temperature"));
    assert!(sim.export_all().column("temperature").is_none());
    assert!(sim.heat_diagnostics().is_none());
    // With heat the column is there and exported.
    let heated = Simulation::new(
        Scene::load(
            "config/scenes/heated_bubble.toml".as_ref(),
            &["numerics.dx=0.05".into()],
        )
        .unwrap(),
    )
    .unwrap();
    assert!(heated.solver().passes().contains(&Pass::Conduction));
    assert!(heated.solver().passes().contains(&Pass::Buoyancy));
    let t = heated.export_all();
    let t = t.column("temperature").expect("exported");
    assert!(
        matches!(&t.values, bubbly::export::ExportValues::F32(v) if v.iter().all(|&t| t == 293.15))
    );
}

#[test]
fn a_heat_scene_missing_a_property_names_the_key() {
    let text = std::fs::read_to_string("config/scenes/conduction.toml").unwrap();
    let missing = text.replace("heat_capacity = 1000.0", "");
    let err = Scene::parse(&missing, "c", &[]).unwrap_err().to_string();
    assert!(
        err.contains("phase.medium.heat_capacity") && err.contains("needed by [heat]"),
        "{err}"
    );
    let no_heat = text.replace("[heat]\ninitial_temperature = 300.0\n", "");
    let err = Scene::parse(&no_heat, "c", &[]).unwrap_err().to_string();
    assert!(
        err.contains("heater.left_wall") && err.contains("needs [heat]"),
        "{err}"
    );
    let periodic = text.replace("side = \"left\"", "side = \"top\"");
    let err = Scene::parse(&periodic, "c", &[]).unwrap_err().to_string();
    assert!(err.contains("heater.left_wall.side"), "{err}");
}

#[test]
fn coarse_cavity_convects() {
    // L/Δx = 25 (625 particles) to t = 10 s, a quarter of the shipped run: the flow is
    // still developing, so this checks only that buoyancy drives a convective heat flow
    // well above pure conduction (Nu = 1) and that both walls pass a similar flow. The 5 %
    // target against 2.243 is checked by `bubbly validate cavity`.
    let rows = case(
        "cavity",
        CaseOptions {
            resolution: Some(25.0),
            end_time: Some(10.0),
            ..Default::default()
        },
    );
    let (hot, cold) = (rows[0].value, rows[1].value);
    assert!(hot > 1.3 && cold > 1.3, "{rows:?}");
    assert!((hot - cold).abs() < 0.3 * hot, "{rows:?}");
}

/// Regression: under the dual-criteria scheme the cavity's shifting (which its scene then
/// turned on) was taken once from the advection step's start and spread over its sub-steps,
/// 35 times the acoustic step's push at once, and at L/Δx 40 a particle left through the
/// wall at t = 2.03 s. Taken at each sub-step it runs (to t = 40: Nu −1.85 % and −1.93 %,
/// docs/validation.md).
#[test]
fn the_cavity_keeps_its_particles_under_the_dual_criteria_scheme() {
    let rows = case(
        "cavity",
        CaseOptions {
            resolution: Some(40.0),
            end_time: Some(3.0),
            overrides: vec![
                "numerics.scheme=\"dual_time\"".into(),
                "shifting.coefficient=0.01".into(),
            ],
            ..Default::default()
        },
    );
    assert!(
        rows.iter().all(|r| r.value.is_finite() && r.value > 0.0),
        "{rows:?}"
    );
}

#[test]
fn a_zone_holds_a_named_wall_and_unknown_or_repeated_names_are_refused() {
    let walls = "\n[[wall]]\nname = \"block\"\nrectangle = { min = [0.4, 0.4], max = [0.6, 0.6] }\n\
                 \n[[wall]]\nname = \"other\"\nrectangle = { min = [0.0, 0.0], max = [0.2, 0.2] }\n";
    let zone = |wall: &str| {
        format!(
            "{walls}\n[heater.block]\nwall = \"{wall}\"\ntemperature = 400.0\nmax_temperature = 500.0\n"
        )
    };
    let mut sim = box_with(&zone("block"), &[]);
    sim.advance_to(10.0).unwrap();
    let near = temperature_at(&sim, |x, y| (x - 0.5).abs() < 0.2 && (y - 0.5).abs() < 0.2);
    let far = temperature_at(&sim, |x, y| x < 0.3 && y < 0.3);
    assert!(
        near > far + 1.0,
        "around the block {near}, the other wall {far}"
    );
    let refused = |text: String| {
        let text = std::fs::read_to_string("config/scenes/adiabatic_box.toml").unwrap() + &text;
        Scene::parse(&text, "box", &[]).err().unwrap().to_string()
    };
    let unknown = refused(zone("weir"));
    assert!(
        unknown.contains("heater.block.wall") && unknown.contains("block"),
        "{unknown}"
    );
    let twice = refused(zone("block").replace("\"other\"", "\"block\""));
    assert!(twice.contains("wall.1.name"), "{twice}");
}
