//! Durable fleet batch jobs: workers that drain the queue kept by [`crate::store`].
//!
//! A [`JobRunner`] runs `workers` job loops and `callback_workers` delivery loops in the
//! current tokio runtime. Each job loop claims a job under a lease, renews the lease on a
//! timer while it works, computes the items that have no result yet (so a job taken over
//! from a dead worker resumes where that worker stopped), writes each item's outcome as
//! soon as it has it and marks the job done. The completion callback is not the job
//! worker's business: the delivery loops, a pool of their own, claim due callbacks one
//! attempt at a time (a slow or silent receiver holds one deliverer for at most the
//! attempt timeout, and never a job worker), and a failed attempt is rescheduled in the
//! database with exponential backoff. What an item *is* belongs to a [`JobExecutor`] (the
//! routing engine implements it): it parses a job's request once into a [`PreparedJob`],
//! and the runner knows only indices.
//!
//! Stopping ([`RunnerHandle::stop`]) lets each loop finish the item it is computing, then
//! hands its job back to the queue at once instead of waiting for the lease to run out.
//! A process killed outright leaves its leases to expire; then any replica takes over.

pub mod callback;
pub mod executor;

use std::collections::HashSet;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serde_json::{Value, json};
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::store::{CallbackStatus, Job, Store, StoreError};
use callback::{AllowList, CallbackClient};

/// What a job's items are and how one is computed.
pub trait JobExecutor: Send + Sync + 'static {
    /// The job kinds this executor can run here: a worker claims only these (one without
    /// a road graph never takes a `routes` job it would only fail).
    fn kinds(&self) -> Vec<String>;

    /// Parses and checks a request of `kind` once: the job ready to compute item by item,
    /// or why it cannot run. Called when a job is submitted (an `Err` is the 400) and
    /// again, in the worker, before it runs (the stored request may no longer make sense
    /// to this version).
    fn prepare(&self, kind: &str, request: &Value) -> Result<Arc<dyn PreparedJob>, String>;
}

/// A job's request parsed and checked by [`JobExecutor::prepare`]: its items are computed
/// from this, never from the JSON again.
pub trait PreparedJob: Send + Sync {
    /// How many items the job holds (result indices `0..count`).
    fn item_count(&self) -> u64;

    /// Computes item `index`. An `Err` is that item's result (a pair that cannot be
    /// routed), not a failure of the job. Runs on tokio's blocking pool; must be
    /// deterministic, since after a crash an item may be computed twice and the first
    /// stored outcome wins.
    fn execute_item(&self, index: u64) -> Result<Value, String>;
}

/// Bounds on completion-callback delivery.
#[derive(Debug, Clone)]
pub struct CallbackPolicy {
    /// Attempts in all, across deliverers.
    pub max_attempts: u32,
    pub first_backoff: Duration,
    pub max_backoff: Duration,
    /// Bound on one attempt, connect included.
    pub timeout: Duration,
    /// Non-public networks and hosts callbacks may reach (none by default).
    pub allow: Arc<AllowList>,
}

impl Default for CallbackPolicy {
    fn default() -> Self {
        CallbackPolicy {
            max_attempts: 5,
            first_backoff: Duration::from_secs(1),
            max_backoff: Duration::from_secs(30),
            timeout: Duration::from_secs(10),
            allow: Arc::new(AllowList::default()),
        }
    }
}

impl CallbackPolicy {
    /// The wait before attempt `attempts + 1`, after `attempts` failed ones.
    fn backoff(&self, attempts: u32) -> Duration {
        let doublings = attempts.saturating_sub(1).min(20);
        (self.first_backoff * 2u32.pow(doublings)).min(self.max_backoff)
    }
}

#[derive(Debug, Clone)]
pub struct RunnerConfig {
    /// Prefix of the worker ids (one replica's name); ids get a loop number and a random
    /// suffix so that a restarted process never mistakes an old lease for its own.
    pub name: String,
    /// Concurrent worker loops (jobs in progress at once) in this process.
    pub workers: usize,
    /// Concurrent callback deliveries in this process (0: this process delivers none).
    pub callback_workers: usize,
    /// How long a claim lasts without renewal: how soon a dead worker's job is taken up.
    pub lease: Duration,
    /// How often a live worker renews (well under `lease`).
    pub renew_every: Duration,
    /// Sleep between polls of an empty queue.
    pub poll_interval: Duration,
    /// Pause after each item, to keep batch work from starving request serving on a
    /// replica that does both (zero: none).
    pub item_pause: Duration,
    pub callback: CallbackPolicy,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        RunnerConfig {
            name: format!("ecoroute-{}", std::process::id()),
            workers: 2,
            callback_workers: 2,
            lease: Duration::from_secs(30),
            renew_every: Duration::from_secs(10),
            poll_interval: Duration::from_millis(500),
            item_pause: Duration::ZERO,
            callback: CallbackPolicy::default(),
        }
    }
}

/// The worker pool. See the module documentation.
pub struct JobRunner<E: JobExecutor + ?Sized> {
    store: Store,
    executor: Arc<E>,
    config: RunnerConfig,
}

/// Running workers; [`RunnerHandle::stop`] ends them gracefully.
pub struct RunnerHandle {
    stop: watch::Sender<bool>,
    tasks: Vec<JoinHandle<()>>,
    worker_ids: Vec<String>,
}

impl RunnerHandle {
    /// Asks every worker to stop after its current item and waits until they have.
    pub async fn stop(self) {
        let _ = self.stop.send(true);
        for task in self.tasks {
            if let Err(err) = task.await {
                tracing::error!(error = %err, "job worker task ended abnormally");
            }
        }
    }

    pub fn worker_ids(&self) -> &[String] {
        &self.worker_ids
    }
}

/// The store trouble a polling loop is in, so that a database that stays read-only or
/// unreachable is logged when it starts, every minute while it lasts and when it ends,
/// not at every poll.
#[derive(Default)]
struct Trouble {
    since: Option<std::time::Instant>,
    last_logged: Option<std::time::Instant>,
    last_error: String,
}

impl Trouble {
    const REPEAT: Duration = Duration::from_secs(60);

    fn report(&mut self, worker_id: &str, what: &str, err: &StoreError) {
        let now = std::time::Instant::now();
        let text = err.to_string();
        let due = self
            .last_logged
            .is_none_or(|at| now.duration_since(at) >= Self::REPEAT);
        if text != self.last_error || due {
            let for_s = self
                .since
                .map_or(0.0, |at| now.duration_since(at).as_secs_f64());
            tracing::warn!(worker = %worker_id, error = %text, for_s, "{what}");
            self.last_logged = Some(now);
            self.last_error = text;
        }
        self.since.get_or_insert(now);
    }

    fn cleared(&mut self, worker_id: &str) {
        if let Some(since) = self.since.take() {
            tracing::info!(
                worker = %worker_id,
                after_s = since.elapsed().as_secs_f64(),
                "the store answers again"
            );
            self.last_logged = None;
            self.last_error.clear();
        }
    }
}

/// How a job's run ended, for the loop (and the logs).
#[derive(Debug, PartialEq, Eq)]
enum RunEnd {
    Finished,
    Stopped,
    LeaseLost,
    StoreTrouble,
}

impl<E: JobExecutor + ?Sized> JobRunner<E> {
    pub fn new(store: Store, executor: Arc<E>, config: RunnerConfig) -> Self {
        JobRunner {
            store,
            executor,
            config,
        }
    }

    /// Starts the job and callback loops on the current tokio runtime.
    pub fn spawn(self) -> RunnerHandle {
        let (stop_tx, stop_rx) = watch::channel(false);
        let client = if self.config.callback_workers > 0 {
            match CallbackClient::new(
                Arc::clone(&self.config.callback.allow),
                self.config.callback.timeout,
            ) {
                Ok(client) => Some(client),
                Err(err) => {
                    tracing::error!(error = %err, "callbacks will not be delivered");
                    None
                }
            }
        } else {
            None
        };
        let runner = Arc::new(self);
        let mut tasks = Vec::new();
        let mut worker_ids = Vec::new();
        let mut new_id = |role: &str, n: usize| {
            let suffix = uuid::Uuid::new_v4().simple().to_string();
            let id = format!("{}-{role}{n}-{}", runner.config.name, &suffix[..8]);
            worker_ids.push(id.clone());
            id
        };
        for n in 0..runner.config.workers {
            let worker_id = new_id("w", n);
            let runner = Arc::clone(&runner);
            let stop = stop_rx.clone();
            tasks.push(tokio::spawn(async move {
                runner.worker_loop(worker_id, stop).await;
            }));
        }
        if let Some(client) = client {
            for n in 0..runner.config.callback_workers {
                let worker_id = new_id("cb", n);
                let runner = Arc::clone(&runner);
                let stop = stop_rx.clone();
                let client = client.clone();
                tasks.push(tokio::spawn(async move {
                    runner.callback_loop(worker_id, client, stop).await;
                }));
            }
        }
        RunnerHandle {
            stop: stop_tx,
            tasks,
            worker_ids,
        }
    }

    fn lease_ms(&self) -> u64 {
        u64::try_from(self.config.lease.as_millis()).unwrap_or(u64::MAX)
    }

    async fn worker_loop(&self, worker_id: String, mut stop: watch::Receiver<bool>) {
        let kinds = self.executor.kinds();
        tracing::info!(worker = %worker_id, kinds = ?kinds, "job worker started");
        let mut trouble = Trouble::default();
        while !*stop.borrow() {
            match self
                .store
                .claim_next(&worker_id, self.lease_ms(), &kinds)
                .await
            {
                Ok(Some(job)) => {
                    trouble.cleared(&worker_id);
                    let end = self.run_job(job, &worker_id, &stop).await;
                    if end == RunEnd::StoreTrouble {
                        self.pause(&mut stop).await;
                    }
                    continue;
                }
                Ok(None) => trouble.cleared(&worker_id),
                Err(err) => trouble.report(&worker_id, "claiming a job failed", &err),
            }
            self.pause(&mut stop).await;
        }
        tracing::info!(worker = %worker_id, "job worker stopped");
    }

    /// One deliverer: claims a due callback, makes one attempt, records it, repeats.
    async fn callback_loop(
        &self,
        worker_id: String,
        client: CallbackClient,
        mut stop: watch::Receiver<bool>,
    ) {
        tracing::info!(worker = %worker_id, "callback deliverer started");
        // A lease that outlives the attempt's own timeout: a live deliverer never loses it.
        let lease_ms = self
            .lease_ms()
            .max(2 * u64::try_from(self.config.callback.timeout.as_millis()).unwrap_or(0));
        let mut trouble = Trouble::default();
        while !*stop.borrow() {
            match self.store.claim_callback(&worker_id, lease_ms).await {
                Ok(Some(claimed)) => {
                    trouble.cleared(&worker_id);
                    self.attempt_callback(&claimed.job, &worker_id, &client)
                        .await;
                    continue;
                }
                Ok(None) => trouble.cleared(&worker_id),
                Err(err) => trouble.report(&worker_id, "claiming a callback failed", &err),
            }
            self.pause(&mut stop).await;
        }
        tracing::info!(worker = %worker_id, "callback deliverer stopped");
    }

    /// Sleeps one poll interval, or less if asked to stop.
    async fn pause(&self, stop: &mut watch::Receiver<bool>) {
        tokio::select! {
            _ = tokio::time::sleep(self.config.poll_interval) => {}
            _ = stop.changed() => {}
        }
    }

    async fn run_job(&self, job: Job, worker_id: &str, stop: &watch::Receiver<bool>) -> RunEnd {
        tracing::info!(job = %job.id, worker = %worker_id, attempt = job.attempts, "job claimed");
        let lease_lost = Arc::new(AtomicBool::new(false));
        let renewer = self.spawn_renewer(&job.id, worker_id, Arc::clone(&lease_lost));
        let end = self.work_items(&job, worker_id, stop, &lease_lost).await;
        renewer.abort();
        match end {
            RunEnd::Finished => self.finish_job(&job, worker_id, None).await,
            RunEnd::Stopped => {
                if let Err(err) = self.store.release_job(&job.id, worker_id).await {
                    tracing::warn!(job = %job.id, error = %err, "could not release job on stop");
                }
                RunEnd::Stopped
            }
            other => other,
        }
    }

    /// Renews the lease every `renew_every` until aborted; raises `lease_lost` if the
    /// store says the lease is gone (the job was taken over or finished elsewhere).
    fn spawn_renewer(
        &self,
        job_id: &str,
        worker_id: &str,
        lease_lost: Arc<AtomicBool>,
    ) -> JoinHandle<()> {
        let store = self.store.clone();
        let job_id = job_id.to_owned();
        let worker_id = worker_id.to_owned();
        let lease_ms = self.lease_ms();
        let every = self.config.renew_every;
        tokio::spawn(async move {
            let mut ticker = tokio::time::interval(every);
            ticker.tick().await; // the first tick is immediate; the claim just set the lease
            loop {
                ticker.tick().await;
                match store.renew_lease(&job_id, &worker_id, lease_ms).await {
                    Ok(_) => {}
                    Err(StoreError::LeaseLost { .. }) => {
                        lease_lost.store(true, Ordering::SeqCst);
                        tracing::warn!(job = %job_id, worker = %worker_id, "lease lost");
                        return;
                    }
                    // A database hiccup: keep trying while the lease may still be valid.
                    Err(err) => {
                        tracing::warn!(job = %job_id, error = %err, "renewing lease failed")
                    }
                }
            }
        })
    }

    async fn work_items(
        &self,
        job: &Job,
        worker_id: &str,
        stop: &watch::Receiver<bool>,
        lease_lost: &AtomicBool,
    ) -> RunEnd {
        // The request may no longer make sense to this version of the executor.
        let prepared = match self.executor.prepare(&job.kind, &job.request) {
            Ok(prepared) => prepared,
            Err(error) => return self.finish_job(job, worker_id, Some(&error)).await,
        };
        match prepared.item_count() {
            count if count == job.items_total => {}
            count => {
                let error = format!(
                    "request now has {count} items, but {} were counted when it was submitted",
                    job.items_total
                );
                return self.finish_job(job, worker_id, Some(&error)).await;
            }
        }
        let done: HashSet<u64> = match self.store.result_indices(&job.id).await {
            Ok(indices) => indices.into_iter().collect(),
            Err(err) => {
                tracing::warn!(job = %job.id, error = %err, "reading finished items failed");
                return RunEnd::StoreTrouble;
            }
        };
        if !done.is_empty() {
            tracing::info!(job = %job.id, skipped = done.len(), "resuming job");
        }
        for index in (0..job.items_total).filter(|i| !done.contains(i)) {
            if *stop.borrow() {
                return RunEnd::Stopped;
            }
            if lease_lost.load(Ordering::SeqCst) {
                return RunEnd::LeaseLost;
            }
            let prepared = Arc::clone(&prepared);
            let outcome = tokio::task::spawn_blocking(move || prepared.execute_item(index))
                .await
                .unwrap_or_else(|join_err| {
                    // A panicking item must not take the worker down: it becomes that item's
                    // error, like any other item that cannot be computed.
                    tracing::error!(job = %job.id, index, error = %join_err, "job item panicked");
                    Err(format!("internal error while computing item {index}"))
                });
            if let Err(err) = self.store.record_result(&job.id, index, &outcome).await {
                // Leave the job: the lease runs out and a worker retries from here.
                tracing::warn!(job = %job.id, index, error = %err, "storing a result failed");
                return RunEnd::StoreTrouble;
            }
            if !self.config.item_pause.is_zero() {
                let mut stop = stop.clone();
                tokio::select! {
                    _ = tokio::time::sleep(self.config.item_pause) => {}
                    _ = stop.changed() => {}
                }
            }
        }
        RunEnd::Finished
    }

    /// Marks the job done (or failed with `error`); its callback, if any, is now due.
    async fn finish_job(&self, job: &Job, worker_id: &str, error: Option<&str>) -> RunEnd {
        let finished = match error {
            None => self.store.complete_job(&job.id, worker_id).await,
            Some(error) => self.store.fail_job(&job.id, worker_id, error).await,
        };
        match finished {
            Ok(job) => {
                tracing::info!(job = %job.id, status = job.status.as_str(), "job finished");
                RunEnd::Finished
            }
            Err(StoreError::LeaseLost { .. }) => RunEnd::LeaseLost,
            Err(err) => {
                tracing::warn!(job = %job.id, error = %err, "finishing job failed");
                RunEnd::StoreTrouble
            }
        }
    }

    /// One delivery attempt of the job's callback: signed POST, then the outcome recorded
    /// (delivered, failed for good after `max_attempts`, or due again after the backoff).
    async fn attempt_callback(&self, job: &Job, worker_id: &str, client: &CallbackClient) {
        let policy = &self.config.callback;
        let Some(url) = job.callback_url.as_deref() else {
            return;
        };
        if job.callback_attempts >= policy.max_attempts {
            let outcome = self
                .store
                .record_callback_attempt(
                    &job.id,
                    worker_id,
                    job.callback_error.as_deref(),
                    Some(CallbackStatus::Failed),
                    0,
                )
                .await;
            if let Err(err) = outcome {
                tracing::warn!(job = %job.id, error = %err, "settling a callback failed");
            }
            return;
        }
        let secret = match self.store.callback_secret(&job.tenant_id).await {
            Ok(secret) => secret,
            Err(err) => {
                // The lease runs out and another attempt is made then.
                tracing::warn!(job = %job.id, error = %err, "reading the signing secret failed");
                return;
            }
        };
        let body = callback_body(job).to_string();
        let attempt = job.callback_attempts + 1;
        let outcome = client.post(url, body.as_bytes(), &secret).await;
        let (error, settled) = match &outcome {
            Ok(status) => {
                tracing::info!(job = %job.id, attempt, status, "callback delivered");
                (None, Some(CallbackStatus::Delivered))
            }
            Err((class, detail)) => {
                // The detail (addresses, OS errors) is for the operator; the tenant sees
                // the class only.
                tracing::warn!(job = %job.id, attempt, failure = %class, detail = %detail, "callback attempt failed");
                let last = attempt >= policy.max_attempts;
                (
                    Some(class.to_string()),
                    last.then_some(CallbackStatus::Failed),
                )
            }
        };
        let retry_in = u64::try_from(policy.backoff(attempt).as_millis()).unwrap_or(u64::MAX);
        if let Err(err) = self
            .store
            .record_callback_attempt(&job.id, worker_id, error.as_deref(), settled, retry_in)
            .await
        {
            tracing::warn!(job = %job.id, error = %err, "recording a callback attempt failed");
        }
    }
}

/// The JSON POSTed to a callback URL.
pub fn callback_body(job: &Job) -> Value {
    json!({
        "id": job.id,
        "kind": job.kind,
        "status": job.status,
        "items_total": job.items_total,
        "items_done": job.items_done,
        "error": job.error,
        "results": format!("/v1/jobs/{}/results", job.id),
    })
}

/// True once the job will not change any more (finished, callback settled).
pub fn is_settled(job: &Job) -> bool {
    job.status.is_finished() && job.callback_status != CallbackStatus::Pending
}
