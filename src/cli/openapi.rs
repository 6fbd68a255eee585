//! `ecoroute openapi`: prints the OpenAPI document generated from the code, as YAML.
//! `ecoroute openapi > openapi.yaml` regenerates the committed file.

use anyhow::anyhow;
use clap::Args as ClapArgs;

#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Print JSON instead of YAML.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let text = if args.json {
        crate::api::docs::openapi_json()?
    } else {
        crate::api::docs::openapi_yaml().map_err(|err| anyhow!(err))?
    };
    print!("{text}");
    Ok(())
}
