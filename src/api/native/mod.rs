//! ecoroute's own JSON API under `/v1`. Coordinates are `[lon, lat]` everywhere.

pub mod features;

use axum::Router;
use axum::routing::get;

use super::state::AppState;

pub fn routes() -> Router<AppState> {
    Router::new().route("/v1/map/features", get(features::map_features))
}
