//! The real binary killed with SIGKILL in the middle of a job: a second process takes the
//! job over when the lease runs out and every item ends with exactly one result.

#[macro_use]
mod common;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::TestDb;
use ecoroute::jobs::JobExecutor;
use ecoroute::jobs::executor::FleetExecutor;
use ecoroute::store::{JobStatus, NewJob};
use serde_json::{Value, json};

const ITEMS: u64 = 24;

fn worker(url: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ecoroute"))
        .args(["worker", "--database-url", url, "--workers", "1"])
        .args([
            "--lease-ms",
            "1000",
            "--poll-ms",
            "50",
            "--item-pause-ms",
            "100",
        ])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start ecoroute worker")
}

fn request() -> Value {
    let vehicle = ecoroute::powertrain::presets::get("volt-2013").expect("preset");
    let traces: Vec<Value> = (0..ITEMS)
        .map(|i| {
            let top = 5.0 + i as f64;
            let speeds: Vec<f64> = (0..20)
                .map(|t| top * (t as f64 / 19.0 * 3.14159).sin())
                .collect();
            let speeds: Vec<f64> = speeds.iter().map(|v| v.max(0.0)).collect();
            let times: Vec<f64> = (0..20).map(f64::from).collect();
            json!({"time_s": times, "speed_mps": speeds})
        })
        .collect();
    json!({"vehicle": vehicle, "traces": traces})
}

on_both_backends!(a_killed_worker_loses_nothing_and_duplicates_nothing);
async fn a_killed_worker_loses_nothing_and_duplicates_nothing(db: &TestDb) {
    let store = &db.store;
    let tenant = store.ensure_tenant("fleet").await.expect("tenant");
    let request = request();
    let job = store
        .enqueue_job(&NewJob {
            tenant_id: tenant.id.clone(),
            kind: "cycles".into(),
            request: request.clone(),
            items_total: ITEMS,
            callback_url: None,
            max_attempts: 5,
        })
        .await
        .expect("enqueue");

    let mut first = worker(&db.url);
    let running = common::wait_for_job(store, &tenant.id, &job.id, Duration::from_secs(60), |j| {
        j.items_done >= 4
    })
    .await;
    assert_ne!(
        running.status,
        JobStatus::Done,
        "the job finished before the kill"
    );
    first.kill().expect("SIGKILL"); // std's kill is SIGKILL on Unix
    first.wait().expect("reap");
    let at_kill = store.get_job(&tenant.id, &job.id).await.expect("job");
    assert_eq!(
        at_kill.status,
        JobStatus::Running,
        "a killed worker cannot hand its job back"
    );
    assert!(at_kill.items_done < ITEMS);

    let start = Instant::now();
    let mut second = worker(&db.url);
    let done = common::wait_for_job(store, &tenant.id, &job.id, Duration::from_secs(90), |j| {
        j.status.is_finished()
    })
    .await;
    let _ = second.kill();
    let _ = second.wait();
    assert_eq!(done.status, JobStatus::Done, "{done:?}");
    assert_eq!(done.items_done, ITEMS);
    assert!(done.attempts >= 2, "the job was claimed again: {done:?}");
    assert!(
        start.elapsed() >= Duration::from_millis(500),
        "taken over only after the lease"
    );

    let counts = common::result_counts(store, &job.id).await;
    let expected: Vec<(i64, i64)> = (0..ITEMS as i64).map(|i| (i, 1)).collect();
    assert_eq!(counts, expected, "every item exactly once");
    let page = store
        .list_results(&tenant.id, &job.id, None, 1000)
        .await
        .expect("results");
    for result in &page.results {
        let direct = FleetExecutor
            .execute_item("cycles", &request, result.index)
            .expect("direct");
        assert_eq!(
            result.result.as_ref(),
            Some(&direct),
            "item {}",
            result.index
        );
    }
}
