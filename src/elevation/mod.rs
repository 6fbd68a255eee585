//! Elevation from SRTM `.hgt` tiles: heights for graph vertices and grade profiles.
