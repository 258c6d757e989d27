//! Registering platforms and payloads: a name checked, a description validated (the same
//! validation a check runs) and put in its canonical form, hashed, and stored as the next
//! immutable revision; and a name retired. What `PUT` and `DELETE /v1/platforms/{name}` and
//! `/v1/payloads/{name}` do, without HTTP: the routes read the body and answer.
//!
//! Validating a large description is CPU work: `platform` and `payload` are meant for a CPU
//! worker, `store` and `retire` for the async side.

use crate::description::{BodyDescription, PlatformDescription};
use crate::ground::error::{Error, FieldError, Result};
use crate::model::presets::{self, payloads};
use crate::model::{Body, Platform};
use crate::service::requests::description_sha256;
use crate::service::store::{Kind, Revision, Store};

/// A description validated, canonical and hashed: ready to store under its name.
#[derive(Debug, Clone)]
pub struct Registration {
    pub kind: Kind,
    pub name: String,
    canonical: String,
    sha256: String,
}

/// Names: 1 to 100 characters of `A-Za-z0-9._-`, not starting with a dot or a dash.
fn check_name(name: &str) -> Result<()> {
    let ok = (1..=100).contains(&name.len())
        && name
            .bytes()
            .all(|c| c.is_ascii_alphanumeric() || b"._-".contains(&c))
        && !name.starts_with(['.', '-']);
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            "name",
            "1 to 100 characters of A-Z, a-z, 0-9, '.', '_', '-' (not first '.' or '-')",
        ))
    }
}

/// The conflict of a built-in preset's name.
pub fn read_only(kind: Kind, name: &str) -> Error {
    let kind: &str = kind.into();
    Error::Conflict(FieldError::new(
        "name",
        format!("'{name}' is a built-in {kind} (revision 0, read-only): choose another name"),
    ))
}

/// Whether `name` is a built-in preset of `kind`.
pub fn built_in(kind: Kind, name: &str) -> bool {
    match kind {
        Kind::Platform => presets::NAMES.contains(&name),
        Kind::Payload => payloads::NAMES.contains(&name),
    }
}

/// A platform registration: the name checked and not a preset's, the description (named
/// `name`) validated into a model, whose canonical description (every leg written out) is
/// what is stored and hashed.
pub fn platform(name: &str, mut d: PlatformDescription) -> Result<Registration> {
    check_name(name)?;
    if built_in(Kind::Platform, name) {
        return Err(read_only(Kind::Platform, name));
    }
    d.name = name.to_string();
    let p = Platform::from_description(&d).map_err(|e| e.within("platform"))?;
    let canonical =
        serde_json::to_string(&p.description).map_err(|e| Error::Storage(e.to_string()))?;
    Ok(Registration {
        kind: Kind::Platform,
        name: name.to_string(),
        sha256: description_sha256(&p.description),
        canonical,
    })
}

/// A payload registration: its mass properties validated, stored as sent.
pub fn payload(name: &str, d: BodyDescription) -> Result<Registration> {
    check_name(name)?;
    if built_in(Kind::Payload, name) {
        return Err(read_only(Kind::Payload, name));
    }
    Body::from_description(&d, "payload")?;
    let canonical = serde_json::to_string(&d).map_err(|e| Error::Storage(e.to_string()))?;
    Ok(Registration {
        kind: Kind::Payload,
        name: name.to_string(),
        sha256: description_sha256(&d),
        canonical,
    })
}

impl Registration {
    /// Store it as the next revision (or find it equal to the latest): (revision, created).
    /// Acknowledged only once committed (`Store::write`).
    pub async fn store(&self, store: &Store, by: Option<&str>) -> Result<(Revision, bool)> {
        store
            .put(self.kind, &self.name, &self.canonical, &self.sha256, by)
            .await
    }
}

/// Retire a registered name (its revisions stay readable); false when it was never
/// registered.
pub async fn retire(store: &Store, kind: Kind, name: &str) -> Result<bool> {
    if built_in(kind, name) {
        return Err(read_only(kind, name));
    }
    store.retire(kind, name).await
}
