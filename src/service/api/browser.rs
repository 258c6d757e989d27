//! What a web page may make this service do. A page of any site can reach a service on the
//! browser's own machine: by DNS rebinding (the page's own name made to resolve to
//! 127.0.0.1, so its requests are same-origin and carry that name as `Host`), or with
//! "simple" cross-site requests (a text/plain or multipart POST) that run without a CORS
//! preflight. Hence two rules, applied before authentication:
//!
//! - Without tokens, the `Host` must be `localhost` (or `*.localhost`), an IP literal, or a
//!   name given with `--allowed-host`; anything else is answered 421. A rebinding page
//!   always sends its own name; an IP literal cannot be rebound.
//! - A state-changing request (POST, PUT, PATCH, DELETE) that a browser sent from another
//!   origin is refused with 403 unless that origin is an `--allowed-origin`: its `Origin` is
//!   neither this service's own (`scheme://Host`) nor listed, or it has no `Origin` but
//!   `Sec-Fetch-Site` says it came from elsewhere. Scripts (curl, consoles) send neither
//!   header and are not affected.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::service::problem::Problem;

/// The policy of one service.
#[derive(Debug, Clone, Default)]
pub struct BrowserPolicy {
    /// Check `Host` (the service runs without tokens).
    pub check_host: bool,
    /// `--allowed-host` names, lower-case, without ports.
    pub allowed_hosts: Vec<String>,
    /// `--allowed-origin` values, as browsers send `Origin`.
    pub allowed_origins: Vec<HeaderValue>,
}

/// The layer: refuse what the rules above refuse.
pub async fn guard(State(policy): State<Arc<BrowserPolicy>>, req: Request, next: Next) -> Response {
    let host = req
        .headers()
        .get(header::HOST)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    if policy.check_host
        && let Some(h) = &host
        && !host_allowed(h, &policy.allowed_hosts)
    {
        return Problem::new(
            StatusCode::MISDIRECTED_REQUEST,
            "unknown-host",
            format!(
                "this service answers to localhost and IP addresses; '{}' is not one of its \
                 names (a name it should answer to is given with --allowed-host)",
                crate::ground::error::truncate(h, 100)
            ),
            vec![],
        )
        .into_response();
    }
    if changes_state(req.method())
        && let Some(why) = cross_origin(req.headers(), host.as_deref(), &policy.allowed_origins)
    {
        return Problem::new(StatusCode::FORBIDDEN, "cross-origin", why, vec![]).into_response();
    }
    next.run(req).await
}

fn changes_state(m: &Method) -> bool {
    matches!(
        *m,
        Method::POST | Method::PUT | Method::PATCH | Method::DELETE
    )
}

/// `host[:port]` with the port taken off (`[v6]:port` keeps its brackets off too).
fn host_name(authority: &str) -> &str {
    if let Some(rest) = authority.strip_prefix('[') {
        return rest.split(']').next().unwrap_or("");
    }
    authority.rsplit_once(':').map_or(authority, |(h, port)| {
        if port.bytes().all(|b| b.is_ascii_digit()) {
            h
        } else {
            authority
        }
    })
}

/// A `Host` that DNS rebinding cannot produce, or one the site named.
fn host_allowed(authority: &str, allowed: &[String]) -> bool {
    let name = host_name(authority)
        .trim_end_matches('.')
        .to_ascii_lowercase();
    name.parse::<std::net::IpAddr>().is_ok()
        || name == "localhost"
        || name.ends_with(".localhost")
        || allowed.contains(&name)
}

/// Why a browser's request from another origin is refused (None: it is not one).
fn cross_origin(
    headers: &HeaderMap,
    host: Option<&str>,
    allowed: &[HeaderValue],
) -> Option<String> {
    match headers.get(header::ORIGIN) {
        Some(origin) => {
            if allowed.iter().any(|a| a == origin) {
                return None;
            }
            let own = origin
                .to_str()
                .ok()
                .and_then(|o| o.split_once("://"))
                .is_some_and(|(_, authority)| Some(authority) == host);
            (!own).then(|| {
                format!(
                    "a page of another origin ({}) may not change anything here; a site's \
                     console origin is allowed with --allowed-origin",
                    crate::ground::error::truncate(origin.to_str().unwrap_or("?"), 100)
                )
            })
        }
        None => {
            let site = headers
                .get("sec-fetch-site")
                .and_then(|v| v.to_str().ok())?;
            matches!(site, "cross-site" | "same-site").then(|| {
                "a page of another origin may not change anything here (Sec-Fetch-Site: \
                 cross-site without an Origin)"
                    .to_string()
            })
        }
    }
}

/// An `--allowed-host` name: a host name without scheme, port or path.
pub fn parse_host(s: &str) -> Result<String, String> {
    let h = s.trim().trim_end_matches('.').to_ascii_lowercase();
    let ok = !h.is_empty()
        && h.len() <= 253
        && h.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'.');
    if ok {
        Ok(h)
    } else {
        Err(format!(
            "'{s}' must be a host name (letters, digits, '-' and '.'), without scheme or port"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hosts_a_rebinding_page_cannot_send() {
        let allowed = vec!["sim-rack-3".to_string()];
        for ok in [
            "127.0.0.1:8080",
            "localhost",
            "LOCALHOST:1",
            "app.localhost:80",
            "[::1]:8080",
            "10.0.0.7",
            "sim-rack-3:8080",
            "localhost.",
        ] {
            assert!(host_allowed(ok, &allowed), "{ok}");
        }
        for bad in [
            "rebind.attacker.example",
            "rebind.attacker.example:8080",
            "localhost.attacker.example",
            "127.0.0.1.nip.io",
            "",
        ] {
            assert!(!host_allowed(bad, &allowed), "{bad}");
        }
    }

    #[test]
    fn only_a_browser_from_elsewhere_is_refused() {
        let mut h = HeaderMap::new();
        let host = Some("127.0.0.1:8080");
        assert!(cross_origin(&h, host, &[]).is_none(), "curl: no Origin");
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("http://127.0.0.1:8080"),
        );
        assert!(
            cross_origin(&h, host, &[]).is_none(),
            "the console page itself"
        );
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("https://evil.example"),
        );
        assert!(cross_origin(&h, host, &[]).is_some());
        let listed = [HeaderValue::from_static("https://evil.example")];
        assert!(
            cross_origin(&h, host, &listed).is_none(),
            "an --allowed-origin"
        );
        h.insert(header::ORIGIN, HeaderValue::from_static("null"));
        assert!(cross_origin(&h, host, &[]).is_some(), "a sandboxed page");
        let mut h = HeaderMap::new();
        h.insert("sec-fetch-site", HeaderValue::from_static("cross-site"));
        assert!(cross_origin(&h, host, &[]).is_some());
        h.insert("sec-fetch-site", HeaderValue::from_static("same-origin"));
        assert!(cross_origin(&h, host, &[]).is_none());
        assert_eq!(parse_host("Sim-Rack-3").unwrap(), "sim-rack-3");
        assert!(parse_host("http://x").is_err() && parse_host("x:80").is_err());
    }
}
