//! [`RouteEngine`]: snapping, candidate search, scoring and ranking on one road graph.

use std::collections::HashSet;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use crate::geometry::geodesy::{bearing_deg, haversine_m};
use crate::graph::snap::{Snap, SnapError, SnapIndex};
use crate::graph::{NO_EDGE, RoadGraph, edge_flags};
use crate::powertrain::{EnergyAccumulator, Powertrain, Vehicle};
use crate::synth::Driver;
use crate::vocab::LonLat;

use super::cache::ByteLru;
use super::cch::query::{CchSpace, SpacePool};
use super::cch::table::{self, Buckets, PayloadSource, TableMetric};
use super::cch::{Cch, Metric, alternatives, query};
use super::costing::{self, CostingFactory, DISTANCE_METRIC, Excluding, KeyedCosting, TIME_METRIC};
use super::error::RoutingError;
use super::reach::ReachSpace;
use super::score::{DriveMemo, ScoreContext, score_route_with};
use super::search::{self, AlternativeCriteria, EdgePath, Endpoint, SearchSpace, Weighting};
use super::steps;
use super::types::{
    Approach, CandidateKind, Exclude, MAX_ALTERNATIVES, MAX_MATRIX_CELLS, MAX_PROFILE_INTERVAL_S,
    MAX_VIAS, MIN_PROFILE_INTERVAL_S, MatrixOptions, MatrixRequest, MatrixResponse, NearestRequest,
    Objective, RouteRequest, RouteResponse, Savings, ScoredRoute, SignalPolicy, SnappedWaypoint,
    WaypointSnapping,
};
use super::weights::{
    DistanceWeighting, EnergyProfile, ProfileCost, ProfileWeighting, TimeWeighting, TurnTable,
    edge_rise_m,
};

/// Radius of [`RouteEngine::nearest`].
pub const NEAREST_RADIUS_M: f64 = 1000.0;
/// Two waypoints whose snapped locations are closer than this are the same place.
const SAME_PLACE_M: f64 = 1.0;
/// Bytes of energy profiles kept per engine (one per vehicle and driver asked for; a
/// malta profile is about 2 MB).
pub const PROFILE_CACHE_BYTES: usize = 64 << 20;
/// Bytes of customized metrics kept per engine besides the pinned time and distance
/// metrics (a malta metric is about 10 MB).
pub const METRIC_CACHE_BYTES: usize = 256 << 20;
/// Graphs up to this many edges get the reference via-edge alternatives when the
/// hierarchy's via nodes give none (Monaco has 4 086 edges, malta 55 100).
const WIDER_ALTERNATIVES_MAX_EDGES: usize = 20_000;
/// Bytes of destination buckets kept for row-by-row matrices (1000 malta destinations
/// take about 10 MB).
pub const BUCKET_CACHE_BYTES: usize = 64 << 20;
/// How many nearest roads snapping looks at, so a ferry line nearest to a point does not
/// hide the road beside it.
const SNAP_ROADS: usize = 4;
/// How many it looks at when a filter (exclude, bearings, approaches) refused those.
const SNAP_ROADS_FILTERED: usize = 64;
/// How far the error of a point with no road within its radius looks for the nearest.
const NEAREST_BEYOND_M: f64 = 50_000.0;

/// Routes, matrices and nearest-road queries on one graph. Shareable across threads.
pub struct RouteEngine {
    graph: Arc<RoadGraph>,
    snap: SnapIndex,
    turns: TurnTable,
    cch: Cch,
    profiles: ByteLru<EnergyProfile>,
    metrics: ByteLru<Metric>,
    tables: ByteLru<TableMetric>,
    /// Destination buckets of recent matrices: a matrix job asks row by row against the
    /// same destinations.
    buckets: ByteLru<Buckets>,
    spaces: SpacePool,
    /// Memory for isochrone and reachability searches, reused across requests.
    reach_spaces: Mutex<Vec<ReachSpace>>,
}

impl std::fmt::Debug for RouteEngine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RouteEngine")
            .field("nodes", &self.graph.num_nodes())
            .field("edges", &self.graph.num_edges())
            .field("turns", &self.turns.len())
            .field("hierarchy_arcs", &self.cch.num_arcs())
            .finish()
    }
}

/// A graph the engine can route on: something to route on, and arrays that fit together
/// (the same check a graph file gets when it is read, for graphs assembled in memory).
fn check_graph(g: &RoadGraph) -> Result<(), String> {
    let (n, m) = (g.num_nodes(), g.num_edges());
    if n == 0 || m == 0 {
        return Err(format!("{n} nodes and {m} edges: nothing to route on"));
    }
    g.validate()
}

pub(super) fn invalid(field: &'static str, reason: impl Into<String>) -> RoutingError {
    RoutingError::InvalidParameter {
        field,
        reason: reason.into(),
    }
}

fn check_coordinate(index: usize, [lon, lat]: [f64; 2]) -> Result<(), RoutingError> {
    match LonLat::new(lon, lat).problem() {
        Some(problem) => Err(RoutingError::InvalidCoordinate {
            index,
            lon,
            lat,
            reason: problem.reason(),
        }),
        None => Ok(()),
    }
}

/// Per source, per target: `(time s, distance m, energy Wh)`, `None` where unreachable.
pub(super) type TableRows = Vec<Vec<Option<(f64, f64, f64)>>>;

/// A snapped waypoint with the endpoints the search starts or ends at (both directions
/// of a two-way road).
#[derive(Debug, Clone)]
pub(super) struct Snapped {
    pub(super) waypoint: SnappedWaypoint,
    pub(super) endpoints: Vec<Endpoint>,
}

/// The scored candidates of one request, before ranking.
struct Gathered {
    candidates: Vec<Candidate>,
    scored: Vec<ScoredRoute>,
    waypoints: Vec<SnappedWaypoint>,
}

/// Points snapped once ([`RouteEngine::snap_points`]) for matrices that share them.
#[derive(Debug, Clone)]
pub struct SnappedPoints(Vec<Snapped>);

impl SnappedPoints {
    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// One candidate: a path per leg and the searches that found it.
struct Candidate {
    legs: Vec<EdgePath>,
    kinds: Vec<CandidateKind>,
}

impl Candidate {
    fn edges(&self) -> Vec<u32> {
        self.legs
            .iter()
            .flat_map(|p| p.edges.iter().copied())
            .collect()
    }
}

/// Length of `a` driven on edges that `b` also drives.
fn shared_length_m(graph: &RoadGraph, a: &[EdgePath], b: &HashSet<u32>) -> f64 {
    a.iter()
        .flat_map(|p| p.driven_fractions())
        .filter(|(e, _, _)| b.contains(e))
        .map(|(e, from, to)| f64::from(graph.edge_length_m[e as usize]) * (to - from))
        .sum()
}

fn path_length_m(graph: &RoadGraph, legs: &[EdgePath]) -> f64 {
    legs.iter().map(|p| p.length_m(graph)).sum()
}

impl RouteEngine {
    /// Prepares routing on `graph`: checks it, builds the snapping index and the turn
    /// table (angles and radii of every turn).
    pub fn new(graph: Arc<RoadGraph>) -> Result<Self, RoutingError> {
        check_graph(&graph).map_err(|reason| RoutingError::InvalidGraph { reason })?;
        let snap = SnapIndex::new(&graph);
        let turns = TurnTable::new(&graph);
        let started = std::time::Instant::now();
        let cch = Cch::new(&graph);
        tracing::info!(
            edges = graph.num_edges(),
            arcs = cch.num_arcs(),
            elimination_tree_height = cch.elimination_tree_height(),
            ms = started.elapsed().as_secs_f64() * 1e3,
            "contraction hierarchy topology built"
        );
        let engine = Self {
            graph,
            snap,
            turns,
            cch,
            profiles: ByteLru::new(PROFILE_CACHE_BYTES),
            metrics: ByteLru::new(METRIC_CACHE_BYTES),
            tables: ByteLru::new(METRIC_CACHE_BYTES),
            buckets: ByteLru::new(BUCKET_CACHE_BYTES),
            spaces: SpacePool::for_this_machine(),
            reach_spaces: Mutex::new(Vec::new()),
        };
        // Time and distance serve every request: customized now and pinned.
        let g = &*engine.graph;
        engine.metric(TIME_METRIC, true, &engine.time_weighting());
        engine.metric(DISTANCE_METRIC, true, &DistanceWeighting { graph: g });
        Ok(engine)
    }

    pub fn cch(&self) -> &Cch {
        &self.cch
    }

    pub(super) fn time_weighting(&self) -> TimeWeighting<'_> {
        TimeWeighting {
            graph: &self.graph,
            turns: &self.turns,
        }
    }

    /// The customized metric of `weighting`, cached under `key` (which must name the
    /// weighting exactly).
    pub fn metric<W: Weighting>(&self, key: &str, pinned: bool, weighting: &W) -> Arc<Metric> {
        let built = self.metrics.get_or_try_build::<std::convert::Infallible>(
            key,
            pinned,
            || {
                let started = std::time::Instant::now();
                let metric = self.cch.customize(&self.graph, weighting);
                // The key holds the whole vehicle and driver: log its kind and length.
                tracing::info!(
                    metric = key.split(' ').next().unwrap_or(key),
                    key_bytes = key.len(),
                    ms = started.elapsed().as_secs_f64() * 1e3,
                    "customized"
                );
                Ok(metric)
            },
            Metric::bytes,
        );
        match built {
            Ok(m) => m,
            Err(never) => match never {},
        }
    }

    /// Cached metrics (built or being built), for tests and metrics.
    pub fn cached_metrics(&self) -> usize {
        self.metrics.len()
    }

    pub fn graph(&self) -> &Arc<RoadGraph> {
        &self.graph
    }

    pub fn snap_index(&self) -> &SnapIndex {
        &self.snap
    }

    pub fn turn_table(&self) -> &TurnTable {
        &self.turns
    }

    /// The energy weights of a vehicle and driver, built on first use and cached.
    pub fn profile(
        &self,
        vehicle: &Vehicle,
        driver: &Driver,
    ) -> Result<Arc<EnergyProfile>, RoutingError> {
        let key = profile_key(vehicle, driver)?;
        self.profiles.get_or_try_build(
            &key,
            false,
            || EnergyProfile::build(&self.graph, &self.turns, vehicle, driver),
            EnergyProfile::bytes,
        )
    }

    pub(super) fn with_space<T>(&self, f: impl FnOnce(&mut CchSpace) -> T) -> T {
        self.spaces.with(&self.cch, f)
    }

    /// Snaps `lonlat` to the nearest road within `radius_m` that `filter` admits: both
    /// directions of a two-way road, or the ones its bearing and approach allow.
    pub(super) fn snap_one(
        &self,
        index: usize,
        lonlat: [f64; 2],
        radius_m: f64,
        filter: &SnapFilter,
    ) -> Result<Snapped, RoutingError> {
        check_coordinate(index, lonlat)?;
        let g = &*self.graph;
        let mut refused = Refused::default();
        // Few roads are looked at first; a filter that refuses them all widens the look.
        for roads in [SNAP_ROADS, SNAP_ROADS_FILTERED] {
            let snaps = match self
                .snap
                .snap_candidates(g, LonLat::from(lonlat), radius_m, roads)
            {
                Ok(snaps) => snaps,
                Err(SnapError::NothingWithin { .. }) => {
                    return Err(RoutingError::NoSegment {
                        index,
                        max_distance_m: radius_m,
                        detail: self.nearest_beyond(lonlat, radius_m),
                    });
                }
                Err(SnapError::InvalidCoordinate { .. }) => {
                    return Err(RoutingError::InvalidCoordinate {
                        index,
                        lon: lonlat[0],
                        lat: lonlat[1],
                        reason: "outside the valid range",
                    });
                }
                Err(SnapError::InvalidMaxDistance(d)) => {
                    return Err(invalid(
                        "snap_radius_m",
                        format!("{d} is not a positive distance"),
                    ));
                }
            };
            let admitted: Vec<_> = snaps
                .iter()
                .filter(|s| filter.admits(g, lonlat, s, &mut refused))
                .collect();
            if let Some(first) = admitted.first() {
                return Ok(snapped_on(g, lonlat, first, &admitted));
            }
            let roads_seen = snaps
                .iter()
                .enumerate()
                .filter(|&(i, s)| i == 0 || snaps[i - 1].edge != g.edge_reverse[s.edge as usize])
                .count();
            if roads_seen < roads {
                break; // every road within the radius was looked at
            }
        }
        Err(RoutingError::NoSegment {
            index,
            max_distance_m: radius_m,
            detail: refused.detail(filter),
        })
    }

    /// "; the nearest road is 340 m away": said when nothing lies within the radius. When
    /// a road the build dropped as disconnected lies within it, that is said first.
    fn nearest_beyond(&self, lonlat: [f64; 2], radius_m: f64) -> String {
        let road =
            |what: &str| match self
                .snap
                .snap(&self.graph, LonLat::from(lonlat), NEAREST_BEYOND_M)
            {
                Ok(s) => format!(
                    "the nearest {what} is {:.0} m away (a larger radius reaches it)",
                    s.distance_m.max(radius_m)
                ),
                Err(_) => format!("there is no {what} within {} km", NEAREST_BEYOND_M / 1000.0),
            };
        match self.snap.nearest_dropped_m(LonLat::from(lonlat), radius_m) {
            Some(d) => format!(
                "; the nearest road, {d:.0} m away, is not connected to the rest of the network \
                 (the graph keeps only its largest connected part); {}",
                road("connected road")
            ),
            None => format!("; {}", road("road")),
        }
    }

    /// Where `lonlat` snaps and the endpoints a search starts or ends at there.
    pub fn snap_point(
        &self,
        index: usize,
        lonlat: [f64; 2],
        radius_m: f64,
    ) -> Result<(SnappedWaypoint, Vec<Endpoint>), RoutingError> {
        self.snap_one(index, lonlat, radius_m, &SnapFilter::default())
            .map(|s| (s.waypoint, s.endpoints))
    }

    /// Runs `f` with a reach search space from the pool (made on first use).
    pub fn with_reach_space<T>(&self, f: impl FnOnce(&mut ReachSpace) -> T) -> T {
        let taken = self
            .reach_spaces
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .pop();
        let mut space = taken.unwrap_or_else(|| ReachSpace::new(self.graph.num_edges()));
        let out = f(&mut space);
        self.reach_spaces
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push(space);
        out
    }

    /// The endpoints a search starts or ends at for `lonlat` (the nearest drivable road
    /// within `radius_m`, both directions of a two-way road).
    pub fn endpoints(
        &self,
        lonlat: [f64; 2],
        radius_m: f64,
    ) -> Result<Vec<Endpoint>, RoutingError> {
        self.snap_one(0, lonlat, radius_m, &SnapFilter::default())
            .map(|s| s.endpoints)
    }

    /// The turn table's time weighting (what `Fastest` minimises).
    pub fn fastest_weighting(&self) -> TimeWeighting<'_> {
        self.time_weighting()
    }

    /// Up to `k` nearest roads to a point (one entry per road, nearest first), within
    /// [`NEAREST_RADIUS_M`].
    pub fn nearest(&self, at: LonLat, k: usize) -> Result<Vec<SnappedWaypoint>, RoutingError> {
        self.nearest_with(&NearestRequest {
            at,
            number: k,
            ..NearestRequest::default()
        })
    }

    /// Up to `req.number` nearest roads the filters admit (OSRM's `/nearest` with
    /// `radiuses`, `bearings`, `approaches`, `exclude` and `snapping`): one entry per road,
    /// nearest first, unless a bearing or a curb approach picks a direction, which the
    /// entry then is.
    pub fn nearest_with(&self, req: &NearestRequest) -> Result<Vec<SnappedWaypoint>, RoutingError> {
        let lonlat = req.at.to_array();
        check_coordinate(0, lonlat)?;
        let radius_m = req.radius_m.unwrap_or(NEAREST_RADIUS_M);
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return Err(invalid(
                "radiuses",
                format!("{radius_m} is not a positive distance"),
            ));
        }
        let g = &*self.graph;
        let filter = SnapFilter {
            exclude: req.exclude,
            any: req.snap_to_any,
            waypoint: req.snapping,
        };
        let directed = req.snapping.bearing.is_some() || req.snapping.approach == Approach::Curb;
        let wanted = req.number.max(1);
        // Both directions of each road come back; a filter may refuse some, so look wider.
        let look = if directed || filter.exclude != Exclude::default() {
            (4 * wanted).max(SNAP_ROADS_FILTERED)
        } else {
            2 * wanted
        };
        let snaps = self
            .snap
            .snap_candidates(g, req.at, radius_m, look)
            .map_err(|_| RoutingError::NoSegment {
                index: 0,
                max_distance_m: radius_m,
                detail: self.nearest_beyond(lonlat, radius_m),
            })?;
        let mut refused = Refused::default();
        let out: Vec<SnappedWaypoint> = snaps
            .iter()
            .filter(|s| filter.admits(g, lonlat, s, &mut refused))
            .filter(|s| {
                let twin = g.edge_reverse[s.edge as usize];
                directed || twin == NO_EDGE || s.edge < twin
            })
            .take(wanted)
            .map(|s| SnappedWaypoint {
                input_lonlat: lonlat,
                location_lonlat: s.point_lonlat,
                distance_m: s.distance_m,
                edge: s.edge,
                offset_m: s.offset_m,
            })
            .collect();
        if out.is_empty() {
            return Err(RoutingError::NoSegment {
                index: 0,
                max_distance_m: radius_m,
                detail: refused.detail(&filter),
            });
        }
        Ok(out)
    }

    pub(super) fn check_request(&self, req: &RouteRequest) -> Result<(), RoutingError> {
        if req.waypoints.len() < 2 {
            return Err(RoutingError::TooFewWaypoints {
                got: req.waypoints.len(),
            });
        }
        if req.waypoints.len() - 2 > MAX_VIAS {
            return Err(RoutingError::TooManyVias {
                requested: req.waypoints.len() - 2,
                max: MAX_VIAS,
            });
        }
        if req.alternatives > MAX_ALTERNATIVES {
            return Err(RoutingError::TooManyAlternatives {
                requested: req.alternatives,
                max: MAX_ALTERNATIVES,
            });
        }
        for (i, &w) in req.waypoints.iter().enumerate() {
            check_coordinate(i, w)?;
        }
        if !(req.snap_radius_m.is_finite() && req.snap_radius_m > 0.0) {
            return Err(invalid(
                "snap_radius_m",
                format!("{} is not a positive distance", req.snap_radius_m),
            ));
        }
        if let Some(soc) = req.departure_soc
            && !(soc.is_finite() && soc > 0.0 && soc <= 1.0)
        {
            return Err(invalid("departure_soc", format!("{soc} is not in (0, 1]")));
        }
        if !(MIN_PROFILE_INTERVAL_S..=MAX_PROFILE_INTERVAL_S).contains(&req.profile_interval_s) {
            return Err(invalid(
                "speed_profile_interval_s",
                format!(
                    "{} is not in [{MIN_PROFILE_INTERVAL_S}, {MAX_PROFILE_INTERVAL_S}] s",
                    req.profile_interval_s
                ),
            ));
        }
        if let SignalPolicy::Expected { stop_probability } = req.signals
            && !(stop_probability.is_finite() && (0.0..=1.0).contains(&stop_probability))
        {
            return Err(invalid(
                "stop_probability",
                format!("{stop_probability} is not in [0, 1]"),
            ));
        }
        if let Objective::Cost {
            price_per_kwh,
            price_per_litre,
            value_of_time_per_hour,
        } = req.objective
        {
            for (field, v) in [
                ("price_per_kwh", price_per_kwh),
                ("price_per_litre", price_per_litre),
                ("value_of_time_per_hour", value_of_time_per_hour),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(invalid(field, format!("{v} must be a non-negative number")));
                }
            }
        }
        req.vehicle
            .validate()
            .map_err(|e| invalid("vehicle", e.to_string()))?;
        req.driver
            .validate()
            .map_err(|e| invalid("driver", e.to_string()))?;
        Ok(())
    }

    pub(super) fn snap_all(
        &self,
        points: &[[f64; 2]],
        radius_m: f64,
        offset: usize,
    ) -> Result<Vec<Snapped>, RoutingError> {
        self.snap_all_with(points, radius_m, offset, &[])
    }

    /// [`RouteEngine::snap_all`], point `i` through `filters[i]` (the default filter
    /// where `filters` is shorter).
    fn snap_all_with(
        &self,
        points: &[[f64; 2]],
        radius_m: f64,
        offset: usize,
        filters: &[SnapFilter],
    ) -> Result<Vec<Snapped>, RoutingError> {
        points
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let filter = filters.get(i).copied().unwrap_or_default();
                self.snap_one(offset + i, p, radius_m, &filter)
            })
            .collect()
    }

    /// The request's waypoints, each snapped with its bearing and approach.
    fn snap_request(&self, req: &RouteRequest) -> Result<Vec<Snapped>, RoutingError> {
        if !req.snapping.is_empty() && req.snapping.len() != req.waypoints.len() {
            return Err(invalid(
                "snapping",
                format!(
                    "{} bearings or approaches for {} waypoints",
                    req.snapping.len(),
                    req.waypoints.len()
                ),
            ));
        }
        req.waypoints
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let filter = SnapFilter {
                    exclude: req.exclude,
                    any: req.snap_to_any,
                    waypoint: req.snapping.get(i).copied().unwrap_or_default(),
                };
                self.snap_one(i, p, req.snap_radius_m, &filter)
            })
            .collect()
    }

    /// One best path per leg under `w` (customized as `metric`). With
    /// `continue_straight`, the best legs that leave every via on the edge they arrived on.
    pub(super) fn legs_under<W: Weighting>(
        &self,
        (metric, w): (&Metric, &W),
        snapped: &[Snapped],
        space: &mut CchSpace,
        continue_straight: bool,
    ) -> Result<Vec<EdgePath>, RoutingError> {
        if continue_straight && snapped.len() > 2 {
            return self.legs_straight_through((metric, w), snapped, space);
        }
        snapped
            .windows(2)
            .enumerate()
            .map(|(i, pair)| {
                query::shortest_path(
                    &self.cch,
                    metric,
                    &self.graph,
                    w,
                    space,
                    &pair[0].endpoints,
                    &pair[1].endpoints,
                )
                .ok_or(RoutingError::Unreachable {
                    from_index: i,
                    to_index: i + 1,
                })
            })
            .collect()
    }

    /// The cheapest legs with no turning around at a via: a dynamic programme over the
    /// directions each via is passed in (the same endpoint ends one leg and starts the
    /// next), so a via on a two-way road costs up to four queries per leg.
    fn legs_straight_through<W: Weighting>(
        &self,
        (metric, w): (&Metric, &W),
        snapped: &[Snapped],
        space: &mut CchSpace,
    ) -> Result<Vec<EdgePath>, RoutingError> {
        type Best = Option<(f64, Vec<EdgePath>)>;
        let mut best: Vec<Best> = snapped[0]
            .endpoints
            .iter()
            .map(|_| Some((0.0, Vec::new())))
            .collect();
        for (k, pair) in snapped.windows(2).enumerate() {
            let (sources, targets) = (&pair[0].endpoints, &pair[1].endpoints);
            let mut next: Vec<Best> = vec![None; targets.len()];
            for (source, so_far) in sources.iter().zip(&best) {
                let Some((cost, legs)) = so_far else {
                    continue;
                };
                for (target, slot) in targets.iter().zip(next.iter_mut()) {
                    let Some(path) = query::shortest_path(
                        &self.cch,
                        metric,
                        &self.graph,
                        w,
                        space,
                        std::slice::from_ref(source),
                        std::slice::from_ref(target),
                    ) else {
                        continue;
                    };
                    let total = cost + path.cost;
                    if slot.as_ref().is_none_or(|(b, _)| total < *b) {
                        let mut legs = legs.clone();
                        legs.push(path);
                        *slot = Some((total, legs));
                    }
                }
            }
            if next.iter().all(Option::is_none) {
                return Err(RoutingError::Unreachable {
                    from_index: k,
                    to_index: k + 1,
                });
            }
            best = next;
        }
        best.into_iter()
            .flatten()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, legs)| legs)
            .ok_or(RoutingError::Unreachable {
                from_index: 0,
                to_index: snapped.len() - 1,
            })
    }

    /// The buckets of `targets` for a matrix of profile `profile_id`, reused while the
    /// same destinations come back (a fleet job's rows).
    fn destination_buckets<W: Weighting>(
        &self,
        profile_id: &str,
        table: &TableMetric,
        time_w: &W,
        payload: &MatrixPayload<'_>,
        targets: Vec<Vec<Endpoint>>,
    ) -> Arc<Buckets> {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for set in &targets {
            set.len().hash(&mut h);
            for t in set {
                (t.edge, t.fraction.to_bits()).hash(&mut h);
            }
        }
        let key = format!("buckets {profile_id} {} {:x}", targets.len(), h.finish());
        let build = || Buckets::new(&self.cch, table, &self.graph, time_w, payload, &targets);
        let cached = self
            .buckets
            .get_or_try_build::<std::convert::Infallible>(
                &key,
                false,
                || Ok(build()),
                Buckets::bytes,
            )
            .unwrap_or_else(|never| match never {});
        if cached.destinations == targets {
            cached
        } else {
            // A hash collision: never answer for other destinations.
            Arc::new(build())
        }
    }

    /// The best path and up to `want` via-node alternatives under `w`.
    fn alternatives<W: Weighting>(
        &self,
        (metric, w): (&Metric, &W),
        space: &mut CchSpace,
        sources: &[Endpoint],
        targets: &[Endpoint],
        want: usize,
    ) -> Vec<EdgePath> {
        let criteria = AlternativeCriteria::default();
        let found = alternatives::alternative_candidates(
            &self.cch,
            metric,
            &self.graph,
            w,
            space,
            sources,
            targets,
            want,
            &criteria,
        );
        if want == 0 || found.len() != 1 || self.graph.num_edges() > WIDER_ALTERNATIVES_MAX_EDGES {
            return found;
        }
        // Via nodes are the nodes both elimination-tree walks reach; on a small graph the
        // walks are short (Monaco's tree is 72 high) and can offer none. The reference
        // via-edge search looks wider and costs well under a millisecond at this size.
        let mut reference = SearchSpace::new(self.graph.num_edges());
        let wider = search::alternative_candidates(
            &self.graph,
            w,
            &mut reference,
            sources,
            targets,
            want,
            &criteria,
        );
        if wider.len() > found.len() {
            wider
        } else {
            found
        }
    }

    fn objective_cost(objective: &Objective, r: &ScoredRoute) -> f64 {
        match *objective {
            Objective::Energy => r.energy_wh,
            Objective::Time => r.duration_s,
            Objective::Distance => r.distance_m,
            Objective::Cost {
                price_per_kwh,
                price_per_litre,
                value_of_time_per_hour,
            } => {
                let energy = match r.fuel {
                    Some(f) => f.litres * price_per_litre,
                    None => r.ac_energy_wh / 1000.0 * price_per_kwh,
                };
                energy + r.duration_s / 3600.0 * value_of_time_per_hour
            }
        }
    }

    /// Ranked routes for `req`: the best by its objective and up to `req.alternatives`
    /// others, each synthesized and scored. Snap → cost → search → merge → score → rank.
    pub fn route(&self, req: &RouteRequest) -> Result<RouteResponse, RoutingError> {
        let Gathered {
            candidates,
            scored,
            waypoints,
        } = self.gather(req)?;
        let routes = rank(&self.graph, req, &candidates, scored);
        Ok(RouteResponse { routes, waypoints })
    }

    /// Every candidate path of `req`, synthesized and scored, unranked (each with the
    /// kinds of search that found it): what [`RouteEngine::route`] ranks. On its own it
    /// measures how well the search weights agree with the scored drives
    /// (tests/it/energy_agreement.rs).
    pub fn scored_candidates(&self, req: &RouteRequest) -> Result<Vec<ScoredRoute>, RoutingError> {
        Ok(self.gather(req)?.scored)
    }

    /// Snap → cost → search → merge → score.
    fn gather(&self, req: &RouteRequest) -> Result<Gathered, RoutingError> {
        self.check_request(req)?;
        let snapped = self.snap_waypoints(req)?;
        let profile_id = profile_key(&req.vehicle, &req.driver)?;
        let profile = self.profile(&req.vehicle, &req.driver)?;
        let factory = CostingFactory {
            graph: &self.graph,
            turns: &self.turns,
            profile: &profile,
            profile_id: &profile_id,
            policy: req.signals,
            money: costing::money_rates(&req.vehicle, &req.objective),
            exclude: req.exclude,
        };
        let searches = self.customized(factory.all());
        let objective = costing::objective_kind(&req.objective, factory.money.is_some());
        let found = self.search_candidates(req, objective, &searches, &snapped)?;
        let candidates = merge_identical(found);
        let waypoints: Vec<SnappedWaypoint> = snapped.iter().map(|s| s.waypoint).collect();
        let scored = self.score_candidates(req, &candidates, &waypoints)?;
        Ok(Gathered {
            candidates,
            scored,
            waypoints,
        })
    }

    /// Snaps every waypoint; two consecutive ones at the same place are refused.
    fn snap_waypoints(&self, req: &RouteRequest) -> Result<Vec<Snapped>, RoutingError> {
        let snapped = self.snap_request(req)?;
        for (i, pair) in snapped.windows(2).enumerate() {
            let (a, b) = (&pair[0].waypoint, &pair[1].waypoint);
            if haversine_m(a.location_lonlat, b.location_lonlat) < SAME_PLACE_M {
                return Err(RoutingError::IdenticalWaypoints {
                    from_index: i,
                    to_index: i + 1,
                });
            }
        }
        Ok(snapped)
    }

    /// Each costing with its customized metric (cached, customized on first use).
    fn customized<'a>(
        &self,
        costings: Vec<KeyedCosting<'a>>,
    ) -> Vec<(KeyedCosting<'a>, Arc<Metric>)> {
        costings
            .into_iter()
            .map(|c| {
                let metric = self.metric(&c.metric_key, c.pinned, &c.costing);
                (c, metric)
            })
            .collect()
    }

    /// The candidate paths: one per searched kind (per leg), and with alternatives asked
    /// for on a two-waypoint route, the objective's via-node alternatives instead of its
    /// single path (the first of them is that path).
    fn search_candidates(
        &self,
        req: &RouteRequest,
        objective: CandidateKind,
        searches: &[(KeyedCosting<'_>, Arc<Metric>)],
        snapped: &[Snapped],
    ) -> Result<Vec<(CandidateKind, Vec<EdgePath>)>, RoutingError> {
        let search_of = |kind: CandidateKind| {
            searches
                .iter()
                .find(|(c, _)| c.kind == kind)
                .map(|(c, m)| (&**m, &c.costing))
        };
        self.with_space(|space| {
            let mut found: Vec<(CandidateKind, Vec<EdgePath>)> = Vec::new();
            let mut searched_objective = false;
            // Via-node alternatives on the objective's own weights (two waypoints only,
            // as OSRM does).
            if req.alternatives > 0
                && snapped.len() == 2
                && let Some(own) = search_of(objective)
            {
                // A few spares: scoring may rank some out or find them too similar.
                let want = req.alternatives + 2;
                let (s, t) = (&snapped[0].endpoints, &snapped[1].endpoints);
                let alts = self.alternatives(own, space, s, t, want);
                if alts.is_empty() {
                    return Err(RoutingError::Unreachable {
                        from_index: 0,
                        to_index: 1,
                    });
                }
                for (i, p) in alts.into_iter().enumerate() {
                    let kind = if i == 0 {
                        objective
                    } else {
                        CandidateKind::Alternative
                    };
                    found.push((kind, vec![p]));
                }
                searched_objective = true;
                // The energy weights only approximate the synthesized drive, so for the
                // energy and cost objectives the time metric's alternatives are candidates
                // too: the scoring, not the weights, decides which saves energy.
                if objective != CandidateKind::Fastest
                    && let Some(time) = search_of(CandidateKind::Fastest)
                {
                    let by_time = self.alternatives(time, space, s, t, want);
                    for p in by_time.into_iter().skip(1) {
                        found.push((CandidateKind::Alternative, vec![p]));
                    }
                }
            }
            for (c, metric) in searches {
                if searched_objective && c.kind == objective {
                    continue;
                }
                let legs =
                    self.legs_under((metric, &c.costing), snapped, space, req.continue_straight)?;
                found.push((c.kind, legs));
            }
            Ok(found)
        })
    }

    /// Drives every candidate in simulation and scores it (in parallel; drives shared
    /// between candidates are synthesized once).
    fn score_candidates(
        &self,
        req: &RouteRequest,
        candidates: &[Candidate],
        waypoints: &[SnappedWaypoint],
    ) -> Result<Vec<ScoredRoute>, RoutingError> {
        let departure_soc = req.departure_soc.unwrap_or(match &req.vehicle.powertrain {
            Powertrain::Electric(e) => e.battery.initial_soc,
            Powertrain::Combustion(_) => 1.0,
        });
        let fresh = match &req.vehicle.powertrain {
            Powertrain::Electric(_) => {
                EnergyAccumulator::with_initial_soc(&req.vehicle, departure_soc)
            }
            Powertrain::Combustion(_) => EnergyAccumulator::new(&req.vehicle),
        }
        .map_err(|e| invalid("vehicle", e.to_string()))?;
        let ctx = ScoreContext {
            graph: &self.graph,
            vehicle: &req.vehicle,
            driver: &req.driver,
            fresh: &fresh,
            departure_soc,
            policy: req.signals,
            include: req.include,
            profile_interval_s: req.profile_interval_s,
            charge_at: &[],
        };
        let memo = DriveMemo::default();
        candidates
            .par_iter()
            .map(|c| {
                let mut r = score_route_with(&ctx, &c.legs, waypoints, &memo)?;
                let mut kinds = c.kinds.clone();
                kinds.sort();
                r.kinds = kinds;
                r.objective_cost = Self::objective_cost(&req.objective, &r);
                Ok(r)
            })
            .collect()
    }

    /// `(time, distance, energy)` from every source set to every target set along the
    /// time-fastest path that keeps off `exclude`: the matrix's bucket table (energy: the
    /// profile's edge energies with the height potential added back, signals at the
    /// expected policy).
    pub(super) fn fastest_table(
        &self,
        vehicle: &Vehicle,
        driver: &Driver,
        exclude: Exclude,
        source_sets: &[Vec<Endpoint>],
        targets: Vec<Vec<Endpoint>>,
    ) -> Result<TableRows, RoutingError> {
        let mut profile_id = profile_key(vehicle, driver)?;
        if !exclude.is_empty() {
            profile_id = format!("{profile_id} exclude={}", exclude.key());
        }
        let profile = self.profile(vehicle, driver)?;
        let g = &*self.graph;
        let time_w = Excluding::new(g, exclude, self.time_weighting());
        let payload = MatrixPayload {
            graph: g,
            energy: ProfileWeighting {
                graph: g,
                turns: &self.turns,
                profile: &profile,
                policy: SignalPolicy::default(),
                cost: ProfileCost::Energy,
            },
            potential_wh_per_m: profile.potential_wh_per_m,
        };
        let table = self
            .tables
            .get_or_try_build::<std::convert::Infallible>(
                &format!("table {profile_id}"),
                false,
                || {
                    let started = std::time::Instant::now();
                    let t = self.cch.customize_table(g, &time_w, &payload);
                    tracing::info!(
                        metric = "time with distance and energy",
                        ms = started.elapsed().as_secs_f64() * 1e3,
                        "customized"
                    );
                    Ok(t)
                },
                TableMetric::bytes,
            )
            .unwrap_or_else(|never| match never {});
        let buckets = self.destination_buckets(&profile_id, &table, &time_w, &payload, targets);
        Ok(
            table::rows(&self.cch, &table, &time_w, &payload, &buckets, source_sets)
                .into_iter()
                .map(|row| {
                    row.into_iter()
                        .map(|c| c.map(|(t, [d, e])| (t, d, e)))
                        .collect()
                })
                .collect(),
        )
    }

    /// Time, distance and energy from every source to every destination along the
    /// time-fastest path (see [`MatrixResponse`]).
    pub fn matrix(&self, req: &MatrixRequest) -> Result<MatrixResponse, RoutingError> {
        self.matrix_with(req, &MatrixOptions::default())
    }

    /// [`RouteEngine::matrix`] with each point snapped by its bearing and approach (and to
    /// ferries with `snap_to_any`), as route waypoints are.
    pub fn matrix_with(
        &self,
        req: &MatrixRequest,
        snapping: &MatrixOptions,
    ) -> Result<MatrixResponse, RoutingError> {
        self.check_matrix(req, req.destinations.len())?;
        for (what, given, points) in [
            ("sources", &snapping.sources, &req.sources),
            ("destinations", &snapping.destinations, &req.destinations),
        ] {
            if !given.is_empty() && given.len() != points.len() {
                return Err(invalid(
                    "snapping",
                    format!(
                        "{} bearings or approaches for {} {what}",
                        given.len(),
                        points.len()
                    ),
                ));
            }
        }
        let filters = |given: &[WaypointSnapping], n: usize| -> Vec<SnapFilter> {
            (0..n)
                .map(|i| SnapFilter {
                    exclude: snapping.exclude,
                    any: snapping.snap_to_any,
                    waypoint: given.get(i).copied().unwrap_or_default(),
                })
                .collect()
        };
        let sources = self.snap_all_with(
            &req.sources,
            req.snap_radius_m,
            0,
            &filters(&snapping.sources, req.sources.len()),
        )?;
        let destinations = self.snap_all_with(
            &req.destinations,
            req.snap_radius_m,
            req.sources.len(),
            &filters(&snapping.destinations, req.destinations.len()),
        )?;
        self.matrix_between(req, snapping.exclude, &sources, &destinations)
    }

    /// Snaps `points` once for many matrices to them ([`RouteEngine::matrix_to`]); errors
    /// number the points from `first_index`, as the same points after that many sources
    /// would be numbered in a [`MatrixRequest`].
    pub fn snap_points(
        &self,
        points: &[[f64; 2]],
        radius_m: f64,
        first_index: usize,
    ) -> Result<SnappedPoints, RoutingError> {
        self.snap_all(points, radius_m, first_index)
            .map(SnappedPoints)
    }

    /// [`RouteEngine::matrix`] from `req`'s sources to `destinations`, snapped before (a
    /// matrix job's rows share them); `req.destinations` is not read.
    pub fn matrix_to(
        &self,
        req: &MatrixRequest,
        destinations: &SnappedPoints,
    ) -> Result<MatrixResponse, RoutingError> {
        self.check_matrix(req, destinations.0.len())?;
        let sources = self.snap_all(&req.sources, req.snap_radius_m, 0)?;
        self.matrix_between(req, Exclude::default(), &sources, &destinations.0)
    }

    fn check_matrix(&self, req: &MatrixRequest, destinations: usize) -> Result<(), RoutingError> {
        let cells = req.sources.len().saturating_mul(destinations);
        if cells > MAX_MATRIX_CELLS {
            return Err(RoutingError::MatrixTooBig {
                sources: req.sources.len(),
                destinations,
                max_cells: MAX_MATRIX_CELLS,
            });
        }
        if req.sources.is_empty() || destinations == 0 {
            return Err(RoutingError::TooFewWaypoints { got: cells });
        }
        if !(req.snap_radius_m.is_finite() && req.snap_radius_m > 0.0) {
            return Err(invalid(
                "snap_radius_m",
                format!("{} is not a positive distance", req.snap_radius_m),
            ));
        }
        req.vehicle
            .validate()
            .map_err(|e| invalid("vehicle", e.to_string()))?;
        req.driver
            .validate()
            .map_err(|e| invalid("driver", e.to_string()))?;
        Ok(())
    }

    fn matrix_between(
        &self,
        req: &MatrixRequest,
        exclude: Exclude,
        sources: &[Snapped],
        destinations: &[Snapped],
    ) -> Result<MatrixResponse, RoutingError> {
        let source_sets: Vec<Vec<Endpoint>> = sources.iter().map(|s| s.endpoints.clone()).collect();
        let targets: Vec<Vec<Endpoint>> =
            destinations.iter().map(|d| d.endpoints.clone()).collect();
        let rows = self.fastest_table(
            &req.vehicle,
            &req.driver,
            exclude,
            &source_sets,
            targets.clone(),
        )?;
        let pick = |k: usize| -> Vec<Vec<Option<f64>>> {
            rows.iter()
                .map(|row| {
                    row.iter()
                        .map(|c| {
                            c.map(|(t, d, e)| match k {
                                0 => t,
                                1 => d,
                                _ => e,
                            })
                        })
                        .collect()
                })
                .collect()
        };
        let reachable = match (req.departure_soc, &req.vehicle.powertrain) {
            (Some(soc), Powertrain::Electric(_)) => {
                if !(soc.is_finite() && soc > 0.0 && soc <= 1.0) {
                    return Err(invalid("departure_soc", format!("{soc} is not in (0, 1]")));
                }
                Some(
                    source_sets
                        .par_iter()
                        .map(|s| {
                            self.reachable_targets(
                                &req.vehicle,
                                &req.driver,
                                exclude,
                                (soc, 0.0),
                                s,
                                &targets,
                            )
                        })
                        .collect::<Result<Vec<_>, _>>()?,
                )
            }
            _ => None,
        };
        Ok(MatrixResponse {
            reachable,
            durations_s: pick(0),
            distances_m: pick(1),
            energies_wh: pick(2),
            sources: sources.iter().map(|s| s.waypoint).collect(),
            destinations: destinations.iter().map(|s| s.waypoint).collect(),
        })
    }
}

/// What a waypoint may snap to: not an excluded class, not a ferry (unless `any`), and a
/// direction its bearing and approach admit.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SnapFilter {
    exclude: Exclude,
    any: bool,
    waypoint: WaypointSnapping,
}

/// Why the snaps looked at were refused, for the error when none is left.
#[derive(Debug, Default)]
struct Refused {
    ferry: bool,
    excluded: bool,
    bearing: bool,
    approach: bool,
}

impl Refused {
    fn detail(&self, filter: &SnapFilter) -> String {
        let mut why = Vec::new();
        if self.ferry {
            why.push("ferries (snapping=any snaps to them)".to_string());
        }
        if self.excluded {
            why.push(format!("exclude={}", filter.exclude.key()));
        }
        if let (true, Some(b)) = (self.bearing, filter.waypoint.bearing) {
            why.push(format!("bearing {},{}", b.value_deg, b.range_deg));
        }
        if self.approach {
            why.push("approach=curb".to_string());
        }
        if why.is_empty() {
            String::new()
        } else {
            format!("; the roads within it are refused by {}", why.join(" and "))
        }
    }
}

impl SnapFilter {
    fn admits(&self, g: &RoadGraph, input: [f64; 2], s: &Snap, refused: &mut Refused) -> bool {
        if !self.any && g.has_flag(s.edge, edge_flags::FERRY) {
            refused.ferry = true;
            return false;
        }
        if self.exclude.excludes(g, s.edge) {
            refused.excluded = true;
            return false;
        }
        let (a, b) = segment_at(g, s.edge, s.offset_m);
        if let Some(bearing) = self.waypoint.bearing
            && !bearing.admits(bearing_deg(a, b))
        {
            refused.bearing = true;
            return false;
        }
        // Curb: on a two-way road, the direction that has the point on the side traffic
        // keeps to (a one-way road is driven as it goes).
        // A point on the road itself has no kerb side: both directions stay.
        if self.waypoint.approach == Approach::Curb
            && g.edge_reverse[s.edge as usize] != NO_EDGE
            && s.distance_m > CURB_SIDE_MIN_M
        {
            let cross = cross_z(a, b, input);
            let keep_left = steps::driving_side(input) == "left";
            let on_curb = if keep_left { cross > 0.0 } else { cross < 0.0 };
            if !on_curb {
                refused.approach = true;
                return false;
            }
        }
        true
    }
}

/// A point nearer a two-way road than this lies on it: `approaches=curb` cannot pick a
/// side, so it keeps both directions rather than snapping to another road.
const CURB_SIDE_MIN_M: f64 = 1.0;

/// The shape segment of `edge` that holds `offset_m`, in the edge's direction.
fn segment_at(g: &RoadGraph, edge: u32, offset_m: f64) -> ([f64; 2], [f64; 2]) {
    let shape = g.edge_shape(edge);
    let mut along_m = 0.0;
    for w in shape.windows(2) {
        let length_m = haversine_m(w[0], w[1]);
        if along_m + length_m >= offset_m && length_m > 0.0 {
            return (w[0], w[1]);
        }
        along_m += length_m;
    }
    match shape {
        [.., a, b] => (*a, *b),
        _ => ([0.0; 2], [0.0; 2]),
    }
}

/// The z of `(b - a) × (p - a)` in a local flat frame: positive when `p` is left of the
/// line from `a` to `b`.
fn cross_z(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let cos_lat = a[1].to_radians().cos();
    let (bx, by) = ((b[0] - a[0]) * cos_lat, b[1] - a[1]);
    let (px, py) = ((p[0] - a[0]) * cos_lat, p[1] - a[1]);
    bx * py - by * px
}

/// The waypoint on the first admitted snap, with every admitted direction of that road.
fn snapped_on(g: &RoadGraph, input: [f64; 2], first: &Snap, admitted: &[&Snap]) -> Snapped {
    let twin = g.edge_reverse[first.edge as usize];
    let mut endpoints = Vec::with_capacity(2);
    for s in admitted {
        if s.edge == first.edge || (twin != NO_EDGE && s.edge == twin) {
            let len = f64::from(g.edge_length_m[s.edge as usize]);
            let fraction = if len > 0.0 {
                (s.offset_m / len).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if !endpoints.iter().any(|p: &Endpoint| p.edge == s.edge) {
                endpoints.push(Endpoint {
                    edge: s.edge,
                    fraction,
                });
            }
        }
    }
    Snapped {
        waypoint: SnappedWaypoint {
            input_lonlat: input,
            location_lonlat: first.point_lonlat,
            distance_m: first.distance_m,
            edge: first.edge,
            offset_m: first.offset_m,
        },
        endpoints,
    }
}

/// The key of a vehicle and driver in the profile and metric caches.
/// Merges identical paths, keeping every kind that found them.
fn merge_identical(found: Vec<(CandidateKind, Vec<EdgePath>)>) -> Vec<Candidate> {
    let mut candidates: Vec<Candidate> = Vec::new();
    for (kind, legs) in found {
        let edges: Vec<u32> = legs.iter().flat_map(|p| p.edges.iter().copied()).collect();
        match candidates.iter_mut().find(|c| c.edges() == edges) {
            Some(c) => {
                if !c.kinds.contains(&kind) {
                    c.kinds.push(kind);
                }
            }
            None => candidates.push(Candidate {
                legs,
                kinds: vec![kind],
            }),
        }
    }
    candidates
}

/// Ranks the scored candidates, keeps the best and up to `req.alternatives` others that
/// differ enough, and fills each one's savings against the fastest. A route the battery
/// completes comes before one it cannot (the least energy means nothing when the car
/// stops half-way), then the objective, time, distance and the edge sequence
/// (deterministic).
fn rank(
    g: &RoadGraph,
    req: &RouteRequest,
    candidates: &[Candidate],
    scored: Vec<ScoredRoute>,
) -> Vec<ScoredRoute> {
    let fastest = scored
        .iter()
        .zip(candidates)
        .find(|(_, c)| c.kinds.contains(&CandidateKind::Fastest))
        .map(|(r, _)| (r.energy_wh, r.duration_s));
    let mut order: Vec<usize> = (0..scored.len()).collect();
    let edges: Vec<Vec<u32>> = candidates.iter().map(Candidate::edges).collect();
    let stranded = |r: &ScoredRoute| r.battery.as_ref().is_some_and(|b| !b.feasible);
    order.sort_by(|&a, &b| {
        let (ra, rb) = (&scored[a], &scored[b]);
        stranded(ra)
            .cmp(&stranded(rb))
            .then(ra.objective_cost.total_cmp(&rb.objective_cost))
            .then(ra.duration_s.total_cmp(&rb.duration_s))
            .then(ra.distance_m.total_cmp(&rb.distance_m))
            .then(edges[a].cmp(&edges[b]))
    });
    let Some(&best) = order.first() else {
        return Vec::new();
    };
    let criteria = AlternativeCriteria::default();
    let best_cost = scored[best].objective_cost;
    let mut chosen: Vec<usize> = Vec::new();
    let mut chosen_sets: Vec<HashSet<u32>> = Vec::new();
    for &i in &order {
        if chosen.len() > req.alternatives {
            break;
        }
        if !chosen.is_empty() {
            if best_cost > 0.0 && scored[i].objective_cost > criteria.max_stretch * best_cost {
                continue;
            }
            let len = path_length_m(g, &candidates[i].legs).max(1e-9);
            let too_similar = chosen_sets.iter().any(|set| {
                shared_length_m(g, &candidates[i].legs, set) / len > criteria.max_sharing
            });
            if too_similar {
                continue;
            }
        }
        chosen_sets.push(edges[i].iter().copied().collect());
        chosen.push(i);
    }
    let mut scored: Vec<Option<ScoredRoute>> = scored.into_iter().map(Some).collect();
    chosen
        .into_iter()
        .filter_map(|i| scored[i].take())
        .map(|mut r| {
            if let Some((energy, duration)) = fastest {
                let saved = energy - r.energy_wh;
                r.savings_vs_fastest = Savings {
                    energy_wh: saved,
                    duration_s: duration - r.duration_s,
                    energy_percent: if energy.abs() > 1e-9 {
                        100.0 * saved / energy
                    } else {
                        0.0
                    },
                };
            }
            r
        })
        .collect()
}

fn profile_key(vehicle: &Vehicle, driver: &Driver) -> Result<String, RoutingError> {
    serde_json::to_string(&(vehicle, driver)).map_err(|e| invalid("vehicle", e.to_string()))
}

/// What a matrix cell reports besides time: the length, and the energy (the potential
/// added back) along the time-fastest path.
struct MatrixPayload<'a> {
    graph: &'a RoadGraph,
    energy: ProfileWeighting<'a>,
    potential_wh_per_m: f64,
}

impl PayloadSource for MatrixPayload<'_> {
    fn edge(&self, edge: u32) -> [f64; 2] {
        [
            f64::from(self.graph.edge_length_m[edge as usize]),
            self.energy.edge_cost(edge) + self.potential_wh_per_m * edge_rise_m(self.graph, edge),
        ]
    }

    fn turn(&self, from: u32, to: u32) -> [f64; 2] {
        [0.0, self.energy.turn_cost(from, to).unwrap_or(0.0)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::routing::testgraph::grid_graph;

    #[test]
    fn a_graph_whose_arrays_do_not_fit_is_refused() {
        assert!(RouteEngine::new(Arc::new(grid_graph(3, 3))).is_ok());
        let empty = RouteEngine::new(Arc::new(RoadGraph::default()));
        assert!(matches!(empty, Err(RoutingError::InvalidGraph { .. })));
        let mut g = grid_graph(3, 3);
        g.edge_speed_kmh.pop();
        match RouteEngine::new(Arc::new(g)) {
            Err(RoutingError::InvalidGraph { reason }) => {
                assert!(reason.contains("edge_speed_kmh"), "{reason}")
            }
            other => panic!("{:?}", other.map(|_| ())),
        }
        let mut g = grid_graph(3, 3);
        g.edge_reverse[0] = 1_000_000;
        assert!(matches!(
            RouteEngine::new(Arc::new(g)),
            Err(RoutingError::InvalidGraph { .. })
        ));
    }
}
