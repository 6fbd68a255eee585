//! The service's own job executor: what the fleet endpoints submit.
//!
//! Kind `cycles`: `{"vehicle": {...Vehicle...}, "traces": [{"time_s": [...],
//! "speed_mps": [...], "grade": [...]?}, ...]}` — item `i` is the powertrain's energy over
//! trace `i`, as `POST /v1/cycles/evaluate` would give it. The HTTP layer resolves a
//! preset name or stored profile id into the full vehicle document before it stores the
//! job, so a job runs on the vehicle as it was when submitted, on whichever replica.
//!
//! Route and matrix jobs belong here too once the routing engine is part of the build;
//! until then such a request is refused at submission, naming the kinds this build runs.

use serde::Deserialize;
use serde_json::{Value, json};

use super::JobExecutor;
use crate::powertrain::{self, DriveTrace, Vehicle};

/// Job kinds [`FleetExecutor`] runs.
pub const KINDS: &[&str] = &["cycles"];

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

/// Runs `cycles` jobs on the powertrain model.
#[derive(Debug, Default, Clone)]
pub struct FleetExecutor;

fn vehicle_of(request: &Value) -> Result<Vehicle, String> {
    let document = request
        .get("vehicle")
        .ok_or("the request has no \"vehicle\"")?;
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
            other => Err(format!(
                "unknown job kind {other:?}; this build runs: {}",
                KINDS.join(", ")
            )),
        }
    }

    fn execute_item(&self, kind: &str, request: &Value, index: u64) -> Result<Value, String> {
        if kind != "cycles" {
            return Err(format!("unknown job kind {kind:?}"));
        }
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
        let exec = FleetExecutor;
        assert_eq!(exec.item_count("cycles", &request), Ok(2));
        let first = exec.execute_item("cycles", &request, 0).expect("energy");
        assert!(first["dc_wh"].as_f64().unwrap_or(0.0) > 0.0, "{first}");
        assert!(exec.execute_item("cycles", &request, 1).is_err());
        assert!(exec.execute_item("cycles", &request, 2).is_err());
        assert!(exec.item_count("routes", &request).is_err());
        assert!(exec.item_count("cycles", &json!({"traces": []})).is_err());
    }
}
