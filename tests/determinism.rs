//! The same scene gives bit-identical particle states after N steps with 1 and 2 threads.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::{Scene, Simulation};

fn run_with_threads(threads: usize, steps: usize) -> Vec<(u32, [u64; 4])> {
    run_with(threads, steps, "f64")
}

fn run_with(threads: usize, steps: usize, pair_factors: &str) -> Vec<(u32, [u64; 4])> {
    run_with_options(
        threads,
        steps,
        &[format!("numerics.pair_factors={pair_factors}")],
    )
}

fn run_with_options(threads: usize, steps: usize, options: &[String]) -> Vec<(u32, [u64; 4])> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        // Coarse square droplet with jitter: walls, surface tension, repulsion and shifting
        // all active, reordering every 10 steps.
        let scene = Scene::load(
            "config/scenes/square_droplet.toml".as_ref(),
            &[
                "numerics.dx=0.04".into(),
                "numerics.jitter=0.2".into(),
                "numerics.seed=42".into(),
                "shifting.coefficient=0.01".into(),
            ]
            .into_iter()
            .chain(options.iter().cloned())
            .collect::<Vec<String>>(),
        )
        .unwrap();
        let mut sim = Simulation::new(scene).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        state(&sim)
    })
}

/// The particles' ids with the bits of their positions and velocities, in id order.
fn state(sim: &Simulation) -> Vec<(u32, [u64; 4])> {
    let p = sim.solver().particles();
    let mut rows: Vec<(u32, [u64; 4])> = (0..p.n_fluid)
        .map(|i| {
            let (x, v) = (p.pos[i], p.vel[i]);
            (p.id[i], [x.x, x.y, v.x, v.y].map(|c| c.to_bits() as u64))
        })
        .collect();
    rows.sort();
    rows
}

#[test]
fn one_and_two_threads_give_bit_identical_states() {
    let one = run_with_threads(1, 60);
    let two = run_with_threads(2, 60);
    assert_eq!(one.len(), two.len());
    let differing = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing,
        0,
        "{differing} of {} particles differ",
        one.len()
    );
    // And the run did move particles (the check is not vacuous).
    let again_zero = run_with_threads(1, 0);
    assert_ne!(one, again_zero);
}

/// The predictor–corrector: the same bits at 1 and 2 threads too (the default scheme,
/// above, rebuilds lists mid-step when particles outrun the skin and reorders at its
/// advection steps; this one at its steps).
#[test]
fn the_predictor_corrector_keeps_threads_bit_identical() {
    let pc = ["numerics.scheme=predictor_corrector".to_string()];
    let one = run_with_options(1, 30, &pc);
    assert_eq!(one, run_with_options(2, 30, &pc));
    assert_ne!(
        one,
        run_with_threads(1, 30),
        "the predictor-corrector run took the other scheme"
    );
}

/// The pair factors stored in f32: still the same bits at 1 and 2 threads, and the state
/// within round-off of the f64 run (every sum is in f64; only the stored factors are rounded).
#[test]
fn f32_pair_factors_keep_threads_bit_identical_and_stay_near_f64() {
    let one = run_with(1, 60, "f32");
    assert_eq!(one, run_with(2, 60, "f32"));
    let double = run_with(1, 60, "f64");
    assert_ne!(one, double, "the f32 run took the f64 path");
    let value = |bits: u64| f64::from_bits(bits);
    let (mut dx, mut dv) = (0.0f64, 0.0f64);
    for ((id_a, a), (id_b, b)) in one.iter().zip(&double) {
        assert_eq!(id_a, id_b);
        for k in 0..2 {
            dx = dx.max((value(a[k]) - value(b[k])).abs());
            dv = dv.max((value(a[k + 2]) - value(b[k + 2])).abs());
        }
    }
    // Stated bounds, ten times what was measured (2.0e-10 and 6.1e-9 after 60 steps at
    // Δx = 0.04): 2e-9 in position, 1e-7 in velocity.
    assert!(
        dx < 2e-9 && dv < 1e-7,
        "f32 factors moved positions by {dx:e}, velocities by {dv:e}"
    );
}

/// FNV-1a over the particles' ids, positions and velocities in id order.
fn state_hash(sim: &Simulation) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for (id, bits) in state(sim) {
        for byte in bits
            .iter()
            .flat_map(|b| b.to_le_bytes())
            .chain(id.to_le_bytes())
        {
            hash = (hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    hash
}

/// The coarse square droplet with Wendland C2 and γ = 7 for both phases, so that its step
/// is IEEE arithmetic and `powi` only (no libm function whose last bit could differ between
/// machines), run to t = 0.05 under `scheme`.
fn coarse_droplet_state(text: &str, scheme: &str) -> u64 {
    let overrides: Vec<String> = [
        &format!("numerics.scheme={scheme}"),
        "numerics.dx=0.04",
        "numerics.kernel=wendland_c2",
        "numerics.h_over_dx=1.6",
        "phase.gas.eos_exponent=7",
        "numerics.end_time=0.05",
    ]
    .map(String::from)
    .to_vec();
    let scene = Scene::parse(text, "square_droplet.toml", &overrides).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(0.05).unwrap();
    state_hash(&sim)
}

/// Three-phase surface tension keeps a two-phase scene's arithmetic: the coarse droplet's
/// state at t = 0.05 is the one recorded when the kernel was fitted to the lattice and
/// Wendland C2 at h = 1.6 Δx became the default (2026-12-23; before it 0x0c2b_6d46_bccd_242c
/// at h = 1.4 Δx from the mass as the rest density over the kernel's lattice number density,
/// 0x18ac_c485_90f3_dbfb from index-ordered lists and the inlined `exp`,
/// and 0xaf27_77cb_02f4_496a from 5641157, the version before the σ matrix), and naming the
/// one pair in `[surface_tension.pairs]` instead of `coefficient` changes no bit. That hash
/// is the predictor–corrector's; the default scheme's was recorded when its sub-steps went
/// to a CFL number of 0.5 with the transport displacement measured against the
/// predictor–corrector's stable step (2026-12-24; 0x8ec3_5859_ced1_0140 when it became the
/// default). A change meant to move two-phase results updates the recorded hash and says so
/// in its commit.
#[test]
fn two_phase_scenes_keep_their_bits() {
    const RECORDED: u64 = 0xbe66_acaf_c813_7068;
    const RECORDED_DUAL_TIME: u64 = 0x05cc_ed51_8586_414d;
    let text = std::fs::read_to_string("config/scenes/square_droplet.toml").unwrap();
    let coefficient = coarse_droplet_state(&text, "predictor_corrector");
    assert_eq!(coefficient, RECORDED, "state hash {coefficient:#018x}");
    let dual = coarse_droplet_state(&text, "dual_time");
    assert_eq!(dual, RECORDED_DUAL_TIME, "state hash {dual:#018x}");
    let sigma = "[surface_tension]\nmodel = \"csf\"\ncoefficient = 1.0";
    assert!(text.contains(sigma), "the scene's σ moved");
    let paired = text.replace(
        sigma,
        "[surface_tension]\nmodel = \"csf\"\npairs.gas.liquid = 1.0",
    );
    assert_eq!(
        coarse_droplet_state(&paired, "predictor_corrector"),
        coefficient
    );
}
