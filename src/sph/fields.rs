//! The particle-field registry: every per-particle column is described once by a
//! [`FieldSpec`] (its role, its ghost rule, its export name), and the generic operations —
//! ghosts, reorder, checkpoints, exports, memory counts — walk the descriptions instead of
//! listing columns by hand.
//!
//! The base columns every scene has are fields of [`Particles`](super::particles::Particles);
//! a module adds its own to a [`FieldSet`] when the scene switches it on, so a module that is
//! off has no storage. A pass's private work array (the accelerations, the predictor's saved
//! state, a correction matrix) is not a field: nothing outside the pass reads it and the pass
//! recomputes it before each use.

use crate::real::{Real, Vec2};
use std::marker::PhantomData;

/// How a ghost derives from its source: `pos = sign * src + offset`, `vel = vel_sign * v`,
/// and vectors such as normals transform with `sign`. `beyond` is 1 along the axes where
/// the ghost stands beyond a side (a mirror image, or an opening's stream continued), 0
/// where it is a periodic image or unshifted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GhostMap {
    /// Index of the fluid particle this ghost images.
    pub source: u32,
    sign: Vec2,
    offset: Vec2,
    vel_sign: Vec2,
    beyond: Vec2,
}

impl GhostMap {
    /// The image of fluid particle `source`.
    pub fn new(source: u32, sign: Vec2, offset: Vec2, vel_sign: Vec2, beyond: Vec2) -> GhostMap {
        GhostMap {
            source,
            sign,
            offset,
            vel_sign,
            beyond,
        }
    }

    /// Ghost position from the source position.
    #[inline]
    pub fn position(&self, src: Vec2) -> Vec2 {
        self.sign * src + self.offset
    }
    /// Ghost velocity from the source velocity.
    #[inline]
    pub fn velocity(&self, v: Vec2) -> Vec2 {
        self.vel_sign * v
    }
    /// A geometric vector (normal) of the source, seen at the ghost.
    #[inline]
    pub fn vector(&self, v: Vec2) -> Vec2 {
        self.sign * v
    }
    /// Per axis, true when the ghost is a mirror image (not a periodic one) along it, and
    /// the offset of its position.
    #[inline]
    pub fn mirrored(&self) -> [(bool, Real); 2] {
        [
            (self.sign.x < 0.0, self.offset.x),
            (self.sign.y < 0.0, self.offset.y),
        ]
    }

    /// The part of `d` along the axes where this ghost stands beyond a side (zero along
    /// periodic or unshifted ones): what a hydrostatic head spans between a ghost and its
    /// source.
    #[inline]
    pub fn across_sides(&self, d: Vec2) -> Vec2 {
        self.beyond * d
    }
}

/// Element type of a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldType {
    /// `u8` (phase index).
    U8,
    /// `u32` (particle id).
    U32,
    /// [`ParticleKind`].
    Kind,
    /// The solver's float.
    Real,
    /// A 2-vector of the solver's float.
    Vec2,
}

impl FieldType {
    /// Name in checkpoint headers and frame descriptions.
    pub fn name(self) -> &'static str {
        match self {
            FieldType::U8 => "u8",
            FieldType::U32 => "u32",
            FieldType::Kind => "kind",
            FieldType::Real => "real",
            FieldType::Vec2 => "vec2",
        }
    }
}

/// Whether a column carries the run from step to step or is recomputed from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Evolves with the run (integrated, or set by a module, or fixed at creation): permuted
    /// when the particles are reordered and saved in checkpoints.
    State,
    /// Recomputed from the state by every evaluation, after any reorder: neither permuted nor
    /// saved (a restored run recomputes it bit-identically).
    Scratch,
}

/// What a ghost (mirror or periodic image) holds in a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GhostRule {
    /// Ghosts have no entry: the column has one value per real particle (fluid and wall).
    None,
    /// The source's value, unchanged (scalars, indices).
    Copy,
    /// The source's position, imaged across the side.
    Position,
    /// The source's velocity, imaged as the side demands (mirrored or reversed).
    Velocity,
    /// A geometric vector of the source (a normal), mirrored with the position.
    Vector,
}

/// The one description of a per-particle column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldSpec {
    /// Name in checkpoints and messages (snake case, unique).
    pub name: &'static str,
    /// Element type.
    pub ty: FieldType,
    /// State or scratch.
    pub role: Role,
    /// What ghosts hold.
    pub ghosts: GhostRule,
    /// Field names in clouds and frames, one per component; empty when not exported.
    pub export: &'static [&'static str],
}

/// What a particle is, and so which passes it takes part in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum ParticleKind {
    /// Moving fluid: every pass.
    #[default]
    Fluid = 0,
    /// A fixed wall particle (dummy layers, internal walls).
    Wall = 1,
    /// Solid that may melt (wax).
    Solid = 2,
    /// Inlet or outlet buffer particle.
    Buffer = 3,
}

/// The passes a particle kind takes part in, declared once per kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Participation {
    /// Moved by the integrator (positions and velocities evolve).
    pub moves: bool,
    /// Receives an acceleration from the momentum pass.
    pub accelerates: bool,
    /// Part of an interface between phases (colour gradient, repulsion); walls and solids
    /// carry a phase for their EOS but are no interface.
    pub interface: bool,
}

impl ParticleKind {
    /// Every kind, in code order.
    pub const ALL: [ParticleKind; 4] = [
        ParticleKind::Fluid,
        ParticleKind::Wall,
        ParticleKind::Solid,
        ParticleKind::Buffer,
    ];

    /// The kind of code `code` (as saved in checkpoints).
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(code as usize).copied()
    }

    /// Name in scene files and messages.
    pub fn name(self) -> &'static str {
        match self {
            ParticleKind::Fluid => "fluid",
            ParticleKind::Wall => "wall",
            ParticleKind::Solid => "solid",
            ParticleKind::Buffer => "buffer",
        }
    }

    /// The passes this kind takes part in. Every kind is a neighbour in the density and
    /// momentum sums; walls and solids hold still and are no interface; buffers are moved by
    /// their boundary (prescribed), not by the momentum pass.
    pub const fn participation(self) -> Participation {
        match self {
            ParticleKind::Fluid => Participation {
                moves: true,
                accelerates: true,
                interface: true,
            },
            ParticleKind::Wall | ParticleKind::Solid => Participation {
                moves: false,
                accelerates: false,
                interface: false,
            },
            ParticleKind::Buffer => Participation {
                moves: true,
                accelerates: false,
                interface: true,
            },
        }
    }
}

/// A column's values, owned.
#[derive(Clone, Debug, PartialEq)]
pub enum ColumnData {
    /// `u8` values.
    U8(Vec<u8>),
    /// `u32` values.
    U32(Vec<u32>),
    /// Kinds.
    Kind(Vec<ParticleKind>),
    /// Floats.
    Real(Vec<Real>),
    /// Vectors.
    Vec2(Vec<Vec2>),
}

/// A column's values, borrowed.
#[derive(Clone, Copy, Debug)]
pub enum ColumnRef<'a> {
    /// `u8` values.
    U8(&'a Vec<u8>),
    /// `u32` values.
    U32(&'a Vec<u32>),
    /// Kinds.
    Kind(&'a Vec<ParticleKind>),
    /// Floats.
    Real(&'a Vec<Real>),
    /// Vectors.
    Vec2(&'a Vec<Vec2>),
}

/// A column's values, borrowed for change.
#[derive(Debug)]
pub enum ColumnMut<'a> {
    /// `u8` values.
    U8(&'a mut Vec<u8>),
    /// `u32` values.
    U32(&'a mut Vec<u32>),
    /// Kinds.
    Kind(&'a mut Vec<ParticleKind>),
    /// Floats.
    Real(&'a mut Vec<Real>),
    /// Vectors.
    Vec2(&'a mut Vec<Vec2>),
}

/// A value a column can hold, and how a ghost derives it from its source.
pub trait Element: Copy + Default + Send + Sync + 'static {
    /// The column type of this element.
    const TYPE: FieldType;
    /// The value a ghost made by `map` holds under `rule` (scalars are copied).
    #[inline]
    fn imaged(self, _map: &GhostMap, _rule: GhostRule) -> Self {
        self
    }
    /// The values of an owned column of this type.
    fn of(data: &ColumnData) -> Option<&Vec<Self>>;
    /// The values of an owned column of this type, for change.
    fn of_mut(data: &mut ColumnData) -> Option<&mut Vec<Self>>;
}

/// `Element` for `$t`, stored as `ColumnData::$variant`, with `imaged` when given.
macro_rules! element {
    ($t:ty => $variant:ident $(, $imaged:item)?) => {
        impl Element for $t {
            const TYPE: FieldType = FieldType::$variant;
            $($imaged)?
            fn of(data: &ColumnData) -> Option<&Vec<Self>> {
                match data {
                    ColumnData::$variant(v) => Some(v),
                    _ => None,
                }
            }
            fn of_mut(data: &mut ColumnData) -> Option<&mut Vec<Self>> {
                match data {
                    ColumnData::$variant(v) => Some(v),
                    _ => None,
                }
            }
        }
    };
}
element!(u8 => U8);
element!(u32 => U32);
element!(ParticleKind => Kind);
element!(Real => Real);
element!(
    Vec2 => Vec2,
    #[inline]
    fn imaged(self, map: &GhostMap, rule: GhostRule) -> Self {
        match rule {
            GhostRule::Position => map.position(self),
            GhostRule::Velocity => map.velocity(self),
            GhostRule::Vector => map.vector(self),
            GhostRule::Copy | GhostRule::None => self,
        }
    }
);

/// Runs `$body` with `$v` bound to the typed vector inside a [`ColumnMut`] or [`ColumnData`].
macro_rules! with_column {
    ($column:expr, $kind:ident, $v:ident => $body:expr) => {
        match $column {
            $kind::U8($v) => $body,
            $kind::U32($v) => $body,
            $kind::Kind($v) => $body,
            $kind::Real($v) => $body,
            $kind::Vec2($v) => $body,
        }
    };
}

impl ColumnMut<'_> {
    /// Keeps the first `n` values.
    pub fn truncate(&mut self, n: usize) {
        with_column!(self, ColumnMut, v => v.truncate(n))
    }

    /// Appends one ghost value per map, derived from the map's source under `rule`.
    pub fn append_ghosts(&mut self, maps: &[GhostMap], rule: GhostRule) {
        with_column!(self, ColumnMut, v => append_ghosts(v, maps, rule))
    }

    /// Sets the ghost values after the first `n_real` from their sources under `rule`.
    pub fn refresh_ghosts(&mut self, n_real: usize, maps: &[GhostMap], rule: GhostRule) {
        with_column!(self, ColumnMut, v => refresh_ghosts(v, n_real, maps, rule))
    }

    /// Reorders the first `order.len()` values so that new index `k` holds old `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        with_column!(self, ColumnMut, v => permute(v, order))
    }

    /// Drops the values at the (ascending) indices `removed`, keeping the order of the rest.
    pub fn remove_sorted(&mut self, removed: &[usize]) {
        with_column!(self, ColumnMut, v => remove_sorted(v, removed))
    }

    /// Replaces the values with a copy of `data`; false (and unchanged) when its type differs.
    pub fn assign(&mut self, data: &ColumnData) -> bool {
        match (self, data) {
            (ColumnMut::U8(v), ColumnData::U8(d)) => v.clone_from(d),
            (ColumnMut::U32(v), ColumnData::U32(d)) => v.clone_from(d),
            (ColumnMut::Kind(v), ColumnData::Kind(d)) => v.clone_from(d),
            (ColumnMut::Real(v), ColumnData::Real(d)) => v.clone_from(d),
            (ColumnMut::Vec2(v), ColumnData::Vec2(d)) => v.clone_from(d),
            _ => return false,
        }
        true
    }

    /// Sets the length to `n`, with default values where it grows.
    pub fn resize_default(&mut self, n: usize) {
        with_column!(self, ColumnMut, v => v.resize(n, Default::default()))
    }

    /// Inserts `count` default values at index `at`.
    pub fn insert_default(&mut self, at: usize, count: usize) {
        with_column!(self, ColumnMut, v => {
            v.splice(at..at, std::iter::repeat_n(Default::default(), count));
        })
    }

    /// Appends `count` default values.
    pub fn extend_default(&mut self, count: usize) {
        with_column!(self, ColumnMut, v => v.resize(v.len() + count, Default::default()))
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        with_column!(self, ColumnMut, v => v.len())
    }

    /// True when the column holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl ColumnRef<'_> {
    /// Number of values.
    pub fn len(&self) -> usize {
        with_column!(self, ColumnRef, v => v.len())
    }

    /// Every value's bits (floats by `to_bits`, vectors as two entries): for bit-exact
    /// comparisons of states.
    pub fn bits(&self) -> Vec<u64> {
        match self {
            ColumnRef::U8(v) => v.iter().map(|&x| x as u64).collect(),
            ColumnRef::U32(v) => v.iter().map(|&x| x as u64).collect(),
            ColumnRef::Kind(v) => v.iter().map(|&x| x as u64).collect(),
            ColumnRef::Real(v) => v.iter().map(|x| x.to_bits() as u64).collect(),
            ColumnRef::Vec2(v) => v
                .iter()
                .flat_map(|x| [x.x.to_bits() as u64, x.y.to_bits() as u64])
                .collect(),
        }
    }

    /// The first `n` values, owned.
    pub fn prefix(&self, n: usize) -> ColumnData {
        match self {
            ColumnRef::U8(v) => ColumnData::U8(v[..n].to_vec()),
            ColumnRef::U32(v) => ColumnData::U32(v[..n].to_vec()),
            ColumnRef::Kind(v) => ColumnData::Kind(v[..n].to_vec()),
            ColumnRef::Real(v) => ColumnData::Real(v[..n].to_vec()),
            ColumnRef::Vec2(v) => ColumnData::Vec2(v[..n].to_vec()),
        }
    }

    /// True when the column holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Component `c` of the values at `select` as f32 (one type match for the whole column:
    /// frames export every particle at every particle output).
    pub fn components_f32(&self, select: &[u32], c: usize) -> Vec<f32> {
        fn pick<T: Copy>(v: &[T], select: &[u32], f: impl Fn(T) -> f32) -> Vec<f32> {
            select.iter().map(|&i| f(v[i as usize])).collect()
        }
        match self {
            ColumnRef::Vec2(v) => pick(v, select, |x| x[c] as f32),
            ColumnRef::Real(v) => pick(v, select, |x| x as f32),
            ColumnRef::U8(v) => pick(v, select, |x| x as f32),
            ColumnRef::U32(v) => pick(v, select, |x| x as f32),
            ColumnRef::Kind(v) => pick(v, select, |x| x as u8 as f32),
        }
    }

    /// The values at `select` as u32, for integer columns (one type match per column).
    pub fn values_u32(&self, select: &[u32]) -> Option<Vec<u32>> {
        fn pick<T: Copy>(v: &[T], select: &[u32], f: impl Fn(T) -> u32) -> Vec<u32> {
            select.iter().map(|&i| f(v[i as usize])).collect()
        }
        match self {
            ColumnRef::U8(v) => Some(pick(v, select, u32::from)),
            ColumnRef::U32(v) => Some(pick(v, select, |x| x)),
            ColumnRef::Kind(v) => Some(pick(v, select, |x| x as u32)),
            ColumnRef::Real(_) | ColumnRef::Vec2(_) => None,
        }
    }

    /// Bytes held (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        with_column!(self, ColumnRef, v => heap_bytes(v))
    }
}

impl ColumnData {
    /// An empty column of type `ty`.
    pub fn empty(ty: FieldType) -> Self {
        match ty {
            FieldType::U8 => ColumnData::U8(Vec::new()),
            FieldType::U32 => ColumnData::U32(Vec::new()),
            FieldType::Kind => ColumnData::Kind(Vec::new()),
            FieldType::Real => ColumnData::Real(Vec::new()),
            FieldType::Vec2 => ColumnData::Vec2(Vec::new()),
        }
    }

    /// The element type.
    pub fn ty(&self) -> FieldType {
        match self {
            ColumnData::U8(_) => FieldType::U8,
            ColumnData::U32(_) => FieldType::U32,
            ColumnData::Kind(_) => FieldType::Kind,
            ColumnData::Real(_) => FieldType::Real,
            ColumnData::Vec2(_) => FieldType::Vec2,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.as_ref().len()
    }

    /// True when the column holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends the values, little-endian (floats at the solver's width, kinds as their
    /// codes).
    pub fn write_le(&self, out: &mut Vec<u8>) {
        match self {
            ColumnData::U8(v) => out.extend_from_slice(v),
            ColumnData::U32(v) => out.extend(v.iter().flat_map(|x| x.to_le_bytes())),
            ColumnData::Kind(v) => out.extend(v.iter().map(|&k| k as u8)),
            ColumnData::Real(v) => out.extend(v.iter().flat_map(|x| x.to_le_bytes())),
            ColumnData::Vec2(v) => out.extend(
                v.iter()
                    .flat_map(|x| x.x.to_le_bytes().into_iter().chain(x.y.to_le_bytes())),
            ),
        }
    }

    /// Reads `n` values of type `ty` written by [`ColumnData::write_le`] off the front of
    /// `bytes`; `None` when `bytes` is too short or a kind code is unknown.
    pub fn read_le(ty: FieldType, n: usize, bytes: &mut &[u8]) -> Option<ColumnData> {
        const R: usize = size_of::<Real>();
        let width = match ty {
            FieldType::U8 | FieldType::Kind => 1,
            FieldType::U32 => 4,
            FieldType::Real => R,
            FieldType::Vec2 => 2 * R,
        };
        let len = n.checked_mul(width)?;
        if bytes.len() < len {
            return None;
        }
        let (head, rest) = bytes.split_at(len);
        *bytes = rest;
        let real = |b: &[u8]| Real::from_le_bytes(b.try_into().expect("width of a float"));
        Some(match ty {
            FieldType::U8 => ColumnData::U8(head.to_vec()),
            FieldType::U32 => ColumnData::U32(
                head.chunks_exact(4)
                    .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
                    .collect(),
            ),
            FieldType::Kind => ColumnData::Kind(
                head.iter()
                    .map(|&c| ParticleKind::from_code(c))
                    .collect::<Option<_>>()?,
            ),
            FieldType::Real => ColumnData::Real(head.chunks_exact(R).map(real).collect()),
            FieldType::Vec2 => ColumnData::Vec2(
                head.chunks_exact(2 * R)
                    .map(|b| Vec2::new(real(&b[..R]), real(&b[R..])))
                    .collect(),
            ),
        })
    }

    /// Borrowed for change.
    pub fn as_mut(&mut self) -> ColumnMut<'_> {
        match self {
            ColumnData::U8(v) => ColumnMut::U8(v),
            ColumnData::U32(v) => ColumnMut::U32(v),
            ColumnData::Kind(v) => ColumnMut::Kind(v),
            ColumnData::Real(v) => ColumnMut::Real(v),
            ColumnData::Vec2(v) => ColumnMut::Vec2(v),
        }
    }

    /// Borrowed.
    pub fn as_ref(&self) -> ColumnRef<'_> {
        match self {
            ColumnData::U8(v) => ColumnRef::U8(v),
            ColumnData::U32(v) => ColumnRef::U32(v),
            ColumnData::Kind(v) => ColumnRef::Kind(v),
            ColumnData::Real(v) => ColumnRef::Real(v),
            ColumnData::Vec2(v) => ColumnRef::Vec2(v),
        }
    }
}

/// Bytes held by a vector (capacity, not length).
pub fn heap_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * size_of::<T>()
}

/// Resizes `v` to `n` elements, holding no more than `n` when it has to grow (so that
/// bytes per particle count what is used, not the growth policy's reserve). Elements kept
/// keep their values; new ones are `value`.
pub fn resize_exact<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    if n > v.capacity() {
        v.reserve_exact(n - v.len());
    }
    v.resize(n, value);
}

fn append_ghosts<T: Element>(v: &mut Vec<T>, maps: &[GhostMap], rule: GhostRule) {
    v.reserve_exact(maps.len());
    for m in maps {
        let value = v[m.source as usize].imaged(m, rule);
        v.push(value);
    }
}

fn permute<T: Copy>(v: &mut [T], order: &[u32]) {
    let permuted: Vec<T> = order.iter().map(|&k| v[k as usize]).collect();
    v[..order.len()].copy_from_slice(&permuted);
}

fn remove_sorted<T: Copy>(v: &mut Vec<T>, removed: &[usize]) {
    let mut next = removed.iter().peekable();
    let mut keep = 0;
    for k in 0..v.len() {
        if next.peek() == Some(&&k) {
            next.next();
            continue;
        }
        v[keep] = v[k];
        keep += 1;
    }
    v.truncate(keep);
}

/// A typed handle to a module's column in a [`FieldSet`].
#[derive(Debug)]
pub struct FieldId<T> {
    index: usize,
    _type: PhantomData<fn() -> T>,
}

impl<T> Clone for FieldId<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for FieldId<T> {}

/// One module column: its description and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// The description.
    pub spec: FieldSpec,
    /// The values: one per real particle, then one per ghost unless the ghost rule is `None`.
    pub data: ColumnData,
}

/// The columns the scene's modules added, in the order they were added.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FieldSet {
    columns: Vec<Column>,
}

impl FieldSet {
    /// Adds a column described by `spec`, of `len` default values, and returns its handle.
    /// Panics when the name is taken or the type does not match `T`: both are programming
    /// errors of a module, not of a scene.
    pub fn add<T: Element>(&mut self, spec: FieldSpec, len: usize) -> FieldId<T> {
        assert_eq!(
            spec.ty,
            T::TYPE,
            "field {} declared with another type",
            spec.name
        );
        assert!(
            self.columns.iter().all(|c| c.spec.name != spec.name),
            "field {} added twice",
            spec.name
        );
        let mut data = ColumnData::empty(spec.ty);
        data.as_mut().extend_default(len);
        self.columns.push(Column { spec, data });
        FieldId {
            index: self.columns.len() - 1,
            _type: PhantomData,
        }
    }

    /// The values of a column.
    pub fn get<T: Element>(&self, id: FieldId<T>) -> &[T] {
        T::of(&self.columns[id.index].data).expect("a field id matches its column's type")
    }

    /// The values of a column, for change.
    pub fn get_mut<T: Element>(&mut self, id: FieldId<T>) -> &mut Vec<T> {
        T::of_mut(&mut self.columns[id.index].data).expect("a field id matches its column's type")
    }

    /// Takes a column's values out (to write it while reading the others); give them back
    /// with [`FieldSet::put`].
    pub fn take<T: Element>(&mut self, id: FieldId<T>) -> Vec<T> {
        std::mem::take(self.get_mut(id))
    }

    /// Gives back values taken with [`FieldSet::take`].
    pub fn put<T: Element>(&mut self, id: FieldId<T>, values: Vec<T>) {
        *self.get_mut(id) = values;
    }

    /// Sets the ghost entries of a column from their sources, by the column's ghost rule.
    pub fn refresh_ghosts<T: Element>(&mut self, id: FieldId<T>, n_real: usize, maps: &[GhostMap]) {
        let rule = self.columns[id.index].spec.ghosts;
        let v = self.get_mut(id);
        refresh_ghosts(v, n_real, maps, rule);
    }

    /// The columns, with their descriptions.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The columns, for change (values only: descriptions are fixed).
    pub fn columns_mut(&mut self) -> impl Iterator<Item = (&FieldSpec, ColumnMut<'_>)> {
        self.columns.iter_mut().map(|c| (&c.spec, c.data.as_mut()))
    }
}

/// Sets `v[n_real + k]` from its source by `maps[k]` under `rule`.
pub fn refresh_ghosts<T: Element>(v: &mut [T], n_real: usize, maps: &[GhostMap], rule: GhostRule) {
    for (k, m) in maps.iter().enumerate() {
        v[n_real + k] = v[m.source as usize].imaged(m, rule);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NORMAL: FieldSpec = FieldSpec {
        name: "test_normal",
        ty: FieldType::Vec2,
        role: Role::Scratch,
        ghosts: GhostRule::Vector,
        export: &[],
    };

    #[test]
    fn a_module_column_is_typed_and_named_once() {
        let mut set = FieldSet::default();
        let id: FieldId<Vec2> = set.add(NORMAL, 3);
        assert_eq!(set.get(id).len(), 3);
        set.get_mut(id)[1] = Vec2::X;
        let taken = set.take(id);
        assert!(set.get(id).is_empty());
        set.put(id, taken);
        assert_eq!(set.get(id)[1], Vec2::X);
    }

    #[test]
    #[should_panic(expected = "added twice")]
    fn a_name_cannot_be_added_twice() {
        let mut set = FieldSet::default();
        let _: FieldId<Vec2> = set.add(NORMAL, 0);
        let _: FieldId<Vec2> = set.add(NORMAL, 0);
    }

    #[test]
    fn removal_keeps_the_order_of_the_rest() {
        let mut v: Vec<u32> = (0..6).collect();
        remove_sorted(&mut v, &[0, 3, 5]);
        assert_eq!(v, [1, 2, 4]);
    }

    #[test]
    fn kinds_round_trip_through_their_codes() {
        for k in ParticleKind::ALL {
            assert_eq!(ParticleKind::from_code(k as u8), Some(k));
        }
        assert_eq!(ParticleKind::from_code(4), None);
        assert!(ParticleKind::Fluid.participation().moves);
        assert!(!ParticleKind::Wall.participation().moves);
        assert!(!ParticleKind::Wall.participation().interface);
    }
}
