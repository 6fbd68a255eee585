//! Energy-ranked route with 3 alternatives, fully synthesized and scored, on malta's 200
//! pairs in-process: p50/p95, side by side with OSRM MLD in-process
//! (`../shared/peers/osrm_query.py`, run in the same process tree right after).
//!
//! `cargo bench --bench routing` (set `ECOROUTE_BENCH_NO_OSRM=1` to skip the peer).

// A bench or test that cannot set itself up should stop there, loudly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::{Include, RouteEngine, RouteRequest};
use ecoroute::synth::drivers;

const MALTA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/malta.osm.pbf");
const PAIRS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/peers/malta_pairs.json"
);

fn pct(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("routing: bench");
        return;
    }
    let (graph, _) = build_from_file(Path::new(MALTA), &BuildOptions::default(), &mut NoProgress)
        .expect("malta builds");
    let t = Instant::now();
    let engine = RouteEngine::new(Arc::new(graph)).expect("engine");
    let prep_s = t.elapsed().as_secs_f64();
    let vehicle = presets::get("volt-2013").expect("preset");
    let driver = drivers::get("typical").expect("preset");
    let t = Instant::now();
    engine.profile(&vehicle, &driver).expect("profile");
    let profile_s = t.elapsed().as_secs_f64();
    let pairs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(PAIRS).expect("pairs")).expect("JSON");
    let lonlat = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    let requests: Vec<RouteRequest> = pairs["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .map(|p| {
            let mut r = RouteRequest::new(
                vec![lonlat(&p["from"]), lonlat(&p["to"])],
                vehicle.clone(),
                driver.clone(),
            );
            r.alternatives = 3;
            r.include = Include {
                geometry: true,
                annotations: true,
                events: true,
                speed_profile: false,
                breakdown: true,
                steps: false,
            };
            r
        })
        .collect();
    for r in requests.iter().take(5) {
        engine.route(r).expect("warm-up");
    }
    let mut lat = Vec::with_capacity(requests.len());
    let mut routes = 0usize;
    for r in &requests {
        let t = Instant::now();
        let resp = engine.route(r).expect("routes");
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        routes += resp.routes.len();
    }
    lat.sort_by(f64::total_cmp);
    let (p50, p95) = (pct(&lat, 0.5), pct(&lat, 0.95));
    // Where the time goes: the same pairs without alternatives (three searches, three
    // candidates at most), and the candidate searches alone (time objective, no events).
    let mut lat0 = Vec::with_capacity(requests.len());
    for r in &requests {
        let mut r = r.clone();
        r.alternatives = 0;
        let t = Instant::now();
        engine.route(&r).expect("routes");
        lat0.push(t.elapsed().as_secs_f64() * 1e3);
    }
    lat0.sort_by(f64::total_cmp);
    let mut lat_m = Vec::with_capacity(requests.len());
    for r in &requests {
        let m = ecoroute::routing::MatrixRequest {
            sources: vec![r.waypoints[0]],
            destinations: vec![r.waypoints[1]],
            vehicle: vehicle.clone(),
            driver: driver.clone(),
            snap_radius_m: r.snap_radius_m,
            departure_soc: None,
        };
        let t = Instant::now();
        engine.matrix(&m).expect("matrix");
        lat_m.push(t.elapsed().as_secs_f64() * 1e3);
    }
    lat_m.sort_by(f64::total_cmp);
    println!(
        "  without alternatives: p50 {:.2} ms p95 {:.2} ms; one time-fastest one-to-one search \
         (unidirectional): p50 {:.2} ms",
        pct(&lat0, 0.5),
        pct(&lat0, 0.95),
        pct(&lat_m, 0.5)
    );
    println!(
        "ecoroute: engine prep {prep_s:.2} s, profile (look-up table + edge weights) {profile_s:.2} s"
    );
    println!(
        "ecoroute route, energy objective, alternatives=3, synthesized and scored: \
         p50 {p50:.2} ms p95 {p95:.2} ms ({} pairs, {:.2} routes per answer)",
        lat.len(),
        routes as f64 / lat.len() as f64
    );
    if std::env::var_os("ECOROUTE_BENCH_NO_OSRM").is_some() {
        return;
    }
    let home = std::env::var("HOME").unwrap_or_default();
    let peers = format!("{home}/.cache/ecoroute-peers");
    let python = format!("{peers}/venv/bin/python");
    let dataset = format!("{peers}/work/osrm/malta/mld/malta.osrm");
    let points = format!("{peers}/malta_points.json");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/peers/osrm_query.py");
    match Command::new(&python)
        .args([
            script,
            &dataset,
            &points,
            "--alternatives",
            "3",
            "--no-http",
        ])
        .output()
    {
        Ok(out) if out.status.success() => {
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_default();
            let r = &v["inproc_route"];
            let (o50, o95) = (r["p50_ms"].as_f64(), r["p95_ms"].as_f64());
            if let (Some(o50), Some(o95)) = (o50, o95) {
                println!("OSRM MLD in-process, alternatives=3: p50 {o50:.2} ms p95 {o95:.2} ms");
                println!(
                    "ratio ecoroute / OSRM: p50 {:.2}x p95 {:.2}x",
                    p50 / o50,
                    p95 / o95
                );
            } else {
                println!("OSRM answered without figures: {v}");
            }
        }
        Ok(out) => println!(
            "OSRM peer failed: {}",
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        ),
        Err(e) => println!("OSRM peer not run ({python}: {e})"),
    }
}
