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
//!
//! Kind `matrix` (with a road graph): `{"sources": [[lon, lat], ...], "destinations":
//! [...]?, "vehicle", "driver", "snap_radius_m"?}` — item `i` is row `i` of
//! [`RouteEngine::matrix`], source `i` to every destination (the sources when
//! `destinations` is absent, as in `POST /v1/matrix`): `durations_s`, `distances_m`,
//! `energies_wh` (`null` where unreachable) and the snapped `source`. A source that cannot
//! be snapped gets its error; so does every row when a destination cannot.
//!
//! A request is parsed once into a typed [`FleetJob`] ([`FleetJob::parse`], when the job is
//! submitted and again before it runs), so a malformed one is refused with a message
//! naming the field before anything is queued, and items are computed from the typed spec,
//! never from the JSON. A matrix job's destinations are snapped once per run, on its first
//! row, not once per row. Snapping radii, when a job gives none, are the service's
//! ([`Limits::default_snap_radius_m`], as over HTTP).

use serde::Deserialize;
use serde_json::{Value, json};

use std::sync::{Arc, OnceLock};

use super::{JobExecutor, PreparedJob};
use crate::limits::Limits;
use crate::powertrain::{self, DriveTrace, Vehicle};
use crate::routing::{
    MAX_MATRIX_CELLS, MatrixRequest, RouteEngine, RouteRequest, RoutingError, SnappedPoints,
};
use crate::synth::{self, Driver};
use crate::vocab::LonLat;

/// Job kinds [`FleetExecutor`] runs (`routes` and `matrix` only with a road graph).
pub const KINDS: &[&str] = &["cycles", "routes", "matrix"];

/// Most pairs in one `routes` job.
pub const MAX_PAIRS: usize = 100_000;

/// Most sources (rows) of one `matrix` job: a batch may be far bigger than `POST
/// /v1/matrix`'s default 200, each row is one one-to-many search.
pub const MAX_MATRIX_SOURCES: usize = 10_000;

/// Most destinations of one `matrix` job (the width of every row).
pub const MAX_MATRIX_DESTINATIONS: usize = 1_000;

/// Most cells of one `matrix` job: as many as the engine answers in one matrix.
pub const MAX_MATRIX_JOB_CELLS: usize = MAX_MATRIX_CELLS;

/// Most traces in one `cycles` job.
pub const MAX_TRACES: usize = 10_000;

/// The kind of a job, parsed from its `kind` string.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    Cycles,
    Routes,
    Matrix,
}

impl JobKind {
    pub fn parse(kind: &str) -> Result<JobKind, String> {
        match kind {
            "cycles" => Ok(JobKind::Cycles),
            "routes" => Ok(JobKind::Routes),
            "matrix" => Ok(JobKind::Matrix),
            other => Err(format!(
                "unknown job kind {other:?}; this build runs: {}",
                KINDS.join(", ")
            )),
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            JobKind::Cycles => "cycles",
            JobKind::Routes => "routes",
            JobKind::Matrix => "matrix",
        }
    }

    /// Whether its items route on a road graph.
    pub fn needs_graph(self) -> bool {
        self != JobKind::Cycles
    }
}

/// A `cycles` job: the powertrain's energy over each trace.
#[derive(Debug, Clone)]
pub struct CyclesJob {
    pub vehicle: Vehicle,
    pub traces: Vec<DriveTrace>,
}

/// One pair of a `routes` job, its coordinates checked.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairSpec {
    pub origin: [f64; 2],
    pub destination: [f64; 2],
}

/// A `routes` job: the best route of each pair by energy.
#[derive(Debug, Clone)]
pub struct RoutesJob {
    pub vehicle: Vehicle,
    pub driver: Driver,
    pub pairs: Vec<PairSpec>,
    pub snap_radius_m: f64,
}

/// A `matrix` job: one row per source, to every destination.
#[derive(Debug, Clone)]
pub struct MatrixJob {
    pub vehicle: Vehicle,
    pub driver: Driver,
    pub sources: Vec<[f64; 2]>,
    /// The sources again when the request gives none.
    pub destinations: Vec<[f64; 2]>,
    pub snap_radius_m: f64,
}

/// A fleet job's request, parsed and checked: what its items are computed from.
#[derive(Debug, Clone)]
pub enum FleetJob {
    Cycles(CyclesJob),
    Routes(RoutesJob),
    Matrix(MatrixJob),
}

impl FleetJob {
    /// Parses a request of `kind`, checking every item now, so that a malformed one is a
    /// 400 naming it rather than an error found after the 202.
    pub fn parse(kind: JobKind, request: &Value, limits: &Limits) -> Result<FleetJob, String> {
        match kind {
            JobKind::Cycles => CyclesJob::parse(request).map(FleetJob::Cycles),
            JobKind::Routes => RoutesJob::parse(request, limits).map(FleetJob::Routes),
            JobKind::Matrix => MatrixJob::parse(request, limits).map(FleetJob::Matrix),
        }
    }

    pub fn kind(&self) -> JobKind {
        match self {
            FleetJob::Cycles(_) => JobKind::Cycles,
            FleetJob::Routes(_) => JobKind::Routes,
            FleetJob::Matrix(_) => JobKind::Matrix,
        }
    }

    /// Its items: traces, pairs or matrix rows.
    pub fn item_count(&self) -> u64 {
        let count = match self {
            FleetJob::Cycles(job) => job.traces.len(),
            FleetJob::Routes(job) => job.pairs.len(),
            FleetJob::Matrix(job) => job.sources.len(),
        };
        count as u64
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TraceSpec {
    time_s: Vec<f64>,
    speed_mps: Vec<f64>,
    #[serde(default)]
    grade: Vec<f64>,
}

fn driver_of(request: &Value) -> Result<Driver, String> {
    let driver = match request.get("driver") {
        None => {
            synth::drivers::get(synth::drivers::DEFAULT_DRIVER).ok_or("no default driver preset")?
        }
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

fn vehicle_of(request: &Value) -> Result<Vehicle, String> {
    let Some(document) = request.get("vehicle") else {
        return powertrain::presets::get(powertrain::presets::DEFAULT_VEHICLE)
            .ok_or_else(|| "no default vehicle".into());
    };
    let vehicle: Vehicle =
        serde_json::from_value(document.clone()).map_err(|err| format!("vehicle: {err}"))?;
    vehicle
        .validate()
        .map_err(|err| format!("vehicle: {err}"))?;
    Ok(vehicle)
}

/// The array `field` of the request, or the error naming it.
fn array_of<'a>(request: &'a Value, field: &str) -> Result<&'a Vec<Value>, String> {
    request
        .get(field)
        .and_then(Value::as_array)
        .ok_or_else(|| format!("the request needs a \"{field}\" array"))
}

/// The coordinate checked by the one rule ([`LonLat::problem`]), worded as jobs word it.
fn check_on_earth(what: &str, point: [f64; 2]) -> Result<(), String> {
    match LonLat::from(point).problem() {
        None => Ok(()),
        Some(_) => Err(format!(
            "{what}: [{}, {}] is not a [lon, lat] on Earth",
            point[0], point[1]
        )),
    }
}

fn lonlat_list(request: &Value, field: &str) -> Result<Option<Vec<[f64; 2]>>, String> {
    let Some(value) = request.get(field) else {
        return Ok(None);
    };
    let points: Vec<[f64; 2]> = serde_json::from_value(value.clone())
        .map_err(|err| format!("{field}: must be an array of [lon, lat]: {err}"))?;
    for (i, point) in points.iter().copied().enumerate() {
        check_on_earth(&format!("{field}[{i}]"), point)?;
    }
    Ok(Some(points))
}

/// `snap_radius_m` of the request: the service's default when absent, at most its largest.
fn snap_radius_of(request: &Value, limits: &Limits) -> Result<f64, String> {
    let widest = limits.max_snap_radius_m;
    match request.get("snap_radius_m") {
        None | Some(Value::Null) => Ok(limits.default_snap_radius_m),
        Some(value) => match value.as_f64() {
            Some(r) if r.is_finite() && r > 0.0 && r <= widest => Ok(r),
            _ => Err(format!(
                "snap_radius_m: {value} is not a distance in (0, {widest}]"
            )),
        },
    }
}

/// Pair `index` of a `routes` job, its coordinates checked.
fn pair(spec: &Value, index: usize) -> Result<PairSpec, String> {
    let pair: PairSpec =
        serde_json::from_value(spec.clone()).map_err(|err| format!("pairs[{index}]: {err}"))?;
    check_on_earth(&format!("pairs[{index}].origin"), pair.origin)?;
    check_on_earth(&format!("pairs[{index}].destination"), pair.destination)?;
    Ok(pair)
}

/// Trace `index` of a `cycles` job, validated like `POST /v1/cycles/evaluate`'s.
fn drive_trace(spec: &Value, index: usize) -> Result<DriveTrace, String> {
    let spec: TraceSpec =
        serde_json::from_value(spec.clone()).map_err(|err| format!("traces[{index}]: {err}"))?;
    let mut trace = DriveTrace::new(spec.time_s, spec.speed_mps);
    trace.grade = spec.grade;
    trace
        .validate()
        .map_err(|err| format!("traces[{index}]: {err}"))?;
    Ok(trace)
}

impl CyclesJob {
    fn parse(request: &Value) -> Result<CyclesJob, String> {
        let vehicle = vehicle_of(request)?;
        let traces = array_of(request, "traces")?;
        if traces.is_empty() || traces.len() > MAX_TRACES {
            return Err(format!(
                "\"traces\" must hold 1 to {MAX_TRACES} traces, not {}",
                traces.len()
            ));
        }
        let traces = traces
            .iter()
            .enumerate()
            .map(|(index, spec)| drive_trace(spec, index))
            .collect::<Result<_, _>>()?;
        Ok(CyclesJob { vehicle, traces })
    }
}

impl RoutesJob {
    fn parse(request: &Value, limits: &Limits) -> Result<RoutesJob, String> {
        let vehicle = vehicle_of(request)?;
        let driver = driver_of(request)?;
        let pairs = array_of(request, "pairs")?;
        if pairs.is_empty() || pairs.len() > MAX_PAIRS {
            return Err(format!(
                "\"pairs\" must hold 1 to {MAX_PAIRS} pairs, not {}",
                pairs.len()
            ));
        }
        let pairs = pairs
            .iter()
            .enumerate()
            .map(|(index, spec)| pair(spec, index))
            .collect::<Result<_, _>>()?;
        Ok(RoutesJob {
            vehicle,
            driver,
            pairs,
            snap_radius_m: limits.default_snap_radius_m,
        })
    }
}

impl MatrixJob {
    fn parse(request: &Value, limits: &Limits) -> Result<MatrixJob, String> {
        let vehicle = vehicle_of(request)?;
        let driver = driver_of(request)?;
        let snap_radius_m = snap_radius_of(request, limits)?;
        let sources = lonlat_list(request, "sources")?
            .ok_or_else(|| "the request needs a \"sources\" array".to_owned())?;
        let destinations = lonlat_list(request, "destinations")?.unwrap_or_else(|| sources.clone());
        if sources.is_empty() || sources.len() > MAX_MATRIX_SOURCES {
            return Err(format!(
                "\"sources\" must hold 1 to {MAX_MATRIX_SOURCES} coordinates, not {}",
                sources.len()
            ));
        }
        if destinations.is_empty() || destinations.len() > MAX_MATRIX_DESTINATIONS {
            return Err(format!(
                "\"destinations\" must hold 1 to {MAX_MATRIX_DESTINATIONS} coordinates, not {}",
                destinations.len()
            ));
        }
        let cells = sources.len() * destinations.len();
        if cells > MAX_MATRIX_JOB_CELLS {
            return Err(format!(
                "{}×{} = {cells} cells, at most {MAX_MATRIX_JOB_CELLS} are allowed",
                sources.len(),
                destinations.len()
            ));
        }
        Ok(MatrixJob {
            vehicle,
            driver,
            sources,
            destinations,
            snap_radius_m,
        })
    }
}

/// Runs `cycles` jobs on the powertrain model and, given an engine, `routes` and `matrix`
/// jobs, with the service's [`Limits`] (the defaults unless [`FleetExecutor::with_limits`]).
#[derive(Default, Clone)]
pub struct FleetExecutor {
    engine: Option<Arc<RouteEngine>>,
    limits: Limits,
}

impl FleetExecutor {
    /// An executor without a road graph: `routes` and `matrix` jobs are refused at
    /// submission.
    pub fn without_graph() -> FleetExecutor {
        FleetExecutor::default()
    }

    pub fn with_engine(engine: Arc<RouteEngine>) -> FleetExecutor {
        FleetExecutor {
            engine: Some(engine),
            limits: Limits::default(),
        }
    }

    /// The same executor with the server's limits (snapping radii), so that jobs snap as
    /// the HTTP API does.
    pub fn with_limits(self, limits: Limits) -> FleetExecutor {
        FleetExecutor { limits, ..self }
    }

    /// The request parsed as a job of `kind`, refused when this process cannot run it.
    pub fn parse(&self, kind: &str, request: &Value) -> Result<FleetJob, String> {
        let kind = JobKind::parse(kind)?;
        if kind.needs_graph() && self.engine.is_none() {
            return Err(format!(
                "{} jobs need a road graph; this process has none",
                kind.as_str()
            ));
        }
        FleetJob::parse(kind, request, &self.limits)
    }
}

impl JobExecutor for FleetExecutor {
    fn kinds(&self) -> Vec<String> {
        let runnable: &[&str] = if self.engine.is_some() {
            KINDS
        } else {
            &["cycles"]
        };
        runnable.iter().map(|kind| (*kind).to_owned()).collect()
    }

    fn prepare(&self, kind: &str, request: &Value) -> Result<Arc<dyn PreparedJob>, String> {
        let job = self.parse(kind, request)?;
        let engine = || {
            self.engine
                .clone()
                .ok_or_else(|| format!("{kind} jobs need a road graph; this process has none"))
        };
        Ok(match job {
            FleetJob::Cycles(job) => Arc::new(job),
            FleetJob::Routes(job) => Arc::new(RoutesRun {
                engine: engine()?,
                job,
            }),
            FleetJob::Matrix(job) => Arc::new(MatrixRun {
                engine: engine()?,
                job,
                destinations: OnceLock::new(),
            }),
        })
    }
}

/// Index `index` of a list of `len` items, or the error naming `what[index]`.
fn item_index(what: &str, index: u64, len: usize) -> Result<usize, String> {
    usize::try_from(index)
        .ok()
        .filter(|&i| i < len)
        .ok_or_else(|| format!("{what}[{index}] does not exist"))
}

impl PreparedJob for CyclesJob {
    fn item_count(&self) -> u64 {
        self.traces.len() as u64
    }

    fn execute_item(&self, index: u64) -> Result<Value, String> {
        let trace = &self.traces[item_index("traces", index, self.traces.len())?];
        let result = powertrain::simulate(&self.vehicle, trace)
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

/// A `routes` job on the engine that runs it.
struct RoutesRun {
    engine: Arc<RouteEngine>,
    job: RoutesJob,
}

impl PreparedJob for RoutesRun {
    fn item_count(&self) -> u64 {
        self.job.pairs.len() as u64
    }

    fn execute_item(&self, index: u64) -> Result<Value, String> {
        let pair = self.job.pairs[item_index("pairs", index, self.job.pairs.len())?];
        let mut route_request = RouteRequest::new(
            vec![pair.origin, pair.destination],
            self.job.vehicle.clone(),
            self.job.driver.clone(),
        );
        route_request.snap_radius_m = self.job.snap_radius_m;
        let response = self
            .engine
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
}

/// A `matrix` job on the engine that runs it; its destinations are snapped on the first
/// row and shared by every other.
struct MatrixRun {
    engine: Arc<RouteEngine>,
    job: MatrixJob,
    destinations: OnceLock<Result<SnappedPoints, RoutingError>>,
}

impl MatrixRun {
    /// One row's request: its source (index 0, so destinations number from 1).
    fn row_request(&self, source: [f64; 2]) -> MatrixRequest {
        MatrixRequest {
            sources: vec![source],
            destinations: Vec::new(),
            vehicle: self.job.vehicle.clone(),
            driver: self.job.driver.clone(),
            snap_radius_m: self.job.snap_radius_m,
            departure_soc: None,
        }
    }
}

impl PreparedJob for MatrixRun {
    fn item_count(&self) -> u64 {
        self.job.sources.len() as u64
    }

    fn execute_item(&self, index: u64) -> Result<Value, String> {
        let source = self.job.sources[item_index("sources", index, self.job.sources.len())?];
        let row_request = self.row_request(source);
        let destinations = self.destinations.get_or_init(|| {
            self.engine
                .snap_points(&self.job.destinations, self.job.snap_radius_m, 1)
        });
        let mut row = match destinations {
            Ok(destinations) => self.engine.matrix_to(&row_request, destinations),
            // As when each row snapped both: the source's own error first.
            Err(err) => match self.engine.snap_point(0, source, self.job.snap_radius_m) {
                Err(source_err) => Err(source_err),
                Ok(_) => return Err(format!("sources[{index}]: {err}")),
            },
        }
        .map_err(|err| format!("sources[{index}]: {err}"))?;
        let snapped = row
            .sources
            .first()
            .ok_or_else(|| format!("sources[{index}]: not snapped"))?;
        let first = |rows: &mut Vec<Vec<Option<f64>>>| rows.drain(..).next().unwrap_or_default();
        Ok(json!({
            "source": {
                "input": snapped.input_lonlat,
                "location": snapped.location_lonlat,
                "distance_m": snapped.distance_m,
            },
            "durations_s": first(&mut row.durations_s),
            "distances_m": first(&mut row.distances_m),
            "energies_wh": first(&mut row.energies_wh),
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
        // Without a graph it claims only what it can run.
        assert_eq!(exec.kinds(), vec!["cycles".to_owned()]);
        // The malformed trace is refused at submission, naming its index.
        let refused = exec.prepare("cycles", &request).map(|job| job.item_count());
        assert!(
            matches!(&refused, Err(m) if m.starts_with("traces[1]")),
            "{refused:?}"
        );
        // A job is made of parsed items only: the good trace alone runs.
        let good = json!({"vehicle": volt(), "traces": [request["traces"][0].clone()]});
        let job = exec.prepare("cycles", &good).expect("a valid job");
        let first = job.execute_item(0).expect("energy");
        assert!(first["dc_wh"].as_f64().unwrap_or(0.0) > 0.0, "{first}");
        assert!(job.execute_item(1).is_err());
        assert!(job.execute_item(2).is_err());
        assert!(exec.prepare("routes", &request).is_err());
        assert!(exec.prepare("cycles", &json!({"traces": []})).is_err());
        assert!(
            exec.prepare(
                "routes",
                &json!({"pairs": [{"origin": [0, 0], "destination": [0, 0]}]})
            )
            .is_err()
        );
    }

    #[test]
    fn jobs_snap_with_the_service_limits() {
        let pairs = json!({"pairs": [{"origin": [14.5, 35.9], "destination": [14.51, 35.9]}]});
        let Ok(FleetJob::Routes(job)) =
            FleetJob::parse(JobKind::Routes, &pairs, &Limits::default())
        else {
            panic!("a routes job");
        };
        // The HTTP API's default, not the library's.
        assert_eq!(job.snap_radius_m, Limits::default().default_snap_radius_m);
        let narrow = Limits {
            default_snap_radius_m: 50.0,
            max_snap_radius_m: 60.0,
            ..Limits::default()
        };
        let sources = json!({"sources": [[14.5, 35.9]]});
        let Ok(FleetJob::Matrix(job)) = FleetJob::parse(JobKind::Matrix, &sources, &narrow) else {
            panic!("a matrix job");
        };
        assert_eq!(job.snap_radius_m, 50.0);
        let too_wide = json!({"sources": [[14.5, 35.9]], "snap_radius_m": 100.0});
        let refused =
            FleetJob::parse(JobKind::Matrix, &too_wide, &narrow).map(|job| job.item_count());
        assert!(
            matches!(&refused, Err(m) if m.starts_with("snap_radius_m")),
            "{refused:?}"
        );
    }

    #[test]
    fn a_kind_is_parsed_once_and_named_when_unknown() {
        for kind in KINDS {
            assert_eq!(JobKind::parse(kind).map(JobKind::as_str), Ok(*kind));
        }
        let refused = FleetExecutor::without_graph()
            .prepare("factor", &json!({}))
            .map(|job| job.item_count());
        assert!(
            matches!(&refused, Err(m) if m.starts_with("unknown job kind \"factor\"")),
            "{refused:?}"
        );
    }
}
