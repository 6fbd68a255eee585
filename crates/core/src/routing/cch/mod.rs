//! A customizable contraction hierarchy (CCH) on the turn-expanded graph.
//!
//! The graph searched is the *edge graph* of [`crate::routing::search`]: a node per
//! directed edge ("the end of edge `e`"), an arc `e → f` per allowed turn costing
//! `turn(e, f) + w(f)`. Contracting it (and not the intersections) keeps one-ways,
//! `no_*`/`only_*` restrictions, U-turn and turn costs exact.
//!
//! Three phases, after Dibbelt, Strasser and Wagner, "Customizable Contraction
//! Hierarchies" (JEA 2016), and RoutingKit's implementation:
//! - **order** (metric-independent, at `ecoroute build`): a nested-dissection rank per edge,
//!   stored in the graph file ([`crate::graph::order`]);
//! - **topology** ([`Cch::new`], at load): contracting in that order gives the chordal
//!   supergraph; each node keeps its *upward* arcs, and its lowest upward neighbour is its
//!   parent in the elimination tree;
//! - **customization** ([`Cch::customize`], per metric): every arc gets the cost of the
//!   best path through lower nodes by a pass over lower triangles, in rank order.
//!
//! Queries ([`query`]) walk the elimination tree upwards from the source and target nodes
//! (no priority queue); tables ([`table`]) keep the backward walks in buckets.

pub mod alternatives;
pub mod query;
pub mod table;

use crate::graph::RoadGraph;
use crate::graph::order::{EdgeGraphAdjacency, nested_dissection_ranks};

use super::search::Weighting;

/// "No node / no arc / original arc".
pub const NONE: u32 = u32::MAX;

/// An allowed turn `from → to` (edge ids) and the hierarchy arc it initialises.
#[derive(Debug, Clone, Copy)]
struct InputArc {
    from: u32,
    to: u32,
    arc: u32,
    /// True when `from` ranks below `to`: the turn is the arc's upward direction.
    upward: bool,
}

/// The metric-independent part: the contracted topology in rank space.
#[derive(Debug, Clone)]
pub struct Cch {
    rank_of_edge: Vec<u32>,
    edge_of_rank: Vec<u32>,
    /// Upward arcs of rank `r`: `first_up[r]..first_up[r + 1]`, heads ascending.
    first_up: Vec<u32>,
    up_head: Vec<u32>,
    /// Elimination-tree parent (the lowest upward neighbour), [`NONE`] for a root.
    parent: Vec<u32>,
    input: Vec<InputArc>,
}

/// Arc costs of one metric: `up[a]` for travelling the arc from its lower to its upper
/// node, `down[a]` the other way; `*_mid` the node a shortcut passes ([`NONE`]: an
/// original turn).
#[derive(Debug, Clone)]
pub struct Metric {
    up: Vec<f64>,
    down: Vec<f64>,
    up_mid: Vec<u32>,
    down_mid: Vec<u32>,
}

impl Metric {
    /// Heap bytes held, for the metric cache's budget.
    pub fn bytes(&self) -> usize {
        self.up.len() * (8 + 8 + 4 + 4)
    }
}

impl Cch {
    /// Contracts `graph` in the order of its `edge_rank` (computed here when the graph
    /// carries none, for graphs assembled in memory).
    pub fn new(graph: &RoadGraph) -> Self {
        let m = graph.num_edges();
        let rank_of_edge = if graph.edge_rank.len() == m {
            graph.edge_rank.clone()
        } else {
            nested_dissection_ranks(graph)
        };
        let mut edge_of_rank = vec![0u32; m];
        for (e, &r) in rank_of_edge.iter().enumerate() {
            edge_of_rank[r as usize] = e as u32;
        }
        let adjacency = EdgeGraphAdjacency::new(graph);
        let (first_up, up_head, parent) = contract(&adjacency, &rank_of_edge, &edge_of_rank);
        let mut cch = Self {
            rank_of_edge,
            edge_of_rank,
            first_up,
            up_head,
            parent,
            input: Vec::new(),
        };
        cch.input = cch.input_arcs(graph);
        cch
    }

    fn input_arcs(&self, graph: &RoadGraph) -> Vec<InputArc> {
        let mut input = Vec::new();
        for e in 0..graph.num_edges() as u32 {
            let head = graph.edge_head[e as usize];
            for f in graph.out_edges(head) {
                if f == e || !graph.turn_allowed(e, f) {
                    continue;
                }
                let (re, rf) = (self.rank(e), self.rank(f));
                let (lo, hi) = if re < rf { (re, rf) } else { (rf, re) };
                if let Some(arc) = self.arc(lo, hi) {
                    input.push(InputArc {
                        from: e,
                        to: f,
                        arc,
                        upward: re < rf,
                    });
                }
            }
        }
        input
    }

    pub fn num_nodes(&self) -> usize {
        self.rank_of_edge.len()
    }

    pub fn num_arcs(&self) -> usize {
        self.up_head.len()
    }

    /// Heap bytes of the topology.
    pub fn bytes(&self) -> usize {
        4 * (self.rank_of_edge.len()
            + self.edge_of_rank.len()
            + self.first_up.len()
            + self.up_head.len()
            + self.parent.len())
            + self.input.len() * std::mem::size_of::<InputArc>()
    }

    /// Depth of the elimination tree (longest root path), a bound on a query's work.
    pub fn elimination_tree_height(&self) -> usize {
        let n = self.num_nodes();
        let mut depth = vec![0usize; n];
        let mut max = 0;
        for r in (0..n).rev() {
            let p = self.parent[r];
            if p != NONE {
                depth[r] = depth[p as usize] + 1;
                max = max.max(depth[r]);
            }
        }
        max + 1
    }

    fn rank(&self, edge: u32) -> u32 {
        self.rank_of_edge[edge as usize]
    }

    fn ups(&self, r: u32) -> std::ops::Range<usize> {
        self.first_up[r as usize] as usize..self.first_up[r as usize + 1] as usize
    }

    /// The arc between ranks `lo < hi`, if the hierarchy has one.
    fn arc(&self, lo: u32, hi: u32) -> Option<u32> {
        let range = self.ups(lo);
        let start = range.start;
        self.up_head[range]
            .binary_search(&hi)
            .ok()
            .map(|i| (start + i) as u32)
    }

    /// Customizes the hierarchy for `weighting`: original turns first, then every lower
    /// triangle `{z, a, b}` (z below both) in increasing `z`, so the two arcs at `z` are
    /// final when they are used (the basic customization of Dibbelt et al.).
    pub fn customize<W: Weighting>(&self, graph: &RoadGraph, weighting: &W) -> Metric {
        let arcs = self.num_arcs();
        let mut up = vec![f64::INFINITY; arcs];
        let mut down = vec![f64::INFINITY; arcs];
        let up_mid = vec![NONE; arcs];
        let down_mid = vec![NONE; arcs];
        for a in &self.input {
            let Some(turn) = weighting.turn_cost(a.from, a.to) else {
                continue;
            };
            debug_assert!(graph.turn_allowed(a.from, a.to));
            let cost = turn + weighting.edge_cost(a.to);
            let slot = if a.upward {
                &mut up[a.arc as usize]
            } else {
                &mut down[a.arc as usize]
            };
            if cost < *slot {
                *slot = cost;
            }
        }
        let mut metric = Metric {
            up,
            down,
            up_mid,
            down_mid,
        };
        self.relax_triangles(&mut metric);
        metric
    }

    fn relax_triangles(&self, m: &mut Metric) {
        for z in 0..self.num_nodes() as u32 {
            let zs = self.ups(z);
            for i in zs.clone() {
                let a = self.up_head[i];
                let (za_up, za_down) = (m.up[i], m.down[i]);
                if za_up.is_infinite() && za_down.is_infinite() {
                    continue;
                }
                // Every later upward neighbour b of z is an upward neighbour of a
                // (chordality): walk a's arcs alongside.
                let a_arcs = self.ups(a);
                let mut k = a_arcs.start;
                for j in i + 1..zs.end {
                    let b = self.up_head[j];
                    while k < a_arcs.end && self.up_head[k] < b {
                        k += 1;
                    }
                    if k >= a_arcs.end || self.up_head[k] != b {
                        continue; // cannot happen in a chordal graph; stay safe
                    }
                    // a → z → b and b → z → a.
                    let via_up = za_down + m.up[j];
                    if via_up < m.up[k] {
                        m.up[k] = via_up;
                        m.up_mid[k] = z;
                    }
                    let via_down = m.down[j] + za_up;
                    if via_down < m.down[k] {
                        m.down[k] = via_down;
                        m.down_mid[k] = z;
                    }
                }
            }
        }
    }
}

/// Contracts the undirected edge graph in rank order: the upward neighbours of each node
/// become a clique, added (as RoutingKit does) by merging them into the lowest one's.
fn contract(
    adjacency: &EdgeGraphAdjacency,
    rank_of_edge: &[u32],
    edge_of_rank: &[u32],
) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let n = rank_of_edge.len();
    let mut up: Vec<Vec<u32>> = (0..n)
        .map(|r| {
            let e = edge_of_rank[r];
            adjacency
                .of(e)
                .iter()
                .map(|&f| rank_of_edge[f as usize])
                .filter(|&s| s as usize > r)
                .collect()
        })
        .collect();
    let mut parent = vec![NONE; n];
    for r in 0..n {
        let mut list = std::mem::take(&mut up[r]);
        list.sort_unstable();
        list.dedup();
        if let Some((&p, rest)) = list.split_first() {
            parent[r] = p;
            up[p as usize].extend_from_slice(rest);
        }
        up[r] = list;
    }
    let mut first_up = Vec::with_capacity(n + 1);
    first_up.push(0u32);
    let mut up_head = Vec::new();
    for list in up {
        up_head.extend(list);
        first_up.push(up_head.len() as u32);
    }
    (first_up, up_head, parent)
}

#[cfg(test)]
mod tests;
