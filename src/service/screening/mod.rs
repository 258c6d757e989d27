//! A screening: many trajectory files checked on one platform setup, and the summary a
//! person (`table`), a CI system (`junit`) or a spreadsheet (`export`) reads. The checks
//! themselves are the ordinary ones; this module only keeps one row per file.

pub mod export;
pub mod junit;
pub mod table;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::analysis::check::between::CoverageLevel;
use crate::analysis::check::{Verdict, ViolationKind};
use crate::description::ChartKind;
use crate::ground::error::Error;
use crate::service::requests::Report;

/// What became of one file.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema, strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
#[schema(as = FileStatus)]
pub enum Status {
    /// Checked, and every limit holds.
    Pass,
    /// Checked, and a limit is broken (or a required certification is missing).
    Fail,
    /// Not checked: the file could not be read, parsed or validated, or the check could
    /// not finish. `detail` says why.
    Error,
}

impl Status {
    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// One file's row of a screening.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct Outcome {
    /// The file as it was named (a path as given or found under a folder).
    pub file: String,
    pub status: Status,
    /// What a verdict covers (absent for an error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<CoverageLevel>,
    /// Violation intervals found (0 for a pass or an error).
    pub violations: usize,
    /// The tightest margin of a pass, the first violation of a fail, or the error.
    pub detail: String,
    /// Wall time of this file's read and check (s).
    pub duration_s: f64,
    /// The platform it was checked on (absent when the error came first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory_sha256: Option<String>,
    /// The record written for it (`--record`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record_id: Option<String>,
    /// The check's text answer, for a failure's details in JUnit.
    #[serde(skip)]
    pub text: Option<String>,
    /// The chart the first violation shows on, for a failing file.
    #[serde(skip)]
    pub chart: Option<ChartKind>,
    /// Where the whole check is (a screening's job), when it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
}

impl Outcome {
    /// The row of a finished check.
    pub fn checked(file: String, r: &Report, duration_s: f64) -> Self {
        let c = &r.check;
        Outcome {
            file,
            status: match c.verdict {
                Verdict::Pass => Status::Pass,
                Verdict::Fail => Status::Fail,
            },
            coverage: Some(c.coverage.level),
            violations: c.violation_count,
            detail: c.headline(),
            duration_s,
            platform: Some(c.platform.clone()),
            trajectory_sha256: Some(r.trajectory_sha256.clone()),
            record_id: r.record_id.clone(),
            text: None,
            chart: c.violations.first().map(|v| chart_of(v.kind)),
            link: None,
        }
    }

    /// The same row with a failure's whole text answer (`r` its report), for JUnit: only
    /// the caller that writes it pays for the rendering.
    pub fn with_text(mut self, r: &Report) -> Self {
        if self.status == Status::Fail {
            self.text = Some(crate::service::text::render(r, false));
        }
        self
    }

    /// The row of a file that could not be checked.
    pub fn failed(file: String, e: &Error, duration_s: f64) -> Self {
        Self::not_checked(file, e.to_string(), duration_s)
    }

    /// The row of a file not checked, for the reason `detail` says.
    pub fn not_checked(file: String, detail: String, duration_s: f64) -> Self {
        Outcome {
            file,
            status: Status::Error,
            coverage: None,
            violations: 0,
            detail,
            duration_s,
            platform: None,
            trajectory_sha256: None,
            record_id: None,
            text: None,
            chart: None,
            link: None,
        }
    }
}

/// The chart a violation of `kind` is drawn on.
pub fn chart_of(kind: ViolationKind) -> ChartKind {
    use ViolationKind::*;
    match kind {
        Speed | Acceleration | StartStep => ChartKind::Speeds,
        ForcePush | ForcePull | ValveFlow | SupplyPressure | ForceDistribution => ChartKind::Forces,
        PayloadHinges | BaseSupports => ChartKind::Hinges,
        // Joint angles, conditioning and non-finite values have no chart of their own: the
        // strokes show the poses they happen at.
        _ => ChartKind::Strokes,
    }
}

/// Files per status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct Counts {
    pub files: usize,
    pub pass: usize,
    pub fail: usize,
    pub error: usize,
}

/// Every file's row, in the order the files were named.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Summary {
    pub counts: Counts,
    /// Wall time of the whole screening (s).
    pub wall_s: f64,
    /// Files checked at once.
    pub workers: usize,
    pub files: Vec<Outcome>,
}

impl Summary {
    pub fn of(files: Vec<Outcome>, wall_s: f64, workers: usize) -> Self {
        let mut counts = Counts {
            files: files.len(),
            ..Counts::default()
        };
        for o in &files {
            match o.status {
                Status::Pass => counts.pass += 1,
                Status::Fail => counts.fail += 1,
                Status::Error => counts.error += 1,
            }
        }
        Summary {
            counts,
            wall_s,
            workers,
            files,
        }
    }

    /// 0 when every file passes, 1 when any fails, 2 when any could not be checked (the
    /// CLI's exit code, as for one check).
    pub fn exit_code(&self) -> u8 {
        if self.counts.error > 0 {
            2
        } else if self.counts.fail > 0 {
            1
        } else {
            0
        }
    }

    /// "200 files: 180 pass, 19 fail, 1 error (41.2 s on 2 workers)".
    pub fn line(&self) -> String {
        let c = &self.counts;
        format!(
            "{} file{}: {} pass, {} fail, {} error{} ({:.1} s on {} worker{})",
            c.files,
            if c.files == 1 { "" } else { "s" },
            c.pass,
            c.fail,
            c.error,
            if c.error == 1 { "" } else { "s" },
            self.wall_s,
            self.workers,
            if self.workers == 1 { "" } else { "s" }
        )
    }
}

#[cfg(test)]
mod tests;
