//! Energy and time isochrones: the area a vehicle reaches from an origin within budgets.
//!
//! Each budget is one search of [`super::reach`] (an energy budget is a floor of the
//! battery all along the way, so a smaller budget is not a cut of a larger one's labels:
//! a path over a hill the smaller budget cannot climb is pruned, not just shortened).
//!
//! # The outline
//! The polygon is the concave hull (the `geo` crate's port of mapbox's concaveman) of
//! the points of the road reached: every shape point of each edge driven whole within
//! the budget, and the point part-way along an edge where the budget runs out
//! (interpolated linearly in energy or time along it). The points are projected to
//! metres around the origin first, so the hull's `length_threshold` is a distance
//! ([`HULL_MIN_EDGE_M`]): the outline follows the reached roads, drilling in between
//! them wherever a gap is wider than about that, so valleys and bays not reached stay
//! outside. One outer ring per budget, no holes; the area is geodesic.

use geo::{ConcaveHull, Coord, GeodesicArea, LineString, MultiPoint, Point, Polygon};

use crate::graph::{NO_EDGE, RoadGraph};
use crate::powertrain::{Powertrain, Vehicle};
use crate::synth::Driver;

use super::engine::RouteEngine;
use super::error::RoutingError;
use super::reach::{Reach, ReachLimits, ReachMetric, ReachedEdge, reach, reach_excluding};
use super::score::cut_shape;
use super::search::Endpoint;
use super::types::{Exclude, SignalPolicy, SnappedWaypoint};
use super::weights::{ProfileCost, ProfileWeighting};

/// The most budgets of one request (energy and time together).
pub const MAX_BUDGETS: usize = 10;
/// Hull edges shorter than this are not drilled into.
pub const HULL_MIN_EDGE_M: f64 = 150.0;
/// Reached points closer than this are one point for the hull.
const POINT_GRID_M: f64 = 20.0;
/// Mean Earth radius (m), for the local projection.
const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// One budget: energy in Wh or time in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    EnergyWh(f64),
    TimeS(f64),
}

#[derive(Debug, Clone)]
pub struct IsochroneRequest {
    pub origin: [f64; 2],
    pub vehicle: Vehicle,
    pub driver: Driver,
    /// State of charge at departure; the vehicle's when `None`.
    pub departure_soc: Option<f64>,
    /// The floor the state of charge may not cross on the way (battery cars).
    pub min_soc: f64,
    /// Energy budgets (Wh). With none and no time budget, a battery car gets one: the
    /// charge down to `min_soc`.
    pub budgets_wh: Vec<f64>,
    pub budgets_s: Vec<f64>,
    pub signals: SignalPolicy,
    pub snap_radius_m: f64,
    /// Return the reached edges with their energy.
    pub include_edges: bool,
}

/// The area of one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct IsochroneArea {
    pub budget: Budget,
    /// The outer ring, `[lon, lat]`, closed; empty when fewer than three points are reached.
    pub ring: Vec<[f64; 2]>,
    pub area_km2: f64,
    /// Directed edges driven whole within the budget.
    pub reachable_edges: usize,
}

/// An edge reached, with the least energy (or, for a time-only request, the fastest
/// path's) spent at its end.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeReach {
    pub edge: u32,
    pub geometry: Vec<[f64; 2]>,
    pub energy_wh: f64,
    pub duration_s: f64,
    /// State of charge at the edge's end (battery cars).
    pub soc: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct IsochroneResponse {
    pub origin: SnappedWaypoint,
    pub departure_soc: Option<f64>,
    /// In the request's order: energy budgets, then time budgets.
    pub areas: Vec<IsochroneArea>,
    pub edges: Vec<EdgeReach>,
}

fn invalid(field: &'static str, reason: String) -> RoutingError {
    RoutingError::InvalidParameter { field, reason }
}

/// Usable battery (Wh) of a battery car, infinite for a combustion car.
pub fn capacity_wh(vehicle: &Vehicle) -> f64 {
    match &vehicle.powertrain {
        Powertrain::Electric(e) => e.battery.capacity_wh,
        Powertrain::Combustion(_) => f64::INFINITY,
    }
}

fn check_budgets(req: &IsochroneRequest) -> Result<(), RoutingError> {
    if req.budgets_wh.len() + req.budgets_s.len() > MAX_BUDGETS {
        return Err(invalid(
            "budgets",
            format!("at most {MAX_BUDGETS} budgets (energy and time together)"),
        ));
    }
    for (field, list) in [
        ("budgets_wh", &req.budgets_wh),
        ("budgets_s", &req.budgets_s),
    ] {
        if let Some(b) = list.iter().find(|b| !(b.is_finite() && **b > 0.0)) {
            return Err(invalid(field, format!("{b} is not a positive number")));
        }
    }
    if !(req.min_soc.is_finite() && (0.0..1.0).contains(&req.min_soc)) {
        return Err(invalid(
            "min_soc",
            format!("{} is not in [0, 1)", req.min_soc),
        ));
    }
    Ok(())
}

/// Projects `[lon, lat]` to metres east and north of `origin` (equirectangular: exact
/// enough over the tens of kilometres a charge reaches for a hull and a grid).
struct Local {
    lon0: f64,
    lat0: f64,
    m_per_deg_lon: f64,
    m_per_deg_lat: f64,
}

impl Local {
    fn new(origin: [f64; 2]) -> Self {
        let m_per_deg_lat = EARTH_RADIUS_M.to_radians() * 1.0;
        Self {
            lon0: origin[0],
            lat0: origin[1],
            m_per_deg_lon: m_per_deg_lat * origin[1].to_radians().cos(),
            m_per_deg_lat,
        }
    }

    fn to_m(&self, p: [f64; 2]) -> Coord<f64> {
        Coord {
            x: (p[0] - self.lon0) * self.m_per_deg_lon,
            y: (p[1] - self.lat0) * self.m_per_deg_lat,
        }
    }

    fn to_lonlat(&self, c: Coord<f64>) -> [f64; 2] {
        [
            self.lon0 + c.x / self.m_per_deg_lon,
            self.lat0 + c.y / self.m_per_deg_lat,
        ]
    }
}

/// Of an edge entered at `entry` and left at `exit` (energy or time), the part driven
/// within `budget`, as a fraction of its length.
fn driven_fraction(entry: f64, exit: f64, budget: f64) -> f64 {
    if exit <= budget {
        1.0
    } else if exit > entry {
        ((budget - entry) / (exit - entry)).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The points of the road reached within `budget` (see the module docs).
fn reached_points(graph: &RoadGraph, found: &Reach, budget: Budget) -> (Vec<[f64; 2]>, usize) {
    let mut points = Vec::new();
    let mut whole = 0;
    let span = |r: &ReachedEdge| match budget {
        Budget::EnergyWh(b) => (r.entry_wh, r.exit_wh, b),
        Budget::TimeS(b) => (r.entry_s, r.exit_s, b),
    };
    for r in found.edges.iter().chain(&found.frontier) {
        let (entry, exit, b) = span(r);
        if entry > b {
            continue;
        }
        let fraction = driven_fraction(entry, exit, b);
        let shape = graph.edge_shape(r.edge);
        if fraction >= 1.0 {
            whole += 1;
            points.extend_from_slice(shape);
        } else {
            let len = f64::from(graph.edge_length_m[r.edge as usize]);
            points.extend(cut_shape(shape, 0.0, fraction * len));
        }
    }
    (points, whole)
}

/// The concave hull of `points` (module docs): a closed `[lon, lat]` ring and its area.
fn outline(points: &[[f64; 2]], local: &Local) -> (Vec<[f64; 2]>, f64) {
    let mut cells: Vec<(i64, i64)> = Vec::with_capacity(points.len());
    let mut coords = Vec::with_capacity(points.len());
    for &p in points {
        let c = local.to_m(p);
        cells.push((
            (c.x / POINT_GRID_M).round() as i64,
            (c.y / POINT_GRID_M).round() as i64,
        ));
    }
    cells.sort_unstable();
    cells.dedup();
    coords.extend(
        cells
            .iter()
            .map(|&(x, y)| Point::new(x as f64 * POINT_GRID_M, y as f64 * POINT_GRID_M)),
    );
    if coords.len() < 3 {
        return (Vec::new(), 0.0);
    }
    let hull =
        MultiPoint::new(coords).concave_hull_with_options(geo::concave_hull::ConcaveHullOptions {
            concavity: 2.0,
            length_threshold: HULL_MIN_EDGE_M,
        });
    let ring: Vec<[f64; 2]> = hull
        .exterior()
        .0
        .iter()
        .map(|&c| local.to_lonlat(c))
        .collect();
    let polygon = Polygon::new(
        LineString::from(ring.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>()),
        Vec::new(),
    );
    (ring, polygon.geodesic_area_unsigned() / 1e6)
}

impl RouteEngine {
    /// The areas reachable from `req.origin` within each budget (see the module docs).
    pub fn isochrones(&self, req: &IsochroneRequest) -> Result<IsochroneResponse, RoutingError> {
        check_budgets(req)?;
        let (origin, sources) = self.snap_point(0, req.origin, req.snap_radius_m)?;
        let profile = self.profile(&req.vehicle, &req.driver)?;
        let capacity_wh = capacity_wh(&req.vehicle);
        let departure_soc = match &req.vehicle.powertrain {
            Powertrain::Electric(e) => {
                let soc = req.departure_soc.unwrap_or(e.battery.initial_soc);
                if !(soc.is_finite() && soc > 0.0 && soc <= 1.0) {
                    return Err(invalid("departure_soc", format!("{soc} is not in (0, 1]")));
                }
                Some(soc)
            }
            Powertrain::Combustion(_) => None,
        };
        let mut budgets: Vec<Budget> = req
            .budgets_wh
            .iter()
            .map(|&b| Budget::EnergyWh(b))
            .collect();
        budgets.extend(req.budgets_s.iter().map(|&b| Budget::TimeS(b)));
        if budgets.is_empty() {
            match departure_soc {
                Some(soc) if soc > req.min_soc => {
                    budgets.push(Budget::EnergyWh((soc - req.min_soc) * capacity_wh));
                }
                _ => {
                    return Err(invalid(
                        "budgets_wh",
                        "give budgets_wh or budgets_s (a combustion car, or a departure charge \
                         at the floor, has no battery budget)"
                            .to_string(),
                    ));
                }
            }
        }
        let graph = &**self.graph();
        let w = ProfileWeighting {
            graph,
            turns: self.turn_table(),
            profile: &profile,
            policy: req.signals,
            cost: ProfileCost::Energy,
        };
        let limits = |budget: Budget| ReachLimits {
            capacity_wh,
            departure_soc: departure_soc.unwrap_or(1.0),
            min_soc: req.min_soc,
            budget_wh: match budget {
                Budget::EnergyWh(b) => b,
                Budget::TimeS(_) => f64::INFINITY,
            },
            budget_s: match budget {
                Budget::EnergyWh(_) => f64::INFINITY,
                Budget::TimeS(b) => b,
            },
        };
        let local = Local::new(origin.location_lonlat);
        let mut areas = Vec::with_capacity(budgets.len());
        let mut widest: Option<(Budget, Reach)> = None;
        for &budget in &budgets {
            let metric = match budget {
                Budget::EnergyWh(_) => ReachMetric::Energy,
                Budget::TimeS(_) => ReachMetric::Time,
            };
            let found =
                self.with_reach_space(|space| reach(&w, space, &sources, limits(budget), metric));
            let (points, whole) = reached_points(graph, &found, budget);
            let (ring, area_km2) = outline(&points, &local);
            areas.push(IsochroneArea {
                budget,
                ring,
                area_km2,
                reachable_edges: whole,
            });
            // The edges come from the largest energy budget (or time budget without one).
            let wider = match (&widest, budget) {
                (None, _) => true,
                (Some((Budget::EnergyWh(a), _)), Budget::EnergyWh(b)) => b > *a,
                (Some((Budget::TimeS(_), _)), Budget::EnergyWh(_)) => true,
                (Some((Budget::TimeS(a), _)), Budget::TimeS(b)) => b > *a,
                (Some((Budget::EnergyWh(_), _)), Budget::TimeS(_)) => false,
            };
            if req.include_edges && wider {
                widest = Some((budget, found));
            }
        }
        let edges = widest
            .map(|(_, found)| {
                found
                    .edges
                    .iter()
                    .map(|r| EdgeReach {
                        edge: r.edge,
                        geometry: graph.edge_shape(r.edge).to_vec(),
                        energy_wh: r.exit_wh,
                        duration_s: r.exit_s,
                        soc: departure_soc.map(|soc| soc - r.exit_wh / capacity_wh),
                    })
                    .collect()
            })
            .unwrap_or_default();
        Ok(IsochroneResponse {
            origin,
            departure_soc,
            areas,
            edges,
        })
    }

    /// For each target set, whether some path from `sources` reaches it with the battery
    /// inside its limits all the way (floor `min_soc`, regen capped at full), leaving at
    /// `departure_soc`. One reach search on the energy weights under `policy`.
    pub fn reachable_targets(
        &self,
        vehicle: &Vehicle,
        driver: &Driver,
        exclude: Exclude,
        (departure_soc, min_soc): (f64, f64),
        sources: &[Endpoint],
        targets: &[Vec<Endpoint>],
    ) -> Result<Vec<bool>, RoutingError> {
        let profile = self.profile(vehicle, driver)?;
        let graph = &**self.graph();
        let w = ProfileWeighting {
            graph,
            turns: self.turn_table(),
            profile: &profile,
            policy: SignalPolicy::default(),
            cost: ProfileCost::Energy,
        };
        let limits = ReachLimits {
            capacity_wh: capacity_wh(vehicle),
            departure_soc,
            min_soc,
            budget_wh: f64::INFINITY,
            budget_s: f64::INFINITY,
        };
        let found = self.with_reach_space(|space| {
            reach_excluding(&w, exclude, space, sources, limits, ReachMetric::Energy)
        });
        Ok(targets_reached(
            &found,
            sources,
            targets,
            limits.max_spent_wh(),
        ))
    }
}

/// Whether each target set has an endpoint the search reached within `max_spent_wh`:
/// on an edge driven whole, or part-way along one the limit falls on (the energy along
/// an edge taken as linear). On an origin edge the part ahead of the origin counts.
fn targets_reached(
    found: &Reach,
    sources: &[Endpoint],
    targets: &[Vec<Endpoint>],
    max_spent_wh: f64,
) -> Vec<bool> {
    let mut at: std::collections::HashMap<u32, &ReachedEdge> =
        found.frontier.iter().map(|r| (r.edge, r)).collect();
    at.extend(found.edges.iter().map(|r| (r.edge, r)));
    let reached = |t: &Endpoint| -> bool {
        let Some(r) = at.get(&t.edge) else {
            return false;
        };
        let share = if r.parent == NO_EDGE {
            match sources.iter().find(|s| s.edge == t.edge) {
                Some(s) if t.fraction >= s.fraction => {
                    (t.fraction - s.fraction) / (1.0 - s.fraction).max(1e-12)
                }
                _ => return false,
            }
        } else {
            t.fraction
        };
        r.entry_wh + share.clamp(0.0, 1.0) * (r.exit_wh - r.entry_wh) <= max_spent_wh
    };
    targets.iter().map(|set| set.iter().any(reached)).collect()
}
