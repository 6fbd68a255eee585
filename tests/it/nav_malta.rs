//! Turn-by-turn steps on Malta (../shared/osm/malta.osm.pbf, read in place; © OpenStreetMap
//! contributors, ODbL 1.0): a golden file of the steps of five of the 200 peer pairs
//! (fixtures/peers/malta_pairs.json), and on fifty pairs the properties every step
//! sequence must have. `UPDATE_GOLDEN=1` rewrites the golden file after a deliberate change
//! (review its diff).

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::steps::{ManeuverType, RouteStep, StepRequest, route_steps};
use ecoroute::routing::{Include, Objective, RouteEngine, RouteRequest};
use ecoroute::synth::drivers;

const MALTA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/malta.osm.pbf");
const PAIRS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/peers/malta_pairs.json"
);
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/malta_steps.txt");
/// Pairs of the golden file (indices into malta_pairs.json).
const GOLDEN_PAIRS: [usize; 5] = [0, 1, 2, 3, 4];

fn pairs() -> Vec<([f64; 2], [f64; 2])> {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(PAIRS).expect("pairs file")).expect("JSON");
    let lonlat = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    json["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .map(|p| (lonlat(&p["from"]), lonlat(&p["to"])))
        .collect()
}

fn steps_of(engine: &RouteEngine, from: [f64; 2], to: [f64; 2]) -> Vec<RouteStep> {
    let mut req = RouteRequest::new(
        vec![from, to],
        presets::get("volt-2013").expect("preset"),
        drivers::get("typical").expect("preset"),
    );
    req.objective = Objective::Time;
    req.include = Include {
        steps: true,
        ..Include::default()
    };
    let resp = engine.route(&req).expect("route");
    let route = &resp.routes[0];
    let legs = route_steps(
        engine.graph(),
        route,
        &resp.waypoints,
        StepRequest::default(),
    );
    let leg = &route.legs[0];
    let steps = legs.into_iter().next().expect("one leg");
    let duration: f64 = steps.iter().map(|s| s.duration_s).sum();
    let energy: f64 = steps.iter().map(|s| s.energy_wh).sum();
    let distance: f64 = steps.iter().map(|s| s.distance_m).sum();
    assert!((duration - leg.duration_s).abs() < 1e-6 * leg.duration_s.max(1.0));
    assert!((energy - leg.energy_wh).abs() < 1e-6 * leg.energy_wh.abs().max(1.0));
    assert!((distance - leg.distance_m).abs() < 0.01);
    steps
}

fn describe(steps: &[RouteStep]) -> String {
    let mut out = String::new();
    for s in steps {
        let m = &s.maneuver;
        let _ = writeln!(
            out,
            "  {} | {} | {} | {}{} | {:.0} m",
            m.kind.as_str(),
            m.modifier.map_or("-", |x| x.as_str()),
            if s.name.is_empty() { "-" } else { &s.name },
            if s.reference.is_empty() {
                "-"
            } else {
                &s.reference
            },
            m.exit.map_or(String::new(), |x| format!(" | exit {x}")),
            // Tens of metres: the golden file is about maneuvers, not centimetres.
            (s.distance_m / 10.0).round() * 10.0,
        );
    }
    out
}

#[test]
fn malta_steps() {
    let (graph, _) = build_from_file(Path::new(MALTA), &BuildOptions::default(), &mut NoProgress)
        .expect("malta builds");
    let engine = RouteEngine::new(Arc::new(graph)).expect("engine");
    let pairs = pairs();

    let mut golden = String::new();
    for &i in &GOLDEN_PAIRS {
        let (from, to) = pairs[i];
        let _ = writeln!(golden, "pair {i}: {from:?} -> {to:?}");
        golden.push_str(&describe(&steps_of(&engine, from, to)));
    }
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(GOLDEN, &golden).expect("write golden file");
    }
    let want = std::fs::read_to_string(GOLDEN).expect("golden file (UPDATE_GOLDEN=1 writes it)");
    assert_eq!(golden, want, "steps differ from {GOLDEN}");

    for (i, &(from, to)) in pairs.iter().take(50).enumerate() {
        let steps = steps_of(&engine, from, to);
        let kinds: Vec<ManeuverType> = steps.iter().map(|s| s.maneuver.kind).collect();
        assert_eq!(kinds.first(), Some(&ManeuverType::Depart), "pair {i}");
        assert_eq!(kinds.last(), Some(&ManeuverType::Arrive), "pair {i}");
        for (k, s) in steps.iter().enumerate() {
            let inner = k > 0 && k + 1 < steps.len();
            if inner {
                assert!(
                    s.maneuver.modifier.is_some(),
                    "pair {i} step {k} has a modifier"
                );
                assert!(
                    s.distance_m > 0.0 || s.maneuver.kind == ManeuverType::Notification,
                    "pair {i} step {k}: {:?}",
                    s.maneuver
                );
            }
            assert!(s.geometry.len() >= 2, "pair {i} step {k}");
            assert!(s.duration_s >= 0.0 && s.duration_s.is_finite());
            assert!(!s.intersections.is_empty(), "pair {i} step {k}");
            if matches!(
                s.maneuver.kind,
                ManeuverType::Roundabout | ManeuverType::Rotary
            ) {
                assert!(s.maneuver.exit.is_some_and(|x| x >= 1), "pair {i} step {k}");
            }
            for x in &s.intersections {
                assert_eq!(x.bearings.len(), x.entry.len());
                assert!(x.bearings.windows(2).all(|w| w[0] <= w[1]));
            }
        }
    }
}
