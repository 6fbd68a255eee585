//! `GET /route/v1/{profile}/{coordinates}`: OSRM's route service on ecoroute's engine.
//!
//! Which route comes first: the best by `objective`, whose default is `energy` (the
//! least-energy route first, as everywhere in ecoroute). `objective=time` ranks as OSRM
//! does, fastest first. Every route carries `energy_wh` and `ac_energy_wh`.

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, RawQuery, State};

use super::params::{
    QueryParam, invalid_query, invalid_value, parse_bool, parse_radiuses, parse_usize, split_query,
};
use super::shapes::{
    OsrmAnnotation, OsrmGeometry, OsrmIntersection, OsrmLane, OsrmLeg, OsrmLineString,
    OsrmManeuver, OsrmRoute, OsrmRouteResponse, OsrmStep, OsrmWaypoint, round_lonlat, round1,
};
use super::{ProfileParams, coordinates_from_path, snap_radius_from};
use crate::api::error::{ApiError, ErrorBody};
use crate::api::finite::FiniteJson;
use crate::api::native::routes::ObjectiveName;
use crate::api::polyline;
use crate::api::state::{AppState, Caller, InFlightPermit};
use crate::geometry::geodesy::haversine_m;
use crate::routing::{self, RouteRequest, steps};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overview {
    Simplified,
    Full,
    False,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Geometries {
    Polyline,
    Polyline6,
    GeoJson,
}

/// Which per-segment annotations a leg carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Annotations {
    pub distance: bool,
    pub duration: bool,
    pub speed: bool,
    /// Each segment's weight under the objective (time or distance only).
    pub weight: bool,
    /// The OSM node id of every geometry point.
    pub nodes: bool,
}

impl Annotations {
    fn any(self) -> bool {
        self.distance || self.duration || self.speed || self.weight || self.nodes
    }
}

/// The route service's query, read as osrm-routed reads it.
#[derive(Debug, Clone)]
pub struct RouteOptions {
    pub alternatives: usize,
    pub overview: Overview,
    pub geometries: Geometries,
    pub annotations: Annotations,
    pub radiuses: Option<Vec<Option<f64>>>,
    pub skip_waypoints: bool,
    /// `steps=true`: turn-by-turn steps in every leg.
    pub steps: bool,
    /// `language=xx`: step names from `name:xx` where tagged (ecoroute's addition).
    pub language: Option<String>,
    /// `exclude=toll,motorway,ferry`.
    pub exclude: routing::Exclude,
    /// `bearings` and `approaches`, one per coordinate (empty when neither is given).
    pub snapping: Vec<routing::WaypointSnapping>,
    /// `continue_straight=true`: no turning around at vias.
    pub continue_straight: bool,
    /// `snapping=any`: ferries are snapped to as well.
    pub snap_to_any: bool,
    pub profile: ProfileParams,
}

/// `annotations=true|false|distance,duration,speed,weight,nodes`. OSRM's `datasources`
/// is refused by name (the graph has one source of speeds, nothing to tell apart).
fn parse_annotations(param: &QueryParam) -> Result<Annotations, ApiError> {
    match param.value.as_str() {
        "true" => {
            return Ok(Annotations {
                distance: true,
                duration: true,
                speed: true,
                weight: false,
                nodes: true,
            });
        }
        "false" => return Ok(Annotations::default()),
        _ => {}
    }
    let mut annotations = Annotations::default();
    for item in param.value.split(',') {
        match item {
            "distance" => annotations.distance = true,
            "duration" => annotations.duration = true,
            "speed" => annotations.speed = true,
            "weight" => annotations.weight = true,
            "nodes" => annotations.nodes = true,
            "datasources" => {
                return Err(invalid_value(
                    "annotations: `datasources` is not supported; use distance, duration, \
                     speed, weight, nodes",
                ));
            }
            _ => {
                return Err(invalid_value(format!(
                    "annotations: `{item}` is not an annotation; use distance, duration, \
                     speed, weight, nodes"
                )));
            }
        }
    }
    Ok(annotations)
}

/// `exclude=toll,motorway`: OSRM's class exclusions.
pub fn parse_exclude(param: &QueryParam) -> Result<routing::Exclude, ApiError> {
    let names = param.value.split(',').filter(|n| !n.is_empty());
    crate::api::native::routes::parse_exclude("exclude", names)
        .map_err(|err| invalid_value(err.message))
}

/// `snapping=any|default`: whether waypoints may snap to ferries too.
pub fn parse_snapping(param: &QueryParam) -> Result<bool, ApiError> {
    match param.value.as_str() {
        "any" => Ok(true),
        "default" => Ok(false),
        other => Err(invalid_value(format!(
            "snapping: `{other}` is not default or any"
        ))),
    }
}

/// `bearings=0,20;;90,45`: per coordinate a `value,range` in degrees (value 0–360, range
/// 0–180) or nothing.
pub fn parse_bearings(
    param: &QueryParam,
    coordinates: usize,
) -> Result<Vec<Option<routing::Bearing>>, ApiError> {
    let items: Vec<&str> = param.value.split(';').collect();
    if items.len() != coordinates {
        return Err(super::params::invalid_options(format!(
            "Number of bearings ({}) does not match number of coordinates ({coordinates})",
            items.len()
        )));
    }
    items
        .into_iter()
        .map(|item| {
            if item.is_empty() {
                return Ok(None);
            }
            let parsed = item.split_once(',').and_then(|(v, r)| {
                let number = |x: &str| {
                    let plain = !x.is_empty() && x.bytes().all(|b| b.is_ascii_digit() || b == b'.');
                    plain.then(|| x.parse::<f64>().ok()).flatten()
                };
                Some((number(v)?, number(r)?))
            });
            match parsed {
                Some((value_deg, range_deg))
                    if (0.0..=360.0).contains(&value_deg) && (0.0..=180.0).contains(&range_deg) =>
                {
                    Ok(Some(routing::Bearing {
                        value_deg,
                        range_deg,
                    }))
                }
                _ => Err(invalid_value(format!(
                    "bearings: `{item}` is not `value,range` with a value in 0-360 and a \
                     range in 0-180 degrees"
                ))),
            }
        })
        .collect()
}

/// `approaches=curb;unrestricted;`: per coordinate, empty for unrestricted.
pub fn parse_approaches(
    param: &QueryParam,
    coordinates: usize,
) -> Result<Vec<routing::Approach>, ApiError> {
    let items: Vec<&str> = param.value.split(';').collect();
    if items.len() != coordinates {
        return Err(super::params::invalid_options(format!(
            "Number of approaches ({}) does not match number of coordinates ({coordinates})",
            items.len()
        )));
    }
    items
        .into_iter()
        .map(|item| match item {
            "" | "unrestricted" => Ok(routing::Approach::Unrestricted),
            "curb" => Ok(routing::Approach::Curb),
            _ => Err(invalid_value(format!(
                "approaches: `{item}` is not an approach; use curb or unrestricted"
            ))),
        })
        .collect()
}

pub fn parse_route_options(
    raw: Option<&str>,
    coordinates: usize,
    max_alternatives: usize,
) -> Result<RouteOptions, ApiError> {
    let mut options = RouteOptions {
        alternatives: 0,
        overview: Overview::Simplified,
        geometries: Geometries::Polyline,
        annotations: Annotations::default(),
        radiuses: None,
        skip_waypoints: false,
        steps: false,
        language: None,
        exclude: routing::Exclude::default(),
        snapping: Vec::new(),
        continue_straight: false,
        snap_to_any: false,
        profile: ProfileParams::default(),
    };
    let mut bearings = None;
    let mut approaches = None;
    for param in split_query(raw)? {
        match param.key.as_str() {
            "alternatives" => {
                options.alternatives = match param.value.as_str() {
                    "true" => 1,
                    "false" => 0,
                    _ => parse_usize(&param)?,
                };
                if options.alternatives > max_alternatives {
                    return Err(ApiError::too_big(format!(
                        "Requested number of alternatives is higher than current maximum \
                         ({max_alternatives})"
                    )));
                }
            }
            "overview" => {
                options.overview = match param.value.as_str() {
                    "simplified" => Overview::Simplified,
                    "full" => Overview::Full,
                    "false" => Overview::False,
                    _ => return Err(invalid_query(param.position)),
                }
            }
            "geometries" => {
                options.geometries = match param.value.as_str() {
                    "polyline" => Geometries::Polyline,
                    "polyline6" => Geometries::Polyline6,
                    "geojson" => Geometries::GeoJson,
                    _ => return Err(invalid_query(param.position)),
                }
            }
            "steps" => options.steps = parse_bool(&param)?,
            "language" => {
                let plausible = !param.value.is_empty()
                    && param.value.len() <= 8
                    && param
                        .value
                        .bytes()
                        .all(|b| b.is_ascii_alphabetic() || b == b'-');
                if !plausible {
                    return Err(invalid_query(param.position));
                }
                options.language = Some(param.value.clone());
            }
            "annotations" => options.annotations = parse_annotations(&param)?,
            "radiuses" => options.radiuses = Some(parse_radiuses(&param, coordinates)?),
            "skip_waypoints" => options.skip_waypoints = parse_bool(&param)?,
            "exclude" => options.exclude = parse_exclude(&param)?,
            "bearings" => bearings = Some(parse_bearings(&param, coordinates)?),
            "approaches" => approaches = Some(parse_approaches(&param, coordinates)?),
            "continue_straight" => {
                options.continue_straight = match param.value.as_str() {
                    "true" => true,
                    "false" | "default" => false,
                    other => {
                        return Err(invalid_value(format!(
                            "continue_straight: `{other}` is not true, false or default"
                        )));
                    }
                }
            }
            "snapping" => options.snap_to_any = parse_snapping(&param)?,
            // ecoroute issues no hints; a client that sends back what it got sends nothing
            // that could change the answer.
            "generate_hints" => {
                parse_bool(&param)?;
            }
            "hints" => {}
            _ => {
                if !options.profile.read(&param)? {
                    return Err(invalid_query(param.position));
                }
            }
        }
    }
    if bearings.is_some() || approaches.is_some() {
        options.snapping = (0..coordinates)
            .map(|i| routing::WaypointSnapping {
                bearing: bearings.as_ref().and_then(|b: &Vec<_>| b[i]),
                approach: approaches
                    .as_ref()
                    .map_or(routing::Approach::Unrestricted, |a: &Vec<_>| a[i]),
            })
            .collect();
    }
    if options.annotations.weight
        && !matches!(
            options.profile.objective,
            ObjectiveName::Time | ObjectiveName::Distance
        )
    {
        return Err(invalid_value(
            "annotations: `weight` needs objective=time or objective=distance: energy and \
             cost are not split per segment",
        ));
    }
    Ok(options)
}

/// Ramer–Douglas–Peucker in a local flat projection: OSRM's `overview=simplified` keeps
/// the shape a map at the route's own scale shows, dropping points closer than
/// `tolerance_m` to the line.
pub fn simplify(points: &[[f64; 2]], tolerance_m: f64) -> Vec<[f64; 2]> {
    if points.len() <= 2 {
        return points.to_vec();
    }
    let lat0 = points[0][1].to_radians();
    let metres_per_deg = 111_195.0;
    let xy: Vec<[f64; 2]> = points
        .iter()
        .map(|p| [p[0] * metres_per_deg * lat0.cos(), p[1] * metres_per_deg])
        .collect();
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    let mut stack = vec![(0usize, points.len() - 1)];
    while let Some((first, last)) = stack.pop() {
        let (a, b) = (xy[first], xy[last]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length2 = dx * dx + dy * dy;
        let mut worst = (0.0, first);
        for (i, p) in xy.iter().enumerate().take(last).skip(first + 1) {
            let distance = if length2 == 0.0 {
                ((p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2)).sqrt()
            } else {
                let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0);
                ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
            };
            if distance > worst.0 {
                worst = (distance, i);
            }
        }
        if worst.0 > tolerance_m {
            keep[worst.1] = true;
            stack.push((first, worst.1));
            stack.push((worst.1, last));
        }
    }
    points
        .iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

/// Tolerance of `overview=simplified`: a thousandth of the route's extent, between 0.5 and
/// 50 m, so that a short town route keeps its corners and a long one sheds its noise.
fn simplify_tolerance_m(points: &[[f64; 2]]) -> f64 {
    let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for k in 0..2 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    if !min[0].is_finite() {
        return 0.5;
    }
    (haversine_m(min, max) / 1000.0).clamp(0.5, 50.0)
}

fn geometry(points: &[[f64; 2]], options: &RouteOptions) -> Option<OsrmGeometry> {
    let points = match options.overview {
        Overview::False => return None,
        Overview::Full => points.to_vec(),
        Overview::Simplified => simplify(points, simplify_tolerance_m(points)),
    };
    Some(encode_geometry(points, options.geometries))
}

/// Points in the requested `geometries` format.
fn encode_geometry(points: Vec<[f64; 2]>, geometries: Geometries) -> OsrmGeometry {
    match geometries {
        Geometries::Polyline => OsrmGeometry::Encoded(polyline::encode(&points, 5)),
        Geometries::Polyline6 => OsrmGeometry::Encoded(polyline::encode(&points, 6)),
        Geometries::GeoJson => OsrmGeometry::GeoJson(OsrmLineString {
            coordinates: points.into_iter().map(round_lonlat).collect(),
            kind: "LineString".to_string(),
        }),
    }
}

pub fn osrm_waypoint(waypoint: &routing::SnappedWaypoint) -> OsrmWaypoint {
    OsrmWaypoint {
        hint: String::new(),
        location: round_lonlat(waypoint.location_lonlat),
        name: String::new(),
        distance: (waypoint.distance_m * 1e6).round() / 1e6,
    }
}

/// A step in OSRM's shape; `weight` as the leg's, by the objective.
fn osrm_step(
    step: &steps::RouteStep,
    objective: &routing::Objective,
    options: &RouteOptions,
    driving_side: &str,
) -> OsrmStep {
    let weight = match objective {
        routing::Objective::Energy => step.energy_wh,
        routing::Objective::Distance => step.distance_m,
        routing::Objective::Time | routing::Objective::Cost { .. } => step.duration_s,
    };
    let m = &step.maneuver;
    let text = |t: &str| (!t.is_empty()).then(|| t.to_string());
    OsrmStep {
        geometry: encode_geometry(step.geometry.clone(), options.geometries),
        maneuver: OsrmManeuver {
            location: round_lonlat(m.location),
            bearing_before: m.bearing_before,
            bearing_after: m.bearing_after,
            kind: m.kind.as_str().to_string(),
            modifier: m.modifier.map(|x| x.as_str().to_string()),
            exit: m.exit,
        },
        mode: if step.ferry { "ferry" } else { "driving" }.to_string(),
        driving_side: driving_side.to_string(),
        name: step.name.clone(),
        reference: text(&step.reference),
        destinations: text(&step.destinations),
        exits: text(&step.exits),
        intersections: step
            .intersections
            .iter()
            .map(|x| OsrmIntersection {
                location: round_lonlat(x.location),
                bearings: x.bearings.clone(),
                entry: x.entry.clone(),
                in_road: x.in_road,
                out_road: x.out_road,
                lanes: (!x.lanes.is_empty()).then(|| {
                    x.lanes
                        .iter()
                        .map(|l| OsrmLane {
                            indications: l.indications.clone(),
                            valid: l.valid,
                        })
                        .collect()
                }),
            })
            .collect(),
        weight: round1(weight),
        duration: round1(step.duration_s),
        distance: round1(step.distance_m),
        energy_wh: round1(step.energy_wh),
    }
}

fn leg(
    leg: &routing::Leg,
    annotations: Annotations,
    weight: f64,
    objective: &routing::Objective,
) -> OsrmLeg {
    let segment_weight: fn(&routing::SegmentAnnotation) -> f64 = match objective {
        routing::Objective::Distance => |a| a.distance_m,
        _ => |a| round1(a.duration_s),
    };
    let pick = |on: bool, f: fn(&routing::SegmentAnnotation) -> f64| {
        on.then(|| leg.annotations.iter().map(f).collect::<Vec<_>>())
    };
    OsrmLeg {
        steps: Vec::new(),
        weight: round1(weight),
        summary: String::new(),
        duration: round1(leg.duration_s),
        distance: round1(leg.distance_m),
        energy_wh: round1(leg.energy_wh),
        annotation: annotations.any().then(|| OsrmAnnotation {
            distance: pick(annotations.distance, |a| a.distance_m),
            duration: pick(annotations.duration, |a| round1(a.duration_s)),
            speed: pick(annotations.speed, |a| round1(a.speed_mps)),
            weight: pick(annotations.weight, segment_weight),
            nodes: annotations.nodes.then(|| leg.osm_node_ids.clone()),
        }),
    }
}

/// OSRM's leg summary: the names of the two longest named steps, in route order.
fn summary(steps: &[steps::RouteStep]) -> String {
    let mut named: Vec<(usize, &steps::RouteStep)> = steps
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.name.is_empty())
        .collect();
    named.sort_by(|a, b| b.1.distance_m.total_cmp(&a.1.distance_m));
    let mut top: Vec<(usize, &str)> = Vec::new();
    for (i, s) in named {
        if top.len() == 2 {
            break;
        }
        if !top.iter().any(|(_, n)| *n == s.name) {
            top.push((i, &s.name));
        }
    }
    top.sort_by_key(|t| t.0);
    top.iter().map(|t| t.1).collect::<Vec<_>>().join(", ")
}

fn weight_name(objective: &routing::Objective) -> &'static str {
    match objective {
        routing::Objective::Energy => "energy",
        routing::Objective::Time => "duration",
        routing::Objective::Distance => "distance",
        routing::Objective::Cost { .. } => "cost",
    }
}

/// The weight of one leg under the objective. Money is not split per leg by the engine:
/// a leg gets the route's cost in proportion to its energy.
fn leg_weight(
    objective: &routing::Objective,
    route: &routing::ScoredRoute,
    leg: &routing::Leg,
) -> f64 {
    match objective {
        routing::Objective::Energy => leg.energy_wh,
        routing::Objective::Time => leg.duration_s,
        routing::Objective::Distance => leg.distance_m,
        routing::Objective::Cost { .. } => {
            if route.legs.len() == 1 {
                route.objective_cost
            } else if route.duration_s > 0.0 {
                route.objective_cost * leg.duration_s / route.duration_s
            } else {
                0.0
            }
        }
    }
}

pub fn to_osrm_route(
    route: &routing::ScoredRoute,
    objective: &routing::Objective,
    options: &RouteOptions,
    leg_steps: &[Vec<steps::RouteStep>],
) -> OsrmRoute {
    let side = route
        .geometry
        .first()
        .map_or("right", |&p| steps::driving_side(p));
    OsrmRoute {
        legs: route
            .legs
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let mut out = leg(
                    l,
                    options.annotations,
                    leg_weight(objective, route, l),
                    objective,
                );
                if let Some(steps) = leg_steps.get(i) {
                    out.steps = steps
                        .iter()
                        .map(|s| osrm_step(s, objective, options, side))
                        .collect();
                    out.summary = summary(steps);
                }
                out
            })
            .collect(),
        weight_name: weight_name(objective).to_string(),
        geometry: geometry(&route.geometry, options),
        weight: round1(route.objective_cost),
        duration: round1(route.duration_s),
        distance: round1(route.distance_m),
        energy_wh: round1(route.energy_wh),
        ac_energy_wh: round1(route.ac_energy_wh),
    }
}

/// Routes between the coordinates (origin, vias, destination), OSRM's shape, each with its
/// energy. Coordinates are `lon,lat;lon,lat...`, `polyline(...)` or `polyline6(...)`.
#[utoipa::path(get, path = "/route/v1/{profile}/{coordinates}", tag = "osrm",
    params(
        ("profile" = String, Path, description = "Ignored, as by osrm-routed: `driving`", example = "driving"),
        ("coordinates" = String, Path, description = "`lon,lat;lon,lat...`", example = "14.5035,35.8989;14.4860,35.9110"),
        ("alternatives" = Option<String>, Query, description = "`true`, `false` or a number of alternatives besides the best"),
        ("overview" = Option<String>, Query, description = "`simplified` (default), `full` or `false`"),
        ("geometries" = Option<String>, Query, description = "`polyline` (default), `polyline6` or `geojson`"),
        ("steps" = Option<bool>, Query, description = "`true` for turn-by-turn steps in every leg (default `false`)"),
        ("language" = Option<String>, Query, description = "Step names from `name:<language>` where tagged, e.g. `en`"),
        ("annotations" = Option<String>, Query, description = "`true`, `false`, or a list of `distance`, `duration`, `speed`, `weight` (weight with objective time or distance), `nodes`"),
        ("radiuses" = Option<String>, Query, description = "Snapping radius per coordinate (`unlimited` or metres); the largest applies to all"),
        ("exclude" = Option<String>, Query, description = "Road classes to keep off: any of `toll`, `motorway`, `ferry`, comma-separated"),
        ("bearings" = Option<String>, Query, description = "Per coordinate `value,range` in degrees (or empty): snap only to a road whose direction of travel is within range"),
        ("approaches" = Option<String>, Query, description = "Per coordinate `curb` or `unrestricted` (or empty): curb arrives and departs with the point on the kerb side of traffic"),
        ("continue_straight" = Option<String>, Query, description = "`true` forbids turning around at vias; `false` or `default` (default) allows it"),
        ("snapping" = Option<String>, Query, description = "`default` snaps to roads only, `any` to ferries as well"),
        ("vehicle" = Option<String>, Query, description = "Vehicle preset or stored id (default `volt-2013`)"),
        ("driver" = Option<String>, Query, description = "Driver preset or stored id (default `typical`)"),
        ("objective" = Option<String>, Query, description = "`energy` (default), `time`, `distance` or `cost`"),
        ("signals" = Option<String>, Query, description = "`expected` (default), `worst` or `best`"),
    ),
    responses(
        (status = 200, description = "`code: Ok` and the routes, best first", body = OsrmRouteResponse),
        (status = 400, description = "OSRM error codes: InvalidUrl, InvalidQuery, InvalidValue, InvalidOptions, NoSegment, NoRoute, TooBig", body = ErrorBody),
        (status = 503, description = "Over the concurrency limit (see Retry-After)", body = ErrorBody),
        (status = 504, description = "Past the request deadline", body = ErrorBody),
    ))]
pub async fn osrm_route(
    State(state): State<AppState>,
    caller: Caller,
    permit: InFlightPermit,
    path: Result<Path<(String, String)>, PathRejection>,
    RawQuery(query): RawQuery,
) -> Result<FiniteJson<OsrmRouteResponse>, ApiError> {
    route(state, caller, Some(permit), path, query)
        .await
        .map(FiniteJson)
        .map_err(ApiError::into_osrm)
}

async fn route(
    state: AppState,
    caller: Caller,
    permit: Option<InFlightPermit>,
    path: Result<Path<(String, String)>, PathRejection>,
    query: Option<String>,
) -> Result<OsrmRouteResponse, ApiError> {
    let coordinates = coordinates_from_path("route", path)?;
    if coordinates.len() < 2 {
        return Err(super::params::invalid_options(
            "Number of coordinates needs to be at least two.",
        ));
    }
    let limits = &state.limits;
    if coordinates.len() - 2 > limits.max_vias {
        return Err(ApiError::too_big(format!(
            "{} via points given, at most {} are allowed",
            coordinates.len() - 2,
            limits.max_vias
        )));
    }
    let options =
        parse_route_options(query.as_deref(), coordinates.len(), limits.max_alternatives)?;
    let (vehicle, driver) = options.profile.resolve(&state, &caller).await?;
    let mut request = RouteRequest::new(coordinates, vehicle, driver);
    request.objective = options.profile.objective()?;
    request.signals = options.profile.signals()?;
    request.alternatives = options.alternatives;
    request.snap_radius_m = snap_radius_from(limits, options.radiuses.as_deref())?;
    request.exclude = options.exclude;
    request.snapping = options.snapping.clone();
    request.continue_straight = options.continue_straight;
    request.snap_to_any = options.snap_to_any;
    if options.annotations.nodes && state.engine.graph().shape_osm_id.is_empty() {
        return Err(invalid_value(
            "annotations: `nodes` needs a graph with OSM node ids: rebuild it with `ecoroute \
             build`",
        ));
    }
    request.include = routing::Include {
        geometry: options.overview != Overview::False,
        annotations: options.annotations.any(),
        events: false,
        speed_profile: false,
        breakdown: false,
        steps: options.steps,
    };
    let engine = state.engine.clone();
    let objective = request.objective;
    let language = options.language.clone();
    let want_steps = options.steps;
    let (response, all_steps) = state
        .run_blocking(permit, move || {
            let response = engine.route(&request)?;
            let all_steps: Vec<Vec<Vec<steps::RouteStep>>> = if want_steps {
                let step_request = steps::StepRequest {
                    language: language.as_deref(),
                };
                response
                    .routes
                    .iter()
                    .map(|r| {
                        steps::route_steps(engine.graph(), r, &response.waypoints, step_request)
                    })
                    .collect()
            } else {
                Vec::new()
            };
            Ok::<_, routing::RoutingError>((response, all_steps))
        })
        .await?
        .map_err(ApiError::from)?;
    Ok(OsrmRouteResponse {
        code: "Ok".to_string(),
        routes: response
            .routes
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let steps = all_steps.get(i).map_or(&[][..], |s| s.as_slice());
                to_osrm_route(r, &objective, &options, steps)
            })
            .collect(),
        waypoints: (!options.skip_waypoints)
            .then(|| response.waypoints.iter().map(osrm_waypoint).collect()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::error::ErrorCode;

    #[test]
    fn options_default_as_osrm_and_read_every_supported_parameter() {
        let options = parse_route_options(None, 2, 5).unwrap();
        assert_eq!(options.alternatives, 0);
        assert_eq!(options.overview, Overview::Simplified);
        assert_eq!(options.geometries, Geometries::Polyline);
        let options = parse_route_options(
            Some(
                "alternatives=3&overview=full&geometries=polyline6&steps=false\
                 &annotations=distance,duration,speed&vehicle=volt-2013&objective=time",
            ),
            2,
            5,
        )
        .unwrap();
        assert_eq!(options.alternatives, 3);
        assert_eq!(options.overview, Overview::Full);
        assert_eq!(options.geometries, Geometries::Polyline6);
        assert!(options.annotations.distance && options.annotations.speed);
        assert_eq!(options.profile.vehicle.as_deref(), Some("volt-2013"));
        assert_eq!(
            parse_route_options(Some("alternatives=true"), 2, 5)
                .unwrap()
                .alternatives,
            1
        );
    }

    #[test]
    fn bad_options_get_osrm_codes() {
        let code = |q: &str| parse_route_options(Some(q), 2, 3).unwrap_err().code;
        assert_eq!(code("alternatives=9"), ErrorCode::TooBig);
        assert_eq!(code("alternatives=x"), ErrorCode::InvalidQuery);
        assert_eq!(code("overview=some"), ErrorCode::InvalidQuery);
        assert_eq!(code("geometries=wkt"), ErrorCode::InvalidQuery);
        assert_eq!(code("steps=yes"), ErrorCode::InvalidQuery);
        assert_eq!(code("language=e%20n"), ErrorCode::InvalidQuery);
        assert_eq!(code("annotations=datasources"), ErrorCode::InvalidValue);
        assert_eq!(code("frobnicate=1"), ErrorCode::InvalidQuery);
        assert_eq!(code("radiuses=5"), ErrorCode::InvalidOptions);
        assert_eq!(code("objective=cheapest"), ErrorCode::InvalidQuery);
        assert_eq!(code("exclude=toll,bridge"), ErrorCode::InvalidValue);
        assert_eq!(code("bearings=90,10"), ErrorCode::InvalidOptions);
        assert_eq!(code("bearings=90,10;361,10"), ErrorCode::InvalidValue);
        assert_eq!(code("bearings=90;"), ErrorCode::InvalidValue);
        assert_eq!(code("approaches=curb"), ErrorCode::InvalidOptions);
        assert_eq!(code("approaches=curb;side"), ErrorCode::InvalidValue);
        assert_eq!(code("continue_straight=1"), ErrorCode::InvalidValue);
        assert_eq!(code("snapping=road"), ErrorCode::InvalidValue);
        assert_eq!(code("annotations=weight"), ErrorCode::InvalidValue);
        assert_eq!(code("annotations=distance,pace"), ErrorCode::InvalidValue);
    }

    #[test]
    fn navigation_options_are_read_per_coordinate() {
        let options = parse_route_options(
            Some(
                "exclude=toll,ferry&bearings=90,20;&approaches=;curb&continue_straight=true\
                 &snapping=any&annotations=weight,distance&objective=time",
            ),
            2,
            3,
        )
        .unwrap();
        assert!(options.exclude.toll && options.exclude.ferry && !options.exclude.motorway);
        assert_eq!(options.exclude.key(), "toll,ferry");
        assert_eq!(options.snapping.len(), 2);
        assert_eq!(
            options.snapping[0].bearing,
            Some(routing::Bearing {
                value_deg: 90.0,
                range_deg: 20.0
            })
        );
        assert_eq!(
            options.snapping[0].approach,
            routing::Approach::Unrestricted
        );
        assert_eq!(options.snapping[1].bearing, None);
        assert_eq!(options.snapping[1].approach, routing::Approach::Curb);
        assert!(options.continue_straight && options.snap_to_any);
        assert!(options.annotations.weight && options.annotations.distance);
        assert!(!options.annotations.duration);
        let plain = parse_route_options(None, 2, 3).unwrap();
        assert!(plain.snapping.is_empty() && plain.exclude.is_empty());
    }

    #[test]
    fn simplify_keeps_ends_and_corners_and_drops_collinear_points() {
        let line = [
            [14.0, 35.0],
            [14.0005, 35.0],
            [14.001, 35.0],
            [14.001, 35.001],
        ];
        let simple = simplify(&line, 1.0);
        assert_eq!(simple, vec![[14.0, 35.0], [14.001, 35.0], [14.001, 35.001]]);
        assert_eq!(simplify(&line[..2], 1.0), line[..2].to_vec());
    }
}
