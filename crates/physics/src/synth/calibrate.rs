//! Fitting a driver to a recorded drive (the thesis's §2.7 future work): from time, speed
//! and lateral acceleration, the parameters of [`Driver`] that synthesis would drive like.
//!
//! - Acceleration and deceleration peaks: a high percentile of the longitudinal
//!   acceleration (from the speed trace) among the samples that accelerate, or brake. The
//!   hill model holds its peak through any long speed change, so the top of the
//!   distribution is the peak, while a percentile (not the maximum) ignores a spike.
//! - Jerk: the median rate of change of that acceleration where it is changing (the hill
//!   model's ramps run at one constant jerk).
//! - Easement time: the clothoid takes t_E for the curvature, and so the lateral
//!   acceleration at a nearly constant speed, to rise from zero to the corner's; each
//!   corner's rise (and fall) between 10 % and 90 % of its plateau lasts 0.8·t_E. The
//!   median over the corners' entries and exits.
//! - Lateral envelope a_lat ≤ A_latmax − ΔC_max·v² (eq. 2-13): a driver corners at the
//!   envelope, below it on the easements and anywhere they are not at their limit. Above
//!   18 km/h, the cornering samples are binned by speed, each bin's high quantile of
//!   a_lat stands for the envelope at that bin's mean v², and a least-squares line through
//!   those points gives A_latmax (intercept) and ΔC_max (minus the slope).
//!
//! Pure computation, no I/O; the HTTP layer turns yaw rate into a_lat = v·ω.

use serde::Serialize;

use super::{Driver, SynthError};

/// Below this speed, lateral acceleration says little about a driver's envelope
/// (parking, junction turns): the 18 km/h.
pub const ENVELOPE_MIN_SPEED_MPS: f64 = 5.0;

/// Fewest samples a recording must have.
pub const MIN_SAMPLES: usize = 20;

/// Most samples accepted (a day at 10 Hz), so a body cannot exhaust memory.
pub const MAX_SAMPLES: usize = 1_000_000;

/// Longitudinal acceleration below this magnitude counts as cruising.
const MOVING_ACCEL_MPS2: f64 = 0.1;
/// Lateral acceleration above this counts as cornering.
const CORNERING_MPS2: f64 = 0.3;
/// Quantile of the acceleration (and braking) samples taken as the peak.
const PEAK_QUANTILE: f64 = 0.95;
/// Quantile of a speed bin's cornering samples taken as the envelope there.
const ENVELOPE_QUANTILE: f64 = 0.95;
/// Width of a speed bin of the envelope fit.
const BIN_WIDTH_MPS: f64 = 1.0;
/// Fewest cornering samples a bin needs to count.
const MIN_BIN_SAMPLES: usize = 5;
/// Jerk below this is rounding in a held acceleration, not a ramp.
const MIN_JERK_MPS3: f64 = 0.05;

/// What [`calibrate_driver`] found, with how much data each part rests on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriverFit {
    pub a_lat_max_mps2: f64,
    pub delta_c_max_per_km: f64,
    pub accel_peak_mps2: f64,
    pub decel_peak_mps2: f64,
    pub jerk_mps3: f64,
    pub easement_time_s: f64,
    /// Speed bins (and so envelope points) the lateral fit used.
    pub envelope_bins: usize,
    /// Corner entries and exits the easement time is the median of.
    pub easements: usize,
    /// Root-mean-square distance of the envelope points from the fitted line, m/s².
    pub envelope_rms_mps2: f64,
}

impl DriverFit {
    /// `base` with the fitted parameters (its corner model kept), checked like any driver.
    pub fn apply(&self, base: &Driver) -> Result<Driver, SynthError> {
        let driver = Driver {
            a_lat_max_mps2: self.a_lat_max_mps2,
            delta_c_max_per_km: self.delta_c_max_per_km,
            accel_peak_mps2: self.accel_peak_mps2,
            decel_peak_mps2: self.decel_peak_mps2,
            jerk_mps3: self.jerk_mps3,
            easement_time_s: self.easement_time_s,
            corner_model: base.corner_model,
        };
        driver.validate()?;
        Ok(driver)
    }
}

fn recording(field: &str, problem: impl Into<String>) -> SynthError {
    SynthError::InvalidRecording {
        field: field.to_owned(),
        problem: problem.into(),
    }
}

fn not_enough(problem: impl Into<String>) -> SynthError {
    SynthError::NotEnoughData {
        problem: problem.into(),
    }
}

fn check_recording(time_s: &[f64], speed_mps: &[f64], lat_mps2: &[f64]) -> Result<(), SynthError> {
    let n = time_s.len();
    if !(MIN_SAMPLES..=MAX_SAMPLES).contains(&n) {
        return Err(recording(
            "time_s",
            format!("needs {MIN_SAMPLES} to {MAX_SAMPLES} samples, got {n}"),
        ));
    }
    for (field, len) in [
        ("speed_mps", speed_mps.len()),
        ("lat_accel_mps2", lat_mps2.len()),
    ] {
        if len != n {
            return Err(recording(
                field,
                format!("has {len} samples but time_s has {n}"),
            ));
        }
    }
    for (i, pair) in time_s.windows(2).enumerate() {
        if !(pair[0].is_finite() && pair[1].is_finite() && pair[1] > pair[0]) {
            return Err(recording(
                "time_s",
                format!(
                    "must increase: time_s[{}] = {} then time_s[{}] = {}",
                    i,
                    pair[0],
                    i + 1,
                    pair[1]
                ),
            ));
        }
    }
    for (i, &v) in speed_mps.iter().enumerate() {
        if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
            return Err(recording(
                "speed_mps",
                format!("speed_mps[{i}] = {v} is outside [0, 100]"),
            ));
        }
    }
    for (i, &a) in lat_mps2.iter().enumerate() {
        if !(a.is_finite() && a.abs() <= 30.0) {
            return Err(recording(
                "lat_accel_mps2",
                format!("lat_accel_mps2[{i}] = {a} is outside [-30, 30]"),
            ));
        }
    }
    Ok(())
}

/// Central differences (one-sided at the ends) of `y` over `t`.
fn derivative(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            (y[b] - y[a]) / (t[b] - t[a])
        })
        .collect()
}

/// The `q` quantile (0..=1) of `values` by linear interpolation; `None` when empty.
fn quantile(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (values.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(values[lo] + (values[hi] - values[lo]) * (pos - lo as f64))
}

/// Fits a driver to a recorded drive: `time_s` increasing, `speed_mps` ≥ 0, and the
/// lateral acceleration (either sign) at each sample. The recording must hold speed
/// changes both ways and corners at two or more speeds above 18 km/h.
pub fn calibrate_driver(
    time_s: &[f64],
    speed_mps: &[f64],
    lat_accel_mps2: &[f64],
) -> Result<DriverFit, SynthError> {
    check_recording(time_s, speed_mps, lat_accel_mps2)?;
    let accel = derivative(time_s, speed_mps);
    let jerk = derivative(time_s, &accel);
    let lat: Vec<f64> = lat_accel_mps2.iter().map(|a| a.abs()).collect();

    let mut accelerating: Vec<f64> = accel
        .iter()
        .copied()
        .filter(|&a| a > MOVING_ACCEL_MPS2)
        .collect();
    let mut braking: Vec<f64> = accel
        .iter()
        .filter(|&&a| a < -MOVING_ACCEL_MPS2)
        .map(|a| -a)
        .collect();
    let accel_peak_mps2 = quantile(&mut accelerating, PEAK_QUANTILE)
        .ok_or_else(|| not_enough("the drive never accelerates"))?;
    let decel_peak_mps2 = quantile(&mut braking, PEAK_QUANTILE)
        .ok_or_else(|| not_enough("the drive never brakes"))?;
    let mut ramps: Vec<f64> = jerk
        .iter()
        .map(|j| j.abs())
        .filter(|&j| j > MIN_JERK_MPS3)
        .collect();
    let jerk_mps3 =
        quantile(&mut ramps, 0.5).ok_or_else(|| not_enough("the acceleration never changes"))?;

    let (easement_time_s, easements) = easement_time(time_s, speed_mps, &lat)?;
    let envelope = envelope_fit(speed_mps, &lat)?;
    Ok(DriverFit {
        a_lat_max_mps2: envelope.intercept,
        delta_c_max_per_km: envelope.delta_c_per_m * 1000.0,
        accel_peak_mps2,
        decel_peak_mps2,
        jerk_mps3,
        easement_time_s,
        envelope_bins: envelope.bins,
        easements,
        envelope_rms_mps2: envelope.rms,
    })
}

/// Median over every corner (a run of cornering samples above the envelope speed) of its
/// entry's and exit's 10–90 % rise time divided by 0.8.
fn easement_time(
    time_s: &[f64],
    speed_mps: &[f64],
    lat: &[f64],
) -> Result<(f64, usize), SynthError> {
    let n = lat.len();
    let mut estimates = Vec::new();
    let mut i = 0;
    while i < n {
        if lat[i] <= CORNERING_MPS2 {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && lat[i] > CORNERING_MPS2 {
            i += 1;
        }
        // Widen to where the lateral acceleration leaves and returns to straight-road level.
        let lo = start.saturating_sub(1);
        let hi = i.min(n - 1);
        let episode = &lat[lo..=hi];
        let mean_speed = speed_mps[lo..=hi].iter().sum::<f64>() / episode.len() as f64;
        if mean_speed < ENVELOPE_MIN_SPEED_MPS || hi - lo < 4 {
            continue;
        }
        let mut plateau_samples = episode.to_vec();
        let Some(plateau) = quantile(&mut plateau_samples, 0.9) else {
            continue;
        };
        let crossing = |range: &mut dyn Iterator<Item = usize>, level: f64| -> Option<f64> {
            // Time at which the (monotone, here) lateral acceleration passes `level`,
            // interpolated between the two samples either side.
            let mut previous: Option<usize> = None;
            for k in range {
                if let Some(p) = previous {
                    let (a, b) = (lat[p], lat[k]);
                    if (a - level) * (b - level) <= 0.0 && a != b {
                        let f = (level - a) / (b - a);
                        return Some(time_s[p] + f * (time_s[k] - time_s[p]));
                    }
                }
                previous = Some(k);
            }
            None
        };
        let (low, high) = (0.1 * plateau, 0.9 * plateau);
        if let (Some(t10), Some(t90)) = (
            crossing(&mut (lo..=hi), low),
            crossing(&mut (lo..=hi), high),
        ) && t90 > t10
        {
            estimates.push((t90 - t10) / 0.8);
        }
        if let (Some(t10), Some(t90)) = (
            crossing(&mut (lo..=hi).rev(), low),
            crossing(&mut (lo..=hi).rev(), high),
        ) && t10 > t90
        {
            estimates.push((t10 - t90) / 0.8);
        }
    }
    let count = estimates.len();
    let median = quantile(&mut estimates, 0.5)
        .ok_or_else(|| not_enough("no corner above 18 km/h to time an easement on"))?;
    Ok((median, count))
}

struct Envelope {
    intercept: f64,
    delta_c_per_m: f64,
    bins: usize,
    rms: f64,
}

fn envelope_fit(speed_mps: &[f64], lat: &[f64]) -> Result<Envelope, SynthError> {
    // bin -> (cornering a_lat samples, sum of their v²)
    let mut bins: std::collections::BTreeMap<i64, (Vec<f64>, f64)> = Default::default();
    for (&v, &a) in speed_mps.iter().zip(lat) {
        if v >= ENVELOPE_MIN_SPEED_MPS && a > CORNERING_MPS2 {
            let bin = bins.entry((v / BIN_WIDTH_MPS).floor() as i64).or_default();
            bin.0.push(a);
            bin.1 += v * v;
        }
    }
    let points: Vec<(f64, f64)> = bins
        .into_values()
        .filter(|(samples, _)| samples.len() >= MIN_BIN_SAMPLES)
        .filter_map(|(mut samples, v2_sum)| {
            let mean_v2 = v2_sum / samples.len() as f64;
            quantile(&mut samples, ENVELOPE_QUANTILE).map(|a| (mean_v2, a))
        })
        .collect();
    if points.len() < 2 {
        return Err(not_enough(format!(
            "corners at {} speed(s) above 18 km/h; the envelope needs two or more",
            points.len()
        )));
    }
    let count = points.len() as f64;
    let mean_x = points.iter().map(|p| p.0).sum::<f64>() / count;
    let mean_y = points.iter().map(|p| p.1).sum::<f64>() / count;
    let sxx: f64 = points.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    if sxx <= f64::EPSILON * mean_x.max(1.0) {
        return Err(not_enough("every corner was taken at the same speed"));
    }
    // A rising envelope is no driver's: then ΔC_max is 0 and A_latmax the mean level.
    let slope = (sxy / sxx).min(0.0);
    let intercept = mean_y - slope * mean_x;
    let rms = (points
        .iter()
        .map(|p| (p.1 - (intercept + slope * p.0)).powi(2))
        .sum::<f64>()
        / count)
        .sqrt();
    Ok(Envelope {
        intercept,
        delta_c_per_m: -slope,
        bins: points.len(),
        rms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{Corner, CornerModel, Road, RoadSegment, plan};

    /// A driver unlike any preset, so that a fit cannot land on a preset by accident.
    fn known() -> Driver {
        Driver {
            a_lat_max_mps2: 3.6,
            delta_c_max_per_km: 3.0,
            accel_peak_mps2: 1.8,
            decel_peak_mps2: 2.4,
            jerk_mps3: 1.2,
            easement_time_s: 1.8,
            corner_model: CornerModel::NineRegion,
        }
    }

    /// Corners from 15 m to 250 m radius (corner speeds 7 to 23 m/s under a 30 m/s
    /// limit), two stops, a lower limit in the middle.
    fn road() -> Road {
        let corner = |at_m: f64, radius_m: f64, angle_deg: f64| Corner {
            at_m,
            radius_m,
            angle_deg,
            speed_mps: None,
        };
        Road {
            segments: vec![
                RoadSegment {
                    length_m: 3000.0,
                    speed_limit_mps: 30.0,
                    grade: 0.0,
                },
                RoadSegment {
                    length_m: 1500.0,
                    speed_limit_mps: 16.0,
                    grade: 0.0,
                },
                RoadSegment {
                    length_m: 3500.0,
                    speed_limit_mps: 30.0,
                    grade: 0.0,
                },
            ],
            corners: vec![
                corner(600.0, 250.0, 60.0),
                corner(1500.0, 15.0, 90.0),
                corner(2400.0, 60.0, 90.0),
                corner(3700.0, 30.0, 90.0),
                corner(5200.0, 120.0, 75.0),
                corner(6400.0, 40.0, 90.0),
            ],
            stops_at_m: vec![1900.0, 4100.0, 5800.0],
            stop_dwell_s: 5.0,
            start_speed_mps: 0.0,
            end_speed_mps: 0.0,
        }
    }

    fn within(name: &str, got: f64, want: f64, tolerance: f64) {
        assert!(
            (got - want).abs() <= tolerance * want,
            "{name}: fitted {got}, driven with {want}"
        );
    }

    #[test]
    fn a_synthesized_drive_gives_its_driver_back_within_ten_percent() {
        let driver = known();
        let plan = plan(&road(), &driver).expect("the road plans");
        let trace = plan.sample(0.1).trace;
        let fit = calibrate_driver(&trace.time_s, &trace.speed_mps, &trace.lat_accel_mps2)
            .expect("the drive has everything the fit needs");
        within(
            "a_lat_max_mps2",
            fit.a_lat_max_mps2,
            driver.a_lat_max_mps2,
            0.10,
        );
        within(
            "delta_c_max_per_km",
            fit.delta_c_max_per_km,
            driver.delta_c_max_per_km,
            0.10,
        );
        within(
            "accel_peak_mps2",
            fit.accel_peak_mps2,
            driver.accel_peak_mps2,
            0.10,
        );
        within(
            "decel_peak_mps2",
            fit.decel_peak_mps2,
            driver.decel_peak_mps2,
            0.10,
        );
        within("jerk_mps3", fit.jerk_mps3, driver.jerk_mps3, 0.10);
        within(
            "easement_time_s",
            fit.easement_time_s,
            driver.easement_time_s,
            0.10,
        );
        assert!(fit.envelope_bins >= 3, "{fit:?}");
        assert!(fit.easements >= 6, "{fit:?}");
        let fitted = fit.apply(&driver).expect("a valid driver");
        assert_eq!(fitted.corner_model, driver.corner_model);
    }

    #[test]
    fn a_drive_of_another_driver_fits_that_driver() {
        // The fit follows the driver, not constants tuned to one.
        let driver = crate::synth::drivers::get("typical").expect("preset");
        let plan = plan(&road(), &driver).expect("the road plans");
        let trace = plan.sample(0.1).trace;
        let fit =
            calibrate_driver(&trace.time_s, &trace.speed_mps, &trace.lat_accel_mps2).expect("fit");
        within(
            "a_lat_max_mps2",
            fit.a_lat_max_mps2,
            driver.a_lat_max_mps2,
            0.10,
        );
        within(
            "accel_peak_mps2",
            fit.accel_peak_mps2,
            driver.accel_peak_mps2,
            0.10,
        );
        within(
            "easement_time_s",
            fit.easement_time_s,
            driver.easement_time_s,
            0.10,
        );
    }

    #[test]
    fn bad_recordings_name_the_field() {
        let t: Vec<f64> = (0..30).map(f64::from).collect();
        let v = vec![10.0; 30];
        let message = calibrate_driver(&t, &v[..29], &v).unwrap_err().to_string();
        assert!(message.contains("speed_mps"), "{message}");
        let mut back = t.clone();
        back[5] = 2.0;
        let message = calibrate_driver(&back, &v, &v).unwrap_err().to_string();
        assert!(message.contains("time_s"), "{message}");
        let mut nan = v.clone();
        nan[3] = f64::NAN;
        let message = calibrate_driver(&t, &nan, &v).unwrap_err().to_string();
        assert!(message.contains("speed_mps[3]"), "{message}");
        // A steady straight drive has nothing to fit.
        let message = calibrate_driver(&t, &v, &vec![0.0; 30])
            .unwrap_err()
            .to_string();
        assert!(message.contains("accelerates"), "{message}");
    }
}
