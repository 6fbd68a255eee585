//! Via-node alternatives on the hierarchy (the CHV approach of Abraham et al.,
//! "Alternative routes in road networks", 2013): every node both elimination-tree walks
//! reached is a via candidate `source ⇝ v ⇝ target`; candidates are examined cheapest
//! first under the acceptance rules of [`AlternativeCriteria`] (bounded stretch, limited
//! sharing, no loops, and local optimality by the T-test, itself a hierarchy query).

use std::collections::HashSet;

use crate::graph::RoadGraph;
use crate::routing::search::{AlternativeCriteria, EdgePath, Endpoint, Weighting};

use super::query::{CchSpace, Meeting, path_of, path_through, run};
use super::{Cch, Metric};

/// The best path and up to `max_alternatives` alternatives, best first (empty when no
/// target is reachable), like [`crate::routing::search::alternative_candidates`].
#[allow(clippy::too_many_arguments)]
pub fn alternative_candidates<W: Weighting>(
    cch: &Cch,
    metric: &Metric,
    graph: &RoadGraph,
    weighting: &W,
    space: &mut CchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
    max_alternatives: usize,
    criteria: &AlternativeCriteria,
) -> Vec<EdgePath> {
    let found = run(
        cch,
        metric,
        graph,
        weighting,
        space,
        sources,
        targets,
        criteria.max_stretch,
    );
    let Some(best_path) = path_of(cch, metric, graph, space, sources, targets, &found) else {
        return Vec::new();
    };
    if max_alternatives == 0 || !matches!(found.meeting, Meeting::At(_)) {
        return vec![best_path];
    }
    let best = found.best;
    let mut vias: Vec<(f64, u32)> = space
        .forward
        .nodes
        .iter()
        .filter(|&&v| space.backward.contains(v))
        .map(|&v| (space.forward.dist(v) + space.backward.dist(v), v))
        .filter(|&(c, _)| c.is_finite() && c <= criteria.max_stretch * best)
        .collect();
    vias.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));

    let mut accepted = vec![best_path];
    let mut route_edges: Vec<HashSet<u32>> = vec![accepted[0].edges.iter().copied().collect()];
    let mut seen: HashSet<u32> = HashSet::new();
    // Edges of paths rejected as too similar: a via on one mostly gives that path again
    // (the reference search's heuristic, kept for all rejected paths).
    let mut rejected: HashSet<u32> = HashSet::new();
    let mut examined = 0usize;
    for (cost, v) in vias {
        if accepted.len() > max_alternatives || examined >= criteria.max_candidates_examined {
            break;
        }
        let via_edge = cch.edge_of_rank[v as usize];
        if rejected.contains(&via_edge) || route_edges.iter().any(|set| set.contains(&via_edge)) {
            continue;
        }
        examined += 1;
        let path = path_through(cch, metric, graph, space, sources, targets, v, cost);
        seen.clear();
        if !path.edges.iter().all(|&e| seen.insert(e)) {
            continue; // a loop through the via and back
        }
        let length = path.length_m(graph).max(1e-9);
        let too_similar = route_edges
            .iter()
            .any(|set| shared_length_m(graph, &path, set) / length > criteria.max_sharing);
        if too_similar {
            rejected.extend(path.edges.iter().copied());
            continue;
        }
        let Some(via_index) = path.edges.iter().position(|&e| e == via_edge) else {
            continue;
        };
        let t = criteria.t_fraction * best;
        if !locally_optimal(cch, metric, graph, weighting, space, &path, via_index, t) {
            continue;
        }
        route_edges.push(path.edges.iter().copied().collect());
        accepted.push(path);
    }
    accepted
}

fn shared_length_m(graph: &RoadGraph, path: &EdgePath, other: &HashSet<u32>) -> f64 {
    path.driven_fractions()
        .filter(|(e, _, _)| other.contains(e))
        .map(|(e, from, to)| f64::from(graph.edge_length_m[e as usize]) * (to - from))
        .sum()
}

/// The T-test: the subpath of cost about `t` centred on `edges[via_index]` must be a
/// shortest path between the ends of its first and last edges.
#[allow(clippy::too_many_arguments)]
fn locally_optimal<W: Weighting>(
    cch: &Cch,
    metric: &Metric,
    graph: &RoadGraph,
    weighting: &W,
    space: &mut CchSpace,
    path: &EdgePath,
    via_index: usize,
    t: f64,
) -> bool {
    let mut cum = Vec::with_capacity(path.edges.len());
    let mut total = 0.0;
    for (i, (e, from, to)) in path.driven_fractions().enumerate() {
        if i > 0 {
            total += weighting.turn_cost(path.edges[i - 1], e).unwrap_or(0.0);
        }
        total += weighting.edge_cost(e) * (to - from);
        cum.push(total);
    }
    let at_via = cum[via_index];
    let mut x = via_index;
    while x > 0 && at_via - cum[x] < t / 2.0 {
        x -= 1;
    }
    let mut y = via_index;
    while y + 1 < path.edges.len() - 1 && cum[y] - at_via < t / 2.0 {
        y += 1;
    }
    if y <= x {
        return true;
    }
    let along = cum[y] - cum[x];
    let tolerance = 1e-6 * along.abs().max(1e-9) + 1e-9;
    // From the end of edges[x] to the end of edges[y]: a source at fraction 1 of x and
    // a target at fraction 1 of y.
    let local = space.local(cch);
    let from = [Endpoint {
        edge: path.edges[x],
        fraction: 1.0,
    }];
    let to = [Endpoint {
        edge: path.edges[y],
        fraction: 1.0,
    }];
    let shortest = run(cch, metric, graph, weighting, local, &from, &to, 1.0).best;
    shortest + tolerance >= along
}
