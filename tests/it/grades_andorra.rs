//! Grades from the real SRTM tile of andorra (`../shared/dem/N42E001.hgt.zip`, unzipped to a
//! temporary folder with Python's zipfile: reading `.hgt.zip` directly is issue 15's). The
//! DEM's noise must not become grade: under 2 % of the trunk and primary length steeper
//! than 12 %. `-- --nocapture` prints, per road class, the share of length above 8, 12 and
//! 20 % with the design limits and without them (`--unlimited-grades`), and how much the
//! limits change the energy of 80 routes (docs/model.md, "Grades"); with
//! `ECOROUTE_OLD_GRAPH=FILE` also the table of that graph file.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use ecoroute::elevation::segment_grades;
use ecoroute::geometry::geodesy::haversine_m;
use ecoroute::graph::{NO_EDGE, RoadClass, RoadGraph};
use ecoroute::ingest::{BuildOptions, NoProgress, build_from_file};
use ecoroute::powertrain::presets;
use ecoroute::routing::{RouteEngine, RouteRequest};
use ecoroute::synth::drivers;

const ANDORRA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/osm/andorra.osm.pbf");
const TILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/dem/N42E001.hgt.zip");

fn unzip_tile(dir: &Path) {
    let status = std::process::Command::new("python3")
        .arg("-c")
        .arg("import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])")
        .arg(TILE)
        .arg(dir)
        .status()
        .unwrap_or_else(|e| panic!("python3 to unzip {TILE}: {e}"));
    assert!(status.success(), "unzipping {TILE}");
}

/// Per class group: (length m, length above 8, 12, 20 %).
fn grade_table(g: &RoadGraph) -> BTreeMap<&'static str, [f64; 4]> {
    let group = |c: RoadClass| match c {
        RoadClass::Motorway | RoadClass::MotorwayLink | RoadClass::Trunk | RoadClass::TrunkLink => {
            "1 trunk"
        }
        RoadClass::Primary | RoadClass::PrimaryLink => "2 primary",
        RoadClass::Secondary | RoadClass::SecondaryLink => "3 secondary",
        RoadClass::Tertiary | RoadClass::TertiaryLink | RoadClass::Unclassified => "4 tertiary",
        _ => "5 streets",
    };
    let mut out: BTreeMap<&'static str, [f64; 4]> = BTreeMap::new();
    for e in 0..g.num_edges() as u32 {
        let rev = g.edge_reverse[e as usize];
        if (rev != NO_EDGE && rev < e) || g.edge_class[e as usize] == RoadClass::Ferry {
            continue;
        }
        let (Some(h), shape) = (g.edge_elevation_m(e), g.edge_shape(e)) else {
            continue;
        };
        let row = out.entry(group(g.edge_class[e as usize])).or_default();
        for (w, grade) in shape.windows(2).zip(segment_grades(shape, h)) {
            let run = haversine_m(w[0], w[1]);
            row[0] += run;
            for (k, limit) in [0.08, 0.12, 0.20].iter().enumerate() {
                if grade.abs() > *limit {
                    row[k + 1] += run;
                }
            }
        }
    }
    out
}

fn print_table(label: &str, t: &BTreeMap<&'static str, [f64; 4]>) {
    eprintln!("{label}: class, km, share of length with |grade| > 8 / 12 / 20 %");
    for (class, r) in t {
        eprintln!(
            "  {class:<12} {:>7.1} {:>6.1} {:>6.1} {:>6.1}",
            r[0] / 1000.0,
            100.0 * r[1] / r[0],
            100.0 * r[2] / r[0],
            100.0 * r[3] / r[0]
        );
    }
}

fn build(tiles: &Path, unlimited_grades: bool) -> RoadGraph {
    let options = BuildOptions {
        srtm_dir: Some(tiles.to_path_buf()),
        unlimited_grades,
    };
    let (g, _) = build_from_file(Path::new(ANDORRA), &options, &mut NoProgress)
        .unwrap_or_else(|e| panic!("{e}"));
    g
}

/// Trunk and primary roads together: (length, above 8, 12, 20 %).
fn main_roads(t: &BTreeMap<&'static str, [f64; 4]>) -> [f64; 4] {
    ["1 trunk", "2 primary"]
        .iter()
        .fold([0.0; 4], |mut acc, k| {
            if let Some(r) = t.get(k) {
                for i in 0..4 {
                    acc[i] += r[i];
                }
            }
            acc
        })
}

/// Volt-2013 energy of the route each engine answers for the same requests: how much the
/// design limits change energies, and how often the route itself changes.
fn energy_effect(limited: &RouteEngine, unlimited: &RouteEngine, pairs: &[([f64; 2], [f64; 2])]) {
    let vehicle = presets::get("volt-2013").unwrap_or_else(|| panic!("volt-2013"));
    let driver = drivers::get("typical").unwrap_or_else(|| panic!("typical"));
    let (mut changes, mut other_route, mut total) = (Vec::new(), 0, [0.0f64; 2]);
    for &(from, to) in pairs {
        let mut req = RouteRequest::new(vec![from, to], vehicle.clone(), driver.clone());
        req.snap_radius_m = 500.0;
        let (Ok(a), Ok(b)) = (limited.route(&req), unlimited.route(&req)) else {
            continue;
        };
        let (a, b) = (&a.routes[0], &b.routes[0]);
        total[0] += a.energy_wh;
        total[1] += b.energy_wh;
        if (a.distance_m - b.distance_m).abs() > 1.0 {
            other_route += 1;
        }
        // Relative to the route's size, so a descent netting a few Wh does not dominate.
        changes.push((a.energy_wh - b.energy_wh) / b.energy_wh.abs().max(0.1 * b.distance_m));
    }
    changes.sort_by(f64::total_cmp);
    let n = changes.len().max(1);
    let mean = changes.iter().sum::<f64>() / n as f64;
    eprintln!(
        "energy with design limits against without, volt-2013, {} routes: total {:.0} against {:.0} Wh ({:+.1} %), mean {:+.2} %, median {:+.2} %, from {:+.1} to {:+.1} %; another route in {other_route}",
        changes.len(),
        total[0],
        total[1],
        100.0 * (total[0] / total[1] - 1.0),
        100.0 * mean,
        100.0 * changes[n / 2],
        100.0 * changes.first().copied().unwrap_or(0.0),
        100.0 * changes.last().copied().unwrap_or(0.0),
    );
}

#[test]
fn andorra_grades_keep_dem_noise_out_and_climbs_cost_more_than_descents() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    unzip_tile(dir.path());
    let g = build(dir.path(), false);
    let raw = build(dir.path(), true);
    let table = grade_table(&g);
    print_table("andorra, smoothed along roads within design grades", &table);
    print_table(
        "andorra, smoothed along roads (--unlimited-grades)",
        &grade_table(&raw),
    );
    if let Ok(old) = std::env::var("ECOROUTE_OLD_GRAPH") {
        let old = ecoroute::graph::RoadGraph::load(Path::new(&old))
            .unwrap_or_else(|e| panic!("{old}: {e}"));
        print_table("andorra, ECOROUTE_OLD_GRAPH", &grade_table(&old));
    }
    let main = main_roads(&table);
    assert!(main[0] > 50_000.0, "{main:?}");
    // What is left above 12 % comes where roads meet and disagree on a node's height
    // (each road's own profile keeps within 11 %); without the limits it was 8.6 %.
    assert!(
        main[2] < 0.02 * main[0],
        "trunk+primary above 12 %: {:.1} %",
        100.0 * main[2] / main[0]
    );
    let unlimited = main_roads(&grade_table(&raw));
    assert!(
        unlimited[2] > 2.0 * main[2],
        "the limits must be what takes the steep length out: {unlimited:?} against {main:?}"
    );

    let vehicle = presets::get("volt-2013").unwrap_or_else(|| panic!("volt-2013"));
    let driver = drivers::get("typical").unwrap_or_else(|| panic!("typical"));
    let pairs = crate::energy_agreement::seeded_pairs(&g, 40);
    let engine = RouteEngine::new(Arc::new(g)).unwrap_or_else(|e| panic!("{e}"));
    let raw_engine = RouteEngine::new(Arc::new(raw)).unwrap_or_else(|e| panic!("{e}"));
    energy_effect(&engine, &raw_engine, &pairs);
    // Every descent keeps its regeneration in the search's weights: the height potential's
    // α fits every edge (it was 0.26 with a thousand edges clamped while one cliff where
    // roads disagree on a node's height counted its raw rise; `weights::edge_rise_m`).
    let profile = engine
        .profile(&vehicle, &driver)
        .unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "volt-2013 height potential: α {:.3}, {} edges clamped",
        profile.potential_alpha, profile.clamped_edges
    );
    assert_eq!(profile.clamped_edges, 0);

    // The same road both ways: from Andorra la Vella (≈1030 m) up the CG-2 to Encamp
    // (≈1260 m) and back. The climb costs more than the descent, which regenerates.
    let (low, high) = ([1.5218, 42.5078], [1.5806, 42.5345]);
    let energy = |a: [f64; 2], b: [f64; 2]| {
        let mut req = RouteRequest::new(vec![a, b], vehicle.clone(), driver.clone());
        req.snap_radius_m = 500.0;
        let r = engine
            .route(&req)
            .unwrap_or_else(|e| panic!("{e}"))
            .routes
            .remove(0);
        (r.energy_wh, r.distance_m)
    };
    let (up, up_m) = energy(low, high);
    let (down, down_m) = energy(high, low);
    eprintln!("uphill {up:.0} Wh over {up_m:.0} m, downhill {down:.0} Wh over {down_m:.0} m");
    assert!(up > down + 200.0, "uphill {up} vs downhill {down}");
}
