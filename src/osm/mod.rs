//! OpenStreetMap ingest: reads `.osm.pbf` (and OSM XML for hand-written fixtures) into
//! the car-routable ways, nodes, stop controls and turn restrictions the graph needs.
