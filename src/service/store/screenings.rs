//! Screenings: many files checked as one request, one check job per file on the one job
//! queue (so every replica takes its share), accepted in one transaction with all their
//! jobs, and read back as per-file states and summary rows.

use sqlx::Row;

use super::jobs::{ENQUEUE_LOCK, JobState};
use super::{Store, now, storage};
use crate::ground::error::Result;

/// A file of a screening to accept: its job's request, or why it cannot be checked (then
/// its job is failed from the start, so the file still has its row).
#[derive(Debug, Clone)]
pub struct NewScreeningFile {
    /// The file's name in the screening (its part's file name).
    pub name: String,
    /// The check request (JSON text, as a job stores it), or the problem (JSON) and the
    /// summary row (JSON) of a file that was refused.
    pub request: std::result::Result<String, (String, String)>,
    pub record: bool,
}

/// A screening as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Screening {
    pub id: String,
    pub created_at: String,
    pub requester: Option<String>,
    pub files: i64,
}

/// One file of a screening: its job's state and, once final, its summary row.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreeningFile {
    pub job_id: String,
    pub name: String,
    pub position: i64,
    pub state: JobState,
    pub claimed_by: Option<String>,
    /// Its job's fraction done as shown (never going back).
    pub progress: f64,
    /// `service::screening::Outcome` as JSON, written when the job finished.
    pub outcome: Option<String>,
}

impl Store {
    /// Accept a screening and a job per file, in one transaction, unless `max_open` jobs
    /// are queued or running already (None then: the same rule as one job, serialised the
    /// same way).
    pub async fn enqueue_screening(
        &self,
        requester: Option<String>,
        files: Vec<NewScreeningFile>,
        max_open: usize,
    ) -> Result<Option<Screening>> {
        let id = uuid::Uuid::new_v4().to_string();
        let created_at = now();
        let postgres = self.backend == "PostgreSQL";
        let bytes = files
            .iter()
            .map(|f| match &f.request {
                Ok(r) => r.len(),
                Err((p, o)) => p.len() + o.len(),
            })
            .sum();
        let count = files.len() as i64;
        let accepted = self
            .write(bytes, async |c| {
                if postgres {
                    sqlx::query("SELECT pg_advisory_xact_lock($1)")
                        .bind(ENQUEUE_LOCK)
                        .execute(&mut *c)
                        .await?;
                }
                let open: i64 = sqlx::query_scalar(
                    "SELECT COUNT(*) FROM jobs WHERE state = 'queued' OR state = 'running'",
                )
                .fetch_one(&mut *c)
                .await?;
                if open >= i64::try_from(max_open).unwrap_or(i64::MAX) {
                    return Ok(false);
                }
                sqlx::query(
                    "INSERT INTO screenings (id, created_at, requester, files) \
                     VALUES ($1, $2, $3, $4)",
                )
                .bind(&id)
                .bind(&created_at)
                .bind(&requester)
                .bind(count)
                .execute(&mut *c)
                .await?;
                for (i, f) in files.iter().enumerate() {
                    insert_file(c, &id, &created_at, &requester, i as i64, f).await?;
                }
                Ok(true)
            })
            .await?;
        Ok(accepted.then_some(Screening {
            id,
            created_at,
            requester,
            files: count,
        }))
    }

    pub async fn screening(&self, id: &str) -> Result<Option<Screening>> {
        let row =
            sqlx::query("SELECT id, created_at, requester, files FROM screenings WHERE id = $1")
                .bind(id)
                .fetch_optional(self.pool())
                .await
                .map_err(storage)?;
        let of = |r: &sqlx::any::AnyRow| -> sqlx::Result<Screening> {
            Ok(Screening {
                id: r.try_get("id")?,
                created_at: r.try_get("created_at")?,
                requester: r.try_get("requester")?,
                files: r.try_get("files")?,
            })
        };
        row.as_ref().map(of).transpose().map_err(storage)
    }

    /// Every file of screening `id` in the order it was sent, without requests or reports.
    pub async fn screening_files(&self, id: &str) -> Result<Vec<ScreeningFile>> {
        let rows = sqlx::query(
            "SELECT id, name, position, state, claimed_by, progress, outcome FROM jobs \
             WHERE screening_id = $1 ORDER BY position",
        )
        .bind(id)
        .fetch_all(self.pool())
        .await
        .map_err(storage)?;
        let of = |r: &sqlx::any::AnyRow| -> sqlx::Result<ScreeningFile> {
            let state: String = r.try_get("state")?;
            Ok(ScreeningFile {
                job_id: r.try_get("id")?,
                name: r.try_get("name")?,
                position: r.try_get("position")?,
                state: JobState::parse(&state),
                claimed_by: r.try_get("claimed_by")?,
                progress: r.try_get::<Option<f64>, _>("progress")?.unwrap_or(0.0),
                outcome: r.try_get("outcome")?,
            })
        };
        rows.iter()
            .map(of)
            .collect::<sqlx::Result<_>>()
            .map_err(storage)
    }

    /// Cancel every queued or running job of screening `id`; how many were.
    pub async fn cancel_screening(&self, id: &str) -> Result<u64> {
        self.write(0, async |c| {
            sqlx::query(
                "UPDATE jobs SET state = 'cancelled', finished_at = $1 WHERE screening_id = $2 \
                 AND (state = 'queued' OR state = 'running')",
            )
            .bind(now())
            .bind(id)
            .execute(&mut *c)
            .await
            .map(|r| r.rows_affected())
        })
        .await
    }
}

/// One file's job: queued with its request, or failed with its problem and row.
async fn insert_file(
    c: &mut sqlx::AnyConnection,
    screening: &str,
    created_at: &str,
    requester: &Option<String>,
    position: i64,
    f: &NewScreeningFile,
) -> sqlx::Result<()> {
    let (state, request, problem, outcome, finished) = match &f.request {
        Ok(r) => ("queued", r.as_str(), None, None, None),
        Err((p, o)) => ("failed", "", Some(p), Some(o), Some(created_at)),
    };
    sqlx::query(
        "INSERT INTO jobs (id, created_at, requester, state, request, record, done_units, \
         total_units, attempts, problem, finished_at, screening_id, name, position, outcome) \
         VALUES ($1, $2, $3, $4, $5, $6, 0, 0, 0, $7, $8, $9, $10, $11, $12)",
    )
    .bind(uuid::Uuid::new_v4().to_string())
    .bind(created_at)
    .bind(requester)
    .bind(state)
    .bind(request)
    .bind(i64::from(f.record))
    .bind(problem)
    .bind(finished)
    .bind(screening)
    .bind(&f.name)
    .bind(position)
    .bind(outcome)
    .execute(&mut *c)
    .await
    .map(drop)
}
