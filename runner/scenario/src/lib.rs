//! The scenario layer of `stewart-run`: a YAML scenario file parsed, checked and resolved into a
//! [`scenario::Scenario`] (parameters, integrator, plant step, controller, reference, bounds,
//! faults), sweeps expanded into variants, the reference checked against the platform's limits,
//! the signal table every run fills, and the file utilities the other layers share. Nothing here
//! runs a controller.

#[macro_use]
pub mod stdout;
pub mod atomic_file;
pub mod bounds;
pub mod build_info;
pub mod error;
pub mod fault;
pub mod format;
pub mod input_file;
pub mod plant;
pub mod reference;
pub mod reference_check;
pub mod scenario;
pub mod signals;
pub mod sweep;
pub mod sweep_schema;
