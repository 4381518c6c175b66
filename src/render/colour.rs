//! Colours of the pictures: a continuous ramp for scalar fields and a categorical palette for
//! phases. Both were picked for this project by hand.

use super::raster::Rgb;

/// Control points of the scalar ramp, deep violet through blue, teal and green to yellow. The
/// lightness rises steadily from one end to the other, so the order of values reads without
/// the colour bar and survives greyscale printing.
const RAMP: [(f64, [f64; 3]); 5] = [
    (0.00, [48.0, 18.0, 90.0]),
    (0.25, [52.0, 84.0, 150.0]),
    (0.50, [32.0, 144.0, 140.0]),
    (0.75, [110.0, 196.0, 84.0]),
    (1.00, [246.0, 226.0, 52.0]),
];

/// Colour of the scene's walls: a dark grey, apart from every phase colour.
pub const WALL_COLOUR: Rgb = [90, 90, 90];
/// Colour of an inlet's segment and name.
pub const INLET_COLOUR: Rgb = [110, 30, 170];
/// Colour of an outlet's segment and name.
pub const OUTLET_COLOUR: Rgb = [200, 30, 30];

/// Colour of a value not a number (shown, not hidden).
pub const NAN_COLOUR: Rgb = [160, 160, 160];

/// Phase colours by index; they repeat after the last.
const PALETTE: [Rgb; 8] = [
    [235, 140, 40],
    [60, 120, 200],
    [80, 175, 90],
    [200, 70, 150],
    [140, 100, 60],
    [120, 200, 220],
    [220, 200, 60],
    [150, 150, 150],
];

/// The ramp's colour at `t` in [0, 1] (clamped), linear between control points.
pub fn ramp(t: f64) -> Rgb {
    if t.is_nan() {
        return NAN_COLOUR;
    }
    let t = t.clamp(0.0, 1.0);
    let k = RAMP
        .windows(2)
        .position(|w| t <= w[1].0)
        .unwrap_or(RAMP.len() - 2);
    let ((t0, c0), (t1, c1)) = (RAMP[k], RAMP[k + 1]);
    let f = (t - t0) / (t1 - t0);
    std::array::from_fn(|i| (c0[i] + f * (c1[i] - c0[i])).round() as u8)
}

/// The colour of phase index `phase`.
pub fn phase_colour(phase: usize) -> Rgb {
    PALETTE[phase % PALETTE.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_hits_its_ends_and_gets_lighter() {
        assert_eq!(ramp(0.0), [48, 18, 90]);
        assert_eq!(ramp(1.0), [246, 226, 52]);
        assert_eq!(ramp(2.0), ramp(1.0));
        let luma = |c: Rgb| 0.3 * c[0] as f64 + 0.59 * c[1] as f64 + 0.11 * c[2] as f64;
        let lumas: Vec<f64> = (0..=20).map(|k| luma(ramp(k as f64 / 20.0))).collect();
        assert!(lumas.windows(2).all(|w| w[1] > w[0]), "{lumas:?}");
        assert_eq!(ramp(f64::NAN), NAN_COLOUR);
    }
}
