//! `GET /v1/map/roads`: the road graph inside a box as GeoJSON lines, simplified for a
//! zoom level: the map page's offline base map.
//!
//! Minor classes appear from a zoom on ([`min_zoom`]), as on any road map; each road is
//! simplified (Douglas–Peucker) to a fraction of a pixel at that zoom, so the answer
//! carries what can be seen and little more. Each road once: one of the two directed
//! edges of a two-way road.

use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::features::parse_bbox;
use super::routes::LineString;
use crate::api::error::{ApiError, ErrorBody};
use crate::api::extract::ApiQuery;
use crate::api::state::{AppState, InFlightPermit};
use crate::geometry::simplify::simplify_lonlat;
use crate::graph::{NO_EDGE, RoadClass, RoadGraph, edge_flags};

/// Zoom levels, as web maps number them (0: the world in one 256-pixel tile).
pub const MAX_ZOOM: u8 = 22;
/// Douglas–Peucker tolerance in pixels at the requested zoom.
const TOLERANCE_PX: f64 = 0.8;
/// Metres per pixel at the equator at zoom 0 (256-pixel tiles, WGS 84 equator).
const EQUATOR_M_PER_PX_Z0: f64 = 156_543.033_92;

#[derive(Debug, Clone, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct RoadsQuery {
    /// `min_lon,min_lat,max_lon,max_lat` in degrees.
    #[param(example = "7.40,43.72,7.44,43.75")]
    pub bbox: String,
    /// The map's zoom level, 0 to 22: which classes are drawn and how finely.
    #[param(example = 15, minimum = 0, maximum = 22)]
    pub zoom: u8,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RoadProperties {
    /// OSM highway class (`primary`, `residential`, ...) or `ferry`.
    pub class: String,
    /// Drivable one way only, along the line's direction.
    pub oneway: bool,
    pub bridge: bool,
    pub tunnel: bool,
    /// The directed edge drawn (for a two-way road, one of its two).
    pub edge: u32,
    pub way_id: i64,
    /// Speed the graph gives the road.
    pub speed_kmh: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RoadFeature {
    /// Always `Feature`.
    #[serde(rename = "type")]
    pub kind: String,
    pub geometry: LineString,
    pub properties: RoadProperties,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RoadCollection {
    /// Always `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: String,
    pub features: Vec<RoadFeature>,
    /// True when the box held more roads than the server's feature limit.
    pub truncated: bool,
    /// The zoom the roads were chosen and simplified for.
    pub zoom: u8,
}

/// Roads inside a box, simplified for a zoom level, as GeoJSON lines.
#[utoipa::path(get, path = "/v1/map/roads", tag = "native", params(RoadsQuery),
    responses(
        (status = 200, description = "GeoJSON FeatureCollection of lines", body = RoadCollection),
        (status = 400, description = "Malformed or out-of-range bbox or zoom", body = ErrorBody),
        (status = 503, description = "Over the concurrency limit", body = ErrorBody),
    ))]
pub async fn map_roads(
    State(state): State<AppState>,
    permit: InFlightPermit,
    ApiQuery(query): ApiQuery<RoadsQuery>,
) -> Result<Json<RoadCollection>, ApiError> {
    let bbox = parse_bbox(&query.bbox)?;
    if query.zoom > MAX_ZOOM {
        return Err(ApiError::invalid_parameter(format!(
            "zoom: {} is above the largest zoom, {MAX_ZOOM}",
            query.zoom
        )));
    }
    let graph = state.graph.clone();
    let limit = state.limits.max_features;
    let collection = state
        .run_blocking(Some(permit), move || {
            roads_in(&graph, bbox, query.zoom, limit)
        })
        .await?;
    Ok(Json(collection))
}

/// The snake_case OSM name of a class.
pub fn class_name(class: RoadClass) -> &'static str {
    match class {
        RoadClass::Motorway => "motorway",
        RoadClass::MotorwayLink => "motorway_link",
        RoadClass::Trunk => "trunk",
        RoadClass::TrunkLink => "trunk_link",
        RoadClass::Primary => "primary",
        RoadClass::PrimaryLink => "primary_link",
        RoadClass::Secondary => "secondary",
        RoadClass::SecondaryLink => "secondary_link",
        RoadClass::Tertiary => "tertiary",
        RoadClass::TertiaryLink => "tertiary_link",
        RoadClass::Unclassified => "unclassified",
        RoadClass::Residential => "residential",
        RoadClass::LivingStreet => "living_street",
        RoadClass::Service => "service",
        RoadClass::Ferry => "ferry",
    }
}

/// The lowest zoom at which a class is drawn.
pub fn min_zoom(class: RoadClass) -> u8 {
    match class {
        RoadClass::Motorway | RoadClass::Trunk | RoadClass::Primary | RoadClass::Ferry => 0,
        RoadClass::MotorwayLink | RoadClass::TrunkLink | RoadClass::Secondary => 10,
        RoadClass::PrimaryLink => 11,
        RoadClass::SecondaryLink | RoadClass::Tertiary | RoadClass::TertiaryLink => 12,
        RoadClass::Unclassified | RoadClass::Residential | RoadClass::LivingStreet => 13,
        RoadClass::Service => 15,
    }
}

/// Metres per pixel at `zoom` and latitude `lat_deg` on a Web Mercator map.
pub fn metres_per_pixel(zoom: u8, lat_deg: f64) -> f64 {
    EQUATOR_M_PER_PX_Z0 * lat_deg.to_radians().cos() / f64::from(1u32 << zoom.min(MAX_ZOOM))
}

fn overlaps(bbox: [f64; 4], shape: &[[f64; 2]]) -> bool {
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in shape {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    lo[0] <= bbox[2] && hi[0] >= bbox[0] && lo[1] <= bbox[3] && hi[1] >= bbox[1]
}

/// Coordinates to a precision that a pixel at `zoom` cannot tell apart (1.1 m below 17).
fn round_to(p: [f64; 2], zoom: u8) -> [f64; 2] {
    let scale = if zoom >= 17 { 1e6 } else { 1e5 };
    [
        (p[0] * scale).round() / scale,
        (p[1] * scale).round() / scale,
    ]
}

pub fn roads_in(graph: &RoadGraph, bbox: [f64; 4], zoom: u8, limit: usize) -> RoadCollection {
    let tolerance_m = TOLERANCE_PX * metres_per_pixel(zoom, (bbox[1] + bbox[3]) / 2.0);
    let mut features = Vec::new();
    let mut truncated = false;
    for edge in 0..graph.num_edges() as u32 {
        let e = edge as usize;
        let twin = graph.edge_reverse[e];
        if twin != NO_EDGE && twin < edge {
            continue;
        }
        let class = graph.edge_class[e];
        if zoom < min_zoom(class) {
            continue;
        }
        let shape = graph.edge_shape(edge);
        if shape.len() < 2 || !overlaps(bbox, shape) {
            continue;
        }
        if features.len() == limit {
            truncated = true;
            break;
        }
        let mut coordinates: Vec<[f64; 2]> = simplify_lonlat(shape, tolerance_m)
            .into_iter()
            .map(|p| round_to(p, zoom))
            .collect();
        coordinates.dedup();
        if coordinates.len() < 2 {
            // A road shorter than the rounding: still a line, from end to end.
            coordinates = vec![round_to(shape[0], 17), round_to(shape[shape.len() - 1], 17)];
        }
        let flags = graph.edge_flags[e];
        features.push(RoadFeature {
            kind: "Feature".to_string(),
            geometry: LineString::new(coordinates),
            properties: RoadProperties {
                class: class_name(class).to_string(),
                oneway: twin == NO_EDGE,
                bridge: flags & edge_flags::BRIDGE != 0,
                tunnel: flags & edge_flags::TUNNEL != 0,
                edge,
                way_id: graph.edge_way_id[e],
                speed_kmh: (f64::from(graph.edge_speed_kmh[e]) * 10.0).round() / 10.0,
            },
        });
    }
    RoadCollection {
        kind: "FeatureCollection".to_string(),
        features,
        truncated,
        zoom,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_appear_by_zoom_and_every_class_has_its_osm_name() {
        assert_eq!(min_zoom(RoadClass::Motorway), 0);
        assert!(min_zoom(RoadClass::Residential) > min_zoom(RoadClass::Secondary));
        assert!(min_zoom(RoadClass::Service) > min_zoom(RoadClass::Residential));
        for class in RoadClass::ALL {
            let json = serde_json::to_value(class).unwrap_or_default();
            assert_eq!(json.as_str(), Some(class_name(class)));
        }
    }

    #[test]
    fn a_pixel_halves_with_each_zoom() {
        let z15 = metres_per_pixel(15, 43.73);
        assert!((z15 - 3.46).abs() < 0.01, "{z15}");
        assert!((metres_per_pixel(16, 43.73) * 2.0 - z15).abs() < 1e-9);
    }
}
