//! EV range: energy isochrones, `reachable` in the matrix, on the fixture town over HTTP
//! and on the real extracts (malta, andorra with its SRTM heights; © OpenStreetMap
//! contributors, ODbL 1.0). Extracts are read in place from ../shared.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::common::*;
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::isochrone::{Budget, IsochroneRequest, IsochroneResponse, capacity_wh};
use ecoroute::routing::reach::{ReachLimits, ReachMetric, ReachSpace, reach};
use ecoroute::routing::search::{Endpoint, SearchSpace, shortest_path};
use ecoroute::routing::weights::{ProfileCost, ProfileWeighting, edge_rise_m};
use ecoroute::routing::{RouteEngine, SignalPolicy};
use ecoroute::synth::drivers;
use serde_json::json;

const SHARED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared");
/// Valletta, by the City Gate.
const VALLETTA: [f64; 2] = [14.5125, 35.8962];
/// Sant Julià de Lòria (about 910 m) and Pas de la Casa (about 2090 m).
const SANT_JULIA: [f64; 2] = [1.4912, 42.4636];
const PAS_DE_LA_CASA: [f64; 2] = [1.7325, 42.5425];

fn engine(name: &str, srtm: bool) -> RouteEngine {
    let options = BuildOptions {
        srtm_dir: srtm.then(|| PathBuf::from(SHARED).join("dem")),
        ..Default::default()
    };
    let path = Path::new(SHARED).join(format!("osm/{name}.osm.pbf"));
    let (g, _) = build_from_file(&path, &options, &mut NoProgress)
        .unwrap_or_else(|e| panic!("{name} builds: {e}"));
    RouteEngine::new(Arc::new(g)).expect("engine")
}

fn request(origin: [f64; 2], soc: f64) -> IsochroneRequest {
    IsochroneRequest {
        origin,
        vehicle: presets::get("volt-2013").expect("preset"),
        driver: drivers::get("typical").expect("preset"),
        departure_soc: Some(soc),
        min_soc: 0.0,
        budgets_wh: Vec::new(),
        budgets_s: Vec::new(),
        signals: SignalPolicy::default(),
        snap_radius_m: 200.0,
        include_edges: false,
    }
}

/// Area and whole edges of each budget, in order.
fn sizes(r: &IsochroneResponse) -> Vec<(f64, usize)> {
    r.areas
        .iter()
        .map(|a| (a.area_km2, a.reachable_edges))
        .collect()
}

fn non_decreasing(s: &[(f64, usize)]) -> bool {
    s.windows(2)
        .all(|w| w[1].0 >= w[0].0 - 1e-9 && w[1].1 >= w[0].1)
}

#[tokio::test]
async fn town_isochrones_grow_with_the_budget_over_http() {
    let state = town_state();
    let body = json!({
        "origin": a(), "vehicle": "volt-2013", "departure_soc": 0.5,
        "budgets_wh": [50, 100, 200, 400, 800], "budgets_s": [60, 120, 240],
        "include_edges": true
    });
    let answer = call(state.clone(), post_json("/v1/isochrones", &body)).await;
    assert_eq!(
        answer.status,
        200,
        "{}",
        String::from_utf8_lossy(&answer.body)
    );
    let v = answer.json();
    assert_eq!(v["type"], "FeatureCollection");
    let features = v["features"].as_array().expect("features");
    let areas: Vec<&serde_json::Value> = features
        .iter()
        .filter(|f| f["properties"]["kind"] == "area")
        .collect();
    assert_eq!(areas.len(), 8);
    let energy: Vec<(f64, usize)> = areas[..5]
        .iter()
        .map(|f| {
            assert_eq!(f["geometry"]["type"], "Polygon");
            assert!(f["properties"]["budget_wh"].is_number());
            (
                f["properties"]["area_km2"].as_f64().expect("area"),
                f["properties"]["reachable_edges"].as_u64().expect("edges") as usize,
            )
        })
        .collect();
    println!("town energy isochrones (km², edges): {energy:?}");
    assert!(non_decreasing(&energy), "{energy:?}");
    assert!(energy[4].1 > energy[0].1, "{energy:?}");
    assert!(energy[4].0 > 0.0);
    let time: Vec<f64> = areas[5..]
        .iter()
        .map(|f| f["properties"]["area_km2"].as_f64().expect("area"))
        .collect();
    assert!(time.windows(2).all(|w| w[1] >= w[0]), "{time:?}");
    // The edges of the largest energy budget, each within it, as lines.
    let edges: Vec<&serde_json::Value> = features
        .iter()
        .filter(|f| f["properties"]["kind"] == "edge")
        .collect();
    assert_eq!(edges.len(), energy[4].1);
    for e in &edges {
        assert_eq!(e["geometry"]["type"], "LineString");
        assert!(e["properties"]["energy_wh"].as_f64().expect("energy") <= 800.0);
        let soc = e["properties"]["soc"].as_f64().expect("soc");
        assert!(soc > 0.0 && soc <= 1.0);
    }

    // Bad budgets are the client's fault.
    for bad in [
        json!({"origin": a(), "budgets_wh": [-1]}),
        json!({"origin": a(), "min_soc": 1.5}),
    ] {
        let answer = call(state.clone(), post_json("/v1/isochrones", &bad)).await;
        assert_eq!(answer.status, 400, "{bad}");
    }

    // The matrix says which destinations a low battery still reaches.
    let body = json!({
        "sources": [a()], "destinations": [town(100.0, 0.0), c()],
        "vehicle": "volt-2013", "departure_soc": 0.002
    });
    let answer = call(state.clone(), post_json("/v1/matrix", &body)).await;
    assert_eq!(
        answer.status,
        200,
        "{}",
        String::from_utf8_lossy(&answer.body)
    );
    let v = answer.json();
    assert_eq!(v["reachable"], json!([[true, false]]), "{v}");
    let body = json!({"sources": [a()], "destinations": [c()], "departure_soc": 0.9});
    let v = call(state, post_json("/v1/matrix", &body)).await.json();
    assert_eq!(v["reachable"], json!([[true]]), "{v}");
}

/// The energy to each reached edge is the route weights' least energy for that pair
/// (the reference Dijkstra's cost plus the height potential), on 100 random edges; and
/// the Volt's reach from Valletta grows with its charge.
#[test]
fn malta_reach_is_exact_and_grows_with_the_charge() {
    let e = engine("malta", false);
    let vehicle = presets::get("volt-2013").expect("preset");
    let driver = drivers::get("typical").expect("preset");
    let profile = e.profile(&vehicle, &driver).expect("profile");
    let g = e.graph().clone();
    let w = ProfileWeighting {
        graph: &g,
        turns: e.turn_table(),
        profile: &profile,
        policy: SignalPolicy::default(),
        cost: ProfileCost::Energy,
    };
    let (_, sources) = e.snap_point(0, VALLETTA, 200.0).expect("Valletta snaps");
    let limits = ReachLimits {
        capacity_wh: capacity_wh(&vehicle),
        departure_soc: 0.5,
        min_soc: 0.0,
        budget_wh: f64::INFINITY,
        budget_s: f64::INFINITY,
    };
    let mut space = ReachSpace::new(g.num_edges());
    let found = reach(&w, &mut space, &sources, limits, ReachMetric::Energy);
    assert!(found.edges.len() > 1000, "{}", found.edges.len());
    let mut ref_space = SearchSpace::new(g.num_edges());
    let mut rng_state = 0x2545_f491_4f6c_dd1d_u64;
    let mut worst = 0.0f64;
    for _ in 0..100 {
        // xorshift: a fixed, reproducible sample.
        rng_state ^= rng_state << 13;
        rng_state ^= rng_state >> 7;
        rng_state ^= rng_state << 17;
        let r = found.edges[(rng_state % found.edges.len() as u64) as usize];
        let target = [Endpoint {
            edge: r.edge,
            fraction: 1.0,
        }];
        let p = shortest_path(&g, &w, &mut ref_space, &sources, &target).expect("a path");
        let rise: f64 = p
            .driven_fractions()
            .map(|(edge, from, to)| edge_rise_m(&g, edge) * (to - from))
            .sum();
        let want = p.cost + profile.potential_wh_per_m * rise;
        let diff = (want - r.exit_wh).abs();
        worst = worst.max(diff);
        assert!(
            diff <= 1e-6 * want.abs().max(1.0),
            "edge {}: route weights {want} Wh, isochrone {} Wh",
            r.edge,
            r.exit_wh
        );
    }
    println!("malta: 100 random edges, largest difference {worst:.2e} Wh");

    let mut last = (0.0, 0);
    for soc in [0.10, 0.25, 0.50] {
        let got = e.isochrones(&request(VALLETTA, soc)).expect("isochrone");
        let (area, edges) = sizes(&got)[0];
        let Budget::EnergyWh(budget) = got.areas[0].budget else {
            panic!("an energy budget");
        };
        println!(
            "malta, Volt from Valletta at {:.0} % ({budget:.0} Wh): {area:.1} km², {edges} edges",
            soc * 100.0
        );
        assert!(
            area > last.0 && edges > last.1,
            "{soc}: {area} {edges} after {last:?}"
        );
        last = (area, edges);
    }
    // Several budgets in one request: monotone too.
    let mut req = request(VALLETTA, 0.5);
    req.budgets_wh = vec![250.0, 500.0, 1000.0, 2000.0, 4000.0];
    let got = e.isochrones(&req).expect("isochrone");
    assert!(non_decreasing(&sizes(&got)), "{:?}", sizes(&got));
}

/// The same budget climbs less far from Sant Julià (the valley floor, everything is
/// uphill) than it descends from Pas de la Casa (regen on the way down). At 4 kWh: at
/// 1.5 kWh the climb from Pas de la Casa to Port d'Envalira (+330 m) eats the budget.
#[test]
fn andorra_uphill_reach_is_shorter_than_downhill() {
    let e = engine("andorra", true);
    let g = e.graph().clone();
    assert!(
        (0..g.num_edges() as u32).any(|x| g.edge_elevation_m(x).is_some()),
        "the graph has heights"
    );
    let mut figures = Vec::new();
    for (name, origin) in [
        ("Sant Julià", SANT_JULIA),
        ("Pas de la Casa", PAS_DE_LA_CASA),
    ] {
        let mut req = request(origin, 0.8);
        req.budgets_wh = vec![4000.0];
        let got = e.isochrones(&req).expect("isochrone");
        let (area, edges) = sizes(&got)[0];
        println!("andorra from {name}, 4000 Wh: {area:.1} km², {edges} edges");
        figures.push((area, edges));
    }
    assert!(
        // 1.2× before issue 11's speed-change and run-up weights, 1.18× after.
        figures[1].0 > figures[0].0 && figures[1].1 as f64 > 1.15 * figures[0].1 as f64,
        "downhill {:?} vs uphill {:?}",
        figures[1],
        figures[0]
    );
}
