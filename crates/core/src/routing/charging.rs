//! Charging stops: which stations to stop at, and how long to charge at each, so that the
//! total time (driving plus charging) is least and the battery stays above a floor.
//!
//! The search follows the charging-station-graph formulation of Baum, Dibbelt, Gemsa,
//! Wagner and Zündorf, "Shortest Feasible Paths with Charging Stops" (ACM SIGSPATIAL
//! 2015), simplified the way their paper's baseline is: the road network is reduced to a
//! complete graph on origin, stations and destination whose arcs carry the time and the
//! battery energy of the time-fastest road path between them (one CCH bucket table, see
//! [`super::cch::table`]), and a label-setting search runs over it with labels (time,
//! state of charge), settled in time order, a label dominated when an earlier settled one
//! at the same node left with at least as much charge. Where the paper keeps exact
//! piecewise-linear charging functions, the departure charge at a station here is
//! chosen from a grid ([`SOC_STEP`] and the request's target) plus the exact charge that
//! reaches the destination at the floor, so a plan is optimal up to that grid. The
//! charging time of each choice is the closed form of the vehicle's tapered curve
//! ([`crate::powertrain::ChargingCurve`]) capped by the station's power and the driver's.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::powertrain::ChargingCurve;

/// Departure charges a stop may aim at: every multiple of this up to the target.
pub const SOC_STEP: f64 = 0.05;
/// Default `target_soc`: most drivers stop fast charging at 80 %, where the taper begins
/// on most cars.
pub const DEFAULT_TARGET_SOC: f64 = 0.8;
/// Stations the plan looks at (those with the least detour over the straight line from
/// origin to destination first); keeps the station table below 100 000 cells.
pub const MAX_PLAN_STATIONS: usize = 300;

/// The request's charging options, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChargingOptions {
    /// The floor the charge must stay above at every stop and at the destination.
    pub min_soc: f64,
    /// The most a stop charges to.
    pub target_soc: f64,
    /// The driver's cap on the charging power (kW), on top of the station's and the car's.
    pub max_power_kw: Option<f64>,
}

/// Time and battery energy of the road path between two nodes of the station graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hop {
    pub time_s: f64,
    pub energy_wh: f64,
}

/// One planned stop: the station graph's node, and the charge on arrival and departure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedStop {
    pub node: usize,
    pub arrival_soc: f64,
    pub departure_soc: f64,
    pub charging_time_s: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub stops: Vec<PlannedStop>,
    /// Driving plus charging, by the hop times.
    pub total_time_s: f64,
    /// The charge at the destination.
    pub arrival_soc: f64,
}

/// The station graph: node 0 is the origin, the last node the destination, the others
/// stations with their power (kW).
pub struct StationGraph<'a> {
    /// `hops[i][j]`: from node `i` to node `j`, `None` when there is no road path.
    pub hops: &'a [Vec<Option<Hop>>],
    pub station_power_kw: &'a [f64],
    pub capacity_wh: f64,
    pub curve: &'a ChargingCurve,
}

#[derive(Debug, Clone, Copy)]
struct Label {
    node: usize,
    time_s: f64,
    /// Charge when leaving `node`.
    soc: f64,
    arrival_soc: f64,
    parent: Option<usize>,
}

impl StationGraph<'_> {
    fn charge_time_s(&self, node: usize, from: f64, to: f64, opts: &ChargingOptions) -> f64 {
        let station = self.station_power_kw.get(node).copied().unwrap_or(0.0);
        let limit = opts.max_power_kw.map_or(station, |cap| cap.min(station));
        self.curve.charge_time_s(self.capacity_wh, from, to, limit)
    }

    /// Departure charges worth trying at `node` after arriving with `arrival`.
    fn departure_choices(&self, node: usize, arrival: f64, opts: &ChargingOptions) -> Vec<f64> {
        let mut out = Vec::new();
        let mut level = SOC_STEP;
        while level < opts.target_soc - 1e-9 {
            if level > arrival + 1e-6 {
                out.push(level);
            }
            level += SOC_STEP;
        }
        if opts.target_soc > arrival + 1e-6 {
            out.push(opts.target_soc);
        }
        let dest = self.hops.len() - 1;
        if let Some(Some(h)) = self.hops[node].get(dest) {
            let need = opts.min_soc + h.energy_wh / self.capacity_wh;
            if need > arrival + 1e-6 && need < opts.target_soc {
                out.push(need);
            }
        }
        out
    }

    /// The least-time plan from the origin leaving with `departure_soc`, or `None` when no
    /// sequence of stations keeps the charge above `opts.min_soc`.
    pub fn plan(&self, departure_soc: f64, opts: &ChargingOptions) -> Option<Plan> {
        let n = self.hops.len();
        if n < 2 {
            return None;
        }
        let dest = n - 1;
        let mut labels: Vec<Label> = vec![Label {
            node: 0,
            time_s: 0.0,
            soc: departure_soc,
            arrival_soc: departure_soc,
            parent: None,
        }];
        // Non-negative times: their bit patterns order as the numbers do.
        let mut heap = BinaryHeap::new();
        heap.push(Reverse((0u64, 0usize)));
        let mut best_soc = vec![f64::NEG_INFINITY; n];
        while let Some(Reverse((_, li))) = heap.pop() {
            let label = labels[li];
            if label.soc <= best_soc[label.node] + 1e-9 {
                continue;
            }
            best_soc[label.node] = label.soc;
            if label.node == dest {
                return Some(self.unwind(&labels, li));
            }
            for (v, hop) in self.hops[label.node].iter().enumerate() {
                let Some(hop) = hop else { continue };
                if v == 0 || v == label.node {
                    continue;
                }
                // Regen past full is wasted.
                let arrival = (label.soc - hop.energy_wh / self.capacity_wh).min(1.0);
                if arrival < opts.min_soc - 1e-12 {
                    continue;
                }
                let t = label.time_s + hop.time_s;
                let mut push = |soc: f64, time_s: f64| {
                    if soc > best_soc[v] + 1e-9 {
                        labels.push(Label {
                            node: v,
                            time_s,
                            soc,
                            arrival_soc: arrival,
                            parent: Some(li),
                        });
                        heap.push(Reverse((time_s.max(0.0).to_bits(), labels.len() - 1)));
                    }
                };
                if v == dest {
                    push(arrival, t);
                    continue;
                }
                for soc in self.departure_choices(v, arrival, opts) {
                    let ct = self.charge_time_s(v, arrival, soc, opts);
                    if ct.is_finite() {
                        push(soc, t + ct);
                    }
                }
            }
        }
        None
    }

    fn unwind(&self, labels: &[Label], last: usize) -> Plan {
        let mut stops = Vec::new();
        let mut at = labels[last].parent;
        while let Some(i) = at {
            let l = labels[i];
            if let (Some(p), true) = (l.parent, l.node != 0) {
                let before = labels[p];
                let drive_s = self.hops[before.node][l.node].map_or(0.0, |h| h.time_s);
                stops.push(PlannedStop {
                    node: l.node,
                    arrival_soc: l.arrival_soc,
                    departure_soc: l.soc,
                    charging_time_s: (l.time_s - before.time_s - drive_s).max(0.0),
                });
            }
            at = l.parent;
        }
        stops.reverse();
        Plan {
            stops,
            total_time_s: labels[last].time_s,
            arrival_soc: labels[last].soc,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hop(time_s: f64, energy_wh: f64) -> Option<Hop> {
        Some(Hop { time_s, energy_wh })
    }

    const CURVE: ChargingCurve = ChargingCurve {
        max_power_kw: 50.0,
        knee_soc: 0.8,
        full_power_kw: 5.0,
    };

    /// Origin, a slow station 1 on the way, a fast station 2 a little off it, the
    /// destination; 10 kWh battery.
    fn hops() -> Vec<Vec<Option<Hop>>> {
        vec![
            vec![
                None,
                hop(600.0, 3000.0),
                hop(700.0, 3500.0),
                hop(1500.0, 9000.0),
            ],
            vec![
                hop(600.0, 3000.0),
                None,
                hop(200.0, 800.0),
                hop(900.0, 6000.0),
            ],
            vec![
                hop(700.0, 3500.0),
                hop(200.0, 800.0),
                None,
                hop(1000.0, 6500.0),
            ],
            vec![None, None, None, None],
        ]
    }

    #[test]
    fn a_trip_within_the_charge_needs_no_stop() {
        let h = hops();
        let g = StationGraph {
            hops: &h,
            station_power_kw: &[0.0, 7.0, 150.0, 0.0],
            capacity_wh: 10_000.0,
            curve: &CURVE,
        };
        let opts = ChargingOptions {
            min_soc: 0.05,
            target_soc: 0.8,
            max_power_kw: None,
        };
        let p = g.plan(1.0, &opts).unwrap();
        assert!(p.stops.is_empty());
        assert!((p.total_time_s - 1500.0).abs() < 1e-9);
        assert!((p.arrival_soc - 0.1).abs() < 1e-9);
    }

    #[test]
    fn the_fast_station_wins_and_charges_just_enough() {
        let h = hops();
        let g = StationGraph {
            hops: &h,
            station_power_kw: &[0.0, 7.0, 150.0, 0.0],
            capacity_wh: 10_000.0,
            curve: &CURVE,
        };
        let opts = ChargingOptions {
            min_soc: 0.05,
            target_soc: 0.8,
            max_power_kw: None,
        };
        let p = g.plan(0.5, &opts).unwrap();
        assert_eq!(p.stops.len(), 1, "{p:?}");
        let s = p.stops[0];
        assert_eq!(s.node, 2);
        assert!((s.arrival_soc - 0.15).abs() < 1e-9);
        // 6.5 kWh to the destination with 5 % left: leave with 70 %.
        assert!((s.departure_soc - 0.70).abs() < 1e-9, "{s:?}");
        // 5.5 kWh at 50 kW (the car's limit under the station's 150): 396 s.
        let want = 700.0 + 396.0 + 1000.0;
        assert!((p.total_time_s - want).abs() < 1e-6, "{}", p.total_time_s);
        assert!((s.charging_time_s - 396.0).abs() < 1e-6);
        // The driver's 7 kW cap makes the nearer station as good as the far one, and
        // slower overall.
        let capped = ChargingOptions {
            max_power_kw: Some(7.0),
            ..opts
        };
        let q = g.plan(0.5, &capped).unwrap();
        assert!(q.total_time_s > p.total_time_s + 1000.0);
    }

    #[test]
    fn without_a_reachable_station_there_is_no_plan() {
        let h = hops();
        let g = StationGraph {
            hops: &h,
            station_power_kw: &[0.0, 7.0, 150.0, 0.0],
            capacity_wh: 10_000.0,
            curve: &CURVE,
        };
        let opts = ChargingOptions {
            min_soc: 0.05,
            target_soc: 0.8,
            max_power_kw: None,
        };
        assert_eq!(g.plan(0.3, &opts), None);
    }
}

// --- On the road graph ----------------------------------------------------------------

use serde::Serialize;

use super::costing::TIME_METRIC;
use super::engine::{RouteEngine, SnapFilter, Snapped, invalid};
use super::score::{DriveMemo, ScoreContext, score_route_with};
use super::search::Endpoint;
use super::{CandidateKind, RouteRequest, RouteResponse, RoutingError, ScoredRoute};
use crate::geometry::geodesy::haversine_m;
use crate::graph::stations::MAX_STATION_SNAP_M;
use crate::powertrain::{EnergyAccumulator, Powertrain};

/// A charging stop of a planned route, as driven.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChargingStopReport {
    /// `node/<id>`, `way/<id>` (the extract) or `geojson:<id>` (a stations file).
    pub station_id: String,
    pub name: String,
    pub operator: String,
    /// Where the station is mapped, and where the route stops for it on the road.
    pub location: [f64; 2],
    pub road_location: [f64; 2],
    /// The station's power as planned with (kW), and whether the extract or file gave it.
    pub power_kw: f64,
    pub power_tagged: bool,
    /// Metres from the route's start.
    pub at_m: f64,
    pub arrival_soc: f64,
    pub departure_soc: f64,
    /// DC energy into the battery.
    pub energy_charged_wh: f64,
    pub charging_time_s: f64,
}

/// What charging did on a route (or why it could not be planned).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChargingReport {
    pub stops: Vec<ChargingStopReport>,
    /// Time spent charging; the route's `duration_s` is `driving_time_s` plus this.
    pub charging_time_s: f64,
    pub driving_time_s: f64,
    /// Stations the plan looked at.
    pub stations_considered: usize,
    /// Why no plan keeps the battery above `min_soc` (the route is then the ordinary one,
    /// usually not feasible).
    pub reason: Option<String>,
    /// The synthesized drive used more energy than the plan's estimates, so the plan was
    /// made again with every leg's energy scaled by the worst ratio seen.
    pub replanned: bool,
    /// The driven charge went below `min_soc` somewhere the plan kept above it (after
    /// the one re-plan): the route is still driven as planned and reported as it is.
    pub below_min_soc: bool,
}

/// The most times a plan is made (the first, and one re-plan on the real drive's
/// energies).
const PLAN_ROUNDS: usize = 2;

impl ChargingOptions {
    /// Checks the options' ranges; the errors name the field.
    pub fn validate(&self) -> Result<(), RoutingError> {
        if !(self.min_soc.is_finite() && (0.0..1.0).contains(&self.min_soc)) {
            return Err(invalid(
                "charging.min_soc",
                format!("{} is not in [0, 1)", self.min_soc),
            ));
        }
        if !(self.target_soc.is_finite()
            && self.target_soc > self.min_soc
            && self.target_soc <= 1.0)
        {
            return Err(invalid(
                "charging.target_soc",
                format!(
                    "{} is not above min_soc ({}) and at most 1",
                    self.target_soc, self.min_soc
                ),
            ));
        }
        if let Some(p) = self.max_power_kw
            && !(p.is_finite() && p > 0.0 && p <= 1000.0)
        {
            return Err(invalid(
                "charging.max_power_kw",
                format!("{p} is not in (0, 1000] kW"),
            ));
        }
        Ok(())
    }
}

impl RouteEngine {
    /// The least-time route from origin to destination with the charging stops it needs
    /// (see the module docs). One route: charging plans are not combined with
    /// alternatives or vias.
    pub fn route_with_charging(
        &self,
        req: &RouteRequest,
        opts: &ChargingOptions,
    ) -> Result<RouteResponse, RoutingError> {
        self.check_request(req)?;
        opts.validate()?;
        let Powertrain::Electric(electric) = &req.vehicle.powertrain else {
            return Err(invalid(
                "charging",
                format!(
                    "charging stops need a battery vehicle; {} burns fuel",
                    req.vehicle.name
                ),
            ));
        };
        if req.waypoints.len() != 2 {
            return Err(invalid(
                "charging",
                "charging stops are planned from an origin to a destination; vias are not supported with charging",
            ));
        }
        let departure_soc = req.departure_soc.unwrap_or(electric.battery.initial_soc);
        if departure_soc < opts.min_soc {
            return Err(invalid(
                "departure_soc",
                format!(
                    "{departure_soc} is below charging.min_soc ({})",
                    opts.min_soc
                ),
            ));
        }
        let capacity_wh = electric.battery.capacity_wh;
        let curve = electric.charging;
        let g = &**self.graph();
        let ends = self.snap_all(&req.waypoints, req.snap_radius_m, 0)?;
        let (o, d) = (
            ends[0].waypoint.location_lonlat,
            ends[1].waypoint.location_lonlat,
        );
        // The stations with the least detour over the straight line.
        let mut by_detour: Vec<(f64, usize)> = g
            .charging_stations
            .iter()
            .enumerate()
            .map(|(i, s)| {
                (
                    haversine_m(o, s.road_lonlat) + haversine_m(s.road_lonlat, d),
                    i,
                )
            })
            .collect();
        by_detour.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        by_detour.truncate(MAX_PLAN_STATIONS);
        let mut nodes: Vec<Snapped> = Vec::with_capacity(by_detour.len() + 2);
        let mut station_of_node: Vec<Option<usize>> = vec![None];
        let mut ends = ends.into_iter();
        if let Some(origin) = ends.next() {
            nodes.push(origin);
        }
        for &(_, i) in &by_detour {
            let s = &g.charging_stations[i];
            if let Ok(snapped) =
                self.snap_one(0, s.road_lonlat, MAX_STATION_SNAP_M, &SnapFilter::default())
            {
                nodes.push(snapped);
                station_of_node.push(Some(i));
            }
        }
        if let Some(destination) = ends.next() {
            nodes.push(destination);
        }
        station_of_node.push(None);
        let sets: Vec<Vec<Endpoint>> = nodes.iter().map(|n| n.endpoints.clone()).collect();
        let table =
            self.fastest_table(&req.vehicle, &req.driver, req.exclude, &sets, sets.clone())?;
        let power: Vec<f64> = station_of_node
            .iter()
            .map(|s| s.map_or(0.0, |i| g.charging_stations[i].planning_power_kw()))
            .collect();
        let stations_considered = nodes.len() - 2;
        let last = nodes.len() - 1;

        let mut scale = 1.0;
        let mut replanned = false;
        for round in 0..PLAN_ROUNDS {
            let hops: Vec<Vec<Option<Hop>>> = table
                .iter()
                .enumerate()
                .map(|(i, row)| {
                    row.iter()
                        .enumerate()
                        .map(|(j, c)| {
                            c.filter(|_| i != j).map(|(t, _, e)| Hop {
                                time_s: t,
                                energy_wh: if e > 0.0 { e * scale } else { e },
                            })
                        })
                        .collect()
                })
                .collect();
            let sg = StationGraph {
                hops: &hops,
                station_power_kw: &power,
                capacity_wh,
                curve: &curve,
            };
            let Some(plan) = sg.plan(departure_soc, opts) else {
                let direct = hops[0][last].map(|h| h.energy_wh);
                let reason = no_plan_reason(
                    direct,
                    departure_soc,
                    opts,
                    capacity_wh,
                    stations_considered,
                );
                return self.ordinary_with_report(
                    req,
                    stations_considered,
                    Some(reason),
                    replanned,
                );
            };
            if plan.stops.is_empty() {
                let mut response =
                    self.ordinary_with_report(req, stations_considered, None, replanned)?;
                let short = response
                    .routes
                    .first()
                    .and_then(|r| r.arrival_soc)
                    .is_some_and(|a| a < opts.min_soc - 1e-9);
                if short && round + 1 < PLAN_ROUNDS {
                    let real = response.routes.first().map_or(0.0, |r| r.energy_wh);
                    let planned = hops[0][last].map_or(0.0, |h| h.energy_wh);
                    scale *= worse_ratio(real, planned);
                    replanned = true;
                    continue;
                }
                if short {
                    for r in &mut response.routes {
                        if let Some(c) = r.charging.as_mut() {
                            c.below_min_soc = true;
                        }
                    }
                }
                return Ok(response);
            }
            let mut chain: Vec<&Snapped> = vec![&nodes[0]];
            chain.extend(plan.stops.iter().map(|s| &nodes[s.node]));
            chain.push(&nodes[last]);
            let mut charge_at: Vec<Option<f64>> = vec![None];
            charge_at.extend(plan.stops.iter().map(|s| Some(s.departure_soc)));
            charge_at.push(None);
            let route = self.drive_plan(req, departure_soc, &chain, &charge_at)?;
            // Where the drive and the plan disagree: the leg energies the plan assumed.
            let mut planned_legs = Vec::with_capacity(chain.len() - 1);
            let mut from = 0;
            for s in plan.stops.iter().map(|s| s.node).chain([last]) {
                planned_legs.push(hops[from][s].map_or(0.0, |h| h.energy_wh));
                from = s;
            }
            let battery = route.battery.clone();
            let arrivals: Vec<f64> = battery
                .as_ref()
                .map(|b| {
                    b.charges
                        .iter()
                        .map(|c| c.arrival_soc)
                        .chain([b.arrival_soc])
                        .collect()
                })
                .unwrap_or_default();
            let short = arrivals.iter().any(|&a| a < opts.min_soc - 1e-9)
                || battery.as_ref().is_some_and(|b| !b.feasible);
            if short && round + 1 < PLAN_ROUNDS {
                let ratio = route
                    .legs
                    .iter()
                    .zip(&planned_legs)
                    .map(|(leg, &p)| worse_ratio(leg.energy_wh, p))
                    .fold(1.0, f64::max);
                scale *= ratio.max(1.02);
                replanned = true;
                continue;
            }
            let report = self.stops_report(
                &route,
                &plan,
                &nodes,
                &station_of_node,
                &charge_at,
                (capacity_wh, &curve, opts),
                (stations_considered, replanned, short),
            );
            let mut route = route;
            route.duration_s += report.charging_time_s;
            route.objective_cost = route.duration_s;
            route.charging = Some(report);
            let waypoints = chain.iter().map(|s| s.waypoint).collect();
            return Ok(RouteResponse {
                routes: vec![route],
                waypoints,
            });
        }
        // Every round returns or re-plans; the last one always returns.
        Err(RoutingError::Scoring {
            reason: "the charging plan did not settle".into(),
        })
    }

    /// The route as it would be without charging, with a report saying so.
    fn ordinary_with_report(
        &self,
        req: &RouteRequest,
        stations_considered: usize,
        reason: Option<String>,
        replanned: bool,
    ) -> Result<RouteResponse, RoutingError> {
        let mut response = self.route(req)?;
        for r in &mut response.routes {
            r.charging = Some(ChargingReport {
                stops: Vec::new(),
                charging_time_s: 0.0,
                driving_time_s: r.duration_s,
                stations_considered,
                reason: reason.clone(),
                replanned,
                below_min_soc: false,
            });
        }
        Ok(response)
    }

    /// Drives the chain origin → stations → destination on the time-fastest legs,
    /// charging at each station to `charge_at`.
    fn drive_plan(
        &self,
        req: &RouteRequest,
        departure_soc: f64,
        chain: &[&Snapped],
        charge_at: &[Option<f64>],
    ) -> Result<ScoredRoute, RoutingError> {
        let time_w = self.fastest_weighting();
        let time_m = self.metric(TIME_METRIC, true, &time_w);
        let owned: Vec<Snapped> = chain.iter().map(|s| (*s).clone()).collect();
        let legs =
            self.with_space(|space| self.legs_under((&time_m, &time_w), &owned, space, false))?;
        let fresh = EnergyAccumulator::with_initial_soc(&req.vehicle, departure_soc)
            .map_err(|e| invalid("vehicle", e.to_string()))?;
        let waypoints: Vec<_> = owned.iter().map(|s| s.waypoint).collect();
        let ctx = ScoreContext {
            graph: self.graph(),
            vehicle: &req.vehicle,
            driver: &req.driver,
            fresh: &fresh,
            departure_soc,
            policy: req.signals,
            include: req.include,
            profile_interval_s: req.profile_interval_s,
            charge_at,
        };
        let mut route = score_route_with(&ctx, &legs, &waypoints, &DriveMemo::default())?;
        route.kinds = vec![CandidateKind::Fastest];
        Ok(route)
    }

    /// The stops as driven: the charge on arrival from the synthesized drive, the
    /// charging time from the curve for that charge up to the plan's departure charge.
    #[allow(clippy::too_many_arguments)]
    fn stops_report(
        &self,
        route: &ScoredRoute,
        plan: &Plan,
        nodes: &[Snapped],
        station_of_node: &[Option<usize>],
        charge_at: &[Option<f64>],
        (capacity_wh, curve, opts): (f64, &ChargingCurve, &ChargingOptions),
        (stations_considered, replanned, short): (usize, bool, bool),
    ) -> ChargingReport {
        let g = &**self.graph();
        let charges = route
            .battery
            .as_ref()
            .map(|b| b.charges.clone())
            .unwrap_or_default();
        let mut stops = Vec::with_capacity(plan.stops.len());
        let mut at_m = 0.0;
        for (k, p) in plan.stops.iter().enumerate() {
            at_m += route.legs.get(k).map_or(0.0, |l| l.distance_m);
            let Some(i) = station_of_node[p.node] else {
                continue;
            };
            let s = &g.charging_stations[i];
            let power_kw = s.planning_power_kw();
            let limit = opts.max_power_kw.map_or(power_kw, |c| c.min(power_kw));
            // A stranded drive records no charge: the plan's figures stand in.
            let (arrival, departure) = charges.get(k).map_or(
                (p.arrival_soc, charge_at[k + 1].unwrap_or(p.departure_soc)),
                |c| (c.arrival_soc, c.departure_soc),
            );
            stops.push(ChargingStopReport {
                station_id: g.string(s.id).to_string(),
                name: g.string(s.name).to_string(),
                operator: g.string(s.operator).to_string(),
                location: s.lonlat,
                road_location: nodes[p.node].waypoint.location_lonlat,
                power_kw,
                power_tagged: s.power_kw > 0.0,
                at_m,
                arrival_soc: arrival,
                departure_soc: departure,
                energy_charged_wh: (departure - arrival).max(0.0) * capacity_wh,
                charging_time_s: curve.charge_time_s(capacity_wh, arrival, departure, limit),
            });
        }
        let charging_time_s = stops.iter().map(|s| s.charging_time_s).sum();
        ChargingReport {
            stops,
            charging_time_s,
            driving_time_s: route.duration_s,
            stations_considered,
            reason: None,
            replanned,
            below_min_soc: short,
        }
    }
}

/// real / planned when the drive used more than planned (at least 1).
fn worse_ratio(real_wh: f64, planned_wh: f64) -> f64 {
    if planned_wh > 1.0 && real_wh > planned_wh {
        real_wh / planned_wh
    } else {
        1.0
    }
}

fn no_plan_reason(
    direct_wh: Option<f64>,
    departure_soc: f64,
    opts: &ChargingOptions,
    capacity_wh: f64,
    stations: usize,
) -> String {
    let usable = (departure_soc - opts.min_soc) * capacity_wh;
    let need = direct_wh.map_or_else(
        || "the destination".to_string(),
        |e| format!("the direct route needs about {e:.0} Wh"),
    );
    if stations == 0 {
        format!(
            "no charging plan: {need}, the battery has {usable:.0} Wh above min_soc {}, and the graph has no charging station near the route (add some with --charging-stations FILE)",
            opts.min_soc
        )
    } else {
        format!(
            "no charging plan: {need}, the battery has {usable:.0} Wh above min_soc {}, and none of the {stations} charging stations considered can be reached and charged at on the way",
            opts.min_soc
        )
    }
}
