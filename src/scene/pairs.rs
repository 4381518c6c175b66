//! Values per pair of phases, by name: `[surface_tension.pairs]` and `[repulsion.pairs]`.

use super::{Scene, SceneError};
use crate::real::real;
use crate::sph::phase_matrix::PhaseMatrix;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A table of dotted keys, `water.oil = 0.03`: a symmetric matrix over the phases, each pair
/// given either way round (or both ways with the same value).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct PhasePairs(pub BTreeMap<String, BTreeMap<String, f64>>);

impl PhasePairs {
    /// No pair given.
    pub fn is_empty(&self) -> bool {
        self.0.values().all(BTreeMap::is_empty)
    }

    /// The largest value given.
    pub fn max(&self) -> Option<f64> {
        self.0
            .values()
            .flat_map(|row| row.values().copied())
            .reduce(f64::max)
    }

    /// The symmetric matrix over the phases `names` (in the scene's phase order, zero
    /// diagonal); a pair not given takes `default`, or is an error without one. Each error
    /// names its key under `key` (`surface_tension.pairs`).
    pub fn matrix(
        &self,
        file: &str,
        key: &str,
        names: &[String],
        default: Option<f64>,
    ) -> Result<PhaseMatrix, SceneError> {
        let invalid =
            |key: String, value: &dyn std::fmt::Display, allowed: String| SceneError::Invalid {
                file: file.to_string(),
                key,
                value: value.to_string(),
                allowed,
            };
        let index = |name: &str, entry: String| {
            names.iter().position(|n| n == name).ok_or_else(|| {
                invalid(
                    entry,
                    &name,
                    format!("no such phase; the scene's phases: {}", names.join(", ")),
                )
            })
        };
        let n = names.len();
        let mut given: Vec<Vec<Option<f64>>> = vec![vec![None; n]; n];
        for (a, row) in &self.0 {
            let ia = index(a, format!("{key}.{a}"))?;
            for (b, &value) in row {
                let entry = format!("{key}.{a}.{b}");
                let ib = index(b, entry.clone())?;
                if ia == ib {
                    return Err(invalid(
                        entry,
                        &value,
                        "a pair needs two different phases".into(),
                    ));
                }
                if !(value.is_finite() && value >= 0.0) {
                    return Err(invalid(
                        entry,
                        &value,
                        "must be a finite number >= 0".into(),
                    ));
                }
                if let Some(other) = given[ia][ib].filter(|&w| w != value) {
                    return Err(invalid(
                        entry,
                        &value,
                        format!(
                            "{key}.{b}.{a} = {other}: the matrix is symmetric, give the pair once \
                             or the same value both ways"
                        ),
                    ));
                }
                given[ia][ib] = Some(value);
                given[ib][ia] = Some(value);
            }
        }
        for a in 0..n {
            for b in a + 1..n {
                if given[a][b].or(default).is_none() {
                    return Err(invalid(
                        format!("{key}.{}.{}", names[a], names[b]),
                        &"missing",
                        "every pair of phases needs its value (0 for a pair that never meets)"
                            .into(),
                    ));
                }
            }
        }
        Ok(PhaseMatrix::from_fn(n, |a, b| {
            if a == b {
                0.0
            } else {
                real(given[a][b].or(default).expect("checked above"))
            }
        }))
    }
}

impl Scene {
    /// σ per pair of phases when surface tension is on: `coefficient` for every pair, or
    /// `[surface_tension.pairs]` with every pair given.
    pub fn sigma_matrix(&self, file: &str) -> Result<Option<PhaseMatrix>, SceneError> {
        let Some(st) = self.surface_tension.as_ref().filter(|s| s.enabled) else {
            return Ok(None);
        };
        let names = self.phase_names();
        let either = |value: &str| SceneError::Invalid {
            file: file.to_string(),
            key: "surface_tension.coefficient".into(),
            value: value.into(),
            allowed: "give either coefficient (σ of every pair of phases) or \
                      [surface_tension.pairs] (σ of each pair)"
                .into(),
        };
        match (st.coefficient, st.pairs.is_empty()) {
            (Some(sigma), true) => Ok(Some(PhasePairs::default().matrix(
                file,
                "surface_tension.pairs",
                &names,
                Some(sigma),
            )?)),
            (None, false) => st
                .pairs
                .matrix(file, "surface_tension.pairs", &names, None)
                .map(Some),
            (Some(sigma), false) => Err(either(&format!("{sigma} with pairs"))),
            (None, true) => Err(either("missing")),
        }
    }

    /// ζ per pair of phases when the repulsion is on: `[repulsion.pairs]`, else `coefficient`.
    pub fn repulsion_matrix(&self, file: &str) -> Result<Option<PhaseMatrix>, SceneError> {
        let Some(r) = self.repulsion.as_ref().filter(|r| r.enabled) else {
            return Ok(None);
        };
        r.pairs
            .matrix(
                file,
                "repulsion.pairs",
                &self.phase_names(),
                Some(r.coefficient),
            )
            .map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pairs(text: &str) -> PhasePairs {
        toml::from_str(text).unwrap()
    }

    fn names() -> Vec<String> {
        ["gas", "oil", "water"].map(String::from).to_vec()
    }

    fn error(p: &PhasePairs, default: Option<f64>) -> String {
        p.matrix("s", "surface_tension.pairs", &names(), default)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn pairs_fill_a_symmetric_matrix() {
        let p = pairs("water.oil = 0.03\nwater.gas = 0.07\ngas.oil = 0.02\noil.water = 0.03");
        let m = p.matrix("s", "k", &names(), None).unwrap();
        assert_eq!(m.get(2, 1), 0.03);
        assert_eq!(m.get(1, 2), 0.03);
        assert_eq!(m.get(0, 2), 0.07);
        assert_eq!(m.get(0, 1), 0.02);
        assert_eq!(m.get(1, 1), 0.0);
        assert_eq!(p.max(), Some(0.07));
        let partial = pairs("water.oil = 0.01");
        let m = partial.matrix("s", "k", &names(), Some(0.05)).unwrap();
        assert_eq!((m.get(1, 2), m.get(0, 2), m.get(0, 1)), (0.01, 0.05, 0.05));
    }

    #[test]
    fn bad_pairs_name_their_key() {
        let e = error(&pairs("water.oil = 0.03\nwater.gas = 0.07"), None);
        assert!(
            e.contains("surface_tension.pairs.gas.oil") && e.contains("missing"),
            "{e}"
        );
        let e = error(&pairs("water.oil = 0.03\noil.water = 0.04"), Some(0.1));
        assert!(
            e.contains("surface_tension.pairs.water.oil") && e.contains("symmetric"),
            "{e}"
        );
        let e = error(&pairs("water.oil = -0.03"), Some(0.1));
        assert!(
            e.contains("surface_tension.pairs.water.oil") && e.contains(">= 0"),
            "{e}"
        );
        let e = error(&pairs("water.sand = 0.03"), Some(0.1));
        assert!(e.contains("surface_tension.pairs.water.sand") && e.contains("no such phase"));
        let e = error(&pairs("water.water = 0.03"), Some(0.1));
        assert!(e.contains("two different phases"), "{e}");
    }
}
