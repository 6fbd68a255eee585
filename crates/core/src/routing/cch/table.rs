//! Many-to-many tables on the hierarchy, bucket-based (Knopp et al., "Computing
//! many-to-many shortest paths using highway hierarchies", 2007, on elimination-tree
//! walks): one backward walk per destination leaves `(destination, cost)` in a bucket at
//! every node it reaches; one forward walk per source scans the buckets of the nodes it
//! reaches. A cell costs a bucket scan, not a search.
//!
//! Each arc also carries a *payload* (distance and energy of the path that gives its
//! cost), summed like the cost, so a time table reports the distance and energy along
//! each time-fastest path without unpacking it.

use rayon::prelude::*;

use crate::graph::RoadGraph;
use crate::routing::search::{Endpoint, Weighting};

use super::{Cch, Metric, NONE};

/// Two quantities carried along the primary metric's best paths.
pub type Payload = [f64; 2];

fn add(a: Payload, b: Payload) -> Payload {
    [a[0] + b[0], a[1] + b[1]]
}

fn scale(a: Payload, k: f64) -> Payload {
    [a[0] * k, a[1] * k]
}

/// What each edge and turn contributes to the payload.
pub trait PayloadSource {
    fn edge(&self, edge: u32) -> Payload;
    fn turn(&self, from: u32, to: u32) -> Payload;
}

/// A metric with the payload of every arc's best path.
#[derive(Debug, Clone)]
pub struct TableMetric {
    pub metric: Metric,
    up_pay: Vec<Payload>,
    down_pay: Vec<Payload>,
}

impl TableMetric {
    pub fn bytes(&self) -> usize {
        self.metric.bytes() + self.up_pay.len() * 32
    }
}

impl Cch {
    /// [`Cch::customize`] for `weighting`, carrying `payload` along each arc's best path.
    pub fn customize_table<W: Weighting, P: PayloadSource>(
        &self,
        graph: &RoadGraph,
        weighting: &W,
        payload: &P,
    ) -> TableMetric {
        let metric = self.customize(graph, weighting);
        let arcs = self.num_arcs();
        let mut up_pay = vec![[0.0; 2]; arcs];
        let mut down_pay = vec![[0.0; 2]; arcs];
        // Original arcs: the payload of the turn whose cost the arc took.
        for a in &self.input {
            let Some(turn) = weighting.turn_cost(a.from, a.to) else {
                continue;
            };
            let cost = turn + weighting.edge_cost(a.to);
            let (slot_cost, slot_mid, slot_pay) = if a.upward {
                (
                    metric.up[a.arc as usize],
                    metric.up_mid[a.arc as usize],
                    &mut up_pay[a.arc as usize],
                )
            } else {
                (
                    metric.down[a.arc as usize],
                    metric.down_mid[a.arc as usize],
                    &mut down_pay[a.arc as usize],
                )
            };
            if slot_mid == NONE && cost == slot_cost {
                *slot_pay = add(payload.turn(a.from, a.to), payload.edge(a.to));
            }
        }
        // Shortcuts, in the order customization filled them (lower middle node first).
        for z in 0..self.num_nodes() as u32 {
            let zs = self.ups(z);
            for i in zs.clone() {
                let a = self.up_head[i];
                let a_arcs = self.ups(a);
                let mut k = a_arcs.start;
                for j in i + 1..zs.end {
                    let b = self.up_head[j];
                    while k < a_arcs.end && self.up_head[k] < b {
                        k += 1;
                    }
                    if k >= a_arcs.end || self.up_head[k] != b {
                        continue;
                    }
                    if metric.up_mid[k] == z {
                        up_pay[k] = add(down_pay[i], up_pay[j]);
                    }
                    if metric.down_mid[k] == z {
                        down_pay[k] = add(down_pay[j], up_pay[i]);
                    }
                }
            }
        }
        TableMetric {
            metric,
            up_pay,
            down_pay,
        }
    }
}

/// One cell: cost and payload along the best path, or `None` when unreachable.
pub type Cell = Option<(f64, Payload)>;

/// A walk with payloads (tables need no paths, so no parents).
struct PayWalk {
    dist: Vec<f64>,
    pay: Vec<Payload>,
    in_walk: Vec<bool>,
    nodes: Vec<u32>,
}

impl PayWalk {
    fn new(n: usize) -> Self {
        Self {
            dist: vec![f64::INFINITY; n],
            pay: vec![[0.0; 2]; n],
            in_walk: vec![false; n],
            nodes: Vec::new(),
        }
    }

    fn clear(&mut self) {
        for &v in &self.nodes {
            self.dist[v as usize] = f64::INFINITY;
            self.in_walk[v as usize] = false;
        }
        self.nodes.clear();
    }

    fn seed(&mut self, cch: &Cch, r: u32, cost: f64, pay: Payload) {
        let mut v = r;
        while v != NONE && !self.in_walk[v as usize] {
            self.in_walk[v as usize] = true;
            self.nodes.push(v);
            v = cch.parent[v as usize];
        }
        if cost < self.dist[r as usize] {
            self.dist[r as usize] = cost;
            self.pay[r as usize] = pay;
        }
    }

    fn run(&mut self, cch: &Cch, table: &TableMetric, upward: bool) {
        self.nodes.sort_unstable();
        let (costs, pays) = if upward {
            (&table.metric.up, &table.up_pay)
        } else {
            (&table.metric.down, &table.down_pay)
        };
        for idx in 0..self.nodes.len() {
            let v = self.nodes[idx] as usize;
            let d = self.dist[v];
            if d.is_infinite() {
                continue;
            }
            let p = self.pay[v];
            for a in cch.ups(v as u32) {
                let u = cch.up_head[a] as usize;
                let nd = d + costs[a];
                if nd < self.dist[u] {
                    self.dist[u] = nd;
                    self.pay[u] = add(p, pays[a]);
                }
            }
        }
    }
}

/// The backward walks of a set of destinations, kept as buckets grouped by node: what a
/// table needs besides one forward walk per source, so a matrix computed row by row (a
/// fleet job) builds it once.
#[derive(Debug)]
pub struct Buckets {
    /// The destinations these buckets are for.
    pub destinations: Vec<Vec<Endpoint>>,
    /// Entries of node `r`: `entries[first[r]..first[r + 1]]`.
    first: Vec<u32>,
    entries: Vec<(u32, f64, Payload)>,
}

impl Buckets {
    /// The backward walks of `destinations` under `weighting`, customized as `table`.
    pub fn new<W: Weighting, P: PayloadSource>(
        cch: &Cch,
        table: &TableMetric,
        graph: &RoadGraph,
        weighting: &W,
        payload: &P,
        destinations: &[Vec<Endpoint>],
    ) -> Self {
        fill_buckets(cch, table, graph, weighting, payload, destinations)
    }

    pub fn bytes(&self) -> usize {
        4 * self.first.len()
            + self.entries.len() * std::mem::size_of::<(u32, f64, Payload)>()
            + self.destinations.iter().map(Vec::len).sum::<usize>() * 16
    }
}

/// Cost and payload from every source to every destination (each a set of endpoints,
/// as snapped waypoints are), like [`crate::routing::search::one_to_many`] per source.
pub fn many_to_many<W: Weighting + Sync, P: PayloadSource + Sync>(
    cch: &Cch,
    table: &TableMetric,
    graph: &RoadGraph,
    weighting: &W,
    payload: &P,
    sources: &[Vec<Endpoint>],
    destinations: &[Vec<Endpoint>],
) -> Vec<Vec<Cell>> {
    let buckets = fill_buckets(cch, table, graph, weighting, payload, destinations);
    rows(cch, table, weighting, payload, &buckets, sources)
}

/// The rows of `sources` against the destinations of `buckets`.
pub fn rows<W: Weighting + Sync, P: PayloadSource + Sync>(
    cch: &Cch,
    table: &TableMetric,
    weighting: &W,
    payload: &P,
    buckets: &Buckets,
    sources: &[Vec<Endpoint>],
) -> Vec<Vec<Cell>> {
    let destinations = &buckets.destinations;
    // One walk per thread, not per split: a walk is sized to the graph.
    let per_thread = sources.len().div_ceil(rayon::current_num_threads()).max(1);
    sources
        .par_iter()
        .with_min_len(per_thread)
        .map_init(
            || PayWalk::new(cch.num_nodes()),
            |walk, s| {
                row(
                    cch,
                    table,
                    weighting,
                    payload,
                    walk,
                    buckets,
                    s,
                    destinations,
                )
            },
        )
        .collect()
}

fn fill_buckets<W: Weighting, P: PayloadSource>(
    cch: &Cch,
    table: &TableMetric,
    graph: &RoadGraph,
    weighting: &W,
    payload: &P,
    destinations: &[Vec<Endpoint>],
) -> Buckets {
    let mut walk = PayWalk::new(cch.num_nodes());
    let mut all: Vec<(u32, u32, f64, Payload)> = Vec::new();
    for (j, set) in destinations.iter().enumerate() {
        walk.clear();
        for t in set {
            let partial = t.fraction.max(0.0) * weighting.edge_cost(t.edge);
            let partial_pay = scale(payload.edge(t.edge), t.fraction.max(0.0));
            let tail = graph.edge_tail[t.edge as usize];
            for &e in graph.in_edges_of(tail) {
                if e == t.edge || !graph.turn_allowed(e, t.edge) {
                    continue;
                }
                if let Some(tc) = weighting.turn_cost(e, t.edge) {
                    let pay = add(payload.turn(e, t.edge), partial_pay);
                    walk.seed(cch, cch.rank(e), tc + partial, pay);
                }
            }
        }
        walk.run(cch, table, false);
        for &v in &walk.nodes {
            let d = walk.dist[v as usize];
            if d.is_finite() {
                all.push((v, j as u32, d, walk.pay[v as usize]));
            }
        }
    }
    all.sort_unstable_by_key(|&(v, j, _, _)| (v, j));
    let n = cch.num_nodes();
    let mut first = vec![0u32; n + 1];
    for &(v, _, _, _) in &all {
        first[v as usize + 1] += 1;
    }
    for i in 0..n {
        first[i + 1] += first[i];
    }
    Buckets {
        destinations: destinations.to_vec(),
        first,
        entries: all.into_iter().map(|(_, j, d, p)| (j, d, p)).collect(),
    }
}

#[allow(clippy::too_many_arguments)]
fn row<W: Weighting, P: PayloadSource>(
    cch: &Cch,
    table: &TableMetric,
    weighting: &W,
    payload: &P,
    walk: &mut PayWalk,
    buckets: &Buckets,
    sources: &[Endpoint],
    destinations: &[Vec<Endpoint>],
) -> Vec<Cell> {
    let mut cells: Vec<Cell> = vec![None; destinations.len()];
    let better = |cells: &mut Vec<Cell>, j: usize, cost: f64, pay: Payload| {
        if cells[j].is_none_or(|(c, _)| cost < c) {
            cells[j] = Some((cost, pay));
        }
    };
    walk.clear();
    for s in sources {
        let w = weighting.edge_cost(s.edge);
        let edge_pay = payload.edge(s.edge);
        let rest = (1.0 - s.fraction).max(0.0);
        walk.seed(cch, cch.rank(s.edge), rest * w, scale(edge_pay, rest));
        for (j, set) in destinations.iter().enumerate() {
            for t in set {
                if t.edge == s.edge && t.fraction >= s.fraction {
                    let along = t.fraction - s.fraction;
                    better(&mut cells, j, along * w, scale(edge_pay, along));
                }
            }
        }
    }
    walk.run(cch, table, true);
    for &v in &walk.nodes {
        let d = walk.dist[v as usize];
        if d.is_infinite() {
            continue;
        }
        let p = walk.pay[v as usize];
        let range = buckets.first[v as usize] as usize..buckets.first[v as usize + 1] as usize;
        for &(j, db, pb) in &buckets.entries[range] {
            better(&mut cells, j as usize, d + db, add(p, pb));
        }
    }
    cells
}
