//! The service's own job executor: what the fleet endpoints submit.
//!
//! Kind `cycles`: `{"vehicle": {...Vehicle...}, "traces": [{"time_s": [...],
//! "speed_mps": [...], "grade": [...]?}, ...]}` — item `i` is the powertrain's energy over
//! trace `i`, as `POST /v1/cycles/evaluate` would give it. The HTTP layer resolves a
//! preset name or stored profile id into the full vehicle document before it stores the
//! job, so a job runs on the vehicle as it was when submitted, on whichever replica.
//!
//! Kind `routes` (with a road graph): `{"pairs": [{"origin": [lon, lat], "destination":
//! [lon, lat]}, ...], "vehicle": {...}, "driver": {...}}` — item `i` is the best route of
//! pair `i` by energy, summarised (distance, time, DC and AC energy, Wh/km, arrival SOC,
//! savings against the fastest); a pair that cannot be snapped or routed gets its error.

use serde::Deserialize;
use serde_json::{Value, json};

use std::sync::Arc;

use super::JobExecutor;
use crate::powertrain::{self, DriveTrace, Vehicle};
use crate::routing::{RouteEngine, RouteRequest};
use crate::synth::{self, Driver};

/// Job kinds [`FleetExecutor`] runs (`routes` only with a road graph).
pub const KINDS: &[&str] = &["cycles", "routes"];

/// Most pairs in one `routes` job.
pub const MAX_PAIRS: usize = 100_000;

/// Most traces in one `cycles` job.
pub const MAX_TRACES: usize = 10_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TraceSpec {
    time_s: Vec<f64>,
    speed_mps: Vec<f64>,
    #[serde(default)]
    grade: Vec<f64>,
}

/// Runs `cycles` jobs on the powertrain model and, given an engine, `routes` jobs.
#[derive(Default, Clone)]
pub struct FleetExecutor {
    engine: Option<Arc<RouteEngine>>,
}

impl FleetExecutor {
    /// An executor without a road graph: `routes` jobs are refused at submission.
    pub fn without_graph() -> FleetExecutor {
        FleetExecutor { engine: None }
    }

    pub fn with_engine(engine: Arc<RouteEngine>) -> FleetExecutor {
        FleetExecutor {
            engine: Some(engine),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PairSpec {
    origin: [f64; 2],
    destination: [f64; 2],
}

fn driver_of(request: &Value) -> Result<Driver, String> {
    let driver = match request.get("driver") {
        None => synth::drivers::get("typical").ok_or("no default driver preset")?,
        Some(Value::String(name)) => {
            synth::drivers::get(name).ok_or_else(|| format!("unknown driver {name:?}"))?
        }
        Some(document) => {
            serde_json::from_value(document.clone()).map_err(|err| format!("driver: {err}"))?
        }
    };
    driver.validate().map_err(|err| format!("driver: {err}"))?;
    Ok(driver)
}

fn pairs_of(request: &Value) -> Result<&Vec<Value>, String> {
    request
        .get("pairs")
        .and_then(Value::as_array)
        .ok_or_else(|| "the request needs a \"pairs\" array".to_owned())
}

fn vehicle_of(request: &Value) -> Result<Vehicle, String> {
    let Some(document) = request.get("vehicle") else {
        return powertrain::presets::get("volt-2013").ok_or_else(|| "no default vehicle".into());
    };
    let vehicle: Vehicle =
        serde_json::from_value(document.clone()).map_err(|err| format!("vehicle: {err}"))?;
    vehicle
        .validate()
        .map_err(|err| format!("vehicle: {err}"))?;
    Ok(vehicle)
}

fn traces_of(request: &Value) -> Result<&Vec<Value>, String> {
    request
        .get("traces")
        .and_then(Value::as_array)
        .ok_or_else(|| "the request needs a \"traces\" array".to_owned())
}

impl JobExecutor for FleetExecutor {
    fn item_count(&self, kind: &str, request: &Value) -> Result<u64, String> {
        match kind {
            "cycles" => {
                vehicle_of(request)?;
                let traces = traces_of(request)?;
                if traces.is_empty() || traces.len() > MAX_TRACES {
                    return Err(format!(
                        "\"traces\" must hold 1 to {MAX_TRACES} traces, not {}",
                        traces.len()
                    ));
                }
                Ok(traces.len() as u64)
            }
            "routes" => {
                if self.engine.is_none() {
                    return Err("routes jobs need a road graph; this process has none".into());
                }
                vehicle_of(request)?;
                driver_of(request)?;
                let pairs = pairs_of(request)?;
                if pairs.is_empty() || pairs.len() > MAX_PAIRS {
                    return Err(format!(
                        "\"pairs\" must hold 1 to {MAX_PAIRS} pairs, not {}",
                        pairs.len()
                    ));
                }
                Ok(pairs.len() as u64)
            }
            other => Err(format!(
                "unknown job kind {other:?}; this build runs: {}",
                KINDS.join(", ")
            )),
        }
    }

    fn execute_item(&self, kind: &str, request: &Value, index: u64) -> Result<Value, String> {
        match kind {
            "cycles" => self.cycle_item(request, index),
            "routes" => self.route_item(request, index),
            other => Err(format!("unknown job kind {other:?}")),
        }
    }
}

impl FleetExecutor {
    fn route_item(&self, request: &Value, index: u64) -> Result<Value, String> {
        let engine = self
            .engine
            .as_ref()
            .ok_or("routes jobs need a road graph; this process has none")?;
        let spec = pairs_of(request)?
            .get(usize::try_from(index).map_err(|_| format!("index {index} out of range"))?)
            .ok_or_else(|| format!("pairs[{index}] does not exist"))?;
        let pair: PairSpec =
            serde_json::from_value(spec.clone()).map_err(|err| format!("pairs[{index}]: {err}"))?;
        let route_request = RouteRequest::new(
            vec![pair.origin, pair.destination],
            vehicle_of(request)?,
            driver_of(request)?,
        );
        let response = engine
            .route(&route_request)
            .map_err(|err| format!("pairs[{index}]: {err}"))?;
        let best = response
            .routes
            .first()
            .ok_or_else(|| format!("pairs[{index}]: no route"))?;
        Ok(json!({
            "distance_m": best.distance_m,
            "duration_s": best.duration_s,
            "energy_wh": best.energy_wh,
            "ac_energy_wh": best.ac_energy_wh,
            "wh_per_km": best.wh_per_km,
            "arrival_soc": best.arrival_soc,
            "fuel": best.fuel,
            "savings_vs_fastest": best.savings_vs_fastest,
        }))
    }

    fn cycle_item(&self, request: &Value, index: u64) -> Result<Value, String> {
        let vehicle = vehicle_of(request)?;
        let spec = traces_of(request)?
            .get(usize::try_from(index).map_err(|_| format!("index {index} out of range"))?)
            .ok_or_else(|| format!("traces[{index}] does not exist"))?;
        let spec: TraceSpec = serde_json::from_value(spec.clone())
            .map_err(|err| format!("traces[{index}]: {err}"))?;
        let mut trace = DriveTrace::new(spec.time_s, spec.speed_mps);
        trace.grade = spec.grade;
        trace
            .validate()
            .map_err(|err| format!("traces[{index}]: {err}"))?;
        let result = powertrain::simulate(&vehicle, &trace)
            .map_err(|err| format!("traces[{index}]: {err}"))?;
        Ok(json!({
            "distance_m": result.distance_m,
            "duration_s": result.duration_s,
            "dc_wh": result.dc_wh,
            "ac_wh": result.ac_wh,
            "dc_wh_per_km": result.dc_wh_per_km,
            "source_wh": result.source_wh,
            "fuel": result.fuel,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volt() -> Value {
        serde_json::to_value(powertrain::presets::get("volt-2013").expect("preset")).expect("json")
    }

    #[test]
    fn a_trace_gives_energy_and_a_bad_one_its_error() {
        let request = json!({
            "vehicle": volt(),
            "traces": [
                {"time_s": [0.0, 1.0, 2.0, 3.0], "speed_mps": [0.0, 2.0, 4.0, 4.0]},
                {"time_s": [0.0, 1.0], "speed_mps": [0.0]},
            ],
        });
        let exec = FleetExecutor::without_graph();
        assert_eq!(exec.item_count("cycles", &request), Ok(2));
        let first = exec.execute_item("cycles", &request, 0).expect("energy");
        assert!(first["dc_wh"].as_f64().unwrap_or(0.0) > 0.0, "{first}");
        assert!(exec.execute_item("cycles", &request, 1).is_err());
        assert!(exec.execute_item("cycles", &request, 2).is_err());
        assert!(exec.item_count("routes", &request).is_err());
        assert!(exec.item_count("cycles", &json!({"traces": []})).is_err());
        assert!(
            exec.item_count(
                "routes",
                &json!({"pairs": [{"origin": [0, 0], "destination": [0, 0]}]})
            )
            .is_err()
        );
    }
}
