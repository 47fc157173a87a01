//! The sparse direct alternative (`PpeSolver::Cholesky`).

use super::Ppe;
use crate::sph::neighbours::MAX_NEIGHBOURS;

/// The sparse direct alternative: faer's supernodal/simplicial LLᵀ (AMD ordering), factorised
/// sequentially (isph ppe-solver-findings: faer's parallel supernodal factorisation was slower
/// here). The pattern changes every step, so the symbolic analysis is redone each step.
#[derive(Default, Clone)]
pub struct Direct {
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    val: Vec<f64>,
    row: Vec<(u32, f64)>,
}

impl Direct {
    /// Solve A x = b of `ppe` (result in ppe.sol). Err(message) if the factorisation fails.
    pub fn solve(&mut self, ppe: &mut Ppe) -> Result<(), String> {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
        use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
        use faer::{Conj, Par, Side};
        let n = ppe.n;
        if n == 0 {
            return Ok(());
        }
        // lower triangle, column c = row c of the symmetric A: entries with row index ≥ c
        self.col_ptr.clear();
        self.row_idx.clear();
        self.val.clear();
        self.col_ptr.push(0);
        for r in 0..n {
            self.row.clear();
            self.row.push((r as u32, ppe.diag[r]));
            let base = r * MAX_NEIGHBOURS;
            for m in 0..ppe.count[r] as usize {
                let c = ppe.cols[base + m];
                if c as usize > r {
                    self.row.push((c, ppe.vals[base + m]));
                }
            }
            self.row.sort_unstable_by_key(|e| e.0);
            let mut last = u32::MAX;
            for &(c, v) in &self.row {
                if c == last {
                    *self.val.last_mut().unwrap() += v;
                } else {
                    self.row_idx.push(c);
                    self.val.push(v);
                    last = c;
                }
            }
            self.col_ptr.push(self.row_idx.len() as u32);
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let a = SparseColMatRef::new(sym, &self.val);
        let symbolic = factorize_symbolic_cholesky(sym, Side::Lower, SymmetricOrdering::Amd, Default::default())
            .map_err(|e| format!("symbolic factorisation: {e:?}"))?;
        let mut l = vec![0.0f64; symbolic.len_val()];
        let mut buf = MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        let llt = symbolic
            .factorize_numeric_llt::<f64>(&mut l, a, Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut buf), Default::default())
            .map_err(|e| format!("numeric factorisation: {e:?}"))?;
        ppe.sol[..n].copy_from_slice(&ppe.rhs[..n]);
        let mut buf2 = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        let rhs = faer::MatMut::from_column_major_slice_mut(&mut ppe.sol[..n], n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut buf2));
        Ok(())
    }
}
