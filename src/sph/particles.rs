//! Particle storage as structure of arrays, fluid particles first, then this step's ghosts.

use crate::export::{ExportColumn, ExportValues};
use crate::real::{Real, Vec2};
use crate::sph::fields::GhostMap;
use crate::sph::fields::{
    ColumnData, ColumnMut, ColumnRef, FieldSet, FieldSpec, FieldType, GhostRule, ParticleKind,
    Role, refresh_ghosts,
};

/// Per-phase constants the passes look up by a particle's phase index.
#[derive(Clone, Debug)]
pub struct PhaseProps {
    /// Name from the scene (for messages and outputs).
    pub name: String,
    /// Rest density ρ0.
    pub rest_density: Real,
    /// Dynamic viscosity μ.
    pub viscosity: Real,
    /// EOS exponent γ.
    pub gamma: Real,
    /// Artificial sound speed c0.
    pub sound_speed: Real,
    /// Mass of a particle of this phase: its rest density over the kernel's lattice number
    /// density (about `ρ0 Δx²`).
    pub mass: Real,
}

/// The particle state, in three runs of indices: `0..n_fluid` the fluid particles (they
/// move; reordered by cell), `n_fluid..n_real()` the fixed wall particles, and
/// `n_real()..len()` the ghosts (mirror or periodic images) rebuilt every step. Real
/// particles (fluid and walls) own a stable `id` and are what checkpoints hold. The base columns are fields here; a module's own
/// columns are in [`Particles::extra`]. Every column is described once, in [`Self::columns`]
/// and the module's [`FieldSpec`]s.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Number of fluid particles (the first ones).
    pub n_fluid: usize,
    /// Number of wall particles (after the fluid ones).
    pub n_wall: usize,
    /// The id the next inserted particle gets: ids are never reused.
    pub next_id: u32,
    /// Stable particle IDs (real particles only): they survive reordering, insertion and
    /// removal.
    pub id: Vec<u32>,
    /// What each particle is.
    pub kind: Vec<ParticleKind>,
    /// Phase index into the phase table.
    pub phase: Vec<u8>,
    /// Mass `m_i` (set from the phase when a particle is made; it may change later).
    pub mass: Vec<Real>,
    /// Position.
    pub pos: Vec<Vec2>,
    /// Velocity.
    pub vel: Vec<Vec2>,
    /// Number density `σ_i = Σ_j W_ij` (volume is `1/σ_i`, density `m_i σ_i`).
    pub number_density: Vec<Real>,
    /// Pressure from the EOS.
    pub pressure: Vec<Real>,
    /// The columns the scene's modules added.
    pub extra: FieldSet,
}

/// The descriptions of the base columns, in the order [`Particles::columns`] gives them.
pub const BASE_FIELDS: [FieldSpec; 8] = [
    FieldSpec {
        name: "kind",
        ty: FieldType::Kind,
        role: Role::State,
        ghosts: GhostRule::Copy,
        export: &[],
    },
    FieldSpec {
        name: "phase",
        ty: FieldType::U8,
        role: Role::State,
        ghosts: GhostRule::Copy,
        export: &["phase"],
    },
    FieldSpec {
        name: "id",
        ty: FieldType::U32,
        role: Role::State,
        ghosts: GhostRule::None,
        export: &["id"],
    },
    FieldSpec {
        name: "mass",
        ty: FieldType::Real,
        role: Role::State,
        ghosts: GhostRule::Copy,
        export: &[],
    },
    FieldSpec {
        name: "position",
        ty: FieldType::Vec2,
        role: Role::State,
        ghosts: GhostRule::Position,
        export: &["x", "y"],
    },
    FieldSpec {
        name: "velocity",
        ty: FieldType::Vec2,
        role: Role::State,
        ghosts: GhostRule::Velocity,
        export: &["vx", "vy"],
    },
    FieldSpec {
        name: "number_density",
        ty: FieldType::Real,
        role: Role::Scratch,
        ghosts: GhostRule::Copy,
        export: &[],
    },
    FieldSpec {
        name: "pressure",
        ty: FieldType::Real,
        role: Role::Scratch,
        ghosts: GhostRule::Copy,
        export: &["pressure"],
    },
];

/// The base columns, in [`BASE_FIELDS`] order, borrowed as `$view` (`ColumnRef` or
/// `ColumnMut`): the one place that ties a description to its storage.
macro_rules! base_columns {
    ($p:expr, $view:ident $(, $mut_:tt)?) => {
        [
            $view::Kind(& $($mut_)? $p.kind),
            $view::U8(& $($mut_)? $p.phase),
            $view::U32(& $($mut_)? $p.id),
            $view::Real(& $($mut_)? $p.mass),
            $view::Vec2(& $($mut_)? $p.pos),
            $view::Vec2(& $($mut_)? $p.vel),
            $view::Real(& $($mut_)? $p.number_density),
            $view::Real(& $($mut_)? $p.pressure),
        ]
    };
}

impl Particles {
    /// Fluid particles at the given positions and phases, at rest, of mass
    /// `phase_mass[phase]`, with ids `0..n`.
    pub fn new(pos: Vec<Vec2>, phase: Vec<u8>, phase_mass: &[Real]) -> Self {
        let n = pos.len();
        assert_eq!(n, phase.len());
        Particles {
            n_fluid: n,
            n_wall: 0,
            next_id: n as u32,
            id: (0..n as u32).collect(),
            kind: vec![ParticleKind::Fluid; n],
            mass: phase.iter().map(|&ph| phase_mass[ph as usize]).collect(),
            phase,
            vel: vec![Vec2::ZERO; n],
            number_density: vec![0.0; n],
            pressure: vec![0.0; n],
            pos,
            extra: FieldSet::default(),
        }
    }

    /// Fluid and wall particles: the index where the ghosts start.
    #[inline]
    pub fn n_real(&self) -> usize {
        self.n_fluid + self.n_wall
    }

    /// Appends fixed wall particles after the fluid ones (before any ghost exists), at rest,
    /// each with a fresh id.
    pub fn add_walls(&mut self, pos: &[Vec2], phase: u8, mass: Real) {
        self.add_fixed(ParticleKind::Wall, pos, phase, mass);
    }

    /// Appends fixed particles of `kind` (walls, or solids after every wall) at the end of
    /// the real ones, at rest, each with a fresh id.
    pub fn add_fixed(&mut self, kind: ParticleKind, pos: &[Vec2], phase: u8, mass: Real) {
        assert_eq!(
            self.len(),
            self.n_real(),
            "fixed particles added with ghosts present"
        );
        assert!(
            !kind.participation().moves,
            "a {} particle moves",
            kind.name()
        );
        let new: Vec<NewParticle> = pos
            .iter()
            .map(|&pos| NewParticle {
                kind,
                phase,
                mass,
                pos,
                vel: Vec2::ZERO,
            })
            .collect();
        let at = self.n_real();
        self.insert_at(at, &new);
        self.n_wall += new.len();
    }

    /// Turns the fixed particles at the ascending indices `melted` (all solids) into fluid
    /// particles at rest, after the last fluid one; ids, mass and every module column go with
    /// them, and the other fixed particles keep their order. Ghosts must have been cleared.
    pub fn melt(&mut self, melted: &[usize]) {
        assert_eq!(self.len(), self.n_real(), "melt with ghosts present");
        debug_assert!(melted.windows(2).all(|w| w[0] < w[1]));
        assert!(
            melted
                .iter()
                .all(|&i| i >= self.n_fluid && self.kind[i] == ParticleKind::Solid),
            "only solid particles melt"
        );
        let is_melted: std::collections::HashSet<usize> = melted.iter().copied().collect();
        let fixed = self.n_fluid..self.n_real();
        let order: Vec<u32> = (0..self.n_fluid)
            .chain(melted.iter().copied())
            .chain(fixed.filter(|i| !is_melted.contains(i)))
            .map(|i| i as u32)
            .collect();
        for (_, mut column) in self.columns_mut() {
            column.permute(&order);
        }
        for i in self.n_fluid..self.n_fluid + melted.len() {
            self.kind[i] = ParticleKind::Fluid;
            self.vel[i] = Vec2::ZERO; // a wall's velocity is the one the fluid sees
        }
        self.n_fluid += melted.len();
        self.n_wall -= melted.len();
    }

    /// Total count, ghosts included.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles at all.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Density `ρ_i = m_i σ_i`.
    #[inline]
    pub fn density(&self, i: usize) -> Real {
        self.mass[i] * self.number_density[i]
    }

    /// Every column with its description: the base ones, then the modules'.
    pub fn columns(&self) -> impl Iterator<Item = (&FieldSpec, ColumnRef<'_>)> {
        BASE_FIELDS
            .iter()
            .zip(base_columns!(self, ColumnRef))
            .chain(
                self.extra
                    .columns()
                    .iter()
                    .map(|c| (&c.spec, c.data.as_ref())),
            )
    }

    /// Every column with its description, for change.
    pub fn columns_mut(&mut self) -> impl Iterator<Item = (&FieldSpec, ColumnMut<'_>)> {
        BASE_FIELDS
            .iter()
            .zip(base_columns!(self, ColumnMut, mut))
            .chain(self.extra.columns_mut())
    }

    /// Drops all ghosts, keeping capacity for the next step's.
    pub fn clear_ghosts(&mut self) {
        let n = self.n_real();
        for (_, mut column) in self.columns_mut() {
            column.truncate(n);
        }
    }

    /// Replaces the ghosts with one per map, each column by its ghost rule.
    pub fn make_ghosts(&mut self, maps: &[GhostMap]) {
        self.clear_ghosts();
        for (spec, mut column) in self.columns_mut() {
            if spec.ghosts != GhostRule::None {
                column.append_ghosts(maps, spec.ghosts);
            }
        }
    }

    /// Sets every ghost's values from its source by the same maps, as [`Self::make_ghosts`]
    /// would, in place: for lists kept from an earlier step.
    pub fn refresh_ghosts(&mut self, maps: &[GhostMap]) {
        let n = self.n_real();
        debug_assert_eq!(self.len(), n + maps.len(), "the ghosts of these maps");
        for (spec, mut column) in self.columns_mut() {
            if spec.ghosts != GhostRule::None {
                column.refresh_ghosts(n, maps, spec.ghosts);
            }
        }
    }

    /// Moves the ghosts with their sources (positions and velocities).
    pub fn refresh_ghost_kinematics(&mut self, maps: &[GhostMap]) {
        let n = self.n_real();
        refresh_ghosts(&mut self.pos, n, maps, GhostRule::Position);
        refresh_ghosts(&mut self.vel, n, maps, GhostRule::Velocity);
    }

    /// Copies the EOS state (number density, pressure) from sources to ghosts. With a
    /// `hydrostatic` body acceleration, a ghost beyond a side also gets the head between it
    /// and its source, `ρ_s g · (x_ghost − x_s)` along the axes it stands beyond the side
    /// (not a periodic shift): a copied pressure is a zero gradient at the wall, so the rows
    /// next to it miss half a row's support (at the top they are pulled off the wall;
    /// measured in a still tank, docs/validation.md).
    pub fn refresh_ghost_eos(&mut self, maps: &[GhostMap], hydrostatic: Option<Vec2>) {
        let n = self.n_real();
        refresh_ghosts(&mut self.number_density, n, maps, GhostRule::Copy);
        refresh_ghosts(&mut self.pressure, n, maps, GhostRule::Copy);
        let Some(g) = hydrostatic else { return };
        for (k, m) in maps.iter().enumerate() {
            let s = m.source as usize;
            let head = m.across_sides(self.pos[n + k] - self.pos[s]);
            self.pressure[n + k] += self.mass[s] * self.number_density[s] * g.dot(head);
        }
    }

    /// Reorders the fluid particles so that new index `k` holds old particle `order[k]`
    /// (ghosts must have been cleared; walls stay where they are). State columns move;
    /// scratch ones are recomputed by the next evaluation.
    pub fn permute(&mut self, order: &[u32]) {
        assert_eq!(self.len(), self.n_real(), "permute with ghosts present");
        assert_eq!(order.len(), self.n_fluid);
        for (spec, mut column) in self.columns_mut() {
            if spec.role == Role::State {
                column.permute(order);
            }
        }
    }

    /// Adds fluid particles after the last fluid one (ghosts must have been cleared), each
    /// with a fresh id; module columns get default values until their pass sets them.
    /// Returns the first new index.
    pub fn insert(&mut self, new: &[NewParticle]) -> usize {
        let first = self.n_fluid;
        self.insert_at(first, new);
        self.n_fluid += new.len();
        first
    }

    /// Puts `new` at index `at` of every column, with fresh ids.
    fn insert_at(&mut self, at: usize, new: &[NewParticle]) {
        assert_eq!(self.len(), self.n_real(), "insert with ghosts present");
        for (_, mut column) in self.columns_mut() {
            column.insert_default(at, new.len());
        }
        for (k, p) in new.iter().enumerate() {
            let i = at + k;
            self.id[i] = self.next_id;
            self.next_id += 1;
            self.kind[i] = p.kind;
            self.phase[i] = p.phase;
            self.mass[i] = p.mass;
            self.pos[i] = p.pos;
            self.vel[i] = p.vel;
        }
    }

    /// Removes the fluid particles at the ascending indices `removed` (ghosts must have been
    /// cleared), keeping the order of the rest. Their ids are not given out again.
    pub fn remove(&mut self, removed: &[usize]) {
        assert_eq!(self.len(), self.n_real(), "remove with ghosts present");
        debug_assert!(removed.windows(2).all(|w| w[0] < w[1]));
        assert!(
            removed.iter().all(|&i| i < self.n_fluid),
            "only fluid particles leave"
        );
        for (_, mut column) in self.columns_mut() {
            column.remove_sorted(removed);
        }
        self.n_fluid -= removed.len();
    }

    /// The state columns of the real particles: what a checkpoint keeps.
    pub fn saved_state(&self) -> SavedState {
        let n = self.n_real();
        SavedState {
            n,
            walls: self.n_wall,
            next_id: self.next_id,
            columns: self
                .columns()
                .filter(|(spec, _)| spec.role == Role::State)
                .map(|(spec, column)| (spec.name.to_string(), column.prefix(n)))
                .collect(),
        }
    }

    /// Takes the state columns from `saved` (by name; every state column of these particles
    /// must be there, with its type and `saved.n` values, and nothing else) and leaves the
    /// scratch ones at their defaults, without ghosts.
    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), StateMismatch> {
        let n = saved.n;
        let state: Vec<&str> = self
            .columns()
            .filter(|(spec, _)| spec.role == Role::State)
            .map(|(spec, _)| spec.name)
            .collect();
        let names: Vec<&str> = saved
            .columns
            .iter()
            .map(|(name, _)| name.as_str())
            .collect();
        if names != state {
            return Err(StateMismatch::Fields {
                saved: names.iter().map(|s| s.to_string()).collect(),
                scene: state.iter().map(|s| s.to_string()).collect(),
            });
        }
        for (spec, mut column) in self.columns_mut() {
            if spec.role == Role::Scratch {
                column.truncate(0);
                column.resize_default(n);
                continue;
            }
            let (_, data) = saved
                .columns
                .iter()
                .find(|(name, _)| name == spec.name)
                .expect("names checked above");
            if data.len() != n || !column.assign(data) {
                return Err(StateMismatch::Column {
                    field: spec.name,
                    len: data.len(),
                    ty: data.ty().name(),
                    expected_len: n,
                    expected_ty: spec.ty.name(),
                });
            }
        }
        if saved.walls > n {
            return Err(StateMismatch::TooManyWalls {
                walls: saved.walls,
                particles: n,
            });
        }
        self.n_fluid = n - saved.walls;
        self.n_wall = saved.walls;
        self.next_id = saved.next_id;
        if let Some(&top) = self.id.iter().max()
            && top >= self.next_id
        {
            return Err(StateMismatch::Ids {
                top,
                next_id: self.next_id,
            });
        }
        Ok(())
    }

    /// The exported columns of the real particles at indices `select`: the base columns'
    /// export names, the derived `density`, then the modules' (so `temperature` appears only
    /// when the thermal module added its column); floats first, integers after.
    pub fn export(&self, select: &[u32]) -> Vec<ExportColumn> {
        let (mut floats, mut ints) = (Vec::new(), Vec::new());
        let mut add = |spec: &FieldSpec, column: ColumnRef<'_>| {
            for (c, &name) in spec.export.iter().enumerate() {
                let values = if matches!(spec.ty, FieldType::Real | FieldType::Vec2) {
                    ExportValues::F32(column.components_f32(select, c))
                } else {
                    ExportValues::U32(column.values_u32(select).expect("an integer column"))
                };
                let out = if matches!(values, ExportValues::F32(_)) {
                    &mut floats
                } else {
                    &mut ints
                };
                out.push(ExportColumn { name, values });
            }
        };
        let mut columns = self.columns();
        for (spec, column) in columns.by_ref().take(BASE_FIELDS.len()) {
            add(spec, column);
        }
        let density = select.iter().map(|&i| self.density(i as usize) as f32);
        let density = ExportColumn {
            name: "density",
            values: ExportValues::F32(density.collect()),
        };
        for (spec, column) in columns {
            add(spec, column);
        }
        let at = floats
            .iter()
            .position(|c| c.name == "pressure")
            .map_or(floats.len(), |k| k + 1);
        floats.insert(at, density);
        floats.append(&mut ints);
        floats
    }

    /// Bytes held by every column (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.columns().map(|(_, column)| column.heap_bytes()).sum()
    }
}

/// The state columns of the real particles, by field name: what a checkpoint holds.
#[derive(Clone, Debug, PartialEq)]
pub struct SavedState {
    /// Number of real particles (fluid, then walls).
    pub n: usize,
    /// How many of them are walls.
    pub walls: usize,
    /// The next id to give out.
    pub next_id: u32,
    /// `(field name, values)` in [`Particles::columns`] order.
    pub columns: Vec<(String, ColumnData)>,
}

/// A particle to insert.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewParticle {
    /// Its kind.
    pub kind: ParticleKind,
    /// Its phase index.
    pub phase: u8,
    /// Its mass.
    pub mass: Real,
    /// Where it starts.
    pub pos: Vec2,
    /// Its velocity.
    pub vel: Vec2,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_keeps_ids_with_their_state() {
        let pos = (0..5).map(|k| Vec2::new(k as Real, 0.0)).collect();
        let mut p = Particles::new(pos, vec![0, 1, 0, 1, 0], &[1.0, 2.0]);
        p.permute(&[4, 2, 0, 3, 1]);
        assert_eq!(p.id, vec![4, 2, 0, 3, 1]);
        for k in 0..5 {
            assert_eq!(p.pos[k].x, p.id[k] as Real);
            assert_eq!(p.phase[k], [0, 1, 0, 1, 0][p.id[k] as usize]);
            assert_eq!(p.mass[k], 1.0 + p.phase[k] as Real);
        }
    }
}

/// Why a saved state does not fit these particles.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StateMismatch {
    /// Other state fields than the scene's modules have.
    #[error("it holds the fields {saved:?}, this scene has {scene:?}")]
    Fields {
        /// The saved ones.
        saved: Vec<String>,
        /// The scene's.
        scene: Vec<String>,
    },
    /// A column of the wrong length or type.
    #[error(
        "field {field} has {len} values of type {ty}, {expected_len} of type {expected_ty} expected"
    )]
    Column {
        /// The field.
        field: &'static str,
        /// Saved values.
        len: usize,
        /// Saved type.
        ty: &'static str,
        /// Particles saved.
        expected_len: usize,
        /// The field's type.
        expected_ty: &'static str,
    },
    /// More walls than particles.
    #[error("it lists {walls} wall particles among {particles} particles")]
    TooManyWalls {
        /// Walls saved.
        walls: usize,
        /// Particles saved.
        particles: usize,
    },
    /// Another wall count than the scene's.
    #[error("it has {saved} wall particles, the scene {scene}")]
    Walls {
        /// Saved.
        saved: usize,
        /// Allowed.
        scene: usize,
    },
    /// An id at or above the next one to give out (ids would be reused).
    #[error("id {top} is not below next_id {next_id}")]
    Ids {
        /// The largest id.
        top: u32,
        /// The saved next id.
        next_id: u32,
    },
    /// No inlet and outlet state, or another number of them than the scene has.
    #[error("its inlet and outlet state does not match the scene's inlets and outlets")]
    Openings,
    /// A phase index the scene does not have.
    #[error("phase index {index}, but the scene has {phases} phases")]
    Phase {
        /// The index.
        index: u8,
        /// The scene's phase count.
        phases: usize,
    },
}
