//! The FASTSim-derived presets against FASTSim 2.1.5 itself on the EPA cycles: the
//! conversion in tools/fastsim_presets.py (coast-down from Cd·A and Crr, a loss map fitted
//! to a power-only efficiency curve, a Willans line fitted to an engine map) is approximate,
//! but a unit slip or a lost term would be far outside these bounds.
//!
//! Reference figures: `benches/fastsim_baseline.py` (FASTSim 2.1.5 `RustSimDrive`,
//! `electric_kwh_per_mi`, i.e. battery energy from the SOC change, and `mpgge`); the motor
//! losses on flat and graded drives: `tools/fastsim_presets.py`.

use ecoroute::cli::trace_csv::parse_trace_csv;
use ecoroute::powertrain::{DriveTrace, presets, simulate};

const CYCLES: [&str; 3] = ["udds", "hwfet", "us06"];
const LITRES_PER_GALLON: f64 = 3.785411784;
const METERS_PER_MILE: f64 = 1609.344;

fn cycle(name: &str) -> DriveTrace {
    let path = format!("{}/../shared/cycles/{name}.csv", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    parse_trace_csv(&text, &path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn battery_electric_presets_track_fastsim() {
    // Wh/mi drawn from the cells, FASTSim 2.1.5 on udds, hwfet, us06.
    let fastsim = [
        ("bolt-2017", [167.7, 206.8, 281.4]),
        ("leaf-2016", [162.1, 208.5, 285.2]),
        ("model3-2022", [151.2, 160.7, 215.9]),
    ];
    for (name, reference) in fastsim {
        let v = presets::get(name).unwrap();
        for (c, want) in CYCLES.iter().zip(reference) {
            let r = simulate(&v, &cycle(c)).unwrap();
            let got = r.source_wh / (r.distance_m / METERS_PER_MILE);
            let rel = got / want - 1.0;
            eprintln!(
                "{name} {c}: {got:.1} Wh/mi from the cells, FASTSim {want} ({:+.2} %)",
                rel * 100.0
            );
            assert!(rel.abs() < 0.06, "{name} {c}: {got} vs {want}");
            assert!(r.ac_wh_per_mi > r.dc_wh_per_mi);
        }
    }
}

/// The grade profiles of tools/fastsim_presets.py, against the trapezoid distance d at each
/// sample: "hills" 0.06·sin(2π·d/4 km), "pass" +6 % for the first half of the distance and
/// −6 % for the second.
fn graded(mut trace: DriveTrace, profile: &str) -> DriveTrace {
    let (t, v) = (&trace.time_s, &trace.speed_mps);
    let mut distance_m = vec![0.0; t.len()];
    for i in 1..t.len() {
        distance_m[i] = distance_m[i - 1] + 0.5 * (v[i] + v[i - 1]) * (t[i] - t[i - 1]);
    }
    let half = distance_m.last().copied().unwrap_or(0.0) / 2.0;
    trace.grade = distance_m
        .iter()
        .map(|&d| match profile {
            "hills" => 0.06 * (2.0 * std::f64::consts::PI * d / 4000.0).sin(),
            "pass" if d < half => 0.06,
            "pass" => -0.06,
            _ => 0.0,
        })
        .collect();
    trace
}

#[test]
fn full_range_loss_maps_track_fastsims_motor_losses_flat_and_graded() {
    // FASTSim 2.1.5's motor-plus-transmission loss in Wh (electrical power into the motor
    // minus wheel power) on udds, hwfet, us06: flat, on rolling hills, over a pass. The
    // earlier fit (up to 40 % load) lost 2…26 % less flat and 18…39 % less graded (Bolt).
    let fastsim = [
        (
            "bolt-2017",
            [
                ("flat", [294.2, 272.8, 315.1]),
                ("hills", [361.9, 339.0, 354.6]),
                ("pass", [430.8, 450.1, 401.6]),
            ],
        ),
        (
            "leaf-2016",
            [
                ("flat", [230.9, 218.8, 270.1]),
                ("hills", [281.4, 271.9, 312.8]),
                ("pass", [341.2, 362.1, 360.8]),
            ],
        ),
    ];
    for (name, profiles) in fastsim {
        let v = presets::get(name).unwrap();
        let (mut ours, mut theirs) = (0.0, 0.0);
        for (profile, reference) in profiles {
            // The map has no term linear in torque: steady climbs at speed (HWFET over the
            // pass) stay ~20 % low, so the pass has the wider bound.
            let bound = if profile == "pass" { 0.25 } else { 0.12 };
            for (c, want) in CYCLES.iter().zip(reference) {
                let r = simulate(&v, &graded(cycle(c), profile)).unwrap();
                let got = r.breakdown.motor_loss_wh;
                let rel = got / want - 1.0;
                eprintln!(
                    "{name} {c} {profile}: motor loss {got:.1} Wh, FASTSim {want} ({:+.2} %)",
                    rel * 100.0
                );
                assert!(rel.abs() < bound, "{name} {c} {profile}: {got} vs {want}");
                ours += got;
                theirs += want;
            }
        }
        let rel = ours / theirs - 1.0;
        eprintln!(
            "{name}: nine drives {ours:.1} Wh, FASTSim {theirs:.1} ({:+.2} %)",
            rel * 100.0
        );
        assert!(rel.abs() < 0.05, "{name}: {ours} vs {theirs}");
    }
}

#[test]
fn combustion_preset_tracks_fastsim() {
    let v = presets::get("fusion-2012").unwrap();
    for (c, want_mpg) in CYCLES.iter().zip([33.83, 46.01, 30.19]) {
        let r = simulate(&v, &cycle(c)).unwrap();
        let fuel = r.fuel.unwrap();
        let mpg = (r.distance_m / METERS_PER_MILE) / (fuel.litres / LITRES_PER_GALLON);
        let rel = mpg / want_mpg - 1.0;
        eprintln!(
            "fusion-2012 {c}: {mpg:.2} mpg, FASTSim {want_mpg} ({:+.2} %)",
            rel * 100.0
        );
        assert!(rel.abs() < 0.04, "{c}: {mpg} vs {want_mpg}");
        assert!((fuel.co2_g / fuel.litres - 2347.7).abs() < 1e-9);
    }
}
