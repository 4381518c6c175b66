//! The same scene gives bit-identical particle states after N steps with 1 and 2 threads.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::{Scene, Simulation};

fn run_with_threads(threads: usize, steps: usize) -> Vec<(u32, [u64; 4])> {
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
            ],
        )
        .unwrap();
        let mut sim = Simulation::new(scene).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        let p = sim.solver().particles();
        let mut state: Vec<(u32, [u64; 4])> = (0..p.n_fluid)
            .map(|i| {
                let (x, v) = (p.pos[i], p.vel[i]);
                (p.id[i], [x.x, x.y, v.x, v.y].map(|c| c.to_bits() as u64))
            })
            .collect();
        state.sort();
        state
    })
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
