//! The records listing as CSV (a site's release spreadsheet) and as a text table.

use crate::ground::error::{Error, Result};
use crate::service::store::RecordSummary;

const COLUMNS: [&str; 16] = [
    "id",
    "created_at",
    "requester",
    "platform",
    "platform_revision",
    "payload",
    "payload_revision",
    "trajectory_sha256",
    "label",
    "file_name",
    "verdict",
    "coverage",
    "violation_count",
    "duration_s",
    "job_id",
    "summary",
];

fn cells(r: &RecordSummary) -> [String; 16] {
    let opt = |s: &Option<String>| s.clone().unwrap_or_default();
    let num = |n: Option<i64>| n.map(|n| n.to_string()).unwrap_or_default();
    [
        r.id.clone(),
        r.created_at.clone(),
        opt(&r.requester),
        r.platform.clone(),
        num(r.platform_revision),
        opt(&r.payload),
        num(r.payload_revision),
        r.trajectory_sha256.clone(),
        opt(&r.label),
        opt(&r.file_name),
        r.verdict.clone(),
        opt(&r.coverage),
        r.violation_count.to_string(),
        format!("{:.3}", r.duration_s),
        opt(&r.job_id),
        r.summary.clone(),
    ]
}

/// One row per record, the columns of the listing's JSON.
pub fn csv(records: &[RecordSummary]) -> Result<String> {
    let failed = |e: csv::Error| Error::Storage(format!("cannot write the records: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(COLUMNS).map_err(failed)?;
    for r in records {
        w.write_record(cells(r)).map_err(failed)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Storage(format!("cannot write the records: {e}")))?;
    Ok(String::from_utf8(bytes).expect("the cells are UTF-8"))
}

/// `created_at  verdict  coverage  platform@revision  label  summary`, newest first.
pub fn table(records: &[RecordSummary]) -> String {
    let mut out = format!(
        "{:<27}  {:<7}  {:<9}  {:<24}  {:<24}  {}\n",
        "created_at", "verdict", "coverage", "platform", "label", "summary"
    );
    for r in records {
        let platform = match r.platform_revision {
            Some(n) if n > 0 => format!("{}@{n}", r.platform),
            _ => r.platform.clone(),
        };
        out.push_str(&format!(
            "{:<27}  {:<7}  {:<9}  {:<24}  {:<24}  {}\n",
            r.created_at,
            r.verdict,
            r.coverage.as_deref().unwrap_or("-"),
            platform,
            r.label.as_deref().unwrap_or("-"),
            r.summary
        ));
    }
    out
}
