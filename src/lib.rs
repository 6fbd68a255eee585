//! ecoroute: eco-routing from first principles.
//!
//! A workspace of three crates, each importing only the ones below it:
//! - `ecoroute-physics`: [`synth`] turns a road into a drive (speed against time) and
//!   [`powertrain`] scores that drive in energy. No I/O, nothing of HTTP or OSM.
//! - `ecoroute-core`: the shared [`vocab`], OpenStreetMap reading ([`osm`]), curve and
//!   turn [`geometry`], [`elevation`], the road [`graph`], the [`ingest`] that builds it,
//!   and [`routing`] (candidate paths, synthesized drives, ranking).
//! - this crate: the service — [`api`] (HTTP), [`store`] (persistence), [`jobs`] (fleet
//!   jobs) — and the command line ([`cli`]).
//!
//! The core's modules are re-exported here, so `ecoroute::routing` names the same module
//! as `ecoroute_core::routing`.

pub use ecoroute_core::{
    elevation, geometry, graph, ingest, osm, powertrain, routing, synth, vocab,
};

pub mod api;
pub mod cli;
pub mod jobs;
pub mod limits;
pub mod store;
