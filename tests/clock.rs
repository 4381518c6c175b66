//! `advance_to` shortens the last step so the clock lands exactly on the requested time.

use bubbly::{Scene, Simulation};

#[test]
fn advance_to_lands_on_the_requested_time() {
    let scene = Scene::load(
        "config/scenes/square_droplet.toml".as_ref(),
        &["numerics.dx=0.1".into()],
    )
    .unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let dt = sim.solver().stable_time_step();
    let target = 7.3 * dt; // not a multiple of the step
    sim.advance_to(target).unwrap();
    assert_eq!(sim.time(), target);
    assert_eq!(sim.solver().step_count(), 8);
    let d = sim.diagnostics();
    assert!(d.dt < dt, "the last step was shortened: {} vs {dt}", d.dt);
}
