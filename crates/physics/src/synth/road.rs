//! The 1-D description of a stretch of road that synthesis drives: segments (length,
//! speed limit, grade), corners, stops. Routing builds one per candidate path; the
//! scenario JSON is turned into one.

use serde::{Deserialize, Serialize};

use super::SynthError;

/// A piece of road with one speed limit and one grade.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSegment {
    pub length_m: f64,
    pub speed_limit_mps: f64,
    /// Rise over run.
    #[serde(default)]
    pub grade: f64,
}

/// A road corner. `at_m` is where its middle lies, measured from the start of the road.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Corner {
    pub at_m: f64,
    pub radius_m: f64,
    /// The sweep of the corner, in (0, 180].
    pub angle_deg: f64,
    /// Cornering speed; when absent the driver's lateral envelope sets it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
}

impl Corner {
    pub fn curvature_per_m(&self) -> f64 {
        1.0 / self.radius_m
    }

    pub fn angle_rad(&self) -> f64 {
        self.angle_deg.to_radians()
    }
}

/// A stretch of road from `start_speed_mps` (usually rest) to `end_speed_mps`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Road {
    pub segments: Vec<RoadSegment>,
    /// Any order; overlapping corners are allowed (the sharper curvature wins).
    pub corners: Vec<Corner>,
    /// Full stops (signs, lights), metres from the start.
    pub stops_at_m: Vec<f64>,
    /// Standstill time at each stop.
    pub stop_dwell_s: f64,
    pub start_speed_mps: f64,
    pub end_speed_mps: f64,
}

/// Largest speed limit accepted: 100 m/s is 360 km/h, anything above is a unit mistake.
const MAX_SPEED_MPS: f64 = 100.0;
/// Slowest speed limit or corner speed accepted: below walking pace is a unit mistake, and
/// would make a drive of absurd duration.
const MIN_SPEED_MPS: f64 = 0.5;
/// Steepest grade accepted (rise over run); public roads stay well below 40 %.
const MAX_GRADE: f64 = 0.5;

fn invalid(field: String, problem: impl Into<String>) -> SynthError {
    SynthError::InvalidRoad {
        field,
        problem: problem.into(),
    }
}

pub(crate) fn check_range(
    field: impl Fn() -> String,
    value: f64,
    min: f64,
    max: f64,
    inclusive_min: bool,
) -> Result<(), SynthError> {
    let above_min = if inclusive_min {
        value >= min
    } else {
        value > min
    };
    if !value.is_finite() || !above_min || value > max {
        let open = if inclusive_min { "[" } else { "(" };
        return Err(invalid(
            field(),
            format!("{value} is outside {open}{min}, {max}]"),
        ));
    }
    Ok(())
}

impl Road {
    /// A road of one segment.
    pub fn uniform(length_m: f64, speed_limit_mps: f64, grade: f64) -> Self {
        Self {
            segments: vec![RoadSegment {
                length_m,
                speed_limit_mps,
                grade,
            }],
            ..Self::default()
        }
    }

    pub fn length_m(&self) -> f64 {
        self.segments.iter().map(|segment| segment.length_m).sum()
    }

    /// Checks every field; the error names it (`segments[2].length_m`, `corners[0].radius_m`).
    pub fn validate(&self) -> Result<(), SynthError> {
        if self.segments.is_empty() {
            return Err(invalid("segments".into(), "at least one segment is needed"));
        }
        for (i, segment) in self.segments.iter().enumerate() {
            check_range(
                || format!("segments[{i}].length_m"),
                segment.length_m,
                0.0,
                1e8,
                false,
            )?;
            check_range(
                || format!("segments[{i}].speed_limit_mps"),
                segment.speed_limit_mps,
                MIN_SPEED_MPS,
                MAX_SPEED_MPS,
                true,
            )?;
            check_range(
                || format!("segments[{i}].grade"),
                segment.grade,
                -MAX_GRADE,
                MAX_GRADE,
                true,
            )?;
        }
        let length_m = self.length_m();
        for (i, corner) in self.corners.iter().enumerate() {
            validate_corner(i, corner, length_m)?;
        }
        for (i, &at_m) in self.stops_at_m.iter().enumerate() {
            check_range(|| format!("stops_at_m[{i}]"), at_m, 0.0, length_m, true)?;
        }
        check_range(
            || "stop_dwell_s".into(),
            self.stop_dwell_s,
            0.0,
            3600.0,
            true,
        )?;
        check_range(
            || "start_speed_mps".into(),
            self.start_speed_mps,
            0.0,
            MAX_SPEED_MPS,
            true,
        )?;
        check_range(
            || "end_speed_mps".into(),
            self.end_speed_mps,
            0.0,
            MAX_SPEED_MPS,
            true,
        )?;
        Ok(())
    }
}

pub(crate) fn validate_corner(i: usize, corner: &Corner, length_m: f64) -> Result<(), SynthError> {
    if !corner.at_m.is_finite() || corner.at_m < 0.0 || corner.at_m > length_m {
        return Err(invalid(
            format!("corners[{i}].at_m"),
            format!("{} lies outside the road [0, {length_m}] m", corner.at_m),
        ));
    }
    check_range(
        || format!("corners[{i}].radius_m"),
        corner.radius_m,
        0.0,
        1e7,
        false,
    )?;
    check_range(
        || format!("corners[{i}].angle_deg"),
        corner.angle_deg,
        0.0,
        180.0,
        false,
    )?;
    if let Some(speed_mps) = corner.speed_mps {
        check_range(
            || format!("corners[{i}].speed_mps"),
            speed_mps,
            MIN_SPEED_MPS,
            MAX_SPEED_MPS,
            true,
        )?;
    }
    Ok(())
}

/// Where a speed limit starts, in a scenario's `speed_zones`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedZone {
    pub from_m: f64,
    pub speed_limit_mps: f64,
}

/// Where a grade starts, in a scenario's `grade_profile`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GradePoint {
    pub from_m: f64,
    pub grade: f64,
}

/// A route scenario as JSON: one stretch of road, rest to rest unless told otherwise.
///
/// The minimal form is `{"length_m", "speed_limit_mps", "corners", "stops_at_m", "grade"}`;
/// `speed_zones` and `grade_profile` (each a list of changes by `from_m`, the first at 0)
/// replace `speed_limit_mps` and `grade` when given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub length_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_limit_mps: Option<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub speed_zones: Vec<SpeedZone>,
    #[serde(default)]
    pub corners: Vec<Corner>,
    #[serde(default)]
    pub stops_at_m: Vec<f64>,
    #[serde(default)]
    pub stop_dwell_s: f64,
    #[serde(default)]
    pub grade: f64,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grade_profile: Vec<GradePoint>,
    #[serde(default)]
    pub start_speed_mps: f64,
    #[serde(default)]
    pub end_speed_mps: f64,
}

impl Scenario {
    /// Parses and validates scenario JSON; serde's message carries line and column.
    pub fn from_json(text: &str) -> Result<Self, SynthError> {
        let scenario: Self =
            serde_json::from_str(text).map_err(|error| SynthError::InvalidScenario {
                problem: error.to_string(),
            })?;
        scenario.to_road()?;
        Ok(scenario)
    }

    /// The road this scenario describes, validated. Errors name the scenario's field.
    pub fn to_road(&self) -> Result<Road, SynthError> {
        check_range(|| "length_m".into(), self.length_m, 0.0, 1e8, false)?;
        let zones = if self.speed_zones.is_empty() {
            let Some(limit) = self.speed_limit_mps else {
                return Err(invalid(
                    "speed_limit_mps".into(),
                    "missing: give speed_limit_mps or speed_zones",
                ));
            };
            check_range(
                || "speed_limit_mps".into(),
                limit,
                MIN_SPEED_MPS,
                MAX_SPEED_MPS,
                true,
            )?;
            vec![(0.0, limit)]
        } else {
            if self.speed_limit_mps.is_some() {
                return Err(invalid(
                    "speed_limit_mps".into(),
                    "give either speed_limit_mps or speed_zones, not both",
                ));
            }
            let mut zones = Vec::new();
            for (i, zone) in self.speed_zones.iter().enumerate() {
                check_change(
                    i,
                    "speed_zones",
                    zone.from_m,
                    zones.last().map(|(at, _)| *at),
                    self.length_m,
                )?;
                check_range(
                    || format!("speed_zones[{i}].speed_limit_mps"),
                    zone.speed_limit_mps,
                    MIN_SPEED_MPS,
                    MAX_SPEED_MPS,
                    true,
                )?;
                zones.push((zone.from_m, zone.speed_limit_mps));
            }
            zones
        };
        let grades = if self.grade_profile.is_empty() {
            check_range(|| "grade".into(), self.grade, -MAX_GRADE, MAX_GRADE, true)?;
            vec![(0.0, self.grade)]
        } else {
            if self.grade != 0.0 {
                return Err(invalid(
                    "grade".into(),
                    "give either grade or grade_profile, not both",
                ));
            }
            let mut grades = Vec::new();
            for (i, point) in self.grade_profile.iter().enumerate() {
                check_change(
                    i,
                    "grade_profile",
                    point.from_m,
                    grades.last().map(|(at, _)| *at),
                    self.length_m,
                )?;
                check_range(
                    || format!("grade_profile[{i}].grade"),
                    point.grade,
                    -MAX_GRADE,
                    MAX_GRADE,
                    true,
                )?;
                grades.push((point.from_m, point.grade));
            }
            grades
        };
        // Segments between every change of limit or grade.
        let mut cuts: Vec<f64> = zones
            .iter()
            .chain(grades.iter())
            .map(|(at, _)| *at)
            .collect();
        cuts.push(self.length_m);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let value_at = |changes: &[(f64, f64)], at_m: f64| {
            changes
                .iter()
                .take_while(|(from_m, _)| *from_m <= at_m)
                .last()
                .map_or(changes[0].1, |(_, value)| *value)
        };
        let segments = cuts
            .windows(2)
            .map(|cut| RoadSegment {
                length_m: cut[1] - cut[0],
                speed_limit_mps: value_at(&zones, cut[0]),
                grade: value_at(&grades, cut[0]),
            })
            .collect();
        let road = Road {
            segments,
            corners: self.corners.clone(),
            stops_at_m: self.stops_at_m.clone(),
            stop_dwell_s: self.stop_dwell_s,
            start_speed_mps: self.start_speed_mps,
            end_speed_mps: self.end_speed_mps,
        };
        road.validate()?;
        Ok(road)
    }
}

/// A list of changes starts at 0, increases strictly and stays on the road.
fn check_change(
    i: usize,
    list: &str,
    from_m: f64,
    previous_m: Option<f64>,
    length_m: f64,
) -> Result<(), SynthError> {
    let field = || format!("{list}[{i}].from_m");
    match previous_m {
        None if from_m != 0.0 => Err(invalid(
            field(),
            format!("the first change must be at 0, not {from_m}"),
        )),
        Some(previous_m) if from_m.is_nan() || from_m <= previous_m => Err(invalid(
            field(),
            format!("{from_m} does not increase (previous {previous_m})"),
        )),
        _ if !from_m.is_finite() || from_m >= length_m => Err(invalid(
            field(),
            format!("{from_m} is not before the end {length_m}"),
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ISSUE_FORM: &str = r#"{"length_m": 1094.4, "speed_limit_mps": 15.646, "corners": [{"at_m": 547.2,
        "radius_m": 15, "angle_deg": 90, "speed_mps": 6.706}], "stops_at_m": [], "grade": 0.0}"#;

    #[test]
    fn accepts_the_issue_form() {
        let road = Scenario::from_json(ISSUE_FORM).unwrap().to_road().unwrap();
        assert_eq!(road.segments.len(), 1);
        assert!((road.length_m() - 1094.4).abs() < 1e-9);
        assert_eq!(road.corners[0].speed_mps, Some(6.706));
    }

    #[test]
    fn zones_and_grades_become_segments() {
        let text = r#"{"length_m": 1000, "speed_zones": [{"from_m": 0, "speed_limit_mps": 10},
            {"from_m": 400, "speed_limit_mps": 20}], "grade_profile": [{"from_m": 0, "grade": 0.01},
            {"from_m": 600, "grade": -0.02}]}"#;
        let road = Scenario::from_json(text).unwrap().to_road().unwrap();
        let lengths: Vec<f64> = road.segments.iter().map(|s| s.length_m).collect();
        assert_eq!(lengths, vec![400.0, 200.0, 400.0]);
        assert_eq!(road.segments[1].speed_limit_mps, 20.0);
        assert_eq!(road.segments[1].grade, 0.01);
        assert_eq!(road.segments[2].grade, -0.02);
    }

    #[test]
    fn bad_scenarios_name_the_field() {
        let cases = [
            (r#"{"length_m": -5, "speed_limit_mps": 10}"#, "length_m"),
            (
                r#"{"length_m": 100, "speed_limit_mps": 10, "corners": [{"at_m": 50, "radius_m": -15, "angle_deg": 90}]}"#,
                "corners[0].radius_m",
            ),
            (
                r#"{"length_m": 100, "speed_limit_mps": 10, "corners": [{"at_m": 150, "radius_m": 15, "angle_deg": 90}]}"#,
                "corners[0].at_m",
            ),
            (
                r#"{"length_m": 100, "speed_limit_mps": 10, "corners": [{"at_m": 50, "radius_m": 15, "angle_deg": 0}]}"#,
                "corners[0].angle_deg",
            ),
            (
                r#"{"length_m": 100, "speed_limit_mps": 10, "corners": [{"at_m": 50, "radius_m": 15, "angle_deg": 190}]}"#,
                "corners[0].angle_deg",
            ),
            (
                r#"{"length_m": 100, "speed_limit_mps": 10, "stops_at_m": [120]}"#,
                "stops_at_m[0]",
            ),
            (r#"{"length_m": 100}"#, "speed_limit_mps"),
            (
                r#"{"length_m": 100, "speed_limit_mps": 10, "colour": 1}"#,
                "colour",
            ),
        ];
        for (text, field) in cases {
            let message = Scenario::from_json(text).unwrap_err().to_string();
            assert!(message.contains(field), "{text}: {message}");
        }
    }
}
