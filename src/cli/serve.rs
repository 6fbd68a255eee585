//! `ecoroute serve`: the HTTP service. Every flag can also come from the environment
//! (`ECOROUTE_GRAPH`, `ECOROUTE_BIND`, ...). Without `--graph` or `--osm` it builds the
//! embedded default city in memory (Monaco's roads and terrain, `fixtures/monaco/`), so a
//! fresh clone has a real city to route on.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clap::Args as ClapArgs;

use crate::api::server::ServerConfig;
use crate::api::{self, AppState, Limits};
use crate::graph::RoadGraph;

/// The embedded default city, served when neither `--graph` nor `--osm` is given: its
/// extract and the folder of its SRTM tile (made by `fixtures/monaco/make_monaco.py`).
/// Looked up where the crate was built, then under the working directory (the Docker
/// image copies `fixtures/monaco` beside the binary's working directory).
pub const DEFAULT_CITY_DIR: &str = "fixtures/monaco";
pub const DEFAULT_CITY_OSM: &str = "monaco.osm.pbf";

#[derive(Debug, ClapArgs)]
pub struct Args {
    /// A graph file written by `ecoroute build`.
    #[arg(long, env = "ECOROUTE_GRAPH", conflicts_with = "osm")]
    pub graph: Option<PathBuf>,
    /// An OSM extract (.osm.pbf or .osm) to build the graph from at start.
    #[arg(long, env = "ECOROUTE_OSM")]
    pub osm: Option<PathBuf>,
    /// Folder of SRTM tiles (`.hgt` or `.hgt.zip`) for the heights of the graph built from
    /// `--osm` (the embedded default brings its own).
    #[arg(long, env = "ECOROUTE_SRTM", requires = "osm")]
    pub srtm: Option<PathBuf>,
    /// Keep the smoothed DEM's grades of the graph built from `--osm` where a road comes
    /// out steeper than its class is built to (as `ecoroute build --unlimited-grades`)
    #[arg(long = "unlimited-grades", requires = "srtm")]
    pub unlimited_grades: bool,
    /// The map page's base map: a raster tile server's URL template (`{z}/{x}/{y}`, as
    /// Leaflet takes it). Without it the page draws the road graph itself, offline.
    #[arg(long, env = "ECOROUTE_TILE_URL")]
    pub tile_url: Option<String>,
    /// Attribution shown under the raster tiles of `--tile-url`.
    #[arg(long, env = "ECOROUTE_TILE_ATTRIBUTION", requires = "tile_url",
          default_value = crate::api::map::DEFAULT_TILE_ATTRIBUTION)]
    pub tile_attribution: String,
    /// GeoJSON FeatureCollection of Point features: charging stations added at start to
    /// the graph's own (snapped to its roads; see docs/ev.md).
    #[arg(
        long = "charging-stations",
        env = "ECOROUTE_CHARGING_STATIONS",
        value_name = "FILE"
    )]
    pub charging_stations: Option<PathBuf>,
    /// Address to listen on. Port 0 picks a free port (printed in the log).
    #[arg(long, env = "ECOROUTE_BIND", default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// Requests worked on at once; more are answered 503 with Retry-After.
    #[arg(long, env = "ECOROUTE_MAX_IN_FLIGHT", default_value_t = Limits::default().max_in_flight)]
    pub max_in_flight: usize,
    /// Deadline of one request in milliseconds (504 past it).
    #[arg(long, env = "ECOROUTE_REQUEST_TIMEOUT_MS", default_value_t = Limits::default().request_timeout_ms)]
    pub request_timeout_ms: u64,
    /// Largest request body in bytes (413 above).
    #[arg(long, env = "ECOROUTE_MAX_BODY_BYTES", default_value_t = Limits::default().max_body_bytes)]
    pub max_body_bytes: usize,
    /// Most via points on one route.
    #[arg(long, env = "ECOROUTE_MAX_VIAS", default_value_t = Limits::default().max_vias)]
    pub max_vias: usize,
    /// Most alternatives one request may ask for.
    #[arg(long, env = "ECOROUTE_MAX_ALTERNATIVES", default_value_t = Limits::default().max_alternatives)]
    pub max_alternatives: usize,
    /// Most cells (sources × destinations) of one matrix or table.
    #[arg(long, env = "ECOROUTE_MAX_MATRIX_CELLS", default_value_t = Limits::default().max_matrix_cells)]
    pub max_matrix_cells: usize,
    /// Most coordinates in one matrix or table request.
    #[arg(long, env = "ECOROUTE_MAX_MATRIX_LOCATIONS", default_value_t = Limits::default().max_matrix_locations)]
    pub max_matrix_locations: usize,
    /// Most samples of one cycle trace.
    #[arg(long, env = "ECOROUTE_MAX_CYCLE_SAMPLES", default_value_t = Limits::default().max_cycle_samples)]
    pub max_cycle_samples: usize,
    /// Snapping radius when a request gives none, metres.
    #[arg(long, env = "ECOROUTE_SNAP_RADIUS_M", default_value_t = Limits::default().default_snap_radius_m)]
    pub snap_radius_m: f64,
    /// Largest snapping radius a request may ask for, metres.
    #[arg(long, env = "ECOROUTE_MAX_SNAP_RADIUS_M", default_value_t = Limits::default().max_snap_radius_m)]
    pub max_snap_radius_m: f64,
    /// Snapping radius of the OSRM endpoints when `radiuses` names none, metres.
    #[arg(long, env = "ECOROUTE_OSRM_SNAP_RADIUS_M", default_value_t = Limits::default().osrm_snap_radius_m)]
    pub osrm_snap_radius_m: f64,
    /// Most features in one /v1/map/features answer.
    #[arg(long, env = "ECOROUTE_MAX_FEATURES", default_value_t = Limits::default().max_features)]
    pub max_features: usize,
    /// Seconds a client has to send a whole request head (a slow or half-sent head is
    /// closed, so it cannot hold a connection or the shutdown).
    #[arg(long, env = "ECOROUTE_HEADER_READ_TIMEOUT_S", default_value_t = ServerConfig::default().header_read_timeout.as_secs_f64())]
    pub header_read_timeout_s: f64,
    /// Seconds a keep-alive connection may stay idle before it is closed.
    #[arg(long, env = "ECOROUTE_IDLE_TIMEOUT_S", default_value_t = ServerConfig::default().idle_timeout.as_secs_f64())]
    pub idle_timeout_s: f64,
    /// On SIGTERM, seconds requests in flight get to finish before they are dropped.
    #[arg(long, env = "ECOROUTE_DRAIN_TIMEOUT_S", default_value_t = ServerConfig::default().drain_timeout.as_secs_f64())]
    pub drain_timeout_s: f64,
    #[command(flatten)]
    pub logging: super::telemetry::LogArgs,
    /// Persistence: database, API keys, job workers.
    #[command(flatten)]
    pub fleet: super::worker::ServeFleetArgs,
}

impl Args {
    /// The connection timeouts and drain deadline the flags give.
    pub fn server_config(&self) -> anyhow::Result<ServerConfig> {
        let seconds = |name: &str, value: f64| {
            if value.is_finite() && value > 0.0 && value <= 86_400.0 {
                Ok(std::time::Duration::from_secs_f64(value))
            } else {
                Err(anyhow::anyhow!(
                    "--{name} must be in (0, 86400] seconds, got {value}"
                ))
            }
        };
        Ok(ServerConfig {
            header_read_timeout: seconds("header-read-timeout-s", self.header_read_timeout_s)?,
            idle_timeout: seconds("idle-timeout-s", self.idle_timeout_s)?,
            drain_timeout: seconds("drain-timeout-s", self.drain_timeout_s)?,
        })
    }

    /// The limits the flags give, refused (naming the flag) when one cannot be served:
    /// a limit above the routing engine's own maximum would be clipped on every request.
    pub fn limits(&self) -> anyhow::Result<Limits> {
        let limits = Limits {
            max_body_bytes: self.max_body_bytes,
            max_in_flight: self.max_in_flight,
            retry_after_s: Limits::default().retry_after_s,
            request_timeout_ms: self.request_timeout_ms,
            max_vias: self.max_vias,
            max_alternatives: self.max_alternatives,
            max_matrix_cells: self.max_matrix_cells,
            max_matrix_locations: self.max_matrix_locations,
            max_cycle_samples: self.max_cycle_samples,
            default_snap_radius_m: self.snap_radius_m,
            max_snap_radius_m: self.max_snap_radius_m,
            osrm_snap_radius_m: self.osrm_snap_radius_m,
            max_features: self.max_features,
        };
        limits.check()?;
        Ok(limits)
    }
}

/// The embedded default city's folder: beside the crate's sources, else under the
/// working directory.
pub fn default_city_dir() -> PathBuf {
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_CITY_DIR);
    if built.join(DEFAULT_CITY_OSM).exists() {
        built
    } else {
        PathBuf::from(DEFAULT_CITY_DIR)
    }
}

/// Loads the graph the flags name: a graph file, an extract (with `--srtm`, its heights),
/// or the embedded default city with its terrain.
pub fn load_graph(args: &Args) -> anyhow::Result<(RoadGraph, String)> {
    if let Some(path) = &args.graph {
        let graph = RoadGraph::load(path)
            .with_context(|| format!("cannot load the graph file {}", path.display()))?;
        return Ok((graph, path.display().to_string()));
    }
    let (path, srtm, label) = match &args.osm {
        Some(path) => (path.clone(), args.srtm.clone(), path.display().to_string()),
        None => {
            let dir = default_city_dir();
            let path = dir.join(DEFAULT_CITY_OSM);
            let label = format!("{} (embedded default city, with heights)", path.display());
            (path, Some(dir), label)
        }
    };
    let graph = build_from_extract(&path, srtm, args.unlimited_grades)?;
    Ok((graph, label))
}

fn build_from_extract(
    path: &Path,
    srtm_dir: Option<PathBuf>,
    unlimited_grades: bool,
) -> anyhow::Result<RoadGraph> {
    let options = crate::ingest::BuildOptions {
        srtm_dir,
        unlimited_grades,
    };
    let (graph, _summary) =
        crate::ingest::build_from_file(path, &options, &mut crate::ingest::NoProgress)
            .with_context(|| format!("cannot build a graph from {}", path.display()))?;
    Ok(graph)
}

/// What the map page needs from the flags.
fn map_config(args: &Args) -> crate::api::map::MapConfig {
    crate::api::map::MapConfig {
        tile_url: args.tile_url.clone(),
        tile_attribution: args.tile_attribution.clone(),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    args.logging.init()?;
    let limits = args.limits()?;
    let server_config = args.server_config()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("ecoroute-http")
        .build()
        .context("cannot start the async runtime")?;
    let started = Instant::now();
    let (mut graph, source) = load_graph(&args)?;
    if let Some(path) = &args.charging_stations {
        let added = super::build::add_station_file(&mut graph, path)?;
        tracing::info!(
            file = %path.display(),
            found = added.found,
            kept = added.kept,
            off_road = added.off_road,
            "charging stations added"
        );
    }
    tracing::info!(
        source = %source,
        nodes = graph.num_nodes(),
        edges = graph.num_edges(),
        load_s = started.elapsed().as_secs_f64(),
        "graph loaded"
    );
    let state = AppState::new(Arc::new(graph), limits, source)
        .map_err(|err| anyhow::anyhow!("cannot prepare routing: {err}"))?
        .with_map_config(map_config(&args));
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.bind)
            .await
            .with_context(|| format!("cannot listen on {}", args.bind))?;
        let addr = listener.local_addr().context("listener has no address")?;
        // The store opens before "listening" is said: a client (or a test) that waits for
        // that line must find a server that will answer.
        let (app, workers) = args.fleet.start(state).await?;
        tracing::info!(%addr, "listening");
        api::server::serve_with(
            listener,
            app,
            server_config,
            api::server::termination_signal(),
        )
        .await
        .context("the server failed")?;
        if let Some(workers) = workers {
            workers.stop().await;
        }
        tracing::info!("stopped");
        Ok(())
    })
}
