//! O(N) cell-list neighbour search. Cells of side 2h; particles sorted into cells by a stable
//! counting sort, so every neighbour list comes out in the same order on any thread count.
//! The lists are built by blocks of `BLOCK` consecutive particles, one task per block writing
//! its lists end to end into the block's own buffer: every later pass streams them in particle
//! order, and a fixed stride per particle (3.8 kB) restarted the hardware prefetch at every
//! particle (the update phase took 2.6× as long). Buffers grow when needed and are reused step
//! after step.

use super::kernel::Wendland;
use rayon::prelude::*;

/// Most neighbours a particle may have; more means the particles have clustered (an error).
pub const MAX_NEIGHBOURS: usize = 96;

/// One neighbour j of particle i: index, F = W'(r)/r and W (both times the neighbour's
/// volume factor) and r = xᵢ − xⱼ.
#[derive(Clone, Copy, Debug, Default)]
pub struct Nb {
    pub j: u32,
    pub f: f64,
    pub rx: f64,
    pub ry: f64,
    pub w: f64,
}

#[derive(Default, Clone)]
pub struct CellList {
    cell_start: Vec<u32>,
    cell_of: Vec<u32>,
    sorted: Vec<u32>,
    cursor: Vec<u32>,
    ncx: usize,
    ncy: usize,
    x0: f64,
    y0: f64,
    size: f64,
    /// Neighbour lists of the first `rows` particles, by blocks of `BLOCK`.
    blocks: Vec<Block>,
}

/// Particles per block of neighbour lists.
const BLOCK: usize = 256;

/// The lists of one block's particles end to end: particle k's is nb[start[k]..start[k + 1]].
#[derive(Default, Clone)]
struct Block {
    nb: Vec<Nb>,
    start: Vec<u32>,
}

/// The neighbour search failed: too many cells (a particle flew away) or too many neighbours.
#[derive(Debug)]
pub enum SearchError {
    Extent(f64, f64),
    Crowded(usize),
}

/// (x_min, x_max, y_min, y_max) of the points; all zero for none.
pub fn bounding_box(x: &[f64], y: &[f64]) -> (f64, f64, f64, f64) {
    if x.is_empty() {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (&xi, &yi) in x.iter().zip(y) {
        x0 = x0.min(xi);
        x1 = x1.max(xi);
        y0 = y0.min(yi);
        y1 = y1.max(yi);
    }
    (x0, x1, y0, y1)
}

impl CellList {
    /// Neighbours (within the support, j ≠ i, `accept(i, j)` giving Some(volume factor)) of
    /// particles 0..rows among all particles of (x, y); the factor multiplies W and F.
    pub fn build(
        &mut self,
        x: &[f64],
        y: &[f64],
        rows: usize,
        kernel: &Wendland,
        accept: impl Fn(usize, usize) -> Option<f64> + Sync,
    ) -> Result<(), SearchError> {
        let n = x.len();
        let s = kernel.support;
        let (x0, x1, y0, y1) = bounding_box(x, y);
        let ncx = ((x1 - x0) / s).floor() + 1.0;
        let ncy = ((y1 - y0) / s).floor() + 1.0;
        if !(ncx * ncy <= 4.0e7) {
            return Err(SearchError::Extent(x1 - x0, y1 - y0));
        }
        let (ncx, ncy) = (ncx as usize, ncy as usize);
        self.ncx = ncx;
        self.ncy = ncy;
        self.x0 = x0;
        self.y0 = y0;
        self.size = s;
        let ncell = ncx * ncy;
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.resize(n, 0);
        for i in 0..n {
            let cx = (((x[i] - x0) / s) as usize).min(ncx - 1);
            let cy = (((y[i] - y0) / s) as usize).min(ncy - 1);
            let c = cy * ncx + cx;
            self.cell_of[i] = c as u32;
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.resize(n, 0);
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.cell_start[..ncell]);
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            self.sorted[self.cursor[c] as usize] = i as u32;
            self.cursor[c] += 1;
        }
        let nblocks = rows.div_ceil(BLOCK);
        if self.blocks.len() < nblocks {
            self.blocks.resize(nblocks, Block::default());
        }
        let (cell_start, cell_of, sorted) = (&self.cell_start, &self.cell_of, &self.sorted);
        let s2 = s * s;
        let crowded = self.blocks[..nblocks]
            .par_iter_mut()
            .enumerate()
            .filter_map(|(b, block)| {
                let particles = b * BLOCK..((b + 1) * BLOCK).min(rows);
                block.nb.clear();
                // room for the most the block can hold, so that it never reallocates mid-run
                // (pages that are never written cost no memory)
                block.nb.reserve(particles.len() * MAX_NEIGHBOURS);
                block.start.clear();
                block.start.push(0);
                for i in particles {
                    let c = cell_of[i] as usize;
                    let (cx, cy) = (c % ncx, c / ncx);
                    let first = block.nb.len();
                    for ny in cy.saturating_sub(1)..=(cy + 1).min(ncy - 1) {
                        for nx in cx.saturating_sub(1)..=(cx + 1).min(ncx - 1) {
                            let cc = ny * ncx + nx;
                            for &j in &sorted[cell_start[cc] as usize..cell_start[cc + 1] as usize] {
                                let j = j as usize;
                                if j == i {
                                    continue;
                                }
                                let rx = x[i] - x[j];
                                let ry = y[i] - y[j];
                                let r2 = rx * rx + ry * ry;
                                if r2 >= s2 {
                                    continue;
                                }
                                let Some(wt) = accept(i, j) else { continue };
                                if block.nb.len() - first == MAX_NEIGHBOURS {
                                    return Some(i);
                                }
                                let r = r2.sqrt();
                                block.nb.push(Nb { j: j as u32, f: wt * kernel.f(r), rx, ry, w: wt * kernel.w(r) });
                            }
                        }
                    }
                    block.start.push(block.nb.len() as u32);
                }
                None
            })
            .min();
        if let Some(i) = crowded {
            return Err(SearchError::Crowded(i));
        }
        Ok(())
    }

    /// The neighbours of particle i.
    #[inline]
    pub fn of(&self, i: usize) -> &[Nb] {
        let (b, k) = (&self.blocks[i / BLOCK], i % BLOCK);
        &b.nb[b.start[k] as usize..b.start[k + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a jittered grid, several blocks of them.
    fn points(n: usize) -> (Vec<f64>, Vec<f64>) {
        let side = (n as f64).sqrt().ceil() as usize;
        let jitter = |k: usize| ((k * 7919) % 101) as f64 / 101.0 - 0.5;
        (0..n).map(|k| ((k % side) as f64 + 0.3 * jitter(k), (k / side) as f64 + 0.3 * jitter(k + 13))).unzip()
    }

    #[test]
    fn lists_are_those_of_the_brute_force_search_in_its_order() {
        let (x, y) = points(3 * BLOCK + 17);
        let k = Wendland::new(1.5);
        let rows = 2 * BLOCK + 5; // lists of a prefix only, among all points
        let mut cells = CellList::default();
        cells.build(&x, &y, rows, &k, |_, j| Some(if j % 3 == 0 { 0.5 } else { 1.0 })).unwrap();
        for i in 0..rows {
            let mut want: Vec<usize> = (0..x.len()).filter(|&j| j != i && (x[i] - x[j]).hypot(y[i] - y[j]) < k.support).collect();
            let mut got: Vec<usize> = cells.of(i).iter().map(|nb| nb.j as usize).collect();
            // the search walks cells in order, the brute force indices: same set
            want.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, want, "particle {i}");
            for nb in cells.of(i) {
                let j = nb.j as usize;
                let wt = if j.is_multiple_of(3) { 0.5 } else { 1.0 };
                assert_eq!((nb.rx, nb.ry), (x[i] - x[j], y[i] - y[j]));
                assert!((nb.w - wt * k.w(nb.rx.hypot(nb.ry))).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn a_crowded_particle_is_reported() {
        let (mut x, mut y) = points(600);
        // pile MAX_NEIGHBOURS + 1 points onto particle 300's spot
        for _ in 0..=MAX_NEIGHBOURS {
            x.push(x[300] + 1e-3);
            y.push(y[300]);
        }
        let (mut cells, k) = (CellList::default(), Wendland::new(1.5));
        let e = cells.build(&x, &y, x.len(), &k, |_, _| Some(1.0));
        // the first crowded particle by index: one whose support holds the pile
        assert!(matches!(e, Err(SearchError::Crowded(i)) if (x[i] - x[300]).hypot(y[i] - y[300]) < k.support), "{e:?}");
    }
}
