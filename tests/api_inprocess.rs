//! The service in-process, through `tower::ServiceExt::oneshot`: no socket.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use ecoroute::api::{AppState, ErrorBody, Limits, app};
use ecoroute::graph::RoadGraph;
use tower::ServiceExt;

fn empty_state() -> AppState {
    AppState::new(Arc::new(RoadGraph::default()), Limits::default(), "empty")
}

async fn call(
    state: AppState,
    request: Request<Body>,
) -> (StatusCode, axum::http::HeaderMap, Vec<u8>) {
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
    (status, headers, body)
}

fn get(uri: &str) -> Request<Body> {
    Request::builder()
        .uri(uri)
        .body(Body::empty())
        .expect("request")
}

#[tokio::test]
async fn health_answers_and_carries_a_request_id() {
    let (status, headers, body) = call(empty_state(), get("/health")).await;
    assert_eq!(status, StatusCode::OK);
    assert!(headers.contains_key("x-request-id"));
    let json: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(json["status"], "ok");
}

#[tokio::test]
async fn a_given_request_id_is_echoed() {
    let request = Request::builder()
        .uri("/health")
        .header("x-request-id", "abc-123")
        .body(Body::empty())
        .unwrap();
    let (_, headers, _) = call(empty_state(), request).await;
    assert_eq!(headers["x-request-id"], "abc-123");
}

#[tokio::test]
async fn ready_is_503_without_a_graph() {
    let (status, _, body) = call(empty_state(), get("/ready")).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE);
    let json: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(json["status"], "not_ready");
}

#[tokio::test]
async fn unknown_paths_get_json_errors_in_the_right_shape() {
    let (status, _, body) = call(empty_state(), get("/v1/nothing-here")).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    let err: ErrorBody = serde_json::from_slice(&body).unwrap();
    assert_eq!(err.code, "NotFound");

    let (status, _, body) = call(empty_state(), get("/match/v1/driving/1,2;3,4")).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let err: ErrorBody = serde_json::from_slice(&body).unwrap();
    assert_eq!(err.code, "InvalidUrl");
}

#[tokio::test]
async fn metrics_and_documents_are_served() {
    let state = empty_state();
    let _ = call(state.clone(), get("/health")).await;
    let (status, headers, body) = call(state.clone(), get("/metrics")).await;
    assert_eq!(status, StatusCode::OK);
    assert!(
        headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/plain")
    );
    let text = String::from_utf8(body).unwrap();
    assert!(text.contains("http_requests_total"), "{text}");
    assert!(
        text.contains("http_request_duration_seconds_bucket"),
        "{text}"
    );

    let (status, _, body) = call(state.clone(), get("/openapi.json")).await;
    assert_eq!(status, StatusCode::OK);
    let doc: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert!(doc["paths"]["/health"].is_object());
    let (status, _, body) = call(state.clone(), get("/openapi.yaml")).await;
    assert_eq!(status, StatusCode::OK);
    assert!(String::from_utf8(body).unwrap().contains("/health"));
    let (status, _, _) = call(state, get("/docs/")).await;
    assert_eq!(status, StatusCode::OK);
}

fn post_json(uri: &str, body: &serde_json::Value) -> Request<Body> {
    Request::builder()
        .method("POST")
        .uri(uri)
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body.to_string()))
        .expect("request")
}

#[tokio::test]
async fn cycle_evaluation_matches_the_powertrain() {
    let time_s: Vec<f64> = (0..=60).map(f64::from).collect();
    let speed_mps: Vec<f64> = time_s.iter().map(|&t| (t * 0.5).min(15.0)).collect();
    let body =
        serde_json::json!({"time_s": time_s, "speed_mps": speed_mps, "vehicle": "volt-2013"});
    let (status, _, bytes) = call(empty_state(), post_json("/v1/cycles/evaluate", &body)).await;
    let json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(status, StatusCode::OK, "{json}");
    let vehicle = ecoroute::powertrain::presets::get("volt-2013").unwrap();
    let trace = ecoroute::powertrain::DriveTrace::new(time_s, speed_mps);
    let direct = ecoroute::powertrain::simulate(&vehicle, &trace).unwrap();
    assert_eq!(json["dc_wh"].as_f64().unwrap(), direct.dc_wh);
    assert_eq!(json["distance_m"].as_f64().unwrap(), direct.distance_m);
    assert!(json["breakdown"]["aerodynamic_wh"].as_f64().unwrap() > 0.0);
}

#[tokio::test]
async fn presets_are_listed_fetched_and_accepted_back_inline() {
    let (status, _, bytes) = call(empty_state(), get("/v1/vehicles")).await;
    assert_eq!(status, StatusCode::OK);
    let json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    assert!(
        json["profiles"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p["id"] == "volt-2013")
    );
    let (status, _, bytes) = call(empty_state(), get("/v1/vehicles/volt-2013")).await;
    assert_eq!(status, StatusCode::OK);
    let json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    let body = serde_json::json!({"time_s": [0, 1, 2], "speed_mps": [0, 1, 2], "vehicle": json["document"]});
    let (status, _, _) = call(empty_state(), post_json("/v1/cycles/evaluate", &body)).await;
    assert_eq!(status, StatusCode::OK);

    let (status, _, bytes) = call(empty_state(), get("/v1/drivers/typical")).await;
    assert_eq!(status, StatusCode::OK);
    let json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    assert!(json["document"]["a_lat_max_mps2"].is_number());
    for (uri, code) in [
        ("/v1/vehicles/delorean", "NotFound"),
        ("/v1/drivers/stig", "NotFound"),
    ] {
        let (status, _, bytes) = call(empty_state(), get(uri)).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
        let err: ErrorBody = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(err.code, code);
    }
}

#[tokio::test]
async fn bad_traces_are_400_naming_the_problem() {
    for body in [
        serde_json::json!({"time_s": [0, 1, 2], "speed_mps": [0, 1]}),
        serde_json::json!({"time_s": [0, 2, 1], "speed_mps": [0, 1, 1]}),
        serde_json::json!({"time_s": [0, 1], "speed_mps": [0, -3]}),
        serde_json::json!({"time_s": [0, 1], "speed_mps": [0, 1], "initial_soc": -0.5}),
        serde_json::json!({"time_s": [0, 1], "speed_mps": [0, 1], "vehicle": {"name": "x"}}),
    ] {
        let (status, _, bytes) = call(empty_state(), post_json("/v1/cycles/evaluate", &body)).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
        let err: ErrorBody = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(err.code, "InvalidParameter", "{body}");
    }
}
