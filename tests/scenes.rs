//! Scene files: shipped scenes build; errors name the key, the value and what is allowed.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::{Scene, Simulation};

const SHIPPED: [&str; 11] = [
    "square_droplet",
    "lens",
    "oil_droplet",
    "three_oil_droplets",
    "bubble_through_oil_1",
    "bubble_through_oil_2",
    "hysing1",
    "rising_bubble",
    "two_bubbles_coaxial",
    "two_bubbles_eccentric",
    "pysph_square",
];

fn load(name: &str, overrides: &[&str]) -> Result<Scene, bubbly::SceneError> {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(format!("config/scenes/{name}.toml").as_ref(), &overrides)
}

fn error(name: &str, overrides: &[&str]) -> String {
    load(name, overrides)
        .and_then(|s| s.build().map(|_| s))
        .expect_err("should fail")
        .to_string()
}

#[test]
fn shipped_scenes_parse_and_build() {
    for name in SHIPPED {
        // Coarsened so the test builds quickly; the real resolution is in the file.
        let scene = load(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let coarse = scene.numerics.dx * 4.0;
        let scene = load(name, &[&format!("numerics.dx={coarse}")]).unwrap();
        let sim = Simulation::new(scene).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(sim.particle_count() > 100, "{name}");
    }
}

/// Every particle of the undisturbed lattice starts at its phase's rest density, whatever the
/// kernel: a particle's mass is the rest density over the kernel's lattice number density.
/// The regression test for Wendland C2's start, 1.0 % dense at h = 1.3 Δx while the mass was
/// ρ0 Δx² (the pressure that set off rang the Hysing bubbles' rise velocity by ±30 %), and
/// for its gradient, 0.8 % weak on the lattice before the kernel was fitted to it.
#[test]
fn the_lattice_starts_at_the_rest_density_with_every_kernel() {
    let kernels = [
        ("gaussian", 1.4),
        ("wendland_c2", 1.3),
        ("wendland_c2", 1.6),
        ("cubic_spline", 1.3),
    ];
    for (kernel, h) in kernels {
        let overrides = [
            "numerics.dx=0.05".to_string(),
            format!("numerics.kernel={kernel}"),
            format!("numerics.h_over_dx={h}"),
        ];
        let overrides: Vec<&str> = overrides.iter().map(String::as_str).collect();
        let sim = Simulation::new(load("square_droplet", &overrides).unwrap()).unwrap();
        let (solver, p) = (sim.solver(), sim.solver().particles());
        let rest = |i: usize| solver.config().phases[p.phase[i] as usize].rest_density;
        let worst = (0..p.n_fluid)
            .map(|i| (p.density(i) / rest(i) - 1.0).abs() as f64)
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{kernel} at h = {h} Δx: {worst:e}");
        // And the discrete gradient's first moment is the identity there (the kernel is
        // fitted to the lattice): before, Wendland C2 at 1.6 Δx gave 0.992, and conducted
        // heat 0.8 % too slowly at every resolution.
        let nl = solver.neighbours();
        let off_centre = |i: usize| (p.pos[i].x - 1.0).abs() + (p.pos[i].y - 1.0).abs();
        let centre = (0..p.n_fluid)
            .min_by(|&a, &b| off_centre(a).total_cmp(&off_centre(b)))
            .unwrap();
        let mut moment = [[0.0 as f64; 2]; 2];
        for (j, factor) in nl.pairs(centre) {
            let x_ji = p.pos[j] - p.pos[centre];
            let grad = -x_ji * (factor / p.number_density[j]); // V_j ∇_i W_ij
            for (a, b) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                moment[a][b] += (x_ji[a] * grad[b]) as f64;
            }
        }
        let off = (moment[0][0] - 1.0)
            .abs()
            .max((moment[1][1] - 1.0).abs())
            .max(moment[0][1].abs())
            .max(moment[1][0].abs());
        assert!(off < 1e-12, "{kernel} at h = {h} Δx: {moment:?}");
    }
}

/// Each shipped scene, at twice its particle spacing for 300 steps, keeps the density error
/// small and the Mach number below 0.1, where the weakly-compressible model holds (a step
/// fails on its own for a particle that leaves the domain or a non-finite value). Not the
/// scene's `characteristic.velocity`: the start of a strongly curved bubble runs faster for
/// a few steps, 0.92 m/s against 0.1 in two_bubbles_coaxial.
#[test]
fn shipped_scenes_run_coarse_and_keep_their_physics() {
    for name in SHIPPED {
        let scene = load(name, &[]).unwrap();
        let coarse = scene.numerics.dx * 2.0;
        let scene = load(name, &[&format!("numerics.dx={coarse}")]).unwrap();
        let mut sim = Simulation::new(scene).unwrap();
        let sound_speed = sim
            .solver()
            .config()
            .phases
            .iter()
            .map(|p| p.sound_speed as f64)
            .fold(0.0, f64::max);
        let mut peak_speed: f64 = 0.0;
        let until = predictor_corrector_steps(&sim, 300);
        while sim.time() < until {
            sim.step_toward(until)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            peak_speed = peak_speed.max(sim.diagnostics().max_speed);
        }
        let end = sim.diagnostics();
        assert!(
            end.max_density_error < 0.05,
            "{name}: density error {}",
            end.max_density_error
        );
        assert!(
            peak_speed < 0.1 * sound_speed,
            "{name}: peak speed {peak_speed} against the sound speed {sound_speed}"
        );
    }
}

/// The simulated time `steps` steps of the predictor–corrector's first step length take
/// from `sim`'s scene: what the step-counted runs of these tests covered before the
/// dual-criteria scheme, whose longer advection steps would take them much further.
fn predictor_corrector_steps(sim: &Simulation, steps: u32) -> f64 {
    let mut scene = sim.scene().clone();
    scene.numerics.scheme = bubbly::sph::solver::Scheme::PredictorCorrector;
    let pc = Simulation::new(scene).unwrap();
    sim.time() + steps as f64 * pc.solver().stable_time_step()
}

/// Regression: the stress (type-1) viscosity at the Laplacian form's viscous step limit blew
/// the PySPH square droplet up at step 61 (Wendland C2). Its step limit is a third of it.
/// Both schemes: the viscosity is in the default scheme's acoustic sub-steps.
#[test]
fn stress_viscosity_is_stable_at_its_own_step_limit() {
    for scheme in ["predictor_corrector", "dual_time"] {
        let scheme = format!("numerics.scheme={scheme}");
        let scene = load("pysph_square", &["viscosity.form=stress", &scheme]).unwrap();
        let mut sim = Simulation::new(scene).unwrap();
        let until = predictor_corrector_steps(&sim, 200);
        sim.advance_to(until).unwrap();
    }
}

#[test]
fn unknown_key_is_named() {
    let e = error("square_droplet", &["numerics.kernal=gaussian"]);
    assert!(e.contains("kernal"), "{e}");
}

/// A start ramp is a valve's or an inlet's; a negative one, or one on a pressure outlet
/// (which would do nothing), is refused by key.
#[test]
fn start_ramps_are_refused_where_they_would_do_nothing() {
    let e = error("separator", &["outlet.gas.start_ramp=0.5"]);
    assert!(
        e.contains("outlet.gas.start_ramp") && e.contains("valve"),
        "{e}"
    );
    let e = error("separator", &["inlet.feed.start_ramp=-1.0"]);
    assert!(e.contains("inlet.feed.start_ramp"), "{e}");
    let e = error("separator", &["outlet.water.start_ramp=-1.0"]);
    assert!(e.contains("outlet.water.start_ramp"), "{e}");
}

#[test]
fn unknown_tag_is_named_with_the_allowed_ones() {
    let e = error("square_droplet", &["numerics.kernel=quintic"]);
    assert!(e.contains("quintic") && e.contains("wendland_c2"), "{e}");
    let e = error("square_droplet", &["boundary.left=sticky"]);
    assert!(e.contains("sticky") && e.contains("free_slip"), "{e}");
    let e = error("separator", &["wall.0.pressure=\"sticky\""]);
    assert!(e.contains("sticky") && e.contains("summed"), "{e}");
    let e = error("square_droplet", &["viscosity.interface_average=geometric"]);
    assert!(e.contains("geometric") && e.contains("arithmetic"), "{e}");
    let e = error("square_droplet", &["surface_tension.curvature=magic"]);
    assert!(
        e.contains("magic") && e.contains("corrected_divergence"),
        "{e}"
    );
}

#[test]
fn invalid_values_name_key_value_and_range() {
    let e = error("square_droplet", &["numerics.dx=-0.1"]);
    assert!(
        e.contains("numerics.dx") && e.contains("-0.1") && e.contains("> 0"),
        "{e}"
    );
    let e = error("square_droplet", &["numerics.cfl=5"]);
    assert!(e.contains("numerics.cfl") && e.contains("(0, 2]"), "{e}");
    let e = error("square_droplet", &["numerics.substep_cfl=0"]);
    assert!(
        e.contains("numerics.substep_cfl") && e.contains("(0, 2]"),
        "{e}"
    );
    let e = error("square_droplet", &["body.1.phase=\"oil\""]);
    assert!(
        e.contains("body.1.phase") && e.contains("oil") && e.contains("liquid"),
        "{e}"
    );
    let e = error("square_droplet", &["boundary.left=periodic"]);
    assert!(e.contains("boundary.left/right"), "{e}");
    let e = error("hysing1", &["phase.gas.viscosity=-1"]);
    assert!(e.contains("phase.gas.viscosity"), "{e}");
    let e = error("hysing1", &["eos.background_in=nowhere"]);
    assert!(
        e.contains("nowhere") && e.contains("repulsion_only") && e.contains("transport_velocity"),
        "{e}"
    );
    // A placement of P_b that would leave it acting on nothing.
    for (name, overrides, needle) in [
        ("hysing1", "repulsion.enabled=false", "[repulsion]"),
        (
            "square_droplet",
            "surface_tension.enabled=false",
            "background pressure",
        ),
    ] {
        let e = error(name, &["eos.background_in=repulsion_only", overrides]);
        assert!(e.contains("eos.background_in") && e.contains(needle), "{e}");
    }
    // A repulsion on the background pressure where there is none.
    let e = error(
        "square_droplet",
        &[
            "repulsion.pressure=background",
            "surface_tension.enabled=false",
        ],
    );
    assert!(
        e.contains("repulsion.pressure") && e.contains("background pressure"),
        "{e}"
    );
    let e = error("hysing1", &["repulsion.pressure=gauge"]);
    assert!(
        e.contains("gauge") && e.contains("absolute") && e.contains("background"),
        "{e}"
    );
}

/// The σ matrix of a three-phase scene, and the repulsion's pairs: each bad entry is an error
/// that names it.
#[test]
fn pair_tables_name_their_bad_entries() {
    let e = error("lens", &["surface_tension.pairs.upper.lower=0.9"]);
    assert!(
        e.contains("surface_tension.pairs.upper.lower") && e.contains("symmetric"),
        "{e}"
    );
    let e = error("lens", &["surface_tension.pairs.lens.lower=-0.6"]);
    assert!(
        e.contains("surface_tension.pairs.lens.lower") && e.contains(">= 0"),
        "{e}"
    );
    let text = std::fs::read_to_string("config/scenes/lens.toml").unwrap();
    let missing = text.replace("lens.lower = 0.6", "");
    let e = Scene::parse(&missing, "lens.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("surface_tension.pairs.lens.lower") && e.contains("missing"),
        "{e}"
    );
    let e = error("lens", &["surface_tension.coefficient=1"]);
    assert!(
        e.contains("surface_tension.coefficient") && e.contains("either"),
        "{e}"
    );
    let e = error("lens", &["repulsion.pairs.lens.oil=0.01"]);
    assert!(
        e.contains("repulsion.pairs.lens.oil") && e.contains("no such phase"),
        "{e}"
    );
    let e = error("lens", &["repulsion.pairs.lens.upper=2"]);
    assert!(
        e.contains("repulsion.pairs.lens.upper") && e.contains("[0, 1]"),
        "{e}"
    );
    // A two-phase scene may name its one pair instead of the coefficient.
    let e = error("hysing1", &["surface_tension.pairs.gas.liquid=24.5"]);
    assert!(e.contains("either"), "{e}");
}

#[test]
fn set_overrides_any_value() {
    let s = load(
        "hysing1",
        &[
            "numerics.dx=0.02",
            "surface_tension.coefficient=10",
            "gravity.enabled=false",
        ],
    )
    .unwrap();
    assert_eq!(s.numerics.dx, 0.02);
    assert_eq!(s.surface_tension_coefficient(), Some(10.0));
    assert_eq!(s.gravity_vector(), None);
}

#[test]
fn exploding_state_stops_with_step_particle_and_quantity() {
    // A sound speed far too low for this surface tension: density errors grow until the
    // bound stops the run.
    let scene = load(
        "square_droplet",
        &[
            "numerics.dx=0.05",
            "eos.sound_speed=0.3",
            "numerics.max_density_error=0.05",
        ],
    )
    .unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let err = sim.advance_to(2.0).expect_err("should blow up").to_string();
    assert!(
        err.contains("step") && err.contains("particle") && err.contains("density error"),
        "{err}"
    );
}

/// A scene of every body shape, the later ones over the earlier.
const SHAPES: &str = r#"
name = "shapes"
[domain]
min = [0.0, 0.0]
max = [2.0, 1.0]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "free_slip"
top = "free_slip"
[phase.water]
density = 1000.0
viscosity = 0.001
[phase.oil]
density = 800.0
viscosity = 0.005
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [2.0, 1.0] }
[[body]]
phase = "oil"
ellipse = { center = [0.5, 0.5], semi_axes = [0.3, 0.15], angle = 30.0 }
velocity = [0.0, 0.1]
[[body]]
phase = "oil"
polygon = [[1.2, 0.2], [1.8, 0.2], [1.5, 0.7]]
[[body]]
phase = "oil"
droplets = { region = { min = [1.0, 0.75], max = [2.0, 1.0] }, mean_diameter = 0.06, spread = 0.2, volume_fraction = 0.2, min_gap = 0.02, seed = 3 }
[eos]
sound_speed = 10.0
[numerics]
dx = 0.01
h_over_dx = 1.4
kernel = "wendland_c2"
cfl = 0.25
end_time = 0.01
output_interval = 0.01
"#;

/// Ellipses, polygons and generated droplets fill the lattice points inside them, and a
/// body's velocity is its particles' initial velocity.
#[test]
fn bodies_take_every_shape_and_an_initial_velocity() {
    let scene = Scene::parse(SHAPES, "shapes.toml", &[]).unwrap();
    let sim = Simulation::new(scene).unwrap();
    let p = sim.solver().particles();
    let oil = sim.phase_index("oil").unwrap();
    let dx2 = 0.01 * 0.01;
    let area = |pred: &dyn Fn(f64, f64) -> bool| {
        (0..p.n_fluid)
            .filter(|&i| p.phase[i] == oil && pred(p.pos[i].x as f64, p.pos[i].y as f64))
            .count() as f64
            * dx2
    };
    // Ellipse π a b = 0.1414; triangle 0.15; droplets 20 % of 0.25 = 0.05 (each within the
    // lattice's resolution of its outline).
    let ellipse = area(&|x, _| x < 1.0);
    let triangle = area(&|x, y| x >= 1.0 && y < 0.75);
    let droplets = area(&|x, y| x >= 1.0 && y >= 0.75);
    assert!((ellipse / 0.14137 - 1.0).abs() < 0.03, "ellipse {ellipse}");
    assert!((triangle / 0.15 - 1.0).abs() < 0.03, "triangle {triangle}");
    assert!((droplets / 0.05 - 1.0).abs() < 0.15, "droplets {droplets}");
    for i in 0..p.n_fluid {
        let moving = p.phase[i] == oil && (p.pos[i].x as f64) < 1.0;
        let expect = if moving { 0.1 } else { 0.0 };
        assert_eq!(p.vel[i].y as f64, expect, "particle at {}", p.pos[i]);
    }
}

/// Bad shapes and a generator that cannot place its droplets name their keys.
#[test]
fn bad_shapes_name_their_keys() {
    let fail = |from: &str, to: &str| {
        let text = SHAPES.replace(from, to);
        assert_ne!(text, SHAPES, "{from}");
        Scene::parse(&text, "shapes.toml", &[])
            .and_then(|s| s.build().map(|_| ()))
            .unwrap_err()
            .to_string()
    };
    let e = fail("semi_axes = [0.3, 0.15]", "semi_axes = [0.3, 0.0]");
    assert!(e.contains("body.1.ellipse.semi_axes"), "{e}");
    let e = fail(
        "[[1.2, 0.2], [1.8, 0.2], [1.5, 0.7]]",
        "[[1.2, 0.2], [1.8, 0.2]]",
    );
    assert!(
        e.contains("body.2.polygon") && e.contains("3 finite points"),
        "{e}"
    );
    let e = fail(
        "velocity = [0.0, 0.1]",
        "velocity = [0.0, 0.1]\ncircle = { center = [0.5, 0.5], radius = 0.1 }",
    );
    assert!(e.contains("body.1") && e.contains("exactly one of"), "{e}");
    let e = fail(
        "volume_fraction = 0.2, min_gap = 0.02",
        "volume_fraction = 0.55, min_gap = 0.05",
    );
    assert!(
        e.contains("body.3.droplets") && e.contains("cannot place"),
        "{e}"
    );
    let e = fail("spread = 0.2", "spread = -0.2");
    assert!(e.contains("body.3.droplets.spread"), "{e}");
}

/// `[bodies] phases` chooses which phases make the bubbles and droplets: the lens scene
/// names only its lens, where the default (all but the most numerous phase) also takes one
/// of the two layers. A name that is no phase, or twice, or none is refused by its key.
#[test]
fn bodies_follow_the_phases_the_scene_names() {
    let text = std::fs::read_to_string("config/scenes/lens.toml").unwrap();
    let without = text.replace("[bodies]\nphases = [\"lens\"]\n", "");
    assert_ne!(without, text, "lens.toml names its body phases");
    let coarse = ["numerics.dx=0.0375".to_string()];
    let named = Simulation::new(Scene::parse(&text, "lens.toml", &coarse).unwrap()).unwrap();
    let lens = named.phase_index("lens").unwrap();
    assert_eq!(named.body_phases(), [lens]);
    let bodies = named.bodies();
    assert_eq!(bodies.len(), 1);
    assert_eq!(bodies[0].phase, lens);
    let default = Simulation::new(Scene::parse(&without, "lens.toml", &coarse).unwrap()).unwrap();
    assert_eq!(default.body_phases().len(), 2);
    for (phases, key) in [
        ("[\"lens\", \"oil\"]", "bodies.phases.1"),
        ("[\"lens\", \"lens\"]", "bodies.phases.1"),
        ("[]", "bodies.phases"),
    ] {
        let bad = text.replace("phases = [\"lens\"]", &format!("phases = {phases}"));
        let e = Scene::parse(&bad, "lens.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{phases}: {e}");
    }
}

/// The random bubble set's coarse variant (paper 5.2.2) at its own resolution for 300 steps:
/// its ten seeded bubbles all present, the density error small, no particle lost through the
/// wall layers or the periodic sides (a step fails on its own for one that leaves).
#[test]
fn the_coarse_bubble_set_runs_its_first_steps() {
    let mut sim = Simulation::new(load("bubble_set_coarse", &[]).unwrap()).unwrap();
    // Bodies with particles of their own: the ghosts beyond a periodic side also make a
    // contour (at x = -0.8 mm, of a bubble by the right side), which comes and goes with the
    // width of the ghost band.
    let bubbles = |sim: &Simulation| {
        let gas = sim.phase_index("gas").unwrap();
        sim.bodies()
            .iter()
            .filter(|b| b.phase == gas && !b.particles.is_empty())
            .count()
    };
    let start = bubbles(&sim);
    assert!(start >= 10, "{start} gas bodies at the start");
    let until = predictor_corrector_steps(&sim, 300);
    sim.advance_to(until).unwrap();
    assert_eq!(bubbles(&sim), start);
    let d = sim.diagnostics();
    assert!(d.max_density_error < 0.05, "{}", d.max_density_error);
}

/// The CI variant of the separator (config/scenes/separator_small.toml, 2080 particles) to
/// t = 0.05 (1000 predictor–corrector steps) with its feed, valve and outlets on: the metrics read a water layer under an
/// oil layer, feed coming in and water going out. Not in `SHIPPED`: coarsened, its 6 mm
/// feed droplets would be below three particle spacings.
#[test]
fn the_small_separator_runs_its_first_steps_with_its_metrics() {
    let mut sim = Simulation::new(load("separator_small", &[]).unwrap()).unwrap();
    sim.advance_to(0.05).unwrap();
    let (m, _) = bubbly::cosim::convert::separator_metrics(&sim, &sim.bodies(), "map", None);
    eprintln!(
        "t = {:.4}: water level {:.2} mm, liquid level {:.2} mm, feed {:?}, valve {:?} kg/m",
        sim.time(),
        m.water_level * 1e3,
        m.liquid_level * 1e3,
        m.inlets[0].mass,
        m.outlets[2].mass
    );
    // Started at 20 and 34 mm.
    assert!((m.water_level - 0.02).abs() < 0.003, "{}", m.water_level);
    assert!((m.liquid_level - 0.034).abs() < 0.003, "{}", m.liquid_level);
    let water = sim.phase_index("water").unwrap() as usize;
    let (feed, valve) = (&m.inlets[0], &m.outlets[2]);
    assert_eq!((feed.name.as_str(), valve.name.as_str()), ("feed", "water"));
    assert!(feed.mass[water] > 0.0 && valve.mass[water] > 0.0);
    let d = sim.diagnostics();
    assert!(d.max_density_error < 0.1, "{}", d.max_density_error);
}

/// Regression: a missing scene or node file printed its cause twice ("No such file or
/// directory (os error 2): No such file or directory (os error 2)"), once in the message and
/// once as the error's source in the command line's chain.
#[test]
fn an_unreadable_file_names_its_cause_once() {
    let scene = Scene::load("config/scenes/no_such_scene.toml".as_ref(), &[]).unwrap_err();
    let node = bubbly::contract::NodeConfig::load("config/no_such_node.toml".as_ref()).unwrap_err();
    let chain = |e: anyhow::Error| format!("{e:#}");
    for message in [chain(scene.into()), chain(node.into())] {
        assert!(message.contains("no_such_"), "{message}");
        assert_eq!(message.matches("os error").count(), 1, "{message}");
    }
}

/// The command-line definitions of the binary, to parse the commands the docs show.
#[path = "../src/cli.rs"]
#[allow(dead_code)]
mod cli;

/// The Markdown files a user reads: the README, docs/ and the examples' guide.
fn user_docs() -> Vec<std::path::PathBuf> {
    let mut files = vec!["README.md".into(), "examples/README.md".into()];
    let mut docs: Vec<_> = std::fs::read_dir("docs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// A fenced block: its info string (language), the line its body starts on, its body.
struct Block {
    language: String,
    line: usize,
    body: String,
}

fn fenced_blocks(text: &str) -> Vec<Block> {
    let mut blocks = Vec::new();
    let mut open: Option<Block> = None;
    for (k, line) in text.lines().enumerate() {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(info)) => {
                open = Some(Block {
                    language: info.trim().to_string(),
                    line: k + 2,
                    body: String::new(),
                })
            }
            (Some(_), Some("")) => blocks.push(open.take().unwrap()),
            (Some(b), _) => {
                b.body.push_str(line);
                b.body.push('\n');
            }
            (None, None) => {}
        }
    }
    assert!(open.is_none(), "a fenced block is not closed");
    blocks
}

/// Words of a command line, with '…' and "…" quoting, and without its `#` comment.
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let (mut word, mut quote, mut started) = (String::new(), None, false);
    for c in line.chars() {
        match (quote, c) {
            (None, '#') if !started => break,
            (None, '\'' | '"') => (quote, started) = (Some(c), true),
            (Some(q), c) if c == q => quote = None,
            (None, c) if c.is_whitespace() => {
                if started {
                    words.push(std::mem::take(&mut word));
                }
                started = false;
            }
            (_, c) => {
                word.push(c);
                started = true;
            }
        }
    }
    if started {
        words.push(word);
    }
    words
}

/// Checks one command of a `sh` block: a `bubbly` command (or `cargo run --release --` one)
/// parses with the binary's own definitions, names files that exist and scenes that load
/// with its `--preset` and `--set`s, and a case `validate` knows; an example exists; `cargo test` and
/// `bash .ci/run` stand as they are.
fn check_command(words: &[String]) -> Result<(), String> {
    let words: Vec<&str> = words.iter().map(String::as_str).collect();
    let args = match words.as_slice() {
        ["bubbly", rest @ ..] => rest.to_vec(),
        ["cargo", "run", "--release", "--", rest @ ..] => rest.to_vec(),
        ["cargo", "run", "--release", "--example", name, ..] => {
            let file = format!("examples/{name}.rs");
            return std::path::Path::new(&file)
                .exists()
                .then_some(())
                .ok_or(format!("no {file}"));
        }
        ["cargo", "test", ..] | ["bash", ".ci/run"] => return Ok(()),
        _ => return Err("not a bubbly, cargo or .ci/run command".into()),
    };
    use clap::Parser;
    let parsed = cli::Cli::try_parse_from(std::iter::once("bubbly").chain(args.iter().copied()))
        .map_err(|e| e.to_string())?;
    for file in args.iter().filter(|a| a.ends_with(".toml")) {
        if !std::path::Path::new(file).exists() {
            return Err(format!("no {file}"));
        }
    }
    let scene = |path: &std::path::Path, preset: Option<&str>, sets: &[String]| {
        let sets =
            bubbly::scene::preset::with_overrides(preset, sets).map_err(|e| e.to_string())?;
        Scene::load(path, &sets)
            .map(drop)
            .map_err(|e| e.to_string())
    };
    match parsed.command {
        cli::Command::Run(run) => scene(&run.scene, run.preset.as_deref(), &run.overrides),
        cli::Command::Validate { case, .. } => bubbly::cases::CASES
            .contains(&case.as_str())
            .then_some(())
            .ok_or(format!("no case {case}")),
        cli::Command::Bench(bench) => match bench.scene {
            Some(path) => scene(&path, bench.preset.as_deref(), &bench.overrides),
            None => Ok(()),
        },
        _ => Ok(()),
    }
}

/// Every fenced block a user reads says what it is, and each is checked: a scene (whole, or
/// a shipped file as it stands without its comments, or a fragment added to one) parses; a
/// command runs as far as its arguments go ([`check_command`]); Rust compiles as a doc test
/// (src/lib.rs includes the files that have it). The README's block said to be hysing1.toml
/// held a `[heater]` table the file does not have.
#[test]
fn every_code_block_in_the_docs_is_checked() {
    let lib = std::fs::read_to_string("src/lib.rs").unwrap();
    let mut checked = 0;
    for file in user_docs() {
        let text = std::fs::read_to_string(&file).unwrap();
        for block in fenced_blocks(&text) {
            let at = format!("{}:{}", file.display(), block.line);
            let first = block.body.lines().next().unwrap_or("");
            match block.language.as_str() {
                "toml" => {
                    let shipped = |prefix: &str| {
                        first
                            .strip_prefix(prefix)
                            .map(|f| std::fs::read_to_string(f.trim()).unwrap())
                    };
                    let whole = if let Some(file_text) = shipped("# added to ") {
                        format!("{file_text}\n{}", block.body)
                    } else {
                        if let Some(file_text) = shipped("# ") {
                            let table = |t: &str| t.parse::<toml::Table>().unwrap();
                            assert_eq!(
                                table(&block.body),
                                table(&file_text),
                                "{at}: not {first} as it stands"
                            );
                        }
                        block.body.clone()
                    };
                    if let Err(e) = Scene::parse(&whole, &at, &[]) {
                        panic!("{at}: {e}");
                    }
                }
                "sh" => {
                    for line in block.body.lines() {
                        let words = shell_words(line);
                        if !words.is_empty() {
                            check_command(&words).unwrap_or_else(|e| panic!("{at}: {line}: {e}"));
                        }
                    }
                }
                "rust" | "rust,no_run" => {
                    let name = file.file_name().unwrap().to_str().unwrap();
                    assert!(
                        file.to_str() == Some("README.md")
                            && lib.contains("include_str!(\"../README.md\")"),
                        "{at}: a Rust block in {name}, which src/lib.rs does not compile as a doc test"
                    );
                }
                "text" => continue,
                other => panic!("{at}: a block of {other:?}: say sh, toml, rust or text"),
            }
            checked += 1;
        }
    }
    assert!(checked >= 10, "only {checked} blocks");
}

/// docs/scenes.md documents every key of every table of the scene schema, and no key that
/// is not in it: each table's keys are read from the schema itself (the error of an
/// unknown key lists the table's fields).
#[test]
fn docs_scenes_documents_exactly_the_schema() {
    let text = std::fs::read_to_string("docs/scenes.md").unwrap();
    let base = "config/scenes/separator_small.toml";
    // The tables of the schema as the docs name them, and the path that reaches each in the
    // base scene.
    let path_of = |label: &str| -> String {
        match label.trim_matches(['[', ']']) {
            "body" | "wall" => format!("{}.0", label.trim_matches(['[', ']'])),
            label => label
                .replace("phase.NAME", "phase.oil")
                .replace("inlet.NAME", "inlet.feed")
                .replace("outlet.NAME", "outlet.oil")
                .replace("heater.NAME", "heater.probe"),
        }
    };
    let mut documented: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> =
        Default::default();
    let mut current: Option<String> = None;
    for line in text.lines() {
        if let Some(heading) = line.strip_prefix("### ") {
            current = match heading.split('`').nth(1) {
                Some(label) if label.starts_with('[') => Some(label.to_string()),
                _ if heading == "Top level" => Some(String::new()),
                _ => None,
            };
        } else if line.starts_with("`[") {
            current = line.split('`').nth(1).map(String::from);
        } else if let (Some(label), Some(cell)) = (&current, line.strip_prefix("| `")) {
            let keys = cell.split(" |").next().unwrap();
            let entry = documented.entry(label.clone()).or_default();
            entry.extend(
                keys.split(',')
                    .map(|k| k.trim().trim_matches('`').to_string()),
            );
        }
    }
    // A table is a key of the one it sits in (`[phase.NAME.melting]` of `[phase.NAME]`), or
    // of the top level.
    let labels: Vec<String> = documented
        .keys()
        .filter(|l| !l.is_empty())
        .cloned()
        .collect();
    for label in labels {
        let inner = label.trim_matches(['[', ']']);
        let (parent, key) = match inner.rsplit_once('.') {
            Some((parent, key)) if documented.contains_key(&format!("[{parent}]")) => {
                (format!("[{parent}]"), key)
            }
            _ => (String::new(), inner.split('.').next().unwrap()),
        };
        documented
            .entry(parent)
            .or_default()
            .insert(key.to_string());
    }
    assert!(documented.len() > 20, "{:?}", documented.keys());
    for (label, keys) in &documented {
        let key = match path_of(label) {
            path if path.is_empty() => "__probe__".to_string(),
            path => format!("{path}.__probe__"),
        };
        let e = Scene::load(base.as_ref(), &[format!("{key}=1")])
            .unwrap_err()
            .to_string();
        // "expected one of `a`, `b`", "expected `a` or `b`", or "expected `a`".
        let fields = e
            .split("expected one of ")
            .nth(1)
            .or_else(|| e.split("expected ").nth(1))
            .unwrap_or_else(|| panic!("{label}: {e}"));
        let schema: std::collections::BTreeSet<String> = fields
            .replace("` or `", "`, `")
            .split(", ")
            .map(|f| f.trim().trim_matches('`').to_string())
            .collect();
        assert_eq!(keys, &schema, "docs/scenes.md `{label}` against the schema");
    }
}
