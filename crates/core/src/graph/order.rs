//! A nested-dissection order of the *edge graph* (a node per directed edge, an arc per
//! allowed turn), the metric-independent input of the customizable contraction hierarchy
//! in `routing::cch`.
//!
//! [`nested_dissection_ranks`] uses inertial flow (Schild and Sommer, "On balanced
//! separators in road networks", 2015; RoutingKit's implementation, through the `cch`
//! crate): on malta it gives 15 % fewer hierarchy arcs and an elimination tree 40 % lower
//! than our own geometric bisection, so queries twice as fast (benches/cch_crate.rs), for
//! 1.9 s of build time instead of 0.25 s.
//!
//! [`geometric_ranks`], kept for comparison and for quick orders: recursive geometric bisection with a ratio-cut choice of the split: the nodes of a cell
//! are projected on four directions; for each, every split point in the middle third is
//! scored by `cut arcs / (|A|·|B|)` in one sweep (a difference array over the sorted
//! positions), and the best split over all directions wins. The boundary nodes of the
//! smaller boundary side become the separator, ranked above both halves, which are
//! ordered recursively. Road networks are nearly planar, so geometric separators are small
//! (Dibbelt, Strasser and Wagner, "Customizable Contraction Hierarchies", 2016, use
//! inertial flow, which refines exactly this projection with a max-flow).

use super::RoadGraph;

/// Cells this small are ordered as they come: their contraction adds few shortcuts.
const LEAF_CELL: usize = 4;
/// Split points are tried in `[SPLIT_LO, SPLIT_HI]` of the sorted order.
const SPLIT_LO: f64 = 1.0 / 3.0;
const SPLIT_HI: f64 = 2.0 / 3.0;

/// The undirected adjacency of the edge graph, in compressed sparse rows.
pub struct EdgeGraphAdjacency {
    pub first: Vec<u32>,
    pub neighbours: Vec<u32>,
}

impl EdgeGraphAdjacency {
    /// Arcs `e → f` for every `f` leaving `e`'s head with the turn allowed, both ways.
    pub fn new(graph: &RoadGraph) -> Self {
        let m = graph.num_edges();
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for e in 0..m as u32 {
            let head = graph.edge_head[e as usize];
            for f in graph.out_edges(head) {
                if f != e && graph.turn_allowed(e, f) {
                    pairs.push((e, f));
                    pairs.push((f, e));
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut first = vec![0u32; m + 1];
        for &(a, _) in &pairs {
            first[a as usize + 1] += 1;
        }
        for i in 0..m {
            first[i + 1] += first[i];
        }
        let neighbours = pairs.into_iter().map(|(_, b)| b).collect();
        Self { first, neighbours }
    }

    pub fn of(&self, v: u32) -> &[u32] {
        &self.neighbours[self.first[v as usize] as usize..self.first[v as usize + 1] as usize]
    }
}

/// The rank of every directed edge in an inertial-flow nested-dissection order of the
/// edge graph (0 = contracted first).
pub fn nested_dissection_ranks(graph: &RoadGraph) -> Vec<u32> {
    let m = graph.num_edges();
    if m == 0 {
        return Vec::new();
    }
    let adjacency = EdgeGraphAdjacency::new(graph);
    let (mut tail, mut head) = (Vec::new(), Vec::new());
    for v in 0..m as u32 {
        for &u in adjacency.of(v) {
            if v < u {
                tail.push(v);
                head.push(u);
            }
        }
    }
    let (mut lat, mut lon) = (Vec::with_capacity(m), Vec::with_capacity(m));
    for e in 0..m {
        let a = graph.node_lonlat[graph.edge_tail[e] as usize];
        let b = graph.node_lonlat[graph.edge_head[e] as usize];
        lat.push(((a[1] + b[1]) * 0.5) as f32);
        lon.push(((a[0] + b[0]) * 0.5) as f32);
    }
    let order = cch::inertial_order(m as u32, &tail, &head, &lat, &lon);
    let mut rank = vec![0u32; m];
    for (r, &v) in order.iter().enumerate() {
        rank[v as usize] = r as u32;
    }
    rank
}

/// The rank of every directed edge in our geometric nested-dissection order (see the
/// module documentation).
pub fn geometric_ranks(graph: &RoadGraph) -> Vec<u32> {
    let adjacency = EdgeGraphAdjacency::new(graph);
    let points = edge_midpoints(graph);
    let m = graph.num_edges();
    let mut dissection = Dissection {
        adjacency: &adjacency,
        points: &points,
        cell: vec![u32::MAX; m],
        next_cell: 0,
        position: vec![0; m],
    };
    let order = dissection.order((0..m as u32).collect());
    let mut rank = vec![0u32; m];
    for (r, &v) in order.iter().enumerate() {
        rank[v as usize] = r as u32;
    }
    rank
}

/// Planar coordinates (metres-like: longitude scaled by the cosine of the latitude) of
/// the middle of each edge.
fn edge_midpoints(graph: &RoadGraph) -> Vec<[f64; 2]> {
    let mean_lat = if graph.node_lonlat.is_empty() {
        0.0
    } else {
        graph.node_lonlat.iter().map(|p| p[1]).sum::<f64>() / graph.node_lonlat.len() as f64
    };
    let scale = mean_lat.to_radians().cos();
    (0..graph.num_edges())
        .map(|e| {
            let a = graph.node_lonlat[graph.edge_tail[e] as usize];
            let b = graph.node_lonlat[graph.edge_head[e] as usize];
            [(a[0] + b[0]) * 0.5 * scale, (a[1] + b[1]) * 0.5]
        })
        .collect()
}

struct Dissection<'a> {
    adjacency: &'a EdgeGraphAdjacency,
    points: &'a [[f64; 2]],
    /// The cell each node currently belongs to (membership test within a cell).
    cell: Vec<u32>,
    next_cell: u32,
    /// Scratch: a node's position in the current sorted projection.
    position: Vec<u32>,
}

/// A cell cut in two halves and the separator between them.
struct Split {
    a: Vec<u32>,
    b: Vec<u32>,
    separator: Vec<u32>,
}

impl Dissection<'_> {
    /// The elimination order of `nodes`: both halves (recursively), then the separator.
    /// Iterative, so deep recursions on long chains cannot overflow the stack.
    fn order(&mut self, nodes: Vec<u32>) -> Vec<u32> {
        enum Task {
            Cell(Vec<u32>),
            Emit(Vec<u32>),
        }
        let mut out = Vec::with_capacity(nodes.len());
        let mut stack = vec![Task::Cell(nodes)];
        while let Some(task) = stack.pop() {
            match task {
                Task::Emit(nodes) => out.extend(nodes),
                Task::Cell(nodes) if nodes.len() <= LEAF_CELL => out.extend(nodes),
                Task::Cell(nodes) => {
                    let split = self.split(nodes);
                    // Popped in reverse: a, then b, then the separator.
                    stack.push(Task::Emit(split.separator));
                    stack.push(Task::Cell(split.b));
                    stack.push(Task::Cell(split.a));
                }
            }
        }
        out
    }

    fn mark(&mut self, nodes: &[u32]) -> u32 {
        let id = self.next_cell;
        self.next_cell = self.next_cell.wrapping_add(1);
        for &v in nodes {
            self.cell[v as usize] = id;
        }
        id
    }

    fn split(&mut self, nodes: Vec<u32>) -> Split {
        let id = self.mark(&nodes);
        let n = nodes.len();
        let mut best: Option<(f64, Vec<u32>, usize)> = None;
        for direction in 0..4 {
            let angle = f64::from(direction) * std::f64::consts::FRAC_PI_4;
            let (s, c) = angle.sin_cos();
            let mut sorted = nodes.clone();
            let project = |v: &u32| {
                let p = self.points[*v as usize];
                p[0] * c + p[1] * s
            };
            sorted.sort_by(|x, y| project(x).total_cmp(&project(y)).then(x.cmp(y)));
            for (i, &v) in sorted.iter().enumerate() {
                self.position[v as usize] = i as u32;
            }
            let (k, score) = self.best_split(&sorted, id);
            if best.as_ref().is_none_or(|b| score < b.0) {
                best = Some((score, sorted, k));
            }
        }
        let Some((_, sorted, k)) = best else {
            return Split {
                a: nodes,
                b: Vec::new(),
                separator: Vec::new(),
            };
        };
        let (a, b) = sorted.split_at(k.clamp(1, n - 1));
        self.separate(a.to_vec(), b.to_vec(), id)
    }

    /// The split point of `sorted` (nodes before it form side A) minimising the ratio cut.
    fn best_split(&self, sorted: &[u32], id: u32) -> (usize, f64) {
        let n = sorted.len();
        // cut[k] = arcs with one end before k and one at or after it.
        let mut diff = vec![0i64; n + 1];
        for &v in sorted {
            let pv = self.position[v as usize] as usize;
            for &u in self.adjacency.of(v) {
                if self.cell[u as usize] != id {
                    continue;
                }
                let pu = self.position[u as usize] as usize;
                if pu > pv {
                    diff[pv + 1] += 1;
                    diff[pu + 1] -= 1;
                }
            }
        }
        let lo = ((n as f64 * SPLIT_LO) as usize).max(1);
        let hi = ((n as f64 * SPLIT_HI) as usize).clamp(lo, n - 1);
        let mut cut = 0i64;
        let mut best = (n / 2, f64::INFINITY);
        for (k, d) in diff.iter().enumerate().take(hi + 1) {
            cut += d;
            if k < lo {
                continue;
            }
            let score = cut as f64 / (k as f64 * (n - k) as f64);
            if score < best.1 {
                best = (k, score);
            }
        }
        best
    }

    /// Moves the boundary of the side with fewer boundary nodes into the separator.
    fn separate(&mut self, a: Vec<u32>, b: Vec<u32>, _id: u32) -> Split {
        let side_a = self.mark(&a);
        let side_b = self.mark(&b);
        let boundary = |nodes: &[u32], other: u32, cell: &[u32]| -> Vec<bool> {
            nodes
                .iter()
                .map(|&v| {
                    self.adjacency
                        .of(v)
                        .iter()
                        .any(|&u| cell[u as usize] == other)
                })
                .collect()
        };
        let on_a = boundary(&a, side_b, &self.cell);
        let on_b = boundary(&b, side_a, &self.cell);
        let count = |flags: &[bool]| flags.iter().filter(|&&x| x).count();
        let (keep, cut, flags, kept_other) = if count(&on_a) <= count(&on_b) {
            (b, a, on_a, true)
        } else {
            (a, b, on_b, false)
        };
        let mut separator = Vec::new();
        let mut rest = Vec::with_capacity(cut.len());
        for (v, on) in cut.into_iter().zip(flags) {
            if on {
                separator.push(v);
            } else {
                rest.push(v);
            }
        }
        let (a, b) = if kept_other {
            (rest, keep)
        } else {
            (keep, rest)
        };
        Split { a, b, separator }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::routing::testgraph::grid_graph;

    #[test]
    fn ranks_are_a_permutation() {
        let g = grid_graph(12, 9);
        for ranks in [nested_dissection_ranks(&g), geometric_ranks(&g)] {
            let mut seen = vec![false; g.num_edges()];
            for &r in &ranks {
                assert!(!seen[r as usize], "rank {r} given twice");
                seen[r as usize] = true;
            }
            assert!(seen.iter().all(|&s| s));
        }
    }

    #[test]
    fn separators_rank_above_the_halves_they_separate() {
        // In a nested-dissection order, the highest-ranked edge of a grid lies near the
        // middle, not on the rim.
        let g = grid_graph(15, 15);
        for ranks in [nested_dissection_ranks(&g), geometric_ranks(&g)] {
            let top = ranks
                .iter()
                .enumerate()
                .max_by_key(|(_, r)| **r)
                .map(|(e, _)| e)
                .unwrap();
            let [x0, y0] = g.node_lonlat[g.edge_tail[top] as usize];
            let xs: Vec<f64> = g.node_lonlat.iter().map(|p| p[0]).collect();
            let ys: Vec<f64> = g.node_lonlat.iter().map(|p| p[1]).collect();
            let mid = |v: &[f64]| {
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (lo, hi)
            };
            let (xl, xh) = mid(&xs);
            let (yl, yh) = mid(&ys);
            let near_middle =
                |v: f64, lo: f64, hi: f64| (v - lo) > 0.2 * (hi - lo) && (hi - v) > 0.2 * (hi - lo);
            assert!(
                near_middle(x0, xl, xh) || near_middle(y0, yl, yh),
                "top separator edge at ({x0}, {y0}) is on the rim"
            );
        }
    }
}
