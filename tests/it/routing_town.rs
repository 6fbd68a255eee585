//! Routing on the hand-made test town (fixtures/osm/town.osm, layout in
//! fixtures/osm/README.md): energy-aware choices, alternatives, ferries, errors and
//! determinism.

use std::collections::HashSet;

use crate::common::{town, town_engine, town_graph};
use ecoroute::graph::RoadGraph;
use ecoroute::powertrain::presets;
use ecoroute::routing::{
    CandidateKind, Objective, RouteEngine, RouteRequest, RoutingError, ScoredRoute, SignalPolicy,
};
use ecoroute::synth::drivers;

const CURVY_LANE: i64 = 100;
const QUARRY_ROAD: i64 = 130;
const RING_ROAD: i64 = 131;

fn request(waypoints: Vec<[f64; 2]>, alternatives: usize) -> RouteRequest {
    let mut r = RouteRequest::new(
        waypoints,
        presets::get("volt-2013").expect("preset"),
        drivers::get("typical").expect("preset"),
    );
    r.alternatives = alternatives;
    r
}

fn uses_way(g: &RoadGraph, r: &ScoredRoute, way: i64) -> bool {
    r.edges.iter().any(|&e| g.edge_way_id[e as usize] == way)
}

fn shared_fraction(g: &RoadGraph, a: &ScoredRoute, b: &ScoredRoute) -> f64 {
    let other: HashSet<u32> = b.edges.iter().copied().collect();
    let len = |e: u32| f64::from(g.edge_length_m[e as usize]);
    let shared: f64 = a
        .edges
        .iter()
        .filter(|e| other.contains(e))
        .map(|&e| len(e))
        .sum();
    let total: f64 = a.edges.iter().map(|&e| len(e)).sum();
    shared / total
}

/// West Avenue just north of A to Harbour Road just east of B: Curvy Lane (2.26 km, three
/// all-way stops and a signalled crossing) is the fastest and shortest; the energy route
/// leaves it for a way without stops, a little longer.
#[test]
fn energy_route_avoids_the_curvy_stop_dense_lane() {
    let e = town_engine();
    let g = e.graph().clone();
    let resp = e
        .route(&request(vec![town(0.0, 20.0), town(2020.0, 0.0)], 2))
        .expect("routes");
    let best = &resp.routes[0];
    assert!(
        best.kinds.contains(&CandidateKind::Energy),
        "{:?}",
        best.kinds
    );
    assert!(
        !uses_way(&g, best, CURVY_LANE),
        "energy route takes Curvy Lane"
    );
    let fastest = resp
        .routes
        .iter()
        .find(|r| r.kinds.contains(&CandidateKind::Fastest))
        .expect("the fastest is among the routes");
    assert!(uses_way(&g, fastest, CURVY_LANE));
    assert!(fastest.stops_count >= 3.0, "{}", fastest.stops_count);
    // Slightly longer, clearly cheaper, and the saving is reported against the fastest.
    assert!(best.distance_m > fastest.distance_m);
    assert!(best.distance_m < 1.25 * fastest.distance_m);
    assert!(best.energy_wh < 0.9 * fastest.energy_wh);
    assert!(
        (best.savings_vs_fastest.energy_wh - (fastest.energy_wh - best.energy_wh)).abs() < 1e-6
    );
    assert!(
        best.savings_vs_fastest.duration_s < 0.0,
        "the energy route is slower"
    );
    assert_eq!(fastest.savings_vs_fastest.energy_wh, 0.0);
}

/// South Street to Dock Street through C and D: Quarry Road winds but Ring Road is four times as long: the energy route keeps
/// to Quarry Road.
#[test]
fn energy_route_keeps_the_winding_road_when_the_detour_is_too_long() {
    let e = town_engine();
    let g = e.graph().clone();
    let resp = e
        .route(&request(
            vec![town(1950.0, -300.0), town(2790.0, -285.0)],
            0,
        ))
        .expect("routes");
    assert_eq!(resp.routes.len(), 1);
    let best = &resp.routes[0];
    assert!(uses_way(&g, best, QUARRY_ROAD));
    assert!(!uses_way(&g, best, RING_ROAD));
    assert!(best.distance_m < 1500.0, "{}", best.distance_m);
}

#[test]
fn alternatives_differ_and_stay_within_the_stretch() {
    let e = town_engine();
    let g = e.graph().clone();
    let resp = e
        .route(&request(vec![town(0.0, 20.0), town(2020.0, 0.0)], 5))
        .expect("routes");
    assert!(resp.routes.len() >= 2, "{} routes", resp.routes.len());
    let best = resp.routes[0].objective_cost;
    for (i, r) in resp.routes.iter().enumerate() {
        assert!(r.objective_cost <= 1.4 * best + 1e-9);
        assert!(r.objective_cost >= best);
        for better in &resp.routes[..i] {
            let shared = shared_fraction(&g, r, better);
            assert!(shared <= 0.75 + 1e-9, "route {i} shares {shared:.2}");
        }
        // No loops: each directed edge at most once.
        let unique: HashSet<u32> = r.edges.iter().copied().collect();
        assert_eq!(unique.len(), r.edges.len());
        // The geometry runs from the snapped origin to the snapped destination.
        assert_eq!(r.geometry.first(), Some(&resp.waypoints[0].location_lonlat));
        assert_eq!(r.geometry.last(), Some(&resp.waypoints[1].location_lonlat));
    }
}

#[test]
fn same_input_gives_the_same_output() {
    let req = request(vec![town(0.0, 20.0), town(2020.0, 0.0)], 3);
    let a = RouteEngine::new(town_graph())
        .expect("engine")
        .route(&req)
        .expect("routes");
    let e = town_engine();
    let b = e.route(&req).expect("routes");
    let c = e.route(&req).expect("routes");
    assert_eq!(a, b);
    assert_eq!(b, c);
}

#[test]
fn signal_policies_order_time_and_energy() {
    let e = town_engine();
    let mut by_policy = Vec::new();
    for policy in [
        SignalPolicy::Best,
        SignalPolicy::Expected {
            stop_probability: 0.5,
        },
        SignalPolicy::Worst,
    ] {
        let mut req = request(vec![town(0.0, 320.0), town(2000.0, 320.0)], 0);
        req.objective = Objective::Time;
        req.signals = policy;
        let r = e.route(&req).expect("routes").routes.remove(0);
        by_policy.push(r);
    }
    // Straight Road has a signal at M: passing it is quicker and cheaper than stopping,
    // and the expectation lies between.
    let (best, exp, worst) = (&by_policy[0], &by_policy[1], &by_policy[2]);
    assert_eq!(best.edges, worst.edges);
    assert!(best.duration_s < exp.duration_s && exp.duration_s < worst.duration_s);
    assert!(best.energy_wh < exp.energy_wh && exp.energy_wh < worst.energy_wh);
    let mid = (best.energy_wh + worst.energy_wh) / 2.0;
    assert!((exp.energy_wh - mid).abs() < 1e-6 * mid);
}

#[test]
fn vias_split_legs_and_stop() {
    let e = town_engine();
    let req = request(
        vec![town(0.0, 20.0), town(1000.0, -300.0), town(2020.0, 0.0)],
        0,
    );
    let r = e.route(&req).expect("routes").routes.remove(0);
    assert_eq!(r.legs.len(), 2);
    let sum: f64 = r.legs.iter().map(|l| l.distance_m).sum();
    assert!((sum - r.distance_m).abs() < 1e-6);
    let t: f64 = r.legs.iter().map(|l| l.duration_s).sum();
    assert!((t - r.duration_s).abs() < 1e-6);
    assert!(
        r.stops
            .iter()
            .any(|s| s.kind == ecoroute::routing::StopKind::Waypoint)
    );
}

#[test]
fn the_island_is_reached_by_ferry() {
    let e = town_engine();
    let r = e
        .route(&request(vec![town(2020.0, 0.0), town(4200.0, -30.0)], 0))
        .expect("routes")
        .routes
        .remove(0);
    // The crossing takes 15 minutes; on board a battery car runs its accessories only.
    assert!(r.duration_s > 900.0, "{}", r.duration_s);
    assert!(r.breakdown["accessories_wh"] > 750.0 * 900.0 / 3600.0);
}

#[test]
fn bad_requests_give_clear_errors() {
    let e = town_engine();
    let a = town(0.0, 20.0);
    let err = |req: RouteRequest| e.route(&req).expect_err("must fail");
    assert!(matches!(
        err(request(vec![a, a], 0)),
        RoutingError::IdenticalWaypoints {
            from_index: 0,
            to_index: 1
        }
    ));
    assert!(matches!(
        err(request(vec![a, town(9000.0, 9000.0)], 0)),
        RoutingError::NoSegment { index: 1, .. }
    ));
    assert!(matches!(
        err(request(vec![a, [200.0, 50.0]], 0)),
        RoutingError::InvalidCoordinate { index: 1, .. }
    ));
    assert!(matches!(
        err(request(vec![a], 0)),
        RoutingError::TooFewWaypoints { got: 1 }
    ));
    assert!(matches!(
        err(request(vec![a, town(2020.0, 0.0)], 6)),
        RoutingError::TooManyAlternatives { .. }
    ));
    let mut bad_p = request(vec![a, town(2020.0, 0.0)], 0);
    bad_p.signals = SignalPolicy::Expected {
        stop_probability: 1.5,
    };
    assert!(matches!(err(bad_p), RoutingError::InvalidParameter { .. }));
}

#[test]
fn matrix_matches_routes_and_nearest_finds_roads() {
    let e = town_engine();
    let points = vec![town(0.0, 20.0), town(2020.0, 0.0), town(2800.0, -320.0)];
    let m = e
        .matrix(&ecoroute::routing::MatrixRequest {
            sources: points.clone(),
            destinations: points.clone(),
            vehicle: presets::get("volt-2013").expect("preset"),
            driver: drivers::get("typical").expect("preset"),
            snap_radius_m: 100.0,
            departure_soc: None,
        })
        .expect("matrix");
    assert_eq!(m.durations_s.len(), 3);
    for i in 0..3 {
        for j in 0..3 {
            let t = m.durations_s[i][j].expect("reachable");
            let d = m.distances_m[i][j].expect("reachable");
            let en = m.energies_wh[i][j].expect("reachable");
            if i == j {
                assert!(t < 1e-6 && d < 1e-6);
            } else {
                assert!(t > 0.0 && d > 0.0 && en > 0.0);
            }
        }
    }
    // The matrix distance is the time-fastest route's.
    let mut req = request(vec![points[0], points[1]], 0);
    req.objective = Objective::Time;
    let r = e.route(&req).expect("routes");
    let fastest = r
        .routes
        .iter()
        .find(|r| r.kinds.contains(&CandidateKind::Fastest));
    if let Some(f) = fastest {
        let d = m.distances_m[0][1].expect("reachable");
        assert!((f.distance_m - d).abs() < 1.0, "{} vs {d}", f.distance_m);
    }
    let near = e.nearest(points[0].into(), 2).expect("nearest");
    assert!(!near.is_empty() && near.len() <= 2);
    assert!(near[0].distance_m < 25.0);
}

/// The battery along the drive: a route the charge covers reports its lowest state of
/// charge; one it does not is `feasible: false` where it runs empty, never a negative
/// arrival charge.
#[test]
fn battery_limits_along_the_route() {
    let e = town_engine();
    let capacity_wh = match &presets::get("volt-2013").expect("preset").powertrain {
        ecoroute::powertrain::Powertrain::Electric(el) => el.battery.capacity_wh,
        ecoroute::powertrain::Powertrain::Combustion(_) => unreachable!("the Volt is electric"),
    };
    let mut req = request(vec![town(0.0, 20.0), town(2020.0, 0.0)], 0);
    req.departure_soc = Some(0.6);
    req.include.speed_profile = true;
    let full = e.route(&req).expect("routes");
    let r = &full.routes[0];
    let b = r
        .battery
        .as_ref()
        .expect("a battery car reports its battery");
    assert!(b.feasible && b.empty_at_m.is_none());
    let arrival = r.arrival_soc.expect("arrival soc");
    assert!((arrival - (0.6 - r.energy_wh / capacity_wh)).abs() < 1e-9);
    assert!(b.min_soc <= arrival + 1e-12 && b.min_soc < 0.6);
    assert!(b.min_soc_at_m > 0.0 && b.min_soc_at_m <= r.distance_m + 1e-6);
    let profile = &b.soc_profile;
    assert!(
        profile.len() as f64 >= r.distance_m / 400.0,
        "{} samples over {} m: {profile:?}",
        profile.len(),
        r.distance_m
    );
    assert!((profile.last().expect("samples").soc - arrival).abs() < 1e-9);
    assert!(profile.windows(2).all(|w| w[1].s_m > w[0].s_m));

    // A charge worth a third of the drive: the car stops a third of the way along.
    req.departure_soc = Some(r.energy_wh / capacity_wh / 3.0);
    let short = e.route(&req).expect("routes");
    let s = &short.routes[0];
    let sb = s.battery.as_ref().expect("battery");
    assert!(!sb.feasible);
    let empty = sb.empty_at_m.expect("runs empty");
    assert!(
        empty > 0.15 * s.distance_m && empty < 0.6 * s.distance_m,
        "{empty} of {}",
        s.distance_m
    );
    assert_eq!(s.arrival_soc, Some(0.0));
    assert_eq!(sb.min_soc, 0.0);
}
