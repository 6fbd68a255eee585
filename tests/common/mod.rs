//! Shared by the HTTP tests: the fixture town served in-process, and small request helpers.
#![allow(dead_code)]

use std::path::Path;
use std::sync::{Arc, OnceLock};

use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode, header};
use ecoroute::api::{AppState, Limits, app};
use ecoroute::graph::RoadGraph;
use ecoroute::graph::build::{BuildOptions, NoProgress, build_from_file};
use tower::ServiceExt;

pub const TOWN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/osm/town.osm");

/// The fixture's frame (fixtures/osm/README.md): metres east/north of (10.0 E, 50.0 N).
pub fn town(x_m: f64, y_m: f64) -> [f64; 2] {
    let m_per_deg_lat = 6_371_008.8_f64.to_radians();
    let m_per_deg_lon = m_per_deg_lat * 50.0_f64.to_radians().cos();
    [10.0 + x_m / m_per_deg_lon, 50.0 + y_m / m_per_deg_lat]
}

/// Corners of the town: A and B are the ends of Curvy Lane, C and D of Quarry Road.
pub fn a() -> [f64; 2] {
    town(0.0, 0.0)
}
pub fn b() -> [f64; 2] {
    town(2000.0, 0.0)
}
pub fn c() -> [f64; 2] {
    town(2000.0, -300.0)
}
pub fn n1() -> [f64; 2] {
    town(0.0, 300.0)
}

pub fn town_graph() -> Arc<RoadGraph> {
    static GRAPH: OnceLock<Arc<RoadGraph>> = OnceLock::new();
    GRAPH
        .get_or_init(|| {
            let (graph, _) =
                build_from_file(Path::new(TOWN), &BuildOptions::default(), &mut NoProgress)
                    .expect("the fixture town builds");
            Arc::new(graph)
        })
        .clone()
}

pub fn town_state_with(limits: Limits) -> AppState {
    AppState::new(town_graph(), limits, "fixture").expect("routing prepares on the town")
}

pub fn town_state() -> AppState {
    town_state_with(Limits::default())
}

pub struct Answer {
    pub status: StatusCode,
    pub headers: HeaderMap,
    pub body: Vec<u8>,
}

impl Answer {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|err| {
            panic!("not JSON ({err}): {}", String::from_utf8_lossy(&self.body))
        })
    }
}

pub async fn call(state: AppState, request: Request<Body>) -> Answer {
    let response = app(state)
        .oneshot(request)
        .await
        .expect("the router never fails");
    let status = response.status();
    let headers = response.headers().clone();
    let body = axum::body::to_bytes(response.into_body(), usize::MAX)
        .await
        .expect("body")
        .to_vec();
    Answer {
        status,
        headers,
        body,
    }
}

pub fn get(uri: &str) -> Request<Body> {
    Request::builder()
        .uri(uri)
        .body(Body::empty())
        .expect("request")
}

pub fn post_json(uri: &str, body: &serde_json::Value) -> Request<Body> {
    post_raw(uri, "application/json", body.to_string())
}

pub fn post_raw(uri: &str, content_type: &str, body: impl Into<Body>) -> Request<Body> {
    Request::builder()
        .method("POST")
        .uri(uri)
        .header(header::CONTENT_TYPE, content_type)
        .body(body.into())
        .expect("request")
}

/// `lon,lat;lon,lat` for OSRM URLs.
pub fn osrm_coords(points: &[[f64; 2]]) -> String {
    points
        .iter()
        .map(|p| format!("{:.7},{:.7}", p[0], p[1]))
        .collect::<Vec<_>>()
        .join(";")
}
