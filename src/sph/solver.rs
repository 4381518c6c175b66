//! The solver: the stage list the scene assembled and the predictor–corrector step (Eqs 40–41).
//!
//! One step: reorder by cell (every few steps), make ghosts, build neighbour lists (reused by
//! every pass of both stages), then two evaluations of the stage list:
//! `density → EOS → ghost state → [normals → curvature] → momentum`; after the second,
//! `[shifting] [transport-velocity displacement]`, and the corrector moves the particles.

use crate::real::{PI, Real, Vec2};
use crate::sph::boundary::{Boundaries, GhostMap};
use crate::sph::eos::Tait;
use crate::sph::health::SimError;
use crate::sph::kernel::Kernel;
use crate::sph::neighbours::{Grid, NeighbourList, cell_order};
use crate::sph::particles::{Particles, PermuteScratch, PhaseProps};
use crate::sph::physics::density;
use crate::sph::physics::momentum::{self, MomentumTerms};
use crate::sph::physics::pressure_gradient;
use crate::sph::physics::shifting::Shifting;
use crate::sph::physics::surface_tension::{SurfaceTension, SurfaceTensionParams};
use crate::sph::physics::viscosity::{TransposeShear, ViscousForm};
use rayon::prelude::*;

/// Neighbour lists reach this fraction of the support beyond it, so that lists built at the
/// start of a step still hold every pair at the half step.
const SKIN: Real = 0.08;

/// Everything the solver needs, resolved from a scene.
#[derive(Clone, Debug)]
pub struct SolverConfig {
    /// Smoothing kernel.
    pub kernel: Kernel,
    /// Initial particle spacing Δx.
    pub dx: Real,
    /// Phase constants, indexed by `Particles::phase`.
    pub phases: Vec<PhaseProps>,
    /// One EOS per phase.
    pub eos: Vec<Tait>,
    /// Domain sides.
    pub boundaries: Boundaries,
    /// Momentum terms (viscosity, repulsion, gravity).
    pub momentum: MomentumTerms,
    /// Surface tension; `None` when the module is off.
    pub surface_tension: Option<SurfaceTensionParams>,
    /// Shifting module; `None` when off.
    pub shifting: Option<Shifting>,
    /// `P_b` when it moves the particles as a transport velocity; `None` otherwise.
    pub transport_background: Option<Real>,
    /// CFL number.
    pub cfl: Real,
    /// Characteristic velocity `U_max` (floor of the velocity in the CFL limit).
    pub characteristic_velocity: Real,
    /// Stop when `|ρ/ρ0 - 1|` exceeds this.
    pub max_density_error: Real,
    /// Reorder particles by cell every this many steps (0: never).
    pub reorder_interval: u64,
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The step length taken.
    pub dt: f64,
    /// Simulation time after the step.
    pub time: f64,
    /// Steps taken so far.
    pub step: u64,
}

/// Global quantities of the current state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics {
    /// Simulation time.
    pub time: f64,
    /// Last step length.
    pub dt: f64,
    /// Steps taken.
    pub step: u64,
    /// `Σ ½ m v²`.
    pub kinetic_energy: f64,
    /// `max |v|`.
    pub max_speed: f64,
    /// `max |ρ/ρ0 - 1|`.
    pub max_density_error: f64,
    /// `Σ m`.
    pub total_mass: f64,
}

/// The two-phase WCSPH solver.
pub struct Solver {
    cfg: SolverConfig,
    particles: Particles,
    neighbours: NeighbourList,
    ghost_maps: Vec<GhostMap>,
    phase_mass: Vec<Real>,
    surface_tension: Option<SurfaceTension>,
    /// The `∇μ·(∇v)ᵀ` term, when the viscous form asks for it.
    transpose: Option<TransposeShear>,
    /// This step's transport-velocity displacement, when `P_b` acts through the advection.
    transport: Option<Vec<Vec2>>,
    acc: Vec<Vec2>,
    pos0: Vec<Vec2>,
    vel0: Vec<Vec2>,
    order: Vec<u32>,
    order_counts: Vec<u32>,
    permute_scratch: PermuteScratch,
    time: f64,
    step: u64,
    last_dt: f64,
    fixed_dt_limit: Real,
    max_sound_speed: Real,
}

impl Solver {
    /// A solver over the given initial particles.
    pub fn new(cfg: SolverConfig, particles: Particles) -> Self {
        let phase_mass = cfg.phases.iter().map(|p| p.mass).collect();
        let surface_tension = cfg
            .surface_tension
            .map(|s| SurfaceTension::new(s.sigma, cfg.kernel.h(), s.curvature));
        let max_sound_speed = cfg
            .phases
            .iter()
            .map(|p| p.sound_speed)
            .fold(0.0, Real::max);
        let fixed_dt_limit = fixed_time_step_limit(&cfg);
        let transpose = cfg
            .momentum
            .viscosity
            .as_ref()
            .filter(|v| v.form() == ViscousForm::LaplacianWithTranspose)
            .map(|_| TransposeShear::new(cfg.phases.iter().map(|p| p.viscosity).collect()));
        let transport = cfg.transport_background.map(|_| Vec::new());
        let mut solver = Solver {
            cfg,
            particles,
            neighbours: NeighbourList::default(),
            ghost_maps: Vec::new(),
            phase_mass,
            surface_tension,
            transpose,
            transport,
            acc: Vec::new(),
            pos0: Vec::new(),
            vel0: Vec::new(),
            order: Vec::new(),
            order_counts: Vec::new(),
            permute_scratch: PermuteScratch::default(),
            time: 0.0,
            step: 0,
            last_dt: 0.0,
            fixed_dt_limit,
            max_sound_speed,
        };
        // Initial pressures, so the first outputs and dt are meaningful.
        solver.prepare_step();
        solver.evaluate();
        solver
    }

    /// Configuration in use.
    pub fn config(&self) -> &SolverConfig {
        &self.cfg
    }

    /// Particle state (fluid first, then the current ghosts).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The surface-tension module's fields, when it is on.
    pub fn surface_tension(&self) -> Option<&SurfaceTension> {
        self.surface_tension.as_ref()
    }

    /// Current neighbour lists (for analysis that wants to reuse them).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Simulation time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Density `ρ_i = m_i σ_i` of particle `i`.
    pub fn density(&self, i: usize) -> Real {
        self.phase_mass[self.particles.phase[i] as usize] * self.particles.number_density[i]
    }

    /// Largest stable step for the current state (the four limits of Eq 41).
    pub fn stable_time_step(&self) -> f64 {
        let u = self.cfg.characteristic_velocity.max(self.max_speed());
        let cfl = self.cfg.cfl * self.cfg.kernel.h() / (self.max_sound_speed + u);
        cfl.min(self.fixed_dt_limit) as f64
    }

    fn max_speed(&self) -> Real {
        self.particles.vel[..self.particles.n_fluid]
            .par_iter()
            .map(|v| v.length())
            .reduce(|| 0.0, Real::max)
    }

    /// Advances by the stable step, or by `max_dt` if that is shorter (to land on a time).
    pub fn step(&mut self, max_dt: Option<f64>) -> Result<StepReport, SimError> {
        let mut dt = self.stable_time_step();
        if let Some(m) = max_dt {
            dt = dt.min(m);
        }
        let dt_r = dt as Real;
        let n = self.particles.n_fluid;

        self.prepare_step();
        self.evaluate(); // a^n at (r^n, v^n)

        // Predictor: half step.
        self.pos0.clear();
        self.pos0.extend_from_slice(&self.particles.pos[..n]);
        self.vel0.clear();
        self.vel0.extend_from_slice(&self.particles.vel[..n]);
        let half = 0.5 * dt_r;
        let (pos, vel) = (&mut self.particles.pos[..n], &mut self.particles.vel[..n]);
        (pos, vel, &self.pos0[..], &self.vel0[..], &self.acc[..])
            .into_par_iter()
            .for_each(|(x, v, x0, v0, a)| {
                *v = *v0 + *a * half;
                *x = *x0 + *v * half;
            });
        self.cfg
            .boundaries
            .update_ghost_kinematics(&mut self.particles, &self.ghost_maps);

        // Corrector: a^{n+1/2} at the half step.
        self.evaluate();
        if let Some(shifting) = &mut self.cfg.shifting {
            shifting.compute(&self.particles, &self.neighbours, &self.cfg.kernel, dt_r);
        }
        if let (Some(background), Some(transport)) =
            (self.cfg.transport_background, &mut self.transport)
        {
            pressure_gradient::background_displacement(
                &self.particles,
                &self.neighbours,
                background,
                &self.phase_mass,
                dt_r,
                transport,
            );
        }
        let shift = self.cfg.shifting.as_ref().map(|s| &s.displacement[..]);
        let transport = self.transport.as_deref();
        let (pos, vel) = (&mut self.particles.pos[..n], &mut self.particles.vel[..n]);
        (pos, vel, &self.pos0[..], &self.vel0[..], &self.acc[..])
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (x, v, x0, v0, a))| {
                *v = *v0 + *a * dt_r;
                *x = *x0
                    + (*v0 + *v) * half
                    + shift.map_or(Vec2::ZERO, |s| s[i])
                    + transport.map_or(Vec2::ZERO, |t| t[i]);
            });
        self.cfg
            .boundaries
            .wrap_periodic(&mut self.particles.pos[..n]);

        self.time += dt;
        self.step += 1;
        self.last_dt = dt;
        self.check_health()?;
        Ok(StepReport {
            dt,
            time: self.time,
            step: self.step,
        })
    }

    /// `(time, steps, last dt)`: with the particles, all a checkpoint needs of the solver.
    pub fn clock(&self) -> (f64, u64, f64) {
        (self.time, self.step, self.last_dt)
    }

    /// Replaces the evolving state with a saved one of the same scene. Ghosts and neighbour
    /// lists are rebuilt now; module fields are recomputed by the next step, as after any step.
    pub fn restore(&mut self, particles: Particles, clock: (f64, u64, f64)) -> Result<(), String> {
        let n = particles.n_fluid;
        let len = particles.len();
        let lengths_agree = particles.id.len() == n
            && n <= len
            && [
                particles.phase.len(),
                particles.vel.len(),
                particles.number_density.len(),
                particles.pressure.len(),
            ]
            .iter()
            .all(|&l| l == len);
        if !lengths_agree {
            return Err("its particle arrays have different lengths".into());
        }
        if n != self.particles.n_fluid {
            return Err(format!(
                "it has {n} fluid particles, the scene {}",
                self.particles.n_fluid
            ));
        }
        if let Some(&bad) = particles
            .phase
            .iter()
            .find(|&&ph| ph as usize >= self.cfg.phases.len())
        {
            return Err(format!(
                "phase index {bad}, but the scene has {} phases",
                self.cfg.phases.len()
            ));
        }
        self.particles = particles;
        (self.time, self.step, self.last_dt) = clock;
        // Ghosts and neighbour lists of the restored positions, for anything that looks
        // before the next step (which rebuilds them the same way).
        self.prepare_step();
        Ok(())
    }

    /// Sets the clock to `time` after a step that was shortened to end there, removing the
    /// round-off of `t + (time - t)`.
    pub fn land_on(&mut self, time: f64) {
        debug_assert!((self.time - time).abs() <= 1e-9 * time.abs().max(1.0));
        self.time = time;
    }

    /// Reorders (every `reorder_interval` steps), makes ghosts and builds neighbour lists.
    fn prepare_step(&mut self) {
        let support = self.cfg.kernel.support();
        let reach = support * (1.0 + SKIN);
        let b = self.cfg.boundaries;
        let margin = Vec2::splat(reach);
        if self.cfg.reorder_interval > 0 && self.step.is_multiple_of(self.cfg.reorder_interval) {
            self.particles.clear_ghosts();
            let grid = Grid::new(b.lo - margin, b.hi + margin, reach);
            cell_order(
                &self.particles.pos,
                &grid,
                &mut self.order,
                &mut self.order_counts,
            );
            self.particles
                .permute(&self.order, &mut self.permute_scratch);
        }
        b.make_ghosts(&mut self.particles, reach, &mut self.ghost_maps);
        let n = self.particles.n_fluid;
        self.neighbours
            .build(&self.particles.pos, n, reach, b.lo - margin, b.hi + margin);
        self.acc.resize(n, Vec2::ZERO);
    }

    /// One evaluation of the stage list at the current positions and velocities.
    fn evaluate(&mut self) {
        let n = self.particles.n_fluid;
        let p = &mut self.particles;
        density::number_density(
            &p.pos,
            &mut self.neighbours,
            &self.cfg.kernel,
            &mut p.number_density[..n],
        );
        let (eos, mass) = (&self.cfg.eos, &self.phase_mass);
        (&mut p.pressure[..n], &p.number_density[..n], &p.phase[..n])
            .into_par_iter()
            .for_each(|(pressure, sigma, phase)| {
                let ph = *phase as usize;
                *pressure = eos[ph].pressure(mass[ph] * sigma);
            });
        self.cfg.boundaries.update_ghost_state(p, &self.ghost_maps);
        if let Some(st) = &mut self.surface_tension {
            st.compute_normals(p, &self.neighbours, mass, &self.ghost_maps);
            st.compute_curvature(p, &self.neighbours);
        }
        momentum::accelerations(
            p,
            &self.neighbours,
            &self.cfg.kernel,
            mass,
            &self.cfg.momentum,
            self.surface_tension.as_ref(),
            &mut self.acc,
        );
        if let Some(transpose) = &mut self.transpose {
            transpose.compute(p, &self.neighbours);
            (&mut self.acc[..], &transpose.force[..])
                .into_par_iter()
                .zip((&p.number_density[..n], &p.phase[..n]))
                .for_each(|((a, f), (sigma, phase))| *a += *f / (mass[*phase as usize] * sigma));
        }
    }

    fn check_health(&self) -> Result<(), SimError> {
        let p = &self.particles;
        let (step, time) = (self.step, self.time);
        let bound = self.cfg.max_density_error;
        let bad = (0..p.n_fluid).into_par_iter().find_first(|&i| {
            let (x, v, s) = (p.pos[i], p.vel[i], p.number_density[i]);
            !x.is_finite()
                || !v.is_finite()
                || !s.is_finite()
                || !p.pressure[i].is_finite()
                || !self.cfg.boundaries.contains(x)
                || self.density_error(i) > bound
        });
        let Some(i) = bad else { return Ok(()) };
        let id = p.id[i];
        let non_finite = |quantity, value: String| SimError::NonFinite {
            step,
            time,
            id,
            quantity,
            value,
        };
        let (x, v) = (p.pos[i], p.vel[i]);
        Err(if !x.is_finite() {
            non_finite("position", format!("{x}"))
        } else if !v.is_finite() {
            non_finite("velocity", format!("{v}"))
        } else if !p.number_density[i].is_finite() {
            non_finite("density", format!("{}", p.number_density[i]))
        } else if !p.pressure[i].is_finite() {
            non_finite("pressure", format!("{}", p.pressure[i]))
        } else if !self.cfg.boundaries.contains(x) {
            SimError::LeftDomain {
                step,
                time,
                id,
                x: x.x as f64,
                y: x.y as f64,
            }
        } else {
            let phase = self.cfg.phases[p.phase[i] as usize].name.clone();
            SimError::DensityError {
                step,
                time,
                id,
                phase,
                error: self.density_error(i),
                bound,
            }
        })
    }

    fn density_error(&self, i: usize) -> Real {
        let ph = &self.cfg.phases[self.particles.phase[i] as usize];
        (self.density(i) / ph.rest_density - 1.0).abs()
    }

    /// Global diagnostics of the current state (sums in a fixed order: thread-independent).
    pub fn diagnostics(&self) -> Diagnostics {
        let p = &self.particles;
        let n = p.n_fluid;
        const CHUNK: usize = 4096;
        let chunk_sums: Vec<(f64, f64, f64, f64)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut ke, mut vmax, mut err, mut m) = (0.0, 0.0f64, 0.0f64, 0.0);
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let mass = self.phase_mass[p.phase[i] as usize] as f64;
                    let v = p.vel[i].length() as f64;
                    ke += 0.5 * mass * v * v;
                    vmax = vmax.max(v);
                    err = err.max(self.density_error(i) as f64);
                    m += mass;
                }
                (ke, vmax, err, m)
            })
            .collect();
        let mut d = Diagnostics {
            time: self.time,
            dt: self.last_dt,
            step: self.step,
            kinetic_energy: 0.0,
            max_speed: 0.0,
            max_density_error: 0.0,
            total_mass: 0.0,
        };
        for (ke, vmax, err, m) in chunk_sums {
            d.kinetic_energy += ke;
            d.max_speed = d.max_speed.max(vmax);
            d.max_density_error = d.max_density_error.max(err);
            d.total_mass += m;
        }
        d
    }

    /// Bytes held by all per-particle storage and neighbour lists (capacities).
    pub fn heap_bytes(&self) -> usize {
        self.particles.heap_bytes()
            + self.neighbours.heap_bytes()
            + (self.acc.capacity() + self.pos0.capacity() + self.vel0.capacity())
                * size_of::<Vec2>()
            + self.ghost_maps.capacity() * size_of::<GhostMap>()
            + self.surface_tension.as_ref().map_or(0, |s| s.heap_bytes())
            + self
                .transpose
                .as_ref()
                .map_or(0, |t| t.force.capacity() * size_of::<Vec2>())
            + self
                .transport
                .as_ref()
                .map_or(0, |t| t.capacity() * size_of::<Vec2>())
            + self
                .cfg
                .shifting
                .as_ref()
                .map_or(0, |s| s.displacement.capacity() * size_of::<Vec2>())
            + (self.order.capacity() + self.order_counts.capacity()) * 4
    }
}

/// The step limits that do not depend on the state: gravity, surface tension, viscosity.
fn fixed_time_step_limit(cfg: &SolverConfig) -> Real {
    let h = cfg.kernel.h();
    let mut dt = Real::INFINITY;
    let g = cfg.momentum.gravity.length();
    if g > 0.0 {
        dt = dt.min(0.25 * (h / g).sqrt());
    }
    if let Some(SurfaceTensionParams { sigma, .. }) = cfg.surface_tension {
        let rho_min = cfg
            .phases
            .iter()
            .map(|p| p.rest_density)
            .fold(Real::INFINITY, Real::min);
        dt = dt.min(0.5 * (rho_min * h * h * h / (2.0 * PI * sigma)).sqrt());
    }
    if let Some(viscosity) = &cfg.momentum.viscosity {
        for p in cfg.phases.iter().filter(|p| p.viscosity > 0.0) {
            let limit = 0.125 * p.rest_density * h * h / p.viscosity;
            dt = dt.min(viscosity.step_factor() * limit);
        }
    }
    dt
}
