//! `multipart/form-data` checks: `curl -F platform=@my.json -F trajectory=@console.csv`.
//! The parts are read on the async side (the body is already in memory, within its budget);
//! what they hold is parsed on the CPU pool.

use axum::body::Bytes;
use axum::http::{HeaderMap, header};

use crate::service::problem::Problem;
use crate::service::requests::{
    CallContext, CheckRequest, FileCheckOptions, FileSource, PayloadRef, PlatformRef,
};

/// The parts of a check form (a screening's form repeats `trajectory`).
#[derive(Debug, Default)]
pub struct Form {
    platform: Option<Bytes>,
    payload: Option<Bytes>,
    options: Option<Bytes>,
    /// Each trajectory part with its file name (`filename=` of its Content-Disposition).
    trajectories: Vec<Part>,
}

/// A file part: its file name, if it has one, and its bytes.
pub type Part = (Option<String>, Bytes);

const PARTS: &str = "platform, trajectory, payload, options";

/// Split the body into its parts; an unknown or repeated part is a 400. The body is in
/// memory already, within `--max-body-bytes` (a larger one was a 413 as it was read), so
/// the parts take no limit of their own.
pub async fn read(headers: &HeaderMap, bytes: Bytes) -> Result<Form, Problem> {
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    let boundary = multer::parse_boundary(content_type)
        .map_err(|e| Problem::bad_request("", format!("not a multipart form: {e}")))?;
    let body = futures_util::stream::once(async move { Ok::<_, std::convert::Infallible>(bytes) });
    let mut mp = multer::Multipart::new(body, boundary);
    let mut form = Form::default();
    while let Some(field) = mp
        .next_field()
        .await
        .map_err(|e| Problem::bad_request("", format!("the form cannot be read: {e}")))?
    {
        let name = field.name().unwrap_or("").to_string();
        let file_name = field.file_name().map(base_name);
        let data = field
            .bytes()
            .await
            .map_err(|e| Problem::bad_request(&name, format!("the part cannot be read: {e}")))?;
        let slot = match name.as_str() {
            "trajectory" => {
                form.trajectories.push((file_name, data));
                continue;
            }
            "platform" => &mut form.platform,
            "payload" => &mut form.payload,
            "options" => &mut form.options,
            _ => {
                return Err(Problem::bad_request(
                    &crate::ground::error::truncate(&name, crate::ground::ceilings::ECHO_CHARS),
                    format!("unknown part; the parts are {PARTS}"),
                ));
            }
        };
        if slot.replace(data).is_some() {
            return Err(Problem::bad_request(
                &name,
                "the part is given twice".into(),
            ));
        }
    }
    Ok(form)
}

impl Form {
    /// The check request the parts describe.
    pub fn request(self, limits: &CallContext) -> Result<CheckRequest, Problem> {
        let (source, trajectory) = self.source()?;
        Ok(source.check(&trajectory, limits)?)
    }

    /// What the trajectory part is checked on, and the part.
    pub fn source(mut self) -> Result<(FileSource, Bytes), Problem> {
        if self.trajectories.len() > 1 {
            return Err(Problem::bad_request(
                "trajectory",
                "the part is given twice; a form of many trajectories is a screening \
                 (POST /v1/screenings)"
                    .into(),
            ));
        }
        let Some((file_name, trajectory)) = self.trajectories.pop() else {
            return Err(Problem::bad_request(
                "trajectory",
                format!("the form has no trajectory part; the parts are {PARTS}"),
            ));
        };
        let (mut source, _) = self.sources()?;
        source.file_name = file_name;
        Ok((source, trajectory))
    }

    /// What every trajectory part is checked on, and the parts with their file names.
    pub fn sources(self) -> Result<(FileSource, Vec<Part>), Problem> {
        let options = match &self.options {
            Some(o) => FileCheckOptions::from_json(o)?,
            None => FileCheckOptions::default(),
        };
        let platform = match (&self.platform, &options.platform) {
            (Some(p), _) => PlatformRef::from_text(p)?,
            (None, Some(name)) => PlatformRef::Preset(name.clone()),
            (None, None) => {
                return Err(Problem::bad_request(
                    "platform",
                    format!("the form has no platform part; the parts are {PARTS}"),
                ));
            }
        };
        let payload = match (&self.payload, &options.payload) {
            (Some(p), _) => Some(PayloadRef::from_text(p)?),
            (None, name) => name.clone().map(PayloadRef::Preset),
        };
        let source = FileSource {
            platform,
            payload,
            options,
            file_name: None,
        };
        Ok((source, self.trajectories))
    }
}

/// The last component of a file name as a browser or curl may send it (some send a path).
fn base_name(name: &str) -> String {
    name.rsplit(['/', '\\']).next().unwrap_or(name).to_string()
}
