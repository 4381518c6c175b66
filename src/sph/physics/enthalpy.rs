//! A material's thermal law: specific enthalpy `h` (J/kg, from 0 K) against temperature, with
//! an optional melting range and its latent heat, and the conductivity of each state.
//!
//! The enthalpy method integrates `h`, not `T`: across a melting range the temperature then
//! follows from the energy a particle holds, latent heat included, and energy is conserved
//! through the change by construction. `h(T)` is piecewise linear and increasing:
//! `c_s T` below the solidus `T_s`; from `h_s = c_s T_s` to
//! `h_l = h_s + L + ½(c_s + c_l)(T_l - T_s)` linearly across `[T_s, T_l]`; `h_l + c_l (T - T_l)`
//! above the liquidus. A sharp melting point is `T_s = T_l`: the temperature then stays at
//! `T_m` while `h` crosses the latent heat. The liquid fraction is `(h - h_s)/(h_l - h_s)`
//! clamped to [0, 1].

use crate::real::Real;

/// A phase's melting: range, latent heat and the solid's properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Melting {
    /// Solidus temperature `T_s` in K (melting starts).
    pub solidus: Real,
    /// Liquidus temperature `T_l >= T_s` in K (fully liquid).
    pub liquidus: Real,
    /// Latent heat `L` in J/kg.
    pub latent_heat: Real,
    /// Conductivity of the solid in W/m/K.
    pub solid_conductivity: Real,
    /// Heat capacity of the solid in J/kg/K.
    pub solid_heat_capacity: Real,
}

/// One phase's thermal properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThermalLaw {
    /// Conductivity `k` of the fluid (liquid) state in W/m/K.
    pub conductivity: Real,
    /// Heat capacity `c` of the fluid state in J/kg/K.
    pub heat_capacity: Real,
    /// Boussinesq expansion coefficient β in 1/K (0: no buoyancy from temperature).
    pub expansion: Real,
    /// Melting, for a phase that can be solid.
    pub melting: Option<Melting>,
}

impl ThermalLaw {
    /// `(h_s, h_l)`: the enthalpies where melting starts and ends.
    fn melting_enthalpies(m: &Melting, c_l: Real) -> (Real, Real) {
        let h_s = m.solid_heat_capacity * m.solidus;
        let sensible = 0.5 * (m.solid_heat_capacity + c_l) * (m.liquidus - m.solidus);
        (h_s, h_s + m.latent_heat + sensible)
    }

    /// Enthalpy at temperature `t`; at a sharp melting point, that of the solid.
    pub fn enthalpy(&self, t: Real) -> Real {
        let Some(m) = &self.melting else {
            return self.heat_capacity * t;
        };
        let (h_s, h_l) = Self::melting_enthalpies(m, self.heat_capacity);
        if t <= m.solidus {
            m.solid_heat_capacity * t
        } else if t < m.liquidus {
            h_s + (t - m.solidus) / (m.liquidus - m.solidus) * (h_l - h_s)
        } else {
            h_l + self.heat_capacity * (t - m.liquidus)
        }
    }

    /// Temperature and liquid fraction at enthalpy `h`.
    #[inline]
    pub fn state(&self, h: Real) -> (Real, Real) {
        let Some(m) = &self.melting else {
            return (h / self.heat_capacity, 1.0);
        };
        let (h_s, h_l) = Self::melting_enthalpies(m, self.heat_capacity);
        if h <= h_s {
            (h / m.solid_heat_capacity, 0.0)
        } else if h < h_l {
            let f = (h - h_s) / (h_l - h_s);
            (m.solidus + f * (m.liquidus - m.solidus), f)
        } else {
            (m.liquidus + (h - h_l) / self.heat_capacity, 1.0)
        }
    }

    /// Conductivity at liquid fraction `f` (linear between the states).
    #[inline]
    pub fn conductivity_at(&self, f: Real) -> Real {
        match &self.melting {
            Some(m) => m.solid_conductivity + f * (self.conductivity - m.solid_conductivity),
            None => self.conductivity,
        }
    }

    /// The largest thermal diffusivity `k / (ρ c)` of the states at rest density `rho`.
    pub fn max_diffusivity(&self, rho: Real) -> Real {
        let liquid = self.conductivity / (rho * self.heat_capacity);
        match &self.melting {
            Some(m) => liquid.max(m.solid_conductivity / (rho * m.solid_heat_capacity)),
            None => liquid,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paraffin(solidus: Real, liquidus: Real) -> ThermalLaw {
        ThermalLaw {
            conductivity: 0.15,
            heat_capacity: 2500.0,
            expansion: 0.0,
            melting: Some(Melting {
                solidus,
                liquidus,
                latent_heat: 2.0e5,
                solid_conductivity: 0.25,
                solid_heat_capacity: 2100.0,
            }),
        }
    }

    #[test]
    fn temperature_is_the_inverse_of_enthalpy_on_every_branch() {
        for law in [paraffin(325.0, 335.0), paraffin(330.0, 330.0)] {
            for t in [250.0, 324.9, 326.0, 330.0, 334.0, 336.0, 400.0] {
                let (back, f) = law.state(law.enthalpy(t));
                assert!((back - t).abs() < 1e-9, "{t} -> {back}");
                assert!((0.0..=1.0).contains(&f));
            }
        }
    }

    #[test]
    fn melting_takes_the_latent_heat_and_the_fraction_rises_with_it() {
        let law = paraffin(330.0, 330.0);
        let h_s = law.enthalpy(330.0);
        let (t, f) = law.state(h_s + 0.5e5);
        assert_eq!(t, 330.0);
        assert!((f - 0.25).abs() < 1e-12);
        let (t, f) = law.state(h_s + 2.0e5 + 2500.0);
        assert!((t - 331.0).abs() < 1e-9 && f == 1.0);
        // Over a range, the fraction at mid-range is a half.
        let law = paraffin(325.0, 335.0);
        let (_, f) = law.state(law.enthalpy(330.0));
        assert!((f - 0.5).abs() < 1e-12);
        assert!((law.conductivity_at(0.5) - 0.2).abs() < 1e-12);
    }
}
