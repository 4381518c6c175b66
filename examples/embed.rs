//! Embedding bubbly in a program: build a simulation from a scene, advance it to exact
//! times, read its state. Run with `cargo run --release --example embed`.

use bubbly::analysis::laplace::pressure_jump;
use bubbly::{Scene, Simulation};

fn main() -> anyhow::Result<()> {
    // A coarse square droplet: 1936 particles, a few seconds.
    let scene = Scene::load(
        "config/scenes/square_droplet.toml".as_ref(),
        &["numerics.dx=0.045".into()],
    )?;
    let mut sim = Simulation::new(scene)?;
    let gas = sim.phase_index("gas").expect("the scene has a gas phase");
    for k in 1..=10 {
        let t = 0.1 * k as f64;
        sim.advance_to(t)?; // the last step is shortened to land on t exactly
        let d = sim.diagnostics();
        let jump = pressure_jump(sim.solver(), gas).unwrap_or(f64::NAN);
        println!(
            "t = {:.2}  steps {:5}  max |v| {:.3e}  ΔP {:.4}",
            sim.time(),
            d.step,
            d.max_speed,
            jump
        );
    }
    Ok(())
}
