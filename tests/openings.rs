//! Inlets and outlets: the channel scene develops plane Poiseuille flow with a steady
//! particle count, mass is accounted for to round-off, and runs with a changing count stay
//! thread-independent and resumable.

// `as f64` casts keep the file building with the f32 `Real`.
#![allow(clippy::unnecessary_cast)]

use bubbly::checkpoint::Checkpoint;
use bubbly::sph::fields::ParticleKind;
use bubbly::{Scene, Simulation};

fn channel_scene(overrides: &[&str]) -> Scene {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load("config/scenes/channel.toml".as_ref(), &overrides).unwrap()
}

fn channel(overrides: &[&str]) -> Simulation {
    Simulation::new(channel_scene(overrides)).unwrap()
}

/// The channel, half as long, fed at 0.02 m/s with water and 20 % oil droplets of 1 mm (no
/// surface tension: the droplets are marked regions of the stream), coarser, so that the
/// stream is well in and the outlet busy within a few hundred steps. At twice the speed
/// the gradient needs a positive pressure (P_b 5 Pa, the outlet at P_b): with P < 0 a
/// particle beside the no-slip wall is drawn to its own mirror image and leaves through it.
const MIXTURE: [&str; 16] = [
    "eos.background_pressure=5.0",
    "eos.background_in=\"momentum\"",
    "outlet.drain.pressure=5.0",
    "domain.max=[0.02, 0.01]",
    "body.0.rectangle.max=[0.02, 0.01]",
    "phase.oil.density=800.0",
    "phase.oil.viscosity=0.02",
    "inlet.feed.phases.water=\"water\"",
    "inlet.feed.phases.oil=\"oil\"",
    "inlet.feed.fractions.water=0.8",
    "inlet.feed.fractions.oil=0.2",
    "inlet.feed.droplet_diameter=0.001",
    "inlet.feed.velocity=0.02",
    "inlet.feed.max_velocity=0.035",
    "body.0.velocity=[0.02, 0.0]",
    "numerics.dx=0.00025",
];

/// Each real particle's id, kind, phase, position and velocity bits, in index order.
fn state(sim: &Simulation) -> Vec<(u32, u8, u8, [u64; 4])> {
    let p = sim.solver().particles();
    (0..p.n_real())
        .map(|i| {
            let (x, v) = (p.pos[i], p.vel[i]);
            let bits = [x.x, x.y, v.x, v.y].map(|c| (c as f64).to_bits());
            (p.id[i], p.kind[i] as u8, p.phase[i], bits)
        })
        .collect()
}

/// Fluid mass held, and the mass created and removed so far (kg per metre of depth).
fn balance(sim: &Simulation) -> (f64, f64, f64) {
    let openings = sim.solver().openings().expect("the channel has openings");
    let held = sim.diagnostics().total_mass;
    let sum = |v: Vec<f64>| v.iter().sum::<f64>();
    (held, sum(openings.mass_in()), sum(openings.mass_out()))
}

/// Mean x velocity of the fluid particles in the band `x0..x1`, in `bins` rows across the
/// channel, and the mean over all of them.
fn profile(sim: &Simulation, x0: f64, x1: f64, bins: usize) -> (Vec<f64>, f64) {
    let p = sim.solver().particles();
    let h = 0.01;
    let mut sum = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for i in 0..p.n_fluid {
        let x = p.pos[i];
        if p.kind[i] == ParticleKind::Fluid && (x0..x1).contains(&(x.x as f64)) {
            let k = ((x.y as f64 / h * bins as f64) as usize).min(bins - 1);
            sum[k] += p.vel[i].x as f64;
            count[k] += 1;
        }
    }
    let mean: Vec<f64> = sum.iter().zip(&count).map(|(s, &c)| s / c as f64).collect();
    let all = sum.iter().sum::<f64>() / count.iter().sum::<usize>() as f64;
    (mean, all)
}

/// An inlet with a start ramp lets in `ρ u W (t − ramp / 2)` by a time `t` past its ramp
/// (the share `(1 − cos(π t / ramp)) / 2` averages a half over the ramp), to within a
/// particle per column: 0.075 kg/m by t = 1 s with a ramp of 0.5 s, against 0.1 at once.
#[test]
fn an_inlet_with_a_start_ramp_lets_in_half_its_flow_over_the_ramp() {
    // The water starts at rest, as the inlet does (a plug already moving would pull away
    // from it).
    let mut sim = channel(&["inlet.feed.start_ramp=0.5", "body.0.velocity=[0.0, 0.0]"]);
    sim.advance_to(1.0).unwrap();
    let (_, mass_in, _) = balance(&sim);
    // Water at 1000 kg/m³, 0.01 m/s on the mean across the 10 mm channel; particles of
    // 2.5e-4 kg/m, 20 columns.
    let expected = 1000.0 * 0.01 * 0.01 * (1.0 - 0.25);
    eprintln!("mass in {mass_in:.5} kg/m, expected {expected:.5}");
    assert!(
        (mass_in - expected).abs() <= 20.0 * 2.5e-4,
        "mass in {mass_in} kg/m, expected {expected}"
    );
    // The command is the scene's, unscaled.
    assert_eq!(sim.controls().inlets["feed"].velocity, 0.01);
}

#[test]
fn the_channel_develops_poiseuille_flow_with_a_steady_count_and_exact_mass_balance() {
    let mut sim = channel(&[]);
    let (held0, _, _) = balance(&sim);
    sim.advance_to(1.0).unwrap();
    let n_mid = sim.particle_count();
    sim.advance_to(1.5).unwrap();
    let n_end = sim.particle_count();
    let (held, mass_in, mass_out) = balance(&sim);
    let (u, mean) = profile(&sim, 0.02, 0.03, 10);
    let u_in = 0.01;
    let worst = u
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let y = (k as f64 + 0.5) / 10.0;
            let exact = 6.0 * u_in * y * (1.0 - y);
            ((v - exact) / (1.5 * u_in)).abs()
        })
        .fold(0.0, f64::max);
    eprintln!(
        "count {n_mid} -> {n_end}, mean u {mean:.5}, worst profile error {worst:.4} of the peak, \
         held {held:.6e} held0 {held0:.6e} in {mass_in:.6e} out {mass_out:.6e}, \
         imbalance {:.3e}",
        held - held0 - (mass_in - mass_out)
    );
    eprintln!("profile {u:?}");
    assert!(
        (held - held0 - (mass_in - mass_out)).abs() <= 1e-9 * held,
        "mass in − out ≠ change of mass held"
    );
    assert!(mass_out > 0.0, "nothing left through the outlet");
    assert!(
        worst < 0.05,
        "profile off the parabola by {worst} of the peak"
    );
    assert!(((mean - u_in) / u_in).abs() < 0.03, "mean velocity {mean}");
    let drift = (n_end as f64 - n_mid as f64).abs() / n_mid as f64;
    assert!(drift < 0.01, "particle count {n_mid} -> {n_end}");
}

#[test]
fn an_unchanged_outlet_set_point_does_not_redo_the_evaluation() {
    // Regression: a pressure outlet's unused opening is NaN, and NaN != NaN made every step
    // evaluate the state once more (the predictor–corrector evaluates twice a step, the
    // default scheme once an advection step).
    for (scheme, per_step) in [("predictor_corrector", 2), ("dual_time", 1)] {
        let mut sim = channel(&[&format!("numerics.scheme={scheme}")]);
        for _ in 0..50 {
            sim.step().unwrap();
        }
        let c = sim.solver().counters();
        assert_eq!(c.evaluations, 1 + per_step * 50, "{scheme}");
    }
}

#[test]
fn openings_whose_zones_meet_or_leave_the_lattice_are_refused() {
    let error = |overrides: &[&str]| {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let scene = Scene::load("config/scenes/channel.toml".as_ref(), &overrides).unwrap();
        scene
            .build()
            .map(|_| ())
            .expect_err("should fail")
            .to_string()
    };
    // A bottom outlet reaching the left inlet's zone (2 × 2 mm deep) at the corner.
    let e = error(&[
        "outlet.drain.side=\"bottom\"",
        "outlet.drain.range=[0.003, 0.01]",
    ]);
    assert!(
        e.contains("outlet.drain.range") && e.contains("inlet.feed"),
        "{e}"
    );
    let e = error(&["outlet.drain.range=[0.0012, 0.0075]"]);
    assert!(
        e.contains("outlet.drain.range") && e.contains("lattice"),
        "{e}"
    );
    let e = error(&["numerics.jitter=0.1"]);
    assert!(e.contains("numerics.jitter"), "{e}");
    let e = error(&[
        "domain.max=[0.0055, 0.01]",
        "body.0.rectangle.max=[0.0055, 0.01]",
    ]);
    assert!(e.contains("must not meet"), "{e}");
}

/// An inlet faster than its phases' sound speeds allow (Mach 0.1), and droplets that do not
/// fit a Δx apart, are refused by key; the same droplets in an inflow command are rejected
/// with what the stream would deliver. The channel's sound speed is 0.4 m/s.
#[test]
fn inlets_that_cannot_carry_their_inflow_are_refused_by_key() {
    let error = |overrides: &[&str]| {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        match Scene::load("config/scenes/channel.toml".as_ref(), &overrides) {
            Ok(scene) => scene
                .build()
                .map(|_| ())
                .expect_err("should fail")
                .to_string(),
            Err(e) => e.to_string(),
        }
    };
    let e = error(&["inlet.feed.max_velocity=1.0"]);
    assert!(
        e.contains("inlet.feed.max_velocity") && e.contains("sound speed"),
        "{e}"
    );
    // The separator's feed (20 mm, 6 mm droplets a Δx of 2 mm apart) with 30 % oil and 10 %
    // gas: the oil fills the stream and leaves no room for the gas (measured: oil 0.277,
    // gas 0.000).
    let separator = |overrides: &[&str]| {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scene::load("config/scenes/separator.toml".as_ref(), &overrides)
    };
    let crowded = [
        "inlet.feed.fractions.oil=0.3",
        "inlet.feed.fractions.water=0.6",
    ];
    let e = separator(&crowded).expect_err("should fail").to_string();
    assert!(
        e.contains("inlet.feed.fractions") && e.contains("deliver only"),
        "{e}"
    );
    // The same as a command on the shipped separator, whose own feed fits.
    let scene = separator(&[]).unwrap();
    let command = |oil: f64| bubbly::Command::Inflow {
        inlet: "feed".into(),
        velocity: 0.2,
        fractions: bubbly::command::PhaseFractions {
            oil,
            water: 0.9 - oil,
            gas: 0.1,
        },
        droplet_diameter: 0.006,
    };
    let e = bubbly::Controls::check(&scene, &command(0.3)).expect_err("should fail");
    assert!(e.to_string().contains("deliver only"), "{e}");
    bubbly::Controls::check(&scene, &command(0.15)).unwrap();
}

/// Mass that left through the outlets per second between two times.
fn outflow(sim: &mut Simulation, from: f64, to: f64) -> f64 {
    sim.advance_to(from).unwrap();
    let (_, _, out0) = balance(sim);
    sim.advance_to(to).unwrap();
    let (_, _, out1) = balance(sim);
    (out1 - out0) / (to - from)
}

#[test]
fn a_step_in_inflow_raises_the_outflow_once_the_channel_has_answered() {
    let mut sim = channel(&[]);
    let before = outflow(&mut sim, 0.5, 1.0);
    sim.apply(bubbly::Command::Inflow {
        inlet: "feed".into(),
        velocity: 0.012,
        fractions: bubbly::command::PhaseFractions {
            oil: 0.0,
            water: 1.0,
            gas: 0.0,
        },
        droplet_diameter: 0.001,
    })
    .unwrap();
    let after = outflow(&mut sim, 1.5, 2.0);
    eprintln!("outflow {before:.5} -> {after:.5} kg/s/m");
    // ρ U H: 0.1 and 0.12 kg/s/m; the outflow counts whole particles (2.5e-4 kg/m each).
    assert!((before - 0.1).abs() < 0.005, "{before}");
    assert!((after - 0.12).abs() < 0.006, "{after}");
}

#[test]
fn a_valve_lets_out_its_opening_times_its_flow_rate() {
    // The drain as a valve for exactly the inflow (U H = 1e-4 m²/s): the outflow follows
    // the valve, not the inflow, when it is closed to 90 % (the water held then compresses
    // by about 1 % over the 0.4 s measured). A particle is 2.5e-4 kg/m: 0.4 s resolves the
    // rate to 6e-4 kg/s/m (over 0.2 s the parabolic valve's columns, which leave one by
    // one, read 0.095, four particles above the set 0.09).
    let text = std::fs::read_to_string("config/scenes/channel.toml").unwrap();
    let text = text.replace("pressure = 0.0", "max_flow_rate = 1e-4");
    let dir = std::env::temp_dir().join(format!("bubbly-valve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("channel_valve.toml");
    std::fs::write(&path, text).unwrap();
    let mut sim = Simulation::new(Scene::load(&path, &[]).unwrap()).unwrap();
    let open = outflow(&mut sim, 0.5, 1.0);
    sim.apply(bubbly::Command::Outlet {
        outlet: "drain".into(),
        mode: bubbly::command::OUTLET_OPENING,
        value: 0.9,
    })
    .unwrap();
    let closing = outflow(&mut sim, 1.05, 1.45);
    eprintln!("valve outflow {open:.5} -> {closing:.5} kg/s/m");
    assert!((open - 0.1).abs() < 0.005, "{open}");
    assert!((closing - 0.09).abs() < 0.0045, "{closing}");
}

#[test]
fn a_mixed_inflow_runs_the_same_on_one_and_two_threads_and_brings_its_fractions() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = channel(&MIXTURE);
            for _ in 0..1000 {
                sim.step().unwrap();
            }
            sim
        })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(
        state(&one),
        state(&two),
        "1 and 2 threads agree bit for bit"
    );
    let openings = one.solver().openings().unwrap();
    assert_eq!(openings.state(), two.solver().openings().unwrap().state());
    // The oil share of the mass created (oil particles are 0.8 as heavy).
    let oil = one.phase_index("oil").unwrap() as usize;
    let water = one.phase_index("water").unwrap() as usize;
    let mass_in = openings.mass_in();
    let volume_oil = mass_in[oil] / 800.0;
    let volume_water = mass_in[water] / 1000.0;
    let share = volume_oil / (volume_oil + volume_water);
    eprintln!(
        "oil volume share of the inflow {share:.3} over {} particles",
        openings.state().inlets[0].rows.iter().sum::<u64>()
    );
    // About ten droplets came in: the share is that of a small sample (the generator's own
    // accuracy is its unit test's).
    assert!((share - 0.2).abs() < 0.08, "oil share {share}");
}

/// An inflow command that changes the fractions and the droplet size changes what comes in
/// from the side: the metrics' delivered fractions are over the window since the change,
/// its oil share moves from the 20 % set before to near the 35 % set after, and every
/// droplet laid out after the change has the new size (those already coming in finish).
#[test]
fn a_commanded_change_of_fractions_and_droplet_size_changes_what_comes_in() {
    use bubbly::cosim::convert::separator_metrics;
    let mut sim = channel(&MIXTURE);
    for _ in 0..600 {
        sim.step().unwrap();
    }
    let feed = |sim: &Simulation| {
        let (m, _) = separator_metrics(sim, &sim.bodies(), "map", None);
        m.inlets[0].clone()
    };
    let before = feed(&sim);
    assert!((before.delivered_window - sim.time()).abs() < 1e-9);
    assert!(
        (before.delivered_oil_fraction - 0.2).abs() < 0.1,
        "{before:?}"
    );
    let changed_at = sim.time();
    let front = {
        let run = &sim.solver().openings().unwrap().state().inlets[0];
        run.rows.iter().copied().max().unwrap() as f64 * 0.00025
    };
    sim.apply(bubbly::Command::Inflow {
        inlet: "feed".into(),
        velocity: 0.02,
        fractions: bubbly::command::PhaseFractions {
            oil: 0.35,
            water: 0.65,
            gas: 0.0,
        },
        droplet_diameter: 0.0008,
    })
    .unwrap();
    for _ in 0..600 {
        sim.step().unwrap();
    }
    let after = feed(&sim);
    let window = sim.time() - changed_at;
    assert!(
        (after.delivered_window - window).abs() < 0.01 * window,
        "{} against {window}",
        after.delivered_window
    );
    eprintln!(
        "oil delivered {:.3} before the change, {:.3} after",
        before.delivered_oil_fraction, after.delivered_oil_fraction
    );
    assert!(
        (after.delivered_oil_fraction - 0.35).abs() < 0.07,
        "{after:?}"
    );
    let run = &sim.solver().openings().unwrap().state().inlets[0];
    let laid_after: Vec<f64> = run
        .droplets
        .iter()
        .filter(|d| d.q - d.radius >= front)
        .map(|d| d.radius)
        .collect();
    assert!(!laid_after.is_empty());
    assert!(laid_after.iter().all(|&r| r == 0.0004), "{laid_after:?}");
}

#[test]
fn a_run_with_inflow_and_outflow_resumes_bit_identically() {
    let mut straight = channel(&MIXTURE);
    for _ in 0..300 {
        straight.step().unwrap();
    }
    let dir = std::env::temp_dir().join(format!("bubbly-openings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("channel.ck");
    straight
        .checkpoint(toml::Value::Table(Default::default()))
        .write(&path)
        .unwrap();
    let checkpoint = Checkpoint::read(&path).unwrap();
    let mut resumed = Simulation::resume(channel_scene(&MIXTURE), &checkpoint, &path).unwrap();
    for _ in 0..300 {
        straight.step().unwrap();
        resumed.step().unwrap();
    }
    assert_eq!(state(&resumed), state(&straight));
    let (a, b) = (
        straight.solver().openings().unwrap(),
        resumed.solver().openings().unwrap(),
    );
    assert_eq!(a.state(), b.state());
    assert!(
        a.state().outlets[0].mass_out.iter().sum::<f64>() > 0.0,
        "the outlet let fluid out"
    );
}

/// The channel closed 6 mm past its end by a `[[wall]]` ("end"), its drain on that wall
/// (`drain` is the outlet's table).
fn channel_into_a_wall(drain: &str) -> String {
    let text = std::fs::read_to_string("config/scenes/channel.toml").unwrap();
    let domain = "[domain]\nmin = [0.0, 0.0]\nmax = [0.04, 0.01]";
    let outlet = "[outlet.drain]\nside = \"right\"\npressure = 0.0";
    assert!(text.contains(domain) && text.contains(outlet));
    let wall = "[[wall]]\nname = \"end\"\nrectangle = { min = [0.04, 0.0], max = [0.046, 0.01] }";
    text.replace(domain, "[domain]\nmin = [0.0, 0.0]\nmax = [0.046, 0.01]")
        .replace(outlet, &format!("{wall}\n\n[outlet.drain]\n{drain}"))
}

/// A valve on a wall's face lets out what a valve on a box side does (the test above):
/// its opening times its flow rate, here exactly the inflow, with mass accounted for to
/// round-off; the fluid that crosses the face leaves.
#[test]
fn a_valve_on_an_internal_walls_face_lets_out_its_flow_rate() {
    let text = channel_into_a_wall("wall = \"end\"\nside = \"left\"\nmax_flow_rate = 1e-4");
    let mut sim = Simulation::new(Scene::parse(&text, "channel", &[]).unwrap()).unwrap();
    let (held0, _, _) = balance(&sim);
    let rate = outflow(&mut sim, 0.5, 1.0);
    eprintln!("valve on the wall's face: {rate:.5} kg/s/m");
    assert!((rate - 0.1).abs() < 0.005, "{rate}");
    let (held, mass_in, mass_out) = balance(&sim);
    assert!(mass_out > 0.09, "{mass_out}");
    let imbalance = (held - held0) - (mass_in - mass_out);
    assert!(imbalance.abs() < 1e-12, "{imbalance}");
    // Nothing went on into the wall.
    let p = sim.solver().particles();
    let deepest = (0..p.n_fluid)
        .map(|i| p.pos[i].x as f64)
        .fold(0.0, f64::max);
    assert!(deepest < 0.04, "a particle at x = {deepest}");
}

/// An outlet on a wall that does not exist, off the wall's face, or whose zone would
/// leave the box, is refused by key.
#[test]
fn an_outlet_on_a_wall_that_does_not_exist_is_refused_by_key() {
    let error = |drain: &str| {
        let text = channel_into_a_wall(drain);
        match Scene::parse(&text, "channel", &[]).and_then(|s| s.build().map(|_| ())) {
            Ok(()) => panic!("{drain}: should fail"),
            Err(e) => e.to_string(),
        }
    };
    let e = error("wall = \"lid\"\nside = \"left\"\npressure = 0.0");
    assert!(e.contains("outlet.drain.wall") && e.contains("end"), "{e}");
    let e = error("wall = \"end\"\nside = \"left\"\nrange = [0.005, 0.012]\npressure = 0.0");
    assert!(
        e.contains("outlet.drain.range") && e.contains("face"),
        "{e}"
    );
    // The wall's right face is the box's right side: its zone would leave the box.
    let e = error("wall = \"end\"\nside = \"right\"\npressure = 0.0");
    assert!(
        e.contains("outlet.drain.side") && e.contains("inside the domain"),
        "{e}"
    );
}

/// A pressure outlet on the right side of a water column at rest holds its set point at the
/// middle of its segment and the hydrostatic head above and below it, so that the column
/// beside it is not drawn out at the bottom and pushed in at the top.
#[test]
fn a_pressure_outlet_on_a_vertical_side_holds_the_hydrostatic_head() {
    let text = r#"
name = "column"
[domain]
min = [0.0, 0.0]
max = [0.01, 0.02]
[boundary]
left = "no_slip"
right = "no_slip"
bottom = "no_slip"
top = "no_slip"
[phase.water]
density = 1000.0
viscosity = 0.001
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.01, 0.02] }
[outlet.side]
side = "right"
pressure = 100.0
[gravity]
acceleration = [0.0, -9.81]
[eos]
background_pressure = 100.0
[characteristic]
velocity = 0.01
length = 0.02
[numerics]
dx = 0.0005
h_over_dx = 1.4
kernel = "gaussian"
end_time = 1.0
output_interval = 0.1
"#;
    let sim = Simulation::new(Scene::parse(text, "column", &[]).unwrap()).unwrap();
    let p = sim.solver().particles();
    let buffers: Vec<usize> = (0..p.n_fluid)
        .filter(|&i| p.kind[i] == ParticleKind::Buffer)
        .collect();
    assert_eq!(buffers.len(), 5 * 40);
    for &i in &buffers {
        let y = p.pos[i].y as f64;
        let expected = 100.0 + p.density(i) as f64 * 9.81 * (0.01 - y);
        let got = p.pressure[i] as f64;
        assert!(
            (got - expected).abs() < 1e-3,
            "at y = {y}: {got} against {expected}"
        );
    }
    // The closed column starts compressed hydrostatically about its middle, at P_b there:
    // the fluid's own pressure runs on into the buffer within a few per cent of the head.
    let [fluid_bottom, buffer_bottom] = [ParticleKind::Fluid, ParticleKind::Buffer].map(|kind| {
        let v: Vec<f64> = (0..p.n_fluid)
            .filter(|&i| p.kind[i] == kind && (p.pos[i].y as f64) < 0.001)
            .filter(|&i| (p.pos[i].x as f64 - 0.0075).abs() < 0.0011)
            .map(|i| p.pressure[i] as f64)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    });
    assert!(
        (fluid_bottom - buffer_bottom).abs() < 0.03 * (buffer_bottom - 100.0),
        "bottom row: fluid {fluid_bottom}, buffer {buffer_bottom}"
    );
}

/// Gas at 40 kg/m³ (a separator's) in a 60 × 40 mm box, Δx 2 mm, under `P_b` = 1000 Pa in
/// the gradient; `body` (more phases and bodies) and `openings` are added to the scene.
fn gas_box(body: &str, openings: &str, end: f64) -> Simulation {
    let text = format!(
        r#"
name = "gas_box"
[domain]
min = [0.0, 0.0]
max = [0.06, 0.04]
[boundary]
left = "no_slip"
right = "no_slip"
bottom = "no_slip"
top = "no_slip"
[phase.gas]
density = 40.0
viscosity = 0.0005
eos_exponent = 1.4
[[body]]
phase = "gas"
rectangle = {{ min = [0.0, 0.0], max = [0.06, 0.04] }}
{body}
{openings}
[characteristic]
velocity = 0.3
length = 0.04
[eos]
background_pressure = 1000.0
background_in = "momentum"
[numerics]
dx = 0.002
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = {end}
output_interval = 0.005
"#
    );
    Simulation::new(Scene::parse(&text, "gas_box", &[]).unwrap()).unwrap()
}

/// The largest fluid speed at every 5 ms up to `end`.
fn largest_speed_to(sim: &mut Simulation, end: f64) -> f64 {
    let mut largest: f64 = 0.0;
    let mut t = 0.0;
    while t < end - 1e-9 {
        t += 0.005;
        sim.advance_to(t).unwrap();
        largest = largest.max(sim.diagnostics().max_speed);
    }
    largest
}

/// Gas at rest over water, under a pressure outlet at the gas's own pressure, lets nothing
/// out. An outlet that let out whatever moved its way pumped the acoustic noise out (its
/// backflow is held at rest): measured on this box, 13 particles had left by t = 0.3 s,
/// the fastest gas moved at 1.9 m/s and the run stopped at 0.33 s. Now its buffer also
/// answers the pressure, `(P − P_held) / (ρ c)`, and the box stays still (0.023 m/s).
#[test]
fn a_pressure_outlet_lets_nothing_out_of_gas_at_its_pressure() {
    let mut sim = gas_box(
        r#"[phase.water]
density = 1000.0
viscosity = 0.005
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.06, 0.01] }
[gravity]
hydrostatic_ghosts = true
acceleration = [0.0, -9.81]"#,
        r#"[outlet.vent]
side = "top"
range = [0.022, 0.038]
pressure = 1000.0"#,
        0.4,
    );
    let largest = largest_speed_to(&mut sim, 0.4);
    let (_, _, out) = balance(&sim);
    eprintln!("fastest {largest:.4} m/s, {out:.3e} kg/m out");
    assert!(largest < 0.05, "fastest particle {largest} m/s");
    // One gas particle weighs 1.6e-4 kg/m.
    assert!(out < 1e-4, "{out} kg/m left");
}

/// Gas blown into gas at 0.2 m/s: the gas beside the inlet's ends is not drawn into it.
/// With mirror ghosts across the inlet's segment, the gap between the buffer's back row and
/// its image opened and closed with each Δx of inflow, and the background pressure pushed
/// the gas beside it in: 1.2 m/s at t = 0.01 s, measured on this box. The ghosts now
/// continue the zone's rows beyond the side (0.28 m/s to 0.015 s).
#[test]
fn the_gas_beside_an_inlet_is_not_drawn_into_it() {
    let mut sim = gas_box(
        "",
        r#"[inlet.feed]
side = "left"
range = [0.012, 0.028]
velocity = 0.2
max_velocity = 0.22
phases = { gas = "gas" }
fractions = { oil = 0.0, water = 0.0, gas = 1.0 }
[outlet.vent]
side = "right"
range = [0.012, 0.028]
pressure = 1000.0"#,
        0.015,
    );
    let largest = largest_speed_to(&mut sim, 0.015);
    eprintln!("fastest {largest:.4} m/s");
    assert!(largest < 0.4, "fastest particle {largest} m/s");
}
