//! The two faces the library shows to hosts: the project's C API and FMI 2.0 Co-Simulation.
