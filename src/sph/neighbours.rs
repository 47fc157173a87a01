//! O(N) cell-list neighbour search. Cells of side 2h; particles sorted into cells by a stable
//! counting sort, so every neighbour list comes out in the same order on any thread count.
//! Lists are stored with a fixed stride (`MAX_NEIGHBOURS` per particle) so that each particle
//! writes only its own slots; buffers grow when needed and are reused step after step.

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
    /// Neighbour lists of the first `rows` particles, stride `MAX_NEIGHBOURS`.
    pub nb: Vec<Nb>,
    pub count: Vec<u32>,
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
        self.count.clear();
        self.count.resize(rows, 0);
        if self.nb.len() < rows * MAX_NEIGHBOURS {
            self.nb.resize(rows * MAX_NEIGHBOURS, Nb::default());
        }
        let (cell_start, cell_of, sorted) = (&self.cell_start, &self.cell_of, &self.sorted);
        let s2 = s * s;
        let crowded = self.nb[..rows * MAX_NEIGHBOURS]
            .par_chunks_mut(MAX_NEIGHBOURS)
            .zip(self.count.par_iter_mut())
            .enumerate()
            .with_min_len(64)
            .filter_map(|(i, (list, cnt))| {
                let c = cell_of[i] as usize;
                let (cx, cy) = (c % ncx, c / ncx);
                let mut m = 0usize;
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
                            if m == MAX_NEIGHBOURS {
                                *cnt = m as u32;
                                return Some(i);
                            }
                            let r = r2.sqrt();
                            list[m] = Nb { j: j as u32, f: wt * kernel.f(r), rx, ry, w: wt * kernel.w(r) };
                            m += 1;
                        }
                    }
                }
                *cnt = m as u32;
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
        &self.nb[i * MAX_NEIGHBOURS..i * MAX_NEIGHBOURS + self.count[i] as usize]
    }
}
