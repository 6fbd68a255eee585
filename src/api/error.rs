//! One error type for every HTTP answer that is not a success.
//!
//! Native `/v1` errors and OSRM-compatible errors share the JSON shape
//! `{"code": ..., "message": ...}`; they differ only in the codes and in the HTTP status
//! (osrm-routed answers every failed query with 400, so the OSRM endpoints do too).

use axum::Json;
use axum::extract::rejection::{JsonRejection, PathRejection, QueryRejection};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The body of every error answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ErrorBody {
    /// A stable machine-readable code, e.g. `InvalidCoordinate`, `NoRoute`, `TooBig`.
    pub code: String,
    /// What went wrong, naming the field or parameter.
    pub message: String,
}

/// Stable error codes. Native codes first, then OSRM's own.
pub mod codes {
    pub const INVALID_JSON: &str = "InvalidJson";
    pub const INVALID_PARAMETER: &str = "InvalidParameter";
    pub const INVALID_COORDINATE: &str = "InvalidCoordinate";
    pub const UNSUPPORTED_MEDIA_TYPE: &str = "UnsupportedMediaType";
    pub const NOT_FOUND: &str = "NotFound";
    pub const METHOD_NOT_ALLOWED: &str = "MethodNotAllowed";
    pub const PAYLOAD_TOO_LARGE: &str = "PayloadTooLarge";
    pub const OVERLOADED: &str = "Overloaded";
    pub const TIMEOUT: &str = "Timeout";
    pub const NOT_READY: &str = "NotReady";
    pub const INTERNAL: &str = "Internal";
    // Shared with OSRM: the same words mean the same things on both APIs.
    pub const NO_SEGMENT: &str = "NoSegment";
    pub const NO_ROUTE: &str = "NoRoute";
    pub const TOO_BIG: &str = "TooBig";
    // OSRM only.
    pub const INVALID_URL: &str = "InvalidUrl";
    pub const INVALID_QUERY: &str = "InvalidQuery";
    pub const INVALID_VALUE: &str = "InvalidValue";
    pub const INVALID_OPTIONS: &str = "InvalidOptions";
}

/// An error answer: status, code, message, and for overload the seconds to wait.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    pub status: StatusCode,
    pub code: &'static str,
    pub message: String,
    pub retry_after_s: Option<u32>,
}

impl ApiError {
    pub fn new(status: StatusCode, code: &'static str, message: impl Into<String>) -> Self {
        Self {
            status,
            code,
            message: message.into(),
            retry_after_s: None,
        }
    }

    pub fn bad_request(code: &'static str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, code, message)
    }

    pub fn invalid_parameter(message: impl Into<String>) -> Self {
        Self::bad_request(codes::INVALID_PARAMETER, message)
    }

    pub fn invalid_coordinate(message: impl Into<String>) -> Self {
        Self::bad_request(codes::INVALID_COORDINATE, message)
    }

    pub fn too_big(message: impl Into<String>) -> Self {
        Self::bad_request(codes::TOO_BIG, message)
    }

    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, codes::NOT_FOUND, message)
    }

    pub fn no_segment(message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, codes::NO_SEGMENT, message)
    }

    pub fn no_route(message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, codes::NO_ROUTE, message)
    }

    pub fn overloaded(retry_after_s: u32) -> Self {
        Self {
            retry_after_s: Some(retry_after_s),
            ..Self::new(
                StatusCode::SERVICE_UNAVAILABLE,
                codes::OVERLOADED,
                "the server is at its concurrency limit; retry later",
            )
        }
    }

    pub fn timeout(deadline_ms: u64) -> Self {
        Self::new(
            StatusCode::GATEWAY_TIMEOUT,
            codes::TIMEOUT,
            format!("the request took longer than the {deadline_ms} ms deadline"),
        )
    }

    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, codes::INTERNAL, message)
    }

    /// The same error as osrm-routed would report it: OSRM answers every failed query
    /// with 400, except overload and timeout, which keep their status so that clients
    /// back off.
    pub fn into_osrm(self) -> Self {
        let status = match self.status {
            StatusCode::SERVICE_UNAVAILABLE
            | StatusCode::GATEWAY_TIMEOUT
            | StatusCode::INTERNAL_SERVER_ERROR
            | StatusCode::PAYLOAD_TOO_LARGE => self.status,
            _ => StatusCode::BAD_REQUEST,
        };
        let code = match self.code {
            codes::INVALID_PARAMETER | codes::INVALID_COORDINATE => codes::INVALID_VALUE,
            codes::NOT_FOUND => codes::INVALID_VALUE,
            other => other,
        };
        Self {
            status,
            code,
            ..self
        }
    }

    pub fn body(&self) -> ErrorBody {
        ErrorBody {
            code: self.code.to_string(),
            message: self.message.clone(),
        }
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}: {}",
            self.status.as_u16(),
            self.code,
            self.message
        )
    }
}

impl std::error::Error for ApiError {}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut response = (self.status, Json(self.body())).into_response();
        if let Some(seconds) = self.retry_after_s {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(seconds));
        }
        response
    }
}

impl From<JsonRejection> for ApiError {
    fn from(rejection: JsonRejection) -> Self {
        match rejection {
            JsonRejection::JsonDataError(err) => {
                Self::invalid_parameter(format!("invalid request body: {}", err.body_text()))
            }
            JsonRejection::JsonSyntaxError(err) => Self::bad_request(
                codes::INVALID_JSON,
                format!("malformed JSON: {}", err.body_text()),
            ),
            JsonRejection::MissingJsonContentType(_) => Self::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                codes::UNSUPPORTED_MEDIA_TYPE,
                "expected `Content-Type: application/json`",
            ),
            other if other.status() == StatusCode::PAYLOAD_TOO_LARGE => Self::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                codes::PAYLOAD_TOO_LARGE,
                "the request body is over the size limit",
            ),
            other => Self::bad_request(codes::INVALID_JSON, other.body_text()),
        }
    }
}

impl From<QueryRejection> for ApiError {
    fn from(rejection: QueryRejection) -> Self {
        Self::invalid_parameter(format!("invalid query string: {}", rejection.body_text()))
    }
}

impl From<PathRejection> for ApiError {
    fn from(rejection: PathRejection) -> Self {
        Self::invalid_parameter(format!("invalid path: {}", rejection.body_text()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overload_carries_retry_after() {
        let response = ApiError::overloaded(2).into_response();
        assert_eq!(response.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(response.headers()[header::RETRY_AFTER], "2");
    }

    #[test]
    fn osrm_errors_are_400_with_osrm_codes() {
        let err = ApiError::invalid_coordinate("latitude 91 out of range").into_osrm();
        assert_eq!(err.status, StatusCode::BAD_REQUEST);
        assert_eq!(err.code, codes::INVALID_VALUE);
        let err = ApiError::no_route("unreachable").into_osrm();
        assert_eq!(err.status, StatusCode::BAD_REQUEST);
        assert_eq!(err.code, codes::NO_ROUTE);
        let err = ApiError::overloaded(1).into_osrm();
        assert_eq!(err.status, StatusCode::SERVICE_UNAVAILABLE);
    }
}
