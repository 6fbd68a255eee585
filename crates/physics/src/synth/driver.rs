//! How a driver drives: longitudinal peaks and jerk for the hill model, the lateral
//! envelope that sets corner speeds, the clothoid easement time and the corner model.

use serde::{Deserialize, Serialize};

use super::SynthError;

/// Which piecewise corner model shapes a corner (thesis §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CornerModel {
    /// Decelerate fully on the straight, clothoid in, arc, clothoid out, then accelerate
    /// (Tables 3-9…3-11): longitudinal and lateral accelerations never overlap.
    #[default]
    NineRegion,
    /// Steering begins while still decelerating and acceleration begins while still
    /// unwinding (Tables 3-6…3-8): how people actually drive.
    SevenRegion,
}

impl CornerModel {
    /// Parses the command-line form `9` or `7` (also the serde names).
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "9" | "nine_region" => Some(Self::NineRegion),
            "7" | "seven_region" => Some(Self::SevenRegion),
            _ => None,
        }
    }
}

/// A driver profile. Every number is required in JSON so a file says exactly what it
/// means; only `corner_model` defaults (to the 9-region model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Driver {
    /// A_latmax of the lateral envelope a_lat ≤ A_latmax − ΔC_max·v² (thesis eq. 2-13).
    pub a_lat_max_mps2: f64,
    /// ΔC_max, the path-curvature variation the driver allows for, in km⁻¹.
    pub delta_c_max_per_km: f64,
    /// Peak longitudinal acceleration of the hill model.
    pub accel_peak_mps2: f64,
    /// Peak longitudinal deceleration (a positive number).
    pub decel_peak_mps2: f64,
    /// Constant jerk of every acceleration ramp (a positive number).
    pub jerk_mps3: f64,
    /// Clothoid easement time t_E: curvature rises at E_r = k / t_E.
    pub easement_time_s: f64,
    #[serde(default)]
    pub corner_model: CornerModel,
}

/// Accepted ranges, wide enough for any road-legal driver, narrow enough to catch a unit
/// mistake (m/s² vs g, km⁻¹ vs m⁻¹).
const RANGES: [(&str, f64, f64); 6] = [
    ("a_lat_max_mps2", 0.5, 9.81),
    ("delta_c_max_per_km", 0.0, 50.0),
    ("accel_peak_mps2", 0.2, 6.0),
    ("decel_peak_mps2", 0.2, 9.81),
    ("jerk_mps3", 0.1, 30.0),
    ("easement_time_s", 0.1, 10.0),
];

impl Driver {
    /// ΔC_max in m⁻¹, the unit the envelope formula needs.
    pub fn delta_c_max_per_m(&self) -> f64 {
        self.delta_c_max_per_km / 1000.0
    }

    /// Checks every field against its sane range; the error names the field.
    pub fn validate(&self) -> Result<(), SynthError> {
        let values = [
            self.a_lat_max_mps2,
            self.delta_c_max_per_km,
            self.accel_peak_mps2,
            self.decel_peak_mps2,
            self.jerk_mps3,
            self.easement_time_s,
        ];
        for ((field, min, max), value) in RANGES.iter().zip(values) {
            if !value.is_finite() || value < *min || value > *max {
                return Err(SynthError::InvalidDriver {
                    field,
                    problem: format!("{value} is outside [{min}, {max}]"),
                });
            }
        }
        Ok(())
    }

    /// Corner speed from the lateral envelope (MODEL.md §2): with a_lat = k·v², the
    /// largest v with k·v² ≤ A_latmax − ΔC_max·v² is √(A_latmax / (k + ΔC_max)).
    pub fn envelope_speed_mps(&self, curvature_per_m: f64) -> f64 {
        (self.a_lat_max_mps2 / (curvature_per_m + self.delta_c_max_per_m())).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::drivers;

    #[test]
    fn typical_driver_meets_both_thesis_data_points() {
        let driver = drivers::get("typical").unwrap();
        // Table 3-5: a 15 m corner taken at 15 mph (6.706 m/s), within a few percent.
        let v_15m = driver.envelope_speed_mps(1.0 / 15.0);
        assert!((v_15m - 6.706).abs() < 0.25, "15 m corner at {v_15m} m/s");
        // Table 2-3: highway curves of several hundred metres need no slowing at 105 km/h.
        assert!(driver.envelope_speed_mps(1.0 / 700.0) > 105.0 / 3.6);
    }

    #[test]
    fn out_of_range_values_name_the_field() {
        let mut driver = drivers::get("typical").unwrap();
        driver.jerk_mps3 = -1.0;
        let message = driver.validate().unwrap_err().to_string();
        assert!(message.contains("jerk_mps3"), "{message}");
        let mut driver = drivers::get("typical").unwrap();
        driver.a_lat_max_mps2 = f64::NAN;
        assert!(
            driver
                .validate()
                .unwrap_err()
                .to_string()
                .contains("a_lat_max_mps2")
        );
    }

    #[test]
    fn json_rejects_unknown_fields() {
        let text = r#"{"a_lat_max_mps2": 3.2, "delta_c_max_per_km": 2, "accel_peak_mps2": 2,
            "decel_peak_mps2": 2, "jerk_mps3": 1, "easement_time_s": 2, "speed": 3}"#;
        assert!(serde_json::from_str::<Driver>(text).is_err());
        let text = r#"{"a_lat_max_mps2": 3.2, "delta_c_max_per_km": 2, "accel_peak_mps2": 2,
            "decel_peak_mps2": 2, "jerk_mps3": 1, "easement_time_s": 2, "corner_model": "seven_region"}"#;
        let driver: Driver = serde_json::from_str(text).unwrap();
        assert_eq!(driver.corner_model, CornerModel::SevenRegion);
    }
}
