//! Bearer tokens: a file of names, SHA-256 hashes and scopes (`--tokens FILE`). Registry
//! writes need `admin`; computations, checks and jobs `check`; listings, records and job
//! status `read`; `admin` holds every scope. The probes and the OpenAPI document are open.
//! Tokens are compared as hashes in constant time and never logged; the caller's name goes
//! with the request (records, logs) through a task-local.

use axum::extract::{Request, State};
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use subtle::ConstantTimeEq;

use crate::ground::error::{Error, Result};
use crate::service::problem::Problem;

/// What a token may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Scope {
    Read,
    Check,
    Admin,
}

/// One entry of the tokens file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TokenEntry {
    pub name: String,
    /// SHA-256 of the token (64 hex digits): `printf %s "$TOKEN" | sha256sum`.
    pub sha256: String,
    pub scopes: Vec<Scope>,
}

/// The tokens a service accepts (None: no authentication, loopback only).
#[derive(Debug, Clone)]
pub struct Tokens {
    entries: Vec<(String, [u8; 32], Vec<Scope>)>,
}

impl Tokens {
    /// Read a tokens file (a JSON array of entries); every problem is named.
    pub fn from_file(path: &std::path::Path) -> Result<Tokens> {
        let field = format!("tokens file {}", path.display());
        let text =
            std::fs::read(path).map_err(|e| Error::invalid(&field, format!("cannot read: {e}")))?;
        let entries: Vec<TokenEntry> = serde_json::from_slice(&text).map_err(|e| {
            Error::invalid(
                &field,
                format!("not a JSON array of {{name, sha256, scopes}}: {e}"),
            )
        })?;
        Self::new(entries).map_err(|e| e.within(&field))
    }

    pub fn new(entries: Vec<TokenEntry>) -> Result<Tokens> {
        let mut out = Vec::new();
        for (i, e) in entries.into_iter().enumerate() {
            let hash = hex32(&e.sha256)
                .ok_or_else(|| Error::invalid(format!("[{i}].sha256"), "64 hex digits"))?;
            if e.name.is_empty() || e.scopes.is_empty() {
                return Err(Error::invalid(
                    format!("[{i}]"),
                    "a name and at least one scope",
                ));
            }
            out.push((e.name, hash, e.scopes));
        }
        if out.is_empty() {
            return Err(Error::invalid("", "no tokens: give at least one"));
        }
        Ok(Tokens { entries: out })
    }

    /// The entry whose hash matches `token`'s; every entry is compared, in constant time.
    fn find(&self, token: &str) -> Option<(&str, &[Scope])> {
        use sha2::Digest;
        let h: [u8; 32] = sha2::Sha256::digest(token.as_bytes()).into();
        let mut found = None;
        for (name, hash, scopes) in &self.entries {
            if bool::from(hash.ct_eq(&h)) {
                found = Some((name.as_str(), scopes.as_slice()));
            }
        }
        found
    }
}

fn hex32(s: &str) -> Option<[u8; 32]> {
    let s = s.trim();
    if s.len() != 64 {
        return None;
    }
    let mut out = [0u8; 32];
    for (i, b) in out.iter_mut().enumerate() {
        *b = u8::from_str_radix(s.get(2 * i..2 * i + 2)?, 16).ok()?;
    }
    Some(out)
}

tokio::task_local! {
    static CALLER: Option<String>;
}

/// The name of the token this request came with (None without tokens).
pub fn caller() -> Option<String> {
    CALLER.try_with(Clone::clone).ok().flatten()
}

/// The scope a request needs; None for the open paths.
fn needed(method: &Method, path: &str) -> Option<Scope> {
    if !path.starts_with("/v1/") {
        return None;
    }
    let registry = path.starts_with("/v1/platforms/") || path.starts_with("/v1/payloads/");
    match *method {
        Method::PUT | Method::DELETE if registry => Some(Scope::Admin),
        Method::GET | Method::HEAD => Some(Scope::Read),
        _ => Some(Scope::Check),
    }
}

fn refuse(status: StatusCode, slug: &str, detail: &str) -> Response {
    let mut r = Problem::new(status, slug, detail, vec![]).into_response();
    if status == StatusCode::UNAUTHORIZED {
        r.headers_mut()
            .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    }
    r
}

/// The authentication layer.
pub async fn authenticate(
    State(tokens): State<Option<std::sync::Arc<Tokens>>>,
    req: Request,
    next: Next,
) -> Response {
    let Some(tokens) = tokens else {
        return CALLER.scope(None, next.run(req)).await;
    };
    let Some(scope) = needed(req.method(), req.uri().path()) else {
        return CALLER.scope(None, next.run(req)).await;
    };
    let presented = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(bearer);
    let Some(token) = presented else {
        return refuse(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "send `Authorization: Bearer TOKEN`",
        );
    };
    let Some((name, scopes)) = tokens.find(token) else {
        return refuse(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "the token is not known",
        );
    };
    if !scopes.iter().any(|s| *s == scope || *s == Scope::Admin) {
        let s: &str = scope.into();
        let detail = format!("the token '{name}' lacks the `{s}` scope this request needs");
        return refuse(StatusCode::FORBIDDEN, "forbidden", &detail);
    }
    let name = name.to_string();
    // The token's name (never the token) on every later line of this request.
    tracing::Span::current().record("caller", name.as_str());
    CALLER.scope(Some(name), next.run(req)).await
}

/// The token of an `Authorization: Bearer TOKEN` value; the scheme's name is
/// case-insensitive (RFC 9110 11.1).
fn bearer(value: &str) -> Option<&str> {
    let (scheme, token) = value.trim_start().split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then(|| token.trim())
        .filter(|t| !t.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scheme_is_case_insensitive() {
        for v in [
            "Bearer s3cret",
            "bearer s3cret",
            "BEARER  s3cret ",
            " Bearer s3cret",
        ] {
            assert_eq!(bearer(v), Some("s3cret"), "{v}");
        }
        assert_eq!(bearer("Basic s3cret"), None);
        assert_eq!(bearer("Bearer "), None);
        assert_eq!(bearer("Bearers3cret"), None);
    }

    #[test]
    fn scopes_by_route_and_tokens_by_hash() {
        assert_eq!(needed(&Method::GET, "/healthz"), None);
        assert_eq!(needed(&Method::GET, "/openapi.json"), None);
        assert_eq!(
            needed(&Method::PUT, "/v1/platforms/rig"),
            Some(Scope::Admin)
        );
        assert_eq!(
            needed(&Method::DELETE, "/v1/payloads/cab"),
            Some(Scope::Admin)
        );
        assert_eq!(needed(&Method::GET, "/v1/checks"), Some(Scope::Read));
        assert_eq!(needed(&Method::POST, "/v1/check"), Some(Scope::Check));
        assert_eq!(needed(&Method::DELETE, "/v1/checks/x"), Some(Scope::Check));
        let sha = crate::service::store::sha256_hex(b"s3cret");
        let t = Tokens::new(vec![TokenEntry {
            name: "ops".into(),
            sha256: sha,
            scopes: vec![Scope::Read],
        }])
        .unwrap();
        assert_eq!(t.find("s3cret").map(|f| f.0), Some("ops"));
        assert!(t.find("s3cret ").is_none() && t.find("").is_none());
        assert!(Tokens::new(vec![]).is_err());
        let bad = TokenEntry {
            name: "x".into(),
            sha256: "zz".into(),
            scopes: vec![Scope::Read],
        };
        assert!(Tokens::new(vec![bad]).is_err());
    }
}
