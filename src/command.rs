//! Commands a controller sends to a running simulation (heater, inflow and outlet set
//! points), their validation against the scene, and the control state they drive.
//!
//! Commands only change set points here; the thermal module and the inlets and outlets turn
//! them into physics through [`Controls::set_points`]: heater temperatures follow their ramps
//! in simulation time.

use crate::scene::{MAX_DISPERSED_FRACTION, MIN_DROPLET_CELLS, Scene};
use crate::sph::solver::{InletSetPoint, OutletSetPoint, SetPoints};
use std::collections::BTreeMap;
use thiserror::Error;

/// A command to the simulation.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Command {
    /// Drive a heater zone towards `temperature` (K) at `ramp_rate` (K/s; 0 = the zone's
    /// `max_ramp_rate`, at once only where that is `inf`).
    Heater {
        /// Zone name, as in the scene's `[heater.NAME]`.
        zone: String,
        /// Target temperature in K.
        temperature: f64,
        /// Ramp in K/s; 0 is the zone's `max_ramp_rate`.
        ramp_rate: f64,
    },
    /// Set an inlet's inflow.
    Inflow {
        /// Inlet name, as in the scene's `[inlet.NAME]`.
        inlet: String,
        /// Normal inflow velocity in m/s.
        velocity: f64,
        /// Volume fractions of oil, water and gas.
        fractions: PhaseFractions,
        /// Diameter of the dispersed droplets or bubbles in m.
        droplet_diameter: f64,
    },
    /// Set an outlet: a valve's opening or flow rate, or a pressure outlet's pressure.
    Outlet {
        /// Outlet name, as in the scene's `[outlet.NAME]`.
        outlet: String,
        /// What `value` sets: [`OUTLET_OPENING`], [`OUTLET_FLOW_RATE`] or
        /// [`OUTLET_PRESSURE`] (the message's constants).
        mode: u8,
        /// Opening in [0, 1], flow rate in m²/s or pressure in Pa.
        value: f64,
    },
}

/// [`Command::Outlet`]'s `mode`: a valve's opening.
pub const OUTLET_OPENING: u8 = 0;
/// [`Command::Outlet`]'s `mode`: a valve's flow rate.
pub const OUTLET_FLOW_RATE: u8 = 1;
/// [`Command::Outlet`]'s `mode`: a pressure outlet's pressure.
pub const OUTLET_PRESSURE: u8 = 2;

/// Volume fractions of an inflow.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseFractions {
    /// Oil fraction.
    pub oil: f64,
    /// Water fraction.
    pub water: f64,
    /// Gas fraction.
    pub gas: f64,
}

/// Why a command was rejected. The run goes on without it.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum CommandError {
    /// The zone or inlet is not in the scene.
    #[error("unknown {kind} \"{name}\"; the scene has {known:?}")]
    Unknown {
        /// `heater zone` or `inlet`.
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The names the scene defines.
        known: Vec<String>,
    },
    /// A value is NaN or infinite, or outside its range.
    #[error("{field} = {value} is invalid: {allowed}")]
    OutOfRange {
        /// The command field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A heater command for a scene without heat.
    #[error(
        "this scene has no [heat]: no heater zone \"{zone}\" and no temperature for a heater to act on"
    )]
    NoHeat {
        /// The zone asked for.
        zone: String,
    },
    /// Stamped with a time that has already passed.
    #[error("stamped for t = {at} s, but the simulation is already at t = {now} s")]
    InThePast {
        /// The stamp.
        at: f64,
        /// Simulation time on arrival.
        now: f64,
    },
}

/// A heater zone's state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeaterState {
    /// Current temperature in K.
    pub temperature: f64,
    /// Target of the last command in K.
    pub target: f64,
    /// Ramp in K/s (infinite: it jumped); 0 until a command sets it.
    pub ramp_rate: f64,
}

/// An inlet's state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InletState {
    /// Normal inflow velocity in m/s.
    pub velocity: f64,
    /// Volume fractions.
    pub fractions: PhaseFractions,
    /// Dispersed droplet or bubble diameter in m (the scene's until a command sets it).
    pub droplet_diameter: f64,
}

/// An outlet's state: a valve's opening, or a pressure outlet's pressure.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OutletState {
    /// Valve opening in [0, 1] (NaN for a pressure outlet).
    pub opening: f64,
    /// Flow rate at full opening in m²/s (NaN for a pressure outlet).
    pub max_flow_rate: f64,
    /// Pressure in Pa (NaN for a valve).
    pub pressure: f64,
}

impl OutletState {
    /// True for a valve, false for a pressure outlet.
    pub fn is_valve(&self) -> bool {
        !self.max_flow_rate.is_nan()
    }

    /// A valve's flow rate now, opening × max flow rate, in m²/s (NaN for a pressure
    /// outlet).
    pub fn flow_rate(&self) -> f64 {
        self.opening * self.max_flow_rate
    }
}

/// The set points of every heater zone, inlet and outlet.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controls {
    /// Heater zones by name.
    pub heaters: BTreeMap<String, HeaterState>,
    /// Inlets by name.
    pub inlets: BTreeMap<String, InletState>,
    /// Outlets by name.
    #[serde(default)]
    pub outlets: BTreeMap<String, OutletState>,
}

const FRACTION_FIELDS: [&str; 3] = ["oil_fraction", "water_fraction", "gas_fraction"];

fn check(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), CommandError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(CommandError::OutOfRange {
            field,
            value,
            allowed: format!("must lie in [{lo}, {hi}]"),
        })
    }
}

/// The scene's entry `name`, or an error listing the names it has.
fn lookup<'a, T>(
    map: &'a BTreeMap<String, T>,
    name: &str,
    kind: &'static str,
) -> Result<&'a T, CommandError> {
    map.get(name).ok_or_else(|| CommandError::Unknown {
        kind,
        name: name.to_string(),
        known: map.keys().cloned().collect(),
    })
}

impl Controls {
    /// The start state of the scene's heaters and inlets.
    pub fn from_scene(scene: &Scene) -> Controls {
        let heaters = scene
            .heater
            .iter()
            .map(|(name, h)| {
                let state = HeaterState {
                    temperature: h.temperature,
                    target: h.temperature,
                    ramp_rate: 0.0,
                };
                (name.clone(), state)
            })
            .collect();
        let inlets = scene
            .inlet
            .iter()
            .map(|(name, i)| {
                let [oil, water, gas] = scene.inflow_fractions(i);
                let state = InletState {
                    velocity: i.velocity,
                    fractions: PhaseFractions { oil, water, gas },
                    droplet_diameter: i.droplet_diameter,
                };
                (name.clone(), state)
            })
            .collect();
        let outlets = scene
            .outlet
            .iter()
            .map(|(name, o)| {
                let state = match o.max_flow_rate {
                    Some(q) => OutletState {
                        opening: o.opening,
                        max_flow_rate: q,
                        pressure: f64::NAN,
                    },
                    None => OutletState {
                        opening: f64::NAN,
                        max_flow_rate: f64::NAN,
                        pressure: o.pressure.expect("validated"),
                    },
                };
                (name.clone(), state)
            })
            .collect();
        Controls {
            heaters,
            inlets,
            outlets,
        }
    }

    /// Checks a command against the scene: known names, finite values within range.
    pub fn check(scene: &Scene, command: &Command) -> Result<(), CommandError> {
        match command {
            Command::Heater {
                zone,
                temperature,
                ramp_rate,
            } => {
                if scene.heat_on().is_none() {
                    return Err(CommandError::NoHeat { zone: zone.clone() });
                }
                let spec = lookup(&scene.heater, zone, "heater zone")?;
                check(
                    "temperature",
                    *temperature,
                    spec.min_temperature,
                    spec.max_temperature,
                )?;
                check("ramp_rate", *ramp_rate, 0.0, spec.max_ramp_rate)
            }
            Command::Inflow {
                inlet,
                velocity,
                fractions,
                droplet_diameter,
            } => {
                let spec = lookup(&scene.inlet, inlet, "inlet")?;
                check("velocity", *velocity, 0.0, spec.max_velocity)?;
                check("oil_fraction", fractions.oil, 0.0, 1.0)?;
                check("water_fraction", fractions.water, 0.0, 1.0)?;
                check("gas_fraction", fractions.gas, 0.0, 1.0)?;
                let sum = fractions.oil + fractions.water + fractions.gas;
                if (sum - 1.0).abs() > 1e-6 {
                    return Err(CommandError::OutOfRange {
                        field: "oil_fraction + water_fraction + gas_fraction",
                        value: sum,
                        allowed: "must be 1 (within 1e-6)".into(),
                    });
                }
                let roles = scene.inflow_roles(spec);
                let given = [fractions.oil, fractions.water, fractions.gas];
                for ((field, f), role) in FRACTION_FIELDS.iter().zip(given).zip(roles) {
                    if f > 0.0 && role.is_none() {
                        return Err(CommandError::OutOfRange {
                            field,
                            value: f,
                            allowed: format!("must be 0: inlet {inlet} names no phase for it"),
                        });
                    }
                }
                // One phase only needs no droplets; a mixture's must span a few particles,
                // fit the inlet and pack.
                let largest = given.iter().copied().fold(0.0, f64::max);
                if largest >= 1.0 {
                    return check("droplet_diameter", *droplet_diameter, 0.0, f64::MAX);
                }
                if 1.0 - largest > MAX_DISPERSED_FRACTION {
                    return Err(CommandError::OutOfRange {
                        field: "dispersed fractions (all but the largest)",
                        value: 1.0 - largest,
                        allowed: format!("must sum to at most {MAX_DISPERSED_FRACTION}"),
                    });
                }
                let span = scene.span(spec.side, spec.range);
                check(
                    "droplet_diameter",
                    *droplet_diameter,
                    MIN_DROPLET_CELLS * scene.numerics.dx,
                    (span[1] - span[0]) * (1.0 - 1e-9),
                )?;
                let set_point = InletSetPoint {
                    velocity: *velocity,
                    fractions: given,
                    droplet_diameter: *droplet_diameter,
                };
                match scene.inflow_shortfall(inlet, &set_point) {
                    Some(why) => Err(CommandError::OutOfRange {
                        field: "dispersed fractions (all but the largest)",
                        value: 1.0 - largest,
                        allowed: why,
                    }),
                    None => Ok(()),
                }
            }
            Command::Outlet {
                outlet,
                mode,
                value,
            } => {
                let spec = lookup(&scene.outlet, outlet, "outlet")?;
                let wrong = |allowed: &str| CommandError::OutOfRange {
                    field: "mode",
                    value: *mode as f64,
                    allowed: format!("outlet {outlet} {allowed}"),
                };
                match (*mode, spec.max_flow_rate) {
                    (OUTLET_OPENING, Some(_)) => check("value (opening)", *value, 0.0, 1.0),
                    (OUTLET_FLOW_RATE, Some(q)) => check("value (flow_rate)", *value, 0.0, q),
                    (OUTLET_PRESSURE, None) => {
                        check("value (pressure)", *value, f64::MIN, f64::MAX)
                    }
                    (OUTLET_OPENING | OUTLET_FLOW_RATE, None) => {
                        Err(wrong("is a pressure outlet: mode must be 2 (PRESSURE)"))
                    }
                    (OUTLET_PRESSURE, Some(_)) => Err(wrong(
                        "is a valve: mode must be 0 (OPENING) or 1 (FLOW_RATE)",
                    )),
                    _ => Err(wrong(
                        "takes mode 0 (OPENING), 1 (FLOW_RATE) or 2 (PRESSURE)",
                    )),
                }
            }
        }
    }

    /// Applies a command already checked with [`Controls::check`] against `scene`. A
    /// heater's `ramp_rate` of 0 (the ROS message's default) ramps at the zone's
    /// `max_ramp_rate`, which jumps only where the zone allows any ramp (`inf`): a command
    /// never moves a zone faster than its limit.
    pub fn apply(&mut self, scene: &Scene, command: Command) {
        match command {
            Command::Heater {
                zone,
                temperature,
                ramp_rate,
            } => {
                let limit = scene
                    .heater
                    .get(&zone)
                    .map_or(f64::INFINITY, |z| z.max_ramp_rate);
                if let Some(h) = self.heaters.get_mut(&zone) {
                    h.target = temperature;
                    h.ramp_rate = if ramp_rate == 0.0 { limit } else { ramp_rate };
                    if h.ramp_rate.is_infinite() {
                        h.temperature = temperature;
                    }
                }
            }
            Command::Inflow {
                inlet,
                velocity,
                fractions,
                droplet_diameter,
            } => {
                if let Some(i) = self.inlets.get_mut(&inlet) {
                    *i = InletState {
                        velocity,
                        fractions,
                        droplet_diameter,
                    };
                }
            }
            Command::Outlet {
                outlet,
                mode,
                value,
            } => {
                if let Some(o) = self.outlets.get_mut(&outlet) {
                    match mode {
                        OUTLET_OPENING => o.opening = value,
                        OUTLET_FLOW_RATE => o.opening = value / o.max_flow_rate,
                        _ => o.pressure = value,
                    }
                }
            }
        }
    }

    /// The set points as the solver's passes read them: heater temperatures and inlet
    /// states in zone and inlet name order.
    pub fn set_points(&self) -> SetPoints {
        SetPoints {
            heater_temperature: self.heaters.values().map(|h| h.temperature).collect(),
            inlet: self
                .inlets
                .values()
                .map(|i| InletSetPoint {
                    velocity: i.velocity,
                    fractions: [i.fractions.oil, i.fractions.water, i.fractions.gas],
                    droplet_diameter: i.droplet_diameter,
                })
                .collect(),
            outlet: self
                .outlets
                .values()
                .map(|o| OutletSetPoint {
                    opening: o.opening,
                    pressure: o.pressure,
                })
                .collect(),
        }
    }

    /// Moves ramping heaters towards their targets over `dt` seconds.
    pub fn advance(&mut self, dt: f64) {
        for h in self.heaters.values_mut() {
            let gap = h.target - h.temperature;
            let reach = h.ramp_rate * dt;
            // An infinite ramp has jumped already (and `inf · 0` is not a reach).
            h.temperature = if h.ramp_rate.is_infinite() || gap.abs() <= reach {
                h.target
            } else {
                h.temperature + reach * gap.signum()
            };
        }
    }
}
