//! Coarse, CI-sized versions of the `bubbly validate` cases, with looser stated tolerances.
//! The full-resolution targets are checked by `bubbly validate` (see README).

use bubbly::cases::{self, CaseOptions};

#[test]
fn coarse_laplace_pressure_jump() {
    // R/Δx = 10 (1225 particles). Stated tolerance: 10 % (target at R/Δx = 25: 3 %).
    let opts = CaseOptions {
        resolution: Some(10.0),
        tolerance_scale: 10.0 / 3.0,
        ..Default::default()
    };
    let r = &cases::run("laplace", &opts, &mut |_, _| {}).unwrap()[0];
    assert!(r.pass, "{r:?}");
}

/// Where the background pressure acts. Out of the pressure gradient alone (`repulsion_only`)
/// nothing orders the interface particles and the square droplet's jump is off (−14.7 % at
/// R/Δx 10, −23 % at 12.5); as a transport velocity it is back within the tolerance.
#[test]
fn coarse_laplace_needs_the_background_to_order_the_particles() {
    // R/Δx = 10. Stated tolerance: 10 %, as above.
    let laplace = |background_in: &str| {
        let opts = CaseOptions {
            resolution: Some(10.0),
            tolerance_scale: 10.0 / 3.0,
            overrides: vec![format!("eos.background_in={background_in}")],
            ..Default::default()
        };
        cases::run("laplace", &opts, &mut |_, _| {}).unwrap()[0].clone()
    };
    let transport = laplace("transport_velocity");
    assert!(transport.pass, "{transport:?}");
    let repulsion_only = laplace("repulsion_only");
    assert!(!repulsion_only.pass, "{repulsion_only:?}");
}

#[test]
fn short_coarse_hysing1_rise_velocity() {
    // R/Δx = 10 to t = 1.2, past the velocity maximum (t = 0.921).
    // Stated tolerances: 10 % on the maximum, 20 % on its time.
    let opts = CaseOptions {
        resolution: Some(10.0),
        end_time: Some(1.2),
        tolerance_scale: 10.0 / 3.0,
        ..Default::default()
    };
    let results = cases::run("hysing1", &opts, &mut |_, _| {}).unwrap();
    let vmax = results
        .iter()
        .find(|r| r.metric == "max_rise_velocity")
        .unwrap();
    assert!(vmax.pass, "{vmax:?}");
    let smoothed = results
        .iter()
        .find(|r| r.metric == "max_rise_velocity_smoothed")
        .unwrap();
    assert!(smoothed.pass, "{smoothed:?}");
    // The moving mean cannot exceed the raw maximum.
    assert!(smoothed.value <= vmax.value, "{smoothed:?} {vmax:?}");
    let tmax = results
        .iter()
        .find(|r| r.metric == "max_rise_velocity_time")
        .unwrap();
    assert!(tmax.rel_error < 0.2, "{tmax:?}");
}
