//! Deterministic parallel helpers: reductions by fixed-size chunks summed in a fixed order, so
//! results are bit-identical whatever the thread count.

use rayon::prelude::*;

/// Lengthen a reused scratch buffer to at least `n` (never shrinks it: no allocation once the
/// run's largest size has been seen).
pub fn grow<T: Clone + Default>(v: &mut Vec<T>, n: usize) {
    if v.len() < n {
        v.resize(n, T::default());
    }
}

/// Chunk length of every reduction (independent of the thread count).
pub const CHUNK: usize = 1024;

/// Σ f(i) for i in 0..n, by chunks of `CHUNK` summed left to right. `partials` is reused.
pub fn sum(partials: &mut Vec<f64>, n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let chunks = n.div_ceil(CHUNK);
    if partials.len() < chunks {
        partials.resize(chunks, 0.0);
    }
    partials[..chunks].par_iter_mut().enumerate().for_each(|(c, s)| {
        let mut acc = 0.0;
        for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
            acc += f(i);
        }
        *s = acc;
    });
    partials[..chunks].iter().sum()
}

/// A raw pointer that may be shared between the workers of a parallel loop in which every
/// index is written by exactly one worker.
#[derive(Clone, Copy)]
pub struct SharedMut<T>(pub *mut T);
unsafe impl<T> Send for SharedMut<T> {}
unsafe impl<T> Sync for SharedMut<T> {}
impl<T> SharedMut<T> {
    /// # Safety
    /// `i` in bounds and written by one worker only.
    #[inline]
    pub unsafe fn write(&self, i: usize, v: T) {
        *self.0.add(i) = v;
    }
}
