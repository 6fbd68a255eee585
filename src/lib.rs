//! ecoroute: eco-routing from first principles.
//!
//! The modules follow the data flow: OpenStreetMap ingest ([`osm`]) builds the road
//! [`graph`], with curve and turn [`geometry`] and optional [`elevation`]; [`routing`]
//! finds candidate paths, [`synth`] turns each into a drive (speed against time) and
//! [`powertrain`] scores that drive in energy. [`api`], [`store`] and [`jobs`] serve it;
//! [`cli`] is the command line.
//!
//! `synth` and `powertrain` are pure physics: no I/O, nothing of HTTP or OSM.

pub mod api;
pub mod cli;
pub mod elevation;
pub mod geometry;
pub mod graph;
pub mod jobs;
pub mod limits;
pub mod osm;
pub mod powertrain;
pub mod routing;
pub mod store;
pub mod synth;
