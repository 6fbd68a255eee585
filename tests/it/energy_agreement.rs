//! Do the energy search's weights agree with the scored drives? For every pair the engine's
//! candidates (the energy search's own path, its via-node alternatives, the time metric's
//! alternatives, fastest and shortest) are each synthesized and scored in full
//! ([`RouteEngine::scored_candidates`]); the energy search's own path should be the
//! least-energy one, or close. `-- --nocapture` prints, per extract and vehicle, how often
//! it is, the mean, median and worst miss, which search found the winner, and the weights'
//! own estimate against the scored energy (docs/model.md, "Energy weights against the
//! drive"). Malta: 80 of the 200 peer pairs (fixtures/peers/malta_pairs.json, © OpenStreetMap
//! contributors, ODbL 1.0); andorra: 40 seeded random node pairs both ways, with the SRTM
//! tile of ../shared/dem.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use crate::common::{MALTA_PAIRS, malta_engine};
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::weights::{ProfileCost, ProfileWeighting, edge_rise_m};
use ecoroute::routing::{CandidateKind, Include, RouteEngine, RouteRequest, ScoredRoute};
use ecoroute::synth::drivers;

const ANDORRA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/andorra.osm.pbf");
const DEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/dem");

/// What one extract's pairs gave.
#[derive(Default)]
struct Tally {
    pairs: usize,
    agree: usize,
    /// Per pair, (energy path − best) / best.
    misses: Vec<f64>,
    /// Per pair, energy path − best, Wh.
    misses_wh: Vec<f64>,
    winners: BTreeMap<String, usize>,
    /// Per candidate, weights' estimate / scored energy (both with the potential added).
    estimate_ratio: Vec<f64>,
    /// Energy paths whose drive goes over the vehicle's torque or power somewhere, and the
    /// seconds it does so over all of them (issue 11, feasibility).
    over_limit_routes: usize,
    over_limit_s: f64,
}

impl Tally {
    fn quantile(v: &[f64], q: f64) -> f64 {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v.get(((v.len().max(1) - 1) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    }

    fn print(&self, label: &str) {
        let mean = self.misses.iter().sum::<f64>() / self.misses.len().max(1) as f64;
        let missed: Vec<f64> = self.misses.iter().copied().filter(|&m| m > 0.0).collect();
        eprintln!(
            "{label}: energy path is the least-energy candidate in {}/{} pairs ({:.1} %); \
             miss mean {:.2} %, median of misses {:.2} %, worst {:.2} % ({:.0} Wh; worst \
             {:.0} Wh); over 2 %: {}; \
             winners {:?}; weights/scored energy p10 {:.3} median {:.3} p90 {:.3}; \
             energy paths over the powertrain's limits somewhere: {} ({:.0} s in all)",
            self.agree,
            self.pairs,
            100.0 * self.agree as f64 / self.pairs.max(1) as f64,
            100.0 * mean,
            100.0 * Self::quantile(&missed, 0.5),
            100.0 * Self::quantile(&self.misses, 1.0),
            self.misses
                .iter()
                .zip(&self.misses_wh)
                .max_by(|a, b| a.0.total_cmp(b.0))
                .map_or(0.0, |(_, &wh)| wh),
            Self::quantile(&self.misses_wh, 1.0),
            self.misses.iter().filter(|&&m| m > 0.02).count(),
            self.winners,
            Self::quantile(&self.estimate_ratio, 0.1),
            Self::quantile(&self.estimate_ratio, 0.5),
            Self::quantile(&self.estimate_ratio, 0.9),
            self.over_limit_routes,
            self.over_limit_s,
        );
    }
}

fn kinds_label(r: &ScoredRoute) -> String {
    r.kinds
        .iter()
        .map(|k| format!("{k:?}").to_lowercase())
        .collect::<Vec<_>>()
        .join("+")
}

fn run_pairs(engine: &RouteEngine, pairs: &[([f64; 2], [f64; 2])], vehicle: &str) -> Tally {
    let vehicle = presets::get(vehicle).expect("preset");
    let driver = drivers::get("typical").expect("preset");
    let profile = engine.profile(&vehicle, &driver).expect("profile");
    let g = engine.graph().clone();
    let mut tally = Tally::default();
    for &(from, to) in pairs {
        let mut req = RouteRequest::new(vec![from, to], vehicle.clone(), driver.clone());
        req.alternatives = 2;
        req.snap_radius_m = 500.0;
        req.include = Include {
            geometry: false,
            annotations: false,
            events: false,
            speed_profile: false,
            breakdown: false,
            steps: true,
        };
        let Ok(scored) = engine.scored_candidates(&req) else {
            continue;
        };
        let Some(own) = scored
            .iter()
            .find(|r| r.kinds.contains(&CandidateKind::Energy))
        else {
            continue;
        };
        let best = scored
            .iter()
            .min_by(|a, b| a.energy_wh.total_cmp(&b.energy_wh))
            .expect("candidates");
        tally.pairs += 1;
        if own.powertrain_limits.stretch_count > 0 {
            tally.over_limit_routes += 1;
        }
        tally.over_limit_s += own.powertrain_limits.over_limit_s;
        let miss = (own.energy_wh - best.energy_wh) / best.energy_wh.abs().max(1.0);
        if miss <= 1e-9 {
            tally.agree += 1;
        }
        tally.misses.push(miss.max(0.0));
        tally
            .misses_wh
            .push((own.energy_wh - best.energy_wh).max(0.0));
        *tally.winners.entry(kinds_label(best)).or_default() += 1;
        let w = ProfileWeighting {
            graph: &g,
            turns: engine.turn_table(),
            profile: &profile,
            policy: req.signals,
            cost: ProfileCost::Energy,
        };
        for r in &scored {
            let estimate: f64 = r
                .paths
                .iter()
                .map(|p| {
                    p.cost_under(&w)
                        + p.driven_fractions()
                            .map(|(e, a, b)| {
                                (b - a) * profile.potential_wh_per_m * edge_rise_m(&g, e)
                            })
                            .sum::<f64>()
                })
                .sum();
            if r.energy_wh.abs() > 50.0 {
                tally.estimate_ratio.push(estimate / r.energy_wh);
            }
        }
    }
    tally
}

fn malta_pairs(n: usize) -> Vec<([f64; 2], [f64; 2])> {
    let pairs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(MALTA_PAIRS).expect("pairs file"))
            .expect("JSON");
    let lonlat = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    pairs["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .take(n)
        .map(|p| (lonlat(&p["from"]), lonlat(&p["to"])))
        .collect()
}

/// How many pairs each extract's test drives: `ECOROUTE_AGREEMENT_PAIRS` (all 200 malta
/// peer pairs, say, to measure with less noise), else `default`.
fn pair_count(default: usize) -> usize {
    std::env::var("ECOROUTE_AGREEMENT_PAIRS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// `n` node pairs 1–12 km apart as the crow flies, from a fixed seed, each both ways.
pub(crate) fn seeded_pairs(g: &ecoroute::graph::RoadGraph, n: usize) -> Vec<([f64; 2], [f64; 2])> {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let nodes = g.num_nodes() as u64;
    let mut out = Vec::new();
    while out.len() < 2 * n {
        let a = g.node_lonlat[(next() % nodes) as usize];
        let b = g.node_lonlat[(next() % nodes) as usize];
        let d = ecoroute::geometry::geodesy::haversine_m(a, b);
        if (1000.0..12_000.0).contains(&d) {
            out.push((a, b));
            out.push((b, a));
        }
    }
    out
}

#[test]
fn energy_path_is_the_least_energy_candidate_on_malta() {
    let engine = malta_engine();
    let pairs = malta_pairs(pair_count(80));
    for vehicle in ["volt-2013", "bolt-2017"] {
        let t = run_pairs(&engine, &pairs, vehicle);
        t.print(&format!("malta {vehicle}"));
        assert!(8 * t.pairs >= 7 * pairs.len(), "{} pairs routed", t.pairs);
        assert!(
            t.agree as f64 >= 0.5 * t.pairs as f64,
            "agreement {}/{}",
            t.agree,
            t.pairs
        );
    }
}

#[test]
fn energy_path_is_the_least_energy_candidate_in_andorra() {
    let options = BuildOptions {
        srtm_dir: Some(Path::new(DEM).to_path_buf()),
        ..Default::default()
    };
    let (g, _) = build_from_file(Path::new(ANDORRA), &options, &mut NoProgress)
        .unwrap_or_else(|e| panic!("{e}"));
    let g = Arc::new(g);
    let pairs = seeded_pairs(&g, pair_count(80) / 2);
    let engine = RouteEngine::new(g).unwrap_or_else(|e| panic!("{e}"));
    for vehicle in ["volt-2013", "bolt-2017"] {
        let t = run_pairs(&engine, &pairs, vehicle);
        t.print(&format!("andorra {vehicle}"));
        assert!(4 * t.pairs >= 3 * pairs.len(), "{} pairs routed", t.pairs);
        assert!(
            t.agree as f64 >= 0.5 * t.pairs as f64,
            "agreement {}/{}",
            t.agree,
            t.pairs
        );
    }
}
