//! ecoroute's own JSON API under `/v1`. Coordinates are `[lon, lat]` everywhere.

use axum::Router;

use super::state::AppState;

pub fn routes() -> Router<AppState> {
    Router::new()
}
