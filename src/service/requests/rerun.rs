//! Running a stored check again, as a rerun of a screening does after a platform or
//! payload revision: the stored request with its platform or payload replaced (`Revise`),
//! and the basis a report rests on besides its request, so that a file whose basis did not
//! change keeps its result instead of being checked again.

use std::sync::OnceLock;

use serde::{Deserialize, Deserializer};
use utoipa::ToSchema;

use super::{Catalog, PayloadRef, PlatformRef, Sources};
use crate::ground::error::{Error, FieldError, Result};

/// What a rerun changes in every file's request; nothing by default (then a name resolves
/// to its latest revision again and `name@N` stays at N).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"platform": "flight-simulator"}))]
pub struct Revise {
    /// The platform every file is checked on instead of its own.
    #[serde(default)]
    pub platform: Option<PlatformRef>,
    /// The payload every file carries instead of its own; `null` for none.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<PayloadRef>)]
    pub payload: Option<Option<PayloadRef>>,
}

/// A field that is present, even as `null`, is `Some`.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> std::result::Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

impl Revise {
    pub fn is_empty(&self) -> bool {
        self.platform.is_none() && self.payload.is_none()
    }
}

/// A screening's file named by a record: the check that record's job ran, again (on the
/// platform or payload given instead). A synchronous check's record keeps the trajectory's
/// hash, not the trajectory, so only a job's or a screening's record can be named.
#[derive(Debug, Clone, PartialEq, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RecordedCheck {
    /// The record's id (`GET /v1/checks`).
    pub from_record: String,
    /// The platform it is checked on instead of its own.
    #[serde(default)]
    pub platform: Option<PlatformRef>,
    /// The payload it carries instead of its own; `null` for none.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<PayloadRef>)]
    pub payload: Option<Option<PayloadRef>>,
}

impl RecordedCheck {
    /// The record's name (its label, or else its file name) and its job's stored request
    /// with the replacements applied.
    pub fn request(&self, catalog: &Catalog) -> Result<(Option<String>, String)> {
        let Some(services) = &catalog.services else {
            return Err(Error::invalid(
                "from_record",
                "no database to read records from: start the service with --database",
            ));
        };
        let id = &self.from_record;
        let Some(found) = services.recorded(id)? else {
            let why = format!("no record '{}'", crate::ground::error::truncate(id, 64));
            return Err(Error::NotFound(FieldError::new("from_record", why)));
        };
        let Some(request) = found.request else {
            return Err(Error::invalid(
                "from_record",
                "a synchronous check's record keeps the trajectory's hash, not the trajectory: \
                 send its file, or check it as a job (POST /v1/checks) to name its record",
            ));
        };
        let revise = Revise {
            platform: self.platform.clone(),
            payload: self.payload.clone(),
        };
        Ok((found.name, revised(&request, &revise)?))
    }
}

/// The stored request `text` (a file job or a JSON check's body, as `stored_request` reads
/// it) with `revise` applied.
pub fn revised(text: &str, revise: &Revise) -> Result<String> {
    if revise.is_empty() {
        return Ok(text.to_string());
    }
    let unreadable = |e: serde_json::Error| Error::Storage(format!("a stored request: {e}"));
    let mut v: serde_json::Value = serde_json::from_str(text).map_err(unreadable)?;
    // A file job keeps its platform and payload beside the file; a JSON check in its body.
    let (platform_at, payload_at) = if v.get("file").is_some() {
        ("/file/source", "/file/source")
    } else {
        ("", "/dynamics")
    };
    if let Some(p) = &revise.platform {
        let p = serde_json::to_value(p).map_err(unreadable)?;
        set(&mut v, platform_at, "platform", Some(p))?;
    }
    if let Some(p) = &revise.payload {
        let p = p.as_ref().map(serde_json::to_value).transpose();
        set(&mut v, payload_at, "payload", p.map_err(unreadable)?)?;
    }
    Ok(v.to_string())
}

/// Set (or with None remove) `key` in the object at `pointer`, made when absent.
fn set(
    v: &mut serde_json::Value,
    pointer: &str,
    key: &str,
    value: Option<serde_json::Value>,
) -> Result<()> {
    if v.pointer(pointer).is_none()
        && let Some((parent, name)) = pointer.rsplit_once('/')
        && let Some(serde_json::Value::Object(m)) = v.pointer_mut(parent)
    {
        m.insert(name.to_string(), serde_json::json!({}));
    }
    let Some(serde_json::Value::Object(m)) = v.pointer_mut(pointer) else {
        return Err(Error::Storage(format!(
            "a stored request has no object at '{pointer}'"
        )));
    };
    match value {
        Some(x) => m.insert(key.to_string(), x),
        None => m.remove(key),
    };
    Ok(())
}

/// What a check's report rests on besides its request: the build that ran it and the
/// revisions it resolved (JSON). A stored request checked again on the same basis gives
/// the same report (the check is deterministic), so a rerun takes the result it has.
pub fn basis(sources: &Sources) -> String {
    serde_json::json!({"build": build_id(), "sources": sources}).to_string()
}

/// SHA-256 of this executable, read once: another build (even of the same version) may
/// compute otherwise, so it never shares a basis. When the file cannot be read, an id of
/// this process alone (nothing is reused across processes then).
fn build_id() -> &'static str {
    static ID: OnceLock<String> = OnceLock::new();
    ID.get_or_init(|| {
        executable_sha256().unwrap_or_else(|_| format!("process {}", uuid::Uuid::new_v4()))
    })
}

/// Streamed through the hash: a release build with its debug information is some 150 MB,
/// which a whole read would hold in memory at once.
fn executable_sha256() -> std::io::Result<String> {
    use sha2::Digest;
    use std::io::Read;
    let mut file = std::fs::File::open(std::env::current_exe()?)?;
    let mut hash = sha2::Sha256::new();
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        match file.read(&mut buffer) {
            Ok(0) => return Ok(crate::service::store::hex(&hash.finalize())),
            Ok(n) => hash.update(&buffer[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn revise(v: serde_json::Value) -> Revise {
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn a_json_check_gets_its_platform_and_payload_replaced() {
        let text = json!({"platform": "a", "trajectory": {}, "dynamics": {"payload": "p"}});
        let out = revised(&text.to_string(), &revise(json!({"platform": "b@2"}))).unwrap();
        let out: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(out["platform"], "b@2");
        assert_eq!(out["dynamics"]["payload"], "p");
        let none = revised(&text.to_string(), &revise(json!({"payload": null}))).unwrap();
        let none: serde_json::Value = serde_json::from_str(&none).unwrap();
        assert_eq!(none["dynamics"], json!({}), "null: no payload");
        let bare = json!({"platform": "a", "trajectory": {}}).to_string();
        let added = revised(&bare, &revise(json!({"payload": "q"}))).unwrap();
        let added: serde_json::Value = serde_json::from_str(&added).unwrap();
        assert_eq!(added["dynamics"]["payload"], "q", "dynamics made");
    }

    #[test]
    fn a_file_job_gets_its_source_replaced_and_nothing_is_the_same_text() {
        let text = json!({"file": {"source": {"platform": "a", "payload": "p"},
            "content": "t,x\n0,0\n"}})
        .to_string();
        let out = revised(&text, &revise(json!({"platform": "b", "payload": null}))).unwrap();
        let out: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(out["file"]["source"], json!({"platform": "b"}));
        assert_eq!(out["file"]["content"], "t,x\n0,0\n");
        assert_eq!(revised(&text, &Revise::default()).unwrap(), text);
    }

    #[test]
    fn absent_and_null_payloads_differ_and_unknown_fields_are_refused() {
        assert_eq!(revise(json!({})).payload, None);
        assert_eq!(revise(json!({"payload": null})).payload, Some(None));
        assert!(serde_json::from_value::<Revise>(json!({"platfrom": "a"})).is_err());
    }

    #[test]
    fn the_basis_names_the_build_and_the_revisions() {
        let s = |sha: &str| Sources {
            platform: super::super::Source {
                name: "rig".into(),
                revision: Some(1),
                sha256: sha.into(),
            },
            payload: None,
        };
        assert_eq!(basis(&s("a")), basis(&s("a")));
        assert_ne!(basis(&s("a")), basis(&s("b")));
        assert!(basis(&s("a")).contains(build_id()));
    }

    #[test]
    fn the_build_id_is_the_executables_sha256() {
        let bytes = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        assert_eq!(build_id(), crate::service::store::sha256_hex(&bytes));
    }
}
