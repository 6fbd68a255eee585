//! Layers every request passes: metrics, load shedding, the deadline, panics caught.

use std::any::Any;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::extract::{MatchedPath, Request, State};
use axum::http::Response;
use axum::middleware::Next;
use axum::response::IntoResponse;
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};

use super::error::ApiError;
use super::state::AppState;

/// Latency buckets in seconds, from sub-millisecond lookups to the longest matrices.
const LATENCY_BUCKETS_S: [f64; 14] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0,
];

pub const REQUESTS_TOTAL: &str = "http_requests_total";
pub const REQUEST_DURATION: &str = "http_request_duration_seconds";
pub const IN_FLIGHT: &str = "http_requests_in_flight";
pub const SHED_TOTAL: &str = "http_requests_shed_total";
pub const GRAPH_NODES: &str = "ecoroute_graph_nodes";
pub const GRAPH_EDGES: &str = "ecoroute_graph_edges";

/// The process-wide Prometheus recorder. `metrics` has one global recorder, so the first
/// app built installs it and later ones (tests build many) share it.
pub fn prometheus() -> &'static PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE.get_or_init(|| {
        let builder = PrometheusBuilder::new();
        let builder = match builder.set_buckets_for_metric(
            Matcher::Full(REQUEST_DURATION.to_string()),
            &LATENCY_BUCKETS_S,
        ) {
            Ok(builder) => builder,
            // Only an empty bucket list fails, and ours is a non-empty constant.
            Err(_) => PrometheusBuilder::new(),
        };
        match builder.install_recorder() {
            Ok(handle) => handle,
            Err(err) => {
                // Another recorder owns the process (an embedding program): serve an
                // empty exposition rather than fail.
                tracing::warn!(error = %err, "metrics recorder already installed elsewhere");
                PrometheusBuilder::new().build_recorder().handle()
            }
        }
    })
}

/// Counts requests and their latency by route template and status, and the in-flight gauge.
pub async fn record_metrics(request: Request, next: Next) -> Response<Body> {
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map(|path| path.as_str().to_owned())
        .unwrap_or_else(|| "unmatched".to_owned());
    let method = request.method().as_str().to_owned();
    let started = Instant::now();
    metrics::gauge!(IN_FLIGHT).increment(1.0);
    let response = next.run(request).await;
    metrics::gauge!(IN_FLIGHT).decrement(1.0);
    let status = response.status().as_u16().to_string();
    let labels = [("route", route), ("method", method), ("status", status)];
    metrics::counter!(REQUESTS_TOTAL, &labels).increment(1);
    metrics::histogram!(REQUEST_DURATION, &labels).record(started.elapsed().as_secs_f64());
    response
}

/// Sheds load: a request over the in-flight budget is answered 503 with `Retry-After`
/// at once instead of waiting in an unbounded queue.
pub async fn shed_load(
    State(state): State<AppState>,
    mut request: Request,
    next: Next,
) -> Response<Body> {
    match state.try_acquire_in_flight() {
        Some(permit) => {
            request.extensions_mut().insert(permit.clone());
            let response = next.run(request).await;
            drop(permit);
            response
        }
        None => {
            metrics::counter!(SHED_TOTAL).increment(1);
            ApiError::overloaded(state.limits.retry_after_s).into_response()
        }
    }
}

/// Answers 504 `Timeout` once the request's deadline has passed.
pub async fn deadline(
    State(state): State<AppState>,
    request: Request,
    next: Next,
) -> Response<Body> {
    let deadline_ms = state.limits.request_timeout_ms;
    match tokio::time::timeout(Duration::from_millis(deadline_ms), next.run(request)).await {
        Ok(response) => response,
        Err(_) => ApiError::timeout(deadline_ms).into_response(),
    }
}

/// Turns a handler panic into a logged 500 with the usual error body; the server goes on.
pub fn panic_response(panic: Box<dyn Any + Send + 'static>) -> Response<Body> {
    let detail = panic
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| panic.downcast_ref::<&str>().copied())
        .unwrap_or("(no message)");
    tracing::error!(panic = detail, "handler panicked");
    ApiError::internal("the request failed inside the server; it has been logged").into_response()
}
