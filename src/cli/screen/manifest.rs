//! The manifest of a screening: what each file is checked on. A JSON file
//!
//! ```json
//! {"default": {"platform": "flight-simulator", "payload": "cabin",
//!              "options": {"axes": "aerospace"}},
//!  "files": [{"match": "landing/*.csv", "options": {"derate_speed": 0.9}}]}
//! ```
//!
//! The more specific wins: the first `files` entry whose `match` pattern fits a file (a
//! pattern with a `/` against its path from the manifest's folder, one without against its
//! name), then `default`, then the command line's flags. `platform` and `payload` are
//! preset or registered names, description files (relative to the manifest) or inline
//! descriptions; `options` are a CSV query's options (`FileCheckOptions`).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_json::{Map, Value};

use hexguard::Error;
use hexguard::service::requests::{FileCheckOptions, FileSource, PayloadRef, PlatformRef};

use crate::cli::check::{payload_ref, platform_ref};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestFile {
    #[serde(default)]
    default: Option<Entry>,
    #[serde(default)]
    files: Vec<Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    #[serde(rename = "match", default)]
    pattern: Option<String>,
    #[serde(default)]
    platform: Option<Value>,
    /// `null` is no payload, which is not the same as leaving it out.
    #[serde(default, deserialize_with = "present")]
    payload: Option<Value>,
    #[serde(default)]
    options: Option<Map<String, Value>>,
}

/// A field that is there, `null` included.
fn present<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Value>, D::Error> {
    Value::deserialize(d).map(Some)
}

/// One layer of what a file is checked on; unset parts fall through to the next.
#[derive(Default)]
pub struct Layer {
    pub platform: Option<PlatformRef>,
    /// `Some(None)`: no payload, whatever a layer below says.
    pub payload: Option<Option<PayloadRef>>,
    /// Options as JSON, set ones only.
    pub options: Map<String, Value>,
}

impl Layer {
    /// The layer of set `options` (the command line's).
    pub fn of(
        platform: Option<PlatformRef>,
        payload: Option<PayloadRef>,
        options: &FileCheckOptions,
    ) -> Self {
        let Value::Object(mut options) = serde_json::to_value(options).expect("options serialize")
        else {
            unreachable!("options serialize as an object")
        };
        options.retain(|_, v| !v.is_null());
        Layer {
            platform,
            payload: payload.map(Some),
            options,
        }
    }
}

struct Rule {
    pattern: glob::Pattern,
    layer: Layer,
}

/// The layers, most general first, and where relative paths start.
pub struct Manifest {
    dir: PathBuf,
    flags: Layer,
    default: Layer,
    rules: Vec<Rule>,
}

impl Manifest {
    /// The command line's flags alone.
    pub fn flags(flags: Layer) -> Self {
        Manifest {
            dir: PathBuf::new(),
            flags,
            default: Layer::default(),
            rules: Vec::new(),
        }
    }

    /// The manifest at `path` over the flags; errors name `manifest.<field>`.
    pub fn read(path: &Path, flags: Layer) -> Result<Self, Error> {
        let bytes = std::fs::read(path).map_err(|e| {
            Error::invalid(
                "--manifest",
                format!("{}: cannot read: {e}", path.display()),
            )
        })?;
        let mut de = serde_json::Deserializer::from_slice(&bytes);
        let file: ManifestFile = serde_path_to_error::deserialize(&mut de)
            .map_err(|e| Error::invalid(format!("manifest.{}", e.path()), e.inner().to_string()))?;
        let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let default = match file.default {
            Some(e) => layer(e, &dir, "manifest.default")?,
            None => Layer::default(),
        };
        let mut rules = Vec::new();
        for (i, mut e) in file.files.into_iter().enumerate() {
            let at = format!("manifest.files[{i}]");
            let text = e
                .pattern
                .take()
                .ok_or_else(|| Error::invalid(format!("{at}.match"), "is required"))?;
            let pattern = glob::Pattern::new(&text)
                .map_err(|err| Error::invalid(format!("{at}.match"), err.to_string()))?;
            rules.push(Rule {
                pattern,
                layer: layer(e, &dir, &at)?,
            });
        }
        Ok(Manifest {
            dir,
            flags,
            default,
            rules,
        })
    }

    /// What `file` is checked on, its row named `shown` (the label unless one is set).
    pub fn source_for(&self, file: &Path, shown: &str) -> Result<FileSource, Error> {
        let rule = self.rules.iter().find(|r| self.fits(&r.pattern, file));
        let layers: Vec<&Layer> = [
            Some(&self.flags),
            Some(&self.default),
            rule.map(|r| &r.layer),
        ]
        .into_iter()
        .flatten()
        .collect();
        let mut options = Map::new();
        for l in &layers {
            options.extend(l.options.iter().map(|(k, v)| (k.clone(), v.clone())));
        }
        let options: FileCheckOptions = serde_json::from_value(Value::Object(options))
            .map_err(|e| Error::invalid("manifest", e.to_string()))?;
        let platform = layers.iter().rev().find_map(|l| l.platform.clone());
        let platform = platform.ok_or_else(|| {
            Error::invalid(
                "--platform",
                "no platform for this file: give --platform, or `platform` in the manifest's \
                 default or in an entry that matches it",
            )
        })?;
        Ok(FileSource {
            platform,
            payload: layers
                .iter()
                .rev()
                .find_map(|l| l.payload.clone())
                .flatten(),
            options: FileCheckOptions {
                label: options.label.clone().or_else(|| Some(shown.to_string())),
                ..options
            },
            file_name: file.file_name().map(|n| n.to_string_lossy().into_owned()),
        })
    }

    fn fits(&self, pattern: &glob::Pattern, file: &Path) -> bool {
        let strict = glob::MatchOptions {
            require_literal_separator: true,
            ..glob::MatchOptions::new()
        };
        if !pattern.as_str().contains('/') {
            return file
                .file_name()
                .is_some_and(|n| pattern.matches_with(&n.to_string_lossy(), strict));
        }
        // By the real paths (`./a` and `a`, links), else as written.
        let from_dir = match (file.canonicalize(), self.dir.canonicalize()) {
            (Ok(f), Ok(d)) => f.strip_prefix(&d).map(Path::to_path_buf).ok(),
            _ => file.strip_prefix(&self.dir).map(Path::to_path_buf).ok(),
        };
        from_dir.is_some_and(|rel| pattern.matches_path_with(&rel, strict))
    }
}

/// An entry's layer: names and files resolved once, options checked against
/// `FileCheckOptions` so a wrong one is named by its place in the manifest.
fn layer(e: Entry, dir: &Path, at: &str) -> Result<Layer, Error> {
    let platform = e
        .platform
        .map(|v| match v {
            Value::String(s) => platform_ref(&s, dir),
            v => serde_json::from_value(v)
                .map_err(|err| Error::invalid(format!("{at}.platform"), err.to_string())),
        })
        .transpose()?;
    let payload = e
        .payload
        .map(|v| match v {
            Value::Null => Ok(None),
            Value::String(s) => payload_ref(&s, dir).map(Some),
            v => serde_json::from_value(v)
                .map(Some)
                .map_err(|err| Error::invalid(format!("{at}.payload"), err.to_string())),
        })
        .transpose()?;
    let options = e.options.unwrap_or_default();
    serde_path_to_error::deserialize::<_, FileCheckOptions>(Value::Object(options.clone()))
        .map_err(|err| {
            Error::invalid(
                format!("{at}.options.{}", err.path()),
                err.inner().to_string(),
            )
        })?;
    Ok(Layer {
        platform,
        payload,
        options,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(text: &str, flags: Layer) -> (PathBuf, Result<Manifest, Error>) {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("hexguard-manifest-{}-{n}", std::process::id()));
        std::fs::create_dir_all(dir.join("landing")).unwrap();
        let path = dir.join("m.json");
        std::fs::write(&path, text).unwrap();
        let m = Manifest::read(&path, flags);
        (dir, m)
    }

    fn flags() -> Layer {
        Layer::of(
            Some(PlatformRef::Preset("hexapod-6x3".into())),
            Some(PayloadRef::Preset("6x3-top-assembly".into())),
            &FileCheckOptions {
                derate_speed: Some(0.8),
                advice: Some(false),
                ..FileCheckOptions::default()
            },
        )
    }

    /// The first matching entry, then the default, then the flags; options field by
    /// field, a `null` payload none at all.
    #[test]
    fn the_more_specific_layer_wins_field_by_field() {
        let (dir, m) = manifest(
            r#"{"default": {"platform": "flight-simulator", "options": {"axes": "aerospace", "derate_speed": 0.9}},
                "files": [{"match": "landing/*.csv", "payload": null, "options": {"derate_speed": 0.5}},
                          {"match": "*.csv", "platform": "wood-pneumatic-0.4"}]}"#,
            flags(),
        );
        let m = m.unwrap();
        for f in ["landing/hard.csv", "roll.csv", "tc1.json"] {
            std::fs::write(dir.join(f), "t,heave\n").unwrap();
        }
        let landing = m
            .source_for(&dir.join("landing/hard.csv"), "x/hard.csv")
            .unwrap();
        assert_eq!(
            landing.platform,
            PlatformRef::Preset("flight-simulator".into())
        );
        assert_eq!(landing.payload, None);
        assert_eq!(landing.options.derate_speed, Some(0.5));
        assert_eq!(
            landing.options.axes,
            Some(hexguard::description::Axes::Aerospace)
        );
        assert_eq!(landing.options.advice, Some(false));
        assert_eq!(landing.options.label.as_deref(), Some("x/hard.csv"));
        assert_eq!(landing.file_name.as_deref(), Some("hard.csv"));
        // Only the first match counts: `landing/*.csv` came first, so no wood platform.
        let other = m.source_for(&dir.join("roll.csv"), "roll.csv").unwrap();
        assert_eq!(
            other.platform,
            PlatformRef::Preset("wood-pneumatic-0.4".into())
        );
        assert_eq!(
            other.payload,
            Some(PayloadRef::Preset("6x3-top-assembly".into()))
        );
        assert_eq!(other.options.derate_speed, Some(0.9));
        let json = m.source_for(&dir.join("tc1.json"), "tc1.json").unwrap();
        assert_eq!(
            json.platform,
            PlatformRef::Preset("flight-simulator".into())
        );
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn a_wrong_manifest_is_named_by_its_place() {
        for (text, field) in [
            (r#"{"files": [{"options": {}}]}"#, "manifest.files[0].match"),
            (
                r#"{"files": [{"match": "a", "options": {"derate_speed": "x"}}]}"#,
                "manifest.files[0].options.derate_speed",
            ),
            (r#"{"default": {"platfrom": "x"}}"#, "manifest.default"),
            (
                r#"{"files": [{"match": "[", "platform": "x"}]}"#,
                "manifest.files[0].match",
            ),
        ] {
            let (dir, m) = manifest(text, Layer::default());
            let e = m.err().expect(text).to_string();
            assert!(e.contains(field), "{text}: {e}");
            std::fs::remove_dir_all(dir).ok();
        }
    }
}
