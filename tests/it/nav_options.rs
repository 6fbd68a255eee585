//! OSRM's query options on the engine and over HTTP: `exclude`, `bearings`, `approaches`,
//! `continue_straight`, `snapping`, annotations that match the geometry, and the error of
//! a point whose nearest road is out of reach. The navigation town
//! (fixtures/osm/nav_town.osm, right-hand traffic) has a motorway; malta
//! (../shared/osm/malta.osm.pbf, read in place; © OpenStreetMap contributors, ODbL 1.0)
//! has the Gozo ferry.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use ecoroute::api::state::{AppState, Limits};
use ecoroute::geometry::geodesy::bearing_deg;
use ecoroute::ingest::{BuildOptions, build_from_xml};
use ecoroute::powertrain::presets;
use ecoroute::routing::steps::{StepRequest, route_steps};
use ecoroute::routing::{
    Approach, Bearing, Include, Objective, RouteEngine, RouteRequest, RoutingError,
    WaypointSnapping,
};
use ecoroute::synth::drivers;

use crate::common::{call, get, malta_engine, osrm_coords};

const NAV_TOWN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/osm/nav_town.osm");
const LON0: f64 = 12.0;
const LAT0: f64 = 45.0;

fn at(x_m: f64, y_m: f64) -> [f64; 2] {
    let m_per_deg_lat = 6_371_008.8_f64.to_radians();
    let m_per_deg_lon = m_per_deg_lat * LAT0.to_radians().cos();
    [LON0 + x_m / m_per_deg_lon, LAT0 + y_m / m_per_deg_lat]
}

fn nav_engine() -> Arc<RouteEngine> {
    static ENGINE: OnceLock<Arc<RouteEngine>> = OnceLock::new();
    ENGINE
        .get_or_init(|| {
            let (graph, _) = build_from_xml(Path::new(NAV_TOWN), &BuildOptions::default())
                .expect("nav town builds");
            Arc::new(RouteEngine::new(Arc::new(graph)).expect("engine"))
        })
        .clone()
}

fn request(points: Vec<[f64; 2]>) -> RouteRequest {
    let mut req = RouteRequest::new(
        points,
        presets::get("volt-2013").expect("preset"),
        drivers::get("typical").expect("preset"),
    );
    req.objective = Objective::Time;
    req
}

/// The heading of the edge a waypoint snapped to (the town's roads are straight).
fn start_heading(engine: &RouteEngine, req: &RouteRequest) -> f64 {
    let resp = engine.route(req).expect("route");
    let shape = engine.graph().edge_shape(resp.waypoints[0].edge);
    bearing_deg(shape[0], shape[shape.len() - 1])
}

fn near(heading: f64, want: f64) -> bool {
    let d = (heading - want).rem_euclid(360.0);
    d.min(360.0 - d) < 5.0
}

fn names_driven(engine: &RouteEngine, req: &RouteRequest) -> Vec<String> {
    let mut req = req.clone();
    req.include = Include {
        steps: true,
        ..Include::default()
    };
    let resp = engine.route(&req).expect("route");
    route_steps(
        engine.graph(),
        &resp.routes[0],
        &resp.waypoints,
        StepRequest::default(),
    )
    .into_iter()
    .flatten()
    .map(|s| s.name)
    .collect()
}

#[test]
fn exclude_motorway_routes_around_it() {
    let e = nav_engine();
    // Service Road to the exit ramp: the only way onto it is over the M1. Kept off the
    // motorway (and its links), the destination snaps to Service Road, 120 m away.
    let mut req = request(vec![at(-200.0, -300.0), at(472.0, -420.0)]);
    req.snap_radius_m = 200.0;
    let free = e.route(&req).expect("route").routes.remove(0);
    assert!(
        names_driven(&e, &req).iter().any(|n| n == "Coast Motorway"),
        "{:?}",
        names_driven(&e, &req)
    );
    req.exclude.motorway = true;
    let kept_off = e.route(&req).expect("route").routes.remove(0);
    let names = names_driven(&e, &req);
    assert!(!names.iter().any(|n| n == "Coast Motorway"), "{names:?}");
    assert!(names.iter().all(|n| n == "Service Road"), "{names:?}");
    assert!(
        (free.distance_m - kept_off.distance_m).abs() > 50.0,
        "{} vs {}",
        free.distance_m,
        kept_off.distance_m
    );
    // The exit ramp is a motorway link: excluded, nothing else lies within the radius.
    let mut to_ramp = request(vec![at(-200.0, -300.0), at(472.0, -420.0)]);
    to_ramp.exclude.motorway = true;
    to_ramp.snap_radius_m = 60.0;
    let err = e.route(&to_ramp).expect_err("the ramp is excluded");
    assert!(
        matches!(err, RoutingError::NoSegment { index: 1, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("exclude=motorway"), "{err}");
}

#[test]
fn bearings_pick_the_direction_of_the_start_edge() {
    let e = nav_engine();
    // Top Street runs east-west and is two-way.
    let points = vec![at(150.0, 300.0), at(0.0, 150.0)];
    let with = |value_deg: f64| {
        let mut req = request(points.clone());
        req.snapping = vec![
            WaypointSnapping {
                bearing: Some(Bearing {
                    value_deg,
                    range_deg: 30.0,
                }),
                approach: Approach::Unrestricted,
            },
            WaypointSnapping::default(),
        ];
        req
    };
    assert!(near(start_heading(&e, &with(90.0)), 90.0));
    assert!(near(start_heading(&e, &with(270.0)), 270.0));
    // Heading east, the route has to come back round: longer than setting off west.
    let east = e.route(&with(90.0)).expect("route").routes.remove(0);
    let west = e.route(&with(270.0)).expect("route").routes.remove(0);
    assert!(east.distance_m > west.distance_m + 100.0);
    // No road within the radius runs north there.
    let mut north = with(0.0);
    north.snap_radius_m = 100.0;
    let err = e.route(&north).expect_err("nothing runs north");
    assert!(err.to_string().contains("bearing 0,30"), "{err}");
}

#[test]
fn curb_approach_starts_with_the_point_on_the_kerb_side() {
    let e = nav_engine();
    // Right-hand traffic: north of Top Street the kerb side is that of westbound traffic.
    let curb = |y_m: f64| {
        let mut req = request(vec![at(150.0, y_m), at(0.0, 150.0)]);
        req.snapping = vec![
            WaypointSnapping {
                bearing: None,
                approach: Approach::Curb,
            },
            WaypointSnapping::default(),
        ];
        req
    };
    assert!(near(start_heading(&e, &curb(310.0)), 270.0));
    assert!(near(start_heading(&e, &curb(290.0)), 90.0));
}

#[test]
fn continue_straight_forbids_turning_at_a_via() {
    let e = nav_engine();
    // Along Top Street, then back behind the via.
    let mut req = request(vec![at(-200.0, 300.0), at(200.0, 300.0), at(-100.0, 300.0)]);
    let turned = e.route(&req).expect("route").routes.remove(0);
    req.continue_straight = true;
    let straight = e.route(&req).expect("route").routes.remove(0);
    assert!(
        (turned.distance_m - 700.0).abs() < 10.0,
        "{}",
        turned.distance_m
    );
    assert!(
        straight.distance_m > turned.distance_m + 500.0,
        "{} vs {}",
        straight.distance_m,
        turned.distance_m
    );
}

#[test]
fn exclude_ferry_keeps_gozo_out_of_reach() {
    let e = malta_engine();
    // Valletta to Victoria (Gozo).
    let mut req = request(vec![[14.5120, 35.8975], [14.2400, 36.0440]]);
    let crossing = e.route(&req).expect("over the ferry");
    assert!(crossing.routes[0].distance_m > 20_000.0);
    req.exclude.ferry = true;
    let err = e.route(&req).expect_err("no ferry, no Gozo");
    assert!(matches!(err, RoutingError::Unreachable { .. }), "{err:?}");
}

#[test]
fn annotations_have_one_entry_per_geometry_segment_on_malta() {
    let e = malta_engine();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(crate::common::MALTA_PAIRS).expect("pairs"))
            .expect("JSON");
    let lonlat = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    let mut checked = 0;
    for pair in json["pairs"].as_array().expect("pairs").iter().take(40) {
        let mut req = request(vec![lonlat(&pair["from"]), lonlat(&pair["to"])]);
        req.include = Include {
            geometry: true,
            annotations: true,
            ..Include::default()
        };
        let Ok(resp) = e.route(&req) else { continue };
        for route in &resp.routes {
            let segments: usize = route.legs.iter().map(|l| l.annotations.len()).sum();
            assert_eq!(route.geometry.len(), segments + 1);
            let length: f64 = route
                .legs
                .iter()
                .flat_map(|l| &l.annotations)
                .map(|a| a.distance_m)
                .sum();
            let duration: f64 = route
                .legs
                .iter()
                .flat_map(|l| &l.annotations)
                .map(|a| a.duration_s)
                .sum();
            // The annotations measure the drawn line, the route adds edge lengths.
            assert!(
                (length - route.distance_m).abs() < 1.0 + 0.02 * route.distance_m,
                "{length} vs {}",
                route.distance_m
            );
            assert!(
                (duration - route.duration_s).abs() < 0.5 + 0.01 * route.duration_s,
                "{duration} vs {}",
                route.duration_s
            );
            checked += 1;
        }
    }
    assert!(checked >= 30, "{checked}");
}

/// `annotations=nodes`: each geometry point of a leg has its OSM node, the interior points
/// exactly the node drawn there, a waypoint between nodes the node before it (at the
/// start) or after it (at the end) on its road, as osrm-routed reports them.
#[test]
fn annotation_nodes_are_the_osm_nodes_of_the_geometry() {
    let e = malta_engine();
    let g = e.graph();
    let mut at_node: std::collections::HashMap<i64, [f64; 2]> = Default::default();
    for (id, p) in g.shape_osm_id.iter().zip(&g.shape_lonlat) {
        at_node.insert(*id, *p);
    }
    assert_eq!(g.shape_osm_id.len(), g.shape_lonlat.len());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(crate::common::MALTA_PAIRS).expect("pairs"))
            .expect("JSON");
    let lonlat = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    let mut checked = 0;
    for pair in json["pairs"].as_array().expect("pairs").iter().take(30) {
        let (from, to) = (lonlat(&pair["from"]), lonlat(&pair["to"]));
        // A via in the middle: legs share their joining point.
        let via = [(from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0];
        for points in [vec![from, to], vec![from, via, to]] {
            let mut req = request(points);
            req.snap_radius_m = 2_000.0;
            req.include = Include {
                geometry: true,
                annotations: true,
                ..Include::default()
            };
            let Ok(resp) = e.route(&req) else { continue };
            let route = &resp.routes[0];
            let mut first = 0usize;
            for (li, leg) in route.legs.iter().enumerate() {
                assert_eq!(leg.osm_node_ids.len(), leg.annotations.len() + 1);
                let points = &route.geometry[first..=first + leg.annotations.len()];
                let n = points.len();
                for (i, (id, p)) in leg.osm_node_ids.iter().zip(points).enumerate() {
                    let node = at_node[id];
                    if i > 0 && i + 1 < n {
                        assert_eq!(node, *p, "leg {li} point {i}");
                    } else {
                        // An end: on the waypoint's road, behind it at the start and
                        // ahead of it at the end.
                        let edge = resp.waypoints[li + usize::from(i > 0)].edge;
                        let shape = g.edge_shape(edge);
                        assert!(shape.contains(&node), "leg {li} point {i}");
                        let toward = if i == 0 { points[1] } else { points[n - 2] };
                        let d = |a: [f64; 2], b: [f64; 2]| {
                            ecoroute::geometry::geodesy::haversine_m(a, b)
                        };
                        assert!(
                            d(node, toward) + 0.01 >= d(*p, toward) || node == *p,
                            "leg {li} point {i}: the node is not beyond the waypoint"
                        );
                    }
                }
                first += leg.annotations.len();
            }
            checked += 1;
        }
    }
    assert!(checked >= 40, "{checked}");
}

fn malta_state() -> AppState {
    AppState::new(
        Arc::clone(&crate::common::malta().graph),
        Limits::default(),
        "malta",
    )
    .expect("state")
}

#[tokio::test]
async fn osrm_options_over_http() {
    let state = malta_state();
    let gozo = osrm_coords(&[[14.5120, 35.8975], [14.2400, 36.0440]]);
    let answer = call(
        state.clone(),
        get(&format!("/route/v1/driving/{gozo}?exclude=ferry")),
    )
    .await;
    assert_eq!(answer.json()["code"], "NoRoute", "{}", answer.json());
    let answer = call(
        state.clone(),
        get(&format!("/route/v1/driving/{gozo}?exclude=bridges")),
    )
    .await;
    assert_eq!(answer.json()["code"], "InvalidValue");
    assert!(
        answer.json()["message"]
            .as_str()
            .unwrap()
            .contains("exclude"),
        "{}",
        answer.json()
    );
    for bad in [
        "approaches=kerb;",
        "bearings=400,10;",
        "continue_straight=maybe",
        "snapping=all",
        "annotations=weight",
    ] {
        let answer = call(
            state.clone(),
            get(&format!("/route/v1/driving/{gozo}?{bad}")),
        )
        .await;
        assert_eq!(answer.json()["code"], "InvalidValue", "{bad}");
        let option = bad.split('=').next().unwrap();
        assert!(
            answer.json()["message"].as_str().unwrap().contains(option),
            "{bad}: {}",
            answer.json()
        );
    }
    // Valletta to Sliema with every annotation: one per segment of the full geometry.
    let town = osrm_coords(&[[14.5120, 35.8975], [14.5030, 35.9120]]);
    let answer = call(
        state.clone(),
        get(&format!(
            "/route/v1/driving/{town}?objective=time&overview=full&geometries=geojson\
             &annotations=distance,duration,speed,weight&approaches=curb;curb\
             &continue_straight=true&snapping=any"
        )),
    )
    .await;
    let json = answer.json();
    assert_eq!(json["code"], "Ok", "{json}");
    let route = &json["routes"][0];
    let points = route["geometry"]["coordinates"].as_array().unwrap().len();
    let annotation = &route["legs"][0]["annotation"];
    for key in ["distance", "duration", "speed", "weight"] {
        assert_eq!(
            annotation[key].as_array().unwrap().len() + 1,
            points,
            "{key}"
        );
    }
    assert_eq!(annotation["weight"], annotation["duration"]);

    // `nodes`, alone and within `true`: one OSM node per geometry point.
    for query in ["annotations=nodes", "annotations=true"] {
        let answer = call(
            state.clone(),
            get(&format!(
                "/route/v1/driving/{town}?overview=full&geometries=geojson&{query}"
            )),
        )
        .await;
        let json = answer.json();
        assert_eq!(json["code"], "Ok", "{json}");
        let route = &json["routes"][0];
        let points = route["geometry"]["coordinates"].as_array().unwrap().len();
        let nodes = route["legs"][0]["annotation"]["nodes"].as_array().unwrap();
        assert_eq!(nodes.len(), points, "{query}");
        assert!(nodes.iter().all(|n| n.as_i64().is_some_and(|id| id > 0)));
    }
    let answer = call(
        state.clone(),
        get(&format!("/route/v1/driving/{town}?annotations=datasources")),
    )
    .await;
    assert_eq!(answer.json()["code"], "InvalidValue");
    assert!(
        answer.json()["message"]
            .as_str()
            .is_some_and(|m| m.contains("datasources")),
        "{}",
        answer.json()
    );
}

/// `/table` with `exclude`: the Gozo ferry kept off leaves Gozo unreachable (null), and
/// the cells that need no ferry keep their values.
#[tokio::test]
async fn table_excludes_classes() {
    let state = malta_state();
    // Valletta, Sliema, Victoria (Gozo).
    let points = osrm_coords(&[[14.5120, 35.8975], [14.5030, 35.9120], [14.2400, 36.0440]]);
    let table = |query: &str| {
        let state = state.clone();
        let uri = format!("/table/v1/driving/{points}?{query}");
        async move { call(state, get(&uri)).await.json() }
    };
    let free = table("sources=0&annotations=duration,distance").await;
    assert_eq!(free["code"], "Ok", "{free}");
    let kept_off = table("sources=0&annotations=duration,distance&exclude=ferry").await;
    assert_eq!(kept_off["code"], "Ok", "{kept_off}");
    assert!(free["durations"][0][2].as_f64().is_some(), "{free}");
    assert!(kept_off["durations"][0][2].is_null(), "{kept_off}");
    assert_eq!(free["durations"][0][1], kept_off["durations"][0][1]);
    assert_eq!(free["distances"][0][1], kept_off["distances"][0][1]);
    let bad = table("exclude=bridges").await;
    assert_eq!(bad["code"], "InvalidValue", "{bad}");

    // The native matrix takes the same exclusion as `avoid`.
    let points = [[14.5120, 35.8975], [14.5030, 35.9120], [14.2400, 36.0440]];
    let body = |avoid: serde_json::Value| serde_json::json!({"sources": [points[0]], "destinations": points, "avoid": avoid});
    let native = |avoid| {
        let state = state.clone();
        let request = crate::common::post_json("/v1/matrix", &body(avoid));
        async move { call(state, request).await.json() }
    };
    let free = native(serde_json::json!([])).await;
    let kept_off = native(serde_json::json!(["ferry"])).await;
    assert!(free["durations_s"][0][2].as_f64().is_some(), "{free}");
    assert!(kept_off["durations_s"][0][2].is_null(), "{kept_off}");
    assert_eq!(free["durations_s"][0][1], kept_off["durations_s"][0][1]);
    let bad = native(serde_json::json!(["bridges"])).await;
    assert_eq!(bad["code"], "InvalidParameter", "{bad}");
    assert!(
        bad["message"].as_str().is_some_and(|m| m.contains("avoid")),
        "{bad}"
    );
}

/// `/table` with `exclude=motorway` on the nav town: the trip over the motorway takes the
/// service road instead, longer, as `/route` with the same exclusion does.
#[tokio::test]
async fn table_exclude_matches_the_route() {
    let (graph, _) =
        build_from_xml(Path::new(NAV_TOWN), &BuildOptions::default()).expect("nav town builds");
    let state = AppState::new(Arc::new(graph), Limits::default(), "nav").expect("state");
    let points = osrm_coords(&[at(-200.0, -300.0), at(472.0, -420.0)]);
    let get_json = |uri: String| {
        let state = state.clone();
        async move { call(state, get(&uri)).await.json() }
    };
    let mut cells = Vec::new();
    for exclude in ["", "&exclude=motorway"] {
        let table = get_json(format!(
            "/table/v1/driving/{points}?sources=0&destinations=1&annotations=distance{exclude}"
        ))
        .await;
        let route = get_json(format!(
            "/route/v1/driving/{points}?objective=time{exclude}"
        ))
        .await;
        assert_eq!(table["code"], "Ok", "{table}");
        assert_eq!(route["code"], "Ok", "{route}");
        let cell = table["distances"][0][0].as_f64().unwrap();
        let driven = route["routes"][0]["distance"].as_f64().unwrap();
        assert!(
            (cell - driven).abs() < 1.0,
            "{exclude}: table {cell} m, route {driven} m"
        );
        cells.push(cell);
    }
    assert!((cells[0] - cells[1]).abs() > 50.0, "{cells:?}");
}

#[tokio::test]
async fn a_point_far_from_the_roads_is_told_how_far_the_nearest_is() {
    let state = malta_state();
    // 2 km off the coast of Marsaxlokk, with a 500 m radius (the native default).
    let sea = [14.5700, 35.8250];
    let body = serde_json::json!({"origin": sea, "destination": [14.5120, 35.8975]});
    let answer = call(state.clone(), crate::common::post_json("/v1/routes", &body)).await;
    assert_eq!(answer.json()["code"], "NoSegment");
    let message = answer.json()["message"].as_str().unwrap().to_string();
    assert!(message.contains("the nearest road is"), "{message}");
    // The OSRM endpoints' default radius reaches it, as osrm-routed would.
    let answer = call(
        state,
        get(&format!(
            "/route/v1/driving/{}",
            osrm_coords(&[sea, [14.5120, 35.8975]])
        )),
    )
    .await;
    assert_eq!(answer.json()["code"], "Ok", "{}", answer.json());
}

/// OSRM's `/nearest` with its snapping options, on the nav town over HTTP: the name of the
/// road, a bearing picking one direction of Top Street (two-way, east-west), a curb
/// approach, `radiuses`, and the errors for bad values.
#[tokio::test]
async fn nearest_takes_the_snapping_options() {
    let (graph, _) =
        build_from_xml(Path::new(NAV_TOWN), &BuildOptions::default()).expect("nav town builds");
    let state = AppState::new(Arc::new(graph), Limits::default(), "nav").expect("state");
    let p = osrm_coords(&[at(150.0, 310.0)]);
    let nearest = |query: String| {
        let state = state.clone();
        let uri = format!("/nearest/v1/driving/{p}?{query}");
        async move { call(state, get(&uri)).await.json() }
    };
    let heading = |json: &serde_json::Value| -> Vec<String> {
        json["waypoints"]
            .as_array()
            .map(|w| {
                w.iter()
                    .map(|x| x["name"].as_str().unwrap_or("").to_string())
                    .collect()
            })
            .unwrap_or_default()
    };
    let plain = nearest("number=1".into()).await;
    assert_eq!(plain["code"], "Ok", "{plain}");
    assert_eq!(heading(&plain), ["Top Street"]);

    // A bearing picks a direction: the entries are then directed edges, whose OSM nodes
    // run east for 90 and west for 270.
    let nodes_of = |json: &serde_json::Value| -> Vec<i64> {
        json["waypoints"][0]["nodes"]
            .as_array()
            .map(|n| n.iter().filter_map(serde_json::Value::as_i64).collect())
            .unwrap_or_default()
    };
    let east = nearest("bearings=90,30".into()).await;
    let west = nearest("bearings=270,30".into()).await;
    assert_eq!(east["code"], "Ok", "{east}");
    assert_eq!(west["code"], "Ok", "{west}");
    let (e, w) = (nodes_of(&east), nodes_of(&west));
    assert_eq!(e.len(), 2);
    assert_eq!(e, vec![w[1], w[0]], "opposite directions of one road");
    // North of Top Street in right-hand traffic the kerb side is the westbound one.
    let curb = nearest("approaches=curb".into()).await;
    assert_eq!(nodes_of(&curb), w, "{curb}");
    // Nothing heads north within 100 m.
    let north = nearest("bearings=0,20&radiuses=100".into()).await;
    assert_eq!(north["code"], "NoSegment", "{north}");
    assert!(
        north["message"]
            .as_str()
            .is_some_and(|m| m.contains("bearing 0,20")),
        "{north}"
    );
    for bad in [
        "bearings=400,10",
        "approaches=kerb",
        "exclude=bridges",
        "snapping=all",
    ] {
        let answer = nearest(bad.into()).await;
        assert_eq!(answer["code"], "InvalidValue", "{bad}: {answer}");
    }
    let answer = nearest("bearings=90,30;0,10".into()).await;
    assert_eq!(answer["code"], "InvalidOptions", "{answer}");
}

/// `/table` snaps its points by `bearings` and `approaches` as `/route` does: leaving Top
/// Street eastbound for a point west of it means going round, so that cell is longer;
/// `exclude` is refused with a message, not ignored.
#[tokio::test]
async fn table_takes_bearings_and_approaches() {
    let (graph, _) =
        build_from_xml(Path::new(NAV_TOWN), &BuildOptions::default()).expect("nav town builds");
    let state = AppState::new(Arc::new(graph), Limits::default(), "nav").expect("state");
    // 10 m north of Top Street, so that the kerb side is defined.
    let coords = osrm_coords(&[at(150.0, 310.0), at(0.0, 150.0)]);
    let table = |query: &str| {
        let state = state.clone();
        let uri = format!("/table/v1/driving/{coords}?sources=0&destinations=1&{query}");
        async move { call(state, get(&uri)).await.json() }
    };
    let seconds = |json: &serde_json::Value| json["durations"][0][0].as_f64();
    let east = table("bearings=90,30;").await;
    let west = table("bearings=270,30;").await;
    assert_eq!(east["code"], "Ok", "{east}");
    assert_eq!(west["code"], "Ok", "{west}");
    let (e, w) = (seconds(&east).expect("east"), seconds(&west).expect("west"));
    assert!(e > w + 5.0, "east {e} s, west {w} s");
    // The route agrees on which is which.
    let route = call(
        state.clone(),
        get(&format!("/route/v1/driving/{coords}?bearings=90,30;")),
    )
    .await
    .json();
    let route_s = route["routes"][0]["distance"].as_f64().expect("distance");
    let west_route = call(
        state.clone(),
        get(&format!("/route/v1/driving/{coords}?bearings=270,30;")),
    )
    .await
    .json();
    assert!(
        route_s
            > west_route["routes"][0]["distance"]
                .as_f64()
                .expect("distance")
    );
    // Curb, north of Top Street in right-hand traffic: westbound, as the bearing 270.
    let curb = table("approaches=curb;").await;
    assert!((seconds(&curb).expect("curb") - w).abs() < 1e-6, "{curb}");
    // A point on the street itself has no kerb side: it keeps both directions (the
    // quicker, westbound, wins) instead of snapping to another road.
    let on_street = osrm_coords(&[at(150.0, 300.0), at(0.0, 150.0)]);
    let answer = call(
        state.clone(),
        get(&format!(
            "/table/v1/driving/{on_street}?sources=0&destinations=1&approaches=curb;"
        )),
    )
    .await
    .json();
    assert!(
        answer["sources"][0]["distance"]
            .as_f64()
            .is_some_and(|d| d < 1.0),
        "{answer}"
    );
    assert!(
        (seconds(&answer).expect("on the street") - w).abs() < 1e-6,
        "{answer}"
    );
    let answer = table("exclude=bridges").await;
    assert_eq!(answer["code"], "InvalidValue", "{answer}");
    assert!(
        answer["message"]
            .as_str()
            .is_some_and(|m| m.contains("exclude")),
        "{answer}"
    );
    let answer = table("bearings=90,30").await;
    assert_eq!(answer["code"], "InvalidOptions", "{answer}");
    let answer = table("bearings=0,20;&radiuses=100;100").await;
    assert_eq!(answer["code"], "NoSegment", "{answer}");
}

/// A point on a road island the build dropped (malta's clipped extract leaves 363) is told
/// that its road is not connected, instead of only how far the nearest road is; the
/// dropped roads survive the graph file.
#[test]
fn a_point_on_a_dropped_island_is_told_its_road_is_not_connected() {
    let built = crate::common::malta();
    let g = &built.graph;
    // One line per dropped segment; the summary counts directed edges.
    let dropped = g.dropped_roads().count() as u64;
    assert!(
        dropped > 100 && dropped <= built.summary.dropped.edges,
        "{dropped}"
    );
    let engine = malta_engine();
    // The middle of a dropped road with no connected road within 5 m.
    let radius_m = 5.0;
    let point = g
        .dropped_roads()
        .filter_map(|line| {
            let [a, b] = [line.first()?, line.get(1)?];
            Some([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0])
        })
        .find(|&p| engine.endpoints(p, radius_m).is_err())
        .expect("a dropped road away from the kept ones");
    let mut req = request(vec![point, [14.5120, 35.8975]]);
    req.snap_radius_m = radius_m;
    let err = engine
        .route(&req)
        .expect_err("no connected road within 5 m");
    let text = err.to_string();
    assert!(
        text.contains("is not connected to the rest of the network"),
        "{text}"
    );
    assert!(text.contains("the nearest connected road is"), "{text}");

    let dir = std::env::temp_dir().join(format!("ecoroute-dropped-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("malta.graph");
    let meta = ecoroute::graph::io::GraphMeta {
        source_sha256: [0; 32],
        options: BuildOptions::default(),
    };
    g.write_to(&file, &meta).expect("writes");
    let back = ecoroute::graph::RoadGraph::load(&file).expect("loads");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(back.dropped_road_start, g.dropped_road_start);
    assert_eq!(back.dropped_road_lonlat, g.dropped_road_lonlat);
}
