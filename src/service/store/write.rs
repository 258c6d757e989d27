//! The one write path of the store, and what it knows of the storage's health.
//!
//! Every write runs in `Store::write`: one transaction (`BEGIN IMMEDIATE` on SQLite, so
//! the write lock is taken before anything is read) on a connection of its own, and its
//! `Ok` means the commit returned. Any error rolls the transaction back and closes that
//! connection instead of returning it to the pool: a connection whose transaction SQLite
//! rolled back by itself (SQLITE_FULL may) would otherwise go on inside a stale nested
//! transaction that never commits, acknowledging writes that are lost.
//!
//! A SQLite file is also checked to be still at its path (device and inode) before and
//! after each write: writes into a file whose folder was removed succeed and vanish with
//! the process. The last failure is kept for `/readyz`, which probes with a write of the
//! failed write's size until one succeeds; while the server cannot be reached at all,
//! writes fail at once for a second after each failure instead of each waiting out the
//! pool's timeout.

use std::os::unix::fs::MetadataExt;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde::Serialize;
use sqlx::{AnyConnection, Connection};
use utoipa::ToSchema;

use super::Store;
use crate::ground::error::{Error, Result};

/// Why the storage cannot take a write now.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr, strum::Display,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Fault {
    /// The disk (or the file system, or a file size limit) is full.
    Full,
    /// The database, or its folder, may not be written.
    ReadOnly,
    /// The database file is no longer at its path (its folder was removed, or it was
    /// replaced): anything written now would be lost at the next start.
    Vanished,
    /// The database server cannot be reached, or did not answer in time.
    Unreachable,
    /// Another writer held the lock past the busy timeout.
    Busy,
    /// Any other refusal or failure of the database.
    Other,
}

impl Fault {
    /// What the operator reads.
    fn sentence(self) -> &'static str {
        match self {
            Fault::Full => "the disk is full",
            Fault::ReadOnly => "the database cannot be written (read-only)",
            Fault::Vanished => "the database file is no longer at its path",
            Fault::Unreachable => "the database cannot be reached",
            Fault::Busy => "the database stayed locked by another writer",
            Fault::Other => "the database refused the write",
        }
    }

    /// What a sqlx error says of the storage.
    pub(crate) fn of(e: &sqlx::Error) -> Fault {
        match e {
            sqlx::Error::Database(db) => {
                let code = db.code().unwrap_or_default();
                match code.parse::<i32>() {
                    // SQLite: the primary result code is the low byte of the extended one.
                    Ok(c) => sqlite_fault(c & 0xff),
                    Err(_) => postgres_fault(&code),
                }
            }
            sqlx::Error::Io(_)
            | sqlx::Error::Tls(_)
            | sqlx::Error::Protocol(_)
            | sqlx::Error::PoolTimedOut
            | sqlx::Error::PoolClosed
            | sqlx::Error::WorkerCrashed => Fault::Unreachable,
            _ => Fault::Other,
        }
    }
}

/// SQLite primary result codes (sqlite3.h).
fn sqlite_fault(primary: i32) -> Fault {
    match primary {
        13 => Fault::Full,            // SQLITE_FULL
        8 | 14 => Fault::ReadOnly,    // SQLITE_READONLY, SQLITE_CANTOPEN
        5 | 6 => Fault::Busy,         // SQLITE_BUSY, SQLITE_LOCKED
        10 | 11 | 26 => Fault::Other, // SQLITE_IOERR, SQLITE_CORRUPT, SQLITE_NOTADB
        _ => Fault::Other,
    }
}

/// PostgreSQL SQLSTATE classes (Appendix A of its manual).
fn postgres_fault(sqlstate: &str) -> Fault {
    match sqlstate {
        "53100" => Fault::Full,                          // disk_full
        "25006" => Fault::ReadOnly,                      // read_only_sql_transaction
        s if s.starts_with("08") => Fault::Unreachable,  // connection exceptions
        s if s.starts_with("57P") => Fault::Unreachable, // the server is shutting down
        "55P03" | "40P01" => Fault::Busy,                // lock_not_available, deadlock
        _ => Fault::Other,
    }
}

/// The storage as `/readyz` reports it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StorageStatus {
    /// A write would be committed now (the last write, or a probe, succeeded).
    pub available: bool,
    /// Why not, when not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fault: Option<Fault>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

/// A write that failed, kept until a later write or probe succeeds.
#[derive(Debug, Clone)]
struct Failure {
    fault: Fault,
    detail: String,
    at: Instant,
    /// About how many bytes the failed write carried: the probe writes as many.
    bytes: usize,
}

/// The last write's outcome and the last probe.
#[derive(Debug, Default)]
pub(crate) struct Health {
    state: Mutex<HealthState>,
}

#[derive(Debug, Default)]
struct HealthState {
    failure: Option<Failure>,
    /// When a write or probe last succeeded.
    last_ok: Option<Instant>,
    last_probe: Option<Instant>,
}

/// While the server cannot be reached, writes fail at once for this long after a failure.
const FAIL_FAST: Duration = Duration::from_secs(1);
/// A healthy store is probed at most this often by `/readyz`.
const PROBE_HEALTHY_EVERY: Duration = Duration::from_secs(5);
/// A failing one at most this often.
const PROBE_FAILING_EVERY: Duration = Duration::from_millis(500);
/// A probe that takes longer fails as unreachable.
const PROBE_TIMEOUT: Duration = Duration::from_secs(2);
/// The largest probe write (bytes).
const PROBE_MAX_BYTES: usize = 1 << 20;

impl Health {
    fn lock(&self) -> std::sync::MutexGuard<'_, HealthState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn succeeded(&self) {
        let mut s = self.lock();
        s.failure = None;
        s.last_ok = Some(Instant::now());
    }

    /// Keep a failure; true when it is news (the store was fine, or failed otherwise).
    fn failed(&self, fault: Fault, detail: &str, bytes: usize) -> bool {
        let mut s = self.lock();
        let news = s.failure.as_ref().is_none_or(|f| f.fault != fault);
        let bytes = bytes.max(s.failure.as_ref().map_or(0, |f| f.bytes));
        s.failure = Some(Failure {
            fault,
            detail: detail.to_string(),
            at: Instant::now(),
            bytes,
        });
        news
    }

    /// A pooled connection `age` old was opened before the current failure: it may hold a
    /// state the fault left behind (opened read-only, a server connection that died), so
    /// the pool opens a fresh one instead.
    pub(crate) fn predates_failure(&self, age: Duration) -> bool {
        let s = self.lock();
        s.failure.as_ref().is_some_and(|f| age > f.at.elapsed())
    }

    /// The error to give at once, without trying: the server was unreachable just now.
    fn fail_fast(&self) -> Option<Error> {
        let s = self.lock();
        let f = s.failure.as_ref()?;
        (f.fault == Fault::Unreachable && f.at.elapsed() < FAIL_FAST)
            .then(|| unavailable(f.fault, &f.detail))
    }
}

/// The storage error a caller gets: nothing was written.
fn unavailable(fault: Fault, detail: &str) -> Error {
    Error::Storage(format!(
        "{} ({}); nothing was stored",
        fault.sentence(),
        crate::ground::error::truncate(detail, 300)
    ))
}

/// Where a SQLite database file is, and which file it was when the store opened it.
#[derive(Debug, Clone)]
pub(crate) struct FileIdentity {
    path: PathBuf,
    dev: u64,
    ino: u64,
}

impl FileIdentity {
    /// The file behind a `sqlite://PATH?...` URL (None in memory or for a server).
    pub(crate) fn of_url(url: &str) -> Option<FileIdentity> {
        let rest = url
            .strip_prefix("sqlite://")
            .or(url.strip_prefix("sqlite:"))?;
        let path = rest.split('?').next().unwrap_or("");
        if path.is_empty() || path.contains(":memory:") || url.contains("mode=memory") {
            return None;
        }
        let m = std::fs::metadata(path).ok()?;
        Some(FileIdentity {
            path: PathBuf::from(path),
            dev: m.dev(),
            ino: m.ino(),
        })
    }

    /// Ok while the path still names the file that was opened.
    fn in_place(&self) -> std::result::Result<(), String> {
        match std::fs::metadata(&self.path) {
            Ok(m) if (m.dev(), m.ino()) == (self.dev, self.ino) => Ok(()),
            Ok(_) => Err(format!(
                "{} was replaced by another file",
                self.path.display()
            )),
            Err(e) => Err(format!("{}: {e}", self.path.display())),
        }
    }
}

impl Store {
    /// Run `f` in one transaction and commit it. `Ok` only after the commit returned (and,
    /// for a SQLite file, with the file still at its path); on any error the transaction is
    /// rolled back, its connection closed rather than pooled, and the fault kept for
    /// `/readyz`. `bytes`: about how much the write carries (for the probe).
    pub(crate) async fn write<T>(
        &self,
        bytes: usize,
        f: impl AsyncFnOnce(&mut AnyConnection) -> sqlx::Result<T>,
    ) -> Result<T> {
        if let Some(e) = self.health.fail_fast() {
            return Err(e);
        }
        self.file_in_place(bytes)?;
        let mut conn = match self.pool.acquire().await {
            Ok(c) => c,
            Err(e) => return Err(self.failed(&e, bytes)),
        };
        let sqlite = self.backend == "SQLite";
        let out = async {
            let mut tx = if sqlite {
                conn.begin_with("BEGIN IMMEDIATE").await?
            } else {
                conn.begin().await?
            };
            let value = f(&mut tx).await?;
            tx.commit().await?;
            Ok::<_, sqlx::Error>(value)
        }
        .await;
        match out {
            Ok(value) => {
                self.file_in_place(bytes)?;
                self.health.succeeded();
                Ok(value)
            }
            Err(e) => {
                // Never back into the pool: its transaction state is not to be trusted.
                conn.close_on_drop();
                Err(self.failed(&e, bytes))
            }
        }
    }

    /// Run the reads `f` that a write depends on (a rerun reads its screening first) as
    /// the write would: refused at once while the server is known unreachable or the file
    /// is gone, and a failure kept for `/readyz` and said as a write's ("nothing was
    /// stored"), so the caller of a write-intent call learns the same either way.
    pub(crate) async fn read_for_write<T>(
        &self,
        f: impl AsyncFnOnce(&mut AnyConnection) -> sqlx::Result<T>,
    ) -> Result<T> {
        if let Some(e) = self.health.fail_fast() {
            return Err(e);
        }
        self.file_in_place(0)?;
        let mut conn = self.pool.acquire().await.map_err(|e| self.failed(&e, 0))?;
        f(&mut conn).await.map_err(|e| {
            conn.close_on_drop();
            self.failed(&e, 0)
        })
    }

    fn failed(&self, e: &sqlx::Error, bytes: usize) -> Error {
        let fault = Fault::of(e);
        let detail = e.to_string();
        // Once per outage in the log, not once per retry of the job runner.
        if self.health.failed(fault, &detail, bytes) {
            tracing::warn!(fault = %fault, error = %detail, "storage writes failing");
        } else {
            tracing::debug!(fault = %fault, error = %detail, "storage write failed");
        }
        unavailable(fault, &detail)
    }

    fn file_in_place(&self, bytes: usize) -> Result<()> {
        let Some(file) = &self.file else {
            return Ok(());
        };
        file.in_place().map_err(|detail| {
            if self.health.failed(Fault::Vanished, &detail, bytes) {
                tracing::error!(error = %detail, "the database file is gone from its path");
            }
            unavailable(Fault::Vanished, &detail)
        })
    }

    /// Can a write be committed now? Answers from the last write when it succeeded lately;
    /// otherwise writes a probe row (`probe` names it: the replica) as large as the write
    /// that failed, so that the answer turns true only when such a write would succeed.
    pub async fn readiness(&self, probe: &str) -> StorageStatus {
        let (bytes, fresh) = {
            let s = self.health.lock();
            let every = if s.failure.is_some() {
                PROBE_FAILING_EVERY
            } else {
                PROBE_HEALTHY_EVERY
            };
            let recent = |t: Option<Instant>| t.is_some_and(|t| t.elapsed() < every);
            let fresh = recent(s.last_probe) || (s.failure.is_none() && recent(s.last_ok));
            (s.failure.as_ref().map_or(0, |f| f.bytes), fresh)
        };
        if !fresh {
            self.health.lock().last_probe = Some(Instant::now());
            let pad = "x".repeat(bytes.min(PROBE_MAX_BYTES));
            let probe_write = self.probe_write(probe, pad);
            if tokio::time::timeout(PROBE_TIMEOUT, probe_write)
                .await
                .is_err()
            {
                let detail = format!("a probe write took longer than {PROBE_TIMEOUT:?}");
                if self.health.failed(Fault::Unreachable, &detail, bytes) {
                    tracing::warn!(error = %detail, "storage writes failing");
                }
            }
        }
        let s = self.health.lock();
        match &s.failure {
            None => StorageStatus {
                available: true,
                fault: None,
                detail: None,
            },
            Some(f) => StorageStatus {
                available: false,
                fault: Some(f.fault),
                detail: Some(format!("{}: {}", f.fault.sentence(), f.detail)),
            },
        }
    }

    /// The probe: the row written with `pad`, then emptied again (both committed).
    async fn probe_write(&self, probe: &str, pad: String) {
        let bytes = pad.len();
        let at = super::now();
        let wrote = self
            .write(bytes, async |c| {
                sqlx::query(
                    "INSERT INTO storage_probe (replica, at, pad) VALUES ($1, $2, $3) \
                     ON CONFLICT (replica) DO UPDATE SET at = excluded.at, pad = excluded.pad",
                )
                .bind(probe)
                .bind(&at)
                .bind(&pad)
                .execute(&mut *c)
                .await
            })
            .await;
        if wrote.is_ok() && bytes > 0 {
            let _ = self
                .write(0, async |c| {
                    sqlx::query("UPDATE storage_probe SET pad = '' WHERE replica = $1")
                        .bind(probe)
                        .execute(&mut *c)
                        .await
                })
                .await;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn result_codes_name_the_fault() {
        assert_eq!(sqlite_fault(13), Fault::Full);
        assert_eq!(sqlite_fault(8), Fault::ReadOnly);
        assert_eq!(
            sqlite_fault(1032 & 0xff),
            Fault::ReadOnly,
            "SQLITE_READONLY_DBMOVED"
        );
        assert_eq!(sqlite_fault(5), Fault::Busy);
        assert_eq!(postgres_fault("53100"), Fault::Full);
        assert_eq!(postgres_fault("08006"), Fault::Unreachable);
        assert_eq!(postgres_fault("57P01"), Fault::Unreachable);
        assert_eq!(postgres_fault("23505"), Fault::Other);
        assert_eq!(Fault::of(&sqlx::Error::PoolTimedOut), Fault::Unreachable);
    }

    #[test]
    fn an_unreachable_server_fails_fast_for_a_moment_only() {
        let h = Health::default();
        assert!(h.fail_fast().is_none());
        assert!(h.failed(Fault::Full, "disk", 10), "news");
        assert!(!h.failed(Fault::Full, "disk", 10), "the same outage");
        assert!(h.fail_fast().is_none(), "a full disk is tried every time");
        assert!(h.predates_failure(Duration::from_secs(60)));
        assert!(!h.predates_failure(Duration::ZERO), "opened since");
        assert!(h.failed(Fault::Unreachable, "refused", 10));
        assert!(h.fail_fast().is_some());
        h.lock().failure.as_mut().unwrap().at -= FAIL_FAST;
        assert!(h.fail_fast().is_none(), "tried again after FAIL_FAST");
        h.succeeded();
        assert!(h.lock().failure.is_none());
    }

    #[test]
    fn a_file_identity_notices_removal_and_replacement() {
        let dir = std::env::temp_dir().join(format!("hexguard-id-{}", uuid::Uuid::new_v4()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.db");
        std::fs::write(&path, b"a").unwrap();
        let url = format!("sqlite://{}?mode=rwc", path.display());
        let id = FileIdentity::of_url(&url).unwrap();
        assert!(id.in_place().is_ok());
        // A new file made first, so that it cannot reuse the old one's inode number.
        std::fs::write(dir.join("y.db"), b"b").unwrap();
        std::fs::rename(dir.join("y.db"), &path).unwrap();
        assert!(id.in_place().unwrap_err().contains("replaced"));
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(id.in_place().is_err());
        assert!(FileIdentity::of_url("sqlite::memory:").is_none());
    }
}
