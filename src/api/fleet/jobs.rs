//! `POST /v1/jobs`, `GET /v1/jobs`, `GET /v1/jobs/{id}`, `GET /v1/jobs/{id}/results`.

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::{Value, json};

use super::profiles::{tenant, validated};
use super::{Fleet, store_error};
use crate::api::auth::Tenant;
use crate::api::error::{ApiError, ErrorBody};
use crate::api::extract::{ApiJson, ApiQuery};
use crate::powertrain;
use crate::store::{DEFAULT_MAX_ATTEMPTS, Job, NewJob, ProfileKind, StoreError};

/// Newest jobs listed by `GET /v1/jobs`.
const LIST_LIMIT: u32 = 100;
const DEFAULT_PAGE: u32 = 100;

fn job_view(job: &Job) -> Value {
    let fraction = if job.items_total == 0 {
        1.0
    } else {
        job.items_done as f64 / job.items_total as f64
    };
    json!({
        "id": job.id,
        "kind": job.kind,
        "status": job.status,
        "progress": {
            "done": job.items_done,
            "total": job.items_total,
            "fraction": fraction,
        },
        "error": job.error,
        "attempts": job.attempts,
        "callback": job.callback_url.as_ref().map(|url| json!({
            "url": url,
            "status": job.callback_status,
            "attempts": job.callback_attempts,
            "error": job.callback_error,
        })),
        "created_ms": job.created_ms,
        "started_ms": job.started_ms,
        "finished_ms": job.finished_ms,
        "results": format!("/v1/jobs/{}/results", job.id),
    })
}

/// Replaces a vehicle or driver named by a stored id with its full document (presets
/// and inline documents are left to the executor), so the job runs on the profile as it
/// is now, whichever replica takes it.
async fn resolve_stored(
    fleet: &Fleet,
    tenant: &str,
    kind: ProfileKind,
    request: &mut serde_json::Map<String, Value>,
) -> Result<(), ApiError> {
    let field = kind.noun();
    let document = match request.get(field) {
        Some(Value::String(name)) => {
            let preset = match kind {
                ProfileKind::Vehicle => powertrain::presets::get(name)
                    .map(|v| serde_json::to_value(v).map_err(|e| e.to_string())),
                ProfileKind::Driver => crate::synth::drivers::get(name)
                    .map(|d| serde_json::to_value(d).map_err(|e| e.to_string())),
            };
            match preset {
                Some(document) => document.map_err(ApiError::internal)?,
                None => match fleet.store.get_profile(kind, tenant, name).await {
                    Ok(profile) => profile.document,
                    Err(StoreError::NotFound { .. }) => {
                        return Err(ApiError::not_found(format!(
                            "unknown {field} `{name}`: neither a preset nor a stored profile"
                        )));
                    }
                    Err(err) => return Err(store_error(err)),
                },
            }
        }
        Some(inline) => validated(kind, inline)?,
        None => return Ok(()),
    };
    request.insert(field.into(), document);
    Ok(())
}

/// Queues a batch job; workers in any replica run it.
///
/// Kinds: `routes` (`pairs` of `origin`/`destination`), `matrix` (`sources`,
/// `destinations`; one result per source row), `cycles` (`traces`). `vehicle` and
/// `driver` take a preset name, a stored profile id or an inline document;
/// `callback_url` is POSTed the finished job's status.
#[utoipa::path(post, path = "/v1/jobs", tag = "fleet",
    security(("bearer" = [])),
    request_body(content = Object, description = "`kind` and that kind's fields", example = json!({
        "kind": "routes", "vehicle": "volt-2013",
        "pairs": [{"origin": [14.5035, 35.8989], "destination": [14.4950, 35.9050]}]
    })),
    responses(
        (status = 202, description = "Queued: the job (`id`, `status`, `progress`, ...); Location: its URL", body = Object),
        (status = 400, description = "Unknown kind, malformed or over-size request", body = ErrorBody),
        (status = 401, description = "No or unknown API key", body = ErrorBody),
        (status = 404, description = "Unknown vehicle or driver", body = ErrorBody),
        (status = 429, description = "Over the key's rate limit (see Retry-After)", body = ErrorBody),
        (status = 415, description = "Body is not `application/json`", body = ErrorBody),
        (status = 503, description = "Overloaded, or the database is unavailable or read-only (nothing was written)", body = ErrorBody),
    ))]
pub async fn submit(
    State(fleet): State<Fleet>,
    caller: Tenant,
    ApiJson(body): ApiJson<Value>,
) -> Result<Response, ApiError> {
    let tenant = tenant(caller)?;
    let Value::Object(mut request) = body else {
        return Err(ApiError::invalid_parameter("a job is a JSON object"));
    };
    let kind = match request.remove("kind") {
        Some(Value::String(kind)) => kind,
        _ => {
            return Err(ApiError::invalid_parameter(
                "kind: required, a string (e.g. \"cycles\")",
            ));
        }
    };
    let callback_url = match request.remove("callback_url") {
        None | Some(Value::Null) => None,
        Some(Value::String(url)) => {
            crate::jobs::callback::check_url(&url, &fleet.config.callback_allow)
                .map_err(|err| ApiError::invalid_parameter(err.to_string()))?;
            Some(url)
        }
        Some(_) => {
            return Err(ApiError::invalid_parameter(
                "callback_url: must be a string",
            ));
        }
    };
    resolve_stored(&fleet, &tenant, ProfileKind::Vehicle, &mut request).await?;
    resolve_stored(&fleet, &tenant, ProfileKind::Driver, &mut request).await?;
    let request = Value::Object(request);
    let executor = fleet.executor.clone();
    // Parsed and checked now, so a malformed job is a 400 naming the field; what is
    // stored is the request itself, which every worker parses again before it runs.
    let items_total = executor
        .prepare(&kind, &request)
        .map_err(ApiError::invalid_parameter)?
        .item_count();
    let job = fleet
        .store
        .enqueue_job(&NewJob {
            tenant_id: tenant,
            kind,
            request,
            items_total,
            callback_url,
            max_attempts: DEFAULT_MAX_ATTEMPTS,
        })
        .await
        .map_err(store_error)?;
    let mut response = (StatusCode::ACCEPTED, Json(job_view(&job))).into_response();
    if let Ok(location) = HeaderValue::from_str(&format!("/v1/jobs/{}", job.id)) {
        response.headers_mut().insert(header::LOCATION, location);
    }
    Ok(response)
}

/// The tenant's newest jobs.
#[utoipa::path(get, path = "/v1/jobs", tag = "fleet",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "`jobs`: the newest 100 jobs, newest first", body = Object),
        (status = 401, description = "No or unknown API key", body = ErrorBody),
        (status = 503, description = "Overloaded, or the database is unavailable or read-only (nothing was written)", body = ErrorBody),
    ))]
pub async fn list(State(fleet): State<Fleet>, caller: Tenant) -> Result<Json<Value>, ApiError> {
    let tenant = tenant(caller)?;
    let jobs = fleet
        .store
        .list_jobs(&tenant, LIST_LIMIT)
        .await
        .map_err(store_error)?;
    Ok(Json(
        json!({ "jobs": jobs.iter().map(job_view).collect::<Vec<_>>() }),
    ))
}

/// A job's status (`queued`, `running`, `done`, `failed`) and progress.
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "fleet",
    security(("bearer" = [])),
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "`id`, `kind`, `status`, `progress` {done, total, fraction}, `error`, `attempts`, `callback`, times, `results` URL", body = Object),
        (status = 401, description = "No or unknown API key", body = ErrorBody),
        (status = 404, description = "No such job for this tenant", body = ErrorBody),
        (status = 503, description = "Overloaded, or the database is unavailable or read-only (nothing was written)", body = ErrorBody),
    ))]
pub async fn status(
    State(fleet): State<Fleet>,
    caller: Tenant,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    let tenant = tenant(caller)?;
    let job = fleet
        .store
        .get_job(&tenant, &id)
        .await
        .map_err(store_error)?;
    Ok(Json(job_view(&job)))
}

#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ResultsQuery {
    /// Results with an index above this one (the `next` link sets it).
    pub after: Option<u64>,
    pub limit: Option<u32>,
}

/// A page of a job's results in index order, each with the `index` of its item and its
/// `result` or `error`; `next` links to the following page while more remain.
#[utoipa::path(get, path = "/v1/jobs/{id}/results", tag = "fleet",
    security(("bearer" = [])),
    params(("id" = String, Path, description = "Job id"), ResultsQuery),
    responses(
        (status = 200, description = "`id`, `status`, `results` [{index, result | error}], `next`", body = Object),
        (status = 400, description = "Bad `after` or `limit`", body = ErrorBody),
        (status = 401, description = "No or unknown API key", body = ErrorBody),
        (status = 404, description = "No such job for this tenant", body = ErrorBody),
        (status = 503, description = "Overloaded, or the database is unavailable or read-only (nothing was written)", body = ErrorBody),
    ))]
pub async fn results(
    State(fleet): State<Fleet>,
    caller: Tenant,
    Path(id): Path<String>,
    ApiQuery(query): ApiQuery<ResultsQuery>,
) -> Result<Json<Value>, ApiError> {
    let tenant = tenant(caller)?;
    let max = fleet.config.max_results_page.max(1);
    let limit = query.limit.unwrap_or(DEFAULT_PAGE.min(max));
    if limit == 0 || limit > max {
        return Err(ApiError::invalid_parameter(format!(
            "limit: must be 1 to {max}, not {limit}"
        )));
    }
    let job = fleet
        .store
        .get_job(&tenant, &id)
        .await
        .map_err(store_error)?;
    let page = fleet
        .store
        .list_results(&tenant, &id, query.after, limit)
        .await
        .map_err(store_error)?;
    let next = page
        .next_after_index
        .map(|after| format!("/v1/jobs/{id}/results?after={after}&limit={limit}"));
    Ok(Json(json!({
        "id": id,
        "status": job.status,
        "results": page.results,
        "next": next,
    })))
}

/// Makes a new secret for signing the tenant's job callbacks and returns it, the only time
/// it is shown; callbacks delivered from now on carry `X-Ecoroute-Signature` made with it
/// (`t=<unix seconds>,v1=<hex HMAC-SHA256(secret, "<t>.<body>")>`).
#[utoipa::path(post, path = "/v1/callback-secret", tag = "fleet",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "`secret`: the new signing secret, shown once; `header`, `scheme`", body = Object),
        (status = 401, description = "No or unknown API key", body = ErrorBody),
        (status = 429, description = "Over the key's rate limit (see Retry-After)", body = ErrorBody),
        (status = 503, description = "The database is unavailable or read-only", body = ErrorBody),
    ))]
pub async fn rotate_callback_secret(
    State(fleet): State<Fleet>,
    caller: Tenant,
) -> Result<Json<Value>, ApiError> {
    let tenant = tenant(caller)?;
    let secret = fleet
        .store
        .rotate_callback_secret(&tenant)
        .await
        .map_err(store_error)?;
    Ok(Json(json!({
        "secret": secret,
        "header": "X-Ecoroute-Signature",
        "scheme": "t=<unix seconds>,v1=<hex HMAC-SHA256(secret, \"<t>.<body>\")>",
    })))
}
