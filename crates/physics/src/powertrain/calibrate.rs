//! Calibration as the thesis did it (MODEL.md §1): adjust chosen vehicle parameters until the
//! model's AC Wh/mi matches dynamometer figures. Bounded, derivative-free least squares on
//! the relative errors: Nelder–Mead on the box of bounds, each parameter scaled to [0, 1]
//! and every trial point projected back into the box.
//!
//! Parameters are named by their dotted path in the vehicle's JSON/TOML form (the same names
//! [`super::VehicleError`] uses), or by any unique trailing part of it: `windage_loss_w`
//! means `powertrain.electric.motor.windage_loss_w`.

use serde::Serialize;
use serde_json::Value;
use thiserror::Error;

use super::sim::{PowertrainError, simulate};
use super::trace::DriveTrace;
use super::vehicle::Vehicle;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrateError {
    #[error("no calibration targets given")]
    NoTargets,
    #[error("no parameters to fit given")]
    NoParams,
    #[error("unknown vehicle parameter `{name}`; numeric parameters are: {known}")]
    UnknownParam { name: String, known: String },
    #[error("parameter `{name}` is ambiguous: it matches {matches}")]
    AmbiguousParam { name: String, matches: String },
    #[error("parameter `{name}` is given twice")]
    DuplicateParam { name: String },
    #[error("parameter `{name}`: bounds [{lower}, {upper}] are not finite with lower < upper")]
    Bounds {
        name: String,
        lower: f64,
        upper: f64,
    },
    #[error("target `{name}`: {value} AC Wh/mi is not a positive number")]
    TargetValue { name: String, value: f64 },
    #[error("target `{name}`: the trace covers no distance")]
    NoDistance { name: String },
    #[error("vehicle `{0}` is not battery-electric: AC Wh/mi targets need a battery-electric car")]
    NotElectric(String),
    #[error("no parameter values inside the bounds give a valid vehicle: {0}")]
    NoValidVehicle(String),
    #[error("target `{name}`: {source}")]
    Powertrain {
        name: String,
        #[source]
        source: PowertrainError,
    },
}

/// A measured figure the model should reproduce.
#[derive(Debug, Clone, Copy)]
pub struct Target<'a> {
    /// How residuals refer to it (e.g. the file name).
    pub name: &'a str,
    pub trace: &'a DriveTrace,
    pub ac_wh_per_mi: f64,
}

/// A parameter to fit, with optional bounds. Without bounds: [0, max(4·start, 1)].
#[derive(Debug, Clone, PartialEq)]
pub struct FitParam {
    pub name: String,
    pub bounds: Option<(f64, f64)>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedParam {
    /// Full dotted path.
    pub param: String,
    pub initial: f64,
    pub fitted: f64,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residual {
    pub target: String,
    pub target_ac_wh_per_mi: f64,
    pub initial_ac_wh_per_mi: f64,
    pub model_ac_wh_per_mi: f64,
    /// (model − target) / target.
    pub rel_error: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    pub vehicle: Vehicle,
    pub params: Vec<FittedParam>,
    pub residuals: Vec<Residual>,
    /// √(mean of squared relative errors) at the fit.
    pub rms_rel_error: f64,
    /// Simulations of the whole target set the search used.
    pub evaluations: usize,
}

/// Dotted paths of every numeric field of the vehicle, in document order.
pub fn numeric_params(vehicle: &Vehicle) -> Vec<String> {
    fn walk(prefix: &str, value: &Value, out: &mut Vec<String>) {
        match value {
            Value::Number(_) => out.push(prefix.to_owned()),
            Value::Object(map) => {
                for (key, v) in map {
                    let path = if prefix.is_empty() {
                        key.clone()
                    } else {
                        format!("{prefix}.{key}")
                    };
                    walk(&path, v, out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(value) = serde_json::to_value(vehicle) {
        walk("", &value, &mut out);
    }
    out
}

/// Resolves a parameter name (full path or unique trailing part) to its full path.
pub fn resolve_param(vehicle: &Vehicle, name: &str) -> Result<String, CalibrateError> {
    let all = numeric_params(vehicle);
    if all.iter().any(|p| p == name) {
        return Ok(name.to_owned());
    }
    let suffix = format!(".{name}");
    let matches: Vec<&String> = all.iter().filter(|p| p.ends_with(&suffix)).collect();
    match matches.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(CalibrateError::UnknownParam {
            name: name.to_owned(),
            known: all.join(", "),
        }),
        many => Err(CalibrateError::AmbiguousParam {
            name: name.to_owned(),
            matches: many
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

/// The value of a numeric parameter (full path).
pub fn get_param(vehicle: &Vehicle, path: &str) -> Option<f64> {
    let value = serde_json::to_value(vehicle).ok()?;
    value.pointer(&pointer(path))?.as_f64()
}

/// A copy of `vehicle` with one numeric parameter (full path) replaced, validated.
pub fn with_param(vehicle: &Vehicle, path: &str, x: f64) -> Result<Vehicle, String> {
    with_params(vehicle, &[(path, x)])
}

fn with_params(vehicle: &Vehicle, values: &[(&str, f64)]) -> Result<Vehicle, String> {
    let mut doc = serde_json::to_value(vehicle).map_err(|e| e.to_string())?;
    for &(path, x) in values {
        let slot = doc
            .pointer_mut(&pointer(path))
            .ok_or_else(|| format!("no parameter `{path}`"))?;
        let number = serde_json::Number::from_f64(x).ok_or_else(|| format!("{path} = {x}"))?;
        *slot = Value::Number(number);
    }
    let v: Vehicle = serde_json::from_value(doc).map_err(|e| e.to_string())?;
    v.validate().map_err(|e| e.to_string())?;
    Ok(v)
}

fn pointer(path: &str) -> String {
    format!("/{}", path.replace('.', "/"))
}

/// Fits `params` of `vehicle` so that its AC Wh/mi on each target's trace matches the
/// target, minimising Σ((model − target)/target)² within the bounds.
pub fn calibrate(
    vehicle: &Vehicle,
    targets: &[Target<'_>],
    params: &[FitParam],
) -> Result<Calibration, CalibrateError> {
    if targets.is_empty() {
        return Err(CalibrateError::NoTargets);
    }
    if params.is_empty() {
        return Err(CalibrateError::NoParams);
    }
    if !vehicle.is_electric() {
        return Err(CalibrateError::NotElectric(vehicle.name.clone()));
    }
    let power_err = |name: &str, source: PowertrainError| CalibrateError::Powertrain {
        name: name.to_owned(),
        source,
    };
    vehicle
        .validate()
        .map_err(|e| power_err("vehicle", PowertrainError::Vehicle(e)))?;
    let mut initial = Vec::with_capacity(targets.len());
    for t in targets {
        if !(t.ac_wh_per_mi.is_finite() && t.ac_wh_per_mi > 0.0) {
            return Err(CalibrateError::TargetValue {
                name: t.name.to_owned(),
                value: t.ac_wh_per_mi,
            });
        }
        t.trace
            .validate()
            .map_err(|e| power_err(t.name, PowertrainError::Trace(e)))?;
        let r = simulate(vehicle, t.trace).map_err(|e| power_err(t.name, e))?;
        if r.distance_m <= 0.0 {
            return Err(CalibrateError::NoDistance {
                name: t.name.to_owned(),
            });
        }
        initial.push(r.ac_wh_per_mi);
    }

    let mut fitted: Vec<FittedParam> = Vec::with_capacity(params.len());
    for p in params {
        let path = resolve_param(vehicle, &p.name)?;
        if fitted.iter().any(|f| f.param == path) {
            return Err(CalibrateError::DuplicateParam { name: path });
        }
        let start = get_param(vehicle, &path).unwrap_or(0.0);
        let (lower, upper) = p.bounds.unwrap_or((0.0, (4.0 * start.abs()).max(1.0)));
        if !(lower.is_finite() && upper.is_finite() && lower < upper) {
            return Err(CalibrateError::Bounds {
                name: path,
                lower,
                upper,
            });
        }
        fitted.push(FittedParam {
            param: path,
            initial: start,
            fitted: start,
            lower,
            upper,
        });
    }

    let to_x = |u: &[f64]| -> Vec<f64> {
        u.iter()
            .zip(&fitted)
            .map(|(&ui, f)| f.lower + ui.clamp(0.0, 1.0) * (f.upper - f.lower))
            .collect()
    };
    let build = |u: &[f64]| -> Result<Vehicle, String> {
        let x = to_x(u);
        let values: Vec<(&str, f64)> = fitted
            .iter()
            .zip(&x)
            .map(|(f, &xi)| (f.param.as_str(), xi))
            .collect();
        with_params(vehicle, &values)
    };
    let mut evaluations = 0usize;
    let mut last_invalid = String::new();
    let mut objective = |u: &[f64]| -> f64 {
        evaluations += 1;
        let v = match build(u) {
            Ok(v) => v,
            Err(e) => {
                last_invalid = e;
                return f64::INFINITY;
            }
        };
        let mut sum = 0.0;
        for t in targets {
            match simulate(&v, t.trace) {
                Ok(r) => {
                    let rel = (r.ac_wh_per_mi - t.ac_wh_per_mi) / t.ac_wh_per_mi;
                    sum += rel * rel;
                }
                Err(_) => return f64::INFINITY,
            }
        }
        if sum.is_finite() { sum } else { f64::INFINITY }
    };
    let u0: Vec<f64> = fitted
        .iter()
        .map(|f| ((f.initial - f.lower) / (f.upper - f.lower)).clamp(0.0, 1.0))
        .collect();
    let (u_best, f_best) = nelder_mead(&mut objective, &u0);
    if !f_best.is_finite() {
        return Err(CalibrateError::NoValidVehicle(last_invalid));
    }
    let best = build(&u_best).map_err(CalibrateError::NoValidVehicle)?;
    let x_best = to_x(&u_best);
    for (f, x) in fitted.iter_mut().zip(x_best) {
        f.fitted = x;
    }
    let mut residuals = Vec::with_capacity(targets.len());
    for (t, &init) in targets.iter().zip(&initial) {
        let r = simulate(&best, t.trace).map_err(|e| power_err(t.name, e))?;
        residuals.push(Residual {
            target: t.name.to_owned(),
            target_ac_wh_per_mi: t.ac_wh_per_mi,
            initial_ac_wh_per_mi: init,
            model_ac_wh_per_mi: r.ac_wh_per_mi,
            rel_error: (r.ac_wh_per_mi - t.ac_wh_per_mi) / t.ac_wh_per_mi,
        });
    }
    let rms_rel_error = (residuals
        .iter()
        .map(|r| r.rel_error * r.rel_error)
        .sum::<f64>()
        / residuals.len() as f64)
        .sqrt();
    Ok(Calibration {
        vehicle: best,
        params: fitted,
        residuals,
        rms_rel_error,
        evaluations,
    })
}

/// Nelder–Mead on the unit box: trial points are clamped into [0, 1]ⁿ before evaluation,
/// which keeps the search bounded without a penalty that would distort the objective.
/// Returns the best point and its value.
fn nelder_mead(f: &mut dyn FnMut(&[f64]) -> f64, start: &[f64]) -> (Vec<f64>, f64) {
    const MAX_ITER: usize = 2000;
    const X_TOL: f64 = 1e-10;
    const F_TOL: f64 = 1e-16;
    let n = start.len();
    let clamp = |p: Vec<f64>| -> Vec<f64> { p.into_iter().map(|x| x.clamp(0.0, 1.0)).collect() };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let p0 = clamp(start.to_vec());
    simplex.push((p0.clone(), f(&p0)));
    for i in 0..n {
        let mut p = p0.clone();
        p[i] += if p[i] > 0.8 { -0.1 } else { 0.1 };
        let fp = f(&p);
        simplex.push((p, fp));
    }
    for _ in 0..MAX_ITER {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best_f, worst_f) = (simplex[0].1, simplex[n].1);
        let diameter = simplex
            .iter()
            .skip(1)
            .map(|(p, _)| {
                p.iter()
                    .zip(&simplex[0].0)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if diameter < X_TOL || (worst_f - best_f).abs() < F_TOL && diameter < 1e-6 {
            break;
        }
        let mut centroid = vec![0.0; n];
        for (p, _) in &simplex[..n] {
            for (c, x) in centroid.iter_mut().zip(p) {
                *c += x / n as f64;
            }
        }
        let along = |t: f64, worst: &[f64]| -> Vec<f64> {
            clamp(
                centroid
                    .iter()
                    .zip(worst)
                    .map(|(c, w)| c + t * (c - w))
                    .collect(),
            )
        };
        let worst = simplex[n].0.clone();
        let reflected = along(1.0, &worst);
        let fr = f(&reflected);
        if fr < simplex[0].1 {
            let expanded = along(2.0, &worst);
            let fe = f(&expanded);
            simplex[n] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (reflected, fr);
        } else {
            let contracted = if fr < worst_f {
                along(0.5, &worst)
            } else {
                along(-0.5, &worst)
            };
            let fc = f(&contracted);
            if fc < fr.min(worst_f) {
                simplex[n] = (contracted, fc);
            } else {
                let best = simplex[0].0.clone();
                for (p, fp) in simplex.iter_mut().skip(1) {
                    for (x, b) in p.iter_mut().zip(&best) {
                        *x = b + 0.5 * (*x - b);
                    }
                    *fp = f(p);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (p, fp) = simplex.swap_remove(0);
    (p, fp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertrain::presets;

    #[test]
    fn nelder_mead_finds_a_bounded_minimum() {
        let mut f = |u: &[f64]| (u[0] - 0.3).powi(2) + 2.0 * (u[1] - 0.7).powi(2);
        let (p, _) = nelder_mead(&mut f, &[0.9, 0.1]);
        assert!(
            (p[0] - 0.3).abs() < 1e-5 && (p[1] - 0.7).abs() < 1e-5,
            "{p:?}"
        );
        // Minimum outside the box: the search stops on the boundary.
        let mut g = |u: &[f64]| (u[0] + 1.0).powi(2);
        let (p, _) = nelder_mead(&mut g, &[0.5]);
        assert!(p[0] < 1e-6, "{p:?}");
    }

    #[test]
    fn parameters_resolve_by_unique_suffix() {
        let volt = presets::get("volt-2013").unwrap();
        assert_eq!(
            resolve_param(&volt, "windage_loss_w").unwrap(),
            "powertrain.electric.motor.windage_loss_w"
        );
        assert_eq!(resolve_param(&volt, "accessory_w").unwrap(), "accessory_w");
        assert!(matches!(
            resolve_param(&volt, "max_power_w"),
            Err(CalibrateError::AmbiguousParam { .. })
        ));
        assert!(matches!(
            resolve_param(&volt, "warp_factor"),
            Err(CalibrateError::UnknownParam { .. })
        ));
        let v = with_param(&volt, "powertrain.electric.motor.windage_loss_w", 450.0).unwrap();
        assert_eq!(
            get_param(&v, "powertrain.electric.motor.windage_loss_w"),
            Some(450.0)
        );
        assert!(with_param(&volt, "mass_kg", -1.0).is_err());
    }
}
