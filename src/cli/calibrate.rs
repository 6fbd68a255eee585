//! `ecoroute calibrate --vehicle NAME --target TRACE.csv=AC_WH_PER_MI ... --fit PARAM ...`:
//! fits vehicle parameters to measured AC Wh/mi and prints the fitted vehicle with the
//! residuals as JSON.

use std::path::PathBuf;

use anyhow::{Context, anyhow, bail};
use clap::Args;

use super::common::{print_stdout, read_trace_file, resolve_vehicle};
use crate::powertrain::calibrate::{FitParam, Target, calibrate};

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// A preset name or a JSON/TOML vehicle file: the starting point.
    #[arg(long)]
    pub vehicle: String,
    /// A trace and its measured figure, `TRACE.csv=AC_WH_PER_MI`; repeat for each trace.
    #[arg(
        long = "target",
        required = true,
        value_name = "TRACE.csv=AC_WH_PER_MI"
    )]
    pub targets: Vec<String>,
    /// A parameter to fit, `PARAM` or `PARAM=LOWER:UPPER`; a unique trailing part of the
    /// dotted path is enough (`windage_loss_w`). Default bounds: [0, max(4·start, 1)].
    #[arg(long = "fit", required = true, value_name = "PARAM[=LOWER:UPPER]")]
    pub fit: Vec<String>,
}

pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let vehicle = resolve_vehicle(&args.vehicle)?;
    let mut traces = Vec::with_capacity(args.targets.len());
    for spec in &args.targets {
        let (path, value) = spec
            .rsplit_once('=')
            .ok_or_else(|| anyhow!("--target `{spec}`: expected TRACE.csv=AC_WH_PER_MI"))?;
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| anyhow!("--target `{spec}`: `{value}` is not a number"))?;
        let path = PathBuf::from(path);
        let trace = read_trace_file(&path)?;
        traces.push((path.display().to_string(), trace, value));
    }
    let targets: Vec<Target<'_>> = traces
        .iter()
        .map(|(name, trace, value)| Target {
            name,
            trace,
            ac_wh_per_mi: *value,
        })
        .collect();
    let params = args
        .fit
        .iter()
        .map(|spec| parse_fit(spec))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let calibration = calibrate(&vehicle, &targets, &params).context("calibration failed")?;
    print_stdout(&(serde_json::to_string_pretty(&calibration)? + "\n"))
}

fn parse_fit(spec: &str) -> anyhow::Result<FitParam> {
    let Some((name, bounds)) = spec.split_once('=') else {
        return Ok(FitParam {
            name: spec.to_owned(),
            bounds: None,
        });
    };
    let Some((lo, hi)) = bounds.split_once(':') else {
        bail!("--fit `{spec}`: expected PARAM or PARAM=LOWER:UPPER");
    };
    let number = |s: &str| -> anyhow::Result<f64> {
        s.trim()
            .parse()
            .map_err(|_| anyhow!("--fit `{spec}`: bound `{s}` is not a number"))
    };
    Ok(FitParam {
        name: name.to_owned(),
        bounds: Some((number(lo)?, number(hi)?)),
    })
}
