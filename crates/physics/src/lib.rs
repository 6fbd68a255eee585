//! ecoroute's physics: how a car is driven along a road ([`synth`], velocity synthesis with
//! the thesis's hill model and clothoid corner modes) and what that drive costs
//! ([`powertrain`], a backward-facing vehicle model with an energy breakdown by cause).
//!
//! Pure computation: no I/O, nothing of HTTP or OpenStreetMap (the crate's dependencies
//! keep it so).

pub mod powertrain;
pub mod synth;
