//! `hexguard screen`: a library of trajectory files checked on every core, one file per
//! worker, with a summary table, JUnit XML for CI, a CSV or JSON summary, charts of the
//! failures and records.

mod files;
mod manifest;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use tokio::sync::Semaphore;

use hexguard::Error;
use hexguard::ground::budget::Budget;
use hexguard::ground::workers::Workers;
use hexguard::service::chart::Wanted;
use hexguard::service::requests::{self, CallContext, CheckRequest};
use hexguard::service::screening::{self, Outcome, Status, Summary};

use super::check::{CheckFlags, StoreArgs, payload_ref, platform_ref};
use crate::{LimitArgs, bad_input, count_in, number_in, read};
use files::Found;
use manifest::{Layer, Manifest};

#[derive(Args)]
pub struct ScreenArgs {
    /// Trajectory files, folders (searched for .csv, .tsv, .txt and .json files, hidden ones
    /// left out) and glob patterns (`'exports/**/*.csv'`); CSV and JSON told apart by content.
    #[arg(required = true, value_name = "PATH")]
    paths: Vec<String>,
    /// A preset name, or a platform description file (JSON); a manifest may name others.
    #[arg(long)]
    platform: Option<String>,
    /// Payload: a preset name or a body description file (JSON); adds forces.
    #[arg(long)]
    payload: Option<String>,
    /// A JSON file naming per-file platform, payload and options, and a default for the
    /// rest (see the README); it overrides these flags.
    #[arg(long)]
    manifest: Option<PathBuf>,
    #[command(flatten)]
    flags: CheckFlags,
    /// Files checked at once (1 to 1024; default: every core).
    #[arg(long, value_parser = count_in(1, 1024))]
    jobs: Option<usize>,
    /// Time one file may take (s, 0.001 to 604800); a file that takes longer is an error and
    /// the others go on. Default: no limit.
    #[arg(long, value_parser = number_in(0.001, 604_800.0))]
    file_timeout_s: Option<f64>,
    /// Write the screening as JUnit XML: a testcase per file, a failure per failing file,
    /// an error per file that could not be checked.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Write a summary row per file, as CSV (FILE.csv) or JSON (FILE.json).
    #[arg(long, value_name = "FILE")]
    summary: Option<PathBuf>,
    /// Draw the chart of each failing file's first violation into DIR as SVG (created).
    #[arg(long, value_name = "DIR")]
    charts: Option<PathBuf>,
    #[command(flatten)]
    store: StoreArgs,
    #[command(flatten)]
    limits: LimitArgs,
}

/// How a screening writes its summary file.
#[derive(Clone, Copy)]
enum SummaryFormat {
    Csv,
    Json,
}

/// Everything one file's check needs, shared by the workers.
struct Plan {
    manifest: Manifest,
    limits: CallContext,
    record: bool,
    file_timeout: Option<Duration>,
    charts: Option<PathBuf>,
    /// The rows carry a failure's text answer (for `--junit`).
    texts: bool,
    /// Permits of the workers that ran out of files: a file still running borrows one.
    idle: Arc<Semaphore>,
    /// A chart could not be written (exit 2, every verdict kept).
    unwritten: AtomicBool,
}

pub fn screen(args: &ScreenArgs) -> ExitCode {
    let summary_format = match args.summary.as_deref().map(summary_format).transpose() {
        Ok(f) => f,
        Err(e) => return bad_input(&e),
    };
    let rt = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => return bad_input(&Error::Storage(format!("cannot start the runtime: {e}"))),
    };
    let plan = match plan(args, &rt) {
        Ok(p) => p,
        Err(e) => return bad_input(&e),
    };
    let (found, missing) = files::collect(&args.paths, args.manifest.as_deref());
    if found.is_empty() && missing.is_empty() {
        return bad_input(&Error::invalid("PATH", "names no trajectory file"));
    }
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .min(found.len().max(1));
    let start = Instant::now();
    let mut outcomes: Vec<Outcome> = missing
        .iter()
        .map(|m| Outcome::failed(m.shown.clone(), &m.error, 0.0))
        .collect();
    outcomes.extend(run(&plan, &found, jobs));
    let summary = Summary::of(outcomes, start.elapsed().as_secs_f64(), jobs);
    print!("{}", screening::table::render(&summary));
    match write_outputs(&summary, args, summary_format) {
        Err(e) => bad_input(&e),
        Ok(()) if plan.unwritten.load(Ordering::Relaxed) => ExitCode::from(2),
        Ok(()) => ExitCode::from(summary.exit_code()),
    }
}

fn summary_format(path: &Path) -> Result<SummaryFormat, Error> {
    match path.extension().and_then(|x| x.to_str()) {
        Some(x) if x.eq_ignore_ascii_case("csv") => Ok(SummaryFormat::Csv),
        Some(x) if x.eq_ignore_ascii_case("json") => Ok(SummaryFormat::Json),
        _ => Err(Error::invalid(
            "--summary",
            format!("{}: name a .csv or a .json file", path.display()),
        )),
    }
}

/// The flags and the manifest read once, the database opened, the charts folder made.
fn plan(args: &ScreenArgs, rt: &tokio::runtime::Runtime) -> Result<Plan, Error> {
    let here = Path::new("");
    let flags = Layer::of(
        args.platform
            .as_deref()
            .map(|p| platform_ref(p, here))
            .transpose()?,
        args.payload
            .as_deref()
            .map(|p| payload_ref(p, here))
            .transpose()?,
        &args.flags.options(),
    );
    let manifest = match &args.manifest {
        Some(path) => Manifest::read(path, flags)?,
        None if args.platform.is_none() => {
            return Err(Error::invalid(
                "--platform",
                "is required without a --manifest that names the platforms",
            ));
        }
        None => Manifest::flags(flags),
    };
    if let Some(dir) = &args.charts {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::invalid("--charts", format!("{}: {e}", dir.display())))?;
    }
    Ok(Plan {
        manifest,
        limits: CallContext {
            catalog: args.store.catalog(rt)?,
            ..args.limits.limits()
        },
        record: args.store.record,
        file_timeout: args.file_timeout_s.map(Duration::from_secs_f64),
        charts: args.charts.clone(),
        texts: args.junit.is_some(),
        idle: Arc::new(Semaphore::new(0)),
        unwritten: AtomicBool::new(false),
    })
}

/// Every file checked by `jobs` workers, each taking the next file when it is done; rows in
/// the files' order.
fn run(plan: &Plan, found: &[Found], jobs: usize) -> Vec<Outcome> {
    let bar = progress_bar(found.len());
    let next = AtomicUsize::new(0);
    let mut rows: Vec<(usize, Outcome)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..jobs)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(f) = found.get(i) else { break };
                        bar.set_message(f.shown.clone());
                        mine.push((i, screen_one(plan, f)));
                        bar.inc(1);
                    }
                    // Out of files: a file still running may use this core.
                    plan.idle.add_permits(1);
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a screening worker catches its panics"))
            .collect()
    });
    bar.finish_and_clear();
    rows.sort_by_key(|(i, _)| *i);
    rows.into_iter().map(|(_, o)| o).collect()
}

/// A bar on a terminal (none in a pipe or a CI log), the file being checked beside it.
fn progress_bar(files: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(files as u64);
    bar.set_style(
        ProgressStyle::with_template("screening [{bar:40}] {pos}/{len} ({eta} left) {msg}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar
}

/// One file's row: its check, or the error that stopped it (a panic too, so one bad file
/// never costs the others their rows).
fn screen_one(plan: &Plan, f: &Found) -> Outcome {
    let start = Instant::now();
    let checked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check_one(plan, f)))
        .unwrap_or_else(|_| {
            Err(Error::Internal(
                "the check stopped on an internal error (a bug: please report this file)".into(),
            ))
        });
    let spent = start.elapsed().as_secs_f64();
    match checked {
        Ok((req, report)) => {
            let mut row = Outcome::checked(f.shown.clone(), &report, spent);
            if plan.texts {
                row = row.with_text(&report);
            }
            if let (Some(dir), Status::Fail) = (&plan.charts, row.status)
                && let Err(e) = chart_one(plan, f, req, &row, dir)
            {
                // The verdict stands; the missing chart makes the run exit 2.
                eprintln!("error: {}: {e}", f.shown);
                plan.unwritten.store(true, Ordering::Relaxed);
            }
            row
        }
        Err(e) => Outcome::failed(f.shown.clone(), &e, spent),
    }
}

fn context(plan: &Plan) -> CallContext {
    CallContext {
        budget: plan
            .file_timeout
            .map_or_else(Budget::unlimited, |t| Budget::from(Instant::now(), t)),
        workers: Workers::from_pool(plan.idle.clone(), 2),
        ..plan.limits.clone()
    }
}

fn check_one(plan: &Plan, f: &Found) -> Result<(CheckRequest, requests::Report), Error> {
    let source = plan.manifest.source_for(&f.path, &f.shown)?;
    let limits = context(plan);
    let mut req = source.check(&read(&f.path)?, &limits)?;
    req.record |= plan.record;
    let report = requests::check_and_record(&req, &limits, false)?;
    Ok((req, report))
}

/// The chart of a failing file's first violation, `DIR/<file>.<chart>.svg` (its path under
/// its folder with `/` as `_`, so two folders' `run.csv` do not overwrite each other).
/// The file's request is the one its check ran (not read again); the check runs again
/// with the chart's series, which a check alone does not keep.
fn chart_one(
    plan: &Plan,
    f: &Found,
    mut req: CheckRequest,
    row: &Outcome,
    dir: &Path,
) -> Result<(), Error> {
    let kind = row
        .chart
        .unwrap_or(hexguard::description::ChartKind::Strokes);
    let limits = context(plan);
    // The chart is the check's alone: no record, no advice again.
    req.record = false;
    req.options.advice = false;
    let (_, charts) =
        hexguard::service::charted::check(&req, &limits, false, Wanted::One(kind), "--charts")?;
    let name: String = f
        .name
        .chars()
        .map(|c| {
            if matches!(c, '/' | '\\' | ':') {
                '_'
            } else {
                c
            }
        })
        .collect();
    for c in &charts {
        let path = dir.join(format!("{name}.{}.svg", c.kind.label()));
        std::fs::write(&path, &c.chart.svg)
            .map_err(|e| Error::invalid("--charts", format!("{}: {e}", path.display())))?;
    }
    Ok(())
}

/// The JUnit and summary files; a file that cannot be written is exit 2.
fn write_outputs(
    s: &Summary,
    args: &ScreenArgs,
    format: Option<SummaryFormat>,
) -> Result<(), Error> {
    let write = |flag: &str, path: &Path, text: String| {
        std::fs::write(path, text)
            .map_err(|e| Error::invalid(flag, format!("{}: cannot write: {e}", path.display())))
    };
    if let Some(path) = &args.junit {
        write(
            "--junit",
            path,
            screening::junit::render(s, "hexguard screen"),
        )?;
    }
    if let (Some(path), Some(format)) = (&args.summary, format) {
        let text = match format {
            SummaryFormat::Csv => screening::export::csv(s)?,
            SummaryFormat::Json => screening::export::json(s),
        };
        write("--summary", path, text)?;
    }
    Ok(())
}
