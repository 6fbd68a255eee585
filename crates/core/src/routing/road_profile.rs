//! The road along a route as a profile over distance: the speed limit and the height of
//! the ground at every shape point, to read the synthesized speed profile against (a map
//! page draws the limit under the speed and the terrain under the energy).

use crate::geometry::geodesy::haversine_m;
use crate::graph::RoadGraph;

use super::search::EdgePath;
use super::types::RoadPoint;
use super::weights::edge_speed_mps;

/// One point per shape vertex driven, plus the points where a leg starts or ends
/// part-way along an edge. `s_m` counts along the route as the speed profile does (by
/// each edge's stored length); heights at cut points are interpolated between shape
/// points, and `None` throughout on a graph without elevation. Each point's limit holds
/// up to the next point.
pub fn road_profile(graph: &RoadGraph, legs: &[EdgePath]) -> Vec<RoadPoint> {
    let mut out: Vec<RoadPoint> = Vec::new();
    let mut route_m = 0.0;
    for path in legs {
        for (e, from, to) in path.driven_fractions() {
            let edge_len = f64::from(graph.edge_length_m[e as usize]);
            let (from_m, to_m) = (from * edge_len, to * edge_len);
            if to_m <= from_m {
                continue;
            }
            let limit = edge_speed_mps(graph, e);
            let vertices = vertex_heights(graph, e, edge_len);
            let inner = vertices
                .iter()
                .copied()
                .filter(|&(o, _)| o > from_m && o < to_m);
            let points = std::iter::once((from_m, height_at(&vertices, from_m)))
                .chain(inner)
                .chain(std::iter::once((to_m, height_at(&vertices, to_m))));
            for (offset_m, elevation_m) in points {
                let point = RoadPoint {
                    s_m: route_m + offset_m - from_m,
                    elevation_m,
                    speed_limit_mps: limit,
                };
                match out.last_mut() {
                    // The same place twice (one edge's head, the next one's tail): the
                    // later road's limit holds from there on.
                    Some(last) if (point.s_m - last.s_m).abs() < 1e-6 => *last = point,
                    _ => out.push(point),
                }
            }
            route_m += to_m - from_m;
        }
    }
    out
}

/// Offset of each shape point along `edge` (scaled to the stored length) and its height.
fn vertex_heights(graph: &RoadGraph, edge: u32, edge_len_m: f64) -> Vec<(f64, Option<f64>)> {
    let shape = graph.edge_shape(edge);
    let heights = graph
        .edge_elevation_m(edge)
        .filter(|h| h.len() == shape.len());
    let mut offsets = Vec::with_capacity(shape.len());
    let mut walked = 0.0;
    for (k, &p) in shape.iter().enumerate() {
        if k > 0 {
            walked += haversine_m(shape[k - 1], p);
        }
        offsets.push(walked);
    }
    let scale = if walked > 0.0 {
        edge_len_m / walked
    } else {
        0.0
    };
    offsets
        .into_iter()
        .enumerate()
        .map(|(k, o)| (o * scale, heights.map(|h| f64::from(h[k]))))
        .collect()
}

/// Height at `offset_m`, linear between the vertices around it.
fn height_at(vertices: &[(f64, Option<f64>)], offset_m: f64) -> Option<f64> {
    let k = vertices.partition_point(|&(o, _)| o < offset_m);
    let before = k.checked_sub(1).and_then(|j| vertices.get(j));
    match (before, vertices.get(k)) {
        (Some(&(oa, Some(ha))), Some(&(ob, Some(hb)))) if ob > oa => {
            Some(ha + (hb - ha) * (offset_m - oa) / (ob - oa))
        }
        (_, Some(&(_, h))) | (Some(&(_, h)), None) => h,
        (None, None) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::geodesy::LocalProjection;
    use crate::graph::snap::tests::graph_from;

    #[test]
    fn heights_and_limits_follow_the_route_with_cut_ends() {
        let proj = LocalProjection::new([7.42, 43.73]);
        let at = |x: f64| proj.to_lonlat([x, 0.0]);
        // 0 → 1 → 2 eastward, 100 m each, the first with a vertex at 50 m.
        let mut g = graph_from(
            &[at(0.0), at(100.0), at(200.0)],
            &[(0, 1, vec![at(50.0)], true), (1, 2, vec![], true)],
        );
        // Heights rise 0.1 m per metre east; the second road is faster.
        g.shape_elevation_m = g
            .shape_lonlat
            .iter()
            .map(|&p| (0.1 * proj.to_local(p)[0]) as f32)
            .collect();
        let find = |t: u32, h: u32| {
            (0..g.num_edges() as u32)
                .find(|&e| g.edge_tail[e as usize] == t && g.edge_head[e as usize] == h)
                .unwrap_or(0)
        };
        let (first, second) = (find(0, 1), find(1, 2));
        g.edge_speed_kmh[second as usize] = 72.0;
        let path = EdgePath {
            edges: vec![first, second],
            start_fraction: 0.25,
            end_fraction: 0.5,
            cost: 0.0,
        };
        let profile = road_profile(&g, &[path]);
        let s: Vec<f64> = profile.iter().map(|p| p.s_m).collect();
        let len0 = f64::from(g.edge_length_m[first as usize]);
        let len1 = f64::from(g.edge_length_m[second as usize]);
        let expected = [0.0, 0.25 * len0, 0.75 * len0, 0.75 * len0 + 0.5 * len1];
        assert_eq!(s.len(), expected.len(), "{s:?}");
        for (got, want) in s.iter().zip(expected) {
            assert!((got - want).abs() < 0.01, "{s:?}");
        }
        let h: Vec<f64> = profile.iter().filter_map(|p| p.elevation_m).collect();
        for (got, want) in h.iter().zip([2.5, 5.0, 10.0, 15.0]) {
            assert!((got - want).abs() < 0.05, "{h:?}");
        }
        // The first road's limit until the node, the second's from there on.
        assert!((profile[1].speed_limit_mps - edge_speed_mps(&g, first)).abs() < 1e-9);
        assert!((profile[2].speed_limit_mps - 20.0).abs() < 1e-9);
        // Without elevation: the same points, no heights.
        g.shape_elevation_m.clear();
        let flat = road_profile(
            &g,
            &[EdgePath {
                edges: vec![first],
                start_fraction: 0.0,
                end_fraction: 1.0,
                cost: 0.0,
            }],
        );
        assert_eq!(flat.len(), 3);
        assert!(flat.iter().all(|p| p.elevation_m.is_none()));
    }
}
