//! OSRM's response shapes, field for field as osrm-routed writes them (see
//! `../shared/peers/examples/osrm_*.json`), plus ecoroute's energy figures. Clients that
//! do not know `energy_wh` ignore it, as they ignore any unknown field.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A coordinate snapped to the road network. ecoroute issues no hints (`hint` is empty)
/// and knows no street names (`name` is empty).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmWaypoint {
    pub hint: String,
    /// `[lon, lat]` on the road.
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    pub name: String,
    /// Metres from the input coordinate to `location`.
    pub distance: f64,
}

/// A `/nearest` answer: the waypoint and the OSM ids of the road segment's two ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmNearestWaypoint {
    pub nodes: Vec<i64>,
    pub hint: String,
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    pub name: String,
    pub distance: f64,
}

/// Per geometry segment of a leg, with `annotations=...`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct OsrmAnnotation {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<Vec<f64>>,
    /// The route's `weight_name` per segment (duration or distance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<Vec<f64>>,
    /// The OSM node id of every geometry point of the leg (one more than the segments);
    /// a snapped waypoint between nodes stands for the node before it at the start and
    /// the node after it at the end, as osrm-routed reports them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<Vec<i64>>,
}

/// A lane at an intersection (from `turn:lanes`), left to right.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmLane {
    /// `left`, `slight_left`, `through`, `right`, ... or `none`.
    pub indications: Vec<String>,
    /// Whether the lane leads where the route goes.
    pub valid: bool,
}

/// A node a step passes, with every road there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmIntersection {
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    /// Bearings of the roads at the node, ascending, degrees clockwise from north.
    pub bearings: Vec<u16>,
    /// Whether the road of the same index may be entered.
    pub entry: Vec<bool>,
    /// Index into `bearings` of the road arrived on (absent at a departure).
    #[serde(rename = "in", default, skip_serializing_if = "Option::is_none")]
    pub in_road: Option<usize>,
    /// Index into `bearings` of the road left on (absent at an arrival).
    #[serde(rename = "out", default, skip_serializing_if = "Option::is_none")]
    pub out_road: Option<usize>,
    /// Where `turn:lanes` is tagged on the road arrived on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lanes: Option<Vec<OsrmLane>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmManeuver {
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    pub bearing_before: f64,
    pub bearing_after: f64,
    /// `depart`, `arrive`, `turn`, `new name`, `continue`, `merge`, `on ramp`, `off ramp`,
    /// `fork`, `end of road`, `roundabout`, `rotary`, `roundabout turn`, `exit roundabout`, `exit rotary`,
    /// `notification`.
    #[serde(rename = "type")]
    pub kind: String,
    /// `uturn`, `sharp right`, `right`, `slight right`, `straight`, `slight left`, `left`,
    /// `sharp left`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modifier: Option<String>,
    /// The exit taken, on `roundabout` and `rotary` maneuvers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exit: Option<u32>,
}

/// One turn-by-turn step (`steps=true`): from its maneuver to the next one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmStep {
    /// In the requested `geometries` format.
    #[schema(value_type = Object)]
    pub geometry: OsrmGeometry,
    pub maneuver: OsrmManeuver,
    /// `driving`, or `ferry` on a crossing.
    pub mode: String,
    /// `left` in countries that drive on the left (Malta), else `right`.
    pub driving_side: String,
    pub name: String,
    #[serde(rename = "ref", default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub destinations: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exits: Option<String>,
    pub intersections: Vec<OsrmIntersection>,
    pub weight: f64,
    /// The synthesized drive's time over the step (the steps add up to the leg).
    pub duration: f64,
    pub distance: f64,
    /// DC energy over the step (Wh), ecoroute's addition.
    pub energy_wh: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmLeg {
    /// With `steps=true` the turn-by-turn steps, else empty.
    pub steps: Vec<OsrmStep>,
    pub weight: f64,
    pub summary: String,
    pub duration: f64,
    pub distance: f64,
    /// DC energy of the leg (Wh), ecoroute's addition.
    pub energy_wh: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub annotation: Option<OsrmAnnotation>,
}

/// A GeoJSON LineString.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmLineString {
    #[schema(value_type = Vec<Vec<f64>>)]
    pub coordinates: Vec<[f64; 2]>,
    /// Always `LineString`.
    #[serde(rename = "type")]
    pub kind: String,
}

/// `geometries=polyline|polyline6` give a string, `geojson` a LineString.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum OsrmGeometry {
    Encoded(String),
    GeoJson(OsrmLineString),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmRoute {
    pub legs: Vec<OsrmLeg>,
    /// The ranking objective: `energy`, `duration`, `distance` or `cost`.
    pub weight_name: String,
    /// Absent with `overview=false`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<OsrmGeometry>,
    /// The objective's value: Wh, s, m or money.
    pub weight: f64,
    pub duration: f64,
    pub distance: f64,
    /// DC energy at the battery (fuel energy for a combustion car), ecoroute's addition.
    pub energy_wh: f64,
    /// AC (wall) energy; 0 for a combustion car.
    pub ac_energy_wh: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmRouteResponse {
    /// `Ok`.
    pub code: String,
    /// Best first by `objective` (default `energy`: the least-energy route comes first;
    /// `objective=time` gives OSRM's own order, fastest first).
    pub routes: Vec<OsrmRoute>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Vec<OsrmWaypoint>>,
}

/// `durations[i][j]` from source `i` to destination `j` along the time-fastest path, `null`
/// where there is none; `distances` that path's length; `energies` (with
/// `annotations=energy`) the precomputed edge energy along it, in Wh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmTableResponse {
    pub code: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub durations: Option<Vec<Vec<Option<f64>>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distances: Option<Vec<Vec<Option<f64>>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energies: Option<Vec<Vec<Option<f64>>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sources: Option<Vec<OsrmWaypoint>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub destinations: Option<Vec<OsrmWaypoint>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OsrmNearestResponse {
    pub code: String,
    pub waypoints: Vec<OsrmNearestWaypoint>,
}

/// OSRM rounds durations, distances and weights to one decimal.
pub fn round1(value: f64) -> f64 {
    (value * 10.0).round() / 10.0
}

/// The location OSRM prints: six decimals.
pub fn round_lonlat([lon, lat]: [f64; 2]) -> [f64; 2] {
    let r = |v: f64| (v * 1e6).round() / 1e6;
    [r(lon), r(lat)]
}
