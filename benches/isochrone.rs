//! Energy isochrones on malta in-process: p50/p95 latency of one request (three energy
//! budgets, 500/1000/2000 Wh, Volt at 50 %), and of the whole-battery reach alone, from
//! the first 50 origins of malta's 200 pairs.
//!
//! `cargo bench --bench isochrone`
// A benchmark binary: a failed setup step is a failed run, as in a test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::isochrone::{IsochroneRequest, capacity_wh};
use ecoroute::routing::reach::{ReachLimits, ReachMetric, ReachSpace, reach};
use ecoroute::routing::weights::{ProfileCost, ProfileWeighting};
use ecoroute::routing::{RouteEngine, SignalPolicy};
use ecoroute::synth::drivers;

const MALTA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/malta.osm.pbf");
const PAIRS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/peers/malta_pairs.json"
);

fn pct(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn report(name: &str, mut ms: Vec<f64>) {
    ms.sort_by(f64::total_cmp);
    println!(
        "{name}: n={} p50={:.1} ms p95={:.1} ms max={:.1} ms",
        ms.len(),
        pct(&ms, 0.5),
        pct(&ms, 0.95),
        ms[ms.len() - 1]
    );
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("isochrone: bench");
        return;
    }
    // `cargo test --all-targets` runs bench binaries without `--bench`: measure only under
    // `cargo bench`.
    if !std::env::args().any(|a| a == "--bench") {
        println!("isochrone: run with `cargo bench --bench isochrone`");
        return;
    }
    let (graph, _) = build_from_file(Path::new(MALTA), &BuildOptions::default(), &mut NoProgress)
        .expect("malta builds");
    let engine = RouteEngine::new(Arc::new(graph)).expect("engine");
    let vehicle = presets::get("volt-2013").expect("preset");
    let driver = drivers::get("typical").expect("preset");
    let profile = engine.profile(&vehicle, &driver).expect("profile");
    let pairs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(PAIRS).expect("pairs")).expect("JSON");
    let lonlat = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    let origins: Vec<[f64; 2]> = pairs["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .take(50)
        .map(|p| lonlat(&p["from"]))
        .collect();
    let mut request_ms = Vec::new();
    let mut areas = Vec::new();
    for &origin in &origins {
        let req = IsochroneRequest {
            origin,
            vehicle: vehicle.clone(),
            driver: driver.clone(),
            departure_soc: Some(0.5),
            min_soc: 0.0,
            budgets_wh: vec![500.0, 1000.0, 2000.0],
            budgets_s: Vec::new(),
            signals: SignalPolicy::default(),
            snap_radius_m: 500.0,
            include_edges: false,
        };
        let t = Instant::now();
        let got = engine.isochrones(&req).expect("isochrone");
        request_ms.push(t.elapsed().as_secs_f64() * 1e3);
        areas.push(got.areas[2].area_km2);
    }
    report("isochrone request, 3 budgets (search + hull)", request_ms);
    areas.sort_by(f64::total_cmp);
    println!("2000 Wh area: p50 {:.1} km²", pct(&areas, 0.5));

    let g = engine.graph().clone();
    let w = ProfileWeighting {
        graph: &g,
        turns: engine.turn_table(),
        profile: &profile,
        policy: SignalPolicy::default(),
        cost: ProfileCost::Energy,
    };
    let mut space = ReachSpace::new(g.num_edges());
    let mut search_ms = Vec::new();
    let mut reached = Vec::new();
    for &origin in &origins {
        let (_, sources) = engine.snap_point(0, origin, 500.0).expect("snaps");
        let limits = ReachLimits {
            capacity_wh: capacity_wh(&vehicle),
            departure_soc: 0.5,
            min_soc: 0.0,
            budget_wh: f64::INFINITY,
            budget_s: f64::INFINITY,
        };
        let t = Instant::now();
        let found = reach(&w, &mut space, &sources, limits, ReachMetric::Energy);
        search_ms.push(t.elapsed().as_secs_f64() * 1e3);
        reached.push(found.edges.len() as f64);
    }
    report("reach search, half a battery (8 kWh), no hull", search_ms);
    reached.sort_by(f64::total_cmp);
    println!(
        "edges reached: p50 {:.0} of {}",
        pct(&reached, 0.5),
        g.num_edges()
    );
}
