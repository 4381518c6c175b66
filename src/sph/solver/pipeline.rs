//! The pipeline: the scene's physics modules, their pass list and the workspace a step
//! rebuilds (lists, ghosts, accelerations). It holds no particle state: every method takes
//! the particles (or the whole [`State`]) as an argument, as rapier's pipeline takes its
//! sets, so a scheme orders the pipeline's passes over the state without owning either.
//!
//! A physics module is registered here: its part of the module set ([`Modules`], built in
//! [`Pipeline::new`], which also says when its passes run), and its passes' dispatch in
//! [`Pipeline::run`]; the passes themselves are named, in the evaluation's order, in
//! `passes.rs`.

use super::config::{SKIN, SetPoints, SolverConfig, TimeStepLimit};
use super::passes::{Counters, Pass, Stage};
use super::state::State;
use crate::real::{PI, Real, Vec2};
use crate::sph::boundary::OpenSegment;
use crate::sph::fields::{GhostMap, ParticleKind, resize_exact};
use crate::sph::health::SimError;
use crate::sph::neighbours::{Grid, NeighbourList, cell_order};
use crate::sph::particles::Particles;
use crate::sph::physics::density;
use crate::sph::physics::heat::Thermal;
use crate::sph::physics::momentum;
use crate::sph::physics::openings::{FluidAround, Openings, OpeningsConfig, OpeningsReport};
use crate::sph::physics::surface_tension::{SurfaceTension, SurfaceTensionParams};
use crate::sph::physics::viscosity::{TransposeShear, ViscousForm};
use crate::sph::physics::walls::PressureSeen;
use rayon::prelude::*;
use std::time::Instant;

/// Which momentum terms the evaluation's momentum pass takes (the scheme decides).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ForceSplit {
    /// Every term (the predictor–corrector).
    All,
    /// Surface tension and gravity only, held over a step; the acoustic force of each
    /// sub-step takes pressure, repulsion and viscosity (the dual-criteria scheme).
    SlowOnly,
}

/// The physics modules a scene turned on, with their own fields and scratch.
pub(super) struct Modules {
    pub(super) surface_tension: Option<SurfaceTension>,
    /// What walls and ghosts show each phase, with wall particles and two or more phases.
    pub(super) walls_by_phase: Option<PressureSeen>,
    /// The `∇μ·(∇v)ᵀ` term, when the viscous form asks for it.
    pub(super) transpose: Option<TransposeShear>,
    /// The thermal module, when the scene has heat.
    pub(super) thermal: Option<Thermal>,
    /// Inlets and outlets with their running state, when the scene has any.
    pub(super) openings: Option<Openings>,
    /// The openings' segments, where the sides' ghosts continue the stream.
    pub(super) open_segments: Vec<OpenSegment>,
}

/// What a step recomputes from the particles: lists, ghosts and accelerations.
pub(super) struct Workspace {
    pub(super) neighbours: NeighbourList,
    pub(super) ghost_maps: Vec<GhostMap>,
    /// The evaluation's accelerations of the fluid run.
    pub(super) acc: Vec<Vec2>,
    /// The acoustic force's accelerations of the fluid run at the last sub-step (empty
    /// unless a scheme runs [`Pass::AcousticForce`]).
    pub(super) acoustic_acc: Vec<Vec2>,
    /// This step's transport-velocity displacement, when `P_b` acts through the advection.
    pub(super) transport: Option<Vec<Vec2>>,
    /// The fluid run's positions when the lists were last built.
    list_pos: Vec<Vec2>,
    /// True when the particle set changed since the lists were built (inserted, removed,
    /// melted, created or removed at an opening): they must be built again.
    pub(super) lists_stale: bool,
    /// Build the lists at every refresh (to show that keeping them changes nothing).
    pub(super) always_rebuild: bool,
    order: Vec<u32>,
    order_counts: Vec<u32>,
    /// True while the fields, ghosts and lists belong to the current positions (the last
    /// evaluation is then the next step's first).
    pub(super) evaluated: bool,
}

/// The scene's physics and the workspace of its steps, over particles it is handed.
pub(super) struct Pipeline {
    pub(super) cfg: SolverConfig,
    /// The evaluation passes, in order, as the scene's modules gave them.
    pub(super) passes: Vec<Pass>,
    pub(super) modules: Modules,
    pub(super) work: Workspace,
    pub(super) split: ForceSplit,
    /// The limits that do not depend on the state.
    pub(super) fixed_limits: Vec<TimeStepLimit>,
    pub(super) max_sound_speed: Real,
    pub(super) set_points: SetPoints,
    pub(super) counters: Counters,
    pub(super) last_openings: OpeningsReport,
}

impl Pipeline {
    /// The modules and passes of `cfg` over `particles` (which get the modules' columns and
    /// claims), not yet evaluated.
    pub(super) fn new(mut cfg: SolverConfig, particles: &mut Particles, split: ForceSplit) -> Self {
        let surface_tension = cfg
            .surface_tension
            .as_ref()
            .map(|s| SurfaceTension::new(&s.sigma, cfg.kernel.h(), s.curvature, particles));
        let max_sound_speed = cfg
            .phases
            .iter()
            .map(|p| p.sound_speed)
            .fold(0.0, Real::max);
        let transpose = cfg
            .momentum
            .viscosity
            .as_ref()
            .filter(|v| v.form() == ViscousForm::LaplacianWithTranspose)
            .map(|_| TransposeShear::for_phases(&cfg.phases));
        let transport = cfg.transport_background.map(|_| Vec::new());
        assert!(
            cfg.walls.len() <= particles.n_wall,
            "one wall setting per wall particle (solids follow the walls)"
        );
        let (boundaries, h) = (cfg.boundaries, cfg.kernel.h());
        let thermal = cfg
            .heat
            .as_mut()
            .map(|heat| Thermal::new(heat, boundaries, h, particles));
        let fixed_limits = fixed_time_step_limits(&cfg, thermal.as_ref());
        let mut openings = cfg.openings.clone().map(Openings::new);
        let open_segments = cfg
            .openings
            .as_ref()
            .map_or_else(Vec::new, OpeningsConfig::open_segments);
        if let Some(o) = &mut openings {
            o.claim_initial_buffers(particles);
        }
        let walls_by_phase = (particles.n_wall > 0 && cfg.phases.len() > 1)
            .then(|| PressureSeen::new(cfg.phases.iter().map(|ph| ph.rest_density).collect()));
        let mut set_points = SetPoints::default();
        if let Some(o) = &openings {
            (set_points.inlet, set_points.outlet) = o.initial_set_points();
        }
        let work = Workspace {
            neighbours: NeighbourList::with_precision(cfg.pair_factors),
            ghost_maps: Vec::new(),
            acc: Vec::new(),
            acoustic_acc: Vec::new(),
            transport,
            list_pos: Vec::new(),
            lists_stale: true,
            always_rebuild: false,
            order: Vec::new(),
            order_counts: Vec::new(),
            evaluated: false,
        };
        let modules = Modules {
            surface_tension,
            walls_by_phase,
            transpose,
            thermal,
            openings,
            open_segments,
        };
        // The evaluation runs the passes of the modules that are on, in the passes' order.
        let buoyant = cfg.heat.as_ref().is_some_and(|heat| heat.buoyant())
            && cfg.momentum.gravity != Vec2::ZERO;
        let passes = Pass::ALL
            .into_iter()
            .filter(|pass| match pass {
                Pass::NumberDensity | Pass::Eos | Pass::GhostState | Pass::Momentum => true,
                Pass::BufferPressure => modules.openings.is_some(),
                Pass::WallState => particles.n_wall > 0,
                Pass::Temperature | Pass::Conduction => modules.thermal.is_some(),
                Pass::Normals | Pass::Curvature => modules.surface_tension.is_some(),
                Pass::AcousticForce => false, // a scheme's own: it runs it at its sub-steps
                Pass::TransposeShear => modules.transpose.is_some(),
                Pass::Buoyancy => buoyant,
            })
            .collect();
        Pipeline {
            cfg,
            passes,
            modules,
            work,
            split,
            fixed_limits,
            max_sound_speed,
            set_points,
            counters: Counters::default(),
            last_openings: OpeningsReport::default(),
        }
    }

    /// Reorder (when due), ghosts and lists when they must be built again, and one
    /// evaluation at the current positions. The reorder's steps are fixed (every
    /// `reorder_interval`), so a run resumed from a checkpoint reorders where it did.
    pub(super) fn refresh(&mut self, state: &mut State) {
        let interval = self.cfg.reorder_interval;
        let due = interval > 0 && state.clock.step.is_multiple_of(interval);
        let p = &mut state.particles;
        if due || !self.lists_fit(p) || self.work.always_rebuild || self.skin_exceeded(p) {
            self.build_lists(p, due);
        } else {
            let started = Instant::now();
            p.refresh_ghosts(&self.work.ghost_maps);
            self.counters.add(Stage::Neighbours, started);
        }
        self.evaluate(p);
        self.work.evaluated = true;
    }

    /// After the fluid moved within a step: the lists are built again when particles outran
    /// the skin, otherwise the ghosts move with their sources.
    pub(super) fn follow_moved_particles(&mut self, p: &mut Particles) {
        if self.skin_exceeded(p) {
            self.counters.skin_rebuilds += 1;
            self.build_lists(p, false);
        } else {
            let started = Instant::now();
            p.refresh_ghost_kinematics(&self.work.ghost_maps);
            self.counters.add(Stage::Neighbours, started);
        }
    }

    /// True while the lists and ghosts are of the current particle set: nothing was inserted,
    /// removed or melted since they were built, and nothing cleared the ghosts (an opening
    /// does when a particle changes kind).
    fn lists_fit(&self, p: &Particles) -> bool {
        let w = &self.work;
        !w.lists_stale
            && p.len() == p.n_real() + w.ghost_maps.len()
            && w.list_pos.len() == p.n_fluid
            && w.neighbours.n_query() == p.n_real()
    }

    /// True when two particles may have closed by more than the skin since the lists were
    /// built (each moved at most the largest displacement; a particle brought back across a
    /// periodic side moved by the domain's length).
    pub(super) fn skin_exceeded(&self, p: &Particles) -> bool {
        let n = p.n_fluid;
        let list_pos = &self.work.list_pos;
        debug_assert_eq!(list_pos.len(), n, "the lists are of this particle set");
        let largest = (&p.pos[..n], &list_pos[..])
            .into_par_iter()
            .map(|(x, x0)| (*x - *x0).length())
            .reduce(|| 0.0, Real::max);
        2.0 * largest > SKIN * self.cfg.kernel.support()
    }

    /// Reorders (when asked), makes ghosts and builds neighbour lists.
    pub(super) fn build_lists(&mut self, p: &mut Particles, reorder: bool) {
        let started = Instant::now();
        let support = self.cfg.kernel.support();
        let reach = support * (1.0 + SKIN);
        let b = self.cfg.boundaries;
        let margin = Vec2::splat(reach);
        let w = &mut self.work;
        if reorder {
            p.clear_ghosts();
            let grid = Grid::new(b.lo - margin, b.hi + margin, reach);
            cell_order(
                &p.pos[..p.n_fluid],
                &grid,
                &mut w.order,
                &mut w.order_counts,
            );
            p.permute(&w.order);
        }
        let segments = &self.modules.open_segments;
        b.make_ghosts(p, reach, segments, &mut w.ghost_maps);
        let n = p.n_fluid;
        let queries = p.n_real(); // walls need their fluid neighbours too
        w.neighbours
            .build(&p.pos, queries, reach, b.lo - margin, b.hi + margin);
        resize_exact(&mut w.acc, n, Vec2::ZERO);
        resize_exact(&mut w.list_pos, n, Vec2::ZERO);
        w.list_pos.copy_from_slice(&p.pos[..n]);
        w.lists_stale = false;
        self.counters.list_builds += 1;
        self.counters.add(Stage::Neighbours, started);
    }

    /// One evaluation of the pass list at the current positions and velocities.
    pub(super) fn evaluate(&mut self, p: &mut Particles) {
        self.counters.evaluations += 1;
        for k in 0..self.passes.len() {
            self.run_timed(self.passes[k], p);
        }
        if self.modules.openings.is_some() {
            let started = Instant::now();
            hold_buffers(&p.kind[..p.n_fluid], &mut self.work.acc);
            self.counters.add(Stage::Openings, started);
        }
    }

    /// Runs one pass and counts its time.
    pub(super) fn run_timed(&mut self, pass: Pass, p: &mut Particles) {
        let started = Instant::now();
        self.run(pass, p);
        self.counters.add(pass, started);
    }

    /// Runs one evaluation pass.
    fn run(&mut self, pass: Pass, p: &mut Particles) {
        let n = p.n_fluid;
        let (cfg, m, w) = (&self.cfg, &mut self.modules, &mut self.work);
        match pass {
            Pass::NumberDensity => density::number_density(
                &p.pos,
                &mut w.neighbours,
                &cfg.kernel,
                &mut p.number_density[..p.n_fluid + p.n_wall],
            ),
            Pass::WallState => cfg.walls.update(
                p,
                &w.neighbours,
                &cfg.kernel,
                &cfg.eos,
                cfg.momentum.gravity,
                m.walls_by_phase.as_mut(),
            ),
            Pass::Eos => {
                let eos = &cfg.eos;
                (
                    &mut p.pressure[..n],
                    &p.number_density[..n],
                    &p.phase[..n],
                    &p.mass[..n],
                )
                    .into_par_iter()
                    .for_each(|(pressure, sigma, phase, mass)| {
                        *pressure = eos[*phase as usize].pressure(mass * sigma);
                    });
            }
            Pass::GhostState => {
                let terms = &cfg.momentum;
                let hydrostatic = terms.hydrostatic_ghosts.then_some(terms.gravity);
                p.refresh_ghost_eos(&w.ghost_maps, hydrostatic);
                if p.n_wall > 0 {
                    // Walls' velocities were just set: their ghosts follow.
                    p.refresh_ghost_kinematics(&w.ghost_maps);
                }
                if let Some(seen) = &mut m.walls_by_phase {
                    seen.refresh_ghosts(p, &w.ghost_maps, hydrostatic);
                }
            }
            Pass::Normals => {
                let st = m.surface_tension.as_mut().expect("normals need the module");
                st.compute_normals(p, &w.neighbours, &w.ghost_maps);
            }
            Pass::Curvature => {
                let st = m.surface_tension.as_ref().expect("curvature needs it");
                st.compute_curvature(p, &w.neighbours);
            }
            Pass::Momentum => {
                let tension = m.surface_tension.as_ref().map(|st| st.force(p));
                let (kernel, terms) = (&cfg.kernel, &cfg.momentum);
                match self.split {
                    ForceSplit::SlowOnly => momentum::slow_accelerations(
                        p,
                        &w.neighbours,
                        kernel,
                        terms,
                        tension,
                        &mut w.acc,
                    ),
                    ForceSplit::All => momentum::accelerations(
                        p,
                        &w.neighbours,
                        kernel,
                        terms,
                        tension,
                        m.walls_by_phase.as_ref(),
                        &mut w.acc,
                    ),
                }
            }
            Pass::AcousticForce => {
                resize_exact(&mut w.acoustic_acc, n, Vec2::ZERO);
                let ordering = w.transport.as_mut().map(|sums| {
                    resize_exact(sums, n, Vec2::ZERO);
                    &mut sums[..]
                });
                momentum::acoustic_accelerations(
                    p,
                    &w.neighbours,
                    &cfg.kernel,
                    &cfg.momentum,
                    m.walls_by_phase.as_ref(),
                    &mut w.acoustic_acc,
                    ordering,
                );
                if m.openings.is_some() {
                    hold_buffers(&p.kind[..n], &mut w.acoustic_acc);
                }
            }
            Pass::TransposeShear => {
                let transpose = m.transpose.as_mut().expect("the term is on");
                transpose.compute(p, &w.neighbours);
                (&mut w.acc[..], &transpose.force[..])
                    .into_par_iter()
                    .zip((&p.number_density[..n], &p.mass[..n]))
                    .for_each(|((a, f), (sigma, mass))| *a += *f / (mass * sigma));
            }
            Pass::Temperature => {
                let thermal = m.thermal.as_mut().expect("the module is on");
                thermal.update_temperatures(p, &w.ghost_maps);
            }
            Pass::Buoyancy => {
                let thermal = m.thermal.as_ref().expect("the module is on");
                thermal.add_buoyancy(p, cfg.momentum.gravity, &mut w.acc);
            }
            Pass::Conduction => {
                let thermal = m.thermal.as_mut().expect("the module is on");
                thermal.conduct(p, &w.neighbours);
            }
            Pass::BufferPressure => {
                let openings = m.openings.as_ref().expect("openings are on");
                let fluid = FluidAround {
                    neighbours: &w.neighbours,
                    kernel: &cfg.kernel,
                };
                openings.set_buffer_pressure(p, &fluid, &self.set_points.outlet);
            }
        }
    }

    /// The acoustic limit at CFL number `cfl` and flow speed `u`.
    pub(super) fn acoustic_limit_at(&self, cfl: Real, u: Real) -> TimeStepLimit {
        TimeStepLimit {
            name: "acoustic",
            dt: cfl * self.cfg.kernel.h() / (self.max_sound_speed + u),
        }
    }

    /// The predictor–corrector's stable step at flow speed `u`: the tightest of the acoustic
    /// limit at `numerics.cfl` and the fixed ones.
    pub(super) fn predictor_corrector_step(&self, u: Real) -> Real {
        let limits = self.fixed_limits.iter().map(|l| l.dt);
        limits.fold(self.acoustic_limit_at(self.cfg.cfl, u).dt, Real::min)
    }

    /// The flow speed of the CFL limits: the fastest particle, at least `U_max`.
    pub(super) fn flow_speed(&self, p: &Particles) -> Real {
        let fastest = p.vel[..p.n_fluid]
            .par_iter()
            .map(|v| v.length())
            .reduce(|| 0.0, Real::max);
        self.cfg.characteristic_velocity.max(fastest)
    }

    /// Inflow and outflow of the step just taken (the clock already at its end): particles
    /// created at inlets, removed at outlets, and buffers that change sides (before the
    /// domain check and the rebuild).
    pub(super) fn pass_openings(&mut self, state: &mut State, dt: f64) {
        let Some(openings) = &mut self.modules.openings else {
            return;
        };
        let started = Instant::now();
        let p = &mut state.particles;
        let before = p.n_fluid;
        let (inflow, outflow) = openings.ramped(
            &self.set_points.inlet,
            &self.set_points.outlet,
            state.clock.time,
        );
        let report = openings.advance(p, &inflow, &outflow, dt);
        if report.created + report.removed > 0 {
            self.work.lists_stale = true;
        }
        if report.created > 0
            && let Some(thermal) = &self.modules.thermal
        {
            // They arrive at the reference temperature (an inlet temperature comes later).
            let n = p.n_fluid;
            let t = thermal.config().reference_temperature;
            thermal.set_temperature(p, n - report.created..n, t);
        }
        debug_assert_eq!(p.n_fluid, before + report.created - report.removed);
        self.last_openings = report;
        self.counters.add(Stage::Openings, started);
    }

    /// Turns back fluid particles that crossed a mirror side within the kernel's reach
    /// (after the openings took those leaving through an outlet).
    pub(super) fn reflect_at_mirrors(&mut self, state: &mut State) {
        let started = Instant::now();
        let p = &mut state.particles;
        let n = p.n_fluid;
        let reflected = self.cfg.boundaries.reflect_at_mirrors(
            &mut p.pos[..n],
            &mut p.vel[..n],
            self.cfg.kernel.h(),
        );
        if reflected > 0 {
            if self.counters.mirror_reflections == 0 {
                tracing::warn!(
                    "t = {:.6} s: a particle crossed a mirror side and was reflected back \
                     (counted in the run summary)",
                    state.clock.time
                );
            }
            self.counters.mirror_reflections += reflected as u64;
        }
        self.counters.add(Stage::Integrate, started);
    }

    /// Solid particles that have fully melted join the fluid (before the lists are rebuilt
    /// on the new layout).
    pub(super) fn melt(&mut self, state: &mut State) {
        let Some(thermal) = &self.modules.thermal else {
            return;
        };
        if !thermal.config().melts() {
            return;
        }
        let started = Instant::now();
        let p = &mut state.particles;
        let melted = thermal.melted(p);
        if !melted.is_empty() {
            p.clear_ghosts();
            self.work.lists_stale = true;
            p.melt(&melted);
            let t = state.clock.time;
            tracing::debug!("t = {t:.6} s: {} solid particles melted", melted.len());
        }
        self.counters.add(Stage::Melting, started);
    }

    /// Positions and velocities finite and inside the domain (before lists are built on
    /// them).
    pub(super) fn check_kinematics(&mut self, state: &State) -> Result<(), SimError> {
        let started = Instant::now();
        let p = &state.particles;
        let boundaries = &self.cfg.boundaries;
        let bad = (0..p.n_fluid).into_par_iter().find_first(|&i| {
            !p.pos[i].is_finite() || !p.vel[i].is_finite() || !boundaries.contains(p.pos[i])
        });
        self.counters.add(Stage::Health, started);
        let Some(i) = bad else { return Ok(()) };
        let (step, time, id) = (state.clock.step, state.clock.time, p.id[i]);
        let (x, v) = (p.pos[i], p.vel[i]);
        Err(if !x.is_finite() {
            non_finite(state, i, "position", format!("{x}"))
        } else if !v.is_finite() {
            non_finite(state, i, "velocity", format!("{v}"))
        } else {
            SimError::LeftDomain {
                step,
                time,
                id,
                x: x.x as f64,
                y: x.y as f64,
            }
        })
    }

    /// Density and pressure of the new state finite, density within its bound.
    pub(super) fn check_fields(&mut self, state: &State) -> Result<(), SimError> {
        let started = Instant::now();
        let p = &state.particles;
        let bound = self.cfg.max_density_error;
        // Buffers are not bounded: an outlet's last rows close on their own mirror images.
        let bad = (0..p.n_fluid).into_par_iter().find_first(|&i| {
            !p.number_density[i].is_finite()
                || !p.pressure[i].is_finite()
                || (self.density_error(p, i) > bound && p.kind[i] != ParticleKind::Buffer)
        });
        self.counters.add(Stage::Health, started);
        let Some(i) = bad else { return Ok(()) };
        let (step, time, id) = (state.clock.step, state.clock.time, p.id[i]);
        Err(if !p.number_density[i].is_finite() {
            non_finite(state, i, "density", format!("{}", p.number_density[i]))
        } else if !p.pressure[i].is_finite() {
            non_finite(state, i, "pressure", format!("{}", p.pressure[i]))
        } else {
            let phase = self.cfg.phases[p.phase[i] as usize].name.clone();
            SimError::DensityError {
                step,
                time,
                id,
                phase,
                error: self.density_error(p, i) as f64,
                bound: bound as f64,
            }
        })
    }

    /// `|ρ_i/ρ0 - 1|` of particle `i`.
    pub(super) fn density_error(&self, p: &Particles, i: usize) -> Real {
        let ph = &self.cfg.phases[p.phase[i] as usize];
        (p.density(i) / ph.rest_density - 1.0).abs()
    }

    /// Bytes held by the modules' storage and the workspace (capacities).
    pub(super) fn heap_bytes(&self) -> usize {
        let work = |v: &Vec<Vec2>| v.capacity() * size_of::<Vec2>();
        let (m, w) = (&self.modules, &self.work);
        w.neighbours.heap_bytes()
            + work(&w.acc)
            + work(&w.list_pos)
            + w.ghost_maps.capacity() * size_of::<GhostMap>()
            + m.surface_tension.as_ref().map_or(0, |s| s.heap_bytes())
            + m.transpose.as_ref().map_or(0, |t| work(&t.force))
            + m.thermal.as_ref().map_or(0, Thermal::heap_bytes)
            + w.transport.as_ref().map_or(0, work)
            + self
                .cfg
                .shifting
                .as_ref()
                .map_or(0, |s| work(&s.displacement))
            + (w.order.capacity() + w.order_counts.capacity()) * 4
            + work(&w.acoustic_acc)
    }
}

/// The error for particle `i`'s non-finite `quantity`.
fn non_finite(state: &State, i: usize, quantity: &'static str, value: String) -> SimError {
    SimError::NonFinite {
        step: state.clock.step,
        time: state.clock.time,
        id: state.particles.id[i],
        quantity,
        value,
    }
}

/// Zeroes `values` (an acceleration or a displacement per fluid-run particle) of the buffer
/// particles, which move at their opening's prescribed velocity only.
pub(super) fn hold_buffers(kind: &[ParticleKind], values: &mut [Vec2]) {
    (kind, values).into_par_iter().for_each(|(k, v)| {
        if *k == ParticleKind::Buffer {
            *v = Vec2::ZERO;
        }
    });
}

/// The step limits that do not depend on the state, one per module that imposes one:
/// gravity, surface tension, viscosity and heat diffusion (the tightest over the phases).
fn fixed_time_step_limits(cfg: &SolverConfig, thermal: Option<&Thermal>) -> Vec<TimeStepLimit> {
    let h = cfg.kernel.h();
    let mut limits = Vec::new();
    let g = cfg.momentum.gravity.length();
    if g > 0.0 {
        limits.push(TimeStepLimit {
            name: "gravity",
            dt: 0.25 * (h / g).sqrt(),
        });
    }
    if let Some(SurfaceTensionParams { sigma, .. }) = &cfg.surface_tension {
        // The capillary wave of each interface, with the mean density of its two phases
        // (Brackbill, Kothe & Zemach 1992); the tightest sets it.
        let rho: Vec<Real> = cfg.phases.iter().map(|p| p.rest_density).collect();
        let dt = (0..rho.len())
            .flat_map(|a| (a..rho.len()).map(move |b| (a, b)))
            .map(|(a, b)| (0.5 * (rho[a] + rho[b]), sigma.get(a as u8, b as u8)))
            .filter(|&(_, sigma)| sigma > 0.0)
            .map(|(rho, sigma)| 0.5 * (rho * h * h * h / (2.0 * PI * sigma)).sqrt())
            .fold(Real::INFINITY, Real::min);
        if dt.is_finite() {
            limits.push(TimeStepLimit {
                name: "surface_tension",
                dt,
            });
        }
    }
    if let Some(viscosity) = &cfg.momentum.viscosity {
        let dt = cfg
            .phases
            .iter()
            .filter(|p| p.viscosity > 0.0)
            .map(|p| viscosity.step_factor() * (0.125 * p.rest_density * h * h / p.viscosity))
            .fold(Real::INFINITY, Real::min);
        if dt.is_finite() {
            limits.push(TimeStepLimit {
                name: "viscosity",
                dt,
            });
        }
    }
    if let Some(thermal) = thermal {
        // The diffusion number α dt / h² ≤ 0.125, as for viscosity.
        let rho: Vec<Real> = cfg.phases.iter().map(|p| p.rest_density).collect();
        let dt = 0.125 * h * h * thermal.min_diffusion_time_factor(&rho);
        if dt.is_finite() {
            limits.push(TimeStepLimit {
                name: "diffusion",
                dt,
            });
        }
    }
    limits
}
