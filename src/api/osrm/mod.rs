//! OSRM-compatible endpoints: `/route/v1`, `/table/v1`, `/nearest/v1`, with OSRM's
//! response shapes and codes, so that existing OSRM clients work unchanged.
//!
//! osrm-routed answers every failed query with HTTP 400 and one of its codes; so do these
//! (see [`ApiError::into_osrm`]). Overload (503) and the deadline (504) keep their status so
//! that clients back off. The profile segment of the URL is ignored, as osrm-routed
//! ignores it: `driving`, `car` or anything else routes the same car.

pub mod nearest;
pub mod params;
pub mod route;
pub mod shapes;
pub mod table;

use axum::Router;
use axum::extract::Path;
use axum::extract::rejection::PathRejection;
use axum::routing::get;

use self::params::{QueryParam, invalid_query, invalid_value};
use crate::api::coords::parse_osrm_coordinates;
use crate::api::error::{ApiError, ErrorCode};
use crate::api::native::profiles::{ProfileRef, resolve_driver, resolve_vehicle};
use crate::api::native::routes::{
    CostWeights, ObjectiveName, SignalsName, objective, signal_policy,
};
use crate::api::state::{AppState, Caller, Limits};
use crate::powertrain::Vehicle;
use crate::routing;
use crate::synth::Driver;

pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/route/v1/{profile}/{coordinates}", get(route::osrm_route))
        .route("/table/v1/{profile}/{coordinates}", get(table::osrm_table))
        .route(
            "/nearest/v1/{profile}/{coordinates}",
            get(nearest::osrm_nearest),
        )
}

/// The coordinates of an OSRM URL, or OSRM's `InvalidUrl`.
pub fn coordinates_from_path(
    service: &str,
    path: Result<Path<(String, String)>, PathRejection>,
) -> Result<Vec<[f64; 2]>, ApiError> {
    let Path((profile, coordinates)) = path.map_err(|_| {
        ApiError::bad_request(
            ErrorCode::InvalidUrl,
            "URL string malformed close to position 1",
        )
    })?;
    // Positions in OSRM's messages count from the start of the path.
    let offset = format!("/{service}/v1/{profile}/").len();
    parse_osrm_coordinates(&coordinates, offset)
}

/// ecoroute's own query parameters on OSRM's services: which vehicle and driver, what to
/// rank by, how signals count.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProfileParams {
    pub vehicle: Option<String>,
    pub driver: Option<String>,
    pub objective: ObjectiveName,
    pub price_per_kwh: Option<f64>,
    pub price_per_litre: Option<f64>,
    pub value_of_time_per_hour: Option<f64>,
    pub signals: SignalsName,
    pub stop_probability: Option<f64>,
}

fn parse_plain_f64(param: &QueryParam) -> Result<f64, ApiError> {
    let plain =
        !param.value.is_empty() && param.value.bytes().all(|b| b.is_ascii_digit() || b == b'.');
    if plain {
        param
            .value
            .parse()
            .map_err(|_| invalid_query(param.position))
    } else {
        Err(invalid_query(param.position))
    }
}

impl ProfileParams {
    /// Takes `param` when it is one of ours; `Ok(false)` when it is not.
    pub fn read(&mut self, param: &QueryParam) -> Result<bool, ApiError> {
        match param.key.as_str() {
            "vehicle" => self.vehicle = Some(param.value.clone()),
            "driver" => self.driver = Some(param.value.clone()),
            "objective" => {
                self.objective = match param.value.as_str() {
                    "energy" => ObjectiveName::Energy,
                    "time" | "duration" => ObjectiveName::Time,
                    "distance" => ObjectiveName::Distance,
                    "cost" => ObjectiveName::Cost,
                    _ => return Err(invalid_query(param.position)),
                }
            }
            "signals" => {
                self.signals = match param.value.as_str() {
                    "worst" => SignalsName::Worst,
                    "best" => SignalsName::Best,
                    "expected" => SignalsName::Expected,
                    _ => return Err(invalid_query(param.position)),
                }
            }
            "stop_probability" => self.stop_probability = Some(parse_plain_f64(param)?),
            "price_per_kwh" => self.price_per_kwh = Some(parse_plain_f64(param)?),
            "price_per_litre" => self.price_per_litre = Some(parse_plain_f64(param)?),
            "value_of_time_per_hour" => self.value_of_time_per_hour = Some(parse_plain_f64(param)?),
            _ => return Ok(false),
        }
        Ok(true)
    }

    pub async fn resolve(
        &self,
        state: &AppState,
        caller: &Caller,
    ) -> Result<(Vehicle, Driver), ApiError> {
        let vehicle = self.vehicle.clone().map(ProfileRef::Name);
        let driver = self.driver.clone().map(ProfileRef::Name);
        Ok((
            resolve_vehicle(state, caller, "vehicle", vehicle.as_ref()).await?,
            resolve_driver(state, caller, "driver", driver.as_ref()).await?,
        ))
    }

    pub fn objective(&self) -> Result<routing::Objective, ApiError> {
        let any_weight = self.price_per_kwh.is_some()
            || self.price_per_litre.is_some()
            || self.value_of_time_per_hour.is_some();
        let weights = any_weight.then(|| CostWeights {
            price_per_kwh: self.price_per_kwh.unwrap_or(0.0),
            price_per_litre: self.price_per_litre.unwrap_or(0.0),
            value_of_time_per_hour: self.value_of_time_per_hour.unwrap_or(0.0),
        });
        objective(self.objective, weights).map_err(|err| invalid_value(err.message))
    }

    pub fn signals(&self) -> Result<routing::SignalPolicy, ApiError> {
        signal_policy(self.signals, self.stop_probability).map_err(|err| invalid_value(err.message))
    }
}

/// The engine takes one snapping radius per request: with OSRM's per-coordinate
/// `radiuses`, the largest applies to every coordinate (`unlimited` is the server's
/// largest allowed radius); without them, [`Limits::osrm_snap_radius_m`].
pub fn snap_radius_from(
    limits: &Limits,
    radiuses: Option<&[Option<f64>]>,
) -> Result<f64, ApiError> {
    let Some(radiuses) = radiuses else {
        return Ok(limits.osrm_snap_radius_m);
    };
    let mut largest: f64 = 0.0;
    for radius in radiuses {
        let radius = radius.unwrap_or(limits.max_snap_radius_m);
        if radius > limits.max_snap_radius_m {
            return Err(invalid_value(format!(
                "radiuses: {radius} m is over the server's limit of {} m",
                limits.max_snap_radius_m
            )));
        }
        largest = largest.max(radius);
    }
    if largest <= 0.0 {
        return Err(invalid_value("radiuses: at least one must be above 0 m"));
    }
    Ok(largest)
}
