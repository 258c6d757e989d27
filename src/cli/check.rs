//! `hexguard check`: one trajectory file against a platform, and the flags a check takes
//! (`CheckFlags`), which `hexguard screen` shares.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, ValueEnum};

use hexguard::Error;
use hexguard::analysis::check::{CheckOptions, Require, Verdict};
use hexguard::description::{AngleUnit, Axes, DerivativeMethod};
use hexguard::service::requests::{
    self, CallContext, Catalog, CheckRequest, FileCheckOptions, FileSource, PayloadRef, PlatformRef,
};
use hexguard::service::store::Store;
use hexguard::service::store_services::StoreServices;
use hexguard::service::text;
use hexguard::trajectory::csv::DuplicateTimes;

use hexguard::model::presets::{self, payloads};

use crate::{Format, LimitArgs, bad_input, count_in, number_in, read, workers};

#[derive(Args)]
pub struct CheckArgs {
    /// A preset name, or a platform description file (JSON, as `hexguard platforms NAME`
    /// prints it).
    #[arg(long)]
    platform: String,
    /// Payload: a preset name or a body description file (JSON); adds forces to the report.
    #[arg(long)]
    payload: Option<String>,
    /// Trajectory file: CSV, a trajectory object or an array of rows (JSON), told apart by
    /// content; `-` reads either from standard input.
    #[arg(long)]
    trajectory: PathBuf,
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// Per-sample series every N samples (JSON output).
    #[arg(long, value_parser = count_in(1, usize::MAX))]
    series_every: Option<usize>,
    /// The text answer lists every violation interval, not only the events.
    #[arg(long)]
    rows: bool,
    #[command(flatten)]
    flags: CheckFlags,
    /// Cores the advice's searches may use (1 to 1024; default: every core).
    #[arg(long, value_parser = count_in(1, 1024))]
    workers: Option<usize>,
    /// A name for the check in its record (default: the trajectory's file name).
    #[arg(long)]
    label: Option<String>,
    /// Draw every chart this check has into DIR as SVG (strokes.svg, speeds.svg, ...;
    /// DIR is created).
    #[arg(long, value_name = "DIR")]
    charts: Option<PathBuf>,
    #[command(flatten)]
    store: StoreArgs,
    #[command(flatten)]
    limits: LimitArgs,
}

/// The records and the registry: `--record` and `--database`.
#[derive(Args)]
pub struct StoreArgs {
    /// Write a screening record into `--database` (and resolve registered names there).
    #[arg(long)]
    pub record: bool,
    /// The service's database (sqlite://FILE or postgres://...): registered platforms and
    /// payloads by name, and the records.
    #[arg(long, env = "HEXGUARD_DATABASE")]
    pub database: Option<String>,
}

impl StoreArgs {
    /// The catalog names resolve in, opened on `rt` (`--record` needs the database).
    pub fn catalog(&self, rt: &tokio::runtime::Runtime) -> Result<Catalog, Error> {
        match &self.database {
            None if self.record => Err(Error::invalid("--record", "needs --database URL")),
            None => Ok(Catalog::default()),
            Some(url) => Ok(Catalog {
                services: Some(StoreServices::new(
                    rt.block_on(Store::open(url, 2))?,
                    rt.handle().clone(),
                )),
                requester: std::env::var("USER").ok().map(|u| format!("cli:{u}")),
            }),
        }
    }
}

/// How a trajectory file is read and checked: the flags `check` and `screen` share.
#[derive(Args)]
pub struct CheckFlags {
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
    /// Most violation intervals listed.
    #[arg(long, default_value_t = CheckOptions::default().max_violations)]
    max_violations: usize,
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
    #[command(flatten)]
    what_if: WhatIfArgs,
}
/// The tolerance tube and the derating of a check (`options.tracking_error`, `options.derate`).
#[derive(Args)]
pub struct WhatIfArgs {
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

#[derive(Clone, Copy, ValueEnum)]
pub enum RequireArg {
    Samples,
    Certified,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Unit {
    Deg,
    Rad,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum AxesArg {
    #[value(name = "z_up")]
    ZUp,
    Aerospace,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum DuplicatesArg {
    Error,
    Drop,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum MethodArg {
    Smooth,
    #[value(name = "three_point")]
    ThreePoint,
}

impl CheckFlags {
    /// The options these flags set; the others stay unset, so a JSON file's own hold.
    pub fn options(&self) -> FileCheckOptions {
        let w = &self.what_if;
        FileCheckOptions {
            absolute: self.absolute.then_some(true),
            angle_unit: self.angle_unit.map(|u| match u {
                Unit::Deg => AngleUnit::Deg,
                Unit::Rad => AngleUnit::Rad,
            }),
            axes: self.axes.map(|a| match a {
                AxesArg::ZUp => Axes::ZUp,
                AxesArg::Aerospace => Axes::Aerospace,
            }),
            derivative_method: self.derivative_method.map(|m| match m {
                MethodArg::Smooth => DerivativeMethod::Smooth,
                MethodArg::ThreePoint => DerivativeMethod::ThreePoint,
            }),
            bandwidth_hz: self.bandwidth_hz,
            columns: self.columns.clone(),
            duplicate_times: self.duplicate_times.map(|d| match d {
                DuplicatesArg::Error => DuplicateTimes::Error,
                DuplicatesArg::Drop => DuplicateTimes::Drop,
            }),
            max_violations: Some(self.max_violations),
            gravity_m_s2: self.gravity_m_s2,
            continues_motion: self.continues_motion.then_some(true),
            require: self.require.map(|r| match r {
                RequireArg::Samples => Require::Samples,
                RequireArg::Certified => Require::Certified,
            }),
            advice: self.no_advice.then_some(false),
            tracking_error_position_m: w.tracking_error_position_m,
            tracking_error_angle_deg: w.tracking_error_angle_deg,
            tracking_error_velocity_m_s: w.tracking_error_velocity_m_s,
            tracking_error_acceleration_m_s2: w.tracking_error_acceleration_m_s2,
            derate_stroke_m: w.derate_stroke_m,
            derate_speed: w.derate_speed,
            derate_acceleration: w.derate_acceleration,
            derate_force: w.derate_force,
            derate_joint_angle_deg: w.derate_joint_angle_deg,
            ..FileCheckOptions::default()
        }
    }
}

/// A preset name, or else a file with a description (JSON), a relative path from `dir`.
fn named_or_file(arg: &str, dir: &Path) -> Result<Option<Vec<u8>>, Error> {
    let path = dir.join(arg);
    if presets::NAMES.contains(&arg) || payloads::NAMES.contains(&arg) || !path.exists() {
        return Ok(None);
    }
    read(&path).map(Some)
}

/// A platform flag or manifest entry: a preset or registered name, or a description file.
pub fn platform_ref(arg: &str, dir: &Path) -> Result<PlatformRef, Error> {
    Ok(match named_or_file(arg, dir)? {
        Some(bytes) => PlatformRef::from_text(&bytes)?,
        None => PlatformRef::Preset(arg.to_string()),
    })
}

/// A payload flag or manifest entry, like `platform_ref`.
pub fn payload_ref(arg: &str, dir: &Path) -> Result<PayloadRef, Error> {
    Ok(match named_or_file(arg, dir)? {
        Some(bytes) => PayloadRef::from_text(&bytes)?,
        None => PayloadRef::Preset(arg.to_string()),
    })
}

/// `--format csv` is the envelope's console limits; other commands refuse it.
pub fn csv_refused(format: Format) -> Result<(), Error> {
    if format == Format::Csv {
        return Err(Error::invalid(
            "--format",
            "csv is the console-limits table of `hexguard envelope`; this command prints text \
             or json",
        ));
    }
    Ok(())
}

pub fn check(args: &CheckArgs) -> ExitCode {
    if let Err(e) = csv_refused(args.format) {
        return bad_input(&e);
    }
    let rt = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => return bad_input(&Error::Storage(format!("cannot start the runtime: {e}"))),
    };
    let catalog = match args.store.catalog(&rt) {
        Ok(c) => c,
        Err(e) => return bad_input(&e),
    };
    let (budget, _shown) = super::progress::budget("check");
    let limits = CallContext {
        budget,
        workers: workers(args.workers),
        catalog,
        ..args.limits.limits()
    };
    let report = check_request(args, &limits).and_then(|req| match &args.charts {
        None => requests::check_and_record(&req, &limits, false),
        Some(dir) => check_with_charts(&req, &limits, dir),
    });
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
    dir: &Path,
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

fn check_request(args: &CheckArgs, limits: &CallContext) -> Result<CheckRequest, Error> {
    let here = Path::new("");
    let options = FileCheckOptions {
        series_every: args.series_every,
        label: args.label.clone(),
        ..args.flags.options()
    };
    let source = FileSource {
        platform: platform_ref(&args.platform, here)?,
        payload: args
            .payload
            .as_deref()
            .map(|p| payload_ref(p, here))
            .transpose()?,
        options,
        // Standard input has no name.
        file_name: args
            .trajectory
            .file_name()
            .filter(|n| *n != "-")
            .map(|n| n.to_string_lossy().into_owned()),
    };
    let mut req = source.check(&read(&args.trajectory)?, limits)?;
    req.record |= args.store.record;
    Ok(req)
}
