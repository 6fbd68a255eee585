//! `GET /nearest/v1/{profile}/{lon,lat}`: the nearest road segments, OSRM's shape.

use axum::Json;
use axum::extract::rejection::PathRejection;
use axum::extract::{Path, RawQuery, State};

use super::coordinates_from_path;
use super::params::{invalid_options, invalid_query, parse_usize, split_query};
use super::shapes::{OsrmNearestResponse, OsrmNearestWaypoint, round_lonlat};
use crate::api::error::{ApiError, ErrorBody};
use crate::api::state::{AppState, Caller, InFlightPermit};
use crate::vocab::LonLat;

/// Most segments one `/nearest` answer lists.
pub const MAX_NUMBER: usize = 100;

/// The `number` nearest road segments to one coordinate.
#[utoipa::path(get, path = "/nearest/v1/{profile}/{coordinates}", tag = "osrm",
    params(
        ("profile" = String, Path, description = "Ignored, as by osrm-routed: `driving`", example = "driving"),
        ("coordinates" = String, Path, description = "One `lon,lat`", example = "14.5035,35.8989"),
        ("number" = Option<u32>, Query, description = "How many segments (default 1, at most 100)"),
    ),
    responses(
        (status = 200, description = "`code: Ok` and the waypoints, nearest first", body = OsrmNearestResponse),
        (status = 400, description = "OSRM error codes: InvalidUrl, InvalidQuery, InvalidOptions, InvalidValue, NoSegment, TooBig", body = ErrorBody),
        (status = 503, description = "Over the concurrency limit (see Retry-After)", body = ErrorBody),
    ))]
pub async fn osrm_nearest(
    State(state): State<AppState>,
    _caller: Caller,
    permit: InFlightPermit,
    path: Result<Path<(String, String)>, PathRejection>,
    RawQuery(query): RawQuery,
) -> Result<Json<OsrmNearestResponse>, ApiError> {
    nearest(state, Some(permit), path, query)
        .await
        .map(Json)
        .map_err(ApiError::into_osrm)
}

async fn nearest(
    state: AppState,
    permit: Option<InFlightPermit>,
    path: Result<Path<(String, String)>, PathRejection>,
    query: Option<String>,
) -> Result<OsrmNearestResponse, ApiError> {
    let coordinates = coordinates_from_path("nearest", path)?;
    let [lon, lat] = match coordinates.as_slice() {
        [one] => *one,
        _ => return Err(invalid_options("Only one input coordinate is supported")),
    };
    let mut number = 1;
    for param in split_query(query.as_deref())? {
        match param.key.as_str() {
            "number" => {
                number = parse_usize(&param)?;
                if number == 0 {
                    return Err(invalid_query(param.position));
                }
                if number > MAX_NUMBER {
                    return Err(ApiError::too_big(format!(
                        "number: {number} asked, at most {MAX_NUMBER} are allowed"
                    )));
                }
            }
            "generate_hints" | "hints" => {}
            _ => return Err(invalid_query(param.position)),
        }
    }
    let engine = state.engine.clone();
    let waypoints = state
        .run_blocking(permit, move || {
            let graph = engine.graph();
            engine.nearest(LonLat::new(lon, lat), number).map(|snaps| {
                snaps
                    .iter()
                    .map(|s| {
                        let e = s.edge as usize;
                        let node = |n: u32| graph.node_osm_id.get(n as usize).copied();
                        OsrmNearestWaypoint {
                            nodes: [node(graph.edge_tail[e]), node(graph.edge_head[e])]
                                .into_iter()
                                .flatten()
                                .collect(),
                            hint: String::new(),
                            location: round_lonlat(s.location_lonlat),
                            name: String::new(),
                            distance: (s.distance_m * 1e6).round() / 1e6,
                        }
                    })
                    .collect::<Vec<_>>()
            })
        })
        .await?
        .map_err(ApiError::from)?;
    Ok(OsrmNearestResponse {
        code: "Ok".to_string(),
        waypoints,
    })
}
