//! Cell-linked-list neighbour search: particles binned by a counting sort, lists in CSR form.
//!
//! Lists are built with a small skin beyond the kernel support and kept over the steps while
//! no particle has moved more than half of it (the solver checks). Each list is in ascending
//! index order, so sums over it depend neither on the thread count nor on when the list was
//! built: a pair beyond the support adds nothing.

use crate::real::{Real, Vec2};
use crate::sph::fields::resize_exact;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::iter::Zip;
use std::slice;

/// Query particles per parallel work item; fixed so the result never depends on threads.
const CHUNK: usize = 512;

/// A uniform grid of square cells over a rectangle.
#[derive(Clone, Copy, Debug)]
pub struct Grid {
    origin: Vec2,
    cell: Real,
    nx: usize,
    ny: usize,
}

impl Grid {
    /// Grid covering `[lo, hi]` with cells of side at least `cell`.
    pub fn new(lo: Vec2, hi: Vec2, cell: Real) -> Self {
        let ext = hi - lo;
        let nx = ((ext.x / cell).floor() as usize).max(1);
        let ny = ((ext.y / cell).floor() as usize).max(1);
        // Stretch cells to tile the box exactly; they only grow, so stay >= `cell`.
        let cell = (ext.x / nx as Real).min(ext.y / ny as Real).max(cell);
        let nx = ((ext.x / cell).ceil() as usize).max(1);
        let ny = ((ext.y / cell).ceil() as usize).max(1);
        Grid {
            origin: lo,
            cell,
            nx,
            ny,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// True for a grid with no cells (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell coordinates of a point, clamped into the grid.
    #[inline]
    fn coords(&self, p: Vec2) -> (usize, usize) {
        let c = (p - self.origin) / self.cell;
        let cx = (c.x.max(0.0) as usize).min(self.nx - 1);
        let cy = (c.y.max(0.0) as usize).min(self.ny - 1);
        (cx, cy)
    }

    /// Linear cell index of a point.
    #[inline]
    pub fn cell_of(&self, p: Vec2) -> usize {
        let (cx, cy) = self.coords(p);
        cy * self.nx + cx
    }
}

/// Neighbour lists of the first `n_query` particles among all particles (ghosts included).
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    offsets: Vec<u32>,
    indices: Vec<u32>,
    cell_start: Vec<u32>,
    cell_members: Vec<u32>,
    particle_cell: Vec<u32>,
    radius: Real,
    /// Per pair, `F_ij = W'(r)/r` so that `∇_i W_ij = F_ij r_ij` (0 beyond the support):
    /// filled by the density pass, then read by every later pass of the stage.
    factors: Factors,
}

/// How the per-pair factors are stored (`numerics.pair_factors`). They are the largest
/// array of a run (8 bytes a pair, some 60 pairs a particle with the default kernel, 68 with
/// the Gaussian); `f32` halves it. Each factor is computed and every sum over pairs accumulated in the solver's float
/// either way: only the stored value is rounded (relative error at most 6e-8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FactorPrecision {
    /// The solver's float.
    #[default]
    F64,
    /// Single precision.
    F32,
}

/// The stored factors, in the precision chosen (the variant is the choice).
#[derive(Clone, Debug)]
pub(crate) enum Factors {
    F64(Vec<f64>),
    F32(Vec<f32>),
}

impl Default for Factors {
    fn default() -> Self {
        Factors::F64(Vec::new())
    }
}

impl Factors {
    fn precision(&self) -> FactorPrecision {
        match self {
            Factors::F64(_) => FactorPrecision::F64,
            Factors::F32(_) => FactorPrecision::F32,
        }
    }

    fn capacity_bytes(&self) -> usize {
        match self {
            Factors::F64(v) => v.capacity() * size_of::<f64>(),
            Factors::F32(v) => v.capacity() * size_of::<f32>(),
        }
    }
}

/// A stored pair factor's type: [`FactorPrecision`] as a type, for the pass that writes them.
pub(crate) trait Factor: Copy + Default + Send + Sync + 'static {
    /// Rounds a computed factor for storage.
    fn store(x: Real) -> Self;
    /// The array, when the factors are stored as this type.
    fn array(factors: &mut Factors) -> Option<&mut Vec<Self>>;
}

impl Factor for f64 {
    #[inline(always)]
    fn store(x: Real) -> Self {
        x
    }
    fn array(factors: &mut Factors) -> Option<&mut Vec<Self>> {
        match factors {
            Factors::F64(v) => Some(v),
            Factors::F32(_) => None,
        }
    }
}

impl Factor for f32 {
    #[inline(always)]
    fn store(x: Real) -> Self {
        x as f32
    }
    fn array(factors: &mut Factors) -> Option<&mut Vec<Self>> {
        match factors {
            Factors::F32(v) => Some(v),
            Factors::F64(_) => None,
        }
    }
}

/// What [`NeighbourList::pairs`] yields: `(j, F_ij)` for one particle's list.
pub enum Pairs<'a> {
    /// Factors stored in f64.
    F64(Zip<slice::Iter<'a, u32>, slice::Iter<'a, f64>>),
    /// Factors stored in f32, widened as they are read.
    F32(Zip<slice::Iter<'a, u32>, slice::Iter<'a, f32>>),
}

impl Iterator for Pairs<'_> {
    type Item = (usize, Real);

    #[inline(always)]
    fn next(&mut self) -> Option<(usize, Real)> {
        match self {
            Pairs::F64(pairs) => pairs.next().map(|(&j, &f)| (j as usize, f)),
            Pairs::F32(pairs) => pairs.next().map(|(&j, &f)| (j as usize, f as Real)),
        }
    }
}

impl NeighbourList {
    /// Rebuilds the lists: for each `i < n_query`, every `j != i` with `|r_i - r_j| < radius`.
    /// All positions must lie in `[lo, hi]` (points outside are clamped to the edge cells).
    ///
    /// Two passes over the same cells: one counts each particle's neighbours, the second
    /// writes them into their final place, so the lists are held once and at their exact size.
    pub fn build(&mut self, pos: &[Vec2], n_query: usize, radius: Real, lo: Vec2, hi: Vec2) {
        let grid = Grid::new(lo, hi, radius);
        self.radius = radius;
        self.bin(pos, &grid);
        let cells = Cells {
            grid,
            start: &self.cell_start,
            members: &self.cell_members,
            r2: radius * radius,
        };

        resize_exact(&mut self.offsets, n_query + 1, 0);
        self.offsets[0] = 0;
        self.offsets[1..]
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, counts)| {
                for (k, count) in counts.iter_mut().enumerate() {
                    let i = c * CHUNK + k;
                    let mut n = 0;
                    cells.for_each_neighbour(pos, i, |_| n += 1);
                    *count = n;
                }
            });
        for i in 0..n_query {
            self.offsets[i + 1] += self.offsets[i];
        }

        let total = self.offsets[n_query] as usize;
        self.indices.clear();
        resize_exact(&mut self.indices, total, 0);
        let offsets = &self.offsets;
        let mut rest = &mut self.indices[..];
        let mut parts = Vec::with_capacity(n_query.div_ceil(CHUNK));
        for c in 0..n_query.div_ceil(CHUNK) {
            let (a, b) = (offsets[c * CHUNK], offsets[((c + 1) * CHUNK).min(n_query)]);
            let (part, tail) = rest.split_at_mut((b - a) as usize);
            parts.push(part);
            rest = tail;
        }
        parts.into_par_iter().enumerate().for_each(|(c, part)| {
            let mut k = 0;
            for i in c * CHUNK..((c + 1) * CHUNK).min(n_query) {
                let first = k;
                cells.for_each_neighbour(pos, i, |j| {
                    part[k] = j;
                    k += 1;
                });
                // Index order: the same pairs in the same order whenever the list is built.
                part[first..k].sort_unstable();
            }
        });
    }

    /// Counting sort of all particles into cells (ascending index within each cell).
    fn bin(&mut self, pos: &[Vec2], grid: &Grid) {
        resize_exact(&mut self.particle_cell, pos.len(), 0);
        (&mut self.particle_cell[..], pos)
            .into_par_iter()
            .for_each(|(c, &p)| *c = grid.cell_of(p) as u32);
        self.cell_start.clear();
        resize_exact(&mut self.cell_start, grid.len() + 1, 0);
        for &c in &self.particle_cell {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..grid.len() {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        resize_exact(&mut self.cell_members, pos.len(), 0);
        // Fill from the back with a decrementing cursor in cell_start[c+1], then shift back.
        for (k, &c) in self.particle_cell.iter().enumerate().rev() {
            let slot = &mut self.cell_start[c as usize + 1];
            *slot -= 1;
            self.cell_members[*slot as usize] = k as u32;
        }
        // Now cell_start[c+1] holds the start of cell c; shift down by one.
        self.cell_start.copy_within(1.., 0);
        self.cell_start[grid.len()] = pos.len() as u32;
    }

    /// Neighbours of query particle `i` (self excluded).
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// The neighbours `j` of query particle `i` with their pair's kernel-gradient factor
    /// `F_ij` (filled by the last density pass) in the solver's float, in list order. A
    /// plain iterator, so that a pass's loop body is compiled in place (a closure called from
    /// one loop per storage precision was left out of line, its sums kept in memory).
    #[inline(always)]
    pub fn pairs(&self, i: usize) -> Pairs<'_> {
        let range = self.offsets[i] as usize..self.offsets[i + 1] as usize;
        let neighbours = self.indices[range.clone()].iter();
        match &self.factors {
            Factors::F64(v) => Pairs::F64(neighbours.zip(v[range].iter())),
            Factors::F32(v) => Pairs::F32(neighbours.zip(v[range].iter())),
        }
    }

    /// Empty lists whose factors will be stored as `precision` says.
    pub fn with_precision(precision: FactorPrecision) -> NeighbourList {
        let factors = match precision {
            FactorPrecision::F64 => Factors::F64(Vec::new()),
            FactorPrecision::F32 => Factors::F32(Vec::new()),
        };
        NeighbourList {
            factors,
            ..NeighbourList::default()
        }
    }

    /// How the factors are stored.
    pub fn precision(&self) -> FactorPrecision {
        self.factors.precision()
    }

    /// Runs `f(i, neighbours of i, &mut out[i], &mut factors of i)` for every query particle,
    /// in parallel; each call owns its particle's slot and pair factors, so no order matters.
    /// `F` must be the type of [`Self::precision`].
    pub(crate) fn for_each_filling_factors<A: Send, F: Factor>(
        &mut self,
        out: &mut [A],
        f: impl Fn(usize, &[u32], &mut A, &mut [F]) + Sync,
    ) {
        let n = self.n_query();
        assert_eq!(out.len(), n);
        let factors = F::array(&mut self.factors).expect("factors stored as chosen");
        resize_exact(factors, self.indices.len(), F::default());
        let (offsets, indices) = (&self.offsets[..], &self.indices[..]);
        split_recursively(offsets, indices, 0..n, out, factors, &f);
    }

    /// Number of query particles the lists were built for.
    pub fn n_query(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Total number of stored pairs.
    pub fn n_pairs(&self) -> usize {
        self.indices.len()
    }

    /// Radius the lists were built with (kernel support plus skin).
    pub fn radius(&self) -> Real {
        self.radius
    }

    /// Bytes held (capacity) by the lists and the grid.
    pub fn heap_bytes(&self) -> usize {
        4 * (self.offsets.capacity()
            + self.indices.capacity()
            + self.cell_start.capacity()
            + self.cell_members.capacity()
            + self.particle_cell.capacity())
            + self.factors.capacity_bytes()
    }
}

/// The binned cells, as the two passes of a build read them.
struct Cells<'a> {
    grid: Grid,
    start: &'a [u32],
    members: &'a [u32],
    r2: Real,
}

impl Cells<'_> {
    /// Calls `f(j)` for every `j != i` closer to `pos[i]` than the radius, cells row by row
    /// and ascending index within a cell.
    #[inline]
    fn for_each_neighbour(&self, pos: &[Vec2], i: usize, mut f: impl FnMut(u32)) {
        let grid = &self.grid;
        let p = pos[i];
        let (cx, cy) = grid.coords(p);
        for y in cy.saturating_sub(1)..=(cy + 1).min(grid.ny - 1) {
            for x in cx.saturating_sub(1)..=(cx + 1).min(grid.nx - 1) {
                let cell = y * grid.nx + x;
                let members =
                    &self.members[self.start[cell] as usize..self.start[cell + 1] as usize];
                for &j in members {
                    if j as usize != i && (pos[j as usize] - p).length_squared() < self.r2 {
                        f(j);
                    }
                }
            }
        }
    }
}

/// Splits particles (and their pair slices) in halves until a chunk is small, then runs `f`.
fn split_recursively<A: Send, F: Send>(
    offsets: &[u32],
    indices: &[u32],
    range: std::ops::Range<usize>,
    out: &mut [A],
    factors: &mut [F],
    f: &(impl Fn(usize, &[u32], &mut A, &mut [F]) + Sync),
) {
    if range.len() <= CHUNK {
        let base = offsets[range.start] as usize;
        for (k, i) in range.enumerate() {
            let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
            f(
                i,
                &indices[a..b],
                &mut out[k],
                &mut factors[a - base..b - base],
            );
        }
        return;
    }
    let mid = range.start + range.len() / 2;
    let (out_lo, out_hi) = out.split_at_mut(mid - range.start);
    let (f_lo, f_hi) = factors.split_at_mut((offsets[mid] - offsets[range.start]) as usize);
    rayon::join(
        || split_recursively(offsets, indices, range.start..mid, out_lo, f_lo, f),
        || split_recursively(offsets, indices, mid..range.end, out_hi, f_hi, f),
    );
}

/// The order that sorts `pos` by cell (row-major), stable within a cell: applying it keeps
/// particles that are close in space close in memory.
pub fn cell_order(pos: &[Vec2], grid: &Grid, order: &mut Vec<u32>, counts: &mut Vec<u32>) {
    counts.clear();
    counts.resize(grid.len() + 1, 0);
    for &p in pos {
        counts[grid.cell_of(p) + 1] += 1;
    }
    for c in 0..grid.len() {
        counts[c + 1] += counts[c];
    }
    order.clear();
    order.resize(pos.len(), 0);
    for (k, &p) in pos.iter().enumerate() {
        let slot = &mut counts[grid.cell_of(p)];
        order[*slot as usize] = k as u32;
        *slot += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn lists_equal_brute_force_in_order() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (lo, hi) = (Vec2::new(-1.0, 0.0), Vec2::new(2.0, 1.5));
        let pos: Vec<Vec2> = (0..3000)
            .map(|_| Vec2::new(rng.random_range(-1.0..2.0), rng.random_range(0.0..1.5)))
            .collect();
        let radius = 0.11;
        let mut nl = NeighbourList::default();
        nl.build(&pos, 2000, radius, lo, hi);
        assert_eq!(nl.n_query(), 2000);
        for i in 0..2000 {
            let got: Vec<u32> = nl.of(i).to_vec();
            let want: Vec<u32> = (0..pos.len() as u32)
                .filter(|&j| j as usize != i && (pos[j as usize] - pos[i]).length() < radius)
                .collect();
            assert_eq!(got, want, "particle {i}");
        }
    }

    #[test]
    fn cell_order_is_a_permutation_grouped_by_cell() {
        let pos: Vec<Vec2> = (0..100)
            .map(|k| Vec2::new((k * 37 % 100) as Real / 100.0, 0.5))
            .collect();
        let grid = Grid::new(Vec2::ZERO, Vec2::ONE, 0.1);
        let (mut order, mut counts) = (Vec::new(), Vec::new());
        cell_order(&pos, &grid, &mut order, &mut counts);
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(seen, (0..100).collect::<Vec<u32>>());
        let cells: Vec<usize> = order
            .iter()
            .map(|&k| grid.cell_of(pos[k as usize]))
            .collect();
        assert!(cells.windows(2).all(|w| w[0] <= w[1]));
    }
}
