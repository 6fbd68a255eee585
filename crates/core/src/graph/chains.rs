//! Roads through the graph: which edge continues which at a node, and the chains of edges
//! that make one road from end to end.
//!
//! A graph node cuts a road wherever another road meets it, so a bend often spans two or
//! more edges and a roundabout is a ring of short ones. Curves are found on whole chains
//! (`build`), and a turn between an edge and its continuation is not an intersection
//! corner (routing): the chain's curves already hold that bend.
//!
//! The continuation of edge `e` into its head node ([`continuation`]), in order:
//! - the edge leaving on the same OSM way (not back on `e`'s own segment);
//! - on a roundabout, the next roundabout edge;
//! - at a node where exactly two road segments meet, the other one.
//!
//! Otherwise the road ends there (a junction where the way stops). Ferries are never part
//! of a road. The rule is symmetric: when `f` continues `e`, `e`'s twin continues `f`'s.

use super::{NO_EDGE, RoadClass, RoadGraph, edge_flags};

fn is_ferry(g: &RoadGraph, e: u32) -> bool {
    g.edge_class[e as usize] == RoadClass::Ferry
}

/// The undirected segment of an edge: the lower of its id and its twin's.
fn segment(g: &RoadGraph, e: u32) -> u32 {
    let rev = g.edge_reverse[e as usize];
    if rev == NO_EDGE { e } else { e.min(rev) }
}

/// The edges arriving at `node`, or none when the graph was assembled without its
/// in-edge arrays (hand-made test and bench graphs).
fn in_edges_or_none(g: &RoadGraph, node: u32) -> &[u32] {
    if g.first_in.len() == g.num_nodes() + 1 {
        g.in_edges_of(node)
    } else {
        &[]
    }
}

/// The edge continuing the road of `e` beyond its head, or [`NO_EDGE`] (module docs).
pub fn continuation(g: &RoadGraph, e: u32) -> u32 {
    continuation_with(g, e, |n| in_edges_or_none(g, n))
}

fn continuation_with<'a>(g: &'a RoadGraph, e: u32, incoming: impl Fn(u32) -> &'a [u32]) -> u32 {
    let i = e as usize;
    if is_ferry(g, e) {
        return NO_EDGE;
    }
    let head = g.edge_head[i];
    let own = segment(g, e);
    let candidates = || {
        g.out_edges(head).filter(move |&f| {
            segment(g, f) != own
                && !is_ferry(g, f)
                && g.edge_tail[f as usize] != g.edge_head[f as usize]
        })
    };
    let way = g.edge_way_id[i];
    let mut same_way = candidates().filter(|&f| g.edge_way_id[f as usize] == way);
    if let (Some(f), None) = (same_way.next(), same_way.next()) {
        return f;
    }
    if g.has_flag(e, edge_flags::ROUNDABOUT) {
        let mut ring = candidates().filter(|&f| g.has_flag(f, edge_flags::ROUNDABOUT));
        if let (Some(f), None) = (ring.next(), ring.next()) {
            return f;
        }
    }
    // Exactly two segments at the node: ours and one other.
    let mut others: Vec<u32> = g
        .out_edges(head)
        .chain(incoming(head).iter().copied())
        .filter(|&f| !is_ferry(g, f))
        .map(|f| segment(g, f))
        .filter(|&s| s != own)
        .collect();
    others.sort_unstable();
    others.dedup();
    if others.len() == 1 {
        let mut out = candidates();
        if let (Some(f), None) = (out.next(), out.next()) {
            return f;
        }
    }
    NO_EDGE
}

/// [`continuation`] of every edge.
pub fn continuations(g: &RoadGraph) -> Vec<u32> {
    if g.first_in.len() == g.num_nodes() + 1 {
        return (0..g.num_edges() as u32)
            .map(|e| continuation(g, e))
            .collect();
    }
    let mut incoming: Vec<Vec<u32>> = vec![Vec::new(); g.num_nodes()];
    for (e, &head) in g.edge_head.iter().enumerate() {
        incoming[head as usize].push(e as u32);
    }
    (0..g.num_edges() as u32)
        .map(|e| continuation_with(g, e, |n| incoming[n as usize].as_slice()))
        .collect()
}

/// A road from end to end: its edges in travel order, and whether it closes on itself.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Chain {
    pub edges: Vec<u32>,
    pub closed: bool,
}

/// The chains covering every non-ferry road segment once (a two-way road in one of its
/// two directions; its twin edges form the same road backwards). Deterministic: chains
/// are started from the lowest unvisited edge id, walked back to where the road begins.
pub fn chains(g: &RoadGraph, next: &[u32]) -> Vec<Chain> {
    let n = g.num_edges();
    // `f` continues a single road only when no other edge claims it too (the rule never
    // lets two, but a way drawn through a node twice could).
    let mut claims = vec![0u32; n];
    for &f in next {
        if f != NO_EDGE {
            claims[f as usize] += 1;
        }
    }
    let mut prev = vec![NO_EDGE; n];
    for (e, &f) in next.iter().enumerate() {
        if f != NO_EDGE && claims[f as usize] == 1 {
            prev[f as usize] = e as u32;
        }
    }
    let mut seen = vec![false; n];
    let mark = |seen: &mut Vec<bool>, e: u32| {
        seen[e as usize] = true;
        let rev = g.edge_reverse[e as usize];
        if rev != NO_EDGE {
            seen[rev as usize] = true;
        }
    };
    let mut out = Vec::new();
    for e0 in 0..n as u32 {
        if seen[e0 as usize] || is_ferry(g, e0) {
            continue;
        }
        // Back to where the road begins (or once round a loop).
        let mut start = e0;
        let mut steps = 0;
        while prev[start as usize] != NO_EDGE && prev[start as usize] != e0 && steps < n {
            let p = prev[start as usize];
            if seen[p as usize] {
                break;
            }
            start = p;
            steps += 1;
        }
        let mut edges = vec![start];
        mark(&mut seen, start);
        let mut closed = false;
        let mut e = start;
        loop {
            let f = next[e as usize];
            if f == NO_EDGE || prev[f as usize] != e {
                break;
            }
            if f == start {
                closed = true;
                break;
            }
            if seen[f as usize] {
                break;
            }
            edges.push(f);
            mark(&mut seen, f);
            e = f;
        }
        out.push(Chain { edges, closed });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::routing::testgraph::{TestRoad, build, edge, xy};

    #[test]
    fn a_road_through_degree_two_nodes_is_one_chain_and_junctions_end_it() {
        // 0 - 1 - 2 - 3 in a row, and 4 hanging off 2.
        let nodes = [
            xy(0.0, 0.0),
            xy(100.0, 0.0),
            xy(200.0, 0.0),
            xy(300.0, 0.0),
            xy(200.0, 100.0),
        ];
        let roads = [
            TestRoad::new(0, 1, 50.0),
            TestRoad::new(1, 2, 50.0),
            TestRoad::new(2, 3, 50.0),
            TestRoad::new(2, 4, 50.0),
        ];
        let g = build(&nodes, &roads);
        let next = continuations(&g);
        let (e01, e12) = (edge(&g, 0, 1), edge(&g, 1, 2));
        assert_eq!(next[e01 as usize], e12, "through a degree-two node");
        // At node 2 three segments meet and each test road is its own way: the road ends.
        assert_eq!(next[e12 as usize], NO_EDGE);
        // Symmetric: the twin of 1→2 continues into the twin of 0→1.
        assert_eq!(next[edge(&g, 2, 1) as usize], edge(&g, 1, 0));
        let chains = chains(&g, &next);
        let covered: usize = chains.iter().map(|c| c.edges.len()).sum();
        assert_eq!(covered, 4, "{chains:?}");
        assert!(chains.iter().any(|c| c.edges.len() == 2));
        assert!(chains.iter().all(|c| !c.closed));
    }
}
