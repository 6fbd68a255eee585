//! The input of every simulation: a drive as time and speed samples, with optional grade
//! and lateral acceleration. Struct-of-arrays, because the powertrain loop reads it
//! sequentially millions of times a second.

use thiserror::Error;

/// A drive: `time_s[i]`, `speed_mps[i]` and, when present, `grade[i]` (rise over run)
/// and `lat_accel_mps2[i]` (magnitude of lateral acceleration). `grade` and
/// `lat_accel_mps2` are either empty (flat road, straight road) or as long as `time_s`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriveTrace {
    pub time_s: Vec<f64>,
    pub speed_mps: Vec<f64>,
    pub grade: Vec<f64>,
    pub lat_accel_mps2: Vec<f64>,
}

/// Why a trace cannot be simulated. `index` is the 0-based sample.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TraceError {
    #[error("the trace is empty: at least two samples are needed")]
    Empty,
    #[error("sample {index}: time {time_s} s does not increase")]
    TimeNotIncreasing { index: usize, time_s: f64 },
    #[error("sample {index}: {field} is not finite")]
    NotFinite { index: usize, field: &'static str },
    #[error("sample {index}: speed {speed_mps} m/s is negative")]
    NegativeSpeed { index: usize, speed_mps: f64 },
    #[error("{field} has {got} samples, but time_s has {expected}")]
    LengthMismatch {
        field: &'static str,
        expected: usize,
        got: usize,
    },
}

impl DriveTrace {
    /// A trace on flat, straight road.
    pub fn new(time_s: Vec<f64>, speed_mps: Vec<f64>) -> Self {
        Self {
            time_s,
            speed_mps,
            grade: Vec::new(),
            lat_accel_mps2: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Checks every invariant the powertrain relies on, so its hot loop need not.
    pub fn validate(&self) -> Result<(), TraceError> {
        let n = self.time_s.len();
        if n < 2 {
            return Err(TraceError::Empty);
        }
        for (field, got) in [
            ("speed_mps", self.speed_mps.len()),
            ("grade", self.grade.len()),
            ("lat_accel_mps2", self.lat_accel_mps2.len()),
        ] {
            let optional = field != "speed_mps";
            if got != n && !(optional && got == 0) {
                return Err(TraceError::LengthMismatch {
                    field,
                    expected: n,
                    got,
                });
            }
        }
        for index in 0..n {
            let time_s = self.time_s[index];
            if !time_s.is_finite() {
                return Err(TraceError::NotFinite {
                    index,
                    field: "time_s",
                });
            }
            if index > 0 && time_s <= self.time_s[index - 1] {
                return Err(TraceError::TimeNotIncreasing { index, time_s });
            }
            let speed_mps = self.speed_mps[index];
            if !speed_mps.is_finite() {
                return Err(TraceError::NotFinite {
                    index,
                    field: "speed_mps",
                });
            }
            if speed_mps < 0.0 {
                return Err(TraceError::NegativeSpeed { index, speed_mps });
            }
        }
        for (field, values) in [
            ("grade", &self.grade),
            ("lat_accel_mps2", &self.lat_accel_mps2),
        ] {
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(TraceError::NotFinite { index, field });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_time_that_does_not_increase() {
        let trace = DriveTrace::new(vec![0.0, 1.0, 1.0], vec![0.0, 1.0, 2.0]);
        assert_eq!(
            trace.validate(),
            Err(TraceError::TimeNotIncreasing {
                index: 2,
                time_s: 1.0
            })
        );
    }

    #[test]
    fn rejects_negative_speed_and_short_optional_columns() {
        let trace = DriveTrace::new(vec![0.0, 1.0], vec![0.0, -1.0]);
        assert!(matches!(
            trace.validate(),
            Err(TraceError::NegativeSpeed { index: 1, .. })
        ));
        let mut trace = DriveTrace::new(vec![0.0, 1.0], vec![0.0, 1.0]);
        trace.grade = vec![0.0];
        assert!(matches!(
            trace.validate(),
            Err(TraceError::LengthMismatch { field: "grade", .. })
        ));
    }
}
