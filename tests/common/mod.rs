//! A real server on an ephemeral loopback port, for the integration tests.
#![allow(dead_code)]

use hexguard::api::{self, ServiceConfig};
use tokio::sync::oneshot;

pub struct Server {
    pub base: String,
    stop: Option<oneshot::Sender<()>>,
    pub handle: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl Server {
    pub async fn start(config: ServiceConfig) -> Server {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let base = format!("http://{}", listener.local_addr().unwrap());
        let (tx, rx) = oneshot::channel();
        let handle = tokio::spawn(async move {
            api::serve_on(listener, &config, async {
                let _ = rx.await;
            })
            .await
        });
        Server {
            base,
            stop: Some(tx),
            handle,
        }
    }

    pub async fn default() -> Server {
        Self::start(ServiceConfig::default()).await
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Ask for a graceful shutdown.
    pub fn shutdown(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
    }
}

pub fn client() -> reqwest::Client {
    reqwest::Client::builder().build().unwrap()
}

/// POST a JSON string; returns status, content type and parsed body.
pub async fn post(server: &Server, path: &str, body: &str) -> (u16, String, serde_json::Value) {
    send(server, path, body, "application/json").await
}

pub async fn send(
    server: &Server,
    path: &str,
    body: &str,
    content_type: &str,
) -> (u16, String, serde_json::Value) {
    let res = client()
        .post(server.url(path))
        .header("content-type", content_type)
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    let status = res.status().as_u16();
    let ct = res
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    let text = res.text().await.unwrap();
    let json = serde_json::from_str(&text).unwrap_or(serde_json::Value::String(text));
    (status, ct, json)
}

/// Asserts a problem+json body of `status` whose fields or detail mention `needle`.
pub fn assert_problem(got: &(u16, String, serde_json::Value), status: u16, needle: &str) {
    let (s, ct, body) = got;
    assert_eq!(*s, status, "body: {body}");
    assert_eq!(ct, "application/problem+json", "body: {body}");
    assert_eq!(body["status"], status);
    let text = body.to_string();
    assert!(text.contains(needle), "expected '{needle}' in {text}");
}

/// An analytic heave trajectory request on a preset.
pub fn heave_request(preset: &str, amplitude_m: f64, duration_s: f64) -> String {
    serde_json::json!({
        "platform": preset,
        "trajectory": {"analytic": {"duration_s": duration_s, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": amplitude_m, "omega_rad_s": 1.0}]}}}
    })
    .to_string()
}
