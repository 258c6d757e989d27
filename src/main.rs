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
use hexguard::analysis::check::{CheckOptions, Require, Verdict};
use hexguard::description::{AngleUnit, Axes, DerivativeMethod};
use hexguard::ground::workers::Workers;
use hexguard::model::presets::{self, payloads};
use hexguard::service::api::{self, ServiceConfig};
use hexguard::service::requests::{
    self, CallContext, CheckRequest, FileCheckOptions, FileSource, PayloadRef, PlatformRef,
    PlatformSummary,
};
use hexguard::service::text;
use hexguard::trajectory::TrajectoryLimits;
use hexguard::trajectory::csv::DuplicateTimes;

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
    Check(CheckArgs),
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

#[derive(Args)]
struct CheckArgs {
    /// A preset name, or a platform description file (JSON, as `hexguard platforms NAME`
    /// prints it).
    #[arg(long)]
    platform: String,
    /// Trajectory file: CSV, a trajectory object or an array of rows (JSON), told apart by
    /// content; `-` reads either from standard input.
    #[arg(long)]
    trajectory: PathBuf,
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// The poses are absolute in B (overrides the file).
    #[arg(long)]
    absolute: bool,
    /// Unit of attitude angles without a unit suffix (overrides the file).
    #[arg(long, value_enum)]
    angle_unit: Option<Unit>,
    /// Axes the poses are written in (overrides the file): z_up (x forward, y left, z up) or
    /// aerospace (x forward, y right, z down).
    #[arg(long, value_enum)]
    axes: Option<AxesArg>,
    /// How rates and accelerations are estimated from poses (overrides the file).
    #[arg(long, value_enum)]
    derivative_method: Option<MethodArg>,
    /// Cutoff of the smooth derivative (Hz, 0.001 to 10000; default 20).
    #[arg(long, value_parser = number_in(0.001, 1e4))]
    bandwidth_hz: Option<f64>,
    /// CSV column names the aliases do not know: `name:target,...`, e.g.
    /// `Zeit:t,HubMM:heave_mm,frame:ignore`.
    #[arg(long)]
    columns: Option<String>,
    /// A CSV line that repeats the previous line's time: refused (`error`, the default) or
    /// dropped and counted in a warning (`drop`).
    #[arg(long, value_enum)]
    duplicate_times: Option<DuplicatesArg>,
    /// Per-sample series every N samples (JSON output).
    #[arg(long, value_parser = count_in(1, usize::MAX))]
    series_every: Option<usize>,
    /// Most violation intervals listed.
    #[arg(long, default_value_t = CheckOptions::default().max_violations)]
    max_violations: usize,
    /// Payload: a preset name or a body description file (JSON); adds forces to the report.
    #[arg(long)]
    payload: Option<String>,
    /// Gravity (m/s^2), default 9.80665.
    #[arg(long)]
    gravity_m_s2: Option<f64>,
    /// The trajectory continues a motion in progress: its first sample's velocity is no step
    /// from rest (overrides the file).
    #[arg(long)]
    continues_motion: bool,
    /// What a pass needs: `samples` (default) or `certified` (every quantity proven at every
    /// instant).
    #[arg(long, value_enum)]
    require: Option<RequireArg>,
    /// No advice for a failing check (how far to scale, slow or soften it).
    #[arg(long)]
    no_advice: bool,
    /// The text answer lists every violation interval, not only the events.
    #[arg(long)]
    rows: bool,
    #[command(flatten)]
    what_if: WhatIfArgs,
    /// Cores the advice's searches may use (1 to 1024; default: every core).
    #[arg(long, value_parser = count_in(1, 1024))]
    workers: Option<usize>,
    /// Write a screening record into `--database` (and resolve registered names there).
    #[arg(long)]
    record: bool,
    /// A name for the check in its record (default: the trajectory's file name).
    #[arg(long)]
    label: Option<String>,
    /// Draw every chart this check has into DIR as SVG (strokes.svg, speeds.svg, ...;
    /// DIR is created).
    #[arg(long, value_name = "DIR")]
    charts: Option<PathBuf>,
    /// The service's database (sqlite://FILE or postgres://...): registered platforms and
    /// payloads by name, and the records.
    #[arg(long, env = "HEXGUARD_DATABASE")]
    database: Option<String>,
    #[command(flatten)]
    limits: LimitArgs,
}

/// The tolerance tube and the derating of a check (`options.tracking_error`, `options.derate`).
#[derive(Args)]
struct WhatIfArgs {
    /// Tolerance tube: the platform may be this far from its commanded position (m).
    #[arg(long)]
    tracking_error_position_m: Option<f64>,
    /// Tolerance tube: and this far from its commanded orientation (deg).
    #[arg(long)]
    tracking_error_angle_deg: Option<f64>,
    /// Tolerance tube: each platform joint this far from its commanded velocity (m/s).
    #[arg(long)]
    tracking_error_velocity_m_s: Option<f64>,
    /// Tolerance tube: each platform joint this far from its commanded acceleration (m/s^2).
    #[arg(long)]
    tracking_error_acceleration_m_s2: Option<f64>,
    /// Keep this much more stroke free at each end of every leg (m).
    #[arg(long)]
    derate_stroke_m: Option<f64>,
    /// Factor on every speed limit, in (0, 1].
    #[arg(long)]
    derate_speed: Option<f64>,
    /// Factor on every acceleration limit, in (0, 1].
    #[arg(long)]
    derate_acceleration: Option<f64>,
    /// Factor on every actuator capacity, in (0, 1].
    #[arg(long)]
    derate_force: Option<f64>,
    /// Taken off every monitored joint-angle limit (deg).
    #[arg(long)]
    derate_joint_angle_deg: Option<f64>,
}

/// `--workers N`, or every core.
fn workers(n: Option<usize>) -> Workers {
    n.map_or_else(Workers::all_cores, Workers::fixed)
}

#[derive(Clone, Copy, ValueEnum)]
enum RequireArg {
    Samples,
    Certified,
}

#[derive(Clone, Copy, ValueEnum)]
enum Unit {
    Deg,
    Rad,
}

#[derive(Clone, Copy, ValueEnum)]
enum AxesArg {
    #[value(name = "z_up")]
    ZUp,
    Aerospace,
}

#[derive(Clone, Copy, ValueEnum)]
enum DuplicatesArg {
    Error,
    Drop,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Smooth,
    #[value(name = "three_point")]
    ThreePoint,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        // No arguments: serve with the defaults (and HEXGUARD_* environment variables).
        None => serve(DefaultServe::parse_from(["hexguard"]).args),
        Some(Command::Serve(args)) => serve(args),
        Some(Command::Check(args)) => check(&args),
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

fn check(args: &CheckArgs) -> ExitCode {
    if let Err(e) = cli::datasheet::csv_refused(args.format) {
        return bad_input(&e);
    }
    let rt = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => return bad_input(&Error::Storage(format!("cannot start the runtime: {e}"))),
    };
    let catalog = match &args.database {
        None if args.record => {
            return bad_input(&Error::invalid("--record", "needs --database URL"));
        }
        None => requests::Catalog::default(),
        Some(url) => match rt.block_on(hexguard::service::store::Store::open(url, 2)) {
            Ok(store) => requests::Catalog {
                services: Some(hexguard::service::store_services::StoreServices::new(
                    store,
                    rt.handle().clone(),
                )),
                requester: std::env::var("USER").ok().map(|u| format!("cli:{u}")),
            },
            Err(e) => return bad_input(&e),
        },
    };
    let (budget, _shown) = cli::progress::budget("check");
    let limits = CallContext {
        budget,
        workers: workers(args.workers),
        catalog,
        ..args.limits.limits()
    };
    let req = match check_request(args, &limits) {
        Ok(mut r) => {
            r.record |= args.record;
            r
        }
        Err(e) => return bad_input(&e),
    };
    let report = match &args.charts {
        None => requests::check_and_record(&req, &limits, false),
        Some(dir) => check_with_charts(&req, &limits, dir),
    };
    let report = match report {
        Ok(r) => r,
        Err(e) => return bad_input(&e),
    };
    match args.format {
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&report).expect("report serializes")
        ),
        _ => print!("{}", text::render(&report, args.rows)),
    }
    if report.check.verdict == Verdict::Pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// The check with every chart it has written into `dir` (one SVG per chart, named by kind).
fn check_with_charts(
    req: &CheckRequest,
    limits: &CallContext,
    dir: &std::path::Path,
) -> Result<requests::Report, Error> {
    let (report, charts) = hexguard::service::charted::check(
        req,
        limits,
        false,
        hexguard::service::chart::Wanted::All,
        "--charts",
    )?;
    let cannot = |e: std::io::Error| Error::invalid("--charts", format!("{}: {e}", dir.display()));
    std::fs::create_dir_all(dir).map_err(cannot)?;
    for c in &charts {
        let path = dir.join(format!("{}.svg", c.kind.label()));
        std::fs::write(&path, &c.chart.svg).map_err(cannot)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(report)
}

fn read(path: &PathBuf) -> Result<Vec<u8>, Error> {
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

/// A preset name, or else a file with a description (JSON).
fn named_or_file(arg: &str) -> Result<Option<Vec<u8>>, Error> {
    let path = PathBuf::from(arg);
    if presets::NAMES.contains(&arg) || payloads::NAMES.contains(&arg) || !path.exists() {
        return Ok(None);
    }
    read(&path).map(Some)
}

fn check_request(args: &CheckArgs, limits: &CallContext) -> Result<CheckRequest, Error> {
    let platform = match named_or_file(&args.platform)? {
        Some(bytes) => PlatformRef::from_text(&bytes)?,
        None => PlatformRef::Preset(args.platform.clone()),
    };
    let payload = match &args.payload {
        Some(p) => Some(match named_or_file(p)? {
            Some(bytes) => PayloadRef::from_text(&bytes)?,
            None => PayloadRef::Preset(p.clone()),
        }),
        None => None,
    };
    let options = FileCheckOptions {
        absolute: args.absolute.then_some(true),
        angle_unit: args.angle_unit.map(|u| match u {
            Unit::Deg => AngleUnit::Deg,
            Unit::Rad => AngleUnit::Rad,
        }),
        axes: args.axes.map(|a| match a {
            AxesArg::ZUp => Axes::ZUp,
            AxesArg::Aerospace => Axes::Aerospace,
        }),
        derivative_method: args.derivative_method.map(|m| match m {
            MethodArg::Smooth => DerivativeMethod::Smooth,
            MethodArg::ThreePoint => DerivativeMethod::ThreePoint,
        }),
        bandwidth_hz: args.bandwidth_hz,
        columns: args.columns.clone(),
        duplicate_times: args.duplicate_times.map(|d| match d {
            DuplicatesArg::Error => DuplicateTimes::Error,
            DuplicatesArg::Drop => DuplicateTimes::Drop,
        }),
        series_every: args.series_every,
        max_violations: Some(args.max_violations),
        gravity_m_s2: args.gravity_m_s2,
        continues_motion: args.continues_motion.then_some(true),
        require: args.require.map(|r| match r {
            RequireArg::Samples => Require::Samples,
            RequireArg::Certified => Require::Certified,
        }),
        advice: args.no_advice.then_some(false),
        tracking_error_position_m: args.what_if.tracking_error_position_m,
        tracking_error_angle_deg: args.what_if.tracking_error_angle_deg,
        tracking_error_velocity_m_s: args.what_if.tracking_error_velocity_m_s,
        tracking_error_acceleration_m_s2: args.what_if.tracking_error_acceleration_m_s2,
        derate_stroke_m: args.what_if.derate_stroke_m,
        derate_speed: args.what_if.derate_speed,
        derate_acceleration: args.what_if.derate_acceleration,
        derate_force: args.what_if.derate_force,
        derate_joint_angle_deg: args.what_if.derate_joint_angle_deg,
        label: args.label.clone(),
        ..FileCheckOptions::default()
    };
    let bytes = read(&args.trajectory)?;
    let source = FileSource {
        platform,
        payload,
        options,
        // Standard input has no name.
        file_name: args
            .trajectory
            .file_name()
            .filter(|n| *n != "-")
            .map(|n| n.to_string_lossy().into_owned()),
    };
    source.check(&bytes, limits)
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
