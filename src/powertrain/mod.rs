//! Backward-facing vehicle model (MODEL.md §1): a speed trace in, energy out, with a
//! breakdown by cause. Pure physics: no I/O.

pub mod trace;

pub use trace::{DriveTrace, TraceError};
