//! Where the gas goes wrong at a large density ratio: steps a scene and prints, every EVERY
//! steps to time END, the phase named `gas`: how many of its particles have a neighbour of
//! another phase (the band), its worst density error (band, interior) and where it sits (r/R
//! from the gas centroid), its mean rise velocity, rms velocity about the mean and largest
//! speed, and the rms (band / interior) and largest accelerations of the momentum terms:
//! pressure, viscosity (pair terms), repulsion, surface tension, viscous transpose term. The measurements behind
//! docs/validation.md, *Density ratio 1000*:
//!
//! ```text
//! cargo run --release --example gas_probe -- config/scenes/hysing2.toml 500 0.05
//! cargo run --release --example gas_probe -- config/scenes/hysing2.toml 500 0.05 \
//!     viscosity.form=laplacian
//! ```

use bubbly::real::{Real, Vec2};
use bubbly::sph::physics::momentum::{self, MomentumTerms};
use bubbly::sph::physics::viscosity::{TransposeShear, ViscousForm};
use bubbly::{Scene, Simulation};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene_path = &args[0];
    let every: u64 = args[1].parse()?;
    let end: f64 = args[2].parse()?;
    let overrides: Vec<String> = args[3..].to_vec();
    let scene = Scene::load(scene_path.as_ref(), &overrides)?;
    let mut sim = Simulation::new(scene)?;
    let gas = sim.phase_index("gas").expect("a phase named gas");
    println!(
        "step time dt limit | gas: n_band maxerr err_band err_in where(r/R) | vy_mean v_rms vmax \
         | |a| rms (band/in): p visc rep st transpose | max: the same"
    );
    loop {
        let report = match sim.step() {
            Ok(r) => r,
            Err(e) => {
                println!("stopped: {e}");
                probe(&sim, gas);
                break;
            }
        };
        if report.step % every == 0 {
            print!(
                "{} {:.5} {:.3e} {} | ",
                report.step, report.time, report.dt, report.limited_by
            );
            probe(&sim, gas);
        }
        if report.time >= end {
            break;
        }
    }
    Ok(())
}

fn probe(sim: &Simulation, gas: u8) {
    let solver = sim.solver();
    let p = solver.particles();
    let nl = solver.neighbours();
    let cfg = solver.config();
    let n = p.n_fluid;
    let rest = cfg.phases[gas as usize].rest_density;
    let accel = |terms: &MomentumTerms| {
        let mut acc = vec![Vec2::ZERO; n];
        momentum::accelerations(p, nl, &cfg.kernel, terms, None, None, &mut acc);
        acc
    };
    let bare = MomentumTerms {
        viscosity: None,
        repulsion: None,
        gravity: Vec2::ZERO,
        ..cfg.momentum.clone()
    };
    let a_p = accel(&bare);
    let a_pv = accel(&MomentumTerms {
        viscosity: cfg.momentum.viscosity.clone(),
        ..bare.clone()
    });
    let a_pr = accel(&MomentumTerms {
        repulsion: cfg.momentum.repulsion.clone(),
        ..bare.clone()
    });
    let st = solver.surface_tension().map(|s| s.force(p));
    let transpose = cfg
        .momentum
        .viscosity
        .as_ref()
        .filter(|v| v.form() == ViscousForm::LaplacianWithTranspose)
        .map(|_| {
            let mut t = TransposeShear::for_phases(&cfg.phases);
            t.compute(p, nl);
            t.force
        });
    let gas_ids: Vec<usize> = (0..n).filter(|&i| p.phase[i] == gas).collect();
    let mass: Real = gas_ids.iter().map(|&i| p.mass[i]).sum();
    let centre: Vec2 = gas_ids.iter().map(|&i| p.pos[i] * p.mass[i]).sum::<Vec2>() / mass;
    let mean_v: Vec2 = gas_ids.iter().map(|&i| p.vel[i] * p.mass[i]).sum::<Vec2>() / mass;
    let area = gas_ids.len() as Real * cfg.dx * cfg.dx;
    let radius = (area / std::f64::consts::PI as Real).sqrt();
    // A gas particle is in the interface band when a neighbour within the support is liquid.
    let in_band = |i: usize| {
        nl.pairs(i)
            .any(|(j, f)| f != 0.0 && p.phase[j] != gas && j < n)
    };
    let mut rms = [[0.0 as Real; 5]; 2];
    let mut max = [0.0 as Real; 5];
    let mut count = [0usize; 2];
    let (mut worst, mut worst_i) = (0.0 as Real, 0usize);
    let mut err_max = [0.0 as Real; 2];
    let (mut v2, mut vmax) = (0.0 as Real, 0.0 as Real);
    for &i in &gas_ids {
        let band = usize::from(!in_band(i));
        let terms = [
            a_p[i],
            a_pv[i] - a_p[i],
            a_pr[i] - a_p[i],
            st.as_ref()
                .map_or(Vec2::ZERO, |s| s.acceleration(i, p.density(i))),
            transpose
                .as_ref()
                .map_or(Vec2::ZERO, |f| f[i] / p.density(i)),
        ];
        for (k, t) in terms.iter().enumerate() {
            rms[band][k] += t.length_squared();
            max[k] = max[k].max(t.length());
        }
        count[band] += 1;
        let err = (p.density(i) / rest - 1.0).abs();
        err_max[band] = err_max[band].max(err);
        if err > worst {
            (worst, worst_i) = (err, i);
        }
        v2 += (p.vel[i] - mean_v).length_squared();
        vmax = vmax.max(p.vel[i].length());
    }
    let where_r = (p.pos[worst_i] - centre).length() / radius;
    print!(
        "{} {:.4} {:.4} {:.4} {:.2} | {:+.4} {:.4} {:.3} | ",
        count[0],
        worst,
        err_max[0],
        err_max[1],
        where_r,
        mean_v.y,
        (v2 / gas_ids.len() as Real).sqrt(),
        vmax
    );
    for (sums, n) in rms.iter().zip(count) {
        for sum in sums {
            print!("{:.3e} ", (sum / n.max(1) as Real).sqrt());
        }
        print!("/ ");
    }
    print!("| ");
    for m in max {
        print!("{m:.3e} ");
    }
    println!();
}
