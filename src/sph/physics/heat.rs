//! Heat: conduction between every particle that carries a temperature (Cleary & Monaghan's
//! form with the harmonic pair conductivity), enthalpy per particle with melting
//! ([`enthalpy`](super::enthalpy)), walls and box sides held at a temperature (heater zones,
//! fixed) or adiabatic, and Boussinesq buoyancy.
//!
//! `dh_i/dt = (1/ρ_i) Σ_j V_j K_ij (T_i - T_j) (r_ij · ∇_i W_ij)/(r² + (εh)²)`,
//! `K_ij = 4 k_i k_j/(k_i + k_j)`. Each pair term appears with opposite signs in `i` and `j`
//! (with `m_i/ρ_i = V_i`), so the sum of `m h` over the particles changes only through what
//! held walls and sides let in: an adiabatic box keeps its energy to round-off.
//!
//! Boundaries. A box side held at `T_w` gives its mirror ghosts `2 T_w - T_source` (the
//! method of images: the wall sits midway at `T_w`); an adiabatic side copies the source's
//! temperature (no flux). A corner ghost composes the two reflections. A wall particle held
//! at a temperature (zone or fixed) pairs with the fluid by its own phase's conductivity; an
//! adiabatic one has conductivity 0 and so no pair flux.
//!
//! Solid particles (the solid kind, fixed like walls) conduct and hold enthalpy; once fully
//! melted the solver turns them into fluid of the same phase (see `Solver::step`).

use super::enthalpy::ThermalLaw;
use crate::real::{Real, Vec2};
use crate::sph::boundary::Boundaries;
use crate::sph::fields::{
    FieldId, FieldSpec, FieldType, GhostMap, GhostRule, ParticleKind, Role, resize_exact,
};
use crate::sph::{neighbours::NeighbourList, particles::Particles};
use rayon::prelude::*;

/// `ε` of the conduction denominator `r² + (εh)²`.
pub const EPSILON: Real = 0.01;

/// No zone (a value in the per-particle zone index).
const NO_ZONE: u16 = u16::MAX;

const ENTHALPY: FieldSpec = FieldSpec {
    name: "enthalpy",
    ty: FieldType::Real,
    role: Role::State,
    ghosts: GhostRule::None,
    export: &[],
};
const TEMPERATURE: FieldSpec = FieldSpec {
    name: "temperature",
    ty: FieldType::Real,
    role: Role::Scratch,
    ghosts: GhostRule::Copy,
    export: &["temperature"],
};
const CONDUCTIVITY: FieldSpec = FieldSpec {
    name: "conductivity",
    ty: FieldType::Real,
    role: Role::Scratch,
    ghosts: GhostRule::Copy,
    export: &[],
};
const LIQUID_FRACTION: FieldSpec = FieldSpec {
    name: "liquid_fraction",
    ty: FieldType::Real,
    role: Role::Scratch,
    ghosts: GhostRule::None,
    export: &["liquid_fraction"],
};

/// Where a heater zone acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ZoneRegion {
    /// The mirror ghosts across box side `side` (`[left, right, bottom, top]`), optionally
    /// only where the source's coordinate along the side lies in `range`.
    Side {
        /// Side index.
        side: usize,
        /// `(from, to)` along the side (x for bottom and top, y for left and right).
        range: Option<(Real, Real)>,
    },
    /// The wall particles whose [`WallHeat`] names this zone.
    Walls,
}

/// A named heater zone.
#[derive(Clone, Debug, PartialEq)]
pub struct HeaterZone {
    /// Name from the scene (`[heater.NAME]`).
    pub name: String,
    /// Where it acts.
    pub region: ZoneRegion,
    /// Temperature until a set point arrives, in K.
    pub initial_temperature: Real,
}

/// What a wall particle does thermally.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallHeat {
    /// No heat crosses it.
    Adiabatic,
    /// Held at this temperature in K.
    Fixed(Real),
    /// Held at heater zone `k`'s temperature.
    Zone(u16),
}

/// The thermal module's settings, from the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct ThermalConfig {
    /// One law per phase.
    pub laws: Vec<ThermalLaw>,
    /// Heater zones, in the scene's name order (the set points' order).
    pub zones: Vec<HeaterZone>,
    /// Box sides held at a fixed temperature where no zone covers them; `None`: adiabatic.
    pub side_temperature: [Option<Real>; 4],
    /// One entry per wall particle (the `[[wall]]` ones, in wall order).
    pub walls: Vec<WallHeat>,
    /// Reference temperature of the Boussinesq buoyancy in K.
    pub reference_temperature: Real,
    /// Initial temperature of each real particle (fluid, then walls, then solids) in K:
    /// taken by [`Thermal::new`].
    pub initial_temperature: Vec<Real>,
}

impl ThermalConfig {
    /// True when some phase feels buoyancy from temperature.
    pub fn buoyant(&self) -> bool {
        self.laws.iter().any(|l| l.expansion != 0.0)
    }

    /// True when some phase can melt.
    pub fn melts(&self) -> bool {
        self.laws.iter().any(|l| l.melting.is_some())
    }
}

/// The thermal module: its fields in the particles and its work arrays.
#[derive(Clone, Debug)]
pub struct Thermal {
    cfg: ThermalConfig,
    boundaries: Boundaries,
    eps_h2: Real,
    zone_temperature: Vec<Real>,
    enthalpy: FieldId<Real>,
    temperature: FieldId<Real>,
    conductivity: FieldId<Real>,
    liquid_fraction: Option<FieldId<Real>>,
    /// The zone a particle's (or ghost's) held temperature comes from, or `NO_ZONE`.
    zone_of: Vec<u16>,
    /// `dh/dt` of every real particle (0 for walls).
    rate: Vec<Real>,
    /// Enthalpy at the start of the step.
    start: Vec<Real>,
    /// Mass of the solids at the start of the run.
    initial_solid_mass: f64,
}

impl Thermal {
    /// Adds the thermal fields to `p`, with each real particle's enthalpy from its initial
    /// temperature (taken out of `cfg`).
    pub fn new(
        cfg: &mut ThermalConfig,
        boundaries: Boundaries,
        h: Real,
        p: &mut Particles,
    ) -> Self {
        let initial = std::mem::take(&mut cfg.initial_temperature);
        let n = p.len();
        assert_eq!(
            initial.len(),
            p.n_real(),
            "one initial temperature per particle"
        );
        let enthalpy = p.extra.add(ENTHALPY, n);
        let temperature = p.extra.add(TEMPERATURE, n);
        let conductivity = p.extra.add(CONDUCTIVITY, n);
        let liquid_fraction = cfg.melts().then(|| p.extra.add(LIQUID_FRACTION, n));
        let h_values: Vec<Real> = initial
            .iter()
            .zip(&p.phase)
            .map(|(&t, &ph)| cfg.laws[ph as usize].enthalpy(t))
            .collect();
        p.extra.get_mut(enthalpy)[..h_values.len()].copy_from_slice(&h_values);
        let mut thermal = Thermal {
            zone_temperature: cfg.zones.iter().map(|z| z.initial_temperature).collect(),
            cfg: cfg.clone(),
            boundaries,
            eps_h2: (EPSILON * h).powi(2),
            enthalpy,
            temperature,
            conductivity,
            liquid_fraction,
            zone_of: Vec::new(),
            rate: Vec::new(),
            start: Vec::new(),
            initial_solid_mass: 0.0,
        };
        thermal.initial_solid_mass = thermal.solid_mass(p);
        thermal
    }

    /// Mass of the solids at the start of the run, in kg per metre of depth.
    pub fn initial_solid_mass(&self) -> f64 {
        self.initial_solid_mass
    }

    /// The settings in use.
    pub fn config(&self) -> &ThermalConfig {
        &self.cfg
    }

    /// The heater zones' temperatures now, in zone order.
    pub fn zone_temperatures(&self) -> &[Real] {
        &self.zone_temperature
    }

    /// Sets the heater zones' temperatures (the controller's set points, ramps applied).
    pub fn set_zone_temperatures(&mut self, t: &[f64]) {
        for (z, &t) in self.zone_temperature.iter_mut().zip(t) {
            *z = t as Real;
        }
    }

    /// Temperatures of every particle (ghosts included).
    pub fn temperatures<'a>(&self, p: &'a Particles) -> &'a [Real] {
        p.extra.get(self.temperature)
    }

    /// Enthalpies of the real particles.
    pub fn enthalpies<'a>(&self, p: &'a Particles) -> &'a [Real] {
        p.extra.get(self.enthalpy)
    }

    /// Sets the enthalpy of the real particles in `range` to that of temperature `t` (for
    /// inserted particles, which arrive without one).
    pub fn set_temperature(&self, p: &mut Particles, range: std::ops::Range<usize>, t: Real) {
        let phases: Vec<u8> = p.phase[range.clone()].to_vec();
        let h = p.extra.get_mut(self.enthalpy);
        for (i, ph) in range.zip(phases) {
            h[i] = self.cfg.laws[ph as usize].enthalpy(t);
        }
    }

    /// The temperature pass: `T`, liquid fraction and conductivity of every real particle
    /// from its enthalpy (walls from what holds them), then of every ghost by its side.
    pub fn update_temperatures(&mut self, p: &mut Particles, maps: &[GhostMap]) {
        let (n_fluid, n_real) = (p.n_fluid, p.n_real());
        let walls_end = n_fluid + self.cfg.walls.len();
        let mut temperature = p.extra.take(self.temperature);
        let mut conductivity = p.extra.take(self.conductivity);
        let mut fraction = self.liquid_fraction.map(|id| p.extra.take(id));
        resize_exact(&mut self.zone_of, p.len(), NO_ZONE);
        let h = p.extra.get(self.enthalpy);
        let laws = &self.cfg.laws;
        let zone_t = &self.zone_temperature;
        let walls = &self.cfg.walls;
        let state = |i: usize| -> (Real, Real, Real, u16) {
            let law = &laws[p.phase[i] as usize];
            if (n_fluid..walls_end).contains(&i) {
                let k = law.conductivity_at(1.0);
                return match walls[i - n_fluid] {
                    WallHeat::Adiabatic => (0.0, 0.0, 1.0, NO_ZONE),
                    WallHeat::Fixed(t) => (t, k, 1.0, NO_ZONE),
                    WallHeat::Zone(z) => (zone_t[z as usize], k, 1.0, z),
                };
            }
            let (t, f) = law.state(h[i]);
            (t, law.conductivity_at(f), f, NO_ZONE)
        };
        (
            &mut temperature[..n_real],
            &mut conductivity[..n_real],
            &mut self.zone_of[..n_real],
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (t, k, zone))| {
                let s = state(i);
                (*t, *k, *zone) = (s.0, s.1, s.3);
            });
        if let Some(f) = fraction.as_mut() {
            f[..n_real]
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, f)| *f = state(i).2);
        }
        for (g, map) in maps.iter().enumerate() {
            let src = map.source as usize;
            let (mut t, mut zone) = (temperature[src], self.zone_of[src]);
            for side in self.boundaries.mirror_sides(map).into_iter().flatten() {
                let along = p.pos[src][1 - side / 2];
                if let Some((held, z)) = self.held_side(side, along) {
                    t = 2.0 * held - t;
                    if z != NO_ZONE {
                        zone = z;
                    }
                }
            }
            temperature[n_real + g] = t;
            conductivity[n_real + g] = conductivity[src];
            self.zone_of[n_real + g] = zone;
        }
        p.extra.put(self.temperature, temperature);
        p.extra.put(self.conductivity, conductivity);
        if let (Some(id), Some(f)) = (self.liquid_fraction, fraction) {
            p.extra.put(id, f);
        }
    }

    /// The temperature side `side` holds at coordinate `along` (and the zone holding it), or
    /// `None` where it is adiabatic.
    fn held_side(&self, side: usize, along: Real) -> Option<(Real, u16)> {
        let zone = self.cfg.zones.iter().position(|z| match z.region {
            ZoneRegion::Side { side: s, range } => {
                s == side && range.is_none_or(|(a, b)| along >= a && along <= b)
            }
            ZoneRegion::Walls => false,
        });
        match zone {
            Some(z) => Some((self.zone_temperature[z], z as u16)),
            None => self.cfg.side_temperature[side].map(|t| (t, NO_ZONE)),
        }
    }

    /// The pair term `V_i V_j K_ij (T_i - T_j) F_ij` summed into `m_i dh_i/dt` by `f(j, term)`.
    #[inline]
    fn for_each_pair(
        &self,
        p: &Particles,
        nl: &NeighbourList,
        i: usize,
        mut f: impl FnMut(usize, Real),
    ) {
        let t = p.extra.get(self.temperature);
        let k = p.extra.get(self.conductivity);
        let (ti, ki, pi) = (t[i], k[i], p.pos[i]);
        let vol_i = 1.0 / p.number_density[i];
        for (j, factor) in nl.pairs(i) {
            let kj = k[j];
            if factor == 0.0 || ki + kj == 0.0 {
                continue;
            }
            let r2 = (pi - p.pos[j]).length_squared();
            let pair_k = 4.0 * ki * kj / (ki + kj);
            let vol_j = 1.0 / p.number_density[j];
            f(
                j,
                vol_i * vol_j * pair_k * (ti - t[j]) * factor * r2 / (r2 + self.eps_h2),
            );
        }
    }

    /// The conduction pass: `dh/dt` of every fluid and solid particle.
    pub fn conduct(&mut self, p: &Particles, nl: &NeighbourList) {
        let mut rate = std::mem::take(&mut self.rate);
        resize_exact(&mut rate, p.n_real(), 0.0);
        rate.par_iter_mut().enumerate().for_each(|(i, rate)| {
            let mut sum = 0.0;
            if p.kind[i] != ParticleKind::Wall {
                self.for_each_pair(p, nl, i, |_, q| sum += q);
            }
            *rate = sum / p.mass[i];
        });
        self.rate = rate;
    }

    /// Remembers the enthalpies at the start of a step.
    pub fn begin_step(&mut self, p: &Particles) {
        self.start.clear();
        self.start
            .extend_from_slice(&p.extra.get(self.enthalpy)[..p.n_real()]);
    }

    /// `h = h(start) + dh/dt · dt` for every real particle (the predictor with `dt/2`, the
    /// corrector with `dt`, each with the rate of its evaluation).
    pub fn advance(&self, p: &mut Particles, dt: Real) {
        let h = p.extra.get_mut(self.enthalpy);
        (&mut h[..self.start.len()], &self.start[..], &self.rate[..])
            .into_par_iter()
            .for_each(|(h, h0, rate)| *h = h0 + rate * dt);
    }

    /// Adds the Boussinesq buoyancy `-β (T - T_ref) g` to the fluid's accelerations.
    pub fn add_buoyancy(&self, p: &Particles, gravity: Vec2, acc: &mut [Vec2]) {
        let t = p.extra.get(self.temperature);
        let t_ref = self.cfg.reference_temperature;
        let laws = &self.cfg.laws;
        acc.par_iter_mut().enumerate().for_each(|(i, a)| {
            let beta = laws[p.phase[i] as usize].expansion;
            if beta != 0.0 {
                *a -= gravity * (beta * (t[i] - t_ref));
            }
        });
    }

    /// Indices of the solid particles that have fully melted, ascending.
    pub fn melted(&self, p: &Particles) -> Vec<usize> {
        let h = p.extra.get(self.enthalpy);
        (p.n_fluid..p.n_real())
            .filter(|&i| {
                p.kind[i] == ParticleKind::Solid
                    && self.cfg.laws[p.phase[i] as usize].state(h[i]).1 >= 1.0
            })
            .collect()
    }

    /// The heat flow into the fluid and solids from each heater zone, in W per metre of
    /// depth (sums in particle order: the same for any thread count).
    pub fn zone_heat_flows(&self, p: &Particles, nl: &NeighbourList) -> Vec<f64> {
        let mut flow = vec![0.0; self.cfg.zones.len()];
        if flow.is_empty() || self.zone_of.len() < p.len() {
            return flow;
        }
        for i in 0..p.n_real() {
            if p.kind[i] == ParticleKind::Wall {
                continue;
            }
            self.for_each_pair(p, nl, i, |j, q| {
                let z = self.zone_of[j];
                if z != NO_ZONE {
                    // q is i's gain from j (m_i dh_i/dt = Σ_j q).
                    flow[z as usize] += q as f64;
                }
            });
        }
        flow
    }

    /// Per heater zone, measured from the particles: the mean temperature of what holds it
    /// (its wall particles; across a box side, the wall midway between each mirror image and
    /// its source, `(T_image + T_source) / 2`), and the mass-weighted mean temperature of the
    /// fluid and solid particles with a neighbour it holds; NaN where there is none. Sums in
    /// particle order: the same for any thread count.
    pub fn zone_measured_temperatures(
        &self,
        p: &Particles,
        nl: &NeighbourList,
        maps: &[GhostMap],
    ) -> Vec<[f64; 2]> {
        let zones = self.cfg.zones.len();
        let mut held = vec![(0.0f64, 0usize); zones];
        let mut near = vec![(0.0f64, 0.0f64); zones];
        if zones == 0 || self.zone_of.len() < p.len() {
            return vec![[f64::NAN; 2]; zones];
        }
        let t = p.extra.get(self.temperature);
        let n_real = p.n_real();
        for (j, &z) in self.zone_of.iter().enumerate().take(p.len()) {
            if z == NO_ZONE {
                continue;
            }
            let wall = match j.checked_sub(n_real) {
                None => t[j] as f64,
                Some(g) => 0.5 * (t[j] + t[maps[g].source as usize]) as f64,
            };
            held[z as usize].0 += wall;
            held[z as usize].1 += 1;
        }
        let mut touched = vec![false; zones];
        for i in 0..n_real {
            if p.kind[i] == ParticleKind::Wall {
                continue;
            }
            touched.fill(false);
            for &j in nl.of(i) {
                let z = self.zone_of[j as usize];
                if z != NO_ZONE {
                    touched[z as usize] = true;
                }
            }
            for (z, _) in touched.iter().enumerate().filter(|(_, t)| **t) {
                near[z].0 += p.mass[i] as f64 * t[i] as f64;
                near[z].1 += p.mass[i] as f64;
            }
        }
        let mean = |sum: f64, weight: f64| if weight > 0.0 { sum / weight } else { f64::NAN };
        held.iter()
            .zip(&near)
            .map(|(h, n)| [mean(h.0, h.1 as f64), mean(n.0, n.1)])
            .collect()
    }

    /// `Σ m h` over the fluid and solid particles, in J per metre of depth.
    pub fn thermal_energy(&self, p: &Particles) -> f64 {
        let h = p.extra.get(self.enthalpy);
        (0..p.n_real())
            .filter(|&i| p.kind[i] != ParticleKind::Wall)
            .map(|i| p.mass[i] as f64 * h[i] as f64)
            .sum()
    }

    /// `Σ f m` over the particles of phases that melt (their liquid fraction times mass,
    /// whether still solid or not), in kg per metre of depth.
    pub fn melted_mass(&self, p: &Particles) -> f64 {
        let h = p.extra.get(self.enthalpy);
        (0..p.n_real())
            .filter(|&i| p.kind[i] != ParticleKind::Wall)
            .filter_map(|i| {
                let law = &self.cfg.laws[p.phase[i] as usize];
                law.melting.map(|_| law.state(h[i]).1 * p.mass[i])
            })
            .map(|m| m as f64)
            .sum()
    }

    /// Mass of the solid particles, in kg per metre of depth.
    pub fn solid_mass(&self, p: &Particles) -> f64 {
        (p.n_fluid..p.n_real())
            .filter(|&i| p.kind[i] == ParticleKind::Solid)
            .map(|i| p.mass[i] as f64)
            .sum()
    }

    /// The smallest `ρ c / k` over the phases' states at their rest densities, for the
    /// diffusion-number step limit.
    pub fn min_diffusion_time_factor(&self, rest_density: &[Real]) -> Real {
        self.cfg
            .laws
            .iter()
            .zip(rest_density)
            .map(|(law, &rho)| 1.0 / law.max_diffusivity(rho))
            .fold(Real::INFINITY, Real::min)
    }

    /// Bytes of the work arrays.
    pub fn heap_bytes(&self) -> usize {
        (self.rate.capacity() + self.start.capacity()) * size_of::<Real>()
            + self.zone_of.capacity() * 2
    }
}
