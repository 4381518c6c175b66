//! From a validated scene to a solver configuration and the initial particles.

use super::validate::OpeningLine;
use super::{Body, OutletSpec, Scene, SceneError, Side, WallSlip};
use crate::real::{Real, Vec2, real, vec2};
use crate::sph::boundary::{Boundaries, SideKind};
use crate::sph::eos::{self, SoundSpeedInputs, Tait};
use crate::sph::fields::ParticleKind;
use crate::sph::kernel::Kernel;
use crate::sph::particles::{Particles, PhaseProps};
use crate::sph::physics::enthalpy::{Melting, ThermalLaw};
use crate::sph::physics::heat::{HeaterZone, ThermalConfig, WallHeat, ZoneRegion};
use crate::sph::physics::momentum::MomentumTerms;
use crate::sph::physics::openings::{
    InflowSetPoint, InletConfig, OpeningsConfig, OutletConfig, OutletControl, OutletSetPoint,
    Segment, inlet_profile,
};
use crate::sph::physics::pressure_gradient::BackgroundIn;
use crate::sph::physics::repulsion::{Repulsion, RepulsionPressure};
use crate::sph::physics::shifting::Shifting;
use crate::sph::physics::surface_tension::SurfaceTensionParams;
use crate::sph::physics::viscosity::PairViscosity;
use crate::sph::physics::walls::Walls;
use crate::sph::solver::SolverConfig;
use rand::{RngExt, SeedableRng};

/// A scene turned into what the solver needs.
pub struct BuiltScene {
    /// Solver configuration.
    pub config: SolverConfig,
    /// Initial particles (lattice filled by the bodies, jittered if asked).
    pub particles: Particles,
    /// Phase names by phase index.
    pub phase_names: Vec<String>,
}

impl Body {
    /// True when `p` lies in the body; `droplets` are its generated discs, if it has them.
    fn contains(&self, p: [f64; 2], droplets: &[super::Circle]) -> bool {
        let in_circle = |c: &super::Circle| {
            let (dx, dy) = (p[0] - c.center[0], p[1] - c.center[1]);
            dx * dx + dy * dy <= c.radius * c.radius
        };
        if let Some(r) = &self.rectangle {
            return r.contains(p);
        }
        if let Some(s) = &self.square {
            let h = 0.5 * s.side;
            return (p[0] - s.center[0]).abs() <= h && (p[1] - s.center[1]).abs() <= h;
        }
        if let Some(c) = &self.circle {
            return in_circle(c);
        }
        if let Some(e) = &self.ellipse {
            return e.contains(p);
        }
        if let Some(poly) = &self.polygon {
            return super::polygon_contains(poly, p);
        }
        droplets.iter().any(in_circle)
    }
}

impl Scene {
    /// The particle spacing actually used: `numerics.dx` rounded so that the domain width
    /// holds a whole number of particles (the height must then too).
    pub fn effective_dx(&self) -> Result<f64, SceneError> {
        let size = [
            self.domain.max[0] - self.domain.min[0],
            self.domain.max[1] - self.domain.min[1],
        ];
        let nx = (size[0] / self.numerics.dx).round().max(1.0);
        let dx = size[0] / nx;
        let ny = size[1] / dx;
        if (ny - ny.round()).abs() > 1e-6 * ny {
            return Err(SceneError::Invalid {
                file: self.file_label(),
                key: "numerics.dx".into(),
                value: self.numerics.dx.to_string(),
                allowed: format!(
                    "the domain {} x {} must hold whole numbers of particles; with {nx} across, Δx = {dx} gives {ny:.3} rows",
                    size[0], size[1]
                ),
            });
        }
        Ok(dx)
    }

    /// Builds the solver configuration and the initial particles.
    pub fn build(&self) -> Result<BuiltScene, SceneError> {
        let dx = self.effective_dx()?;
        let phase_names = self.phase_names();
        let specs: Vec<_> = self.phase.values().collect();
        let heavy = (0..specs.len())
            .max_by(|&a, &b| specs[a].density.total_cmp(&specs[b].density))
            .expect("phases");
        let lightest = specs
            .iter()
            .map(|p| p.density)
            .fold(f64::INFINITY, f64::min);
        let sigma = self.surface_tension_coefficient();
        let gravity = self.gravity_vector();
        let ch = &self.characteristic;

        let inputs = SoundSpeedInputs {
            velocity: real(ch.velocity),
            gravity: gravity.map_or(0.0, |g| vec2(g).length()),
            length: real(ch.length),
            surface_tension: real(sigma.unwrap_or(0.0)),
            radius: real(ch.radius),
        };
        let rho_h = real(specs[heavy].density);
        let gamma_h = real(specs[heavy].eos_exponent);
        let c_heavy = self
            .eos
            .sound_speed
            .or(specs[heavy].sound_speed)
            .map(real)
            .unwrap_or_else(|| eos::heavy_sound_speed(&inputs, rho_h));
        let background = match self.eos.background_pressure {
            Some(pb) => real(pb),
            None => match sigma {
                Some(s) => eos::background_pressure(
                    real(self.eos.background_alpha),
                    rho_h,
                    real(lightest),
                    real(s),
                    real(ch.radius),
                ),
                None => 0.0,
            },
        };

        // A choice that only means something with a background pressure, where there is none.
        let without_background = |key: &str, value: String| SceneError::Invalid {
            file: self.file_label(),
            key: key.into(),
            value,
            allowed: "needs a background pressure: it is 0 here (set eos.background_pressure, \
                      or surface tension for Eq 9)"
                .into(),
        };
        if background == 0.0 {
            if let Some(asked) = self.eos.background_in.filter(|b| b.out_of_gradient()) {
                let value = toml::Value::try_from(asked)
                    .map_or_else(|_| String::new(), |tag| tag.to_string());
                return Err(without_background("eos.background_in", value));
            }
            if self
                .repulsion
                .as_ref()
                .is_some_and(|r| r.enabled && r.pressure == Some(RepulsionPressure::Background))
            {
                return Err(without_background(
                    "repulsion.pressure",
                    "background".into(),
                ));
            }
        }
        let placement = self.eos.placement(background);
        self.warn_of_tension_under_the_lid(
            background,
            placement,
            c_heavy,
            (specs[heavy].density, specs[heavy].viscosity),
            dx,
        );

        let mut phases = Vec::new();
        let mut eos_list = Vec::new();
        // Fitted to the particles' lattice, so that the discrete gradient's first moment is
        // exact there, and each particle's mass makes the summation density its phase's rest
        // density: the undisturbed lattice is a state of rest whatever the kernel's lattice
        // error.
        let kernel = Kernel::new(self.numerics.kernel, real(self.numerics.h_over_dx * dx))
            .fitted_to_lattice(real(dx));
        let lattice_density = kernel.lattice_number_density(real(dx));
        for (name, spec) in self.phase.iter() {
            let rho0 = real(spec.density);
            let gamma = real(spec.eos_exponent);
            let c = match spec.sound_speed {
                Some(c) => real(c),
                None => eos::matched_sound_speed(c_heavy, rho_h, gamma_h, rho0, gamma),
            };
            eos_list.push(Tait::new(rho0, gamma, c, background));
            phases.push(PhaseProps {
                name: name.clone(),
                rest_density: rho0,
                viscosity: real(spec.viscosity),
                gamma,
                sound_speed: c,
                mass: rho0 / lattice_density,
            });
        }

        let mu: Vec<Real> = phases.iter().map(|p| p.viscosity).collect();
        let momentum = MomentumTerms {
            viscosity: mu.iter().any(|&m| m > 0.0).then(|| {
                PairViscosity::new(&mu, self.viscosity.interface_average, self.viscosity.form)
            }),
            repulsion: self
                .repulsion
                .as_ref()
                .filter(|r| r.enabled)
                .zip(self.repulsion_matrix(&self.name)?)
                .map(|(r, zeta)| Repulsion {
                    zeta,
                    uniform_pressure: (r.pressure == Some(RepulsionPressure::Background))
                        .then_some(background),
                    range2: r.range.map_or(Real::INFINITY, |s| real(s * dx).powi(2)),
                }),
            gravity: gravity.map_or(Vec2::ZERO, vec2),
            hydrostatic_ghosts: self
                .gravity
                .as_ref()
                .is_some_and(|g| g.enabled && g.hydrostatic_ghosts),
            gradient_offset: if placement.out_of_gradient() {
                background
            } else {
                0.0
            },
        };
        let shifting = self
            .shifting
            .as_ref()
            .filter(|s| s.enabled)
            .map(|s| Shifting {
                coefficient: real(s.coefficient),
                velocity: real(ch.velocity),
                neighbours: s.neighbours,
                displacement: Vec::new(),
            });
        let b = &self.boundary;
        let boundaries = Boundaries {
            lo: vec2(self.domain.min),
            hi: vec2(self.domain.max),
            sides: [b.left, b.right, b.bottom, b.top],
        };
        let n = &self.numerics;
        let config = SolverConfig {
            kernel,
            pair_factors: n.pair_factors,
            dx: real(dx),
            phases,
            eos: eos_list,
            boundaries,
            momentum,
            surface_tension: self
                .surface_tension
                .as_ref()
                .filter(|s| s.enabled)
                .zip(self.sigma_matrix(&self.name)?)
                .map(|(s, sigma)| SurfaceTensionParams {
                    sigma,
                    curvature: s.curvature,
                }),
            shifting,
            transport_background: (placement == BackgroundIn::TransportVelocity)
                .then_some(background),
            scheme: n.scheme,
            cfl: real(n.cfl),
            substep_cfl: real(n.substep_cfl),
            characteristic_velocity: real(ch.velocity),
            max_density_error: real(n.max_density_error),
            reorder_interval: n.reorder_interval,
            walls: Walls::default(),
            heat: None,
            openings: None,
        };
        let mut config = config;
        let phase_mass: Vec<Real> = config.phases.iter().map(|p| p.mass).collect();
        let Filled {
            mut particles,
            walls: wall_points,
            solids,
            temperature: mut initial_temperature,
        } = self.fill(dx, &phase_mass)?;
        if let Some(g) = self
            .gravity
            .as_ref()
            .filter(|g| g.enabled && g.hydrostatic_start)
        {
            // The compression assumes columns of fluid from wall side to wall side.
            let walls = b.bottom != SideKind::Periodic && b.top != SideKind::Periodic;
            let (gy, dx) = (real(-g.acceleration[1]), real(dx));
            if g.acceleration[0] == 0.0 && gy > 0.0 && walls {
                if self.wall.is_empty() && solids.is_empty() {
                    compress_hydrostatically(&mut particles, &config, dx, gy);
                } else {
                    let obstacles = wall_points
                        .iter()
                        .map(|w| w.0)
                        .chain(solids.iter().map(|s| s.0));
                    weigh_hydrostatically(&mut particles, &config, dx, gy, obstacles);
                }
            }
        }
        self.apply_jitter(&mut particles, dx);
        for &(pos, k) in &wall_points {
            let spec = &self.wall[k];
            let phase = match &spec.phase {
                Some(name) => phase_names
                    .iter()
                    .position(|p| p == name)
                    .expect("validated"),
                None => heavy,
            };
            particles.add_walls(&[vec2(pos)], phase as u8, phase_mass[phase]);
            config.walls.velocity.push(vec2(spec.velocity));
            config.walls.no_slip.push(spec.slip == WallSlip::NoSlip);
            config.walls.pressure.push(spec.pressure);
        }
        config.walls.facing = self.wall_facing(&wall_points, dx, config.kernel.support());
        if let Some(heat) = self.heat_on() {
            let mut thermal = self.thermal_config(heat, &phase_names)?;
            let wall_heat: Vec<WallHeat> = self.wall_heat(&thermal, &wall_points)?;
            initial_temperature.extend(wall_heat.iter().map(|w| match w {
                WallHeat::Fixed(t) => *t,
                WallHeat::Zone(z) => thermal.zones[*z as usize].initial_temperature,
                WallHeat::Adiabatic => real(heat.initial_temperature),
            }));
            thermal.walls = wall_heat;
            for &(pos, phase, t) in &solids {
                particles.add_fixed(
                    ParticleKind::Solid,
                    &[vec2(pos)],
                    phase,
                    phase_mass[phase as usize],
                );
                initial_temperature.push(t);
            }
            thermal.initial_temperature = initial_temperature;
            config.heat = Some(thermal);
        }
        config.openings = self.openings_config(&config, &phase_names)?;
        Ok(BuiltScene {
            config,
            particles,
            phase_names,
        })
    }

    /// The inlets and outlets in name order, with zones one kernel support deep (a whole
    /// number of rows); `None` without any.
    fn openings_config(
        &self,
        config: &SolverConfig,
        phase_names: &[String],
    ) -> Result<Option<OpeningsConfig>, SceneError> {
        if self.inlet.is_empty() && self.outlet.is_empty() {
            return Ok(None);
        }
        self.check_inlet_speeds(config)?;
        self.check_opening_zones(config)?;
        let phase = |name: &str| phase_names.iter().position(|p| p == name).map(|k| k as u8);
        let inlets = self
            .inlet
            .iter()
            .map(|(name, i)| InletConfig {
                name: name.clone(),
                segment: Self::segment(self.side_line(i.side), i.range),
                roles: self.inflow_roles(i).map(|r| r.and_then(phase)),
                seed: i.seed,
                initial: InflowSetPoint {
                    velocity: i.velocity,
                    fractions: self.inflow_fractions(i),
                    droplet_diameter: i.droplet_diameter,
                },
                start_ramp: i.start_ramp,
            })
            .collect();
        let outlets = self
            .outlet
            .iter()
            .map(|(name, o)| OutletConfig {
                name: name.clone(),
                segment: Self::segment(self.validated_outlet_line(o), o.range),
                control: match o.max_flow_rate {
                    None => OutletControl::Pressure,
                    Some(q) => OutletControl::Valve {
                        max_flow_rate: real(q),
                    },
                },
                // As the controls hold it: the field a control does not use is NaN.
                initial: OutletSetPoint {
                    opening: o.max_flow_rate.map_or(f64::NAN, |_| o.opening),
                    pressure: o.pressure.unwrap_or(f64::NAN),
                },
                start_ramp: o.start_ramp,
            })
            .collect();
        Ok(Some(OpeningsConfig {
            inlets,
            outlets,
            depth: opening_depth(config),
            dx: config.dx,
            gravity: config.momentum.gravity,
            particle_mass: config.phases.iter().map(|p| p.mass).collect(),
            rest_density: config.phases.iter().map(|p| p.rest_density).collect(),
            sound_speed: config.phases.iter().map(|p| p.sound_speed).collect(),
        }))
    }

    /// An opening's segment of its line (a box side or a wall's face).
    fn segment(line: OpeningLine, range: Option<[f64; 2]>) -> Segment {
        let r = range.unwrap_or(line.along);
        Segment {
            side: line.faces.index(),
            line: real(line.line),
            from: real(r[0]),
            to: real(r[1]),
            behind: real(line.behind),
        }
    }

    /// Where an outlet opens (its wall was checked to exist when the scene was read).
    fn validated_outlet_line(&self, outlet: &OutletSpec) -> OpeningLine {
        self.outlet_line(outlet)
            .expect("validated: the outlet's wall is a rectangle")
    }

    /// The fastest mean inflow the inlet called `name` may carry (`inlet.NAME.max_velocity`
    /// at most), with its phases' sound speeds from `config`: the sound speeds are set for
    /// the characteristic velocity at Mach 0.1, so the inlet's fastest column (its mean
    /// times the peak of its [`inlet_profile`]) may not be faster than 0.1 of the slowest
    /// sound speed of the phases it carries. Returns that speed and the slowest sound speed.
    pub fn inlet_speed_limit(&self, name: &str, config: &SolverConfig) -> Option<(f64, f64)> {
        let inlet = self.inlet.get(name)?;
        let names = self.phase_names();
        let slowest = self
            .inflow_roles(inlet)
            .iter()
            .flatten()
            .filter_map(|phase| names.iter().position(|p| p == phase))
            .map(|k| config.phases[k].sound_speed as f64)
            .fold(f64::INFINITY, f64::min);
        let segment = Self::segment(self.side_line(inlet.side), inlet.range);
        let peak = inlet_profile(&segment, config.dx)
            .into_iter()
            .fold(0.0, f64::max);
        Some((MAX_MACH * slowest / peak, slowest))
    }

    /// Refuses an inlet whose `max_velocity` is beyond [`Scene::inlet_speed_limit`].
    fn check_inlet_speeds(&self, config: &SolverConfig) -> Result<(), SceneError> {
        for (name, inlet) in &self.inlet {
            let (limit, slowest) = self
                .inlet_speed_limit(name, config)
                .expect("the inlet is the scene's");
            if inlet.max_velocity > limit {
                return Err(SceneError::Invalid {
                    file: self.file_label(),
                    key: format!("inlet.{name}.max_velocity"),
                    value: inlet.max_velocity.to_string(),
                    allowed: format!(
                        "must be at most {limit:.4} m/s, {MAX_MACH} of the slowest sound speed \
                         of its phases ({slowest:.4} m/s) over its middle's speed over its mean \
                         (it slows by its ends): raise characteristic.velocity (or \
                         eos.sound_speed) with it"
                    ),
                });
            }
        }
        Ok(())
    }

    /// Openings make their rows on the particle lattice, so their ranges start and end on
    /// it and the lattice is not jittered; their zones (an inlet's two depths, where its
    /// buffer is followed, an outlet's one) fit in the domain and meet no other zone, at a
    /// corner or across the domain.
    fn check_opening_zones(&self, config: &SolverConfig) -> Result<(), SceneError> {
        let invalid = |key: String, value: String, allowed: String| SceneError::Invalid {
            file: self.file_label(),
            key,
            value,
            allowed,
        };
        if self.numerics.jitter > 0.0 {
            return Err(invalid(
                "numerics.jitter".into(),
                self.numerics.jitter.to_string(),
                "must be 0 in a scene with inlets or outlets (they make rows on the lattice)"
                    .into(),
            ));
        }
        let (dx, depth) = (config.dx as f64, opening_depth(config) as f64);
        let (lo, hi) = (self.domain.min, self.domain.max);
        let mut zones: Vec<(String, [f64; 4])> = Vec::new();
        let openings = self
            .inlet
            .iter()
            .map(|(n, i)| {
                let line = self.side_line(i.side);
                (format!("inlet.{n}"), line, i.range, 2.0 * depth)
            })
            .chain(self.outlet.iter().map(|(n, o)| {
                (
                    format!("outlet.{n}"),
                    self.validated_outlet_line(o),
                    o.range,
                    depth,
                )
            }));
        for (name, line, range, band) in openings {
            let side = line.faces;
            let (along, r) = (self.along(side), range.unwrap_or(line.along));
            let on_lattice = |x: f64| {
                let cells = (x - along[0]) / dx;
                (cells - cells.round()).abs() < 1e-6
            };
            if !(on_lattice(r[0]) && on_lattice(r[1])) {
                return Err(invalid(
                    format!("{name}.range"),
                    format!("[{}, {}]", r[0], r[1]),
                    format!(
                        "must start and end on the particle lattice, whole steps of Δx = {dx} \
                         from {}",
                        along[0]
                    ),
                ));
            }
            // [x0, x1, y0, y1] of the zone.
            let at = line.line;
            let zone = match side {
                Side::Left => [at, at + band, r[0], r[1]],
                Side::Right => [at - band, at, r[0], r[1]],
                Side::Bottom => [r[0], r[1], at, at + band],
                Side::Top => [r[0], r[1], at - band, at],
            };
            let tol = 1e-9 * dx;
            let normal = match side {
                Side::Left | Side::Right => hi[0] - lo[0],
                Side::Bottom | Side::Top => hi[1] - lo[1],
            };
            // A wall face's zone must lie in the box; a box side's must leave fluid beyond.
            let fits = if line.behind.is_infinite() {
                band < normal
            } else {
                zone[0] >= lo[0] - tol
                    && zone[1] <= hi[0] + tol
                    && zone[2] >= lo[1] - tol
                    && zone[3] <= hi[1] + tol
            };
            if !fits {
                return Err(invalid(
                    format!("{name}.side"),
                    format!("{side:?}"),
                    format!("its zone, {band} m deep, must fit inside the domain ({normal} m)"),
                ));
            }
            let meets = |a: &[f64; 4], b: &[f64; 4]| {
                a[0] < b[1] - tol && b[0] < a[1] - tol && a[2] < b[3] - tol && b[2] < a[3] - tol
            };
            if let Some((other, _)) = zones.iter().find(|(_, z)| meets(z, &zone)) {
                return Err(invalid(
                    format!("{name}.range"),
                    format!("[{}, {}]", r[0], r[1]),
                    format!(
                        "its zone ({band} m deep) must not meet the zone of {other} (an inlet's \
                         zone counts two depths of {depth} m)"
                    ),
                ));
            }
            let (nx, ny) = (
                ((zone[1] - zone[0]) / dx).round(),
                ((zone[3] - zone[2]) / dx).round(),
            );
            let cells = (0..nx as usize).flat_map(|i| (0..ny as usize).map(move |j| (i, j)));
            let centre = |(i, j): (usize, usize)| {
                [
                    zone[0] + (i as f64 + 0.5) * dx,
                    zone[2] + (j as f64 + 0.5) * dx,
                ]
            };
            if let Some(k) = cells
                .map(centre)
                .find_map(|p| self.wall.iter().position(|w| w.contains(p)))
            {
                let wall = self.wall[k].name.clone().unwrap_or_else(|| k.to_string());
                return Err(invalid(
                    format!("{name}.range"),
                    format!("[{}, {}]", r[0], r[1]),
                    format!(
                        "its zone ({band} m deep) must be open fluid: wall {wall} reaches into \
                         it"
                    ),
                ));
            }
            zones.push((name, zone));
        }
        Ok(())
    }

    /// Random displacements of up to `numerics.jitter × Δx` per axis, from `numerics.seed`.
    fn apply_jitter(&self, particles: &mut Particles, dx: f64) {
        let jitter = self.numerics.jitter * dx;
        if jitter <= 0.0 {
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.numerics.seed);
        for x in &mut particles.pos {
            *x += Vec2::new(
                real(rng.random_range(-jitter..jitter)),
                real(rng.random_range(-jitter..jitter)),
            );
        }
    }

    /// The thermal module's settings: one law per phase, the zones in name order.
    fn thermal_config(
        &self,
        heat: &super::HeatSpec,
        phase_names: &[String],
    ) -> Result<ThermalConfig, SceneError> {
        let laws = self
            .phase
            .values()
            .map(|p| {
                let (k, c) = (
                    real(p.conductivity.expect("validated")),
                    real(p.heat_capacity.expect("validated")),
                );
                ThermalLaw {
                    conductivity: k,
                    heat_capacity: c,
                    expansion: real(p.thermal_expansion),
                    melting: p.melting.as_ref().map(|m| Melting {
                        solidus: real(m.solidus),
                        liquidus: real(m.liquidus.unwrap_or(m.solidus)),
                        latent_heat: real(m.latent_heat),
                        solid_conductivity: m.solid_conductivity.map_or(k, real),
                        solid_heat_capacity: m.solid_heat_capacity.map_or(c, real),
                    }),
                }
            })
            .collect();
        debug_assert_eq!(phase_names.len(), self.phase.len());
        let zones = self
            .heater
            .iter()
            .map(|(name, h)| HeaterZone {
                name: name.clone(),
                region: match h.side {
                    Some(side) => ZoneRegion::Side {
                        side: side.index(),
                        range: h.range.map(|r| (real(r[0]), real(r[1]))),
                    },
                    None => ZoneRegion::Walls,
                },
                initial_temperature: real(h.temperature),
            })
            .collect();
        Ok(ThermalConfig {
            laws,
            zones,
            side_temperature: heat.side_temperature.as_array().map(|t| t.map(real)),
            walls: Vec::new(),
            reference_temperature: real(
                heat.reference_temperature
                    .unwrap_or(heat.initial_temperature),
            ),
            initial_temperature: Vec::new(),
        })
    }

    /// What holds each wall particle: the first zone (in name order) whose `walls`
    /// rectangle contains it or whose `wall` names its `[[wall]]`, else its `[[wall]]`'s
    /// temperature, else nothing (adiabatic). A rectangle that covers no wall particle is an
    /// error.
    fn wall_heat(
        &self,
        thermal: &ThermalConfig,
        wall_points: &[([f64; 2], usize)],
    ) -> Result<Vec<WallHeat>, SceneError> {
        let covers = |h: &super::HeaterSpec, p: [f64; 2], k: usize| {
            h.walls.as_ref().is_some_and(|r| r.contains(p))
                || h.wall.is_some() && h.wall == self.wall[k].name
        };
        for (name, h) in &self.heater {
            if let Some(r) = &h.walls
                && !wall_points.iter().any(|&(p, k)| covers(h, p, k))
            {
                return Err(SceneError::Invalid {
                    file: self.file_label(),
                    key: format!("heater.{name}.walls"),
                    value: format!("[{:?}, {:?}]", r.min, r.max),
                    allowed: "must contain at least one [[wall]] particle".into(),
                });
            }
        }
        debug_assert_eq!(self.heater.len(), thermal.zones.len());
        Ok(wall_points
            .iter()
            .map(|&(p, k)| {
                let zone = self.heater.values().position(|h| covers(h, p, k));
                match (zone, self.wall[k].temperature) {
                    (Some(z), _) => WallHeat::Zone(z as u16),
                    (None, Some(t)) => WallHeat::Fixed(real(t)),
                    (None, None) => WallHeat::Adiabatic,
                }
            })
            .collect())
    }

    /// Each wall point's unit direction towards the open lattice space within `reach` (one
    /// kernel support), weighted by closeness; zero where it has none or the open space lies
    /// evenly around it (the middle row of a plate). Periodic sides wrap; beyond a mirror
    /// side nothing is open.
    fn wall_facing(&self, wall_points: &[([f64; 2], usize)], dx: f64, reach: Real) -> Vec<Vec2> {
        let lo = self.domain.min;
        let nx = ((self.domain.max[0] - lo[0]) / dx).round() as i64;
        let ny = ((self.domain.max[1] - lo[1]) / dx).round() as i64;
        let cell = |p: [f64; 2]| {
            (
                ((p[0] - lo[0]) / dx - 0.5).round() as i64,
                ((p[1] - lo[1]) / dx - 0.5).round() as i64,
            )
        };
        let walled: std::collections::HashSet<(i64, i64)> =
            wall_points.iter().map(|&(p, _)| cell(p)).collect();
        let b = &self.boundary;
        let wrap = |i: i64, n: i64, periodic: bool| match (0..n).contains(&i) {
            true => Some(i),
            false if periodic => Some(i.rem_euclid(n)),
            false => None,
        };
        let (wrap_x, wrap_y) = (b.left == SideKind::Periodic, b.bottom == SideKind::Periodic);
        let reach = reach as f64 / dx;
        let k = reach.floor() as i64;
        wall_points
            .iter()
            .map(|&(p, _)| {
                let (ix, iy) = cell(p);
                let (mut sum, mut weight) = ([0.0f64; 2], 0.0);
                for dy in -k..=k {
                    for dx_ in -k..=k {
                        let d = ((dx_ * dx_ + dy * dy) as f64).sqrt();
                        if d == 0.0 || d >= reach {
                            continue;
                        }
                        let open = wrap(ix + dx_, nx, wrap_x)
                            .zip(wrap(iy + dy, ny, wrap_y))
                            .is_some_and(|q| !walled.contains(&q));
                        if open {
                            let w = reach - d;
                            sum[0] += w * dx_ as f64 / d;
                            sum[1] += w * dy as f64 / d;
                            weight += w;
                        }
                    }
                }
                let length = sum[0].hypot(sum[1]);
                // A tenth of the weight: below it the open space surrounds the point.
                if weight == 0.0 || length < 0.1 * weight {
                    Vec2::ZERO
                } else {
                    vec2([sum[0] / length, sum[1] / length])
                }
            })
            .collect()
    }

    /// Lattice points at cell centres, each taking the phase of the last body containing it,
    /// or, inside a wall's shape, a wall point (returned apart, with the wall's index). With
    /// heat, a point of a phase that melts, below its liquidus, is a solid point.
    fn fill(&self, dx: f64, phase_mass: &[Real]) -> Result<Filled, SceneError> {
        let lo = self.domain.min;
        let nx = ((self.domain.max[0] - lo[0]) / dx).round() as usize;
        let ny = ((self.domain.max[1] - lo[1]) / dx).round() as usize;
        let index: std::collections::HashMap<&str, u8> = self
            .phase
            .keys()
            .enumerate()
            .map(|(k, name)| (name.as_str(), k as u8))
            .collect();
        let (mut pos, mut phase, mut walls) = (Vec::new(), Vec::new(), Vec::new());
        let (mut temperature, mut solids) = (Vec::new(), Vec::new());
        let heat = self.heat_on();
        let specs: Vec<&super::PhaseSpec> = self.phase.values().collect();
        let droplets: Vec<Vec<super::Circle>> = self
            .body
            .iter()
            .enumerate()
            .map(|(k, b)| match &b.droplets {
                Some(d) => super::droplets::place(d, &self.name, &format!("body.{k}.droplets")),
                None => Ok(Vec::new()),
            })
            .collect::<Result<_, _>>()?;
        let mut velocity = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let p = [
                    lo[0] + (ix as f64 + 0.5) * dx,
                    lo[1] + (iy as f64 + 0.5) * dx,
                ];
                if let Some(k) = self.wall.iter().position(|w| w.contains(p)) {
                    walls.push((p, k));
                    continue;
                }
                let Some((k, body)) = self
                    .body
                    .iter()
                    .enumerate()
                    .rev()
                    .find(|(k, b)| b.contains(p, &droplets[*k]))
                else {
                    continue;
                };
                let ph = index[body.phase.as_str()];
                if let Some(heat) = heat {
                    let t = body.temperature.unwrap_or(heat.initial_temperature);
                    let melting = specs[ph as usize].melting.as_ref();
                    // Solid below the liquidus; at a sharp melting point, solid at it.
                    let solid = melting.is_some_and(|m| {
                        let liquidus = m.liquidus.unwrap_or(m.solidus);
                        t < liquidus || (liquidus == m.solidus && t <= m.solidus)
                    });
                    if solid {
                        solids.push((p, ph, real(t)));
                        continue;
                    }
                    temperature.push(real(t));
                }
                pos.push(vec2(p));
                phase.push(ph);
                velocity.push(vec2(self.body[k].velocity));
            }
        }
        if pos.is_empty() && solids.is_empty() {
            return Err(SceneError::Invalid {
                file: self.file_label(),
                key: "body".into(),
                value: format!("{} bodies", self.body.len()),
                allowed: "the bodies must cover at least one lattice point of the domain".into(),
            });
        }
        let mut particles = Particles::new(pos, phase, phase_mass);
        particles.vel[..velocity.len()].copy_from_slice(&velocity);
        Ok(Filled {
            particles,
            walls,
            solids,
            temperature,
        })
    }
}

/// The lattice, sorted: fluid particles, then what becomes walls and solids.
struct Filled {
    particles: Particles,
    /// Wall points with their `[[wall]]` index.
    walls: Vec<([f64; 2], usize)>,
    /// Solid points with their phase and temperature.
    solids: Vec<([f64; 2], u8, Real)>,
    /// Initial temperature of each fluid particle (empty without heat).
    temperature: Vec<Real>,
}

impl Scene {
    /// Warns where a low-viscosity liquid will go tensile under the top wall: the closed box
    /// keeps its mass, so the hydrostatic start leaves the top at `P_b − ρ g H / 2`, and a
    /// pressure gradient that sees a negative pressure there pulls the rows off the lid
    /// (measured on a still tank of water, docs/validation.md). Viscous liquids damp it:
    /// the warning needs a cell Reynolds number `c Δx / ν` above 100.
    fn warn_of_tension_under_the_lid(
        &self,
        background: Real,
        placement: BackgroundIn,
        sound_speed: Real,
        (density, viscosity): (f64, f64),
        dx: f64,
    ) {
        let Some(g) = self.gravity.as_ref().filter(|g| g.enabled) else {
            return;
        };
        let lidded = self.boundary.top != SideKind::Periodic && g.acceleration[1] < 0.0;
        let height = self.domain.max[1] - self.domain.min[1];
        let seen = if placement.out_of_gradient() {
            0.0
        } else {
            background as f64
        };
        let head = density * -g.acceleration[1] * height;
        let top = seen - 0.5 * head;
        let cell_reynolds = sound_speed as f64 * dx * density / viscosity.max(f64::MIN_POSITIVE);
        if lidded && top < 0.0 && cell_reynolds > 100.0 {
            tracing::warn!(
                "{}: the pressure gradient sees about {top:.0} Pa under the top wall, where a \
                 liquid this thin (c Δx / ν = {cell_reynolds:.0}) goes tensile; set \
                 eos.background_in = \"momentum\", eos.background_pressure to about ρ g H \
                 ({head:.0} Pa) and gravity.hydrostatic_ghosts = true",
                self.name,
            );
        }
    }
}

/// Moves each lattice column's particles vertically so that their spacing `Δx ρ0/ρ(P)` gives
/// each the density of its phase at the column's hydrostatic pressure: `P` grows down the
/// column by the weight of the particles above, `g ρ0 Δx` each (a slot's density times its
/// height, `ρ dy`, is `ρ0 Δx` whatever its compression), with `P_top` chosen per column (by
/// bisection) so that the column still spans the domain. Inside a bubble the pressure then grows with the gas's
/// weight, not the liquid's: a liquid gradient there would push the gas up at
/// `(ρ_l/ρ_g - 1) g`, a thousand g at Hysing's test case 2.
fn compress_hydrostatically(p: &mut Particles, cfg: &SolverConfig, dx: Real, g: Real) {
    let (lo, hi) = (cfg.boundaries.lo, cfg.boundaries.hi);
    let height = hi.y - lo.y;
    let mut columns: std::collections::BTreeMap<i64, Vec<usize>> = Default::default();
    for (i, x) in p.pos.iter().enumerate() {
        columns
            .entry(((x.x - lo.x) / dx).floor() as i64)
            .or_default()
            .push(i);
    }
    let background = cfg.eos[0].pressure(cfg.phases[0].rest_density);
    for members in columns.values_mut() {
        members.sort_by(|&a, &b| p.pos[b].y.total_cmp(&p.pos[a].y)); // top first
        // Stack the column from the top for a given top pressure; returns its total height.
        let stack = |p_top: Real, pos: Option<&mut Vec<Vec2>>| {
            let (mut depth, mut weight_above) = (0.0, 0.0);
            let mut out = pos;
            for &i in members.iter() {
                let ph = p.phase[i] as usize;
                let (eos, rho0) = (&cfg.eos[ph], cfg.phases[ph].rest_density);
                // Pressure at the particle's centre: the weight above it and half its own.
                let slot_weight = g * rho0 * dx;
                let rho = eos.density(p_top + weight_above + 0.5 * slot_weight);
                weight_above += slot_weight;
                let dy = dx * rho0 / rho;
                if let Some(pos) = out.as_deref_mut() {
                    pos[i].y = hi.y - depth - 0.5 * dy;
                }
                depth += dy;
            }
            depth
        };
        let heaviest = cfg
            .phases
            .iter()
            .map(|ph| ph.rest_density)
            .fold(0.0, Real::max);
        let span = heaviest * g * height;
        let (mut a, mut b) = (background - span, background + span);
        for _ in 0..60 {
            let mid = 0.5 * (a + b);
            // Higher top pressure compresses more: the column gets shorter.
            if stack(mid, None) > height {
                a = mid
            } else {
                b = mid
            }
        }
        stack(0.5 * (a + b), Some(&mut p.pos));
    }
}

/// The hydrostatic start where walls or solids break the columns: the lattice stays, and
/// each fluid particle's mass is scaled so that its summation density is its phase's density
/// at the hydrostatic pressure. The pressure grows down each column from `P_b` at the top
/// by `g ρ0 Δx` per cell; a wall or solid cell weighs what the nearest fluid in its row
/// weighs, so the liquid under a plate carries the liquid beside it, and a row of wall only
/// weighs nothing. Unlike [`compress_hydrostatically`] the mass held grows (the top is at
/// `P_b`, not the mean), which suits a vessel whose gas outlet holds `P_b`.
fn weigh_hydrostatically(
    p: &mut Particles,
    cfg: &SolverConfig,
    dx: Real,
    g: Real,
    obstacles: impl Iterator<Item = [f64; 2]>,
) {
    let (lo, hi) = (cfg.boundaries.lo, cfg.boundaries.hi);
    let cells = |extent: Real| ((extent / dx).round() as usize).max(1);
    let (nx, ny) = (cells(hi.x - lo.x), cells(hi.y - lo.y));
    let cell = |x: Vec2| {
        let at = |v: Real, n: usize| ((v / dx).floor().max(0.0) as usize).min(n - 1);
        (at(x.x - lo.x, nx), at(x.y - lo.y, ny))
    };
    // What each cell weighs per unit volume: fluid its phase's rest density, an obstacle
    // its row's nearest fluid (filled below), empty nothing.
    #[derive(Clone, Copy)]
    enum Cell {
        Empty,
        Obstacle,
        Fluid(Real),
    }
    let mut grid = vec![Cell::Empty; nx * ny];
    for o in obstacles {
        let (i, j) = cell(vec2(o));
        grid[j * nx + i] = Cell::Obstacle;
    }
    for k in 0..p.n_fluid {
        let (i, j) = cell(p.pos[k]);
        grid[j * nx + i] = Cell::Fluid(cfg.phases[p.phase[k] as usize].rest_density);
    }
    let weight = |i: usize, j: usize| match grid[j * nx + i] {
        Cell::Fluid(rho) => rho,
        Cell::Empty => 0.0,
        Cell::Obstacle => (1..nx)
            .flat_map(|d| [i.checked_sub(d), Some(i + d).filter(|&r| r < nx)])
            .flatten()
            .find_map(|r| match grid[j * nx + r] {
                Cell::Fluid(rho) => Some(rho),
                _ => None,
            })
            .unwrap_or(0.0),
    };
    let background = cfg.eos[0].background();
    let mut pressure = vec![0.0; nx * ny];
    for i in 0..nx {
        let mut above = background;
        for j in (0..ny).rev() {
            let w = g * weight(i, j) * dx;
            pressure[j * nx + i] = above + 0.5 * w;
            above += w;
        }
    }
    for k in 0..p.n_fluid {
        let (i, j) = cell(p.pos[k]);
        let phase = p.phase[k] as usize;
        let density = cfg.eos[phase].density(pressure[j * nx + i]);
        p.mass[k] *= density / cfg.phases[phase].rest_density;
    }
}

/// The fastest inflow an inlet may be commanded, as a share of its phases' sound speed:
/// the Mach number below which the weakly-compressible model holds.
const MAX_MACH: f64 = 0.1;

/// The depth of an opening's zone: the kernel support rounded up to whole rows.
fn opening_depth(config: &SolverConfig) -> Real {
    (config.kernel.support() / config.dx).ceil() * config.dx
}
