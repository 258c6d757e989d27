//! A check with its charts: the check run keeping a series of every sample, the charts it
//! was asked for drawn from it, and the report answered and recorded as a plain check's.
//! The orchestration behind `POST /v1/check?chart=`, `?charts=true`, a finished job's
//! chart and `hexguard check --charts`; `chart` only draws.

use crate::description::ChartKind;
use crate::ground::error::Result;
use crate::service::chart::{CheckInput, NamedChart, Wanted, for_check};
use crate::service::requests::{self, CallContext, CheckRequest, Report};

/// Run the check of `req` and draw the charts `wanted` (`field` names the choice in an
/// error); the report keeps its series only when the request asked for one, and is recorded
/// as `requests::check_and_record` would.
pub fn check(
    req: &CheckRequest,
    limits: &CallContext,
    record_all: bool,
    wanted: Wanted,
    field: &str,
) -> Result<(Report, Vec<NamedChart>)> {
    let checked = requests::check_with(req, limits, true)?;
    // The spectrum (an FFT per DOF) and the modes only for the chart that shows them.
    let frequencies = matches!(wanted, Wanted::All | Wanted::One(ChartKind::Frequencies));
    let spectrum = frequencies
        .then(|| crate::trajectory::spectrum::spectrum(&checked.trajectory))
        .flatten();
    let input = CheckInput::of(&checked, spectrum.as_ref());
    let kinds = match wanted {
        Wanted::One(k) => vec![k],
        Wanted::All => input.available(),
    };
    let charts = kinds
        .into_iter()
        .map(|kind| {
            limits.budget.check()?;
            Ok(NamedChart {
                kind,
                chart: for_check(&input, kind, field)?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let mut report = checked.report;
    if req.options.series_every.is_none() {
        report.check.series = None;
    }
    requests::record(req, &mut report, limits, record_all)?;
    Ok((report, charts))
}
