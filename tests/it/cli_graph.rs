//! `ecoroute build` and `ecoroute inspect` end to end on the test town: the summary JSON,
//! the graph file, the GeoJSON exports, and clear errors for a damaged file.

use crate::common::{TOWN, ecoroute};
use std::path::Path;

fn build_town(dir: &Path) -> (String, serde_json::Value) {
    let graph = dir.join("town.graph").display().to_string();
    let out = ecoroute(&["build", TOWN, "-o", &graph, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON summary");
    (graph, summary)
}

#[test]
fn build_prints_the_summary_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let (graph, s) = build_town(dir.path());
    assert!(Path::new(&graph).exists());
    for key in [
        "nodes", "edges", "road_km", "curves", "stops", "dropped", "seconds",
    ] {
        assert!(s.get(key).is_some(), "{key} missing from {s}");
    }
    assert_eq!(s["nodes"], 28);
    assert_eq!(s["stops"]["stop"], 5);
    assert_eq!(s["stops"]["give_way"], 1);
    assert_eq!(s["stops"]["traffic_signals"], 2);
    assert!(s["curves"]["total"].as_u64().unwrap() > 8);
    assert_eq!(s["dropped"]["components"], 2);
}

#[test]
fn inspect_writes_geojson_of_stops_and_curves() {
    let dir = tempfile::tempdir().unwrap();
    let (graph, _) = build_town(dir.path());
    let out = ecoroute(&["inspect", &graph, "--stops", "--geojson"]);
    assert!(out.status.success());
    let stops: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(stops["type"], "FeatureCollection");
    let features = stops["features"].as_array().unwrap();
    let kinds: Vec<&str> = features
        .iter()
        .map(|f| f["properties"]["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"stop") && kinds.contains(&"traffic_signals"));
    // The bbox around M (1000 m east, 300 m north of 10 E, 50 N) keeps its three signals.
    let out = ecoroute(&[
        "inspect",
        &graph,
        "--stops",
        "--bbox",
        "10.0135,50.0025,10.0145,50.0030",
        "--geojson",
    ]);
    let near_m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let near = near_m["features"].as_array().unwrap();
    assert_eq!(near.len(), 3, "{near_m}");
    assert!(
        near.iter()
            .all(|f| f["properties"]["kind"] == "traffic_signals")
    );

    let path = dir.path().join("curves.geojson");
    let out = ecoroute(&[
        "inspect",
        &graph,
        "--curves",
        "--geojson",
        "-o",
        &path.display().to_string(),
    ]);
    assert!(out.status.success());
    let curves: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let features = curves["features"].as_array().unwrap();
    assert!(features.len() > 8);
    for f in features {
        assert_eq!(f["geometry"]["type"], "LineString");
        assert!(f["geometry"]["coordinates"].as_array().unwrap().len() >= 2);
        assert!(f["properties"]["radius_m"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn a_damaged_graph_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let (graph, _) = build_town(dir.path());
    let bytes = std::fs::read(&graph).unwrap();
    let cases: [(&str, Vec<u8>, &str); 3] = [
        ("truncated", bytes[..bytes.len() / 3].to_vec(), "truncated"),
        (
            "flipped",
            {
                let mut b = bytes.clone();
                let i = b.len() - 100;
                b[i] ^= 0xff;
                b
            },
            "checksum",
        ),
        (
            "version",
            {
                let mut b = bytes.clone();
                b[8] = 7;
                b
            },
            "version 7",
        ),
    ];
    for (name, content, expected) in cases {
        let path = dir.path().join(format!("{name}.graph"));
        std::fs::write(&path, content).unwrap();
        let out = ecoroute(&[
            "inspect",
            &path.display().to_string(),
            "--stops",
            "--geojson",
        ]);
        assert!(!out.status.success(), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{name}: {err}");
        assert!(err.contains(&path.display().to_string()), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let out = ecoroute(&["build", "/nonexistent/x.osm.pbf", "-o", "/tmp/x.graph"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/x.osm.pbf"));
}

#[test]
fn unlimited_grades_without_heights_is_a_usage_error() {
    // The flag only means something for a graph built with SRTM heights: asked for without
    // `--srtm`, `build` and `serve` refuse before reading anything.
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("town.graph").display().to_string();
    for args in [
        vec!["build", TOWN, "-o", &graph, "--unlimited-grades"],
        vec!["serve", "--osm", TOWN, "--unlimited-grades"],
    ] {
        let out = ecoroute(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--srtm"), "{args:?}: {err}");
    }
    assert!(!Path::new(&graph).exists());
}
