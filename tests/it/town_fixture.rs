//! The hand-made test town (fixtures/osm/town.osm, layout in fixtures/osm/README.md): each
//! feature the fixture was drawn with is found in the built graph as it should be.

use std::path::Path;

use crate::common::{TOWN, TOWN_LAT0, TOWN_LON0, town};
use ecoroute::graph::io::GraphMeta;
use ecoroute::graph::{NO_EDGE, RoadClass, RoadGraph, Side, StopControl, edge_flags};
use ecoroute::ingest::{BuildOptions, BuildSummary, build_from_xml};

fn build() -> (RoadGraph, BuildSummary) {
    build_from_xml(Path::new(TOWN), &BuildOptions::default()).expect("town builds")
}

/// The graph node within 3 m of a fixture point.
fn node_at(g: &RoadGraph, x_m: f64, y_m: f64) -> u32 {
    let p = town(x_m, y_m);
    let (i, d) = g
        .node_lonlat
        .iter()
        .enumerate()
        .map(|(i, &q)| (i, ecoroute::geometry::geodesy::haversine_m(p, q)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("graph has nodes");
    assert!(
        d < 3.0,
        "no graph node at ({x_m}, {y_m}); nearest is {d:.1} m away"
    );
    i as u32
}

/// Edges of `way_id` arriving at `node`.
fn arriving(g: &RoadGraph, way_id: i64, node: u32) -> Vec<u32> {
    g.in_edges_of(node)
        .iter()
        .copied()
        .filter(|&e| g.edge_way_id[e as usize] == way_id)
        .collect()
}

fn edges_of_way(g: &RoadGraph, way_id: i64) -> Vec<u32> {
    (0..g.num_edges() as u32)
        .filter(|&e| g.edge_way_id[e as usize] == way_id)
        .collect()
}

/// The edge of `way_id` arriving at `node` from the side of fixture point (x, y).
fn arriving_from(g: &RoadGraph, way_id: i64, node: u32, x_m: f64, y_m: f64) -> u32 {
    let p = town(x_m, y_m);
    arriving(g, way_id, node)
        .into_iter()
        .min_by(|&a, &b| {
            let d = |e: u32| {
                let s = g.edge_shape(e);
                ecoroute::geometry::geodesy::haversine_m(s[s.len() - 2], p)
            };
            d(a).total_cmp(&d(b))
        })
        .expect("an edge arrives")
}

#[test]
fn graph_is_consistent_and_counts_match_the_drawing() {
    let (g, s) = build();
    g.validate().unwrap();
    assert_eq!(s.nodes as usize, g.num_nodes());
    assert_eq!(s.edges as usize, g.num_edges());
    // Edges sorted by tail (CSR).
    assert!(g.edge_tail.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(s.stops.stop, 5, "3 all-way stops + 2 directional stops");
    assert_eq!(s.stops.give_way, 1);
    assert_eq!(s.stops.traffic_signals, 2);
    assert_eq!(s.stops.signalled_crossing, 1);
    assert_eq!(s.stops.level_crossing, 1);
    assert_eq!(s.stops.mini_roundabout, 1);
    assert_eq!(
        s.stops_off_network, 1,
        "the stop sign on Park Path (a footway)"
    );
    assert_eq!(s.read.restrictions_via_way_skipped, 1);
    assert_eq!(s.restrictions_unmatched, 0);
    assert_eq!(
        s.restrictions, 3,
        "no_left_turn at M, no_u_turn both ways at S10"
    );
    assert_eq!(s.barriers_on_roads, 1);
}

#[test]
fn directional_stop_signs_face_one_way_only() {
    let (g, _) = build();
    // Second Cross (way 114) runs north to south; direction=forward stops southbound traffic.
    let n = node_at(&g, 1000.0, -280.0);
    let south = arriving_from(&g, 114, n, 1000.0, -150.0);
    let north = arriving_from(&g, 114, n, 1000.0, -300.0);
    assert_eq!(g.edge_end_control[south as usize], StopControl::Stop);
    assert_eq!(g.edge_end_control[north as usize], StopControl::None);
    // Third Cross (way 115) runs south to north; direction=backward also stops southbound.
    let n = node_at(&g, 1500.0, -280.0);
    let south = arriving_from(&g, 115, n, 1500.0, -150.0);
    let north = arriving_from(&g, 115, n, 1500.0, -300.0);
    assert_eq!(g.edge_end_control[south as usize], StopControl::Stop);
    assert_eq!(g.edge_end_control[north as usize], StopControl::None);
}

#[test]
fn undirected_give_way_faces_the_nearest_intersection() {
    let (g, _) = build();
    // 30 m south of North Road on Market Street (way 120): northbound traffic gives way.
    let n = node_at(&g, 1000.0, 870.0);
    let northbound = arriving_from(&g, 120, n, 1000.0, 650.0);
    let southbound = arriving_from(&g, 120, n, 1000.0, 900.0);
    assert_eq!(
        g.edge_end_control[northbound as usize],
        StopControl::GiveWay
    );
    assert_eq!(g.edge_end_control[southbound as usize], StopControl::None);
}

#[test]
fn all_way_stops_and_signals_control_every_approach() {
    let (g, _) = build();
    // Signals at M (Market Street x Straight Road): all three approaches.
    let m = node_at(&g, 1000.0, 300.0);
    let incoming = g.in_edges_of(m);
    assert_eq!(incoming.len(), 3);
    for &e in incoming {
        assert_eq!(g.edge_end_control[e as usize], StopControl::TrafficSignals);
    }
    // The all-way stop where Second Cross meets Curvy Lane.
    let n = node_at(&g, 1000.0, 0.0);
    assert!(g.in_edges_of(n).len() >= 3);
    for &e in g.in_edges_of(n) {
        assert_eq!(g.edge_end_control[e as usize], StopControl::Stop);
    }
    // East Avenue's signal (traffic_signals:direction=forward) stops southbound only.
    let n = node_at(&g, 2000.0, 150.0);
    let southbound = arriving_from(&g, 104, n, 2000.0, 300.0);
    let northbound = arriving_from(&g, 104, n, 2000.0, 0.0);
    assert_eq!(
        g.edge_end_control[southbound as usize],
        StopControl::TrafficSignals
    );
    assert_eq!(g.edge_end_control[northbound as usize], StopControl::None);
    // Level crossing on Harbour Road: both directions.
    let n = node_at(&g, 2300.0, 0.0);
    for &e in g.in_edges_of(n) {
        assert_eq!(g.edge_end_control[e as usize], StopControl::LevelCrossing);
    }
    // Mini-roundabout at the west end of North Road.
    let n = node_at(&g, 500.0, 900.0);
    for &e in g.in_edges_of(n) {
        assert_eq!(g.edge_end_control[e as usize], StopControl::MiniRoundabout);
    }
}

#[test]
fn one_way_street_has_one_direction() {
    let (g, _) = build();
    let edges = edges_of_way(&g, 113);
    assert!(!edges.is_empty());
    for e in edges {
        assert_eq!(g.edge_reverse[e as usize], NO_EDGE);
        assert!(g.has_flag(e, edge_flags::ONEWAY));
        // Northbound: the head lies north of the tail.
        let (t, h) = (g.edge_tail[e as usize], g.edge_head[e as usize]);
        assert!(g.node_lonlat[h as usize][1] > g.node_lonlat[t as usize][1]);
    }
    // A two-way street has twins with mirrored shapes.
    for e in edges_of_way(&g, 110) {
        let r = g.edge_reverse[e as usize];
        assert_ne!(r, NO_EDGE);
        let mut back = g.edge_shape(r).to_vec();
        back.reverse();
        assert_eq!(g.edge_shape(e), back.as_slice());
    }
}

#[test]
fn turn_restriction_forbids_the_left_turn_only() {
    let (g, _) = build();
    let m = node_at(&g, 1000.0, 300.0);
    let from = arriving(&g, 120, m);
    assert_eq!(from.len(), 1, "southbound Market Street into M");
    let out: Vec<u32> = g.out_edges(m).collect();
    let east = *out
        .iter()
        .find(|&&e| g.edge_way_id[e as usize] == 103)
        .unwrap();
    let west = *out
        .iter()
        .find(|&&e| g.edge_way_id[e as usize] == 102)
        .unwrap();
    assert!(!g.turn_allowed(from[0], east));
    assert!(g.turn_allowed(from[0], west));
}

#[test]
fn u_turn_ban_on_a_through_way_forbids_only_the_u_turns() {
    let (g, _) = build();
    let s10 = node_at(&g, 1000.0, -300.0);
    let arriving = arriving(&g, 110, s10);
    assert_eq!(arriving.len(), 2, "South Street passes through S10");
    for &a in &arriving {
        let back = g.edge_reverse[a as usize];
        assert!(!g.turn_allowed(a, back), "U-turn from edge {a}");
        let ahead = g
            .out_edges(s10)
            .find(|&e| g.edge_way_id[e as usize] == 110 && e != back)
            .unwrap();
        assert!(g.turn_allowed(a, ahead), "straight on from edge {a}");
    }
}

#[test]
fn island_is_reached_by_ferry() {
    let (g, _) = build();
    let ferries = edges_of_way(&g, 150);
    assert_eq!(ferries.len(), 2, "one crossing, both directions");
    let (h, i) = (node_at(&g, 2600.0, 0.0), node_at(&g, 3800.0, 0.0));
    for &e in &ferries {
        assert_eq!(g.edge_class[e as usize], RoadClass::Ferry);
        assert!(g.has_flag(e, edge_flags::FERRY));
        let ends = (g.edge_tail[e as usize], g.edge_head[e as usize]);
        assert!(ends == (h, i) || ends == (i, h), "{ends:?}");
        assert!(
            (g.edge_duration_s[e as usize] - 900.0).abs() < 1.0,
            "duration=00:15, got {}",
            g.edge_duration_s[e as usize]
        );
    }
    // The island loop and its spur are in the graph.
    assert!(!edges_of_way(&g, 151).is_empty());
    assert!(!edges_of_way(&g, 152).is_empty());
}

#[test]
fn excluded_and_disconnected_parts_are_dropped() {
    let (g, s) = build();
    for way in [160, 161, 170, 171, 142] {
        assert!(edges_of_way(&g, way).is_empty(), "way {way} in the graph");
    }
    // School Lane beyond the bollard is cut off; the part before it stays.
    assert!(!edges_of_way(&g, 124).is_empty());
    assert!(g.node_lonlat.iter().all(|p| p[1] < town(0.0, 1120.0)[1]));
    assert_eq!(
        s.dropped.components, 2,
        "Lonely Road and School Lane's tail"
    );
    assert_eq!(s.dropped.nodes, 5);
    assert!(s.dropped.road_km > 0.7 && s.dropped.road_km < 0.8);
}

#[test]
fn curves_are_found_where_they_were_drawn() {
    let (g, s) = build();
    assert!(s.curves.total > 0);
    // Oak Street: one right-hand 90 degree arc of radius 100 m (travelling east then south).
    let start = node_at(&g, 1500.0, 900.0);
    let e = g
        .out_edges(start)
        .find(|&e| g.edge_way_id[e as usize] == 123)
        .unwrap();
    let curves = g.edge_curves(e);
    assert_eq!(curves.len(), 1, "{curves:?}");
    let c = curves[0];
    assert!((c.radius_m - 100.0).abs() < 10.0, "{c:?}");
    assert!((c.angle_deg - 90.0).abs() < 5.0, "{c:?}");
    assert_eq!(c.side, Side::Right);
    // The opposite direction sees the same curve bending left.
    let r = g.edge_reverse[e as usize];
    let back = g.edge_curves(r);
    assert_eq!(back.len(), 1);
    assert_eq!(back[0].side, Side::Left);
    // Curvy Lane: its S-bends have radius 60 m.
    let curvy: Vec<_> = edges_of_way(&g, 100)
        .into_iter()
        .flat_map(|e| g.edge_curves(e).to_vec())
        .collect();
    assert!(curvy.len() >= 8, "{} curves on Curvy Lane", curvy.len());
    for c in &curvy {
        assert!((c.radius_m - 60.0).abs() < 9.0, "{c:?}");
    }
    // Straight roads have none.
    for e in edges_of_way(&g, 102) {
        assert!(g.edge_curves(e).is_empty());
    }
}

#[test]
fn same_input_gives_the_same_file() {
    let (a, _) = build();
    let (b, _) = build();
    let meta = GraphMeta::default();
    let (x, y) = (a.to_bytes(&meta), b.to_bytes(&meta));
    assert_eq!(x, y);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("town.graph");
    a.write_to(&path, &meta).unwrap();
    let back = RoadGraph::load(&path).unwrap();
    assert_eq!(back, a);
}

/// Writes a 3 arc-second SRTM tile whose ground rises `grade` eastwards from `h0_m` at
/// the fixture origin's meridian.
fn write_slope_tile(dir: &Path, south_lat: i32, west_lon: i32, h0_m: f64, grade: f64) {
    let size = 1201usize;
    let m_per_deg_lon = 6_371_008.8_f64.to_radians() * TOWN_LAT0.to_radians().cos();
    let mut bytes = Vec::with_capacity(size * size * 2);
    for _row in 0..size {
        for col in 0..size {
            let lon = f64::from(west_lon) + col as f64 / (size - 1) as f64;
            let h = h0_m + grade * (lon - TOWN_LON0) * m_per_deg_lon;
            bytes.extend_from_slice(&(h.round() as i16).to_be_bytes());
        }
    }
    let name = format!("N{south_lat:02}E{west_lon:03}.hgt");
    std::fs::write(dir.join(name), bytes).unwrap();
}

#[test]
fn synthetic_srtm_tiles_give_the_expected_grades() {
    let dir = tempfile::tempdir().unwrap();
    // The town straddles 50° N: two tiles, the same slope of 4 % up to the east.
    write_slope_tile(dir.path(), 49, 10, 200.0, 0.04);
    write_slope_tile(dir.path(), 50, 10, 200.0, 0.04);
    let options = BuildOptions {
        srtm_dir: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    let (g, s) = build_from_xml(Path::new(TOWN), &options).unwrap();
    assert!(s.has_elevation);
    assert_eq!(g.shape_elevation_m.len(), g.shape_lonlat.len());
    let (n1, m) = (node_at(&g, 0.0, 300.0), node_at(&g, 1000.0, 300.0));
    let east = g
        .out_edges(n1)
        .find(|&e| g.edge_head[e as usize] == m)
        .unwrap();
    let h = g.edge_elevation_m(east).unwrap();
    assert!((h[0] - 200.0).abs() < 1.0, "{h:?}");
    assert!((h[h.len() - 1] - 240.0).abs() < 1.0, "{h:?}");
    for step in ecoroute::graph::grades::edge_grade_profile(&g, east) {
        assert!((step.grade - 0.04).abs() < 0.002, "{step:?}");
    }
    // The way back runs downhill; a north-south street is flat.
    let west = g.edge_reverse[east as usize];
    for step in ecoroute::graph::grades::edge_grade_profile(&g, west) {
        assert!((step.grade + 0.04).abs() < 0.002, "{step:?}");
    }
    let a = node_at(&g, 0.0, 0.0);
    let north = g
        .out_edges(a)
        .find(|&e| g.edge_head[e as usize] == n1)
        .unwrap();
    for step in ecoroute::graph::grades::edge_grade_profile(&g, north) {
        assert!(step.grade.abs() < 0.002, "{step:?}");
    }
    // Without tiles, no heights (grade 0 everywhere).
    let (flat, _) = build();
    assert!(flat.edge_elevation_m(east).is_none());
    // A folder without tiles is an error naming it.
    let empty = tempfile::tempdir().unwrap();
    let err = build_from_xml(
        Path::new(TOWN),
        &BuildOptions {
            srtm_dir: Some(empty.path().to_path_buf()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains(&empty.path().display().to_string()),
        "{err}"
    );
}
