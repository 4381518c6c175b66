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

/// Cells per list radius: smaller cells fit the disc a build tests more closely.
const CELLS_PER_RADIUS: Real = 3.0;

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
    /// The lists of [`CHUNK`] query particles each, in query order.
    blocks: Vec<Block>,
    n_query: usize,
    cell_start: Vec<u32>,
    cell_members: Vec<u32>,
    particle_cell: Vec<u32>,
    radius: Real,
    precision: FactorPrecision,
}

/// The lists of one chunk of query particles in CSR form, held apart so that a chunk is
/// built in one pass over its cells on its own: it needs no count of the chunks before it.
#[derive(Clone, Debug, Default)]
struct Block {
    /// `offsets[k]..offsets[k + 1]` are the chunk's `k`-th particle's pairs.
    offsets: Vec<u32>,
    indices: Vec<u32>,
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
    /// Each chunk of query particles is built in one pass over its cells into a scratch list
    /// and then copied into its block at its exact size: the lists are held once.
    pub fn build(&mut self, pos: &[Vec2], n_query: usize, radius: Real, lo: Vec2, hi: Vec2) {
        let grid = Grid::new(lo, hi, radius / CELLS_PER_RADIUS);
        self.radius = radius;
        self.bin(pos, &grid);
        let cells = Cells {
            grid,
            start: &self.cell_start,
            members: &self.cell_members,
            r2: radius * radius,
            reach: radius / grid.cell * (1.0 + 1e-9),
        };
        self.n_query = n_query;
        let precision = self.precision;
        self.blocks
            .resize_with(n_query.div_ceil(CHUNK), || Block::new(precision));
        self.blocks.par_iter_mut().enumerate().for_each_init(
            Vec::new,
            |scratch: &mut Vec<u32>, (c, block)| {
                let queries = c * CHUNK..((c + 1) * CHUNK).min(n_query);
                resize_exact(&mut block.offsets, queries.len() + 1, 0);
                scratch.clear();
                for (k, i) in queries.enumerate() {
                    let first = scratch.len();
                    cells.for_each_neighbour(pos, i, |j| scratch.push(j));
                    // Index order: the same pairs in the same order whenever the list is built.
                    scratch[first..].sort_unstable();
                    block.offsets[k + 1] = scratch.len() as u32;
                }
                block.indices.clear();
                resize_exact(&mut block.indices, scratch.len(), 0);
                block.indices.copy_from_slice(scratch);
            },
        );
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

    /// The block holding query particle `i`'s list, and the list's range in it.
    #[inline(always)]
    fn locate(&self, i: usize) -> (&Block, std::ops::Range<usize>) {
        let block = &self.blocks[i / CHUNK];
        (block, block.range(i % CHUNK))
    }

    /// Neighbours of query particle `i` (self excluded).
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        let (block, range) = self.locate(i);
        &block.indices[range]
    }

    /// The neighbours `j` of query particle `i` with their pair's kernel-gradient factor
    /// `F_ij` (filled by the last density pass) in the solver's float, in list order. A
    /// plain iterator, so that a pass's loop body is compiled in place (a closure called from
    /// one loop per storage precision was left out of line, its sums kept in memory).
    #[inline(always)]
    pub fn pairs(&self, i: usize) -> Pairs<'_> {
        let (block, range) = self.locate(i);
        let neighbours = block.indices[range.clone()].iter();
        match &block.factors {
            Factors::F64(v) => Pairs::F64(neighbours.zip(v[range].iter())),
            Factors::F32(v) => Pairs::F32(neighbours.zip(v[range].iter())),
        }
    }

    /// Empty lists whose factors will be stored as `precision` says.
    pub fn with_precision(precision: FactorPrecision) -> NeighbourList {
        NeighbourList {
            precision,
            ..NeighbourList::default()
        }
    }

    /// How the factors are stored.
    pub fn precision(&self) -> FactorPrecision {
        self.precision
    }

    /// Runs `f(i, neighbours of i, &mut out[i], &mut factors of i)` for every query particle,
    /// in parallel; each call owns its particle's slot and pair factors, so no order matters.
    /// `F` must be the type of [`Self::precision`].
    pub(crate) fn for_each_filling_factors<A: Send, F: Factor>(
        &mut self,
        out: &mut [A],
        f: impl Fn(usize, &[u32], &mut A, &mut [F]) + Sync,
    ) {
        assert_eq!(out.len(), self.n_query);
        (&mut self.blocks[..], out.par_chunks_mut(CHUNK))
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (block, out))| {
                let factors = F::array(&mut block.factors).expect("factors stored as chosen");
                resize_exact(factors, block.indices.len(), F::default());
                for (k, out) in out.iter_mut().enumerate() {
                    // Not `block.range(k)`: `factors` holds `block` borrowed mutably.
                    let range = block.offsets[k] as usize..block.offsets[k + 1] as usize;
                    f(
                        c * CHUNK + k,
                        &block.indices[range.clone()],
                        out,
                        &mut factors[range],
                    );
                }
            });
    }

    /// Number of query particles the lists were built for.
    pub fn n_query(&self) -> usize {
        self.n_query
    }

    /// Total number of stored pairs.
    pub fn n_pairs(&self) -> usize {
        self.blocks.iter().map(|b| b.indices.len()).sum()
    }

    /// Radius the lists were built with (kernel support plus skin).
    pub fn radius(&self) -> Real {
        self.radius
    }

    /// Bytes held (capacity) by the lists and the grid.
    pub fn heap_bytes(&self) -> usize {
        let blocks: usize = self
            .blocks
            .iter()
            .map(|b| 4 * (b.offsets.capacity() + b.indices.capacity()) + b.factors.capacity_bytes())
            .sum();
        blocks
            + self.blocks.capacity() * size_of::<Block>()
            + 4 * (self.cell_start.capacity()
                + self.cell_members.capacity()
                + self.particle_cell.capacity())
    }
}

impl Block {
    /// The range of the block's `k`-th particle's pairs.
    #[inline(always)]
    fn range(&self, k: usize) -> std::ops::Range<usize> {
        self.offsets[k] as usize..self.offsets[k + 1] as usize
    }

    fn new(precision: FactorPrecision) -> Block {
        let factors = match precision {
            FactorPrecision::F64 => Factors::F64(Vec::new()),
            FactorPrecision::F32 => Factors::F32(Vec::new()),
        };
        Block {
            factors,
            ..Block::default()
        }
    }
}

/// The binned cells, as a build reads them.
struct Cells<'a> {
    grid: Grid,
    start: &'a [u32],
    members: &'a [u32],
    r2: Real,
    /// The radius in cells, a hair wider so that round-off in the cell coordinates never
    /// leaves out a cell that holds a neighbour (the distance test decides).
    reach: Real,
}

impl Cells<'_> {
    /// Calls `f(j)` for every `j != i` closer to `pos[i]` than the radius, row by row and in
    /// cell order within a row. Each row's cells are those the disc of the radius crosses,
    /// one contiguous run of members (cells are binned row-major), so with cells a fraction
    /// of the radius the area tested stays close to the disc's (4.9 r² at a third of the
    /// radius, against 9 r² for 3 × 3 cells of the radius).
    #[inline]
    fn for_each_neighbour(&self, pos: &[Vec2], i: usize, mut f: impl FnMut(u32)) {
        let grid = &self.grid;
        let p = pos[i];
        let c = (p - grid.origin) / grid.cell;
        let (last_row, last_column) = (grid.ny - 1, grid.nx - 1);
        let row = |y: Real| (y.max(0.0) as usize).min(last_row);
        let column = |x: Real| (x.max(0.0) as usize).min(last_column);
        for y in row(c.y - self.reach)..=row(c.y + self.reach) {
            // The gap from the point to the row's band; the edge rows also hold every point
            // beyond them (clamped), so their bands reach out to infinity.
            let below = if y == 0 { 0.0 } else { y as Real - c.y };
            let above = if y == last_row {
                0.0
            } else {
                c.y - (y + 1) as Real
            };
            let gap = below.max(above).max(0.0);
            let half_width = (self.reach * self.reach - gap * gap).max(0.0).sqrt();
            let first = y * grid.nx + column(c.x - half_width);
            let end = y * grid.nx + column(c.x + half_width) + 1;
            let members = &self.members[self.start[first] as usize..self.start[end] as usize];
            for &j in members {
                if j as usize != i && (pos[j as usize] - p).length_squared() < self.r2 {
                    f(j);
                }
            }
        }
    }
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
        let mut pos: Vec<Vec2> = (0..3000)
            .map(|_| Vec2::new(rng.random_range(-1.0..2.0), rng.random_range(0.0..1.5)))
            .collect();
        // Some beyond the grid's rectangle, which the edge cells hold.
        for k in 0..60 {
            let p = &mut pos[2 * k + 1];
            *p = Vec2::new(rng.random_range(-1.2..2.2), rng.random_range(-0.2..1.7));
        }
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
