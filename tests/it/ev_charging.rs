//! Charging stops (issue 16): stations from the extract and from a GeoJSON file, and
//! routes longer than one charge planned with the stops they need.

use std::path::Path;
use std::sync::Arc;

use crate::common::*;
use ecoroute::api::{AppState, Limits};
use ecoroute::graph::RoadGraph;
use ecoroute::graph::stations::read_geojson;
use serde_json::{Value, json};

const TOWN_STATIONS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/charging/town_stations.geojson"
);

fn town_with_stations() -> AppState {
    let mut graph: RoadGraph = (*town_graph()).clone();
    let stations = read_geojson(Path::new(TOWN_STATIONS)).expect("the fixture stations read");
    let added = graph.add_charging_stations(&stations);
    assert_eq!((added.found, added.kept), (4, 4), "{added:?}");
    AppState::new(Arc::new(graph), Limits::default(), "fixture with stations")
        .expect("routing prepares")
}

async fn route(state: &AppState, body: &Value) -> Value {
    let answer = call(state.clone(), post_json("/v1/routes", body)).await;
    assert_eq!(
        answer.status,
        200,
        "{}",
        String::from_utf8_lossy(&answer.body)
    );
    answer.json()
}

/// The energy of the least-energy A → D route from a full battery.
async fn energy_a_to_d(state: &AppState) -> f64 {
    let v = route(
        state,
        &json!({"origin": a(), "destination": town(2800.0, -300.0), "departure_soc": 1.0}),
    )
    .await;
    v["routes"][0]["energy_wh"].as_f64().expect("energy")
}

#[tokio::test]
async fn town_route_longer_than_the_charge_stops_at_a_station() {
    let with = town_with_stations();
    let energy = energy_a_to_d(&with).await;
    let capacity = 16_500.0;
    let min_soc = 0.005;
    // The battery holds 85 % of what the least-energy trip needs: no route makes it.
    let departure = 0.85 * energy / capacity;
    let body = json!({
        "origin": a(), "destination": town(2800.0, -300.0),
        "departure_soc": departure,
        "charging": {"min_soc": min_soc, "target_soc": 0.9}
    });
    let v = route(&with, &body).await;
    let r = &v["routes"][0];
    println!(
        "town charging route: {}",
        serde_json::to_string_pretty(&r["charging_stops"]).unwrap_or_default()
    );
    println!("town charging summary: {}", r["charging"]);
    assert_eq!(v["routes"].as_array().map(Vec::len), Some(1));
    assert_eq!(r["feasible"], true, "{r}");
    let stops = r["charging_stops"].as_array().expect("stops");
    assert!(!stops.is_empty(), "{r}");
    let s = &stops[0];
    assert!(
        s["station"]["id"]
            .as_str()
            .expect("id")
            .starts_with("geojson:")
    );
    assert!(s["energy_charged_wh"].as_f64().expect("energy") > 0.0);
    assert!(s["departure_soc"].as_f64() > s["arrival_soc"].as_f64());
    assert!(s["arrival_soc"].as_f64().expect("arrival") > 0.0);
    // The Volt charges at its 3.3 kW, whatever the station gives.
    let expected_s = s["energy_charged_wh"].as_f64().expect("wh") / 3300.0 * 3600.0;
    let charging_s = s["charging_time_s"].as_f64().expect("time");
    assert!(charging_s >= expected_s - 1e-6, "{charging_s} {expected_s}");
    let summary = &r["charging"];
    let total = r["duration_s"].as_f64().expect("duration");
    let driving = summary["driving_time_s"].as_f64().expect("driving");
    let charging = summary["charging_time_s"].as_f64().expect("charging");
    assert!((total - driving - charging).abs() < 1e-6, "{summary}");
    let legs: f64 = r["legs"]
        .as_array()
        .expect("legs")
        .iter()
        .map(|l| l["duration_s"].as_f64().expect("leg"))
        .sum();
    assert!((legs - driving).abs() < 1e-6);
    assert_eq!(r["legs"].as_array().map(Vec::len), Some(stops.len() + 1));
    // The drive arrives with at least the floor, or says it does not.
    let arrival = r["arrival_soc"].as_f64().expect("arrival");
    assert!(
        arrival >= min_soc - 1e-9 || summary["below_min_soc"] == true,
        "{summary}"
    );

    // The same trip without stations: not feasible, with the reason.
    let without = town_state();
    let v = route(&without, &body).await;
    let r = &v["routes"][0];
    assert_eq!(r["feasible"], false, "{r}");
    assert!(r["empty_at_m"].as_f64().is_some());
    assert_eq!(r["charging_stops"], json!([]));
    let reason = r["charging"]["reason"].as_str().expect("a reason");
    assert!(
        reason.contains("no charging plan") && reason.contains("--charging-stations"),
        "{reason}"
    );

    // Validation is the client's fault, with the field named.
    for (bad, field) in [
        (json!({"min_soc": 1.2}), "charging.min_soc"),
        (
            json!({"min_soc": 0.3, "target_soc": 0.2}),
            "charging.target_soc",
        ),
        (
            json!({"min_soc": 0.1, "max_power_kw": 0}),
            "charging.max_power_kw",
        ),
    ] {
        let body =
            json!({"origin": a(), "destination": c(), "departure_soc": 0.5, "charging": bad});
        let answer = call(with.clone(), post_json("/v1/routes", &body)).await;
        assert_eq!(answer.status, 400, "{bad}");
        let e = answer.json();
        assert_eq!(e["code"], "InvalidParameter");
        assert!(
            e["message"].as_str().expect("message").contains(field),
            "{e}"
        );
    }
    let body = json!({"origin": a(), "destination": c(), "vehicle": "fusion-2012",
                      "charging": {"min_soc": 0.1}});
    let answer = call(with.clone(), post_json("/v1/routes", &body)).await;
    assert_eq!(answer.status, 400);
    assert!(
        answer.json()["message"]
            .as_str()
            .expect("m")
            .contains("battery")
    );
}

#[test]
fn station_files_with_bad_features_are_refused_by_the_cli() {
    let dir = std::env::temp_dir().join(format!("ecoroute-stations-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.geojson");
    std::fs::write(
        &bad,
        r#"{"type": "FeatureCollection", "features": [
            {"type": "Feature", "id": "ok", "geometry": {"type": "Point", "coordinates": [10.0, 50.0]}},
            {"type": "Feature", "id": "hub-7", "geometry": {"type": "Polygon", "coordinates": []}}]}"#,
    )
    .expect("write");
    let out_graph = dir.join("town.graph");
    let out = ecoroute(&[
        "build",
        TOWN,
        "-o",
        out_graph.to_str().expect("path"),
        "--charging-stations",
        bad.to_str().expect("path"),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("feature 1 (\"hub-7\")") && err.contains("Point"),
        "{err}"
    );
    // A good file is stored in the graph file.
    let out = ecoroute(&[
        "build",
        TOWN,
        "-o",
        out_graph.to_str().expect("path"),
        "--charging-stations",
        TOWN_STATIONS,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("charging stations 4: 4 on the roads"),
        "{text}"
    );
    let g = RoadGraph::load(&out_graph).expect("the graph loads");
    assert_eq!(g.charging_stations.len(), 4);
    assert_eq!(g.string(g.charging_stations[1].name), "South Street Rapid");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malta_stations_from_the_extract_serve_a_long_route() {
    let built = malta();
    let s = &built.summary.charging_stations;
    println!("malta charging stations: {s:?}");
    assert!(s.kept > 0, "{s:?}");
    assert_eq!(built.graph.charging_stations.len() as u64, s.kept);
    let engine = malta_engine();
    // Birżebbuġa (south-east) to Ċirkewwa (the north-west tip).
    let (o, d) = ([14.5262, 35.8255], [14.3295, 35.9870]);
    let mut req = ecoroute::routing::RouteRequest::new(vec![o, d], volt(), typical());
    req.objective = ecoroute::routing::Objective::Time;
    req.departure_soc = Some(1.0);
    let full = engine.route(&req).expect("the plain route");
    let energy = full.routes[0].energy_wh;
    let opts = ecoroute::routing::charging::ChargingOptions {
        min_soc: 0.05,
        target_soc: 0.8,
        max_power_kw: None,
    };
    req.departure_soc = Some(opts.min_soc + 0.5 * energy / 16_500.0);
    let started = std::time::Instant::now();
    let planned = engine
        .route_with_charging(&req, &opts)
        .expect("a charging route");
    println!(
        "malta charging route in {:.0} ms",
        started.elapsed().as_secs_f64() * 1e3
    );
    let r = &planned.routes[0];
    let c = r.charging.as_ref().expect("the charging report");
    println!(
        "malta: {energy:.0} Wh trip, stops {:#?}, summary {:.0} s driving + {:.0} s charging, replanned {}",
        c.stops, c.driving_time_s, c.charging_time_s, c.replanned
    );
    assert!(!c.stops.is_empty(), "{c:?}");
    assert!(
        c.stops[0].station_id.starts_with("node/") || c.stops[0].station_id.starts_with("way/")
    );
    assert!(
        r.battery.as_ref().is_some_and(|b| b.feasible),
        "{:?}",
        r.battery
    );

    // Without stations the same trip cannot be driven.
    let mut bare: RoadGraph = (*built.graph).clone();
    bare.charging_stations.clear();
    let bare = ecoroute::routing::RouteEngine::new(Arc::new(bare)).expect("engine");
    let r = bare.route_with_charging(&req, &opts).expect("a route");
    let r = &r.routes[0];
    assert!(r.battery.as_ref().is_some_and(|b| !b.feasible));
    assert!(
        r.charging
            .as_ref()
            .and_then(|c| c.reason.as_ref())
            .is_some()
    );
}
