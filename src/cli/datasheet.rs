//! `hexguard envelope`, `frequencies` and `scan`: the same requests as the HTTP endpoints,
//! built from flags, on every core, with progress on a terminal.

use std::path::Path;
use std::process::ExitCode;

use clap::Args;
use serde::Serialize;

use hexguard::Error;
use hexguard::analysis::envelope::EnvelopeOptions;
use hexguard::analysis::scan::ScanOptions;
use hexguard::description::{AngleUnit, Axes, Dof6, PoseInput};
use hexguard::ground::pose::Dof;
use hexguard::service::requests::{
    self, CallContext, DynamicsInput, EnvelopeRequest, FrequenciesRequest, PlatformRef, ScanRequest,
};
use hexguard::service::text;

use super::check::{AxesArg, Unit, csv_refused, payload_ref, platform_ref};
use super::progress;
use crate::{Format, bad_input};

/// What every datasheet command takes.
#[derive(Args)]
pub struct Common {
    /// A preset name, or a platform description file (JSON).
    #[arg(long)]
    platform: String,
    /// Payload: a preset name or a body description file (JSON); adds forces.
    #[arg(long)]
    payload: Option<String>,
    /// Gravity (m/s^2), default 9.80665.
    #[arg(long)]
    gravity_m_s2: Option<f64>,
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// Cores to spread the work over (1 to 1024; default: every core).
    #[arg(long, value_parser = crate::count_in(1, 1024))]
    workers: Option<usize>,
    /// The axes poses and answers are written in: z-up (default) or aerospace (x forward,
    /// y right, z down).
    #[arg(long, value_enum)]
    axes: Option<AxesArg>,
}

#[derive(Args)]
pub struct EnvelopeArgs {
    #[command(flatten)]
    common: Common,
    /// Frequencies of the amplitude-frequency chart (Hz, comma separated, increasing;
    /// default 12 from 0.1 to 10 Hz; `none` for no chart).
    #[arg(long)]
    frequencies_hz: Option<String>,
    /// DOF pairs of the combined envelope, e.g. `surge:pitch,sway:roll`.
    #[arg(long)]
    pairs: Option<String>,
    /// Directions per combined polygon (8 to 360).
    #[arg(long)]
    directions: Option<usize>,
    /// The unit of the answer's rotations (default deg).
    #[arg(long, value_enum)]
    angle_unit: Option<Unit>,
}

#[derive(Args)]
pub struct FrequenciesArgs {
    #[command(flatten)]
    common: Common,
    /// A pose, e.g. `heave=0.4,pitch=5` (offsets from neutral unless --absolute); repeat for
    /// several; none: the neutral pose.
    #[arg(long)]
    pose: Vec<String>,
    #[arg(long)]
    absolute: bool,
    #[arg(long, value_enum)]
    angle_unit: Option<Unit>,
}

#[derive(Args)]
pub struct ScanArgs {
    #[command(flatten)]
    common: Common,
    /// Grid points per free DOF (2 to 15).
    #[arg(long)]
    points_per_dof: Option<usize>,
    /// The lowest natural frequency acceptable (Hz).
    #[arg(long)]
    min_natural_frequency_hz: Option<f64>,
    /// Skip the local search around the worst grid points.
    #[arg(long)]
    no_refine: bool,
}

impl Common {
    fn axes(&self) -> Axes {
        match self.axes {
            Some(AxesArg::Aerospace) => Axes::Aerospace,
            _ => Axes::ZUp,
        }
    }

    fn platform(&self) -> Result<PlatformRef, Error> {
        platform_ref(&self.platform, Path::new(""))
    }

    fn dynamics(&self) -> Result<DynamicsInput, Error> {
        let payload = self
            .payload
            .as_deref()
            .map(|p| payload_ref(p, Path::new("")))
            .transpose()?;
        Ok(DynamicsInput {
            payload,
            gravity_m_s2: self.gravity_m_s2,
            ..DynamicsInput::default()
        })
    }
}

/// The workers asked for, no deadline, progress shown as `label`.
fn limits(common: &Common, label: &'static str) -> (CallContext, progress::Shown) {
    let (budget, shown) = progress::budget(label);
    let limits = CallContext {
        budget,
        workers: crate::workers(common.workers),
        ..CallContext::default()
    };
    (limits, shown)
}

/// Print the answer as text, JSON or (the envelope's console limits) CSV; exit 0, or 1 when
/// `pass` is false. `csv` is checked before the work by `csv_refused`.
fn print<T: Serialize>(
    format: Format,
    answer: &T,
    text: fn(&T) -> String,
    csv: Option<fn(&T) -> String>,
    pass: bool,
) -> ExitCode {
    match (format, csv) {
        (Format::Json, _) => println!(
            "{}",
            serde_json::to_string_pretty(answer).expect("the answer serializes")
        ),
        (Format::Csv, Some(csv)) => print!("{}", csv(answer)),
        _ => print!("{}", text(answer)),
    }
    if pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// A comma-separated list, each item parsed by `item`; errors name `flag`.
fn list<T>(text: &str, flag: &str, item: impl Fn(&str) -> Option<T>) -> Result<Vec<T>, Error> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| item(s).ok_or_else(|| Error::invalid(flag, format!("cannot read '{s}'"))))
        .collect()
}

fn dof(name: &str) -> Option<Dof> {
    serde_json::from_value(serde_json::Value::String(name.to_string())).ok()
}

fn envelope_request(a: &EnvelopeArgs) -> Result<EnvelopeRequest, Error> {
    let mut options = EnvelopeOptions::default();
    if let Some(f) = &a.frequencies_hz {
        options.frequencies_hz = if f.trim() == "none" {
            Vec::new()
        } else {
            list(f, "--frequencies-hz", |s| s.parse().ok())?
        };
    }
    if let Some(p) = &a.pairs {
        options.pairs = Some(list(p, "--pairs", |s| {
            let (x, y) = s.split_once(':')?;
            Some([dof(x)?, dof(y)?])
        })?);
    }
    if let Some(d) = a.directions {
        options.directions = d;
    }
    Ok(EnvelopeRequest {
        platform: a.common.platform()?,
        dynamics: a.common.dynamics()?,
        envelope: options,
        axes: a.common.axes(),
        angle_unit: match a.angle_unit {
            Some(Unit::Rad) => AngleUnit::Rad,
            _ => AngleUnit::Deg,
        },
    })
}

pub fn envelope(a: &EnvelopeArgs) -> ExitCode {
    let answer = envelope_request(a).and_then(|req| {
        let (limits, _shown) = limits(&a.common, "envelope");
        requests::envelope(&req, &limits)
    });
    match answer {
        Ok(r) => print(
            a.common.format,
            &r,
            text::envelope,
            Some(text::console_limits),
            true,
        ),
        Err(e) => bad_input(&e),
    }
}

/// `heave=0.4,pitch=5` as a pose.
fn pose(text: &str) -> Result<PoseInput, Error> {
    let mut p = Dof6::default();
    let values = list(text, "--pose", |s| {
        let (k, v) = s.split_once('=')?;
        Some((dof(k.trim())?, v.trim().parse::<f64>().ok()?))
    })?;
    for (d, v) in values {
        *match d {
            Dof::Surge => &mut p.surge,
            Dof::Sway => &mut p.sway,
            Dof::Heave => &mut p.heave,
            Dof::Roll => &mut p.roll,
            Dof::Pitch => &mut p.pitch,
            Dof::Yaw => &mut p.yaw,
        } = v;
    }
    Ok(PoseInput {
        pose: p,
        ..PoseInput::default()
    })
}

fn frequencies_request(a: &FrequenciesArgs) -> Result<FrequenciesRequest, Error> {
    let poses = a
        .pose
        .iter()
        .map(|p| pose(p))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(FrequenciesRequest {
        platform: a.common.platform()?,
        dynamics: a.common.dynamics()?,
        absolute: a.absolute,
        angle_unit: match a.angle_unit {
            Some(Unit::Rad) => AngleUnit::Rad,
            _ => AngleUnit::Deg,
        },
        axes: a.common.axes(),
        pose: None,
        poses: (!poses.is_empty()).then_some(poses),
    })
}

pub fn frequencies(a: &FrequenciesArgs) -> ExitCode {
    let answer = csv_refused(a.common.format)
        .and_then(|()| frequencies_request(a))
        .and_then(|req| {
            let (limits, _shown) = limits(&a.common, "frequencies");
            requests::frequencies(&req, &limits)
        });
    match answer {
        Ok(r) => print(a.common.format, &r, text::frequencies, None, true),
        Err(e) => bad_input(&e),
    }
}

pub fn scan(a: &ScanArgs) -> ExitCode {
    let mut options = ScanOptions::default();
    if let Some(n) = a.points_per_dof {
        options.points_per_dof = n;
    }
    options.min_natural_frequency_hz = a.min_natural_frequency_hz;
    options.refine = !a.no_refine;
    let answer = csv_refused(a.common.format)
        .and_then(|()| a.common.platform())
        .and_then(|platform| {
            let req = ScanRequest {
                platform,
                dynamics: a.common.dynamics()?,
                scan: options,
                axes: a.common.axes(),
            };
            let (limits, _shown) = limits(&a.common, "scan");
            requests::workspace_scan(&req, &limits)
        });
    match answer {
        Ok(r) => {
            let pass = r.scan.pass;
            print(a.common.format, &r, text::scan, None, pass)
        }
        Err(e) => bad_input(&e),
    }
}
