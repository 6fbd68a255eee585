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
use crate::jobs::executor::FleetExecutor;
use crate::jobs::{JobExecutor, JobRunner, RunnerConfig};

#[derive(Debug, Clone, clap::Args)]
pub struct WorkerArgs {
    /// Concurrent jobs in this process.
    #[arg(long, env = "ECOROUTE_JOB_WORKERS", default_value_t = 2)]
    pub workers: usize,
    /// How long a claim lasts without renewal, in milliseconds: how soon a dead worker's
    /// job is taken up by another.
    #[arg(long, env = "ECOROUTE_JOB_LEASE_MS", default_value_t = 30_000)]
    pub lease_ms: u64,
    /// Sleep between polls of an empty queue, in milliseconds.
    #[arg(long, env = "ECOROUTE_JOB_POLL_MS", default_value_t = 500)]
    pub poll_ms: u64,
    /// Pause after each job item, in milliseconds, to leave CPU to request serving.
    #[arg(long, env = "ECOROUTE_JOB_ITEM_PAUSE_MS", default_value_t = 0)]
    pub item_pause_ms: u64,
}

impl WorkerArgs {
    pub fn runner_config(&self) -> anyhow::Result<RunnerConfig> {
        anyhow::ensure!(self.lease_ms >= 100, "--lease-ms must be at least 100");
        anyhow::ensure!(self.poll_ms >= 1, "--poll-ms must be at least 1");
        Ok(RunnerConfig {
            workers: self.workers.max(1),
            lease: Duration::from_millis(self.lease_ms),
            // Three renewals per lease: one lost renewal does not lose the job.
            renew_every: Duration::from_millis((self.lease_ms / 3).max(30)),
            poll_interval: Duration::from_millis(self.poll_ms),
            item_pause: Duration::from_millis(self.item_pause_ms),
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
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .json()
        .with_writer(std::io::stderr)
        .try_init();
    let config = args.worker.runner_config()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    runtime.block_on(async move {
        let store = args.db.open().await?;
        let executor: Arc<dyn JobExecutor> = Arc::new(FleetExecutor);
        let handle = JobRunner::new(store.clone(), executor, config).spawn();
        tracing::info!(workers = handle.worker_ids().len(), "job workers running");
        crate::api::server::termination_signal().await;
        tracing::info!("stopping job workers");
        handle.stop().await;
        store.close().await;
        Ok(())
    })
}
