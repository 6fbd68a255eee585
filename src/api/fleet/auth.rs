//! `Authorization: Bearer KEY`: who is calling, whether they may, and how often.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Instant;

use axum::extract::{Request, State};
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::{Fleet, codes, store_error};
use crate::api::error::ApiError;
use crate::api::state::Caller;

/// A token bucket per key: `burst` requests at once, refilled at `per_minute / 60` a
/// second. Per replica: behind a balancer over N replicas a key gets up to N times the
/// rate, which is the price of keeping the hot path off the database.
#[derive(Debug)]
pub struct RateLimiter {
    per_second: f64,
    burst: f64,
    buckets: Mutex<HashMap<String, (f64, Instant)>>,
}

/// Buckets kept before idle ones are dropped (a full bucket forgets nothing).
const MAX_BUCKETS: usize = 100_000;

impl RateLimiter {
    pub fn new(per_minute: u32, burst: u32) -> RateLimiter {
        RateLimiter {
            per_second: f64::from(per_minute) / 60.0,
            burst: f64::from(burst.max(1)),
            buckets: Mutex::new(HashMap::new()),
        }
    }

    /// Takes one token for `key`; `Err(seconds)` to wait when none is left.
    pub fn check(&self, key: &str) -> Result<(), u32> {
        if self.per_second <= 0.0 {
            return Ok(());
        }
        let now = Instant::now();
        let mut buckets = match self.buckets.lock() {
            Ok(guard) => guard,
            Err(poisoned) => poisoned.into_inner(),
        };
        if buckets.len() >= MAX_BUCKETS {
            let (rate, burst) = (self.per_second, self.burst);
            buckets.retain(|_, (tokens, at)| {
                *tokens + now.duration_since(*at).as_secs_f64() * rate < burst
            });
        }
        let (tokens, at) = buckets.entry(key.to_owned()).or_insert((self.burst, now));
        let refilled =
            (*tokens + now.duration_since(*at).as_secs_f64() * self.per_second).min(self.burst);
        *at = now;
        if refilled >= 1.0 {
            *tokens = refilled - 1.0;
            Ok(())
        } else {
            *tokens = refilled;
            let wait_s = ((1.0 - refilled) / self.per_second).ceil();
            Err(wait_s.clamp(1.0, f64::from(u32::MAX)) as u32)
        }
    }
}

/// Whether a request without a key is refused.
fn needs_key(fleet: &Fleet, method: &Method, path: &str) -> bool {
    let read = method == Method::GET || method == Method::HEAD;
    if path == "/v1/jobs" || path.starts_with("/v1/jobs/") {
        return true;
    }
    let profiles = ["/v1/vehicles", "/v1/drivers"]
        .iter()
        .any(|p| path == *p || path.starts_with(&format!("{p}/")));
    if profiles {
        // Reading presets is open; writing (and calibrating) is a tenant's business.
        return !read;
    }
    let routing = [
        "/v1/routes",
        "/v1/matrix",
        "/v1/cycles/",
        "/v1/map/",
        "/route/",
        "/table/",
        "/nearest/",
    ]
    .iter()
    .any(|p| path.starts_with(p));
    routing && fleet.config.require_key_for_routing
}

fn unauthorized(message: &str) -> Response {
    let mut response =
        ApiError::new(StatusCode::UNAUTHORIZED, codes::UNAUTHORIZED, message).into_response();
    response
        .headers_mut()
        .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    response
}

/// The bearer token of the request: `Ok(None)` without an `Authorization` header.
fn bearer(request: &Request) -> Result<Option<&str>, &'static str> {
    let Some(value) = request.headers().get(header::AUTHORIZATION) else {
        return Ok(None);
    };
    let text = value
        .to_str()
        .map_err(|_| "the Authorization header is not ASCII")?;
    let (scheme, token) = text
        .split_once(' ')
        .ok_or("the Authorization header must be `Bearer KEY`")?;
    if !scheme.eq_ignore_ascii_case("bearer") || token.trim().is_empty() {
        return Err("the Authorization header must be `Bearer KEY`");
    }
    Ok(Some(token.trim()))
}

pub(super) async fn authenticate(
    State(fleet): State<Fleet>,
    mut request: Request,
    next: Next,
) -> Response {
    let token = match bearer(&request) {
        Ok(token) => token.map(str::to_owned),
        Err(message) => return unauthorized(message),
    };
    match token {
        Some(token) => {
            let found = match fleet.store.authenticate(&token).await {
                Ok(found) => found,
                Err(err) => return store_error(err).into_response(),
            };
            let Some(found) = found else {
                return unauthorized("the API key is unknown or revoked");
            };
            if let Err(wait_s) = fleet.limiter.check(&found.key_id) {
                let mut error = ApiError::new(
                    StatusCode::TOO_MANY_REQUESTS,
                    codes::RATE_LIMITED,
                    format!("this key is over its rate limit; retry in {wait_s} s"),
                );
                error.retry_after_s = Some(wait_s);
                return error.into_response();
            }
            request.extensions_mut().insert(Caller {
                tenant_id: Some(found.tenant_id),
            });
        }
        None => {
            if needs_key(&fleet, request.method(), request.uri().path()) {
                return unauthorized("this endpoint needs `Authorization: Bearer KEY`");
            }
        }
    }
    next.run(request).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bucket_empties_then_says_how_long_to_wait() {
        let limiter = RateLimiter::new(60, 3);
        for _ in 0..3 {
            assert_eq!(limiter.check("k"), Ok(()));
        }
        assert_eq!(limiter.check("k"), Err(1));
        // Another key has its own bucket.
        assert_eq!(limiter.check("other"), Ok(()));
        let off = RateLimiter::new(0, 1);
        for _ in 0..100 {
            assert_eq!(off.check("k"), Ok(()));
        }
    }
}
