//! Compression both ways and CORS, against the real server: answers compressed when the
//! caller accepts it (not event streams), compressed bodies read and bounded by their
//! expanded size, and CORS headers only for the origins the site lists.

mod common;

use std::io::{Read, Write};

use axum::http::HeaderValue;
use common::Server;
use flate2::Compression;
use flate2::read::GzDecoder;
use flate2::write::GzEncoder;
use hexguard::service::api::ServiceConfig;

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::default());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

fn export() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/console/3-hard-landing.csv"
    ))
    .unwrap()
}

const CSV_CHECK: &str = "/v1/check?platform=flight-simulator&axes=aerospace";

#[tokio::test]
async fn answers_are_compressed_for_callers_that_accept_it() {
    let server = Server::default().await;
    let c = common::client();
    // The same report, plain and gzip: reqwest here decodes nothing itself.
    let plain = c
        .post(server.url(CSV_CHECK))
        .header("content-type", "text/csv")
        .body(export())
        .send()
        .await
        .unwrap();
    assert!(plain.headers().get("content-encoding").is_none());
    let plain = plain.bytes().await.unwrap();
    let res = c
        .post(server.url(CSV_CHECK))
        .header("content-type", "text/csv")
        .header("accept-encoding", "gzip")
        .body(export())
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    assert_eq!(res.headers()["content-encoding"], "gzip");
    assert_eq!(res.headers()["hexguard-verdict"], "fail");
    let packed = res.bytes().await.unwrap();
    let mut unpacked = Vec::new();
    GzDecoder::new(&packed[..])
        .read_to_end(&mut unpacked)
        .unwrap();
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_slice(&plain).unwrap(),
        serde_json::from_slice(&unpacked).unwrap(),
    );
    assert_eq!(a["violations"], b["violations"]);
    assert!(
        packed.len() * 3 < unpacked.len(),
        "{} -> {}",
        unpacked.len(),
        packed.len()
    );
    // zstd and br are offered too.
    for enc in ["zstd", "br"] {
        let res = c
            .get(server.url("/openapi.json"))
            .header("accept-encoding", enc)
            .send()
            .await
            .unwrap();
        assert_eq!(res.headers()["content-encoding"], enc);
    }
}

#[tokio::test]
async fn compressed_bodies_are_read_and_bounded_by_what_they_expand_to() {
    let server = Server::default().await;
    let c = common::client();
    let csv = export();
    let packed = gzip(csv.as_bytes());
    assert!(
        packed.len() * 3 < csv.len(),
        "a console export shrinks: {} -> {}",
        csv.len(),
        packed.len()
    );
    let res = c
        .post(server.url(CSV_CHECK))
        .header("content-type", "text/csv")
        .header("content-encoding", "gzip")
        .body(packed)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    assert_eq!(res.headers()["hexguard-verdict"], "fail");
    // 2 MB of zeros in 2 kB of gzip against a 1 MB body limit.
    let small = Server::start(ServiceConfig {
        max_body_bytes: 1 << 20,
        ..ServiceConfig::default()
    })
    .await;
    let bomb = gzip(&vec![b'0'; 2 << 20]);
    assert!(bomb.len() < 10_000);
    let res = c
        .post(small.url(CSV_CHECK))
        .header("content-type", "text/csv")
        .header("content-encoding", "gzip")
        .body(bomb)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 413);
    // An encoding the service does not read is refused, not guessed at.
    let res = c
        .post(server.url(CSV_CHECK))
        .header("content-type", "text/csv")
        .header("content-encoding", "compress")
        .body(csv)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 415);
}

#[tokio::test]
async fn cors_only_for_the_listed_origins() {
    let origin = "https://console.bay3.example:8443";
    let plain = Server::default().await;
    let listed = Server::start(ServiceConfig {
        allowed_origins: vec![hexguard::service::api::parse_origin(origin).unwrap()],
        ..ServiceConfig::default()
    })
    .await;
    let c = common::client();
    let preflight = |s: &Server, from: &str| {
        c.request(reqwest::Method::OPTIONS, s.url("/v1/check"))
            .header("origin", from)
            .header("access-control-request-method", "POST")
            .header("access-control-request-headers", "content-type")
            .send()
    };
    let res = preflight(&listed, origin).await.unwrap();
    assert_eq!(
        res.headers().get("access-control-allow-origin"),
        Some(&HeaderValue::from_static(origin))
    );
    assert!(
        res.headers()["access-control-allow-methods"]
            .to_str()
            .unwrap()
            .contains("POST")
    );
    let res = preflight(&listed, "https://elsewhere.example")
        .await
        .unwrap();
    assert!(res.headers().get("access-control-allow-origin").is_none());
    let res = preflight(&plain, origin).await.unwrap();
    assert!(
        res.headers().get("access-control-allow-origin").is_none(),
        "no CORS by default"
    );
    // A listed origin's real request sees the verdict header.
    let res = c
        .post(listed.url(CSV_CHECK))
        .header("origin", origin)
        .header("content-type", "text/csv")
        .body(export())
        .send()
        .await
        .unwrap();
    assert_eq!(res.headers()["access-control-allow-origin"], origin);
    assert!(
        res.headers()["access-control-expose-headers"]
            .to_str()
            .unwrap()
            .contains("hexguard-verdict")
    );
    for bad in [
        "*",
        "console.example",
        "https://a.example/path",
        "https://",
        "ftp://a.example",
    ] {
        assert!(hexguard::service::api::parse_origin(bad).is_err(), "{bad}");
    }
}

/// A request to `path` with `headers`, its status.
async fn status_of(
    method: reqwest::Method,
    url: String,
    headers: &[(&str, &str)],
    body: Option<(&str, String)>,
) -> u16 {
    let mut r = common::client().request(method, url);
    for (k, v) in headers {
        r = r.header(*k, *v);
    }
    if let Some((ct, b)) = body {
        r = r.header("content-type", ct).body(b);
    }
    r.send().await.unwrap().status().as_u16()
}

/// Without tokens a page that rebinds its own name to 127.0.0.1 reaches nothing: its Host
/// is refused (421); localhost, IP literals and the listed names are served.
#[tokio::test]
async fn a_rebinding_host_is_refused_without_tokens() {
    use reqwest::Method;
    let s = Server::start(ServiceConfig {
        allowed_hosts: vec!["sim-rack-3".into()],
        ..ServiceConfig::default()
    })
    .await;
    let evil = [("host", "rebind.attacker.example:8080")];
    let platform = serde_json::to_string(
        &hexguard::model::presets::get("flight-simulator")
            .unwrap()
            .description,
    )
    .unwrap();
    let put = Some(("application/json", platform.clone()));
    assert_eq!(
        status_of(Method::GET, s.url("/v1/checks"), &evil, None).await,
        421
    );
    assert_eq!(
        status_of(Method::PUT, s.url("/v1/platforms/x"), &evil, put).await,
        421
    );
    assert_eq!(
        status_of(Method::DELETE, s.url("/v1/platforms/x"), &evil, None).await,
        421
    );
    let (status, ct, p) = {
        let res = common::client()
            .get(s.url("/healthz"))
            .header("host", "rebind.attacker.example")
            .send()
            .await
            .unwrap();
        let ct = res.headers()["content-type"].to_str().unwrap().to_string();
        (res.status().as_u16(), ct, res.text().await.unwrap())
    };
    assert_eq!(
        (status, ct.as_str()),
        (421, "application/problem+json"),
        "{p}"
    );
    assert!(p.contains("--allowed-host"), "{p}");
    for ok in ["localhost:8080", "127.0.0.1", "[::1]:1", "sim-rack-3:8080"] {
        assert_eq!(
            status_of(Method::GET, s.url("/v1/platforms"), &[("host", ok)], None).await,
            200,
            "{ok}"
        );
    }
    let put = Some(("application/json", platform));
    assert_eq!(
        status_of(Method::PUT, s.url("/v1/platforms/x"), &[], put).await,
        201
    );
}

/// A page of another site cannot make the service run or record anything with a "simple"
/// request (no preflight): state-changing requests from another origin are refused.
#[tokio::test]
async fn cross_site_writes_are_refused() {
    use reqwest::Method;
    let origin = "https://console.bay3.example:8443";
    let s = Server::start(ServiceConfig {
        allowed_origins: vec![hexguard::service::api::parse_origin(origin).unwrap()],
        ..ServiceConfig::default()
    })
    .await;
    let csv = || Some(("text/plain", export()));
    let url = || s.url(CSV_CHECK);
    let elsewhere = [("origin", "https://evil.example")];
    assert_eq!(status_of(Method::POST, url(), &elsewhere, csv()).await, 403);
    let fetched = [("sec-fetch-site", "cross-site")];
    assert_eq!(status_of(Method::POST, url(), &fetched, csv()).await, 403);
    let sandboxed = [("origin", "null")];
    assert_eq!(status_of(Method::POST, url(), &sandboxed, csv()).await, 403);
    let own = s.base.clone();
    let same = [("origin", own.as_str()), ("sec-fetch-site", "same-origin")];
    assert_eq!(status_of(Method::POST, url(), &same, csv()).await, 200);
    assert_eq!(
        status_of(Method::POST, url(), &[("origin", origin)], csv()).await,
        200
    );
    assert_eq!(
        status_of(Method::POST, url(), &[], csv()).await,
        200,
        "curl"
    );
    // Reading is not refused: a GET cannot change anything (CORS keeps its answer away).
    assert_eq!(
        status_of(Method::GET, s.url("/v1/platforms"), &elsewhere, None).await,
        200
    );
}

/// Scheme and coding names are case-insensitive (RFC 9110).
#[tokio::test]
async fn bearer_and_content_codings_in_any_case() {
    let token = "s3cret-token";
    let tokens =
        hexguard::service::api::auth::Tokens::new(vec![hexguard::service::api::auth::TokenEntry {
            name: "ops".into(),
            sha256: hexguard::service::store::sha256_hex(token.as_bytes()),
            scopes: vec![hexguard::service::api::auth::Scope::Admin],
        }])
        .unwrap();
    let s = Server::start(ServiceConfig {
        tokens: Some(std::sync::Arc::new(tokens)),
        ..ServiceConfig::default()
    })
    .await;
    for scheme in ["Bearer", "bearer", "BEARER"] {
        let auth = format!("{scheme} {token}");
        let res = common::client()
            .post(s.url(CSV_CHECK))
            .header("authorization", auth)
            .header("content-type", "text/csv")
            .header("content-encoding", "GZIP")
            .body(gzip(export().as_bytes()))
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200, "{scheme}");
    }
    // With tokens the Host is not the defence (a page has no token): any name is served.
    let res = common::client()
        .get(s.url("/healthz"))
        .header("host", "hexguard.site.example")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
}

/// A secret sent in the query string is refused and not written to the access log; a
/// public address without tokens is refused before anything is bound or logged.
#[tokio::test]
async fn secrets_stay_out_of_the_log_and_open_addresses_are_refused_first() {
    let p = common::Process::start(&[]);
    let res = common::client()
        .get(p.url("/v1/checks?access_token=s3cret-in-url&limit=5"))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 400, "an unknown query parameter");
    std::thread::sleep(std::time::Duration::from_millis(200));
    let log = p.log.lock().unwrap().join("\n");
    assert!(!log.contains("s3cret-in-url"), "{log}");
    assert!(log.contains("access_token=REDACTED&limit=5"), "{log}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hexguard"))
        .args([
            "serve",
            "--addr",
            "0.0.0.0:0",
            "--database",
            "sqlite::memory:",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("refusing to serve"));
    assert!(
        !String::from_utf8_lossy(&out.stdout).contains("listening"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
