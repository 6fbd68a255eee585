//! `GET /v1/map/features`: the graph's curves or stop controls inside a box, as GeoJSON
//! points for a map overlay.

use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use crate::api::coords::check_lonlat;
use crate::api::error::{ApiError, ErrorBody};
use crate::api::extract::ApiQuery;
use crate::api::state::{AppState, InFlightPermit};
use crate::geometry::geodesy::{Plane, point_along};
use crate::graph::{NO_EDGE, RoadGraph, Side, StopControl};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum FeatureKind {
    Curves,
    Stops,
}

#[derive(Debug, Clone, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FeaturesQuery {
    /// `min_lon,min_lat,max_lon,max_lat` in degrees.
    #[param(example = "14.45,35.85,14.52,35.92")]
    pub bbox: String,
    /// `curves` (curves along roads) or `stops` (stop controls facing a direction of travel).
    pub kind: FeatureKind,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct PointGeometry {
    /// Always `Point`.
    #[serde(rename = "type")]
    pub kind: String,
    /// `[lon, lat]`.
    pub coordinates: [f64; 2],
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FeatureProperties {
    /// `curve` or `stop`.
    pub kind: String,
    /// The directed edge (curves: one of the two directions of a two-way road).
    pub edge: u32,
    pub way_id: i64,
    /// Curves: radius of the arc.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Curves: total heading change, positive.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// Curves: `left` or `right`, seen along the edge.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side: Option<String>,
    /// Curves: length of the curved part.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arc_length_m: Option<f64>,
    /// Stops: `stop`, `give_way`, `traffic_signals`, ...
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control: Option<String>,
    /// Stops: OSM id of the node the control stands at.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node_osm_id: Option<i64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct Feature {
    /// Always `Feature`.
    #[serde(rename = "type")]
    pub kind: String,
    pub geometry: PointGeometry,
    pub properties: FeatureProperties,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FeatureCollection {
    /// Always `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: String,
    pub features: Vec<Feature>,
    /// True when the box held more than the server's feature limit and the list was cut.
    pub truncated: bool,
}

/// Curves or stop controls inside a box, as GeoJSON points.
#[utoipa::path(get, path = "/v1/map/features", tag = "native", params(FeaturesQuery),
    responses(
        (status = 200, description = "GeoJSON FeatureCollection of points", body = FeatureCollection),
        (status = 400, description = "Malformed or out-of-range bbox or kind", body = ErrorBody),
        (status = 503, description = "Over the concurrency limit", body = ErrorBody),
    ))]
pub async fn map_features(
    State(state): State<AppState>,
    _caller: crate::api::state::Caller,
    permit: InFlightPermit,
    ApiQuery(query): ApiQuery<FeaturesQuery>,
) -> Result<Json<FeatureCollection>, ApiError> {
    let bbox = parse_bbox(&query.bbox)?;
    let graph = state.graph.clone();
    let limit = state.limits.max_features;
    let collection = state
        .run_blocking(Some(permit), move || {
            collect(&graph, bbox, query.kind, limit)
        })
        .await?;
    Ok(Json(collection))
}

/// `[min_lon, min_lat, max_lon, max_lat]`, checked.
pub fn parse_bbox(text: &str) -> Result<[f64; 4], ApiError> {
    let values: Vec<&str> = text.split(',').collect();
    if values.len() != 4 {
        return Err(ApiError::invalid_parameter(format!(
            "bbox: expected min_lon,min_lat,max_lon,max_lat, got {} values",
            values.len()
        )));
    }
    let mut numbers = [0.0; 4];
    for (slot, value) in numbers.iter_mut().zip(&values) {
        *slot = value
            .trim()
            .parse::<f64>()
            .map_err(|_| ApiError::invalid_parameter(format!("bbox: `{value}` is not a number")))?;
    }
    check_lonlat("bbox minimum", [numbers[0], numbers[1]])?;
    check_lonlat("bbox maximum", [numbers[2], numbers[3]])?;
    if numbers[0] > numbers[2] || numbers[1] > numbers[3] {
        return Err(ApiError::invalid_parameter(
            "bbox: the minimum corner must be south-west of the maximum corner",
        ));
    }
    Ok(numbers)
}

fn inside(bbox: [f64; 4], [lon, lat]: [f64; 2]) -> bool {
    lon >= bbox[0] && lon <= bbox[2] && lat >= bbox[1] && lat <= bbox[3]
}

fn collect(
    graph: &RoadGraph,
    bbox: [f64; 4],
    kind: FeatureKind,
    limit: usize,
) -> FeatureCollection {
    let mut features = Vec::new();
    let mut truncated = false;
    'edges: for edge in 0..graph.num_edges() as u32 {
        let e = edge as usize;
        match kind {
            FeatureKind::Curves => {
                // One direction of a two-way road is enough to draw its curves.
                let reverse = graph.edge_reverse[e];
                if reverse != NO_EDGE && reverse < edge {
                    continue;
                }
                let shape = graph.edge_shape(edge);
                for curve in graph.edge_curves(edge) {
                    let at = point_along(shape, f64::from(curve.offset_m), Plane::LonLat)
                        .map_or(shape[0], |(p, _)| p);
                    if !inside(bbox, at) {
                        continue;
                    }
                    if features.len() == limit {
                        truncated = true;
                        break 'edges;
                    }
                    features.push(point_feature(
                        at,
                        FeatureProperties {
                            kind: "curve".to_string(),
                            edge,
                            way_id: graph.edge_way_id[e],
                            radius_m: Some(f64::from(curve.radius_m)),
                            angle_deg: Some(f64::from(curve.angle_deg)),
                            side: Some(
                                match curve.side {
                                    Side::Left => "left",
                                    Side::Right => "right",
                                }
                                .to_string(),
                            ),
                            arc_length_m: Some(f64::from(curve.arc_length_m)),
                            control: None,
                            node_osm_id: None,
                        },
                    ));
                }
            }
            FeatureKind::Stops => {
                let control = graph.edge_end_control[e];
                if control == StopControl::None {
                    continue;
                }
                let head = graph.edge_head[e] as usize;
                let at = graph.node_lonlat[head];
                if !inside(bbox, at) {
                    continue;
                }
                if features.len() == limit {
                    truncated = true;
                    break 'edges;
                }
                features.push(point_feature(
                    at,
                    FeatureProperties {
                        kind: "stop".to_string(),
                        edge,
                        way_id: graph.edge_way_id[e],
                        radius_m: None,
                        angle_deg: None,
                        side: None,
                        arc_length_m: None,
                        control: Some(control.name().to_string()),
                        node_osm_id: graph.node_osm_id.get(head).copied(),
                    },
                ));
            }
        }
    }
    FeatureCollection {
        kind: "FeatureCollection".to_string(),
        features,
        truncated,
    }
}

fn point_feature(at: [f64; 2], properties: FeatureProperties) -> Feature {
    Feature {
        kind: "Feature".to_string(),
        geometry: PointGeometry {
            kind: "Point".to_string(),
            coordinates: at,
        },
        properties,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bbox_is_checked() {
        assert_eq!(parse_bbox("1,2,3,4").unwrap(), [1.0, 2.0, 3.0, 4.0]);
        for bad in [
            "1,2,3",
            "a,2,3,4",
            "3,2,1,4",
            "1,-91,2,3",
            "1,2,3,inf",
            "1,2,3,NaN",
        ] {
            assert!(parse_bbox(bad).is_err(), "{bad}");
        }
    }
}
