//! What an operator reads off a gravity separator, from one particle state: the levels of
//! the oil–water and gas–liquid interfaces in the settling section, how clean each layer
//! is, the gas held in the liquid, and the dispersed droplets' count and Sauter mean
//! diameter.
//!
//! Levels are flat-equivalent, as a displacement gauge reads them: the height, from the
//! section's floor, that the water's area (the water's and oil's, for the liquid level)
//! would fill over the section's length if it lay flat. Bubbles in the liquid do not raise
//! the liquid level (their gas is the holdup), and droplets count with their own phase
//! wherever they are. The layers are cut at the local levels: the section is read in
//! vertical strips, each cut at its own flat-equivalent levels, the water layer below the
//! water level, the oil layer between the two. An interface that slopes along the vessel
//! (drawn down over a water outlet) is then not read as oil in the water: cut at the
//! section's mean level, the oil under it by the weir counted as impurity.

use crate::analysis::bodies::Body;
use crate::real::{Real, Vec2};

/// Which scene phases play oil, water and gas (phase names are free; an inlet names them).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Roles {
    /// The oil phase, if the scene has one.
    pub oil: Option<u8>,
    /// The water phase.
    pub water: Option<u8>,
    /// The gas phase.
    pub gas: Option<u8>,
}

/// The settling section, where levels are read: `x` from `x0` to `x1`, heights from the
/// floor at `bottom`, in `strips` strips of equal width for the layers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Upstream end in m.
    pub x0: Real,
    /// Downstream end in m.
    pub x1: Real,
    /// Height of the floor in m.
    pub bottom: Real,
    /// How many strips the layers are cut in, each at its own levels (at least 1).
    pub strips: usize,
}

impl Section {
    /// Strips of about this width (m) over the section.
    pub fn strips_of(x0: Real, x1: Real, bottom: Real, width: Real) -> Section {
        let strips = ((x1 - x0) / width).round().max(1.0) as usize;
        Section {
            x0,
            x1,
            bottom,
            strips,
        }
    }
}

/// The interface levels and the layers' composition in the settling section. NaN where a
/// reading has nothing to measure (no such phase, or an empty layer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Levels {
    /// Oil–water interface level in m (the height of the floor plus the water's area over
    /// the section's length).
    pub water_level: f64,
    /// Gas–liquid interface level in m (water and oil together).
    pub liquid_level: f64,
    /// Oil layer thickness in m: the liquid level less the water level.
    pub oil_thickness: f64,
    /// Volume fraction of oil in the water layer (below the water level).
    pub oil_in_water: f64,
    /// Volume fraction of water in the oil layer (between the two levels).
    pub water_in_oil: f64,
    /// Volume fraction of gas below the liquid level.
    pub gas_holdup: f64,
}

/// The levels in `section`, from the fluid particles' positions, phases and volumes (`1/n`
/// with the number density `n`).
pub fn levels(
    pos: &[Vec2],
    phase: &[u8],
    volume: &[Real],
    roles: Roles,
    section: Section,
) -> Levels {
    let strips = section.strips.max(1);
    let (x0, length) = (section.x0 as f64, (section.x1 - section.x0) as f64);
    let width = length / strips as f64;
    let strip_of = |i: usize| -> Option<usize> {
        let x = pos[i].x as f64;
        (x >= x0 && x <= section.x1 as f64).then(|| (((x - x0) / width) as usize).min(strips - 1))
    };
    // Per strip, the area of each role.
    let mut area = vec![[0.0f64; 2]; strips];
    let role_index = |k: u8| match (roles.water, roles.oil) {
        (Some(w), _) if w == k => Some(0),
        (_, Some(o)) if o == k => Some(1),
        _ => None,
    };
    for i in 0..pos.len() {
        if let (Some(s), Some(r)) = (strip_of(i), role_index(phase[i])) {
            area[s][r] += volume[i] as f64;
        }
    }
    let bottom = section.bottom as f64;
    let level = |a: f64, w: f64| bottom + a / w;
    let water_in = |s: usize| level(area[s][0], width);
    let liquid_in = |s: usize| level(area[s][0] + area[s][1], width);
    let total = |r: usize| area.iter().map(|a| a[r]).sum::<f64>();
    let water_level = roles.water.map_or(f64::NAN, |_| level(total(0), length));
    let liquid_level = if roles.water.is_none() && roles.oil.is_none() {
        f64::NAN
    } else {
        level(total(0) + total(1), length)
    };
    // The volume fraction of `role` among the particles of the section between two heights
    // of each strip.
    let share = |role: Option<u8>, below: &dyn Fn(usize) -> f64, above: &dyn Fn(usize) -> f64| {
        let Some(k) = role else { return f64::NAN };
        let (mut of_role, mut all) = (0.0, 0.0);
        for i in 0..pos.len() {
            let Some(s) = strip_of(i) else { continue };
            let y = pos[i].y as f64;
            if y >= below(s) && y < above(s) {
                all += volume[i] as f64;
                if phase[i] == k {
                    of_role += volume[i] as f64;
                }
            }
        }
        if all > 0.0 { of_role / all } else { f64::NAN }
    };
    let floor = |_: usize| bottom;
    Levels {
        water_level,
        liquid_level,
        oil_thickness: match roles.oil {
            Some(_) => liquid_level - roles.water.map_or(bottom, |_| water_level),
            None => f64::NAN,
        },
        oil_in_water: share(roles.oil, &floor, &water_in),
        water_in_oil: share(roles.water, &water_in, &liquid_in),
        gas_holdup: share(roles.gas, &floor, &liquid_in),
    }
}

/// The number of dispersed bodies of `phase` and their Sauter mean diameter
/// `d32 = Σ d³ / Σ d²` over their equivalent diameters (NaN without bodies).
pub fn sauter_mean(bodies: &[Body], phase: u8) -> (usize, f64) {
    let d: Vec<f64> = bodies
        .iter()
        .filter(|b| b.phase == phase)
        .map(|b| b.equivalent_diameter() as f64)
        .collect();
    let (d3, d2) = d
        .iter()
        .fold((0.0, 0.0), |(a, b), &x| (a + x * x * x, b + x * x));
    (d.len(), if d2 > 0.0 { d3 / d2 } else { f64::NAN })
}

/// The volume fraction of `phase` in a flow given as mass flow per phase (kg/s per metre),
/// each phase's volume at its rest density (NaN when nothing flows).
pub fn volume_share(mass_flow: &[f64], rest_density: &[f64], phase: u8) -> f64 {
    let volumes: Vec<f64> = mass_flow
        .iter()
        .zip(rest_density)
        .map(|(m, rho)| m / rho)
        .collect();
    let total: f64 = volumes.iter().sum();
    match volumes.get(phase as usize) {
        Some(v) if total > 0.0 => v / total,
        _ => f64::NAN,
    }
}

/// `a / b` where `b > 0`, else NaN: the separation efficiency (oil out through the oil
/// outlet over oil in) and the residence time (liquid held over liquid flow out).
pub fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { f64::NAN }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DX: Real = 0.001;

    /// A lattice 100 × 60 mm at Δx 1 mm, with the phase of each particle from `phase_at`.
    fn lattice(phase_at: impl Fn(Vec2) -> u8) -> (Vec<Vec2>, Vec<u8>, Vec<Real>) {
        let mut pos = Vec::new();
        for j in 0..60 {
            for i in 0..100 {
                pos.push(Vec2::new((i as Real + 0.5) * DX, (j as Real + 0.5) * DX));
            }
        }
        let phase = pos.iter().map(|&x| phase_at(x)).collect();
        let volume = vec![DX * DX; pos.len()];
        (pos, phase, volume)
    }

    const ROLES: Roles = Roles {
        oil: Some(1),
        water: Some(0),
        gas: Some(2),
    };

    const SECTION: Section = Section {
        x0: 0.0,
        x1: 0.1,
        bottom: 0.0,
        strips: 1,
    };

    /// Water to 20 mm, oil to 32 mm, gas above.
    fn layered(x: Vec2) -> u8 {
        if x.y < 0.02 {
            0
        } else if x.y < 0.032 {
            1
        } else {
            2
        }
    }

    #[test]
    fn flat_layers_give_their_heights_and_clean_layers() {
        let (pos, phase, volume) = lattice(layered);
        let l = levels(&pos, &phase, &volume, ROLES, SECTION);
        assert!((l.water_level - 0.02).abs() < 1e-12, "{l:?}");
        assert!((l.liquid_level - 0.032).abs() < 1e-12, "{l:?}");
        assert!((l.oil_thickness - 0.012).abs() < 1e-12, "{l:?}");
        assert_eq!(
            (l.oil_in_water, l.water_in_oil, l.gas_holdup),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn droplets_and_bubbles_show_as_the_layers_impurity() {
        // A 10 × 4 mm oil droplet in the water, a 5 × 2 mm water droplet in the oil and a
        // 4 × 4 mm gas bubble in the water: 40, 10 and 16 particles.
        let (pos, phase, volume) = lattice(|x| {
            let inside = |x0: Real, x1: Real, y0: Real, y1: Real| {
                x.x > x0 && x.x < x1 && x.y > y0 && x.y < y1
            };
            if inside(0.01, 0.02, 0.004, 0.008) {
                1
            } else if inside(0.05, 0.055, 0.025, 0.027) {
                0
            } else if inside(0.07, 0.074, 0.01, 0.014) {
                2
            } else {
                layered(x)
            }
        });
        let l = levels(&pos, &phase, &volume, ROLES, SECTION);
        // Water: 2000 − 40 − 16 + 10 particles of 1 mm² over 100 mm; oil: 1200 + 40 − 10.
        assert!((l.water_level - 0.01954).abs() < 1e-12, "{l:?}");
        assert!((l.liquid_level - (0.01954 + 0.0123)).abs() < 1e-12, "{l:?}");
        // Below 19.54 mm: the rows up to 19 mm (1900 particles, the droplet's 40 and the
        // bubble's 16 among them) and the row at 19.5 (100 particles).
        assert!((l.oil_in_water - 40.0 / 2000.0).abs() < 1e-12, "{l:?}");
        assert!((l.gas_holdup - 16.0 / 3200.0).abs() < 1e-12, "{l:?}");
        // Between 19.54 and 31.84 mm: rows 20.5 to 31.5 (1200 particles), 10 of them water.
        assert!((l.water_in_oil - 10.0 / 1200.0).abs() < 1e-12, "{l:?}");
    }

    /// An interface that falls from 30 mm at the upstream end to 10 mm at the downstream
    /// one, clean water under clean oil: cut at the section's mean level (20 mm) the oil
    /// under it over the downstream half, a triangle of 50 × 10 mm, reads as an eighth of
    /// the water layer; cut in strips 10 mm wide at their own levels, a wedge of a tenth
    /// of that in each strip, it reads as about a hundredth.
    #[test]
    fn a_sloping_interface_is_cut_at_its_local_level() {
        let (pos, phase, volume) = lattice(|x| {
            let interface = 0.03 - 0.2 * x.x;
            if x.y < interface {
                0
            } else if x.y < 0.04 {
                1
            } else {
                2
            }
        });
        let mean = levels(&pos, &phase, &volume, ROLES, SECTION);
        assert!((mean.water_level - 0.02).abs() < 2e-4, "{mean:?}");
        assert!((mean.oil_in_water - 0.125).abs() < 0.01, "{mean:?}");
        let strips = Section {
            strips: 10,
            ..SECTION
        };
        let local = levels(&pos, &phase, &volume, ROLES, strips);
        assert!((local.water_level - mean.water_level).abs() < 1e-12);
        assert!((local.liquid_level - mean.liquid_level).abs() < 1e-12);
        assert!(local.oil_in_water < 0.02, "{local:?}");
        assert!(local.water_in_oil < 0.02, "{local:?}");
        assert!(mean.water_in_oil > 0.1, "{mean:?}");
    }

    #[test]
    fn only_the_settling_section_is_read() {
        // Beyond x = 60 mm the water stands to 40 mm (a bucket's worth of other levels).
        let (pos, phase, volume) = lattice(|x| {
            if x.x > 0.06 && x.y < 0.04 {
                0
            } else {
                layered(x)
            }
        });
        let section = Section {
            x1: 0.06,
            ..SECTION
        };
        let l = levels(&pos, &phase, &volume, ROLES, section);
        assert!((l.water_level - 0.02).abs() < 1e-12, "{l:?}");
        let whole = levels(&pos, &phase, &volume, ROLES, SECTION);
        assert!(whole.water_level > 0.025, "{whole:?}");
    }

    #[test]
    fn a_scene_without_oil_reads_no_oil_layer() {
        let (pos, phase, volume) = lattice(|x| if x.y < 0.02 { 0 } else { 2 });
        let roles = Roles { oil: None, ..ROLES };
        let l = levels(&pos, &phase, &volume, roles, SECTION);
        assert!((l.liquid_level - 0.02).abs() < 1e-12, "{l:?}");
        assert!(l.oil_thickness.is_nan() && l.oil_in_water.is_nan(), "{l:?}");
    }

    #[test]
    fn an_outlet_flow_splits_by_volume() {
        // 0.1 kg/s/m of water (1000 kg/m³) and 0.085 of oil (850): equal volumes.
        let flow = [0.1, 0.085, 0.0];
        let rho = [1000.0, 850.0, 40.0];
        assert!((volume_share(&flow, &rho, 0) - 0.5).abs() < 1e-12);
        assert!((volume_share(&flow, &rho, 2)).abs() < 1e-12);
        assert!(volume_share(&[0.0; 3], &rho, 0).is_nan());
        assert!((ratio(3.0, 4.0) - 0.75).abs() < 1e-12 && ratio(1.0, 0.0).is_nan());
    }

    fn disc(phase: u8, d: Real) -> Body {
        let r = 0.5 * d;
        Body {
            phase,
            polygon: Vec::new(),
            area: crate::real::PI * r * r,
            centroid: Vec2::ZERO,
            velocity: Vec2::ZERO,
            perimeter: 2.0 * crate::real::PI * r,
            particles: Vec::new(),
        }
    }

    #[test]
    fn the_sauter_mean_weighs_volume_over_surface() {
        let bodies = [disc(1, 0.001), disc(1, 0.002), disc(2, 0.005)];
        let (n, d32) = sauter_mean(&bodies, 1);
        assert_eq!(n, 2);
        // (1 + 8) / (1 + 4) mm
        assert!((d32 - 0.0018).abs() < 1e-9, "{d32}");
        assert_eq!(sauter_mean(&bodies, 2).0, 1);
        assert!(sauter_mean(&bodies, 0).1.is_nan());
    }
}
