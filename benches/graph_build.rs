//! Graph build and load on malta, the largest shared extract (© OpenStreetMap contributors,
//! ODbL 1.0): `cargo bench --bench graph_build`. Prints the median of several runs of each
//! phase. The side-by-side comparison with OSRM and Valhalla (time and peak memory, one run)
//! is `benches/build_vs_peers.sh`, since peak memory needs a process per build.

// A bench or test that cannot set itself up should stop there, loudly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::Instant;

use ecoroute::graph::RoadGraph;
use ecoroute::graph::io::GraphMeta;
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};

const MALTA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/malta.osm.pbf");

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument that is not ours skips the run.
    if std::env::args()
        .skip(1)
        .any(|a| !a.starts_with('-') && !"graph_build".contains(a.as_str()))
    {
        return;
    }
    // `cargo test --all-targets` runs this binary without `--bench`: one quick pass then.
    let measuring = std::env::args().any(|a| a == "--bench");
    let path = Path::new(MALTA);
    let runs = if measuring { 5 } else { 1 };
    let loads = if measuring { 10 } else { 1 };
    let mut build_s = Vec::new();
    let mut phases: Vec<Vec<(String, f64)>> = Vec::new();
    let mut graph = None;
    for _ in 0..runs {
        let t = Instant::now();
        let (g, s) =
            build_from_file(path, &BuildOptions::default(), &mut NoProgress).expect("malta builds");
        build_s.push(t.elapsed().as_secs_f64());
        phases.push(s.phase_seconds.clone());
        graph = Some((g, s));
    }
    let Some((g, s)) = graph else { return };
    println!(
        "malta build: median {:.3} s over {runs} runs ({} nodes, {} edges, {:.0} km)",
        median(build_s),
        s.nodes,
        s.edges,
        s.road_km
    );
    for (i, (name, _)) in phases[0].iter().enumerate() {
        let m = median(phases.iter().map(|p| p[i].1).collect());
        println!("  {name:<24} {m:.3} s");
    }
    let dir = std::env::temp_dir().join(format!("ecoroute-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("malta.graph");
    let t = Instant::now();
    g.write_to(&file, &GraphMeta::default()).expect("write");
    let write_s = t.elapsed().as_secs_f64();
    let size = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    let mut load_s = Vec::new();
    for _ in 0..loads {
        let t = Instant::now();
        let back = RoadGraph::load(&file).expect("load");
        load_s.push(t.elapsed().as_secs_f64());
        assert_eq!(back.num_edges(), g.num_edges());
    }
    println!(
        "malta graph file: {:.1} MiB, write {:.3} s, load median {:.3} s over {loads} loads",
        size as f64 / (1024.0 * 1024.0),
        write_s,
        median(load_s)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
