//! Screenings: many files checked as one request, one check job per file on the one job
//! queue (so every replica takes its share), accepted in one transaction with all their
//! jobs, and read back as per-file states and summary rows.

use sqlx::{AnyConnection, Row};

use super::jobs::{JobState, room_for_jobs};
use super::{Store, now, storage};
use crate::ground::error::Result;

/// A file of a screening to accept.
#[derive(Debug, Clone)]
pub struct NewScreeningFile {
    /// The file's name in the screening (its part's file name).
    pub name: String,
    pub work: FileWork,
    pub record: bool,
}

/// What a screening's file needs: a check, nothing (a refusal), or a result already there.
#[derive(Debug, Clone, PartialEq)]
pub enum FileWork {
    /// A check job of this request (JSON text, as a job stores it).
    Check(String),
    /// Refused: its job is failed from the start with this problem and summary row (both
    /// JSON), so the file still has its row; with its request when it could be read (a
    /// rerun tries it again: the platform it names may be registered by then).
    Refused {
        request: String,
        problem: String,
        row: String,
    },
    /// A rerun's file whose request and basis are those of the done job `from`: its job is
    /// done from the start with that job's report and row (a check again if `from` is not
    /// done any more).
    Reused { from: String, request: String },
}

impl FileWork {
    fn bytes(&self) -> usize {
        match self {
            FileWork::Check(r) | FileWork::Reused { request: r, .. } => r.len(),
            FileWork::Refused {
                request,
                problem,
                row,
            } => request.len() + problem.len() + row.len(),
        }
    }
}

/// A screening as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Screening {
    pub id: String,
    pub created_at: String,
    pub requester: Option<String>,
    pub files: i64,
    /// The screening this one re-runs.
    pub rerun_of: Option<String>,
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
    /// The job whose result it took (a rerun's file on an unchanged basis).
    pub reused_from: Option<String>,
}

/// A screening's file as a rerun reads it: its job's request and how that job ended.
#[derive(Debug, Clone, PartialEq)]
pub struct RerunSource {
    pub job_id: String,
    pub name: String,
    pub state: JobState,
    /// The stored request; empty for a file refused unread when it was sent.
    pub request: String,
    pub record: bool,
    /// What its report rests on (`requests::basis`), once done.
    pub basis: Option<String>,
    pub problem: Option<String>,
    pub outcome: Option<String>,
}

impl Store {
    /// Accept a screening (a rerun of `rerun_of` when given) and a job per file, in one
    /// transaction, unless `max_open` jobs are queued or running already (None then: the
    /// same rule as one job, serialised the same way).
    pub async fn enqueue_screening(
        &self,
        requester: Option<String>,
        files: Vec<NewScreeningFile>,
        max_open: usize,
        rerun_of: Option<String>,
    ) -> Result<Option<Screening>> {
        let sc = Screening {
            id: uuid::Uuid::new_v4().to_string(),
            created_at: now(),
            requester,
            files: files.len() as i64,
            rerun_of,
        };
        let postgres = self.backend == "PostgreSQL";
        let bytes = files.iter().map(|f| f.work.bytes()).sum();
        let accepted = self
            .write(bytes, async |c| {
                if !room_for_jobs(c, postgres, 1, max_open).await? {
                    return Ok(false);
                }
                sqlx::query(
                    "INSERT INTO screenings (id, created_at, requester, files, rerun_of) \
                     VALUES ($1, $2, $3, $4, $5)",
                )
                .bind(&sc.id)
                .bind(&sc.created_at)
                .bind(&sc.requester)
                .bind(sc.files)
                .bind(&sc.rerun_of)
                .execute(&mut *c)
                .await?;
                for (i, f) in files.iter().enumerate() {
                    insert_file(c, &sc, i as i64, f).await?;
                }
                Ok(true)
            })
            .await?;
        Ok(accepted.then_some(sc))
    }

    pub async fn screening(&self, id: &str) -> Result<Option<Screening>> {
        let mut c = self.pool().acquire().await.map_err(storage)?;
        screening_row(&mut c, id).await.map_err(storage)
    }

    /// Every file of screening `id` in the order it was sent, without requests or reports.
    pub async fn screening_files(&self, id: &str) -> Result<Vec<ScreeningFile>> {
        let rows = sqlx::query(
            "SELECT id, name, position, state, claimed_by, progress, outcome, reused_from \
             FROM jobs WHERE screening_id = $1 ORDER BY position",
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
                reused_from: r.try_get("reused_from")?,
            })
        };
        rows.iter()
            .map(of)
            .collect::<sqlx::Result<_>>()
            .map_err(storage)
    }

    /// Screening `id` and every one of its files in the order sent, with its request and
    /// how its job ended: what a rerun starts from. Read as the write it leads to would
    /// fail (at once while the server is known unreachable, "nothing was stored").
    pub async fn rerun_basis(&self, id: &str) -> Result<Option<(Screening, Vec<RerunSource>)>> {
        self.read_for_write(async |c| {
            let Some(sc) = screening_row(c, id).await? else {
                return Ok(None);
            };
            let sources = rerun_sources(c, &sc.id).await?;
            Ok(Some((sc, sources)))
        })
        .await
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

/// Screening `id`'s own row.
async fn screening_row(c: &mut AnyConnection, id: &str) -> sqlx::Result<Option<Screening>> {
    let row = sqlx::query(
        "SELECT id, created_at, requester, files, rerun_of FROM screenings WHERE id = $1",
    )
    .bind(id)
    .fetch_optional(&mut *c)
    .await?;
    let of = |r: &sqlx::any::AnyRow| -> sqlx::Result<Screening> {
        Ok(Screening {
            id: r.try_get("id")?,
            created_at: r.try_get("created_at")?,
            requester: r.try_get("requester")?,
            files: r.try_get("files")?,
            rerun_of: r.try_get("rerun_of")?,
        })
    };
    row.as_ref().map(of).transpose()
}

/// Every file of screening `id` in the order sent, with its request and how its job ended.
async fn rerun_sources(c: &mut AnyConnection, id: &str) -> sqlx::Result<Vec<RerunSource>> {
    let rows = sqlx::query(
        "SELECT id, name, state, request, record, basis, problem, outcome FROM jobs \
         WHERE screening_id = $1 ORDER BY position",
    )
    .bind(id)
    .fetch_all(&mut *c)
    .await?;
    let of = |r: &sqlx::any::AnyRow| -> sqlx::Result<RerunSource> {
        let state: String = r.try_get("state")?;
        Ok(RerunSource {
            job_id: r.try_get("id")?,
            name: r.try_get("name")?,
            state: JobState::parse(&state),
            request: r.try_get("request")?,
            record: r.try_get::<i64, _>("record")? != 0,
            basis: r.try_get("basis")?,
            problem: r.try_get("problem")?,
            outcome: r.try_get("outcome")?,
        })
    };
    rows.iter().map(of).collect()
}

/// One file's job: queued with its request, failed with its problem and row, or done with
/// the result of the job it reuses (queued when that one is not done).
async fn insert_file(
    c: &mut sqlx::AnyConnection,
    sc: &Screening,
    position: i64,
    f: &NewScreeningFile,
) -> sqlx::Result<()> {
    let id = uuid::Uuid::new_v4().to_string();
    if let FileWork::Reused { from, request } = &f.work {
        let copied = sqlx::query(
            "INSERT INTO jobs (id, created_at, requester, state, request, record, claimed_by, \
             started_at, finished_at, done_units, total_units, attempts, result, \
             screening_id, name, position, outcome, progress, basis, reused_from) \
             SELECT $1, $2, $3, 'done', $4, 0, claimed_by, started_at, finished_at, \
             done_units, total_units, attempts, result, $5, $6, $7, outcome, 1, basis, id \
             FROM jobs WHERE id = $8 AND state = 'done'",
        )
        .bind(&id)
        .bind(&sc.created_at)
        .bind(&sc.requester)
        .bind(request)
        .bind(&sc.id)
        .bind(&f.name)
        .bind(position)
        .bind(from)
        .execute(&mut *c)
        .await?
        .rows_affected();
        if copied == 1 {
            return Ok(());
        }
    }
    let (state, request, problem, outcome, finished) = match &f.work {
        FileWork::Check(r) | FileWork::Reused { request: r, .. } => {
            ("queued", r.as_str(), None, None, None)
        }
        FileWork::Refused {
            request,
            problem,
            row,
        } => (
            "failed",
            request.as_str(),
            Some(problem),
            Some(row),
            Some(&sc.created_at),
        ),
    };
    sqlx::query(
        "INSERT INTO jobs (id, created_at, requester, state, request, record, done_units, \
         total_units, attempts, problem, finished_at, screening_id, name, position, outcome) \
         VALUES ($1, $2, $3, $4, $5, $6, 0, 0, 0, $7, $8, $9, $10, $11, $12)",
    )
    .bind(id)
    .bind(&sc.created_at)
    .bind(&sc.requester)
    .bind(state)
    .bind(request)
    .bind(i64::from(f.record))
    .bind(problem)
    .bind(finished)
    .bind(&sc.id)
    .bind(&f.name)
    .bind(position)
    .bind(outcome)
    .execute(&mut *c)
    .await
    .map(drop)
}
