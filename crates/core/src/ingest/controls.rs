//! Phase "controls": stop controls onto the edges they face, turn restrictions onto edge
//! pairs, motorway exits onto nodes.

use super::BuildSummary;
use super::components::{DraftEdge, Network};
use super::segments::Split;
use crate::geometry::turns::turn_between;
use crate::graph::names::{NameTableBuilder, NodeExit};
use crate::graph::{RestrictionKind, RoadClass, RoadGraph, StopControl, TurnRestriction};
use crate::osm::profile::{ControlDirection, NodeControl, StopScope};
use crate::osm::{OsmData, Via};

/// Sets `edge_end_control` on the edges each stop control faces (see the module rules of
/// [`super`]).
pub(super) fn add_stop_controls(
    g: &mut RoadGraph,
    data: &OsmData,
    split: &Split,
    network: &Network,
    summary: &mut BuildSummary,
) {
    let ctx = ControlContext {
        g: &*g,
        drafts: &network.drafts,
    };
    let mut assignments: Vec<(u32, StopControl)> = Vec::new();
    for (id, control) in &data.controls {
        let Some(osm_index) = data.node_index(*id) else {
            continue;
        };
        if split.use_count[osm_index] == 0 {
            continue;
        }
        let Some(node) = network.node_of_osm(osm_index) else {
            summary.stops_in_dropped_components += 1;
            continue;
        };
        let edges = ctx.controlled_edges(node, control);
        if !edges.is_empty() {
            summary.stops.add(control.kind);
        }
        assignments.extend(edges.into_iter().map(|e| (e, control.kind)));
    }
    for (e, kind) in assignments {
        g.edge_end_control[e as usize] = kind;
    }
    summary.controlled_edges = g
        .edge_end_control
        .iter()
        .filter(|&&c| c != StopControl::None)
        .count() as u64;
}

/// Via-node restrictions onto (from edge, via node, to edge) triples; via-way ones are
/// counted and skipped.
pub(super) fn add_restrictions(
    g: &mut RoadGraph,
    data: &OsmData,
    split: &Split,
    network: &Network,
    summary: &mut BuildSummary,
) {
    let way_index = |id: i64| data.ways.binary_search_by_key(&id, |w| w.id).ok();
    for r in &data.restrictions {
        let Via::Node(via_id) = r.via else { continue };
        let via = data.node_index(via_id).and_then(|i| network.node_of_osm(i));
        let (Some(via), Some(from_w), Some(to_w)) =
            (via, way_index(r.from_way), way_index(r.to_way))
        else {
            summary.restrictions_unmatched += 1;
            summary.restrictions_missing += 1;
            continue;
        };
        let way_of = |e: u32| split.segments[network.drafts[e as usize].seg as usize].way as usize;
        let from: Vec<u32> = g
            .in_edges_of(via)
            .iter()
            .copied()
            .filter(|&e| way_of(e) == from_w)
            .collect();
        let to: Vec<u32> = g.out_edges(via).filter(|&e| way_of(e) == to_w).collect();
        // A from-way passing through the via node arrives from both sides, a to-way
        // passing through leaves to both: then the turn the value names (left, right,
        // straight, U-turn) picks the pairs meant. Where the value names no turn, or no
        // pair has that shape, the restriction is ambiguous and counted as unmatched.
        if from.is_empty() || to.is_empty() {
            summary.restrictions_unmatched += 1;
            summary.restrictions_no_such_turn += 1;
            continue;
        }
        let mut pairs: Vec<(u32, u32)> = from
            .iter()
            .flat_map(|&f| to.iter().map(move |&t| (f, t)))
            .collect();
        if from.len() > 1 || to.len() > 1 {
            pairs = match r.turn {
                Some(turn) => pairs
                    .into_iter()
                    .filter(|&(f, t)| {
                        turn.matches(turn_between(g.edge_shape(f), g.edge_shape(t)).angle_deg)
                    })
                    .collect(),
                None => Vec::new(),
            };
        }
        // An "only" turn must be one turn per approach.
        let ambiguous_only = r.kind == RestrictionKind::Only && {
            let mut f: Vec<u32> = pairs.iter().map(|p| p.0).collect();
            f.dedup();
            f.len() != pairs.len()
        };
        if pairs.is_empty() || ambiguous_only {
            summary.restrictions_unmatched += 1;
            summary.restrictions_ambiguous += 1;
            continue;
        }
        for (f, t) in pairs {
            g.restrictions.push(TurnRestriction {
                from_edge: f,
                via_node: via,
                to_edge: t,
                kind: r.kind,
            });
        }
    }
    g.restrictions
        .sort_by_key(|r| (r.via_node, r.from_edge, r.to_edge, r.kind as u8));
    g.restrictions.dedup();
    summary.restrictions = g.restrictions.len() as u64;
}

/// Motorway exits: only those on a node of the graph (where a ramp leaves) matter.
pub(super) fn add_exits(
    g: &mut RoadGraph,
    data: &OsmData,
    network: &Network,
    names: &mut NameTableBuilder,
) {
    for (id, reference, name) in &data.exits {
        let Some(node) = data.node_index(*id).and_then(|i| network.node_of_osm(i)) else {
            continue;
        };
        g.exits.push(NodeExit {
            node,
            reference: names.intern(reference),
            name: names.intern(name),
        });
    }
    g.exits.sort_by_key(|x| x.node);
    g.exits.dedup_by_key(|x| x.node);
}

struct ControlContext<'a> {
    g: &'a RoadGraph,
    drafts: &'a [DraftEdge],
}

impl ControlContext<'_> {
    /// Undirected degree: road segments meeting at the node.
    fn degree(&self, node: u32) -> usize {
        let mut segs: Vec<u32> = self
            .g
            .out_edges(node)
            .map(|e| self.drafts[e as usize].seg)
            .chain(
                self.g
                    .in_edges_of(node)
                    .iter()
                    .map(|&e| self.drafts[e as usize].seg),
            )
            .collect();
        segs.sort_unstable();
        segs.dedup();
        segs.len()
    }

    fn matches_direction(&self, edge: u32, direction: ControlDirection) -> bool {
        let reversed = self.drafts[edge as usize].reversed;
        match direction {
            ControlDirection::Forward => !reversed,
            ControlDirection::Backward => reversed,
            ControlDirection::Both | ControlDirection::Unspecified => true,
        }
    }

    /// The incoming edges of `node` the control faces.
    fn controlled_edges(&self, node: u32, control: &NodeControl) -> Vec<u32> {
        let incoming: Vec<u32> = self.g.in_edges_of(node).to_vec();
        let is_sign = matches!(control.kind, StopControl::Stop | StopControl::GiveWay);
        if matches!(
            control.direction,
            ControlDirection::Forward | ControlDirection::Backward
        ) {
            return incoming
                .into_iter()
                .filter(|&e| self.matches_direction(e, control.direction))
                .collect();
        }
        let degree = self.degree(node);
        if !is_sign || control.direction == ControlDirection::Both {
            return incoming;
        }
        if degree >= 3 {
            if control.scope == StopScope::All {
                return incoming;
            }
            // Minor approaches: classes less important than the most important one here.
            let rank = |e: u32| class_rank(self.g.edge_class[e as usize]);
            let all_edges = incoming
                .iter()
                .copied()
                .chain(self.g.out_edges(node))
                .map(rank);
            let best = all_edges.min().unwrap_or(0);
            let minor: Vec<u32> = incoming
                .iter()
                .copied()
                .filter(|&e| rank(e) > best)
                .collect();
            return if minor.is_empty() { incoming } else { minor };
        }
        if incoming.len() <= 1 {
            return incoming;
        }
        // Mid-way sign without a direction: it faces the traffic that heads to the nearest
        // intersection. For each incoming edge, how far is the next intersection ahead?
        let ahead: Vec<f64> = incoming
            .iter()
            .map(|&e| {
                let tail = self.g.edge_tail[e as usize];
                self.distance_to_intersection(node, tail)
            })
            .collect();
        let best = ahead.iter().copied().fold(f64::INFINITY, f64::min);
        if !best.is_finite() {
            return incoming;
        }
        incoming
            .into_iter()
            .zip(ahead)
            .filter(|(_, d)| *d <= best)
            .map(|(e, _)| e)
            .collect()
    }

    /// Distance from `node` to the next intersection (degree ≥ 3), walking away from
    /// `came_from` along degree-2 nodes; infinite at a dead end or after 64 steps.
    fn distance_to_intersection(&self, node: u32, came_from: u32) -> f64 {
        let mut prev = came_from;
        let mut cur = node;
        let mut dist = 0.0f64;
        for _ in 0..64 {
            let next = self
                .neighbours(cur)
                .into_iter()
                .find(|&(n, _)| n != prev && n != cur);
            let Some((n, len)) = next else {
                return f64::INFINITY;
            };
            dist += len;
            if self.degree(n) >= 3 {
                return dist;
            }
            prev = cur;
            cur = n;
        }
        f64::INFINITY
    }

    fn neighbours(&self, node: u32) -> Vec<(u32, f64)> {
        let mut v: Vec<(u32, f64)> = self
            .g
            .out_edges(node)
            .map(|e| {
                (
                    self.g.edge_head[e as usize],
                    f64::from(self.g.edge_length_m[e as usize]),
                )
            })
            .chain(self.g.in_edges_of(node).iter().map(|&e| {
                (
                    self.g.edge_tail[e as usize],
                    f64::from(self.g.edge_length_m[e as usize]),
                )
            }))
            .collect();
        v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v.dedup_by_key(|x| x.0);
        v
    }
}

/// Importance of a class for "minor road" decisions: lower is more important.
fn class_rank(class: RoadClass) -> u8 {
    match class {
        RoadClass::Motorway | RoadClass::MotorwayLink => 0,
        RoadClass::Trunk | RoadClass::TrunkLink => 1,
        RoadClass::Primary | RoadClass::PrimaryLink => 2,
        RoadClass::Secondary | RoadClass::SecondaryLink => 3,
        RoadClass::Tertiary | RoadClass::TertiaryLink => 4,
        RoadClass::Unclassified => 5,
        RoadClass::Residential => 6,
        RoadClass::LivingStreet => 7,
        RoadClass::Service => 8,
        RoadClass::Ferry => 9,
    }
}
