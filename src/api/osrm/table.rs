//! `GET /table/v1/{profile}/{coordinates}`: OSRM's table service, with an `energies`
//! matrix besides `durations` and `distances` when asked with `annotations=energy`.

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, RawQuery, State};

use super::params::{
    QueryParam, invalid_query, parse_bool, parse_indices, parse_radiuses, split_query,
};
use super::route::{
    osrm_waypoint, parse_approaches, parse_bearings, parse_exclude, parse_snapping,
};
use super::shapes::{OsrmTableResponse, round1};
use super::{ProfileParams, coordinates_from_path, snap_radius_from};
use crate::api::error::{ApiError, ErrorBody};
use crate::api::finite::FiniteJson;
use crate::api::native::matrix::check_matrix_size;
use crate::api::state::{AppState, Caller, InFlightPermit};
use crate::routing::{self, MatrixRequest};

/// Which matrices the answer carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TableAnnotations {
    pub duration: bool,
    pub distance: bool,
    pub energy: bool,
}

#[derive(Debug, Clone)]
pub struct TableOptions {
    pub sources: Option<Vec<usize>>,
    pub destinations: Option<Vec<usize>>,
    pub annotations: TableAnnotations,
    pub radiuses: Option<Vec<Option<f64>>>,
    /// Per coordinate, as on `/route`.
    pub bearings: Option<Vec<Option<routing::Bearing>>>,
    pub approaches: Option<Vec<routing::Approach>>,
    pub snap_to_any: bool,
    /// `exclude=toll,motorway,ferry`, as on `/route`.
    pub exclude: routing::Exclude,
    pub skip_waypoints: bool,
    pub profile: ProfileParams,
}

fn parse_annotations(param: &QueryParam) -> Result<TableAnnotations, ApiError> {
    let mut annotations = TableAnnotations {
        duration: false,
        distance: false,
        energy: false,
    };
    for item in param.value.split(',') {
        match item {
            "duration" => annotations.duration = true,
            "distance" => annotations.distance = true,
            "energy" => annotations.energy = true,
            _ => return Err(invalid_query(param.position)),
        }
    }
    Ok(annotations)
}

pub fn parse_table_options(
    raw: Option<&str>,
    coordinates: usize,
) -> Result<TableOptions, ApiError> {
    let mut options = TableOptions {
        sources: None,
        destinations: None,
        annotations: TableAnnotations {
            duration: true,
            distance: false,
            energy: false,
        },
        radiuses: None,
        bearings: None,
        approaches: None,
        snap_to_any: false,
        exclude: routing::Exclude::default(),
        skip_waypoints: false,
        profile: ProfileParams::default(),
    };
    for param in split_query(raw)? {
        match param.key.as_str() {
            "sources" => options.sources = parse_indices(&param, coordinates)?,
            "destinations" => options.destinations = parse_indices(&param, coordinates)?,
            "annotations" => options.annotations = parse_annotations(&param)?,
            "radiuses" => options.radiuses = Some(parse_radiuses(&param, coordinates)?),
            "bearings" => options.bearings = Some(parse_bearings(&param, coordinates)?),
            "approaches" => options.approaches = Some(parse_approaches(&param, coordinates)?),
            "snapping" => options.snap_to_any = parse_snapping(&param)?,
            "exclude" => options.exclude = parse_exclude(&param)?,
            "skip_waypoints" => options.skip_waypoints = parse_bool(&param)?,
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
    Ok(options)
}

/// Each coordinate's bearing and approach, for the sources and destinations picked.
fn table_snapping(options: &TableOptions, coordinates: usize) -> routing::MatrixOptions {
    let per_coordinate: Vec<routing::WaypointSnapping> = (0..coordinates)
        .map(|i| routing::WaypointSnapping {
            bearing: options
                .bearings
                .as_ref()
                .and_then(|b| b.get(i).copied().flatten()),
            approach: options
                .approaches
                .as_ref()
                .and_then(|a| a.get(i).copied())
                .unwrap_or_default(),
        })
        .collect();
    let pick = |indices: &Option<Vec<usize>>| match indices {
        Some(indices) => indices.iter().map(|&i| per_coordinate[i]).collect(),
        None => per_coordinate.clone(),
    };
    routing::MatrixOptions {
        sources: pick(&options.sources),
        destinations: pick(&options.destinations),
        snap_to_any: options.snap_to_any,
        exclude: options.exclude,
    }
}

/// Durations (and distances, energies) between the coordinates, OSRM's shape.
#[utoipa::path(get, path = "/table/v1/{profile}/{coordinates}", tag = "osrm",
    params(
        ("profile" = String, Path, description = "Ignored, as by osrm-routed: `driving`", example = "driving"),
        ("coordinates" = String, Path, description = "`lon,lat;lon,lat...`", example = "14.5035,35.8989;14.4860,35.9110;14.4950,35.9050"),
        ("sources" = Option<String>, Query, description = "Indices `0;2` or `all`"),
        ("destinations" = Option<String>, Query, description = "Indices `1;3` or `all`"),
        ("annotations" = Option<String>, Query, description = "List of `duration` (default), `distance`, `energy`"),
        ("radiuses" = Option<String>, Query, description = "Snapping radius per coordinate; the largest applies to all"),
        ("bearings" = Option<String>, Query, description = "Per coordinate `value,range` or empty: snap only to a road direction heading within range of value"),
        ("approaches" = Option<String>, Query, description = "Per coordinate `curb` or `unrestricted` (empty)"),
        ("snapping" = Option<String>, Query, description = "`any` also snaps to ferries; `default` does not"),
        ("exclude" = Option<String>, Query, description = "Road classes to keep off: any of `toll`, `motorway`, `ferry`, comma-separated; no point snaps to them and no path uses them"),
        ("vehicle" = Option<String>, Query, description = "Vehicle preset or stored id (default `volt-2013`)"),
        ("driver" = Option<String>, Query, description = "Driver preset or stored id (default `typical`)"),
    ),
    responses(
        (status = 200, description = "`code: Ok` and the matrices", body = OsrmTableResponse),
        (status = 400, description = "OSRM error codes: InvalidUrl, InvalidQuery, InvalidValue, InvalidOptions, NoSegment, TooBig", body = ErrorBody),
        (status = 503, description = "Over the concurrency limit (see Retry-After)", body = ErrorBody),
        (status = 504, description = "Past the request deadline", body = ErrorBody),
    ))]
pub async fn osrm_table(
    State(state): State<AppState>,
    caller: Caller,
    permit: InFlightPermit,
    path: Result<Path<(String, String)>, PathRejection>,
    RawQuery(query): RawQuery,
) -> Result<FiniteJson<OsrmTableResponse>, ApiError> {
    table(state, caller, Some(permit), path, query)
        .await
        .map(FiniteJson)
        .map_err(ApiError::into_osrm)
}

async fn table(
    state: AppState,
    caller: Caller,
    permit: Option<InFlightPermit>,
    path: Result<Path<(String, String)>, PathRejection>,
    query: Option<String>,
) -> Result<OsrmTableResponse, ApiError> {
    let coordinates = coordinates_from_path("table", path)?;
    let options = parse_table_options(query.as_deref(), coordinates.len())?;
    let pick = |indices: &Option<Vec<usize>>| match indices {
        Some(indices) => indices.iter().map(|&i| coordinates[i]).collect::<Vec<_>>(),
        None => coordinates.clone(),
    };
    let sources = pick(&options.sources);
    let destinations = pick(&options.destinations);
    let snapping = table_snapping(&options, coordinates.len());
    check_matrix_size(&state.limits, sources.len(), destinations.len())?;
    let (vehicle, driver) = options.profile.resolve(&state, &caller).await?;
    let request = MatrixRequest {
        sources,
        destinations,
        vehicle,
        driver,
        snap_radius_m: snap_radius_from(&state.limits, options.radiuses.as_deref())?,
        departure_soc: None,
    };
    let engine = state.engine.clone();
    let matrix = state
        .run_blocking(permit, move || engine.matrix_with(&request, &snapping))
        .await?
        .map_err(ApiError::from)?;
    let round = |m: Vec<Vec<Option<f64>>>| {
        m.into_iter()
            .map(|row| row.into_iter().map(|v| v.map(round1)).collect())
            .collect::<Vec<Vec<Option<f64>>>>()
    };
    let annotations = options.annotations;
    Ok(OsrmTableResponse {
        code: "Ok".to_string(),
        durations: annotations.duration.then(|| round(matrix.durations_s)),
        distances: annotations.distance.then(|| round(matrix.distances_m)),
        energies: annotations.energy.then(|| round(matrix.energies_wh)),
        sources: (!options.skip_waypoints)
            .then(|| matrix.sources.iter().map(osrm_waypoint).collect()),
        destinations: (!options.skip_waypoints)
            .then(|| matrix.destinations.iter().map(osrm_waypoint).collect()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::error::ErrorCode;

    #[test]
    fn table_options() {
        let options = parse_table_options(None, 3).unwrap();
        assert!(options.annotations.duration && !options.annotations.distance);
        let options = parse_table_options(
            Some("sources=0;1&destinations=2&annotations=duration,distance,energy"),
            3,
        )
        .unwrap();
        assert_eq!(options.sources, Some(vec![0, 1]));
        assert_eq!(options.destinations, Some(vec![2]));
        assert!(options.annotations.energy);
        let code = |q: &str| parse_table_options(Some(q), 3).unwrap_err().code;
        assert_eq!(code("annotations=speed"), ErrorCode::InvalidQuery);
        assert_eq!(code("sources=5"), ErrorCode::InvalidOptions);
        assert_eq!(code("fallback_speed=10"), ErrorCode::InvalidQuery);
    }
}
