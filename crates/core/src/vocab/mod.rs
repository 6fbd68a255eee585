//! The vocabulary every layer speaks: road classes, stop controls, turn restriction kinds,
//! edge flags, curves and positions. A leaf: it imports nothing of the crate, so `osm`,
//! `geometry`, `elevation`, the graph and everything above can share it without
//! importing each other.

mod lonlat;
mod road;

pub use lonlat::{CoordinateProblem, LonLat};
pub use road::{EdgeCurve, NO_EDGE, RestrictionKind, RoadClass, Side, StopControl, edge_flags};
