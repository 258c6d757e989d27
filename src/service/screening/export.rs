//! The screening as a spreadsheet (CSV) or a document (JSON), for a site's release
//! records.

use super::Summary;
use crate::ground::error::{Error, Result};

/// One row per file: `file,verdict,coverage,violations,duration_s,platform,
/// trajectory_sha256,record_id,detail`.
pub fn csv(s: &Summary) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let failed = |e: csv::Error| Error::Storage(format!("cannot write the summary: {e}"));
    w.write_record([
        "file",
        "verdict",
        "coverage",
        "violations",
        "duration_s",
        "platform",
        "trajectory_sha256",
        "record_id",
        "detail",
    ])
    .map_err(failed)?;
    for o in &s.files {
        w.write_record([
            o.file.as_str(),
            o.status.label(),
            o.coverage.map_or("", |c| c.into()),
            &o.violations.to_string(),
            &format!("{:.3}", o.duration_s),
            o.platform.as_deref().unwrap_or(""),
            o.trajectory_sha256.as_deref().unwrap_or(""),
            o.record_id.as_deref().unwrap_or(""),
            &o.detail,
        ])
        .map_err(failed)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Storage(format!("cannot write the summary: {e}")))?;
    Ok(String::from_utf8(bytes).expect("the rows are UTF-8"))
}

/// The whole summary, counts first.
pub fn json(s: &Summary) -> String {
    serde_json::to_string_pretty(s).expect("a summary serializes")
}
