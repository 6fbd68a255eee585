//! Routing: candidate paths on the road graph, a synthesized drive along each, energy
//! scoring and ranking.
//!
//! The flow of one request ([`RouteEngine::route`]): snap the waypoints; find candidates
//! on a customizable contraction hierarchy of the turn-expanded graph ([`cch`]), exact
//! for one-ways, turn restrictions and U-turn penalties, customized per metric from
//! precomputed weights ([`weights`]) and cached ([`cache`]): time-fastest,
//! distance-shortest, energy-aware (and money, for the `cost` objective), plus via-node
//! alternatives (the edge-based Dijkstra of [`search`] is the reference they are tested
//! against); drive each candidate in simulation and score it with the powertrain
//! ([`score`]); rank by the objective, keep the alternatives that differ enough, and
//! report each route's savings against the fastest.

pub mod battery;
pub mod cache;
pub mod cch;
pub mod charging;
pub mod costing;
pub mod engine;
pub mod error;
pub mod isochrone;
pub mod reach;
pub mod road_profile;
pub mod score;
pub mod search;
pub mod steps;
pub mod types;
pub mod weights;

pub use engine::{RouteEngine, SnappedPoints};
pub use error::RoutingError;
pub use types::*;

#[cfg(test)]
pub(crate) mod testgraph;
