//! Named driver presets, all in one place.
//!
//! Sources of the numbers:
//! - `typical`: thesis §2.4.2 — 50th-percentile longitudinal acceleration and deceleration
//!   of everyday city and arterial driving, about 2 m/s²; thesis §2.4.1 — on-road average
//!   clothoid easement time about 2 s; MODEL.md §2 — A_latmax ≈ 3.2 m/s² with
//!   ΔC_max = 2 km⁻¹ (a driver who knows the road) takes Table 3-5's 15 m corner at
//!   15 mph and Table 2-3's highway curves without slowing. Jerk 1 m/s³ makes each
//!   ramp to the 2 m/s² peak last 2 s, the same as the easement; with it Table 3-5's
//!   baseline takes 80 s as the thesis reports.
//! - `calm`: our judgment, not a measured percentile — 1.5 m/s² peaks with the same 2 s
//!   ramps, a slower 2.5 s easement and a lower 2.5 m/s² envelope peak.
//! - `brisk`: the thesis's example envelope peak 4.9 m/s² (0.5 g, Figure 2-12), 3 m/s²
//!   peaks reached in 1.5 s, 1.5 s easement and the 7-region corner (steering while
//!   braking, thesis §3.5 "how the average driver behaves").
//! - `unfamiliar`: `typical` with ΔC_max = 10 km⁻¹, the thesis's value for a driver who
//!   does not know the road; it forbids any curve above about 80 km/h (MODEL.md §2).

use super::driver::{CornerModel, Driver};

/// The driver used when a request, job or command names none.
pub const DEFAULT_DRIVER: &str = "typical";

/// Names of all presets, in order of aggressiveness.
pub fn names() -> &'static [&'static str] {
    &["calm", "typical", "unfamiliar", "brisk"]
}

/// The preset of that name, or `None`.
pub fn get(name: &str) -> Option<Driver> {
    let typical = Driver {
        a_lat_max_mps2: 3.2,
        delta_c_max_per_km: 2.0,
        accel_peak_mps2: 2.0,
        decel_peak_mps2: 2.0,
        jerk_mps3: 1.0,
        easement_time_s: 2.0,
        corner_model: CornerModel::NineRegion,
    };
    match name {
        "typical" => Some(typical),
        "calm" => Some(Driver {
            a_lat_max_mps2: 2.5,
            accel_peak_mps2: 1.5,
            decel_peak_mps2: 1.5,
            jerk_mps3: 0.75,
            easement_time_s: 2.5,
            ..typical
        }),
        "brisk" => Some(Driver {
            a_lat_max_mps2: 4.9,
            accel_peak_mps2: 3.0,
            decel_peak_mps2: 3.0,
            jerk_mps3: 2.0,
            easement_time_s: 1.5,
            corner_model: CornerModel::SevenRegion,
            ..typical
        }),
        "unfamiliar" => Some(Driver {
            delta_c_max_per_km: 10.0,
            ..typical
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_named_preset_exists_and_is_valid() {
        for name in names() {
            let driver = get(name).unwrap_or_else(|| panic!("{name} missing"));
            driver.validate().unwrap();
        }
        assert!(get("reckless").is_none());
    }

    #[test]
    fn unfamiliar_driver_slows_for_curves_above_80_kmh() {
        let driver = get("unfamiliar").unwrap();
        // Even a straight road: √(3.2 / 0.01) ≈ 17.9 m/s ≈ 64 km/h, below 80 km/h.
        assert!(driver.envelope_speed_mps(1.0 / 2000.0) < 80.0 / 3.6);
    }
}
