//! Edge-based shortest paths on the road graph.
//!
//! The search runs on the *edge graph*: its nodes are "the end of directed edge `e`", an
//! arc goes from the end of `e` to the end of `f` when `f` leaves `e`'s head and the turn
//! `e → f` is allowed, and it costs `turn(e, f) + w(f)`. Searching on edges (not
//! intersections) is what makes turn restrictions, U-turn penalties and turn costs exact.
//! A route starts and ends part-way along an edge: a virtual source reaches the end of its
//! snapped edge at `(1 − fraction)·w`, and the virtual target is reached from the end of
//! any edge that may turn into the target edge, at `turn + fraction·w`.
//!
//! Bidirectional Dijkstra with the classic stopping rule (stop once the two queues' minima
//! sum to at least the best meeting found), which is exact for non-negative weights.
//! [`alternative_candidates`] keeps both searches going to `(1 + ε)/2` of the optimum and
//! returns the via-edge alternatives of the literature (Abraham et al., "Alternative
//! routes in road networks", the approach OSRM, Valhalla and GraphHopper take): limited
//! sharing, bounded stretch, and local optimality checked by the T-test.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

use crate::graph::{NO_EDGE, RoadGraph};

/// Cost of moving along the edge graph. Costs must be finite and non-negative.
pub trait Weighting {
    /// Cost of driving the whole edge.
    fn edge_cost(&self, edge: u32) -> f64;
    /// Cost of the turn from `from` into `to` (which leaves `from`'s head), or `None`
    /// when the turn is forbidden. Restrictions are checked by the search; this adds the
    /// weighting's own turn cost (U-turn penalty, corner energy ...).
    fn turn_cost(&self, from: u32, to: u32) -> Option<f64>;
}

/// A reference to a weighting weighs the same (so `&dyn Weighting` can be passed on).
impl<W: Weighting + ?Sized> Weighting for &W {
    fn edge_cost(&self, edge: u32) -> f64 {
        (**self).edge_cost(edge)
    }
    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        (**self).turn_cost(from, to)
    }
}

/// A point part-way along a directed edge: `fraction` 0 at its tail, 1 at its head.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Endpoint {
    pub edge: u32,
    pub fraction: f64,
}

/// A path on the edge graph: drive `edges[0]` from `start_fraction`, every edge between
/// whole, and `edges[last]` up to `end_fraction`. A single-edge path drives that edge from
/// `start_fraction` to `end_fraction`.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgePath {
    pub edges: Vec<u32>,
    pub start_fraction: f64,
    pub end_fraction: f64,
    /// Total cost under the weighting that found it.
    pub cost: f64,
}

impl EdgePath {
    /// The fraction of each edge that is driven, in path order.
    pub fn driven_fractions(&self) -> impl Iterator<Item = (u32, f64, f64)> + '_ {
        let last = self.edges.len().saturating_sub(1);
        self.edges.iter().enumerate().map(move |(i, &e)| {
            let from = if i == 0 { self.start_fraction } else { 0.0 };
            let to = if i == last { self.end_fraction } else { 1.0 };
            (e, from, to)
        })
    }

    /// Driven length in metres.
    pub fn length_m(&self, graph: &RoadGraph) -> f64 {
        self.driven_fractions()
            .map(|(e, from, to)| f64::from(graph.edge_length_m[e as usize]) * (to - from))
            .sum()
    }

    /// Cost of this path under another weighting (turn costs included).
    pub fn cost_under<W: Weighting>(&self, weighting: &W) -> f64 {
        let mut total = 0.0;
        for (i, (e, from, to)) in self.driven_fractions().enumerate() {
            total += weighting.edge_cost(e) * (to - from);
            if i > 0 {
                total += weighting.turn_cost(self.edges[i - 1], e).unwrap_or(0.0);
            }
        }
        total
    }
}

/// Marks a backward label whose successor is the virtual target through edge `e`.
const TARGET_BIT: u32 = 1 << 31;

/// Orders floats for the heap: non-negative finite f64 bit patterns sort as the values.
fn key(cost: f64) -> u64 {
    cost.max(0.0).to_bits()
}

/// One direction's labels. `stamp` makes clearing O(touched) between queries.
#[derive(Debug, Clone, Default)]
struct Side {
    dist: Vec<f64>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    settled_stamp: Vec<u32>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    settled: Vec<u32>,
    generation: u32,
}

impl Side {
    fn new(num_edges: usize) -> Self {
        Self {
            dist: vec![f64::INFINITY; num_edges],
            parent: vec![NO_EDGE; num_edges],
            stamp: vec![0; num_edges],
            settled_stamp: vec![0; num_edges],
            heap: BinaryHeap::new(),
            settled: Vec::new(),
            generation: 0,
        }
    }

    fn reset(&mut self) {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.settled_stamp.fill(0);
            self.generation = 1;
        }
        self.heap.clear();
        self.settled.clear();
    }

    fn dist(&self, e: u32) -> f64 {
        if self.stamp[e as usize] == self.generation {
            self.dist[e as usize]
        } else {
            f64::INFINITY
        }
    }

    fn is_settled(&self, e: u32) -> bool {
        self.settled_stamp[e as usize] == self.generation
    }

    /// Lowers the label of `e` to `cost` if that improves it.
    fn relax(&mut self, e: u32, cost: f64, parent: u32) -> bool {
        let i = e as usize;
        if self.stamp[i] != self.generation || cost < self.dist[i] {
            self.stamp[i] = self.generation;
            self.dist[i] = cost;
            self.parent[i] = parent;
            self.heap.push(Reverse((key(cost), e)));
            true
        } else {
            false
        }
    }

    /// Pops the next unsettled edge with its label.
    fn pop(&mut self) -> Option<(u32, f64)> {
        while let Some(Reverse((_, e))) = self.heap.pop() {
            if self.is_settled(e) {
                continue;
            }
            self.settled_stamp[e as usize] = self.generation;
            self.settled.push(e);
            return Some((e, self.dist[e as usize]));
        }
        None
    }

    fn top(&mut self) -> f64 {
        while let Some(Reverse((_, e))) = self.heap.peek().copied() {
            if self.is_settled(e) {
                self.heap.pop();
            } else {
                return self.dist[e as usize];
            }
        }
        f64::INFINITY
    }
}

/// Reusable memory for searches on one graph (a few arrays of `num_edges`).
#[derive(Debug, Clone, Default)]
pub struct SearchSpace {
    forward: Side,
    backward: Side,
    /// A third side for local one-to-one checks (the T-test).
    local: Side,
}

impl SearchSpace {
    pub fn new(num_edges: usize) -> Self {
        Self {
            forward: Side::new(num_edges),
            backward: Side::new(num_edges),
            local: Side::new(num_edges),
        }
    }

    pub fn num_edges(&self) -> usize {
        self.forward.dist.len()
    }
}

/// Where the two searches met: the best complete path is `source … meeting` forward and
/// `meeting … target` backward, or a direct single-edge path.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Meeting {
    None,
    At(u32),
    /// Source and target on the same edge, target ahead of the source.
    SameEdge {
        edge: u32,
        from: f64,
        to: f64,
    },
}

struct Bidirectional {
    best: f64,
    meeting: Meeting,
}

fn turn<W: Weighting>(graph: &RoadGraph, weighting: &W, from: u32, to: u32) -> Option<f64> {
    if !graph.turn_allowed(from, to) {
        return None;
    }
    weighting.turn_cost(from, to)
}

/// Runs the bidirectional search. Each side keeps going until its queue minimum exceeds
/// `half_radius_factor · best` *and* the classic stop rule holds; `half_radius_factor = 0`
/// gives the plain shortest-path query.
fn run_bidirectional<W: Weighting>(
    graph: &RoadGraph,
    weighting: &W,
    space: &mut SearchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
    half_radius_factor: f64,
) -> Bidirectional {
    let SearchSpace {
        forward, backward, ..
    } = space;
    forward.reset();
    backward.reset();
    let mut best = f64::INFINITY;
    let mut meeting = Meeting::None;

    for s in sources {
        let w = weighting.edge_cost(s.edge);
        forward.relax(s.edge, (1.0 - s.fraction).max(0.0) * w, NO_EDGE);
        for t in targets {
            if t.edge == s.edge && t.fraction >= s.fraction {
                let cost = (t.fraction - s.fraction) * w;
                if cost < best {
                    best = cost;
                    meeting = Meeting::SameEdge {
                        edge: s.edge,
                        from: s.fraction,
                        to: t.fraction,
                    };
                }
            }
        }
    }
    for t in targets {
        let partial = t.fraction.max(0.0) * weighting.edge_cost(t.edge);
        let tail = graph.edge_tail[t.edge as usize];
        for &e in graph.in_edges_of(tail) {
            if let Some(tc) = turn(graph, weighting, e, t.edge) {
                backward.relax(e, tc + partial, t.edge | TARGET_BIT);
            }
        }
    }
    // Initial labels may already meet (a source edge that turns straight into a target).
    for s in sources {
        let total = forward.dist(s.edge) + backward.dist(s.edge);
        if total < best {
            best = total;
            meeting = Meeting::At(s.edge);
        }
    }

    loop {
        let top_f = forward.top();
        let top_b = backward.top();
        if top_f.is_infinite() && top_b.is_infinite() {
            break;
        }
        let classic_done = top_f + top_b >= best;
        let radius = half_radius_factor * best;
        let forward_done = top_f.is_infinite() || (classic_done && top_f > radius);
        let backward_done = top_b.is_infinite() || (classic_done && top_b > radius);
        if forward_done && backward_done {
            break;
        }
        // Advance the side with the smaller minimum among those still running.
        let go_forward = !forward_done && (backward_done || top_f <= top_b);
        if go_forward {
            let Some((e, d)) = forward.pop() else { break };
            let head = graph.edge_head[e as usize];
            for f in graph.out_edges(head) {
                let Some(tc) = turn(graph, weighting, e, f) else {
                    continue;
                };
                let nd = d + tc + weighting.edge_cost(f);
                if forward.relax(f, nd, e) {
                    let total = nd + backward.dist(f);
                    if total < best {
                        best = total;
                        meeting = Meeting::At(f);
                    }
                }
            }
        } else {
            let Some((f, d)) = backward.pop() else { break };
            let tail = graph.edge_tail[f as usize];
            let wf = weighting.edge_cost(f);
            for &e in graph.in_edges_of(tail) {
                let Some(tc) = turn(graph, weighting, e, f) else {
                    continue;
                };
                let nd = d + tc + wf;
                if backward.relax(e, nd, f) {
                    let total = nd + forward.dist(e);
                    if total < best {
                        best = total;
                        meeting = Meeting::At(e);
                    }
                }
            }
        }
    }
    Bidirectional { best, meeting }
}

/// Forward chain from a source edge to `e` (inclusive), in travel order.
fn forward_chain(side: &Side, e: u32) -> Vec<u32> {
    let mut chain = vec![e];
    let mut cur = e;
    while side.parent[cur as usize] != NO_EDGE {
        cur = side.parent[cur as usize];
        chain.push(cur);
        if chain.len() > side.dist.len() {
            break; // defensive: parents always form a tree, never a cycle
        }
    }
    chain.reverse();
    chain
}

/// Backward chain after `e` (exclusive) up to and including the target edge.
fn backward_chain(side: &Side, e: u32) -> Vec<u32> {
    let mut chain = Vec::new();
    let mut cur = e;
    loop {
        let next = side.parent[cur as usize];
        if next == NO_EDGE {
            break;
        }
        if next & TARGET_BIT != 0 {
            chain.push(next & !TARGET_BIT);
            break;
        }
        chain.push(next);
        cur = next;
        if chain.len() > side.dist.len() {
            break;
        }
    }
    chain
}

fn start_fraction_of(sources: &[Endpoint], edge: u32) -> f64 {
    sources
        .iter()
        .find(|s| s.edge == edge)
        .map_or(0.0, |s| s.fraction)
}

fn end_fraction_of(targets: &[Endpoint], edge: u32) -> f64 {
    targets
        .iter()
        .find(|t| t.edge == edge)
        .map_or(1.0, |t| t.fraction)
}

fn path_through(
    space: &SearchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
    via: u32,
    cost: f64,
) -> EdgePath {
    let mut edges = forward_chain(&space.forward, via);
    edges.extend(backward_chain(&space.backward, via));
    let start_fraction = start_fraction_of(sources, edges[0]);
    let end_fraction = end_fraction_of(targets, edges[edges.len() - 1]);
    EdgePath {
        edges,
        start_fraction,
        end_fraction,
        cost,
    }
}

/// The least-cost path from any source endpoint to any target endpoint, or `None` when
/// no target is reachable.
pub fn shortest_path<W: Weighting>(
    graph: &RoadGraph,
    weighting: &W,
    space: &mut SearchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
) -> Option<EdgePath> {
    let result = run_bidirectional(graph, weighting, space, sources, targets, 0.0);
    match result.meeting {
        Meeting::None => None,
        Meeting::SameEdge { edge, from, to } => Some(EdgePath {
            edges: vec![edge],
            start_fraction: from,
            end_fraction: to,
            cost: result.best,
        }),
        Meeting::At(via) => Some(path_through(space, sources, targets, via, result.best)),
    }
}

/// What makes an alternative acceptable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlternativeCriteria {
    /// Most of its length an alternative may share with any better route (0.75).
    pub max_sharing: f64,
    /// Most its cost may exceed the best's, as a factor (1.4).
    pub max_stretch: f64,
    /// Local optimality: every subpath of cost up to `t_fraction · best` around the via
    /// must be a shortest path (0.25).
    pub t_fraction: f64,
    /// How many via candidates to examine at most, so a query's work stays bounded.
    pub max_candidates_examined: usize,
}

impl Default for AlternativeCriteria {
    fn default() -> Self {
        Self {
            max_sharing: 0.75,
            max_stretch: 1.4,
            t_fraction: 0.25,
            max_candidates_examined: 64,
        }
    }
}

/// Length in metres of `path` that lies on edges of `other`.
fn shared_length_m(graph: &RoadGraph, path: &EdgePath, other: &HashSet<u32>) -> f64 {
    path.driven_fractions()
        .filter(|(e, _, _)| other.contains(e))
        .map(|(e, from, to)| f64::from(graph.edge_length_m[e as usize]) * (to - from))
        .sum()
}

/// One-to-one cost from the end of `from` to the end of `to` on the edge graph, giving up
/// beyond `bound`. Used by the T-test.
fn local_distance<W: Weighting>(
    graph: &RoadGraph,
    weighting: &W,
    side: &mut Side,
    from: u32,
    to: u32,
    bound: f64,
) -> f64 {
    side.reset();
    side.relax(from, 0.0, NO_EDGE);
    while let Some((e, d)) = side.pop() {
        if e == to {
            return d;
        }
        if d > bound {
            break;
        }
        let head = graph.edge_head[e as usize];
        for f in graph.out_edges(head) {
            if let Some(tc) = turn(graph, weighting, e, f) {
                side.relax(f, d + tc + weighting.edge_cost(f), e);
            }
        }
    }
    f64::INFINITY
}

/// Per-edge cumulative cost along a path: `cum[i]` is the cost from the path's start to
/// the end of `edges[i]` (the last one: to the path's end).
fn cumulative_costs<W: Weighting>(weighting: &W, path: &EdgePath) -> Vec<f64> {
    let mut cum = Vec::with_capacity(path.edges.len());
    let mut total = 0.0;
    for (i, (e, from, to)) in path.driven_fractions().enumerate() {
        if i > 0 {
            total += weighting.turn_cost(path.edges[i - 1], e).unwrap_or(0.0);
        }
        total += weighting.edge_cost(e) * (to - from);
        cum.push(total);
    }
    cum
}

/// The T-test: the subpath of cost about `t` centred on edge `via_index` must be a
/// shortest path between its ends.
fn locally_optimal<W: Weighting>(
    graph: &RoadGraph,
    weighting: &W,
    side: &mut Side,
    path: &EdgePath,
    via_index: usize,
    t: f64,
) -> bool {
    let cum = cumulative_costs(weighting, path);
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
    let shortest = local_distance(
        graph,
        weighting,
        side,
        path.edges[x],
        path.edges[y],
        along + tolerance,
    );
    shortest + tolerance >= along
}

/// The best path and up to `max_alternatives` via-edge alternatives meeting `criteria`,
/// best first. Empty when no target is reachable.
pub fn alternative_candidates<W: Weighting>(
    graph: &RoadGraph,
    weighting: &W,
    space: &mut SearchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
    max_alternatives: usize,
    criteria: &AlternativeCriteria,
) -> Vec<EdgePath> {
    let half_radius = criteria.max_stretch / 2.0;
    let result = run_bidirectional(graph, weighting, space, sources, targets, half_radius);
    let best_path = match result.meeting {
        Meeting::None => return Vec::new(),
        Meeting::SameEdge { edge, from, to } => {
            return vec![EdgePath {
                edges: vec![edge],
                start_fraction: from,
                end_fraction: to,
                cost: result.best,
            }];
        }
        Meeting::At(via) => path_through(space, sources, targets, via, result.best),
    };
    let best = result.best;
    let mut accepted = vec![best_path];
    if max_alternatives == 0 {
        return accepted;
    }

    // Via edges settled by both searches within the stretch bound, cheapest first.
    let mut vias: Vec<(f64, u32)> = space
        .forward
        .settled
        .iter()
        .filter(|&&e| space.backward.is_settled(e))
        .map(|&e| (space.forward.dist(e) + space.backward.dist(e), e))
        .filter(|&(c, _)| c <= criteria.max_stretch * best && c.is_finite())
        .collect();
    vias.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));

    // Edge sets of the accepted routes, for the sharing test.
    let mut route_edges: Vec<HashSet<u32>> = vec![accepted[0].edges.iter().copied().collect()];
    let mut examined = 0usize;
    let mut last_rejected: HashSet<u32> = HashSet::new();
    let mut seen_on_path: HashSet<u32> = HashSet::new();

    for (cost, via) in vias {
        if accepted.len() > max_alternatives || examined >= criteria.max_candidates_examined {
            break;
        }
        // A via on an accepted route or on a just-rejected path gives that same path.
        if route_edges.iter().any(|set| set.contains(&via)) || last_rejected.contains(&via) {
            continue;
        }
        examined += 1;
        let path = path_through(space, sources, targets, via, cost);
        // No loops: an edge twice means a detour through the via and back.
        seen_on_path.clear();
        if !path.edges.iter().all(|&e| seen_on_path.insert(e)) {
            continue;
        }
        let length = path.length_m(graph).max(1e-9);
        let too_similar = route_edges
            .iter()
            .any(|set| shared_length_m(graph, &path, set) / length > criteria.max_sharing);
        if too_similar {
            last_rejected = path.edges.iter().copied().collect();
            continue;
        }
        let Some(via_index) = path.edges.iter().position(|&e| e == via) else {
            continue;
        };
        if !locally_optimal(
            graph,
            weighting,
            &mut space.local,
            &path,
            via_index,
            criteria.t_fraction * best,
        ) {
            continue;
        }
        route_edges.push(path.edges.iter().copied().collect());
        accepted.push(path);
    }
    accepted
}

/// One-to-many on the edge graph: for each target set, the least-cost path from any
/// source endpoint to any endpoint of the set (`None` where unreachable). A plain forward
/// Dijkstra that stops once every reachable target's best is below the queue's minimum.
pub fn one_to_many<W: Weighting>(
    graph: &RoadGraph,
    weighting: &W,
    space: &mut SearchSpace,
    sources: &[Endpoint],
    targets: &[Vec<Endpoint>],
) -> Vec<Option<EdgePath>> {
    let side = &mut space.forward;
    side.reset();
    // best[t] = (cost, edge arrived on before the target edge or NO_EDGE, target endpoint).
    let mut best: Vec<(f64, u32, Endpoint, f64)> = targets
        .iter()
        .map(|_| {
            (
                f64::INFINITY,
                NO_EDGE,
                Endpoint {
                    edge: NO_EDGE,
                    fraction: 0.0,
                },
                0.0,
            )
        })
        .collect();
    // Which targets begin at each node: the node is the tail of their edge.
    let mut by_tail: std::collections::HashMap<u32, Vec<(usize, Endpoint)>> =
        std::collections::HashMap::new();
    for (ti, set) in targets.iter().enumerate() {
        for &t in set {
            by_tail
                .entry(graph.edge_tail[t.edge as usize])
                .or_default()
                .push((ti, t));
        }
    }
    for s in sources {
        let w = weighting.edge_cost(s.edge);
        side.relax(s.edge, (1.0 - s.fraction).max(0.0) * w, NO_EDGE);
        for (ti, set) in targets.iter().enumerate() {
            for t in set {
                if t.edge == s.edge && t.fraction >= s.fraction {
                    let cost = (t.fraction - s.fraction) * w;
                    if cost < best[ti].0 {
                        best[ti] = (cost, NO_EDGE, *t, s.fraction);
                    }
                }
            }
        }
    }
    while let Some((e, d)) = side.pop() {
        let worst = best.iter().map(|b| b.0).fold(0.0f64, f64::max);
        if d >= worst {
            break;
        }
        let head = graph.edge_head[e as usize];
        if let Some(list) = by_tail.get(&head) {
            for &(ti, t) in list {
                if let Some(tc) = turn(graph, weighting, e, t.edge) {
                    let cost = d + tc + t.fraction * weighting.edge_cost(t.edge);
                    if cost < best[ti].0 {
                        best[ti] = (cost, e, t, 0.0);
                    }
                }
            }
        }
        for f in graph.out_edges(head) {
            let Some(tc) = turn(graph, weighting, e, f) else {
                continue;
            };
            side.relax(f, d + tc + weighting.edge_cost(f), e);
        }
    }
    best.into_iter()
        .map(|(cost, pred, t, same_from)| {
            if !cost.is_finite() {
                return None;
            }
            if pred == NO_EDGE {
                return Some(EdgePath {
                    edges: vec![t.edge],
                    start_fraction: same_from,
                    end_fraction: t.fraction,
                    cost,
                });
            }
            let mut edges = forward_chain(side, pred);
            edges.push(t.edge);
            Some(EdgePath {
                start_fraction: start_fraction_of(sources, edges[0]),
                edges,
                end_fraction: t.fraction,
                cost,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{RestrictionKind, TurnRestriction};
    use crate::routing::testgraph::{TestRoad, build, edge, xy};

    /// Length in metres with a fixed U-turn penalty.
    struct LengthWeights<'a> {
        graph: &'a RoadGraph,
        uturn_m: f64,
    }

    impl Weighting for LengthWeights<'_> {
        fn edge_cost(&self, e: u32) -> f64 {
            f64::from(self.graph.edge_length_m[e as usize])
        }
        fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
            Some(if self.graph.edge_reverse[from as usize] == to {
                self.uturn_m
            } else {
                0.0
            })
        }
    }

    /// An n×n grid of 100 m blocks; node id = row * n + col.
    fn grid(n: u32) -> RoadGraph {
        let mut nodes = Vec::new();
        for r in 0..n {
            for c in 0..n {
                nodes.push(xy(f64::from(c) * 100.0, f64::from(r) * 100.0));
            }
        }
        let mut roads = Vec::new();
        for r in 0..n {
            for c in 0..n {
                let id = r * n + c;
                if c + 1 < n {
                    roads.push(TestRoad::new(id, id + 1, 50.0));
                }
                if r + 1 < n {
                    roads.push(TestRoad::new(id, id + n, 50.0));
                }
            }
        }
        build(&nodes, &roads)
    }

    /// Plain unidirectional edge-based Dijkstra, the reference.
    fn reference<W: Weighting>(
        g: &RoadGraph,
        w: &W,
        sources: &[Endpoint],
        targets: &[Endpoint],
    ) -> f64 {
        let mut side = Side::new(g.num_edges());
        side.reset();
        let mut best = f64::INFINITY;
        for s in sources {
            side.relax(s.edge, (1.0 - s.fraction) * w.edge_cost(s.edge), NO_EDGE);
            for t in targets {
                if t.edge == s.edge && t.fraction >= s.fraction {
                    best = best.min((t.fraction - s.fraction) * w.edge_cost(s.edge));
                }
            }
        }
        while let Some((e, d)) = side.pop() {
            for f in g.out_edges(g.edge_head[e as usize]) {
                let Some(tc) = turn(g, w, e, f) else { continue };
                for t in targets.iter().filter(|t| t.edge == f) {
                    best = best.min(d + tc + t.fraction * w.edge_cost(f));
                }
                side.relax(f, d + tc + w.edge_cost(f), e);
            }
        }
        best
    }

    #[test]
    fn bidirectional_matches_reference_on_grid() {
        let g = grid(6);
        let w = LengthWeights {
            graph: &g,
            uturn_m: 50.0,
        };
        let mut space = SearchSpace::new(g.num_edges());
        let mut checked = 0;
        for s in (0..g.num_edges() as u32).step_by(7) {
            for t in (0..g.num_edges() as u32).step_by(5) {
                let sources = [Endpoint {
                    edge: s,
                    fraction: 0.3,
                }];
                let targets = [Endpoint {
                    edge: t,
                    fraction: 0.6,
                }];
                let want = reference(&g, &w, &sources, &targets);
                let got = shortest_path(&g, &w, &mut space, &sources, &targets)
                    .map_or(f64::INFINITY, |p| p.cost);
                assert!((want - got).abs() < 1e-6, "{s}->{t}: {want} vs {got}");
                let path = shortest_path(&g, &w, &mut space, &sources, &targets).unwrap();
                assert!((path.cost_under(&w) - got).abs() < 1e-6);
                assert_eq!(path.edges[0], s);
                assert_eq!(*path.edges.last().unwrap(), t);
                checked += 1;
            }
        }
        assert!(checked > 50);
    }

    #[test]
    fn same_edge_behind_needs_a_loop() {
        let g = grid(3);
        let w = LengthWeights {
            graph: &g,
            uturn_m: 1000.0,
        };
        let mut space = SearchSpace::new(g.num_edges());
        let e = edge(&g, 0, 1);
        let ahead = shortest_path(
            &g,
            &w,
            &mut space,
            &[Endpoint {
                edge: e,
                fraction: 0.2,
            }],
            &[Endpoint {
                edge: e,
                fraction: 0.7,
            }],
        )
        .unwrap();
        assert_eq!(ahead.edges, vec![e]);
        assert!((ahead.cost - 50.0).abs() < 1.0);
        let behind = shortest_path(
            &g,
            &w,
            &mut space,
            &[Endpoint {
                edge: e,
                fraction: 0.7,
            }],
            &[Endpoint {
                edge: e,
                fraction: 0.2,
            }],
        )
        .unwrap();
        // Around the block (the U-turn costs more): 30 + 100 + 100 + 100 + 20 metres.
        assert!((behind.cost - 350.0).abs() < 2.0, "{}", behind.cost);
        assert_eq!(behind.edges.len(), 5);
    }

    #[test]
    fn one_way_and_turn_restriction_are_respected() {
        // A square 0-1-2-3 with a diagonal-free layout; 0->1 one-way.
        let nodes = [
            xy(0.0, 0.0),
            xy(100.0, 0.0),
            xy(100.0, 100.0),
            xy(0.0, 100.0),
        ];
        let roads = [
            TestRoad::new(0, 1, 50.0).oneway(),
            TestRoad::new(1, 2, 50.0),
            TestRoad::new(2, 3, 50.0),
            TestRoad::new(3, 0, 50.0),
        ];
        let mut g = build(&nodes, &roads);
        let w = LengthWeights {
            graph: &g,
            uturn_m: 10_000.0,
        };
        let mut space = SearchSpace::new(g.num_edges());
        let e12 = edge(&g, 1, 2);
        let e30 = edge(&g, 3, 0);
        // From the middle of 1->2 back to the middle of 3->0: must go on around, 1->0
        // does not exist.
        let src = [Endpoint {
            edge: edge(&g, 2, 1),
            fraction: 0.5,
        }];
        let dst = [Endpoint {
            edge: e30,
            fraction: 0.5,
        }];
        let p = shortest_path(&g, &w, &mut space, &src, &dst).unwrap();
        assert!(!p.edges.contains(&NO_EDGE));
        let via_12 = shortest_path(
            &g,
            &w,
            &mut space,
            &[Endpoint {
                edge: e12,
                fraction: 0.5,
            }],
            &dst,
        )
        .unwrap();
        assert_eq!(via_12.edges, vec![e12, edge(&g, 2, 3), e30]);
        // Forbid 1->2 then 2->3. Going back is no way out either: at 1 the one-way 0->1
        // leaves nothing but turning back again, so the target is unreachable.
        g.restrictions.push(TurnRestriction {
            from_edge: e12,
            via_node: 2,
            to_edge: edge(&g, 2, 3),
            kind: RestrictionKind::No,
        });
        let w = LengthWeights {
            graph: &g,
            uturn_m: 10_000.0,
        };
        let restricted = shortest_path(
            &g,
            &w,
            &mut space,
            &[Endpoint {
                edge: e12,
                fraction: 0.5,
            }],
            &dst,
        );
        assert!(restricted.is_none(), "{restricted:?}");
        // Starting on 2->1 instead: U-turn at 1 onto 1->2, and 1->2->3 is still forbidden.
        let from_21 = shortest_path(&g, &w, &mut space, &src, &dst);
        assert!(from_21.is_none(), "{from_21:?}");
        // Starting on 3->2: turn back at 2 (U-turn) onto 2->3, then 3->0.
        let from_32 = shortest_path(
            &g,
            &w,
            &mut space,
            &[Endpoint {
                edge: edge(&g, 3, 2),
                fraction: 0.5,
            }],
            &dst,
        )
        .unwrap();
        assert_eq!(from_32.edges, vec![edge(&g, 3, 2), edge(&g, 2, 3), e30]);
        assert!(
            from_32.cost > 10_000.0,
            "needs the U-turn: {}",
            from_32.cost
        );
    }

    #[test]
    fn alternatives_share_little_and_stretch_little() {
        let g = grid(7);
        let w = LengthWeights {
            graph: &g,
            uturn_m: 500.0,
        };
        let mut space = SearchSpace::new(g.num_edges());
        let src = [Endpoint {
            edge: edge(&g, 0, 1),
            fraction: 0.5,
        }];
        let dst = [Endpoint {
            edge: edge(&g, 47, 48),
            fraction: 0.5,
        }];
        let criteria = AlternativeCriteria::default();
        let paths = alternative_candidates(&g, &w, &mut space, &src, &dst, 3, &criteria);
        assert!(
            paths.len() >= 2,
            "a grid has many equal paths: {}",
            paths.len()
        );
        let best = paths[0].cost;
        for (i, p) in paths.iter().enumerate() {
            assert!(p.cost <= 1.4 * best + 1e-6);
            let len = p.length_m(&g);
            for q in &paths[..i] {
                let set: HashSet<u32> = q.edges.iter().copied().collect();
                assert!(shared_length_m(&g, p, &set) / len <= 0.75 + 1e-9);
            }
        }
    }

    #[test]
    fn unreachable_gives_none() {
        let nodes = [xy(0.0, 0.0), xy(100.0, 0.0), xy(500.0, 0.0), xy(600.0, 0.0)];
        let roads = [TestRoad::new(0, 1, 50.0), TestRoad::new(2, 3, 50.0)];
        let g = build(&nodes, &roads);
        let w = LengthWeights {
            graph: &g,
            uturn_m: 10.0,
        };
        let mut space = SearchSpace::new(g.num_edges());
        let p = shortest_path(
            &g,
            &w,
            &mut space,
            &[Endpoint {
                edge: edge(&g, 0, 1),
                fraction: 0.5,
            }],
            &[Endpoint {
                edge: edge(&g, 2, 3),
                fraction: 0.5,
            }],
        );
        assert!(p.is_none());
    }

    #[test]
    fn one_to_many_matches_the_bidirectional_search() {
        let g = grid(5);
        let w = LengthWeights {
            graph: &g,
            uturn_m: 50.0,
        };
        let mut space = SearchSpace::new(g.num_edges());
        let sources = [Endpoint {
            edge: edge(&g, 6, 7),
            fraction: 0.4,
        }];
        let targets: Vec<Vec<Endpoint>> = (0..g.num_edges() as u32)
            .step_by(3)
            .map(|e| {
                vec![Endpoint {
                    edge: e,
                    fraction: 0.5,
                }]
            })
            .collect();
        let many = one_to_many(&g, &w, &mut space, &sources, &targets);
        for (set, got) in targets.iter().zip(many) {
            let want = shortest_path(&g, &w, &mut space, &sources, set).unwrap();
            let got = got.unwrap();
            assert!((want.cost - got.cost).abs() < 1e-6, "{want:?} {got:?}");
            assert!((got.cost_under(&w) - got.cost).abs() < 1e-6);
            assert_eq!(got.edges[0], sources[0].edge);
        }
    }
}
