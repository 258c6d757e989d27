//! The database as the `Services` a call uses: registered platforms and payloads (validated
//! once per revision and cached: revisions are immutable) and the screening records. The
//! calls run on blocking threads, so the store's async queries are driven from here with
//! the runtime's handle.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::description::{BodyDescription, PlatformDescription};
use crate::ground::error::{Error, Result};
use crate::model::Platform;
use crate::service::requests::{Services, Source};
use crate::service::store::{Kind, Record, RecordSummary, Recorded, Store, Stored};

/// A validated revision, kept for the next call that names it.
#[derive(Debug, Clone)]
enum Cached {
    Platform(Arc<Platform>, Source),
    Payload(BodyDescription, Source),
}

/// The store behind the registry and the records of every call.
#[derive(Debug)]
pub struct StoreServices {
    pub store: Store,
    runtime: tokio::runtime::Handle,
    cache: Mutex<HashMap<(Kind, String, i64), Cached>>,
}

impl StoreServices {
    pub fn new(store: Store, runtime: tokio::runtime::Handle) -> Arc<Self> {
        Arc::new(Self {
            store,
            runtime,
            cache: Mutex::new(HashMap::new()),
        })
    }

    fn cached(&self, kind: Kind, name: &str, revision: i64) -> Option<Cached> {
        let cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        cache.get(&(kind, name.to_string(), revision)).cloned()
    }

    fn keep(&self, kind: Kind, name: &str, revision: i64, c: Cached) {
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        cache.insert((kind, name.to_string(), revision), c);
    }

    /// A fixed revision from the cache, or else the stored row.
    fn lookup(&self, kind: Kind, name: &str, revision: Option<i64>) -> Result<LookedUp> {
        if let Some(r) = revision
            && let Some(c) = self.cached(kind, name, r)
        {
            return Ok(LookedUp::Cached(c));
        }
        let row = self
            .runtime
            .block_on(self.store.get(kind, name, revision))?;
        Ok(match row {
            None => LookedUp::Missing,
            Some(row) => match self.cached(kind, name, row.revision.revision) {
                Some(c) => LookedUp::Cached(c),
                None => LookedUp::Row(row),
            },
        })
    }
}

enum LookedUp {
    Cached(Cached),
    Row(Stored),
    Missing,
}

fn source(row: &Stored) -> Source {
    Source {
        name: row.name.clone(),
        revision: Some(row.revision.revision),
        sha256: row.revision.sha256.clone(),
    }
}

/// A stored description that no longer reads (the schema moved on): a clear error.
fn unreadable(what: &str, row: &Stored, e: impl std::fmt::Display) -> Error {
    Error::Storage(format!(
        "registered {what} {} revision {} cannot be read: {e}",
        row.name, row.revision.revision
    ))
}

impl Services for StoreServices {
    fn platform(
        &self,
        name: &str,
        revision: Option<i64>,
    ) -> Result<Option<(Arc<Platform>, Source)>> {
        match self.lookup(Kind::Platform, name, revision)? {
            LookedUp::Cached(Cached::Platform(p, s)) => Ok(Some((p, s))),
            LookedUp::Cached(Cached::Payload(..)) | LookedUp::Missing => Ok(None),
            LookedUp::Row(row) => {
                let d: PlatformDescription = serde_json::from_str(&row.description)
                    .map_err(|e| unreadable("platform", &row, e))?;
                let p = Arc::new(Platform::from_description(&d).map_err(|e| e.within("platform"))?);
                let s = source(&row);
                let c = Cached::Platform(p.clone(), s.clone());
                self.keep(Kind::Platform, name, row.revision.revision, c);
                Ok(Some((p, s)))
            }
        }
    }

    fn payload(
        &self,
        name: &str,
        revision: Option<i64>,
    ) -> Result<Option<(BodyDescription, Source)>> {
        match self.lookup(Kind::Payload, name, revision)? {
            LookedUp::Cached(Cached::Payload(b, s)) => Ok(Some((b, s))),
            LookedUp::Cached(Cached::Platform(..)) | LookedUp::Missing => Ok(None),
            LookedUp::Row(row) => {
                let b: BodyDescription = serde_json::from_str(&row.description)
                    .map_err(|e| unreadable("payload", &row, e))?;
                let s = source(&row);
                let c = Cached::Payload(b.clone(), s.clone());
                self.keep(Kind::Payload, name, row.revision.revision, c);
                Ok(Some((b, s)))
            }
        }
    }

    fn record(&self, record: Record) -> Result<RecordSummary> {
        let written = self.runtime.block_on(self.store.record(record))?;
        log_record(&written);
        Ok(written)
    }

    fn recorded(&self, id: &str) -> Result<Option<Recorded>> {
        self.runtime.block_on(self.store.recorded_request(id))
    }
}

/// The log line of a recorded check, wherever it was written (a check or a job).
/// An inline platform has no revision: the field is left out then.
pub fn log_record(r: &RecordSummary) {
    let (id, platform, hash, verdict) = (&r.id, &r.platform, &r.trajectory_sha256, &r.verdict);
    match r.platform_revision {
        Some(revision) => tracing::info!(
            record = %id, platform = %platform, platform_revision = revision,
            trajectory_sha256 = %hash, verdict = %verdict, "check recorded"
        ),
        None => tracing::info!(
            record = %id, platform = %platform, trajectory_sha256 = %hash, verdict = %verdict,
            "check recorded"
        ),
    }
}
