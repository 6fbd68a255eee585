//! Curves on the real malta graph (`../shared/osm/malta.osm.pbf`), found along whole roads:
//! the St Paul's Bay bypass bend (14.391, 35.943) is one corner of about 110° at R 70–110 m
//! on a route that drives it (measured 126° at R 71 m, the bend's vertices summed from
//! straight to straight), and no curve lies below a car's 5 m turning radius: 1.0 % are
//! driven at it (drawn at 5 m or tighter even with the lane's slack: service aisles,
//! street corners drawn with vertices a few metres apart; 2.0 % before the slack; the
//! issue's aim of 0.5 % is missed, see docs/model.md).
//! `-- --nocapture` prints the figures docs/model.md quotes.

use crate::common::{malta, malta_engine};
use ecoroute::powertrain::presets;
use ecoroute::routing::{CornerSource, RouteRequest};
use ecoroute::synth::drivers;

#[test]
fn malta_curves_the_st_pauls_bay_bend_and_no_floor() {
    let (g, summary) = (&malta().graph, &malta().summary);
    // Each road's curves once (a two-way road's twin edges mirror them), like the summary.
    let mut radii: Vec<f32> = Vec::new();
    for e in 0..g.num_edges() as u32 {
        let rev = g.edge_reverse[e as usize];
        if rev != ecoroute::graph::NO_EDGE && rev < e {
            continue;
        }
        radii.extend(g.edge_curves(e).iter().map(|c| c.radius_m));
    }
    let below_5 = radii.iter().filter(|&&r| r < 5.0 - 1e-3).count();
    let at_5 = radii.iter().filter(|&&r| (r - 5.0).abs() <= 1e-3).count();
    radii.sort_by(f32::total_cmp);
    eprintln!(
        "malta: {} curve pieces, {below_5} below 5 m, {at_5} at the 5 m turning radius ({:.2} %), median {:.0} m; summary {:?}",
        radii.len(),
        100.0 * at_5 as f64 / radii.len() as f64,
        radii[radii.len() / 2],
        summary.curves
    );
    assert_eq!(below_5, 0);
    assert!(
        (at_5 as f64) < 0.015 * radii.len() as f64,
        "{at_5} of {}",
        radii.len()
    );

    let engine = malta_engine();
    let vehicle = presets::get("volt-2013").unwrap_or_else(|| panic!("volt-2013"));
    let driver = drivers::get("typical").unwrap_or_else(|| panic!("typical"));
    // Along the bypass, 250 m either side of the bend, in both directions.
    let (a, b) = ([14.38911, 35.94445], [14.39333, 35.94571]);
    for (from, to) in [(a, b), (b, a)] {
        let mut req = RouteRequest::new(vec![from, to], vehicle.clone(), driver.clone());
        req.objective = ecoroute::routing::Objective::Time;
        let route = engine.route(&req).unwrap_or_else(|e| panic!("{e}"));
        let r = &route.routes[0];
        let near: Vec<_> = r
            .corners
            .iter()
            .filter(|c| {
                ecoroute::geometry::geodesy::haversine_m(c.lonlat, [14.391, 35.943]) < 120.0
                    && c.source == CornerSource::Curve
                    && c.angle_deg.abs() > 30.0
            })
            .collect();
        eprintln!(
            "{from:?} -> {to:?}: {:.0} m, corners near the bend: {near:?}",
            r.distance_m
        );
        assert_eq!(near.len(), 1, "{:?}", r.corners);
        let c = near[0];
        assert!((95.0..=130.0).contains(&c.angle_deg.abs()), "{c:?}");
        assert!((70.0..=110.0).contains(&c.radius_m), "{c:?}");
    }
}
