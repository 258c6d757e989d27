//! The database: platform and payload registry, screening records and check jobs, in
//! SQLite (the embedded default) or PostgreSQL (several replicas on one registry), behind
//! one interface (sqlx's `Any` driver; the schema in `migrations/` is written for both).
//! Every write runs in one transaction through `write` (the one write path): acknowledged
//! only once committed, and a failed one never leaves its connection in the pool.

use std::str::FromStr;
use std::time::{Duration, SystemTime};

use sqlx::any::{AnyConnectOptions, AnyPoolOptions};
use sqlx::{AnyPool, ConnectOptions, Executor};

use crate::ground::error::{Error, Result};

mod jobs;
mod records;
mod registry;
mod screenings;
mod write;

pub use jobs::{Finished, Job, JobState, NewJob};
pub use records::{Record, RecordFilter, RecordSummary, Recorded};
pub use registry::{Kind, Revision, Stored};
pub use screenings::{FileWork, NewScreeningFile, RerunSource, Screening, ScreeningFile};
pub use write::{Fault, StorageStatus};

/// A connection idle this long is closed (sqlx's default), on a database file or server.
const IDLE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(600);
/// A connection is replaced after this long (sqlx's default), on a database file or server.
const MAX_LIFETIME: std::time::Duration = std::time::Duration::from_secs(1800);

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("./migrations");

/// How long a writer waits for SQLite's lock before it gives up. Writes are short (one
/// record, one job row), so a wait this long means something holds the lock that should not.
const SQLITE_BUSY_TIMEOUT: Duration = Duration::from_secs(5);
/// How long a call waits for a connection of the pool (or for the server to accept one).
const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(3);

/// The database behind the registry, the records and the jobs. Cheap to clone.
#[derive(Debug, Clone)]
pub struct Store {
    pool: AnyPool,
    /// "SQLite" or "PostgreSQL".
    pub backend: &'static str,
    /// The SQLite file as opened (None in memory and on PostgreSQL).
    file: Option<write::FileIdentity>,
    health: std::sync::Arc<write::Health>,
}

/// A storage error: the database said no, or could not be reached.
pub(crate) fn storage(e: impl std::fmt::Display) -> Error {
    Error::Storage(e.to_string())
}

impl Store {
    /// Open (and for SQLite, create) the database at `url` (`sqlite://FILE`,
    /// `sqlite::memory:`, `postgres://...`), with at most `connections` connections, and bring
    /// its schema up to date. A bad URL, an unreachable server or a file that is not a
    /// database is an error here, at start.
    pub async fn open(url: &str, connections: u32) -> Result<Store> {
        sqlx::any::install_default_drivers();
        let (url, backend) = normalise(url)?;
        let options = AnyConnectOptions::from_str(&url)
            .map_err(|e| Error::invalid("database", format!("cannot read the URL: {e}")))?
            .disable_statement_logging();
        let memory = url.contains(":memory:") || url.contains("mode=memory");
        let health = std::sync::Arc::new(write::Health::default());
        let fresh = health.clone();
        let pool = AnyPoolOptions::new()
            // One in-memory SQLite database lives in one connection: that connection is
            // never retired for age or idleness (its replacement would be an empty database).
            .max_connections(if memory { 1 } else { connections.max(1) })
            .idle_timeout((!memory).then_some(IDLE_TIMEOUT))
            .max_lifetime((!memory).then_some(MAX_LIFETIME))
            .acquire_timeout(ACQUIRE_TIMEOUT)
            // After a fault every connection opened before it is replaced (one opened
            // while the file was read-only stays read-only).
            .before_acquire(move |_, meta| {
                let stale = !memory && fresh.predates_failure(meta.age);
                Box::pin(async move { Ok(!stale) })
            })
            .after_connect(move |conn, _| {
                Box::pin(async move {
                    if backend == "SQLite" {
                        let busy = SQLITE_BUSY_TIMEOUT.as_millis();
                        conn.execute(format!("PRAGMA busy_timeout = {busy}").as_str())
                            .await?;
                        conn.execute("PRAGMA journal_mode = WAL").await?;
                        // A commit is on disk when it returns (the WAL synced each time).
                        conn.execute("PRAGMA synchronous = FULL").await?;
                        conn.execute("PRAGMA foreign_keys = ON").await?;
                    }
                    Ok(())
                })
            })
            .connect_with(options)
            .await
            .map_err(|e| storage(format!("cannot open the database: {e}")))?;
        MIGRATOR
            .run(&pool)
            .await
            .map_err(|e| storage(format!("cannot bring the database schema up to date: {e}")))?;
        Ok(Store {
            pool,
            backend,
            file: write::FileIdentity::of_url(&url),
            health,
        })
    }

    pub(crate) fn pool(&self) -> &AnyPool {
        &self.pool
    }

    /// Connections of the pool now.
    pub fn pool_use(&self) -> PoolUse {
        let size = self.pool.size() as usize;
        let idle = self.pool.num_idle().min(size);
        PoolUse {
            idle,
            in_use: size - idle,
            max: self.pool.options().get_max_connections() as usize,
        }
    }
}

/// How the database pool is used (for the metrics).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoolUse {
    pub idle: usize,
    pub in_use: usize,
    pub max: usize,
}

/// The URL with SQLite's create-if-missing mode, and which backend it names.
fn normalise(url: &str) -> Result<(String, &'static str)> {
    if url.starts_with("postgres://") || url.starts_with("postgresql://") {
        return Ok((url.to_string(), "PostgreSQL"));
    }
    if !url.starts_with("sqlite:") {
        return Err(Error::invalid(
            "database",
            format!("'{url}' is neither sqlite://FILE, sqlite::memory: nor postgres://..."),
        ));
    }
    let url = if url.contains(":memory:") || url.contains("mode=") {
        url.to_string()
    } else if url.contains('?') {
        format!("{url}&mode=rwc")
    } else {
        format!("{url}?mode=rwc")
    };
    Ok((url, "SQLite"))
}

/// Now as RFC 3339 UTC with microseconds: sorts as time does.
pub(crate) fn now() -> String {
    humantime::format_rfc3339_micros(SystemTime::now()).to_string()
}

/// A caller's time (RFC 3339, or a date) as the stored form, for comparisons.
pub(crate) fn time_param(field: &str, text: &str) -> Result<String> {
    let t = humantime::parse_rfc3339_weak(text)
        .or_else(|_| humantime::parse_rfc3339_weak(&format!("{text}T00:00:00Z")))
        .map_err(|e| Error::invalid(field, format!("'{text}' is not an RFC 3339 time: {e}")))?;
    Ok(humantime::format_rfc3339_micros(t).to_string())
}

/// SHA-256 of bytes, as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex(&sha2::Sha256::digest(bytes))
}

/// Bytes as lowercase hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests;
