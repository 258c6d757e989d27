//! The `hexguard` command: serve the HTTP API, check a trajectory from files, list presets,
//! print the OpenAPI document. A thin shell over the library.

use std::io::Read;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use axum::http::HeaderValue;
use clap::{Args, Parser, Subcommand, ValueEnum};

use hexguard::Error;
use hexguard::ground::workers::Workers;
use hexguard::model::presets;
use hexguard::service::api::{self, ServiceConfig};
use hexguard::service::requests::{CallContext, PlatformSummary};
use hexguard::trajectory::TrajectoryLimits;

mod cli;

#[derive(Parser)]
#[command(
    name = "hexguard",
    version,
    about = "Safety and envelope checker for parallel motion platforms"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the HTTP API (the default with no arguments: 127.0.0.1:8080).
    Serve(ServeArgs),
    /// Check a trajectory file against a platform; exit 0 pass, 1 violations, 2 bad input.
    Check(cli::check::CheckArgs),
    /// Check every trajectory file of a library on every core: a table, JUnit XML, a
    /// summary; exit 0 all pass, 1 any fails, 2 any could not be checked.
    Screen(cli::screen::ScreenArgs),
    /// List the built-in platforms, or print one's description (which `--platform` reads).
    Platforms {
        /// A preset name.
        name: Option<String>,
    },
    /// The datasheet: excursion, velocity and acceleration per DOF, the amplitude-frequency
    /// chart and combined-DOF envelopes.
    Envelope(cli::datasheet::EnvelopeArgs),
    /// The six natural frequencies and mode shapes at one or more poses.
    Frequencies(cli::datasheet::FrequenciesArgs),
    /// Worst condition number, joint angle, force, tip-over margin and natural frequency over
    /// the workspace; exit 0 pass, 1 a limit broken, 2 bad input.
    Scan(cli::datasheet::ScanArgs),
    /// Probe a running service's /healthz (or /readyz with --ready); exit 0 when healthy,
    /// 1 otherwise. For container health checks: no curl needed.
    Healthcheck(cli::healthcheck::HealthcheckArgs),
    /// Print the OpenAPI document.
    Openapi,
}

/// `ServeArgs` parsed on their own, for the no-argument default.
#[derive(Parser)]
struct DefaultServe {
    #[command(flatten)]
    args: ServeArgs,
}

/// A clap parser for a finite number in [lo, hi]: flags and environment variables are
/// validated like request fields (a bad one is a clear error and exit 2, never a panic or
/// a limit silently switched off).
fn number_in(lo: f64, hi: f64) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |text| {
        let v: f64 = text
            .trim()
            .parse()
            .map_err(|_| format!("'{text}' is not a number"))?;
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(format!(
                "must be a finite number from {lo} to {hi}, got {text}"
            ))
        }
    }
}

/// A clap parser for a whole number in [lo, hi].
fn count_in(lo: usize, hi: usize) -> impl Fn(&str) -> Result<usize, String> + Clone {
    move |text| {
        let v: usize = text
            .trim()
            .parse()
            .map_err(|_| format!("'{text}' is not a whole number"))?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(format!("must be from {lo} to {hi}, got {v}"))
        }
    }
}

#[derive(Args, Clone)]
struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "HEXGUARD_ADDR", default_value = "127.0.0.1:8080")]
    addr: SocketAddr,
    /// Largest request body (bytes, 1 KiB to 1 GiB).
    #[arg(long, env = "HEXGUARD_MAX_BODY_BYTES", default_value_t = 64 * 1024 * 1024,
          value_parser = count_in(1024, 1 << 30))]
    max_body_bytes: usize,
    /// Request bodies held in memory at once, all requests together (bytes, at least the
    /// largest body).
    #[arg(long, env = "HEXGUARD_MAX_BUFFERED_BODY_BYTES", default_value_t = 256 * 1024 * 1024,
          value_parser = count_in(1024, 1 << 40))]
    max_buffered_body_bytes: usize,
    /// Time budget of one request from its arrival (s, 0.001 to 86400).
    #[arg(long, env = "HEXGUARD_TIMEOUT_S", default_value_t = 30.0,
          value_parser = number_in(0.001, 86_400.0))]
    timeout_s: f64,
    /// Requests in flight at once, service-wide (1 to 100000).
    #[arg(long, env = "HEXGUARD_MAX_CONCURRENT", default_value_t = 64,
          value_parser = count_in(1, 100_000))]
    max_concurrent: usize,
    /// Computations at once (1 to 1024; default: number of cores).
    #[arg(long, env = "HEXGUARD_CPU_WORKERS", value_parser = count_in(1, 1024))]
    cpu_workers: Option<usize>,
    /// Scheduling of the computations against the threads that read requests and answer
    /// single poses: a nice increment from 0 (the same) to 19 (the least), or 'idle'
    /// (Linux SCHED_IDLE: only when nothing else wants the core).
    #[arg(long, env = "HEXGUARD_CPU_PRIORITY", default_value = "10")]
    cpu_priority: hexguard::service::cpu::CpuPriority,
    /// Open connections at once (1 to 1000000; fewer if the open-file limit is lower).
    #[arg(long, env = "HEXGUARD_MAX_CONNECTIONS", default_value_t = 1024,
          value_parser = count_in(1, 1_000_000))]
    max_connections: usize,
    /// Time a connection may take to send a request's header, and may stay idle between
    /// requests (s, 0.1 to 3600).
    #[arg(long, env = "HEXGUARD_HEADER_TIMEOUT_S", default_value_t = 10.0,
          value_parser = number_in(0.1, 3600.0))]
    header_timeout_s: f64,
    /// On shutdown, time for requests in flight to finish before every connection is
    /// closed (s, 0 to 3600).
    #[arg(long, env = "HEXGUARD_SHUTDOWN_GRACE_S", default_value_t = 30.0,
          value_parser = number_in(0.0, 3600.0))]
    shutdown_grace_s: f64,
    /// Database of the registry, the records and the jobs: sqlite://FILE (created on first
    /// start), sqlite::memory: (gone with the process) or postgres://USER@HOST/DB.
    #[arg(
        long,
        env = "HEXGUARD_DATABASE",
        default_value = "sqlite://hexguard.db"
    )]
    database: String,
    /// Record every check, not only those that ask with `"record": true`.
    #[arg(long, env = "HEXGUARD_RECORD_ALL")]
    record_all: bool,
    /// Bearer tokens: a JSON array of {name, sha256, scopes}; without it only a loopback
    /// address is served.
    #[arg(long, env = "HEXGUARD_TOKENS")]
    tokens: Option<PathBuf>,
    /// Serve a non-loopback address without tokens (a network you trust).
    #[arg(long)]
    insecure_no_auth: bool,
    /// Time budget of one check job from when it starts running (s, 1 to 604800).
    #[arg(long, env = "HEXGUARD_JOB_TIMEOUT_S", default_value_t = 3600.0,
          value_parser = number_in(1.0, 604_800.0))]
    job_timeout_s: f64,
    /// Check jobs queued or running at once, service-wide (1 to 100000); more get 429.
    #[arg(long, env = "HEXGUARD_MAX_JOBS", default_value_t = 64,
          value_parser = count_in(1, 100_000))]
    max_jobs: usize,
    /// A job whose replica has not renewed its lease for this long (s, 2 to 3600) is taken
    /// back and run again by any replica.
    #[arg(long, env = "HEXGUARD_JOB_LEASE_S", default_value_t = 15.0,
          value_parser = number_in(2.0, 3600.0))]
    job_lease_s: f64,
    /// Record no metrics and answer /metrics with 404.
    #[arg(long, env = "HEXGUARD_NO_METRICS")]
    no_metrics: bool,
    /// This replica's name in job states and logs (default: the host name; a random
    /// suffix is added).
    #[arg(long, env = "HEXGUARD_REPLICA")]
    replica: Option<String>,
    /// An origin whose browser pages may call the API (CORS), `https://host[:port]`;
    /// repeat it for several (default: none).
    #[arg(long = "allowed-origin", env = "HEXGUARD_ALLOWED_ORIGINS", value_delimiter = ',',
          value_parser = api::parse_origin)]
    allowed_origins: Vec<HeaderValue>,
    /// A host name this service answers to without tokens, besides localhost and IP
    /// addresses (requests naming any other `Host` get 421: DNS rebinding); repeat it for
    /// several.
    #[arg(long = "allowed-host", env = "HEXGUARD_ALLOWED_HOSTS", value_delimiter = ',',
          value_parser = api::browser::parse_host)]
    allowed_hosts: Vec<String>,
    #[command(flatten)]
    limits: LimitArgs,
}

#[derive(Args, Clone)]
struct LimitArgs {
    /// Most samples in one trajectory (2 to 100000000).
    #[arg(long, env = "HEXGUARD_MAX_SAMPLES", default_value_t = TrajectoryLimits::default().max_samples,
          value_parser = count_in(2, 100_000_000))]
    max_samples: usize,
    /// Longest trajectory (s, 0.001 to 1e6).
    #[arg(long, env = "HEXGUARD_MAX_DURATION_S", default_value_t = TrajectoryLimits::default().max_duration_s,
          value_parser = number_in(0.001, 1e6))]
    max_duration_s: f64,
    /// Highest sample rate (Hz, 0.001 to 1e6).
    #[arg(long, env = "HEXGUARD_MAX_SAMPLE_RATE_HZ", default_value_t = TrajectoryLimits::default().max_sample_rate_hz,
          value_parser = number_in(0.001, 1e6))]
    max_sample_rate_hz: f64,
    /// Most per-sample series rows in one report (1 to 100000000).
    #[arg(long, env = "HEXGUARD_MAX_SERIES_ROWS", default_value_t = CallContext::default().max_series_rows,
          value_parser = count_in(1, 100_000_000))]
    max_series_rows: usize,
    /// Most poses or length sets in one kinematics batch (1 to 100000000).
    #[arg(long, env = "HEXGUARD_MAX_BATCH", default_value_t = CallContext::default().max_batch,
          value_parser = count_in(1, 100_000_000))]
    max_batch: usize,
}

impl LimitArgs {
    fn limits(&self) -> CallContext {
        CallContext {
            trajectory: TrajectoryLimits {
                max_samples: self.max_samples,
                max_duration_s: self.max_duration_s,
                max_sample_rate_hz: self.max_sample_rate_hz,
            },
            max_series_rows: self.max_series_rows,
            max_batch: self.max_batch,
            ..CallContext::default()
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    Json,
    Text,
    /// The console limits (`envelope` only): per DOF min, max, speed and acceleration.
    Csv,
}

/// `--workers N`, or every core.
fn workers(n: Option<usize>) -> Workers {
    n.map_or_else(Workers::all_cores, Workers::fixed)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        // No arguments: serve with the defaults (and HEXGUARD_* environment variables).
        None => serve(DefaultServe::parse_from(["hexguard"]).args),
        Some(Command::Serve(args)) => serve(args),
        Some(Command::Check(args)) => cli::check::check(&args),
        Some(Command::Screen(args)) => cli::screen::screen(&args),
        Some(Command::Platforms { name }) => platforms(name.as_deref()),
        Some(Command::Envelope(args)) => cli::datasheet::envelope(&args),
        Some(Command::Frequencies(args)) => cli::datasheet::frequencies(&args),
        Some(Command::Scan(args)) => cli::datasheet::scan(&args),
        Some(Command::Healthcheck(args)) => cli::healthcheck::run(&args),
        Some(Command::Openapi) => {
            println!("{}", openapi_json());
            ExitCode::SUCCESS
        }
    }
}

fn openapi_json() -> String {
    api::openapi()
        .to_pretty_json()
        .expect("the OpenAPI document serializes")
}

fn serve(args: ServeArgs) -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .json()
        .init();
    if args.max_buffered_body_bytes < args.max_body_bytes {
        eprintln!(
            "error: --max-buffered-body-bytes ({}) must be at least --max-body-bytes ({})",
            args.max_buffered_body_bytes, args.max_body_bytes
        );
        return ExitCode::from(2);
    }
    let defaults = ServiceConfig::default();
    let tokens = match args
        .tokens
        .as_deref()
        .map(hexguard::service::api::auth::Tokens::from_file)
    {
        None => None,
        Some(Ok(t)) => Some(std::sync::Arc::new(t)),
        Some(Err(e)) => return bad_input(&e),
    };
    let config = ServiceConfig {
        addr: args.addr,
        max_body_bytes: args.max_body_bytes,
        max_buffered_body_bytes: args.max_buffered_body_bytes,
        request_timeout: Duration::from_secs_f64(args.timeout_s),
        max_concurrent_requests: args.max_concurrent,
        cpu_workers: args.cpu_workers.unwrap_or(defaults.cpu_workers),
        cpu_priority: args.cpu_priority,
        max_connections: args.max_connections,
        header_read_timeout: Duration::from_secs_f64(args.header_timeout_s),
        shutdown_grace: Duration::from_secs_f64(args.shutdown_grace_s),
        limits: args.limits.limits(),
        database: Some(args.database.clone()),
        record_all: args.record_all,
        tokens,
        insecure_no_auth: args.insecure_no_auth,
        job_timeout: Duration::from_secs_f64(args.job_timeout_s),
        max_jobs: args.max_jobs,
        job_lease: Duration::from_secs_f64(args.job_lease_s),
        metrics: !args.no_metrics,
        replica: args.replica.clone(),
        allowed_origins: args.allowed_origins.clone(),
        allowed_hosts: args.allowed_hosts.clone(),
    };
    let rt = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    let served = rt.block_on(api::serve(config));
    // Work still on the pool was cancelled with its connection: give it a moment to stop.
    rt.shutdown_timeout(Duration::from_secs(1));
    match served {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Exit code 2 with the same message the HTTP problem would carry.
fn bad_input(e: &Error) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

fn read(path: &std::path::Path) -> Result<Vec<u8>, Error> {
    let mut buf = Vec::new();
    let res = if path.as_os_str() == "-" {
        std::io::stdin().read_to_end(&mut buf).map(|_| ())
    } else {
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut buf))
            .map(|_| ())
    };
    res.map_err(|e| Error::invalid(path.display().to_string(), format!("cannot read: {e}")))?;
    Ok(buf)
}

fn platforms(name: Option<&str>) -> ExitCode {
    let out = match name {
        None => serde_json::to_string_pretty(
            &presets::all()
                .iter()
                .map(PlatformSummary::of)
                .collect::<Vec<_>>(),
        ),
        // The description alone: what `--platform FILE` reads back.
        Some(n) => match presets::get(n) {
            Ok(p) => serde_json::to_string_pretty(&p.description),
            Err(e) => return bad_input(&e),
        },
    };
    println!("{}", out.expect("serializes"));
    ExitCode::SUCCESS
}
