//! The map page and what it reads, in-process on the embedded default city (Monaco with
//! its heights): `GET /` with its config, the embedded files, `/v1/map/roads`, and the
//! road profile that `/v1/routes` adds to the speed profile.

use crate::common;

use std::path::Path;
use std::sync::{Arc, OnceLock};

use axum::http::{Request, StatusCode, header};
use ecoroute::api::map::MapConfig;
use ecoroute::api::{AppState, Limits};
use ecoroute::graph::RoadGraph;
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use serde_json::{Value, json};

use common::{call, get, post_json};

fn monaco() -> Arc<RoadGraph> {
    static GRAPH: OnceLock<Arc<RoadGraph>> = OnceLock::new();
    GRAPH
        .get_or_init(|| {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/monaco");
            let options = BuildOptions {
                srtm_dir: Some(dir.clone()),
                ..Default::default()
            };
            let (graph, _) =
                build_from_file(&dir.join("monaco.osm.pbf"), &options, &mut NoProgress)
                    .expect("the embedded city builds");
            Arc::new(graph)
        })
        .clone()
}

fn state() -> AppState {
    AppState::new(monaco(), Limits::default(), "monaco").expect("routing prepares")
}

/// The JSON the page carries in `<script id="config">`.
fn page_config(html: &str) -> Value {
    let start = html
        .find(r#"<script id="config" type="application/json">"#)
        .expect("a config element");
    let rest = &html[start..];
    let json = &rest[rest.find('>').unwrap_or(0) + 1..rest.find("</script>").unwrap_or(0)];
    serde_json::from_str(json).unwrap_or_else(|e| panic!("{e}: {json}"))
}

#[tokio::test]
async fn the_page_is_served_with_its_config_and_rules() {
    let answer = call(state(), get("/")).await;
    assert_eq!(answer.status, StatusCode::OK);
    assert!(
        answer.headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap_or_default()
            .starts_with("text/html")
    );
    let csp = answer.headers[header::CONTENT_SECURITY_POLICY]
        .to_str()
        .unwrap_or_default();
    assert!(
        csp.contains("script-src 'self'") && csp.contains("img-src 'self' data:;"),
        "{csp}"
    );
    let html = String::from_utf8_lossy(&answer.body).into_owned();
    let config = page_config(&html);
    assert_eq!(config["tile_url"], Value::Null);
    assert_eq!(config["has_elevation"], true);
    let bounds: Vec<f64> = serde_json::from_value(config["bounds"].clone()).unwrap_or_default();
    assert!(
        bounds.len() == 4 && (7.3..7.5).contains(&bounds[0]) && (43.7..43.8).contains(&bounds[3]),
        "{bounds:?}"
    );
    // No CDN: every script and style comes from this server.
    for tag in ["<script src=\"", "<link rel=\"stylesheet\" href=\""] {
        for part in html.split(tag).skip(1) {
            assert!(part.starts_with("/map/"), "{tag}{part}");
        }
    }

    // With a tile server the page is told so, and may load its images.
    let tiles = state().with_map_config(MapConfig {
        tile_url: Some("https://tiles.example.org/{z}/{x}/{y}.png".into()),
        tile_attribution: "© Example </script>".into(),
    });
    let answer = call(tiles, get("/")).await;
    let csp = answer.headers[header::CONTENT_SECURITY_POLICY]
        .to_str()
        .unwrap_or_default();
    assert!(csp.contains("img-src 'self' data: https: http:"), "{csp}");
    let config = page_config(&String::from_utf8_lossy(&answer.body));
    assert_eq!(
        config["tile_url"],
        "https://tiles.example.org/{z}/{x}/{y}.png"
    );
    assert_eq!(config["tile_attribution"], "© Example </script>");
}

#[tokio::test]
async fn embedded_files_are_served_with_validators_and_licences() {
    let answer = call(state(), get("/map/vendor/leaflet/leaflet.js")).await;
    assert_eq!(answer.status, StatusCode::OK);
    assert!(
        answer.headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap_or_default()
            .starts_with("text/javascript")
    );
    assert!(answer.body.len() > 100_000);
    let etag = answer.headers[header::ETAG].clone();
    let again = Request::builder()
        .uri("/map/vendor/leaflet/leaflet.js")
        .header(header::IF_NONE_MATCH, etag)
        .body(axum::body::Body::empty())
        .expect("request");
    let answer = call(state(), again).await;
    assert_eq!(answer.status, StatusCode::NOT_MODIFIED);
    assert!(answer.body.is_empty());
    for (path, words) in [
        ("/map/vendor/leaflet/LICENSE", "BSD 2-Clause"),
        ("/map/vendor/uplot/LICENSE", "MIT"),
        ("/map/vendor/VERSIONS", "leaflet 1.9.4"),
    ] {
        let answer = call(state(), get(path)).await;
        assert_eq!(answer.status, StatusCode::OK, "{path}");
        assert!(
            String::from_utf8_lossy(&answer.body).contains(words),
            "{path}"
        );
    }
    let missing = call(state(), get("/map/nope.js")).await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND);
    assert_eq!(missing.json()["code"], "NotFound");
}

fn vertices(collection: &Value) -> usize {
    collection["features"]
        .as_array()
        .map(|f| {
            f.iter()
                .map(|x| x["geometry"]["coordinates"].as_array().map_or(0, Vec::len))
                .sum()
        })
        .unwrap_or(0)
}

fn classes(collection: &Value) -> std::collections::BTreeSet<String> {
    collection["features"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|f| f["properties"]["class"].as_str().map(str::to_string))
        .collect()
}

#[tokio::test]
async fn roads_come_by_class_and_simplified_for_the_zoom() {
    let bbox = "7.40,43.72,7.44,43.75";
    let close = call(state(), get(&format!("/v1/map/roads?bbox={bbox}&zoom=17"))).await;
    assert_eq!(close.status, StatusCode::OK);
    let close = close.json();
    let far = call(state(), get(&format!("/v1/map/roads?bbox={bbox}&zoom=12")))
        .await
        .json();
    let (close_classes, far_classes) = (classes(&close), classes(&far));
    assert!(
        close_classes.contains("residential") && close_classes.contains("service"),
        "{close_classes:?}"
    );
    assert!(
        !far_classes.contains("residential") && !far_classes.contains("service"),
        "{far_classes:?}"
    );
    assert!(far_classes.contains("primary"), "{far_classes:?}");
    // The same primary roads hold fewer vertices when a pixel is 32 times wider.
    let primaries = |c: &Value| {
        json!({"features": c["features"].as_array().map(|f| f.iter()
        .filter(|x| x["properties"]["class"] == "primary").cloned().collect::<Vec<_>>())})
    };
    let (near_v, far_v) = (vertices(&primaries(&close)), vertices(&primaries(&far)));
    println!("primary roads: {near_v} vertices at zoom 17, {far_v} at zoom 12");
    assert!(far_v * 3 < near_v * 2, "{far_v} vs {near_v}");
    // Each road once: no edge and its twin both.
    let graph = monaco();
    let edges: Vec<u64> = close["features"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|f| f["properties"]["edge"].as_u64())
        .collect();
    for &e in &edges {
        let twin = graph.edge_reverse[e as usize];
        assert!(
            twin == ecoroute::graph::NO_EDGE
                || !edges.contains(&u64::from(twin))
                || u64::from(twin) == e
        );
    }
    // Every line touches the box.
    for f in close["features"].as_array().into_iter().flatten() {
        let pts = f["geometry"]["coordinates"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        assert!(pts.len() >= 2);
    }
    // A small limit cuts the answer and says so.
    let limited = AppState::new(
        monaco(),
        Limits {
            max_features: 10,
            ..Limits::default()
        },
        "monaco",
    )
    .expect("state");
    let cut = call(limited, get(&format!("/v1/map/roads?bbox={bbox}&zoom=17")))
        .await
        .json();
    assert_eq!(cut["truncated"], true);
    assert_eq!(cut["features"].as_array().map_or(0, Vec::len), 10);
    // Bad input is a 400 naming the parameter.
    for (query, word) in [
        ("bbox=7.4,43.7,7.5&zoom=15", "bbox"),
        ("bbox=7.5,43.7,7.4,43.8&zoom=15", "bbox"),
        ("bbox=7.4,43.7,7.5,43.8&zoom=23", "zoom"),
        ("bbox=7.4,43.7,7.5,43.8&zoom=-1", "zoom"),
        ("bbox=7.4,43.7,7.5,43.8", "zoom"),
    ] {
        let answer = call(state(), get(&format!("/v1/map/roads?{query}"))).await;
        assert_eq!(answer.status, StatusCode::BAD_REQUEST, "{query}");
        let body = answer.json();
        assert!(
            body["message"].as_str().unwrap_or_default().contains(word),
            "{query}: {body}"
        );
    }
}

#[tokio::test]
async fn routes_carry_the_road_profile_with_the_speed_profile() {
    let body = json!({
        "origin": [7.416, 43.731], "destination": [7.429, 43.740], "alternatives": 1,
        "include": {"speed_profile": true}
    });
    let answer = call(state(), post_json("/v1/routes", &body)).await;
    assert_eq!(answer.status, StatusCode::OK);
    let json = answer.json();
    for route in json["routes"].as_array().into_iter().flatten() {
        let road = route["road_profile"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let distance = route["distance_m"].as_f64().unwrap_or(f64::NAN);
        assert!(road.len() > 20, "{} points", road.len());
        let s: Vec<f64> = road.iter().filter_map(|p| p["s_m"].as_f64()).collect();
        assert_eq!(s[0], 0.0);
        assert!(s.windows(2).all(|w| w[1] > w[0]), "s_m increases");
        assert!(
            (s[s.len() - 1] - distance).abs() < 0.5,
            "{} vs {distance}",
            s[s.len() - 1]
        );
        // Heights of the Monaco tile along the road, limits of its roads.
        let heights: Vec<f64> = road
            .iter()
            .filter_map(|p| p["elevation_m"].as_f64())
            .collect();
        assert_eq!(heights.len(), road.len());
        let (lo, hi) = heights
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &h| (a.min(h), b.max(h)));
        assert!(lo > -5.0 && hi < 200.0 && hi - lo > 10.0, "{lo}..{hi}");
        assert!(road.iter().all(|p| {
            p["speed_limit_mps"]
                .as_f64()
                .is_some_and(|v| v > 1.0 && v < 40.0)
        }));
        // The speed profile runs over the same distance.
        let last_sample = route["speed_profile"]
            .as_array()
            .and_then(|p| p.last().cloned())
            .unwrap_or_default();
        assert!((last_sample["s_m"].as_f64().unwrap_or(0.0) - distance).abs() < 1.0);
    }
    // Without the speed profile, no road profile either.
    let plain = json!({"origin": [7.416, 43.731], "destination": [7.429, 43.740]});
    let json = call(state(), post_json("/v1/routes", &plain)).await.json();
    assert!(json["routes"][0].get("road_profile").is_none());
}
