//! Screening records: who checked which trajectory against which revision, and the verdict.

use serde::{Deserialize, Serialize};
use sqlx::Row;
use utoipa::{IntoParams, ToSchema};

use super::{Store, now, storage, time_param};
use crate::ground::error::{Error, Result};

/// A record without its report (the listing's row).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RecordSummary {
    pub id: String,
    /// When the check finished (RFC 3339 UTC).
    pub created_at: String,
    /// The token's name (absent without tokens).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub requester: Option<String>,
    pub platform: String,
    /// 0 for a built-in preset; absent for a description sent inline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub platform_revision: Option<i64>,
    pub platform_sha256: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload_revision: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload_sha256: Option<String>,
    /// SHA-256 of the canonical trajectory (hex).
    pub trajectory_sha256: String,
    /// The caller's name for the check (a form's and the CLI's default: the file name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// The file the trajectory was read from (a form's part, the CLI's path).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file_name: Option<String>,
    pub duration_s: f64,
    pub verdict: String,
    /// What the verdict covers: `certified` (every instant) or `samples` (absent for the
    /// records written before it was kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<String>,
    pub summary: String,
    pub violation_count: i64,
    /// The job that ran it, for a check job.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub job_id: Option<String>,
}

/// What a record was checked from, for a screening that names it.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// Its label, or else its file name.
    pub name: Option<String>,
    /// The stored request of the job that made it (a job's or a screening's file); None for
    /// a synchronous check's record.
    pub request: Option<String>,
}

/// A whole record: the row, the options (JSON) and the full report (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Record {
    #[serde(flatten)]
    pub summary: RecordSummary,
    #[schema(value_type = Object)]
    pub options: serde_json::Value,
    #[schema(value_type = Object)]
    pub report: serde_json::Value,
}

/// `GET /v1/checks` filters (all optional) and paging.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
pub struct RecordFilter {
    /// Platform name.
    pub platform: Option<String>,
    /// pass or fail.
    pub verdict: Option<String>,
    /// From this time on (RFC 3339, or a date).
    pub since: Option<String>,
    /// Before this time (RFC 3339, or a date).
    pub until: Option<String>,
    pub trajectory_sha256: Option<String>,
    /// The check's label, exactly.
    pub label: Option<String>,
    /// Most records in one page (1 to 500; default 50), newest first.
    pub limit: Option<i64>,
    /// The `next` of the previous page.
    pub cursor: Option<String>,
}

const SUMMARY_COLUMNS: &str = "id, created_at, requester, platform, platform_revision, \
    platform_sha256, payload, payload_revision, payload_sha256, trajectory_sha256, label, \
    file_name, duration_s, verdict, coverage, summary, violation_count, job_id";

fn summary_of(r: &sqlx::any::AnyRow) -> std::result::Result<RecordSummary, sqlx::Error> {
    Ok(RecordSummary {
        id: r.try_get("id")?,
        created_at: r.try_get("created_at")?,
        requester: r.try_get("requester")?,
        platform: r.try_get("platform")?,
        platform_revision: r.try_get("platform_revision")?,
        platform_sha256: r.try_get("platform_sha256")?,
        payload: r.try_get("payload")?,
        payload_revision: r.try_get("payload_revision")?,
        payload_sha256: r.try_get("payload_sha256")?,
        trajectory_sha256: r.try_get("trajectory_sha256")?,
        label: r.try_get("label")?,
        file_name: r.try_get("file_name")?,
        duration_s: r.try_get("duration_s")?,
        verdict: r.try_get("verdict")?,
        coverage: r.try_get("coverage")?,
        summary: r.try_get("summary")?,
        violation_count: r.try_get("violation_count")?,
        job_id: r.try_get("job_id")?,
    })
}

/// A record as it is written: its options and report as JSON text.
#[derive(Debug, Clone)]
pub(crate) struct RecordRow {
    pub summary: RecordSummary,
    options: String,
    report: String,
}

impl RecordRow {
    pub(crate) fn of(record: &Record) -> RecordRow {
        RecordRow {
            summary: record.summary.clone(),
            options: record.options.to_string(),
            report: record.report.to_string(),
        }
    }

    /// About how many bytes the row takes.
    pub(crate) fn bytes(&self) -> usize {
        self.report.len() + self.options.len() + 512
    }
}

/// Insert `row` in the transaction of `c` (alone, or with its job's completion).
pub(crate) async fn insert(
    c: &mut sqlx::AnyConnection,
    row: &RecordRow,
) -> std::result::Result<(), sqlx::Error> {
    let s = &row.summary;
    sqlx::query(
        "INSERT INTO records (id, created_at, requester, platform, platform_revision, \
         platform_sha256, payload, payload_revision, payload_sha256, trajectory_sha256, \
         duration_s, options, verdict, summary, violation_count, report, job_id, label, \
         file_name, coverage) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, \
         $14, $15, $16, $17, $18, $19, $20)",
    )
    .bind(&s.id)
    .bind(&s.created_at)
    .bind(&s.requester)
    .bind(&s.platform)
    .bind(s.platform_revision)
    .bind(&s.platform_sha256)
    .bind(&s.payload)
    .bind(s.payload_revision)
    .bind(&s.payload_sha256)
    .bind(&s.trajectory_sha256)
    .bind(s.duration_s)
    .bind(&row.options)
    .bind(&s.verdict)
    .bind(&s.summary)
    .bind(s.violation_count)
    .bind(&row.report)
    .bind(&s.job_id)
    .bind(&s.label)
    .bind(&s.file_name)
    .bind(&s.coverage)
    .execute(&mut *c)
    .await?;
    Ok(())
}

impl Store {
    /// Write one record (its id and time are set here when empty).
    pub async fn record(&self, mut record: Record) -> Result<RecordSummary> {
        if record.summary.id.is_empty() {
            record.summary.id = uuid::Uuid::new_v4().to_string();
        }
        if record.summary.created_at.is_empty() {
            record.summary.created_at = now();
        }
        let row = RecordRow::of(&record);
        self.write(row.bytes(), async |c| insert(c, &row).await)
            .await?;
        Ok(row.summary)
    }

    /// One record.
    pub async fn get_record(&self, id: &str) -> Result<Option<Record>> {
        let row = sqlx::query(&format!(
            "SELECT {SUMMARY_COLUMNS}, options, report FROM records WHERE id = $1"
        ))
        .bind(id)
        .fetch_optional(self.pool())
        .await
        .map_err(storage)?;
        let Some(row) = row else { return Ok(None) };
        let text = |c: &str| -> Result<serde_json::Value> {
            let t: String = row.try_get(c).map_err(storage)?;
            serde_json::from_str(&t).map_err(storage)
        };
        Ok(Some(Record {
            summary: summary_of(&row).map_err(storage)?,
            options: text("options")?,
            report: text("report")?,
        }))
    }

    /// What record `id` was checked from: its label (else its file name) and its job's
    /// stored request (None for a synchronous check's record, which keeps no request).
    /// None when there is no such record. Read as the screening it goes into would be
    /// written (`read_for_write`): a fault fails at once and says nothing was stored.
    pub async fn recorded_request(&self, id: &str) -> Result<Option<Recorded>> {
        let of = |r: &sqlx::any::AnyRow| -> sqlx::Result<Recorded> {
            let label: Option<String> = r.try_get("label")?;
            let file_name: Option<String> = r.try_get("file_name")?;
            let request: Option<String> = r.try_get("request")?;
            Ok(Recorded {
                name: label.or(file_name),
                request: request.filter(|q| !q.is_empty()),
            })
        };
        self.read_for_write(async |c| {
            let row = sqlx::query(
                "SELECT r.label, r.file_name, j.request FROM records r LEFT JOIN jobs j \
                 ON j.id = r.job_id WHERE r.id = $1",
            )
            .bind(id)
            .fetch_optional(&mut *c)
            .await?;
            row.as_ref().map(of).transpose()
        })
        .await
    }

    /// A page of records, newest first, and the cursor of the next page.
    pub async fn records(&self, f: &RecordFilter) -> Result<(Vec<RecordSummary>, Option<String>)> {
        let limit = f.limit.unwrap_or(50);
        if !(1..=500).contains(&limit) {
            return Err(Error::invalid(
                "limit",
                format!("must be 1 to 500, got {limit}"),
            ));
        }
        let (sql, binds) = filter_sql(f)?;
        let sql = format!(
            "SELECT {SUMMARY_COLUMNS} FROM records{sql} ORDER BY created_at DESC, id DESC LIMIT {}",
            limit + 1
        );
        let mut q = sqlx::query(&sql);
        for b in &binds {
            q = q.bind(b);
        }
        let rows = q.fetch_all(self.pool()).await.map_err(storage)?;
        let mut page = rows
            .iter()
            .map(summary_of)
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(storage)?;
        let next = (page.len() as i64 > limit).then(|| {
            page.truncate(limit as usize);
            let last = page.last().expect("a full page");
            format!("{}|{}", last.created_at, last.id)
        });
        Ok((page, next))
    }
}

/// The WHERE clause of a filter and its values, in placeholder order.
fn filter_sql(f: &RecordFilter) -> Result<(String, Vec<String>)> {
    let mut clauses = Vec::new();
    let mut binds: Vec<String> = Vec::new();
    let mut add = |clause: &str, value: String, binds: &mut Vec<String>| {
        binds.push(value);
        clauses.push(clause.replace('?', &format!("${}", binds.len())));
    };
    if let Some(p) = &f.platform {
        add("platform = ?", p.clone(), &mut binds);
    }
    if let Some(v) = &f.verdict {
        if v != "pass" && v != "fail" {
            return Err(Error::invalid(
                "verdict",
                format!("pass or fail, got '{v}'"),
            ));
        }
        add("verdict = ?", v.clone(), &mut binds);
    }
    if let Some(s) = &f.since {
        add("created_at >= ?", time_param("since", s)?, &mut binds);
    }
    if let Some(u) = &f.until {
        add("created_at < ?", time_param("until", u)?, &mut binds);
    }
    if let Some(h) = &f.trajectory_sha256 {
        add("trajectory_sha256 = ?", h.to_ascii_lowercase(), &mut binds);
    }
    if let Some(l) = &f.label {
        add("label = ?", l.clone(), &mut binds);
    }
    if let Some(c) = &f.cursor {
        let (t, id) = c
            .split_once('|')
            .ok_or_else(|| Error::invalid("cursor", "not a cursor this service gave"))?;
        binds.push(t.to_string());
        let n = binds.len();
        binds.push(id.to_string());
        clauses.push(format!(
            "(created_at < ${n} OR (created_at = ${n} AND id < ${}))",
            n + 1
        ));
    }
    let sql = if clauses.is_empty() {
        String::new()
    } else {
        format!(" WHERE {}", clauses.join(" AND "))
    };
    Ok((sql, binds))
}
