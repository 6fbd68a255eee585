//! The `cch` crate (0.3, MIT, a pure-Rust port of RoutingKit's CCH) against ecoroute's own
//! hierarchy on the same turn-expanded malta graph and the same time metric: order
//! quality (arcs, elimination-tree height), order and customization time, and one-to-one
//! query time on the 200 pairs. The crate is a dev-dependency for this measurement only.
//!
//! `cargo bench --bench cch_crate`
// A benchmark binary: a failed setup step is a failed run, as in a test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::Instant;

use ecoroute::graph::RoadGraph;
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::routing::cch::Cch;
use ecoroute::routing::cch::query::{CchSpace, shortest_path};
use ecoroute::routing::search::{Endpoint, Weighting};
use ecoroute::routing::weights::{TimeWeighting, TurnTable};

const MALTA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/malta.osm.pbf");

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The edge graph as the crate's CSR input: a node per directed edge, an arc per allowed
/// turn, weight = turn + edge time in milliseconds (the crate takes u32 weights).
fn edge_graph(g: &RoadGraph, w: &impl Weighting) -> (::cch::graph::Graph, Vec<u32>, Vec<u32>) {
    let m = g.num_edges();
    let mut first_out = vec![0u32];
    let (mut head, mut weight, mut tail) = (Vec::new(), Vec::new(), Vec::new());
    for e in 0..m as u32 {
        for f in g.out_edges(g.edge_head[e as usize]) {
            if f == e || !g.turn_allowed(e, f) {
                continue;
            }
            if let Some(t) = w.turn_cost(e, f) {
                tail.push(e);
                head.push(f);
                weight.push(((t + w.edge_cost(f)) * 1000.0).round() as u32);
            }
        }
        first_out.push(head.len() as u32);
    }
    (
        ::cch::graph::Graph {
            first_out,
            head: head.clone(),
            weight,
        },
        tail,
        head,
    )
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("cch_crate: bench");
        return;
    }
    // `cargo test --all-targets` runs bench binaries without `--bench`: this one is too
    // long for a test run, so it only measures under `cargo bench`.
    if !std::env::args().any(|a| a == "--bench") {
        println!("cch_crate: run with `cargo bench --bench cch_crate`");
        return;
    }
    let (g, _) = build_from_file(Path::new(MALTA), &BuildOptions::default(), &mut NoProgress)
        .expect("malta builds");
    let turns = TurnTable::new(&g);
    let time = TimeWeighting {
        graph: &g,
        turns: &turns,
    };
    let (graph, tail, head) = edge_graph(&g, &time);
    let m = g.num_edges();
    let (mut lat, mut lon) = (Vec::with_capacity(m), Vec::with_capacity(m));
    for e in 0..m {
        let a = g.node_lonlat[g.edge_tail[e] as usize];
        let b = g.node_lonlat[g.edge_head[e] as usize];
        lat.push(((a[1] + b[1]) / 2.0) as f32);
        lon.push(((a[0] + b[0]) / 2.0) as f32);
    }
    println!("edge graph: {m} nodes, {} turn arcs", graph.head.len());

    let t = Instant::now();
    let order = ::cch::inertial_order(m as u32, &tail, &head, &lat, &lon);
    let order_ms = ms(t);
    let t = Instant::now();
    let theirs = ::cch::Cch::build(&graph, &order);
    let build_ms = ms(t);
    let t = Instant::now();
    let metric = theirs.customize(&graph.weight);
    let customize_ms = ms(t);
    println!(
        "cch crate: inertial-flow order {order_ms:.0} ms, structure {build_ms:.0} ms ({} arcs), \
         customization {customize_ms:.1} ms (parallel, u32)",
        theirs.cch_arc_count()
    );

    let t = Instant::now();
    let ranks = ecoroute::graph::order::geometric_ranks(&g);
    let our_order_ms = ms(t);
    let mut g1 = g.clone();
    g1.edge_rank = ranks;
    let g = g1;
    let t = Instant::now();
    let ours = Cch::new(&g);
    let our_build_ms = ms(t);
    let t = Instant::now();
    let our_metric = ours.customize(&g, &time);
    let our_customize_ms = ms(t);
    println!(
        "ecoroute: geometric nested dissection {our_order_ms:.0} ms, topology {our_build_ms:.0} ms \
         ({} arcs, height {}), customization {our_customize_ms:.1} ms (sequential, f64)",
        ours.num_arcs(),
        ours.elimination_tree_height()
    );

    // Our hierarchy on the crate's order: does a better order pay?
    let mut g2 = g.clone();
    let mut rank = vec![0u32; m];
    for (r, &v) in order.iter().enumerate() {
        rank[v as usize] = r as u32;
    }
    g2.edge_rank = rank;
    let with_inertial = Cch::new(&g2);
    let t = Instant::now();
    let inertial_metric = with_inertial.customize(&g2, &time);
    println!(
        "ecoroute on the crate's inertial order: {} arcs, height {}, customization {:.1} ms",
        with_inertial.num_arcs(),
        with_inertial.elimination_tree_height(),
        ms(t)
    );

    // One-to-one queries between edge ends (the crate has no mid-edge endpoints).
    let mut x = 7u64;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 33) as usize % m) as u32
    };
    let pairs: Vec<(u32, u32)> = (0..2000).map(|_| (next(), next())).collect();
    let view = theirs.view();
    let mview = metric.view();
    let t = Instant::now();
    let mut sum = 0u64;
    for &(s, d) in &pairs {
        sum = sum.wrapping_add(u64::from(::cch::distance(&view, &mview, s, d)));
    }
    let theirs_us = ms(t) * 1e3 / pairs.len() as f64;
    let mut space = CchSpace::new(&ours);
    let mut space2 = CchSpace::new(&with_inertial);
    let end = |e: u32| {
        [Endpoint {
            edge: e,
            fraction: 1.0,
        }]
    };
    let t = Instant::now();
    for &(s, d) in &pairs {
        let _ = shortest_path(&ours, &our_metric, &g, &time, &mut space, &end(s), &end(d));
    }
    let ours_us = ms(t) * 1e3 / pairs.len() as f64;
    let t = Instant::now();
    for &(s, d) in &pairs {
        let _ = shortest_path(
            &with_inertial,
            &inertial_metric,
            &g2,
            &time,
            &mut space2,
            &end(s),
            &end(d),
        );
    }
    let inertial_us = ms(t) * 1e3 / pairs.len() as f64;
    println!(
        "one-to-one, 2000 random edge pairs: cch crate {theirs_us:.1} µs (distance only), \
         ecoroute {ours_us:.1} µs, ecoroute on the inertial order {inertial_us:.1} µs \
         (both with path unpacking; checksum {sum})"
    );
}
