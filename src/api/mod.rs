//! HTTP service: native `/v1` API and OSRM-compatible endpoints.
