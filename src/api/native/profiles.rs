//! Vehicle and driver presets (`GET /v1/vehicles`, `/v1/drivers`), and resolving what a
//! request names — a preset, a stored profile's id, or inline parameters — into the
//! `Vehicle` and `Driver` the physics runs on.

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::auth::Reader;
use crate::api::error::{ApiError, ErrorBody};
use crate::api::state::{AppState, Caller, ProfileKind, StoredDocument};
use crate::powertrain::{self, Vehicle};
use crate::synth::{self, Driver};

pub use crate::powertrain::presets::DEFAULT_VEHICLE;
pub use crate::synth::drivers::DEFAULT_DRIVER;

/// A vehicle or driver: a preset name or a stored profile's id (a string), or the full
/// parameters inline (an object, as `GET /v1/vehicles/{id}` returns in `document`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum ProfileRef {
    /// Preset name or stored profile id.
    Name(String),
    /// Inline parameters.
    Inline(serde_json::Map<String, serde_json::Value>),
}

impl utoipa::PartialSchema for ProfileRef {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ObjectBuilder, OneOfBuilder, Type};
        OneOfBuilder::new()
            .item(
                ObjectBuilder::new()
                    .schema_type(Type::String)
                    .description(Some("Preset name or stored profile id")),
            )
            .item(
                ObjectBuilder::new()
                    .schema_type(Type::Object)
                    .description(Some("Inline parameters, as `document` of GET /v1/vehicles/{id} or /v1/drivers/{id}")),
            )
            .into()
    }
}

impl ToSchema for ProfileRef {}

/// One preset or stored profile. What `GET` returns here, a `POST` of the store accepts
/// back as a new profile (it reads `name` and `document`).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ProfileDocument {
    pub id: String,
    pub name: String,
    /// True for the built-in presets (they cannot be changed).
    pub preset: bool,
    /// The parameters: a `Vehicle` (mass, road load, powertrain ...) or a `Driver`
    /// (A_latmax, ΔC_max, acceleration peaks, easement time ...).
    #[schema(value_type = Object)]
    pub document: serde_json::Value,
    /// A stored profile's version (also its `ETag`, quoted); absent for presets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub version: Option<i64>,
}

/// A stored profile's answer, with its version as a strong `ETag`.
fn with_etag(document: ProfileDocument) -> Response {
    let version = document.version;
    let mut response = Json(document).into_response();
    if let Some(version) = version
        && let Ok(value) = HeaderValue::from_str(&format!("\"{version}\""))
    {
        response.headers_mut().insert(header::ETAG, value);
    }
    response
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ProfileList {
    pub profiles: Vec<ProfileDocument>,
}

fn preset_document(
    id: &str,
    document: Result<serde_json::Value, serde_json::Error>,
) -> Result<ProfileDocument, ApiError> {
    let document = document
        .map_err(|err| ApiError::internal(format!("cannot serialize preset {id}: {err}")))?;
    Ok(ProfileDocument {
        id: id.to_string(),
        name: id.to_string(),
        preset: true,
        document,
        version: None,
    })
}

fn vehicle_preset(id: &str) -> Option<Result<ProfileDocument, ApiError>> {
    powertrain::presets::get(id).map(|vehicle| preset_document(id, serde_json::to_value(vehicle)))
}

fn driver_preset(id: &str) -> Option<Result<ProfileDocument, ApiError>> {
    synth::drivers::get(id).map(|driver| preset_document(id, serde_json::to_value(driver)))
}

/// The vehicle presets.
#[utoipa::path(get, path = "/v1/vehicles", tag = "native",
    responses((status = 200, description = "Every vehicle preset", body = ProfileList)))]
pub async fn list_vehicles() -> Result<Json<ProfileList>, ApiError> {
    let profiles = powertrain::presets::names()
        .iter()
        .filter_map(|id| vehicle_preset(id))
        .collect::<Result<_, _>>()?;
    Ok(Json(ProfileList { profiles }))
}

/// One vehicle preset.
#[utoipa::path(get, path = "/v1/vehicles/{id}", tag = "native",
    params(("id" = String, Path, description = "Preset name (e.g. `volt-2013`) or stored profile id")),
    responses(
        (status = 200, description = "The preset or stored profile", body = ProfileDocument),
        (status = 404, description = "No such vehicle", body = ErrorBody),
    ))]
pub async fn get_vehicle(
    State(state): State<AppState>,
    caller: Reader,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    if let Some(document) = vehicle_preset(&id) {
        return Ok(Json(document?).into_response());
    }
    let caller = caller.0;
    let stored = stored(&state, &caller, ProfileKind::Vehicle, &id).await?;
    Ok(with_etag(ProfileDocument {
        id,
        name: stored.name,
        preset: false,
        document: stored.document,
        version: Some(stored.version),
    }))
}

/// The driver presets.
#[utoipa::path(get, path = "/v1/drivers", tag = "native",
    responses((status = 200, description = "Every driver preset", body = ProfileList)))]
pub async fn list_drivers() -> Result<Json<ProfileList>, ApiError> {
    let profiles = synth::drivers::names()
        .iter()
        .filter_map(|id| driver_preset(id))
        .collect::<Result<_, _>>()?;
    Ok(Json(ProfileList { profiles }))
}

/// One driver preset.
#[utoipa::path(get, path = "/v1/drivers/{id}", tag = "native",
    params(("id" = String, Path, description = "Preset name (e.g. `typical`) or stored profile id")),
    responses(
        (status = 200, description = "The preset or stored profile", body = ProfileDocument),
        (status = 404, description = "No such driver", body = ErrorBody),
    ))]
pub async fn get_driver(
    State(state): State<AppState>,
    caller: Reader,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    if let Some(document) = driver_preset(&id) {
        return Ok(Json(document?).into_response());
    }
    let caller = caller.0;
    let stored = stored(&state, &caller, ProfileKind::Driver, &id).await?;
    Ok(with_etag(ProfileDocument {
        id,
        name: stored.name,
        preset: false,
        document: stored.document,
        version: Some(stored.version),
    }))
}

fn unknown(kind: ProfileKind, id: &str) -> ApiError {
    let (noun, presets) = match kind {
        ProfileKind::Vehicle => ("vehicle", powertrain::presets::names()),
        ProfileKind::Driver => ("driver", synth::drivers::names()),
    };
    ApiError::not_found(format!(
        "unknown {noun} `{id}`: presets are {}",
        presets.join(", ")
    ))
}

/// Looks `name` up among the stored profiles visible to `caller`.
async fn stored(
    state: &AppState,
    caller: &Caller,
    kind: ProfileKind,
    name: &str,
) -> Result<StoredDocument, ApiError> {
    if let Some(source) = state.profile_source()
        && let Some(document) = source.document(caller, kind, name).await?
    {
        return Ok(document);
    }
    Err(unknown(kind, name))
}

/// The vehicle a request names (`field` names it in errors, e.g. `vehicle`).
pub async fn resolve_vehicle(
    state: &AppState,
    caller: &Caller,
    field: &str,
    spec: Option<&ProfileRef>,
) -> Result<Vehicle, ApiError> {
    let (vehicle, origin) = match spec {
        None => (preset_vehicle(DEFAULT_VEHICLE)?, "preset"),
        Some(ProfileRef::Name(name)) => match powertrain::presets::get(name) {
            Some(vehicle) => (vehicle, "preset"),
            None => {
                let stored = stored(state, caller, ProfileKind::Vehicle, name).await?;
                (parse_document::<Vehicle>(field, stored.document)?, "stored")
            }
        },
        Some(ProfileRef::Inline(object)) => (
            parse_document::<Vehicle>(field, serde_json::Value::Object(object.clone()))?,
            "inline",
        ),
    };
    vehicle
        .validate()
        .map_err(|err| ApiError::invalid_parameter(format!("{field} ({origin}): {err}")))?;
    Ok(vehicle)
}

/// The driver a request names.
pub async fn resolve_driver(
    state: &AppState,
    caller: &Caller,
    field: &str,
    spec: Option<&ProfileRef>,
) -> Result<Driver, ApiError> {
    let (driver, origin) = match spec {
        None => (preset_driver(DEFAULT_DRIVER)?, "preset"),
        Some(ProfileRef::Name(name)) => match synth::drivers::get(name) {
            Some(driver) => (driver, "preset"),
            None => {
                let stored = stored(state, caller, ProfileKind::Driver, name).await?;
                (parse_document::<Driver>(field, stored.document)?, "stored")
            }
        },
        Some(ProfileRef::Inline(object)) => (
            parse_document::<Driver>(field, serde_json::Value::Object(object.clone()))?,
            "inline",
        ),
    };
    driver
        .validate()
        .map_err(|err| ApiError::invalid_parameter(format!("{field} ({origin}): {err}")))?;
    Ok(driver)
}

fn preset_vehicle(name: &str) -> Result<Vehicle, ApiError> {
    powertrain::presets::get(name).ok_or_else(|| unknown(ProfileKind::Vehicle, name))
}

fn preset_driver(name: &str) -> Result<Driver, ApiError> {
    synth::drivers::get(name).ok_or_else(|| unknown(ProfileKind::Driver, name))
}

fn parse_document<T: serde::de::DeserializeOwned>(
    field: &str,
    document: serde_json::Value,
) -> Result<T, ApiError> {
    serde_json::from_value(document)
        .map_err(|err| ApiError::invalid_parameter(format!("{field}: {err}")))
}
