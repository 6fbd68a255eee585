//! Elevation on the real SRTM3 tiles of ../shared/dem (zipped as distributed): heights,
//! the build's report, and what grade does to routes in Andorra.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use ecoroute::elevation::SrtmTiles;
use ecoroute::graph::RoadGraph;
use ecoroute::ingest::{BuildOptions, BuildSummary, NoProgress, build_from_file};
use ecoroute::powertrain::{EnergyAccumulator, presets};
use ecoroute::routing::score::{ScoreContext, score_route};
use ecoroute::routing::search::EdgePath;
use ecoroute::routing::{Include, RouteEngine, RouteRequest, ScoredRoute, SnappedWaypoint};
use ecoroute::synth::drivers;

fn shared(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(path)
}

const ANDORRA_LA_VELLA: [f64; 2] = [1.52167, 42.50722]; // 42°30′26″N 1°31′18″E, 1023 m
const PAS_DE_LA_CASA: [f64; 2] = [1.7336, 42.5423];

struct Andorra {
    hilly: Arc<RoadGraph>,
    summary: BuildSummary,
    flat: Arc<RoadGraph>,
}

fn andorra() -> &'static Andorra {
    static GRAPHS: OnceLock<Andorra> = OnceLock::new();
    GRAPHS.get_or_init(|| {
        let extract = shared("osm/andorra.osm.pbf");
        let options = BuildOptions {
            srtm_dir: Some(shared("dem")),
            ..Default::default()
        };
        let (hilly, summary) =
            build_from_file(&extract, &options, &mut NoProgress).expect("andorra with heights");
        let (flat, _) = build_from_file(&extract, &BuildOptions::default(), &mut NoProgress)
            .expect("andorra without heights");
        Andorra {
            hilly: Arc::new(hilly),
            summary,
            flat: Arc::new(flat),
        }
    })
}

fn request(from: [f64; 2], to: [f64; 2]) -> RouteRequest {
    let mut req = RouteRequest::new(
        vec![from, to],
        presets::get("volt-2013").expect("preset"),
        drivers::get("typical").expect("preset"),
    );
    req.snap_radius_m = 500.0;
    req.include = Include {
        speed_profile: true,
        ..Include::default()
    };
    req
}

/// `route`'s path driven and scored on `graph` (the same roads, other heights).
fn score_on(
    graph: &RoadGraph,
    route: &ScoredRoute,
    waypoints: &[SnappedWaypoint],
    req: &RouteRequest,
) -> ScoredRoute {
    // A waypoint's offset is along the edge it snapped to; the route may drive that
    // road the other way.
    let fraction = |w: &SnappedWaypoint, driven: u32| {
        let along = w.offset_m / f64::from(graph.edge_length_m[w.edge as usize]);
        if driven == w.edge { along } else { 1.0 - along }
    };
    let (first, last) = (route.edges[0], route.edges[route.edges.len() - 1]);
    let path = EdgePath {
        edges: route.edges.clone(),
        start_fraction: fraction(&waypoints[0], first),
        end_fraction: fraction(&waypoints[1], last),
        cost: 0.0,
    };
    let soc = 0.9;
    let fresh = EnergyAccumulator::with_initial_soc(&req.vehicle, soc).expect("vehicle");
    let ctx = ScoreContext {
        graph,
        vehicle: &req.vehicle,
        driver: &req.driver,
        fresh: &fresh,
        departure_soc: soc,
        policy: req.signals,
        include: req.include,
        profile_interval_s: ecoroute::routing::DEFAULT_PROFILE_INTERVAL_S,
        charge_at: &[],
    };
    score_route(&ctx, &[path], waypoints).expect("the path scores")
}

#[test]
fn the_zipped_andorra_tile_gives_andorra_la_vella_its_height() {
    let tiles = SrtmTiles::open_dir(shared("dem")).expect("the shared tiles (zipped)");
    assert_eq!(tiles.len(), 2);
    let h = tiles
        .height_m(ANDORRA_LA_VELLA.into())
        .expect("a height at Andorra la Vella");
    println!("Andorra la Vella: {h:.1} m (1023 m)");
    assert!((h - 1023.0).abs() < 30.0, "{h}");
    // The tile's voids are kept as voids: unknown ground, not invented heights.
    let voids: usize = tiles.tiles().map(|t| t.void_count()).sum();
    println!("void postings in the two tiles: {voids}");
    assert!(voids > 1000, "{voids}");
}

#[test]
fn the_build_reports_where_the_heights_came_from() {
    let s = &andorra().summary;
    let e = s.elevation.expect("an elevation summary");
    println!("{}", serde_json::to_string_pretty(&e).unwrap_or_default());
    assert!(s.has_elevation);
    assert_eq!(e.tiles, 1);
    assert_eq!(
        e.with_terrain + e.interpolated + e.on_structures,
        e.vertices
    );
    assert!(e.terrain_share > 0.95, "{}", e.terrain_share);
    assert!(
        e.interpolated > 0,
        "the voids in steep terrain reach a few roads"
    );
    let (high, low) = (e.highest.expect("highest"), e.lowest.expect("lowest"));
    // Port d'Envalira, 2408 m, is the highest road; the valley at the border, ~840 m, the
    // lowest.
    assert!((high.elevation_m - 2408.0).abs() < 40.0, "{high:?}");
    assert!((1.70..1.75).contains(&high.lon), "{high:?}");
    assert!((800.0..900.0).contains(&low.elevation_m), "{low:?}");
}

#[test]
fn the_climb_to_pas_de_la_casa_costs_far_more_than_the_descent_back() {
    let engine = RouteEngine::new(Arc::clone(&andorra().hilly)).expect("engine");
    let up = engine
        .route(&request(ANDORRA_LA_VELLA, PAS_DE_LA_CASA))
        .expect("a route up");
    let down = engine
        .route(&request(PAS_DE_LA_CASA, ANDORRA_LA_VELLA))
        .expect("a route down");
    let (up, down) = (&up.routes[0], &down.routes[0]);
    let b = |r: &ScoredRoute, k: &str| r.breakdown.get(k).copied().unwrap_or(f64::NAN);
    println!(
        "up: {:.0} Wh over {:.1} km (grade up {:.0}, down {:.0}, regen {:.0}); down: {:.0} Wh (grade up {:.0}, down {:.0}, regen {:.0})",
        up.energy_wh,
        up.distance_m / 1000.0,
        b(up, "grade_up_wh"),
        b(up, "grade_down_wh"),
        b(up, "regen_recovered_wh"),
        down.energy_wh,
        b(down, "grade_up_wh"),
        b(down, "grade_down_wh"),
        b(down, "regen_recovered_wh"),
    );
    assert!(
        up.energy_wh > 3.0 * down.energy_wh,
        "{} vs {}",
        up.energy_wh,
        down.energy_wh
    );
    assert!(down.energy_wh > 0.0, "the descent still costs something");
    // Why: the climb's grade work, and gravity giving it back on the way down.
    assert!(b(up, "grade_up_wh") > 2.0 * b(down, "grade_up_wh"));
    assert!(b(down, "grade_down_wh") < 2.0 * b(up, "grade_down_wh"));
    // The net grade work is m·g·Δh between the route's ends, both ways.
    let vehicle = presets::get("volt-2013").expect("preset");
    for r in [up, down] {
        let ends = (r.road_profile.first(), r.road_profile.last());
        let (Some(first), Some(last)) = ends else {
            panic!("a road profile")
        };
        let rise_m = last.elevation_m.unwrap_or(f64::NAN) - first.elevation_m.unwrap_or(f64::NAN);
        let potential_wh = vehicle.mass_kg * 9.81 * rise_m / 3600.0;
        let net_wh = b(r, "grade_up_wh") + b(r, "grade_down_wh");
        println!("rise {rise_m:.0} m: m·g·Δh {potential_wh:.0} Wh, net grade terms {net_wh:.0} Wh");
        assert!(rise_m.abs() > 900.0, "{rise_m}");
        assert!(
            (net_wh - potential_wh).abs() < 0.05 * potential_wh.abs(),
            "{net_wh} vs {potential_wh}"
        );
    }
}

#[test]
fn the_energy_route_on_a_hilly_pair_goes_round_the_hill_the_flat_graph_climbs() {
    // From Canillo's slopes above the CG-2 (1.5805, 42.5647) to Andorra la Vella's west
    // side (20.7 km): on the real terrain the energy route takes 129 Wh, the flat graph's
    // route 311 Wh; it climbs less on the way (1124 against 1582 Wh of grade). Without
    // heights the flat graph's route is the cheaper one (3206 against 3354 Wh).
    // Found by scanning 6 000 seeded random andorra node pairs when the grades were kept
    // within the roads' design limits (docs/model.md, "Grades"): the pair before (above
    // La Massana down to Andorra la Vella) no longer differs so.
    let (from, to) = ([1.5804566, 42.5647427], [1.5133322, 42.5029569]);
    let a = andorra();
    let req = request(from, to);
    let hilly = RouteEngine::new(Arc::clone(&a.hilly)).expect("engine");
    let flat = RouteEngine::new(Arc::clone(&a.flat)).expect("engine");
    let on_hills = hilly.route(&req).expect("a route with heights");
    let on_flat = flat.route(&req).expect("a route without heights");
    let (h, f) = (&on_hills.routes[0], &on_flat.routes[0]);
    assert_ne!(h.edges, f.edges, "the two graphs choose different roads");
    // Each answer driven on the real terrain, and on the flat graph.
    let flat_path_on_hills = score_on(&a.hilly, f, &on_hills.waypoints, &req);
    let hilly_path_on_flat = score_on(&a.flat, h, &on_flat.waypoints, &req);
    let grade_up = |r: &ScoredRoute| r.breakdown.get("grade_up_wh").copied().unwrap_or(0.0);
    println!(
        "on the terrain: energy route {:.0} Wh ({:.0} m, climbs {:.0} Wh), flat graph's route {:.0} Wh ({:.0} m, climbs {:.0} Wh); on the flat graph: {:.0} vs {:.0} Wh",
        h.energy_wh,
        h.distance_m,
        grade_up(h),
        flat_path_on_hills.energy_wh,
        flat_path_on_hills.distance_m,
        grade_up(&flat_path_on_hills),
        hilly_path_on_flat.energy_wh,
        f.energy_wh
    );
    assert!(
        h.energy_wh < 0.95 * flat_path_on_hills.energy_wh,
        "{} vs {}",
        h.energy_wh,
        flat_path_on_hills.energy_wh
    );
    assert!(grade_up(h) < 0.8 * grade_up(&flat_path_on_hills));
    // Without heights the flat answer is the better one: the difference is the terrain's.
    assert!(f.energy_wh <= hilly_path_on_flat.energy_wh * 1.02);
    // Re-scoring the engine's own route gives its own figure. It did not when this
    // helper took a waypoint's offset along the edge it snapped to while the route
    // drives the road the other way (139.7 against 118.3 Wh on the earlier pair, whose
    // route starts on the reverse of the snapped edge; 138.5 against 138.5 Wh now).
    let again = score_on(&a.hilly, h, &on_hills.waypoints, &req);
    assert!(
        (again.energy_wh - h.energy_wh).abs() < 0.005 * h.energy_wh.abs() + 0.5,
        "{} vs {}",
        again.energy_wh,
        h.energy_wh
    );
}
