//! `POST /v1/matrix`: sources × destinations → time, distance and energy, for dispatch.

use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::profiles::{ProfileRef, resolve_driver, resolve_vehicle};
use super::routes::{Waypoint, check_snap_radius, check_soc, parse_exclude};
use crate::api::coords::check_lonlat;
use crate::api::error::{ApiError, ErrorBody};
use crate::api::extract::ApiJson;
use crate::api::finite::FiniteJson;
use crate::api::state::{AppState, Caller, InFlightPermit, Limits};
use crate::routing::{MatrixOptions, MatrixRequest as EngineMatrixRequest};

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "sources": [[14.5035, 35.8989], [14.4860, 35.9110]],
    "destinations": [[14.4950, 35.9050]], "vehicle": "volt-2013"
}))]
pub struct MatrixRequest {
    /// `[lon, lat]` of each source.
    #[schema(value_type = Vec<Vec<f64>>)]
    pub sources: Vec<[f64; 2]>,
    /// `[lon, lat]` of each destination; the sources when absent.
    #[serde(default)]
    #[schema(value_type = Option<Vec<Vec<f64>>>)]
    pub destinations: Option<Vec<[f64; 2]>>,
    #[serde(default)]
    pub vehicle: Option<ProfileRef>,
    #[serde(default)]
    pub driver: Option<ProfileRef>,
    #[serde(default)]
    pub snap_radius_m: Option<f64>,
    /// With a battery car: the charge at departure, 0 to 1; the answer then says which
    /// destinations the battery reaches (`reachable`).
    #[serde(default)]
    pub departure_soc: Option<f64>,
    /// Road classes to keep off, as on `/v1/routes`: any of `toll`, `motorway`, `ferry`.
    /// No point snaps to them and no path (nor the `reachable` search) uses them.
    #[serde(default)]
    pub avoid: Vec<String>,
}

/// `x[i][j]` from source `i` to destination `j` along the time-fastest path; `null`
/// where there is no path. Energy is the sum of the precomputed edge energy weights of
/// that path (straight road, corner and stop penalties), not a full synthesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MatrixResponse {
    pub durations_s: Vec<Vec<Option<f64>>>,
    pub distances_m: Vec<Vec<Option<f64>>>,
    pub energies_wh: Vec<Vec<Option<f64>>>,
    /// With `departure_soc` (battery cars): whether some path gets there with the
    /// battery above empty all the way (the least-energy path, regen capped at full,
    /// which need not be the fastest path the other matrices follow).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reachable: Option<Vec<Vec<bool>>>,
    pub sources: Vec<Waypoint>,
    pub destinations: Vec<Waypoint>,
}

/// Checks the shape of a matrix against the limits (shared with the OSRM table).
pub fn check_matrix_size(
    limits: &Limits,
    sources: usize,
    destinations: usize,
) -> Result<(), ApiError> {
    if sources == 0 || destinations == 0 {
        return Err(ApiError::invalid_parameter(
            "sources and destinations must each hold at least one coordinate",
        ));
    }
    if sources + destinations > 2 * limits.max_matrix_locations {
        return Err(ApiError::too_big(format!(
            "{sources} sources and {destinations} destinations: at most {} of each are allowed",
            limits.max_matrix_locations
        )));
    }
    if sources.max(destinations) > limits.max_matrix_locations {
        return Err(ApiError::too_big(format!(
            "at most {} sources and {} destinations are allowed, got {sources} and {destinations}",
            limits.max_matrix_locations, limits.max_matrix_locations
        )));
    }
    if sources * destinations > limits.max_matrix_cells {
        return Err(ApiError::too_big(format!(
            "{sources}×{destinations} = {} cells, at most {} are allowed",
            sources * destinations,
            limits.max_matrix_cells
        )));
    }
    Ok(())
}

/// Time, distance and energy between every source and every destination.
#[utoipa::path(post, path = "/v1/matrix", tag = "native", request_body = MatrixRequest,
    responses(
        (status = 200, description = "The matrices", body = MatrixResponse),
        (status = 400, description = "Malformed body, bad coordinate, or over the size limit (TooBig)", body = ErrorBody),
        (status = 404, description = "Unknown vehicle or driver", body = ErrorBody),
        (status = 413, description = "Body over the size limit", body = ErrorBody),
        (status = 415, description = "Body is not JSON", body = ErrorBody),
        (status = 422, description = "A coordinate has no road within the snapping radius", body = ErrorBody),
        (status = 503, description = "Over the concurrency limit (see Retry-After)", body = ErrorBody),
        (status = 504, description = "Past the request deadline", body = ErrorBody),
    ))]
pub async fn post_matrix(
    State(state): State<AppState>,
    caller: Caller,
    permit: InFlightPermit,
    ApiJson(body): ApiJson<MatrixRequest>,
) -> Result<FiniteJson<MatrixResponse>, ApiError> {
    let sources = body.sources;
    let destinations = body.destinations.unwrap_or_else(|| sources.clone());
    check_matrix_size(&state.limits, sources.len(), destinations.len())?;
    for (i, &p) in sources.iter().enumerate() {
        check_lonlat(&format!("sources[{i}]"), p)?;
    }
    for (i, &p) in destinations.iter().enumerate() {
        check_lonlat(&format!("destinations[{i}]"), p)?;
    }
    let options = MatrixOptions {
        exclude: parse_exclude("avoid", body.avoid.iter().map(String::as_str))?,
        ..MatrixOptions::default()
    };
    let request = EngineMatrixRequest {
        sources,
        destinations,
        vehicle: resolve_vehicle(&state, &caller, "vehicle", body.vehicle.as_ref()).await?,
        driver: resolve_driver(&state, &caller, "driver", body.driver.as_ref()).await?,
        snap_radius_m: check_snap_radius(&state.limits, body.snap_radius_m)?,
        departure_soc: check_soc("departure_soc", body.departure_soc)?,
    };
    let engine = state.engine.clone();
    let matrix = state
        .run_blocking(Some(permit), move || engine.matrix_with(&request, &options))
        .await?
        .map_err(ApiError::from)?;
    let waypoint = |w: &crate::routing::SnappedWaypoint| Waypoint {
        input: w.input_lonlat,
        location: w.location_lonlat,
        distance_m: w.distance_m,
    };
    Ok(FiniteJson(MatrixResponse {
        sources: matrix.sources.iter().map(waypoint).collect(),
        destinations: matrix.destinations.iter().map(waypoint).collect(),
        durations_s: matrix.durations_s,
        distances_m: matrix.distances_m,
        energies_wh: matrix.energies_wh,
        reachable: matrix.reachable,
    }))
}
