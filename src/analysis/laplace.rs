//! The Laplace pressure jump: mean pressure of the inner phase minus that of the outer phase,
//! each over particles farther than 2h from any particle of the other phase.

use crate::real::Real;
use crate::sph::solver::Solver;

/// `P_in - P_out` with `inner` the droplet phase; `None` if either side has no far particles.
pub fn pressure_jump(solver: &Solver, inner: u8) -> Option<Real> {
    let p = solver.particles();
    let nl = solver.neighbours();
    let reach = 2.0 * solver.config().kernel.h();
    assert!(nl.radius() >= reach, "neighbour lists must reach 2h");
    let (mut sum_in, mut n_in, mut sum_out, mut n_out) = (0.0, 0usize, 0.0, 0usize);
    for i in 0..p.n_fluid {
        let near = nl.of(i).iter().any(|&j| {
            let j = j as usize;
            p.phase[j] != p.phase[i] && (p.pos[i] - p.pos[j]).length() <= reach
        });
        if near {
            continue;
        }
        if p.phase[i] == inner {
            sum_in += p.pressure[i];
            n_in += 1;
        } else {
            sum_out += p.pressure[i];
            n_out += 1;
        }
    }
    (n_in > 0 && n_out > 0).then(|| sum_in / n_in as Real - sum_out / n_out as Real)
}
