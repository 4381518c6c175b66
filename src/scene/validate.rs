//! Range checks on a parsed scene; every error names the key, the value and what is allowed.

use super::{Scene, SceneError};
use crate::sph::boundary::SideKind;
use crate::sph::physics::openings::{InflowSetPoint, ROLES, Stream, continuous_phase};
use crate::sph::physics::pressure_gradient::BackgroundIn;
use crate::sph::physics::surface_tension::{MAX_PHASES, phase_boundaries};

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn require(
        &self,
        ok: bool,
        key: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> Result<(), SceneError> {
        if ok {
            Ok(())
        } else {
            Err(SceneError::Invalid {
                file: self.file.to_string(),
                key: key.into(),
                value: value.to_string(),
                allowed: allowed.to_string(),
            })
        }
    }

    fn positive(&self, key: &str, v: f64) -> Result<(), SceneError> {
        self.require(
            v.is_finite() && v > 0.0,
            key,
            v,
            "must be a finite number > 0",
        )
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<(), SceneError> {
        self.require(
            v.is_finite() && v >= 0.0,
            key,
            v,
            "must be a finite number >= 0",
        )
    }

    /// Exactly one of the shapes `given` (is each set?) of the table `key`.
    fn one_shape(&self, key: &str, given: &[bool], allowed: &str) -> Result<(), SceneError> {
        let count = given.iter().filter(|&&s| s).count();
        self.require(count == 1, key, format!("{count} shapes"), allowed)
    }

    /// A rectangle whose `max` exceeds its `min`.
    fn rectangle(&self, key: &str, r: &super::Rectangle) -> Result<(), SceneError> {
        self.require(
            r.max[0] > r.min[0] && r.max[1] > r.min[1],
            format!("{key}.max"),
            fmt2(r.max),
            "must exceed rectangle.min",
        )
    }

    fn within(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), SceneError> {
        self.require(
            v.is_finite() && v >= lo && v <= hi,
            key,
            v,
            &format!("must lie in [{lo}, {hi}]"),
        )
    }
}

impl Scene {
    /// The heat module's keys: every phase's properties when it is on, melting ranges.
    fn validate_heat(&self, c: &Checker) -> Result<(), SceneError> {
        let Some(heat) = self.heat_on() else {
            return Ok(());
        };
        c.positive("heat.initial_temperature", heat.initial_temperature)?;
        if let Some(t) = heat.reference_temperature {
            c.positive("heat.reference_temperature", t)?;
        }
        for (side, t) in ["left", "right", "bottom", "top"]
            .iter()
            .zip(heat.side_temperature.as_array())
        {
            if let Some(t) = t {
                c.positive(&format!("heat.side_temperature.{side}"), t)?;
            }
        }
        for (name, p) in &self.phase {
            let key = |k: &str| format!("phase.{name}.{k}");
            for (k, v) in [
                ("conductivity", p.conductivity),
                ("heat_capacity", p.heat_capacity),
            ] {
                c.require(v.is_some(), key(k), "missing", "needed by [heat]")?;
                c.positive(&key(k), v.unwrap_or(0.0))?;
            }
            c.within(&key("thermal_expansion"), p.thermal_expansion, -1.0, 1.0)?;
            if let Some(m) = &p.melting {
                let key = |k: &str| format!("phase.{name}.melting.{k}");
                c.positive(&key("solidus"), m.solidus)?;
                let liquidus = m.liquidus.unwrap_or(m.solidus);
                c.require(
                    liquidus.is_finite() && liquidus >= m.solidus,
                    key("liquidus"),
                    liquidus,
                    "must be >= the solidus",
                )?;
                c.non_negative(&key("latent_heat"), m.latent_heat)?;
                for (k, v) in [
                    ("solid_conductivity", m.solid_conductivity),
                    ("solid_heat_capacity", m.solid_heat_capacity),
                ] {
                    if let Some(v) = v {
                        c.positive(&key(k), v)?;
                    }
                }
            }
        }
        for (k, body) in self.body.iter().enumerate() {
            if let Some(t) = body.temperature {
                c.positive(&format!("body[{k}].temperature"), t)?;
            }
        }
        for (k, wall) in self.wall.iter().enumerate() {
            if let Some(t) = wall.temperature {
                c.positive(&format!("wall[{k}].temperature"), t)?;
            }
        }
        Ok(())
    }
}

fn fmt2(v: [f64; 2]) -> String {
    format!("[{}, {}]", v[0], v[1])
}

impl Scene {
    /// Checks every value against its allowed range.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        let c = Checker { file };
        let d = &self.domain;
        for axis in 0..2 {
            c.require(
                d.max[axis].is_finite() && d.min[axis].is_finite() && d.max[axis] > d.min[axis],
                "domain.max",
                fmt2(d.max),
                &format!("must exceed domain.min = {} on both axes", fmt2(d.min)),
            )?;
        }
        let b = &self.boundary;
        for (a, b_, name) in [
            (b.left, b.right, "boundary.left/right"),
            (b.bottom, b.top, "boundary.bottom/top"),
        ] {
            c.require(
                (a == SideKind::Periodic) == (b_ == SideKind::Periodic),
                name,
                format!("{a:?}/{b_:?}"),
                "periodic sides come in pairs: both periodic or neither",
            )?;
        }

        c.require(
            !self.phase.is_empty(),
            "phase",
            "{}",
            "at least one [phase.NAME] table",
        )?;
        c.require(
            self.phase.len() <= 16,
            "phase",
            self.phase.len(),
            "at most 16 phases",
        )?;
        for (name, p) in &self.phase {
            c.positive(&format!("phase.{name}.density"), p.density)?;
            c.non_negative(&format!("phase.{name}.viscosity"), p.viscosity)?;
            c.within(
                &format!("phase.{name}.eos_exponent"),
                p.eos_exponent,
                1.0,
                10.0,
            )?;
            if let Some(s) = p.sound_speed {
                c.positive(&format!("phase.{name}.sound_speed"), s)?;
            }
        }

        c.require(!self.body.is_empty(), "body", "[]", "at least one [[body]]")?;
        let names: Vec<&str> = self.phase.keys().map(String::as_str).collect();
        if let Some(bodies) = &self.bodies {
            c.require(
                !bodies.phases.is_empty(),
                "bodies.phases",
                "[]",
                "at least one phase (leave [bodies] out for the default)",
            )?;
            for (k, name) in bodies.phases.iter().enumerate() {
                c.require(
                    self.phase.contains_key(name) && !bodies.phases[..k].contains(name),
                    format!("bodies.phases.{k}"),
                    format!("\"{name}\""),
                    &format!("must name a phase, once: one of {names:?}"),
                )?;
            }
        }
        if let Some(sep) = &self.separator {
            let roles = sep.phases.as_array();
            c.require(
                roles.iter().any(Option::is_some),
                "separator.phases",
                "{}",
                "at least one of oil, water, gas",
            )?;
            for (role, phase) in ROLES.iter().zip(roles) {
                if let Some(phase) = phase {
                    c.require(
                        self.phase.contains_key(phase),
                        format!("separator.phases.{role}"),
                        format!("\"{phase}\""),
                        &format!("must name a phase: one of {names:?}"),
                    )?;
                }
            }
            if let Some([x0, x1]) = sep.section {
                let (lo, hi) = (self.domain.min[0], self.domain.max[0]);
                c.require(
                    x0.is_finite() && x1.is_finite() && lo <= x0 && x0 < x1 && x1 <= hi,
                    "separator.section",
                    format!("[{x0}, {x1}]"),
                    &format!("must be [x0, x1] with {lo} <= x0 < x1 <= {hi} (the domain's x)"),
                )?;
            }
            let outlets: Vec<&str> = self.outlet.keys().map(String::as_str).collect();
            for (key, name) in [
                ("oil_outlet", &sep.oil_outlet),
                ("water_outlet", &sep.water_outlet),
            ] {
                if let Some(name) = name {
                    c.require(
                        self.outlet.contains_key(name),
                        format!("separator.{key}"),
                        format!("\"{name}\""),
                        &format!("must name an outlet: one of {outlets:?}"),
                    )?;
                }
            }
        }
        for (k, body) in self.body.iter().enumerate() {
            c.require(
                self.phase.contains_key(&body.phase),
                format!("body.{k}.phase"),
                format!("\"{}\"", body.phase),
                &format!("must name a phase: one of {names:?}"),
            )?;
            let shapes = [
                body.rectangle.is_some(),
                body.square.is_some(),
                body.circle.is_some(),
                body.ellipse.is_some(),
                body.polygon.is_some(),
                body.droplets.is_some(),
            ];
            c.one_shape(
                &format!("body.{k}"),
                &shapes,
                "exactly one of rectangle, square, circle, ellipse, polygon, droplets",
            )?;
            c.require(
                body.velocity.iter().all(|x| x.is_finite()),
                format!("body.{k}.velocity"),
                fmt2(body.velocity),
                "must be finite",
            )?;
            if let Some(e) = &body.ellipse {
                for (axis, a) in ["a", "b"].iter().zip(e.semi_axes) {
                    c.positive(&format!("body.{k}.ellipse.semi_axes ({axis})"), a)?;
                }
                c.require(
                    e.angle.is_finite(),
                    format!("body.{k}.ellipse.angle"),
                    e.angle,
                    "must be finite (degrees)",
                )?;
            }
            if let Some(poly) = &body.polygon {
                c.require(
                    poly.len() >= 3
                        && poly.iter().flatten().all(|x| x.is_finite())
                        && super::polygon_twice_area(poly) != 0.0,
                    format!("body.{k}.polygon"),
                    format!("{} points", poly.len()),
                    "at least 3 finite points enclosing an area",
                )?;
            }
            if let Some(d) = &body.droplets {
                let key = format!("body.{k}.droplets");
                c.rectangle(&format!("{key}.region"), &d.region)?;
                c.positive(&format!("{key}.mean_diameter"), d.mean_diameter)?;
                c.within(&format!("{key}.spread"), d.spread, 0.0, 1.0)?;
                c.require(
                    d.volume_fraction > 0.0 && d.volume_fraction <= 0.6,
                    format!("{key}.volume_fraction"),
                    d.volume_fraction,
                    "must lie in (0, 0.6] (random placement jams near 0.55)",
                )?;
                c.non_negative(&format!("{key}.min_gap"), d.min_gap)?;
            }
            if let Some(r) = &body.rectangle {
                c.rectangle(&format!("body.{k}.rectangle"), r)?;
            }
            if let Some(s) = &body.square {
                c.positive(&format!("body.{k}.square.side"), s.side)?;
            }
            if let Some(s) = &body.circle {
                c.positive(&format!("body.{k}.circle.radius"), s.radius)?;
            }
        }

        for (k, wall) in self.wall.iter().enumerate() {
            if let Some(name) = &wall.name {
                let valid = !name.is_empty()
                    && name
                        .chars()
                        .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
                c.require(
                    valid,
                    format!("wall.{k}.name"),
                    format!("\"{name}\""),
                    "letters, digits, '_' and '-', not empty",
                )?;
                c.require(
                    self.wall[..k].iter().all(|w| w.name.as_ref() != Some(name)),
                    format!("wall.{k}.name"),
                    format!("\"{name}\""),
                    "must be unique among the walls",
                )?;
            }
            if let Some(phase) = &wall.phase {
                c.require(
                    self.phase.contains_key(phase),
                    format!("wall.{k}.phase"),
                    format!("\"{phase}\""),
                    &format!("must name a phase: one of {names:?}"),
                )?;
            }
            let shapes = [wall.rectangle.is_some(), wall.polygon.is_some()];
            c.one_shape(
                &format!("wall.{k}"),
                &shapes,
                "exactly one of rectangle, polygon",
            )?;
            if let Some(r) = &wall.rectangle {
                c.rectangle(&format!("wall.{k}.rectangle"), r)?;
            }
            if let Some(poly) = &wall.polygon {
                c.require(
                    poly.len() >= 3 && poly.iter().flatten().all(|x| x.is_finite()),
                    format!("wall.{k}.polygon"),
                    format!("{} points", poly.len()),
                    "at least 3 finite points",
                )?;
            }
            c.require(
                wall.velocity.iter().all(|x| x.is_finite()),
                format!("wall.{k}.velocity"),
                fmt2(wall.velocity),
                "must be finite",
            )?;
        }

        let ch = &self.characteristic;
        c.non_negative("characteristic.velocity", ch.velocity)?;
        c.non_negative("characteristic.length", ch.length)?;
        c.non_negative("characteristic.radius", ch.radius)?;
        let e = &self.eos;
        c.non_negative("eos.background_alpha", e.background_alpha)?;
        if let Some(pb) = e.background_pressure {
            c.require(
                pb.is_finite(),
                "eos.background_pressure",
                pb,
                "must be finite",
            )?;
        }
        if let Some(s) = e.sound_speed {
            c.positive("eos.sound_speed", s)?;
        }
        if let Some(g) = self.gravity_vector() {
            c.require(
                g.iter().all(|x| x.is_finite()),
                "gravity.acceleration",
                fmt2(g),
                "must be finite",
            )?;
            if e.sound_speed.is_none() {
                c.positive(
                    "characteristic.length (needed by the sound-speed rule with gravity)",
                    ch.length,
                )?;
            }
        }
        if let Some(st) = self.surface_tension.as_ref().filter(|s| s.enabled) {
            if let Some(sigma) = st.coefficient {
                c.positive("surface_tension.coefficient", sigma)?;
            }
            let phases = self.phase.len();
            c.require(
                (2..=MAX_PHASES).contains(&phases),
                "surface_tension.model",
                "\"csf\"",
                &format!("CSF takes 2 to {MAX_PHASES} phases; the scene has {phases}"),
            )?;
            let matrix = self.sigma_matrix(file)?.expect("surface tension is on");
            c.require(
                phase_boundaries(&matrix).is_some(),
                "surface_tension.pairs",
                "the given tensions",
                "with four or more phases the tensions must split as σ_ab = σ_a + σ_b, the \
                 per-phase form the method uses (three phases always do)",
            )?;
            c.require(
                st.coefficient.or(st.pairs.max()).is_some_and(|s| s > 0.0),
                "surface_tension.pairs",
                "all 0",
                "at least one pair of phases needs σ > 0",
            )?;
        }
        if self.surface_tension_coefficient().is_some()
            && (e.sound_speed.is_none() || e.background_pressure.is_none())
        {
            c.positive(
                "characteristic.radius (needed by Eq 7 and Eq 9 with surface tension)",
                ch.radius,
            )?;
        }
        let repulsion_on = self.repulsion.as_ref().is_some_and(|r| r.enabled);
        c.require(
            repulsion_on || e.background_in != Some(BackgroundIn::RepulsionOnly),
            "eos.background_in",
            "\"repulsion_only\"",
            "needs [repulsion] on (without it the background pressure acts on nothing)",
        )?;
        if let Some(r) = self.repulsion.as_ref().filter(|r| r.enabled) {
            c.within("repulsion.coefficient", r.coefficient, 0.0, 1.0)?;
            if let Some(range) = r.range {
                c.positive("repulsion.range", range)?;
            }
            self.repulsion_matrix(file)?;
            for (a, row) in &r.pairs.0 {
                for (b, &zeta) in row {
                    c.within(&format!("repulsion.pairs.{a}.{b}"), zeta, 0.0, 1.0)?;
                }
            }
        }
        if let Some(s) = self.shifting.as_ref().filter(|s| s.enabled) {
            c.within("shifting.coefficient", s.coefficient, 0.0, 1.0)?;
            c.positive("characteristic.velocity (needed by shifting)", ch.velocity)?;
        }
        let no_sound = e.sound_speed.is_none()
            && ch.velocity == 0.0
            && self.gravity_vector().is_none()
            && self.surface_tension_coefficient().is_none()
            && self.phase.values().all(|p| p.sound_speed.is_none());
        c.require(
            !no_sound,
            "eos.sound_speed",
            "unset",
            "set it, or characteristic.velocity, gravity or surface tension so Eq 7 can derive it",
        )?;

        let n = &self.numerics;
        c.positive("numerics.dx", n.dx)?;
        c.within("numerics.h_over_dx", n.h_over_dx, 0.5, 4.0)?;
        for (key, cfl) in [
            ("numerics.cfl", n.cfl),
            ("numerics.substep_cfl", n.substep_cfl),
        ] {
            c.require(
                cfl.is_finite() && cfl > 0.0 && cfl <= 2.0,
                key,
                cfl,
                "must lie in (0, 2]",
            )?;
        }
        c.positive("numerics.end_time", n.end_time)?;
        c.positive("numerics.output_interval", n.output_interval)?;
        c.within("numerics.jitter", n.jitter, 0.0, 0.49)?;
        c.require(
            n.max_density_error > 0.0 && n.max_density_error < 1.0,
            "numerics.max_density_error",
            n.max_density_error,
            "must lie in (0, 1)",
        )?;
        let size = [d.max[0] - d.min[0], d.max[1] - d.min[1]];
        let cells = size[0].min(size[1]) / n.dx;
        c.require(
            cells >= 4.0 && cells * size[0].max(size[1]) / size[0].min(size[1]) <= 1e5,
            "numerics.dx",
            n.dx,
            "the domain must be 4 to 100000 particles across",
        )?;
        self.validate_heat(&c)?;
        for (name, h) in &self.heater {
            let key = |k: &str| format!("heater.{name}.{k}");
            c.require(
                self.heat_on().is_some(),
                format!("heater.{name}"),
                "a zone",
                "needs [heat]: without the thermal module no heater acts on anything",
            )?;
            let regions = [h.side.is_some(), h.walls.is_some(), h.wall.is_some()];
            c.require(
                regions.iter().filter(|&&r| r).count() == 1,
                format!("heater.{name}"),
                "side, walls, wall",
                "exactly one of side = \"bottom\" (a box side), walls = { min, max } \
                 (the [[wall]] particles inside) or wall = \"NAME\" (a named [[wall]])",
            )?;
            if let Some(wall) = &h.wall {
                c.require(
                    self.wall.iter().any(|w| w.name.as_ref() == Some(wall)),
                    key("wall"),
                    format!("\"{wall}\""),
                    &format!("must name a [[wall]]: one of {:?}", self.wall_names()),
                )?;
            }
            if let Some(side) = h.side {
                let kind = [b.left, b.right, b.bottom, b.top][side.index()];
                c.require(
                    kind != SideKind::Periodic,
                    key("side"),
                    format!("{side:?}"),
                    "must be a wall side, not a periodic one",
                )?;
            }
            if let Some(r) = h.range {
                c.require(
                    h.side.is_some() && r[1] > r[0],
                    key("range"),
                    fmt2(r),
                    "[from, to] with to > from, on a zone with a side",
                )?;
            }
            if let Some(r) = &h.walls {
                c.rectangle(&key("walls"), r)?;
            }
            c.positive(&key("max_temperature"), h.max_temperature)?;
            c.within(
                &key("min_temperature"),
                h.min_temperature,
                0.0,
                h.max_temperature,
            )?;
            c.within(
                &key("temperature"),
                h.temperature,
                h.min_temperature,
                h.max_temperature,
            )?;
            c.require(
                h.max_ramp_rate > 0.0,
                key("max_ramp_rate"),
                h.max_ramp_rate,
                "must be > 0 (inf allows any ramp)",
            )?;
        }
        self.validate_openings(&c)
    }

    /// Inlets and outlets: on a wall side, inside it, apart from each other; an inlet's
    /// roles name phases of the scene, its fractions sum to 1 over them and its droplets
    /// span a few particles; an outlet is a pressure or a valve.
    fn validate_openings(&self, c: &Checker) -> Result<(), SceneError> {
        // Zones that meet (on one side or at a corner) are refused when the scene is built,
        // where the zone depth is known.
        let b = &self.boundary;
        // An opening's range lies on its line; a box side's must be a wall side.
        let opening = |key: &dyn Fn(&str) -> String,
                       side: super::Side,
                       line: OpeningLine,
                       range: Option<[f64; 2]>,
                       on: &str| {
            if line.behind.is_infinite() {
                let side_kind = [b.left, b.right, b.bottom, b.top][side.index()];
                c.require(
                    side_kind != SideKind::Periodic,
                    key("side"),
                    format!("{side:?}"),
                    "must be a wall side, not a periodic one",
                )?;
            }
            let (along, r) = (line.along, range.unwrap_or(line.along));
            c.require(
                r[1] > r[0] && r[0] >= along[0] && r[1] <= along[1],
                key("range"),
                fmt2(r),
                &format!(
                    "must be [from, to] with from < to inside {on}, {}",
                    fmt2(along)
                ),
            )
        };
        for (name, inlet) in &self.inlet {
            let key = |k: &str| format!("inlet.{name}.{k}");
            let line = self.side_line(inlet.side);
            opening(&key, inlet.side, line, inlet.range, "the side")?;
        }
        for (name, outlet) in &self.outlet {
            let key = |k: &str| format!("outlet.{name}.{k}");
            let Some(line) = self.outlet_line(outlet) else {
                let walls: Vec<&str> = self
                    .wall
                    .iter()
                    .filter(|w| w.rectangle.is_some())
                    .filter_map(|w| w.name.as_deref())
                    .collect();
                return c.require(
                    false,
                    key("wall"),
                    outlet.wall.as_deref().unwrap_or_default(),
                    &format!("must name a [[wall]] rectangle: one of {walls:?}"),
                );
            };
            let on = match outlet.wall {
                Some(_) => format!("the wall's {:?} face", outlet.side),
                None => "the side".to_string(),
            };
            opening(&key, outlet.side, line, outlet.range, &on)?;
        }
        let dx = self.numerics.dx;
        for (name, inlet) in &self.inlet {
            let key = |k: &str| format!("inlet.{name}.{k}");
            c.positive(&key("max_velocity"), inlet.max_velocity)?;
            c.within(&key("velocity"), inlet.velocity, 0.0, inlet.max_velocity)?;
            c.non_negative(&key("start_ramp"), inlet.start_ramp)?;
            let roles = self.inflow_roles(inlet);
            for (role, phase) in ROLES.iter().zip(&roles) {
                if let Some(phase) = phase {
                    c.require(
                        self.phase.contains_key(*phase),
                        key(&format!("phases.{role}")),
                        phase,
                        &format!("must be a phase of the scene: {:?}", self.phase_names()),
                    )?;
                }
            }
            c.require(
                roles.iter().any(Option::is_some),
                key("phases"),
                "{}",
                "must name the phase of at least one of oil, water, gas",
            )?;
            let fractions = self.inflow_fractions(inlet);
            for ((role, f), phase) in ROLES.iter().zip(fractions).zip(&roles) {
                let fkey = key(&format!("fractions.{role}"));
                c.within(&fkey, f, 0.0, 1.0)?;
                c.require(
                    f == 0.0 || phase.is_some(),
                    fkey,
                    f,
                    "must be 0: the inlet names no phase for this role",
                )?;
            }
            let sum: f64 = fractions.iter().sum();
            c.require(
                (sum - 1.0).abs() <= 1e-6,
                key("fractions"),
                sum,
                "must sum to 1 (within 1e-6)",
            )?;
            let largest = fractions.iter().copied().fold(0.0, f64::max);
            let dispersed = fractions.iter().filter(|&&f| f > 0.0).count() > 1 || largest < 1.0;
            if dispersed {
                let span = self.span(inlet.side, inlet.range);
                let length = span[1] - span[0];
                c.require(
                    1.0 - largest <= MAX_DISPERSED_FRACTION,
                    key("fractions"),
                    1.0 - largest,
                    &format!(
                        "the dispersed roles (all but the largest) must sum to at most \
                         {MAX_DISPERSED_FRACTION}: droplets a Δx apart pack no denser"
                    ),
                )?;
                c.require(
                    inlet.droplet_diameter < length,
                    key("droplet_diameter"),
                    inlet.droplet_diameter,
                    &format!("must be smaller than the inlet ({length} m)"),
                )?;
                c.require(
                    inlet.droplet_diameter >= MIN_DROPLET_CELLS * dx,
                    key("droplet_diameter"),
                    inlet.droplet_diameter,
                    &format!(
                        "must be at least {MIN_DROPLET_CELLS} particle spacings ({} m) for a \
                         dispersed inflow",
                        MIN_DROPLET_CELLS * dx
                    ),
                )?;
                let set_point = InflowSetPoint {
                    velocity: inlet.velocity,
                    fractions,
                    droplet_diameter: inlet.droplet_diameter,
                };
                if let Some(why) = self.inflow_shortfall(name, &set_point) {
                    c.require(false, key("fractions"), format!("{fractions:?}"), &why)?;
                }
            }
        }
        for (name, outlet) in &self.outlet {
            let key = |k: &str| format!("outlet.{name}.{k}");
            c.require(
                outlet.pressure.is_some() != outlet.max_flow_rate.is_some(),
                format!("outlet.{name}"),
                "pressure and max_flow_rate",
                "exactly one of pressure = P (a pressure outlet) or max_flow_rate = Q (a valve)",
            )?;
            if let Some(p) = outlet.pressure {
                c.require(p.is_finite(), key("pressure"), p, "must be finite")?;
            }
            if let Some(q) = outlet.max_flow_rate {
                c.positive(&key("max_flow_rate"), q)?;
            }
            c.within(&key("opening"), outlet.opening, 0.0, 1.0)?;
            c.non_negative(&key("start_ramp"), outlet.start_ramp)?;
            c.require(
                outlet.start_ramp == 0.0 || outlet.max_flow_rate.is_some(),
                key("start_ramp"),
                outlet.start_ramp,
                "only a valve (max_flow_rate) opens over a ramp; a pressure outlet holds its \
                 pressure from the start",
            )?;
        }
        Ok(())
    }

    /// `[from, to]` of the domain along `side`.
    pub fn along(&self, side: super::Side) -> [f64; 2] {
        let (lo, hi) = (self.domain.min, self.domain.max);
        match side {
            super::Side::Left | super::Side::Right => [lo[1], hi[1]],
            super::Side::Bottom | super::Side::Top => [lo[0], hi[0]],
        }
    }

    /// `[from, to]` of an opening on `side`: its `range`, or the whole side.
    pub fn span(&self, side: super::Side, range: Option<[f64; 2]>) -> [f64; 2] {
        range.unwrap_or(self.along(side))
    }

    /// The line of a box side.
    pub fn side_line(&self, side: super::Side) -> OpeningLine {
        let (lo, hi) = (self.domain.min, self.domain.max);
        OpeningLine {
            faces: side,
            line: [lo[0], hi[0], lo[1], hi[1]][side.index()],
            along: self.along(side),
            behind: f64::INFINITY,
        }
    }

    /// The line an outlet opens: `side` of the box, or with `wall`, that face of the named
    /// wall's rectangle (`None` where no such rectangle wall exists).
    pub fn outlet_line(&self, outlet: &super::OutletSpec) -> Option<OpeningLine> {
        use super::Side;
        let Some(name) = &outlet.wall else {
            return Some(self.side_line(outlet.side));
        };
        let wall = self.wall.iter().find(|w| w.name.as_ref() == Some(name))?;
        let r = wall.rectangle.as_ref()?;
        let (width, height) = (r.max[0] - r.min[0], r.max[1] - r.min[1]);
        // The fluid lies beyond the face: a wall's top face opens as the box's bottom side.
        let (faces, line, along, behind) = match outlet.side {
            Side::Left => (Side::Right, r.min[0], [r.min[1], r.max[1]], width),
            Side::Right => (Side::Left, r.max[0], [r.min[1], r.max[1]], width),
            Side::Bottom => (Side::Top, r.min[1], [r.min[0], r.max[0]], height),
            Side::Top => (Side::Bottom, r.max[1], [r.min[0], r.max[0]], height),
        };
        Some(OpeningLine {
            faces,
            line,
            along,
            behind,
        })
    }

    /// The scene phase of each of `[oil, water, gas]` at an inlet (default: the densest
    /// phase is water).
    pub fn inflow_roles<'a>(&'a self, inlet: &'a super::InletSpec) -> [Option<&'a str>; 3] {
        match &inlet.phases {
            Some(roles) => roles.as_array(),
            None => {
                let densest = self
                    .phase
                    .iter()
                    .max_by(|a, b| a.1.density.total_cmp(&b.1.density))
                    .map(|(name, _)| name.as_str());
                [None, densest, None]
            }
        }
    }

    /// An inlet's fractions at the start (default: all of the water role, else of its
    /// first role).
    pub fn inflow_fractions(&self, inlet: &super::InletSpec) -> [f64; 3] {
        if let Some(f) = inlet.fractions {
            return f.as_array();
        }
        let roles = self.inflow_roles(inlet);
        let role = if roles[1].is_some() {
            1
        } else {
            roles.iter().position(Option::is_some).unwrap_or(1)
        };
        let mut f = [0.0; 3];
        f[role] = 1.0;
        f
    }

    /// Why inlet `name` cannot deliver `set_point`: its droplets, laid out as the run will
    /// lay them out, fall more than a tenth short of a dispersed role's fraction (they do
    /// not fit a Δx apart). `None` when they fit, or for an unknown inlet.
    pub fn inflow_shortfall(&self, name: &str, set_point: &InflowSetPoint) -> Option<String> {
        let (index, (_, inlet)) = self
            .inlet
            .iter()
            .enumerate()
            .find(|(_, (n, _))| *n == name)?;
        let present = self.inflow_roles(inlet);
        let roles: [Option<u8>; 3] = std::array::from_fn(|r| present[r].map(|_| r as u8));
        let span = self.span(inlet.side, inlet.range);
        let stream = Stream {
            span: (span[0], span[1]),
            dx: self.numerics.dx,
            seed: inlet.seed,
            index,
            roles,
            continuous: continuous_phase(&roles, set_point),
        };
        let delivered = stream.delivered_fractions(set_point);
        let short = (0..3).any(|r| {
            roles[r] != Some(stream.continuous) && delivered[r] < 0.9 * set_point.fractions[r]
        });
        short.then(|| {
            let list = |f: &[f64; 3]| {
                ROLES
                    .iter()
                    .zip(f)
                    .map(|(role, f)| format!("{role} {f:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            format!(
                "droplets of {} m a Δx apart in a {:.4} m inlet deliver only {} of {}: \
                 lower the dispersed fractions or the droplet diameter",
                set_point.droplet_diameter,
                span[1] - span[0],
                list(&delivered),
                list(&set_point.fractions),
            )
        })
    }
}

/// Inflow droplets span at least this many particle spacings.
pub const MIN_DROPLET_CELLS: f64 = 3.0;

/// The largest share of an inflow its dispersed droplets may take.
pub const MAX_DISPERSED_FRACTION: f64 = 0.4;

/// Where an outlet opens: a line with the fluid on one side of it.
#[derive(Clone, Copy, Debug)]
pub struct OpeningLine {
    /// The box side it opens as: the fluid lies inward of that side.
    pub faces: super::Side,
    /// Its coordinate across (x for left and right, y for bottom and top), in m.
    pub line: f64,
    /// `[from, to]` of the whole line.
    pub along: [f64; 2],
    /// How far the opening reaches behind the line: without bound at a box side, the
    /// wall's thickness at a wall face.
    pub behind: f64,
}
