//! pipe_isph: Incompressible SPH (a projection method) for the emptying of a closed 2D tube
//! after one end is suddenly opened (Galhoz 2017), validated against Benjamin (1968).
//!
//! The numerical core (`sph`, `isph`, `scene`, `observe`) knows nothing of FFI or FMI;
//! `ffi::capi` and `ffi::fmi2` are thin layers over [`Solver`]. `theory` holds Benjamin's exact
//! nose and `reference` the published measurements, what the tests and figures compare with;
//! the solver uses neither.

// `!(x > 0.0)` is how this crate rejects NaN together with the out-of-range values: kept.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Doc comments give units in brackets, [m], [Pa], [s]: they are units, not intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod config;
pub mod error;
pub(crate) mod fnv;
pub mod isph;
pub mod observe;
pub mod outputs;
pub mod reference;
pub mod scene;
pub mod solver;
pub mod sph;
pub mod theory;
pub mod vtk;

pub mod ffi;

pub use config::{DamBreakConfig, Method, PipeConfig, SceneConfig, Scheme, TankConfig};
pub use error::{Error, Result};
pub use outputs::Outputs;
pub use solver::{Particles, Solver};
