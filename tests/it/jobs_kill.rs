//! `ecoroute serve` killed with SIGKILL in the middle of a job: a second server takes the
//! job over when the lease runs out and every item ends with exactly one result.

use crate::common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::TestDb;
use ecoroute::jobs::JobExecutor;
use ecoroute::jobs::executor::FleetExecutor;
use ecoroute::store::JobStatus;
use serde_json::{Value, json};

const ITEMS: u64 = 24;

/// `ecoroute serve` on the fixture town with one job worker and a short lease; returns
/// the child and the address it listens on (read from its JSON log).
fn server(url: &str) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ecoroute"))
        .args(["serve", "--bind", "127.0.0.1:0", "--database-url", url])
        .args([
            "--osm",
            concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/osm/town.osm"),
        ])
        .args([
            "--job-workers",
            "1",
            "--job-lease-ms",
            "1000",
            "--job-poll-ms",
            "50",
        ])
        .args([
            "--job-item-pause-ms",
            "100",
            "--log-format",
            "json",
            "--log",
            "info",
        ])
        .env_remove("RUST_LOG")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start ecoroute serve");
    let stderr = child.stderr.take().expect("stderr");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut sent = false;
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let Ok(entry) = serde_json::from_str::<Value>(&line) else {
                continue;
            };
            if !sent
                && entry["fields"]["message"] == json!("listening")
                && let Some(addr) = entry["fields"]["addr"].as_str()
            {
                let _ = tx.send(addr.to_owned());
                sent = true;
            }
        }
    });
    let addr = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("the server logs the address it listens on");
    (child, addr)
}

/// One HTTP/1.1 request over a fresh connection: (status, body).
fn http(addr: &str, method: &str, path: &str, key: &str, body: Option<&Value>) -> (u16, Value) {
    let mut stream = TcpStream::connect(addr).expect("connect");
    let body = body.map(Value::to_string).unwrap_or_default();
    let request = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {key}\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).expect("send");
    let mut answer = String::new();
    stream.read_to_string(&mut answer).expect("read");
    let status = answer
        .split(' ')
        .nth(1)
        .and_then(|code| code.parse().ok())
        .expect("status line");
    let (head, payload) = answer.split_once("\r\n\r\n").expect("headers end");
    let payload = if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        dechunk(payload)
    } else {
        payload.to_owned()
    };
    (
        status,
        serde_json::from_str(&payload).unwrap_or(Value::Null),
    )
}

fn dechunk(mut rest: &str) -> String {
    let mut out = String::new();
    while let Some((size, after)) = rest.split_once("\r\n") {
        let Ok(size) = usize::from_str_radix(size.trim(), 16) else {
            break;
        };
        if size == 0 || after.len() < size {
            break;
        }
        out.push_str(&after[..size]);
        rest = after[size..].trim_start_matches("\r\n");
    }
    out
}

fn kill_9(child: &mut Child) {
    child.kill().expect("SIGKILL"); // std's kill is SIGKILL on Unix
    child.wait().expect("reap");
}

fn request() -> Value {
    let vehicle = ecoroute::powertrain::presets::get("volt-2013").expect("preset");
    let traces: Vec<Value> = (0..ITEMS)
        .map(|i| {
            let top = 5.0 + i as f64;
            let speeds: Vec<f64> = (0..20)
                .map(|t| top * (t as f64 / 19.0 * std::f64::consts::PI).sin())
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
    let key = store.create_key("fleet").await.expect("key");
    let tenant = key.tenant.clone();
    let request = request();
    let mut submitted = request.clone();
    submitted["kind"] = json!("cycles");

    let (mut first, addr) = server(&db.url);
    let (status, job) = http(&addr, "POST", "/v1/jobs", &key.key, Some(&submitted));
    assert_eq!(status, 202, "{job}");
    let job_id = job["id"].as_str().expect("job id").to_owned();
    let running = common::wait_for_job(store, &tenant.id, &job_id, Duration::from_secs(60), |j| {
        j.items_done >= 4
    })
    .await;
    assert_ne!(
        running.status,
        JobStatus::Done,
        "the job finished before the kill"
    );
    kill_9(&mut first);
    let at_kill = store.get_job(&tenant.id, &job_id).await.expect("job");
    assert_eq!(
        at_kill.status,
        JobStatus::Running,
        "a killed server cannot hand its job back"
    );
    assert!(at_kill.items_done < ITEMS);

    let start = Instant::now();
    let (mut second, addr) = server(&db.url);
    let done = common::wait_for_job(store, &tenant.id, &job_id, Duration::from_secs(90), |j| {
        j.status.is_finished()
    })
    .await;
    assert_eq!(done.status, JobStatus::Done, "{done:?}");
    assert_eq!(done.items_done, ITEMS);
    assert!(done.attempts >= 2, "the job was claimed again: {done:?}");
    assert!(
        start.elapsed() >= Duration::from_millis(500),
        "taken over only after the lease"
    );
    let (status, page) = http(
        &addr,
        "GET",
        &format!("/v1/jobs/{job_id}/results?limit=1000"),
        &key.key,
        None,
    );
    kill_9(&mut second);
    assert_eq!(status, 200, "{page}");
    let served: Vec<u64> = page["results"]
        .as_array()
        .expect("results")
        .iter()
        .filter_map(|r| r["index"].as_u64())
        .collect();
    assert_eq!(served, (0..ITEMS).collect::<Vec<_>>());
    let job_id = &job_id;
    let job = store.get_job(&tenant.id, job_id).await.expect("job");

    let counts = common::result_counts(store, &job.id).await;
    let expected: Vec<(i64, i64)> = (0..ITEMS as i64).map(|i| (i, 1)).collect();
    assert_eq!(counts, expected, "every item exactly once");
    let page = store
        .list_results(&tenant.id, &job.id, None, 1000)
        .await
        .expect("results");
    let direct_job = FleetExecutor::without_graph()
        .prepare("cycles", &request)
        .expect("a valid job");
    for result in &page.results {
        let direct = direct_job.execute_item(result.index).expect("direct");
        assert_eq!(
            result.result.as_ref(),
            Some(&direct),
            "item {}",
            result.index
        );
    }
}
