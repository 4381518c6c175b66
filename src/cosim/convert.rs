//! Domain state to messages (particles, contours, markers, body events, metrics, status,
//! clock) and received messages to domain commands.

use crate::Simulation;
use crate::analysis::bodies::Body;
use crate::analysis::separator::{self, Levels, Roles, Section};
use crate::command::{Command, PhaseFractions};
use crate::contract::Input;
use crate::export::{ExportColumn, ExportValues};
use crate::msgs::field::Bytes;
use crate::msgs::types::*;
use crate::real::Real;
use crate::record::read::Snapshot;

/// A header stamped with simulation time `time` in frame `frame_id`.
pub fn header(time: f64, frame_id: &str) -> Header {
    Header {
        stamp: Time::from_seconds(time),
        frame_id: frame_id.to_string(),
    }
}

/// The `/clock` message at simulation time `time`.
pub fn clock(time: f64) -> Clock {
    Clock {
        clock: Time::from_seconds(time),
    }
}

/// The point-cloud fields of a scene whose modules export nothing, in order (all float32
/// but `phase` and `id`, uint32). A module's exported fields come after `density`
/// (`temperature` with the thermal module): the cloud describes its own fields.
pub const BASE_CLOUD_FIELDS: [&str; 9] = [
    "x", "y", "z", "vx", "vy", "pressure", "density", "phase", "id",
];

/// The particles as a PointCloud2: those whose id is a multiple of a stride chosen so that
/// about `max_points` remain (0 = all). Selecting by id keeps the same particles in the cloud
/// from one output to the next although the solver reorders them.
pub fn particle_cloud(sim: &Simulation, max_points: usize, frame_id: &str) -> PointCloud2 {
    let p = sim.solver().particles();
    let shown = sim.shown_particles();
    let n = shown.len();
    let stride = if max_points == 0 || n <= max_points {
        1
    } else {
        n.div_ceil(max_points) as u32
    };
    let select: Vec<u32> = shown
        .into_iter()
        .filter(|&i| p.id[i as usize].is_multiple_of(stride))
        .collect();
    let mut columns = sim.export(&select).columns;
    // Foxglove and RViz read x, y, z: the plane's z is 0.
    let z = ExportColumn {
        name: "z",
        values: ExportValues::F32(vec![0.0; select.len()]),
    };
    let after_y = columns
        .iter()
        .position(|c| c.name == "y")
        .map_or(0, |k| k + 1);
    columns.insert(after_y, z);
    let fields: Vec<PointField> = columns
        .iter()
        .enumerate()
        .map(|(k, c)| PointField {
            name: c.name.to_string(),
            offset: 4 * k as u32,
            datatype: match c.values {
                ExportValues::F32(_) => PointField::FLOAT32,
                ExportValues::U32(_) => PointField::UINT32,
            },
            count: 1,
        })
        .collect();
    let point_step = 4 * columns.len();
    let count = select.len();
    let mut data = Vec::with_capacity(count * point_step);
    for i in 0..count {
        for c in &columns {
            data.extend_from_slice(&c.values.le_bytes(i));
        }
    }
    PointCloud2 {
        header: header(sim.time(), frame_id),
        height: 1,
        width: count as u32,
        fields,
        is_bigendian: false,
        point_step: point_step as u32,
        row_step: (count * point_step) as u32,
        data: Bytes(data),
        is_dense: false,
    }
}

fn point(v: crate::real::Vec2) -> Point {
    Point {
        x: v.x as f64,
        y: v.y as f64,
        z: 0.0,
    }
}

/// The simulation now as `bubbly render` reads a recording of it: every particle, the
/// contours and the scene, under the default node's names. For pictures of runs that
/// record nothing (`bubbly validate --pictures`).
pub fn snapshot(sim: &Simulation) -> Snapshot {
    let config = crate::contract::NodeConfig::default();
    let frame_id = &config.node.frame_id;
    let bodies = sim.bodies();
    let time = sim.time();
    Snapshot {
        topic: config.topic("particles"),
        cloud: particle_cloud(sim, 0, frame_id),
        contours: Some(contours(sim, &bodies, None, frame_id)),
        scene: toml::to_string(sim.scene()).ok(),
        span: (time, time),
        clouds: 1,
    }
}

/// One contour per body, with the tracker's `ids` (one per body), or without them the
/// bodies' order (largest first).
pub fn contours(
    sim: &Simulation,
    bodies: &[Body],
    ids: Option<&[u32]>,
    frame_id: &str,
) -> Contours {
    let contours = bodies
        .iter()
        .enumerate()
        .map(|(k, b)| Contour {
            id: ids.map_or(k as u32, |ids| ids[k]),
            phase: sim.phase_names()[b.phase as usize].clone(),
            points: b.polygon.iter().map(|&q| point(q)).collect(),
            area: b.area as f64,
            centroid: point(b.centroid),
            velocity: Vector3 {
                x: b.velocity.x as f64,
                y: b.velocity.y as f64,
                z: 0.0,
            },
            equivalent_diameter: b.equivalent_diameter() as f64,
            circularity: b.circularity() as f64,
        })
        .collect();
    Contours {
        header: header(sim.time(), frame_id),
        contours,
    }
}

/// A coalescence or breakup the tracker saw.
pub fn body_event(
    sim: &Simulation,
    event: &crate::analysis::tracking::BodyEvent,
    frame_id: &str,
) -> BodyEvent {
    BodyEvent {
        header: header(event.time, frame_id),
        kind: event.kind.name().to_string(),
        phase: sim.phase_names()[event.phase as usize].clone(),
        before: event.before.clone(),
        after: event.after.clone(),
    }
}

/// Colour of a phase index in markers (and the Foxglove layout).
pub fn phase_colour(phase: u8) -> ColorRgba {
    const PALETTE: [[f32; 3]; 4] = [
        [0.95, 0.55, 0.1],
        [0.1, 0.45, 0.9],
        [0.2, 0.75, 0.3],
        [0.8, 0.2, 0.6],
    ];
    let [r, g, b] = PALETTE[phase as usize % PALETTE.len()];
    ColorRgba { r, g, b, a: 1.0 }
}

/// A DELETEALL marker, then one closed LINE_STRIP per contour.
pub fn contour_markers(sim: &Simulation, contours: &Contours, line_width: f64) -> MarkerArray {
    let base = Marker {
        header: contours.header.clone(),
        ns: "bubbly/contours".into(),
        pose: Pose {
            orientation: Quaternion {
                w: 1.0,
                ..Default::default()
            },
            ..Default::default()
        },
        ..Default::default()
    };
    let mut markers = vec![Marker {
        action: Marker::DELETEALL,
        ..base.clone()
    }];
    for c in &contours.contours {
        let mut points = c.points.clone();
        points.extend(c.points.first().cloned());
        let phase = sim.phase_index(&c.phase).unwrap_or(0);
        markers.push(Marker {
            id: c.id as i32,
            r#type: Marker::LINE_STRIP,
            action: Marker::ADD,
            scale: Vector3 {
                x: line_width,
                ..Default::default()
            },
            color: phase_colour(phase),
            points,
            ..base.clone()
        });
    }
    MarkerArray { markers }
}

/// The mass each inlet and outlet had let through, per phase, at one metrics message: the
/// base of the next message's mass flows.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowMark {
    /// Simulation time of the message.
    pub time: f64,
    /// Per inlet, per phase, in kg/m.
    pub inlets: Vec<Vec<f64>>,
    /// Per outlet, per phase, in kg/m.
    pub outlets: Vec<Vec<f64>>,
    /// Per outlet, per phase, of `outlets` the mass that came in through an inlet, in kg/m.
    #[serde(default)]
    pub outlets_fed: Vec<Vec<f64>>,
}

impl FlowMark {
    /// The masses through the openings now.
    pub fn now(sim: &Simulation) -> FlowMark {
        let state = sim.solver().openings_state();
        FlowMark {
            time: sim.time(),
            inlets: state.map_or_else(Vec::new, |s| {
                s.inlets.iter().map(|i| i.mass_in.clone()).collect()
            }),
            outlets: state.map_or_else(Vec::new, |s| {
                s.outlets.iter().map(|o| o.mass_out.clone()).collect()
            }),
            outlets_fed: state.map_or_else(Vec::new, |s| {
                s.outlets.iter().map(|o| o.fed_mass_out.clone()).collect()
            }),
        }
    }
}

/// Mass flow per phase from `before` to `now` (kg/s per metre; NaN without a base).
fn mass_flow(now: &[f64], before: Option<&Vec<f64>>, dt: f64) -> Vec<f64> {
    match before {
        Some(b) if dt > 0.0 => now.iter().zip(b).map(|(n, b)| (n - b) / dt).collect(),
        _ => vec![f64::NAN; now.len()],
    }
}

/// Each inlet's set points, the mass it let in, and the fractions it delivered since they
/// or the droplet diameter were last set, in name order.
fn inlets(sim: &Simulation, now: &FlowMark, before: Option<&FlowMark>) -> Vec<InletFlow> {
    let dt = before.map_or(0.0, |b| now.time - b.time);
    let rest_density: Vec<Real> = sim
        .solver()
        .config()
        .phases
        .iter()
        .map(|ph| ph.rest_density)
        .collect();
    let openings = sim.solver().openings();
    let delivered = |k: usize| {
        openings
            .and_then(|o| {
                let window = &o.state().inlets.get(k)?.window;
                let roles = &o.config().inlets[k].roles;
                Some((window.duration, window.delivered(roles, &rest_density)))
            })
            .unwrap_or((f64::NAN, [f64::NAN; 3]))
    };
    sim.controls()
        .inlets
        .iter()
        .zip(&now.inlets)
        .enumerate()
        .map(|(k, ((name, i), mass))| {
            let (window, [oil, water, gas]) = delivered(k);
            InletFlow {
                name: name.clone(),
                velocity: i.velocity,
                oil_fraction: i.fractions.oil,
                water_fraction: i.fractions.water,
                gas_fraction: i.fractions.gas,
                droplet_diameter: i.droplet_diameter,
                phases: sim.phase_names().to_vec(),
                mass: mass.clone(),
                mass_flow: mass_flow(mass, before.and_then(|b| b.inlets.get(k)), dt),
                delivered_window: window,
                delivered_oil_fraction: oil,
                delivered_water_fraction: water,
                delivered_gas_fraction: gas,
            }
        })
        .collect()
}

/// Each outlet's setting and the mass it let out, in name order.
fn outlets(sim: &Simulation, now: &FlowMark, before: Option<&FlowMark>) -> Vec<OutletFlow> {
    let dt = before.map_or(0.0, |b| now.time - b.time);
    sim.controls()
        .outlets
        .iter()
        .zip(&now.outlets)
        .enumerate()
        .map(|(k, ((name, o), mass))| OutletFlow {
            name: name.clone(),
            control: if o.is_valve() { "valve" } else { "pressure" }.into(),
            opening: o.opening,
            flow_rate: o.flow_rate(),
            pressure: o.pressure,
            phases: sim.phase_names().to_vec(),
            mass: mass.clone(),
            mass_flow: mass_flow(mass, before.and_then(|b| b.outlets.get(k)), dt),
            fed_mass: now
                .outlets_fed
                .get(k)
                .cloned()
                .unwrap_or_else(|| vec![f64::NAN; mass.len()]),
        })
        .collect()
}

/// Separator metrics from the bodies, the global diagnostics and the openings; `before` is
/// the mark of the previous metrics message (the base of the mass flows). Returns this
/// message's mark with it.
pub fn separator_metrics(
    sim: &Simulation,
    bodies: &[Body],
    frame_id: &str,
    before: Option<&FlowMark>,
) -> (SeparatorMetrics, FlowMark) {
    separator_metrics_with(sim, bodies, frame_id, FlowMark::now(sim), before)
}

/// [`separator_metrics`] with the masses through the openings taken from `mark` rather than
/// from the solver (a constructed or replayed state; one entry per inlet and outlet).
pub fn separator_metrics_with(
    sim: &Simulation,
    bodies: &[Body],
    frame_id: &str,
    mark: FlowMark,
    before: Option<&FlowMark>,
) -> (SeparatorMetrics, FlowMark) {
    let d = sim.diagnostics();
    let heat = sim.heat_diagnostics();
    let heat = heat.as_ref();
    let total_area: f64 = bodies.iter().map(|b| b.area as f64).sum();
    let weighted = |f: &dyn Fn(&Body) -> f64| {
        if total_area > 0.0 {
            bodies.iter().map(|b| b.area as f64 * f(b)).sum::<f64>() / total_area
        } else {
            f64::NAN
        }
    };
    let fold = |init: f64, f: fn(f64, f64) -> f64, g: &dyn Fn(&Body) -> f64| {
        if bodies.is_empty() {
            f64::NAN
        } else {
            bodies.iter().map(g).fold(init, f)
        }
    };
    let inlets = inlets(sim, &mark, before);
    let outlets = outlets(sim, &mark, before);
    let sep = separator_readings(sim, bodies, &inlets, &outlets);
    let total_flow = |flows: &[&Vec<f64>]| -> Vec<f64> {
        if flows.is_empty() {
            return Vec::new();
        }
        (0..sim.phase_names().len())
            .map(|k| flows.iter().map(|f| f[k]).sum())
            .collect()
    };
    let mass_flow_in = total_flow(&inlets.iter().map(|i| &i.mass_flow).collect::<Vec<_>>());
    let mass_flow_out = total_flow(&outlets.iter().map(|o| &o.mass_flow).collect::<Vec<_>>());
    let metrics = SeparatorMetrics {
        header: header(sim.time(), frame_id),
        body_count: bodies.len() as u32,
        largest_body_diameter: fold(0.0, f64::max, &|b| b.equivalent_diameter() as f64),
        mean_rise_velocity: weighted(&|b| b.velocity.y as f64),
        max_rise_velocity: fold(f64::NEG_INFINITY, f64::max, &|b| b.velocity.y as f64),
        dispersed_centroid_height: weighted(&|b| b.centroid.y as f64),
        min_circularity: fold(f64::INFINITY, f64::min, &|b| b.circularity() as f64),
        heavy_phase_level: heavy_phase_level(sim),
        kinetic_energy: d.kinetic_energy,
        max_speed: d.max_speed,
        max_density_error: d.max_density_error,
        total_mass: d.total_mass,
        thermal_energy: heat.map_or(f64::NAN, |h| h.thermal_energy),
        solid_mass: heat.map_or(f64::NAN, |h| h.solid_mass),
        solid_fraction: heat.map_or(f64::NAN, |h| h.solid_fraction),
        melted_mass: heat.map_or(f64::NAN, |h| h.melted_mass),
        water_level: sep.levels.water_level,
        liquid_level: sep.levels.liquid_level,
        oil_layer_thickness: sep.levels.oil_thickness,
        oil_in_water: sep.levels.oil_in_water,
        water_in_oil: sep.levels.water_in_oil,
        gas_holdup: sep.levels.gas_holdup,
        separation_efficiency: sep.efficiency,
        oil_outlet_water_cut: sep.oil_outlet_water_cut,
        water_outlet_oil_cut: sep.water_outlet_oil_cut,
        oil_droplet_count: sep.bodies[0].0 as u32,
        oil_droplet_d32: sep.bodies[0].1,
        water_droplet_count: sep.bodies[1].0 as u32,
        water_droplet_d32: sep.bodies[1].1,
        gas_bubble_count: sep.bodies[2].0 as u32,
        gas_bubble_d32: sep.bodies[2].1,
        residence_time: sep.residence_time,
        phases: if inlets.is_empty() && outlets.is_empty() {
            Vec::new()
        } else {
            sim.phase_names().to_vec()
        },
        mass_flow_in,
        mass_flow_out,
        heaters: heaters(sim),
        inlets,
        outlets,
    };
    (metrics, mark)
}

/// Each heater zone's set point and temperature (from the controls), and its heat flow and
/// the temperatures measured by it (from the solver), in name order.
fn heaters(sim: &Simulation) -> Vec<HeaterZone> {
    let flows = sim.solver().zone_heat_flows();
    let measured = sim.solver().zone_measured_temperatures();
    sim.controls()
        .heaters
        .iter()
        .enumerate()
        .map(|(k, (name, h))| {
            let [wall, fluid] = measured.get(k).copied().unwrap_or([f64::NAN; 2]);
            HeaterZone {
                name: name.clone(),
                set_point: h.target,
                temperature: h.temperature,
                heat_flow: flows.get(k).copied().unwrap_or(f64::NAN),
                wall_temperature: wall,
                fluid_temperature: fluid,
            }
        })
        .collect()
}

/// What `[separator]` reads (all NaN, counts 0, without it).
struct SeparatorReadings {
    levels: Levels,
    efficiency: f64,
    oil_outlet_water_cut: f64,
    water_outlet_oil_cut: f64,
    /// Count and d32 of the bodies of each role, `[oil, water, gas]`.
    bodies: [(usize, f64); 3],
    residence_time: f64,
}

impl SeparatorReadings {
    const NONE: SeparatorReadings = SeparatorReadings {
        levels: Levels {
            water_level: f64::NAN,
            liquid_level: f64::NAN,
            oil_thickness: f64::NAN,
            oil_in_water: f64::NAN,
            water_in_oil: f64::NAN,
            gas_holdup: f64::NAN,
        },
        efficiency: f64::NAN,
        oil_outlet_water_cut: f64::NAN,
        water_outlet_oil_cut: f64::NAN,
        bodies: [(0, f64::NAN); 3],
        residence_time: f64::NAN,
    };
}

/// The separator readings of the scene's `[separator]`: levels in the settling section,
/// the oil outlet's share of the oil that came in, the outlets' cuts over the last
/// interval, the dispersed bodies per role and the residence time.
fn separator_readings(
    sim: &Simulation,
    bodies: &[Body],
    inlets: &[InletFlow],
    outlets: &[OutletFlow],
) -> SeparatorReadings {
    let Some(spec) = sim.scene().separator.as_ref() else {
        return SeparatorReadings::NONE;
    };
    let [oil, water, gas] = spec
        .phases
        .as_array()
        .map(|n| n.and_then(|n| sim.phase_index(n)));
    let domain = &sim.scene().domain;
    let [x0, x1] = spec.section.unwrap_or([domain.min[0], domain.max[0]]);
    // The layers are cut in strips about 10 Δx wide, each at its own levels.
    let strip = 10.0 * sim.solver().config().dx;
    let section = Section::strips_of(x0 as Real, x1 as Real, domain.min[1] as Real, strip);
    let p = sim.solver().particles();
    let n = p.n_fluid;
    let volume: Vec<Real> = p.number_density[..n].iter().map(|nd| 1.0 / nd).collect();
    let roles = Roles { oil, water, gas };
    let levels = separator::levels(&p.pos[..n], &p.phase[..n], &volume, roles, section);
    let rho: Vec<f64> = sim
        .solver()
        .config()
        .phases
        .iter()
        .map(|ph| ph.rest_density as f64)
        .collect();
    let outlet = |name: &Option<String>| {
        name.as_ref()
            .and_then(|name| outlets.iter().find(|o| &o.name == name))
    };
    // A cut is a share of the liquid: the gas that leaves with it does not dilute it.
    let cut = |o: Option<&OutletFlow>, phase: Option<u8>| match (o, phase) {
        (Some(o), Some(k)) => {
            let mut liquid = o.mass_flow.clone();
            if let Some(g) = gas {
                liquid[g as usize] = 0.0;
            }
            separator::volume_share(&liquid, &rho, k)
        }
        _ => f64::NAN,
    };
    let (oil_outlet, water_outlet) = (outlet(&spec.oil_outlet), outlet(&spec.water_outlet));
    // Of the oil that came in through the inlets, the share that left through the oil
    // outlet: the oil the vessel held at the start is not counted.
    let efficiency = match (oil_outlet, oil) {
        (Some(o), Some(k)) => {
            let oil_in: f64 = inlets.iter().map(|i| i.mass[k as usize]).sum();
            let fed_out = o.fed_mass.get(k as usize).copied().unwrap_or(f64::NAN);
            separator::ratio(fed_out, oil_in)
        }
        _ => f64::NAN,
    };
    let liquid_out: f64 = outlets
        .iter()
        .map(|o| {
            [oil, water]
                .into_iter()
                .flatten()
                .map(|k| o.mass_flow[k as usize] / rho[k as usize])
                .sum::<f64>()
        })
        .sum();
    let depth = levels.liquid_level - section.bottom as f64;
    let held = depth * (x1 - x0);
    // Droplets and bubbles of the section: a body as wide as the liquid is deep is a
    // layer (the oil layer closed by a weir), not a droplet.
    let dispersed: Vec<Body> = bodies
        .iter()
        .filter(|b| (x0..=x1).contains(&(b.centroid.x as f64)))
        .filter(|b| depth.is_nan() || (b.equivalent_diameter() as f64) < depth)
        .cloned()
        .collect();
    let per_role =
        |phase: Option<u8>| phase.map_or((0, f64::NAN), |k| separator::sauter_mean(&dispersed, k));
    SeparatorReadings {
        levels,
        efficiency,
        oil_outlet_water_cut: cut(oil_outlet, water),
        water_outlet_oil_cut: cut(water_outlet, oil),
        bodies: [per_role(oil), per_role(water), per_role(gas)],
        residence_time: separator::ratio(held, liquid_out),
    }
}

/// The height the heaviest phase would fill if it lay flat: its area over the domain width.
fn heavy_phase_level(sim: &Simulation) -> f64 {
    let phases = &sim.solver().config().phases;
    let Some(heavy) = (0..phases.len())
        .max_by(|&a, &b| phases[a].rest_density.total_cmp(&phases[b].rest_density))
    else {
        return f64::NAN;
    };
    let p = sim.solver().particles();
    let area: f64 = (0..p.n_fluid)
        .filter(|&i| p.phase[i] as usize == heavy)
        .map(|i| 1.0 / p.number_density[i] as f64)
        .sum();
    let domain = &sim.scene().domain;
    domain.min[1] + area / (domain.max[0] - domain.min[0])
}

/// The outcome of the last command, for the status message.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CommandOutcome {
    /// Topic it came on.
    pub topic: String,
    /// Accepted (queued or applied) or rejected.
    pub accepted: bool,
    /// Why it was rejected, or when it applies.
    pub detail: String,
}

/// The status message.
pub fn status(
    sim: &Simulation,
    dt: f64,
    real_time_factor: f64,
    health: u8,
    health_detail: &str,
    last: &CommandOutcome,
    frame_id: &str,
) -> SolverStatus {
    SolverStatus {
        header: header(sim.time(), frame_id),
        step: sim.solver().step_count(),
        acoustic_substeps: sim.solver().substep_count(),
        sim_time: sim.time(),
        dt,
        dt_limit: sim.solver().last_limit().to_string(),
        real_time_factor,
        health,
        health_detail: health_detail.to_string(),
        last_command_topic: last.topic.clone(),
        last_command_accepted: last.accepted,
        last_command_detail: last.detail.clone(),
    }
}

/// The simulation time a stamped message asks for (`None` for a zero stamp: the next step).
pub fn apply_time(header: &Header) -> Option<f64> {
    (!header.stamp.is_zero()).then(|| header.stamp.seconds())
}

/// A typed command as the message that would carry it.
pub fn command_message(at: Option<f64>, command: &Command) -> Input {
    let header = Header {
        stamp: at.map_or(Time::default(), Time::from_seconds),
        frame_id: String::new(),
    };
    match command {
        Command::Heater {
            zone,
            temperature,
            ramp_rate,
        } => Input::Heater(HeaterCommand {
            header,
            zone: zone.clone(),
            temperature: *temperature,
            ramp_rate: *ramp_rate,
        }),
        Command::Inflow {
            inlet,
            velocity,
            fractions,
            droplet_diameter,
        } => Input::Inflow(InflowCommand {
            header,
            inlet: inlet.clone(),
            velocity: *velocity,
            oil_fraction: fractions.oil,
            water_fraction: fractions.water,
            gas_fraction: fractions.gas,
            droplet_diameter: *droplet_diameter,
        }),
        Command::Outlet {
            outlet,
            mode,
            value,
        } => Input::Outlet(OutletCommand {
            header,
            outlet: outlet.clone(),
            mode: *mode,
            value: *value,
        }),
    }
}

impl From<&OutletCommand> for Command {
    fn from(m: &OutletCommand) -> Command {
        Command::Outlet {
            outlet: m.outlet.clone(),
            mode: m.mode,
            value: m.value,
        }
    }
}

impl From<&HeaterCommand> for Command {
    fn from(m: &HeaterCommand) -> Command {
        Command::Heater {
            zone: m.zone.clone(),
            temperature: m.temperature,
            ramp_rate: m.ramp_rate,
        }
    }
}

impl From<&InflowCommand> for Command {
    fn from(m: &InflowCommand) -> Command {
        Command::Inflow {
            inlet: m.inlet.clone(),
            velocity: m.velocity,
            fractions: PhaseFractions {
                oil: m.oil_fraction,
                water: m.water_fraction,
                gas: m.gas_fraction,
            },
            droplet_diameter: m.droplet_diameter,
        }
    }
}
