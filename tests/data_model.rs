//! The solver's data model: particles inserted and removed during a run (stable, never reused
//! ids; thread-independent; checkpointed), one consistent state after each step, targets in
//! the past refused, and set points that say when they move nothing.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::checkpoint::Checkpoint;
use bubbly::real::{Real, Vec2};

use bubbly::sph::fields::ParticleKind;
use bubbly::sph::particles::NewParticle;
use bubbly::{Command, Scene, SimError, Simulation};

/// Coarse square droplet with jitter and shifting: every module of the two-phase core.
fn scene() -> Scene {
    Scene::load(
        "config/scenes/square_droplet.toml".as_ref(),
        &[
            "numerics.dx=0.04".into(),
            "numerics.jitter=0.2".into(),
            "numerics.seed=3".into(),
            "shifting.coefficient=0.01".into(),
            // A removed particle leaves a hole its neighbours feel: this test is about the
            // bookkeeping, not about how gently a particle can be taken out.
            "numerics.max_density_error=0.5".into(),
        ],
    )
    .unwrap()
}

/// Every column of every real particle, as bits, sorted by id: the state as a user sees it.
fn state(sim: &Simulation) -> Vec<(u32, Vec<u64>)> {
    let p = sim.solver().particles();
    let n = p.n_fluid;
    let columns: Vec<(usize, Vec<u64>)> = p
        .columns()
        .map(|(_, c)| (c.bits().len() / c.len().max(1), c.bits()))
        .collect();
    let mut rows: Vec<(u32, Vec<u64>)> = (0..n)
        .map(|i| {
            let row = columns
                .iter()
                .flat_map(|(width, bits)| bits[i * width..(i + 1) * width].iter().copied())
                .collect();
            (p.id[i], row)
        })
        .collect();
    rows.sort();
    rows
}

/// Removes the particles of the given ids and puts new ones (new ids, at rest) where the
/// first two of them were, so that the flow barely notices.
fn replace(sim: &mut Simulation, ids: &[u32]) -> usize {
    let p = sim.solver().particles();
    let new: Vec<NewParticle> = ids[..2]
        .iter()
        .map(|&id| {
            let i = (0..p.n_fluid).find(|&i| p.id[i] == id).unwrap();
            NewParticle {
                kind: ParticleKind::Fluid,
                phase: p.phase[i],
                mass: p.mass[i],
                pos: p.pos[i],
                vel: Vec2::ZERO,
            }
        })
        .collect();
    let removed = sim.remove(ids);
    sim.insert(&new).unwrap();
    removed
}

/// 20 steps, then the three particles of lowest id leave and two come in, then 20 more.
fn run_with_changes(threads: usize) -> (Vec<(u32, Vec<u64>)>, u32) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(scene()).unwrap();
        for _ in 0..20 {
            sim.step().unwrap();
        }
        let before = sim.particle_count();
        assert_eq!(replace(&mut sim, &[40, 41, 2, 1_000_000]), 3);
        assert_eq!(sim.particle_count(), before - 3 + 2);
        for _ in 0..20 {
            sim.step().unwrap();
        }
        (state(&sim), sim.solver().particles().next_id)
    })
}

#[test]
fn inserted_and_removed_particles_keep_ids_unique_and_runs_thread_independent() {
    let (one, next_one) = run_with_changes(1);
    let (two, next_two) = run_with_changes(2);
    assert_eq!(one, two, "1 and 2 threads agree bit for bit");
    assert_eq!(next_one, next_two);
    let ids: Vec<u32> = one.iter().map(|(id, _)| *id).collect();
    assert!(
        !ids.contains(&40) && !ids.contains(&2),
        "removed ids are gone"
    );
    // The two newcomers got the next ids, past every id the scene made.
    let initial = Simulation::new(scene()).unwrap().particle_count() as u32;
    assert!(ids.contains(&initial) && ids.contains(&(initial + 1)));
    assert_eq!(next_one, initial + 2);
    let mut unique = ids.clone();
    unique.dedup();
    assert_eq!(unique.len(), ids.len());
}

/// `sim` saved to a checkpoint file called `name` and resumed from it.
fn saved_and_resumed(sim: &Simulation, name: &str) -> Simulation {
    let dir = std::env::temp_dir().join(format!("bubbly-data-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    sim.checkpoint(toml::Value::Table(Default::default()))
        .write(&path)
        .unwrap();
    Simulation::resume(scene(), &Checkpoint::read(&path).unwrap(), &path).unwrap()
}

#[test]
fn a_checkpoint_with_another_count_resumes_bit_identically() {
    let mut straight = Simulation::new(scene()).unwrap();
    for _ in 0..10 {
        straight.step().unwrap();
    }
    replace(&mut straight, &[5, 6, 7]);
    straight.step().unwrap();
    let saved = state(&straight);
    let mut resumed = saved_and_resumed(&straight, "changed.ck");
    assert_ne!(
        resumed.particle_count(),
        Simulation::new(scene()).unwrap().particle_count()
    );
    // The restored state, scratch fields included, is the saved one: pressures published
    // between steps are recomputed from the positions exactly.
    assert_eq!(state(&resumed), saved);
    for _ in 0..15 {
        straight.step().unwrap();
        resumed.step().unwrap();
    }
    assert_eq!(state(&resumed), state(&straight));
    assert_eq!(
        resumed.solver().particles().next_id,
        straight.solver().particles().next_id
    );
}

#[test]
fn the_state_after_a_step_is_the_state_of_its_positions() {
    // After a step, density and pressure are those of the new positions: a solver built on
    // those positions from scratch (a checkpoint restore recomputes every scratch field)
    // publishes the same numbers, bit for bit.
    let mut sim = Simulation::new(scene()).unwrap();
    for _ in 0..7 {
        sim.step().unwrap();
    }
    let fresh = saved_and_resumed(&sim, "state.ck");
    let (a, b) = (sim.solver().particles(), fresh.solver().particles());
    let n = a.n_real();
    assert_eq!(a.pressure[..n], b.pressure[..n]);
    assert_eq!(a.number_density[..n], b.number_density[..n]);
    assert_eq!(a.pos[..n], b.pos[..n]);
    // The run keeps the ghosts of its last list build (moved with their sources); the
    // restored one makes them afresh. Those within the support of the box are the ones any
    // particle can feel: the same ghosts, at the new positions, with the same state.
    let cfg = sim.solver().config();
    let (lo, hi, support) = (cfg.boundaries.lo, cfg.boundaries.hi, cfg.kernel.support());
    let felt = |p: &bubbly::sph::particles::Particles| {
        let mut ghosts: Vec<[u64; 4]> = (p.n_real()..p.len())
            .filter(|&g| {
                let x = p.pos[g];
                let outside = (lo - x).max(x - hi).max(Vec2::ZERO);
                outside.length() < support
            })
            .map(|g| {
                let (x, rho) = (p.pos[g], p.number_density[g]);
                [x.x, x.y, rho, p.pressure[g]].map(|v| (v as f64).to_bits())
            })
            .collect();
        ghosts.sort();
        ghosts
    };
    let (kept, made) = (felt(a), felt(b));
    assert!(!made.is_empty(), "the coarse droplet's walls have ghosts");
    assert!(
        kept == made,
        "{} ghosts felt in the run, {} after a restore",
        kept.len(),
        made.len()
    );
}

#[test]
fn a_target_in_the_past_is_refused_and_the_clock_stays() {
    let mut sim = Simulation::new(scene()).unwrap();
    sim.advance_to(0.002).unwrap();
    let now = sim.time();
    for bad in [0.001, Real::NAN as f64] {
        let e = sim.advance_to(bad).unwrap_err();
        assert!(matches!(e, SimError::TargetInPast { .. }), "{e}");
        let e = sim.step_toward(bad).unwrap_err();
        assert!(matches!(e, SimError::TargetInPast { .. }), "{e}");
    }
    assert_eq!(sim.time(), now);
    // Advancing to now is no step at all.
    let step = sim.solver().step_count();
    sim.advance_to(now).unwrap();
    assert_eq!(sim.solver().step_count(), step);
}

#[test]
fn each_step_reports_the_limit_that_bound_it() {
    let mut sim = Simulation::new(scene()).unwrap();
    let limits: Vec<&str> = sim
        .solver()
        .time_step_limits()
        .iter()
        .map(|l| l.name)
        .collect();
    // The default scheme's advection limit stands for the acoustic one.
    assert!(limits.contains(&"advection") && limits.contains(&"surface_tension"));
    assert!(!limits.contains(&"acoustic"), "{limits:?}");
    let report = sim.step().unwrap();
    assert!(limits.contains(&report.limited_by), "{}", report.limited_by);
    let (dt, name) = sim.solver().tightest_limit();
    let shortened = sim.step_toward(sim.time() + 0.5 * dt).unwrap();
    assert_eq!(shortened.limited_by, "target");
    assert!(name != "target");
    let counters = sim.solver().counters();
    assert_eq!(counters.steps, 2);
    assert!(counters.time(bubbly::sph::solver::Pass::Momentum) > std::time::Duration::ZERO);
}

#[test]
fn commands_for_what_a_scene_lacks_are_refused_and_an_inlet_acts() {
    let sim =
        Simulation::new(Scene::load("config/scenes/hysing1.toml".as_ref(), &[]).unwrap()).unwrap();
    let heat = Command::Heater {
        zone: "bottom_wall".into(),
        temperature: 320.0,
        ramp_rate: 0.0,
    };
    let e = sim.check(&heat).unwrap_err();
    assert_eq!(
        e,
        bubbly::CommandError::NoHeat {
            zone: "bottom_wall".into()
        }
    );
    let inflow = |inlet: &str| Command::Inflow {
        inlet: inlet.into(),
        velocity: 0.01,
        fractions: bubbly::command::PhaseFractions {
            oil: 0.0,
            water: 1.0,
            gas: 0.0,
        },
        droplet_diameter: 0.001,
    };
    // hysing1 has no inlet; the channel's inlet acts on what it is sent.
    let e = sim.check(&inflow("feed")).unwrap_err();
    assert!(e.to_string().contains("unknown inlet"), "{e}");
    let channel =
        Simulation::new(Scene::load("config/scenes/channel.toml".as_ref(), &[]).unwrap()).unwrap();
    channel.check(&inflow("feed")).unwrap();
    assert_eq!(channel.no_effect_reason(&inflow("feed")), None);
}
