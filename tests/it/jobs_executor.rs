//! The fleet executor's typed jobs on the town: a matrix job's rows are the engine's
//! matrix rows, its destinations snapped once and shared, and jobs snap with the HTTP
//! API's radius.

use crate::common;

use ecoroute::jobs::JobExecutor;
use ecoroute::jobs::executor::FleetExecutor;
use ecoroute::limits::Limits;
use ecoroute::routing::{MatrixRequest, RouteRequest};
use serde_json::json;

fn town_matrix(sources: Vec<[f64; 2]>, destinations: Vec<[f64; 2]>) -> MatrixRequest {
    MatrixRequest {
        sources,
        destinations,
        vehicle: common::volt(),
        driver: common::typical(),
        snap_radius_m: Limits::default().default_snap_radius_m,
        departure_soc: None,
    }
}

#[test]
fn matrix_rows_are_the_engines_and_share_a_destination_error() {
    let engine = common::town_engine();
    let exec = FleetExecutor::with_engine(engine.clone());
    let sources = vec![common::a(), common::n1()];
    let destinations = vec![common::b(), common::c()];
    let job = exec
        .prepare(
            "matrix",
            &json!({"sources": sources, "destinations": destinations}),
        )
        .expect("a matrix job");
    let direct = engine
        .matrix(&town_matrix(sources.clone(), destinations.clone()))
        .expect("the town's corners are routable");
    for row in 0..sources.len() {
        let got = job.execute_item(row as u64).expect("a row");
        assert_eq!(got["durations_s"], json!(direct.durations_s[row]), "{got}");
        assert_eq!(got["distances_m"], json!(direct.distances_m[row]), "{got}");
        assert_eq!(got["energies_wh"], json!(direct.energies_wh[row]), "{got}");
    }

    // A destination far from any road: every row carries the error one request of that
    // row would give, numbered the same way.
    let far = [0.0, 0.0];
    let job = exec
        .prepare(
            "matrix",
            &json!({"sources": sources, "destinations": [destinations[0], far]}),
        )
        .expect("a matrix job");
    for (row, &source) in sources.iter().enumerate() {
        let err = job
            .execute_item(row as u64)
            .expect_err("no road near the destination");
        let whole = engine
            .matrix(&town_matrix(vec![source], vec![destinations[0], far]))
            .expect_err("the same row in one request");
        assert_eq!(err, format!("sources[{row}]: {whole}"));
    }
    // A source far from any road gets its own error before the destination's.
    let job = exec
        .prepare(
            "matrix",
            &json!({"sources": [far], "destinations": [destinations[0], far]}),
        )
        .expect("a matrix job");
    let whole = engine
        .matrix(&town_matrix(vec![far], vec![destinations[0], far]))
        .expect_err("unsnappable");
    assert_eq!(job.execute_item(0), Err(format!("sources[0]: {whole}")));
}

#[test]
fn a_routes_job_snaps_as_the_http_api_does() {
    let engine = common::town_engine();
    // A point 150–450 m from the nearest road: past the library's 100 m, within the
    // service's 500 m.
    let off_road = (0..=40)
        .flat_map(|i| {
            (0..=20).map(move |j| common::town(f64::from(i) * 50.0, f64::from(j) * 50.0 - 500.0))
        })
        .find(|&point| {
            engine
                .nearest(point.into(), 1)
                .ok()
                .and_then(|near| near.first().map(|w| w.distance_m))
                .is_some_and(|d| (150.0..450.0).contains(&d))
        })
        .expect("a point 150-450 m off the town's roads");
    let destination = common::b();
    let library = RouteRequest::new(
        vec![off_road, destination],
        common::volt(),
        common::typical(),
    );
    assert!(
        engine.route(&library).is_err(),
        "beyond the library's radius"
    );
    let mut over_http = library.clone();
    over_http.snap_radius_m = Limits::default().default_snap_radius_m;
    let expected = engine.route(&over_http).expect("routes over HTTP");
    let job = FleetExecutor::with_engine(engine.clone())
        .prepare(
            "routes",
            &json!({"pairs": [{"origin": off_road, "destination": destination}]}),
        )
        .expect("a routes job");
    let got = job.execute_item(0).expect("routes as a job too");
    assert_eq!(
        got["energy_wh"].as_f64(),
        expected.routes.first().map(|best| best.energy_wh),
        "{got}"
    );
}
