//! Check jobs: accepted durably, claimed by one replica at a time (a conditional update:
//! the same on SQLite and PostgreSQL), kept alive by a heartbeat, finished in the same
//! transaction as their record.

use serde::{Deserialize, Serialize};
use sqlx::Row;
use utoipa::ToSchema;

use super::records::{Record, RecordRow, insert};
use super::{Store, now, storage};
use crate::ground::error::Result;

/// Where a job is.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema, strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum JobState {
    Queued,
    Running,
    Done,
    Failed,
    Cancelled,
}

impl JobState {
    pub const ALL: [JobState; 5] = [
        JobState::Queued,
        JobState::Running,
        JobState::Done,
        JobState::Failed,
        JobState::Cancelled,
    ];

    pub(super) fn parse(s: &str) -> JobState {
        match s {
            "queued" => JobState::Queued,
            "running" => JobState::Running,
            "done" => JobState::Done,
            "cancelled" => JobState::Cancelled,
            _ => JobState::Failed,
        }
    }

    /// It will not change any more.
    pub fn is_final(self) -> bool {
        matches!(
            self,
            JobState::Done | JobState::Failed | JobState::Cancelled
        )
    }
}

/// A job as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub id: String,
    pub created_at: String,
    pub requester: Option<String>,
    pub state: JobState,
    /// The check request (JSON text).
    pub request: String,
    pub record: bool,
    /// The replica that runs it (or ran it last).
    pub claimed_by: Option<String>,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub done_units: i64,
    pub total_units: i64,
    /// The fraction done as shown so far (0 to 1, never lower than before).
    pub progress: f64,
    pub attempts: i64,
    /// The report (JSON text) when done.
    pub result: Option<String>,
    /// The problem (JSON text) when failed.
    pub problem: Option<String>,
    /// The screening it is a file of, and that file's name there.
    pub screening_id: Option<String>,
    pub name: Option<String>,
}

/// What a done job leaves.
#[derive(Debug, Clone, Default)]
pub struct Finished {
    /// The report (JSON text).
    pub report: String,
    /// Its record, written in the same transaction.
    pub record: Option<Record>,
    /// What the report rests on besides the request (`requests::basis`): a rerun of its
    /// screening on the same basis takes this result.
    pub basis: Option<String>,
}

/// A job to accept.
#[derive(Debug, Clone)]
pub struct NewJob {
    pub request: String,
    pub record: bool,
    pub requester: Option<String>,
}

const COLUMNS: &str = "id, created_at, requester, state, request, record, claimed_by, \
    started_at, finished_at, done_units, total_units, attempts, result, problem, \
    screening_id, name, progress";

fn job_of(r: &sqlx::any::AnyRow) -> std::result::Result<Job, sqlx::Error> {
    let state: String = r.try_get("state")?;
    let record: i64 = r.try_get("record")?;
    Ok(Job {
        id: r.try_get("id")?,
        created_at: r.try_get("created_at")?,
        requester: r.try_get("requester")?,
        state: JobState::parse(&state),
        request: r.try_get("request")?,
        record: record != 0,
        claimed_by: r.try_get("claimed_by")?,
        started_at: r.try_get("started_at")?,
        finished_at: r.try_get("finished_at")?,
        done_units: r.try_get("done_units")?,
        total_units: r.try_get("total_units")?,
        attempts: r.try_get("attempts")?,
        result: r.try_get("result")?,
        problem: r.try_get("problem")?,
        screening_id: r.try_get("screening_id")?,
        name: r.try_get("name")?,
        progress: r.try_get::<Option<f64>, _>("progress")?.unwrap_or(0.0),
    })
}

impl Store {
    /// Accept a job unless `max_open` are already queued or running (None then). The count
    /// and the insert are one transaction serialised with every other submission
    /// (`room_for_jobs`), so that submissions at once never pass the limit together.
    pub async fn enqueue(&self, job: NewJob, max_open: usize) -> Result<Option<Job>> {
        let id = uuid::Uuid::new_v4().to_string();
        let postgres = self.backend == "PostgreSQL";
        let inserted = self
            .write(job.request.len(), async |c| {
                if !room_for_jobs(c, postgres, 1, max_open).await? {
                    return Ok(false);
                }
                sqlx::query(
                    "INSERT INTO jobs (id, created_at, requester, state, request, record, \
                     done_units, total_units, attempts) VALUES ($1, $2, $3, 'queued', $4, $5, \
                     0, 0, 0)",
                )
                .bind(&id)
                .bind(now())
                .bind(&job.requester)
                .bind(&job.request)
                .bind(i64::from(job.record))
                .execute(&mut *c)
                .await?;
                Ok(true)
            })
            .await?;
        if !inserted {
            return Ok(None);
        }
        self.job(&id).await
    }

    pub async fn job(&self, id: &str) -> Result<Option<Job>> {
        self.job_with(id, COLUMNS).await
    }

    /// One job without its request (left empty): what its state, progress and answer need,
    /// without reading a file job's whole file at every poll.
    pub async fn job_state(&self, id: &str) -> Result<Option<Job>> {
        self.job_with(id, &COLUMNS.replace("request,", "'' AS request,"))
            .await
    }

    async fn job_with(&self, id: &str, columns: &str) -> Result<Option<Job>> {
        let row = sqlx::query(&format!("SELECT {columns} FROM jobs WHERE id = $1"))
            .bind(id)
            .fetch_optional(self.pool())
            .await
            .map_err(storage)?;
        row.as_ref().map(job_of).transpose().map_err(storage)
    }

    /// Claim the oldest queued job for `replica` (None when there is none), in one
    /// statement. On PostgreSQL the candidate row is locked with `FOR UPDATE SKIP LOCKED`, so
    /// replicas claiming at once take different jobs without waiting on each other; SQLite
    /// has one writer at a time, so the same statement without the lock clause is atomic.
    /// The claim is a lease: `heartbeat_at` renewed while it runs (`heartbeat`), taken back
    /// by `recover` when it stops.
    pub async fn claim(&self, replica: &str) -> Result<Option<Job>> {
        let lock = if self.backend == "PostgreSQL" {
            " FOR UPDATE SKIP LOCKED"
        } else {
            ""
        };
        let sql = format!(
            "UPDATE jobs SET state = 'running', claimed_by = $1, heartbeat_at = $2, \
             started_at = $2, attempts = attempts + 1 WHERE state = 'queued' AND id = \
             (SELECT id FROM jobs WHERE state = 'queued' ORDER BY created_at, \
             COALESCE(position, 0), id LIMIT 1{lock}) \
             RETURNING id"
        );
        let id: Option<String> = self
            .write(0, async |c| {
                sqlx::query_scalar(&sql)
                    .bind(replica)
                    .bind(now())
                    .fetch_optional(&mut *c)
                    .await
            })
            .await?;
        match id {
            Some(id) => self.job(&id).await,
            None => Ok(None),
        }
    }

    /// Progress of a running job; false when it is no longer ours to run (cancelled). The
    /// fraction shown (`progress`) only rises, and stays below 1 until the job is done.
    pub async fn heartbeat(&self, id: &str, replica: &str, done: u64, total: u64) -> Result<bool> {
        let fraction = if total > 0 {
            (done as f64 / total as f64).clamp(0.0, 0.99)
        } else {
            0.0
        };
        let n = self
            .write(0, async |c| {
                sqlx::query(
                    "UPDATE jobs SET heartbeat_at = $1, done_units = $2, total_units = $3, \
                     progress = CASE WHEN COALESCE(progress, 0) < $6 THEN $6 ELSE progress END \
                     WHERE id = $4 AND claimed_by = $5 AND state = 'running'",
                )
                .bind(now())
                .bind(done as i64)
                .bind(total as i64)
                .bind(id)
                .bind(replica)
                .bind(fraction)
                .execute(&mut *c)
                .await
                .map(|r| r.rows_affected())
            })
            .await?;
        Ok(n == 1)
    }

    /// Finish a running job as done (with its report and, when asked, its record: both in
    /// one transaction) or failed (with its problem), with its screening row (`screening_row`, for a
    /// file of a screening). False when it was cancelled meanwhile.
    pub async fn finish(
        &self,
        id: &str,
        replica: &str,
        outcome: std::result::Result<Finished, String>,
        screening_row: Option<String>,
    ) -> Result<bool> {
        let (state, result, problem, record, basis) = match outcome {
            Ok(f) => ("done", Some(f.report), None, f.record, f.basis),
            Err(problem) => ("failed", None, Some(problem), None, None),
        };
        let row = record.as_ref().map(RecordRow::of);
        let bytes = result.as_ref().map_or(0, String::len)
            + problem.as_ref().map_or(0, String::len)
            + row.as_ref().map_or(0, RecordRow::bytes);
        self.write(bytes, async |c| {
            let n = sqlx::query(
                "UPDATE jobs SET state = $1, result = $2, problem = $3, finished_at = $4, \
                 done_units = total_units, progress = 1, outcome = $7, basis = $8 WHERE id = $5 \
                 AND claimed_by = $6 AND state = 'running'",
            )
            .bind(state)
            .bind(&result)
            .bind(&problem)
            .bind(now())
            .bind(id)
            .bind(replica)
            .bind(&screening_row)
            .bind(&basis)
            .execute(&mut *c)
            .await?
            .rows_affected();
            // Not ours any more (cancelled, or taken back): nothing written, no record.
            if n != 1 {
                return Ok(false);
            }
            if let Some(r) = &row {
                insert(c, r).await?;
            }
            Ok(true)
        })
        .await
    }

    /// Cancel a queued or running job; its state after (None: no such job).
    pub async fn cancel(&self, id: &str) -> Result<Option<JobState>> {
        self.write(0, async |c| {
            sqlx::query(
                "UPDATE jobs SET state = 'cancelled', finished_at = $1 WHERE id = $2 AND \
                 (state = 'queued' OR state = 'running')",
            )
            .bind(now())
            .bind(id)
            .execute(&mut *c)
            .await
        })
        .await?;
        Ok(self.job(id).await?.map(|j| j.state))
    }

    /// Running jobs whose heartbeat stopped before `stale_before` (their replica died): back
    /// to the queue to be run again, or failed after `max_attempts`. How many of each.
    pub async fn recover(&self, stale_before: &str, max_attempts: i64) -> Result<(u64, u64)> {
        self.write(0, async |c| {
            let failed = sqlx::query(
                "UPDATE jobs SET state = 'failed', finished_at = $1, problem = $2 WHERE \
                 state = 'running' AND heartbeat_at < $3 AND attempts >= $4",
            )
            .bind(now())
            .bind(STOPPED_TOO_OFTEN)
            .bind(stale_before)
            .bind(max_attempts)
            .execute(&mut *c)
            .await?
            .rows_affected();
            let requeued = sqlx::query(
                "UPDATE jobs SET state = 'queued', claimed_by = NULL WHERE state = 'running' \
                 AND heartbeat_at < $1",
            )
            .bind(stale_before)
            .execute(&mut *c)
            .await?
            .rows_affected();
            Ok((requeued, failed))
        })
        .await
    }
}

impl Store {
    /// How many jobs are in each state (every state, zero included), all replicas together.
    pub async fn job_counts(&self) -> Result<Vec<(JobState, i64)>> {
        let rows: Vec<(String, i64)> =
            sqlx::query_as("SELECT state, COUNT(*) FROM jobs GROUP BY state")
                .fetch_all(self.pool())
                .await
                .map_err(storage)?;
        Ok(JobState::ALL
            .iter()
            .map(|&s| {
                let name: &str = s.into();
                let n = rows.iter().find(|(r, _)| r == name).map_or(0, |r| r.1);
                (s, n)
            })
            .collect())
    }

    /// Give the running jobs of `replica` back to the queue (it is shutting down).
    pub async fn release(&self, replica: &str) -> Result<u64> {
        self.write(0, async |c| {
            sqlx::query(
                "UPDATE jobs SET state = 'queued', claimed_by = NULL WHERE state = 'running' \
                 AND claimed_by = $1",
            )
            .bind(replica)
            .execute(&mut *c)
            .await
            .map(|r| r.rows_affected())
        })
        .await
    }
}

/// The advisory lock key that serialises job submissions on PostgreSQL ("hexg").
const ENQUEUE_LOCK: i64 = 0x6865_7867;

/// Whether `adding` more open jobs stay within `max_open` (counting a screening's jobs as
/// one submission: `adding` is 1 for it too), in transaction `c` and serialised with every
/// other submission: on SQLite by the write lock that `BEGIN IMMEDIATE` took, on PostgreSQL
/// by a transaction-scoped advisory lock taken here.
pub(super) async fn room_for_jobs(
    c: &mut sqlx::AnyConnection,
    postgres: bool,
    adding: i64,
    max_open: usize,
) -> sqlx::Result<bool> {
    if postgres {
        sqlx::query("SELECT pg_advisory_xact_lock($1)")
            .bind(ENQUEUE_LOCK)
            .execute(&mut *c)
            .await?;
    }
    let open: i64 =
        sqlx::query_scalar("SELECT COUNT(*) FROM jobs WHERE state = 'queued' OR state = 'running'")
            .fetch_one(&mut *c)
            .await?;
    Ok(open + adding <= i64::try_from(max_open).unwrap_or(i64::MAX))
}

/// The problem of a job whose replica stopped under it every time it ran.
const STOPPED_TOO_OFTEN: &str = r#"{"type":"https://hexguard.dev/problems/job-lost","title":"Job lost","status":500,"detail":"the service stopped while running this job on each of its attempts","errors":[]}"#;
