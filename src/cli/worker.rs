//! `ecoroute worker`: runs fleet jobs from the database's queue, without serving HTTP.
//!
//! Every `serve` replica can run workers too; a separate worker process scales batch work
//! apart from request serving. Any number of them may run against one PostgreSQL: each
//! job is claimed under a lease, renewed while it runs, and taken up again by another
//! worker when its process dies. SIGTERM/SIGINT finish the current item, hand the job
//! back and exit.

use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;

use super::keys::DatabaseArgs;
use crate::jobs::callback::AllowList;
use crate::jobs::executor::FleetExecutor;
use crate::jobs::{CallbackPolicy, JobExecutor, JobRunner, RunnerConfig};
use crate::limits::Limits;

#[derive(Debug, Clone, clap::Args)]
pub struct WorkerArgs {
    /// Concurrent jobs in this process (`serve`: 0 runs none there).
    #[arg(
        long = "job-workers",
        env = "ECOROUTE_JOB_WORKERS",
        default_value_t = 2
    )]
    pub workers: usize,
    /// How long a claim lasts without renewal, in milliseconds: how soon a dead worker's
    /// job is taken up by another.
    #[arg(
        long = "job-lease-ms",
        env = "ECOROUTE_JOB_LEASE_MS",
        default_value_t = 30_000
    )]
    pub lease_ms: u64,
    /// Sleep between polls of an empty queue, in milliseconds.
    #[arg(
        long = "job-poll-ms",
        env = "ECOROUTE_JOB_POLL_MS",
        default_value_t = 500
    )]
    pub poll_ms: u64,
    /// Pause after each job item, in milliseconds, to leave CPU to request serving.
    #[arg(
        long = "job-item-pause-ms",
        env = "ECOROUTE_JOB_ITEM_PAUSE_MS",
        default_value_t = 0
    )]
    pub item_pause_ms: u64,
    /// Concurrent callback deliveries (a pool apart from the job workers; 0: none here).
    #[arg(
        long = "callback-workers",
        env = "ECOROUTE_CALLBACK_WORKERS",
        default_value_t = 2
    )]
    pub callback_workers: usize,
    /// Non-public networks or host names that job callbacks may reach, comma-separated
    /// (`10.1.0.0/16,hooks.internal`). By default only public addresses are called.
    #[arg(
        long = "callback-allow",
        env = "ECOROUTE_CALLBACK_ALLOW",
        default_value = "",
        value_parser = parse_allow_list
    )]
    pub callback_allow: AllowList,
}

fn parse_allow_list(text: &str) -> Result<AllowList, String> {
    AllowList::parse(text)
}

impl WorkerArgs {
    pub fn runner_config(&self) -> anyhow::Result<RunnerConfig> {
        anyhow::ensure!(self.lease_ms >= 100, "--job-lease-ms must be at least 100");
        anyhow::ensure!(self.poll_ms >= 1, "--job-poll-ms must be at least 1");
        Ok(RunnerConfig {
            workers: self.workers,
            lease: Duration::from_millis(self.lease_ms),
            // Three renewals per lease: one lost renewal does not lose the job.
            renew_every: Duration::from_millis((self.lease_ms / 3).max(30)),
            poll_interval: Duration::from_millis(self.poll_ms),
            item_pause: Duration::from_millis(self.item_pause_ms),
            callback_workers: self.callback_workers,
            callback: CallbackPolicy {
                allow: Arc::new(self.callback_allow.clone()),
                ..CallbackPolicy::default()
            },
            ..RunnerConfig::default()
        })
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub db: DatabaseArgs,
    #[command(flatten)]
    pub worker: WorkerArgs,
    /// A graph file written by `ecoroute build`, for `routes` and `matrix` jobs (without
    /// it this worker claims only `cycles` jobs and leaves the others to workers that
    /// have a graph).
    #[arg(long, env = "ECOROUTE_GRAPH")]
    pub graph: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub limits: JobLimitsArgs,
    #[command(flatten)]
    pub logging: super::telemetry::LogArgs,
}

/// The limits a worker's jobs share with the HTTP API: the same flags and environment as
/// `serve`'s, so a worker process snaps job points as the replicas that took the jobs do.
#[derive(Debug, Clone, clap::Args)]
pub struct JobLimitsArgs {
    /// Snapping radius when a job gives none, metres.
    #[arg(long, env = "ECOROUTE_SNAP_RADIUS_M", default_value_t = Limits::default().default_snap_radius_m)]
    pub snap_radius_m: f64,
    /// Largest snapping radius a job may ask for, metres.
    #[arg(long, env = "ECOROUTE_MAX_SNAP_RADIUS_M", default_value_t = Limits::default().max_snap_radius_m)]
    pub max_snap_radius_m: f64,
}

impl JobLimitsArgs {
    pub fn limits(&self) -> anyhow::Result<Limits> {
        let limits = Limits {
            default_snap_radius_m: self.snap_radius_m,
            max_snap_radius_m: self.max_snap_radius_m,
            // A worker serves no OSRM endpoint; keep the check satisfied.
            osrm_snap_radius_m: self
                .max_snap_radius_m
                .min(Limits::default().osrm_snap_radius_m),
            ..Limits::default()
        };
        limits.check()?;
        Ok(limits)
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    args.logging.init()?;
    let limits = args.limits.limits()?;
    let mut config = args.worker.runner_config()?;
    config.workers = config.workers.max(1);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let executor = match &args.graph {
        Some(path) => {
            let graph = crate::graph::RoadGraph::load(path)
                .with_context(|| format!("cannot load the graph file {}", path.display()))?;
            let engine = crate::routing::RouteEngine::new(Arc::new(graph))
                .map_err(|err| anyhow::anyhow!("cannot prepare routing: {err}"))?;
            FleetExecutor::with_engine(Arc::new(engine)).with_limits(limits)
        }
        None => FleetExecutor::without_graph().with_limits(limits),
    };
    runtime.block_on(async move {
        let store = args.db.open().await?;
        let executor: Arc<dyn JobExecutor> = Arc::new(executor);
        let handle = JobRunner::new(store.clone(), executor, config).spawn();
        tracing::info!(workers = handle.worker_ids().len(), "job workers running");
        crate::api::server::termination_signal().await;
        tracing::info!("stopping job workers");
        handle.stop().await;
        store.close().await;
        Ok(())
    })
}

/// The fleet part of `ecoroute serve`: database, keys policy, job workers.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeFleetArgs {
    #[command(flatten)]
    pub db: DatabaseArgs,
    #[command(flatten)]
    pub worker: WorkerArgs,
    /// Make routing, matrix, cycle and OSRM endpoints need an API key too.
    #[arg(long, env = "ECOROUTE_REQUIRE_KEY_FOR_ROUTING")]
    pub require_key_for_routing: bool,
    /// Requests per minute per API key (0: no limit).
    #[arg(long, env = "ECOROUTE_RATE_LIMIT_PER_MINUTE", default_value_t = crate::api::fleet::FleetConfig::default().rate_limit_per_minute)]
    pub rate_limit_per_minute: u32,
    /// Requests a key may make at once above the steady rate.
    #[arg(long, env = "ECOROUTE_RATE_LIMIT_BURST", default_value_t = crate::api::fleet::FleetConfig::default().rate_limit_burst)]
    pub rate_limit_burst: u32,
    /// Unknown API keys one client address may present per minute; past it that address
    /// is answered 429 without a lookup (0: no limit).
    #[arg(long, env = "ECOROUTE_FAILED_KEYS_PER_MINUTE", default_value_t = crate::api::fleet::FleetConfig::default().failed_keys_per_minute)]
    pub failed_keys_per_minute: u32,
    /// Requests per minute per client address without an API key (0: no limit).
    #[arg(long, env = "ECOROUTE_ANONYMOUS_RATE_LIMIT_PER_MINUTE", default_value_t = crate::api::fleet::FleetConfig::default().anonymous_per_minute)]
    pub anonymous_rate_limit_per_minute: u32,
    /// Requests a client address without a key may make at once above that rate.
    #[arg(long, env = "ECOROUTE_ANONYMOUS_RATE_LIMIT_BURST", default_value_t = crate::api::fleet::FleetConfig::default().anonymous_burst)]
    pub anonymous_rate_limit_burst: u32,
    /// Take the client address for the per-address limits from the last
    /// X-Forwarded-For entry (only behind a proxy that sets it, like docker/nginx.conf).
    #[arg(long, env = "ECOROUTE_TRUST_X_FORWARDED_FOR")]
    pub trust_x_forwarded_for: bool,
}

impl ServeFleetArgs {
    /// Opens the store, wraps `state`'s app with the fleet endpoints and starts this
    /// replica's job workers (none with `--job-workers 0`).
    pub async fn start(
        &self,
        state: crate::api::AppState,
    ) -> anyhow::Result<(axum::Router, Option<crate::jobs::RunnerHandle>)> {
        let config = self.worker.runner_config()?;
        let store = self.db.open().await?;
        // The served engine: a state exists only once routing is prepared on its graph.
        // The served engine and limits: a job routes as the same request over HTTP would.
        let executor = FleetExecutor::with_engine(Arc::clone(&state.engine))
            .with_limits((*state.limits).clone());
        let executor: Arc<dyn JobExecutor> = Arc::new(executor);
        let fleet = crate::api::fleet::Fleet::new(
            store.clone(),
            crate::api::fleet::FleetConfig {
                require_key_for_routing: self.require_key_for_routing,
                rate_limit_per_minute: self.rate_limit_per_minute,
                rate_limit_burst: self.rate_limit_burst,
                failed_keys_per_minute: self.failed_keys_per_minute,
                anonymous_per_minute: self.anonymous_rate_limit_per_minute,
                anonymous_burst: self.anonymous_rate_limit_burst,
                trust_forwarded_for: self.trust_x_forwarded_for,
                callback_allow: Arc::clone(&config.callback.allow),
                ..crate::api::fleet::FleetConfig::default()
            },
            Arc::clone(&executor),
        );
        let workers = (config.workers > 0 || config.callback_workers > 0)
            .then(|| JobRunner::new(store, executor, config).spawn());
        tracing::info!(
            database = %crate::store::redact_url(&self.db.database_url),
            job_workers = workers.as_ref().map_or(0, |w| w.worker_ids().len()),
            "fleet store open"
        );
        Ok((fleet.app(state), workers))
    }
}
