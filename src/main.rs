//! The `hexguard` command: serve the HTTP API, check a trajectory from files, list presets,
//! print the OpenAPI document. A thin shell over the library.

use std::io::Read;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Parser, Subcommand, ValueEnum};

use hexguard::api::{self, ServiceConfig};
use hexguard::check::{CheckOptions, Verdict};
use hexguard::description::PlatformDescription;
use hexguard::requests::{
    self, CheckRequest, DynamicsInput, Limits, PayloadRef, PlatformDetail, PlatformRef,
    PlatformSummary,
};
use hexguard::trajectory::{self, AngleUnit, TrajectoryInput, TrajectoryLimits};
use hexguard::{Error, presets, text};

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
    /// List the built-in platforms, or print one's full description.
    Platforms {
        /// A preset name.
        name: Option<String>,
    },
    /// Print the OpenAPI document.
    Openapi,
}

/// `ServeArgs` parsed on their own, for the no-argument default.
#[derive(Parser)]
struct DefaultServe {
    #[command(flatten)]
    args: ServeArgs,
}

#[derive(Args, Clone)]
struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "HEXGUARD_ADDR", default_value = "127.0.0.1:8080")]
    addr: SocketAddr,
    /// Largest request body (bytes).
    #[arg(long, env = "HEXGUARD_MAX_BODY_BYTES", default_value_t = 64 * 1024 * 1024)]
    max_body_bytes: usize,
    /// Time budget of one request (s).
    #[arg(long, env = "HEXGUARD_TIMEOUT_S", default_value_t = 30.0)]
    timeout_s: f64,
    /// Requests in flight at once, service-wide.
    #[arg(long, env = "HEXGUARD_MAX_CONCURRENT", default_value_t = 64)]
    max_concurrent: usize,
    /// Computations at once (default: number of cores).
    #[arg(long, env = "HEXGUARD_CPU_WORKERS")]
    cpu_workers: Option<usize>,
    #[command(flatten)]
    limits: LimitArgs,
}

#[derive(Args, Clone)]
struct LimitArgs {
    /// Most samples in one trajectory.
    #[arg(long, env = "HEXGUARD_MAX_SAMPLES", default_value_t = TrajectoryLimits::default().max_samples)]
    max_samples: usize,
    /// Longest trajectory (s).
    #[arg(long, env = "HEXGUARD_MAX_DURATION_S", default_value_t = TrajectoryLimits::default().max_duration_s)]
    max_duration_s: f64,
    /// Highest sample rate (Hz).
    #[arg(long, env = "HEXGUARD_MAX_SAMPLE_RATE_HZ", default_value_t = TrajectoryLimits::default().max_sample_rate_hz)]
    max_sample_rate_hz: f64,
    /// Most per-sample series rows in one report.
    #[arg(long, env = "HEXGUARD_MAX_SERIES_ROWS", default_value_t = Limits::default().max_series_rows)]
    max_series_rows: usize,
    /// Most poses or length sets in one kinematics batch.
    #[arg(long, env = "HEXGUARD_MAX_BATCH", default_value_t = Limits::default().max_batch)]
    max_batch: usize,
}

impl LimitArgs {
    fn limits(&self) -> Limits {
        Limits {
            deadline: None,
            trajectory: TrajectoryLimits {
                max_samples: self.max_samples,
                max_duration_s: self.max_duration_s,
                max_sample_rate_hz: self.max_sample_rate_hz,
            },
            max_series_rows: self.max_series_rows,
            max_batch: self.max_batch,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Json,
    Text,
}

#[derive(Args)]
struct CheckArgs {
    /// A preset name, or a platform description file (.json).
    #[arg(long)]
    platform: String,
    /// Trajectory file: JSON (a trajectory object) or CSV (.csv); `-` reads JSON from stdin.
    #[arg(long)]
    trajectory: PathBuf,
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// The poses are absolute in B (overrides the file).
    #[arg(long)]
    absolute: bool,
    /// Unit of attitude angles (overrides the file).
    #[arg(long, value_enum)]
    angle_unit: Option<Unit>,
    /// Per-sample series every N samples (JSON output).
    #[arg(long)]
    series_every: Option<usize>,
    /// Most violation intervals listed.
    #[arg(long, default_value_t = CheckOptions::default().max_violations)]
    max_violations: usize,
    /// Payload: a preset name or a body description file (.json); adds forces to the report.
    #[arg(long)]
    payload: Option<String>,
    /// Gravity (m/s^2), default 9.80665.
    #[arg(long)]
    gravity_m_s2: Option<f64>,
    #[command(flatten)]
    limits: LimitArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum Unit {
    Deg,
    Rad,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        // No arguments: serve with the defaults (and HEXGUARD_* environment variables).
        None => serve(DefaultServe::parse_from(["hexguard"]).args),
        Some(Command::Serve(args)) => serve(args),
        Some(Command::Check(args)) => check(&args),
        Some(Command::Platforms { name }) => platforms(name.as_deref()),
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
    if !(args.timeout_s.is_finite() && args.timeout_s > 0.0) {
        eprintln!("error: --timeout-s must be a positive number of seconds");
        return ExitCode::from(2);
    }
    let defaults = ServiceConfig::default();
    let config = ServiceConfig {
        addr: args.addr,
        max_body_bytes: args.max_body_bytes,
        request_timeout: Duration::from_secs_f64(args.timeout_s),
        max_concurrent_requests: args.max_concurrent.max(1),
        cpu_workers: args.cpu_workers.unwrap_or(defaults.cpu_workers).max(1),
        limits: args.limits.limits(),
    };
    let rt = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    match rt.block_on(api::serve(config)) {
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
    let req = match check_request(args) {
        Ok(r) => r,
        Err(e) => return bad_input(&e),
    };
    let report = match requests::check(&req, &args.limits.limits(), None) {
        Ok(r) => r,
        Err(e) => return bad_input(&e),
    };
    match args.format {
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&report).expect("report serializes")
        ),
        Format::Text => print!("{}", text::render(&report)),
    }
    if report.verdict == Verdict::Pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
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

fn from_json<T: serde::de::DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T, Error> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." {
            what.to_string()
        } else {
            format!("{what}.{path}")
        };
        Error::invalid(field, e.into_inner().to_string())
    })
}

fn check_request(args: &CheckArgs) -> Result<CheckRequest, Error> {
    let platform = if presets::NAMES.contains(&args.platform.as_str()) {
        PlatformRef::Preset(args.platform.clone())
    } else if args.platform.ends_with(".json") {
        let d: PlatformDescription = from_json(&read(&PathBuf::from(&args.platform))?, "platform")?;
        PlatformRef::Inline(Box::new(d))
    } else {
        // Not a file: let the preset lookup name the known presets.
        PlatformRef::Preset(args.platform.clone())
    };
    let limits = args.limits.limits();
    let bytes = read(&args.trajectory)?;
    let is_csv = args
        .trajectory
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut trajectory: TrajectoryInput = if is_csv {
        TrajectoryInput {
            absolute: false,
            angle_unit: AngleUnit::Deg,
            rows: Some(
                trajectory::csv::parse(&bytes, &limits.trajectory)
                    .map_err(|e| e.within("trajectory"))?,
            ),
            analytic: None,
        }
    } else {
        from_json(&bytes, "trajectory")?
    };
    if args.absolute {
        trajectory.absolute = true;
    }
    if let Some(u) = args.angle_unit {
        trajectory.angle_unit = match u {
            Unit::Deg => AngleUnit::Deg,
            Unit::Rad => AngleUnit::Rad,
        };
    }
    Ok(CheckRequest {
        platform,
        trajectory,
        options: CheckOptions {
            series_every: args.series_every,
            max_violations: args.max_violations,
            ..CheckOptions::default()
        },
        dynamics: DynamicsInput {
            payload: match &args.payload {
                Some(p) if p.ends_with(".json") => Some(PayloadRef::Inline(from_json(
                    &read(&PathBuf::from(p))?,
                    "payload",
                )?)),
                Some(p) => Some(PayloadRef::Preset(p.clone())),
                None => None,
            },
            gravity_m_s2: args.gravity_m_s2,
            external_wrench: None,
            ..DynamicsInput::default()
        },
    })
}

fn platforms(name: Option<&str>) -> ExitCode {
    let out = match name {
        None => serde_json::to_string_pretty(
            &presets::all()
                .iter()
                .map(PlatformSummary::of)
                .collect::<Vec<_>>(),
        ),
        Some(n) => match presets::get(n) {
            Ok(p) => serde_json::to_string_pretty(&PlatformDetail::of(p)),
            Err(e) => return bad_input(&e),
        },
    };
    println!("{}", out.expect("serializes"));
    ExitCode::SUCCESS
}
