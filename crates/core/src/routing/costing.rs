//! The costing factory: one place turns a request into the costs its searches run on
//! (after Valhalla's `sif::CostFactory`). The searches take any [`Weighting`]; which one
//! a candidate kind uses, and under which cache key its customized metric lives, is
//! decided here and nowhere else.

use super::search::Weighting;
use super::types::{CandidateKind, Exclude, Objective, SignalPolicy};
use super::weights::{
    DistanceWeighting, EnergyProfile, ProfileCost, ProfileWeighting, TimeWeighting, TurnTable,
};
use crate::graph::RoadGraph;
use crate::powertrain::{Powertrain, Vehicle};

/// Cache key of the time metric, customized when the engine starts and pinned.
pub const TIME_METRIC: &str = "time";
/// Cache key of the distance metric, customized when the engine starts and pinned.
pub const DISTANCE_METRIC: &str = "distance";

/// The kinds that have a search of their own, in the order candidates are searched (and
/// so listed before merging).
pub const SEARCHED_KINDS: [CandidateKind; 4] = [
    CandidateKind::Fastest,
    CandidateKind::Shortest,
    CandidateKind::Energy,
    CandidateKind::Cost,
];

/// The cost one search runs on.
pub enum Costing<'a> {
    Time(TimeWeighting<'a>),
    Distance(DistanceWeighting<'a>),
    /// Energy or money of one vehicle and driver under one signal policy.
    Profile(ProfileWeighting<'a>),
}

impl Weighting for Costing<'_> {
    fn edge_cost(&self, edge: u32) -> f64 {
        match self {
            Costing::Time(w) => w.edge_cost(edge),
            Costing::Distance(w) => w.edge_cost(edge),
            Costing::Profile(w) => w.edge_cost(edge),
        }
    }

    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        match self {
            Costing::Time(w) => w.turn_cost(from, to),
            Costing::Distance(w) => w.turn_cost(from, to),
            Costing::Profile(w) => w.turn_cost(from, to),
        }
    }
}

/// A costing with the cache key of its customized metric.
pub struct KeyedCosting<'a> {
    pub kind: CandidateKind,
    /// The kind's costing with the request's excluded classes closed.
    pub costing: Excluding<'a, Costing<'a>>,
    /// Names the costing exactly: two costings with one key weigh every edge alike.
    pub metric_key: String,
    /// Kept in the cache whatever its size (time and distance serve every request).
    pub pinned: bool,
}

/// What one request's costings are made from.
pub struct CostingFactory<'a> {
    pub graph: &'a RoadGraph,
    pub turns: &'a TurnTable,
    pub profile: &'a EnergyProfile,
    /// Names the vehicle and driver `profile` was built for.
    pub profile_id: &'a str,
    pub policy: SignalPolicy,
    /// Money per Wh of source energy and per second, with the `cost` objective.
    pub money: Option<(f64, f64)>,
    /// Classes the request keeps off: each exclusion is a metric of its own (cached
    /// under the kind's key with ` exclude=<classes>`, never pinned).
    pub exclude: Exclude,
}

impl<'a> CostingFactory<'a> {
    /// The costing `kind` searches on; `None` for a kind without a search of its own
    /// (alternatives), or `Cost` without money rates.
    pub fn costing(&self, kind: CandidateKind) -> Option<KeyedCosting<'a>> {
        let profile = |cost| ProfileWeighting {
            graph: self.graph,
            turns: self.turns,
            profile: self.profile,
            policy: self.policy,
            cost,
        };
        let (costing, metric_key, pinned) = match kind {
            CandidateKind::Fastest => (
                Costing::Time(time_weighting(self.graph, self.turns)),
                TIME_METRIC.to_string(),
                true,
            ),
            CandidateKind::Shortest => (
                Costing::Distance(DistanceWeighting { graph: self.graph }),
                DISTANCE_METRIC.to_string(),
                true,
            ),
            CandidateKind::Energy => (
                Costing::Profile(profile(ProfileCost::Energy)),
                format!("energy {} {:?}", self.profile_id, self.policy),
                false,
            ),
            CandidateKind::Cost => {
                let (per_wh, per_s) = self.money?;
                (
                    Costing::Profile(profile(ProfileCost::Money { per_wh, per_s })),
                    format!(
                        "money {} {:?} {per_wh:e} {per_s:e}",
                        self.profile_id, self.policy
                    ),
                    false,
                )
            }
            CandidateKind::Alternative => return None,
        };
        let (metric_key, pinned) = if self.exclude.is_empty() {
            (metric_key, pinned)
        } else {
            (
                format!("{metric_key} exclude={}", self.exclude.key()),
                false,
            )
        };
        Some(KeyedCosting {
            kind,
            costing: Excluding::new(self.graph, self.exclude, costing),
            metric_key,
            pinned,
        })
    }

    /// Every costing the request searches on, in [`SEARCHED_KINDS`] order.
    pub fn all(&self) -> Vec<KeyedCosting<'a>> {
        SEARCHED_KINDS
            .iter()
            .filter_map(|&kind| self.costing(kind))
            .collect()
    }
}

/// The free-flow time weighting of a graph.
pub fn time_weighting<'a>(graph: &'a RoadGraph, turns: &'a TurnTable) -> TimeWeighting<'a> {
    TimeWeighting { graph, turns }
}

/// The kind whose search answers `objective` (given whether money rates exist).
pub fn objective_kind(objective: &Objective, has_money: bool) -> CandidateKind {
    match objective {
        Objective::Time => CandidateKind::Fastest,
        Objective::Distance => CandidateKind::Shortest,
        Objective::Cost { .. } if has_money => CandidateKind::Cost,
        _ => CandidateKind::Energy,
    }
}

/// Money per Wh of source energy and per second, for the `cost` objective.
pub fn money_rates(vehicle: &Vehicle, objective: &Objective) -> Option<(f64, f64)> {
    let Objective::Cost {
        price_per_kwh,
        price_per_litre,
        value_of_time_per_hour,
    } = *objective
    else {
        return None;
    };
    let per_wh = match &vehicle.powertrain {
        // Paid at the wall: AC = DC / charger efficiency.
        Powertrain::Electric(e) => price_per_kwh / 1000.0 / e.charger_efficiency,
        Powertrain::Combustion(c) => price_per_litre / c.fuel_energy_wh_per_l,
    };
    Some((per_wh, value_of_time_per_hour / 3600.0))
}

/// `inner` with the edges of the excluded classes closed: no turn leads onto them, so the
/// hierarchy customized with it routes around them (or finds no route).
pub struct Excluding<'a, W> {
    inner: W,
    graph: &'a RoadGraph,
    exclude: Exclude,
}

impl<'a, W: Weighting> Excluding<'a, W> {
    pub fn new(graph: &'a RoadGraph, exclude: Exclude, inner: W) -> Self {
        Self {
            inner,
            graph,
            exclude,
        }
    }

    fn closed(&self, edge: u32) -> bool {
        !self.exclude.is_empty() && self.exclude.excludes(self.graph, edge)
    }
}

impl<W: Weighting> Weighting for Excluding<'_, W> {
    fn edge_cost(&self, edge: u32) -> f64 {
        if self.closed(edge) {
            f64::INFINITY
        } else {
            self.inner.edge_cost(edge)
        }
    }

    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        if self.closed(to) {
            None
        } else {
            self.inner.turn_cost(from, to)
        }
    }
}
