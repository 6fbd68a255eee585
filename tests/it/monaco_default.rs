//! The embedded default city: `fixtures/monaco/` (made by `make_monaco.py` from the
//! shared extract and SRTM tile) builds the same graph as the full originals, and
//! `ecoroute serve` with no graph or extract serves it, heights included.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use serde_json::Value;

fn root(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

#[test]
fn the_filtered_copy_builds_the_same_graph_as_the_full_extract() {
    let fixture = root("fixtures/monaco");
    let (small, small_summary) = build_from_file(
        &fixture.join("monaco.osm.pbf"),
        &BuildOptions {
            srtm_dir: Some(fixture.clone()),
            ..Default::default()
        },
        &mut NoProgress,
    )
    .expect("the fixture builds");
    let (full, full_summary) = build_from_file(
        &root("../shared/osm/monaco.osm.pbf"),
        &BuildOptions {
            srtm_dir: Some(root("../shared/dem")),
            ..Default::default()
        },
        &mut NoProgress,
    )
    .expect("the shared extract builds");
    assert!(small.num_edges() > 4000, "{} edges", small.num_edges());
    // Same nodes, edges, shapes, curves, controls, restrictions and heights.
    assert!(
        small == full,
        "the filtered extract or the cropped tile lost something"
    );
    assert_eq!(small_summary.stops, full_summary.stops);
    assert_eq!(small_summary.restrictions, full_summary.restrictions);
    assert_eq!(
        small_summary
            .elevation
            .map(|e| (e.vertices, e.with_terrain)),
        full_summary.elevation.map(|e| (e.vertices, e.with_terrain))
    );
    let e = small_summary.elevation.expect("heights");
    println!(
        "monaco: {} nodes, {} edges; {:.1} % of {} vertices on terrain, highest {:.0} m; build {:.3} s",
        small.num_nodes(),
        small.num_edges(),
        100.0 * e.terrain_share,
        e.vertices,
        e.highest.map_or(f64::NAN, |h| h.elevation_m),
        small_summary.seconds
    );
    assert!(e.terrain_share > 0.95);
    // The repository stays light.
    for (file, limit) in [("monaco.osm.pbf", 200_000), ("N43E007.hgt.zip", 40_000)] {
        let size = std::fs::metadata(fixture.join(file)).map_or(u64::MAX, |m| m.len());
        assert!(size < limit, "{file}: {size} bytes");
    }
}

/// The server under test, killed when the test ends however it ends (a failed assertion
/// must not leave it running).
struct Server(std::process::Child);

impl Drop for Server {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

fn http(addr: &str, method: &str, path: &str, body: Option<&str>) -> (u16, String) {
    let mut stream = TcpStream::connect(addr).expect("connect");
    let body = body.unwrap_or_default();
    let request = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).expect("send");
    let mut answer = String::new();
    stream.read_to_string(&mut answer).expect("read");
    let status = answer
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let payload = answer
        .split_once("\r\n\r\n")
        .map_or("", |(_, p)| p)
        .to_string();
    (status, payload)
}

#[test]
fn serve_without_a_graph_serves_monaco_with_its_heights() {
    let db = tempfile::tempdir().expect("tempdir");
    let mut server = Server(
        Command::new(env!("CARGO_BIN_EXE_ecoroute"))
            .args(["serve", "--bind", "127.0.0.1:0", "--log-format", "json"])
            .arg("--database-url")
            .arg(format!("sqlite://{}", db.path().join("e.db").display()))
            .arg("--create-db")
            .env_remove("ECOROUTE_GRAPH")
            .env_remove("ECOROUTE_OSM")
            .env_remove("RUST_LOG")
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("ecoroute serve starts"),
    );
    let stderr = server.0.stderr.take().expect("stderr");
    let mut lines = BufReader::new(stderr).lines();
    let (mut addr, mut loaded) = (None, None);
    for line in lines.by_ref() {
        let Ok(entry) = serde_json::from_str::<Value>(&line.expect("log line")) else {
            continue;
        };
        let fields = &entry["fields"];
        if fields["message"] == "graph loaded" {
            loaded = Some(fields.clone());
        }
        if fields["message"] == "listening" {
            addr = fields["addr"].as_str().map(str::to_string);
            break;
        }
    }
    let addr = addr.expect("the server logs its address");
    let loaded = loaded.expect("the server logs the graph it loaded");
    println!("default city loaded: {loaded}");
    assert!(
        loaded["source"]
            .as_str()
            .unwrap_or_default()
            .contains("fixtures/monaco/monaco.osm.pbf")
    );
    assert!(loaded["edges"].as_u64().unwrap_or(0) > 4000);

    let (status, ready) = http(&addr, "GET", "/ready", None);
    assert_eq!(status, 200, "{ready}");
    assert!(ready.contains("embedded default city"), "{ready}");
    let (status, page) = http(&addr, "GET", "/", None);
    assert_eq!(status, 200);
    assert!(
        page.contains("\"has_elevation\":true"),
        "the page knows the city has heights"
    );
    let body = r#"{"origin": [7.4160, 43.7310], "destination": [7.4290, 43.7400], "include": {"speed_profile": true}}"#;
    let (status, routes) = http(&addr, "POST", "/v1/routes", Some(body));
    assert_eq!(status, 200, "{routes}");
    let routes: Value = serde_json::from_str(&routes).expect("JSON");
    let grade_up = routes["routes"][0]["breakdown"]["grade_up_wh"]
        .as_f64()
        .unwrap_or(0.0);
    assert!(grade_up > 10.0, "Monaco's hills cost energy: {grade_up} Wh");

    let killed = Command::new("kill")
        .args(["-TERM", &server.0.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let deadline = Instant::now() + Duration::from_secs(20);
    while server.0.try_wait().expect("wait").is_none() {
        assert!(Instant::now() < deadline, "the server did not stop");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn serve_flags_that_need_another_are_refused() {
    for args in [
        vec!["serve", "--srtm", "fixtures/monaco"],
        vec!["serve", "--tile-attribution", "© someone"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_ecoroute"))
            .args(&args)
            .env_remove("ECOROUTE_OSM")
            .env_remove("ECOROUTE_TILE_URL")
            .output()
            .expect("runs");
        assert!(!out.status.success(), "{args:?} was accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("required"), "{args:?}: {err}");
    }
}

#[test]
fn serve_limits_above_the_engines_are_refused_at_start_up() {
    use ecoroute::routing::{MAX_ALTERNATIVES, MAX_VIAS};
    for (flag, value) in [
        ("--max-vias", MAX_VIAS + 1),
        ("--max-alternatives", MAX_ALTERNATIVES + 1),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_ecoroute"))
            .args(["serve", "--bind", "127.0.0.1:0", flag, &value.to_string()])
            .env_remove("ECOROUTE_GRAPH")
            .env_remove("ECOROUTE_OSM")
            .output()
            .expect("runs");
        assert!(!out.status.success(), "{flag} {value} was accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!(
                "{flag} {value} is above what the routing engine allows"
            )),
            "{flag}: {err}"
        );
    }
}
