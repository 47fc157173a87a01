//! The two faces the library shows to hosts: the project's C API and FMI 2.0 Co-Simulation.
//! Neither lets a panic unwind across the boundary or hands out a NaN; every failure is a
//! status plus a message.

pub mod capi;
pub mod fmi2;
