//! Why a routing request fails. Each variant is a distinct client-visible condition, so
//! the HTTP layer maps them one-to-one onto status codes (400 / 422 / 413 ...).

use thiserror::Error;

/// Everything that can go wrong answering a route, matrix or nearest request.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RoutingError {
    /// A coordinate is not finite or lies outside lon ∈ [-180, 180], lat ∈ [-90, 90].
    /// `index` is the waypoint (or matrix source/destination) position in the request.
    #[error("coordinate {index} ({lon}, {lat}) is invalid: {reason}")]
    InvalidCoordinate {
        index: usize,
        lon: f64,
        lat: f64,
        reason: &'static str,
    },
    /// No drivable road within `max_distance_m` of waypoint `index` that the request's
    /// filters admit; `detail` says what lies nearer or farther (starts with "; ", or is
    /// empty).
    #[error("waypoint {index}: no road within {max_distance_m} m{detail}")]
    NoSegment {
        index: usize,
        max_distance_m: f64,
        detail: String,
    },
    /// The road network has no path from waypoint `from_index` to `to_index`.
    #[error("no route from waypoint {from_index} to waypoint {to_index}")]
    Unreachable { from_index: usize, to_index: usize },
    /// Two consecutive waypoints snap to the same place, so there is nothing to route.
    #[error("waypoints {from_index} and {to_index} are the same place")]
    IdenticalWaypoints { from_index: usize, to_index: usize },
    #[error("at least two waypoints (origin and destination) are needed, got {got}")]
    TooFewWaypoints { got: usize },
    #[error("{requested} alternatives requested, at most {max} are supported")]
    TooManyAlternatives { requested: usize, max: usize },
    #[error("{requested} via points given, at most {max} are supported")]
    TooManyVias { requested: usize, max: usize },
    #[error("matrix of {sources}×{destinations} exceeds the limit of {max_cells} cells")]
    MatrixTooBig {
        sources: usize,
        destinations: usize,
        max_cells: usize,
    },
    /// A request parameter is out of its range (a stop probability outside [0, 1], a
    /// negative price, a non-finite snap radius ...).
    #[error("parameter {field}: {reason}")]
    InvalidParameter { field: &'static str, reason: String },
    /// The graph handed to [`super::RouteEngine::new`] is empty or its arrays disagree.
    #[error("road graph is unusable: {reason}")]
    InvalidGraph { reason: String },
    /// Synthesis or the powertrain rejected the drive built along a route (for example a
    /// trace the vehicle cannot follow). Not the client's fault in general: a 5xx.
    #[error("scoring the route failed: {reason}")]
    Scoring { reason: String },
}
