//! The run layer of `stewart-run`: one scenario's plant in closed loop with a controller target
//! ([`execute`]), the targets ([`target`]), the faults while a run goes ([`fault`]), the judge
//! of bounds, metrics and timing ([`judge`], [`metrics`]), and what a run produces
//! ([`run_report`]).

pub mod baseline;
pub mod execute;
pub mod fault;
pub mod interrupt;
pub mod judge;
pub mod metrics;
pub mod observer;
pub mod paper_claims;
pub mod progress;
pub mod replay;
pub mod run_report;
pub mod scheduling;
pub mod target;
pub mod trace_compare;
