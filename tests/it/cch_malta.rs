//! The contraction hierarchy against the reference Dijkstra on real extracts: the 200
//! malta pairs (fixtures/peers/malta_pairs.json, © OpenStreetMap contributors, ODbL 1.0)
//! for time, distance, energy and money, a 25×25 table cell by cell, and random pairs
//! under random metrics on every extract in ../shared/osm. Extracts are read in place.

use std::path::Path;

use crate::common::{MALTA_PAIRS, malta_engine};
use ecoroute::graph::RoadGraph;
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::cch::query::{CchSpace, shortest_path};
use ecoroute::routing::cch::{Cch, Metric};
use ecoroute::routing::search::{self, EdgePath, Endpoint, SearchSpace, Weighting};
use ecoroute::routing::weights::{DistanceWeighting, ProfileCost, ProfileWeighting};
use ecoroute::routing::{MatrixRequest, SignalPolicy};
use ecoroute::synth::drivers;

const OSM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm");

fn build(name: &str) -> RoadGraph {
    let path = Path::new(OSM).join(format!("{name}.osm.pbf"));
    build_from_file(&path, &BuildOptions::default(), &mut NoProgress)
        .unwrap_or_else(|e| panic!("{name} builds: {e}"))
        .0
}

fn pairs() -> Vec<([f64; 2], [f64; 2])> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(MALTA_PAIRS).expect("pairs file"))
            .expect("JSON");
    let lonlat = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    v["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .map(|p| (lonlat(&p["from"]), lonlat(&p["to"])))
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

/// The path is drivable and costs what it claims under `w`.
fn check_path(g: &RoadGraph, w: &impl Weighting, p: &EdgePath, what: &str) {
    for pair in p.edges.windows(2) {
        assert_eq!(
            g.edge_head[pair[0] as usize], g.edge_tail[pair[1] as usize],
            "{what}"
        );
        assert!(
            g.turn_allowed(pair[0], pair[1]),
            "{what}: restricted turn {pair:?}"
        );
    }
    assert!(
        close(p.cost_under(w), p.cost),
        "{what}: {} vs {}",
        p.cost_under(w),
        p.cost
    );
}

struct Compared {
    pairs: usize,
    same_edges: usize,
}

/// Every pair under `w`: the hierarchy's cost equals the reference's, and its path is the
/// reference's up to ties (an equal-cost path).
fn compare(
    g: &RoadGraph,
    cch: &Cch,
    metric: &Metric,
    w: &impl Weighting,
    pairs: &[(Vec<Endpoint>, Vec<Endpoint>)],
    what: &str,
) -> Compared {
    let mut space = CchSpace::new(cch);
    let mut reference = SearchSpace::new(g.num_edges());
    let mut same_edges = 0;
    for (i, (s, t)) in pairs.iter().enumerate() {
        let want = search::shortest_path(g, w, &mut reference, s, t);
        let got = shortest_path(cch, metric, g, w, &mut space, s, t);
        match (want, got) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                assert!(
                    close(a.cost, b.cost),
                    "{what} pair {i}: reference {} hierarchy {}",
                    a.cost,
                    b.cost
                );
                check_path(g, w, &b, &format!("{what} pair {i}"));
                if a.edges == b.edges {
                    same_edges += 1;
                }
            }
            (a, b) => panic!("{what} pair {i}: reference {a:?}, hierarchy {b:?}"),
        }
    }
    Compared {
        pairs: pairs.len(),
        same_edges,
    }
}

#[test]
fn malta_pairs_equal_the_reference_for_every_metric_and_tables_equal_routes() {
    let engine = malta_engine();
    let g = engine.graph().clone();
    let pairs: Vec<_> = pairs()
        .into_iter()
        .map(|(a, b)| {
            (
                engine.endpoints(a, 500.0).expect("snaps"),
                engine.endpoints(b, 500.0).expect("snaps"),
            )
        })
        .collect();
    assert_eq!(pairs.len(), 200);
    let vehicle = presets::get("volt-2013").expect("preset");
    let driver = drivers::get("typical").expect("preset");
    let profile = engine.profile(&vehicle, &driver).expect("profile");
    let cch = engine.cch();

    let time = engine.fastest_weighting();
    let dist = DistanceWeighting { graph: &g };
    let energy = |policy| ProfileWeighting {
        graph: &g,
        turns: engine.turn_table(),
        profile: &profile,
        policy,
        cost: ProfileCost::Energy,
    };
    let money = ProfileWeighting {
        graph: &g,
        turns: engine.turn_table(),
        profile: &profile,
        policy: SignalPolicy::default(),
        cost: ProfileCost::Money {
            per_wh: 0.3 / 1000.0,
            per_s: 20.0 / 3600.0,
        },
    };
    let mut report = Vec::new();
    let r = compare(&g, cch, &cch.customize(&g, &time), &time, &pairs, "time");
    report.push(("time", r));
    let r = compare(
        &g,
        cch,
        &cch.customize(&g, &dist),
        &dist,
        &pairs,
        "distance",
    );
    report.push(("distance", r));
    for (name, policy) in [
        ("energy", SignalPolicy::default()),
        ("energy worst", SignalPolicy::Worst),
    ] {
        let w = energy(policy);
        let r = compare(&g, cch, &cch.customize(&g, &w), &w, &pairs, name);
        report.push((name, r));
    }
    let r = compare(&g, cch, &cch.customize(&g, &money), &money, &pairs, "money");
    report.push(("money", r));
    for (name, r) in &report {
        println!(
            "{name}: {} pairs equal in cost, {} with the same edges",
            r.pairs, r.same_edges
        );
        // Ties are rare on real roads: nearly every path is the reference's own.
        assert!(
            r.same_edges * 10 >= r.pairs * 9,
            "{name}: only {} identical paths",
            r.same_edges
        );
    }

    // 25×25 table: each cell equals the per-pair time route and the reference's distance
    // and energy along it.
    let points: Vec<[f64; 2]> = pairs_points().into_iter().take(25).collect();
    let m = engine
        .matrix(&MatrixRequest {
            sources: points.clone(),
            destinations: points.clone(),
            vehicle: vehicle.clone(),
            driver: driver.clone(),
            snap_radius_m: 500.0,
            departure_soc: None,
        })
        .expect("matrix");
    // Row by row (as a fleet job asks), the destinations' buckets are reused: the same
    // cells as the whole table.
    for i in [0usize, 7, 24] {
        let row = engine
            .matrix(&MatrixRequest {
                sources: vec![points[i]],
                destinations: points.clone(),
                vehicle: vehicle.clone(),
                driver: driver.clone(),
                snap_radius_m: 500.0,
                departure_soc: None,
            })
            .expect("row");
        assert_eq!(row.durations_s[0], m.durations_s[i], "row {i}");
        assert_eq!(row.energies_wh[0], m.energies_wh[i], "row {i}");
    }
    let ew = energy(SignalPolicy::default());
    let mut reference = SearchSpace::new(g.num_edges());
    let (mut ties, mut cells) = (Vec::new(), 0usize);
    for (i, a) in points.iter().enumerate() {
        let s = engine.endpoints(*a, 500.0).expect("snaps");
        let targets: Vec<Vec<Endpoint>> = points
            .iter()
            .map(|b| engine.endpoints(*b, 500.0).expect("snaps"))
            .collect();
        let row = search::one_to_many(&g, &time, &mut reference, &s, &targets);
        for (j, want) in row.into_iter().enumerate() {
            let (Some(t), Some(d), Some(e)) = (
                m.durations_s[i][j],
                m.distances_m[i][j],
                m.energies_wh[i][j],
            ) else {
                assert!(want.is_none(), "cell {i},{j} unreachable in the table only");
                continue;
            };
            let want = want.expect("reachable in the reference");
            assert!(
                close(t, want.cost),
                "cell {i},{j} time {t} vs {}",
                want.cost
            );
            let rise: f64 = want
                .driven_fractions()
                .map(|(e, a, b)| match g.edge_elevation_m(e) {
                    Some(h) if h.len() >= 2 => f64::from(h[h.len() - 1] - h[0]) * (b - a),
                    _ => 0.0,
                })
                .sum();
            let want_e = want.cost_under(&ew) + profile.potential_wh_per_m * rise;
            let (dt, de) = (want.length_m(&g), want_e);
            let same =
                (d - dt).abs() <= 1e-6 * dt.max(1.0) && (e - de).abs() <= 1e-6 * de.abs().max(1.0);
            if !same {
                // An equally fast path (the time is equal, checked above) that the table's
                // payload took and the reference did not: a tie, not an error.
                ties.push(format!(
                    "cell {i},{j}: {d:.1} m {e:.2} Wh vs {dt:.1} m {de:.2} Wh"
                ));
            }
            cells += 1;
        }
    }
    println!(
        "table: {cells} cells, {} time ties resolved differently: {ties:?}",
        ties.len()
    );
    // Malta has equally fast parallel pieces near two of these sources (4.2 Wh apart on
    // every cell from them): ties stay rare.
    assert!(
        ties.len() * 50 <= cells,
        "{} ties in {cells} cells",
        ties.len()
    );
}

fn pairs_points() -> Vec<[f64; 2]> {
    pairs().into_iter().flat_map(|(a, b)| [a, b]).collect()
}

/// Tie-free random costs over a real graph's lengths, with random U-turn prices and
/// turns the metric itself forbids.
struct RandomMetric {
    edge: Vec<f64>,
    uturn: f64,
    reverse: Vec<u32>,
    forbid_every: u32,
}

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
}

impl RandomMetric {
    fn new(g: &RoadGraph, rng: &mut Lcg) -> Self {
        Self {
            edge: (0..g.num_edges())
                .map(|e| f64::from(g.edge_length_m[e]) * (0.2 + 3.0 * rng.next()))
                .collect(),
            uturn: 500.0 * rng.next(),
            reverse: g.edge_reverse.clone(),
            forbid_every: 7 + (rng.next() * 20.0) as u32,
        }
    }
}

impl Weighting for RandomMetric {
    fn edge_cost(&self, edge: u32) -> f64 {
        self.edge[edge as usize]
    }
    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        if from
            .wrapping_mul(2654435761)
            .wrapping_add(to)
            .is_multiple_of(self.forbid_every)
        {
            return None;
        }
        Some(if self.reverse[from as usize] == to {
            self.uturn
        } else {
            0.0
        })
    }
}

#[test]
fn random_pairs_under_random_metrics_on_every_extract() {
    let mut rng = Lcg(20261215);
    for name in [
        "monaco",
        "liechtenstein",
        "helsinki",
        "baltimore",
        "andorra",
    ] {
        let g = build(name);
        assert!(
            !g.restrictions.is_empty() || name == "andorra",
            "{name} has restrictions"
        );
        let cch = Cch::new(&g);
        let m = g.num_edges();
        for round in 0..2 {
            let w = RandomMetric::new(&g, &mut rng);
            let metric = cch.customize(&g, &w);
            let pick = |rng: &mut Lcg| {
                let e = ((rng.next() * m as f64) as u32).min(m as u32 - 1);
                vec![Endpoint {
                    edge: e,
                    fraction: rng.next(),
                }]
            };
            let pairs: Vec<_> = (0..40).map(|_| (pick(&mut rng), pick(&mut rng))).collect();
            let r = compare(
                &g,
                &cch,
                &metric,
                &w,
                &pairs,
                &format!("{name} round {round}"),
            );
            println!(
                "{name} round {round}: {} pairs, {} identical paths",
                r.pairs, r.same_edges
            );
        }
    }
}
