//! Scene files: the TOML schema, `--set` overrides, validation, and building a solver.
//!
//! A scene lists the phases, the bodies that fill the domain, the boundary of each side, the
//! physics modules it needs (a module table that is absent, or has `enabled = false`, is off)
//! and the numerics. Unknown keys and method tags are errors that name them.

mod build;
mod droplets;
mod overrides;
mod pairs;
pub mod preset;
mod validate;

pub use build::BuiltScene;
pub use pairs::PhasePairs;
pub use validate::{MAX_DISPERSED_FRACTION, MIN_DROPLET_CELLS};

use crate::sph::boundary::SideKind;
use crate::sph::kernel::KernelKind;
use crate::sph::neighbours::FactorPrecision;
use crate::sph::physics::pressure_gradient::BackgroundIn;
use crate::sph::physics::shifting::ShiftNeighbours;
use crate::sph::physics::surface_tension::CurvatureScheme;
use crate::sph::physics::walls::WallPressure;
use crate::sph::solver::Scheme;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use thiserror::Error;

/// What can be wrong with a scene.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene {file}: {cause}")]
    Io {
        /// File name.
        file: String,
        /// Cause (in the message, so not a `source`: a chain would print it twice).
        cause: std::io::Error,
    },
    /// TOML syntax, an unknown key, an unknown tag or a wrongly typed value.
    #[error("scene {file}: {message}")]
    Schema {
        /// File name.
        file: String,
        /// The parser's message (it names the key and, for tags, the allowed ones).
        message: String,
    },
    /// A `--preset` that cannot be read.
    #[error("--preset {name}: {reason}")]
    Preset {
        /// The preset as given.
        name: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// A `--set KEY=VALUE` that cannot be applied.
    #[error("--set {assignment}: {reason}")]
    Override {
        /// The assignment as given.
        assignment: String,
        /// Why it failed.
        reason: String,
    },
    /// A value out of its allowed range.
    #[error("scene {file}: {key} = {value} is invalid: {allowed}")]
    Invalid {
        /// File name.
        file: String,
        /// Dotted key.
        key: String,
        /// The offending value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

/// A whole scene file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The file it was read from (or the name given to [`Scene::parse`]), for errors of
    /// building it; not part of the scene as run.
    #[serde(skip)]
    pub source: String,
    /// Short name, used in outputs.
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// The rectangular domain.
    pub domain: Domain,
    /// What each side does.
    pub boundary: BoundarySpec,
    /// Phases by name (`[phase.water]`).
    pub phase: BTreeMap<String, PhaseSpec>,
    /// Bodies filling the domain, in order: a later body overwrites an earlier one.
    pub body: Vec<Body>,
    /// Fixed wall particles (`[[wall]]`): lattice points inside a wall's shape become wall
    /// particles instead of fluid, whatever body covers them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wall: Vec<WallSpec>,
    /// Characteristic scales for the sound speed, background pressure and shifting.
    #[serde(default)]
    pub characteristic: Characteristic,
    /// Equation-of-state settings.
    #[serde(default)]
    pub eos: EosSpec,
    /// Gravity module.
    pub gravity: Option<GravitySpec>,
    /// Surface tension module.
    pub surface_tension: Option<SurfaceTensionSpec>,
    /// Interface repulsion module.
    pub repulsion: Option<RepulsionSpec>,
    /// Particle shifting module.
    pub shifting: Option<ShiftingSpec>,
    /// Viscosity settings.
    #[serde(default)]
    pub viscosity: ViscositySpec,
    /// Resolution, kernel, time stepping and output.
    pub numerics: Numerics,
    /// Heat module: temperatures, conduction, melting, buoyancy (`[heat]`). Absent: no
    /// temperature field and no thermal pass.
    pub heat: Option<HeatSpec>,
    /// Heater zones by name (`[heater.bottom]`): the targets of heater commands. Needs
    /// `[heat]`.
    #[serde(default)]
    pub heater: BTreeMap<String, HeaterSpec>,
    /// Inlets by name (`[inlet.left]`): where fluid comes in, the targets of inflow
    /// commands.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub inlet: BTreeMap<String, InletSpec>,
    /// Outlets by name (`[outlet.water]`): where fluid leaves.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub outlet: BTreeMap<String, OutletSpec>,
    /// Which phases make the bubbles and droplets (`[bodies]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bodies: Option<BodiesSpec>,
    /// What the separator metrics read (`[separator]`); without it they are NaN.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub separator: Option<SeparatorSpec>,
}

/// `[separator]`: the phases that play oil, water and gas, the settling section where the
/// levels are read, and the outlets that take the oil and the water, for the separator
/// metrics on `/bubbly/metrics`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeparatorSpec {
    /// `{ oil = "...", water = "...", gas = "..." }`: scene phase names, at least one.
    pub phases: InflowRoles,
    /// `[x0, x1]` of the settling section in m (default: the domain's width).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section: Option<[f64; 2]>,
    /// The outlet the separated oil leaves by (the separation efficiency and the oil
    /// outlet's water cut).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oil_outlet: Option<String>,
    /// The outlet the water leaves by (its oil cut).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub water_outlet: Option<String>,
}

/// `[bodies]`: the phases whose connected regions are the bubbles and droplets that the
/// contours, the metrics and the tracker follow.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodiesSpec {
    /// Phase names. Unset (no `[bodies]`): every phase but the one with the most particles,
    /// which suits one continuous phase; a layered scene (a separator, a lens at an
    /// interface) names its dispersed phases here.
    pub phases: Vec<String>,
}

/// `[viscosity]`: how the viscous force between two phases is formed.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscositySpec {
    /// `harmonic` (default, docs/method.md Eq 18) or `arithmetic`.
    #[serde(default)]
    pub interface_average: crate::sph::physics::viscosity::InterfaceAverage,
    /// `auto` (default: `laplacian_with_transpose` where the phases' viscosities differ, else
    /// `laplacian`), `laplacian` (the paper's type 2, Eq 18; it drops interface shear where μ
    /// jumps), `laplacian_with_transpose` (type 2 plus that shear) or `stress` (type 1, Eq 19).
    #[serde(default)]
    pub form: crate::sph::physics::viscosity::ViscousForm,
}

/// `[heat]`: the thermal module's scene-wide settings (properties are per phase).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeatSpec {
    /// Module switch.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Temperature in K of every particle whose body or wall sets none.
    pub initial_temperature: f64,
    /// Reference temperature in K of the Boussinesq buoyancy (default: the initial one).
    pub reference_temperature: Option<f64>,
    /// Box sides held at a fixed temperature in K (`{ top = 290.0 }`); a side neither
    /// listed here nor covered by a heater zone is adiabatic.
    #[serde(default)]
    pub side_temperature: SideTemperatures,
}

/// A fixed temperature per box side, in K.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SideTemperatures {
    /// x = min.
    pub left: Option<f64>,
    /// x = max.
    pub right: Option<f64>,
    /// y = min.
    pub bottom: Option<f64>,
    /// y = max.
    pub top: Option<f64>,
}

impl SideTemperatures {
    /// `[left, right, bottom, top]`.
    pub fn as_array(&self) -> [Option<f64>; 4] {
        [self.left, self.right, self.bottom, self.top]
    }
}

/// `[phase.NAME.melting]`: a phase that can be solid, melting over `[solidus, liquidus]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeltingSpec {
    /// Temperature in K where melting starts.
    pub solidus: f64,
    /// Temperature in K where it is complete (default: the solidus, a sharp melting point).
    pub liquidus: Option<f64>,
    /// Latent heat in J/kg.
    pub latent_heat: f64,
    /// Conductivity of the solid in W/m/K (default: the phase's).
    pub solid_conductivity: Option<f64>,
    /// Heat capacity of the solid in J/kg/K (default: the phase's).
    pub solid_heat_capacity: Option<f64>,
}

/// `[heater.NAME]`: a heated zone (a box side, part of one, or the wall particles inside a
/// rectangle) and the temperatures a command may ask of it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeaterSpec {
    /// The box side it holds (its mirror wall).
    pub side: Option<Side>,
    /// Only this part of the side, `[from, to]` along it (x for bottom and top, y for left
    /// and right).
    pub range: Option<[f64; 2]>,
    /// Or: the `[[wall]]` particles inside this rectangle.
    pub walls: Option<Rectangle>,
    /// Or: the particles of the `[[wall]]` with this name.
    pub wall: Option<String>,
    /// Temperature at the start in K.
    pub temperature: f64,
    /// Lowest temperature a command may set in K.
    #[serde(default = "default_min_temperature")]
    pub min_temperature: f64,
    /// Highest temperature a command may set in K.
    pub max_temperature: f64,
    /// Fastest ramp a command may ask for in K/s.
    #[serde(default = "default_max_ramp")]
    pub max_ramp_rate: f64,
}

/// `[inlet.NAME]`: an inflow opening on a side (or part of one), what it lets in at the
/// start and the velocities a command may ask of it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InletSpec {
    /// The side it sits on.
    pub side: Side,
    /// Only this part of the side, `[from, to]` along it (default: all of it).
    pub range: Option<[f64; 2]>,
    /// Inflow velocity at the start in m/s.
    #[serde(default)]
    pub velocity: f64,
    /// Highest velocity a command may set in m/s.
    pub max_velocity: f64,
    /// Which scene phase plays oil, water and gas in inflow commands (default: the densest
    /// phase is water).
    pub phases: Option<InflowRoles>,
    /// Volume fractions at the start (default: all of the water role, or of the one role).
    pub fractions: Option<InflowFractions>,
    /// Diameter of the dispersed droplets and bubbles at the start, in m (needed when a
    /// fraction other than the largest is above 0).
    #[serde(default)]
    pub droplet_diameter: f64,
    /// Seed of the inflow's droplet generator.
    #[serde(default)]
    pub seed: u64,
    /// Seconds over which the inflow rises smoothly from 0 to its set point at the start
    /// (0: at once).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub start_ramp: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// `phases = { oil = "...", water = "...", gas = "..." }` of an inlet: scene phase names.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InflowRoles {
    /// The phase that plays oil.
    pub oil: Option<String>,
    /// The phase that plays water.
    pub water: Option<String>,
    /// The phase that plays gas.
    pub gas: Option<String>,
}

impl InflowRoles {
    /// `[oil, water, gas]`.
    pub fn as_array(&self) -> [Option<&str>; 3] {
        [&self.oil, &self.water, &self.gas].map(|r| r.as_deref())
    }
}

/// `fractions = { oil = ..., water = ..., gas = ... }` of an inlet (missing ones are 0).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InflowFractions {
    /// Oil volume fraction.
    #[serde(default)]
    pub oil: f64,
    /// Water volume fraction.
    #[serde(default)]
    pub water: f64,
    /// Gas volume fraction.
    #[serde(default)]
    pub gas: f64,
}

impl InflowFractions {
    /// `[oil, water, gas]`.
    pub fn as_array(&self) -> [f64; 3] {
        [self.oil, self.water, self.gas]
    }
}

/// `[outlet.NAME]`: an outflow opening on a side (or part of one), or on a face of a named
/// `[[wall]]` rectangle, held at a pressure or metered by a valve.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutletSpec {
    /// The box side it sits on, or with `wall`, that face of the wall.
    pub side: Side,
    /// The `[[wall]]` (a rectangle) whose face it opens, rather than a box side: the fluid
    /// that crosses the face leaves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<String>,
    /// Only this part of the side or face, `[from, to]` along it (default: all of it).
    pub range: Option<[f64; 2]>,
    /// A pressure outlet: its buffer's pressure in Pa.
    pub pressure: Option<f64>,
    /// A valve: its flow rate when fully open, in m²/s (volume per metre of depth).
    pub max_flow_rate: Option<f64>,
    /// A valve's opening at the start, in [0, 1].
    #[serde(default = "default_opening")]
    pub opening: f64,
    /// A valve's: seconds over which its opening rises smoothly from 0 to its set point at
    /// the start (0: at once).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub start_ramp: f64,
}

fn default_opening() -> f64 {
    1.0
}

/// A side of the rectangular domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// x = min.
    Left,
    /// x = max.
    Right,
    /// y = min.
    Bottom,
    /// y = max.
    Top,
}

impl Side {
    /// Index in `[left, right, bottom, top]`.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
            Side::Bottom => 2,
            Side::Top => 3,
        }
    }
}

/// `[domain]`: lower-left and upper-right corners.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

/// `[boundary]`: one of `no_slip`, `free_slip`, `periodic` per side.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// x = min side.
    pub left: SideKind,
    /// x = max side.
    pub right: SideKind,
    /// y = min side.
    pub bottom: SideKind,
    /// y = max side.
    pub top: SideKind,
}

/// `[phase.NAME]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// Rest density ρ0.
    pub density: f64,
    /// Dynamic viscosity μ.
    #[serde(default)]
    pub viscosity: f64,
    /// EOS exponent γ (7 for liquids, 1.4 for gas).
    #[serde(default = "default_gamma")]
    pub eos_exponent: f64,
    /// Explicit sound speed; default: the heavy phase by Eq 7, the others by Eq 8.
    pub sound_speed: Option<f64>,
    /// Thermal conductivity k in W/m/K (needed with `[heat]`).
    pub conductivity: Option<f64>,
    /// Specific heat capacity c in J/kg/K (needed with `[heat]`).
    pub heat_capacity: Option<f64>,
    /// Boussinesq expansion coefficient β in 1/K: buoyancy `-β (T - T_ref) g` (0: none).
    #[serde(default)]
    pub thermal_expansion: f64,
    /// Melting: the phase starts solid where its body is below the liquidus.
    pub melting: Option<MeltingSpec>,
}

/// `[[body]]`: a phase and exactly one shape. A later body replaces earlier ones where they
/// overlap.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Name of a `[phase.NAME]`.
    pub phase: String,
    /// Axis-aligned rectangle.
    pub rectangle: Option<Rectangle>,
    /// Axis-aligned square.
    pub square: Option<Square>,
    /// Circle.
    pub circle: Option<Circle>,
    /// Ellipse, optionally rotated.
    pub ellipse: Option<Ellipse>,
    /// Closed polygon `[[x, y], ...]` (either orientation; even-odd rule).
    pub polygon: Option<Vec<[f64; 2]>>,
    /// Many droplets or bubbles placed at random with a size distribution.
    pub droplets: Option<Droplets>,
    /// Initial velocity of the body's particles (uniform), m/s.
    #[serde(default, skip_serializing_if = "is_zero_vector")]
    pub velocity: [f64; 2],
    /// Initial temperature in K (default: `heat.initial_temperature`). A body of a phase
    /// that melts is solid where this is below the liquidus.
    pub temperature: Option<f64>,
}

/// `[[wall]]`: a shape filled with fixed wall particles (generalised wall boundary condition
/// of Adami, Hu & Adams 2012, or a dynamic boundary with `pressure = "summed"`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Name by which heater zones and outlets refer to it (`heater.NAME.wall`,
    /// `outlet.NAME.wall`); unique among the walls.
    pub name: Option<String>,
    /// Axis-aligned rectangle (layers, lines, internal walls).
    pub rectangle: Option<Rectangle>,
    /// Closed polygon `[[x, y], ...]` (counter-clockwise or not).
    pub polygon: Option<Vec<[f64; 2]>>,
    /// Phase whose EOS turns the wall pressure into a density (default: the densest phase).
    pub phase: Option<String>,
    /// Tangential velocity of the wall surface in m/s (a lid or a belt; the particles do not
    /// move).
    #[serde(default)]
    pub velocity: [f64; 2],
    /// `no_slip` (default) or `free_slip`.
    #[serde(default)]
    pub slip: WallSlip,
    /// `extrapolated` (default: Adami's, hydrostatic to the face) or `summed` (from the
    /// wall's own number density: conservative, for liquid under gas against the wall).
    #[serde(default)]
    pub pressure: WallPressure,
    /// Held at this temperature in K (with `[heat]`; default: adiabatic, unless a heater
    /// zone covers it).
    pub temperature: Option<f64>,
}

/// What a wall does to the tangential flow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallSlip {
    /// The fluid sticks to the wall (velocity extrapolated: `2 v_w - v̄`).
    #[default]
    NoSlip,
    /// The fluid slides along it (the wall takes the fluid's mean velocity).
    FreeSlip,
}

impl WallSpec {
    /// True when `p` lies inside the wall's shape.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        if let Some(r) = &self.rectangle {
            return r.contains(p);
        }
        if let Some(poly) = &self.polygon {
            return polygon_contains(poly, p);
        }
        false
    }
}

/// Even-odd rule: true when `p` lies inside the closed polygon.
pub fn polygon_contains(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Twice the signed area of a polygon.
pub fn polygon_twice_area(poly: &[[f64; 2]]) -> f64 {
    (0..poly.len())
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum()
}

fn is_zero_vector(v: &[f64; 2]) -> bool {
    *v == [0.0, 0.0]
}

/// Rectangle `{ min = [x, y], max = [x, y] }`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rectangle {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl Rectangle {
    /// True when `p` lies inside or on the rectangle.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }
}

/// Square `{ center = [x, y], side = s }`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Square {
    /// Centre.
    pub center: [f64; 2],
    /// Side length.
    pub side: f64,
}

/// Circle `{ center = [x, y], radius = r }`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    /// Centre.
    pub center: [f64; 2],
    /// Radius.
    pub radius: f64,
}

/// Ellipse `{ center = [x, y], semi_axes = [a, b], angle = 0 }`: semi-axis `a` along x
/// before the rotation by `angle` degrees counter-clockwise.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ellipse {
    /// Centre.
    pub center: [f64; 2],
    /// Semi-axes `[a, b]`.
    pub semi_axes: [f64; 2],
    /// Rotation in degrees, counter-clockwise.
    #[serde(default)]
    pub angle: f64,
}

impl Ellipse {
    /// True when `p` lies inside or on the ellipse.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let (sin, cos) = self.angle.to_radians().sin_cos();
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let (u, v) = (cos * dx + sin * dy, -sin * dx + cos * dy);
        let (a, b) = (self.semi_axes[0], self.semi_axes[1]);
        (u / a).powi(2) + (v / b).powi(2) <= 1.0
    }
}

/// `droplets = { region = { min, max }, mean_diameter, spread, volume_fraction, min_gap,
/// seed }`: discs placed one by one at random (largest first) inside `region`, each at least
/// `min_gap` from the others and inside the region, until they cover `volume_fraction` of
/// it. Diameters are log-normal with mean `mean_diameter` and coefficient of variation
/// `spread` (0: all equal).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Droplets {
    /// Where the droplets go.
    pub region: Rectangle,
    /// Mean diameter.
    pub mean_diameter: f64,
    /// Standard deviation over mean of the diameters.
    #[serde(default)]
    pub spread: f64,
    /// Share of the region's area the droplets cover.
    pub volume_fraction: f64,
    /// Smallest distance between two droplets' edges.
    #[serde(default)]
    pub min_gap: f64,
    /// Seed of the generator: the same seed gives the same droplets.
    #[serde(default)]
    pub seed: u64,
}

/// `[characteristic]`: the scales of Eq 7 and Eq 9.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Characteristic {
    /// Largest expected velocity `U_max`.
    #[serde(default)]
    pub velocity: f64,
    /// Hydrostatic length `L0`.
    #[serde(default)]
    pub length: f64,
    /// Bubble or droplet radius `R`.
    #[serde(default)]
    pub radius: f64,
}

/// `[eos]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EosSpec {
    /// α of the background pressure (Eq 9), in [10, 60].
    #[serde(default = "default_alpha")]
    pub background_alpha: f64,
    /// Explicit background pressure, replacing Eq 9.
    pub background_pressure: Option<f64>,
    /// Explicit heavy-phase sound speed, replacing Eq 7.
    pub sound_speed: Option<f64>,
    /// Which forces feel the background pressure; unset, [`EosSpec::placement`] chooses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub background_in: Option<BackgroundIn>,
}

impl Default for EosSpec {
    fn default() -> Self {
        EosSpec {
            background_alpha: default_alpha(),
            background_pressure: None,
            sound_speed: None,
            background_in: None,
        }
    }
}

impl EosSpec {
    /// Where a background pressure `background` acts: as the scene says, else as a
    /// transport velocity (the default: it measured closer to the references in the
    /// density-ratio study, docs/validation.md) where there is one. Without one the
    /// placement changes nothing.
    pub fn placement(&self, background: crate::real::Real) -> BackgroundIn {
        self.background_in.unwrap_or(if background > 0.0 {
            BackgroundIn::TransportVelocity
        } else {
            BackgroundIn::Momentum
        })
    }
}

/// `[gravity]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// Module switch.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Acceleration vector.
    pub acceleration: [f64; 2],
    /// Start from hydrostatic equilibrium: each lattice column is compressed so that its
    /// summation density gives the heavy phase's hydrostatic pressure and it still spans the
    /// domain. Without it a uniform start rings with an acoustic mode of amplitude ~ gH/c.
    /// Needs gravity along y and walls at bottom and top.
    #[serde(default = "yes")]
    pub hydrostatic_start: bool,
    /// Mirror ghosts take their source's pressure plus the hydrostatic head between them
    /// (`ρ g Δy`) instead of a copy. Off by default until the shipped cases are re-measured
    /// with it; a low-viscosity liquid under a wall needs it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub hydrostatic_ghosts: bool,
}

/// Surface tension models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceTensionModel {
    /// Two-phase continuum surface force (Eqs 20–28).
    Csf,
}

/// `[surface_tension]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTensionSpec {
    /// Module switch.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Model tag.
    #[serde(default = "default_st_model")]
    pub model: SurfaceTensionModel,
    /// Coefficient σ of every pair of phases (with two phases, of their one interface).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficient: Option<f64>,
    /// σ per pair of phases instead, every pair given (`water.oil = 0.03`).
    #[serde(default, skip_serializing_if = "PhasePairs::is_empty")]
    pub pairs: PhasePairs,
    /// Curvature estimate: `corrected_divergence` (default) or `renormalised` (paper Eq 26).
    #[serde(default = "default_curvature")]
    pub curvature: CurvatureScheme,
}

/// `[repulsion]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepulsionSpec {
    /// Module switch.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// ζ, in [0.01, 0.1], for every pair of phases not in `pairs`.
    #[serde(default = "default_zeta")]
    pub coefficient: f64,
    /// ζ of chosen pairs of phases (`water.oil = 0.01`).
    #[serde(default, skip_serializing_if = "PhasePairs::is_empty")]
    pub pairs: PhasePairs,
    /// Which pressure the stress takes: `absolute` (each particle's |P|, Eq 35, the
    /// default) or `background` (P_b at every depth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<crate::sph::physics::repulsion::RepulsionPressure>,
    /// How far the repulsion reaches, in Δx (default: the kernel's support). Not set by any
    /// shipped scene: under study (docs/validation.md, session 39).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
}

/// `[shifting]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftingSpec {
    /// Module switch.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// C, in [0, 0.01] in the paper.
    #[serde(default = "default_shift")]
    pub coefficient: f64,
    /// `same_phase` or `all`.
    #[serde(default = "default_shift_neighbours")]
    pub neighbours: ShiftNeighbours,
}

/// `[numerics]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Particle spacing Δx (rounded so that the domain holds a whole number of particles).
    pub dx: f64,
    /// h / Δx.
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: f64,
    /// Kernel tag.
    #[serde(default = "default_kernel")]
    pub kernel: KernelKind,
    /// Storage of the per-pair kernel-gradient factors: `f64` or `f32` (computed and summed
    /// in f64 either way; `f32` halves the largest array).
    #[serde(default)]
    pub pair_factors: FactorPrecision,
    /// How a step advances the state: `predictor_corrector` (every term at the tightest
    /// limit) or `dual_time` (advection steps at the flow's limits, acoustic sub-steps
    /// inside them for density, pressure, repulsion and viscosity).
    #[serde(default)]
    pub scheme: Scheme,
    /// CFL number of the acoustic limit: the predictor–corrector's step, and under either
    /// scheme the step the transport-velocity displacement is measured against.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// CFL number of the dual-criteria scheme's acoustic sub-steps.
    #[serde(default = "default_substep_cfl")]
    pub substep_cfl: f64,
    /// Simulation end time.
    pub end_time: f64,
    /// Interval between outputs (diagnostics, frames).
    pub output_interval: f64,
    /// Seed of the initial jitter.
    #[serde(default)]
    pub seed: u64,
    /// Random initial displacement, as a fraction of Δx.
    #[serde(default)]
    pub jitter: f64,
    /// Stop when any `|ρ/ρ0 - 1|` exceeds this.
    #[serde(default = "default_max_density_error")]
    pub max_density_error: f64,
    /// Re-sort particles by cell every this many steps (0: never).
    #[serde(default = "default_reorder")]
    pub reorder_interval: u64,
    /// Divides `dx` when the scene is read (a preset's resolution knob: 1.25 gives about
    /// 1.6 times the particles, 0.8 about 0.64 times), then reads as 1: the scene as run
    /// holds the refined `dx`. Only 1 in a scene with walls or openings, whose rows are
    /// sized in whole Δx. Not written when 1 (as it always is once read), so that a scene
    /// as run writes as it did before the key came in: its checkpoints and recordings match.
    #[serde(default = "default_refinement", skip_serializing_if = "is_one")]
    pub refinement: f64,
}

fn default_min_temperature() -> f64 {
    0.0
}
fn default_max_ramp() -> f64 {
    f64::INFINITY
}
fn yes() -> bool {
    true
}
fn default_gamma() -> f64 {
    7.0
}
fn default_alpha() -> f64 {
    60.0
}
fn default_st_model() -> SurfaceTensionModel {
    SurfaceTensionModel::Csf
}
fn default_curvature() -> CurvatureScheme {
    CurvatureScheme::CorrectedDivergence
}
fn default_zeta() -> f64 {
    0.02
}
fn default_shift() -> f64 {
    0.01
}
fn default_shift_neighbours() -> ShiftNeighbours {
    ShiftNeighbours::SamePhase
}
fn default_h_over_dx() -> f64 {
    2.0
}
fn default_kernel() -> KernelKind {
    KernelKind::WendlandC2
}
fn default_cfl() -> f64 {
    0.25
}
fn default_substep_cfl() -> f64 {
    0.5
}
fn default_max_density_error() -> f64 {
    0.2
}
fn default_reorder() -> u64 {
    10
}
fn default_refinement() -> f64 {
    1.0
}
fn is_one(x: &f64) -> bool {
    *x == 1.0
}

impl Scene {
    /// Reads, overrides (`KEY=VALUE` each) and validates a scene file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| SceneError::Io {
            file: file.clone(),
            cause,
        })?;
        Scene::parse(&text, &file, overrides)
    }

    /// Parses scene text (named `file` in messages), applies overrides, validates.
    pub fn parse(text: &str, file: &str, overrides: &[String]) -> Result<Scene, SceneError> {
        let schema = |e: toml::de::Error| SceneError::Schema {
            file: file.to_string(),
            message: e.to_string(),
        };
        let scene: Scene = if overrides.is_empty() {
            toml::from_str(text).map_err(schema)?
        } else {
            let mut table: toml::Table = toml::from_str(text).map_err(schema)?;
            // An override that makes a good scene bad is named, not a line of the merged
            // text (which is no file); the file's own errors stay the file's.
            let fits = |t: &toml::Table| t.clone().try_into::<Scene>().map(drop);
            let mut good = fits(&table).is_ok();
            for assignment in overrides {
                overrides::apply(&mut table, assignment)?;
                match fits(&table) {
                    Err(e) if good => {
                        return Err(SceneError::Override {
                            assignment: assignment.clone(),
                            reason: e.message().to_string(),
                        });
                    }
                    result => good = result.is_ok(),
                }
            }
            let merged = toml::to_string(&table).expect("a TOML table serialises");
            toml::from_str(&merged).map_err(schema)?
        };
        let mut scene = scene;
        scene.refine(file)?;
        scene.validate(file)?;
        Ok(Scene {
            source: file.to_string(),
            ..scene
        })
    }

    /// Applies `numerics.refinement` to `dx` and sets it back to 1 (so that the scene as
    /// run, read again, is not refined twice).
    fn refine(&mut self, file: &str) -> Result<(), SceneError> {
        let r = self.numerics.refinement;
        if r == 1.0 {
            return Ok(());
        }
        let invalid = |allowed: &str| SceneError::Invalid {
            file: file.to_string(),
            key: "numerics.refinement".into(),
            value: r.to_string(),
            allowed: allowed.into(),
        };
        if !(r.is_finite() && (0.25..=4.0).contains(&r)) {
            return Err(invalid("must lie in [0.25, 4]"));
        }
        if !(self.wall.is_empty() && self.inlet.is_empty() && self.outlet.is_empty()) {
            return Err(invalid(
                "must be 1 in a scene with walls or openings, whose rows are sized in whole \
                 Δx: set numerics.dx there, and `--set numerics.refinement=1` after a preset \
                 keeps its other choices",
            ));
        }
        self.numerics.dx /= r;
        self.numerics.refinement = 1.0;
        Ok(())
    }

    /// The scene as run, as TOML with its end time and its density-error bound set to 0:
    /// what a checkpoint is matched against. A run may be continued to a later end, or
    /// under another bound (it says when a run stops, not how it goes: a run stopped on it
    /// can go on past).
    pub fn checkpoint_text(&self) -> String {
        let mut scene = self.clone();
        scene.numerics.end_time = 0.0;
        scene.numerics.max_density_error = 0.0;
        toml::to_string(&scene).expect("a scene serialises")
    }

    /// What errors of building the scene call it: its file, else (a scene made in code or
    /// read back from a recording) its name.
    pub fn file_label(&self) -> String {
        if self.source.is_empty() {
            self.name.clone()
        } else {
            self.source.clone()
        }
    }

    /// The names of the named `[[wall]]`s, in order.
    pub fn wall_names(&self) -> Vec<&str> {
        self.wall.iter().filter_map(|w| w.name.as_deref()).collect()
    }

    /// The phase names in phase-index order.
    pub fn phase_names(&self) -> Vec<String> {
        self.phase.keys().cloned().collect()
    }

    /// The largest σ when surface tension is on (with two phases, their one σ): the
    /// stiffest interface, for the sound speed (Eq 7) and the background pressure (Eq 9).
    pub fn surface_tension_coefficient(&self) -> Option<f64> {
        self.surface_tension
            .as_ref()
            .filter(|s| s.enabled)
            .and_then(|s| s.coefficient.or(s.pairs.max()))
    }

    /// The heat module's settings when it is on.
    pub fn heat_on(&self) -> Option<&HeatSpec> {
        self.heat.as_ref().filter(|h| h.enabled)
    }

    /// Gravity vector when the module is on.
    pub fn gravity_vector(&self) -> Option<[f64; 2]> {
        self.gravity
            .as_ref()
            .filter(|g| g.enabled)
            .map(|g| g.acceleration)
    }
}
