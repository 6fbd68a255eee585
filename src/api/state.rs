//! What every handler shares: the road graph (and the engine that routes on it), the
//! limits, the concurrency budget and the readiness checks of optional backends.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;

use axum::extract::{FromRef, FromRequestParts};
use axum::http::request::Parts;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use super::auth::AccessPolicy;
use super::error::ApiError;
use crate::graph::RoadGraph;
use crate::routing::{RouteEngine, RoutingError};

pub use crate::limits::Limits;

/// A boxed future, so that checks of different backends fit one list.
pub type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;

/// A backend `/ready` must find reachable, such as the database.
pub trait ReadinessCheck: Send + Sync {
    /// Short name shown in `/ready`, e.g. `database`.
    fn name(&self) -> &str;
    /// `Err` with the reason when the backend cannot be used.
    fn check(&self) -> BoxFuture<'_, Result<(), String>>;
}

/// Who is calling a routing endpoint: a handler that takes it as an argument gets the
/// access checks of [`crate::api::auth`] (a key optional unless the server requires one).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Caller {
    pub tenant_id: Option<String>,
}

/// Which kind of profile a request names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProfileKind {
    Vehicle,
    Driver,
}

/// A stored profile as a [`ProfileSource`] gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredDocument {
    pub name: String,
    /// A `Vehicle` or `Driver` document.
    pub document: serde_json::Value,
    /// Its version, the strong ETag of its `GET`.
    pub version: i64,
}

/// Stored vehicle and driver profiles (persistence implements it): routes, matrices and
/// cycle evaluation look a name up here when it is not a preset.
pub trait ProfileSource: Send + Sync {
    /// The stored profile of that id visible to `caller`, or `None` when there is none
    /// (or it belongs to another tenant).
    fn document(
        &self,
        caller: &Caller,
        kind: ProfileKind,
        id: &str,
    ) -> BoxFuture<'_, Result<Option<StoredDocument>, ApiError>>;
}

/// A slot of the in-flight budget. The shedding middleware takes it for the request;
/// blocking work holds a clone until it really ends, so a request that timed out cannot
/// leave unbounded work running behind the budget's back.
#[derive(Clone)]
pub struct InFlightPermit(#[allow(dead_code)] Arc<OwnedSemaphorePermit>);

/// The slot the shedding layer took for this request, or, for a route mounted outside
/// that layer, one taken now (503 `Overloaded` when none is free).
impl FromRequestParts<AppState> for InFlightPermit {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        if let Some(permit) = parts.extensions.get::<InFlightPermit>() {
            return Ok(permit.clone());
        }
        state.try_acquire_in_flight().ok_or_else(|| {
            metrics::counter!(super::middleware::SHED_TOTAL).increment(1);
            ApiError::overloaded(state.limits.retry_after_s)
        })
    }
}

/// Shared state of the service. Cheap to clone.
#[derive(Clone)]
pub struct AppState {
    pub graph: Arc<RoadGraph>,
    /// Routes and matrices on `graph`.
    pub engine: Arc<RouteEngine>,
    pub limits: Arc<Limits>,
    /// Where the graph came from (file path or `fixture`), shown by `/ready`.
    pub graph_source: Arc<str>,
    /// What the map page at `/` shows as its base map.
    pub map: Arc<super::map::MapConfig>,
    readiness: Arc<[Arc<dyn ReadinessCheck>]>,
    profiles: Option<Arc<dyn ProfileSource>>,
    access: Arc<AccessPolicy>,
    in_flight: Arc<Semaphore>,
}

impl FromRef<AppState> for Arc<AccessPolicy> {
    fn from_ref(state: &AppState) -> Self {
        Arc::clone(&state.access)
    }
}

impl AppState {
    /// Prepares routing on `graph` (the engine's checks, snapping index and turn table).
    pub fn new(
        graph: Arc<RoadGraph>,
        limits: Limits,
        graph_source: impl Into<Arc<str>>,
    ) -> Result<Self, RoutingError> {
        let permits = limits.max_in_flight.max(1);
        let engine = Arc::new(RouteEngine::new(Arc::clone(&graph))?);
        Ok(Self {
            graph,
            engine,
            limits: Arc::new(limits),
            graph_source: graph_source.into(),
            map: Arc::new(super::map::MapConfig::default()),
            readiness: Arc::from(Vec::new()),
            profiles: None,
            access: Arc::new(AccessPolicy::open()),
            in_flight: Arc::new(Semaphore::new(permits)),
        })
    }

    /// Adds a backend that `/ready` checks (the persistence layer adds its database).
    pub fn with_readiness_check(mut self, check: Arc<dyn ReadinessCheck>) -> Self {
        let mut checks: Vec<_> = self.readiness.iter().cloned().collect();
        checks.push(check);
        self.readiness = Arc::from(checks);
        self
    }

    /// Sets the map page's base map (raster tiles instead of the road graph).
    pub fn with_map_config(mut self, map: super::map::MapConfig) -> Self {
        self.map = Arc::new(map);
        self
    }

    /// The key store and limits the access extractors apply (by default: no keys, no
    /// limits).
    pub fn with_access(mut self, access: Arc<AccessPolicy>) -> Self {
        self.access = access;
        self
    }

    /// Adds the store of custom vehicle and driver profiles.
    pub fn with_profile_source(mut self, profiles: Arc<dyn ProfileSource>) -> Self {
        self.profiles = Some(profiles);
        self
    }

    pub fn profile_source(&self) -> Option<&Arc<dyn ProfileSource>> {
        self.profiles.as_ref()
    }

    pub fn readiness_checks(&self) -> &[Arc<dyn ReadinessCheck>] {
        &self.readiness
    }

    /// A slot of the in-flight budget, or `None` when all are taken.
    pub fn try_acquire_in_flight(&self) -> Option<InFlightPermit> {
        Arc::clone(&self.in_flight)
            .try_acquire_owned()
            .ok()
            .map(|permit| InFlightPermit(Arc::new(permit)))
    }

    /// Requests being worked on now (including blocking work left by timed-out ones).
    pub fn in_flight(&self) -> usize {
        self.limits.max_in_flight.max(1) - self.in_flight.available_permits()
    }

    /// Runs CPU-bound work (routing, simulation) on the blocking pool, off the async
    /// workers, holding `permit` until the work ends. A panic inside becomes a 500.
    pub async fn run_blocking<T, F>(
        &self,
        permit: Option<InFlightPermit>,
        work: F,
    ) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce() -> T + Send + 'static,
    {
        let task = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            work()
        });
        task.await.map_err(|err| {
            tracing::error!(error = %err, "blocking work failed");
            ApiError::internal("the request failed inside the server; it has been logged")
        })
    }
}
