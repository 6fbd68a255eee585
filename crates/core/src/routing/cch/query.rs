//! Point-to-point queries on a customized hierarchy: elimination-tree walks from the
//! snapped endpoints, the meeting node, and path unpacking back to directed edges.
//!
//! Endpoints mean what they mean in [`crate::routing::search`]: a source reaches the end
//! of its edge at `(1 − fraction)·w`; a target is reached from the end of any edge that
//! may turn into it, at `turn + fraction·w`, so the results are the reference search's.

use crate::graph::RoadGraph;
use crate::routing::search::{EdgePath, Endpoint, Weighting};

use super::{Cch, Metric, NONE};

/// One direction's labels over the nodes its elimination-tree walk visits.
#[derive(Debug, Clone, Default)]
pub(crate) struct Walk {
    dist: Vec<f64>,
    /// The node below on the best upward path and the arc to it ([`NONE`]: a start).
    parent: Vec<u32>,
    parent_arc: Vec<u32>,
    /// For a start node: which endpoint it starts from (index into the endpoint list).
    start: Vec<u32>,
    in_walk: Vec<bool>,
    /// Visited nodes, ascending rank after [`Walk::collect`].
    pub(crate) nodes: Vec<u32>,
}

impl Walk {
    fn new(n: usize) -> Self {
        Self {
            dist: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
            parent_arc: vec![NONE; n],
            start: vec![NONE; n],
            in_walk: vec![false; n],
            nodes: Vec::new(),
        }
    }

    fn clear(&mut self) {
        for &v in &self.nodes {
            let v = v as usize;
            self.dist[v] = f64::INFINITY;
            self.parent[v] = NONE;
            self.parent_arc[v] = NONE;
            self.start[v] = NONE;
            self.in_walk[v] = false;
        }
        self.nodes.clear();
    }

    /// Labels start node `r` with `cost` from endpoint `index`, keeping the cheaper.
    fn seed(&mut self, cch: &Cch, r: u32, cost: f64, index: u32) {
        let mut v = r;
        while v != NONE && !self.in_walk[v as usize] {
            self.in_walk[v as usize] = true;
            self.nodes.push(v);
            v = cch.parent[v as usize];
        }
        let i = r as usize;
        if cost < self.dist[i] {
            self.dist[i] = cost;
            self.parent[i] = NONE;
            self.parent_arc[i] = NONE;
            self.start[i] = index;
        }
    }

    /// Relaxes the upward arcs of node `v` (`upward`: the forward walk, using the
    /// arcs' upward costs; else the backward walk).
    fn relax_from(&mut self, cch: &Cch, costs: &[f64], v: u32) {
        let d = self.dist[v as usize];
        for a in cch.ups(v) {
            let u = cch.up_head[a] as usize;
            let nd = d + costs[a];
            if nd < self.dist[u] {
                self.dist[u] = nd;
                self.parent[u] = v;
                self.parent_arc[u] = a as u32;
                self.start[u] = NONE;
            }
        }
    }

    pub(crate) fn dist(&self, r: u32) -> f64 {
        self.dist[r as usize]
    }

    pub(crate) fn contains(&self, r: u32) -> bool {
        self.in_walk[r as usize]
    }
}

/// Reusable memory for queries on one hierarchy.
#[derive(Debug, Clone, Default)]
pub struct CchSpace {
    pub(crate) forward: Walk,
    pub(crate) backward: Walk,
    /// A second pair for local checks (the T-test of alternatives).
    pub(crate) local: Option<Box<CchSpace>>,
    /// Scratch for unpacking.
    stack: Vec<(u32, u32, bool)>,
}

impl CchSpace {
    pub fn new(cch: &Cch) -> Self {
        Self {
            forward: Walk::new(cch.num_nodes()),
            backward: Walk::new(cch.num_nodes()),
            local: None,
            stack: Vec::new(),
        }
    }

    pub fn num_nodes(&self) -> usize {
        self.forward.dist.len()
    }

    pub(crate) fn local(&mut self, cch: &Cch) -> &mut CchSpace {
        self.local
            .get_or_insert_with(|| Box::new(CchSpace::new(cch)))
    }
}

/// Where the best path was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Meeting {
    None,
    /// At a node both walks reached.
    At(u32),
    /// Source and target on the same edge, target ahead.
    SameEdge {
        edge: u32,
        from: f64,
        to: f64,
    },
}

pub(crate) struct Found {
    pub best: f64,
    pub meeting: Meeting,
}

/// Seeds and runs both walks for `sources → targets`; returns the best meeting. A walk
/// stops relaxing from a node whose label exceeds `prune_factor` times the best path
/// found so far (1 for a plain query; the stretch bound when alternatives are wanted, so
/// via candidates up to it keep their labels).
#[allow(clippy::too_many_arguments)]
pub(crate) fn run<W: Weighting>(
    cch: &Cch,
    metric: &Metric,
    graph: &RoadGraph,
    weighting: &W,
    space: &mut CchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
    prune_factor: f64,
) -> Found {
    space.forward.clear();
    space.backward.clear();
    let mut best = f64::INFINITY;
    let mut meeting = Meeting::None;
    for (i, s) in sources.iter().enumerate() {
        let w = weighting.edge_cost(s.edge);
        space.forward.seed(
            cch,
            cch.rank(s.edge),
            (1.0 - s.fraction).max(0.0) * w,
            i as u32,
        );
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
    for (i, t) in targets.iter().enumerate() {
        let partial = t.fraction.max(0.0) * weighting.edge_cost(t.edge);
        let tail = graph.edge_tail[t.edge as usize];
        for &e in graph.in_edges_of(tail) {
            if e == t.edge || !graph.turn_allowed(e, t.edge) {
                continue;
            }
            if let Some(tc) = weighting.turn_cost(e, t.edge) {
                space
                    .backward
                    .seed(cch, cch.rank(e), tc + partial, i as u32);
            }
        }
    }
    let best = walk_both(cch, metric, space, best, prune_factor);
    if best.1 != NONE {
        meeting = Meeting::At(best.1);
    }
    let best = best.0;
    Found { best, meeting }
}

/// Both walks in one pass up the ranks (the elimination-tree query of Dibbelt et al.):
/// a node's labels are final once every node below it was processed, so the best
/// meeting so far can prune. Returns the best cost and meeting node ([`NONE`]: none
/// better than `best`).
fn walk_both(
    cch: &Cch,
    metric: &Metric,
    space: &mut CchSpace,
    mut best: f64,
    prune_factor: f64,
) -> (f64, u32) {
    let (fw, bw) = (&mut space.forward, &mut space.backward);
    fw.nodes.sort_unstable();
    bw.nodes.sort_unstable();
    let mut meeting = NONE;
    let (mut i, mut j) = (0, 0);
    while i < fw.nodes.len() || j < bw.nodes.len() {
        let a = fw.nodes.get(i).copied().unwrap_or(NONE);
        let b = bw.nodes.get(j).copied().unwrap_or(NONE);
        let v = a.min(b);
        let (df, db) = (fw.dist(v), bw.dist(v));
        if a == v && b == v && df + db < best {
            best = df + db;
            meeting = v;
        }
        let bound = prune_factor * best;
        if a == v {
            if df <= bound && df.is_finite() {
                fw.relax_from(cch, &metric.up, v);
            }
            i += 1;
        }
        if b == v {
            if db <= bound && db.is_finite() {
                bw.relax_from(cch, &metric.down, v);
            }
            j += 1;
        }
    }
    (best, meeting)
}

/// The least-cost path from any source endpoint to any target endpoint (`None` when no
/// target is reachable): the same as [`crate::routing::search::shortest_path`].
#[allow(clippy::too_many_arguments)]
pub fn shortest_path<W: Weighting>(
    cch: &Cch,
    metric: &Metric,
    graph: &RoadGraph,
    weighting: &W,
    space: &mut CchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
) -> Option<EdgePath> {
    let found = run(cch, metric, graph, weighting, space, sources, targets, 1.0);
    path_of(cch, metric, graph, space, sources, targets, &found)
}

pub(crate) fn path_of(
    cch: &Cch,
    metric: &Metric,
    graph: &RoadGraph,
    space: &mut CchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
    found: &Found,
) -> Option<EdgePath> {
    match found.meeting {
        Meeting::None => None,
        Meeting::SameEdge { edge, from, to } => Some(EdgePath {
            edges: vec![edge],
            start_fraction: from,
            end_fraction: to,
            cost: found.best,
        }),
        Meeting::At(v) => Some(path_through(
            cch, metric, graph, space, sources, targets, v, found.best,
        )),
    }
}

/// The path `source ⇝ v ⇝ target` along both walks' labels, unpacked to edges.
#[allow(clippy::too_many_arguments)]
pub(crate) fn path_through(
    cch: &Cch,
    metric: &Metric,
    _graph: &RoadGraph,
    space: &mut CchSpace,
    sources: &[Endpoint],
    targets: &[Endpoint],
    v: u32,
    cost: f64,
) -> EdgePath {
    let mut ranks = Vec::new();
    // Forward: climb from v to its start, then unpack upward arcs in travel order.
    let mut ups = Vec::new();
    let mut cur = v;
    while space.forward.parent[cur as usize] != NONE {
        ups.push((
            space.forward.parent[cur as usize],
            space.forward.parent_arc[cur as usize],
        ));
        cur = space.forward.parent[cur as usize];
    }
    let source = &sources[space.forward.start[cur as usize] as usize];
    ranks.push(cur);
    for &(lower, arc) in ups.iter().rev() {
        unpack(cch, metric, &mut space.stack, lower, arc, true, &mut ranks);
    }
    // Backward: descend from v along downward travel to the backward start.
    let mut cur = v;
    while space.backward.parent[cur as usize] != NONE {
        let lower = space.backward.parent[cur as usize];
        let arc = space.backward.parent_arc[cur as usize];
        unpack(cch, metric, &mut space.stack, cur, arc, false, &mut ranks);
        cur = lower;
    }
    let target = &targets[space.backward.start[cur as usize] as usize];
    let mut edges: Vec<u32> = ranks
        .iter()
        .map(|&r| cch.edge_of_rank[r as usize])
        .collect();
    edges.push(target.edge);
    EdgePath {
        edges,
        start_fraction: source.fraction,
        end_fraction: target.fraction,
        cost,
    }
}

/// Appends the nodes after `from` of the travel along `arc` (upwards from its lower end
/// when `upward`, else downwards from its upper end), shortcuts expanded.
fn unpack(
    cch: &Cch,
    metric: &Metric,
    stack: &mut Vec<(u32, u32, bool)>,
    from: u32,
    arc: u32,
    upward: bool,
    out: &mut Vec<u32>,
) {
    stack.clear();
    stack.push((from, arc, upward));
    while let Some((from, arc, upward)) = stack.pop() {
        let a = arc as usize;
        let upper = cch.up_head[a];
        // The lower end: `from` going up; going down, the arc's row owner.
        let lower = if upward { from } else { owner(cch, arc) };
        let mid = if upward {
            metric.up_mid[a]
        } else {
            metric.down_mid[a]
        };
        if mid == NONE {
            out.push(if upward { upper } else { lower });
            continue;
        }
        // Both halves run through `mid`, below both ends.
        let (Some(to_lower), Some(to_upper)) = (cch.arc(mid, lower), cch.arc(mid, upper)) else {
            continue; // a shortcut's halves always exist; stay safe
        };
        if upward {
            // lower → mid (down the arc mid–lower), then mid → upper (up mid–upper).
            stack.push((mid, to_upper, true));
            stack.push((lower, to_lower, false));
        } else {
            // upper → mid (down mid–upper), then mid → lower (up mid–lower).
            stack.push((mid, to_lower, true));
            stack.push((upper, to_upper, false));
        }
    }
}

/// The lower end of `arc` (the node whose row holds it).
fn owner(cch: &Cch, arc: u32) -> u32 {
    // first_up is ascending: the last row starting at or before `arc`.
    let i = cch.first_up.partition_point(|&s| s <= arc);
    (i - 1) as u32
}

/// Search spaces shared by the requests of one engine: at most `max_spaces` exist (a
/// request beyond waits for one to come back), each reused, so query memory is bounded by
/// the CPU's parallelism, not by the requests in flight.
#[derive(Debug)]
pub struct SpacePool {
    /// Spaces free now, and how many exist.
    inner: std::sync::Mutex<(Vec<CchSpace>, usize)>,
    returned: std::sync::Condvar,
    max_spaces: usize,
}

impl SpacePool {
    pub fn new(max_spaces: usize) -> Self {
        Self {
            inner: std::sync::Mutex::new((Vec::new(), 0)),
            returned: std::sync::Condvar::new(),
            max_spaces: max_spaces.max(1),
        }
    }

    /// Twice the threads the machine runs at once: searches are CPU-bound, so more would
    /// only hold memory.
    pub fn for_this_machine() -> Self {
        Self::new(2 * std::thread::available_parallelism().map_or(2, usize::from))
    }

    /// Runs `f` with a space of `cch` (returned to the pool afterwards, also on panic).
    pub fn with<T>(&self, cch: &Cch, f: impl FnOnce(&mut CchSpace) -> T) -> T {
        struct Lease<'a> {
            pool: &'a SpacePool,
            space: CchSpace,
        }
        impl Drop for Lease<'_> {
            fn drop(&mut self) {
                let space = std::mem::take(&mut self.space);
                let mut inner = self.pool.lock();
                inner.0.push(space);
                self.pool.returned.notify_one();
            }
        }
        let mut lease = Lease {
            pool: self,
            space: self.take(cch),
        };
        f(&mut lease.space)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, (Vec<CchSpace>, usize)> {
        self.inner
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn take(&self, cch: &Cch) -> CchSpace {
        let mut inner = self.lock();
        loop {
            if let Some(space) = inner.0.pop() {
                return space;
            }
            if inner.1 < self.max_spaces {
                inner.1 += 1;
                drop(inner);
                return CchSpace::new(cch);
            }
            inner = self
                .returned
                .wait(inner)
                .unwrap_or_else(std::sync::PoisonError::into_inner);
        }
    }

    /// Spaces created so far.
    pub fn created(&self) -> usize {
        self.lock().1
    }
}
