//! `POST /v1/routes`: ranked routes with their energy, time and events.

use std::collections::BTreeMap;

use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::profiles::{ProfileRef, resolve_driver, resolve_vehicle};
use crate::api::coords::check_lonlat;
use crate::api::error::{ApiError, ErrorBody};
use crate::api::extract::ApiJson;
use crate::api::finite::FiniteJson;
use crate::api::polyline;
use crate::api::state::{AppState, Caller, InFlightPermit, Limits};
use crate::routing::{self, RouteRequest, RoutingError};

/// What "best" means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveName {
    /// Least DC energy (fuel energy for a combustion car).
    #[default]
    Energy,
    Time,
    Distance,
    /// Money: energy at `weights.price_per_kwh` (AC, wall energy) or per litre of fuel,
    /// plus time at `weights.value_of_time_per_hour`.
    Cost,
}

/// Weights of the `cost` objective; required with it.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CostWeights {
    #[serde(default)]
    pub price_per_kwh: f64,
    #[serde(default)]
    pub price_per_litre: f64,
    #[serde(default)]
    pub value_of_time_per_hour: f64,
}

/// How traffic signals are treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SignalsName {
    /// Every signal is red.
    Worst,
    /// Every signal is green.
    Best,
    /// Each signal stops the car with `stop_probability` (default 0.5).
    #[default]
    Expected,
}

/// How the route geometry is returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum GeometryFormat {
    /// A GeoJSON LineString.
    #[default]
    Geojson,
    /// An encoded polyline with 6 decimals (OSRM's `polyline6`).
    Polyline6,
    /// No geometry.
    None,
}

/// What to include in each route.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct IncludeSpec {
    pub geometry: GeometryFormat,
    /// Per-segment distance, duration and speed in each leg.
    pub annotations: bool,
    /// Samples (t, s, v) of the synthesized speed profile, and the road profile (speed
    /// limit and height over distance) to read them against.
    pub speed_profile: bool,
    /// The corners with their positions, angles, radii and speeds.
    pub corners: bool,
    /// The stops with their positions, kinds and probabilities.
    pub stops: bool,
    /// DC energy by cause.
    pub breakdown: bool,
    /// Turn-by-turn steps in each leg (OSRM's maneuvers, with each step's energy).
    pub steps: bool,
}

impl Default for IncludeSpec {
    fn default() -> Self {
        Self {
            geometry: GeometryFormat::Geojson,
            annotations: false,
            speed_profile: false,
            corners: true,
            stops: true,
            breakdown: true,
            steps: false,
        }
    }
}

/// A route request. Coordinates are `[lon, lat]`.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "origin": [14.5035, 35.8989], "destination": [14.4860, 35.9110],
    "vehicle": "volt-2013", "driver": "typical", "objective": "energy", "alternatives": 2
}))]
pub struct RoutesRequest {
    #[schema(value_type = Vec<f64>)]
    pub origin: [f64; 2],
    #[schema(value_type = Vec<f64>)]
    pub destination: [f64; 2],
    /// Points to pass through in order (the drive stops at each).
    #[serde(default)]
    #[schema(value_type = Vec<Vec<f64>>)]
    pub vias: Vec<[f64; 2]>,
    /// Preset name (default `volt-2013`), stored profile id, or inline parameters.
    #[serde(default)]
    pub vehicle: Option<ProfileRef>,
    /// Preset name (default `typical`), stored profile id, or inline parameters.
    #[serde(default)]
    pub driver: Option<ProfileRef>,
    #[serde(default)]
    pub objective: ObjectiveName,
    #[serde(default)]
    pub weights: Option<CostWeights>,
    /// Sample interval of `include.speed_profile`, seconds (default 1, 0.1 to 10).
    #[serde(default)]
    pub speed_profile_interval_s: Option<f64>,
    /// Alternatives wanted besides the best route.
    #[serde(default)]
    pub alternatives: u32,
    #[serde(default)]
    pub signals: SignalsName,
    /// Stop probability at a signal under `expected` (default 0.5).
    #[serde(default)]
    pub stop_probability: Option<f64>,
    /// State of charge at departure, 0 to 1 (default: the vehicle's).
    #[serde(default)]
    pub departure_soc: Option<f64>,
    /// How far a coordinate may be from a road (default: the server's).
    #[serde(default)]
    pub snap_radius_m: Option<f64>,
    /// Road classes to keep off: any of `toll`, `motorway`, `ferry` (OSRM's `exclude`).
    #[serde(default)]
    pub avoid: Vec<String>,
    #[serde(default)]
    pub include: IncludeSpec,
    /// Plan the charging stops the trip needs (battery cars): one route, least total time
    /// (driving plus charging), with `charging_stops`.
    #[serde(default)]
    pub charging: Option<ChargingSpec>,
}

/// Charging options of a route request.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ChargingSpec {
    /// The state of charge to keep at every stop and at the destination, in [0, 1).
    pub min_soc: f64,
    /// What a stop charges to at most, above `min_soc` (default 0.8).
    #[serde(default)]
    pub target_soc: Option<f64>,
    /// A cap on the charging power, kW (the station's and the car's limits apply too).
    #[serde(default)]
    pub max_power_kw: Option<f64>,
}

/// A planned charging stop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ChargingStop {
    pub station: ChargingStation,
    /// Metres from the route's start.
    pub at_m: f64,
    pub arrival_soc: f64,
    pub departure_soc: f64,
    /// DC energy into the battery.
    pub energy_charged_wh: f64,
    pub charging_time_s: f64,
}

/// A charging station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ChargingStation {
    /// `node/<id>` or `way/<id>` (the OSM extract), `geojson:<id>` (a stations file).
    pub id: String,
    pub name: String,
    pub operator: String,
    /// Where the station is mapped.
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    /// Where the route stops for it on the road.
    #[schema(value_type = Vec<f64>)]
    pub road_location: [f64; 2],
    /// The power planned with, kW: the most any socket gives, or 11 kW when untagged.
    pub power_kw: f64,
    /// Whether the power is tagged (false: the 11 kW assumption).
    pub power_tagged: bool,
}

/// What charging did on a route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ChargingSummary {
    /// Included in the route's `duration_s`.
    pub charging_time_s: f64,
    pub driving_time_s: f64,
    pub stations_considered: u64,
    /// Why no plan keeps the battery above `min_soc` (the route is then the ordinary one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The synthesized drive used more energy than planned, so the plan was made again
    /// with the leg energies scaled up.
    pub replanned: bool,
    /// The driven charge still dips below `min_soc` at a stop or the destination.
    pub below_min_soc: bool,
}

/// A GeoJSON LineString of `[lon, lat]` points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LineString {
    /// Always `LineString`.
    #[serde(rename = "type")]
    pub kind: String,
    #[schema(value_type = Vec<Vec<f64>>)]
    pub coordinates: Vec<[f64; 2]>,
}

impl LineString {
    pub fn new(coordinates: Vec<[f64; 2]>) -> Self {
        Self {
            kind: "LineString".to_string(),
            coordinates,
        }
    }
}

/// A route geometry: a GeoJSON LineString, or a `polyline6` string.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum Geometry {
    GeoJson(LineString),
    Encoded(String),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Fuel {
    pub litres: f64,
    pub co2_kg: f64,
}

/// Where a route's synthesized drive asks more torque or power than the vehicle has.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PowertrainLimits {
    /// Seconds of driving over the limits, and the road they cover (m).
    pub over_limit_s: f64,
    pub over_limit_m: f64,
    /// Stretches over the limits (consecutive steps make one).
    pub stretch_count: u64,
    /// The first 20 stretches, metres from the route's start.
    pub stretches: Vec<OverLimitStretch>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OverLimitStretch {
    pub from_m: f64,
    pub to_m: f64,
    pub duration_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Savings {
    /// Energy saved against the fastest candidate (negative: this route uses more).
    pub energy_wh: f64,
    /// Time saved against the fastest (negative: slower).
    pub duration_s: f64,
    pub energy_percent: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SegmentAnnotation {
    pub distance_m: f64,
    pub duration_s: f64,
    pub speed_mps: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Leg {
    pub distance_m: f64,
    pub duration_s: f64,
    pub energy_wh: f64,
    /// One per geometry segment, with `include.annotations`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub annotations: Option<Vec<SegmentAnnotation>>,
    /// With `include.annotations`: the OSM node id of every geometry point of the leg
    /// (one more than `annotations`; a snapped waypoint between nodes stands for the node
    /// before it at the start and after it at the end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub osm_node_ids: Option<Vec<i64>>,
    /// With `include.steps`: from the depart to the arrive, each with its maneuver.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<Vec<Step>>,
}

/// What the driver does where a step starts (OSRM's maneuver).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Maneuver {
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    /// `depart`, `arrive`, `turn`, `new name`, `continue`, `merge`, `on ramp`, `off ramp`,
    /// `fork`, `end of road`, `roundabout`, `rotary`, `roundabout turn`, `exit roundabout`, `exit rotary`,
    /// `notification`.
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modifier: Option<String>,
    /// The exit taken at a roundabout or rotary.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exit: Option<u32>,
    pub bearing_before: f64,
    pub bearing_after: f64,
}

/// One turn-by-turn step: from its maneuver to the next one. Durations are the
/// synthesized drive's, so a leg's steps add up to the leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Step {
    pub distance_m: f64,
    pub duration_s: f64,
    pub energy_wh: f64,
    pub name: String,
    #[serde(rename = "ref", default, skip_serializing_if = "String::is_empty")]
    pub reference: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub destinations: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub exits: String,
    /// `driving` or `ferry`.
    pub mode: String,
    pub maneuver: Maneuver,
    /// In `include.geometry`'s format; absent with `none`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<Geometry>,
}

fn to_step(step: &routing::steps::RouteStep, include: &IncludeSpec) -> Step {
    let m = &step.maneuver;
    Step {
        distance_m: step.distance_m,
        duration_s: step.duration_s,
        energy_wh: step.energy_wh,
        name: step.name.clone(),
        reference: step.reference.clone(),
        destinations: step.destinations.clone(),
        exits: step.exits.clone(),
        mode: if step.ferry { "ferry" } else { "driving" }.to_string(),
        maneuver: Maneuver {
            location: m.location,
            kind: m.kind.as_str().to_string(),
            modifier: m.modifier.map(|x| x.as_str().to_string()),
            exit: m.exit,
            bearing_before: m.bearing_before,
            bearing_after: m.bearing_after,
        },
        geometry: match include.geometry {
            GeometryFormat::Geojson => {
                Some(Geometry::GeoJson(LineString::new(step.geometry.clone())))
            }
            GeometryFormat::Polyline6 => {
                Some(Geometry::Encoded(polyline::encode(&step.geometry, 6)))
            }
            GeometryFormat::None => None,
        },
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Corner {
    /// Metres from the route's start.
    pub at_m: f64,
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    /// Signed heading change: positive left, negative right.
    pub angle_deg: f64,
    pub radius_m: f64,
    pub speed_mps: f64,
    /// `intersection` (a turn) or `curve` (along a road).
    pub source: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Stop {
    pub at_m: f64,
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    /// `stop`, `give_way`, `traffic_signals`, ... or `waypoint` (a via).
    pub kind: String,
    /// 1 for stop signs and vias, the signal policy's for signals, 0 for `give_way`,
    /// `mini_roundabout` and `level_crossing` (a slow zone to 15 km/h over 10 m).
    pub stop_probability: f64,
}

/// One sample of the synthesized drive. With `grade` and `lat_accel_mps2`, the samples
/// re-simulate (`ecoroute cycle`, columns `time_s,speed_mps,grade,lat_accel_mps2`) to
/// `speed_profile_energy_wh`, within 0.5 % at a 0.1 s interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ProfileSample {
    pub t_s: f64,
    pub s_m: f64,
    pub v_mps: f64,
    /// Rise over run of the road at the sample.
    #[serde(default)]
    pub grade: f64,
    /// Lateral acceleration at the sample (curvature × v²), m/s².
    #[serde(default)]
    pub lat_accel_mps2: f64,
    /// Curvature of the path driven, 1/m.
    #[serde(default)]
    pub curvature_per_m: f64,
    /// Power drawn from the battery (or the fuel's power) over the step ending here, W;
    /// negative while regen charges.
    #[serde(default)]
    pub power_w: f64,
}

/// The road at a point along the route: its limit up to the next point and its height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RoadProfilePoint {
    /// Metres from the route's start, as the speed profile's `s_m`.
    pub s_m: f64,
    /// Height of the road (SRTM, smoothed along the road); null on a graph built
    /// without elevation.
    pub elevation_m: Option<f64>,
    /// The speed limit (the graph's speed for the road) from here to the next point.
    pub speed_limit_mps: f64,
}

/// One ranked route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Route {
    /// 1 for the best by the objective.
    pub rank: u32,
    /// The searches that found it: `fastest`, `shortest`, `energy`, `cost`, `alternative`.
    pub kinds: Vec<String>,
    pub distance_m: f64,
    pub duration_s: f64,
    /// DC energy at the battery (fuel energy for a combustion car).
    pub energy_wh: f64,
    /// AC (wall) energy; 0 for a combustion car.
    pub ac_energy_wh: f64,
    pub wh_per_km: f64,
    pub fuel: Option<Fuel>,
    /// State of charge at arrival (battery cars); 0 when the battery runs empty on the way.
    pub arrival_soc: Option<f64>,
    /// False when the battery cannot complete the route (see `empty_at_m`); always true
    /// for a combustion car.
    #[serde(default = "yes")]
    pub feasible: bool,
    /// Metres from the start where the battery runs empty, on a route it cannot complete.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub empty_at_m: Option<f64>,
    /// Lowest state of charge along the drive (battery cars) and where it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_soc: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_soc_at_m: Option<f64>,
    /// Regen energy a full battery could not take on a descent (Wh; battery cars).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regen_wasted_wh: Option<f64>,
    /// Where the drive asks more torque or power than the vehicle has (steep climbs, hard
    /// accelerations uphill): the energy there is computed as asked, so a route with
    /// stretches here is one the car drives more slowly than synthesized.
    #[serde(default)]
    pub powertrain_limits: PowertrainLimits,
    /// Expected number of stops (signals weighted by their stop probability).
    pub stops_count: f64,
    pub corners_count: u64,
    /// Time and energy the corners add against the same drive without them (with
    /// `include.breakdown`: it takes a second synthesis without the corners).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corner_time_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corner_energy_wh: Option<f64>,
    pub savings_vs_fastest: Savings,
    /// The objective's value: Wh, s, m or money.
    pub objective_cost: f64,
    /// DC energy by cause (Wh), summing to `energy_wh` plus the battery's internal loss.
    /// `regen_recovered_wh` (negative) is the kinetic energy the motor took back at the
    /// wheels while braking (what `inertia_wh` had paid for it); the energy that reached
    /// the battery is `regen_to_battery_wh`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breakdown: Option<BTreeMap<String, f64>>,
    /// Electrical energy regenerative braking returned to the battery, after the motor's
    /// losses (Wh; 0 for a combustion car).
    #[serde(default)]
    pub regen_to_battery_wh: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<Geometry>,
    pub legs: Vec<Leg>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corners: Option<Vec<Corner>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stops: Option<Vec<Stop>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_profile: Option<Vec<ProfileSample>>,
    /// With `include.speed_profile`: one point per road vertex along the route.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub road_profile: Option<Vec<RoadProfilePoint>>,
    /// With `include.speed_profile`, battery cars: the state of charge every 100 m (and
    /// at the end, or where the battery runs empty).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soc_profile: Option<Vec<SocSample>>,
    /// With `include.speed_profile`: the energy (Wh, as `energy_wh`) and time of the
    /// drive the profile shows, and which drive that is: `as_scored` (the route's own
    /// figures), or under `signals: expected`, whose figures mix stopping and passing,
    /// `stop_at_signals` (stop probability ≥ 0.5) or `pass_signals`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_profile_energy_wh: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_profile_duration_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_profile_signals: Option<String>,
    /// With `charging`: the stops, in order (empty when none is needed or no plan exists).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charging_stops: Option<Vec<ChargingStop>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charging: Option<ChargingSummary>,
}

fn yes() -> bool {
    true
}

/// The state of charge at a point along the route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SocSample {
    /// Metres from the route's start.
    pub s_m: f64,
    pub soc: f64,
}

/// Where an input coordinate landed on the road network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Waypoint {
    #[schema(value_type = Vec<f64>)]
    pub input: [f64; 2],
    #[schema(value_type = Vec<f64>)]
    pub location: [f64; 2],
    pub distance_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RoutesResponse {
    pub objective: ObjectiveName,
    /// Best first.
    pub routes: Vec<Route>,
    pub waypoints: Vec<Waypoint>,
}

pub fn check_snap_radius(limits: &Limits, snap_radius_m: Option<f64>) -> Result<f64, ApiError> {
    match snap_radius_m {
        None => Ok(limits.default_snap_radius_m),
        Some(r) if r.is_finite() && r > 0.0 && r <= limits.max_snap_radius_m => Ok(r),
        Some(r) => Err(ApiError::invalid_parameter(format!(
            "snap_radius_m: {r} is not in (0, {}]",
            limits.max_snap_radius_m
        ))),
    }
}

/// A state of charge: above empty, at most full, worded as the engine words it.
pub fn check_soc(field: &str, value: Option<f64>) -> Result<Option<f64>, ApiError> {
    match value {
        Some(v) if !(v.is_finite() && v > 0.0 && v <= 1.0) => Err(ApiError::invalid_parameter(
            format!("{field}: {v} is not in (0, 1]"),
        )),
        other => Ok(other),
    }
}

fn check_fraction(field: &str, value: Option<f64>) -> Result<Option<f64>, ApiError> {
    match value {
        Some(v) if !(v.is_finite() && (0.0..=1.0).contains(&v)) => Err(
            ApiError::invalid_parameter(format!("{field}: {v} is not between 0 and 1")),
        ),
        other => Ok(other),
    }
}

pub fn objective(
    name: ObjectiveName,
    weights: Option<CostWeights>,
) -> Result<routing::Objective, ApiError> {
    Ok(match name {
        ObjectiveName::Energy => routing::Objective::Energy,
        ObjectiveName::Time => routing::Objective::Time,
        ObjectiveName::Distance => routing::Objective::Distance,
        ObjectiveName::Cost => {
            let w = weights.ok_or_else(|| {
                ApiError::invalid_parameter(
                    "weights: required with objective `cost` (price_per_kwh, price_per_litre, value_of_time_per_hour)",
                )
            })?;
            for (field, value) in [
                ("weights.price_per_kwh", w.price_per_kwh),
                ("weights.price_per_litre", w.price_per_litre),
                ("weights.value_of_time_per_hour", w.value_of_time_per_hour),
            ] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(ApiError::invalid_parameter(format!(
                        "{field}: {value} must be a non-negative number"
                    )));
                }
            }
            routing::Objective::Cost {
                price_per_kwh: w.price_per_kwh,
                price_per_litre: w.price_per_litre,
                value_of_time_per_hour: w.value_of_time_per_hour,
            }
        }
    })
}

pub fn signal_policy(
    name: SignalsName,
    stop_probability: Option<f64>,
) -> Result<routing::SignalPolicy, ApiError> {
    let p = check_fraction("stop_probability", stop_probability)?;
    Ok(match name {
        SignalsName::Worst => routing::SignalPolicy::Worst,
        SignalsName::Best => routing::SignalPolicy::Best,
        SignalsName::Expected => routing::SignalPolicy::Expected {
            stop_probability: p.unwrap_or(0.5),
        },
    })
}

/// Road classes to keep off, by name; an unknown name is refused naming `field`.
pub fn parse_exclude<'a>(
    field: &str,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<routing::Exclude, ApiError> {
    let mut exclude = routing::Exclude::default();
    for name in names {
        if !exclude.add(name) {
            return Err(ApiError::invalid_parameter(format!(
                "{field}: `{name}` is not a road class that can be excluded; use {}",
                routing::Exclude::CLASSES.join(", ")
            )));
        }
    }
    Ok(exclude)
}

/// Checks a native request and turns it into routing's.
async fn build_request(
    state: &AppState,
    caller: &Caller,
    body: &RoutesRequest,
) -> Result<RouteRequest, ApiError> {
    let limits = &state.limits;
    let mut waypoints = Vec::with_capacity(body.vias.len() + 2);
    waypoints.push(check_lonlat("origin", body.origin)?);
    if body.vias.len() > limits.max_vias {
        return Err(ApiError::too_big(format!(
            "vias: {} given, at most {} are allowed",
            body.vias.len(),
            limits.max_vias
        )));
    }
    for (i, &via) in body.vias.iter().enumerate() {
        waypoints.push(check_lonlat(&format!("vias[{i}]"), via)?);
    }
    waypoints.push(check_lonlat("destination", body.destination)?);
    let alternatives = body.alternatives as usize;
    if alternatives > limits.max_alternatives {
        return Err(ApiError::too_big(format!(
            "alternatives: {alternatives} asked, at most {} are allowed",
            limits.max_alternatives
        )));
    }
    let vehicle = resolve_vehicle(state, caller, "vehicle", body.vehicle.as_ref()).await?;
    let driver = resolve_driver(state, caller, "driver", body.driver.as_ref()).await?;
    let mut request = RouteRequest::new(waypoints, vehicle, driver);
    request.objective = objective(body.objective, body.weights)?;
    request.alternatives = alternatives;
    request.signals = signal_policy(body.signals, body.stop_probability)?;
    request.departure_soc = check_soc("departure_soc", body.departure_soc)?;
    request.snap_radius_m = check_snap_radius(limits, body.snap_radius_m)?;
    request.exclude = parse_exclude("avoid", body.avoid.iter().map(String::as_str))?;
    if let Some(interval_s) = body.speed_profile_interval_s {
        if !(routing::MIN_PROFILE_INTERVAL_S..=routing::MAX_PROFILE_INTERVAL_S)
            .contains(&interval_s)
        {
            return Err(ApiError::invalid_parameter(format!(
                "speed_profile_interval_s: {interval_s} is not in [{}, {}] s",
                routing::MIN_PROFILE_INTERVAL_S,
                routing::MAX_PROFILE_INTERVAL_S
            )));
        }
        request.profile_interval_s = interval_s;
    }
    request.include = routing::Include {
        geometry: body.include.geometry != GeometryFormat::None,
        annotations: body.include.annotations,
        events: body.include.corners || body.include.stops,
        speed_profile: body.include.speed_profile,
        breakdown: body.include.breakdown,
        steps: body.include.steps,
    };
    Ok(request)
}

fn kind_name(kind: routing::CandidateKind) -> String {
    use routing::CandidateKind as K;
    match kind {
        K::Fastest => "fastest",
        K::Shortest => "shortest",
        K::Energy => "energy",
        K::Cost => "cost",
        K::Alternative => "alternative",
    }
    .to_string()
}

fn stop_kind_name(kind: routing::StopKind) -> String {
    match kind {
        routing::StopKind::Control(control) => control.name().to_string(),
        routing::StopKind::Waypoint => "waypoint".to_string(),
    }
}

fn to_route(
    rank: usize,
    route: routing::ScoredRoute,
    include: &IncludeSpec,
    steps: Vec<Vec<routing::steps::RouteStep>>,
) -> Route {
    let mut steps = steps.into_iter();
    let geometry = match include.geometry {
        GeometryFormat::Geojson => Some(Geometry::GeoJson(LineString::new(route.geometry))),
        GeometryFormat::Polyline6 => Some(Geometry::Encoded(polyline::encode(&route.geometry, 6))),
        GeometryFormat::None => None,
    };
    Route {
        rank: rank as u32 + 1,
        kinds: route.kinds.into_iter().map(kind_name).collect(),
        distance_m: route.distance_m,
        duration_s: route.duration_s,
        energy_wh: route.energy_wh,
        ac_energy_wh: route.ac_energy_wh,
        wh_per_km: route.wh_per_km,
        fuel: route.fuel.map(|f| Fuel {
            litres: f.litres,
            co2_kg: f.co2_kg,
        }),
        arrival_soc: route.arrival_soc,
        feasible: route.battery.as_ref().is_none_or(|b| b.feasible),
        empty_at_m: route.battery.as_ref().and_then(|b| b.empty_at_m),
        min_soc: route.battery.as_ref().map(|b| b.min_soc),
        min_soc_at_m: route.battery.as_ref().map(|b| b.min_soc_at_m),
        regen_wasted_wh: route.battery.as_ref().map(|b| b.regen_wasted_wh),
        powertrain_limits: PowertrainLimits {
            over_limit_s: route.powertrain_limits.over_limit_s,
            over_limit_m: route.powertrain_limits.over_limit_m,
            stretch_count: route.powertrain_limits.stretch_count as u64,
            stretches: route
                .powertrain_limits
                .stretches
                .iter()
                .map(|o| OverLimitStretch {
                    from_m: o.from_m,
                    to_m: o.to_m,
                    duration_s: o.duration_s,
                })
                .collect(),
        },
        soc_profile: include
            .speed_profile
            .then_some(route.battery.as_ref())
            .flatten()
            .map(|b| {
                b.soc_profile
                    .iter()
                    .map(|p| SocSample {
                        s_m: p.s_m,
                        soc: p.soc,
                    })
                    .collect()
            }),
        stops_count: route.stops_count,
        corners_count: route.corners_count as u64,
        corner_time_s: route.corner_time_s,
        corner_energy_wh: route.corner_energy_wh,
        savings_vs_fastest: Savings {
            energy_wh: route.savings_vs_fastest.energy_wh,
            duration_s: route.savings_vs_fastest.duration_s,
            energy_percent: route.savings_vs_fastest.energy_percent,
        },
        objective_cost: route.objective_cost,
        breakdown: include.breakdown.then_some(route.breakdown),
        regen_to_battery_wh: route.regen_to_battery_wh,
        geometry,
        legs: route
            .legs
            .into_iter()
            .map(|leg| Leg {
                distance_m: leg.distance_m,
                duration_s: leg.duration_s,
                energy_wh: leg.energy_wh,
                annotations: include.annotations.then(|| {
                    leg.annotations
                        .iter()
                        .map(|a| SegmentAnnotation {
                            distance_m: a.distance_m,
                            duration_s: a.duration_s,
                            speed_mps: a.speed_mps,
                        })
                        .collect()
                }),
                osm_node_ids: (include.annotations && !leg.osm_node_ids.is_empty())
                    .then(|| leg.osm_node_ids.clone()),
                steps: include.steps.then(|| {
                    steps
                        .next()
                        .unwrap_or_default()
                        .iter()
                        .map(|s| to_step(s, include))
                        .collect()
                }),
            })
            .collect(),
        corners: include.corners.then(|| {
            route
                .corners
                .iter()
                .map(|c| Corner {
                    at_m: c.at_m,
                    location: c.lonlat,
                    angle_deg: c.angle_deg,
                    radius_m: c.radius_m,
                    speed_mps: c.speed_mps,
                    source: match c.source {
                        routing::CornerSource::Intersection => "intersection",
                        routing::CornerSource::Curve => "curve",
                    }
                    .to_string(),
                })
                .collect()
        }),
        stops: include.stops.then(|| {
            route
                .stops
                .iter()
                .map(|s| Stop {
                    at_m: s.at_m,
                    location: s.lonlat,
                    kind: stop_kind_name(s.kind),
                    stop_probability: s.stop_probability,
                })
                .collect()
        }),
        speed_profile: include.speed_profile.then(|| {
            route
                .speed_profile
                .iter()
                .map(|p| ProfileSample {
                    t_s: p.t_s,
                    s_m: p.s_m,
                    v_mps: p.v_mps,
                    grade: p.grade,
                    lat_accel_mps2: p.lat_accel_mps2,
                    curvature_per_m: p.curvature_per_m,
                    power_w: p.power_w,
                })
                .collect()
        }),
        speed_profile_energy_wh: include
            .speed_profile
            .then_some(route.speed_profile_energy_wh),
        speed_profile_duration_s: include
            .speed_profile
            .then_some(route.speed_profile_duration_s),
        speed_profile_signals: include.speed_profile.then(|| {
            match route.speed_profile_signals {
                routing::ProfileSignals::AsScored => "as_scored",
                routing::ProfileSignals::StopAtSignals => "stop_at_signals",
                routing::ProfileSignals::PassSignals => "pass_signals",
            }
            .to_string()
        }),
        charging_stops: route.charging.as_ref().map(|c| {
            c.stops
                .iter()
                .map(|s| ChargingStop {
                    station: ChargingStation {
                        id: s.station_id.clone(),
                        name: s.name.clone(),
                        operator: s.operator.clone(),
                        location: s.location,
                        road_location: s.road_location,
                        power_kw: s.power_kw,
                        power_tagged: s.power_tagged,
                    },
                    at_m: s.at_m,
                    arrival_soc: s.arrival_soc,
                    departure_soc: s.departure_soc,
                    energy_charged_wh: s.energy_charged_wh,
                    charging_time_s: s.charging_time_s,
                })
                .collect()
        }),
        charging: route.charging.as_ref().map(|c| ChargingSummary {
            charging_time_s: c.charging_time_s,
            driving_time_s: c.driving_time_s,
            stations_considered: c.stations_considered as u64,
            reason: c.reason.clone(),
            replanned: c.replanned,
            below_min_soc: c.below_min_soc,
        }),
        road_profile: include.speed_profile.then(|| {
            route
                .road_profile
                .iter()
                .map(|p| RoadProfilePoint {
                    s_m: p.s_m,
                    elevation_m: p.elevation_m,
                    speed_limit_mps: p.speed_limit_mps,
                })
                .collect()
        }),
    }
}

/// Ranked routes from origin to destination (through vias), each driven in simulation
/// and scored.
#[utoipa::path(post, path = "/v1/routes", tag = "native", request_body = RoutesRequest,
    responses(
        (status = 200, description = "Routes, best first", body = RoutesResponse),
        (status = 400, description = "Malformed body, bad coordinate or parameter, or over a size limit", body = ErrorBody),
        (status = 404, description = "Unknown vehicle or driver", body = ErrorBody),
        (status = 413, description = "Body over the size limit", body = ErrorBody),
        (status = 415, description = "Body is not JSON", body = ErrorBody),
        (status = 422, description = "Nothing within the snapping radius, or no route", body = ErrorBody),
        (status = 503, description = "Over the concurrency limit (see Retry-After)", body = ErrorBody),
        (status = 504, description = "Past the request deadline", body = ErrorBody),
    ))]
pub async fn post_routes(
    State(state): State<AppState>,
    caller: Caller,
    permit: InFlightPermit,
    ApiJson(body): ApiJson<RoutesRequest>,
) -> Result<FiniteJson<RoutesResponse>, ApiError> {
    let request = build_request(&state, &caller, &body).await?;
    let charging = body.charging.map(|c| routing::charging::ChargingOptions {
        min_soc: c.min_soc,
        target_soc: c
            .target_soc
            .unwrap_or(routing::charging::DEFAULT_TARGET_SOC),
        max_power_kw: c.max_power_kw,
    });
    let engine = state.engine.clone();
    let want_steps = body.include.steps;
    let (response, mut all_steps) = state
        .run_blocking(Some(permit), move || {
            let response = match &charging {
                Some(options) => engine.route_with_charging(&request, options)?,
                None => engine.route(&request)?,
            };
            let all_steps: Vec<Vec<Vec<routing::steps::RouteStep>>> = if want_steps {
                response
                    .routes
                    .iter()
                    .map(|r| {
                        routing::steps::route_steps(
                            engine.graph(),
                            r,
                            &response.waypoints,
                            routing::steps::StepRequest::default(),
                        )
                    })
                    .collect()
            } else {
                Vec::new()
            };
            Ok::<_, RoutingError>((response, all_steps))
        })
        .await?
        .map_err(ApiError::from)?;
    let include = body.include;
    all_steps.resize(response.routes.len(), Vec::new());
    Ok(FiniteJson(RoutesResponse {
        objective: body.objective,
        routes: response
            .routes
            .into_iter()
            .zip(all_steps)
            .enumerate()
            .map(|(rank, (route, steps))| to_route(rank, route, &include, steps))
            .collect(),
        waypoints: response
            .waypoints
            .iter()
            .map(|w| Waypoint {
                input: w.input_lonlat,
                location: w.location_lonlat,
                distance_m: w.distance_m,
            })
            .collect(),
    }))
}
