//! The search core on malta's 200 pairs, in-process, against the reference Dijkstra in
//! the same run: hierarchy build and size, customization time per metric, one-to-one
//! query latency, alternatives found per pair, and table latency at dispatch sizes.
//!
//! `cargo bench --bench cch` (`ECOROUTE_BENCH_EXTRACT=path.osm.pbf` for another extract,
//! `ECOROUTE_BENCH_PAIRS=points.json` for its pairs from ../shared/peers/sample_points.py).
// A benchmark binary: a failed setup step is a failed run, as in a test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::cch::alternatives::alternative_candidates;
use ecoroute::routing::cch::query::{CchSpace, shortest_path};
use ecoroute::routing::cch::{Cch, Metric};
use ecoroute::routing::search::{self, AlternativeCriteria, Endpoint, SearchSpace, Weighting};
use ecoroute::routing::weights::{DistanceWeighting, ProfileCost, ProfileWeighting};
use ecoroute::routing::{MatrixRequest, RouteEngine, SignalPolicy};
use ecoroute::synth::drivers;

const MALTA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/malta.osm.pbf");
const PAIRS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/peers/malta_pairs.json"
);

fn pct(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn summary(mut v: Vec<f64>) -> String {
    v.sort_by(f64::total_cmp);
    format!("p50 {:.3} ms, p95 {:.3} ms", pct(&v, 0.5), pct(&v, 0.95))
}

/// Origin-destination pairs from either file format (fixtures' `{from, to}` objects or
/// sample_points.py's `[from, to]` arrays).
fn load_pairs(path: &str) -> Vec<([f64; 2], [f64; 2])> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("pairs file")).expect("JSON");
    let ll = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    v["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .map(|p| match p {
            serde_json::Value::Array(a) => (ll(&a[0]), ll(&a[1])),
            _ => (ll(&p["from"]), ll(&p["to"])),
        })
        .collect()
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("cch: bench");
        return;
    }
    // `cargo test --all-targets` runs bench binaries without `--bench`: this one is too
    // long for a test run, so it only measures under `cargo bench`.
    if !std::env::args().any(|a| a == "--bench") {
        println!("cch: run with `cargo bench --bench cch`");
        return;
    }
    let extract = std::env::var("ECOROUTE_BENCH_EXTRACT").unwrap_or_else(|_| MALTA.into());
    let pairs_file = std::env::var("ECOROUTE_BENCH_PAIRS").unwrap_or_else(|_| PAIRS.into());
    let t = Instant::now();
    let (graph, summary_b) = build_from_file(
        Path::new(&extract),
        &BuildOptions::default(),
        &mut NoProgress,
    )
    .expect("extract builds");
    let order_s = summary_b
        .phase_seconds
        .iter()
        .find(|(p, _)| p.contains("order"))
        .map_or(0.0, |(_, s)| *s);
    println!(
        "{extract}: {} nodes, {} edges; build {:.2} s (nested-dissection order {:.2} s)",
        graph.num_nodes(),
        graph.num_edges(),
        t.elapsed().as_secs_f64(),
        order_s
    );
    let t = Instant::now();
    let cch = Cch::new(&graph);
    println!(
        "hierarchy: {} arcs ({:.1} per edge), elimination tree height {}, topology {:.1} ms, {:.1} MiB",
        cch.num_arcs(),
        cch.num_arcs() as f64 / graph.num_edges() as f64,
        cch.elimination_tree_height(),
        ms(t),
        cch.bytes() as f64 / (1 << 20) as f64
    );
    let engine = RouteEngine::new(Arc::new(graph)).expect("engine");
    let g = engine.graph().clone();
    let vehicle = presets::get("volt-2013").expect("preset");
    let driver = drivers::get("typical").expect("preset");
    let t = Instant::now();
    let profile = engine.profile(&vehicle, &driver).expect("profile");
    println!("energy profile (volt-2013, typical): {:.1} ms", ms(t));

    let time = engine.fastest_weighting();
    let dist = DistanceWeighting { graph: &g };
    let energy = ProfileWeighting {
        graph: &g,
        turns: engine.turn_table(),
        profile: &profile,
        policy: SignalPolicy::default(),
        cost: ProfileCost::Energy,
    };
    let money = ProfileWeighting {
        graph: &g,
        turns: engine.turn_table(),
        profile: &profile,
        policy: SignalPolicy::default(),
        cost: ProfileCost::Money {
            per_wh: 0.3e-3,
            per_s: 20.0 / 3600.0,
        },
    };
    let t = Instant::now();
    let time_m = cch.customize(&g, &time);
    let time_ms = ms(t);
    let t = Instant::now();
    let _dist_m = cch.customize(&g, &dist);
    let dist_ms = ms(t);
    let t = Instant::now();
    let energy_m = cch.customize(&g, &energy);
    let energy_ms = ms(t);
    let t = Instant::now();
    let _money_m = cch.customize(&g, &money);
    let money_ms = ms(t);
    println!(
        "customization: time {time_ms:.1} ms, distance {dist_ms:.1} ms, energy {energy_ms:.1} ms, \
         money {money_ms:.1} ms; {:.1} MiB per metric",
        time_m.bytes() as f64 / (1 << 20) as f64
    );

    let pairs: Vec<(Vec<Endpoint>, Vec<Endpoint>)> = load_pairs(&pairs_file)
        .into_iter()
        .filter_map(|(a, b)| {
            Some((
                engine.endpoints(a, 500.0).ok()?,
                engine.endpoints(b, 500.0).ok()?,
            ))
        })
        .collect();
    let mut space = CchSpace::new(&cch);
    let mut reference = SearchSpace::new(g.num_edges());
    let mut one_to_one = |name: &str, metric: &Metric, w: &dyn Weighting| {
        let mut lat_cch = Vec::new();
        let mut lat_ref = Vec::new();
        for (s, t) in &pairs {
            let t0 = Instant::now();
            let a = shortest_path(&cch, metric, &g, &w, &mut space, s, t);
            lat_cch.push(ms(t0));
            let t0 = Instant::now();
            let b = search::shortest_path(&g, &w, &mut reference, s, t);
            lat_ref.push(ms(t0));
            assert_eq!(a.is_some(), b.is_some());
        }
        println!(
            "one-to-one {name} ({} pairs): hierarchy {}; Dijkstra {}",
            pairs.len(),
            summary(lat_cch),
            summary(lat_ref)
        );
    };
    one_to_one("time", &time_m, &time);
    one_to_one("energy", &energy_m, &energy);

    let criteria = AlternativeCriteria::default();
    let (mut n_cch, mut n_ref) = (0usize, 0usize);
    let (mut lat_cch, mut lat_ref) = (Vec::new(), Vec::new());
    for (s, t) in &pairs {
        let t0 = Instant::now();
        let a =
            alternative_candidates(&cch, &energy_m, &g, &energy, &mut space, s, t, 3, &criteria);
        lat_cch.push(ms(t0));
        let t0 = Instant::now();
        let b = search::alternative_candidates(&g, &energy, &mut reference, s, t, 3, &criteria);
        lat_ref.push(ms(t0));
        n_cch += a.len().saturating_sub(1);
        n_ref += b.len().saturating_sub(1);
    }
    println!(
        "alternatives (energy, up to 3): hierarchy {n_cch} over {} pairs ({}), Dijkstra {n_ref} ({})",
        pairs.len(),
        summary(lat_cch),
        summary(lat_ref)
    );

    let points: Vec<[f64; 2]> = load_pairs(&pairs_file)
        .into_iter()
        .flat_map(|(a, b)| [a, b])
        .collect();
    for size in [25usize, 100, 400] {
        let pts: Vec<[f64; 2]> = points.iter().copied().cycle().take(size).collect();
        let req = MatrixRequest {
            sources: pts.clone(),
            destinations: pts,
            vehicle: vehicle.clone(),
            driver: driver.clone(),
            snap_radius_m: 500.0,
            departure_soc: None,
        };
        engine.matrix(&req).expect("warm-up");
        let runs = if size <= 100 { 10 } else { 3 };
        let lat: Vec<f64> = (0..runs)
            .map(|_| {
                let t0 = Instant::now();
                engine.matrix(&req).expect("matrix");
                ms(t0)
            })
            .collect();
        println!(
            "table {size}×{size} (time, distance, energy): {}",
            summary(lat)
        );
    }
    // Row by row against 400 destinations, as a matrix job runs: the first row builds the
    // destinations' buckets, the others reuse them.
    let dests: Vec<[f64; 2]> = points.iter().copied().cycle().take(400).collect();
    let mut row_ms = Vec::new();
    for src in points.iter().take(21) {
        let req = MatrixRequest {
            sources: vec![*src],
            destinations: dests.clone(),
            vehicle: vehicle.clone(),
            driver: driver.clone(),
            snap_radius_m: 500.0,
            departure_soc: None,
        };
        let t0 = Instant::now();
        engine.matrix(&req).expect("row");
        row_ms.push(ms(t0));
    }
    println!(
        "matrix rows against 400 destinations: first {:.1} ms (builds the buckets), then {}",
        row_ms[0],
        summary(row_ms[1..].to_vec())
    );

    let t = Instant::now();
    let targets: Vec<Vec<Endpoint>> = pairs.iter().take(25).map(|p| p.1.clone()).collect();
    for (s, _) in pairs.iter().take(25) {
        search::one_to_many(&g, &time, &mut reference, s, &targets);
    }
    println!(
        "table 25×25 by 25 Dijkstra one-to-many searches: {:.1} ms",
        ms(t)
    );
}
