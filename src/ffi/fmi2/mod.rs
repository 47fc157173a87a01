//! FMI 2.0 Co-Simulation over [`crate::Solver`]: the variable table, the description generated
//! from it, the GUID compiled from the same sources, the instance (state machine, logging,
//! dispatch, FMU state) and the 34 exported functions.

pub mod description;
pub mod exports;
pub mod guid;
pub mod instance;
pub mod types;
pub mod variables;

pub use description::model_description_xml;
pub use guid::GUID;
