//! Routing: candidate paths on the road graph, a synthesized drive along each, energy
//! scoring and ranking.
//!
//! The flow of one request: snap the waypoints, find candidates on precomputed edge
//! weights (time-fastest, distance-shortest, energy-aware and via-node alternatives) with
//! an edge-based bidirectional Dijkstra that honours one-ways, turn restrictions and
//! U-turn penalties, then drive each candidate in simulation (synth) and score it with the
//! powertrain, and rank by the objective.

pub mod error;
pub mod search;
// pub mod types;

pub use error::RoutingError;
// pub use types::*;

#[cfg(test)]
pub(crate) mod testgraph;
