//! ecoroute's core, laid out as the data flows and importing only downwards: the shared
//! [`vocab`]; OpenStreetMap reading ([`osm`]), curve and turn [`geometry`] and
//! [`elevation`]; the road [`graph`] and its snapping index; the [`ingest`] that assembles
//! the graph from an extract; and [`routing`], which finds candidate paths and drives
//! them through the physics ([`synth`], [`powertrain`], re-exported from
//! `ecoroute-physics`).
//!
//! No HTTP, database or plotting: the `ecoroute` crate serves this.

pub use ecoroute_physics::{powertrain, synth};

pub mod elevation;
pub mod geometry;
pub mod graph;
pub mod ingest;
pub mod osm;
pub mod routing;
pub mod vocab;
