//! The SPH toolbox, scene-agnostic: the Wendland C2 kernel, the cell-list neighbour search and
//! the particle operators of the paper's section 4.

pub mod kernel;
pub mod neighbours;
pub mod operators;
pub mod par;
