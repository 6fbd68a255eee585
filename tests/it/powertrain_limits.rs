//! Routes say where the synthesized drive asks more torque or power than the vehicle has
//! (issue 11, "feasibility"): none for the Volt on the flat test town, none for a car with
//! a tenth of its motor there either (its ramps keep within the motor's reserve), and
//! stretches where a car too feeble to creep up 15 % is driven anyway. On climbs the drive
//! slows to the steady speed the car can hold, in bends too.

use std::sync::Arc;

use axum::http::StatusCode;

use crate::common::{
    a, b, c, call, post_json, sloped_town, town_engine, town_state, typical, volt,
};
use ecoroute::powertrain::{EnergyAccumulator, Powertrain, Vehicle};
use ecoroute::routing::{Include, RouteEngine, RouteRequest};

/// The Volt with its motor's torque and power divided by these.
fn weakened(torque_by: f64, power_by: f64) -> Vehicle {
    let mut v = volt();
    if let Powertrain::Electric(e) = &mut v.powertrain {
        e.motor.max_torque_nm /= torque_by;
        e.motor.max_power_w /= power_by;
    }
    v
}

#[test]
fn a_weak_motor_is_reported_over_its_limits() {
    let engine = town_engine();
    let req = RouteRequest::new(vec![a(), c()], volt(), typical());
    let full = engine.route(&req).expect("a route").routes.remove(0);
    let limits = &full.powertrain_limits;
    assert_eq!(limits.stretch_count, 0, "{limits:?}");
    assert_eq!(limits.over_limit_s, 0.0);

    // A tenth of the motor on the flat town: the drive accelerates within it, slower.
    let req = RouteRequest::new(vec![a(), c()], weakened(10.0, 10.0), typical());
    let weak = engine.route(&req).expect("a route").routes.remove(0);
    println!(
        "weak Volt on the flat: {:.1} s against {:.1} s; {:?}",
        weak.duration_s, full.duration_s, weak.powertrain_limits
    );
    assert_eq!(weak.powertrain_limits.stretch_count, 0);
    assert!(weak.duration_s > full.duration_s + 5.0);

    // On 15 % climbs a car with a twentieth of the torque and a twelfth of the power
    // cannot even creep up them: driven at the walking-pace floor, and reported.
    let engine = RouteEngine::new(Arc::new(sloped_town(0.15))).expect("engine");
    let req = RouteRequest::new(vec![a(), b()], weakened(20.0, 12.0), typical());
    let route = &engine.route(&req).expect("a route").routes[0];
    let limits = &route.powertrain_limits;
    println!("feeble Volt on 15 %: {limits:?}");
    assert!(limits.stretch_count > 0, "{limits:?}");
    assert!(limits.over_limit_s > 0.0 && limits.over_limit_m > 0.0);
    assert!(limits.stretches.len() <= limits.stretch_count);
    let mut last_m = 0.0;
    for s in &limits.stretches {
        assert!(
            s.from_m >= last_m - 1e-6 && s.to_m > s.from_m,
            "{s:?} after {last_m}"
        );
        assert!(
            s.to_m <= route.distance_m + 1.0,
            "{s:?} beyond {}",
            route.distance_m
        );
        assert!(s.duration_s > 0.0);
        last_m = s.to_m;
    }
    let listed_s: f64 = limits.stretches.iter().map(|s| s.duration_s).sum();
    assert!(listed_s <= limits.over_limit_s + 1e-9);
}

#[tokio::test]
async fn routes_over_http_carry_the_limits() {
    let body = serde_json::json!({"origin": a(), "destination": c()});
    let answer = call(town_state(), post_json("/v1/routes", &body)).await;
    assert_eq!(answer.status, StatusCode::OK, "{}", answer.json());
    let json = answer.json();
    let limits = &json["routes"][0]["powertrain_limits"];
    assert_eq!(limits["stretch_count"], 0, "{limits}");
    assert_eq!(limits["over_limit_s"], 0.0, "{limits}");
    assert!(
        limits["stretches"].as_array().is_some_and(Vec::is_empty),
        "{limits}"
    );
}

#[test]
fn climbs_are_driven_no_faster_than_the_car_can_hold() {
    const GRADE: f64 = 0.15;
    let engine = RouteEngine::new(Arc::new(sloped_town(GRADE))).expect("engine");
    // A quarter of the Volt's power holds only about 10 m/s on 15 %, below the town's
    // limits.
    let weak = weakened(1.0, 4.0);
    let cap_mps = EnergyAccumulator::new(&weak)
        .expect("valid")
        .max_steady_speed_mps(GRADE, 40.0);
    assert!(cap_mps > 5.0 && cap_mps < 12.0, "{cap_mps}");
    let mut req = RouteRequest::new(vec![a(), b()], weak, typical());
    req.include = Include {
        speed_profile: true,
        ..Include::default()
    };
    let route = &engine.route(&req).expect("a route").routes[0];
    let fastest_mps = route
        .speed_profile
        .iter()
        .map(|p| p.v_mps)
        .fold(0.0, f64::max);
    println!(
        "15 % climbs, Volt at a quarter of its power: holds {cap_mps:.2} m/s, drive peaks at \
         {fastest_mps:.2} m/s over {:.0} m; {:?}",
        route.distance_m, route.powertrain_limits
    );
    assert!(fastest_mps <= cap_mps + 0.05, "{fastest_mps} > {cap_mps}");
    assert!(
        fastest_mps > 0.8 * cap_mps,
        "the drive should reach the cap: {fastest_mps}"
    );
    // The ramps back up to the cap after each bend keep within the reserve, and the
    // bends on the climb are driven at what the car holds through them: what is left over
    // the limits are a few steps of a second, against 81 s in 62 stretches when the
    // ramps took the driver's rate.
    assert!(
        route.powertrain_limits.over_limit_s < 5.0,
        "{:?} over {} s",
        route.powertrain_limits,
        route.duration_s
    );
}
