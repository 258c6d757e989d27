//! Registered descriptions: immutable revisions 1, 2, ... per kind and name.

use serde::Serialize;
use sqlx::Row;
use utoipa::ToSchema;

use super::{Store, now, storage};
use crate::ground::error::Result;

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
    /// The latest is read and the next written in one transaction; should another replica
    /// take that number first (PostgreSQL runs them side by side), the insert does nothing
    /// and the registration is tried again on the new latest.
    pub async fn put(
        &self,
        kind: Kind,
        name: &str,
        description: &str,
        sha256: &str,
        by: Option<&str>,
    ) -> Result<(Revision, bool)> {
        for attempt in 0..PUT_ATTEMPTS {
            let put = self
                .write(description.len(), async |c| {
                    put_once(c, kind, name, description, sha256, by).await
                })
                .await?;
            if let Some(done) = put {
                return Ok(done);
            }
            // Another writer took the number: back off a little and read the new latest.
            let jitter = (attempt as u64 * 7919) % 13;
            tokio::time::sleep(std::time::Duration::from_millis(1 + jitter)).await;
        }
        Err(storage(format!(
            "could not register {name}: {PUT_ATTEMPTS} other registrations of it came first"
        )))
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
        let k: &str = kind.into();
        self.write(0, async |c| {
            let known =
                sqlx::query("SELECT 1 AS one FROM descriptions WHERE kind = $1 AND name = $2")
                    .bind(k)
                    .bind(name)
                    .fetch_optional(&mut *c)
                    .await?
                    .is_some();
            if !known {
                return Ok(false);
            }
            sqlx::query("DELETE FROM retired WHERE kind = $1 AND name = $2")
                .bind(k)
                .bind(name)
                .execute(&mut *c)
                .await?;
            sqlx::query("INSERT INTO retired (kind, name, retired_at) VALUES ($1, $2, $3)")
                .bind(k)
                .bind(name)
                .bind(now())
                .execute(&mut *c)
                .await?;
            Ok(true)
        })
        .await
    }
}

/// One try of `Store::put` inside its transaction: the latest revision again (unretired),
/// or the next one written; None when another writer took the next number meanwhile.
async fn put_once(
    c: &mut sqlx::AnyConnection,
    kind: Kind,
    name: &str,
    description: &str,
    sha256: &str,
    by: Option<&str>,
) -> std::result::Result<Option<(Revision, bool)>, sqlx::Error> {
    let k: &str = kind.into();
    let latest = sqlx::query(
        "SELECT revision, sha256, created_at, created_by FROM descriptions \
         WHERE kind = $1 AND name = $2 ORDER BY revision DESC LIMIT 1",
    )
    .bind(k)
    .bind(name)
    .fetch_optional(&mut *c)
    .await?
    .as_ref()
    .map(revision_of)
    .transpose()?;
    if let Some(l) = latest.as_ref().filter(|l| l.sha256 == sha256) {
        unretire(c, k, name).await?;
        return Ok(Some((l.clone(), false)));
    }
    let revision = latest.map_or(1, |l| l.revision + 1);
    let created_at = now();
    let n = sqlx::query(
        "INSERT INTO descriptions (kind, name, revision, sha256, description, created_at, \
         created_by) VALUES ($1, $2, $3, $4, $5, $6, $7) ON CONFLICT DO NOTHING",
    )
    .bind(k)
    .bind(name)
    .bind(revision)
    .bind(sha256)
    .bind(description)
    .bind(&created_at)
    .bind(by)
    .execute(&mut *c)
    .await?
    .rows_affected();
    if n != 1 {
        return Ok(None);
    }
    unretire(c, k, name).await?;
    let r = Revision {
        revision,
        sha256: sha256.to_string(),
        created_at,
        created_by: by.map(str::to_string),
    };
    Ok(Some((r, true)))
}

async fn unretire(
    c: &mut sqlx::AnyConnection,
    kind: &str,
    name: &str,
) -> std::result::Result<(), sqlx::Error> {
    sqlx::query("DELETE FROM retired WHERE kind = $1 AND name = $2")
        .bind(kind)
        .bind(name)
        .execute(&mut *c)
        .await?;
    Ok(())
}
