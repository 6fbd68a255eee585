//! The store cannot vanish or turn read-only unnoticed (issue 12, item 5): a SQLite file
//! deleted under a running server makes writes 503 and `/ready` say so; a read-only
//! database is reported as read-only; `serve` does not create a missing database unless
//! asked; an unreachable PostgreSQL is a prompt error that says why.

use crate::common;

use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::Router;
use axum::body::Body;
use axum::http::{Method, Request, StatusCode, header};
use ecoroute::api::fleet::{Fleet, FleetConfig};
use ecoroute::jobs::JobExecutor;
use ecoroute::jobs::executor::FleetExecutor;
use ecoroute::store::{ProfileKind, Store, StoreError, StoreOptions};
use serde_json::{Value, json};
use tower::ServiceExt;

fn fleet_app(store: &Store) -> Router {
    let executor: Arc<dyn JobExecutor> = Arc::new(FleetExecutor::without_graph());
    Fleet::new(store.clone(), FleetConfig::default(), executor).app(common::town_state())
}

async fn send(
    app: &Router,
    method: Method,
    uri: &str,
    key: &str,
    body: Option<Value>,
) -> (StatusCode, Value) {
    let mut request = Request::builder()
        .method(method)
        .uri(uri)
        .header(header::AUTHORIZATION, format!("Bearer {key}"));
    if body.is_some() {
        request = request.header(header::CONTENT_TYPE, "application/json");
    }
    let request = request
        .body(body.map_or_else(Body::empty, |b| Body::from(b.to_string())))
        .expect("request");
    let response = app.clone().oneshot(request).await.expect("router");
    let status = response.status();
    let bytes = axum::body::to_bytes(response.into_body(), usize::MAX)
        .await
        .expect("body");
    (
        status,
        serde_json::from_slice(&bytes).unwrap_or(Value::Null),
    )
}

fn vehicle() -> Value {
    let volt = ecoroute::powertrain::presets::get("volt-2013").expect("preset");
    json!({"name": "van", "document": volt})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_deleted_database_file_refuses_writes_and_fails_readiness() {
    let db = common::TestDb::new("sqlite").await;
    let app = fleet_app(&db.store);
    let key = db.store.create_key("fleet").await.expect("key").key;
    let (status, body) = send(&app, Method::POST, "/v1/vehicles", &key, Some(vehicle())).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    let (status, body) = send(&app, Method::GET, "/ready", &key, None).await;
    assert_eq!(status, StatusCode::OK, "{body}");

    let path = ecoroute::store::sqlite_file_of(&db.url).expect("a file");
    for suffix in ["", "-wal", "-shm"] {
        let mut file = path.clone().into_os_string();
        file.push(suffix);
        let _ = std::fs::remove_file(file);
    }
    let (status, body) = send(&app, Method::POST, "/v1/vehicles", &key, Some(vehicle())).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    let (status, body) = send(&app, Method::GET, "/ready", &key, None).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    let error = body["checks"][0]["error"].as_str().unwrap_or("");
    // A pool connection opened after the deletion may have created an empty file at the
    // path again: then the file is reported replaced, which refuses writes the same way.
    assert!(
        error.contains("is gone") || error.contains("was replaced"),
        "{body}"
    );
    let tenant = db.store.ensure_tenant("fleet").await;
    assert!(matches!(tenant, Err(StoreError::Gone(_))), "{tenant:?}");
    db.cleanup().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_read_only_database_is_reported_as_read_only() {
    let dir = tempfile::tempdir().expect("dir");
    let url = format!("sqlite://{}/ro.db", dir.path().display());
    let writable = Store::connect_with(&url, common::test_options())
        .await
        .expect("create");
    let key = writable.create_key("fleet").await.expect("key").key;
    writable.close().await;

    let read_only = Store::connect_with(&format!("{url}?mode=ro"), common::test_options())
        .await
        .expect("a read-only database still opens");
    assert!(matches!(
        read_only.check_writable("r").await,
        Err(StoreError::ReadOnly(_))
    ));
    let app = fleet_app(&read_only);
    let (status, body) = send(&app, Method::GET, "/ready", &key, None).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    let error = body["checks"][0]["error"].as_str().unwrap_or("");
    assert!(error.contains("read-only"), "{body}");
    // Reads still work (the key is found), writes are 503 ReadOnly.
    let (status, body) = send(&app, Method::POST, "/v1/vehicles", &key, Some(vehicle())).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    assert_eq!(body["code"], json!("ReadOnly"), "{body}");
    let tenant = read_only
        .tenant_by_name("fleet")
        .await
        .expect("read")
        .expect("tenant");
    assert!(
        read_only
            .list_profiles(ProfileKind::Vehicle, &tenant.id)
            .await
            .expect("list")
            .is_empty()
    );
    read_only.close().await;
}

#[test]
fn serve_does_not_create_a_missing_database_unless_asked() {
    let dir = tempfile::tempdir().expect("dir");
    let db = dir.path().join("typo.db");
    let output = Command::new(env!("CARGO_BIN_EXE_ecoroute"))
        .args(["keys", "list", "--tenant", "acme", "--database-url"])
        .arg(format!("sqlite://{}", db.display()))
        .output()
        .expect("runs");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--create-db"), "{stderr}");
    assert!(!db.exists(), "the database was created anyway");

    let output = Command::new(env!("CARGO_BIN_EXE_ecoroute"))
        .args([
            "keys",
            "create",
            "--tenant",
            "acme",
            "--create-db",
            "--database-url",
        ])
        .arg(format!("sqlite://{}", db.display()))
        .output()
        .expect("runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(db.exists());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("callback signing secret"), "{stdout}");
}

#[tokio::test]
async fn an_unreachable_database_is_a_prompt_clear_error() {
    // Port 1 on the loopback: nothing listens, the connection is refused at once.
    let started = Instant::now();
    let outcome = Store::connect_with(
        "postgres://postgres@127.0.0.1:1/test",
        StoreOptions {
            connect_timeout: Duration::from_secs(3),
            ..StoreOptions::default()
        },
    )
    .await;
    let took = started.elapsed();
    match outcome {
        Err(err @ StoreError::Unreachable(_)) => {
            let text = err.to_string();
            assert!(text.contains("127.0.0.1:1"), "{text}");
            assert!(!text.contains("pool timed out"), "{text}");
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    assert!(took < Duration::from_secs(10), "took {took:?}");
}
