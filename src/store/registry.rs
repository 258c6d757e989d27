//! Registered descriptions: immutable revisions 1, 2, ... per kind and name.

use serde::Serialize;
use sqlx::Row;
use utoipa::ToSchema;

use super::{Store, now, storage};
use crate::error::Result;

/// What a registry entry describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Kind {
    Platform,
    Payload,
}

/// One revision's identity.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Revision {
    pub revision: i64,
    /// SHA-256 of the canonical description (hex).
    pub sha256: String,
    pub created_at: String,
    /// The token name that registered it (absent without tokens).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub created_by: Option<String>,
}

/// A stored revision with its canonical description (JSON text).
#[derive(Debug, Clone, PartialEq)]
pub struct Stored {
    pub name: String,
    pub revision: Revision,
    pub description: String,
}

/// How often a registration is retried when another one took its revision number first.
const PUT_ATTEMPTS: usize = 200;

fn revision_of(row: &sqlx::any::AnyRow) -> std::result::Result<Revision, sqlx::Error> {
    Ok(Revision {
        revision: row.try_get("revision")?,
        sha256: row.try_get("sha256")?,
        created_at: row.try_get("created_at")?,
        created_by: row.try_get("created_by")?,
    })
}

impl Store {
    /// Store `description` (canonical JSON, hash `sha256`) as the next revision of `name`;
    /// when it equals the latest, that revision is returned instead. (revision, created).
    /// Concurrent registrations of one name get consecutive revisions: the primary key
    /// refuses a number taken twice, and the loser reads the new latest and tries again.
    pub async fn put(
        &self,
        kind: Kind,
        name: &str,
        description: &str,
        sha256: &str,
        by: Option<&str>,
    ) -> Result<(Revision, bool)> {
        let mut last_error = None;
        for attempt in 0..PUT_ATTEMPTS {
            let latest = self.latest_revision(kind, name).await?;
            if let Some(l) = latest.as_ref().filter(|l| l.sha256 == sha256) {
                self.unretire(kind, name).await?;
                return Ok((l.clone(), false));
            }
            let next = latest.map_or(1, |l| l.revision + 1);
            match self.insert(kind, name, next, description, sha256, by).await {
                Ok(r) => return Ok((r, true)),
                Err(e) => last_error = Some(e),
            }
            // Another writer took `next` (or held the lock): back off a little and re-read.
            let jitter = (attempt as u64 * 7919) % 13;
            tokio::time::sleep(std::time::Duration::from_millis(1 + jitter)).await;
        }
        Err(storage(format!(
            "could not register {name} after {PUT_ATTEMPTS} attempts: {}",
            last_error.map_or_else(String::new, |e| e.to_string())
        )))
    }

    async fn insert(
        &self,
        kind: Kind,
        name: &str,
        revision: i64,
        description: &str,
        sha256: &str,
        by: Option<&str>,
    ) -> std::result::Result<Revision, sqlx::Error> {
        let kind: &str = kind.into();
        let created_at = now();
        let mut tx = self.pool().begin().await?;
        sqlx::query(
            "INSERT INTO descriptions (kind, name, revision, sha256, description, created_at, \
             created_by) VALUES ($1, $2, $3, $4, $5, $6, $7)",
        )
        .bind(kind)
        .bind(name)
        .bind(revision)
        .bind(sha256)
        .bind(description)
        .bind(&created_at)
        .bind(by)
        .execute(&mut *tx)
        .await?;
        sqlx::query("DELETE FROM retired WHERE kind = $1 AND name = $2")
            .bind(kind)
            .bind(name)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(Revision {
            revision,
            sha256: sha256.to_string(),
            created_at,
            created_by: by.map(str::to_string),
        })
    }

    async fn unretire(&self, kind: Kind, name: &str) -> Result<()> {
        let kind: &str = kind.into();
        let mut tx = self.pool().begin().await.map_err(storage)?;
        sqlx::query("DELETE FROM retired WHERE kind = $1 AND name = $2")
            .bind(kind)
            .bind(name)
            .execute(&mut *tx)
            .await
            .map_err(storage)?;
        tx.commit().await.map_err(storage)
    }

    /// The latest revision of `name`, retired or not.
    async fn latest_revision(&self, kind: Kind, name: &str) -> Result<Option<Revision>> {
        let kind: &str = kind.into();
        let row = sqlx::query(
            "SELECT revision, sha256, created_at, created_by FROM descriptions \
             WHERE kind = $1 AND name = $2 ORDER BY revision DESC LIMIT 1",
        )
        .bind(kind)
        .bind(name)
        .fetch_optional(self.pool())
        .await
        .map_err(storage)?;
        row.as_ref().map(revision_of).transpose().map_err(storage)
    }

    /// Revision `revision` of `name`, or its latest (None when the name is retired).
    pub async fn get(
        &self,
        kind: Kind,
        name: &str,
        revision: Option<i64>,
    ) -> Result<Option<Stored>> {
        let k: &str = kind.into();
        let query = match revision {
            Some(_) => {
                "SELECT revision, sha256, created_at, created_by, description FROM descriptions \
                 WHERE kind = $1 AND name = $2 AND revision = $3"
            }
            None => {
                "SELECT revision, sha256, created_at, created_by, description FROM descriptions \
                 WHERE kind = $1 AND name = $2 AND NOT EXISTS (SELECT 1 FROM retired r \
                 WHERE r.kind = $1 AND r.name = $2) ORDER BY revision DESC LIMIT 1"
            }
        };
        let mut q = sqlx::query(query).bind(k).bind(name);
        if let Some(r) = revision {
            q = q.bind(r);
        }
        let row = q.fetch_optional(self.pool()).await.map_err(storage)?;
        row.map(|row| {
            Ok::<_, sqlx::Error>(Stored {
                name: name.to_string(),
                revision: revision_of(&row)?,
                description: row.try_get("description")?,
            })
        })
        .transpose()
        .map_err(storage)
    }

    /// Every revision of `name`, oldest first, and whether the name is retired.
    pub async fn revisions(&self, kind: Kind, name: &str) -> Result<(Vec<Revision>, bool)> {
        let k: &str = kind.into();
        let rows = sqlx::query(
            "SELECT revision, sha256, created_at, created_by FROM descriptions \
             WHERE kind = $1 AND name = $2 ORDER BY revision",
        )
        .bind(k)
        .bind(name)
        .fetch_all(self.pool())
        .await
        .map_err(storage)?;
        let revisions = rows
            .iter()
            .map(revision_of)
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(storage)?;
        let retired = sqlx::query("SELECT 1 AS one FROM retired WHERE kind = $1 AND name = $2")
            .bind(k)
            .bind(name)
            .fetch_optional(self.pool())
            .await
            .map_err(storage)?
            .is_some();
        Ok((revisions, retired))
    }

    /// Registered names of `kind` that are not retired, with their latest revision.
    pub async fn names(&self, kind: Kind) -> Result<Vec<(String, i64)>> {
        let k: &str = kind.into();
        let rows = sqlx::query(
            "SELECT name, MAX(revision) AS revision FROM descriptions d WHERE kind = $1 AND \
             NOT EXISTS (SELECT 1 FROM retired r WHERE r.kind = d.kind AND r.name = d.name) \
             GROUP BY name ORDER BY name",
        )
        .bind(k)
        .fetch_all(self.pool())
        .await
        .map_err(storage)?;
        rows.iter()
            .map(|r| Ok((r.try_get("name")?, r.try_get("revision")?)))
            .collect::<std::result::Result<Vec<_>, sqlx::Error>>()
            .map_err(storage)
    }

    /// Retire `name` (its revisions stay readable). False when it has none.
    pub async fn retire(&self, kind: Kind, name: &str) -> Result<bool> {
        if self.latest_revision(kind, name).await?.is_none() {
            return Ok(false);
        }
        let k: &str = kind.into();
        let mut tx = self.pool().begin().await.map_err(storage)?;
        sqlx::query("DELETE FROM retired WHERE kind = $1 AND name = $2")
            .bind(k)
            .bind(name)
            .execute(&mut *tx)
            .await
            .map_err(storage)?;
        sqlx::query("INSERT INTO retired (kind, name, retired_at) VALUES ($1, $2, $3)")
            .bind(k)
            .bind(name)
            .bind(now())
            .execute(&mut *tx)
            .await
            .map_err(storage)?;
        tx.commit().await.map_err(storage)?;
        Ok(true)
    }
}
