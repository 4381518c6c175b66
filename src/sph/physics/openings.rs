//! Inlets and outlets: segments of the box's sides (an outlet also of a wall's face) where
//! fluid enters and leaves through buffer zones, as in DualSPHysics' and PySPH's
//! inlet/outlet managers.
//!
//! Each opening owns a zone one kernel support deep (`depth`, a whole number of rows) along
//! its segment. Its buffer particles (kind [`ParticleKind::Buffer`], kept in the fluid run)
//! are moved at a prescribed velocity and take no acceleration; they give the fluid beside
//! the zone a full kernel support. Beyond the side, the ghosts continue the zone's stream
//! (its inner rows shifted out by the depth, see [`OpenSegment`]) and give the buffer its
//! own.
//!
//! - **Inlet**: the buffer moves inward at the commanded velocity. A buffer particle that
//!   passes the zone's inner edge becomes fluid; each time the back row has moved one Δx, a
//!   new row is created at the side, so that the zone always holds the same rows. Its
//!   particles take their phases from the inflow stream: droplets of the dispersed roles
//!   (oil, water, gas: the inlet names which scene phase plays each) laid out ahead by a
//!   generator seeded per block, in the continuous role (the largest fraction) elsewhere.
//!   A fluid particle that drifts into an inlet's zone joins its buffer.
//! - **Outlet**: a fluid particle that enters the zone becomes a buffer particle; one that
//!   crosses the side is removed. A *pressure* outlet holds its buffer at a prescribed
//!   pressure and moves each buffer particle outward at the outward velocity of the fluid
//!   just upstream of it plus that fluid's pressure above the held one over `ρ c` (a
//!   non-reflecting outlet; never inward); a *valve* moves its buffer outward at
//!   `opening × max_flow_rate / length`. Either slows down where its zone thins below the
//!   fluid upstream: an outlet lets out no more than reaches it ([`BinStats::gate`]).
//!
//! Gravity runs through the openings: inlet and valve buffers take the pressure of the
//! fluid beside them with the hydrostatic head, a pressure outlet its set point at the
//! segment's middle plus the head (`set_buffer_pressure`). New inflow particles are made at
//! the rest density.
//!
//! The stage runs after the corrector, before the domain check and the list rebuild, and
//! keeps per phase the mass it created and removed: held − held₀ = in − out, to round-off.
//! Its creating and removing is serial over the particles in index order (the buffers'
//! pressures are independent per particle), so the same on any number of threads; its
//! state ([`OpeningsState`]) goes into checkpoints.

use crate::real::{Real, Vec2};
use crate::sph::boundary::OpenSegment;
use crate::sph::fields::ParticleKind;
use crate::sph::kernel::Kernel;
use crate::sph::neighbours::NeighbourList;
use crate::sph::particles::{NewParticle, Particles};
use crate::sph::physics::walls::extrapolate;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which inflow role (`[oil, water, gas]` in commands) a phase plays.
pub const ROLES: [&str; 3] = ["oil", "water", "gas"];

/// A straight opening: a segment of a box side, or of a face of a `[[wall]]` rectangle.
/// `side` says which way the fluid lies, as for the box's `[left, right, bottom, top]`
/// (`0..4`): a wall's right face opens like the box's left side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Side index: the fluid lies inward of it ([`Segment::inward`]).
    pub side: usize,
    /// Where its line lies across it: x for left and right, y for bottom and top.
    pub line: Real,
    /// Start along the line in m (y for left and right, x for bottom and top).
    pub from: Real,
    /// End along the line in m.
    pub to: Real,
    /// How far the opening reaches behind its line, in m: without bound at a box side
    /// (nothing lies beyond it), a wall's thickness at a wall face (beyond the wall lies
    /// fluid that is not the opening's).
    pub behind: Real,
}

impl Segment {
    /// `(from, to)` of side `side` of the box `lo..hi`.
    pub fn on_box_side(side: usize, from: Real, to: Real, lo: Vec2, hi: Vec2) -> Segment {
        let line = [lo.x, hi.x, lo.y, hi.y][side];
        Segment {
            side,
            line,
            from,
            to,
            behind: Real::INFINITY,
        }
    }

    /// True on a box side (where the mirror's ghosts continue the opening's stream).
    pub fn on_box(&self) -> bool {
        self.behind.is_infinite()
    }

    /// Unit normal into the fluid.
    pub fn inward(&self) -> Vec2 {
        match self.side {
            0 => Vec2::new(1.0, 0.0),
            1 => Vec2::new(-1.0, 0.0),
            2 => Vec2::new(0.0, 1.0),
            _ => Vec2::new(0.0, -1.0),
        }
    }

    /// `(s, t)` of `x`: distance inward from the line, coordinate along it.
    fn local(&self, x: Vec2) -> (Real, Real) {
        match self.side {
            0 => (x.x - self.line, x.y),
            1 => (self.line - x.x, x.y),
            2 => (x.y - self.line, x.x),
            _ => (self.line - x.y, x.x),
        }
    }

    /// The point at `(s, t)`.
    fn point(&self, s: Real, t: Real) -> Vec2 {
        match self.side {
            0 => Vec2::new(self.line + s, t),
            1 => Vec2::new(self.line - s, t),
            2 => Vec2::new(t, self.line + s),
            _ => Vec2::new(t, self.line - s),
        }
    }

    /// Length along the line in m.
    pub fn length(&self) -> Real {
        self.to - self.from
    }

    /// True for `(s, t)` within its span and not behind its reach.
    fn holds(&self, s: Real, t: Real) -> bool {
        t >= self.from && t <= self.to && s >= -self.behind
    }
}

/// What the buffers' pressure extrapolation reads of this evaluation.
pub struct FluidAround<'a> {
    /// Neighbour lists of this evaluation.
    pub neighbours: &'a NeighbourList,
    /// The smoothing kernel.
    pub kernel: &'a Kernel,
}

/// An inlet's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct InletConfig {
    /// Name from the scene (`[inlet.NAME]`).
    pub name: String,
    /// Where it sits.
    pub segment: Segment,
    /// The scene phase that plays each of `[oil, water, gas]`, where the scene has one.
    pub roles: [Option<u8>; 3],
    /// Seed of the droplet generator.
    pub seed: u64,
    /// The set point at the start (commands move it later).
    pub initial: InflowSetPoint,
    /// Seconds over which its velocity rises from 0 to the set point's at the start of a
    /// run ([`start_ramp_share`]; 0: at once).
    pub start_ramp: f64,
}

/// What an outlet's set point asks: a valve's opening, or a pressure outlet's pressure.
#[derive(Clone, Copy, Debug)]
pub struct OutletSetPoint {
    /// Valve opening in [0, 1] (NaN, unused, for a pressure outlet).
    pub opening: f64,
    /// Pressure in Pa (NaN, unused, for a valve).
    pub pressure: f64,
}

/// Bit for bit: the unused field is NaN, and an unchanged set point must compare equal
/// (a change makes the solver evaluate the state again).
impl PartialEq for OutletSetPoint {
    fn eq(&self, other: &Self) -> bool {
        self.opening.to_bits() == other.opening.to_bits()
            && self.pressure.to_bits() == other.pressure.to_bits()
    }
}

/// How an outlet lets fluid out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutletControl {
    /// Its buffer is held at the set-point pressure; particles leave at the outward velocity
    /// of the fluid upstream.
    Pressure,
    /// Its buffer moves outward at `opening × max_flow_rate / length` on the mean, spread
    /// along the segment as a parabola ([`valve_profile`]).
    Valve {
        /// Flow rate when fully open, in m²/s (volume per metre of depth).
        max_flow_rate: Real,
    },
}

/// An outlet's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct OutletConfig {
    /// Name from the scene (`[outlet.NAME]`).
    pub name: String,
    /// Where it sits.
    pub segment: Segment,
    /// Pressure or valve.
    pub control: OutletControl,
    /// The set point at the start (commands move it later).
    pub initial: OutletSetPoint,
    /// A valve's: seconds over which its opening rises from 0 to the set point's at the
    /// start of a run ([`start_ramp_share`]; 0: at once).
    pub start_ramp: f64,
}

/// The openings of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct OpeningsConfig {
    /// Inlets in name order (the order of the inlet set points).
    pub inlets: Vec<InletConfig>,
    /// Outlets in name order.
    pub outlets: Vec<OutletConfig>,
    /// Zone depth in m: a whole number of rows, at least one kernel support.
    pub depth: Real,
    /// Particle spacing Δx (rows and new particles' spacing).
    pub dx: Real,
    /// Body acceleration: a pressure outlet holds its set point plus the head.
    pub gravity: Vec2,
    /// Mass of a new particle of each phase (its rest density over the kernel's lattice
    /// number density, about ρ0 Δx²).
    pub particle_mass: Vec<Real>,
    /// Rest density of each phase.
    pub rest_density: Vec<Real>,
    /// Sound speed of each phase's EOS (a pressure outlet's impedance `ρ c`).
    pub sound_speed: Vec<Real>,
}

impl OpeningsConfig {
    /// Where the sides are open, for the ghosts: every inlet's and outlet's segment on a box
    /// side.
    pub fn open_segments(&self) -> Vec<OpenSegment> {
        let segments = self.inlets.iter().map(|i| i.segment);
        let segments = segments.chain(self.outlets.iter().map(|o| o.segment));
        segments
            .filter(Segment::on_box)
            .map(|s| OpenSegment {
                side: s.side,
                from: s.from,
                to: s.to,
                depth: self.depth,
            })
            .collect()
    }
}

/// One inflowing droplet or bubble, in stream coordinates: `q` upstream of the side (the
/// stream enters at q = 0 and moves toward negative q as it goes in), `t` along it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StreamDroplet {
    /// Centre upstream of the side, in m of stream.
    pub q: f64,
    /// Centre along the side in m.
    pub t: f64,
    /// Radius in m.
    pub radius: f64,
    /// Its scene phase.
    pub phase: u8,
}

/// An inlet's running state. Each column (one per Δx along the segment, from its `from`
/// end) moves at its own speed ([`inlet_profile`]), so it makes its own rows.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InletRun {
    /// Per column, the distance of its last created particle from the side, in m.
    pub back: Vec<f64>,
    /// The mean velocity the buffer moves at in the coming step (the set point of the step
    /// before: a change reaches the buffer one step after it arrives).
    pub velocity: f64,
    /// Per column, the particles created so far (the r-th sits at stream coordinate r Δx).
    pub rows: Vec<u64>,
    /// Stream generated so far, in m (droplets are laid out this far ahead).
    pub generated: f64,
    /// Blocks generated so far (each seeds its own generator).
    pub blocks: u64,
    /// Droplets generated and not yet fully in.
    pub droplets: Vec<StreamDroplet>,
    /// Mass created per phase, in kg per metre of depth.
    pub mass_in: Vec<f64>,
    /// What came in since the fractions or droplet diameter last changed.
    #[serde(default)]
    pub window: InflowWindow,
}

/// What an inlet let in since its fractions or droplet diameter last changed (or since the
/// start): the window over which what it delivers is compared with what it was set to. A
/// change takes effect at the side ([`Openings::restart_stream`]): the droplets already
/// coming in finish coming in.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InflowWindow {
    /// The `[oil, water, gas]` fractions set over the window.
    pub fractions: [f64; 3],
    /// The droplet diameter set over the window, in m.
    pub droplet_diameter: f64,
    /// Its length so far, in s.
    pub duration: f64,
    /// Mass created per phase over it, in kg per metre of depth.
    pub mass_in: Vec<f64>,
}

impl InflowWindow {
    fn new(set_point: &InflowSetPoint, phases: usize) -> Self {
        InflowWindow {
            fractions: set_point.fractions,
            droplet_diameter: set_point.droplet_diameter,
            duration: 0.0,
            mass_in: vec![0.0; phases],
        }
    }

    /// The `[oil, water, gas]` volume fractions of what came in over the window (each
    /// phase's mass over its rest density), for an inlet whose roles are `roles`; NaN for
    /// a role it does not have, or before anything came in.
    pub fn delivered(&self, roles: &[Option<u8>; 3], rest_density: &[Real]) -> [f64; 3] {
        let volume = |k: u8| {
            let k = k as usize;
            self.mass_in
                .get(k)
                .map_or(0.0, |m| m / rest_density[k] as f64)
        };
        let total: f64 = roles.iter().flatten().map(|&k| volume(k)).sum();
        roles.map(|r| match r {
            Some(k) if total > 0.0 => volume(k) / total,
            _ => f64::NAN,
        })
    }
}

/// An outlet's running state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OutletRun {
    /// Mass removed per phase, in kg per metre of depth.
    pub mass_out: Vec<f64>,
    /// Of `mass_out`, the mass of particles that came in through an inlet.
    #[serde(default)]
    pub fed_mass_out: Vec<f64>,
    /// A pressure outlet's backflow held back so far, per Δx along it, in m (at most
    /// [`Openings::MAX_WITHHELD`] Δx): outflow pays it back before it moves the buffer.
    #[serde(default)]
    pub withheld: Vec<f64>,
}

/// The openings' running state, saved in checkpoints.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OpeningsState {
    /// Per inlet, in name order.
    pub inlets: Vec<InletRun>,
    /// Per outlet, in name order.
    pub outlets: Vec<OutletRun>,
    /// The first id the inlets gave: a particle whose id is at least this came in through
    /// an inlet (every particle of the start has a smaller one).
    #[serde(default)]
    pub first_fed_id: u32,
}

/// What an inlet's set point asks: normal velocity, `[oil, water, gas]` fractions and the
/// dispersed droplets' diameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InflowSetPoint {
    /// Velocity into the domain in m/s.
    pub velocity: f64,
    /// Volume fractions of `[oil, water, gas]`.
    pub fractions: [f64; 3],
    /// Diameter of the dispersed droplets and bubbles in m.
    pub droplet_diameter: f64,
}

/// What one pass of the stage did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OpeningsReport {
    /// Particles created at inlets.
    pub created: usize,
    /// Particles removed at outlets.
    pub removed: usize,
}

/// The inlets and outlets of a scene, with their state.
#[derive(Clone, Debug)]
pub struct Openings {
    cfg: OpeningsConfig,
    state: OpeningsState,
    /// Per inlet, its [`inlet_profile`].
    profiles: Vec<Vec<f64>>,
}

/// One Δx of an outlet, for its buffer's velocity: the fluid within two rows upstream of
/// the zone (summed outward speed, at a pressure outlet with its pressure above what the
/// outlet holds there over `ρ c`; density over rest density; count) and the buffer
/// particles in the zone (summed density over rest density, count).
#[derive(Clone, Copy, Default)]
struct BinStats {
    out_speed: f64,
    /// The speed the buffer moves at, once backflow held back is paid
    /// ([`Openings::pay_withheld`]).
    speed: f64,
    fluid_rel: f64,
    fluid: u32,
    zone_rel: f64,
    zone: u32,
}

impl BinStats {
    /// How much thinner than the fluid it drains (or than rest, if that fluid is
    /// compressed) the zone may be at full speed; at twice as thin the buffer stops. A
    /// zone moved at one speed is a few parts in a hundred thinner here and denser there
    /// than the fluid that reached it (2 % measured beside the walls of a valve's zone).
    const THINNING: f64 = 0.05;

    /// The share of its speed the buffer keeps: 1 while the zone is within
    /// [`Self::THINNING`] of the fluid upstream or of its rest density, falling to 0 at
    /// twice that below both. An outlet never lets out more than reaches it: a buffer that
    /// leaves faster than the fluid comes thins the zone, the fluid beside a thin zone has
    /// fewer neighbours, a lower density and pressure, and is drawn in faster (measured: a
    /// gas outlet's zone thinned to 24 to 31 kg/m³ of 40 and drained the gas below it at
    /// 2.2 m/s, docs/validation.md). Compressed fluid upstream (a valve closing) cuts
    /// nothing.
    fn gate(&self) -> f64 {
        if self.fluid == 0 || self.zone == 0 {
            return 1.0;
        }
        let upstream = (self.fluid_rel / self.fluid as f64).min(1.0);
        let fill = (self.zone_rel / self.zone as f64) / upstream;
        ((fill - 1.0 + 2.0 * Self::THINNING) / Self::THINNING).clamp(0.0, 1.0)
    }
}

/// Where a particle of the fluid run is, for the stage.
#[derive(Clone, Copy, PartialEq)]
enum Place {
    Elsewhere,
    Inlet(usize, Real),
    Outlet(usize, Real),
}

impl Openings {
    /// The openings at the start: nothing in or out yet.
    pub fn new(cfg: OpeningsConfig) -> Self {
        let phases = cfg.particle_mass.len();
        let state = OpeningsState {
            inlets: cfg
                .inlets
                .iter()
                .map(|i| InletRun {
                    back: vec![0.5 * cfg.dx as f64; inlet_columns(&i.segment, cfg.dx)],
                    rows: vec![0; inlet_columns(&i.segment, cfg.dx)],
                    velocity: i.initial.velocity,
                    mass_in: vec![0.0; phases],
                    window: InflowWindow::new(&i.initial, phases),
                    ..InletRun::default()
                })
                .collect(),
            outlets: cfg
                .outlets
                .iter()
                .map(|_| OutletRun {
                    mass_out: vec![0.0; phases],
                    fed_mass_out: vec![0.0; phases],
                    withheld: Vec::new(),
                })
                .collect(),
            first_fed_id: 0,
        };
        let profiles = cfg
            .inlets
            .iter()
            .map(|i| inlet_profile(&i.segment, cfg.dx))
            .collect();
        Openings {
            cfg,
            state,
            profiles,
        }
    }

    /// Inlet `k`'s speed at `t` along its segment over its mean: its column's
    /// [`inlet_profile`].
    fn inlet_share(&self, k: usize, t: Real) -> f64 {
        let segment = &self.cfg.inlets[k].segment;
        let profile = &self.profiles[k];
        let column = ((t - segment.from) / segment.length() * profile.len() as Real).max(0.0);
        profile[(column as usize).min(profile.len() - 1)]
    }

    /// Settings.
    pub fn config(&self) -> &OpeningsConfig {
        &self.cfg
    }

    /// Running state.
    pub fn state(&self) -> &OpeningsState {
        &self.state
    }

    /// Takes a saved running state (same scene; one saved before the outlets counted what
    /// came in through an inlet counts it from now on).
    pub fn restore(&mut self, mut state: OpeningsState) {
        let phases = self.cfg.particle_mass.len();
        for o in &mut state.outlets {
            o.fed_mass_out.resize(phases, 0.0);
        }
        self.state = state;
    }

    /// The set points at the start, inlets and outlets in name order.
    pub fn initial_set_points(&self) -> (Vec<InflowSetPoint>, Vec<OutletSetPoint>) {
        (
            self.cfg.inlets.iter().map(|i| i.initial).collect(),
            self.cfg.outlets.iter().map(|o| o.initial).collect(),
        )
    }

    /// Mass created at all inlets, per phase, in kg/m.
    pub fn mass_in(&self) -> Vec<f64> {
        sum_columns(self.state.inlets.iter().map(|i| &i.mass_in))
    }

    /// Mass removed at all outlets, per phase, in kg/m.
    pub fn mass_out(&self) -> Vec<f64> {
        sum_columns(self.state.outlets.iter().map(|o| &o.mass_out))
    }

    /// Which zone `x` lies in. An inlet's buffer particles are its own for two zone depths
    /// (so that one that passed the inner edge is seen and released); everything else
    /// belongs to a zone only within its depth.
    fn place(&self, x: Vec2, kind: ParticleKind) -> Place {
        let reach = if kind == ParticleKind::Buffer {
            2.0
        } else {
            1.0
        } * self.cfg.depth;
        for (k, inlet) in self.cfg.inlets.iter().enumerate() {
            let (s, t) = inlet.segment.local(x);
            if inlet.segment.holds(s, t) && s <= reach {
                return Place::Inlet(k, s);
            }
        }
        for (k, outlet) in self.cfg.outlets.iter().enumerate() {
            let (s, t) = outlet.segment.local(x);
            if outlet.segment.holds(s, t) && s <= self.cfg.depth {
                return Place::Outlet(k, s);
            }
        }
        Place::Elsewhere
    }

    /// The velocity of a buffer particle of outlet `k` at `t` along it: a valve's, or at a
    /// pressure outlet the outward velocity of the fluid just upstream at the same `t` plus
    /// its pressure above the held one over `ρ c` (no fluid there: `v`'s outward part),
    /// times the bin's [`BinStats::gate`]. The pressure term lets the outlet answer the
    /// fluid's pressure, not only its motion, and absorb the sound that reaches it: a
    /// buffer that copied the velocity alone stood as a slow piston before a jet (the gas
    /// compressed by 9 % in front of it), and one that let out whatever moved its way
    /// pumped the acoustic noise out (backflow is held at rest) and drew a box of gas
    /// below its set point until it blew up (docs/validation.md). Only the outward
    /// component: a tangential one would carry it into a wall beside the outlet, and
    /// backflow is held at rest and paid back ([`Self::pay_withheld`]).
    fn outlet_velocity(
        &self,
        k: usize,
        t: Real,
        v: Vec2,
        bins: &[BinStats],
        set_point: &OutletSetPoint,
    ) -> Vec2 {
        let outlet = &self.cfg.outlets[k];
        let outward = -outlet.segment.inward();
        let bin = bins.get(
            self.bin(&outlet.segment, t)
                .min(bins.len().saturating_sub(1)),
        );
        let speed = match outlet.control {
            OutletControl::Valve { .. } => self.valve_speed(k, set_point.opening, t),
            OutletControl::Pressure => {
                let upstream = match bin {
                    Some(b) if b.fluid > 0 => b.speed,
                    _ => v.dot(outward) as f64,
                };
                upstream * self.end_ramp(&outlet.segment, t)
            }
        };
        let gate = bin.map_or(1.0, BinStats::gate);
        outward * ((speed.max(0.0) * gate) as Real)
    }

    /// A pressure outlet's speed by the ends of its segment over its speed elsewhere: from 0
    /// at an end to 1 at `2 Δx` from it, as the flow by a wall comes to rest.
    fn end_ramp(&self, segment: &Segment, t: Real) -> f64 {
        let from_end = (t - segment.from).min(segment.to - t).max(0.0);
        (from_end / (2.0 * self.cfg.dx)).min(1.0) as f64
    }

    /// The most backflow a pressure outlet holds back per Δx along it, in Δx.
    const MAX_WITHHELD: f64 = 1.0;

    /// Sets each pressure outlet's bin speeds for a step of `dt`: the upstream fluid's mean
    /// outgoing characteristic `w`, less the backflow held back before. A buffer cannot
    /// flow back, so a `w < 0` is held back (up to [`Self::MAX_WITHHELD`] Δx) and a later
    /// `w > 0` pays it first. An outlet that let out every outward half of the sound
    /// reaching it and held back every inward one pumped the fluid out: 20 mm of still oil
    /// over gas, over an outlet at its hydrostatic pressure, drained at 1.6 mm/s, and at
    /// 0.4 mm/s once backflow was paid back (docs/validation.md). Held back and paid, a
    /// swing in and out lets nothing out.
    fn pay_withheld(&mut self, bins: &mut [Vec<BinStats>], dt: f64) {
        let max = Self::MAX_WITHHELD * self.cfg.dx as f64;
        for (k, bins) in bins.iter_mut().enumerate() {
            if self.cfg.outlets[k].control != OutletControl::Pressure {
                continue;
            }
            let withheld = &mut self.state.outlets[k].withheld;
            withheld.resize(bins.len(), 0.0);
            for (b, held) in bins.iter_mut().zip(withheld.iter_mut()) {
                if b.fluid == 0 {
                    continue;
                }
                let w = b.out_speed / b.fluid as f64;
                if dt <= 0.0 {
                    b.speed = w;
                    continue;
                }
                if w < 0.0 {
                    *held = (*held - w * dt).min(max);
                    b.speed = 0.0;
                } else {
                    let paid = (w * dt).min(*held);
                    *held -= paid;
                    b.speed = (w - paid / dt).max(0.0);
                }
            }
        }
    }

    fn bin(&self, segment: &Segment, t: Real) -> usize {
        ((t - segment.from) / self.cfg.dx).max(0.0) as usize
    }

    /// Per pressure outlet, per Δx along it (per valve, over its whole segment): the fluid
    /// within two rows upstream of its zone and the buffer particles in it (see
    /// [`BinStats`]).
    fn outlet_bins(&self, p: &Particles, set_points: &[OutletSetPoint]) -> Vec<Vec<BinStats>> {
        let (depth, dx) = (self.cfg.depth, self.cfg.dx);
        self.cfg
            .outlets
            .iter()
            .enumerate()
            .map(|(k, outlet)| {
                let pressure = outlet.control == OutletControl::Pressure;
                let segment = &outlet.segment;
                // A valve moves its whole buffer at one speed, while the fluid reaches it
                // faster in the middle of a channel than by its walls: one bin for it.
                let n_bins = if pressure {
                    ((segment.length() / dx).ceil() as usize).max(1)
                } else {
                    1
                };
                let mut bins = vec![BinStats::default(); n_bins];
                let outward = -segment.inward();
                for i in 0..p.n_fluid {
                    let (s, t) = segment.local(p.pos[i]);
                    if !segment.holds(s, t) || s > depth + 2.0 * dx {
                        continue;
                    }
                    let b = &mut bins[self.bin(segment, t).min(n_bins - 1)];
                    let rest = self.cfg.rest_density[p.phase[i] as usize];
                    let rel = (p.density(i) / rest) as f64;
                    if p.kind[i] == ParticleKind::Fluid && s > depth {
                        let mut speed = p.vel[i].dot(outward);
                        if pressure {
                            // The outgoing characteristic u + P / (ρ c) carried out, the
                            // incoming one set by the held pressure.
                            let held = self.held_pressure(k, &set_points[k], p, i);
                            let c = self.cfg.sound_speed[p.phase[i] as usize];
                            speed += (p.pressure[i] - held) / (p.density(i) * c);
                        }
                        b.out_speed += speed as f64;
                        b.fluid_rel += rel;
                        b.fluid += 1;
                    } else if p.kind[i] == ParticleKind::Buffer && s >= 0.0 {
                        b.zone_rel += rel;
                        b.zone += 1;
                    }
                }
                bins
            })
            .collect()
    }

    /// A valve's outward speed at `t` along its segment: its mean `opening ×
    /// max_flow_rate / length` spread by [`valve_profile`] (0 for a pressure outlet).
    fn valve_speed(&self, k: usize, opening: f64, t: Real) -> f64 {
        let outlet = &self.cfg.outlets[k];
        match outlet.control {
            OutletControl::Valve { max_flow_rate } => {
                opening * max_flow_rate as f64 / outlet.segment.length() as f64
                    * valve_profile(&outlet.segment, t)
            }
            OutletControl::Pressure => 0.0,
        }
    }

    /// The set points as the openings pass them at `time`: an inlet's velocity and a
    /// valve's opening times their [`start_ramp_share`] (the set points themselves, as
    /// commanded, are unchanged).
    pub fn ramped(
        &self,
        inflow: &[InflowSetPoint],
        outflow: &[OutletSetPoint],
        time: f64,
    ) -> (Vec<InflowSetPoint>, Vec<OutletSetPoint>) {
        let inflow = inflow
            .iter()
            .zip(&self.cfg.inlets)
            .map(|(s, i)| InflowSetPoint {
                velocity: s.velocity * start_ramp_share(i.start_ramp, time),
                ..*s
            })
            .collect();
        let outflow = outflow
            .iter()
            .zip(&self.cfg.outlets)
            .map(|(s, o)| OutletSetPoint {
                opening: s.opening * start_ramp_share(o.start_ramp, time),
                ..*s
            })
            .collect();
        (inflow, outflow)
    }

    /// Marks the fluid particles inside an outlet zone or an inlet's zone at the start as
    /// buffer particles, with their opening's velocity (at rest where it ramps up), and
    /// notes the first id the inlets will give.
    pub fn claim_initial_buffers(&mut self, p: &mut Particles) {
        self.state.first_fed_id = p.next_id;
        let (inflow, outflow) = self.initial_set_points();
        let (inflow, outflow) = self.ramped(&inflow, &outflow, 0.0);
        for i in 0..p.n_fluid {
            match self.place(p.pos[i], p.kind[i]) {
                Place::Inlet(k, _) => {
                    p.kind[i] = ParticleKind::Buffer;
                    let inlet = &self.cfg.inlets[k];
                    let t = inlet.segment.local(p.pos[i]).1;
                    let speed = inflow[k].velocity * self.inlet_share(k, t);
                    p.vel[i] = inlet.segment.inward() * speed as Real;
                }
                Place::Outlet(k, _) => {
                    p.kind[i] = ParticleKind::Buffer;
                    let outlet = &self.cfg.outlets[k];
                    let t = outlet.segment.local(p.pos[i]).1;
                    let speed = self.valve_speed(k, outflow[k].opening, t);
                    p.vel[i] = -outlet.segment.inward() * speed as Real;
                }
                _ => {}
            }
        }
    }

    /// Sets the buffers' pressures (after the EOS, before the walls and ghosts read them).
    /// A pressure outlet's buffer holds the set point at the middle of its segment plus the
    /// hydrostatic head `ρ g · (x − x_mid)`, so that a vertical outlet holds a water column
    /// too. Inlet and valve buffers, which prescribe a velocity, take the pressure of the
    /// fluid beside them, extrapolated with the body force as the walls do (Adami et al.
    /// 2012), so that gravity's head runs on through them; never below zero, and from
    /// their own EOS where no fluid is near.
    pub fn set_buffer_pressure(
        &self,
        p: &mut Particles,
        fluid: &FluidAround,
        set_points: &[OutletSetPoint],
    ) {
        let buffers: Vec<usize> = (0..p.n_fluid)
            .filter(|&i| p.kind[i] == ParticleKind::Buffer)
            .collect();
        let pressures: Vec<Real> = buffers
            .par_iter()
            .map(|&i| {
                if let Place::Outlet(k, _) = self.place(p.pos[i], p.kind[i])
                    && self.cfg.outlets[k].control == OutletControl::Pressure
                {
                    return self.held_pressure(k, &set_points[k], p, i);
                }
                // The buffers themselves do not count: they carry no pressure of their own.
                let beside = |j: usize, _: Vec2, _: Real| p.kind[j] != ParticleKind::Buffer;
                match extrapolate(
                    p,
                    fluid.neighbours,
                    fluid.kernel,
                    self.cfg.gravity,
                    i,
                    beside,
                ) {
                    Some(e) => e.pressure.max(0.0),
                    None => p.pressure[i],
                }
            })
            .collect();
        for (i, pressure) in buffers.into_iter().zip(pressures) {
            p.pressure[i] = pressure;
        }
    }

    /// What pressure outlet `k` holds at particle `i`: its set point at the middle of the
    /// segment plus the head of `i`'s density.
    fn held_pressure(&self, k: usize, set_point: &OutletSetPoint, p: &Particles, i: usize) -> Real {
        let segment = &self.cfg.outlets[k].segment;
        let middle = segment.point(0.0, 0.5 * (segment.from + segment.to));
        set_point.pressure as Real + p.density(i) * self.cfg.gravity.dot(p.pos[i] - middle)
    }

    /// True when some outlet holds a pressure (a set point that an evaluation pass reads).
    pub fn holds_pressure(&self) -> bool {
        self.cfg
            .outlets
            .iter()
            .any(|o| o.control == OutletControl::Pressure)
    }

    /// One step's inflow and outflow over `dt`, on the particles after the corrector
    /// (ghosts are cleared when anything changes; the caller rebuilds the lists).
    pub fn advance(
        &mut self,
        p: &mut Particles,
        inflow: &[InflowSetPoint],
        outflow: &[OutletSetPoint],
        dt: f64,
    ) -> OpeningsReport {
        let mut report = OpeningsReport::default();
        let depth = self.cfg.depth;
        let mut gone = Vec::new();
        let mut changed = false;
        let mut bins = self.outlet_bins(p, outflow);
        self.pay_withheld(&mut bins, dt);
        for i in 0..p.n_fluid {
            let place = self.place(p.pos[i], p.kind[i]);
            match (p.kind[i], place) {
                (ParticleKind::Buffer, Place::Inlet(_, s)) if s > depth => {
                    p.kind[i] = ParticleKind::Fluid;
                    changed = true;
                }
                (kind, Place::Inlet(k, _)) => {
                    // Fluid pushed back into the zone joins the buffer.
                    changed |= kind != ParticleKind::Buffer;
                    p.kind[i] = ParticleKind::Buffer;
                    let segment = self.cfg.inlets[k].segment;
                    let t = segment.local(p.pos[i]).1;
                    let speed = inflow[k].velocity * self.inlet_share(k, t);
                    p.vel[i] = segment.inward() * speed as Real;
                }
                (ParticleKind::Fluid, Place::Outlet(k, _)) => {
                    p.kind[i] = ParticleKind::Buffer;
                    let t = self.cfg.outlets[k].segment.local(p.pos[i]).1;
                    p.vel[i] = self.outlet_velocity(k, t, p.vel[i], &bins[k], &outflow[k]);
                    changed = true;
                }
                (ParticleKind::Buffer, Place::Outlet(k, s)) => {
                    if s < 0.0 {
                        let (phase, mass) = (p.phase[i] as usize, p.mass[i] as f64);
                        let run = &mut self.state.outlets[k];
                        run.mass_out[phase] += mass;
                        if p.id[i] >= self.state.first_fed_id {
                            run.fed_mass_out[phase] += mass;
                        }
                        gone.push(i);
                    } else {
                        let t = self.cfg.outlets[k].segment.local(p.pos[i]).1;
                        let v = self.outlet_velocity(k, t, p.vel[i], &bins[k], &outflow[k]);
                        p.vel[i] = v;
                    }
                }
                _ => {}
            }
        }
        let mut new = Vec::new();
        for (k, set_point) in inflow.iter().enumerate() {
            self.feed(k, set_point, dt, &mut new);
        }
        if changed || !gone.is_empty() || !new.is_empty() {
            p.clear_ghosts();
        }
        if !gone.is_empty() {
            report.removed = gone.len();
            p.remove(&gone);
        }
        if !new.is_empty() {
            report.created = new.len();
            p.insert(&new);
        }
        report
    }

    /// Moves each column of inlet `k` by its speed times `dt` and creates the particles
    /// that opens up behind them.
    fn feed(&mut self, k: usize, set_point: &InflowSetPoint, dt: f64, new: &mut Vec<NewParticle>) {
        let dx = self.cfg.dx as f64;
        let segment = self.cfg.inlets[k].segment;
        let inward = segment.inward();
        let columns = inlet_columns(&segment, self.cfg.dx);
        let spacing = segment.length() as f64 / columns as f64;
        // The buffer moved at the velocity it was given last step; from now on it moves
        // at the set point's.
        let moved = self.state.inlets[k].velocity;
        self.state.inlets[k].velocity = set_point.velocity;
        let phases = self.cfg.particle_mass.len();
        let window = &mut self.state.inlets[k].window;
        let changed = window.fractions != set_point.fractions
            || window.droplet_diameter != set_point.droplet_diameter;
        if changed || window.mass_in.len() != phases {
            // (A state saved before windows were kept starts its window here.)
            let restart = changed && window.mass_in.len() == phases;
            *window = InflowWindow::new(set_point, phases);
            if restart {
                self.restart_stream(k);
            }
        }
        self.state.inlets[k].window.duration += dt;
        for j in 0..columns {
            let t = segment.from as f64 + (j as f64 + 0.5) * spacing;
            let profile = self.profiles[k][j];
            self.state.inlets[k].back[j] += moved * profile * dt;
            // A new particle at the side as the column's front one leaves through the
            // inner edge: the zone keeps `depth / Δx` rows, and the ghosts beyond the
            // side continue each column evenly.
            while self.state.inlets[k].back[j] >= dx {
                let s = self.state.inlets[k].back[j] - dx;
                let q = self.state.inlets[k].rows[j] as f64 * dx;
                self.generate_ahead(k, q + dx, set_point);
                let phase = self.stream_phase(k, q, t, set_point);
                let mass = self.cfg.particle_mass[phase as usize];
                self.state.inlets[k].mass_in[phase as usize] += mass as f64;
                self.state.inlets[k].window.mass_in[phase as usize] += mass as f64;
                new.push(NewParticle {
                    kind: ParticleKind::Buffer,
                    phase,
                    mass,
                    pos: segment.point(s as Real, t as Real),
                    vel: inward * (set_point.velocity * profile) as Real,
                });
                let run = &mut self.state.inlets[k];
                run.back[j] = s;
                run.rows[j] += 1;
            }
        }
        // The slowest column has passed every droplet behind its stream coordinate.
        let run = &mut self.state.inlets[k];
        let slowest = run.rows.iter().copied().min().unwrap_or(0);
        let passed = slowest as f64 * dx - 2.0 * dx;
        run.droplets.retain(|d| d.q + d.radius >= passed);
    }

    /// After a change of inlet `k`'s fractions or droplet diameter: the droplets laid out
    /// ahead that no column has reached yet are dropped, and the stream is laid out again
    /// from the most advanced column at the new set point (those already coming in finish
    /// coming in). Without it a change would come in only after the block laid out before
    /// it, twenty radii of stream later.
    fn restart_stream(&mut self, k: usize) {
        let dx = self.cfg.dx as f64;
        let run = &mut self.state.inlets[k];
        let front = run.rows.iter().copied().max().unwrap_or(0) as f64 * dx;
        run.droplets.retain(|d| d.q - d.radius < front);
        run.generated = run.generated.min(front);
    }

    fn stream_phase(&self, k: usize, q: f64, t: f64, set_point: &InflowSetPoint) -> u8 {
        let run = &self.state.inlets[k];
        run.droplets
            .iter()
            .find(|d| (d.q - q).powi(2) + (d.t - t).powi(2) <= d.radius * d.radius)
            .map_or_else(
                || continuous_phase(&self.cfg.inlets[k].roles, set_point),
                |d| d.phase,
            )
    }

    /// Lays out droplets block by block until the stream is generated past `q` (see
    /// [`Stream::lay_out_block`]).
    fn generate_ahead(&mut self, k: usize, q: f64, set_point: &InflowSetPoint) {
        let inlet = &self.cfg.inlets[k];
        let stream = Stream {
            span: (inlet.segment.from as f64, inlet.segment.to as f64),
            dx: self.cfg.dx as f64,
            seed: inlet.seed,
            index: k,
            roles: inlet.roles,
            continuous: continuous_phase(&inlet.roles, set_point),
        };
        let radius = 0.5 * set_point.droplet_diameter;
        while self.state.inlets[k].generated < q + 2.0 * radius + stream.dx {
            let run = &mut self.state.inlets[k];
            let start = run.generated;
            run.generated += stream.lay_out_block(run.blocks, start, set_point, &mut run.droplets);
            run.blocks += 1;
        }
    }
}

/// The share of its set point an opening with a start ramp of `ramp` s passes at `time`:
/// `(1 − cos(π time / ramp)) / 2` up to `ramp`, 1 from then on (and with no ramp). A feed
/// and a valve opened at once start the vessel's level sloshing: in the separator a seiche
/// of about 8 mm, the section's liquid at 0.09 m/s on the mean by t = 0.35
/// (docs/validation.md).
pub fn start_ramp_share(ramp: f64, time: f64) -> f64 {
    if ramp > 0.0 && time < ramp {
        0.5 * (1.0 - (std::f64::consts::PI * time.max(0.0) / ramp).cos())
    } else {
        1.0
    }
}

/// The columns an inlet makes its particles in: one per Δx along its segment.
pub fn inlet_columns(segment: &Segment, dx: Real) -> usize {
    ((segment.length() / dx).round() as usize).max(1)
}

/// An inlet's inward speed in each of its columns over its mean: rising linearly from 0
/// at each end to a plateau `2 Δx` in (read at the columns' centres), scaled so that the
/// columns' mean is 1: the commanded velocity is the mean, and the plateau is 1.25 times
/// it on a segment 10 Δx long. An inlet that moved as one plug up to its ends sheared the
/// fluid at rest on the wall beside it: the separator stopped in the corner under its feed
/// and in the gas above it (docs/validation.md), as a valve at one speed had.
pub fn inlet_profile(segment: &Segment, dx: Real) -> Vec<f64> {
    let columns = inlet_columns(segment, dx);
    let spacing = segment.length() as f64 / columns as f64;
    let ramp: Vec<f64> = (0..columns)
        .map(|j| {
            let from_end = (j.min(columns - 1 - j) as f64 + 0.5) * spacing;
            (from_end / (2.0 * dx as f64)).min(1.0)
        })
        .collect();
    let mean = ramp.iter().sum::<f64>() / columns as f64;
    ramp.into_iter().map(|r| r / mean).collect()
}

/// A valve's outward speed at `t` along its segment over its mean: the parabola
/// `6 τ (1 − τ)`, `τ = (t − from) / length`, whose mean is 1. It vanishes at the ends, as
/// the flow in a pipe does at its walls: a buffer that moved at one speed up to its ends
/// sheared the fluid at rest on the wall beside it and drew a particle into the corner
/// there until its density left the bound (the separator's water valve at t = 1.14 s,
/// docs/validation.md).
fn valve_profile(segment: &Segment, t: Real) -> f64 {
    let tau = ((t - segment.from) / segment.length()).clamp(0.0, 1.0) as f64;
    6.0 * tau * (1.0 - tau)
}

/// The continuous role's phase: the role with the largest fraction that the inlet has.
pub fn continuous_phase(roles: &[Option<u8>; 3], set_point: &InflowSetPoint) -> u8 {
    (0..3)
        .filter(|&r| roles[r].is_some())
        .max_by(|&a, &b| set_point.fractions[a].total_cmp(&set_point.fractions[b]))
        .and_then(|r| roles[r])
        .expect("an inlet has at least one role")
}

/// What lays out an inlet's droplets.
#[derive(Clone, Copy, Debug)]
pub struct Stream {
    /// The inlet's segment `(from, to)` along its side, in m.
    pub span: (f64, f64),
    /// The particle spacing: the gap the droplets keep between them.
    pub dx: f64,
    /// The inlet's seed.
    pub seed: u64,
    /// The inlet's index in name order, so that two inlets with one seed differ.
    pub index: usize,
    /// The scene phase of each of `[oil, water, gas]`, where the inlet has it.
    pub roles: [Option<u8>; 3],
    /// The continuous phase ([`continuous_phase`]), laid out as no droplets.
    pub continuous: u8,
}

/// Blocks laid out by [`Stream::delivered_fractions`].
const CHECKED_BLOCKS: u64 = 4;

impl Stream {
    /// Lays out one block of droplets from `start` upstream and returns its length. A
    /// block is as long as ten droplets (at least ten rows) and draws its droplets from a
    /// generator seeded by the inlet's seed and the block number, so a resumed run lays out
    /// the same ones. Placement is random and sequential: a droplet is kept where it clears
    /// every other by one Δx, until each dispersed role's area reaches its fraction or a
    /// thousand tries per droplet have failed ([`Stream::delivered_fractions`] tells).
    pub fn lay_out_block(
        &self,
        block: u64,
        start: f64,
        set_point: &InflowSetPoint,
        droplets: &mut Vec<StreamDroplet>,
    ) -> f64 {
        let (from, to) = self.span;
        let dx = self.dx;
        let radius = 0.5 * set_point.droplet_diameter;
        let length = (20.0 * radius).max(10.0 * dx);
        // Per inlet and block: two inlets with the same seed lay out different streams.
        let block = block.wrapping_add((self.index as u64) << 40);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
            self.seed ^ block.wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        let fits = radius > 0.0 && to - from > 2.0 * radius;
        for role in 0..3 {
            let Some(phase) = self.roles[role] else {
                continue;
            };
            if phase == self.continuous || !fits || set_point.fractions[role] <= 0.0 {
                continue;
            }
            let area = std::f64::consts::PI * radius * radius;
            let wanted = (set_point.fractions[role] * length * (to - from) / area).round();
            let mut placed = 0.0;
            let mut tries = 0;
            while placed < wanted && tries < 1000 * (wanted as usize).max(1) {
                tries += 1;
                let c = StreamDroplet {
                    q: start + rng.random_range(0.0..length),
                    t: rng.random_range(from + radius..to - radius),
                    radius,
                    phase,
                };
                let clear = droplets.iter().all(|d| {
                    let gap = d.radius + c.radius + dx;
                    (d.q - c.q).powi(2) + (d.t - c.t).powi(2) >= gap * gap
                });
                if clear {
                    droplets.push(c);
                    placed += 1.0;
                }
            }
        }
        length
    }

    /// The area share of each role's droplets in the stream's first blocks, as the inlet
    /// will lay them out (the continuous role gets the rest): where it falls short of the
    /// set point the droplets do not fit at a Δx apart.
    pub fn delivered_fractions(&self, set_point: &InflowSetPoint) -> [f64; 3] {
        let mut droplets = Vec::new();
        let mut length = 0.0;
        for block in 0..CHECKED_BLOCKS {
            length += self.lay_out_block(block, length, set_point, &mut droplets);
        }
        let width = self.span.1 - self.span.0;
        let mut shares = [0.0; 3];
        for (role, share) in shares.iter_mut().enumerate() {
            let Some(phase) = self.roles[role] else {
                continue;
            };
            if phase == self.continuous {
                continue;
            }
            let area: f64 = droplets
                .iter()
                .filter(|d| d.phase == phase)
                .map(|d| std::f64::consts::PI * d.radius * d.radius)
                .sum();
            *share = area / (length * width);
        }
        let continuous = self.roles.iter().position(|r| *r == Some(self.continuous));
        if let Some(c) = continuous {
            shares[c] = 1.0 - shares.iter().sum::<f64>();
        }
        shares
    }
}

fn sum_columns<'a>(columns: impl Iterator<Item = &'a Vec<f64>>) -> Vec<f64> {
    let mut total: Vec<f64> = Vec::new();
    for c in columns {
        total.resize(c.len().max(total.len()), 0.0);
        for (t, v) in total.iter_mut().zip(c) {
            *t += v;
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box the tests' openings sit on.
    const LO: Vec2 = Vec2::ZERO;
    const HI: Vec2 = Vec2::new(0.02, 0.01);

    fn inlet(dx: Real) -> Openings {
        Openings::new(OpeningsConfig {
            inlets: vec![InletConfig {
                name: "feed".into(),
                segment: Segment::on_box_side(0, 0.0, 0.01, LO, HI),
                roles: [Some(1), Some(0), Some(2)],
                seed: 3,
                initial: InflowSetPoint {
                    velocity: 0.0,
                    fractions: [0.0, 1.0, 0.0],
                    droplet_diameter: 0.0,
                },
                start_ramp: 0.0,
            }],
            outlets: Vec::new(),
            depth: 5.0 * dx,
            dx,
            gravity: Vec2::ZERO,
            particle_mass: vec![1.0, 0.8, 0.001],
            rest_density: vec![1.0, 0.8, 0.001],
            sound_speed: vec![1.0; 3],
        })
    }

    #[test]
    fn the_stream_holds_each_dispersed_fraction_of_its_area() {
        let mut o = inlet(2.5e-4);
        let set_point = InflowSetPoint {
            velocity: 0.01,
            fractions: [0.15, 0.8, 0.05],
            droplet_diameter: 0.001,
        };
        o.generate_ahead(0, 0.2, &set_point);
        let run = &o.state.inlets[0];
        let area = |phase: u8| {
            run.droplets
                .iter()
                .filter(|d| d.phase == phase)
                .map(|d| std::f64::consts::PI * d.radius * d.radius)
                .sum::<f64>()
                / (run.generated * 0.01)
        };
        let (oil, gas) = (area(1), area(2));
        assert!((oil - 0.15).abs() < 0.003, "oil {oil}");
        assert!((gas - 0.05).abs() < 0.003, "gas {gas}");
        // No droplet overlaps another or leaves the segment.
        for (k, a) in run.droplets.iter().enumerate() {
            assert!(a.t - a.radius >= 0.0 && a.t + a.radius <= 0.01);
            for b in &run.droplets[k + 1..] {
                let d = ((a.q - b.q).powi(2) + (a.t - b.t).powi(2)).sqrt();
                assert!(d >= a.radius + b.radius + 2.5e-4 * 0.999);
            }
        }
        // The same seed lays out the same stream.
        let mut again = inlet(2.5e-4);
        again.generate_ahead(0, 0.2, &set_point);
        assert_eq!(again.state, o.state);
    }

    #[test]
    fn each_side_makes_its_rows_at_the_side_and_moves_them_inward() {
        let dx: Real = 2.5e-4;
        for side in 0..4 {
            let mut o = inlet(dx);
            let segment = Segment::on_box_side(side, 0.0025, 0.005, LO, HI);
            o.cfg.inlets[0].segment = segment;
            o.profiles = vec![inlet_profile(&segment, dx)];
            o.state = Openings::new(o.cfg.clone()).state;
            let mut p = Particles::default();
            let set_point = InflowSetPoint {
                velocity: 0.01,
                fractions: [0.0, 1.0, 0.0],
                droplet_diameter: 0.0,
            };
            o.state.inlets[0].velocity = 0.01;
            // One Δx of inflow on the mean: each column moved its share of it from half a
            // Δx, so the eight columns that moved at least half a Δx made a particle, at
            // the distance from the side they moved past one Δx.
            o.advance(&mut p, &[set_point], &[], dx as f64 / 0.01);
            assert_eq!(p.n_fluid, 8, "side {side}");
            let inward = segment.inward();
            for i in 0..p.n_fluid {
                let (s, t) = segment.local(p.pos[i]);
                let share = o.inlet_share(0, t);
                assert!(share >= 0.5, "side {side}: t = {t}");
                let expected = (share as Real - 0.5) * dx;
                assert!((s - expected).abs() < 1e-9, "side {side}: s = {s}");
                assert!((0.0025..0.005).contains(&t), "side {side}: t = {t}");
                assert_eq!(p.vel[i], inward * (0.01 * share) as Real);
                assert_eq!(p.kind[i], ParticleKind::Buffer);
            }
        }
    }

    /// The profile's mean is 1 (the commanded velocity is the inflow's), it rises from the
    /// ends over two Δx and is flat between; a segment of one or two columns moves as one.
    #[test]
    fn an_inlet_slows_by_its_ends_and_keeps_its_mean() {
        let dx: Real = 0.001;
        let segment = |columns: usize| Segment::on_box_side(0, 0.0, columns as Real * dx, LO, HI);
        let profile = inlet_profile(&segment(10), dx);
        let mean = profile.iter().sum::<f64>() / 10.0;
        assert!((mean - 1.0).abs() < 1e-12, "{mean}");
        let expected = [0.3125, 0.9375, 1.25, 1.25, 1.25];
        for (j, want) in expected.iter().enumerate() {
            assert!((profile[j] - want).abs() < 1e-12, "{j}: {}", profile[j]);
            assert!(
                (profile[9 - j] - want).abs() < 1e-12,
                "{j}: {}",
                profile[9 - j]
            );
        }
        for columns in [1, 2] {
            let flat = inlet_profile(&segment(columns), dx);
            assert!(flat.iter().all(|&s| (s - 1.0).abs() < 1e-12), "{flat:?}");
        }
    }

    #[test]
    fn fluid_pushed_into_an_inlet_zone_joins_its_buffer() {
        let dx: Real = 2.5e-4;
        let mut o = inlet(dx);
        let mut p = Particles::default();
        p.insert(&[NewParticle {
            kind: ParticleKind::Fluid,
            phase: 0,
            mass: 1.0,
            pos: Vec2::new(3.0 * dx, 0.005),
            vel: Vec2::new(-0.001, 0.0),
        }]);
        let set_point = InflowSetPoint {
            velocity: 0.01,
            fractions: [0.0, 1.0, 0.0],
            droplet_diameter: 0.0,
        };
        o.advance(&mut p, &[set_point], &[], 1e-6);
        assert_eq!(p.kind[0], ParticleKind::Buffer);
        // Its column's speed: the plateau of a segment 40 Δx long, 1/0.95 of the mean.
        assert_eq!(
            p.vel[0],
            Vec2::new((0.01 * o.inlet_share(0, 0.005)) as Real, 0.0)
        );
        assert!((o.inlet_share(0, 0.005) - 1.0 / 0.95).abs() < 1e-12);
        // Past the zone it is fluid again, and a fluid particle beyond one depth is left
        // alone even within the two depths where the inlet follows its buffer.
        p.pos[0].x = 6.0 * dx;
        o.advance(&mut p, &[set_point], &[], 1e-6);
        assert_eq!(p.kind[0], ParticleKind::Fluid);
        o.advance(&mut p, &[set_point], &[], 1e-6);
        assert_eq!(p.kind[0], ParticleKind::Fluid);
    }

    #[test]
    fn an_inlet_creates_a_particle_per_dx_each_column_moves_and_counts_its_mass() {
        let dx = 2.5e-4;
        let mut o = inlet(dx);
        let mut p = Particles::default();
        let set_point = InflowSetPoint {
            velocity: 0.01,
            fractions: [0.0, 1.0, 0.0],
            droplet_diameter: 0.0,
        };
        o.state.inlets[0].velocity = 0.01;
        // 10 rows' worth of inflow on the mean in 100 steps: each column, from half a Δx
        // behind, made one particle per Δx it moved.
        for _ in 0..100 {
            o.advance(&mut p, &[set_point], &[], (10.0 * dx / 0.01) / 100.0);
        }
        let profile = inlet_profile(&o.cfg.inlets[0].segment, dx);
        assert_eq!(profile.len(), 40);
        let mut made = 0;
        for (j, share) in profile.iter().enumerate() {
            let expected = (0.5 + 10.0 * share).floor() as u64;
            assert_eq!(o.state.inlets[0].rows[j], expected, "column {j}");
            made += expected as usize;
        }
        // Within a particle per column of the mean's 400.
        assert!(made.abs_diff(400) <= 40, "{made}");
        assert_eq!(p.n_fluid, made);
        assert!(p.phase.iter().all(|&ph| ph == 0), "all water");
        assert!((o.mass_in()[0] - made as f64).abs() < 1e-9);
    }
    /// A start ramp scales what the openings pass, smoothly from 0 to the set point, and
    /// leaves the set point itself alone; after the ramp, and without one, the set point
    /// passes whole.
    #[test]
    fn a_start_ramp_opens_an_inlet_smoothly_and_then_passes_its_set_point() {
        assert_eq!(start_ramp_share(0.0, 0.0), 1.0);
        assert_eq!(start_ramp_share(0.5, 0.0), 0.0);
        assert!((start_ramp_share(0.5, 0.25) - 0.5).abs() < 1e-12);
        assert_eq!(start_ramp_share(0.5, 0.5), 1.0);
        assert_eq!(start_ramp_share(0.5, 2.0), 1.0);
        let mut o = inlet(2.5e-4);
        o.cfg.inlets[0].start_ramp = 0.5;
        let set_point = InflowSetPoint {
            velocity: 0.01,
            fractions: [0.0, 1.0, 0.0],
            droplet_diameter: 0.0,
        };
        let (early, _) = o.ramped(&[set_point], &[], 0.125);
        let share = 0.5 * (1.0 - (std::f64::consts::PI / 4.0).cos());
        assert!((early[0].velocity - 0.01 * share).abs() < 1e-15);
        assert_eq!(early[0].fractions, set_point.fractions);
        let (late, _) = o.ramped(&[set_point], &[], 0.6);
        assert_eq!(late[0], set_point);
    }

    /// A valve's buffer moves as the flow in a pipe does: at rest by the segment's ends,
    /// 1.5 times the mean in the middle, the mean `opening × max_flow_rate / length`. At
    /// one speed up to its ends it drew the fluid at rest beside it into the corner there.
    #[test]
    fn a_valve_moves_its_buffer_in_a_parabola_that_vanishes_at_its_ends() {
        let dx: Real = 2.5e-4;
        let mut o = inlet(dx);
        o.cfg.inlets.clear();
        let initial = OutletSetPoint {
            opening: 0.5,
            pressure: f64::NAN,
        };
        o.cfg.outlets.push(OutletConfig {
            name: "drain".into(),
            segment: Segment::on_box_side(2, 0.004, 0.012, LO, HI),
            control: OutletControl::Valve {
                max_flow_rate: 8e-4,
            },
            initial,
            start_ramp: 0.0,
        });
        // The zone's bottom row, one particle per column of the segment.
        let new: Vec<NewParticle> = (0..32)
            .map(|c| NewParticle {
                kind: ParticleKind::Fluid,
                phase: 0,
                mass: 1.0,
                pos: Vec2::new(0.004 + (c as Real + 0.5) * dx, 0.5 * dx),
                vel: Vec2::ZERO,
            })
            .collect();
        let mut p = Particles::default();
        p.insert(&new);
        o.claim_initial_buffers(&mut p);
        let claimed = p.vel.clone();
        o.advance(&mut p, &[], &[initial], 1e-9);
        assert_eq!(p.vel, claimed, "the step keeps the start's velocities");
        let mean = 0.5 * 8e-4 / 0.008; // m/s
        let speeds: Vec<f64> = p.vel.iter().map(|v| -v.y as f64).collect();
        assert!(p.vel.iter().all(|v| v.x == 0.0));
        let average = speeds.iter().sum::<f64>() / 32.0;
        assert!((average / mean - 1.0).abs() < 1e-3, "{average} {mean}");
        for end in [speeds[0], speeds[31]] {
            assert!(end < 0.1 * mean, "{end} at an end");
        }
        assert!((speeds[15] / mean - 1.5).abs() < 0.01, "{}", speeds[15]);
    }
    /// An outlet on the top face of a wall 2 mm thick at y = 5 mm takes the fluid in front
    /// of the face and what has just crossed it, never the fluid under the wall.
    #[test]
    fn an_outlet_on_a_walls_face_reaches_only_through_the_wall() {
        let dx: Real = 2.5e-4;
        let mut o = inlet(dx);
        o.cfg.inlets.clear();
        let segment = Segment {
            side: 2,
            line: 0.005,
            from: 0.004,
            to: 0.008,
            behind: 0.002,
        };
        assert!(!segment.on_box());
        o.cfg.outlets.push(OutletConfig {
            name: "drain".into(),
            segment,
            control: OutletControl::Pressure,
            initial: OutletSetPoint {
                opening: f64::NAN,
                pressure: 0.0,
            },
            start_ramp: 0.0,
        });
        assert!(
            o.cfg.open_segments().is_empty(),
            "no ghosts at a wall's face"
        );
        let at = |y: Real| o.place(Vec2::new(0.006, y), ParticleKind::Buffer);
        assert!(matches!(at(0.0055), Place::Outlet(0, s) if (s - 0.0005).abs() < 1e-9));
        assert!(matches!(at(0.0049), Place::Outlet(0, s) if s < 0.0));
        assert!(matches!(at(0.0029), Place::Elsewhere), "under the wall");
        assert!(matches!(at(0.0063), Place::Elsewhere), "beyond the zone");
    }

    /// A pressure outlet lets out the mean of the characteristic that reaches it, not its
    /// outward halves: a swing in and out lets nothing out, a steady outflow passes as it
    /// is, and backflow held back is at most a Δx.
    #[test]
    fn a_pressure_outlet_pays_back_the_backflow_it_held_back() {
        let dx: Real = 2.5e-4;
        let mut o = inlet(dx);
        o.cfg.inlets.clear();
        o.cfg.outlets.push(OutletConfig {
            name: "drain".into(),
            segment: Segment::on_box_side(2, 0.0, dx, LO, HI),
            control: OutletControl::Pressure,
            initial: OutletSetPoint {
                opening: f64::NAN,
                pressure: 0.0,
            },
            start_ramp: 0.0,
        });
        o.state = Openings::new(o.cfg.clone()).state;
        let let_out = |o: &mut Openings, w: f64, dt: f64| {
            let mut bins = vec![vec![BinStats {
                out_speed: w,
                fluid: 1,
                ..BinStats::default()
            }]];
            o.pay_withheld(&mut bins, dt);
            assert!(bins[0][0].speed >= 0.0);
            bins[0][0].speed * dt
        };
        // Sound of 1 cm/s at 100 Hz for ten periods, inward first: clamped alone it would
        // let out 0.01 / π m/s on the mean, 3.2e-4 m in the 0.1 s.
        let dt = 1e-5;
        let swing: f64 = (0..10_000)
            .map(|k| {
                let w = -0.01 * (2.0 * std::f64::consts::PI * 100.0 * k as f64 * dt).sin();
                let_out(&mut o, w, dt)
            })
            .sum();
        assert!(swing.abs() < 1e-7, "the swing let out {swing} m");
        // A steady outflow passes as it is once nothing is held back.
        let steady = let_out(&mut o, 0.02, dt);
        assert!((steady - 0.02 * dt).abs() < 1e-12, "{steady}");
        // A long backflow is held back up to a Δx only: then the outflow moves again.
        for _ in 0..5000 {
            let_out(&mut o, -0.01, dt);
        }
        assert_eq!(o.state.outlets[0].withheld, vec![dx as f64]);
        let paid: f64 = (0..5000).map(|_| let_out(&mut o, 0.01, dt)).sum();
        assert!(
            (paid - (0.01 * 5000.0 * dt - dx as f64)).abs() < 1e-12,
            "{paid}"
        );
    }
}
