//! The public request and response types of routing. Coordinates are `[lon, lat]`
//! degrees (GeoJSON order) everywhere; positions along a route are metres from its start.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::graph::{RoadClass, RoadGraph, StopControl, edge_flags};
use crate::powertrain::Vehicle;
use crate::synth::Driver;

/// The most alternatives a request may ask for (besides the best route).
pub const MAX_ALTERNATIVES: usize = 5;
/// The most via points between origin and destination.
pub const MAX_VIAS: usize = 25;
/// The most cells (sources × destinations) of one matrix request to the engine: a
/// 1000 × 1000 dispatch matrix (bucket tables make it a few seconds on malta). HTTP
/// requests are capped lower by the server's limits.
pub const MAX_MATRIX_CELLS: usize = 1_000_000;
/// Default snapping radius when a client gives none.
pub const DEFAULT_SNAP_RADIUS_M: f64 = 100.0;

/// Road classes a query keeps its routes off (OSRM's `exclude`, `avoid` in the native
/// API). Each excluded edge is infinitely expensive in that query's metrics, and
/// waypoints do not snap to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Exclude {
    /// Edges tagged `toll=yes`.
    pub toll: bool,
    /// `highway=motorway` and `motorway_link`.
    pub motorway: bool,
    pub ferry: bool,
}

impl Exclude {
    /// The class names OSRM's car profile accepts, in the order [`Exclude::key`] lists them.
    pub const CLASSES: [&'static str; 3] = ["toll", "motorway", "ferry"];

    pub fn is_empty(self) -> bool {
        !(self.toll || self.motorway || self.ferry)
    }

    /// Adds the class `name`; `false` when it is not one of [`Exclude::CLASSES`].
    pub fn add(&mut self, name: &str) -> bool {
        match name {
            "toll" => self.toll = true,
            "motorway" => self.motorway = true,
            "ferry" => self.ferry = true,
            _ => return false,
        }
        true
    }

    /// Whether `edge` is of an excluded class.
    pub fn excludes(self, graph: &RoadGraph, edge: u32) -> bool {
        let e = edge as usize;
        let flags = graph.edge_flags[e];
        (self.toll && flags & edge_flags::TOLL != 0)
            || (self.ferry && flags & edge_flags::FERRY != 0)
            || (self.motorway
                && matches!(
                    graph.edge_class[e],
                    RoadClass::Motorway | RoadClass::MotorwayLink
                ))
    }

    /// `toll,ferry`: names the exclusion in metric cache keys and messages.
    pub fn key(self) -> String {
        let on = [self.toll, self.motorway, self.ferry];
        Self::CLASSES
            .iter()
            .zip(on)
            .filter_map(|(name, on)| on.then_some(*name))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// OSRM's `bearings`: snap only to a road whose direction of travel at the snapped point
/// is within `range_deg` of `value_deg` (clockwise from north).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bearing {
    pub value_deg: f64,
    pub range_deg: f64,
}

impl Bearing {
    /// Whether a heading (degrees, any turn) is within the range.
    pub fn admits(self, heading_deg: f64) -> bool {
        let diff = (heading_deg - self.value_deg).rem_euclid(360.0);
        diff.min(360.0 - diff) <= self.range_deg
    }
}

/// OSRM's `approaches`: `Curb` starts and ends a route on the side of the road where the
/// waypoint lies, so that the kerb is on the driver's side of traffic (left in Malta).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Approach {
    #[default]
    Unrestricted,
    Curb,
}

/// How one waypoint snaps besides the radius.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WaypointSnapping {
    pub bearing: Option<Bearing>,
    pub approach: Approach,
}

/// A matrix's options besides the radius (OSRM's `/table` with `bearings`, `approaches`,
/// `snapping` and `exclude`): snapping per source and per destination, empty for all
/// default, and the classes kept off.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MatrixOptions {
    pub sources: Vec<WaypointSnapping>,
    pub destinations: Vec<WaypointSnapping>,
    /// Ferries too (OSRM's `snapping=any`).
    pub snap_to_any: bool,
    /// No point snaps to these classes and no path uses them.
    pub exclude: Exclude,
}

/// A `/nearest` question: the roads near `at` that these filters admit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestRequest {
    pub at: crate::vocab::LonLat,
    /// How many roads, at least 1.
    pub number: usize,
    /// How far to look; `None` for the engine's nearest-road radius.
    pub radius_m: Option<f64>,
    pub exclude: Exclude,
    pub snapping: WaypointSnapping,
    /// Ferries too (OSRM's `snapping=any`).
    pub snap_to_any: bool,
}

impl Default for NearestRequest {
    fn default() -> Self {
        Self {
            at: crate::vocab::LonLat::new(0.0, 0.0),
            number: 1,
            radius_m: None,
            exclude: Exclude::default(),
            snapping: WaypointSnapping::default(),
            snap_to_any: false,
        }
    }
}

/// What "best" means when ranking routes.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Objective {
    /// Least DC battery energy (or, for a combustion car, least fuel energy).
    #[default]
    Energy,
    Time,
    Distance,
    /// Money: energy (price per kWh of AC, wall energy, for a battery car; per litre of
    /// fuel for a combustion car) plus time valued per hour.
    Cost {
        price_per_kwh: f64,
        price_per_litre: f64,
        value_of_time_per_hour: f64,
    },
}

/// How traffic signals along a route are treated (they are the only stop controls whose
/// outcome is unknown in advance).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SignalPolicy {
    /// Every signal is red: stop at each.
    Worst,
    /// Every signal is green: pass at the cruise speed.
    Best,
    /// Each signal stops the car with probability `stop_probability`; time and energy
    /// are the expected values `p·stopped + (1 − p)·not stopped`, computed
    /// deterministically (see the README's Routing section).
    Expected { stop_probability: f64 },
}

impl Default for SignalPolicy {
    fn default() -> Self {
        SignalPolicy::Expected {
            stop_probability: 0.5,
        }
    }
}

/// Optional, costlier parts of a response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Include {
    /// Route geometry (`[lon, lat]` per point).
    pub geometry: bool,
    /// Per-geometry-segment distance, duration and speed in each leg (OSRM annotations).
    pub annotations: bool,
    /// Corners and stops with their positions.
    pub events: bool,
    /// Speed-profile samples `(t, s, v)` of the synthesized drive, and the road profile
    /// (limit and height over distance) to read them against.
    pub speed_profile: bool,
    /// Energy breakdown by cause.
    pub breakdown: bool,
    /// Turn-by-turn steps: keeps the paths and the time and energy at every edge's end
    /// ([`ScoredRoute::edge_marks`]).
    pub steps: bool,
}

impl Default for Include {
    fn default() -> Self {
        Self {
            geometry: true,
            annotations: false,
            events: true,
            speed_profile: false,
            breakdown: true,
            steps: false,
        }
    }
}

/// A routing request: waypoints are origin, vias..., destination, each `[lon, lat]`.
#[derive(Debug, Clone)]
pub struct RouteRequest {
    pub waypoints: Vec<[f64; 2]>,
    pub vehicle: Vehicle,
    pub driver: Driver,
    pub objective: Objective,
    /// Alternatives wanted besides the best route, at most [`MAX_ALTERNATIVES`].
    pub alternatives: usize,
    pub signals: SignalPolicy,
    /// State of charge at departure in [0, 1]; `None` uses the vehicle's default.
    pub departure_soc: Option<f64>,
    pub snap_radius_m: f64,
    pub include: Include,
    /// Classes the routes stay off.
    pub exclude: Exclude,
    /// Bearing and approach per waypoint: empty, or one per waypoint.
    pub snapping: Vec<WaypointSnapping>,
    /// Forbid turning around at a via point: the next leg leaves on the edge the last one
    /// arrived on (OSRM's `continue_straight`).
    pub continue_straight: bool,
    /// Snap to any edge, ferries included (OSRM's `snapping=any`); by default waypoints
    /// snap to roads only.
    pub snap_to_any: bool,
    /// Sample interval of the speed profile ([`Include::speed_profile`]), within
    /// [`MIN_PROFILE_INTERVAL_S`]..=[`MAX_PROFILE_INTERVAL_S`].
    pub profile_interval_s: f64,
}

impl RouteRequest {
    /// A request with the defaults: energy objective, no alternatives, expected signals.
    pub fn new(waypoints: Vec<[f64; 2]>, vehicle: Vehicle, driver: Driver) -> Self {
        Self {
            waypoints,
            vehicle,
            driver,
            objective: Objective::default(),
            alternatives: 0,
            signals: SignalPolicy::default(),
            departure_soc: None,
            snap_radius_m: DEFAULT_SNAP_RADIUS_M,
            include: Include::default(),
            exclude: Exclude::default(),
            snapping: Vec::new(),
            continue_straight: false,
            snap_to_any: false,
            profile_interval_s: DEFAULT_PROFILE_INTERVAL_S,
        }
    }
}

/// Where an input coordinate landed on the road network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SnappedWaypoint {
    /// The coordinate as given.
    pub input_lonlat: [f64; 2],
    /// The nearest point on a drivable edge.
    pub location_lonlat: [f64; 2],
    /// Distance from the input to `location_lonlat`.
    pub distance_m: f64,
    /// The directed edge snapped to and the position along it.
    pub edge: u32,
    pub offset_m: f64,
}

/// How a candidate was found. A route found by several searches lists each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateKind {
    /// Least free-flow time.
    Fastest,
    /// Least distance.
    Shortest,
    /// Least precomputed edge energy (straight road, corner and stop look-up table).
    Energy,
    /// Least precomputed money cost (objective `cost`).
    Cost,
    /// A via-node alternative on the objective's weights.
    Alternative,
}

/// Fuel burnt by a combustion car.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FuelUse {
    pub litres: f64,
    pub co2_kg: f64,
}

/// Savings of a route against the fastest candidate (positive: this route uses less).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Savings {
    pub energy_wh: f64,
    /// Negative when this route is slower than the fastest.
    pub duration_s: f64,
    /// `energy_wh` as a percentage of the fastest route's energy.
    pub energy_percent: f64,
}

/// One geometry segment of a leg (between consecutive geometry points).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentAnnotation {
    pub distance_m: f64,
    pub duration_s: f64,
    pub speed_mps: f64,
}

/// The part of a route between two consecutive waypoints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Leg {
    pub distance_m: f64,
    pub duration_s: f64,
    pub energy_wh: f64,
    /// One per geometry segment of the leg, when [`Include::annotations`] is set.
    pub annotations: Vec<SegmentAnnotation>,
    /// With [`Include::annotations`] on a graph with shape node ids: the OSM node id of
    /// each geometry point of the leg (`annotations` plus one). A snapped waypoint between
    /// two nodes stands for the node before it at the start and after it at the end.
    pub osm_node_ids: Vec<i64>,
}

/// Where a corner comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CornerSource {
    /// A turn between two edges at an intersection.
    Intersection,
    /// A curve along one edge.
    Curve,
}

/// A corner the drive slows for (or at least feels), as synthesized.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RouteCorner {
    pub at_m: f64,
    pub lonlat: [f64; 2],
    /// Signed heading change: positive turns left (counter-clockwise), negative right.
    pub angle_deg: f64,
    pub radius_m: f64,
    /// Speed through the corner's arc.
    pub speed_mps: f64,
    pub source: CornerSource,
}

/// Why the drive stops (or may stop) at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopKind {
    /// A stop control facing the direction of travel.
    Control(StopControl),
    /// A via waypoint: the drive stops there.
    Waypoint,
}

/// A stop along the route.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RouteStop {
    pub at_m: f64,
    pub lonlat: [f64; 2],
    pub kind: StopKind,
    /// Probability the drive stops here: 1 for stop signs and vias, the policy's for
    /// signals (0 under `best`, 1 under `worst`), 0 for a give-way sign, mini-roundabout
    /// or level crossing, where the drive slows to 15 km/h over 10 m without stopping.
    pub stop_probability: f64,
}

/// One sample of the synthesized speed profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProfileSample {
    pub t_s: f64,
    pub s_m: f64,
    pub v_mps: f64,
    /// The road's grade (rise/run) and the lateral acceleration at the sample, as the
    /// powertrain saw them: with both, the samples re-simulate to the profile's energy.
    pub grade: f64,
    pub lat_accel_mps2: f64,
    /// Curvature of the path driven (1/m, 0 on a straight).
    pub curvature_per_m: f64,
    /// Power drawn from the store (battery terminals or fuel) over the step ending here,
    /// W; negative while regen charges. 0 at a drive's first sample.
    pub power_w: f64,
}

/// Which drive the speed profile shows when the figures mix two (`signals: expected`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ProfileSignals {
    /// The one drive the figures are: no signals on the way, or a policy of always
    /// stopping or always passing.
    #[default]
    AsScored,
    /// The drive stopping at every signal (stop probability at least ½): the route's
    /// figures mix it with the passing one.
    StopAtSignals,
    /// The drive passing every signal (stop probability under ½).
    PassSignals,
}

/// Default sample interval of the speed profile, and the finest and coarsest accepted.
pub const DEFAULT_PROFILE_INTERVAL_S: f64 = 1.0;
pub const MIN_PROFILE_INTERVAL_S: f64 = 0.1;
pub const MAX_PROFILE_INTERVAL_S: f64 = 10.0;

/// The road at a point along a route (see [`super::road_profile`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoadPoint {
    /// Metres from the route's start, as [`ProfileSample::s_m`] counts them.
    pub s_m: f64,
    /// Height of the road; `None` on a graph without elevation.
    pub elevation_m: Option<f64>,
    /// Speed limit (the graph's speed) from here to the next point.
    pub speed_limit_mps: f64,
}

/// A candidate route, driven in simulation and scored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoredRoute {
    /// The searches that found this path (deduplicated).
    pub kinds: Vec<CandidateKind>,
    pub distance_m: f64,
    pub duration_s: f64,
    /// DC energy at the battery terminals (for a combustion car: the fuel's energy).
    pub energy_wh: f64,
    /// Wall (AC) energy: DC over the charger efficiency. Zero for a combustion car.
    pub ac_energy_wh: f64,
    pub wh_per_km: f64,
    /// For combustion cars only.
    pub fuel: Option<FuelUse>,
    /// State of charge at arrival, for battery cars: never below 0 (see `battery`).
    pub arrival_soc: Option<f64>,
    /// The state of charge along the drive, for battery cars: its minimum, where the
    /// battery runs empty (then the route is not feasible) and regen a full battery
    /// wasted; the profile with [`Include::speed_profile`].
    pub battery: Option<super::battery::BatteryReport>,
    /// Where the synthesized drive asks more torque or power than the vehicle has (steep
    /// climbs, hard accelerations uphill): the energy there is computed as asked.
    pub powertrain_limits: PowertrainLimits,
    /// DC energy by cause (Wh), when [`Include::breakdown`] is set. Its terms sum to the
    /// energy drawn from the store. `regen_recovered_wh` (≤ 0) is the kinetic energy the
    /// motor took back at the wheels while braking, the counterpart of the part of
    /// `inertia_wh` that bought it: it is not battery energy (see `regen_to_battery_wh`).
    pub breakdown: BTreeMap<String, f64>,
    /// Electrical energy regenerative braking actually returned to the battery (after the
    /// motor's losses), Wh; 0 for a combustion car.
    pub regen_to_battery_wh: f64,
    /// Expected number of stops (signals count with their stop probability).
    pub stops_count: f64,
    pub corners_count: usize,
    /// Time and energy the corners add against the same drive without them (a second
    /// synthesis of every drive, so only with `include.breakdown`).
    pub corner_time_s: Option<f64>,
    pub corner_energy_wh: Option<f64>,
    /// Against the fastest candidate (all zero for the fastest itself).
    pub savings_vs_fastest: Savings,
    /// The objective's value for this route (Wh, s, m, or money).
    pub objective_cost: f64,
    /// With `charging` on the request: the stops and the charging time (included in
    /// `duration_s`), or why no plan was found.
    pub charging: Option<super::charging::ChargingReport>,
    /// `[lon, lat]` points, first at the origin's snapped location, last at the destination's.
    pub geometry: Vec<[f64; 2]>,
    pub legs: Vec<Leg>,
    pub corners: Vec<RouteCorner>,
    pub stops: Vec<RouteStop>,
    pub speed_profile: Vec<ProfileSample>,
    /// With [`Include::speed_profile`]: the profile's own energy (source Wh) and time,
    /// summed over the drives it shows, and which drives those are. Equal to the route's
    /// figures unless signals are mixed.
    pub speed_profile_energy_wh: f64,
    pub speed_profile_duration_s: f64,
    pub speed_profile_signals: ProfileSignals,
    /// The road's limit and height along the route, with [`Include::speed_profile`].
    pub road_profile: Vec<RoadPoint>,
    /// The directed edges driven, in order (all legs); for tests and diagnostics.
    #[serde(skip)]
    pub edges: Vec<u32>,
    /// The path of each leg, with [`Include::steps`].
    #[serde(skip)]
    pub paths: Vec<crate::routing::search::EdgePath>,
    /// With [`Include::steps`]: per edge of `edges`, the synthesized drive's clock and the
    /// energy spent from the route's start to the end of that edge's driven part.
    #[serde(skip)]
    pub edge_marks: Vec<EdgeMark>,
}

/// Time and energy from the route's start at the end of one of its edges.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EdgeMark {
    pub duration_s: f64,
    pub energy_wh: f64,
}

/// The answer to a [`RouteRequest`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RouteResponse {
    /// Best first, by the request's objective.
    pub routes: Vec<ScoredRoute>,
    pub waypoints: Vec<SnappedWaypoint>,
}

/// Sources × destinations, all `[lon, lat]`.
#[derive(Debug, Clone)]
pub struct MatrixRequest {
    pub sources: Vec<[f64; 2]>,
    pub destinations: Vec<[f64; 2]>,
    pub vehicle: Vehicle,
    pub driver: Driver,
    pub snap_radius_m: f64,
    /// With a battery car: the departure charge for [`MatrixResponse::reachable`].
    pub departure_soc: Option<f64>,
}

/// `durations_s[i][j]` from source `i` to destination `j` along the time-fastest path;
/// `None` where unreachable. `distances_m` is that path's length; `energies_wh` is the sum
/// of the precomputed edge energy weights (straight road plus corner and stop look-up
/// penalties, signals at the expected policy) along that same fastest path — not a full
/// synthesis, which would be too slow for a matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatrixResponse {
    pub durations_s: Vec<Vec<Option<f64>>>,
    pub distances_m: Vec<Vec<Option<f64>>>,
    pub energies_wh: Vec<Vec<Option<f64>>>,
    /// With a departure charge (battery cars): whether some path reaches the destination
    /// with the battery above empty all the way (the least-energy path, regen capped at
    /// full; not necessarily the fastest path the other matrices follow).
    pub reachable: Option<Vec<Vec<bool>>>,
    pub sources: Vec<SnappedWaypoint>,
    pub destinations: Vec<SnappedWaypoint>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bearing_ranges_wrap_round_north() {
        let north = Bearing {
            value_deg: 350.0,
            range_deg: 20.0,
        };
        assert!(north.admits(5.0));
        assert!(north.admits(330.0));
        assert!(!north.admits(320.0));
        assert!(!north.admits(15.0));
        let any = Bearing {
            value_deg: 0.0,
            range_deg: 180.0,
        };
        assert!(any.admits(180.0));
    }

    #[test]
    fn exclusions_read_and_name_their_classes() {
        let mut exclude = Exclude::default();
        assert!(exclude.is_empty());
        assert!(exclude.add("ferry") && exclude.add("toll"));
        assert!(!exclude.add("tunnel"));
        assert_eq!(exclude.key(), "toll,ferry");
    }
}

/// Most over-limit stretches a route lists; the totals count them all.
pub const MAX_OVER_LIMIT_STRETCHES: usize = 20;

/// Where a route's drive goes beyond the vehicle's torque or power envelope.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PowertrainLimits {
    /// Seconds of driving over the limits, and the road they cover.
    pub over_limit_s: f64,
    pub over_limit_m: f64,
    /// Stretches over the limits (consecutive steps make one).
    pub stretch_count: usize,
    /// The first [`MAX_OVER_LIMIT_STRETCHES`] of them, metres from the route's start.
    pub stretches: Vec<super::weights::OverLimit>,
}

impl PowertrainLimits {
    /// Adds one drive's stretches, the drive starting `start_m` into the route.
    pub fn add(&mut self, start_m: f64, stretches: &[super::weights::OverLimit]) {
        for o in stretches {
            self.over_limit_s += o.duration_s;
            self.over_limit_m += o.to_m - o.from_m;
            self.stretch_count += 1;
            if self.stretches.len() < MAX_OVER_LIMIT_STRETCHES {
                self.stretches.push(super::weights::OverLimit {
                    from_m: start_m + o.from_m,
                    to_m: start_m + o.to_m,
                    duration_s: o.duration_s,
                });
            }
        }
    }
}
