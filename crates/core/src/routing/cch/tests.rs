//! The hierarchy against the reference Dijkstra of `routing::search`, on grids with
//! one-ways, turn restrictions, U-turn penalties and tie-free random costs.

use proptest::prelude::*;

use super::alternatives::alternative_candidates;
use super::query::{CchSpace, shortest_path};
use super::table::{Payload, PayloadSource, many_to_many};
use super::*;
use crate::graph::{RestrictionKind, TurnRestriction};
use crate::routing::search::{self, AlternativeCriteria, EdgePath, Endpoint, SearchSpace};
use crate::routing::testgraph::grid_graph;

/// Costs from a seed: every edge its own price, U-turns dear, some turns forbidden by
/// the weighting itself (not only by restrictions).
struct Priced {
    edge: Vec<f64>,
    uturn: f64,
    reverse: Vec<u32>,
    forbid_every: u32,
}

impl Priced {
    fn new(g: &RoadGraph, seed: u64, forbid_every: u32) -> Self {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let edge = (0..g.num_edges())
            .map(|e| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let jitter = ((x >> 33) as f64) / f64::from(u32::MAX);
                f64::from(g.edge_length_m[e]) * (0.5 + jitter)
            })
            .collect();
        Self {
            edge,
            uturn: 120.0,
            reverse: g.edge_reverse.clone(),
            forbid_every,
        }
    }
}

impl Weighting for Priced {
    fn edge_cost(&self, edge: u32) -> f64 {
        self.edge[edge as usize]
    }
    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        if self.forbid_every > 0 && (from * 31 + to).is_multiple_of(self.forbid_every) {
            return None;
        }
        Some(if self.reverse[from as usize] == to {
            self.uturn
        } else {
            0.0
        })
    }
}

impl PayloadSource for Priced {
    fn edge(&self, edge: u32) -> Payload {
        [1.0, self.edge[edge as usize] * 2.0]
    }
    fn turn(&self, _from: u32, _to: u32) -> Payload {
        [0.0, 0.5]
    }
}

/// A grid with a few `no_*` and `only_*` restrictions at inner nodes.
fn restricted_grid(cols: u32, rows: u32) -> RoadGraph {
    let mut g = grid_graph(cols, rows);
    let mut restrictions = Vec::new();
    for node in (0..g.num_nodes() as u32).step_by(7) {
        let ins = g.in_edges_of(node).to_vec();
        let outs: Vec<u32> = g.out_edges(node).collect();
        if ins.len() < 2 || outs.len() < 2 {
            continue;
        }
        let kind = if node % 2 == 0 {
            RestrictionKind::No
        } else {
            RestrictionKind::Only
        };
        restrictions.push(TurnRestriction {
            from_edge: ins[0],
            via_node: node,
            to_edge: outs[1],
            kind,
        });
    }
    restrictions.sort_by_key(|r| (r.via_node, r.from_edge, r.to_edge));
    g.restrictions = restrictions;
    g
}

fn valid_path(g: &RoadGraph, w: &impl Weighting, p: &EdgePath) {
    for pair in p.edges.windows(2) {
        assert_eq!(
            g.edge_head[pair[0] as usize], g.edge_tail[pair[1] as usize],
            "edges {pair:?} do not touch"
        );
        assert!(
            g.turn_allowed(pair[0], pair[1]),
            "turn {pair:?} is restricted"
        );
        assert!(
            w.turn_cost(pair[0], pair[1]).is_some(),
            "turn {pair:?} is forbidden"
        );
    }
    let recomputed = p.cost_under(w);
    assert!(
        (recomputed - p.cost).abs() <= 1e-9 * p.cost.abs().max(1.0),
        "path costs {recomputed}, reported {}",
        p.cost
    );
}

fn close(a: f64, b: f64) -> bool {
    (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

fn endpoints(g: &RoadGraph, edge: u32, fraction: f64) -> Vec<Endpoint> {
    let mut v = vec![Endpoint { edge, fraction }];
    let twin = g.edge_reverse[edge as usize];
    if twin != crate::graph::NO_EDGE {
        v.push(Endpoint {
            edge: twin,
            fraction: 1.0 - fraction,
        });
    }
    v
}

fn compare_all(g: &RoadGraph, w: &Priced, step: usize) {
    let cch = Cch::new(g);
    let metric = cch.customize(g, w);
    let mut space = CchSpace::new(&cch);
    let mut reference = SearchSpace::new(g.num_edges());
    let m = g.num_edges() as u32;
    let mut reached = 0;
    for s in (0..m).step_by(step) {
        for t in (0..m).step_by(step + 2) {
            let (fs, ft) = (f64::from(s % 10) / 10.0, f64::from(t % 7) / 7.0);
            let sources = endpoints(g, s, fs);
            let targets = endpoints(g, t, ft);
            let want = search::shortest_path(g, w, &mut reference, &sources, &targets);
            let got = shortest_path(&cch, &metric, g, w, &mut space, &sources, &targets);
            let (wc, gc) = (
                want.as_ref().map_or(f64::INFINITY, |p| p.cost),
                got.as_ref().map_or(f64::INFINITY, |p| p.cost),
            );
            assert!(
                close(wc, gc),
                "{s}@{fs} → {t}@{ft}: reference {wc}, hierarchy {gc}"
            );
            if let Some(p) = got {
                valid_path(g, w, &p);
                reached += 1;
            }
        }
    }
    assert!(reached > 20, "only {reached} pairs reachable");
}

#[test]
fn equals_the_reference_on_a_grid_with_restrictions() {
    let g = restricted_grid(14, 11);
    assert!(!g.restrictions.is_empty());
    compare_all(&g, &Priced::new(&g, 7, 0), 5);
}

#[test]
fn equals_the_reference_with_turns_the_metric_forbids() {
    let g = restricted_grid(10, 9);
    compare_all(&g, &Priced::new(&g, 11, 13), 3);
}

#[test]
fn same_edge_both_orders() {
    let g = grid_graph(5, 5);
    let w = Priced::new(&g, 3, 0);
    let cch = Cch::new(&g);
    let metric = cch.customize(&g, &w);
    let mut space = CchSpace::new(&cch);
    let mut reference = SearchSpace::new(g.num_edges());
    for e in 0..g.num_edges() as u32 {
        for (a, b) in [(0.2, 0.7), (0.7, 0.2)] {
            let s = [Endpoint {
                edge: e,
                fraction: a,
            }];
            let t = [Endpoint {
                edge: e,
                fraction: b,
            }];
            let want = search::shortest_path(&g, &w, &mut reference, &s, &t).map(|p| p.cost);
            let got = shortest_path(&cch, &metric, &g, &w, &mut space, &s, &t);
            let gc = got.as_ref().map(|p| p.cost);
            assert_eq!(want.is_some(), gc.is_some(), "edge {e} {a}→{b}");
            if let (Some(x), Some(y)) = (want, gc) {
                assert!(close(x, y), "edge {e} {a}→{b}: {x} vs {y}");
            }
            if let Some(p) = got {
                valid_path(&g, &w, &p);
                if a < b {
                    assert_eq!(p.edges, vec![e], "ahead on the same edge is direct");
                }
            }
        }
    }
}

#[test]
fn alternatives_obey_the_acceptance_rules() {
    let g = grid_graph(12, 12);
    let w = Priced::new(&g, 5, 0);
    let cch = Cch::new(&g);
    let metric = cch.customize(&g, &w);
    let mut space = CchSpace::new(&cch);
    let criteria = AlternativeCriteria::default();
    let m = g.num_edges() as u32;
    let mut found = 0;
    for (s, t) in [(0, m - 1), (3, m / 2), (m / 3, 2 * m / 3 + 1), (17, m - 40)] {
        let sources = endpoints(&g, s, 0.5);
        let targets = endpoints(&g, t, 0.5);
        let alts = alternative_candidates(
            &cch, &metric, &g, &w, &mut space, &sources, &targets, 3, &criteria,
        );
        assert!(!alts.is_empty());
        let best = alts[0].cost;
        for p in &alts {
            valid_path(&g, &w, p);
            assert!(p.cost <= criteria.max_stretch * best + 1e-9);
            let mut seen = std::collections::HashSet::new();
            assert!(p.edges.iter().all(|e| seen.insert(*e)), "a loop");
        }
        found += alts.len() - 1;
    }
    assert!(found > 0, "a 12×12 grid has alternatives");
}

#[test]
fn tables_equal_pairwise_queries() {
    let g = restricted_grid(9, 8);
    let w = Priced::new(&g, 9, 0);
    let cch = Cch::new(&g);
    let table = cch.customize_table(&g, &w, &w);
    let mut space = CchSpace::new(&cch);
    let m = g.num_edges() as u32;
    let sets = |offset: u32| -> Vec<Vec<Endpoint>> {
        (0..7)
            .map(|i| endpoints(&g, (offset + i * 19) % m, 0.25 + 0.1 * f64::from(i)))
            .collect()
    };
    let (sources, destinations) = (sets(1), sets(4));
    let cells = many_to_many(&cch, &table, &g, &w, &w, &sources, &destinations);
    for (i, s) in sources.iter().enumerate() {
        for (j, t) in destinations.iter().enumerate() {
            let want = shortest_path(&cch, &table.metric, &g, &w, &mut space, s, t);
            match (&cells[i][j], want) {
                (None, None) => {}
                (Some((cost, pay)), Some(p)) => {
                    assert!(close(*cost, p.cost), "cell {i},{j}: {cost} vs {}", p.cost);
                    // Payload 0: edges driven (fractions); payload 1: 2·cost + 0.5 per turn.
                    let driven: f64 = p.driven_fractions().map(|(_, a, b)| b - a).sum();
                    assert!(
                        close(pay[0], driven),
                        "cell {i},{j}: {} vs {driven}",
                        pay[0]
                    );
                    let turns = (p.edges.len() - 1) as f64;
                    let energy = 2.0 * (p.cost - 120.0 * uturns(&g, &p)) + 0.5 * turns;
                    assert!(
                        close(pay[1], energy),
                        "cell {i},{j}: {} vs {energy}",
                        pay[1]
                    );
                }
                (cell, want) => panic!("cell {i},{j}: {cell:?} vs {want:?}"),
            }
        }
    }
}

fn uturns(g: &RoadGraph, p: &EdgePath) -> f64 {
    p.edges
        .windows(2)
        .filter(|w| g.edge_reverse[w[0] as usize] == w[1])
        .count() as f64
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn random_metrics_and_pairs(seed in 0u64..1_000_000, s in 0u32..400, t in 0u32..400,
                                fs in 0.0f64..1.0, ft in 0.0f64..1.0) {
        let g = restricted_grid(9, 9);
        let m = g.num_edges() as u32;
        let (s, t) = (s % m, t % m);
        let w = Priced::new(&g, seed, 17);
        let cch = Cch::new(&g);
        let metric = cch.customize(&g, &w);
        let mut space = CchSpace::new(&cch);
        let mut reference = SearchSpace::new(g.num_edges());
        let sources = endpoints(&g, s, fs);
        let targets = endpoints(&g, t, ft);
        let want = search::shortest_path(&g, &w, &mut reference, &sources, &targets)
            .map_or(f64::INFINITY, |p| p.cost);
        let got = shortest_path(&cch, &metric, &g, &w, &mut space, &sources, &targets);
        let gc = got.as_ref().map_or(f64::INFINITY, |p| p.cost);
        prop_assert!(close(want, gc), "reference {} hierarchy {}", want, gc);
        if let Some(p) = got {
            valid_path(&g, &w, &p);
        }
    }
}
