//! Logging, set up the same way for every long-running command (`serve`, `worker`).

use anyhow::Context;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// One JSON object per line (for log collectors).
    Json,
    /// Human-readable lines.
    Text,
}

/// The log flags `serve` and `worker` share.
#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// Log format.
    #[arg(long, env = "ECOROUTE_LOG_FORMAT", value_enum, default_value_t = LogFormat::Json)]
    pub log_format: LogFormat,
    /// Log filter (tracing-subscriber EnvFilter syntax); RUST_LOG works too.
    #[arg(long, env = "ECOROUTE_LOG", default_value = "info")]
    pub log: String,
}

/// Installs the process's tracing subscriber on stderr: `RUST_LOG` when set, else
/// `filter`, in `format`.
pub fn init(format: LogFormat, filter: &str) -> anyhow::Result<()> {
    use tracing_subscriber::EnvFilter;
    let filter = match std::env::var("RUST_LOG") {
        Ok(from_env) if !from_env.is_empty() => EnvFilter::try_new(from_env),
        _ => EnvFilter::try_new(filter),
    }
    .context("invalid log filter")?;
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    let result = match format {
        LogFormat::Json => builder
            .json()
            .with_current_span(true)
            .with_span_list(false)
            .try_init(),
        LogFormat::Text => builder.try_init(),
    };
    // A subscriber already installed (embedding, tests) is fine: it keeps logging.
    let _ = result;
    Ok(())
}

impl LogArgs {
    pub fn init(&self) -> anyhow::Result<()> {
        init(self.log_format, &self.log)
    }
}
