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
