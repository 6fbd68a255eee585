//! What one request or job may ask for: the service's limits and defaults, in one place.
//!
//! `ecoroute serve` fills a [`Limits`] from its flags, the HTTP handlers read it and the job
//! executor reads the same one, so a pair that routes over HTTP routes as a job too. The
//! routing engine has hard maxima of its own ([`crate::routing::MAX_VIAS`] and the like);
//! [`Limits::check`] refuses a limit above them at start-up instead of letting the engine
//! clip it silently on every request.

use crate::routing::{MAX_ALTERNATIVES, MAX_MATRIX_CELLS, MAX_VIAS};

/// Snapping radius the service uses when a request names none. Wider than the library's
/// [`crate::routing::DEFAULT_SNAP_RADIUS_M`]: a service's clients send points from maps and
/// geocoders, not from the graph.
pub const SERVICE_SNAP_RADIUS_M: f64 = 500.0;

/// Limits that keep one request from taking the server down. Every one is a `serve` flag.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Largest request body accepted (413 above).
    pub max_body_bytes: usize,
    /// Requests worked on at once; one more gets 503 with `Retry-After` instead of a queue.
    pub max_in_flight: usize,
    /// Seconds a client is told to wait when shed.
    pub retry_after_s: u32,
    /// Deadline for one request; past it the answer is 504 `Timeout`.
    pub request_timeout_ms: u64,
    /// Most intermediate points (vias) on one route.
    pub max_vias: usize,
    /// Most alternative routes asked for.
    pub max_alternatives: usize,
    /// Most sources × destinations cells in one matrix or table.
    pub max_matrix_cells: usize,
    /// Most coordinates in one matrix or table request.
    pub max_matrix_locations: usize,
    /// Most samples in one cycle trace.
    pub max_cycle_samples: usize,
    /// Snapping radius used when a request (or a job) names none.
    pub default_snap_radius_m: f64,
    /// Largest snapping radius a request (or a job) may ask for.
    pub max_snap_radius_m: f64,
    /// Snapping radius of the OSRM endpoints when `radiuses` names none: osrm-routed has
    /// no limit, so this is large enough that an OSRM client gets a route wherever
    /// osrm-routed gives one (a point on an island a clipped extract's build dropped
    /// snaps to the nearest connected road).
    pub osrm_snap_radius_m: f64,
    /// Most features in one map overlay answer.
    pub max_features: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_body_bytes: 2 * 1024 * 1024,
            max_in_flight: 64,
            retry_after_s: 1,
            request_timeout_ms: 30_000,
            max_vias: MAX_VIAS,
            max_alternatives: MAX_ALTERNATIVES,
            // 500 × 500 answers in well under a second on the hierarchy's tables.
            max_matrix_cells: 250_000,
            max_matrix_locations: 500,
            max_cycle_samples: 100_000,
            default_snap_radius_m: SERVICE_SNAP_RADIUS_M,
            max_snap_radius_m: 5_000.0,
            osrm_snap_radius_m: 5_000.0,
            max_features: 10_000,
        }
    }
}

/// A limit that cannot be served, named by its `serve` flag.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitsError {
    #[error("--{flag} must be {rule}, got {got}")]
    Invalid {
        flag: &'static str,
        rule: String,
        got: String,
    },
    #[error(
        "--{flag} {got} is above what the routing engine allows ({engine_max}); \
         at most {engine_max} can be served"
    )]
    AboveEngine {
        flag: &'static str,
        got: usize,
        engine_max: usize,
    },
}

impl Limits {
    /// `Ok` when every limit can be served as it is: positive where it must be, the default
    /// snapping radius within the largest, and nothing above the engine's hard maxima.
    pub fn check(&self) -> Result<(), LimitsError> {
        if !(self.default_snap_radius_m.is_finite() && self.default_snap_radius_m > 0.0) {
            return Err(LimitsError::Invalid {
                flag: "snap-radius-m",
                rule: "a positive number".into(),
                got: self.default_snap_radius_m.to_string(),
            });
        }
        let widest_ok = self.max_snap_radius_m.is_finite()
            && self.max_snap_radius_m >= self.default_snap_radius_m;
        if !widest_ok {
            return Err(LimitsError::Invalid {
                flag: "max-snap-radius-m",
                rule: format!("at least --snap-radius-m ({})", self.default_snap_radius_m),
                got: self.max_snap_radius_m.to_string(),
            });
        }
        if !(self.osrm_snap_radius_m > 0.0 && self.osrm_snap_radius_m <= self.max_snap_radius_m) {
            return Err(LimitsError::Invalid {
                flag: "osrm-snap-radius-m",
                rule: format!("in (0, --max-snap-radius-m ({})]", self.max_snap_radius_m),
                got: self.osrm_snap_radius_m.to_string(),
            });
        }
        if self.max_in_flight == 0 {
            return Err(LimitsError::Invalid {
                flag: "max-in-flight",
                rule: "at least 1".into(),
                got: "0".into(),
            });
        }
        if self.request_timeout_ms == 0 {
            return Err(LimitsError::Invalid {
                flag: "request-timeout-ms",
                rule: "at least 1".into(),
                got: "0".into(),
            });
        }
        for (flag, got, engine_max) in [
            ("max-vias", self.max_vias, MAX_VIAS),
            ("max-alternatives", self.max_alternatives, MAX_ALTERNATIVES),
            ("max-matrix-cells", self.max_matrix_cells, MAX_MATRIX_CELLS),
        ] {
            if got > engine_max {
                return Err(LimitsError::AboveEngine {
                    flag,
                    got,
                    engine_max,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_can_be_served() {
        assert_eq!(Limits::default().check(), Ok(()));
    }

    #[test]
    fn a_limit_above_the_engine_is_refused_by_its_flag() {
        let limits = Limits {
            max_vias: MAX_VIAS + 1,
            ..Limits::default()
        };
        let refused = limits.check().map_err(|err| err.to_string());
        assert!(
            matches!(&refused, Err(m) if m.starts_with("--max-vias ")),
            "{refused:?}"
        );
        let limits = Limits {
            max_matrix_cells: MAX_MATRIX_CELLS + 1,
            ..Limits::default()
        };
        assert!(matches!(
            limits.check(),
            Err(LimitsError::AboveEngine {
                flag: "max-matrix-cells",
                ..
            })
        ));
    }

    #[test]
    fn a_default_radius_wider_than_the_largest_is_refused() {
        let limits = Limits {
            default_snap_radius_m: 600.0,
            max_snap_radius_m: 500.0,
            ..Limits::default()
        };
        assert!(matches!(
            limits.check(),
            Err(LimitsError::Invalid {
                flag: "max-snap-radius-m",
                ..
            })
        ));
    }
}
