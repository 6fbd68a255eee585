//! One-to-all reach from an origin under a battery: what energy isochrones and the
//! matrix's `reachable` are made of.
//!
//! # The search
//! A budget-bounded Dijkstra on the turn-expanded edge graph, on the same energy weights
//! routing uses ([`ProfileWeighting`]): an edge's real energy is its weight (reduced by
//! the height potential, so never negative) plus `potential_wh_per_m · rise`; turns add
//! their corner energy. A label is the state at the head of an edge: the energy spent
//! since the origin (negative after a descent), the time, and the edge it came from.
//!
//! Battery limits along the path, edge by edge, as [`super::battery`] applies them step
//! by step on a route:
//! - the state of charge can never rise above full: regen beyond it is wasted, i.e. the
//!   spent energy never drops below `−(1 − departure_soc)·capacity`;
//! - it can never drop below the floor: a label whose spent energy passes the limit
//!   (`budget_wh`, and `(departure_soc − min_soc)·capacity`) is not kept.
//!
//! Under `ReachMetric::Energy` the queue key is the spent energy minus the potential of
//! the head's height, i.e. the sum of the reduced weights plus the wasted regen: its
//! increments are never negative, and at one edge the key orders labels as the spent
//! energy does (the potential is the same). Every edge function is monotone (spending
//! less before an edge never makes one spend more after it), so label setting is exact:
//! each reached edge gets the least energy of any path that keeps the battery inside its
//! limits all the way (a better prefix keeps every later state of charge higher). Without
//! wasted regen the spent energy is the route weights' energy for that origin and
//! destination exactly.
//!
//! Under `ReachMetric::Time` the key is the profile's time and the labels follow the
//! fastest paths; a fastest path the battery cannot complete is cut there (a slower path
//! that would make it is not looked for: that is a two-criteria search).
//!
//! Why not a PHAST sweep over the contraction hierarchy: PHAST computes plain distances
//! from the origin to all nodes in one upward and one downward pass in rank order; the
//! battery limits make a label depend on the whole path (a prefix over the floor prunes,
//! a prefix at full wastes regen), which a rank-ordered sweep over shortcut arcs cannot
//! check. A budget-bounded search also touches only what the budget reaches, where PHAST
//! always sweeps the whole graph.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::graph::{NO_EDGE, RoadGraph};

use super::search::Endpoint;
use super::types::Exclude;
use super::weights::{ProfileWeighting, edge_rise_m};

/// What the search orders labels by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReachMetric {
    Energy,
    Time,
}

/// The battery and the budgets of one search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachLimits {
    /// Usable capacity (Wh); infinite for a combustion car (no state of charge).
    pub capacity_wh: f64,
    pub departure_soc: f64,
    /// The floor the state of charge may not cross.
    pub min_soc: f64,
    /// The most energy the drive may spend at any point (Wh).
    pub budget_wh: f64,
    /// The most time (s).
    pub budget_s: f64,
}

impl ReachLimits {
    /// The most the spent energy may reach at any point: the budget or the battery.
    pub fn max_spent_wh(&self) -> f64 {
        if self.capacity_wh.is_finite() {
            self.budget_wh
                .min((self.departure_soc - self.min_soc) * self.capacity_wh)
        } else {
            self.budget_wh
        }
    }

    /// The least the spent energy may reach: regen cannot fill past full.
    pub fn min_spent_wh(&self) -> f64 {
        if self.capacity_wh.is_finite() {
            -(1.0 - self.departure_soc).max(0.0) * self.capacity_wh
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// An edge driven whole within the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachedEdge {
    pub edge: u32,
    /// Energy spent and time at the edge's start (after the turn into it) and at its end.
    pub entry_wh: f64,
    pub exit_wh: f64,
    pub entry_s: f64,
    pub exit_s: f64,
    /// The edge driven before, or `NO_EDGE` for an origin edge.
    pub parent: u32,
}

/// The outcome of one search.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reach {
    /// In the order settled.
    pub edges: Vec<ReachedEdge>,
    /// Edges entered within the limits but not driven to their end: the limit falls on
    /// them (the polygon's outline ends part-way along them).
    pub frontier: Vec<ReachedEdge>,
}

/// One label (see the module docs).
#[derive(Debug, Clone, Copy)]
struct Label {
    key: f64,
    entry_wh: f64,
    exit_wh: f64,
    entry_s: f64,
    exit_s: f64,
    parent: u32,
}

/// Reusable arrays for searches on one graph.
#[derive(Debug, Clone, Default)]
pub struct ReachSpace {
    label: Vec<Option<Label>>,
    settled: Vec<bool>,
    touched: Vec<u32>,
    frontier: Vec<Option<Label>>,
    frontier_touched: Vec<u32>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
}

impl ReachSpace {
    pub fn new(num_edges: usize) -> Self {
        Self {
            label: vec![None; num_edges],
            settled: vec![false; num_edges],
            touched: Vec::new(),
            frontier: vec![None; num_edges],
            frontier_touched: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }

    fn clear(&mut self) {
        for &e in &self.touched {
            self.label[e as usize] = None;
            self.settled[e as usize] = false;
        }
        for &e in &self.frontier_touched {
            self.frontier[e as usize] = None;
        }
        self.touched.clear();
        self.frontier_touched.clear();
        self.heap.clear();
    }
}

/// Orders non-negative floats for the heap.
fn heap_key(cost: f64) -> u64 {
    cost.max(0.0).to_bits()
}

/// Real energy and time of driving `fraction` of edge `e`, and its reduced energy.
fn edge_step(w: &ProfileWeighting<'_>, e: u32, fraction: f64) -> (f64, f64, f64) {
    let (reduced_wh, s) = w.edge_energy_time(e);
    let real_wh = reduced_wh + w.profile.potential_wh_per_m * edge_rise_m(w.graph, e);
    (real_wh * fraction, s * fraction, reduced_wh * fraction)
}

struct Search<'a, 'b> {
    w: &'a ProfileWeighting<'b>,
    /// Classes no path may enter.
    exclude: Exclude,
    limits: ReachLimits,
    metric: ReachMetric,
    space: &'a mut ReachSpace,
}

impl Search<'_, '_> {
    /// Offers edge `e` entered at (`key`, `entry_wh`, `entry_s`) after the turn, to be
    /// driven over `fraction` of its length.
    fn offer(&mut self, e: u32, parent: u32, at: (f64, f64, f64), fraction: f64) {
        let (key, entry_wh, entry_s) = at;
        if entry_wh > self.limits.max_spent_wh() || entry_s > self.limits.budget_s {
            return;
        }
        if !self.exclude.is_empty() && self.exclude.excludes(self.w.graph, e) {
            return;
        }
        let (real_wh, s, reduced_wh) = edge_step(self.w, e, fraction);
        let raw_exit_wh = entry_wh + real_wh;
        let exit_wh = raw_exit_wh.max(self.limits.min_spent_wh());
        let wasted_wh = exit_wh - raw_exit_wh;
        let exit_s = entry_s + s;
        let label = Label {
            key: key
                + match self.metric {
                    ReachMetric::Energy => reduced_wh + wasted_wh,
                    ReachMetric::Time => s,
                },
            entry_wh,
            exit_wh,
            entry_s,
            exit_s,
            parent,
        };
        let i = e as usize;
        if exit_wh > self.limits.max_spent_wh() || exit_s > self.limits.budget_s {
            // Entered but not driven to its end within the limits.
            let better = self.space.frontier[i].is_none_or(|f| entry_wh < f.entry_wh);
            if better && !self.space.settled[i] {
                if self.space.frontier[i].is_none() {
                    self.space.frontier_touched.push(e);
                }
                self.space.frontier[i] = Some(label);
            }
            return;
        }
        if self.space.settled[i] || self.space.label[i].is_some_and(|l| l.key <= label.key) {
            return;
        }
        if self.space.label[i].is_none() {
            self.space.touched.push(e);
        }
        self.space.label[i] = Some(label);
        self.space.heap.push(Reverse((heap_key(label.key), e)));
    }

    fn run(mut self, sources: &[Endpoint]) -> Reach {
        let (start_wh, start_s) = (0.0, 0.0);
        for s in sources {
            let fraction = (1.0 - s.fraction).clamp(0.0, 1.0);
            self.offer(s.edge, NO_EDGE, (0.0, start_wh, start_s), fraction);
        }
        let graph: &RoadGraph = self.w.graph;
        let mut out = Reach::default();
        while let Some(Reverse((_, e))) = self.space.heap.pop() {
            let i = e as usize;
            if self.space.settled[i] {
                continue;
            }
            let Some(l) = self.space.label[i] else {
                continue;
            };
            self.space.settled[i] = true;
            out.edges.push(ReachedEdge {
                edge: e,
                entry_wh: l.entry_wh,
                exit_wh: l.exit_wh,
                entry_s: l.entry_s,
                exit_s: l.exit_s,
                parent: l.parent,
            });
            let head = graph.edge_head[i];
            for f in graph.out_edges(head) {
                if !graph.turn_allowed(e, f) {
                    continue;
                }
                let (turn_wh, turn_s) = self.w.turn_energy_time(e, f);
                let raw_wh = l.exit_wh + turn_wh;
                let entry_wh = raw_wh.max(self.limits.min_spent_wh());
                let key = l.key
                    + match self.metric {
                        ReachMetric::Energy => turn_wh + (entry_wh - raw_wh),
                        ReachMetric::Time => turn_s,
                    };
                self.offer(f, e, (key, entry_wh, l.exit_s + turn_s), 1.0);
            }
        }
        for &e in &self.space.frontier_touched {
            let i = e as usize;
            if let Some(l) = self.space.frontier[i]
                && !self.space.settled[i]
            {
                out.frontier.push(ReachedEdge {
                    edge: e,
                    entry_wh: l.entry_wh,
                    exit_wh: l.exit_wh,
                    entry_s: l.entry_s,
                    exit_s: l.exit_s,
                    parent: l.parent,
                });
            }
        }
        self.space.clear();
        out
    }
}

/// Everything reachable from `sources` (the origin's snapped endpoints, driven from
/// their fraction on) within `limits`, ordered by `metric` (see the module docs).
pub fn reach(
    weighting: &ProfileWeighting<'_>,
    space: &mut ReachSpace,
    sources: &[Endpoint],
    limits: ReachLimits,
    metric: ReachMetric,
) -> Reach {
    reach_excluding(
        weighting,
        Exclude::default(),
        space,
        sources,
        limits,
        metric,
    )
}

/// [`reach`] on paths that keep off the classes of `exclude`.
pub fn reach_excluding(
    weighting: &ProfileWeighting<'_>,
    exclude: Exclude,
    space: &mut ReachSpace,
    sources: &[Endpoint],
    limits: ReachLimits,
    metric: ReachMetric,
) -> Reach {
    if space.label.len() != weighting.graph.num_edges() {
        *space = ReachSpace::new(weighting.graph.num_edges());
    }
    Search {
        w: weighting,
        exclude,
        limits,
        metric,
        space,
    }
    .run(sources)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::StopControl;
    use crate::powertrain::presets;
    use crate::routing::SignalPolicy;
    use crate::routing::search::{SearchSpace, shortest_path};
    use crate::routing::testgraph::{TestRoad, build, edge, xy};
    use crate::routing::weights::{EnergyProfile, ProfileCost, TurnTable};
    use crate::synth::drivers;

    fn grid() -> RoadGraph {
        // A 4×4 grid, 400 m blocks, with a stop sign on one street.
        let mut nodes = Vec::new();
        for y in 0..4 {
            for x in 0..4 {
                nodes.push(xy(400.0 * f64::from(x), 400.0 * f64::from(y)));
            }
        }
        let mut roads = Vec::new();
        for y in 0..4u32 {
            for x in 0..4u32 {
                let i = y * 4 + x;
                if x < 3 {
                    let mut r = TestRoad::new(i, i + 1, 50.0);
                    if y == 1 {
                        r = r.stops(StopControl::Stop, StopControl::Stop);
                    }
                    roads.push(r);
                }
                if y < 3 {
                    roads.push(TestRoad::new(i, i + 4, 30.0));
                }
            }
        }
        build(&nodes, &roads)
    }

    fn limits(budget_wh: f64) -> ReachLimits {
        ReachLimits {
            capacity_wh: 10_000.0,
            departure_soc: 0.5,
            min_soc: 0.0,
            budget_wh,
            budget_s: f64::INFINITY,
        }
    }

    #[test]
    fn energies_are_the_route_weights_and_grow_with_the_budget() {
        let g = grid();
        let turns = TurnTable::new(&g);
        let profile = EnergyProfile::build(
            &g,
            &turns,
            &presets::get("volt-2013").unwrap(),
            &drivers::get("typical").unwrap(),
        )
        .unwrap();
        let w = ProfileWeighting {
            graph: &g,
            turns: &turns,
            profile: &profile,
            policy: SignalPolicy::default(),
            cost: ProfileCost::Energy,
        };
        let origin = [Endpoint {
            edge: edge(&g, 0, 1),
            fraction: 0.0,
        }];
        let mut space = ReachSpace::new(g.num_edges());
        let all = reach(&w, &mut space, &origin, limits(1e9), ReachMetric::Energy);
        assert_eq!(all.edges.len(), g.num_edges(), "a flat grid: all reached");
        // Each edge's energy is the reference search's least energy to its end.
        let mut ref_space = SearchSpace::new(g.num_edges());
        for r in &all.edges {
            let target = [Endpoint {
                edge: r.edge,
                fraction: 1.0,
            }];
            let p = shortest_path(&g, &w, &mut ref_space, &origin, &target).unwrap();
            assert!(
                (p.cost - r.exit_wh).abs() < 1e-6 * p.cost.max(1.0),
                "edge {}: {} vs {}",
                r.edge,
                p.cost,
                r.exit_wh
            );
        }
        // More budget, more road; every edge within a budget is within a larger one.
        let mut last = 0;
        let max = all.edges.iter().map(|r| r.exit_wh).fold(0.0, f64::max);
        for k in 1..=5 {
            let b = max * f64::from(k) / 5.0;
            let got = reach(&w, &mut space, &origin, limits(b), ReachMetric::Energy);
            assert!(got.edges.len() >= last);
            assert!(got.edges.iter().all(|r| r.exit_wh <= b + 1e-9));
            last = got.edges.len();
        }
        assert_eq!(last, g.num_edges());
        // The battery is a budget too: 2 % of 10 kWh is 200 Wh.
        let mut small = limits(1e9);
        small.min_soc = 0.48;
        let by_soc = reach(&w, &mut space, &origin, small, ReachMetric::Energy);
        let by_wh = reach(&w, &mut space, &origin, limits(200.0), ReachMetric::Energy);
        assert_eq!(by_soc, by_wh);
        assert!(by_soc.edges.len() < g.num_edges());
        assert!(!by_soc.frontier.is_empty());
    }

    #[test]
    fn time_budgets_cut_the_fastest_paths() {
        let g = grid();
        let turns = TurnTable::new(&g);
        let profile = EnergyProfile::build(
            &g,
            &turns,
            &presets::get("volt-2013").unwrap(),
            &drivers::get("typical").unwrap(),
        )
        .unwrap();
        let w = ProfileWeighting {
            graph: &g,
            turns: &turns,
            profile: &profile,
            policy: SignalPolicy::default(),
            cost: ProfileCost::Energy,
        };
        let origin = [Endpoint {
            edge: edge(&g, 0, 1),
            fraction: 0.0,
        }];
        let mut space = ReachSpace::new(g.num_edges());
        let mut l = limits(1e9);
        l.budget_s = 120.0;
        let got = reach(&w, &mut space, &origin, l, ReachMetric::Time);
        assert!(!got.edges.is_empty() && got.edges.len() < g.num_edges());
        assert!(got.edges.iter().all(|r| r.exit_s <= 120.0));
        assert!(
            got.frontier
                .iter()
                .all(|r| r.entry_s <= 120.0 && r.exit_s > 120.0)
        );
    }
}
