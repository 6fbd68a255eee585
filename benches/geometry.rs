//! Geometry throughput: snapping queries on a city-sized graph against a brute-force scan
//! of the same segments, and curve detection on winding roads against a plain length
//! pass over the same shapes (the floor any per-vertex work pays).
//!
//! `cargo bench --bench geometry`. The last group runs curve detection over every car way
//! of `../shared/osm/malta.osm.pbf` (skipped when the extract is absent). The graph is synthetic (a 150 × 150 grid of ~100 m
//! blocks near Valletta, each block edge drawn with 4 vertices: 45 000 two-way roads,
//! 180 000 indexed segments, about the size of Malta's road graph).

// A bench or test that cannot set itself up should stop there, loudly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ecoroute::geometry::curves::{CurveParams, detect_curves};
use ecoroute::geometry::geodesy::{LocalProjection, polyline_length_m};
use ecoroute::graph::snap::SnapIndex;
use ecoroute::graph::{NO_EDGE, RoadClass, RoadGraph, StopControl};

const ORIGIN: [f64; 2] = [14.4, 35.85];
const GRID: usize = 150;
const BLOCK_M: f64 = 100.0;

/// Deterministic xorshift in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A grid graph: nodes every BLOCK_M, two-way edges to the east and north neighbours,
/// each drawn with three wobbly interior vertices.
fn grid_graph() -> RoadGraph {
    let proj = LocalProjection::new(ORIGIN);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let id = |x: usize, y: usize| (y * GRID + x) as u32;
    let mut nodes = Vec::with_capacity(GRID * GRID);
    for y in 0..GRID {
        for x in 0..GRID {
            nodes.push(proj.to_lonlat([x as f64 * BLOCK_M, y as f64 * BLOCK_M]));
        }
    }
    // Directed edges (tail, head, shape), both directions of each road.
    let mut directed: Vec<(u32, u32, Vec<[f64; 2]>, u32)> = Vec::new();
    let mut road = 0u32;
    for y in 0..GRID {
        for x in 0..GRID {
            for (dx, dy) in [(1usize, 0usize), (0, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= GRID || ny >= GRID {
                    continue;
                }
                let mut shape = vec![nodes[id(x, y) as usize]];
                for k in 1..4 {
                    let t = f64::from(k) / 4.0;
                    let wobble = 3.0 * (rng.next() - 0.5);
                    let (px, py) = (
                        (x as f64 + t * dx as f64) * BLOCK_M + wobble * dy as f64,
                        (y as f64 + t * dy as f64) * BLOCK_M + wobble * dx as f64,
                    );
                    shape.push(proj.to_lonlat([px, py]));
                }
                shape.push(nodes[id(nx, ny) as usize]);
                let mut back = shape.clone();
                back.reverse();
                directed.push((id(x, y), id(nx, ny), shape, road));
                directed.push((id(nx, ny), id(x, y), back, road));
                road += 1;
            }
        }
    }
    directed.sort_by_key(|d| (d.0, d.1));
    let mut g = RoadGraph {
        node_osm_id: (0..nodes.len() as i64).collect(),
        node_lonlat: nodes,
        ..RoadGraph::default()
    };
    g.first_out = vec![0; g.node_lonlat.len() + 1];
    g.edge_shape_start.push(0);
    g.edge_curve_start.push(0);
    let mut by_road: Vec<[u32; 2]> = vec![[NO_EDGE; 2]; road as usize];
    for (e, (tail, head, shape, r)) in directed.iter().enumerate() {
        g.first_out[*tail as usize + 1] += 1;
        g.edge_tail.push(*tail);
        g.edge_head.push(*head);
        let length_m = polyline_length_m(shape) as f32;
        g.edge_length_m.push(length_m);
        g.edge_speed_kmh.push(50.0);
        g.edge_duration_s.push(length_m / (50.0 / 3.6));
        g.edge_class.push(RoadClass::Residential);
        g.edge_flags.push(0);
        g.edge_way_id.push(i64::from(*r));
        g.edge_end_control.push(StopControl::None);
        g.shape_lonlat.extend(shape.iter().copied());
        g.edge_shape_start.push(g.shape_lonlat.len() as u32);
        g.edge_curve_start.push(0);
        let slot = &mut by_road[*r as usize];
        if slot[0] == NO_EDGE {
            slot[0] = e as u32;
        } else {
            slot[1] = e as u32;
        }
    }
    for n in 0..g.node_lonlat.len() {
        g.first_out[n + 1] += g.first_out[n];
    }
    g.edge_reverse = vec![NO_EDGE; directed.len()];
    for [a, b] in by_road {
        g.edge_reverse[a as usize] = b;
        g.edge_reverse[b as usize] = a;
    }
    g
}

fn query_points(count: usize) -> Vec<[f64; 2]> {
    let proj = LocalProjection::new(ORIGIN);
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let extent = (GRID - 1) as f64 * BLOCK_M;
    (0..count)
        .map(|_| proj.to_lonlat([extent * rng.next(), extent * rng.next()]))
        .collect()
}

/// The nearest segment by scanning them all: the baseline the index is measured against.
fn brute_force(graph: &RoadGraph, lat: f64, lon: f64) -> f64 {
    let proj = LocalProjection::new([lon, lat]);
    let mut best = f64::INFINITY;
    for w in graph.shape_lonlat.windows(2) {
        let (a, b) = (proj.to_local(w[0]), proj.to_local(w[1]));
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (-(a[0] * dx + a[1] * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((a[0] + t * dx).hypot(a[1] + t * dy));
    }
    best
}

fn snapping(c: &mut Criterion) {
    let graph = grid_graph();
    let index = SnapIndex::new(&graph);
    let queries = query_points(1000);
    let mut group = c.benchmark_group("snap");
    group.throughput(Throughput::Elements(queries.len() as u64));
    group.bench_function("index_build", |b| {
        b.iter(|| black_box(SnapIndex::new(black_box(&graph))))
    });
    group.bench_function("rtree_1000_queries", |b| {
        b.iter(|| {
            for q in &queries {
                let _ = black_box(index.snap(&graph, (*q).into(), 500.0));
            }
        })
    });
    group.bench_function("rtree_nearest5_1000_queries", |b| {
        b.iter(|| {
            for q in &queries {
                let _ = black_box(index.nearest(&graph, (*q).into(), 500.0, 5));
            }
        })
    });
    // The scan is ~10^5 times slower per query: measure it on 10 queries only.
    group.throughput(Throughput::Elements(10));
    group.sample_size(10);
    group.bench_function("brute_force_10_queries", |b| {
        b.iter(|| {
            for q in &queries[..10] {
                black_box(brute_force(&graph, q[1], q[0]));
            }
        })
    });
    group.finish();
}

/// Winding roads: 2 km each, alternating arcs of random radius (15–600 m) and angle
/// (15–120°) with short straights, vertices every 5–15 m with ±0.5 m of noise.
fn winding_roads(count: usize) -> Vec<Vec<[f64; 2]>> {
    let proj = LocalProjection::new(ORIGIN);
    let mut rng = Rng(0x0dd_ba11_cafe_f00d);
    (0..count)
        .map(|_| {
            let spacing = 5.0 + 10.0 * rng.next();
            let (mut x, mut y, mut h) = (0.0f64, 0.0f64, 0.0f64);
            let mut out = vec![proj.to_lonlat([x, y])];
            let mut s = 0.0;
            let mut sign = 1.0;
            while s < 2000.0 {
                let radius = 15.0 * 40f64.powf(rng.next());
                let angle = (15.0 + 105.0 * rng.next()).to_radians();
                let straight = 20.0 + 80.0 * rng.next();
                let arc = radius * angle;
                let mut walked = 0.0;
                while walked < straight + arc {
                    let d = spacing.min(straight + arc - walked);
                    if walked >= straight {
                        h += sign * d / radius;
                    }
                    x += d * h.cos();
                    y += d * h.sin();
                    walked += d;
                    let (jx, jy) = (rng.next() - 0.5, rng.next() - 0.5);
                    out.push(proj.to_lonlat([x + jx, y + jy]));
                }
                s += straight + arc;
                sign = -sign;
            }
            out
        })
        .collect()
}

fn curves(c: &mut Criterion) {
    let roads = winding_roads(50);
    let points: usize = roads.iter().map(Vec::len).sum();
    let params = CurveParams::default();
    let mut group = c.benchmark_group("curves");
    // Throughput in shape points; each road is about 2 km.
    group.throughput(Throughput::Elements(points as u64));
    group.bench_function("detect_curves_100km", |b| {
        b.iter(|| {
            for r in &roads {
                black_box(detect_curves(black_box(r), &params));
            }
        })
    });
    group.bench_function("length_pass_baseline_100km", |b| {
        b.iter(|| {
            for r in &roads {
                black_box(polyline_length_m(black_box(r)));
            }
        })
    });
    group.finish();
}

/// The car roads of the Malta extract (one shape per OSM way, in drawing order), when
/// the shared extracts are there.
fn malta_ways() -> Option<Vec<Vec<[f64; 2]>>> {
    use osmpbf::{Element, ElementReader};
    use std::collections::HashMap;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/malta.osm.pbf");
    let reader = ElementReader::from_path(path).ok()?;
    let car = [
        "motorway",
        "motorway_link",
        "trunk",
        "trunk_link",
        "primary",
        "primary_link",
        "secondary",
        "secondary_link",
        "tertiary",
        "tertiary_link",
        "unclassified",
        "residential",
        "living_street",
        "service",
    ];
    let mut nodes: HashMap<i64, [f64; 2]> = HashMap::new();
    let mut ways: Vec<Vec<i64>> = Vec::new();
    reader
        .for_each(|element| match element {
            Element::DenseNode(n) => {
                nodes.insert(n.id(), [n.lon(), n.lat()]);
            }
            Element::Node(n) => {
                nodes.insert(n.id(), [n.lon(), n.lat()]);
            }
            Element::Way(w) => {
                if w.tags().any(|(k, v)| k == "highway" && car.contains(&v)) {
                    ways.push(w.refs().collect());
                }
            }
            Element::Relation(_) => {}
        })
        .ok()?;
    Some(
        ways.iter()
            .map(|refs| refs.iter().filter_map(|r| nodes.get(r).copied()).collect())
            .collect(),
    )
}

fn malta_curves(c: &mut Criterion) {
    let Some(ways) = malta_ways() else {
        eprintln!("malta.osm.pbf not found: skipping the real-road curve benchmark");
        return;
    };
    let params = CurveParams::default();
    let km: f64 = ways.iter().map(|w| polyline_length_m(w)).sum::<f64>() / 1000.0;
    let found: usize = ways.iter().map(|w| detect_curves(w, &params).len()).sum();
    eprintln!(
        "malta: {} car ways, {km:.0} km, {found} curves in one direction",
        ways.len()
    );
    let mut group = c.benchmark_group("curves_malta");
    group.sample_size(10);
    group.throughput(Throughput::Elements(
        ways.iter().map(Vec::len).sum::<usize>() as u64,
    ));
    group.bench_function("detect_curves_all_car_ways", |b| {
        b.iter(|| {
            for w in &ways {
                black_box(detect_curves(black_box(w), &params));
            }
        })
    });
    group.bench_function("length_pass_baseline", |b| {
        b.iter(|| {
            for w in &ways {
                black_box(polyline_length_m(black_box(w)));
            }
        })
    });
    group.finish();
}

/// Heights and grades for every shape point of the grid graph from a synthetic 3
/// arc-second tile (rolling hills), against a bare bilinear lookup of the same points.
fn elevation(c: &mut Criterion) {
    use ecoroute::elevation::{ElevationParams, SrtmTile, SrtmTiles};
    use ecoroute::ingest::heights::graph_shape_elevation;
    let graph = grid_graph();
    let n = 1201usize;
    let samples: Vec<i16> = (0..n * n)
        .map(|i| {
            let (r, c) = ((i / n) as f64, (i % n) as f64);
            (100.0 + 40.0 * (r / 37.0).sin() * (c / 53.0).cos()) as i16
        })
        .collect();
    let tiles = SrtmTiles::from_tiles([SrtmTile::from_samples(35, 14, n, &samples)]);
    let mut group = c.benchmark_group("elevation");
    group.sample_size(10);
    group.throughput(Throughput::Elements(graph.shape_lonlat.len() as u64));
    group.bench_function("graph_shape_elevation_grid", |b| {
        b.iter(|| {
            black_box(graph_shape_elevation(
                black_box(&graph),
                &tiles,
                &ElevationParams::default(),
            ))
        })
    });
    group.bench_function("bilinear_lookup_baseline", |b| {
        b.iter(|| {
            for p in &graph.shape_lonlat {
                black_box(tiles.height_m((*p).into()));
            }
        })
    });
    group.finish();
}

criterion_group!(benches, snapping, curves, malta_curves, elevation);
criterion_main!(benches);
