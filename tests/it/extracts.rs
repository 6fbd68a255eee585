//! Every real extract in ../shared/osm builds without error into a consistent graph that
//! survives a round trip through the graph file. (© OpenStreetMap contributors, ODbL 1.0;
//! the extracts are read in place, never copied.)

use std::path::Path;

use ecoroute::graph::RoadGraph;
use ecoroute::graph::io::GraphMeta;
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};

const OSM_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm");

fn extracts() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(OSM_DIR)
        .expect("../shared/osm is readable")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".osm.pbf"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_extract_builds() {
    let paths = extracts();
    assert!(paths.len() >= 6, "extracts found: {paths:?}");
    for path in paths {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let (g, s) = build_from_file(&path, &BuildOptions::default(), &mut NoProgress)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        g.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(s.nodes > 100 && s.edges > s.nodes, "{name}: {s:?}");
        assert!(s.road_km > 10.0, "{name}: {} km", s.road_km);
        // Every edge has a positive length, speed and duration.
        for e in 0..g.num_edges() {
            assert!(
                g.edge_length_m[e] > 0.0 && g.edge_speed_kmh[e] > 0.0 && g.edge_duration_s[e] > 0.0,
                "{name}: edge {e} way {} length {} speed {} duration {} shape {:?}",
                g.edge_way_id[e],
                g.edge_length_m[e],
                g.edge_speed_kmh[e],
                g.edge_duration_s[e],
                g.edge_shape(e as u32)
            );
        }
        let bytes = g.to_bytes(&GraphMeta::default());
        let (back, _) = RoadGraph::from_bytes(&bytes, Path::new(&name)).unwrap();
        assert!(back == g, "{name}: round trip differs");
        if name == "malta.osm.pbf" {
            // The extract has about 140 stop signs and 40 signals tagged; most sit on roads.
            assert!(s.stops.stop > 100, "{name}: {:?}", s.stops);
            assert!(s.stops.traffic_signals > 25, "{name}: {:?}", s.stops);
            assert!(s.ferry_edges > 0, "{name}: the Gozo ferry");
            assert!(s.read.restrictions_via_node > 0);
        }
    }
}

#[test]
fn a_pbf_read_in_parallel_gives_the_same_file_every_time() {
    let path = Path::new(OSM_DIR).join("liechtenstein.osm.pbf");
    let meta = GraphMeta::default();
    let build = || {
        build_from_file(&path, &BuildOptions::default(), &mut NoProgress)
            .unwrap()
            .0
            .to_bytes(&meta)
    };
    let first = build();
    for _ in 0..2 {
        assert!(build() == first, "liechtenstein built differently");
    }
}

#[test]
fn damaged_extracts_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let pbf = std::fs::read(Path::new(OSM_DIR).join("helsinki.osm.pbf")).unwrap();
    let cases: [(&str, Vec<u8>); 3] = [
        ("truncated.osm.pbf", pbf[..pbf.len() / 2].to_vec()),
        (
            "garbage.osm.pbf",
            b"this is not a protocol buffer".repeat(100),
        ),
        ("empty.osm.pbf", Vec::new()),
    ];
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = build_from_file(&path, &BuildOptions::default(), &mut NoProgress)
            .expect_err(name)
            .to_string();
        assert!(err.contains(name), "{name}: {err}");
    }
    // OSM XML cut anywhere before its end: an error naming the file and line, never a
    // panic or a partial graph.
    let xml = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/osm/town.osm"
    ))
    .unwrap();
    for cut in (0..xml.len() - 10).step_by(xml.len() / 37) {
        let path = dir.path().join("cut.osm");
        std::fs::write(&path, &xml[..cut]).unwrap();
        let err = build_from_file(&path, &BuildOptions::default(), &mut NoProgress)
            .expect_err("a cut file")
            .to_string();
        assert!(
            err.contains("cut.osm") && err.contains("line"),
            "cut at {cut}: {err}"
        );
    }
}
