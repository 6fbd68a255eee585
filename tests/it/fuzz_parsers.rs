//! Property-based fuzzing of every parser that input reaches (issue 12): OSRM URL
//! coordinates and query strings, polyline decoding, OSM maxspeed and duration tags, CSV
//! drive traces, vehicle JSON and TOML, the graph file header; and the OSRM endpoints
//! end to end. Whatever the input: no panic, every failure an error value, and over
//! HTTP never a 5xx. Fixed seeds, so a CI run is repeatable; proptest shrinks a failure
//! to a small input.

use crate::common;

use std::path::Path;

use axum::http::StatusCode;
use ecoroute::api::coords::parse_osrm_coordinates;
use ecoroute::api::osrm::params::split_query;
use ecoroute::api::polyline;
use ecoroute::cli::trace_csv::parse_trace_csv;
use ecoroute::graph::RoadGraph;
use ecoroute::graph::io::GraphMeta;
use ecoroute::ingest::BuildOptions;
use ecoroute::osm::profile::{parse_duration_s, parse_maxspeed_kmh};
use ecoroute::powertrain::Vehicle;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(12),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Text that looks like what the parser expects, mutated: digits, separators and junk.
fn near(alphabet: &'static str, max: usize) -> impl Strategy<Value = String> {
    proptest::collection::vec(
        proptest::sample::select(alphabet.chars().collect::<Vec<_>>()),
        0..max,
    )
    .prop_map(|chars| chars.into_iter().collect())
}

proptest! {
    #![proptest_config(config(512))]

    #[test]
    fn osrm_coordinates_never_panic(text in near("0123456789.,;-+eE {}polyline()%abc\u{0}é", 80)) {
        if let Ok(points) = parse_osrm_coordinates(&text, 0) {
            for [lon, lat] in points {
                prop_assert!(lon.is_finite() && lat.is_finite());
            }
        }
    }

    #[test]
    fn osrm_coordinates_parse_what_they_print(
        points in proptest::collection::vec((-180.0f64..180.0, -90.0f64..90.0), 1..6)
    ) {
        let text = points
            .iter()
            .map(|(lon, lat)| format!("{lon:.6},{lat:.6}"))
            .collect::<Vec<_>>()
            .join(";");
        let parsed = parse_osrm_coordinates(&text, 0);
        prop_assert!(parsed.is_ok(), "{text}: {parsed:?}");
        let parsed = parsed.unwrap_or_default();
        prop_assert_eq!(parsed.len(), points.len());
    }

    #[test]
    fn osrm_query_strings_never_panic(text in near("abcdefghijklmnopqrstuvwxyz=&;,%0123456789+[]\u{0}", 120)) {
        let _ = split_query(Some(&text));
    }

    #[test]
    fn polylines_decode_or_refuse(text in "\\PC{0,64}", precision in 0u32..12) {
        if let Ok(points) = polyline::decode(&text, precision) {
            for [lon, lat] in points {
                prop_assert!(lon.is_finite() && lat.is_finite());
            }
        }
    }

    #[test]
    fn polylines_round_trip(
        points in proptest::collection::vec((-180.0f64..180.0, -90.0f64..90.0), 0..20),
        precision in prop_oneof![Just(5u32), Just(6u32)]
    ) {
        let points: Vec<[f64; 2]> = points.into_iter().map(|(a, b)| [a, b]).collect();
        let decoded = polyline::decode(&polyline::encode(&points, precision), precision);
        prop_assert!(decoded.is_ok());
        let decoded = decoded.unwrap_or_default();
        prop_assert_eq!(decoded.len(), points.len());
        let tolerance = 10f64.powi(-(precision as i32));
        for (a, b) in decoded.iter().zip(&points) {
            prop_assert!((a[0] - b[0]).abs() <= tolerance && (a[1] - b[1]).abs() <= tolerance);
        }
    }

    #[test]
    fn maxspeed_and_duration_tags_are_sane_or_none(
        text in near("0123456789.:,; kmhmphknotsPTHMSnoneurbanrural:DE-walk\u{0}", 24)
    ) {
        if let Some(kmh) = parse_maxspeed_kmh(&text) {
            prop_assert!(kmh.is_finite() && kmh > 0.0, "{text:?} -> {kmh}");
        }
        if let Some(s) = parse_duration_s(&text) {
            prop_assert!(s.is_finite() && s >= 0.0, "{text:?} -> {s}");
        }
    }

    #[test]
    fn trace_csvs_parse_or_refuse(
        body in near("0123456789.,-eE\n\r naNinf", 200),
        header in prop_oneof![
            Just("time_s,speed_mps\n".to_owned()),
            Just("time_s,speed_mps,grade,lat_accel_mps2\n".to_owned()),
            near("time_sped,gra\n", 30),
        ]
    ) {
        if let Ok(trace) = parse_trace_csv(&format!("{header}{body}"), "fuzz.csv") {
            prop_assert!(trace.validate().is_ok());
        }
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn vehicle_documents_parse_or_refuse(
        field in 0usize..40,
        value in prop_oneof![
            any::<f64>().prop_map(|v| serde_json::json!(v)),
            Just(serde_json::json!(1e308)),
            Just(serde_json::json!(-0.0)),
            Just(serde_json::json!("x")),
            Just(serde_json::json!(null)),
            Just(serde_json::json!([1, 2])),
        ],
        junk in "\\PC{0,40}"
    ) {
        // A preset with one number replaced: valid JSON, maybe an invalid vehicle.
        let preset = ecoroute::powertrain::presets::get("volt-2013").expect("preset");
        let mut doc = serde_json::to_value(&preset).expect("json");
        let mut numbers = Vec::new();
        collect_number_pointers(&doc, String::new(), &mut numbers);
        if let Some(pointer) = numbers.get(field % numbers.len().max(1))
            && let Some(slot) = doc.pointer_mut(pointer)
        {
            *slot = value;
        }
        if let Ok(vehicle) = Vehicle::from_json(&doc.to_string()) {
            prop_assert!(vehicle.validate().is_ok());
            let toml = toml::to_string(&vehicle).expect("serializes");
            prop_assert!(Vehicle::from_toml(&toml).is_ok());
        }
        // Arbitrary text as JSON and as TOML.
        let _ = Vehicle::from_json(&junk);
        let _ = Vehicle::from_toml(&junk);
    }
}

fn collect_number_pointers(value: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Number(_) => out.push(at),
        serde_json::Value::Object(map) => {
            for (key, child) in map {
                collect_number_pointers(child, format!("{at}/{key}"), out);
            }
        }
        serde_json::Value::Array(items) => {
            for (i, child) in items.iter().enumerate() {
                collect_number_pointers(child, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// The town graph's file bytes, made once.
fn graph_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| {
        common::town_graph().to_bytes(&GraphMeta {
            source_sha256: [7; 32],
            options: BuildOptions::default(),
        })
    })
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn graph_files_load_or_refuse(
        cut in 0usize..512,
        flips in proptest::collection::vec((0usize..512, any::<u8>()), 0..4),
        random in proptest::collection::vec(any::<u8>(), 0..256)
    ) {
        // The header and the first sections, truncated and with bytes flipped.
        let bytes = graph_bytes();
        let mut mangled = bytes[..cut.min(bytes.len())].to_vec();
        for (at, byte) in flips {
            if let Some(slot) = mangled.get_mut(at) {
                *slot ^= byte | 1;
            }
        }
        prop_assert!(RoadGraph::from_bytes(&mangled, Path::new("fuzz.graph")).is_err());
        let _ = RoadGraph::from_bytes(&random, Path::new("random.graph"));
    }
}

#[test]
fn the_whole_graph_file_still_loads() {
    assert!(RoadGraph::from_bytes(graph_bytes(), Path::new("town.graph")).is_ok());
}

proptest! {
    #![proptest_config(config(96))]

    /// The OSRM endpoints end to end: any path segment and query string is answered,
    /// never with a 5xx.
    #[test]
    fn osrm_urls_never_get_a_server_error(
        service in prop_oneof![Just("route"), Just("table"), Just("nearest")],
        coords in near("0123456789.,;-polyline()%", 60),
        query in near("abcdefghijklmnopqrstuvwxyz=&;,0123456789", 60)
    ) {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime");
        let uri = format!(
            "/{service}/v1/driving/{}?{}",
            coords.replace('%', "%25"),
            query
        );
        let Ok(request) = axum::http::Request::builder()
            .uri(&uri)
            .body(axum::body::Body::empty())
        else {
            return Ok(()); // not even a URI: hyper would refuse it before us
        };
        let answer = runtime.block_on(common::call(common::town_state(), request));
        prop_assert!(
            answer.status < StatusCode::INTERNAL_SERVER_ERROR,
            "{uri} -> {}",
            answer.status
        );
    }
}
