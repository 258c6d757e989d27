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
use hexguard::api::ServiceConfig;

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
        allowed_origins: vec![hexguard::api::parse_origin(origin).unwrap()],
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
        assert!(hexguard::api::parse_origin(bad).is_err(), "{bad}");
    }
}
