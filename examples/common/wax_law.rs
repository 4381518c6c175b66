//! The control law of the wax examples (`wax_controller`, `wax_in_process`; the test
//! tests/wax_loop.rs includes it too): raise a heater's set point, a step at a time, while the
//! wax melts slower than it must to be gone by a target time.
//!
//! Each period the law compares the growth of the melted mass over the last period with the
//! rate that would melt the rest of the deposit by the target time, times a `margin` (the
//! melting slows down as the melt front leaves the wall, so a rate just enough now is too
//! little later). Below that it raises the set point by `step`, but only once the zone has
//! caught up with the last set point (the zone ramps at `ramp_rate`, so a set point raised
//! faster would only run ahead of it); otherwise it holds. Once the solid fraction is at most
//! `done_fraction` the deposit counts as removed and the set point goes back to `base`.
//!
//! The examples log one row a period ([`log_header`], [`log_row`]).
//!
//! Cargo builds no example from this folder (it has no main.rs); the examples and the test
//! include this file with `#[path]`.

// Each file that includes this one uses a part of it.
#![allow(dead_code)]

/// What the law reads each period (from `/bubbly/metrics`, or `Simulation` in-process).
#[derive(Clone, Copy, Debug)]
pub struct WaxSample {
    /// Simulation time in s.
    pub time: f64,
    /// Liquid fraction times mass over the melting phases, kg per m of depth.
    pub melted_mass: f64,
    /// Mass of the solid particles, kg per m of depth.
    pub solid_mass: f64,
    /// Solid mass over the solid mass at the start.
    pub solid_fraction: f64,
    /// The heater zone's temperature now in K (it ramps towards the set point).
    pub zone_temperature: f64,
}

/// What the law decided for the next period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WaxAction {
    /// Melting too slowly: the set point went up to this (K).
    Raise(f64),
    /// Fast enough, or the zone is still ramping to the last set point, or at the maximum.
    Hold(f64),
    /// The deposit is removed: the set point went back to the base (K).
    Done(f64),
}

impl WaxAction {
    /// The set point to command.
    pub fn set_point(self) -> f64 {
        match self {
            WaxAction::Raise(t) | WaxAction::Hold(t) | WaxAction::Done(t) => t,
        }
    }
}

/// The law's settings and memory.
#[derive(Clone, Debug)]
pub struct WaxLaw {
    /// Time by which the deposit should be gone, s.
    pub target_time: f64,
    /// Solid fraction at or below which the deposit counts as removed.
    pub done_fraction: f64,
    /// Factor on the needed melting rate below which the law raises the set point.
    pub margin: f64,
    /// Set point at the start and after removal, K.
    pub base: f64,
    /// Highest set point the law commands, K (the zone's `max_temperature`).
    pub max: f64,
    /// Raise per period, K (`ramp_rate` × period: the zone catches up within one period).
    pub step: f64,
    /// Ramp rate commanded with every set point, K/s (within the zone's `max_ramp_rate`).
    pub ramp_rate: f64,
    set_point: f64,
    wax_mass: Option<f64>,
    last: Option<(f64, f64)>,
}

impl WaxLaw {
    /// A law run every `period` s that starts at `base` K, may go up to `max` K and ramps at
    /// `ramp_rate` K/s.
    pub fn new(target_time: f64, period: f64, base: f64, max: f64, ramp_rate: f64) -> WaxLaw {
        WaxLaw {
            target_time,
            done_fraction: 0.05,
            margin: 1.5,
            base,
            max,
            step: ramp_rate * period,
            ramp_rate,
            set_point: base,
            wax_mass: None,
            last: None,
        }
    }

    /// The set point last decided, K.
    pub fn set_point(&self) -> f64 {
        self.set_point
    }

    /// Melted mass per second that would melt the rest of the deposit by the target time
    /// (infinite at or after it); NaN until the deposit's mass is known.
    pub fn needed_rate(&self, s: &WaxSample) -> f64 {
        let Some(mass) = self.wax_mass else {
            return f64::NAN;
        };
        let rest = (1.0 - self.done_fraction) * mass - s.melted_mass;
        let left = self.target_time - s.time;
        if rest <= 0.0 {
            0.0
        } else if left <= 0.0 {
            f64::INFINITY
        } else {
            rest / left
        }
    }

    /// Melted mass per second over the last period (NaN on the first sample).
    pub fn rate(&self, s: &WaxSample) -> f64 {
        self.last
            .map_or(f64::NAN, |(t, m)| (s.melted_mass - m) / (s.time - t))
    }

    /// The line to print once the deposit is gone at `time`.
    pub fn removed(&self, time: f64) -> String {
        let verdict = if time <= self.target_time + 1e-9 {
            "within"
        } else {
            "after"
        };
        format!(
            "deposit removed at t = {time} s, {verdict} the target {} s",
            self.target_time
        )
    }

    /// Decides the set point for the next period from this period's sample.
    pub fn update(&mut self, s: &WaxSample) -> WaxAction {
        if self.wax_mass.is_none() && s.solid_fraction > 0.0 {
            self.wax_mass = Some(s.solid_mass / s.solid_fraction);
        }
        let (rate, needed) = (self.rate(s), self.needed_rate(s));
        self.last = Some((s.time, s.melted_mass));
        // The slack: a fraction of whole particles may land on the threshold.
        if s.solid_fraction <= self.done_fraction + 1e-9 {
            self.set_point = self.base;
            return WaxAction::Done(self.base);
        }
        // An unknown rate (the first sample) counts as too slow.
        let behind = rate.is_nan() || rate < self.margin * needed;
        let caught_up = s.zone_temperature >= self.set_point - 0.5;
        if behind && caught_up && self.set_point < self.max {
            self.set_point = (self.set_point + self.step).min(self.max);
            WaxAction::Raise(self.set_point)
        } else {
            WaxAction::Hold(self.set_point)
        }
    }
}

/// The column heads of the examples' log.
pub fn log_header() -> String {
    format!(
        "{:>5} {:>8} {:>8} {:>9} {:>11} {:>6}  next",
        "t s", "set K", "zone K", "flow W/m", "melted kg/m", "solid"
    )
}

/// One period's row: the time, the set point in force over the period, the zone's
/// temperature and heat flow (W per m of depth) at its end, the melted mass, the solid
/// fraction, and what the law decided for the next period.
pub fn log_row(s: &WaxSample, set_point: f64, heat_flow: f64, action: WaxAction) -> String {
    format!(
        "{:>5.2} {set_point:>8.1} {:>8.1} {heat_flow:>9.3} {:>11.3e} {:>6.3}  {action:?}",
        s.time, s.zone_temperature, s.melted_mass, s.solid_fraction
    )
}
