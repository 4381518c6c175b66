//! The examples' level law: a PI controller that holds the oil–water interface level at a
//! set point by opening the water outlet valve (a higher level lets more water out). Shared
//! by examples/level_in_process.rs, examples/level_controller.rs and tests/level_loop.rs.

/// A PI law on the valve opening, `opening = bias + gain (e + ∫e dt / reset_time)` with the
/// error `e = level − set_point`, clamped to [0, 1]. While clamped the integral stops (no
/// wind-up).
#[derive(Clone, Debug)]
pub struct LevelLaw {
    /// The interface level to hold, in m from the bottom.
    pub set_point: f64,
    /// The control period in s.
    pub period: f64,
    /// The opening at zero error (the valve's opening when the loop starts).
    pub bias: f64,
    /// Opening per m of error.
    pub gain: f64,
    /// Integral time in s.
    pub reset_time: f64,
    integral: f64,
}

impl LevelLaw {
    /// A law tuned for a level that answers the valve in `time_constant` s: over a water
    /// surface `width` m wide, a valve passing `max_flow_rate` m²/s at full opening moves the
    /// level at `max_flow_rate / width` m/s, so the gain that closes the error in
    /// `time_constant` is `width / (max_flow_rate · time_constant)`. The integral takes four
    /// time constants.
    pub fn tuned(
        set_point: f64,
        period: f64,
        bias: f64,
        width: f64,
        max_flow_rate: f64,
        time_constant: f64,
    ) -> Self {
        LevelLaw {
            set_point,
            period,
            bias,
            gain: width / (max_flow_rate * time_constant),
            reset_time: 4.0 * time_constant,
            integral: 0.0,
        }
    }

    /// The opening for the level read at the end of a period.
    pub fn update(&mut self, level: f64) -> f64 {
        let error = level - self.set_point;
        let integral = self.integral + error * self.period;
        let raw = self.bias + self.gain * (error + integral / self.reset_time);
        let opening = raw.clamp(0.0, 1.0);
        if opening == raw {
            self.integral = integral;
        }
        opening
    }
}

/// The log's columns.
#[allow(dead_code)] // the test includes this file without logging
pub fn log_header() -> &'static str {
    "     t s   level mm  set mm  error mm  opening  water out kg/s/m (mean)  oil layer mm"
}

/// One log row: time, level, set point, error, the opening sent, the water outlet's mass
/// flow and the oil layer's thickness.
#[allow(dead_code)]
pub fn log_row(
    time: f64,
    law: &LevelLaw,
    level: f64,
    opening: f64,
    water_out: f64,
    oil_layer: f64,
) -> String {
    format!(
        "{time:8.3}  {:9.3}  {:6.2}  {:8.3}  {opening:7.3}  {water_out:24.4}  {:12.2}",
        level * 1e3,
        law.set_point * 1e3,
        (level - law.set_point) * 1e3,
        oil_layer * 1e3
    )
}
