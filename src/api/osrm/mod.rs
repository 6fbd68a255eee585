//! OSRM-compatible endpoints: `/route/v1`, `/table/v1`, `/nearest/v1`, with OSRM's
//! response shapes and codes, so that existing OSRM clients work unchanged.

pub mod params;
pub mod shapes;

use axum::Router;

use super::state::AppState;

pub fn routes() -> Router<AppState> {
    Router::new()
}
