//! Where a named platform or payload comes from: a built-in preset (revision 0), a
//! registered revision (`name` the latest, `name@N` a fixed one), or the description sent
//! inline; and where a check's record goes. The registry itself lives behind `Services`
//! (the database in the service and the CLI; none in the library's own calls).

use std::sync::{Arc, OnceLock};

use serde::Serialize;
use utoipa::ToSchema;

use crate::description::{BodyDescription, TrajectoryInput};
use crate::ground::error::Result;
use crate::model::Platform;
use crate::service::store::{Record, RecordSummary, Recorded};

/// What a report ran against: a name, its revision (0 for a preset, absent for a
/// description sent inline) and the SHA-256 of its canonical description.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, ToSchema)]
pub struct Source {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub revision: Option<i64>,
    /// SHA-256 (hex) of the description as `GET /v1/platforms/{name}` gives it.
    pub sha256: String,
}

/// The registry and the record store a call may use.
pub trait Services: Send + Sync + std::fmt::Debug {
    /// Registered platform `name` at `revision` (latest when None), validated.
    fn platform(
        &self,
        name: &str,
        revision: Option<i64>,
    ) -> Result<Option<(Arc<Platform>, Source)>>;
    /// Registered payload `name` at `revision` (latest when None).
    fn payload(
        &self,
        name: &str,
        revision: Option<i64>,
    ) -> Result<Option<(BodyDescription, Source)>>;
    /// Write a screening record.
    fn record(&self, record: Record) -> Result<RecordSummary>;
    /// What record `id` was checked from (None: no such record).
    fn recorded(&self, id: &str) -> Result<Option<Recorded>>;
}

/// The services of one call, and who makes it.
#[derive(Debug, Clone, Default)]
pub struct Catalog {
    pub services: Option<Arc<dyn Services>>,
    /// The token's name, for records.
    pub requester: Option<String>,
}

/// `name@N` as (name, Some(N)); anything else as (name, None).
pub fn split_revision(name: &str) -> (&str, Option<i64>) {
    match name.rsplit_once('@') {
        Some((base, rev)) if !base.is_empty() && !rev.is_empty() => match rev.parse::<i64>() {
            Ok(n) if n >= 0 => (base, Some(n)),
            _ => (name, None),
        },
        _ => (name, None),
    }
}

/// SHA-256 of a description's canonical JSON (its fields in declaration order, as the API
/// prints it).
pub fn description_sha256<T: Serialize>(description: &T) -> String {
    crate::service::store::sha256_hex(
        &serde_json::to_vec(description).expect("descriptions serialize"),
    )
}

/// SHA-256 (hex) of a trajectory as sent: the canonical JSON of everything but its rows,
/// then, when it has rows, their width and every value as little-endian IEEE 754 bytes. The
/// same motion sent again, as JSON rows or as CSV, gives the same hash, and 60 000 rows are
/// hashed from their 3.4 MB of numbers rather than printed as 8 MB of text first.
pub fn trajectory_sha256(trajectory: &TrajectoryInput) -> String {
    use sha2::Digest;
    // Spelt out, not `..`: a new field must be thought about here.
    let TrajectoryInput {
        absolute,
        angle_unit,
        axes,
        derivatives,
        continues_motion,
        rows,
        analytic,
    } = trajectory;
    let head = TrajectoryInput {
        absolute: *absolute,
        angle_unit: *angle_unit,
        axes: *axes,
        derivatives: *derivatives,
        continues_motion: *continues_motion,
        rows: None,
        analytic: analytic.clone(),
    };
    let mut hash = sha2::Sha256::new();
    hash.update(serde_json::to_vec(&head).expect("trajectories serialize"));
    if let Some(rows) = rows {
        hash.update(b"\nrows ");
        hash.update((rows.width as u64).to_le_bytes());
        let mut buffer = [0u8; 4096];
        for chunk in rows.data.chunks(buffer.len() / 8) {
            for (bytes, v) in buffer.chunks_exact_mut(8).zip(chunk) {
                bytes.copy_from_slice(&v.to_le_bytes());
            }
            hash.update(&buffer[..8 * chunk.len()]);
        }
    }
    crate::service::store::hex(&hash.finalize())
}

/// The canonical hash of every preset, computed once.
pub(crate) fn preset_sha256(name: &str) -> String {
    static HASHES: OnceLock<Vec<(String, String)>> = OnceLock::new();
    let all = HASHES.get_or_init(|| {
        let mut v: Vec<(String, String)> = crate::model::presets::all()
            .iter()
            .map(|p| (p.name.clone(), description_sha256(&p.description)))
            .collect();
        v.extend(
            crate::model::presets::payloads::NAMES
                .iter()
                .filter_map(|n| {
                    crate::model::presets::payloads::get(n)
                        .map(|p| (n.to_string(), description_sha256(&p.body)))
                }),
        );
        v
    });
    all.iter()
        .find(|(n, _)| n == name)
        .map_or_else(String::new, |(_, h)| h.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revisions_in_names() {
        assert_eq!(split_revision("rig@3"), ("rig", Some(3)));
        assert_eq!(split_revision("rig"), ("rig", None));
        assert_eq!(split_revision("a@b@0"), ("a@b", Some(0)));
        assert_eq!(split_revision("rig@x"), ("rig@x", None));
        assert_eq!(split_revision("@2"), ("@2", None));
    }

    #[test]
    fn presets_have_stable_hashes() {
        let h = preset_sha256("hexapod-6x3");
        assert_eq!(h.len(), 64);
        assert_eq!(h, preset_sha256("hexapod-6x3"));
        assert_ne!(h, preset_sha256("flight-simulator"));
        assert_eq!(preset_sha256("6x3-top-assembly").len(), 64);
    }

    fn hash(json: &str) -> String {
        trajectory_sha256(&serde_json::from_str(json).unwrap())
    }

    /// The numbers count, not how they were written; every value, the width and the options
    /// do.
    #[test]
    fn the_trajectory_hash_reads_values_and_options() {
        let a = hash(r#"{"rows": [[0, 0, 0, 0, 0, 0, 0], [0.1, 0.001, 0, 0, 0, 0, 0]]}"#);
        let same = hash(r#"{"rows": [[0.0, 0, 0, 0, 0, 0, 0], [1e-1, 1.0e-3, 0, 0, 0, 0, 0]]}"#);
        assert_eq!(a, same);
        for other in [
            r#"{"rows": [[0, 0, 0, 0, 0, 0, 0], [0.1, 0.002, 0, 0, 0, 0, 0]]}"#,
            r#"{"rows": [[0, 0, 0, 0, 0, 0, 0], [0.1, 0.001, 0, 0, 0, 0, 1e-300]]}"#,
            r#"{"rows": [[0, 0, 0, 0, 0, 0, 0], [0.1, 0.001, 0, 0, 0, 0, 0]], "absolute": true}"#,
            r#"{"rows": [[0, 0, 0, 0, 0, 0, 0], [0.1, 0.001, 0, 0, 0, 0, 0]],
                "derivatives": {"method": "three_point"}}"#,
            r#"{"rows": [[0, 0, 0, 0, 0, 0, 0]]}"#,
        ] {
            assert_ne!(a, hash(other), "{other}");
        }
        assert_eq!(a.len(), 64);
    }
}
